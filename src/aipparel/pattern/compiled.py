"""Bezier measures compiled by numba: the arc length of a Bezier and the curve
parameters at given shares of its length.

Both run on every new curve while a garment is built (tens per garment), where
numpy's per-call overhead on arrays of four points costs far more than the
arithmetic. The functions here do the same arithmetic as loops, compiled on
first use (a few seconds, then loaded from numba's cache next to this file).
:mod:`aipparel.pattern.geometry` imports this module only when it measures a
curve, so that reading and writing patterns never loads numba.
``tests/test_compiled.py`` checks the length against a dense quadrature (1e-11)
and the parameters against the same table method in numpy (1e-12).
"""

from __future__ import annotations

import math

import numba
import numpy as np

# 16-point Gauss-Legendre on [0, 1] for the adaptive length
_X16, _W16 = np.polynomial.legendre.leggauss(16)
GL16_T = np.ascontiguousarray(0.5 * (_X16 + 1.0))
GL16_W = np.ascontiguousarray(0.5 * _W16)


@numba.njit(cache=True)
def _speed(cp, t):
    """|B'(t)| of the Bezier with control points ``cp`` ((3, 2) or (4, 2))."""
    u = 1.0 - t
    if cp.shape[0] == 3:
        dx = 2 * u * (cp[1, 0] - cp[0, 0]) + 2 * t * (cp[2, 0] - cp[1, 0])
        dy = 2 * u * (cp[1, 1] - cp[0, 1]) + 2 * t * (cp[2, 1] - cp[1, 1])
    else:
        dx = (
            3 * u * u * (cp[1, 0] - cp[0, 0])
            + 6 * u * t * (cp[2, 0] - cp[1, 0])
            + 3 * t * t * (cp[3, 0] - cp[2, 0])
        )
        dy = (
            3 * u * u * (cp[1, 1] - cp[0, 1])
            + 6 * u * t * (cp[2, 1] - cp[1, 1])
            + 3 * t * t * (cp[3, 1] - cp[2, 1])
        )
    return math.sqrt(dx * dx + dy * dy)


@numba.njit(cache=True)
def _gl(cp, a, b, nodes, weights):
    total = 0.0
    for i in range(nodes.shape[0]):
        total += weights[i] * _speed(cp, a + (b - a) * nodes[i])
    return (b - a) * total


@numba.njit(cache=True)
def _poly(c, n, t):
    """sum c[k] t^k over the first n coefficients (Horner)."""
    v = 0.0
    for k in range(n - 1, -1, -1):
        v = v * t + c[k]
    return v


@numba.njit(cache=True)
def _speed_minima(cp, out):
    """The parameters in (0, 1) where |B'|^2 is stationary, increasing, into
    ``out``; returns how many. Coefficients below 1e-14 of the largest count as
    zero; the roots of
    the slope polynomial (degree 3 at most) are bracketed between the roots of
    its derivative and bisected to the last bit."""
    deg = cp.shape[0] - 1
    # B'(t) = p0 + p1 t + p2 t^2 (vector coefficients)
    if deg == 2:
        p0x, p0y = 2 * (cp[1, 0] - cp[0, 0]), 2 * (cp[1, 1] - cp[0, 1])
        p1x = 2 * (cp[2, 0] - cp[1, 0]) - p0x
        p1y = 2 * (cp[2, 1] - cp[1, 1]) - p0y
        p2x = p2y = 0.0
    else:
        d0x, d0y = 3 * (cp[1, 0] - cp[0, 0]), 3 * (cp[1, 1] - cp[0, 1])
        d1x, d1y = 3 * (cp[2, 0] - cp[1, 0]), 3 * (cp[2, 1] - cp[1, 1])
        d2x, d2y = 3 * (cp[3, 0] - cp[2, 0]), 3 * (cp[3, 1] - cp[2, 1])
        p0x, p0y = d0x, d0y
        p1x, p1y = 2 * (d1x - d0x), 2 * (d1y - d0y)
        p2x, p2y = d0x - 2 * d1x + d2x, d0y - 2 * d1y + d2y
    # the slope of |B'|^2 = s0 + s1 t + s2 t^2 + s3 t^3 + s4 t^4
    c = np.zeros(4)
    c[0] = 2 * (p0x * p1x + p0y * p1y)
    c[1] = 2 * (p1x * p1x + p1y * p1y + 2 * (p0x * p2x + p0y * p2y))
    c[2] = 6 * (p1x * p2x + p1y * p2y)
    c[3] = 4 * (p2x * p2x + p2y * p2y)
    scale = 0.0
    for k in range(4):
        scale = max(scale, abs(c[k]))
    if scale == 0.0:
        return 0
    n = 0
    for k in range(4):
        if abs(c[k]) <= 1e-14 * scale:
            c[k] = 0.0
        else:
            n = k + 1
    if n <= 1:
        return 0
    # split [0, 1] where the slope's own derivative vanishes: monotone pieces
    cuts = np.empty(4)
    m = 0
    cuts[m] = 0.0
    m += 1
    if n == 4:  # derivative 3 c3 t^2 + 2 c2 t + c1
        qa, qb, qc = 3 * c[3], 2 * c[2], c[1]
        disc = qb * qb - 4 * qa * qc
        if disc > 0:
            r = math.sqrt(disc)
            q = -0.5 * (qb + r) if qb >= 0 else -0.5 * (qb - r)
            r1, r2 = q / qa, (qc / q if q != 0 else q / qa)
            if r1 > r2:
                r1, r2 = r2, r1
            for r0 in (r1, r2):
                if 0.0 < r0 < 1.0:
                    cuts[m] = r0
                    m += 1
    elif n == 3 and c[2] != 0.0:  # derivative 2 c2 t + c1
        r0 = -c[1] / (2 * c[2])
        if 0.0 < r0 < 1.0:
            cuts[m] = r0
            m += 1
    cuts[m] = 1.0
    m += 1
    count = 0
    for i in range(m - 1):
        a, b = cuts[i], cuts[i + 1]
        fa, fb = _poly(c, n, a), _poly(c, n, b)
        if fa == 0.0 or fb == 0.0 or (fa < 0) == (fb < 0):
            continue
        for _ in range(200):
            mid = 0.5 * (a + b)
            if mid <= a or mid >= b:
                break
            fm = _poly(c, n, mid)
            if (fm < 0) == (fa < 0):
                a, fa = mid, fm
            else:
                b = mid
        root = 0.5 * (a + b)
        if 1e-12 < root < 1 - 1e-12:
            out[count] = root
            count += 1
    return count


@numba.njit(cache=True)
def bezier_length(cp, nodes, weights):
    """Arc length of a Bezier: 16-point Gauss-Legendre between the speed's
    stationary points, each piece halved until the halves agree with the whole
    to 1e-12 relative (at most 30 levels)."""
    minima = np.empty(3)
    k = _speed_minima(cp, minima)
    cuts = np.empty(k + 2)
    cuts[0] = 0.0
    for i in range(k):
        cuts[i + 1] = minima[i]
    cuts[k + 1] = 1.0
    total = 0.0
    stack_a, stack_b = np.empty(64), np.empty(64)
    stack_w, stack_d = np.empty(64), np.zeros(64, dtype=np.int64)
    for i in range(k + 1):
        stack_a[0], stack_b[0] = cuts[i], cuts[i + 1]
        stack_w[0] = _gl(cp, cuts[i], cuts[i + 1], nodes, weights)
        stack_d[0] = 0
        top = 1
        while top > 0:  # depth first, left half before right
            top -= 1
            a, b, whole, depth = stack_a[top], stack_b[top], stack_w[top], stack_d[top]
            m = 0.5 * (a + b)
            left = _gl(cp, a, m, nodes, weights)
            right = _gl(cp, m, b, nodes, weights)
            if abs(left + right - whole) <= 1e-12 * max(abs(whole), 1e-300) or depth >= 30:
                total += left + right
                continue
            stack_a[top], stack_b[top], stack_w[top], stack_d[top] = m, b, right, depth + 1
            stack_a[top + 1], stack_b[top + 1] = a, m
            stack_w[top + 1], stack_d[top + 1] = left, depth + 1
            top += 2
    return total


@numba.njit(cache=True)
def params_at_shares(cp, shares, table_t, weights):
    """Curve parameters at ``shares`` of the Bezier's length, read off the
    cumulative chord lengths of the polyline through the curve at ``table_t``
    (``weights``: the Bernstein weights there, one row per parameter); shares
    at or below 0 give 0, at or above 1 give 1 (as ``np.interp`` of the table)."""
    n = table_t.shape[0]
    deg = cp.shape[0]
    s = np.empty(n)
    s[0] = 0.0
    px, py = 0.0, 0.0
    for k in range(deg):
        px += weights[0, k] * cp[k, 0]
        py += weights[0, k] * cp[k, 1]
    for i in range(1, n):
        x, y = 0.0, 0.0
        for k in range(deg):
            x += weights[i, k] * cp[k, 0]
            y += weights[i, k] * cp[k, 1]
        s[i] = s[i - 1] + math.sqrt((x - px) * (x - px) + (y - py) * (y - py))
        px, py = x, y
    out = np.empty(shares.shape[0])
    total = s[n - 1]
    j = 0
    for i in range(shares.shape[0]):
        share = shares[i]
        if share <= 0.0:
            out[i] = 0.0
            continue
        if share >= 1.0:
            out[i] = 1.0
            continue
        target = share * total
        if target >= total:
            out[i] = table_t[n - 1]
            continue
        if j > 0 and s[j] > target:
            j = 0
        while j < n - 2 and s[j + 1] <= target:
            j += 1
        span = s[j + 1] - s[j]  # np.interp's formula
        slope = (table_t[j + 1] - table_t[j]) / span if span > 0 else 0.0
        out[i] = slope * (target - s[j]) + table_t[j]
    return out


__all__ = ["GL16_T", "GL16_W", "bezier_length", "params_at_shares"]
