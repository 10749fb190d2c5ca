"""Front and back dataset pictures: size, determinism, projection, the fixed frame."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from aipparel.data.images import BODY_FRAME, garment_images, project, render_view
from aipparel.garments import build
from aipparel.pattern import from_spec
from aipparel.pattern.geometry import panel_outline
from aipparel.pattern.placement import to_world
from aipparel.pattern.render import panel_colour


def _pencil(length: float = 0.4, wb: str | None = None) -> dict:
    return {
        "meta": {"upper": None, "wb": wb, "bottom": "PencilSkirt"},
        "pencil-skirt": {"length": length},
    }


def _pixels(png: bytes) -> np.ndarray:
    img = Image.open(io.BytesIO(png))
    assert img.format == "PNG"
    return np.asarray(img.convert("RGB"))


def _hex(rgb) -> str:
    return "#" + "".join(f"{int(c):02x}" for c in rgb)


def _garment_rows(arr: np.ndarray) -> tuple[int, int]:
    rows = np.where((arr < 250).any(axis=(1, 2)))[0]
    return int(rows.min()), int(rows.max())


def _pixel_of(point_xy, size: int) -> tuple[int, int]:
    x0, y0, side = BODY_FRAME
    col = int((point_xy[0] - x0) / side * size)
    row = int((y0 + side - point_xy[1]) / side * size)
    return row, col


def test_square_png_of_the_requested_size_and_deterministic():
    pattern = build(_pencil())
    a = garment_images(pattern)
    b = garment_images(pattern)
    assert a == b  # same bytes every time
    front, back = _pixels(a.front), _pixels(a.back)
    assert front.shape == back.shape == (256, 256, 3)
    assert not np.array_equal(front, back)
    small = garment_images(pattern, size=96)
    assert _pixels(small.front).shape == (96, 96, 3)


def test_each_view_shows_the_panel_facing_it_in_its_own_colour():
    pattern = build(_pencil(wb="StraightWB"))
    order = pattern.ordered_panel_names()
    front, back = (_pixels(p) for p in garment_images(pattern).__dict__.values())
    for name, view, img in (("skirt_front", "front", front), ("skirt_back", "back", back)):
        panel = pattern.panels[name]
        centre = to_world(panel, [panel_outline(panel).mean(axis=0)])[0]
        x = centre[0] if view == "front" else -centre[0]  # the back view is mirrored
        row, col = _pixel_of((x, centre[1]), 256)
        assert _hex(img[row, col]) == panel_colour(order.index(name)), name
    # every panel gets its own colour
    assert len({panel_colour(i) for i in range(len(order))}) == len(order)


def test_body_frame_keeps_absolute_size():
    short, long = build(_pencil(0.3)), build(_pencil(0.9))
    heights = {}
    for key, pattern in (("short", short), ("long", long)):
        top, bottom = _garment_rows(_pixels(garment_images(pattern).front))
        outlines = [o for _, o, _ in project(pattern, "front")]
        extent_cm = np.ptp(np.vstack(outlines)[:, 1])
        assert bottom - top == pytest.approx(extent_cm * 256 / BODY_FRAME[2], abs=3)
        heights[key] = bottom - top
    assert heights["long"] > heights["short"] + 20
    # the waist sits at the same height in both pictures: the frame does not move
    assert (
        abs(
            _garment_rows(_pixels(garment_images(short).front))[0]
            - _garment_rows(_pixels(garment_images(long).front))[0]
        )
        <= 2
    )


def test_fit_frame_fills_the_square():
    pattern = build(_pencil(0.3))
    arr = np.asarray(render_view(pattern, "front", 128, "fit"))
    top, bottom = _garment_rows(arr)
    assert bottom - top > 0.85 * 128


def test_bad_arguments():
    pattern = build(_pencil())
    with pytest.raises(ValueError, match="view"):
        render_view(pattern, "side")
    with pytest.raises(ValueError, match="frame"):
        render_view(pattern, "front", 64, "zoom")
    with pytest.raises(ValueError, match="size"):
        render_view(pattern, "front", 4)


@pytest.mark.reference
def test_reference_garments_draw_every_facing_panel(reference_records):
    """Reference patterns of every kind (tops, pants, skirts): each view shows panels
    in their flat colours, and the two views together more than one panel."""
    seen = set()
    for rec in reference_records[:40]:
        pattern = from_spec(rec["specification"])
        imgs = garment_images(pattern)
        colours = {panel_colour(i) for i in range(len(pattern.panels))}
        shown = set()
        for png in (imgs.front, imgs.back):
            arr = _pixels(png)
            present = {_hex(c) for c in np.unique(arr.reshape(-1, 3), axis=0)} & colours
            assert present  # each view shows at least one panel in its flat colour
            shown |= present
        assert len(shown) >= min(2, len(colours))  # front and back show different panels
        meta = rec["design"]["meta"]
        seen.add((meta["upper"]["v"], meta["bottom"]["v"]))
    assert len(seen) > 8
