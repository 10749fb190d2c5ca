"""Self-intersection: the builder and ``validate`` judge crossing edges as
GarmentCode's sampler does.

GarmentCode drops a sampled design when any panel's edges cross
(``Panel.is_self_intersecting``: every pair of edges intersected, arcs as 11
chords, a meeting at the vertex two edges share not counted). The reference
data's designs come from ``random.seed(1)`` and ``random.seed(2)``, and
``sample(space, random.Random(seed))`` repeats GarmentCode's random calls, so
the attempts between two accepted reference ids are the designs GarmentCode
refused (3,326 attempts, 1,500 accepted; ``docs/patterns.md``).
"""

from __future__ import annotations

import dataclasses
import importlib
import random
import string

import numpy as np
import pytest

from aipparel.garments import DesignSpace, sample
from aipparel.garments.builder import GarmentError, build_values
from aipparel.pattern import Circle, Edge, Panel, Pattern, Quadratic, from_spec, validate

V = importlib.import_module("aipparel.pattern.validate")

#: the characters of GarmentCode's pattern ids (``rand_`` and ten of them)
ID_CHARS = string.ascii_uppercase + string.digits
#: attempts of seed 1 (of its first 200) that GarmentCode refused for crossing
#: edges and the builder used to accept (their folds were under 0.5% of the panel)
KNOWN_CROSSINGS = (40, 110, 140, 141, 151, 168, 178, 182, 187)


def _codes(pattern: Pattern) -> dict[str, list]:
    out: dict[str, list] = {}
    for f in validate(pattern):
        out.setdefault(f.code, []).append(f)
    return out


def _loop(name: str, verts, curves=None) -> Panel:
    curves = curves or {}
    n = len(verts)
    edges = tuple(Edge(i, (i + 1) % n, curves.get(i)) for i in range(n))
    return Panel(name, tuple(verts), edges, (0.0, 0.0, 10.0))


# --------------------------------------------------------------------------- synthetic panels


def test_two_crossing_edges_are_an_error():
    bow = _loop("bow", ((0.0, 0.0), (10.0, 10.0), (10.0, 0.0), (0.0, 10.0)))
    (f,) = _codes(Pattern({"bow": bow}))["self_intersection"]
    assert f.severity == "error" and f.panel == "bow"
    assert "edges 0 and 2 cross" in f.message and f.path == "panels.bow.edges[0]"


def test_a_notch_poking_1_mm_through_the_opposite_side_is_an_error():
    # its fold is a 0.005 cm^2 sliver of a 100 cm^2 panel, but the edges cross
    verts = (
        (0.0, 0.0),
        (10.0, 0.0),
        (10.0, 10.0),
        (5.2, 10.0),
        (5.0, -0.1),
        (4.8, 10.0),
        (0.0, 10.0),
    )
    panel = _loop("g", verts)
    assert 0 < V.fold_share(panel) < V.FOLD_FRACTION
    (f,) = _codes(Pattern({"g": panel}))["self_intersection"]
    assert "edges 0 and 3 cross" in f.message


def _arc_notch(depth: float) -> Panel:
    """A square whose bottom is an arc bulging 0.25 cm into it, and a notch from
    the top whose tip is ``depth`` cm below the arc's middle."""
    apex = 50.0 - np.sqrt(50.0**2 - 25.0)
    verts = (
        (0.0, 0.0),
        (10.0, 0.0),
        (10.0, 10.0),
        (5.2, 10.0),
        (5.0, apex - depth),
        (4.8, 10.0),
        (0.0, 10.0),
    )
    return _loop("a", verts, {0: Circle(50.0, False, False)})


def test_a_curve_grazing_its_neighbour_is_only_a_warning():
    # 0.001 cm past the arc, above its chords: GarmentCode's test does not see it
    codes = _codes(Pattern({"a": _arc_notch(0.001)}))
    assert "self_intersection" not in codes
    (f,) = codes["outline_sliver"]
    assert f.severity == "warning" and "no crossing by GarmentCode's test" in f.message
    # 0.01 cm past it, the tip crosses a chord as well
    (f,) = _codes(Pattern({"a": _arc_notch(0.01)}))["self_intersection"]
    assert "edges 0 and 3 cross" in f.message
    # short of the arc: nothing
    assert validate(Pattern({"a": _arc_notch(-0.01)})) == []


def test_beziers_crossing_a_line_and_each_other():
    # a square's bottom as a quadratic leaving its corner up and to the left
    # (control at (-3, 4)): it crosses the left side at (0, 1.875)
    sq = ((0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0))
    bulge = _loop("q", sq, {0: Quadratic((-0.3, 0.4))})
    (f,) = _codes(Pattern({"q": bulge}))["self_intersection"]
    assert "edges 0 and 3 cross" in f.message
    # bulging inside only, it touches its neighbours at the shared corners only
    assert validate(Pattern({"q": _loop("q", sq, {0: Quadratic((0.5, 0.2))})})) == []
    # two Beziers that meet at a corner and nowhere else; then two that cross
    tri = ((0.0, 0.0), (10.0, 0.0), (5.0, 8.0))
    soft = {0: Quadratic((0.5, -0.1)), 1: Quadratic((0.5, -0.1))}
    assert validate(Pattern({"t": _loop("t", tri, soft)})) == []
    crossing = {0: Quadratic((0.5, -0.1)), 1: Quadratic((0.2, 0.9))}
    (f,) = _codes(Pattern({"t": _loop("t", tri, crossing)}))["self_intersection"]
    assert "edges 0 and 1 cross" in f.message


def test_adjacent_collinear_edges_and_split_arcs_do_not_cross():
    # a straight edge split in three and an arc split in two stay one outline
    verts = (
        (0.0, 0.0),
        (3.0, 0.0),
        (7.0, 0.0),
        (10.0, 0.0),
        (10.0, 10.0),
        (5.0, 10.0),
        (0.0, 10.0),
    )
    curves = {4: Circle(6.0, False, False), 5: Circle(6.0, False, False)}
    assert V.crossing_edges(_loop("c", verts, curves)) is None


def test_compiled_line_test_matches_numpy():
    rng = np.random.default_rng(7)
    for n in (2, 5, 12, 40):
        for _ in range(50):
            lines = rng.uniform(-10, 10, (n, 4))
            if rng.random() < 0.5:  # a chain: consecutive pieces share their ends
                pts = rng.uniform(-10, 10, (n + 1, 2))
                lines = np.hstack([pts[:-1], pts[1:]])
            assert V._lines_cross(lines) == V.lines_cross_numpy(lines)


def test_unlocated_crossings_name_their_edges_too():
    bow = _loop("bow", ((0.0, 0.0), (10.0, 10.0), (10.0, 0.0), (0.0, 10.0)))
    pattern = Pattern({"bow": bow})
    assert validate(pattern) == validate(pattern, locate=False)
    sliver = Pattern({"a": _arc_notch(0.001)})
    located, unlocated = validate(sliver), validate(sliver, locate=False)
    assert [f.code for f in located] == [f.code for f in unlocated] == ["outline_sliver"]
    assert unlocated[0].edge is None and located[0].edge is not None


# --------------------------------------------------------------------------- GarmentCode's verdicts


@pytest.mark.reference
def test_garmentcode_output_has_no_crossing(reference_records):
    """None of GarmentCode's 1,500 accepted patterns (15,391 panels) crosses by
    the test, and none is a self_intersection error."""
    crossing = []
    for rec in reference_records:
        pattern = from_spec(rec["specification"])
        crossing += [(rec["id"], n) for n, p in pattern.panels.items() if V.crossing_edges(p)]
    assert len(reference_records) == 1500 and crossing == []


def _attempts(seed: int, count: int, reference_ids: list[str]) -> list[tuple[int, dict, bool]]:
    """GarmentCode's first ``count`` sampling attempts for ``seed``: (attempt
    number, design, whether GarmentCode accepted it)."""
    space = DesignSpace.default()
    rng = random.Random(seed)
    out, k = [], 0
    for attempt in range(1, count + 1):
        design = sample(space, rng)
        name = "rand_" + "".join(rng.choices(ID_CHARS, k=10))
        accepted = k < len(reference_ids) and name == reference_ids[k]
        k += accepted
        out.append((attempt, design, accepted))
    return out


@pytest.mark.reference
def test_builder_agrees_with_garmentcode_on_its_first_200_attempts(reference_records):
    ids = [r["id"] for r in reference_records[:750]]  # seed 1
    attempts = _attempts(1, 200, ids)
    assert sum(a for _, _, a in attempts) == 95  # the stream is GarmentCode's
    disagree, crossing = [], []
    for attempt, design, accepted in attempts:
        try:
            pattern = build_values(design)
        except GarmentError as err:
            if accepted or not err.reason.startswith("rejected:"):
                disagree.append((attempt, err.reason))
            if err.reason.startswith("rejected: self-intersecting panel"):
                crossing.append(attempt)
            continue
        if not accepted or any(f.severity == "error" for f in validate(pattern)):
            disagree.append((attempt, "built"))
    assert disagree == []
    assert set(KNOWN_CROSSINGS) <= set(crossing)


@pytest.mark.reference
def test_known_crossings_cross_in_the_edges_not_just_the_area():
    """The designs GarmentCode refused that the area rule let through fold
    under 0.5% of their panel, but two of their edges really cross."""
    space = DesignSpace.default()
    rng = random.Random(1)
    for attempt in range(1, max(KNOWN_CROSSINGS) + 1):
        design = sample(space, rng)
        rng.choices(ID_CHARS, k=10)
        if attempt not in KNOWN_CROSSINGS:
            continue
        with pytest.raises(GarmentError, match=r"^rejected: self-intersecting panel \w+"):
            build_values(design)


def test_the_fold_rule_alone_no_longer_decides(monkeypatch):
    """With the crossing test switched off, a true crossing of a sliver's size
    would pass: the crossing test is what refuses it."""
    verts = (
        (0.0, 0.0),
        (10.0, 0.0),
        (10.0, 10.0),
        (5.2, 10.0),
        (5.0, -0.1),
        (4.8, 10.0),
        (0.0, 10.0),
    )
    pattern = Pattern({"g": _loop("g", verts)})
    assert "self_intersection" in _codes(pattern)
    monkeypatch.setattr(V, "crossing_edges", lambda panel: None)
    assert "self_intersection" not in _codes(pattern)
    assert dataclasses.asdict(validate(pattern)[0])["code"] == "outline_sliver"
