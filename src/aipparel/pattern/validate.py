"""Validation: structured findings about whether a pattern can be sewn and simulated.

``validate(pattern)`` returns a list of :class:`Finding` (it never prints or
raises). Errors make a pattern unusable; warnings are worth a look but can be
legitimate (a gathered seam joins edges of different lengths on purpose).

Errors: ``index_out_of_range``, ``too_few_vertices``, ``too_few_edges``,
``loop_not_closed``, ``zero_length_edge``, ``arc_radius_too_small``,
``self_intersection``, ``stitch_missing_panel``, ``stitch_missing_edge``,
``stitch_self``, ``edge_in_two_stitches``, ``panel_order_unknown``, ``no_area``,
``no_panels``.
Warnings: ``stitch_length_mismatch`` (with the length ratio),
``inverted_orientation`` (the edge loop's normal points into the body),
``outline_sliver`` (the flattened outline touches or crosses itself where
GarmentCode's crossing test sees no crossing: a curve grazing its neighbour),
``unused_vertex``, ``panel_order_missing``, ``panel_order_duplicate``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Literal

import numpy as np
import shapely

from aipparel.pattern.errors import panel_path
from aipparel.pattern.geometry import (
    _controls,
    arc_geometry,
    edge_length_bounds,
    edge_polyline,
    panel_edge_length,
    panel_outline,
)
from aipparel.pattern.placement import panel_normal, to_world
from aipparel.pattern.spec import Circle, Panel, Pattern

Severity = Literal["error", "warning"]

#: stitched edges whose lengths differ by more than this ratio get a warning
LENGTH_RATIO_TOLERANCE = 1.05
#: a loop's normal this much against the outward direction is "inverted"
INVERTED_COSINE = -0.5
ZERO_LENGTH = 1e-6  # cm
#: a fold over this share of a panel's area: the builder refuses a top's torso
#: folded this much before the rest is built (in all 859 of GarmentCode's 3,326
#: attempts with such a fold, the panel's edges also cross by its test)
FOLD_FRACTION = 0.005


@dataclass(frozen=True, slots=True)
class Finding:
    severity: Severity
    code: str
    message: str
    panel: str | None = None
    edge: int | None = None
    path: str = ""

    def to_dict(self) -> dict:
        return asdict(self)

    def __str__(self) -> str:
        where = f"{self.path}: " if self.path else ""
        return f"{self.severity}: {where}{self.message} [{self.code}]"


def is_valid(findings: list[Finding]) -> bool:
    return not any(f.severity == "error" for f in findings)


def pattern_is_valid(pattern: Pattern) -> bool:
    """True when the pattern has no validation error (warnings are not computed)."""
    return is_valid(validate(pattern, warnings=False))


def _err(code: str, message: str, panel=None, edge=None, path="") -> Finding:
    return Finding("error", code, message, panel, edge, path)


def _warn(code: str, message: str, panel=None, edge=None, path="") -> Finding:
    return Finding("warning", code, message, panel, edge, path)


# --------------------------------------------------------------------------- structure


def _panel_structure(name: str, panel: Panel) -> list[Finding]:
    out = []
    nv = len(panel.vertices)
    base = panel_path(name)
    if nv < 3:
        out.append(
            _err(
                "too_few_vertices",
                f"a panel needs at least 3 vertices, has {nv}",
                name,
                None,
                f"{base}.vertices",
            )
        )
    if len(panel.edges) < 2:
        out.append(
            _err(
                "too_few_edges",
                f"a panel needs at least 2 edges, has {len(panel.edges)}",
                name,
                None,
                f"{base}.edges",
            )
        )
    for i, e in enumerate(panel.edges):
        for j, v in enumerate((e.start, e.end)):
            if v >= nv:
                out.append(
                    _err(
                        "index_out_of_range",
                        f"vertex {v} does not exist ({nv} vertices)",
                        name,
                        i,
                        f"{base}.edges[{i}].endpoints[{j}]",
                    )
                )
    return out


def structural_errors(pattern: Pattern) -> list[Finding]:
    """Faults that make the pattern unusable by any geometry (indices that point nowhere)."""
    out: list[Finding] = []
    for name, panel in pattern.panels.items():
        out.extend(f for f in _panel_structure(name, panel) if f.code == "index_out_of_range")
    for k, st in enumerate(pattern.stitches):
        for j, side in enumerate((st.a, st.b)):
            path = f"stitches[{k}][{j}]"
            panel = pattern.panels.get(side.panel)
            if panel is None:
                out.append(
                    _err(
                        "stitch_missing_panel",
                        f"panel {side.panel!r} does not exist",
                        side.panel,
                        side.edge,
                        f"{path}.panel",
                    )
                )
            elif side.edge >= len(panel.edges):
                out.append(
                    _err(
                        "stitch_missing_edge",
                        f"edge {side.edge} does not exist (panel {side.panel!r} has {len(panel.edges)} edges)",
                        side.panel,
                        side.edge,
                        f"{path}.edge",
                    )
                )
    return out


# --------------------------------------------------------------------------- geometry


def _panel_geometry(
    name: str, panel: Panel, locate: bool = True, warnings: bool = True
) -> tuple[list[Finding], np.ndarray | None]:
    """Loop, zero-length, arc and self-intersection checks; the outline when usable."""
    out: list[Finding] = []
    base = panel_path(name)
    edges = panel.edges
    n = len(edges)
    for i, e in enumerate(edges):
        nxt = edges[(i + 1) % n]
        if e.end != nxt.start:
            out.append(
                _err(
                    "loop_not_closed",
                    f"edge {i} ends at vertex {e.end} but edge {(i + 1) % n} starts at vertex {nxt.start}",
                    name,
                    i,
                    f"{base}.edges[{i}].endpoints",
                )
            )
    used = {e.start for e in edges} | {e.end for e in edges}
    unused = sorted(set(range(len(panel.vertices))) - used)
    if unused:
        out.append(
            _warn(
                "unused_vertex",
                f"vertices {unused} are not used by any edge",
                name,
                None,
                f"{base}.vertices",
            )
        )

    for i, e in enumerate(edges):
        (sx, sy), (tx, ty) = panel.vertices[e.start], panel.vertices[e.end]
        chord = math.hypot(tx - sx, ty - sy)
        path = f"{base}.edges[{i}]"
        if chord <= ZERO_LENGTH:
            out.append(
                _err(
                    "zero_length_edge",
                    f"edge {i} starts and ends at the same point ({sx}, {sy})",
                    name,
                    i,
                    f"{path}.endpoints",
                )
            )
            continue
        c = e.curvature
        if isinstance(c, Circle) and c.radius < chord / 2 * (1 - 1e-9):
            out.append(
                _err(
                    "arc_radius_too_small",
                    f"arc radius {c.radius:.6g} cm is below half its chord ({chord / 2:.6g} cm)",
                    name,
                    i,
                    f"{path}.curvature.params[0]",
                )
            )
    if any(f.severity == "error" for f in out) or len(panel.vertices) < 3 or n < 2:
        return out, None
    outline = panel_outline(panel)
    if _distinct_points_below_3(outline):
        out.append(
            _err(
                "no_area",
                "the outline encloses no area (all its points are on at most two spots)",
                name,
                None,
                base,
            )
        )
        return out, None
    out.extend(_crossings(name, panel, outline, locate, warnings))
    return out, outline


def _distinct_points_below_3(outline: np.ndarray) -> bool:
    if len(outline) < 3:
        return True
    a, b, c = (tuple(p) for p in outline[:3].tolist())
    if a != b and a != c and b != c:  # the usual case: the first three differ
        return False
    other = (outline != outline[0]).any(axis=1)
    if not other.any():
        return True
    third = other & (outline != outline[other][0]).any(axis=1)
    return not third.any()


def _crossings(
    name: str, panel: Panel, outline: np.ndarray, locate: bool = True, warnings: bool = True
) -> list[Finding]:
    """Where the outline crosses itself.

    Edges that cross by GarmentCode's test (:func:`crossing_edges`) are an
    error: GarmentCode's sampler drops such designs (992 of the 3,326 attempts
    behind the reference data; the builder finds the same 992). Any other
    self-touching of the flattened outline is the warning ``outline_sliver``:
    a curve grazing a neighbouring edge, crossing it only between the chord
    points GarmentCode checks an arc by (20 panels of 4 of GarmentCode's own
    1,500 accepted patterns, each under 1 cm^2).
    """
    base = panel_path(name)
    pair = crossing_edges(panel)
    if pair is not None:
        return [
            _err(
                "self_intersection",
                f"edges {pair[0]} and {pair[1]} cross",
                name,
                pair[0],
                f"{base}.edges[{pair[0]}]",
            )
        ]
    fold = _fold(outline) if warnings else None
    if fold is None:
        return []
    folded, covered = fold
    pair = _first_crossing(panel) if locate else None
    what = f"edges {pair[0]} and {pair[1]} touch" if pair else "the outline touches itself"
    share = f"{100 * folded / covered:.3f}% of the panel" if covered > 0 else "no area"
    return [
        _warn(
            "outline_sliver",
            f"{what}, a sliver of {folded:.3g} cm^2 ({share}), no crossing by GarmentCode's test",
            name,
            pair[0] if pair else None,
            f"{base}.edges[{pair[0]}]" if pair else base,
        )
    ]


def _fold(outline: np.ndarray) -> tuple[float, float] | None:
    """(area folded over, area covered) of a self-crossing outline; None if simple.

    The area covered is that of the union of the regions the outline encloses
    (GEOS's "structure" repair, about ten times faster than its "linework" one,
    which keeps only the regions enclosed an odd number of times: the two agree
    wherever no region is enclosed twice, as on all 1,345 self-crossing
    outlines of 3,000 sampled designs). The signed area counts a region the
    outline runs around backwards negatively, so half the difference is the
    area folded over."""
    if shapely.is_simple(shapely.linearrings(outline)):
        return None
    x, y = outline[:, 0], outline[:, 1]
    net = abs(float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)) / 2)
    covered = float(shapely.area(shapely.make_valid(shapely.polygons(outline), method="structure")))
    return max(covered - net, 0.0) / 2, covered


def fold_share(panel: Panel) -> float:
    """The share of a panel's covered area that its (flattened) outline folds
    over itself: 0 for a simple outline."""
    fold = _fold(panel_outline(panel))
    if fold is None:
        return 0.0
    folded, covered = fold
    return folded / covered if covered > 0 else math.inf


def _first_crossing(panel: Panel) -> tuple[int, int] | None:
    """The first pair of edges that meet other than at a shared end vertex."""
    n = len(panel.edges)
    lines = [shapely.LineString(edge_polyline(panel, i)) for i in range(n)]
    shapely.prepare(lines)
    for i in range(n):
        for j in range(i + 1, n):
            if not lines[i].intersects(lines[j]):
                continue
            ends = {panel.edges[i].start, panel.edges[i].end} & {
                panel.edges[j].start,
                panel.edges[j].end,
            }
            touch = lines[i].intersection(lines[j])
            for v in ends:
                touch = touch.difference(shapely.Point(panel.vertices[v]).buffer(1e-7))
            if not touch.is_empty:
                return i, j
    return None


# --------------------------------------------------------------------------- crossings

# GarmentCode refuses a sampled design when any panel's edges cross
# (``Panel.is_self_intersecting`` in pygarment): every pair of edges is
# intersected, a circular arc standing in as ARC_CHORDS straight chords, and a
# meeting counts unless it is where one edge ends and the other begins (the two
# parameters within END_TOLERANCE of 0 and 1). Lines are intersected exactly
# (parallel ones never), a Bezier with a line through the roots of its distance
# to it, two Beziers by halving both until their boxes shrink to a point.

#: GarmentCode checks a circular arc as this many chords of equal angle
ARC_CHORDS = 11
#: a meeting this close (in both edges' parameters) to one edge's end and the
#: other's start is the vertex they share, not a crossing
END_TOLERANCE = 1e-4
#: segments whose directions' cross product is this small (cm^2) are parallel
PARALLEL = 1e-8
#: a root of a Bezier's distance to a line with an imaginary part this small is real
REAL_ROOT = 1e-8
#: two Bezier pieces whose boxes are both this small (cm) and overlap meet
MEET = 1e-6
#: halvings two Beziers may take before they count as meeting (curves that
#: run along each other for a stretch)
BEZIER_BUDGET = 20_000

#: (i, j) index pairs i < j of n pieces, by n
_PAIRS: dict[int, tuple[np.ndarray, np.ndarray]] = {}
#: Bernstein -> power basis (highest power first), by degree
_POWER = {
    2: np.array([[1.0, -2.0, 1.0], [-2.0, 2.0, 0.0], [1.0, 0.0, 0.0]]),
    3: np.array(
        [[-1.0, 3.0, -3.0, 1.0], [3.0, -6.0, 3.0, 0.0], [-3.0, 3.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]]
    ),
}


def _pieces(panel: Panel) -> tuple[np.ndarray, list[int], list[tuple[int, list]]]:
    """The straight pieces (an (N, 4) array of x0, y0, x1, y1), the edge of each,
    and the Beziers (edge, control points as float pairs)."""
    lines: list[tuple[float, float, float, float]] = []
    line_edge: list[int] = []
    beziers: list[tuple[int, list]] = []
    vertices = panel.vertices
    for i, e in enumerate(panel.edges):
        (sx, sy), (ex, ey) = vertices[e.start], vertices[e.end]
        c = e.curvature
        if c is None:
            lines.append((sx, sy, ex, ey))
            line_edge.append(i)
        elif isinstance(c, Circle):
            arc = arc_geometry((sx, sy), (ex, ey), c.radius, c.large_arc, c.right)
            (cx, cy), r = arc.center.tolist(), arc.radius
            ax, ay = sx, sy
            for k in range(1, ARC_CHORDS):
                angle = arc.theta0 + arc.sweep * (k / ARC_CHORDS)
                bx, by = cx + r * math.cos(angle), cy + r * math.sin(angle)
                lines.append((ax, ay, bx, by))
                ax, ay = bx, by
            lines.append((ax, ay, ex, ey))
            line_edge.extend([i] * ARC_CHORDS)
        else:
            beziers.append((i, _controls((sx, sy), (ex, ey), c)))
    return np.array(lines, dtype=float).reshape(-1, 4), line_edge, beziers


def _pairs(n: int) -> tuple[np.ndarray, np.ndarray]:
    pairs = _PAIRS.get(n)
    if pairs is None:
        pairs = _PAIRS[n] = np.triu_indices(n, 1)
    return pairs


def _shared_end(ta: float, tb: float) -> bool:
    """Whether a meeting at parameters ``ta``, ``tb`` is one edge's end on the other's start."""
    lo, hi = (ta, tb) if ta <= tb else (tb, ta)
    return lo < END_TOLERANCE and hi > 1 - END_TOLERANCE


def _lines_cross(lines: np.ndarray) -> tuple[int, int] | None:
    """The first two straight pieces that meet other than at a shared end."""
    if len(lines) < 2:
        return None
    from aipparel.pattern.crossing_kernel import first_line_crossing

    i, j = first_line_crossing(lines, PARALLEL, END_TOLERANCE)
    return None if i < 0 else (i, j)


def lines_cross_numpy(lines: np.ndarray) -> tuple[int, int] | None:
    """:func:`_lines_cross` in numpy (the formulas the compiled loop runs; the
    tests compare the two)."""
    if len(lines) < 2:
        return None
    i, j = _pairs(len(lines))
    lo = np.minimum(lines[:, :2], lines[:, 2:])
    hi = np.maximum(lines[:, :2], lines[:, 2:])
    near = np.flatnonzero(((lo[i] <= hi[j]) & (lo[j] <= hi[i])).all(axis=1))
    i, j = i[near], j[near]
    start = lines[:, :2]
    d = lines[:, 2:] - start
    di, dj, w = d[i], d[j], start[j] - start[i]
    den = di[:, 0] * dj[:, 1] - di[:, 1] * dj[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        ti = (w[:, 0] * dj[:, 1] - w[:, 1] * dj[:, 0]) / den
        tj = (w[:, 0] * di[:, 1] - w[:, 1] * di[:, 0]) / den
    meet = (np.abs(den) > PARALLEL) & (ti >= 0) & (ti <= 1) & (tj >= 0) & (tj <= 1)
    first, last = np.minimum(ti, tj), np.maximum(ti, tj)
    hits = np.flatnonzero(meet & ~((first < END_TOLERANCE) & (last > 1 - END_TOLERANCE)))
    if len(hits) == 0:
        return None
    k = hits[0]
    return int(i[k]), int(j[k])


def _bezier_meets_line(cp: list, line) -> bool:
    """Whether a Bezier meets a straight piece other than at a shared end."""
    x0, y0, x1, y1 = line
    dx, dy = x1 - x0, y1 - y0
    length = math.hypot(dx, dy)
    # the controls in the line's frame: along it (x) and to its left (y)
    ys = [(dx * (py - y0) - dy * (px - x0)) / length for px, py in cp]
    low, high = min(ys), max(ys)
    if low > 0 or high < 0:
        return False  # the curve lies in its controls' hull, off the line
    xs = [(dx * (px - x0) + dy * (py - y0)) / length for px, py in cp]
    if min(xs) > length or max(xs) < 0:
        return False
    degree = len(cp) - 1
    inner = ys[1:-1]
    for end, t in ((0, 0.0), (degree, 1.0)):
        other = ys[degree - end]
        if ys[end] == 0 and (min(inner) > 0 and other > 0 or max(inner) < 0 and other < 0):
            # only this end of the curve is on the line (its other controls are
            # all on one side): the one meeting, unless it misses the segment
            x = xs[end]
            return 0 <= x <= length and not _shared_end(t, x / length)
    for root in np.roots(_POWER[degree] @ np.array(ys)).tolist():
        t = root.real
        if abs(root.imag) >= REAL_ROOT or not 0 <= t <= 1:
            continue
        u = 1 - t
        if degree == 2:
            x = u * u * xs[0] + 2 * u * t * xs[1] + t * t * xs[2]
        else:
            x = u * u * u * xs[0] + 3 * u * t * (u * xs[1] + t * xs[2]) + t * t * t * xs[3]
        if 0 <= x <= length and not _shared_end(t, x / length):
            return True
    return False


def _halves(cp: list) -> tuple[list, list]:
    """De Casteljau's split of a Bezier at t = 1/2."""
    if len(cp) == 3:
        (ax, ay), (bx, by), (cx, cy) = cp
        abx, aby, bcx, bcy = (ax + bx) / 2, (ay + by) / 2, (bx + cx) / 2, (by + cy) / 2
        m = ((abx + bcx) / 2, (aby + bcy) / 2)
        return [cp[0], (abx, aby), m], [m, (bcx, bcy), cp[2]]
    (ax, ay), (bx, by), (cx, cy), (dx, dy) = cp
    abx, aby, bcx, bcy = (ax + bx) / 2, (ay + by) / 2, (bx + cx) / 2, (by + cy) / 2
    cdx, cdy = (cx + dx) / 2, (cy + dy) / 2
    abcx, abcy, bcdx, bcdy = (abx + bcx) / 2, (aby + bcy) / 2, (bcx + cdx) / 2, (bcy + cdy) / 2
    m = ((abcx + bcdx) / 2, (abcy + bcdy) / 2)
    return [cp[0], (abx, aby), (abcx, abcy), m], [m, (bcdx, bcdy), (cdx, cdy), cp[3]]


def _box(cp: list) -> tuple[float, float, float, float]:
    if len(cp) == 3:
        (ax, ay), (bx, by), (cx, cy) = cp
        return min(ax, bx, cx), min(ay, by, cy), max(ax, bx, cx), max(ay, by, cy)
    (ax, ay), (bx, by), (cx, cy), (dx, dy) = cp
    return min(ax, bx, cx, dx), min(ay, by, cy, dy), max(ax, bx, cx, dx), max(ay, by, cy, dy)


def _apart(corner: tuple, before: list, after: list) -> bool:
    """Whether a line through ``corner`` has the controls ``before`` (of the
    curve ending there) strictly on one side and ``after`` (of the curve
    starting there) strictly on the other: then the curves, each in its
    controls' hull, meet at the corner only. The line's normal is the
    difference of the two curves' directions away from the corner."""
    px, py = corner
    ax, ay = next((q for q in reversed(before) if q != corner), corner)
    bx, by = next((q for q in after if q != corner), corner)
    la, lb = math.hypot(ax - px, ay - py), math.hypot(bx - px, by - py)
    if la == 0 or lb == 0:
        return False
    nx, ny = (ax - px) / la - (bx - px) / lb, (ay - py) / la - (by - py) / lb
    return all(
        nx * (qx - px) + ny * (qy - py) > 0 for qx, qy in before if (qx, qy) != corner
    ) and all(nx * (qx - px) + ny * (qy - py) < 0 for qx, qy in after if (qx, qy) != corner)


def _beziers_meet(cpa: list, cpb: list) -> bool:
    """Whether two Beziers meet other than at a shared end: both are halved
    while their control boxes overlap, until the boxes are points."""
    todo = [(cpa, 0.0, 1.0, cpb, 0.0, 1.0)]
    steps = 0
    tol = END_TOLERANCE
    a_then_b = cpa[-1] == cpb[0]  # a ends where b starts
    b_then_a = cpb[-1] == cpa[0]
    while todo:
        a, a0, a1, b, b0, b1 = todo.pop()
        if (a1 < tol and b0 > 1 - tol) or (a0 > 1 - tol and b1 < tol):
            continue  # all of it is the shared end
        if a_then_b and a1 == 1.0 and b0 == 0.0 and _apart(cpb[0], a, b):
            continue
        if b_then_a and b1 == 1.0 and a0 == 0.0 and _apart(cpa[0], b, a):
            continue
        steps += 1
        if steps > BEZIER_BUDGET:
            return True
        ax0, ay0, ax1, ay1 = _box(a)
        bx0, by0, bx1, by1 = _box(b)
        if ax0 > bx1 or bx0 > ax1 or ay0 > by1 or by0 > ay1:
            continue
        if max(ax1 - ax0, ay1 - ay0, bx1 - bx0, by1 - by0) < MEET:
            if not _shared_end((a0 + a1) / 2, (b0 + b1) / 2):
                return True
            continue
        am, bm = (a0 + a1) / 2, (b0 + b1) / 2
        (al, ar), (bl, br) = _halves(a), _halves(b)
        todo += [(al, a0, am, bl, b0, bm), (al, a0, am, br, bm, b1)]
        todo += [(ar, am, a1, bl, b0, bm), (ar, am, a1, br, bm, b1)]
    return False


def crossing_edges(panel: Panel) -> tuple[int, int] | None:
    """Two edges of the panel that cross by GarmentCode's test (see above), or
    None. The panel must have no zero-length edge."""
    lines, line_edge, beziers = _pieces(panel)
    pair = _lines_cross(lines)
    if pair is not None:
        a, b = line_edge[pair[0]], line_edge[pair[1]]
        return (a, b) if a <= b else (b, a)
    if not beziers:
        return None
    lo = np.minimum(lines[:, :2], lines[:, 2:])
    hi = np.maximum(lines[:, :2], lines[:, 2:])
    for k, (edge, cp) in enumerate(beziers):
        x0, y0, x1, y1 = _box(cp)
        near = ((lo[:, 0] <= x1) & (lo[:, 1] <= y1) & (hi[:, 0] >= x0) & (hi[:, 1] >= y0)).tolist()
        for m, close in enumerate(near):
            if close and _bezier_meets_line(cp, lines[m].tolist()):
                other = line_edge[m]
                return (edge, other) if edge <= other else (other, edge)
        for other, cq in beziers[k + 1 :]:
            qx0, qy0, qx1, qy1 = _box(cq)
            if qx0 <= x1 and x0 <= qx1 and qy0 <= y1 and y0 <= qy1 and _beziers_meet(cp, cq):
                return (edge, other) if edge <= other else (other, edge)
    return None


def _orientation(name: str, panel: Panel, outline: np.ndarray) -> Finding | None:
    """Warn when the loop's normal (right-hand rule) points into the body.

    The body stands on the y axis; "outward" is the horizontal direction from that
    axis to the panel's centroid. Panels almost edge-on to it are not judged.
    """
    x, y = outline[:, 0], outline[:, 1]
    xn, yn = np.append(x[1:], x[0]), np.append(y[1:], y[0])
    cross = x * yn - xn * y
    area = float(cross.sum()) / 2  # the sampled outline's signed area: its sign is all we need
    if area == 0:
        return None
    cx = float(((x + xn) * cross).sum()) / (6 * area)
    cy = float(((y + yn) * cross).sum()) / (6 * area)
    c3 = to_world(panel, [[cx, cy]])[0]
    outward = np.array([c3[0], 0.0, c3[2]])
    norm = float(np.linalg.norm(outward))
    if norm < 1e-6:
        return None
    normal = panel_normal(panel, 1 if area > 0 else -1)
    cosine = float(normal @ outward) / norm
    if cosine < INVERTED_COSINE:
        return _warn(
            "inverted_orientation",
            f"the edge loop's normal points into the body (cosine {cosine:.2f} with the outward direction)",
            name,
            None,
            f"{panel_path(name)}.edges",
        )
    return None


# --------------------------------------------------------------------------- stitches


def _stitches(pattern: Pattern, usable: set[str], lengths: bool = True) -> list[Finding]:
    out: list[Finding] = []
    seen: dict[tuple[str, int], int] = {}
    for k, st in enumerate(pattern.stitches):
        path = f"stitches[{k}]"
        sides = [(st.a.panel, st.a.edge), (st.b.panel, st.b.edge)]
        if not all(p in pattern.panels and i < len(pattern.panels[p].edges) for p, i in sides):
            continue  # reported by structural_errors
        if sides[0] == sides[1]:
            out.append(
                _err(
                    "stitch_self",
                    f"stitch {k} joins edge {sides[0][1]} of {sides[0][0]!r} to itself",
                    sides[0][0],
                    sides[0][1],
                    path,
                )
            )
            continue
        for j, key in enumerate(sides):
            if key in seen:
                out.append(
                    _err(
                        "edge_in_two_stitches",
                        f"edge {key[1]} of {key[0]!r} is already in stitch {seen[key]}",
                        key[0],
                        key[1],
                        f"{path}[{j}]",
                    )
                )
            else:
                seen[key] = k
        if not lengths or sides[0][0] not in usable or sides[1][0] not in usable:
            continue
        pa, pb = pattern.panels[sides[0][0]], pattern.panels[sides[1][0]]
        (la, ha), (lb, hb) = (
            edge_length_bounds(pa, sides[0][1]),
            edge_length_bounds(pb, sides[1][1]),
        )
        if min(la, lb) > 0 and max(ha / lb, hb / la) <= LENGTH_RATIO_TOLERANCE:
            continue  # within tolerance whatever the exact lengths are
        a = panel_edge_length(pa, sides[0][1]) if la != ha else la
        b = panel_edge_length(pb, sides[1][1]) if lb != hb else lb
        if min(a, b) <= 0:
            continue
        ratio = max(a, b) / min(a, b)
        if ratio > LENGTH_RATIO_TOLERANCE:
            out.append(
                _warn(
                    "stitch_length_mismatch",
                    f"stitched edges differ in length: {a:.2f} cm ({sides[0][0]} edge {sides[0][1]}) vs "
                    f"{b:.2f} cm ({sides[1][0]} edge {sides[1][1]}), ratio {ratio:.3f}",
                    sides[0][0],
                    sides[0][1],
                    path,
                )
            )
    return out


def _panel_order(pattern: Pattern) -> list[Finding]:
    if pattern.panel_order is None:
        return []
    out: list[Finding] = []
    seen: set[str] = set()
    for i, n in enumerate(pattern.panel_order):
        path = f"panel_order[{i}]"
        if n in seen:
            out.append(
                _warn("panel_order_duplicate", f"panel {n!r} is listed twice", n, None, path)
            )
        seen.add(n)
        if n not in pattern.panels:
            out.append(_err("panel_order_unknown", f"panel {n!r} does not exist", n, None, path))
    missing = sorted(set(pattern.panels) - seen)
    if missing:
        out.append(
            _warn(
                "panel_order_missing", f"panels {missing} are not listed", None, None, "panel_order"
            )
        )
    return out


# --------------------------------------------------------------------------- entry point


def validate(pattern: Pattern, warnings: bool = True, locate: bool = True) -> list[Finding]:
    """All findings in a stable order: per panel (file order), stitches, panel_order.

    ``warnings=False`` skips the checks that can only warn (orientation, stitched
    lengths, slivers): the same errors, about twice as fast, for when only
    validity counts. ``locate=False`` does not look for the two edges of a
    sliver (a crossing names its edges either way): its warning names the panel
    only. The codes found are the same either way.
    """
    structure = structural_errors(pattern)
    findings: list[Finding] = []
    broken = {f.panel for f in structure if f.code == "index_out_of_range"}
    usable: set[str] = set()
    for name, panel in pattern.panels.items():
        findings.extend(_panel_structure(name, panel))
        if name in broken or not panel.edges:
            continue
        geo, outline = _panel_geometry(name, panel, locate, warnings)
        findings.extend(geo)
        if outline is not None:
            usable.add(name)
            inverted = _orientation(name, panel, outline) if warnings else None
            if inverted:
                findings.append(inverted)
    findings.extend(f for f in structure if f.code.startswith("stitch_"))
    findings.extend(_stitches(pattern, usable, lengths=warnings))
    findings.extend(_panel_order(pattern))
    if not pattern.panels:
        findings.append(_err("no_panels", "the pattern has no panels", None, None, "panels"))
    return findings


def summarize(findings: list[Finding]) -> dict[str, int]:
    counts: dict[str, int] = {}
    for f in findings:
        counts[f.code] = counts.get(f.code, 0) + 1
    return dict(sorted(counts.items()))


__all__ = [
    "FOLD_FRACTION",
    "Finding",
    "crossing_edges",
    "fold_share",
    "is_valid",
    "structural_errors",
    "summarize",
    "validate",
]
