"""The evaluation metrics on known cases, every expected value worked out by hand.

The base pattern ``BASE`` has three straight-edged panels:

- ``front``: a 10 x 10 square, vertices (0,0) (10,0) (10,10) (0,10), at
  translation (-5, 100, 10), no rotation;
- ``back``: the same square at (-5, 100, -10);
- ``belt``: a 20 x 4 rectangle at (-10, 110, 0);

and three stitches: (front 1, back 3), (front 3, back 1), (belt 0, front 2).
A square's 2E+1 = 9 points are its 4 corners, the 4 edge midpoints and the first
corner again; its universal translation is the top mid-point (5, 10) of its box,
placed.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from aipparel.evaluate import ALIASES, compare, failure, match_panels, report, summarize
from aipparel.evaluate.features import (
    curvature_point,
    panel_points,
    pattern_features,
    shape_samples,
)
from aipparel.evaluate.matching import hungarian_cost
from aipparel.pattern.spec import Circle, Cubic, Edge, Panel, Pattern, Quadratic, Stitch, StitchSide

SQUARE = ((0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0))
LOOP4 = tuple(Edge(i, (i + 1) % 4) for i in range(4))


def _stitch(a: str, i: int, b: str, j: int) -> Stitch:
    return Stitch(StitchSide(a, i), StitchSide(b, j))


def base() -> Pattern:
    panels = {
        "front": Panel("front", SQUARE, LOOP4, (-5.0, 100.0, 10.0), (0.0, 0.0, 0.0)),
        "back": Panel("back", SQUARE, LOOP4, (-5.0, 100.0, -10.0), (0.0, 0.0, 0.0)),
        "belt": Panel(
            "belt",
            ((0.0, 0.0), (20.0, 0.0), (20.0, 4.0), (0.0, 4.0)),
            LOOP4,
            (-10.0, 110.0, 0.0),
            (0.0, 0.0, 0.0),
        ),
    }
    stitches = (_stitch("front", 1, "back", 3), _stitch("front", 3, "back", 1))
    stitches += (_stitch("belt", 0, "front", 2),)
    return Pattern(panels, stitches, ("front", "back", "belt"))


BASE = base()


def with_panel(pattern: Pattern, name: str, **changes) -> Pattern:
    panels = dict(pattern.panels)
    panels[name] = replace(panels[name], **changes)
    return pattern.replace(panels=panels)


def renamed(pattern: Pattern, old: str, new: str) -> Pattern:
    """The same pattern with one panel renamed, its stitches and panel order following."""

    def side(s: StitchSide) -> StitchSide:
        return StitchSide(new if s.panel == old else s.panel, s.edge)

    panels = {
        (new if n == old else n): replace(p, name=new if n == old else n)
        for n, p in pattern.panels.items()
    }
    stitches = tuple(Stitch(side(s.a), side(s.b), s.right_wrong) for s in pattern.stitches)
    order = tuple(new if n == old else n for n in pattern.panel_order or ())
    return pattern.replace(panels=panels, stitches=stitches, panel_order=order)


# --------------------------------------------------------------------------- features


def test_curvature_points_by_edge_type():
    s, e = (0.0, 0.0), (10.0, 0.0)
    np.testing.assert_allclose(curvature_point(s, e, None), [5, 0])
    # control (u, v) = (0.5, 0.2): start + 0.5 (10, 0) + 0.2 (0, 10)
    np.testing.assert_allclose(curvature_point(s, e, Quadratic((0.5, 0.2))), [5, 2])
    # controls (2.5, 4), (7.5, 4): B(1/2) = (P0 + 3 P1 + 3 P2 + P3) / 8 = (5, 3)
    np.testing.assert_allclose(curvature_point(s, e, Cubic((0.25, 0.4), (0.75, 0.4))), [5, 3])
    # radius = half the chord: a half circle bulging right of +x, i.e. down, apex (5, -5)
    np.testing.assert_allclose(curvature_point(s, e, Circle(5.0, False, True)), [5, -5], atol=1e-12)
    np.testing.assert_allclose(curvature_point(s, s, Circle(5.0, False, True)), [0, 0])


def test_square_gives_nine_points():
    pts = panel_points(BASE.panels["front"])
    expected = [[0, 0], [5, 0], [10, 0], [10, 5], [10, 10], [5, 10], [0, 10], [0, 5], [0, 0]]
    np.testing.assert_array_equal(pts, expected)


def test_features_centre_points_and_place_the_box_top():
    f = pattern_features(BASE)
    assert list(f) == ["front", "back", "belt"]
    np.testing.assert_allclose(f["front"].points.mean(axis=0), [0, 0], atol=1e-12)
    np.testing.assert_allclose(f["front"].translation, [0, 110, 10])  # (5, 10) + (-5, 100, 10)
    np.testing.assert_allclose(f["front"].quaternion, [0, 0, 0, 1])
    assert f["belt"].n_edges == 4


def test_shape_samples_are_evenly_spaced_and_centred():
    outline = panel_points(BASE.panels["front"])  # perimeter 40: one sample per 1.25 cm
    s = shape_samples([outline, outline[::-1]], k=32)
    assert s.shape == (2, 32, 2)
    np.testing.assert_allclose(s[0, 0], np.array([0, 0]) - [5, 5])
    np.testing.assert_allclose(s[0, 1], np.array([1.25, 0]) - [5, 5])
    np.testing.assert_allclose(s[0, 8], np.array([10, 0]) - [5, 5])
    np.testing.assert_allclose(s.mean(axis=1), 0, atol=1e-12)


# --------------------------------------------------------------------------- one pair


@pytest.mark.parametrize("match", ["name", "position", "hungarian"])
def test_identical_patterns_score_perfectly(match):
    m = compare(BASE, BASE, match)
    assert m.status == "ok" and m.match == match
    assert m.panel_count_correct and m.edge_acc == 1.0
    assert (m.panel_l2, m.rot_l2, m.transl_l2) == (0.0, 0.0, 0.0)
    assert (m.stitch_acc, m.stitch_precision, m.stitch_f1) == (1.0, 1.0, 1.0)
    assert m.panels_matched == 3 and m.panel_l2_pairs == 3 and m.panel_l2_excluded == 0
    assert m.valid


def test_uniform_vertex_shift_leaves_panel_l2_and_moves_transl():
    """Every vertex of front moved by (3, 4): the centred shape is unchanged (Panel L2
    0), the placed panel moves by (3, 4, 0), |.| = 5 cm, on one panel of three."""
    moved = tuple((x + 3.0, y + 4.0) for x, y in SQUARE)
    m = compare(with_panel(BASE, "front", vertices=moved), BASE)
    assert m.panel_l2 == pytest.approx(0.0, abs=1e-12)
    assert m.transl_l2 == pytest.approx(5.0 / 3, rel=1e-12)
    assert m.rot_l2 == 0.0 and m.edge_acc == 1.0 and m.stitch_acc == 1.0


def test_one_vertex_moved_gives_hand_computed_panel_l2():
    """Vertex 2 of front moved by d = (3, 4), |d| = 5. Of the 9 points, v2 moves by
    d and the midpoints on either side by d/2, so the mean moves by 2d/9. Residual
    distances: 6 points 10/9, v2 35/9, two midpoints 25/18. Mean = 120/81 cm, on
    one panel of three. The box grows to 13 x 14: its top mid-point (6.5, 14)
    moves by (1.5, 4) from (5, 10)."""
    verts = list(SQUARE)
    verts[2] = (13.0, 14.0)
    m = compare(with_panel(BASE, "front", vertices=tuple(verts)), BASE)
    assert m.panel_l2 == pytest.approx((120 / 81) / 3, rel=1e-12)
    assert m.transl_l2 == pytest.approx(math.sqrt(1.5**2 + 4**2) / 3, rel=1e-12)
    assert m.rot_l2 == 0.0 and m.edge_acc == 1.0 and m.stitch_acc == 1.0


def test_rotation_about_placement_gives_quaternion_distance():
    """back turned 90 degrees about y: q = (0, sin 45, 0, cos 45) against (0, 0, 0, 1),
    |q - 1| = sqrt(2 - 2 cos 45) = sqrt(2 - sqrt 2). Its box top (5, 10, 0) goes to
    (0, 10, -5): the universal translation moves 5 sqrt 2."""
    m = compare(with_panel(BASE, "back", rotation=(0.0, 90.0, 0.0)), BASE)
    assert m.rot_l2 == pytest.approx(math.sqrt(2 - math.sqrt(2)) / 3, rel=1e-12)
    assert m.transl_l2 == pytest.approx(5 * math.sqrt(2) / 3, rel=1e-12)
    assert m.panel_l2 == 0.0 and m.edge_acc == 1.0 and m.stitch_acc == 1.0


def test_rotation_sign_does_not_matter():
    """360 degrees about x is the identity rotation; its quaternion may come out as
    -1, which the min over the sign must treat as 1."""
    m = compare(with_panel(BASE, "back", rotation=(360.0, 0.0, 0.0)), BASE)
    assert m.rot_l2 == pytest.approx(0.0, abs=1e-12)


def test_translation_shift_gives_the_shift():
    shifted = BASE.replace(
        panels={
            n: replace(
                p, translation=tuple(t + d for t, d in zip(p.translation, (1, 2, 2), strict=True))
            )
            for n, p in BASE.panels.items()
        }
    )
    m = compare(shifted, BASE)
    assert m.transl_l2 == pytest.approx(3.0, rel=1e-12)
    assert (m.panel_l2, m.rot_l2, m.stitch_acc, m.edge_acc) == (0.0, 0.0, 1.0, 1.0)


def test_dropped_panel():
    """belt (and its stitch) dropped: the counts differ, so #Panel Acc 0 and no L2 or
    stitch metric; both remaining panels match by name with the right edge count."""
    pred = BASE.replace(
        panels={n: p for n, p in BASE.panels.items() if n != "belt"},
        stitches=BASE.stitches[:2],
        panel_order=("front", "back"),
    )
    m = compare(pred, BASE)
    assert not m.panel_count_correct and m.edge_acc == 1.0
    assert m.panel_l2 is m.rot_l2 is m.transl_l2 is None
    assert m.stitch_acc is m.stitch_precision is m.stitch_f1 is None
    assert (m.panels_pred, m.panels_gt, m.panels_matched) == (2, 3, 2)
    summary = summarize([m])["metrics"]
    assert summary["accuracy"] == 0.0 and summary["panel_l2"] is None


def test_renamed_panel_under_name_and_hungarian():
    """belt renamed: by name, 2 of 3 predicted panels match (#Edge Acc 2/3); the belt's
    stitch is lost on both sides (recall 2/3, precision 2/3, F1 4/6). The
    Hungarian matching, which ignores names, finds it again."""
    pred = renamed(BASE, "belt", "waistband")
    m = compare(pred, BASE, "name")
    assert m.panel_count_correct and m.edge_acc == pytest.approx(2 / 3)
    assert (m.panel_l2, m.rot_l2, m.transl_l2) == (0.0, 0.0, 0.0)
    assert m.panel_l2_pairs == 2
    assert m.stitch_acc == pytest.approx(2 / 3) and m.stitch_precision == pytest.approx(2 / 3)
    assert m.stitch_f1 == pytest.approx(2 / 3)
    h = compare(pred, BASE, "hungarian")
    assert h.edge_acc == 1.0 and h.stitch_acc == 1.0 and h.stitch_precision == 1.0
    assert (h.panel_l2, h.rot_l2, h.transl_l2) == (0.0, 0.0, 0.0)


def test_removed_stitch():
    m = compare(BASE.replace(stitches=BASE.stitches[:2]), BASE)
    assert m.stitch_acc == pytest.approx(2 / 3) and m.stitch_precision == 1.0
    assert m.stitch_f1 == pytest.approx(2 * 2 / (2 + 3))
    assert (m.stitches_reproduced, m.stitches_pred, m.stitches_gt) == (2, 2, 3)
    assert (m.panel_l2, m.rot_l2, m.transl_l2, m.edge_acc) == (0.0, 0.0, 0.0, 1.0)
    assert m.panel_count_correct and m.valid


def test_extra_stitch():
    """An extra stitch between two free edges (back 2, belt 2): recall stays 1,
    precision 3/4, F1 2*3 / (4 + 3)."""
    m = compare(BASE.replace(stitches=BASE.stitches + (_stitch("back", 2, "belt", 2),)), BASE)
    assert m.stitch_acc == 1.0 and m.stitch_precision == pytest.approx(3 / 4)
    assert m.stitch_f1 == pytest.approx(6 / 7)
    assert (m.panel_l2, m.rot_l2, m.transl_l2, m.edge_acc) == (0.0, 0.0, 0.0, 1.0)
    assert m.valid


def test_stitch_sides_are_order_free_and_right_wrong_ignored():
    flipped = tuple(Stitch(s.b, s.a, right_wrong=True) for s in BASE.stitches)
    m = compare(BASE.replace(stitches=flipped), BASE)
    assert m.stitch_acc == 1.0 and m.stitch_precision == 1.0


def test_edge_count_mismatch_is_left_out_of_panel_l2_and_counted():
    """front as a triangle: it still matches by name but with 3 edges against 4, so
    it costs #Edge Acc 1/3 and is not compared point by point."""
    tri = Panel(
        "front", SQUARE[:3], tuple(Edge(i, (i + 1) % 3) for i in range(3)), (-5.0, 100.0, 10.0)
    )
    pred = BASE.replace(panels={**BASE.panels, "front": tri}, stitches=())
    m = compare(pred, BASE)
    assert m.edge_acc == pytest.approx(2 / 3)
    assert m.panel_l2 == 0.0 and m.panel_l2_pairs == 2 and m.panel_l2_excluded == 1
    assert m.rot_l2 == 0.0 and m.transl_l2 == 0.0  # the box top of the triangle is still (5, 10)
    assert m.stitch_acc == 0.0 and m.stitch_precision is None and m.stitch_f1 == 0.0


def test_position_matching_follows_panel_order():
    """Predicted order (back, front, belt) against (front, back, belt): by position
    front is compared with back and back with front. Same shapes, 20 cm apart in z
    (Transl L2 (20 + 20 + 0) / 3); the two side seams map onto each other, the
    belt seam lands on back 2 (recall 2/3)."""
    pred = BASE.replace(panel_order=("back", "front", "belt"))
    assert match_panels(pred, BASE, "position") == [
        ("back", "front"),
        ("front", "back"),
        ("belt", "belt"),
    ]
    m = compare(pred, BASE, "position")
    assert m.edge_acc == 1.0 and m.panel_l2 == 0.0
    assert m.transl_l2 == pytest.approx(40 / 3)
    assert m.stitch_acc == pytest.approx(2 / 3)
    assert compare(pred, BASE, "name").transl_l2 == 0.0


def test_hungarian_recovers_shuffled_renamed_panels():
    pred = renamed(renamed(renamed(BASE, "front", "p2"), "back", "p0"), "belt", "p1")
    pred = pred.replace(panel_order=("p0", "p1", "p2"))
    assert match_panels(pred, BASE, "hungarian") == [
        ("p2", "front"),
        ("p0", "back"),
        ("p1", "belt"),
    ]
    assert compare(pred, BASE, "name").edge_acc == 0.0
    m = compare(pred, BASE, "hungarian")
    assert m.edge_acc == 1.0 and m.stitch_acc == 1.0 and m.transl_l2 == 0.0


def test_hungarian_cost_terms():
    """front against back: same shape, universal translations 20 cm apart; front
    against belt: 0 edges of difference, shapes differ."""
    f = pattern_features(BASE)
    cost = hungarian_cost([f["front"]], [f["front"], f["back"], f["belt"]])
    assert cost[0, 0] == 0.0
    assert cost[0, 1] == pytest.approx(20.0)
    assert cost[0, 2] > 0.0
    tri = Panel("t", SQUARE[:3], tuple(Edge(i, (i + 1) % 3) for i in range(3)), (-5.0, 100.0, 10.0))
    (tf,) = pattern_features(Pattern({"t": tri})).values()
    assert hungarian_cost([tf], [f["front"]])[0, 0] > 10.0  # 10 cm per edge of difference


def test_unequal_counts_under_hungarian_leave_extra_panels_unmatched():
    extra = Panel("extra", SQUARE, LOOP4, (50.0, 0.0, 0.0))
    pred = BASE.replace(panels={**BASE.panels, "extra": extra})
    m = compare(pred, BASE, "hungarian")
    assert m.panels_matched == 3 and m.edge_acc == pytest.approx(3 / 4)
    assert not m.panel_count_correct and m.panel_l2 is None


def test_empty_prediction_counts_as_wrong():
    m = compare(Pattern({}), BASE)
    assert m.status == "empty" and not m.panel_count_correct and m.edge_acc == 0.0
    assert not m.valid and m.panel_l2 is None


def test_degenerate_prediction_is_scored_not_raised():
    """A zero-length arc and a panel without edges: geometry must not raise."""
    bad = Panel(
        "front",
        ((0.0, 0.0), (0.0, 0.0), (10.0, 10.0), (0.0, 10.0)),
        (Edge(0, 1, Circle(3.0, False, True)), Edge(1, 2), Edge(2, 3), Edge(3, 0)),
        (-5.0, 100.0, 10.0),
    )
    empty = Panel("back", (), ())
    pred = BASE.replace(panels={**BASE.panels, "front": bad, "back": empty}, stitches=())
    m = compare(pred, BASE)
    assert not m.valid and m.panel_count_correct
    assert m.edge_acc == pytest.approx(2 / 3) and m.panel_l2_excluded == 1
    assert math.isfinite(m.panel_l2) and math.isfinite(m.transl_l2)


def test_unknown_policy_is_refused():
    with pytest.raises(ValueError, match="unknown panel matching"):
        compare(BASE, BASE, "slots")


# --------------------------------------------------------------------------- data set


def _drop_belt() -> Pattern:
    return BASE.replace(
        panels={n: p for n, p in BASE.panels.items() if n != "belt"},
        stitches=BASE.stitches[:2],
        panel_order=("front", "back"),
    )


def test_failures_count_as_wrong_and_l2_means_count_their_samples():
    samples = [
        compare(BASE, BASE, id="a"),
        failure(BASE, "missing", "no prediction", id="b"),
        failure(BASE, "undecodable", "bad JSON", id="c"),
        compare(Pattern({}), BASE, id="d"),
    ]
    r = report(samples, "name")
    m, c = r["metrics"], r["counts"]
    assert m["panel_acc"] == 0.25 and m["edge_acc"] == 0.25 and m["accuracy"] == 0.0625
    assert m["validity"] == 0.25
    assert m["panel_l2"] == 0.0 and c["panel_l2"] == 1 and c["samples"] == 4
    assert m["stitch_acc"] == 1.0 and c["stitch_acc"] == 1
    assert r["failures"] == {"empty": 1, "undecodable": 1, "missing": 1}
    assert r["per_sample"][2]["reason"] == "bad JSON"
    assert r["match"] == "name" and "name" in r["match_description"]


def test_accuracy_is_the_product_of_the_data_set_means():
    """Renamed (#Panel 1, #Edge 2/3) and dropped (#Panel 0, #Edge 1): means 1/2 and
    5/6, Accuracy 5/12 (not the mean of per-sample products, 1/3)."""
    samples = [compare(renamed(BASE, "belt", "x"), BASE), compare(_drop_belt(), BASE)]
    m = summarize(samples)["metrics"]
    assert m["panel_acc"] == 0.5 and m["edge_acc"] == pytest.approx(5 / 6)
    assert m["accuracy"] == pytest.approx(5 / 12)


def test_l2_means_are_over_samples_where_defined():
    verts = list(SQUARE)
    verts[2] = (13.0, 14.0)
    samples = [
        compare(with_panel(BASE, "front", vertices=tuple(verts)), BASE),  # Panel L2 40/81
        compare(BASE, BASE),  # 0
        compare(_drop_belt(), BASE),  # undefined
    ]
    r = summarize(samples)
    assert r["metrics"]["panel_l2"] == pytest.approx(20 / 81)
    assert r["counts"]["panel_l2"] == 2 and r["counts"]["transl_l2"] == 2


def test_breakdown_by_task_and_garment_type():
    samples = [
        compare(BASE, BASE, task="image", garment_type="Shirt"),
        compare(_drop_belt(), BASE, task="image", garment_type="Pants"),
        compare(BASE, BASE, task="text"),
    ]
    r = report(samples, "name")
    assert set(r["by_task"]) == {"image", "text"}
    assert r["by_task"]["image"]["metrics"]["panel_acc"] == 0.5
    assert r["by_task"]["image"]["counts"]["samples"] == 2
    assert r["by_task"]["text"]["metrics"]["accuracy"] == 1.0
    assert set(r["by_garment_type"]) == {"Pants", "Shirt", "(none)"}
    assert r["by_garment_type"]["Pants"]["metrics"]["panel_acc"] == 0.0
    plain = report([compare(BASE, BASE)], "name")
    assert "by_task" not in plain and "by_garment_type" not in plain


def test_neuraltailor_aliases_carry_the_same_numbers():
    verts = list(SQUARE)
    verts[2] = (13.0, 14.0)
    r = report(
        [compare(with_panel(BASE, "back", vertices=tuple(verts), rotation=(0, 30, 0)), BASE)],
        "name",
    )
    m = r["metrics"]
    assert set(ALIASES) == {
        "panel_shape_l2",
        "num_panels_accuracy",
        "num_edges_accuracy",
        "rotation_l2",
        "translation_l2",
    }
    for alias, key in ALIASES.items():
        assert m[alias] == m[key]
    assert m["panel_shape_l2"] > 0 and m["rotation_l2"] > 0 and m["translation_l2"] > 0
    assert r["aliases"] == ALIASES
    for g in report([compare(BASE, BASE, task="t")], "name")["by_task"].values():
        assert g["metrics"]["num_panels_accuracy"] == 1.0


def test_empty_data_set():
    r = report([], "hungarian")
    assert (
        r["samples"] == 0 and r["metrics"]["panel_acc"] is None and r["metrics"]["accuracy"] is None
    )
