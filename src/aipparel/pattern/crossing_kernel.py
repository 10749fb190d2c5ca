"""The straight-piece part of :func:`aipparel.pattern.validate.crossing_edges`,
compiled by numba: every pair of a panel's straight pieces (its lines and the
chords its arcs are checked as) intersected, about fifty times faster than the
same arithmetic on numpy arrays for the few dozen pieces of a panel. Imported
by ``validate`` on first use, so that reading patterns never loads numba;
``tests/test_self_intersection.py`` checks it against the numpy formulas.
"""

from __future__ import annotations

import numba


@numba.njit(cache=True)
def first_line_crossing(lines, parallel, tolerance):
    """(i, j), i < j, of the first two pieces (rows x0, y0, x1, y1 of ``lines``)
    that meet, other than where one ends and the other starts (both parameters
    within ``tolerance`` of 0 and 1); pieces whose directions' cross product is
    at most ``parallel`` never meet. (-1, -1) when none do."""
    n = lines.shape[0]
    for i in range(n):
        ax, ay, bx, by = lines[i, 0], lines[i, 1], lines[i, 2], lines[i, 3]
        lox, hix = min(ax, bx), max(ax, bx)
        loy, hiy = min(ay, by), max(ay, by)
        dix, diy = bx - ax, by - ay
        for j in range(i + 1, n):
            cx, cy, ex, ey = lines[j, 0], lines[j, 1], lines[j, 2], lines[j, 3]
            if min(cx, ex) > hix or max(cx, ex) < lox or min(cy, ey) > hiy or max(cy, ey) < loy:
                continue
            djx, djy = ex - cx, ey - cy
            den = dix * djy - diy * djx
            if abs(den) <= parallel:
                continue
            wx, wy = cx - ax, cy - ay
            ti = (wx * djy - wy * djx) / den
            tj = (wx * diy - wy * dix) / den
            if ti < 0 or ti > 1 or tj < 0 or tj > 1:
                continue
            first, last = min(ti, tj), max(ti, tj)
            if first < tolerance and last > 1 - tolerance:
                continue
            return i, j
    return -1, -1
