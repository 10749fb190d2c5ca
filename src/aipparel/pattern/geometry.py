"""2D geometry of panel edges and outlines: pure functions of numbers.

Conventions (GarmentCode's): a panel lives in its local 2D frame, y up, cm.
An edge runs from ``start`` to ``end``. Bezier controls are stored
edge-relative: with ``d = end - start`` and ``perp = (-d.y, d.x)`` (d turned 90
degrees to the left), the absolute point of ``(u, v)`` is
``start + u * d + v * perp``. A circular arc is SVG-like: radius, ``large_arc``
and ``right`` (the arc bulges to the right of start -> end, so it is traversed
counter-clockwise about its centre).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aipparel.pattern.spec import Circle, Cubic, Curvature, Edge, Panel, Quadratic

# Gauss-Legendre nodes on [0, 1]; exact for the polynomial integrands of areas.
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_GL_T = 0.5 * (_GL_X + 1.0)
_GL_W = 0.5 * _GL_W
#: (weight, t, 1 - t) per node as plain floats
_GL_NODES = [(w, t, 1.0 - t) for w, t in zip(_GL_W.tolist(), _GL_T.tolist(), strict=True)]


def _as_point(p) -> np.ndarray:
    return np.asarray(p, dtype=float)


def _xy(p) -> tuple[float, float]:
    """A point (tuple, list or array) as two plain floats: the small fixed-size
    formulas below run on Python floats, several times faster than on arrays
    of two, with the same IEEE operations in the same order."""
    x, y = p.tolist() if isinstance(p, np.ndarray) else p
    return float(x), float(y)


def _hypot(x: float, y: float) -> float:
    # numpy's hypot (the C library's), which math.hypot differs from in the last bit
    return float(np.hypot(x, y))


# --------------------------------------------------------------------------- relative <-> absolute


def rel_to_abs(start, end, uv) -> np.ndarray:
    """Edge-relative (u, v) -> absolute point; ``uv`` may be (2,) or (N, 2)."""
    s, e, uv = _as_point(start), _as_point(end), np.asarray(uv, dtype=float)
    d = e - s
    perp = np.array([-d[1], d[0]])
    return s + uv[..., :1] * d + uv[..., 1:2] * perp


def abs_to_rel(start, end, point) -> np.ndarray:
    """Absolute point -> edge-relative (u, v); the inverse of :func:`rel_to_abs`."""
    s, e, p = _as_point(start), _as_point(end), np.asarray(point, dtype=float)
    d = e - s
    dd = float(d @ d)
    if dd == 0.0:
        raise ValueError("edge of zero length has no relative frame")
    perp = np.array([-d[1], d[0]])
    rel = p - s
    return np.stack([rel @ d / dd, rel @ perp / dd], axis=-1)


def bezier_controls(start, end, curvature: Quadratic | Cubic) -> np.ndarray:
    """All control points of the Bezier in absolute coordinates, (3, 2) or (4, 2)."""
    return np.array(_controls(_xy(start), _xy(end), curvature))


def _controls(s: tuple, e: tuple, c: Quadratic | Cubic) -> list[tuple[float, float]]:
    """:func:`bezier_controls` as a list of float pairs (as :func:`rel_to_abs`)."""
    (sx, sy), (ex, ey) = s, e
    dx, dy = ex - sx, ey - sy
    rel = (c.control,) if isinstance(c, Quadratic) else (c.control1, c.control2)
    return [(sx, sy), *((sx + u * dx + v * -dy, sy + u * dy + v * dx) for u, v in rel), (ex, ey)]


# --------------------------------------------------------------------------- circular arcs


@dataclass(frozen=True)
class Arc:
    """A circular arc as centre, radius, start angle and signed sweep (radians)."""

    center: np.ndarray
    radius: float
    theta0: float
    sweep: float  # > 0 counter-clockwise

    def point(self, t) -> np.ndarray:
        a = self.theta0 + self.sweep * np.asarray(t, dtype=float)
        if a.ndim != 1:
            return self.center + self.radius * np.stack([np.cos(a), np.sin(a)], axis=-1)
        unit = np.empty((len(a), 2))  # np.stack's result, without its overhead
        unit[:, 0] = np.cos(a)
        unit[:, 1] = np.sin(a)
        return self.center + self.radius * unit

    @property
    def length(self) -> float:
        return abs(self.sweep) * self.radius


def arc_geometry(start, end, radius: float, large_arc: bool, right: bool) -> Arc:
    """Centre and sweep of an SVG-style arc. A radius below half the chord is
    raised to half the chord (what SVG renderers do); :func:`validate` flags it.
    Between coincident points the arc is that point (no sweep), as SVG draws it;
    :func:`validate` reports the zero-length edge."""
    (sx, sy), (ex, ey) = _xy(start), _xy(end)
    dx, dy = ex - sx, ey - sy
    chord = _hypot(dx, dy)
    if chord == 0.0 or not math.isfinite(chord):
        return Arc(np.array([sx, sy], dtype=float), 0.0, 0.0, 0.0)
    r = max(float(radius), chord / 2)
    h = math.sqrt(max(r * r - chord * chord / 4, 0.0))
    side = (1.0 if right else -1.0) * (-1.0 if large_arc else 1.0)
    cx = (sx + ex) / 2 + -dy / chord * h * side
    cy = (sy + ey) / 2 + dx / chord * h * side
    theta0 = math.atan2(sy - cy, sx - cx)
    theta1 = math.atan2(ey - cy, ex - cx)
    # the sweep from the two end angles (not asin(chord / 2r), which loses digits
    # near a semicircle): counter-clockwise when bulging right, clockwise otherwise
    ccw = (theta1 - theta0) % (2 * math.pi)
    sweep = ccw if right else ccw - 2 * math.pi
    return Arc(np.array([cx, cy]), r, theta0, sweep)


def arc_apex(start, end, radius: float, large_arc: bool, right: bool) -> np.ndarray:
    """The arc's point farthest from its chord (its middle)."""
    return arc_geometry(start, end, radius, large_arc, right).point(0.5)


def arc_from_apex(start, end, apex) -> Circle:
    """(start, end, apex point) -> Circle(radius, large_arc, right); inverse of :func:`arc_apex`.

    Raises ValueError when the three points are collinear (a straight edge).
    """
    s, e, p = _as_point(start), _as_point(end), _as_point(apex)
    d = e - s
    q = p - s
    cross = d[0] * q[1] - d[1] * q[0]
    if abs(cross) <= 1e-12 * max(float(d @ d), float(q @ q), 1e-300):
        raise ValueError("apex lies on the chord: the edge is straight")
    # circumcentre of s, e, p
    a2 = float(d @ d)
    b2 = float(q @ q)
    denom = 2 * cross
    cx = (q[1] * a2 - d[1] * b2) / denom  # centre relative to start
    cy = (d[0] * b2 - q[0] * a2) / denom
    radius = float(np.hypot(cx, cy))
    right = cross < 0  # apex on the right of start -> end
    sagitta = abs(cross) / math.sqrt(a2)  # distance apex -> chord line
    large = sagitta > radius
    return Circle(radius, bool(large), bool(right))


# --------------------------------------------------------------------------- evaluation


def edge_point(start, end, curvature: Curvature | None, t) -> np.ndarray:
    """Point(s) on the edge at parameter t in [0, 1]; (2,) or (N, 2)."""
    s, e = _as_point(start), _as_point(end)
    t = np.asarray(t, dtype=float)
    if curvature is None:
        return s + t[..., None] * (e - s)
    if isinstance(curvature, Circle):
        return arc_geometry(s, e, curvature.radius, curvature.large_arc, curvature.right).point(t)
    cp = bezier_controls(s, e, curvature)
    return _bezier(cp, t)


def _bezier(cp: np.ndarray, t: np.ndarray) -> np.ndarray:
    t = t[..., None]
    u = 1.0 - t
    if len(cp) == 3:
        return u * u * cp[0] + 2 * u * t * cp[1] + t * t * cp[2]
    return u**3 * cp[0] + 3 * u * u * t * cp[1] + 3 * u * t * t * cp[2] + t**3 * cp[3]


def edge_length(start, end, curvature: Curvature | None) -> float:
    """Exact length: closed form for lines and arcs, adaptive quadrature for Beziers
    (:func:`bezier_length`)."""
    s, e = _as_point(start), _as_point(end)
    if curvature is None:
        return float(np.hypot(*(e - s)))
    if isinstance(curvature, Circle):
        if np.array_equal(s, e):
            return 0.0
        return arc_geometry(s, e, curvature.radius, curvature.large_arc, curvature.right).length
    return bezier_length(bezier_controls(s, e, curvature))


def bezier_length(cp: np.ndarray) -> float:
    """Arc length of the Bezier with control points ``cp`` ((3, 2) or (4, 2)), to
    about 1e-12 relative.

    The parameter range is cut where |B'(t)|^2 is stationary: the speed can
    reach zero only there (a cusp, where the curve turns back), and its kink
    then sits at an interval end, where Gauss-Legendre converges fast. Each
    piece gets 16-point Gauss-Legendre, halved until the two halves agree with
    the whole to 1e-12 relative (30 levels at most). Compiled by numba
    (:mod:`aipparel.pattern.compiled`, loaded on the first curve measured)."""
    from aipparel.pattern.compiled import GL16_T, GL16_W
    from aipparel.pattern.compiled import bezier_length as compiled_length

    cp = np.ascontiguousarray(cp, dtype=float)
    return float(compiled_length(cp, GL16_T, GL16_W))


#: np.linspace(0, 1, n + 1) by n (read-only)
_STEPS: dict[int, np.ndarray] = {}


def even_steps(n: int) -> np.ndarray:
    """``np.linspace(0, 1, n + 1)``, made once per ``n`` (read-only: copy to change)."""
    steps = _STEPS.get(n)
    if steps is None:
        steps = np.linspace(0.0, 1.0, n + 1)
        steps.flags.writeable = False
        _STEPS[n] = steps
    return steps


def _arc_segments(arc: Arc, tolerance: float) -> int:
    # sagitta of a segment of angle a: r (1 - cos(a/2)) <= tol
    step = 2 * math.acos(max(-1.0, 1 - tolerance / max(arc.radius, 1e-9)))
    return int(min(max(math.ceil(abs(arc.sweep) / max(step, 1e-6)), 4), 256))


def _bezier_segments(cp: np.ndarray, tolerance: float) -> int:
    # second-difference bound on the flattening error of a Bezier
    dd = np.diff(cp, n=2, axis=0)
    n = len(cp) - 1
    bound = n * (n - 1) * float(np.max(np.hypot(dd[:, 0], dd[:, 1]))) / 8
    return int(min(max(math.ceil(math.sqrt(bound / tolerance)), 4), 128))


def curve_segments(start, end, curvature: Curvature | None, tolerance: float = 0.05) -> int:
    """How many straight segments approximate the edge within about ``tolerance`` cm."""
    if curvature is None:
        return 1
    if isinstance(curvature, Circle):
        s, e = _as_point(start), _as_point(end)
        if np.array_equal(s, e):
            return 1
        return _arc_segments(
            arc_geometry(s, e, curvature.radius, curvature.large_arc, curvature.right), tolerance
        )
    return _bezier_segments(bezier_controls(start, end, curvature), tolerance)


def sample_edge(start, end, curvature: Curvature | None, n: int | None = None) -> np.ndarray:
    """``n + 1`` points from start to end inclusive (n segments; chosen when None)."""
    if n is None:
        n = curve_segments(start, end, curvature)
    return _pinned(edge_point(start, end, curvature, np.linspace(0.0, 1.0, n + 1)), start, end)


def _pinned(points: np.ndarray, start, end) -> np.ndarray:
    """Samples whose first and last points are exactly the edge's vertices."""
    points[0] = _as_point(start)
    points[-1] = _as_point(end)
    return points


# --------------------------------------------------------------------------- panels


def edge_ends(panel: Panel, edge: Edge) -> tuple[np.ndarray, np.ndarray]:
    v = panel.vertices
    return _as_point(v[edge.start]), _as_point(v[edge.end])


def panel_edge_length(panel: Panel, index: int) -> float:
    edge = panel.edges[index]
    s, e = edge_ends(panel, edge)
    return edge_length(s, e, edge.curvature)


def edge_polyline(panel: Panel, index: int, tolerance: float = 0.05) -> np.ndarray:
    """The edge as a polyline from its start vertex to its end vertex, (n + 1, 2)."""
    edge = panel.edges[index]
    s, e = edge_ends(panel, edge)
    n = curve_segments(s, e, edge.curvature, tolerance)
    return _pinned(edge_point(s, e, edge.curvature, np.linspace(0.0, 1.0, n + 1)), s, e)


def edge_length_bounds(panel: Panel, index: int) -> tuple[float, float]:
    """(lower, upper) bounds of an edge's length, cheap: exact for lines and arcs;
    chord and control-polygon length for Beziers (a Bezier is never longer than its
    control polygon)."""
    edge = panel.edges[index]
    (sx, sy), (ex, ey) = panel.vertices[edge.start], panel.vertices[edge.end]
    chord = math.hypot(ex - sx, ey - sy)
    c = edge.curvature
    if c is None:
        return chord, chord
    if isinstance(c, Circle):
        length = edge_length((sx, sy), (ex, ey), c)
        return length, length
    cp = bezier_controls((sx, sy), (ex, ey), c)
    return chord, float(np.hypot(*np.diff(cp, axis=0).T).sum())


#: Bernstein weights of degree 2 and 3 at t = k / n, k < n, by (degree, n)
_OUTLINE_W: dict[tuple[int, int], np.ndarray] = {}


def _outline_weights(degree: int, n: int) -> np.ndarray:
    w = _OUTLINE_W.get((degree, n))
    if w is None:
        t = np.linspace(0.0, 1.0, n + 1)[:-1, None]
        u = 1.0 - t
        w = np.hstack([math.comb(degree, k) * u ** (degree - k) * t**k for k in range(degree + 1)])
        _OUTLINE_W[(degree, n)] = w
    return w


def _bezier_outline(s: tuple, e: tuple, c: Quadratic | Cubic, tolerance: float) -> np.ndarray:
    """A Bezier edge's outline points (its end left out), from plain floats:
    the controls as :func:`bezier_controls` gives them, as many segments as
    :func:`_bezier_segments` chooses."""
    cp = _controls(s, e, c)
    degree = len(cp) - 1
    worst = 0.0
    for (ax, ay), (bx, by), (cx, cy) in zip(cp, cp[1:], cp[2:], strict=False):
        worst = max(worst, math.hypot((cx - bx) - (bx - ax), (cy - by) - (by - ay)))
    bound = degree * (degree - 1) * worst / 8
    n = int(min(max(math.ceil(math.sqrt(bound / tolerance)), 4), 128))
    return _outline_weights(degree, n) @ np.array(cp)


def panel_outline(panel: Panel, tolerance: float = 0.05) -> np.ndarray:
    """The closed outline as an (M, 2) polygon (first point not repeated)."""
    parts = []
    vertices = panel.vertices
    for edge in panel.edges:
        c = edge.curvature
        s = vertices[edge.start]
        if c is None:  # a straight edge adds its start point
            parts.append([s])
            continue
        e = vertices[edge.end]
        if s == e:
            parts.append([s])
            continue
        if isinstance(c, Circle):  # one arc geometry for both the count and the points
            arc = arc_geometry(s, e, c.radius, c.large_arc, c.right)
            pts = arc.point(even_steps(_arc_segments(arc, tolerance))[:-1])
        else:
            pts = _bezier_outline(s, e, c, tolerance)
        pts[0] = s  # exactly the vertex, not cos/sin of it
        parts.append(pts)
    if not parts:
        return np.zeros((0, 2))
    return np.vstack(parts).astype(float, copy=False)


def edge_area_term(s: np.ndarray, e: np.ndarray, curvature: Curvature | None) -> float:
    """Integral of (x dy - y dx) along the edge (twice its signed-area contribution)."""
    if curvature is None:
        return float(s[0] * e[1] - e[0] * s[1])
    if isinstance(curvature, Circle):
        if np.array_equal(s, e):
            return 0.0
        arc = arc_geometry(s, e, curvature.radius, curvature.large_arc, curvature.right)
        cx, cy = arc.center
        r, a0, a1 = arc.radius, arc.theta0, arc.theta0 + arc.sweep
        return float(
            r * (cx * (math.sin(a1) - math.sin(a0)) - cy * (math.cos(a1) - math.cos(a0)))
            + r * r * arc.sweep
        )
    cp = _controls(_xy(s), _xy(e), curvature)
    terms = []
    if len(cp) == 3:
        (ax, ay), (bx, by), (cx, cy) = cp
        for w, t, u in _GL_NODES:
            px = u * u * ax + 2 * u * t * bx + t * t * cx
            py = u * u * ay + 2 * u * t * by + t * t * cy
            qx = 2 * u * (bx - ax) + 2 * t * (cx - bx)
            qy = 2 * u * (by - ay) + 2 * t * (cy - by)
            terms.append(w * (px * qy - py * qx))
    else:
        (ax, ay), (bx, by), (cx, cy), (dx, dy) = cp
        for w, t, u in _GL_NODES:
            px = u**3 * ax + 3 * u * u * t * bx + 3 * u * t * t * cx + t**3 * dx
            py = u**3 * ay + 3 * u * u * t * by + 3 * u * t * t * cy + t**3 * dy
            qx = 3 * u * u * (bx - ax) + 6 * u * t * (cx - bx) + 3 * t * t * (dx - cx)
            qy = 3 * u * u * (by - ay) + 6 * u * t * (cy - by) + 3 * t * t * (dy - cy)
            terms.append(w * (px * qy - py * qx))
    r = terms  # summed as numpy sums 8 numbers (pairwise), for the same last bit
    return ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))


def panel_signed_area(panel: Panel) -> float:
    """Exact signed area (cm^2) enclosed by the edge loop; > 0 counter-clockwise."""
    total = 0.0
    for edge in panel.edges:
        s, e = edge_ends(panel, edge)
        total += edge_area_term(s, e, edge.curvature)
    return 0.5 * total


def panel_area(panel: Panel) -> float:
    return abs(panel_signed_area(panel))


def panel_orientation(panel: Panel) -> int:
    """+1 counter-clockwise, -1 clockwise, 0 degenerate."""
    a = panel_signed_area(panel)
    return 0 if a == 0 else (1 if a > 0 else -1)


def panel_bbox(panel: Panel, curves: bool = True) -> tuple[float, float, float, float]:
    """(min_x, min_y, max_x, max_y) of the outline (curves included) or of the vertices."""
    pts = panel_outline(panel) if curves else np.asarray(panel.vertices, dtype=float)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


def panel_perimeter(panel: Panel) -> float:
    return sum(panel_edge_length(panel, i) for i in range(len(panel.edges)))
