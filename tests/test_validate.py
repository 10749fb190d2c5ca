"""Validation findings on hand-made patterns with known answers."""

from __future__ import annotations

import dataclasses

import pytest

from aipparel.demo import flared_skirt
from aipparel.pattern import Edge, Panel, Pattern, Stitch, StitchSide, is_valid, validate
from aipparel.pattern.validate import FOLD_FRACTION, fold_share


def _codes(pattern: Pattern) -> dict[str, list]:
    out: dict[str, list] = {}
    for f in validate(pattern):
        out.setdefault(f.code, []).append(f)
    return out


def _st(a: str, i: int, b: str, j: int) -> Stitch:
    return Stitch(StitchSide(a, i), StitchSide(b, j))


def _rect(name: str, w: float, h: float, z: float = 10.0) -> Panel:
    verts = ((0.0, 0.0), (w, 0.0), (w, h), (0.0, h))
    return Panel(name, verts, tuple(Edge(i, (i + 1) % 4) for i in range(4)), (0.0, 0.0, z))


def test_the_demo_skirt_is_clean():
    assert validate(flared_skirt()) == []


def test_stitch_paths_count_every_stitch_even_dangling_ones():
    a, b = _rect("a", 10, 10), _rect("b", 10, 10)
    pattern = Pattern(
        {"a": a, "b": b}, (_st("a", 0, "zz", 0), _st("a", 1, "b", 3), _st("a", 1, "b", 1))
    )
    codes = _codes(pattern)
    assert [f.path for f in codes["stitch_missing_panel"]] == ["stitches[0][1].panel"]
    (dup,) = codes["edge_in_two_stitches"]
    assert dup.path == "stitches[2][0]" and dup.panel == "a" and dup.edge == 1
    assert not is_valid(validate(pattern))


def test_length_mismatch_gives_the_ratio():
    a, b = _rect("a", 10, 20), _rect("b", 10, 26)
    codes = _codes(Pattern({"a": a, "b": b}, (_st("a", 1, "b", 3),)))  # 20 cm vs 26 cm
    (f,) = codes["stitch_length_mismatch"]
    assert f.severity == "warning" and "ratio 1.300" in f.message
    small = Pattern(
        {"a": a, "b": _rect("b", 10, 20.8)}, (_st("a", 1, "b", 3),)
    )  # 4% off: no warning
    assert "stitch_length_mismatch" not in _codes(small)


def test_inverted_orientation_is_a_warning():
    skirt = flared_skirt()
    front = skirt.panels["skirt_front"]
    n = len(front.vertices)
    reversed_verts = tuple(front.vertices[(-k) % n] for k in range(n))  # same outline, clockwise
    flipped = dataclasses.replace(
        front, vertices=reversed_verts, edges=tuple(Edge(k, (k + 1) % n) for k in range(n))
    )
    codes = _codes(skirt.replace(panels={**skirt.panels, "skirt_front": flipped}))
    (f,) = codes["inverted_orientation"]
    assert f.panel == "skirt_front" and f.severity == "warning"


def test_bow_tie_and_a_poking_notch_are_errors():
    verts = ((0.0, 0.0), (10.0, 10.0), (10.0, 0.0), (0.0, 10.0))
    bow = Panel("bow", verts, tuple(Edge(i, (i + 1) % 4) for i in range(4)), (0.0, 0.0, 10.0))
    (f,) = _codes(Pattern({"bow": bow}))["self_intersection"]
    assert f.severity == "error" and "edges 0 and 2 cross" in f.message
    # a notch whose tip pokes 1 mm past the opposite side of a 100 cm^2 square:
    # a 0.005 cm^2 fold, but its edges cross (GarmentCode refuses it too)
    verts = (
        (0.0, 0.0),
        (10.0, 0.0),
        (10.0, 10.0),
        (5.2, 10.0),
        (5.0, -0.1),
        (4.8, 10.0),
        (0.0, 10.0),
    )
    notch = Panel("g", verts, tuple(Edge(i, (i + 1) % 7) for i in range(7)), (0.0, 0.0, 10.0))
    (f,) = _codes(Pattern({"g": notch}))["self_intersection"]
    assert f.severity == "error" and "edges 0 and 3 cross" in f.message
    # the share folded over: a bow tie's two triangles (25 cm^2 each) cover 50 cm^2
    # and its signed area cancels, so half of it is folded; the notch's 0.005 cm^2
    assert fold_share(bow) == pytest.approx(0.5)
    assert 0 < fold_share(notch) < FOLD_FRACTION
    assert fold_share(_rect("r", 10, 10)) == 0.0


def test_unlocated_crossings_give_the_same_codes():
    verts = ((0.0, 0.0), (10.0, 10.0), (10.0, 0.0), (0.0, 10.0))
    bow = Panel("bow", verts, tuple(Edge(i, (i + 1) % 4) for i in range(4)), (0.0, 0.0, 10.0))
    pattern = Pattern({"bow": bow, "r": _rect("r", 10, 10)})
    located, unlocated = validate(pattern), validate(pattern, locate=False)
    assert [f.code for f in located] == [f.code for f in unlocated]
    (f,) = [f for f in unlocated if f.code == "self_intersection"]
    assert f.panel == "bow" and f.edge == 0 and "edges 0 and 2 cross" in f.message


def test_panel_order_findings():
    a = _rect("a", 10, 10)
    pattern = Pattern({"a": a, "b": _rect("b", 5, 5)}, (), ("a", "a", "ghost"))
    codes = _codes(pattern)
    assert codes["panel_order_duplicate"][0].path == "panel_order[1]"
    assert codes["panel_order_unknown"][0].path == "panel_order[2]"
    assert codes["panel_order_missing"][0].severity == "warning"
    assert pattern.ordered_panel_names() == ["a", "b"]


@pytest.mark.parametrize(
    ("radius", "code"), [(4.99, "arc_radius_too_small"), (5.0, None), (50.0, None)]
)
def test_arc_radius_against_half_chord(radius, code):
    from aipparel.pattern import Circle

    p = _rect("a", 10, 10)
    edges = (Edge(0, 1, Circle(radius, False, True)),) + p.edges[1:]
    codes = _codes(Pattern({"a": dataclasses.replace(p, edges=edges)}))
    assert (code in codes) if code else ("arc_radius_too_small" not in codes)


def test_errors_only_mode_finds_the_same_errors():
    from aipparel.pattern.validate import pattern_is_valid

    a, b = _rect("a", 10, 10), _rect("b", 10, 26)
    verts = ((0.0, 0.0), (10.0, 10.0), (10.0, 0.0), (0.0, 10.0))
    bow = Panel("bow", verts, tuple(Edge(i, (i + 1) % 4) for i in range(4)), (0.0, 0.0, 10.0))
    cases = [
        Pattern({"a": a, "b": b}, (_st("a", 1, "b", 3),)),  # a warning only
        Pattern({"a": a, "b": b}, (_st("a", 1, "b", 3), _st("a", 1, "b", 1))),
        Pattern({"bow": bow}),
        flared_skirt(),
    ]
    for pattern in cases:
        full = validate(pattern)
        fast = validate(pattern, warnings=False)
        assert [f for f in full if f.severity == "error"] == [
            f for f in fast if f.severity == "error"
        ]
        assert "stitch_length_mismatch" not in {f.code for f in fast}
        assert pattern_is_valid(pattern) == is_valid(full)
