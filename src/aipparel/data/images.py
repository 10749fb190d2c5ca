"""Front and back pictures of a garment for the dataset: square PNGs, one colour per panel.

GarmentCodeData pairs every pattern with renders of the garment draped on a body
by a cloth simulator. There is no simulator here, so the dataset stands in a
simpler picture: each panel is put where the pattern places it in 3D (its
rotation and translation, the flat panels around the body before draping), then
projected orthographically, along -z for the front view and +z for the back
view (seen from behind, so the wearer's left is on the picture's right). Panels
nearer the viewer are painted last, each in its own colour with a thin dark
outline, so seams between panels show as colour boundaries.

The picture frame is fixed to the body by default (``frame="body"``): a square
of :data:`BODY_FRAME` cm around the mean body, the same for every garment, so a
mini skirt is small and a floor-length gown is tall, as in a camera that does
not move. ``frame="fit"`` instead scales each garment to fill the square (the
same scale for its front and back). Colours follow the pattern's panel order
and are the same in both views.

Pictures are drawn at ``SUPERSAMPLE`` times the size and reduced, for smooth
edges; the same pattern always gives the same PNG bytes.
"""

from __future__ import annotations

import io
from dataclasses import dataclass

import numpy as np
from PIL import Image, ImageDraw

from aipparel.pattern.geometry import panel_outline
from aipparel.pattern.placement import to_world
from aipparel.pattern.render import panel_colour
from aipparel.pattern.spec import Pattern

__all__ = [
    "BODY_FRAME",
    "DEFAULT_SIZE",
    "GarmentImages",
    "garment_images",
    "project",
    "render_view",
]

#: (x_min, y_min, side) in cm: the fixed square around the mean body, from
#: below the feet to above the head, wide enough for sleeves held at 45 degrees
BODY_FRAME = (-100.0, -20.0, 200.0)
DEFAULT_SIZE = 256
SUPERSAMPLE = 2
BACKGROUND = (255, 255, 255)
OUTLINE = (60, 60, 60)
#: outline tolerance in cm: half a pixel at 256 px over 2 m
TOLERANCE = 0.4

_AXES = {
    "front": np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),
    "back": np.array([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),
}
_TOWARD_VIEWER = {"front": 1.0, "back": -1.0}


@dataclass(frozen=True)
class GarmentImages:
    """The two PNG files of one garment, as bytes."""

    front: bytes
    back: bytes


def _world_outlines(pattern: Pattern) -> list[tuple[str, np.ndarray]]:
    """(name, outline in world cm (N, 3)) of each panel, in panel order."""
    out = []
    for name in pattern.ordered_panel_names():
        panel = pattern.panels[name]
        world = to_world(panel, panel_outline(panel, TOLERANCE))
        if len(world) >= 3:
            out.append((name, world))
    return out


def project(
    pattern: Pattern, view: str, world: list[tuple[str, np.ndarray]] | None = None
) -> list[tuple[str, np.ndarray, float]]:
    """(panel name, projected outline (N, 2) in cm, depth toward the viewer) per
    panel, in painting order: farthest first. ``world``: the panels' world
    outlines when already computed."""
    if view not in _AXES:
        raise ValueError(f"view must be 'front' or 'back', got {view!r}")
    axes, sign = _AXES[view], _TOWARD_VIEWER[view]
    out = [
        (name, pts @ axes.T, float(pts[:, 2].mean()) * sign)
        for name, pts in (world if world is not None else _world_outlines(pattern))
    ]
    order = sorted(range(len(out)), key=lambda i: (out[i][2], i))  # stable for equal depths
    return [out[i] for i in order]


def _frame_of(outlines: list[np.ndarray], frame: str) -> tuple[float, float, float]:
    if frame == "body":
        return BODY_FRAME
    if frame != "fit":
        raise ValueError(f"frame must be 'body' or 'fit', got {frame!r}")
    pts = np.vstack(outlines) if outlines else np.zeros((1, 2))
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    side = float(max(hi - lo)) * 1.08 + 1e-6  # a small margin
    centre = (lo + hi) / 2
    return float(centre[0] - side / 2), float(centre[1] - side / 2), side


def _fit_frame(pattern: Pattern, world) -> tuple[float, float, float]:
    """One 'fit' frame for both views: the front and back outlines together."""
    outlines = [o for view in _AXES for _, o, _ in project(pattern, view, world)]
    return _frame_of(outlines, "fit")


def render_view(
    pattern: Pattern,
    view: str,
    size: int = DEFAULT_SIZE,
    frame: str | tuple[float, float, float] = "body",
    world: list[tuple[str, np.ndarray]] | None = None,
) -> Image.Image:
    """The ``front`` or ``back`` picture as an RGB ``size`` x ``size`` image.

    ``frame``: ``"body"`` (the fixed :data:`BODY_FRAME`), ``"fit"`` (this view's
    outlines fill the square) or an explicit ``(x_min, y_min, side)`` in cm.
    """
    if size < 8:
        raise ValueError(f"size must be at least 8 px, got {size}")
    panels = project(pattern, view, world)
    colours = {n: panel_colour(i) for i, n in enumerate(pattern.ordered_panel_names())}
    x0, y0, side = (
        frame if isinstance(frame, tuple) else _frame_of([o for _, o, _ in panels], frame)
    )
    big = size * SUPERSAMPLE
    scale = big / side
    img = Image.new("RGB", (big, big), BACKGROUND)
    draw = ImageDraw.Draw(img)
    line = max(1, SUPERSAMPLE)
    for name, outline, _ in panels:
        px = np.empty_like(outline)
        px[:, 0] = (outline[:, 0] - x0) * scale
        px[:, 1] = (y0 + side - outline[:, 1]) * scale  # image rows grow downward
        pts = [tuple(p) for p in px.tolist()]
        draw.polygon(pts, fill=colours[name])
        draw.line(pts + [pts[0]], fill=OUTLINE, width=line)
    return img.reduce(SUPERSAMPLE) if SUPERSAMPLE > 1 else img


def png_bytes(img: Image.Image) -> bytes:
    buf = io.BytesIO()
    img.save(buf, format="PNG", compress_level=6)
    return buf.getvalue()


def garment_images(
    pattern: Pattern, size: int = DEFAULT_SIZE, frame: str = "body"
) -> GarmentImages:
    """Front and back PNGs of ``pattern`` (see the module docstring)."""
    world = _world_outlines(pattern)
    fixed = _fit_frame(pattern, world) if frame == "fit" else frame
    return GarmentImages(
        front=png_bytes(render_view(pattern, "front", size, fixed, world)),
        back=png_bytes(render_view(pattern, "back", size, fixed, world)),
    )
