"""Dataset pictures: framing, the body behind, shading, the stored frame, determinism."""

from __future__ import annotations

import io
import random

import numpy as np
import pytest
from PIL import Image

from aipparel.data import images as im
from aipparel.data.images import (
    MARGIN,
    garment_frame,
    garment_images,
    mesh_surface,
    render,
    render_view,
    to_pixels,
    visible_panels,
)
from aipparel.garments import DesignSpace, GarmentError, build, sample
from aipparel.garments.body import BodyError, body_mesh
from aipparel.pattern import from_spec
from aipparel.pattern.geometry import panel_outline
from aipparel.pattern.placement import to_world

SIZE = 96


def _pencil(length: float = 0.4, wb: str | None = None) -> dict:
    return {
        "meta": {"upper": None, "wb": wb, "bottom": "PencilSkirt"},
        "pencil-skirt": {"length": length},
    }


def _pixels(png: bytes) -> np.ndarray:
    img = Image.open(io.BytesIO(png))
    assert img.format == "PNG"
    return np.asarray(img.convert("RGB")).astype(int)


def _ink(arr: np.ndarray) -> np.ndarray:
    """Pixels that are not the white background."""
    return (arr < 250).any(axis=2)


def _bbox(mask: np.ndarray) -> tuple[int, int, int, int]:
    rows, cols = np.where(mask)
    return int(rows.min()), int(rows.max()), int(cols.min()), int(cols.max())


def _family(design: dict) -> str:
    meta = design["meta"]
    style = design["collar"]["component"]["style"]
    if meta["upper"] is not None and style is not None:
        return style
    return f"{meta['upper']}+{meta['bottom']}"


@pytest.fixture(scope="module")
def families() -> dict[str, object]:
    """One built garment per family: each bottom alone, each top alone, dresses,
    jumpsuits, and every collar component (hood, turtleneck, lapel)."""
    wanted = {f"None+{b}" for b in ("SkirtCircle", "AsymmSkirtCircle", "GodetSkirt", "Pants")}
    wanted |= {f"None+{b}" for b in ("Skirt2", "SkirtManyPanels", "PencilSkirt", "SkirtLevels")}
    wanted |= {"Shirt+None", "FittedShirt+None", "FittedShirt+Skirt2", "Shirt+Pants"}
    wanted |= {"Hood2Panels", "Turtle", "SimpleLapel"}
    space, found = DesignSpace.default(), {}
    for seed in range(3000):
        design = sample(space, random.Random(seed))
        fam = _family(design)
        if fam in wanted and fam not in found:
            try:
                pattern = build(design)
            except GarmentError:
                continue
            part = {"Hood2Panels": "hood", "SimpleLapel": "collar_back"}.get(fam, "")
            if any(part in n for n in pattern.panels):  # the component was made
                found[fam] = pattern
            if len(found) == len(wanted):
                break
    assert len(found) >= len(wanted) - 1, sorted(wanted - set(found))
    return found


def test_square_png_of_the_requested_size_and_deterministic():
    pattern = build(_pencil())
    a, b = garment_images(pattern), garment_images(pattern)
    assert a == b  # the same bytes (and frame) every time
    front, back = _pixels(a.front), _pixels(a.back)
    assert front.shape == back.shape == (256, 256, 3)
    assert np.abs(front - back).sum(axis=2).astype(bool).mean() > 0.2  # front and back differ
    small = garment_images(pattern, size=SIZE)
    assert _pixels(small.front).shape == (SIZE, SIZE, 3)
    assert small.frame == a.frame  # the frame is in cm, not pixels


def test_every_family_fills_the_frame_and_nothing_is_cut_off(families):
    lo, hi = MARGIN * SIZE - 1.5, (1 - MARGIN) * SIZE + 0.5
    for fam, pattern in families.items():
        imgs = garment_images(pattern, SIZE, body=None)
        inked = []
        for png in (imgs.front, imgs.back):
            inked.append(_ink(_pixels(png)))
            r0, r1, c0, c1 = _bbox(inked[-1])
            assert lo <= r0 and r1 <= hi and lo <= c0 and c1 <= hi, (fam, r0, r1, c0, c1)
        # both views share the frame: together they span the square less its margins
        r0, r1, c0, c1 = _bbox(inked[0] | inked[1])
        assert max(r1 - r0, c1 - c0) + 1 >= (1 - 2 * MARGIN) * SIZE - 3, (fam, r0, r1, c0, c1)


def test_hoods_collars_and_sides_are_seen(families):
    """Panels edge-on to a straight front camera (hood sides, lapel backs) show area."""
    for fam, parts in (("Hood2Panels", "hood"), ("SimpleLapel", "collar_back")):
        if fam not in families:
            continue
        pattern = families[fam]
        names = [n for n in pattern.panels if parts in n]
        assert names, fam
        seen = {**visible_panels(pattern, "front", SIZE), **visible_panels(pattern, "back", SIZE)}
        for name in names:
            assert seen.get(name, 0) > 10, (fam, name, seen.get(name))


def test_the_body_is_behind_the_garment(families):
    pattern = families["None+PencilSkirt"]
    with_body = _pixels(garment_images(pattern, SIZE).front)
    alone = _pixels(garment_images(pattern, SIZE, body=None).front)
    changed = np.abs(with_body - alone).sum(axis=2) > 30
    assert changed.mean() > 0.15  # the body shows around and above the skirt
    grey = with_body[changed]
    assert (np.ptp(grey, axis=1) < 30).mean() > 0.9  # a neutral grey body
    # where the garment is drawn (a front panel's centre), the garment is in front
    panel = pattern.panels["skirt_front"]
    centre = to_world(panel, [panel_outline(panel).mean(axis=0)])
    frame = garment_frame(pattern)
    col, row = to_pixels(centre, "front", frame, SIZE)[0].astype(int)
    assert np.array_equal(with_body[row, col], alone[row, col])


def test_the_stored_frame_reproduces_the_projection():
    """The front-facing panel's projected outline, put through the stored frame,
    is exactly where the picture has ink."""
    pattern = build(_pencil(0.5))
    imgs = garment_images(pattern, SIZE, body=None)
    front = set(visible_panels(pattern, "front", SIZE, body=None))
    assert front == {"skirt_front"}
    panel = pattern.panels["skirt_front"]
    px = to_pixels(to_world(panel, panel_outline(panel)), "front", imgs.frame, SIZE)
    r0, r1, c0, c1 = _bbox(_ink(_pixels(imgs.front)))
    assert c0 == pytest.approx(px[:, 0].min(), abs=1.0)
    assert c1 + 1 == pytest.approx(px[:, 0].max(), abs=1.0)
    assert r0 == pytest.approx(px[:, 1].min(), abs=1.0)
    assert r1 + 1 == pytest.approx(px[:, 1].max(), abs=1.0)
    # a vertex: the waist's left corner lands on an inked pixel next to the edge
    corner = to_world(panel, [panel.vertices[0]])
    col, row = to_pixels(corner, "front", imgs.frame, SIZE)[0]
    near = _ink(_pixels(imgs.front))[int(row) - 1 : int(row) + 2, int(col) - 1 : int(col) + 2]
    assert near.any()
    x0, y0, side = imgs.frame
    assert side > 0 and side / SIZE < 1.0  # cm per pixel


def test_shading_separates_outside_inside_and_angles():
    # two triangles of one colour at different angles to the light: different shades
    tri = np.array([[0, 0, 0], [20, 0, 0], [0, 20, 0], [30, 0, 0], [50, 0, -12], [30, 20, 0]])
    surf = mesh_surface(tri, [[0, 1, 2], [3, 4, 5]], rgb=(200, 200, 200), group=1)
    m, light = im.camera("front")
    frame = (-10.0, -25.0, 70.0)
    pic = np.asarray(render([im._project(surf, m, light)], frame, 70)).astype(int)
    centres = np.array([tri[:3].mean(axis=0), tri[3:].mean(axis=0)])
    (ca, ra), (cb, rb) = to_pixels(centres, "front", frame, 70).astype(int)
    a, b = pic[ra, ca], pic[rb, cb]
    assert a.max() < 250 and b.max() < 250  # both drawn
    assert np.abs(a - b).sum() > 15
    # a panel seen from inside is drawn darker than from outside
    pattern = build(_pencil())
    surf = im.panel_surface(pattern)
    out_rgb, in_rgb = surf.outside.mean(axis=1), surf.inside.mean(axis=1)
    assert (in_rgb < out_rgb).all()
    inside = visible_panels(pattern, "front", SIZE, body=None, insides=True)
    assert "skirt_back" in inside  # seen through from the front, from inside
    assert "skirt_back" not in visible_panels(pattern, "front", SIZE, body=None)


def test_body_mesh_is_packaged_in_cm():
    mesh = body_mesh()
    assert mesh is body_mesh("mean_all")  # read once
    assert mesh.vertices.dtype == np.float32 and mesh.faces.dtype == np.int32
    assert mesh.vertices.shape[1] == 3 and mesh.faces.shape[1] == 3
    lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
    assert hi[1] == pytest.approx(172.0, abs=0.5) and lo[1] == pytest.approx(0.0, abs=0.5)
    assert mesh.faces.min() == 0 and mesh.faces.max() == len(mesh.vertices) - 1
    with pytest.raises(ValueError):
        mesh.vertices[0, 0] = 1.0  # read-only
    with pytest.raises(BodyError, match="not packaged"):
        body_mesh("nobody")


def test_fixed_body_frame_and_bad_arguments():
    pattern = build(_pencil())
    assert garment_images(pattern, SIZE, frame="body").frame == im.BODY_FRAME
    explicit = (-50.0, 0.0, 150.0)
    assert garment_images(pattern, SIZE, frame=explicit).frame == explicit
    with pytest.raises(ValueError, match="view"):
        render_view(pattern, "side")
    with pytest.raises(ValueError, match="frame"):
        render_view(pattern, "front", 64, "zoom")
    with pytest.raises(ValueError, match="size"):
        render_view(pattern, "front", 4)


@pytest.mark.reference
def test_reference_garments_are_framed_whole(reference_records):
    """GarmentCode's own patterns of every kind lie inside their frame's margins."""
    lo, hi = MARGIN * SIZE - 1.5, (1 - MARGIN) * SIZE + 0.5
    seen = set()
    for rec in reference_records[:40]:
        pattern = from_spec(rec["specification"])
        imgs = garment_images(pattern, SIZE, body=None)
        for png in (imgs.front, imgs.back):
            r0, r1, c0, c1 = _bbox(_ink(_pixels(png)))
            assert lo <= r0 and r1 <= hi and lo <= c0 and c1 <= hi, rec["id"]
        meta = rec["design"]["meta"]
        seen.add((meta["upper"]["v"], meta["bottom"]["v"]))
    assert len(seen) > 8
