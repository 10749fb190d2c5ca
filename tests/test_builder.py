"""The garment builder against GarmentCode's own patterns (skipped without them)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from aipparel.evaluate import compare
from aipparel.garments import DesignSpace, sample_many
from aipparel.garments.body import MEAN_ALL, BodyError, load_body, make_body
from aipparel.garments.builder import BANDS, GarmentError, build
from aipparel.pattern import from_spec, load_pattern, validate
from aipparel.pattern.geometry import panel_edge_length
from aipparel.pattern.render import render_file
from conftest import assert_same_labels

SPACE = DesignSpace.default()
#: the bottoms this file checks (the others have their own test files)
SKIRTS = ("SkirtCircle", "AsymmSkirtCircle", "PencilSkirt")


def _in_scope(design: dict) -> bool:
    meta = design["meta"]
    return (
        meta["upper"]["v"] is None
        and meta["bottom"]["v"] in SKIRTS
        and meta["wb"]["v"] in (*BANDS, None)
    )


@pytest.fixture(scope="module")
def in_scope(reference_records):
    recs = [r for r in reference_records if _in_scope(r["design"])]
    assert len(recs) == 131  # 23 SkirtCircle + 28 AsymmSkirtCircle + 80 PencilSkirt
    return [(r, build(r["design"]), from_spec(r["specification"])) for r in recs]


def _design(bottom="SkirtCircle", wb="StraightWB", **groups) -> dict:
    d = SPACE.defaults()
    d["meta"] = {"upper": None, "bottom": bottom, "wb": wb}
    for key, value in groups.items():
        d[key.replace("_", "-")].update(value)
    return d


# --------------------------------------------------------------------------- body


def test_mean_body_matches_reference(reference_dir):
    ref = yaml.safe_load((reference_dir / "garmentcode" / "mean_all.yaml").read_text())["body"]
    assert dict(MEAN_ALL) == ref
    body = load_body(reference_dir / "garmentcode" / "mean_all.yaml")
    assert body == make_body()
    path = reference_dir / "garmentcode" / "mean_all.yaml"
    assert build(_design(), path).same_as(build(_design()))
    assert body["_waist_level"] == pytest.approx(171.99 - 26.3262 - 36.8913)
    assert body["_leg_length"] == pytest.approx(body["_waist_level"] - 23.4837)


def test_body_errors(tmp_path: Path):
    partial = dict(MEAN_ALL)
    del partial["waist"]
    with pytest.raises(BodyError, match="missing measurements waist"):
        make_body(partial)
    with pytest.raises(BodyError, match="body.hips: expected a number"):
        make_body({**MEAN_ALL, "hips": "wide"})
    bad = tmp_path / "b.yaml"
    bad.write_text("body: [1, 2\n")
    with pytest.raises(BodyError, match="cannot read body file"):
        load_body(bad)
    with pytest.raises(GarmentError, match="^invalid body: body.waist: must be positive"):
        build(_design(), {**MEAN_ALL, "waist": -1})
    # GarmentCode's file layout is read as well
    assert make_body({"body": dict(MEAN_ALL)}) == make_body()


# --------------------------------------------------------------------------- reference fidelity


def test_panel_names_edges_and_stitches_match(in_scope):
    names = edges = stitches = 0
    for _, pred, gt in in_scope:
        if set(pred.panels) != set(gt.panels):
            continue
        names += 1
        edges += all(len(pred.panels[n].edges) == len(gt.panels[n].edges) for n in gt.panels)
        stitches += {s.key() for s in pred.stitches} == {s.key() for s in gt.stitches} and len(
            pred.stitches
        ) == len(gt.stitches)
    # reached: every in-scope reference design, exactly
    assert names == edges == stitches == len(in_scope)


def test_labels_and_geometry_match(in_scope):
    for rec, pred, gt in in_scope:
        assert pred.panel_order == gt.panel_order, rec["id"]
        assert_same_labels(rec["id"], pred, gt)
        m = compare(pred, gt, "name")
        # slits and curved side seams come from numerical fits on both sides:
        # close (worst 0.0002 cm circle, 0.001 cm pencil), not bit-exact
        assert m.panel_l2 < 5e-3, rec["id"]
        assert m.transl_l2 < 1e-6 and m.rot_l2 < 1e-9, rec["id"]
        assert m.stitch_acc == 1.0


def test_built_patterns_validate(in_scope):
    for rec, pred, _ in in_scope:
        errors = [f for f in validate(pred) if f.severity == "error"]
        assert not errors, (rec["id"], errors)


def test_other_reference_designs_build_or_name_their_reason(reference_records):
    """Families this file does not check either build or say in one line why not."""
    out = [r for r in reference_records if not _in_scope(r["design"])]
    assert len(out) == 1369
    for rec in out[::10]:
        try:
            build(rec["design"])
        except GarmentError as err:
            assert err.reason.split(":")[0] in ("not implemented", "rejected"), err.reason
            assert "\n" not in err.reason


# --------------------------------------------------------------------------- rules and rejections


def test_reasons_are_named():
    with pytest.raises(GarmentError, match="^not implemented: pencil-skirt.style_side_cut"):
        build({"meta.bottom": "PencilSkirt", "pencil-skirt.style_side_cut": "Sun"})
    with pytest.raises(GarmentError, match="^rejected: no upper garment and no bottom"):
        build({"meta.wb": "StraightWB"})
    heavy = _design(wb=None, flare_skirt={"suns": 1.5})
    with pytest.raises(GarmentError, match="^rejected: a heavy flared skirt"):
        build(heavy)
    with pytest.raises(GarmentError, match=r"^invalid design: flare-skirt.suns: 3.0 is outside"):
        build({"meta.bottom": "SkirtCircle", "flare-skirt.suns": 3.0})
    # long skirt + wide band on a body whose waist is just below its neck
    tall = _design(waistband={"width": 1.0}, flare_skirt={"length": 0.95, "suns": 0.5})
    with pytest.raises(GarmentError, match="^rejected: total length .* below the floor"):
        build(tall, {**MEAN_ALL, "waist_line": 1.0})
    assert len(build(tall)) == 4
    # a fitted, wide enough band holds the same heavy skirt
    assert len(build(_design(wb="FittedWB", waistband={"width": 0.5}, flare_skirt={"suns": 1.5})))


def test_circle_skirt_rules():
    body = make_body()
    p = build(_design(wb=None, flare_skirt={"rise": 1.0, "suns": 0.75, "length": 0.2}))
    assert sorted(p.panels) == ["skirt_back", "skirt_front"]
    front, back = p.panels["skirt_front"], p.panels["skirt_back"]
    # the waist arcs carry lower_interface and add up to the body's waist
    waist = sum(
        panel_edge_length(q, i)
        for q in (front, back)
        for i, e in enumerate(q.edges)
        if e.label == "lower_interface"
    )
    assert waist == pytest.approx(body["waist"], rel=1e-9)
    # side seams are the skirt length: hips_line + 0.2 * leg length
    length = body["hips_line"] + 0.2 * body["_leg_length"]
    sides = [panel_edge_length(front, s.a.edge) for s in p.stitches]
    assert sides == pytest.approx([length, length])
    # front counter-clockwise at z > 0, back clockwise at z < 0; top at the waist level
    assert front.translation[2] == 15 and back.translation[2] == -15
    assert front.translation[1] == pytest.approx(body["_waist_level"])


def test_slit_adds_three_edges_to_the_chosen_panel():
    cut = {"add": True, "place": 0.5, "width": 0.1, "depth": 0.3}
    p = build(_design(flare_skirt={"cut": cut}))
    assert len(p.panels["skirt_front"].edges) == 7 and len(p.panels["skirt_back"].edges) == 4
    p = build(_design(flare_skirt={"cut": {**cut, "place": -0.5}}))
    assert len(p.panels["skirt_front"].edges) == 4 and len(p.panels["skirt_back"].edges) == 7


def test_pencil_skirt_darts_and_slits():
    pencil = {"rise": 1.0, "length": 0.5, "flare": 1.0, "front_slit": 0.0, "back_slit": 0.0}
    pencil |= {"left_slit": 0.0, "right_slit": 0.0}
    p = build(_design("PencilSkirt", wb=None, pencil_skirt=pencil))
    # back: 6 outline edges + 4 darts x 3; the front's waist excess goes into its side seams
    assert len(p.panels["skirt_back"].edges) == 18 and len(p.panels["skirt_front"].edges) == 6
    darts = [s for s in p.stitches if s.a.panel == s.b.panel]
    assert len(darts) == 4 and len(p.stitches) == 8
    p = build(_design("PencilSkirt", pencil_skirt={**pencil, "back_slit": 0.3, "left_slit": 0.5}))
    assert len(p.panels["skirt_back"].edges) == 22 and len(p.panels["skirt_front"].edges) == 7
    # the band's back edge is split to meet the 5 waist pieces between the darts
    assert len(p.panels["wb_back"].edges) == 8 and len(p.panels["wb_front"].edges) == 4
    waist = [s for s in p.stitches if {s.a.panel, s.b.panel} == {"wb_back", "skirt_back"}]
    assert len(waist) == 5


def test_custom_body_scales_the_skirt():
    big = {k: v * 1.1 for k, v in MEAN_ALL.items()}
    a, b = build(_design()), build(_design(), big)
    wa = a.panels["wb_front"].vertices[1][0]
    wb = b.panels["wb_front"].vertices[1][0]
    assert wb == pytest.approx(wa * 1.1, rel=1e-9)


def test_random_designs_build_or_raise_named():
    outcomes = {"built": 0, "rejected": 0}
    for i, d in enumerate(sample_many(SPACE, 150, seed=3)):
        d["meta"] = {"upper": None, "bottom": SKIRTS[i % 3], "wb": (*BANDS, None)[i % 4 % 3]}
        try:
            p = build(d)
        except GarmentError as err:
            assert err.reason.startswith("rejected: "), err.reason
            outcomes["rejected"] += 1
            continue
        outcomes["built"] += 1
        assert not [f for f in validate(p, warnings=False) if f.severity == "error"]
        assert all(math.isfinite(c) for q in p for v in q.vertices for c in v)
    assert outcomes["built"] > 30 and outcomes["rejected"] > 30


def test_built_pattern_round_trips_through_json(tmp_path: Path):
    for bottom in SKIRTS:
        p = build(_design(bottom, wb="FittedWB", waistband={"width": 0.5}))
        again = load_pattern(p.save(tmp_path / f"{bottom}.json"))
        assert again.same_as(p, tol=1e-12), bottom


def test_built_skirt_renders(tmp_path: Path):
    p = build(_design(flare_skirt={"cut": {"add": True, "place": -0.3}}))
    out = render_file(p, tmp_path / "skirt.png", names=True, stitches=True)
    assert out.stat().st_size > 1000


def test_read_parameters_are_those_that_draw_the_pattern(reference_records):
    """A numeric parameter the builder does not read, set to the other end of its
    range, leaves GarmentCode's designs' patterns exactly as they were; known
    cases read what they should."""
    from aipparel.garments import read_parameters

    numeric = [p for p in SPACE if p.numeric]
    checked = 0
    seen_pants = seen_sleeveless = False
    for rec in reference_records[:40]:
        design = SPACE.to_values(rec["design"], complete=True)
        try:
            base = build(design)
        except GarmentError:
            continue
        read = read_parameters(design)
        meta = design["meta"]
        assert {"meta.upper", "meta.wb", "meta.bottom"} <= read
        if meta["bottom"] == "Pants":
            seen_pants = True
            assert "pants.length" in read and "skirt.length" not in read
        if meta["upper"] is not None and design["sleeve"]["sleeveless"]:
            if not design["left"]["enable_asym"]:
                seen_sleeveless = True
                assert "sleeve.length" not in read
                # a tee's length is its own; a fitted bodice ends at the waist
                assert ("shirt.length" in read) == (meta["upper"] == "Shirt")
        if checked >= 150:
            continue
        flat = SPACE.to_flat(design, complete=True)
        for p in numeric:
            if p.path in read:
                continue
            lo, hi = p.range
            other = dict(flat)
            v = hi if flat[p.path] < (lo + hi) / 2 else lo
            other[p.path] = int(v) if p.type == "int" else float(v)
            try:
                again = build(SPACE.nest(other))
            except GarmentError:
                continue
            assert again.same_as(base, tol=0.0), (rec["id"], p.path)
            checked += 1
    assert checked >= 150 and seen_pants and seen_sleeveless


def test_build_accepted_moves_refused_measures_to_the_nearest_accepted():
    """GarmentCode's sampler refuses some measures for a bottom worn alone; the
    nearest design it accepts keeps the parts and changes only those measures."""
    from aipparel.garments.builder import build_accepted

    base = SPACE.to_values({"meta": {"upper": None, "wb": "StraightWB", "bottom": "Skirt2"}})
    gathered = SPACE.nest({**SPACE.to_flat(base, complete=True),
                           "skirt.ruffle": 1.5, "waistband.waist": 1.6})  # fmt: skip
    with pytest.raises(GarmentError, match="waistband without ease"):
        build(gathered)
    d, pattern = build_accepted(gathered)
    assert d["waistband"]["waist"] == 1.0 and d["skirt"]["ruffle"] == 1.5
    assert sorted(pattern.panels) == sorted(build(d).panels)
    assert gathered["waistband"]["waist"] == 1.6  # the caller's design is left as it was

    flat = SPACE.to_flat(base, complete=True)
    flared = SPACE.nest({**flat, "meta.bottom": "SkirtCircle", "meta.wb": None,
                         "flare-skirt.length": 0.9, "flare-skirt.suns": 0.9})  # fmt: skip
    with pytest.raises(GarmentError, match="slide off"):
        build(flared)
    d, _ = build_accepted(flared)
    assert d["meta"]["wb"] is None
    assert d["flare-skirt"]["length"] == 0.5 and d["flare-skirt"]["suns"] == 0.75

    ok = SPACE.nest({**flat, "skirt.ruffle": 1.0})
    d, pattern = build_accepted(ok)
    assert d == SPACE.to_values(ok) and pattern.same_as(build(ok), tol=0.0)
    # a refusal that no measure can answer is raised as it is
    empty = SPACE.nest({**flat, "meta.bottom": None, "meta.wb": None})
    with pytest.raises(GarmentError, match="no upper garment and no bottom"):
        build_accepted(empty)
