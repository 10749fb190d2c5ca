"""Trousers and cuffs against GarmentCode's own patterns (skipped without them).

The in-scope reference designs are those with ``meta.bottom`` = ``Pants`` and no
upper garment (90, with any waistband). Each is built through
:func:`aipparel.garments.builder.build` and compared with GarmentCode's pattern;
:func:`build_pants` is also checked on its own (its panels, waist interface,
length and rise) and parameter by parameter.
"""

from __future__ import annotations

import numpy as np
import pytest

from aipparel.evaluate import compare
from aipparel.garments import DesignSpace
from aipparel.garments.body import make_body
from aipparel.garments.builder import GarmentError, build
from aipparel.garments.builder.cuffs import build_cuff
from aipparel.garments.builder.pants import build_pants
from aipparel.pattern import from_spec
from conftest import assert_same_labels

SPACE = DesignSpace.default()
BODY = make_body()


def _pants_only(design: dict) -> bool:
    meta = design["meta"]
    return meta["bottom"]["v"] == "Pants" and meta["upper"]["v"] is None


@pytest.fixture(scope="module")
def records(reference_records):
    recs = [r for r in reference_records if _pants_only(r["design"])]
    assert len(recs) == 90
    return recs


@pytest.fixture(scope="module")
def built(records):
    return [(r, build(r["design"]), from_spec(r["specification"])) for r in records]


@pytest.fixture(scope="module")
def parts(records):
    """:func:`build_pants` on its own, by reference id."""
    return {r["id"]: build_pants(BODY, SPACE.to_values(r["design"])) for r in records}


def _design(cuff=None, **pants) -> dict:
    d = SPACE.defaults()
    d["meta"] = {"upper": None, "bottom": "Pants", "wb": None}
    d["pants"].update(pants)
    d["pants"]["cuff"] = {**d["pants"]["cuff"], **(cuff or {})}
    return d


def _panels(part) -> dict:
    return {d.name: d.to_panel() for d in part.drafts}


def _height(panel) -> float:
    ys = [v[1] for v in panel.vertices]
    return max(ys) - min(ys)


def _width(panel) -> float:
    xs = [v[0] for v in panel.vertices]
    return max(xs) - min(xs)


# --------------------------------------------------------------------------- reference fidelity


def test_reference_mix_covers_the_options(records):
    wbs = {r["design"]["meta"]["wb"]["v"] for r in records}
    cuffs = {r["design"]["pants"]["cuff"]["type"]["v"] for r in records}
    assert wbs == {None, "StraightWB", "FittedWB"}
    assert cuffs == {None, "CuffBand", "CuffSkirt", "CuffBandSkirt"}
    assert sum(r["design"]["pants"]["flare"]["v"] != 1 for r in records) > 30
    assert sum(r["design"]["pants"]["rise"]["v"] < 1 for r in records) > 30


def test_panel_names_edge_counts_and_stitches_match(built):
    for rec, pred, gt in built:
        assert set(pred.panels) == set(gt.panels), rec["id"]
        for name, g in gt.panels.items():
            assert len(pred.panels[name].edges) == len(g.edges), (rec["id"], name)
        assert sorted(s.key() for s in pred.stitches) == sorted(s.key() for s in gt.stitches), rec[
            "id"
        ]


def test_labels_order_and_geometry_match(built):
    worst = 0.0
    for rec, pred, gt in built:
        assert pred.panel_order == gt.panel_order, rec["id"]
        assert_same_labels(rec["id"], pred, gt)
        m = compare(pred, gt, "name")
        # the curved seams come from numerical tangent fits on both sides
        assert m.panel_l2 < 1e-6, rec["id"]
        assert m.transl_l2 < 1e-9 and m.rot_l2 < 1e-9, rec["id"]
        assert m.stitch_acc == 1.0, rec["id"]
        worst = max(worst, m.panel_l2)
    assert worst > 0.0  # compared for real: the fits are close, not bit-identical


def test_build_pants_alone_reproduces_the_pants_panels(records, parts):
    """Without a waistband nothing is sewn to the waist, so the Part's own
    panels are the reference's (less the waist label the assembly adds)."""
    checked = 0
    for rec in records:
        if rec["design"]["meta"]["wb"]["v"] is not None:
            continue
        gt = from_spec(rec["specification"])
        panels = _panels(parts[rec["id"]])
        assert set(panels) == set(gt.panels), rec["id"]
        for name, p in panels.items():
            g = gt.panels[name]
            assert len(p.edges) == len(g.edges), (rec["id"], name)
            assert np.allclose(p.vertices, g.vertices, atol=1e-6, rtol=0), (rec["id"], name)
            assert np.allclose(p.translation, g.translation, atol=1e-9, rtol=0), (rec["id"], name)
        checked += 1
    assert checked == 51


def test_length_is_front_panel_plus_cuff(records, parts):
    """``Part.length`` (GarmentCode's ``Pants.length()``) equals the right front
    panel's height plus the right cuff's, measured on the reference pattern."""
    for rec in records:
        d = SPACE.to_values(rec["design"])
        gt = from_spec(rec["specification"]).panels
        kind = d["pants"]["cuff"]["type"]
        expected = _height(gt["pant_f_r"])
        if kind in ("CuffBand", "CuffBandSkirt"):
            expected += _height(gt["pant_r_cuff_f"])
        if kind in ("CuffSkirt", "CuffBandSkirt"):
            expected += _height(gt["pant_r_cuff_skirt_f"])
        part = parts[rec["id"]]
        assert part.length == pytest.approx(expected, abs=1e-6), rec["id"]
        assert part.rise == d["pants"]["rise"]


# --------------------------------------------------------------------------- the Part


def test_waist_interface_runs_round_the_body():
    part = build_pants(BODY, _design(rise=0.8))
    top = part.interfaces["top"]
    names = [d.name for d in top.drafts]
    # front right, front left, back left, back right; back panels have two darts
    assert names == ["pant_f_r", "pant_f_l"] + ["pant_b_l"] * 3 + ["pant_b_r"] * 3
    # every edge runs against the interface (GarmentCode flips them all)
    assert top.flip == [True] * 8
    assert [d.name for d in part.interfaces["top_f"].drafts] == ["pant_f_r", "pant_f_l"]
    # gathered to the body's own waist proportions at this rise
    front = (BODY["waist"] - BODY["waist_back_width"]) / 2
    assert top.projecting_lengths()[0] == pytest.approx(front, rel=1e-9)
    # round the body: the front from right to left, then the back from left to right
    mids = [float(d.to_3d((s.start + s.end) / 2)[0, 0]) for d, s in top]
    assert mids[0] < 0 < mids[1]
    assert mids[2] > mids[3] > mids[4] > 0 > mids[5] > mids[6] > mids[7]
    runs = [float((d.to_3d(s.start) - d.to_3d(s.end))[0, 0]) for d, s in top]  # flipped
    assert all(r > 0 for r in runs[:2]) and all(r < 0 for r in runs[2:])


def test_rise_override_replaces_the_design_rise():
    d = _design(rise=0.6)
    low, full = build_pants(BODY, d), build_pants(BODY, d, rise=1.0)
    assert low.rise == 0.6 and full.rise == 1.0
    assert full.length == pytest.approx(low.length + 0.4 * BODY["hips_line"], abs=1e-9)
    # at the natural waist the waist needs no gathers
    assert np.allclose(full.interfaces["top"].ruffle, 1.0)
    assert not np.allclose(low.interfaces["top"].ruffle, 1.0)
    with pytest.raises(GarmentError, match="^rejected: interpolation factor"):
        build_pants(BODY, d, rise=1.2)


def test_every_pants_parameter_is_honoured():
    base = dict(length=0.5, width=1.2, flare=1.0, rise=0.9)
    cuff = dict(type="CuffBandSkirt", top_ruffle=1.3, cuff_len=0.15, skirt_fraction=0.5)
    ref = build_pants(BODY, _design(cuff, **base))
    ref_p = _panels(ref)

    def with_(cuff_change=None, **change):
        part = build_pants(BODY, _design({**cuff, **(cuff_change or {})}, **{**base, **change}))
        return part, _panels(part)

    part, p = with_(length=0.7)
    assert part.length == pytest.approx(ref.length + 0.2 * BODY["_leg_length"], abs=1e-6)
    part, p = with_(width=1.4)
    assert _width(p["pant_b_r"]) > _width(ref_p["pant_b_r"]) + 1
    part, p = with_(flare=1.2)
    assert p["pant_f_r"].edges[-1].kind != "line"  # the outside seam's lower part curves
    assert ref_p["pant_f_r"].edges[-1].kind == "line"
    assert _width(p["pant_r_cuff_f"]) > _width(ref_p["pant_r_cuff_f"])
    part, p = with_(rise=0.6)
    assert part.rise == 0.6 and part.length < ref.length
    part, p = with_({"type": "CuffBand"})
    assert "pant_r_cuff_skirt_f" not in p and "pant_r_cuff_f" in p
    part, p = with_({"type": None})
    assert set(p) == {"pant_f_r", "pant_b_r", "pant_f_l", "pant_b_l"}
    part, p = with_({"top_ruffle": 1.8})
    assert _width(p["pant_r_cuff_f"]) == pytest.approx(
        _width(ref_p["pant_r_cuff_f"]) * 1.3 / 1.8, rel=1e-9
    )
    part, p = with_({"cuff_len": 0.25})
    assert part.length == pytest.approx(ref.length, abs=1e-6)  # the leg gives the cuff its share
    assert _height(p["pant_f_r"]) < _height(ref_p["pant_f_r"])
    part, p = with_({"skirt_fraction": 0.8})
    assert _height(p["pant_r_cuff_skirt_f"]) > _height(ref_p["pant_r_cuff_skirt_f"])
    assert _height(p["pant_r_cuff_f"]) < _height(ref_p["pant_r_cuff_f"])
    part, p = with_({"skirt_flare": 1.8})
    hem = p["pant_r_cuff_skirt_b"]
    assert _width(hem) > _width(ref_p["pant_r_cuff_skirt_b"]) + 5
    part, p = with_({"skirt_ruffle": 1.4})
    assert p["pant_r_cuff_skirt_f"].vertices != ref_p["pant_r_cuff_skirt_f"].vertices


def test_cuff_takes_at_most_what_leaves_the_shortest_leg():
    lo = SPACE["pants.length"].range[0]
    short = build_pants(BODY, _design({"type": "CuffBand", "cuff_len": 0.3}, length=lo + 0.1))
    # the cuff is cut to 0.1 of the leg length; the leg keeps the minimum length
    cuff = _panels(short)["pant_r_cuff_f"]
    assert _height(cuff) == pytest.approx(0.1 * BODY["_leg_length"], rel=1e-9)
    with pytest.raises(GarmentError, match="^rejected: no length left for the cuff"):
        build_pants(BODY, _design({"type": "CuffBand", "cuff_len": 0.3}, length=lo))
    with pytest.raises(GarmentError, match="^rejected: no length left for the cuff"):
        build(_design({"type": "CuffSkirt"}, length=lo))


# --------------------------------------------------------------------------- cuffs


def test_cuff_band():
    part = build_cuff("x", {"type": "CuffBand"}, 30.0, 8.0)
    panels = _panels(part)
    assert list(panels) == ["x_cuff_f", "x_cuff_b"]
    for p in panels.values():
        assert _width(p) == pytest.approx(15.0) and _height(p) == pytest.approx(8.0)
        assert len(p.edges) == 4
    assert part.length == pytest.approx(8.0)
    top = part.interfaces["top"]
    assert len(top) == 2 and top.flip == [True, True]
    assert top.lengths().sum() == pytest.approx(30.0)
    assert part.interfaces["bottom"].lengths().sum() == pytest.approx(30.0)
    assert len(part.stitches) == 2
    # centred on the body axis, front before the body and back behind it
    f, b = part.drafts
    assert f.translation[2] == 15.0 and b.translation[2] == -15.0
    assert f.bbox3d()[0][0] == pytest.approx(-f.bbox3d()[1][0])


def test_cuff_skirt_and_band_skirt():
    design = {"type": "CuffSkirt", "skirt_flare": 1.5, "skirt_ruffle": 1.2, "skirt_fraction": 0.25}
    skirt = build_cuff("y", design, 20.0, 10.0)
    f = _panels(skirt)["y_cuff_skirt_f"]
    xs = sorted({round(v[0], 9) for v in f.vertices})
    assert xs[-1] - xs[0] == pytest.approx(12.0 + 10.0)  # top 1.2 * 10, hem 5 wider
    assert skirt.interfaces["top"].projecting_lengths() == pytest.approx([10.0, 10.0])

    both = build_cuff("y", {**design, "type": "CuffBandSkirt"}, 20.0, 10.0)
    names = [d.name for d in both.drafts]
    assert names == ["y_cuff_f", "y_cuff_b", "y_cuff_skirt_f", "y_cuff_skirt_b"]
    band_lo = both.drafts[0].bbox3d()[0][1]
    skirt_hi = both.drafts[2].bbox3d()[1][1]
    assert band_lo - skirt_hi == pytest.approx(2.0)
    assert both.length == pytest.approx(10.0)
    assert _height(_panels(both)["y_cuff_f"]) == pytest.approx(7.5)
    assert len(both.stitches) == 6  # two side seams each, band to skirt front and back
    assert both.interfaces["bottom"].drafts == both.drafts[2:]
    with pytest.raises(GarmentError, match="^invalid design: unknown cuff type"):
        build_cuff("y", {"type": "Frill"}, 20.0, 10.0)
    with pytest.raises(GarmentError, match="^rejected: cuff panel"):
        build_cuff("y", {"type": "CuffBand"}, 20.0, 0.0)
