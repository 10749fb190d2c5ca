"""The upper garments (Shirt, FittedShirt) against GarmentCode's own patterns,
and the rules of their torso panels and corner cuts.

Reference tests use the 169 reference designs with ``meta.upper`` set and no
bottom or waistband (skipped without ../shared/reference), built with the
tangent fits solved by GarmentCode's numerics unless a test says otherwise.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from aipparel.evaluate import compare
from aipparel.garments import DesignSpace
from aipparel.garments.body import make_body
from aipparel.garments.builder import GarmentError, build
from aipparel.garments.builder.bodice import fitted_back, fitted_front, tee_back, tee_front
from aipparel.garments.builder.cut_corner import cut_corner
from aipparel.garments.builder.draft import Draft, line
from aipparel.garments.builder.operators import garmentcode_fits
from aipparel.garments.builder.shirt import build_shirt, dependent_params, left_design
from aipparel.pattern import from_spec, validate

SPACE = DesignSpace.default()
BODY = make_body()


def _tops_only(design: dict) -> bool:
    meta = design["meta"]
    return (
        meta["upper"]["v"] is not None and meta["bottom"]["v"] is None and meta["wb"]["v"] is None
    )


@pytest.fixture(scope="module")
def tops(reference_records):
    recs = [r for r in reference_records if _tops_only(r["design"])]
    assert len(recs) == 169  # 86 Shirt + 83 FittedShirt
    out = []
    with warnings.catch_warnings(), garmentcode_fits():
        # scipy's gimbal-lock note on sleeves turned by 90 degrees
        warnings.simplefilter("ignore", UserWarning)
        for r in recs:
            out.append((r, build(r["design"]), from_spec(r["specification"])))
    return out


def _values(rec: dict) -> dict:
    return SPACE.to_values(rec["design"])


def _same_edges(pred, gt) -> bool:
    return all(len(pred.panels[n].edges) == len(gt.panels[n].edges) for n in gt.panels)


def _no_sleeves(d: dict) -> bool:
    """Neither half has a sleeve (strapless halves have none)."""
    fitted = d["meta"]["upper"] == "FittedShirt"
    halves = [d, d["left"]] if d["left"]["enable_asym"] else [d]
    return all(h["sleeve"]["sleeveless"] or (fitted and h["shirt"]["strapless"]) for h in halves)


# --------------------------------------------------------------------------- reference structure


def test_panel_names_edge_counts_and_stitches(tops):
    names = edges = stitches = labels = 0
    for _, pred, gt in tops:
        assert set(pred.panels) == set(gt.panels)
        names += 1
        if not _same_edges(pred, gt):
            continue
        edges += 1
        stitches += sorted(s.key() for s in pred.stitches) == sorted(s.key() for s in gt.stitches)
        labels += all(
            [e.label for e in pred.panels[n].edges] == [e.label for e in gt.panels[n].edges]
            and pred.panels[n].label == gt.panels[n].label
            for n in gt.panels
        )
    # reached: every name set; all but 2 designs, where the sleeve's armhole
    # stitch is split at a different place (the sleeve's fitted curves)
    assert names == 169
    assert edges >= 167 and stitches == edges and labels == edges


def test_default_fits_keep_the_structure(tops):
    """With the default (exact-gradient) tangent fits, the same designs keep their
    panels and almost all their edge counts and seams: the fits land elsewhere in
    a flat valley of their cost, which moves a sleeve opening's split now and then."""
    same = 0
    for rec, _, gt in tops:
        pred = build(rec["design"])
        assert set(pred.panels) == set(gt.panels), rec["id"]
        if _same_edges(pred, gt):
            same += sorted(s.key() for s in pred.stitches) == sorted(s.key() for s in gt.stitches)
    # measured: 166 of 169 (GarmentCode's numerics: 167)
    assert same >= 164


def test_torso_panels_match_exactly_without_sleeves(tops):
    """Torso geometry depends on the sleeve only through the armhole stitch
    splits; with no sleeve at all it must be GarmentCode's to rounding."""
    checked = 0
    for rec, pred, gt in tops:
        if not _no_sleeves(_values(rec)):
            continue
        for name in ("right_ftorso", "right_btorso", "left_ftorso", "left_btorso"):
            p, g = pred.panels[name], gt.panels[name]
            assert len(p.edges) == len(g.edges), (rec["id"], name)
            assert np.abs(np.array(p.vertices) - np.array(g.vertices)).max() < 1e-5, rec["id"]
            assert np.abs(np.array(p.translation) - np.array(g.translation)).max() < 1e-6
            assert [e.kind for e in p.edges] == [e.kind for e in g.edges], (rec["id"], name)
        checked += 1
    assert checked == 111


def test_strapless_tops_match_exactly(tops):
    strapless = [
        (rec, pred, gt)
        for rec, pred, gt in tops
        if _values(rec)["meta"]["upper"] == "FittedShirt" and _values(rec)["shirt"]["strapless"]
    ]
    assert len(strapless) == 11
    for rec, pred, gt in strapless:
        d = _values(rec)
        tops_labelled = [
            n for n, p in pred.panels.items() if any(e.label == "strapless_top" for e in p.edges)
        ]
        left_strapless = not d["left"]["enable_asym"] or d["left"]["shirt"]["strapless"]
        assert len(tops_labelled) == (4 if left_strapless else 2), rec["id"]
        if _no_sleeves(d) and left_strapless:
            assert compare(pred, gt, "name").panel_l2 < 1e-6, rec["id"]


def test_geometry_close(tops):
    panel, transl = [], []
    for rec, pred, gt in tops:
        if not _same_edges(pred, gt):
            continue
        m = compare(pred, gt, "name")
        panel.append(m.panel_l2)
        transl.append(m.transl_l2)
        assert m.stitch_acc == 1.0, rec["id"]
    # measured: mean 0.011 / 0.009 cm; the error sits in the sleeves' fitted
    # armhole curves and what they move (cuffs, armhole splits, placement)
    assert np.mean(panel) < 0.02 and np.mean(transl) < 0.02
    assert np.max(panel) < 0.5 and np.max(transl) < 0.5


def test_built_tops_validate(tops):
    for rec, pred, _ in tops:
        assert not [f for f in validate(pred) if f.severity == "error"], rec["id"]


# --------------------------------------------------------------------------- the shirt's rules


def _merge(into: dict, values: dict) -> None:
    for key, value in values.items():
        if isinstance(value, dict):
            _merge(into[key], value)
        else:
            into[key] = value


def _design(upper: str = "Shirt", **groups) -> dict:
    d = SPACE.defaults()
    d["meta"] = {"upper": upper, "bottom": None, "wb": None}
    _merge(d, {key.replace("_", "-"): value for key, value in groups.items()})
    return d


@pytest.mark.parametrize("fitted", [False, True])
def test_halves_mirror_each_other(fitted):
    upper = "FittedShirt" if fitted else "Shirt"
    p = build(_design(upper, sleeve={"sleeveless": True}))
    for kind in ("ftorso", "btorso"):
        right, left = p.panels[f"right_{kind}"], p.panels[f"left_{kind}"]
        assert len(right.edges) == len(left.edges)
        # the left loop is the mirrored right loop, run the other way round
        # (a written vertex i sits at translation + vertex i - vertex 0)
        r_pts = np.array(right.vertices) - right.vertices[0] + right.translation[:2]
        l_pts = np.array(left.vertices) - left.vertices[0] + left.translation[:2]
        mirrored = {(round(-x, 6), round(y, 6)) for x, y in r_pts}
        assert mirrored == {(round(x, 6), round(y, 6)) for x, y in l_pts}
        assert right.translation[2] == left.translation[2] == (30.0 if kind == "ftorso" else -25.0)


def test_hem_interface_gathers_to_the_waist():
    """The T-shirt hem's ruffle maps it onto the body's waist; the fitted hem is
    the waist itself (its darts take out the rest)."""
    for fitted in (False, True):
        part = build_shirt(BODY, _design(shirt={"flare": 1.3}), fitted=fitted)
        bottom = part.interfaces["bottom"]
        assert len(bottom) == (4 if not fitted else 10)
        drafts = [d.name for d in bottom.drafts]
        assert drafts[0] == "right_ftorso" and drafts[-1] == "right_btorso"
        if not fitted:
            assert bottom.projecting_lengths().sum() == pytest.approx(BODY["waist"], rel=1e-9)
        assert part.length == pytest.approx(
            next(d for d in part.drafts if d.name == "right_btorso").length()
        )


def test_tee_panel_sizes_follow_the_design():
    shirt = {"width": 1.2, "flare": 1.1, "length": 1.5, "strapless": False}
    front, back = tee_front("f", BODY, shirt), tee_back("b", BODY, shirt)
    bust = BODY["bust"]
    # the two halves of front and back share the bust girth times the width
    assert 2 * (front.width + back.width) == pytest.approx(1.2 * bust)
    hem = front.groups["bottom"][0]
    assert hem.length() == pytest.approx(1.1 * front.width)
    assert back.draft.length() == pytest.approx(
        1.5 * BODY["waist_line"] + math.tan(math.radians(BODY["_shoulder_incl"])) * back.width
    )
    # tops at the neck base
    top = BODY["height"] - BODY["head_l"]
    for t in (front, back):
        lo, hi = t.draft.bbox3d()
        assert hi[1] == pytest.approx(top)


def test_fitted_block_darts_and_widths():
    front, back = fitted_front("f", BODY), fitted_back("b", BODY)
    assert len(front.draft.segs) == 10 and len(back.draft.segs) == 11
    assert len(front.seams) == 2 and len(back.seams) == 2
    # hem pieces (without the dart) add up to the half waist, front and back
    half_front = sum(s.length() for s in front.groups["bottom"])
    assert half_front == pytest.approx((BODY["waist"] - BODY["waist_back_width"]) / 2, rel=1e-6)
    # the shoulder ends at half the shoulder width from the centre
    assert (
        min(abs(front.groups["shoulder"][0].start[0]), abs(front.groups["shoulder"][0].end[0])) == 0
    )
    assert max(
        abs(front.groups["shoulder"][0].start[0]), abs(front.groups["shoulder"][0].end[0])
    ) == pytest.approx(BODY["shoulder_w"] / 2)
    assert back.get_width(10.0) == back.width == BODY["back_width"] / 2


def test_dependent_params():
    d = _design(sleeve={"connecting_width": 0.5}, collar={"width": -0.5, "fc_depth": 9.0})
    front, back = tee_front("f", BODY, d["shirt"]), tee_back("b", BODY, d["shirt"])
    out = dependent_params(BODY, d, front, back)
    assert d["collar"]["width"] == -0.5  # the design itself is left alone
    assert out["sleeve"]["connecting_width"] == pytest.approx(1.5 * BODY["_armscye_depth"])
    assert out["collar"]["width"] == pytest.approx(0.5 * BODY["neck_w"])
    # a too deep neckline stops 1 cm above the hem, less the shoulder slope
    tan = math.tan(math.radians(BODY["_shoulder_incl"]))
    centre = front.groups["inside"][0].length()
    assert out["collar"]["f_strapless_depth"] == pytest.approx(centre - tan * front.width - 1)
    with pytest.raises(GarmentError, match="^rejected: interpolation factor"):
        dependent_params(BODY, _design(collar={"width": 1.5}), front, back)


def test_asymmetric_left_half():
    d = _design(
        "FittedShirt",
        collar={"component": {"style": "Turtle"}},
        left={"enable_asym": True, "shirt": {"strapless": True}},
    )
    left = left_design(d)
    assert left["collar"]["component"]["style"] is None
    assert left["shirt"]["length"] == d["shirt"]["length"]
    p = build(d)
    # no collar panels at all (sleeveless by default); only the left half is strapless
    assert set(p.panels) == {"right_ftorso", "right_btorso", "left_ftorso", "left_btorso"}
    labelled = {n for n, q in p.panels.items() if any(e.label == "strapless_top" for e in q.edges)}
    assert labelled == {"left_ftorso", "left_btorso"}


# --------------------------------------------------------------------------- cut_corner


def _square() -> tuple[Draft, list]:
    pts = [np.array(p, dtype=float) for p in ([0, 0], [10, 0], [10, 10], [0, 10])]
    segs = [line(pts[i], pts[(i + 1) % 4]) for i in range(4)]
    return Draft("sq", segs), segs


def test_cut_corner_fits_a_straight_cut():
    draft, (bottom, right, top, left) = _square()
    shape = [line([0, 0], [-3, 4])]  # opening (-3, 4): from the right side up to the top
    cut = cut_corner(shape, draft, [right, top])
    assert len(draft.segs) == 5
    new = cut.inserted[0]
    assert np.allclose(new.start, [10, 6], atol=1e-5) and np.allclose(new.end, [7, 10], atol=1e-5)
    # the remainders run from the old far ends to the cut, in loop order
    keep_right, keep_top = cut.replaced[id(right)], cut.replaced[id(top)]
    assert draft.segs == [bottom, keep_right, new, keep_top, left]
    assert keep_right.end is new.start and keep_top.start is new.end


def test_cut_corner_takes_the_corner_in_either_order_and_direction():
    draft, (bottom, right, top, left) = _square()
    draft.reverse()  # the loop runs clockwise now, as fronts do after autonorm
    shape = [line([-3, 4], [0, 0])]  # given top-down: reoriented to run upwards
    cut = cut_corner(shape, draft, [right, top])
    assert len(draft.segs) == 5
    ends = {tuple(np.round(cut.inserted[0].start, 5)), tuple(np.round(cut.inserted[0].end, 5))}
    assert ends == {(10.0, 6.0), (7.0, 10.0)}
    # the inserted edge follows the loop's direction
    i = draft.segs.index(cut.inserted[0])
    assert np.allclose(draft.segs[i - 1].end, cut.inserted[0].start)
    assert np.allclose(draft.segs[i + 1].start, cut.inserted[0].end)


def test_cut_corner_refuses_a_shape_larger_than_the_corner():
    draft, (_, right, top, _) = _square()
    with pytest.raises(GarmentError, match="^rejected: the cut leaves nothing"):
        cut_corner([line([0, 0], [-12, 12])], draft, [right, top])


def test_remembered_fits_change_nothing(monkeypatch):
    """The left half reuses the right half's numerical fits: the patterns are the
    same as when every fit is solved afresh."""
    from aipparel.garments import sample
    from aipparel.garments.builder import operators

    rng = np.random.default_rng(3)
    space = DesignSpace.default()
    designs = [d for d in (sample(space, rng) for _ in range(40)) if d["meta"]["upper"]][:4]

    def outcomes():
        out = []
        for d in designs:
            try:
                out.append(build(d).to_json())
            except GarmentError as err:
                out.append(err.reason)
        return out

    cached = outcomes()

    class Forgetful(dict):
        def get(self, key, default=None):
            return None

    monkeypatch.setattr(operators, "_FITS", Forgetful())
    assert outcomes() == cached


def test_symmetric_left_half_copy_is_the_built_half():
    """A symmetric top's left half is a renamed copy of its right half: the
    same panels, seams and interfaces as building it with the name ``left``
    (sampled designs of both kinds, with sleeves, cuffs, collars and hoods)."""
    from aipparel.garments.builder.draft import resolve
    from aipparel.garments.builder.shirt import build_half
    from aipparel.garments.sampling import sample

    rng = np.random.default_rng(4)
    compared = 0
    while compared < 40:
        d = sample(SPACE, rng)
        if d["meta"]["upper"] is None or d["left"]["enable_asym"]:
            continue
        fitted = d["meta"]["upper"] == "FittedShirt"
        try:
            right = build_half("right", BODY, d, fitted, check_folds=False)
        except GarmentError:
            continue
        copy = right.copy("left")
        built = build_half("left", BODY, d, fitted, check_folds=False)

        def panels(half):
            return [dr.to_panel() for dr in half.drafts]

        def seams(half):
            return [resolve(st) for st in half.seams]

        def interfaces(half):
            return {
                k: [(dr.name, dr.index(sg)) for dr, sg in v.items] + [v.ruffle, v.flip]
                for k, v in half.interfaces.items()
            }

        assert panels(copy) == panels(built)
        assert seams(copy) == seams(built)
        assert interfaces(copy) == interfaces(built)
        assert copy.back.draft.length() == built.back.draft.length()
        assert {dr.name for dr in copy.drafts}.isdisjoint(dr.name for dr in right.drafts)
        compared += 1
