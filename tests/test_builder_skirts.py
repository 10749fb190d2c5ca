"""Paneled, godet and tiered skirts against GarmentCode's own patterns, and their rules."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aipparel.evaluate import compare
from aipparel.garments import DesignSpace
from aipparel.garments.body import make_body
from aipparel.garments.builder import GarmentError, build
from aipparel.garments.builder.draft import line
from aipparel.garments.builder.godet import build_godet_skirt, cut_opening
from aipparel.garments.builder.skirt_levels import build_skirt_levels, stackable_skirt
from aipparel.garments.builder.skirt_paneled import build_skirt2, build_skirt_many_panels
from aipparel.pattern import from_spec, validate
from conftest import assert_same_labels

SPACE = DesignSpace.default()
FAMILY = ("Skirt2", "SkirtManyPanels", "GodetSkirt", "SkirtLevels")
#: reference designs with no upper garment, per bottom
COUNTS = {"Skirt2": 30, "SkirtManyPanels": 24, "GodetSkirt": 41, "SkirtLevels": 38}


def _design(bottom: str, wb: str | None = "StraightWB", **groups) -> dict:
    d = SPACE.defaults()
    d["meta"] = {"upper": None, "bottom": bottom, "wb": wb}
    for key, value in groups.items():
        d[key.replace("_", "-")].update(value)
    return d


@pytest.fixture(scope="module")
def family(reference_records):
    recs = [
        r
        for r in reference_records
        if r["design"]["meta"]["upper"]["v"] is None
        and r["design"]["meta"]["bottom"]["v"] in FAMILY
    ]
    counts = {b: sum(r["design"]["meta"]["bottom"]["v"] == b for r in recs) for b in FAMILY}
    assert counts == COUNTS
    return [(r, build(r["design"]), from_spec(r["specification"])) for r in recs]


# --------------------------------------------------------------------------- reference fidelity


def test_panels_edges_and_stitches_match_garmentcode(family):
    for rec, pred, gt in family:
        assert set(pred.panels) == set(gt.panels), rec["id"]
        for name, g in gt.panels.items():
            assert len(pred.panels[name].edges) == len(g.edges), (rec["id"], name)
        assert len(pred.stitches) == len(gt.stitches), rec["id"]
        assert {s.key() for s in pred.stitches} == {s.key() for s in gt.stitches}, rec["id"]
        assert pred.panel_order == gt.panel_order, rec["id"]


def test_geometry_and_labels_match_garmentcode(family):
    worst = {b: 0.0 for b in FAMILY}
    for rec, pred, gt in family:
        assert_same_labels(rec["id"], pred, gt)
        m = compare(pred, gt, "name")
        bottom = rec["design"]["meta"]["bottom"]["v"]
        worst[bottom] = max(worst[bottom], m.panel_l2)
        assert m.transl_l2 < 1e-9 and m.rot_l2 < 1e-9, rec["id"]
        assert m.stitch_acc == 1.0, rec["id"]
    # closed-form panels are exact; godet openings and tier hems inherit
    # GarmentCode's numerical fits (its optimiser's 1e-7 cm noise)
    assert worst["Skirt2"] < 1e-12 and worst["SkirtManyPanels"] < 1e-12
    assert worst["GodetSkirt"] < 1e-6 and worst["SkirtLevels"] < 1e-5


def test_built_patterns_validate(family):
    for rec, pred, _ in family:
        errors = [f for f in validate(pred) if f.severity == "error"]
        assert not errors, (rec["id"], errors)


# --------------------------------------------------------------------------- Skirt2


def test_skirt2_gathers_flare_and_side_openings():
    body = make_body()
    skirt = {"rise": 1.0, "ruffle": 1.5, "flare": 4, "length": 0.5, "bottom_cut": 0.6}
    part = build_skirt2(body, _design("Skirt2", skirt=skirt))
    front, back = part.drafts
    assert (front.name, back.name) == ("skirt_front", "skirt_back")
    top = part.interfaces["top"]
    waist_f = body["waist"] - body["waist_back_width"]
    assert top.lengths() == pytest.approx([1.5 * waist_f, 1.5 * body["waist_back_width"]])
    # the gathers project back onto the body's own front/back waist widths
    assert top.projecting_lengths() == pytest.approx([waist_f, body["waist_back_width"]])
    length = body["hips_line"] + 0.5 * body["_leg_length"]
    assert part.length == pytest.approx(length) and part.rise == 1.0
    hem = part.interfaces["bottom_f"].segs[0]
    assert hem.length() == pytest.approx(1.5 * waist_f + 8)
    # each side seam gets a vertex bottom_cut * length (cm, as GarmentCode reads it) up
    assert len(front.segs) == 6 and len(part.stitches) == 2
    low = [s for s in front.segs if s.length() < 1]
    assert [s.length() for s in low] == pytest.approx([0.3 * math.hypot(4, length) / length] * 2)
    # no openings for a non-positive product; the rise override replaces the design's
    short = {**skirt, "length": -0.2}
    flat = build_skirt2(body, _design("Skirt2", skirt=short), rise=0.5)
    assert len(flat.drafts[0].segs) == 4 and flat.rise == 0.5
    expected = max(5.0, 0.5 * body["hips_line"] - 0.2 * body["_leg_length"])
    assert flat.length == pytest.approx(expected)
    assert flat.drafts[0].translation[2] == 25 and flat.drafts[1].translation[2] == -20


def test_gathered_skirt2_needs_a_tight_waistband():
    gathered = {"ruffle": 1.3}
    with pytest.raises(GarmentError, match="^rejected: a gathered Skirt2 waist"):
        build(_design("Skirt2", wb=None, skirt=gathered))
    with pytest.raises(GarmentError, match="^rejected: a gathered Skirt2 waist"):
        build(_design("Skirt2", waistband={"waist": 1.2}, skirt=gathered))
    for bottom, group in (("GodetSkirt", "godet_skirt"), ("SkirtLevels", "levels_skirt")):
        with pytest.raises(GarmentError, match="^rejected: a gathered Skirt2 waist"):
            build(_design(bottom, wb=None, skirt=gathered, **{group: {"base": "Skirt2"}}))
    assert len(build(_design("Skirt2", wb=None, skirt={"ruffle": 1.0})).panels) == 2
    assert len(build(_design("Skirt2", skirt=gathered)).panels) == 4


# --------------------------------------------------------------------------- many panels


def test_many_panels_close_around_the_body():
    body = make_body()
    sub = {"n_panels": 6, "panel_curve": 0.0}
    flare = {"rise": 1.0, "length": 0.3, "suns": 0.5, "skirt-many-panels": sub}
    part = build_skirt_many_panels(body, _design("SkirtManyPanels", flare_skirt=flare))
    assert [d.name for d in part.drafts] == [f"skirt_panel_{i}" for i in range(6)]
    assert float(part.interfaces["top"].lengths().sum()) == pytest.approx(body["waist"])
    assert len(part.stitches) == 6 and all(len(d.segs) == 4 for d in part.drafts)
    # each copy is the previous one turned 60 degrees about the body axis
    angles = [d.rotation.as_euler("XYZ", degrees=True) for d in part.drafts]
    rel = part.drafts[1].rotation * part.drafts[0].rotation.inv()
    assert rel.magnitude() == pytest.approx(math.radians(60))
    assert abs(angles[0][1] + 90) < 20
    # all gores hang at the same height, at the same distance from the axis
    ys = [d.translation[1] for d in part.drafts]
    radii = [math.hypot(d.translation[0], d.translation[2]) for d in part.drafts]
    assert np.ptp(ys) < 1e-9 and np.ptp(radii) < 1e-9
    # the hems' ends meet: each gore's outer normal points away from the axis
    for d in part.drafts:
        centre = d.to_3d(np.mean([s.start for s in d.segs], axis=0))[0]
        assert float(d.normal() @ np.array([centre[0], 0.0, centre[2]])) > 0
    curved = build_skirt_many_panels(
        body,
        _design(
            "SkirtManyPanels",
            flare_skirt={**flare, "skirt-many-panels": {**sub, "panel_curve": 0.25}},
        ),
    )
    assert all(d.segs[-1].arc is not None or d.segs[0].arc is not None for d in curved.drafts)


# --------------------------------------------------------------------------- godets


def test_godet_inserts_and_openings():
    body = make_body()
    godet = {"base": "PencilSkirt", "insert_w": 20, "insert_depth": 30, "num_inserts": 6}
    godet["cuts_distance"] = 4
    d = _design("GodetSkirt", godet_skirt=godet, pencil_skirt={"back_slit": 0.5})
    part = build_godet_skirt(body, d)
    names = [dr.name for dr in part.drafts]
    assert names[:2] == ["skirt_front", "skirt_back"]
    assert sorted(names[2:]) == sorted(
        [f"ins_skirt_{side}_{k}" for side in ("front", "back") for k in range(3)]
    )
    inserts = part.drafts[2:]
    assert all(len(dr.segs) == 3 for dr in inserts)
    # the base's slits are dropped; each opening adds 2 edges and 1 hem piece
    pencil = build(_design("PencilSkirt", wb=None, pencil_skirt={"back_slit": 0.5}))
    assert len(part.drafts[1].segs) == len(pencil.panels["skirt_back"].edges) - 3 + 3 * 3
    # every opening side is sewn to an insert side of the same length
    side = math.hypot(10, 30)
    godet_seams = [s for s in part.stitches if s[0][0].name.startswith("ins_")]
    assert len(godet_seams) == 12
    for (_, a), (_, b) in (s[:2] for s in godet_seams):
        assert a.length() == pytest.approx(side) and b.length() == pytest.approx(side)
    # inserts sit 5 cm outside their panel, side by side
    front_ins = sorted((dr for dr in inserts if "front" in dr.name), key=lambda dr: dr.name)
    assert all(dr.translation[2] == 30 for dr in front_ins)
    xs = [dr.translation[0] for dr in front_ins]
    assert np.diff(xs) == pytest.approx([20, 20])
    base = stackable_skirt("PencilSkirt", body, d, slit=False)
    assert part.length == pytest.approx(base.length) and part.rise == base.rise == 1.0


def test_godet_opening_snaps_and_shifts_like_garmentcode():
    hem = line([0.0, 0.0], [100.0, 0.0])
    # the opening's start (0.5 cm in) snaps to the hem's start; the opening keeps its
    # width, so the rest of the hem starts 0.5 cm early
    new, sides = cut_opening(hem, 10.0, 3.0, 5.5, right=False)
    assert len(new) == 3 and new[0] is sides[0]
    assert sides[0].start is hem.start and sides[1].end == pytest.approx([10.0, 0.0])
    assert sides[0].end == pytest.approx([5.0, 3.0])  # left of +x: into the panel above
    new, sides = cut_opening(hem, 10.0, 3.0, 50.0, right=True)
    assert len(new) == 4 and sides[0].end == pytest.approx([50.0, -3.0])
    with pytest.raises(GarmentError, match="^rejected: a godet opening"):
        cut_opening(hem, 10.0, 3.0, 98.0, right=True)


def test_godet_cut_width_falls_back_to_one_cm():
    body = make_body()
    godet = {"base": "Skirt2", "insert_w": 10, "insert_depth": 10, "num_inserts": 12}
    godet["cuts_distance"] = 10
    d = _design("GodetSkirt", godet_skirt=godet, skirt={"ruffle": 1.0, "flare": 0})
    part = build_godet_skirt(body, d)
    front = part.drafts[0]
    # 6 openings: 1 cm wide, the hem's rest shared out as distances between them
    opening = [s for s in front.segs if s.length() == pytest.approx(math.hypot(5, 10))]
    assert len(opening) == 12
    chords = [
        np.hypot(*(b.end - a.start)) for a, b in zip(opening[::2], opening[1::2], strict=True)
    ]
    assert chords == pytest.approx([1.0] * 6)


# --------------------------------------------------------------------------- tiers


def test_levels_gather_onto_the_hem_above():
    body = make_body()
    levels = {"base": "PencilSkirt", "level": "Skirt2", "num_levels": 3, "level_ruffle": 1.4}
    levels |= {"length": 0.6, "rise": 1.0, "base_length_frac": 0.4}
    d = _design("SkirtLevels", levels_skirt=levels, skirt={"rise": 1.0, "flare": 0})
    part = build_skirt_levels(body, d)
    names = [dr.name for dr in part.drafts]
    assert names == ["skirt_front", "skirt_back"] + [
        f"skirt_{side}_{i}" for i in range(3) for side in ("front", "back")
    ]
    drafts = {dr.name: dr for dr in part.drafts}
    total = 0.6 * body["_leg_length"]
    tier_len = 0.6 * total / 3
    for i in range(3):
        assert drafts[f"skirt_front_{i}"].length() == pytest.approx(tier_len)
    # each tier's top is 1.4 times the hem above it (front and back alike)
    hem0 = [s for s in drafts["skirt_front"].segs if abs(s.start[1] - s.end[1]) < 1e-9]
    base_hem = min(hem0, key=lambda s: min(s.start[1], s.end[1]))
    top0 = max(drafts["skirt_front_0"].segs, key=lambda s: min(s.start[1], s.end[1]))
    assert top0.length() == pytest.approx(1.4 * base_hem.length())
    # GarmentCode's length(): the base's plus every tier's
    assert part.length == pytest.approx(drafts["skirt_front"].length() + 3 * tier_len)
    assert part.rise == 1.0
    # tiers hang below each other; tier seams: 2 per tier boundary, 2 side seams per tier
    ys = [drafts[f"skirt_front_{i}"].bbox3d()[1][1] for i in range(3)]
    assert ys[0] > ys[1] > ys[2]
    assert part.interfaces["top"].drafts[0].name == "skirt_front"


def test_levels_turn_with_a_tilted_pencil_hem():
    body = make_body()
    levels = {"base": "PencilSkirt", "level": "SkirtCircle", "num_levels": 2}
    d = _design("SkirtLevels", levels_skirt=levels, pencil_skirt={"low_angle": 10})
    part = build_skirt_levels(body, d)
    tiers = [dr for dr in part.drafts if dr.name[-1].isdigit()]
    for dr in tiers:
        assert dr.rotation.as_euler("XYZ", degrees=True)[2] == pytest.approx(-10)
    assert all(dr.rotation.magnitude() == 0 for dr in part.drafts[:2])
    p = build(d)
    assert p.panels["skirt_front_1"].rotation[2] == pytest.approx(-10)


def test_levels_of_circle_skirts_and_rejections():
    body = make_body()
    levels = {"base": "SkirtCircle", "level": "AsymmSkirtCircle", "num_levels": 2, "length": 0.4}
    flare = {"suns": 0.5, "cut": {"add": True, "place": 0.5, "width": 0.1, "depth": 0.3}}
    d = _design("SkirtLevels", "FittedWB", levels_skirt=levels, flare_skirt=flare)
    d["waistband"].update(width=0.5)
    part = build_skirt_levels(body, d, rise=1.0)
    # slits dropped everywhere; circle panels keep their 4 edges
    assert all(len(dr.segs) == 4 for dr in part.drafts)
    assert [dr.name for dr in part.drafts][2:] == [
        "skirt_front_0",
        "skirt_back_0",
        "skirt_front_1",
        "skirt_back_1",
    ]
    # a heavy flared base needs a fitted waistband (the levels' length decides)
    heavy = _design("SkirtLevels", None, levels_skirt={**levels, "length": 0.8}, flare_skirt=flare)
    with pytest.raises(GarmentError, match="^rejected: a heavy flared skirt"):
        build(heavy)
    with pytest.raises(GarmentError, match="^not implemented: stacking a Pants"):
        stackable_skirt("Pants", body, d)
