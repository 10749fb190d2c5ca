"""Drawings of a pattern: SVG and PNG, flat (as cut) or placed in 3D (front, back).

``flat`` lays the panels out the way GarmentCode's own drawings do: every panel
keeps its true 2D shape, turned in its plane to stand as it does on the body
and put where its placement puts it; front-facing panels on the left, the
back-facing ones on the right as seen from behind, panels that would overlap
pushed apart. ``front`` and ``back`` project the panels placed in 3D by their
rotation and translation (an orthographic view along -z or +z, nearer panels
drawn last). A scale bar in cm is always drawn.

One drawing is built as a :class:`Scene` (shapes in cm, y up) and written by
:func:`write_svg` or :func:`write_png`, so both formats show the same thing.
"""

from __future__ import annotations

import colorsys
import os
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import shapely
import shapely.affinity
import shapely.ops
from PIL import Image, ImageDraw, ImageFont

from aipparel.pattern.geometry import edge_polyline, panel_outline, panel_signed_area
from aipparel.pattern.placement import rotation_matrix, to_world
from aipparel.pattern.spec import Pattern

VIEWS = ("flat", "front", "back")
FLAT_FILL = "#e2afb9"  # GarmentCode's pink
OUTLINE = "#3c3c3c"
GAP = 6.0  # cm kept between panels pushed apart in the flat layout


@dataclass
class Shape:
    points: np.ndarray  # (N, 2) cm, y up
    fill: str | None
    stroke: str
    width: float  # stroke width in px at the output size
    closed: bool = True


@dataclass
class Label:
    at: tuple[float, float]
    text: str
    size: float  # px at the output size
    color: str = "#111111"
    box: bool = False


@dataclass
class Scene:
    shapes: list[Shape] = field(default_factory=list)
    labels: list[Label] = field(default_factory=list)

    def bounds(self) -> tuple[float, float, float, float]:
        pts = np.vstack([s.points for s in self.shapes]) if self.shapes else np.zeros((1, 2))
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


def stitch_colour(k: int) -> str:
    """Well-separated hues (golden-angle steps), dark enough to read on pink."""
    h = (k * 0.618033988749895) % 1.0
    r, g, b = colorsys.hls_to_rgb(h, 0.42, 0.85)
    return f"#{int(r * 255):02x}{int(g * 255):02x}{int(b * 255):02x}"


def panel_colour(k: int) -> str:
    h = (0.03 + k * 0.618033988749895) % 1.0
    r, g, b = colorsys.hls_to_rgb(h, 0.72, 0.55)
    return f"#{int(r * 255):02x}{int(g * 255):02x}{int(b * 255):02x}"


# --------------------------------------------------------------------------- layouts


_VIEW_AXES = {
    "front": np.array([[1.0, 0, 0], [0, 1.0, 0]]),
    "back": np.array([[-1.0, 0, 0], [0, 1.0, 0]]),
}


def _nearest_orthogonal(m: np.ndarray) -> np.ndarray:
    u, _, vt = np.linalg.svd(m)
    return u @ vt


def _loop_normal(pattern: Pattern, name: str) -> np.ndarray:
    """World direction of the panel's outer side (right-hand rule on its edge loop)."""
    panel = pattern.panels[name]
    sign = 1.0 if panel_signed_area(panel) >= 0 else -1.0
    return rotation_matrix(panel.rotation)[:, 2] * sign


def _facing(pattern: Pattern, name: str) -> str:
    """'front' or 'back': which half of the flat drawing the panel goes to."""
    normal = _loop_normal(pattern, name)
    if abs(normal[2]) > 0.3:
        return "front" if normal[2] > 0 else "back"
    panel = pattern.panels[name]
    centre = to_world(panel, [np.mean(np.asarray(panel.vertices, dtype=float), axis=0)])[0]
    return "front" if centre[2] >= 0 else "back"


def _in_plane_turn(pattern: Pattern, name: str, axes: np.ndarray) -> np.ndarray:
    """The 2x2 orthogonal map that shows the panel's true shape as the view sees it.

    Panels facing the viewer (or away) follow the view's projection, mirrored when
    seen from behind. Panels seen edge-on (a hood's side, a gusset) are shown as a
    side view would show them, upright and unmirrored.
    """
    rot = rotation_matrix(pattern.panels[name].rotation)
    normal = _loop_normal(pattern, name)
    if abs(normal[2]) >= 0.3:
        return _nearest_orthogonal(axes @ rot[:, :2])
    side = np.array([[0.0, 0.0, -1.0 if normal[0] >= 0 else 1.0], [0.0, 1.0, 0.0]])
    if abs(normal[1]) > abs(normal[0]):  # lying flat: seen from above
        side = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0 if normal[1] >= 0 else 1.0]])
    q = _nearest_orthogonal(side @ rot[:, :2])
    if np.linalg.det(q) < 0:
        q = q @ np.diag([-1.0, 1.0])
    return q


def flat_layout(pattern: Pattern, margin: float = 0.0) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """name -> (2x2 linear map, 2D offset) taking panel-local cm to drawing cm.

    ``margin`` (cm) widens every panel before overlaps are resolved, so that an
    outline drawn that far outside the panel (a seam allowance) stays clear of
    its neighbours."""
    placed: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    groups: dict[str, list[str]] = {"front": [], "back": []}
    for name in pattern.ordered_panel_names():
        groups[_facing(pattern, name)].append(name)
    shift = 0.0
    for view in ("front", "back"):
        names = groups[view]
        if not names:
            continue
        axes = _VIEW_AXES[view]
        polys: dict[str, shapely.Polygon] = {}
        maps: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        for name in names:
            panel = pattern.panels[name]
            q = _in_plane_turn(pattern, name, axes)
            outline = panel_outline(panel, tolerance=0.2)
            centre_local = outline.mean(axis=0)
            centre_view = axes @ to_world(panel, [centre_local])[0]
            offset = centre_view - q @ centre_local
            maps[name] = (q, offset)
            polys[name] = shapely.Polygon(outline @ q.T + offset).buffer(margin)
        _separate(names, polys, maps, pattern)
        lo = min(p.bounds[0] for p in polys.values())
        hi = max(p.bounds[2] for p in polys.values())
        for name in names:
            q, off = maps[name]
            placed[name] = (q, off + np.array([shift - lo, 0.0]))
        shift += hi - lo + 4 * GAP
    return placed


def _centre(poly) -> np.ndarray:
    """A polygon's centroid, or the middle of its bounds when it encloses no area
    (a degenerate outline, as an untrained model writes them)."""
    c = poly.centroid
    if not c.is_empty:
        return np.array(c.coords[0])
    if poly.is_empty:
        return np.zeros(2)
    x0, y0, x1, y1 = poly.bounds
    return np.array([(x0 + x1) / 2, (y0 + y1) / 2])


def _separate(names, polys, maps, pattern: Pattern) -> None:
    """Push overlapping panels apart, largest panels staying put, smaller ones moving
    away from the garment's centre (a collar goes up, a cuff out along its sleeve)."""
    order = sorted(names, key=lambda n: -polys[n].area)
    centre = np.mean([_centre(polys[n]) for n in names], axis=0)
    fixed: list[shapely.Polygon] = []
    for name in order:
        poly = polys[name]
        c = _centre(poly)
        direction = c - centre
        norm = np.linalg.norm(direction)
        direction = direction / norm if norm > 1e-6 else np.array([0.0, -1.0])
        moved = np.zeros(2)
        for _ in range(400):
            test = shapely.affinity.translate(poly, *moved) if moved.any() else poly
            shrunk = test.buffer(-0.3)
            if not any(shrunk.intersects(f) for f in fixed):
                break
            moved = moved + direction * 2.0
        if moved.any():
            moved = moved + direction * GAP / 2
            poly = shapely.affinity.translate(poly, *moved)
            q, off = maps[name]
            maps[name] = (q, off + moved)
        polys[name] = poly
        fixed.append(poly)


def _placed_outline(
    pattern: Pattern, name: str, view: str, tolerance: float
) -> tuple[np.ndarray, float]:
    """Projected outline of the placed panel and its depth toward the viewer."""
    panel = pattern.panels[name]
    world = to_world(panel, panel_outline(panel, tolerance))
    axes = _VIEW_AXES[view]
    depth = float(world[:, 2].mean()) * (1 if view == "front" else -1)
    return world @ axes.T, depth


# --------------------------------------------------------------------------- scene


FAR_CM = 1e6  # a panel placed further than this (10 km) from the body is not drawn


def _undrawable(panel) -> bool:
    """A panel no drawing can place: non-finite or absurd placement, no edges,
    or all its vertices at one point."""
    if not np.isfinite([*panel.translation, *panel.rotation]).all():
        return True
    if max(map(abs, panel.translation), default=0.0) > FAR_CM or not panel.edges:
        return True
    v = np.asarray(panel.vertices, dtype=float).reshape(-1, 2)
    return len(v) == 0 or not np.isfinite(v).all() or bool(np.ptp(v, axis=0).max() == 0.0)


def drawable(pattern: Pattern) -> Pattern:
    """``pattern`` without what no drawing can show: panels whose edges name
    vertices that do not exist, panels placed at a non-finite or absurd distance
    (beyond ``FAR_CM``), panels without edges or extent, and stitches naming
    missing panels or edges (a pattern loaded with ``check=False``; ``validate``
    reports each)."""
    from aipparel.pattern.validate import structural_errors

    errors = structural_errors(pattern)
    far = {n for n, p in pattern.panels.items() if _undrawable(p)}
    if not errors and not far:
        return pattern
    broken = {f.panel for f in errors if f.code == "index_out_of_range"} | far
    panels = {n: p for n, p in pattern.panels.items() if n not in broken}

    def ok(side) -> bool:
        panel = panels.get(side.panel)
        return panel is not None and 0 <= side.edge < len(panel.edges)

    stitches = tuple(st for st in pattern.stitches if ok(st.a) and ok(st.b))
    order = (
        None
        if pattern.panel_order is None
        else tuple(n for n in pattern.panel_order if n in panels)
    )
    return replace(pattern, panels=panels, stitches=stitches, panel_order=order)


def build_scene(
    pattern: Pattern,
    view: str = "flat",
    names: bool = False,
    stitches: bool = False,
    markings: bool = False,
    faults: list | None = None,
    width: int = 1200,
) -> Scene:
    """The drawing of ``pattern``. ``markings`` (flat view) adds what a pattern
    maker marks on a piece (:mod:`aipparel.pattern.markings`): grain lines,
    notches, edge numbers as ``validate`` reports them, piece names and cut
    counts, with labels sized for a drawing ``width`` pixels wide. ``faults``
    (validation findings) are drawn in red on the panels and edges they name,
    with their messages listed below the drawing."""
    if view not in VIEWS:
        raise ValueError(f"view must be one of {', '.join(VIEWS)}, got {view!r}")
    pattern = drawable(pattern)
    scene = Scene()
    order = pattern.ordered_panel_names()
    index = {n: i for i, n in enumerate(order)}
    transforms: dict[str, callable] = {}
    if view == "flat":
        layout = flat_layout(pattern)
        for name in order:
            q, off = layout[name]
            transforms[name] = lambda pts, q=q, off=off: np.asarray(pts, dtype=float) @ q.T + off
        draw_order = order
    else:
        axes = _VIEW_AXES[view]
        depths = {}
        for name in order:
            _, depths[name] = _placed_outline(pattern, name, view, 0.5)
            panel = pattern.panels[name]
            transforms[name] = lambda pts, panel=panel: to_world(panel, pts) @ axes.T
        draw_order = sorted(order, key=lambda n: depths[n])

    for name in draw_order:
        panel = pattern.panels[name]
        outline = transforms[name](panel_outline(panel, tolerance=0.02))
        fill = FLAT_FILL if view == "flat" else panel_colour(index[name])
        scene.shapes.append(Shape(outline, fill, OUTLINE, 1.0))

    if stitches:
        x0, y0, x1, y1 = scene.bounds()
        inset = 0.025 * max(x1 - x0, y1 - y0)  # labels sit just inside their panel
        polys = {n: _polygon(transforms[n](panel_outline(pattern.panels[n], 0.2))) for n in order}
        for k, st in enumerate(pattern.stitches):
            colour = stitch_colour(k)
            for side in (st.a, st.b):
                panel = pattern.panels[side.panel]
                line = transforms[side.panel](edge_polyline(panel, side.edge, tolerance=0.02))
                scene.shapes.append(Shape(line, None, colour, 3.0, closed=False))
                at = _label_spot(line, polys[side.panel], inset)
                scene.labels.append(Label(at, str(k), 11.0, colour, box=True))

    if markings and view == "flat":
        _add_markings(scene, pattern, width)
    if faults:
        _add_faults(scene, pattern, transforms, faults, width)

    if names and not (markings and view == "flat"):  # markings name the pieces already
        for name in draw_order:
            panel = pattern.panels[name]
            outline = transforms[name](panel_outline(panel, tolerance=0.2))
            at = tuple(float(c) for c in np.mean(outline, axis=0))
            poly = _polygon(outline)
            poly = None if poly is None else poly.buffer(0)
            if poly is not None and poly.geom_type == "MultiPolygon":
                poly = max(poly.geoms, key=lambda g: g.area)
            if poly is not None and not poly.is_empty and poly.area > 0:
                spot = shapely.ops.polylabel(poly, tolerance=0.5)
                at = (spot.x, spot.y)
            # else seen edge-on (e.g. a collar back in the front view): the mean point
            scene.labels.append(Label(at, name, 12.0))
    return scene


FAULT = "#d40000"
GRAIN = "#1a1a1a"


def _px_per_cm(scene: Scene, width: int) -> float:
    x0, y0, x1, y1 = scene.bounds()
    margin = max(16.0, width * 0.03)
    return (width - 2 * margin) / max(x1 - x0, 1e-3)


def _arrow_heads(line: np.ndarray, size: float) -> list[np.ndarray]:
    a, b = line
    d = b - a
    n = np.linalg.norm(d)
    if n == 0:
        return []
    d = d / n
    p = np.array([-d[1], d[0]])
    return [
        np.array([b - d * size + p * size * 0.45, b, b - d * size - p * size * 0.45]),
        np.array([a + d * size + p * size * 0.45, a, a + d * size - p * size * 0.45]),
    ]


def _add_markings(scene: Scene, pattern: Pattern, width: int) -> None:
    from aipparel.pattern.markings import pieces

    scale = _px_per_cm(scene, width)  # the pieces are laid out as this drawing's panels
    height = 10.0 / scale  # labels about 10 px tall
    for piece in pieces(pattern, label_height=height):
        g = piece.grain
        if np.ptp(g, axis=0).any():
            scene.shapes.append(Shape(g, None, GRAIN, 1.2, closed=False))
            for head in _arrow_heads(g, min(2.5, 0.2 * np.linalg.norm(g[1] - g[0]))):
                scene.shapes.append(Shape(head, None, GRAIN, 1.2, closed=False))
        for notch in piece.notches:
            scene.shapes.append(Shape(notch.segment(), None, "#000000", 2.0, closed=False))
        for lab in piece.labels:
            size = {"name": 12.0, "count": 10.0, "edge": 8.5}.get(lab.kind, 10.0)
            colour = "#555555" if lab.kind == "edge" else "#111111"
            scene.labels.append(Label(lab.at, lab.text, size, colour))


def _add_faults(scene: Scene, pattern: Pattern, transforms, faults, width: int) -> None:
    """Red edges and outlines where findings point, and their messages below."""
    errors = [f for f in faults if getattr(f, "severity", "error") == "error"] or list(faults)
    for f in errors:
        name, edge = getattr(f, "panel", None), getattr(f, "edge", None)
        if name not in pattern.panels or name not in transforms:
            continue
        panel = pattern.panels[name]
        try:
            if edge is not None and 0 <= edge < len(panel.edges):
                line = transforms[name](edge_polyline(panel, edge, tolerance=0.05))
                scene.shapes.append(Shape(line, None, FAULT, 4.0, closed=False))
                mid, _ = _polyline_midpoint(line)
                scene.labels.append(
                    Label((float(mid[0]), float(mid[1])), f.code, 10.0, FAULT, box=True)
                )
            else:
                outline = transforms[name](panel_outline(panel, tolerance=0.1))
                scene.shapes.append(Shape(outline, None, FAULT, 3.0))
        except (ValueError, IndexError):  # a fault too broken to draw is still listed
            continue
    x0, y0, x1, y1 = scene.bounds()
    scale = _px_per_cm(scene, width)
    step = 16.0 / scale
    for k, f in enumerate(errors[:12]):
        text = str(f) if len(str(f)) <= 110 else str(f)[:107] + "..."
        at = (x0 + 0.5 * (x1 - x0), y0 - (k + 1.5) * step)
        scene.labels.append(Label(at, text, 11.0, FAULT))
        scene.shapes.append(Shape(np.array([at, at]), None, "#ffffff", 0.0, closed=False))
    if len(errors) > 12:
        at = (x0 + 0.5 * (x1 - x0), y0 - 13.5 * step)
        scene.labels.append(Label(at, f"... and {len(errors) - 12} more", 11.0, FAULT))
        scene.shapes.append(Shape(np.array([at, at]), None, "#ffffff", 0.0, closed=False))


def _polygon(points: np.ndarray) -> shapely.Polygon | None:
    """The outline as a polygon, or None where it is none (too few or non-finite points)."""
    points = np.asarray(points, dtype=float)
    if len(points) < 3 or not np.isfinite(points).all():
        return None
    try:
        return shapely.Polygon(points)
    except (shapely.errors.GEOSException, ValueError):
        return None


def _label_spot(
    line: np.ndarray, poly: shapely.Polygon | None, inset: float
) -> tuple[float, float]:
    """A point beside the edge's middle, on the inner side of its panel."""
    mid, tangent = _polyline_midpoint(line)
    n = np.array([-tangent[1], tangent[0]])
    norm = np.linalg.norm(n)
    if norm == 0 or poly is None or not np.isfinite(n).all():
        return float(mid[0]), float(mid[1])
    n = n / norm * inset
    for cand in (mid + n, mid - n):
        if poly.is_valid and poly.contains(shapely.Point(cand)):
            return float(cand[0]), float(cand[1])
    return float(mid[0]), float(mid[1])


def _polyline_midpoint(line: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The point halfway along a polyline and the direction there."""
    seg = np.hypot(*np.diff(line, axis=0).T)
    total = seg.sum()
    if total == 0:
        return line[0], np.zeros(2)
    cum = np.cumsum(seg)
    k = min(int(np.searchsorted(cum, total / 2)), len(seg) - 1)
    t = (total / 2 - (cum[k] - seg[k])) / seg[k] if seg[k] > 0 else 0.0
    return line[k] + t * (line[k + 1] - line[k]), line[k + 1] - line[k]


def _scale_bar_length(extent: float) -> float:
    for cm in (1, 2, 5, 10, 20, 50, 100, 200, 500, 1000):
        if cm >= extent / 8:
            return float(cm)
    return 1000.0


# --------------------------------------------------------------------------- writers


@dataclass
class _Canvas:
    scale: float  # px per cm
    x0: float
    y1: float
    margin: float
    width: int
    height: int
    bar_cm: float

    def px(self, pts: np.ndarray) -> np.ndarray:
        pts = np.asarray(pts, dtype=float)
        return np.stack(
            [
                self.margin + (pts[:, 0] - self.x0) * self.scale,
                self.margin + (self.y1 - pts[:, 1]) * self.scale,
            ],
            axis=1,
        )


def _canvas(scene: Scene, width: int) -> _Canvas:
    x0, y0, x1, y1 = scene.bounds()
    w, h = max(x1 - x0, 1e-3), max(y1 - y0, 1e-3)
    margin = max(16.0, width * 0.03)
    scale = (width - 2 * margin) / w
    bar_space = 44.0
    height = int(round(h * scale + 2 * margin + bar_space))
    if height > 4 * width:  # very tall drawings: fit the height instead
        scale = (4 * width - 2 * margin - bar_space) / h
        height = 4 * width
    return _Canvas(scale, x0, y1, margin, width, height, _scale_bar_length(max(w, h)))


def _scale_bar(c: _Canvas) -> tuple[np.ndarray, tuple[float, float], str]:
    y = c.height - c.margin * 0.5 - 18
    x = c.margin
    length = c.bar_cm * c.scale
    return np.array([[x, y], [x + length, y]]), (x + length + 8, y), f"{c.bar_cm:g} cm"


def write_svg(scene: Scene, path: str | os.PathLike, width: int = 1200) -> Path:
    c = _canvas(scene, width)
    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{c.width}" height="{c.height}" '
        f'viewBox="0 0 {c.width} {c.height}">',
        f'<rect width="{c.width}" height="{c.height}" fill="white"/>',
    ]
    for s in scene.shapes:
        pts = " ".join(f"{x:.2f},{y:.2f}" for x, y in c.px(s.points))
        tag = "polygon" if s.closed else "polyline"
        fill = s.fill or "none"
        out.append(
            f'<{tag} points="{pts}" fill="{fill}" stroke="{s.stroke}" stroke-width="{s.width:g}" '
            'stroke-linejoin="round" stroke-linecap="round"/>'
        )
    for lab in scene.labels:
        ((x, y),) = c.px(np.array([lab.at]))
        text = lab.text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
        if lab.box:
            w = 0.62 * lab.size * len(text) + 6
            out.append(
                f'<rect x="{x - w / 2:.1f}" y="{y - lab.size * 0.7:.1f}" width="{w:.1f}" height="{lab.size * 1.4:.1f}" '
                f'rx="3" fill="white" stroke="{lab.color}"/>'
            )
        out.append(
            f'<text x="{x:.1f}" y="{y:.1f}" font-family="sans-serif" font-size="{lab.size:g}" fill="{lab.color}" '
            f'text-anchor="middle" dominant-baseline="central">{text}</text>'
        )
    bar, (tx, ty), text = _scale_bar(c)
    out.append(
        f'<line x1="{bar[0, 0]:.1f}" y1="{bar[0, 1]:.1f}" x2="{bar[1, 0]:.1f}" y2="{bar[1, 1]:.1f}" stroke="black" stroke-width="3"/>'
    )
    for x in bar[:, 0]:
        out.append(
            f'<line x1="{x:.1f}" y1="{bar[0, 1] - 6:.1f}" x2="{x:.1f}" y2="{bar[0, 1] + 6:.1f}" stroke="black" stroke-width="2"/>'
        )
    out.append(
        f'<text x="{tx:.1f}" y="{ty:.1f}" font-family="sans-serif" font-size="14" dominant-baseline="central">{text}</text>'
    )
    out.append("</svg>")
    return _atomic_write(path, ("\n".join(out) + "\n").encode("utf-8"))


def _font(size: float) -> ImageFont.ImageFont:
    try:
        return ImageFont.load_default(size=size)
    except (TypeError, OSError):  # Pillow without FreeType
        return ImageFont.load_default()


def write_png(scene: Scene, path: str | os.PathLike, width: int = 1200) -> Path:
    return _atomic_write(path, _png_bytes(scene_image(scene, width)))


def scene_image(scene: Scene, width: int = 1200) -> Image.Image:
    """The scene drawn as an RGB image ``width`` pixels wide."""
    ss = 2  # supersampling for anti-aliased edges
    c = _canvas(scene, width)
    img = Image.new("RGB", (c.width * ss, c.height * ss), "white")
    draw = ImageDraw.Draw(img)
    for s in scene.shapes:
        pts = [tuple(p) for p in c.px(s.points) * ss]
        if len(pts) < 2:
            continue
        w = max(1, int(round(s.width * ss)))
        if s.closed:
            if s.fill:
                draw.polygon(pts, fill=s.fill)
            draw.line(pts + [pts[0]], fill=s.stroke, width=w, joint="curve")
        else:
            draw.line(pts, fill=s.stroke, width=w, joint="curve")
    for lab in scene.labels:
        ((x, y),) = c.px(np.array([lab.at])) * ss
        font = _font(lab.size * ss)
        box = draw.textbbox((x, y), lab.text, font=font, anchor="mm")
        if lab.box:
            pad = 3 * ss
            draw.rounded_rectangle(
                (box[0] - pad, box[1] - pad, box[2] + pad, box[3] + pad),
                radius=3 * ss,
                fill="white",
                outline=lab.color,
                width=ss,
            )
        draw.text((x, y), lab.text, fill=lab.color, font=font, anchor="mm")
    bar, (tx, ty), text = _scale_bar(c)
    bar = bar * ss
    draw.line([tuple(bar[0]), tuple(bar[1])], fill="black", width=3 * ss)
    for x in bar[:, 0]:
        draw.line([(x, bar[0, 1] - 6 * ss), (x, bar[0, 1] + 6 * ss)], fill="black", width=2 * ss)
    draw.text((tx * ss, ty * ss), text, fill="black", font=_font(14 * ss), anchor="lm")
    return img.resize((c.width, c.height), Image.Resampling.LANCZOS)


def contact_sheet(
    rows: list[tuple[str, list]],
    path: str | os.PathLike | None = None,
    cell: int = 320,
    headers: tuple[str, ...] = (),
) -> Image.Image:
    """A grid of flat renders: one row per ``(label, patterns)``, one cell per
    pattern (``None`` or a pattern that cannot be drawn leaves a crossed cell);
    the label is written above the row, ``headers`` above the columns. Written
    to ``path`` (PNG) when given."""
    cols = max((len(p) for _, p in rows), default=1)
    label_h, head_h = 22, (22 if headers else 0)
    sheet = Image.new("RGB", (cols * cell, head_h + len(rows) * (cell + label_h)), "white")
    draw = ImageDraw.Draw(sheet)
    font = _font(14)
    for j, h in enumerate(headers[:cols]):
        draw.text((j * cell + cell / 2, head_h / 2), h, fill="black", font=font, anchor="mm")
    for i, (label, patterns) in enumerate(rows):
        top = head_h + i * (cell + label_h)
        draw.text((6, top + label_h / 2), label[:120], fill="black", font=font, anchor="lm")
        for j, pattern in enumerate(patterns):
            x, y = j * cell, top + label_h
            img = None
            if pattern is not None and pattern.panels:
                try:
                    img = scene_image(build_scene(pattern, "flat"), cell)
                except Exception:  # noqa: BLE001 - a broken prediction is drawn as a cross
                    img = None
            if img is None:
                draw.line([(x + 20, y + 20), (x + cell - 20, y + cell - 20)], fill="#c33", width=3)
                draw.line([(x + cell - 20, y + 20), (x + 20, y + cell - 20)], fill="#c33", width=3)
                continue
            img.thumbnail((cell - 8, cell - 8), Image.Resampling.LANCZOS)
            sheet.paste(img, (x + (cell - img.width) // 2, y + (cell - img.height) // 2))
            draw.rectangle((x, y, x + cell - 1, y + cell - 1), outline="#ccc")
    if path is not None:
        _atomic_write(path, _png_bytes(sheet))
    return sheet


def _png_bytes(img: Image.Image) -> bytes:
    import io

    b = io.BytesIO()
    img.save(b, format="PNG", optimize=True)
    return b.getvalue()


def _atomic_write(path: str | os.PathLike, data: bytes) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    tmp.write_bytes(data)
    os.replace(tmp, path)
    return path


def render_file(
    pattern: Pattern,
    path: str | os.PathLike,
    view: str = "flat",
    names: bool = False,
    stitches: bool = False,
    width: int = 1200,
    markings: bool = False,
    faults: list | None = None,
) -> Path:
    """Render to ``path``; the format follows the suffix (.svg or .png)."""
    suffix = Path(path).suffix.lower()
    if suffix not in (".svg", ".png"):
        raise ValueError(f"{path}: unknown output format {suffix!r}; use .svg or .png")
    scene = build_scene(pattern, view, names, stitches, markings, faults, width)
    return write_svg(scene, path, width) if suffix == ".svg" else write_png(scene, path, width)
