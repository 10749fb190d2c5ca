"""The numba-compiled Bezier measures against plain numpy versions of the same
methods and against lengths known otherwise."""

from __future__ import annotations

import numpy as np
import pytest

from aipparel.garments.builder.draft import _TABLE_T, _TABLE_W, crop_bezier
from aipparel.pattern import compiled
from aipparel.pattern.geometry import bezier_length


def _random_curves(n: int, seed: int = 0) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        k = 3 if i % 2 else 4
        cp = rng.normal(size=(k, 2)) * [1.0, 3.0, 30.0][i % 3]
        if i % 5 == 0:  # inner controls on the chord, out of order: turns back
            a, b = cp[0], cp[-1]
            cp[1:-1] = [a + f * (b - a) for f in rng.uniform(-0.5, 1.5, size=k - 2)]
        out.append(np.ascontiguousarray(cp))
    return out


def _numpy_params(cp: np.ndarray, shares: np.ndarray) -> np.ndarray:
    """The length-table method on numpy: chord lengths of the polyline through
    the table's points, inverted by np.interp."""
    p = _TABLE_W[len(cp) - 1] @ cp
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
    out = np.interp(shares * s[-1], s, _TABLE_T)
    out[shares <= 0.0] = 0.0
    out[shares >= 1.0] = 1.0
    return out


def _numpy_length(cp: np.ndarray) -> float:
    """A dense Gauss-Legendre sum of the speed over 256 equal pieces (exact to
    about 1e-13 for curves without a cusp)."""
    x, w = np.polynomial.legendre.leggauss(16)
    deg = len(cp) - 1
    d = deg * np.diff(cp, axis=0)
    total = 0.0
    for a in np.linspace(0.0, 1.0, 257)[:-1]:
        t = a + (x + 1) / 2 / 256
        if deg == 2:
            v = np.outer(1 - t, d[0]) + np.outer(t, d[1])
        else:
            v = (
                np.outer((1 - t) ** 2, d[0])
                + np.outer(2 * t * (1 - t), d[1])
                + np.outer(t**2, d[2])
            )
        total += float(np.sum(w / 2 / 256 * np.hypot(v[:, 0], v[:, 1])))
    return total


def test_bezier_length_matches_a_dense_quadrature():
    # curves that turn back are left out: their cusp needs the cut this
    # reference lacks (tests/test_geometry.py checks those against exact lengths)
    for cp in [cp for i, cp in enumerate(_random_curves(60)) if i % 5]:
        assert bezier_length(cp) == pytest.approx(_numpy_length(cp), rel=1e-11)


def test_params_at_shares_is_the_numpy_table_method():
    shares = np.array([-0.1, 0.0, 0.05, 0.25, 0.5, 0.5, 0.9, 1.0, 1.2])
    for cp in _random_curves(60, seed=1):
        got = compiled.params_at_shares(cp, shares, _TABLE_T, _TABLE_W[len(cp) - 1])
        np.testing.assert_allclose(got, _numpy_params(cp, shares), rtol=0, atol=1e-12)
        assert got[:2].tolist() == [0.0, 0.0] and got[-2:].tolist() == [1.0, 1.0]


def test_params_at_shares_cut_the_length_in_those_shares():
    shares = np.array([0.1, 0.3, 0.5, 0.75])
    for cp in _random_curves(30, seed=2):
        whole = bezier_length(cp)
        ts = compiled.params_at_shares(cp, shares, _TABLE_T, _TABLE_W[len(cp) - 1])
        for share, t in zip(shares, ts, strict=True):
            head = bezier_length(np.ascontiguousarray(crop_bezier(cp, 0.0, float(t))))
            assert head == pytest.approx(share * whole, rel=1e-6, abs=1e-9)


def test_speed_minima_of_a_curve_that_turns_back():
    # on the y axis, y(t) = 3 u1 t (1-t)^2 + 3 u2 t^2 (1-t) + t^3 with u1 = 0.3,
    # u2 = 1.5: |B'|^2 = y'^2 is stationary where y' = 0 (the curve turns back,
    # its speed is zero) and where y'' = 0
    cp = np.array([[0.0, 0.0], [0.0, 0.3], [0.0, 1.5], [0.0, 1.0]])
    y = np.polynomial.Polynomial([0, 0.9, 4.5 - 1.8, 1 + 0.9 - 4.5])
    want = sorted(
        r.real for r in (y.deriv() * y.deriv(2)).roots() if abs(r.imag) < 1e-12 and 0 < r.real < 1
    )
    out = np.empty(3)
    k = compiled._speed_minima(cp, out)
    assert len(want) == 2 and k == 2
    np.testing.assert_allclose(out[:k], want, rtol=0, atol=1e-12)
    # a straight cubic with evenly spaced controls has constant speed: no cut
    assert (
        compiled._speed_minima(np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]]), out) == 0
    )
