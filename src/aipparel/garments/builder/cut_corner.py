"""Cutting a shape into the corner of a panel (pygarment's ``ops.cut_corner``).

Armholes and necklines are made this way: a sleeve or a collar hands over the
curve its opening should follow (a chain of edges in its own frame), and the
torso panel's corner, two straight edges meeting at a vertex (side seam and
shoulder; shoulder and centre line), is replaced by that curve.

The rule, restated:

- The shape is only translated, never rotated or scaled. Its *opening* is the
  vector from its first start to its last end, taken with the chain running
  upwards (a chain whose first point lies above its last is reversed first).
- Of the two corner edges, call the one whose far end is lower the *lower*
  edge. A point ``p`` on the lower edge and a point ``q`` on the upper one are
  sought with ``q - p`` as close as possible to the opening; each point is
  given by its parameter along its edge, both kept in [0, 1], that minimise
  the squared error: a linear least-squares problem in a box, solved exactly
  (GarmentCode runs L-BFGS-B from (0.5, 0.5) on it, which stops within about
  1e-7 of that; inside ``operators.garmentcode_fits()`` so do we). Where the
  two edges are parallel the minimum is not unique and L-BFGS-B decides.
- The shape is moved to start at ``p``; the corner edges are cut back to the
  two points, keeping the parts away from the corner, and the shape goes in
  between: in the panel's loop the first corner edge's remainder, the shape
  (reoriented to run from the first edge to the second), then the second
  edge's remainder. The remainders end exactly where the shape starts and
  ends, so a shape that does not fit exactly bends the remainders, not itself.

The two corner edges may be given in either order: the pair is put in loop
order first (the first edge ends where the second starts). A fit that leaves
nothing of a corner edge is refused (GarmentCode cannot make the zero-length
remainder either).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from aipparel.garments.builder import operators
from aipparel.garments.builder.draft import Draft, Seg, line
from aipparel.garments.builder.errors import GarmentError
from aipparel.garments.builder.operators import remembered_fit

_SAME = 1e-9


def _same(a, b) -> bool:
    return bool(np.all(np.abs(np.asarray(a) - np.asarray(b)) <= _SAME))


def copy_chain(segs: list[Seg]) -> list[Seg]:
    """Independent copies of a chain of edges (labels dropped)."""
    out = [s.copy() for s in segs]
    for s in out:
        s.label = None
    return out


def reverse_chain(segs: list[Seg]) -> list[Seg]:
    """The chain run backwards: order and every edge's direction (in place)."""
    segs.reverse()
    for s in segs:
        s.reverse()
    return segs


def translate_chain(segs: list[Seg], delta) -> None:
    d = np.asarray(delta, dtype=float)
    for s in segs:
        s.start = s.start + d
        s.end = s.end + d


def _point(seg: Seg, t: float) -> np.ndarray:
    # a straight edge at parameter t, evaluated as svgpathtools does
    return seg.start + (seg.end - seg.start) * t


def box_least_squares(a: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    """The t in [0, 1]^2 minimising |a t - b|^2 (a: 2x2), or None where the
    columns of ``a`` are parallel (no unique minimum)."""
    det = a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]
    if abs(det) <= 1e-12 * np.linalg.norm(a[:, 0]) * np.linalg.norm(a[:, 1]):
        return None
    free = np.linalg.solve(a, b)
    if np.all((free >= 0.0) & (free <= 1.0)):
        return free
    # a convex quadratic: the minimum over the box lies on its boundary
    best, best_cost = None, math.inf
    for k in (0, 1):
        other = 1 - k
        col, rest = a[:, other], a[:, k]
        for fixed in (0.0, 1.0):
            r = b - rest * fixed
            t = min(max(float(col @ r) / float(col @ col), 0.0), 1.0)
            cand = np.empty(2)
            cand[k], cand[other] = fixed, t
            diff = a @ cand - b
            cost = float(diff @ diff)
            if cost < best_cost:
                best, best_cost = cand, cost
    return best


@dataclass
class CornerCut:
    """What :func:`cut_corner` did: the inserted edges (in loop order) and, for
    each corner edge, the remainder that took its place."""

    inserted: list[Seg]
    replaced: dict[int, Seg]  # id(old corner edge) -> its remainder


def cut_corner(shape: list[Seg], draft: Draft, corner: list[Seg]) -> CornerCut:
    """Replace the corner made by the two straight edges ``corner`` of ``draft``
    with a copy of the chain ``shape`` (see the module notes)."""
    if len(corner) != 2:
        raise GarmentError("rejected: a corner cut needs exactly two panel edges")
    first, second = corner
    if _same(first.start, second.end) and not _same(first.end, second.start):
        first, second = second, first
    if first.is_curve or second.is_curve or first.arc or second.arc:
        raise GarmentError("not implemented: cutting a corner of curved edges")

    piece = copy_chain(shape)
    if len(piece) > 1 and _same(piece[0].start, piece[-1].end):
        piece.reverse()
    if piece[0].start[1] > piece[-1].end[1]:
        reverse_chain(piece)
        translate_chain(piece, -piece[0].start)
    opening = piece[-1].end - piece[0].start

    lower, upper = first, second
    swapped = bool(first.start[1] > second.end[1])
    if swapped:
        lower, upper = second, first

    def misfit(t: np.ndarray) -> float:
        diff = _point(upper, t[1]) - _point(lower, t[0])
        return float((diff[0] - opening[0]) ** 2 + (diff[1] - opening[1]) ** 2)

    def lbfgsb() -> np.ndarray:
        return minimize(misfit, [0.5, 0.5], bounds=[(0, 1), (0, 1)]).x

    inputs = (lower.start, lower.end, upper.start, upper.end, opening)
    if operators._EXACT[0]:
        x = remembered_fit("corner-exact", inputs, lbfgsb)
    else:
        a = np.column_stack([lower.start - lower.end, upper.end - upper.start])
        x = box_least_squares(a, opening - upper.start + lower.start)
        if x is None:
            x = remembered_fit("corner", inputs, lbfgsb)
    t_lower, t_upper = (float(v) for v in x)
    translate_chain(piece, _point(lower, t_lower) - piece[0].start)

    t_first, t_second = t_lower, t_upper
    if swapped:
        reverse_chain(piece)
        t_first, t_second = t_upper, t_lower
    if t_first <= 0.0 or t_second >= 1.0:
        raise GarmentError(f"rejected: the cut leaves nothing of an edge of panel {draft.name}")

    keep_first = line(first.start, piece[0].start.copy())
    keep_second = line(piece[-1].end.copy(), second.end)
    # share the junction points as GarmentCode's edges share vertex objects
    keep_first.end = piece[0].start
    keep_second.start = piece[-1].end
    draft.segs.remove(first)
    draft.substitute(second, [keep_first, *piece, keep_second])
    return CornerCut(piece, {id(first): keep_first, id(second): keep_second})
