"""Property tests of the geometry: invariants over random arcs, curves and panels."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from aipparel.pattern import Circle, Cubic, Edge, Panel, Quadratic
from aipparel.pattern.geometry import (
    abs_to_rel,
    arc_apex,
    arc_from_apex,
    bezier_controls,
    edge_length,
    edge_point,
    panel_signed_area,
    rel_to_abs,
)
from aipparel.pattern.placement import (
    euler_to_quaternion,
    quaternion_distance,
    quaternion_to_euler,
    rotation_matrix,
)

SETTINGS = settings(max_examples=150, deadline=None)

coord = st.floats(-100, 100, allow_nan=False, allow_infinity=False)
point = st.tuples(coord, coord)
unit = st.floats(-1.5, 1.5, allow_nan=False)


def _chord(s, e) -> float:
    return math.hypot(e[0] - s[0], e[1] - s[1])


def _cross(o, a, b) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


# --------------------------------------------------------------------------- arcs


@SETTINGS
@given(s=point, e=point, stretch=st.floats(1.01, 100), large=st.booleans(), right=st.booleans())
def test_arc_apex_flags_roundtrip(s, e, stretch, large, right):
    chord = _chord(s, e)
    assume(chord > 1e-2)
    radius = chord / 2 * stretch
    apex = arc_apex(s, e, radius, large, right)
    # the apex lies on the side the flag names, at the sagitta of that arc
    assert (_cross(s, e, apex) < 0) == right
    h = math.sqrt(radius**2 - chord**2 / 4)
    sagitta = abs(_cross(s, e, apex)) / chord
    assert sagitta == pytest.approx(radius + h if large else radius - h, rel=1e-6, abs=1e-9)
    back = arc_from_apex(s, e, apex)
    assert (back.large_arc, back.right) == (large, right)
    assert back.radius == pytest.approx(radius, rel=1e-6)


# (not down to a semicircle: there the length goes like the square root of
# radius - chord / 2, and a 1-ulp difference in the chord shows as 1e-8)
@SETTINGS
@given(s=point, e=point, stretch=st.floats(1.0001, 50), large=st.booleans(), right=st.booleans())
def test_arc_length_is_radius_times_central_angle(s, e, stretch, large, right):
    chord = _chord(s, e)
    assume(chord > 1e-2)
    radius = chord / 2 * stretch
    small_angle = 2 * math.asin(min(1.0, chord / (2 * radius)))
    angle = 2 * math.pi - small_angle if large else small_angle
    length = edge_length(s, e, Circle(radius, large, right))
    assert length == pytest.approx(radius * angle, rel=1e-9)
    assert length >= chord * (1 - 1e-12)
    if large:
        assert math.pi * radius * (1 - 1e-12) <= length <= 2 * math.pi * radius
    else:
        assert length <= min(math.pi * radius, math.pi / 2 * chord) * (1 + 1e-12)
    # every point of the arc is at the radius from the centre (the circumcentre of s, e, apex)
    pts = edge_point(s, e, Circle(radius, large, right), np.linspace(0, 1, 9))
    np.testing.assert_allclose(pts[[0, -1]], [s, e], atol=1e-9 * max(1.0, radius))
    assert _polyline_length(pts) <= length * (1 + 1e-12)


def _polyline_length(points: np.ndarray) -> float:
    return float(np.sum(np.hypot(*np.diff(points, axis=0).T)))


# --------------------------------------------------------------------------- Beziers


@SETTINGS
@given(s=point, e=point, controls=st.lists(st.tuples(unit, unit), min_size=1, max_size=2))
def test_bezier_length_between_chord_and_control_polygon(s, e, controls):
    chord = _chord(s, e)
    assume(chord > 1e-3)
    curve = Quadratic(controls[0]) if len(controls) == 1 else Cubic(controls[0], controls[1])
    length = edge_length(s, e, curve)
    polygon = _polyline_length(bezier_controls(s, e, curve))
    assert chord * (1 - 1e-9) <= length <= polygon * (1 + 1e-9)
    # and a fine polyline converges to it from below
    fine = _polyline_length(edge_point(s, e, curve, np.linspace(0, 1, 2001)))
    assert fine <= length * (1 + 1e-9)
    assert fine == pytest.approx(length, rel=1e-4)


@SETTINGS
@given(s=point, e=point, uv=st.tuples(st.floats(-5, 5), st.floats(-5, 5)), p=point)
def test_rel_abs_roundtrip(s, e, uv, p):
    assume(_chord(s, e) > 1e-2)
    scale = max(1.0, *map(abs, s), *map(abs, e))
    np.testing.assert_allclose(abs_to_rel(s, e, rel_to_abs(s, e, uv)), uv, atol=1e-9 * scale)
    np.testing.assert_allclose(rel_to_abs(s, e, abs_to_rel(s, e, p)), p, atol=1e-9 * scale)


# --------------------------------------------------------------------------- panel areas


@st.composite
def star_polygons(draw, min_vertices=3, max_vertices=12):
    """A simple counter-clockwise polygon: vertices at increasing angles about a centre,
    at random radii. Every angular gap is below pi, so the centre sees the whole
    boundary (a star-shaped polygon) and the loop winds once around it."""
    n = draw(st.integers(min_vertices, max_vertices))
    jitter = draw(st.lists(st.floats(0.0, 0.45), min_size=n, max_size=n))
    turn = draw(st.floats(0, 2 * math.pi))
    angles = [turn + 2 * math.pi * (k + j) / n for k, j in enumerate(jitter)]
    radii = draw(st.lists(st.floats(0.5, 50), min_size=n, max_size=n))
    cx, cy = draw(point)
    return [
        (cx + r * math.cos(a), cy + r * math.sin(a)) for r, a in zip(radii, angles, strict=True)
    ]


def _panel(vertices, curvatures=None) -> Panel:
    n = len(vertices)
    curvatures = curvatures or [None] * n
    return Panel("p", tuple(vertices), tuple(Edge(k, (k + 1) % n, curvatures[k]) for k in range(n)))


curvatures = st.one_of(
    st.none(),
    st.builds(Quadratic, st.tuples(st.floats(0, 1), st.floats(-0.3, 0.3))),
    st.builds(
        Cubic,
        st.tuples(st.floats(0, 1), st.floats(-0.3, 0.3)),
        st.tuples(st.floats(0, 1), st.floats(-0.3, 0.3)),
    ),
    st.builds(
        lambda stretch, large, right: (stretch, large, right),
        # exact semicircles included (stretch 1)
        st.floats(1.0, 20),
        st.booleans(),
        st.booleans(),
    ),
)


def _curved_panel(vertices, draws) -> Panel:
    """Edge k gets curvature draws[k]; a circle is drawn as (radius / half-chord, large, right)."""
    n = len(vertices)
    out = []
    for k, c in enumerate(draws[:n]):
        if isinstance(c, tuple):
            stretch, large, right = c
            out.append(
                Circle(_chord(vertices[k], vertices[(k + 1) % n]) / 2 * stretch, large, right)
            )
        else:
            out.append(c)
    return _panel(vertices, out + [None] * (n - len(out)))


def _reversed(panel: Panel) -> Panel:
    """The same outline traversed the other way (curvatures mirrored accordingly)."""

    def flip(c):
        if isinstance(c, Quadratic):
            return Quadratic((1 - c.control[0], -c.control[1]))
        if isinstance(c, Cubic):
            return Cubic((1 - c.control2[0], -c.control2[1]), (1 - c.control1[0], -c.control1[1]))
        if isinstance(c, Circle):
            return Circle(c.radius, c.large_arc, not c.right)
        return None

    edges = tuple(Edge(e.end, e.start, flip(e.curvature), e.label) for e in reversed(panel.edges))
    return Panel(panel.name, panel.vertices, edges)


@SETTINGS
@given(vertices=star_polygons(), clockwise=st.booleans())
def test_straight_panel_area_matches_shapely(vertices, clockwise):
    if clockwise:
        vertices = vertices[::-1]
    ring = shapely.LinearRing(vertices)
    assume(ring.is_simple)
    sign = 1.0 if ring.is_ccw else -1.0
    assert sign == (-1.0 if clockwise else 1.0)
    area = panel_signed_area(_panel(vertices))
    assert area == pytest.approx(sign * shapely.Polygon(vertices).area, rel=1e-9, abs=1e-9)


@SETTINGS
@given(vertices=star_polygons(), draws=st.lists(curvatures, min_size=12, max_size=12))
def test_reversing_the_loop_flips_the_area(vertices, draws):
    panel = _curved_panel(vertices, draws)
    back = _reversed(panel)
    # the reversed edges trace the same curves
    for e, r in zip(panel.edges, reversed(back.edges), strict=True):
        s, t = panel.vertices[e.start], panel.vertices[e.end]
        np.testing.assert_allclose(
            edge_point(s, t, e.curvature, [0.25, 0.5, 0.75]),
            edge_point(t, s, r.curvature, [0.75, 0.5, 0.25]),
            atol=1e-7,
        )
    area = panel_signed_area(panel)
    scale = max(1.0, max(abs(c) for v in vertices for c in v)) ** 2
    assert panel_signed_area(back) == pytest.approx(-area, rel=1e-9, abs=1e-9 * scale)


@SETTINGS
@given(vertices=star_polygons(), draws=st.lists(curvatures, min_size=12, max_size=12), shift=point)
def test_area_is_invariant_under_translation(vertices, draws, shift):
    panel = _curved_panel(vertices, draws)
    moved = _curved_panel([(x + shift[0], y + shift[1]) for x, y in vertices], draws)
    scale = max(1.0, max(abs(c) for v in vertices for c in v) + max(map(abs, shift))) ** 2
    assert panel_signed_area(moved) == pytest.approx(
        panel_signed_area(panel), rel=1e-9, abs=1e-9 * scale
    )


# --------------------------------------------------------------------------- rotations


angle = st.floats(-180, 180, allow_nan=False)


@SETTINGS
@given(rx=angle, ry=st.floats(-89.5, 89.5), rz=angle)
@example(rx=0.0, ry=0.0, rz=1.0949873000205349e-10)  # was taken for no rotation at all
def test_quaternion_roundtrip(rx, ry, rz):
    q = euler_to_quaternion((rx, ry, rz))
    assert q[3] >= 0
    assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-12)
    back = quaternion_to_euler(q)
    np.testing.assert_allclose(rotation_matrix(back), rotation_matrix((rx, ry, rz)), atol=1e-12)
    # a rotation about one axis comes back as that one angle
    if sum(a != 0 for a in (rx, ry, rz)) == 1:
        axis = int(np.argmax(np.abs((rx, ry, rz))))
        assert all(back[i] == 0 for i in range(3) if i != axis)
        diff = (back[axis] - (rx, ry, rz)[axis] + 180) % 360 - 180
        assert abs(diff) < 1e-7
    assert quaternion_distance(q, euler_to_quaternion(back)) < 1e-9
    assert quaternion_distance(q, -q) < 1e-12
