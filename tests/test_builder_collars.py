"""Necklines and collars against GarmentCode's own patterns (skipped without them).

A collar is built for the ``right`` half on the mean body, its parameters first
adjusted as GarmentCode's ``BodiceHalf`` does. The torso numbers that
adjustment needs are GarmentCode's (restated in :func:`_torso_measures`), since
the torso builder is tested elsewhere.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from aipparel.evaluate import compare
from aipparel.garments import DesignSpace
from aipparel.garments.body import make_body
from aipparel.garments.builder.collars import adjust_collar_params, build_collar, neckline
from aipparel.garments.builder.draft import cubic
from aipparel.garments.builder.errors import GarmentError
from aipparel.garments.builder.operators import curve_match_tangents as match_tangents
from aipparel.garments.builder.operators import garmentcode_fits
from aipparel.pattern import from_spec
from aipparel.pattern.geometry import sample_edge
from aipparel.pattern.spec import Pattern

SPACE = DesignSpace.default()
BODY = make_body()


def _torso_measures(body: dict, d: dict) -> tuple[float, float, float, float]:
    """(front width, back width, front centre length, back centre length) of
    GarmentCode's torso halves at the shoulder line, in its order of operations
    (the hood's fitted curves react to the last bit of these)."""
    tg = math.tan(math.radians(body["_shoulder_incl"]))
    half_sh = body["shoulder_w"] / 2
    if d["meta"]["upper"] == "FittedShirt":
        front = (body["bust"] - body["back_width"]) / 2
        front_len = body["waist_over_bust_line"] - tg * (front - half_sh)
        back = body["back_width"] / 2
        back_len = body["waist_line"] - tg * (back - half_sh)
        return half_sh, back, front_len + tg * front, back_len + tg * back * 0.75
    shirt = d["shirt"]
    girth = shirt["width"] * body["bust"]
    share = (body["bust"] - body["back_width"]) / 2 / body["bust"]
    front = share * girth
    back = body["back_width"] / 2 / body["bust"] * girth
    length = shirt["length"] * body["waist_line"]
    front_len = length - tg * (share - (0.5 - share)) * body["bust"]
    return (
        0.0 + half_sh + front - half_sh,
        0.0 + half_sh + back - half_sh,
        front_len + tg * front,
        length + tg * back,
    )


def _has_collar_cut(d: dict) -> bool:
    """GarmentCode cuts a neckline unless there is no top or it is a strapless fitted one."""
    upper = d["meta"]["upper"]
    return upper is not None and not (upper == "FittedShirt" and d["shirt"]["strapless"])


def _right_design(d: dict) -> dict:
    """The design the right half gets: asymmetric tops have no collar panels."""
    if d["left"]["enable_asym"]:
        d = {**d, "collar": {**d["collar"], "component": {**d["collar"]["component"]}}}
        d["collar"]["component"]["style"] = None
    return d


@pytest.fixture(scope="module")
def necklines(reference_records):
    """(record, part, reference) for every design whose torso gets a neckline cut."""
    out = []
    for rec in reference_records:
        if rec["specification"] is None:
            continue
        d = SPACE.to_values(rec["design"])
        if not _has_collar_cut(d):
            continue
        d = _right_design(d)
        adjusted = adjust_collar_params(BODY, d, *_torso_measures(BODY, d))
        with garmentcode_fits():  # the hood's fits as GarmentCode solves them
            part = build_collar("right", BODY, adjusted)
        out.append((rec, d, part, from_spec(rec["specification"])))
    return out


@pytest.fixture(scope="module")
def family(necklines):
    """The designs with collar panels."""
    fam = [item for item in necklines if item[1]["collar"]["component"]["style"] is not None]
    assert len(fam) == 278  # 77 Turtle + 117 SimpleLapel + 84 Hood2Panels
    return fam


# --------------------------------------------------------------------------- helpers


def _merged(panel):
    """The panel's vertices and edge kinds with runs of collinear straight edges
    merged, and each old edge index's new one. GarmentCode's torso stitch later
    splits the lapel's bodice edge to match a neckline of several edges."""
    v = np.asarray(panel.vertices, dtype=float)
    keep, new_index, kinds = [], [], []
    n = len(panel.edges)
    for i, e in enumerate(panel.edges):
        prev = panel.edges[i - 1]
        if i > 0 and e.curvature is None and prev.curvature is None:
            a, b, c = v[prev.start], v[e.start], v[e.end]
            u, w = b - a, c - b
            if abs(u[0] * w[1] - u[1] * w[0]) < 1e-9 * np.hypot(*u) * np.hypot(*w) and u @ w > 0:
                new_index.append(len(keep) - 1)
                continue
        keep.append(i)
        kinds.append(e.kind)
        new_index.append(len(keep) - 1)
    assert n == len(new_index)
    return v[[panel.edges[i].start for i in keep]], kinds, new_index


def _chain_points(segs, n: int = 20) -> np.ndarray:
    return np.vstack([s.at(np.linspace(0.0, 1.0, n + 1)) for s in segs])


def _labelled_chain(panel, label: str, n: int = 20) -> tuple[list, np.ndarray]:
    """The panel's edges with ``label``, in loop order, and their sample points."""
    idx = [i for i, e in enumerate(panel.edges) if e.label == label]
    m = len(panel.edges)
    if idx and idx[0] == 0 and idx[-1] == m - 1:  # the run wraps past vertex 0
        k = next(i for i in range(len(idx)) if idx[i] != i)
        idx = idx[k:] + idx[:k]
    v = np.asarray(panel.vertices, dtype=float)
    pts = [
        sample_edge(v[panel.edges[i].start], v[panel.edges[i].end], panel.edges[i].curvature, n)
        for i in idx
    ]
    return [panel.edges[i] for i in idx], np.vstack(pts)


def _same_curvature(a, b, tol: float = 1e-9) -> bool:
    if a.type == "circle":
        same_flags = (a.large_arc, a.right) == (b.large_arc, b.right)
        return same_flags and abs(a.radius - b.radius) < tol * max(1.0, b.radius)
    controls = ("control",) if a.type == "quadratic" else ("control1", "control2")
    return all(np.allclose(getattr(a, c), getattr(b, c), atol=tol) for c in controls)


def _kind(seg) -> str:
    if seg.arc is not None:
        return "circle"
    if seg.cubic is not None:
        return "cubic"
    return "quadratic" if seg.quad is not None else "line"


# --------------------------------------------------------------------------- reference fidelity


def test_neckline_shapes_match_the_torso_cuts(necklines):
    """Every neckline shape, as cut into GarmentCode's torso (moved, maybe run backwards)."""
    assert len(necklines) == 1048
    worst = 0.0
    for rec, _, part, ref in necklines:
        for key, panel in (("front_proj", "right_ftorso"), ("back_proj", "right_btorso")):
            segs = part.interfaces[key].segs
            edges, theirs = _labelled_chain(ref.panels[panel], "right_collar")
            assert len(edges) == len(segs), (rec["id"], key)
            mine = _chain_points(segs)
            if sorted(e.kind for e in edges) != sorted(_kind(s) for s in segs):
                pytest.fail(f"{rec['id']} {key}: edge kinds differ")
            ahead = np.abs((mine - mine[0]) - (theirs - theirs[0])).max()
            back = mine[::-1]
            behind = np.abs((back - back[0]) - (theirs - theirs[0])).max()
            worst = max(worst, min(ahead, behind))
    assert worst < 1e-9  # measured 2.7e-11 cm over 2,096 shapes


def test_collar_panels_match_reference(family):
    hood_errors = []
    for rec, _, part, ref in family:
        ours = {dr.name: dr.to_panel() for dr in part.drafts}
        theirs = {
            n for n in ref.panels if n.startswith("right_") and ("collar" in n or "hood" in n)
        }
        assert set(ours) == theirs, rec["id"]
        for name, p in ours.items():
            q = ref.panels[name]
            qv, q_kinds, _ = _merged(q)
            assert [e.kind for e in p.edges] == q_kinds, (rec["id"], name)
            assert p.rotation == pytest.approx(q.rotation, abs=1e-9), (rec["id"], name)
            assert p.translation == pytest.approx(q.translation, abs=1e-9), (rec["id"], name)
            pv = np.asarray(p.vertices)
            err = np.abs((pv - pv[0]) - (qv - qv[0])).max(axis=1)
            if name.endswith("_hood"):
                # the neckline edges are fitted by a non-smooth optimisation whose
                # outcome moves with the last bit of its inputs: close, not exact
                assert err[[0, 3, 4]].max() < 1e-9, rec["id"]
                hood_errors.append(err.max())
                for k in (0, 1):
                    mine = p.edges[k].curvature
                    want = q.edges[k].curvature
                    assert np.allclose(mine.control1, want.control1, atol=0.1), rec["id"]
                    assert np.allclose(mine.control2, want.control2, atol=0.1), rec["id"]
            else:
                assert err.max() < 1e-9, (rec["id"], name, err.max())
                for e, f in zip(p.edges, q.edges, strict=False):
                    if e.curvature is not None and e.kind == f.kind:
                        assert _same_curvature(e.curvature, f.curvature), (rec["id"], name)
    hood_errors = np.array(hood_errors)
    assert len(hood_errors) == 84
    # measured: median 0.055 cm, 17 of 84 within 1e-3 cm, 29 within 1e-2, worst 0.71 cm
    assert np.median(hood_errors) < 0.1 and hood_errors.max() < 1.0
    assert (hood_errors < 1e-2).sum() >= 20


def test_hoods_with_the_default_fit_stay_close(family):
    """The default (exact-gradient) fit lands elsewhere in the cost's flat valley
    than GarmentCode's: the hood keeps its edges and seams, within a cm or so."""
    errors = []
    for rec, d, _, ref in family:
        if d["collar"]["component"]["style"] != "Hood2Panels":
            continue
        adjusted = adjust_collar_params(BODY, d, *_torso_measures(BODY, d))
        part = build_collar("right", BODY, adjusted)
        for dr in part.drafts:
            p, q = dr.to_panel(), ref.panels[dr.name]
            qv, q_kinds, _ = _merged(q)
            assert [e.kind for e in p.edges] == q_kinds, (rec["id"], dr.name)
            pv = np.asarray(p.vertices)
            errors.append(np.abs((pv - pv[0]) - (qv - qv[0])).max())
    errors = np.array(errors)
    print(f"hood panels: median {np.median(errors):.3f} cm, worst {errors.max():.3f} cm")
    assert len(errors) == 84
    # measured: median 0.023 cm, worst 1.19 cm (GarmentCode's numerics: 0.055, 0.71)
    assert np.median(errors) < 0.1 and errors.max() < 2.0


def test_fidelity_metrics(family):
    l2, transl = [], []
    for _, _, part, ref in family:
        pred = Pattern({dr.name: dr.to_panel() for dr in part.drafts})
        gt = Pattern({n: ref.panels[n] for n in pred.panels})
        m = compare(pred, gt, "name")
        if m.panel_l2 is not None:
            l2.append(m.panel_l2)
        transl.append(m.transl_l2)
    # measured: Panel L2 1e-12 cm or less for the turtle and lapel panels, 0.058 cm
    # on average for the hoods (0.017 cm over all 278 designs); Transl L2 1e-14 cm
    assert len(l2) == len(family)
    assert np.mean(transl) < 1e-9
    assert np.mean(l2) < 0.05


def test_internal_stitches_and_interfaces_match(family):
    for rec, _, part, ref in family:
        ours = {dr.name: dr for dr in part.drafts}
        remap = {name: _merged(ref.panels[name])[2] for name in ours}

        def side(s, remap=remap):
            return (s.panel, remap[s.panel][s.edge]) if s.panel in remap else None

        inner, to_torso, to_other = set(), [], set()
        for s in ref.stitches:
            a, b = side(s.a), side(s.b)
            if a and b:
                inner.add((tuple(sorted([a, b])), s.right_wrong))
            elif a or b:
                mine, other = (a, s.b.panel) if a else (b, s.a.panel)
                if other in ("right_ftorso", "right_btorso"):
                    entry = (mine, s.right_wrong)
                    if not to_torso or to_torso[-1] != entry:  # a split edge counts once
                        to_torso.append(entry)
                elif other.startswith("left_"):
                    to_other.add(mine)
        built = set()
        for seam in part.stitches:
            (da, sa), (db, sb) = seam[0], seam[1]
            pair = tuple(sorted([(da.name, da.index(sa)), (db.name, db.index(sb))]))
            built.add((pair, bool(seam[2]) if len(seam) > 2 else False))
        assert built == inner, rec["id"]
        bottom = part.interfaces["bottom"]
        got = [
            ((dr.name, dr.index(s)), rw)
            for (dr, s), rw in zip(bottom, bottom.right_wrong, strict=True)
        ]
        assert got == to_torso, rec["id"]
        others = {
            (dr.name, dr.index(s))
            for key in ("front", "back")
            if key in part.interfaces
            for dr, s in part.interfaces[key]
        }
        assert others == to_other, rec["id"]


# --------------------------------------------------------------------------- rules


def _defaults(**collar) -> dict:
    d = SPACE.defaults()
    d["meta"] = {**d["meta"], "upper": "FittedShirt"}
    d["collar"].update(collar)
    return d


def test_adjustment_rules():
    d = _defaults()
    measures = (BODY["shoulder_w"] / 2, BODY["back_width"] / 2, 40.0, 35.0)
    tg = math.tan(math.radians(BODY["_shoulder_incl"]))
    for w, want in (
        (0.0, BODY["neck_w"]),
        (1.0, BODY["_base_sleeve_balance"] - 2),
        (-0.5, BODY["neck_w"] / 2),
    ):
        d["collar"]["width"] = w
        out = adjust_collar_params(BODY, d, *measures)
        assert out["collar"]["width"] == pytest.approx(want)
        assert d["collar"]["width"] == w  # the input is left alone
    d["collar"].update(width=0.0, fc_depth=2.0, bc_depth=0.0)
    out = adjust_collar_params(BODY, d, *measures)["collar"]
    cap = 40.0 - tg * measures[0] - 1
    assert out["f_strapless_depth"] == pytest.approx(cap)  # 2 * _bust_line is past the cap
    assert out["fc_depth"] == pytest.approx(cap + tg * (measures[0] - BODY["neck_w"] / 2))
    assert out["b_strapless_depth"] == 0.0
    assert out["bc_depth"] == pytest.approx(tg * (measures[1] - BODY["neck_w"] / 2))


def test_neckline_shapes():
    for style in (
        "CircleNeckHalf",
        "CurvyNeckHalf",
        "VNeckHalf",
        "SquareNeckHalf",
        "TrapezoidNeckHalf",
        "CircleArcNeckHalf",
        "Bezier2NeckHalf",
    ):
        segs = neckline(style, 10.0, 16.0, angle=95)
        assert np.allclose(segs[0].start, [0, 0]) and np.allclose(segs[-1].end, [8, -10]), style
    # a trapezoid whose sides would cross the centre becomes a V
    assert len(neckline("TrapezoidNeckHalf", 10.0, 16.0, angle=95)) == 2
    assert len(neckline("TrapezoidNeckHalf", 30.0, 16.0, angle=70)) == 2  # widens outwards
    assert len(neckline("TrapezoidNeckHalf", 30.0, 16.0, angle=110)) == 1
    # the round neck's halves meet horizontally at the centre line
    (half,) = neckline("CircleNeckHalf", 6.0, 16.0)
    g = half.geometry()
    assert g.center[0] == pytest.approx(8.0)
    # within GarmentCode's tolerance of a half circle it becomes exactly one
    (snapped,) = neckline("CircleNeckHalf", 7.99999, 16.0)
    assert np.allclose(snapped.end, [8, -8]) and snapped.arc[0] == 8
    flipped = neckline("Bezier2NeckHalf", 10.0, 16.0, flip=True, bezier=(0.3, 0.4))[0]
    assert flipped.quad == (0.3, 0.4)
    with pytest.raises(GarmentError, match="^invalid design: unknown neckline"):
        neckline("HeartNeckHalf", 10.0, 16.0)
    with pytest.raises(GarmentError, match="^rejected: a round neckline of no depth"):
        neckline("CircleNeckHalf", 0.0, 16.0)


def test_styles_and_interfaces():
    d = _defaults()
    d = adjust_collar_params(BODY, d, *_torso_measures(BODY, d))
    bare = build_collar("right", BODY, d)
    assert bare.drafts == [] and set(bare.interfaces) == {"front_proj", "back_proj"}
    keys = {
        "Turtle": {"front", "back", "bottom"},
        "SimpleLapel": {"back", "bottom"},
        "Hood2Panels": {"back", "bottom"},
    }
    for style, extra in keys.items():
        d["collar"]["component"] = {**d["collar"]["component"], "style": style}
        part = build_collar("left", BODY, d)
        assert set(part.interfaces) == {"front_proj", "back_proj"} | extra
        assert all(dr.name.startswith("left_") for dr in part.drafts)
        # the collar's bottom is as long as the two necklines it is sewn to
        necks = sum(
            s.length() for k in ("front_proj", "back_proj") for s in part.interfaces[k].segs
        )
        assert part.interfaces["bottom"].lengths().sum() == pytest.approx(necks, rel=0.02)


def test_match_tangents_meets_its_targets():
    seg = cubic([-10.0, -8.0], [0.0, 0.0], (0.3, -0.2), (0.6, 0.2))
    out = match_tangents(seg, (1.0, 0.0), (1.0, 0.0), 16.0)
    assert np.allclose(out.start, seg.start)
    assert out.length() == pytest.approx(16.0, abs=0.3)
    cp = out.controls()
    for a, b in ((cp[0], cp[1]), (cp[2], cp[3])):
        t = (b - a) / np.hypot(*(b - a))
        assert t[0] > 0.95  # leaves and arrives nearly horizontally


def test_mirrored_left_collar_matches_reference(family):
    """The left half's collar is the right one built under ``left_`` names and
    mirrored (GarmentCode's ``BodiceHalf(...).mirror()``)."""
    for rec, d, right, ref in family:
        if d["collar"]["component"]["style"] == "Hood2Panels":
            part = copy.deepcopy(right)  # the same fit; the hood's curves take long
            for dr in part.drafts:
                dr.name = dr.name.replace("right_", "left_")
        else:
            adjusted = adjust_collar_params(BODY, d, *_torso_measures(BODY, d))
            part = build_collar("left", BODY, adjusted)
        part.mirror()
        for dr in part.drafts:
            p, q = dr.to_panel(), ref.panels[dr.name]
            qv, kinds, _ = _merged(q)
            assert [e.kind for e in p.edges] == kinds, (rec["id"], dr.name)
            assert p.rotation == pytest.approx(q.rotation, abs=1e-9), (rec["id"], dr.name)
            assert p.translation == pytest.approx(q.translation, abs=1e-9), (rec["id"], dr.name)
            pv = np.asarray(p.vertices)
            err = np.abs((pv - pv[0]) - (qv - qv[0])).max(axis=1)
            fixed = [0, 1, 2] if dr.name.endswith("_hood") else slice(None)
            assert err[fixed].max() < 1e-9, (rec["id"], dr.name)
