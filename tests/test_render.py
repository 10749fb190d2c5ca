"""Rendering: what is drawn where, in both formats, checked on pixels and geometry."""

from __future__ import annotations

import gzip
import json
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import shapely
from PIL import Image

from aipparel.demo import flared_skirt
from aipparel.pattern import Edge, Panel, Pattern, load_pattern
from aipparel.pattern.geometry import panel_area
from aipparel.pattern.render import FLAT_FILL, build_scene, flat_layout, render_file

REFERENCE = Path(__file__).resolve().parents[2] / "shared" / "reference"
RENDERED_IDS = [
    "rand_1VLFDHUAFL",
    "rand_XSWS11WPP4",
    "rand_TVSTGB5TW9",
    "rand_F44HYVFVO5",
    "rand_BTZOT59I3J",
    "rand_YEWCKY4V04",
]


def _square(name: str, size: float, translation, rotation=(0.0, 0.0, 0.0)) -> Panel:
    verts = ((0.0, 0.0), (size, 0.0), (size, size), (0.0, size))
    return Panel(
        name,
        verts,
        tuple(Edge(i, (i + 1) % 4) for i in range(4)),
        tuple(translation),
        tuple(rotation),
    )


@pytest.fixture(scope="module")
def rendered_patterns() -> dict[str, Pattern]:
    src = REFERENCE / "garmentcode" / "patterns.jsonl.gz"
    if not src.exists():
        pytest.skip(
            "../shared/reference not found: reference-data tests need the shared reference folder"
        )
    out = {}
    with gzip.open(src, "rt") as fh:
        for line in fh:
            rec = json.loads(line)
            if rec["id"] in RENDERED_IDS:
                out[rec["id"]] = load_pattern(rec["specification"])
    return out


def test_front_view_projects_the_placement():
    pattern = Pattern({"a": _square("a", 10.0, (5.0, 100.0, 20.0))})
    (shape,) = build_scene(pattern, "front").shapes
    lo, hi = shape.points.min(axis=0), shape.points.max(axis=0)
    assert np.allclose(lo, [5.0, 100.0]) and np.allclose(hi, [15.0, 110.0])
    (back,) = build_scene(pattern, "back").shapes  # seen from behind, x is mirrored
    assert np.allclose(back.points.min(axis=0), [-15.0, 100.0])


def test_front_view_draws_nearer_panels_last():
    near = _square("near", 10.0, (0.0, 0.0, 30.0))
    far = _square("far", 10.0, (0.0, 0.0, -30.0), (0.0, 180.0, 0.0))
    scene = build_scene(Pattern({"near": near, "far": far}), "front")
    xs = [s.points[:, 0].min() for s in scene.shapes]
    assert xs == pytest.approx([-10.0, 0.0])  # far (mirrored by its rotation) first, near last


def test_flat_keeps_true_shapes_and_separates_panels():
    pattern = flared_skirt()
    layout = flat_layout(pattern)
    for name, (q, _) in layout.items():
        assert np.allclose(q.T @ q, np.eye(2)), name  # rigid: lengths and areas unchanged
    scene = build_scene(pattern, "flat")
    polys = [shapely.Polygon(s.points) for s in scene.shapes]
    for poly, name in zip(polys, pattern.ordered_panel_names(), strict=True):
        assert poly.area == pytest.approx(panel_area(pattern.panels[name]), rel=2e-3)
    for i in range(len(polys)):
        for j in range(i + 1, len(polys)):
            assert polys[i].intersection(polys[j]).area < 0.5


def test_flat_puts_front_panels_left_of_back_panels():
    scene = build_scene(flared_skirt(), "flat")
    names = flared_skirt().ordered_panel_names()
    right_edge = {n: s.points[:, 0].max() for n, s in zip(names, scene.shapes, strict=True)}
    left_edge = {n: s.points[:, 0].min() for n, s in zip(names, scene.shapes, strict=True)}
    assert max(right_edge["skirt_front"], right_edge["wb_front"]) < min(
        left_edge["skirt_back"], left_edge["wb_back"]
    )


def test_png_has_the_pattern_and_a_scale_bar(tmp_path):
    path = render_file(flared_skirt(), tmp_path / "skirt.png", width=600)
    img = np.asarray(Image.open(path).convert("RGB")).astype(int)
    assert img.shape[1] == 600
    pink = np.array([int(FLAT_FILL[i : i + 2], 16) for i in (1, 3, 5)])
    share_pink = (np.abs(img - pink).sum(axis=2) < 12).mean()
    assert 0.15 < share_pink < 0.8
    bottom = img[-60:]  # the scale bar: a run of black pixels near the bottom
    assert (bottom.sum(axis=2) < 60).any(axis=0).sum() > 40


def test_svg_is_well_formed_with_one_polygon_per_panel_and_stitch_lines(tmp_path):
    pattern = flared_skirt()
    path = render_file(pattern, tmp_path / "skirt.svg", stitches=True, names=True)
    root = ET.parse(path).getroot()
    ns = "{http://www.w3.org/2000/svg}"
    assert len(root.findall(f"{ns}polygon")) == len(pattern.panels)
    assert len(root.findall(f"{ns}polyline")) == 2 * len(pattern.stitches)
    texts = [t.text for t in root.findall(f"{ns}text")]
    assert set(pattern.panels) <= set(texts)
    assert "20 cm" in texts or any(t.endswith(" cm") for t in texts)
    for k in range(len(pattern.stitches)):  # each stitch number beside both of its edges
        assert texts.count(str(k)) == 2


def test_stitched_edges_share_a_colour(tmp_path):
    pattern = flared_skirt()
    scene = build_scene(pattern, "flat", stitches=True)
    lines = [s for s in scene.shapes if not s.closed]
    colours = [s.stroke for s in lines]
    assert all(colours[2 * k] == colours[2 * k + 1] for k in range(len(pattern.stitches)))
    assert len(set(colours[::2])) == len(pattern.stitches)


def test_render_rejects_unknown_suffix(tmp_path):
    with pytest.raises(ValueError, match="use .svg or .png"):
        render_file(flared_skirt(), tmp_path / "x.jpg")


@pytest.mark.reference
@pytest.mark.parametrize("view", ["flat", "front", "back"])
def test_reference_patterns_render_in_every_view(rendered_patterns, tmp_path, view):
    for pid, pattern in rendered_patterns.items():
        path = render_file(
            pattern, tmp_path / f"{pid}_{view}.png", view=view, names=True, stitches=True, width=500
        )
        with Image.open(path) as img:
            assert img.format == "PNG" and img.width == 500 and img.height > 50


@pytest.mark.reference
def test_reference_flat_layouts_do_not_overlap(rendered_patterns):
    for pid, pattern in rendered_patterns.items():
        polys = [shapely.Polygon(s.points).buffer(0) for s in build_scene(pattern, "flat").shapes]
        total = sum(p.area for p in polys)
        overlap = sum(
            polys[i].intersection(polys[j]).area
            for i in range(len(polys))
            for j in range(i + 1, len(polys))
        )
        assert overlap < 0.002 * total, (pid, overlap, total)
