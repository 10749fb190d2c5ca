"""Sleeves (builder/sleeves.py) against GarmentCode's patterns (skipped without them).

The sleeve is built for the ``right`` bodice half on its own, with the torso
widths and the adjusted connecting width worked out here the way GarmentCode's
BodiceHalf does (:func:`_torso`); placement is the bodice's business, so
outlines are compared relative to vertex 0. The sleeve opening comes out of a
small optimisation on a non-smooth cost with a flat valley; the builder solves
it with the exact gradient by default (``operators.curve_match_tangents``), so
it stops elsewhere in the valley than GarmentCode's finite differences: the
outline lands a few hundredths of a cm away from the reference's (rarely more
than 1 cm) and, when the split of the front opening falls near its threshold,
on the other side of it.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from aipparel.garments import DesignSpace
from aipparel.garments.body import make_body
from aipparel.garments.builder.draft import resolve
from aipparel.garments.builder.sleeves import (
    ARMHOLE_CURVE,
    armhole_shape,
    build_sleeve,
    sleeve_opening,
)

SPACE = DesignSpace.default()
BODY = make_body()
#: every STRIDE-th sleeve design of the reference family is rebuilt (CPU budget)
STRIDE = 8


def _torso(body: dict, d: dict):
    """GarmentCode's torso widths for a bodice half (front, back: callables of
    the level below the shoulder) and the front's side edge next to the shoulder."""
    sh = body["shoulder_w"] / 2
    tan = math.tan(math.radians(body["_shoulder_incl"]))
    bust = body["bust"]
    if d["meta"]["upper"] == "FittedShirt":
        # fitted front: the side above the side dart, its top moved in to the shoulder
        width = (bust - body["back_width"]) / 2
        share = width / bust
        top = body["waist_over_bust_line"] - tan * (width - sh)
        side_len = (
            body["waist_line"]
            - tan * (body["back_width"] / 2 - sh)
            - tan * (share - (0.5 - share)) * bust
        )
        dart_top = body["waist_line"] - body["_bust_line"] + (top - side_len)
        dx, dy = width - sh, top + tan * (width - sh) - dart_top
        return (
            (lambda lv: lv * dx / dy + sh),
            (lambda lv: body["back_width"] / 2),
            math.hypot(dx, dy),
        )
    shirt = d["shirt"]
    girth = shirt["width"] * bust

    def half(share: float, length: float):
        w, bottom = share * girth, share * shirt["flare"] * girth
        return (lambda lv: w + lv * (bottom - w) / length), math.hypot(w - bottom, length)

    f_share = (bust - body["back_width"]) / 2 / bust
    f_len = shirt["length"] * body["waist_line"] - tan * (f_share - (0.5 - f_share)) * bust
    front, side = half(f_share, f_len)
    back, _ = half(body["back_width"] / 2 / bust, shirt["length"] * body["waist_line"])
    return front, back, side


def _sleeve(d: dict, **kwargs):
    d = copy.deepcopy(d)
    front, back, side = _torso(BODY, d)
    least = BODY["_armscye_depth"]
    sleeve = d["sleeve"]
    sleeve["connecting_width"] = min(least + least * sleeve["connecting_width"], side - 1)
    return build_sleeve("right", BODY, d, front, back, **kwargs)


def _kinds(edges) -> list[str]:
    out = []
    for e in edges:
        if isinstance(e, dict):
            out.append(e.get("curvature", {}).get("type", "line"))
        else:
            out.append(e.curvature.type if e.curvature is not None else "line")
    return out


@pytest.fixture(scope="module")
def family(reference_records):
    """(record, values design) for the reference designs with sleeve panels."""
    out = []
    for rec in reference_records:
        d = SPACE.to_values(rec["design"])
        if d["meta"]["upper"] and not d["sleeve"]["sleeveless"]:
            if "right_sleeve_f" in rec["specification"]["pattern"]["panels"]:
                out.append((rec, d))
    # FittedShirt's strapless tops have no sleeves at all
    assert len(out) == 309
    return out[::STRIDE]


@pytest.fixture(scope="module")
def rebuilt(family):
    return [(rec, _sleeve(d)) for rec, d in family]


def test_sleeve_panels_match_reference(rebuilt):
    same_count, errors, kinds_ok, pairs = 0, [], 0, 0
    for rec, part in rebuilt:
        ref_panels = rec["specification"]["pattern"]["panels"]
        mine = {d.name: d.to_panel() for d in part.drafts}
        expected = {n for n in ref_panels if n.startswith(("right_sleeve_", "sl_right_"))}
        assert set(mine) == expected, rec["id"]
        for name, panel in mine.items():
            ref = ref_panels[name]
            assert panel.label == ref["label"] == "arm"
            assert panel.rotation == pytest.approx(ref["rotation"], abs=1e-6), (rec["id"], name)
            if not name.startswith("right_sleeve_"):
                continue
            pairs += 1
            rv, mv = np.array(ref["vertices"]), np.array(panel.vertices)
            if len(rv) != len(mv):
                continue
            same_count += 1
            kinds_ok += _kinds(panel.edges) == _kinds(ref["edges"])
            errors.append(float(np.abs((rv - rv[0]) - (mv - mv[0])).max()))
    # measured on every 8th design: 96.2% same edge counts, median 0.051 cm, worst 1.59 cm
    # (GarmentCode's numerics: 97.4%, 0.037 cm, 1.54 cm)
    assert same_count / pairs >= 0.93
    assert kinds_ok == same_count
    assert np.median(errors) < 0.1
    assert np.quantile(errors, 0.9) < 0.5
    assert max(errors) < 2.0


def test_sleeve_stitches_match_reference(rebuilt):
    """The seams inside the sleeve (top, underarm, cuff) are GarmentCode's, edge
    for edge, wherever the outlines have the reference's edge counts."""
    checked = 0
    for rec, part in rebuilt:
        spec = rec["specification"]["pattern"]
        mine = {d.name: d.to_panel() for d in part.drafts}
        if any(len(p.edges) != len(spec["panels"][n]["edges"]) for n, p in mine.items()):
            continue
        names = set(mine)
        ref = {
            frozenset((s["panel"], s["edge"]) for s in st)
            for st in spec["stitches"]
            if all(s["panel"] in names for s in st)
        }
        got = {
            frozenset(((s.a.panel, s.a.edge), (s.b.panel, s.b.edge)))
            for s in map(resolve, part.stitches)
        }
        assert got == ref, rec["id"]
        checked += 1
    assert checked >= 0.9 * len(rebuilt)


def test_cuff_leaves_sleeve_panels_alone(family):
    rec, d = next((r, d) for r, d in family if d["sleeve"]["cuff"]["type"] == "CuffBand")
    with_cuff, without = _sleeve(d), _sleeve(d, attach_cuff=False)
    assert [x.name for x in without.drafts] == ["right_sleeve_f", "right_sleeve_b"]
    assert len(with_cuff.drafts) == 4
    for a, b in zip(with_cuff.drafts[:2], without.drafts, strict=True):
        assert a.to_panel().vertices == b.to_panel().vertices
    # the cuff's bottom is the new opening, and the sleeve's length includes the cuff
    assert {x.name for x in with_cuff.interfaces["out"].drafts} == {
        "sl_right_cuff_f",
        "sl_right_cuff_b",
    }
    assert with_cuff.length > without.length


def _design(**sleeve) -> dict:
    d = SPACE.defaults()
    d["meta"] = {"upper": "Shirt", "wb": None, "bottom": None}
    d["sleeve"].update(sleeve)
    return d


@pytest.mark.parametrize("shape", ["ArmholeSquare", "ArmholeAngle", "ArmholeCurve"])
def test_sleeveless_is_only_the_cut(shape):
    part = _sleeve(_design(sleeveless=True, armhole_shape=shape))
    assert part.drafts == [] and part.stitches == []
    assert set(part.interfaces) == {"in_front_shape", "in_back_shape"}
    width = BODY["_armscye_depth"] * 1.2  # connecting_width 0.2
    for key in ("in_front_shape", "in_back_shape"):
        segs = part.interfaces[key].segs
        assert len(segs) == (1 if shape == "ArmholeCurve" else 2)
        assert segs[0].start == pytest.approx([0.0, 0.0])
        assert segs[-1].end[1] == pytest.approx(width)
        for a, b in zip(segs, segs[1:], strict=False):
            assert a.end == pytest.approx(b.start)
    # the front is wider than the back, and so is its cut
    front = part.interfaces["in_front_shape"].segs[-1].end[0]
    assert front > part.interfaces["in_back_shape"].segs[-1].end[0] > 0


def test_armhole_shapes():
    square = armhole_shape("ArmholeSquare", 5.0, 12.0, 0.25)
    assert [tuple(s.end) for s in square] == [(5.0, 0.0), (5.0, 12.0)]
    angle = armhole_shape("ArmholeAngle", 5.0, 12.0, 0.25)
    assert tuple(angle[0].end) == (3.75, 3.0)
    (curve,) = armhole_shape("ArmholeCurve", 5.0, 12.0, 0.25)
    assert curve.cubic == ARMHOLE_CURVE


def test_opening_fits_the_armhole():
    """The sleeve's side of the seam is as long as the torso's curve, leaves
    straight up into the corner and is turned by the rest angle."""
    incl, width = 8.0, 18.0
    (opening,) = sleeve_opening(incl, width, math.radians(30), 0.1)
    assert opening.end == pytest.approx([incl, width])
    armhole = armhole_shape("ArmholeCurve", incl, width, 0.25)[0].length()
    assert opening.length() == pytest.approx(armhole, rel=0.02)
    cp = opening.controls()
    tangent = (cp[3] - cp[2]) / np.linalg.norm(cp[3] - cp[2])
    assert tangent == pytest.approx([0.0, 1.0], abs=0.05)
    chord = opening.end - opening.start
    assert math.degrees(math.atan2(chord[0], chord[1])) == pytest.approx(30, abs=5)


def test_standing_shoulder_needs_a_steep_sleeve():
    flat = _sleeve(_design(sleeveless=False, standing_shoulder=True, sleeve_angle=10))
    steep = _sleeve(_design(sleeveless=False, standing_shoulder=True, sleeve_angle=40))
    plain = _sleeve(_design(sleeveless=False, sleeve_angle=40))
    n_flat, n_steep, n_plain = (len(p.drafts[0].segs) for p in (flat, steep, plain))
    assert n_flat == n_plain == 4  # shoulder slope 21.7 deg + 5 > 10: ignored
    assert n_steep == 5
    top = steep.drafts[0].segs[-2]
    assert top.length() == pytest.approx(SPACE.defaults()["sleeve"]["standing_shoulder_len"])
