"""Known values of edge, panel and placement geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from aipparel.pattern import Circle, Cubic, Edge, Panel, Quadratic
from aipparel.pattern.geometry import (
    abs_to_rel,
    arc_apex,
    arc_from_apex,
    arc_geometry,
    bezier_controls,
    edge_length,
    edge_point,
    edge_polyline,
    panel_area,
    panel_bbox,
    panel_orientation,
    panel_outline,
    panel_perimeter,
    panel_signed_area,
    rel_to_abs,
    sample_edge,
)
from aipparel.pattern.placement import (
    canonical_quaternion,
    euler_to_quaternion,
    panel_normal,
    panel_universal_translation,
    quaternion_distance,
    quaternion_to_euler,
    rotation_matrix,
    to_world,
    translation_from_universal,
    universal_translation,
)

SQRT_HALF = math.sqrt(0.5)


def _panel(vertices, curvatures=None, **kw) -> Panel:
    n = len(vertices)
    curvatures = curvatures or [None] * n
    edges = tuple(Edge(k, (k + 1) % n, curvatures[k]) for k in range(n))
    return Panel("p", tuple(tuple(v) for v in vertices), edges, **kw)


UNIT_SQUARE = [(0, 0), (1, 0), (1, 1), (0, 1)]  # counter-clockwise


def _polyline_length(points: np.ndarray) -> float:
    return float(np.sum(np.hypot(*np.diff(points, axis=0).T)))


def _quadratic_length(p0, p1, p2) -> float:
    """Closed form of the length of a quadratic Bezier (integral of sqrt(A t^2 + B t + C))."""
    p0, p1, p2 = (np.asarray(p, dtype=float) for p in (p0, p1, p2))
    a = p0 - 2 * p1 + p2
    b = 2 * (p1 - p0)  # B'(t) = 2 a t + b
    A, B, C = 4 * (a @ a), 4 * (a @ b), b @ b

    def antiderivative(t):
        q = math.sqrt(A * t * t + B * t + C)
        return (2 * A * t + B) * q / (4 * A) + (4 * A * C - B * B) / (8 * A**1.5) * math.log(
            2 * math.sqrt(A) * q + 2 * A * t + B
        )

    return antiderivative(1.0) - antiderivative(0.0)


# --------------------------------------------------------------------------- lines and relative coordinates


def test_line_length():
    assert edge_length((0, 0), (3, 4), None) == 5.0
    assert edge_length((-1.5, 2), (-1.5, -8), None) == 10.0
    assert edge_length((2, 2), (2, 2), None) == 0.0


def test_rel_to_abs_known_values():
    # d = (2, 0), perp = (0, 2): u along the edge, v to the left
    np.testing.assert_allclose(rel_to_abs((0, 0), (2, 0), (0.5, 0.25)), (1.0, 0.5))
    # left of "up" is -x
    np.testing.assert_allclose(rel_to_abs((1, 1), (1, 3), (0.5, 0.5)), (0.0, 2.0))
    np.testing.assert_allclose(rel_to_abs((1, 1), (4, 5), [(0, 0), (1, 0)]), [(1, 1), (4, 5)])
    np.testing.assert_allclose(abs_to_rel((0, 0), (2, 0), (1.0, -0.5)), (0.5, -0.25))


def test_rel_abs_are_inverse():
    rng = np.random.default_rng(3)
    for _ in range(200):
        s, e = rng.normal(size=2) * 20, rng.normal(size=2) * 20
        uv = rng.normal(size=(5, 2))
        np.testing.assert_allclose(abs_to_rel(s, e, rel_to_abs(s, e, uv)), uv, atol=1e-9)
        pts = rng.normal(size=(5, 2)) * 20
        np.testing.assert_allclose(rel_to_abs(s, e, abs_to_rel(s, e, pts)), pts, atol=1e-9)
    with pytest.raises(ValueError):
        abs_to_rel((1, 1), (1, 1), (0, 0))


# --------------------------------------------------------------------------- circular arcs


@pytest.mark.parametrize("right", [True, False])
@pytest.mark.parametrize("r", [1.0, 2.5, 40.0])
def test_arc_length_is_radius_times_angle(r, right):
    quarter = ((r, 0), (0, r))  # 90 degrees apart on a circle of radius r
    assert edge_length(*quarter, Circle(r, False, right)) == pytest.approx(
        r * math.pi / 2, rel=1e-14
    )
    assert edge_length(*quarter, Circle(r, True, right)) == pytest.approx(
        r * 3 * math.pi / 2, rel=1e-14
    )
    half = ((-r, 0), (r, 0))
    for large in (False, True):
        assert edge_length(*half, Circle(r, large, right)) == pytest.approx(r * math.pi, rel=1e-14)
    sixty = ((r, 0), (r * 0.5, r * math.sqrt(3) / 2))
    assert edge_length(*sixty, Circle(r, False, right)) == pytest.approx(r * math.pi / 3, rel=1e-13)
    assert edge_length(*sixty, Circle(r, True, right)) == pytest.approx(
        r * 5 * math.pi / 3, rel=1e-13
    )


def test_arc_length_matches_dense_polyline():
    for s, e, c in [
        ((0, 0), (10, 3), Circle(8.0, False, True)),
        ((0, 0), (10, 3), Circle(8.0, True, False)),
        ((-3, 2), (4, -1), Circle(30.0, False, False)),
    ]:
        pts = edge_point(s, e, c, np.linspace(0, 1, 200_001))
        assert edge_length(s, e, c) == pytest.approx(_polyline_length(pts), rel=1e-8)


def test_arc_apex_known_values():
    # semicircle (-1, 0) -> (1, 0): "right" bulges to the right of the direction, i.e. down
    np.testing.assert_allclose(arc_apex((-1, 0), (1, 0), 1.0, False, True), (0, -1), atol=1e-15)
    np.testing.assert_allclose(arc_apex((-1, 0), (1, 0), 1.0, False, False), (0, 1), atol=1e-15)
    np.testing.assert_allclose(arc_apex((1, 0), (-1, 0), 1.0, False, True), (0, 1), atol=1e-15)
    # quarter arc (1, 0) -> (0, 1) of the unit circle: right of that direction is (1, 1)
    np.testing.assert_allclose(
        arc_apex((1, 0), (0, 1), 1.0, False, True), (SQRT_HALF, SQRT_HALF), atol=1e-15
    )
    np.testing.assert_allclose(
        arc_apex((1, 0), (0, 1), 1.0, False, False), (1 - SQRT_HALF, 1 - SQRT_HALF), atol=1e-15
    )
    # the large arcs go the long way round the other centre
    np.testing.assert_allclose(
        arc_apex((1, 0), (0, 1), 1.0, True, True), (1 + SQRT_HALF, 1 + SQRT_HALF), atol=1e-15
    )
    np.testing.assert_allclose(
        arc_apex((1, 0), (0, 1), 1.0, True, False), (-SQRT_HALF, -SQRT_HALF), atol=1e-15
    )
    # radius 5 over a chord of 8: sagitta 5 - 3 = 2 (small) or 5 + 3 = 8 (large)
    np.testing.assert_allclose(arc_apex((0, 0), (8, 0), 5.0, False, False), (4, 2), atol=1e-14)
    np.testing.assert_allclose(arc_apex((0, 0), (8, 0), 5.0, True, False), (4, 8), atol=1e-14)
    np.testing.assert_allclose(arc_apex((0, 0), (8, 0), 5.0, True, True), (4, -8), atol=1e-14)


def test_arc_geometry_centre_and_sweep():
    arc = arc_geometry((0, 0), (8, 0), 5.0, False, False)
    np.testing.assert_allclose(arc.center, (4, -3), atol=1e-14)
    assert arc.radius == 5.0
    assert arc.sweep == pytest.approx(-2 * math.atan2(4, 3))  # clockwise over the top
    arc = arc_geometry((0, 0), (8, 0), 5.0, False, True)
    assert arc.sweep > 0  # right = counter-clockwise about its centre
    pts = arc.point(np.linspace(0, 1, 11))
    np.testing.assert_allclose(np.hypot(*(pts - arc.center).T), 5.0, rtol=1e-14)
    point = arc_geometry((1, 1), (1, 1), 2.0, False, True)  # drawn as the point it is
    assert point.length == 0.0 and np.allclose(point.center, (1, 1))


@pytest.mark.parametrize("large", [False, True])
@pytest.mark.parametrize("right", [False, True])
@pytest.mark.parametrize("radius", [4.01, 5.0, 12.0, 200.0])
def test_arc_from_apex_inverts_arc_apex(radius, large, right):
    s, e = (1.0, -2.0), (7.0, 1.0)  # chord about 6.7
    apex = arc_apex(s, e, radius, large, right)
    back = arc_from_apex(s, e, apex)
    assert (back.large_arc, back.right) == (large, right)
    assert back.radius == pytest.approx(radius, rel=1e-9)
    np.testing.assert_allclose(
        arc_apex(s, e, back.radius, back.large_arc, back.right), apex, atol=1e-9
    )


@pytest.mark.parametrize("ulps", [0, 1, 2, 1000])
@pytest.mark.parametrize("large", [False, True])
def test_arc_ends_at_its_vertex_just_above_a_semicircle(ulps, large):
    """A radius a few ulps above half the chord is a legitimate (GarmentCode) semicircle."""
    s, e = np.array([0.0, -3.0]), np.array([1.0, 0.0])
    half = float(np.hypot(*(e - s))) / 2
    radius = half
    for _ in range(ulps):
        radius = math.nextafter(radius, math.inf)
    arc = arc_geometry(s, e, radius, large, False)
    np.testing.assert_allclose(arc.point(0.0), s, rtol=0, atol=1e-12)
    np.testing.assert_allclose(arc.point(1.0), e, rtol=0, atol=1e-12)


def test_arc_from_apex_rejects_a_straight_edge():
    with pytest.raises(ValueError):
        arc_from_apex((0, 0), (2, 0), (1, 0))


# --------------------------------------------------------------------------- Beziers


def test_bezier_controls_are_edge_relative():
    cp = bezier_controls((1, 1), (3, 1), Quadratic((0.5, 1.0)))
    np.testing.assert_allclose(cp, [(1, 1), (2, 3), (3, 1)])
    cp = bezier_controls((0, 0), (0, 2), Cubic((0.25, 0.5), (0.75, -0.5)))
    np.testing.assert_allclose(cp, [(0, 0), (-1, 0.5), (1, 1.5), (0, 2)])


@pytest.mark.parametrize(
    ("s", "e", "control"),
    [((0, 0), (10, 0), (0.5, 0.3)), ((2, -1), (-4, 6), (0.2, -0.9)), ((0, 0), (1, 1), (1.2, 1.1))],
)
def test_quadratic_length_closed_form(s, e, control):
    c = Quadratic(control)
    p0, p1, p2 = bezier_controls(s, e, c)
    assert edge_length(s, e, c) == pytest.approx(_quadratic_length(p0, p1, p2), rel=1e-11)


@pytest.mark.parametrize(
    ("s", "e", "c"),
    [
        ((0, 0), (10, 0), Cubic((0.3, 0.4), (0.7, -0.4))),  # an S
        ((1, 2), (-5, 8), Cubic((0.1, 0.6), (0.9, 0.6))),
        ((0, 0), (10, 0), Cubic((1.0, 0.5), (0.0, 0.5))),  # a loop
    ],
)
def test_cubic_length_matches_dense_polyline(s, e, c):
    pts = edge_point(s, e, c, np.linspace(0, 1, 200_001))
    assert edge_length(s, e, c) == pytest.approx(_polyline_length(pts), rel=1e-6)


def _straight_cubic_length(u1: float, u2: float) -> float:
    """Length of the cubic from (0, 0) to (0, 1) with controls (u1, 0), (u2, 0): all on
    the y axis, so its length is the total variation of y(t) (a cubic polynomial)."""
    y = np.polynomial.Polynomial([0, 3 * u1, 3 * u2 - 6 * u1, 1 + 3 * u1 - 3 * u2])
    turns = sorted(r.real for r in y.deriv().roots() if abs(r.imag) < 1e-14 and 0 < r.real < 1)
    ts = [0.0, *turns, 1.0]
    return sum(abs(y(b) - y(a)) for a, b in zip(ts, ts[1:], strict=False))


@pytest.mark.parametrize(("u1", "u2"), [(0.01, -0.25), (0.3, 1.5), (1.3, -0.3), (0.2, 1.05)])
def test_bezier_length_of_a_curve_that_turns_back(u1, u2):
    c = Cubic((u1, 0.0), (u2, 0.0))
    assert edge_length((0, 0), (0, 1), c) == pytest.approx(
        _straight_cubic_length(u1, u2), rel=1e-12
    )


@pytest.mark.parametrize(
    ("u1", "u2"),
    [(0.00018557986383074539, -0.25), (1e-7, -0.25), (0.5, 1.0000001)],
    ids=["turn_at_t=0.00037", "turn_at_t=2e-7", "turn_near_t=1"],
)
def test_bezier_length_with_a_kink_near_the_end(u1, u2):
    # a tiny back-track next to an end vertex: once 2e-7 short of the true length
    c = Cubic((u1, 0.0), (u2, 0.0))
    assert edge_length((0, 0), (0, 1), c) == pytest.approx(
        _straight_cubic_length(u1, u2), rel=1e-12
    )


@pytest.mark.parametrize("u", [1.0001, -1e-4, 0.5])
def test_straight_quadratic_that_turns_back(u):
    # y(t) = 2 u t (1 - t) + t^2 is the cubic with controls 2u/3 and (2u + 1)/3
    want = _straight_cubic_length(2 * u / 3, (2 * u + 1) / 3)
    assert edge_length((0, 0), (0, 1), Quadratic((u, 0.0))) == pytest.approx(want, rel=1e-10)


def test_straight_bezier_has_chord_length():
    assert edge_length((0, 0), (6, 8), Quadratic((0.5, 0))) == pytest.approx(10.0, rel=1e-12)
    assert edge_length((0, 0), (6, 8), Cubic((1 / 3, 0), (2 / 3, 0))) == pytest.approx(
        10.0, rel=1e-12
    )


# --------------------------------------------------------------------------- sampling


@pytest.mark.parametrize(
    "curvature",
    [
        Quadratic((0.4, 0.3)),
        Cubic((0.2, -0.3), (0.8, 0.4)),
        None,
        Circle(30.0, False, True),
    ],
    ids=["quadratic", "cubic", "line", "circle"],
)
def test_sample_edge_endpoints_are_exact(curvature):
    s, e = np.array([27.16, 13.39]), np.array([-16.11, 17.43])
    for n in (1, 4, 7, None):
        pts = sample_edge(s, e, curvature, n)
        if n is not None:
            assert pts.shape == (n + 1, 2)
        assert np.array_equal(pts[0], s) and np.array_equal(pts[-1], e)


@pytest.mark.parametrize(
    "curvature",
    [None, Quadratic((0.4, 0.3)), Cubic((0.2, -0.3), (0.8, 0.4)), Circle(30.0, True, False)],
)
def test_sample_edge_endpoints_are_close(curvature):
    s, e = np.array([27.16, 13.39]), np.array([-16.11, 17.43])
    pts = sample_edge(s, e, curvature, 9)
    np.testing.assert_allclose(pts[[0, -1]], [s, e], rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    "curvature",
    [
        None,
        Quadratic((0.5, 0.2)),
        Cubic((0.2, -0.3), (0.8, 0.4)),
        Circle(30.0, False, True),
    ],
    ids=["line", "quadratic", "cubic", "circle"],
)
def test_panel_outline_passes_through_every_vertex_exactly(curvature):
    vertices = ((0.0, 0.0), (27.16, 13.39), (-16.11, 17.43))
    panel = Panel("p", vertices, (Edge(0, 1), Edge(1, 2, curvature), Edge(2, 0)))
    outline = panel_outline(panel)
    for v in vertices:
        assert any(np.array_equal(p, v) for p in outline), v
    for i in range(3):
        line = edge_polyline(panel, i)
        assert np.array_equal(line[0], vertices[i]) and np.array_equal(
            line[-1], vertices[(i + 1) % 3]
        )


# --------------------------------------------------------------------------- panels


def test_square_area_perimeter_orientation():
    ccw = _panel(UNIT_SQUARE)
    cw = _panel(UNIT_SQUARE[::-1])
    assert panel_signed_area(ccw) == 1.0 and panel_orientation(ccw) == 1
    assert panel_signed_area(cw) == -1.0 and panel_orientation(cw) == -1
    assert panel_area(cw) == 1.0
    assert panel_perimeter(ccw) == 4.0
    assert panel_orientation(_panel([(0, 0), (1, 1), (2, 2)])) == 0


@pytest.mark.parametrize("large", [False, True])
def test_square_with_semicircle_side(large):
    # edge 1 runs (1, 0) -> (1, 1), upwards: its right is +x, out of the square
    out = _panel(UNIT_SQUARE, [None, Circle(0.5, large, True), None, None])
    inward = _panel(UNIT_SQUARE, [None, Circle(0.5, large, False), None, None])
    assert panel_signed_area(out) == pytest.approx(1 + math.pi / 8, rel=1e-14)
    assert panel_signed_area(inward) == pytest.approx(1 - math.pi / 8, rel=1e-14)
    assert panel_perimeter(out) == pytest.approx(3 + math.pi / 2, rel=1e-14)
    # the clockwise square: edge 0 runs (0, 1) -> (1, 1), its right is -y, into the square
    cw = _panel(UNIT_SQUARE[::-1], [Circle(0.5, large, True), None, None, None])
    assert panel_signed_area(cw) == pytest.approx(-(1 - math.pi / 8), rel=1e-14)


def test_area_with_bezier_edges():
    # top edge (1, 1) -> (0, 1); perp = (0, -1), so v = -0.5 puts the control 0.5 above:
    # a parabola of height 0.25 over a base of 1 adds 2/3 * 1 * 0.25
    bump = _panel(UNIT_SQUARE, [None, None, Quadratic((0.5, -0.5)), None])
    assert panel_signed_area(bump) == pytest.approx(1 + 1 / 6, rel=1e-14)
    # a symmetric S-shaped cubic adds and removes the same area
    s_curve = _panel(UNIT_SQUARE, [Cubic((1 / 3, 0.3), (2 / 3, -0.3)), None, None, None])
    assert panel_signed_area(s_curve) == pytest.approx(1.0, rel=1e-14)
    lopsided = _panel(UNIT_SQUARE, [Cubic((0.2, -0.4), (0.9, -0.1)), None, None, None])
    pts = edge_point((0, 0), (1, 0), lopsided.edges[0].curvature, np.linspace(0, 1, 100_001))
    ring = np.vstack([pts, [(1, 1), (0, 1)]])
    x, y = ring.T
    shoelace = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    assert panel_signed_area(lopsided) == pytest.approx(shoelace, rel=1e-8)


def test_bbox_includes_curve_bulge():
    out = _panel(UNIT_SQUARE, [None, Circle(0.5, False, True), None, None])
    x0, y0, x1, y1 = panel_bbox(out)
    assert (x0, y0, y1) == pytest.approx((0.0, 0.0, 1.0), abs=1e-12)
    assert 1.5 - 0.05 <= x1 <= 1.5 + 1e-12  # sampled within the 0.05 cm flattening tolerance
    assert panel_bbox(out, curves=False) == (0.0, 0.0, 1.0, 1.0)
    big = _panel([(0, 0), (100, 0), (100, 50), (0, 50)], [Quadratic((0.5, -1.0)), None, None, None])
    # control 100 below the bottom edge: the curve dips to -50 at t = 0.5
    assert panel_bbox(big)[1] == pytest.approx(-50.0, abs=0.05)


# --------------------------------------------------------------------------- placement


def _scipy_matrix(euler):
    return Rotation.from_euler("xyz", euler, degrees=True).as_matrix()


@pytest.mark.parametrize(
    "euler",
    [
        (0, 0, 0),
        (90, 0, 0),
        (0, 90, 0),
        (0, 0, 90),
        (-44.517, 0, 0),
        (0, 0, 45.483),
        (0, 180, 0),
        (-180, 0, 0),
        (30, 40, 50),
        (-90, 90, 0),
    ],
)
def test_rotation_matrix_matches_scipy(euler):
    np.testing.assert_allclose(rotation_matrix(euler), _scipy_matrix(euler), atol=1e-15)


def test_rotation_matrix_matches_scipy_random():
    rng = np.random.default_rng(11)
    for euler in rng.uniform(-180, 180, size=(500, 3)):
        np.testing.assert_allclose(rotation_matrix(euler), _scipy_matrix(euler), atol=1e-14)
    # the simulator's reading is Rz @ Ry @ Rx, not the builder's Rx @ Ry @ Rz, once
    # two angles are non-zero
    euler = (30, 40, 0)
    rx, ry = _scipy_matrix((30, 0, 0)), _scipy_matrix((0, 40, 0))
    np.testing.assert_allclose(rotation_matrix(euler), ry @ rx, atol=1e-15)
    assert not np.allclose(rotation_matrix(euler), rx @ ry)
    intrinsic = Rotation.from_euler("XYZ", euler, degrees=True).as_matrix()
    assert not np.allclose(rotation_matrix(euler), intrinsic)


def test_to_world():
    panel = _panel(UNIT_SQUARE, translation=(1, 2, 3), rotation=(0, 90, 0))
    # about y by 90 degrees local +x goes to world -z
    np.testing.assert_allclose(to_world(panel, [(1, 0)]), [(1, 2, 2)], atol=1e-15)
    np.testing.assert_allclose(
        to_world(panel, [(0, 1), (0, 0)]), [(1, 3, 3), (1, 2, 3)], atol=1e-15
    )
    np.testing.assert_allclose(panel_normal(panel), (1, 0, 0), atol=1e-15)
    np.testing.assert_allclose(panel_normal(panel, -1), (-1, 0, 0), atol=1e-15)
    rng = np.random.default_rng(5)
    for _ in range(50):
        euler, t = rng.uniform(-180, 180, 3), rng.normal(size=3) * 50
        pts = rng.normal(size=(4, 2)) * 30
        p = _panel(UNIT_SQUARE, translation=tuple(t), rotation=tuple(euler))
        want = Rotation.from_euler("xyz", euler, degrees=True).apply(np.c_[pts, np.zeros(4)]) + t
        np.testing.assert_allclose(to_world(p, pts), want, atol=1e-10)


def test_euler_quaternion_roundtrip():
    rng = np.random.default_rng(7)
    eulers = np.c_[
        rng.uniform(-180, 180, 300), rng.uniform(-89, 89, 300), rng.uniform(-180, 180, 300)
    ]
    for euler in eulers:
        q = euler_to_quaternion(euler)
        assert q[3] >= 0 and np.linalg.norm(q) == pytest.approx(1.0, abs=1e-15)
        scipy_q = Rotation.from_euler("xyz", euler, degrees=True).as_quat()
        assert min(np.linalg.norm(q - scipy_q), np.linalg.norm(q + scipy_q)) < 1e-14
        np.testing.assert_allclose(quaternion_to_euler(q), euler, atol=1e-9)
        # any sign and norm
        np.testing.assert_allclose(quaternion_to_euler(-3 * q), euler, atol=1e-9)
    np.testing.assert_allclose(euler_to_quaternion((0, 0, 0)), (0, 0, 0, 1))
    np.testing.assert_allclose(
        euler_to_quaternion((0, 0, 90)), (0, 0, SQRT_HALF, SQRT_HALF), atol=1e-15
    )
    for bad in ((0, 0, 0, 0), (np.nan, 0, 0, 1)):
        with pytest.raises(ValueError):
            quaternion_to_euler(bad)


def test_quaternion_sign_and_distance():
    q = np.array([0.1, -0.7, 0.2, -0.5])
    c = canonical_quaternion(q)
    assert c[3] > 0 and np.linalg.norm(c) == pytest.approx(1.0)
    np.testing.assert_allclose(c, -q / np.linalg.norm(q))
    assert quaternion_distance(q, -q) == pytest.approx(0.0, abs=1e-15)
    identity, half_turn_z = (0, 0, 0, 1), (0, 0, 1, 0)
    assert quaternion_distance(identity, half_turn_z) == pytest.approx(math.sqrt(2))
    rng = np.random.default_rng(9)
    for _ in range(100):
        a, b = rng.normal(size=4), rng.normal(size=4)
        ua, ub = a / np.linalg.norm(a), b / np.linalg.norm(b)
        want = min(np.linalg.norm(ua - ub), np.linalg.norm(ua + ub))
        assert quaternion_distance(a, b) == pytest.approx(want, abs=1e-12)
        assert quaternion_distance(b, a) == pytest.approx(want, abs=1e-12)
        assert quaternion_distance(a, -b) == pytest.approx(want, abs=1e-12)
        assert want <= math.sqrt(2) + 1e-12


def test_universal_translation_known_values():
    vertices = [(0, 0), (2, 0), (2, 4), (0, 4)]
    # unrotated: the top side's mid-point (1, 4) is highest
    np.testing.assert_allclose(
        universal_translation(vertices, (0, 0, 0), (10, 20, 30)), (11, 24, 30)
    )
    # turned upside down about z: the local bottom side (1, 0) -> (-1, 0) is now highest
    np.testing.assert_allclose(
        universal_translation(vertices, (0, 0, 180), (10, 20, 30)), (9, 20, 30), atol=1e-12
    )
    panel = _panel(vertices, translation=(10, 20, 30))
    np.testing.assert_allclose(panel_universal_translation(panel), (11, 24, 30))


def test_universal_translation_inverse_and_origin_free():
    rng = np.random.default_rng(13)
    for _ in range(300):
        vertices = rng.normal(size=(int(rng.integers(3, 9)), 2)) * 30
        euler = rng.uniform(-180, 180, 3) * rng.integers(0, 2, 3)  # some axes zero
        t = rng.normal(size=3) * 60
        u = universal_translation(vertices, euler, t)
        np.testing.assert_allclose(translation_from_universal(vertices, euler, u), t, atol=1e-9)
        np.testing.assert_allclose(
            universal_translation(vertices, euler, translation_from_universal(vertices, euler, u)),
            u,
            atol=1e-9,
        )
        # move the local origin: vertices by +shift, translation by the rotated -shift
        shift = rng.normal(size=2) * 40
        t_shifted = t - rotation_matrix(euler)[:, :2] @ shift
        np.testing.assert_allclose(
            universal_translation(vertices + shift, euler, t_shifted), u, atol=1e-9
        )


@pytest.mark.parametrize("axis", [0, 1, 2])
@pytest.mark.parametrize("angle", [-180.0, -90.0, -45.483, 0.1, 82.53838980777023, 179.9, 180.0])
def test_single_axis_rotation_comes_back_as_one_angle(axis, angle):
    from aipparel.pattern.placement import euler_to_quaternion, quaternion_to_euler

    euler = [0.0, 0.0, 0.0]
    euler[axis] = angle
    back = quaternion_to_euler(euler_to_quaternion(euler))
    expected = [0.0, 0.0, 0.0]
    expected[axis] = 180.0 if angle == -180.0 else angle  # a half turn is written +180
    np.testing.assert_allclose(back, expected, atol=1e-9)
