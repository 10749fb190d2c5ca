"""The builder's numerical fits (builder/operators.py, builder/cut_corner.py):
the exact gradients, the direct L-BFGS-B driver, the box least squares, and the
switch to GarmentCode's own numerics."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.optimize import check_grad, minimize

from aipparel.garments.builder import operators
from aipparel.garments.builder.cut_corner import box_least_squares
from aipparel.garments.builder.draft import cubic
from aipparel.garments.builder.operators import (
    _unit_misfit,
    bfgs,
    curve_match_tangents,
    garmentcode_fits,
    lbfgsb,
    match_cost,
)


def _rosenbrock(x: np.ndarray) -> tuple[float, np.ndarray]:
    a, b = x[:-1], x[1:]
    f = float(np.sum(100 * (b - a * a) ** 2 + (1 - a) ** 2))
    g = np.zeros_like(x)
    g[:-1] += -400 * a * (b - a * a) - 2 * (1 - a)
    g[1:] += 200 * (b - a * a)
    return f, g


@pytest.mark.parametrize("x0", [[-1.2, 1.0], [0.0, 0.0, 0.0, 0.0, 0.0], [2.0, -1.0, 0.5]])
def test_lbfgsb_takes_scipys_iterates(x0):
    want = minimize(_rosenbrock, np.array(x0), jac=True, method="L-BFGS-B").x
    got = lbfgsb(_rosenbrock, np.array(x0))
    assert np.array_equal(got, want)  # the same routine, the same steps
    assert np.allclose(got, 1.0, atol=1e-3)


@pytest.mark.parametrize("x0", [[-1.2, 1.0], [0.0, 0.0, 0.0, 0.0, 0.0], [2.0, -1.0, 0.5]])
def test_bfgs_takes_scipys_iterates(x0):
    want = minimize(_rosenbrock, np.array(x0), jac=True).x
    got = bfgs(_rosenbrock, np.array(x0))
    assert np.array_equal(got, want)
    assert np.allclose(got, 1.0, atol=1e-3)


def test_bfgs_takes_scipys_iterates_on_tangent_fits():
    """The quadratic tangent fits (one target tangent, a flat valley where the
    end point depends on every step): bit for bit scipy's BFGS."""
    rng = np.random.default_rng(2)
    for _ in range(200):
        angle = rng.uniform(-np.pi, np.pi)
        target = np.array([np.cos(angle), np.sin(angle)])
        x0 = np.array([rng.choice([0.25, 0.5, 0.75]), rng.normal(0, 0.2)])

        def cost(cp, target=target):
            return _unit_misfit(cp, target)

        assert np.array_equal(bfgs(cost, x0), minimize(cost, x0, jac=True).x)


def test_match_cost_gradient_is_exact():
    rng = np.random.default_rng(3)
    base = np.array([[-10.0, -8.0], [-7.0, -3.0], [-3.0, 0.0], [0.0, 0.0]])
    t0, t1 = (1.0, 0.0), (0.6, 0.8)
    for _ in range(6):
        p = base + rng.normal(0, 0.7, (4, 2))

        def f(x: np.ndarray) -> float:
            return match_cost(x.reshape(4, 2), t0, t1, 16.0)[0]

        def g(x: np.ndarray) -> np.ndarray:
            return match_cost(x.reshape(4, 2), t0, t1, 16.0)[1].ravel()

        assert check_grad(f, g, p.ravel()) < 1e-5 * max(1.0, np.linalg.norm(g(p.ravel())))


def test_match_kernel_is_match_cost_with_the_slide():
    """The compiled cost the default sleeve fit minimises: match_cost of the
    moved cubic plus 0.001 slide^2, and its gradient by the 5 unknowns."""
    kernel = operators.match_kernel()
    rng = np.random.default_rng(7)
    for _ in range(100):
        cp = rng.normal(size=(4, 2)) * 5
        chord = (cp[3] - cp[0]) / np.linalg.norm(cp[3] - cp[0])
        x = rng.normal(size=5) * 0.3
        t0, t1 = (v / np.linalg.norm(v) for v in rng.normal(size=(2, 2)))
        length = float(rng.uniform(5, 30))
        f, g = kernel(
            x, cp, chord, np.array([t0, t1]), length, operators._ROWS, operators._GL_W,
            operators._LENCW, operators._N_LEN, operators._N_CURV,
        )  # fmt: skip
        p = cp.copy()
        p[1:3] += x[:4].reshape(2, 2)
        p[3] += chord * x[4]
        want_f, want_g = match_cost(p, tuple(t0), tuple(t1), length)
        want = [*want_g[1], *want_g[2], want_g[3] @ chord + 0.002 * x[4]]
        assert f == pytest.approx(want_f + 0.001 * x[4] ** 2, rel=1e-12)
        assert np.allclose(g, want, rtol=1e-10, atol=1e-10)


def test_match_cost_length_term_is_the_curve_length():
    seg = cubic([-10.0, -8.0], [0.0, 0.0], (0.3, -0.2), (0.6, 0.2))
    p = seg.controls()
    d0, d1 = p[1] - p[0], p[3] - p[2]
    t0, t1 = tuple(d0 / np.linalg.norm(d0)), tuple(d1 / np.linalg.norm(d1))
    # tangents already on target: the cost is the squared length error plus the
    # squared largest curvature, which the exact-quadrature version shares
    with_len = match_cost(p, t0, t1, seg.length())[0]
    off_by_one = match_cost(p, t0, t1, seg.length() + 1.0)[0]
    assert off_by_one - with_len == pytest.approx(1.0, abs=1e-9)


def test_both_fit_modes_meet_the_targets_and_differ_only_slightly():
    seg = cubic([-10.0, -8.0], [0.0, 0.0], (0.3, -0.2), (0.6, 0.2))
    fast = curve_match_tangents(seg, (1.0, 0.0), (1.0, 0.0), 16.0)
    assert operators._EXACT[0] is False
    with garmentcode_fits():
        assert operators._EXACT[0] is True
        exact = curve_match_tangents(seg, (1.0, 0.0), (1.0, 0.0), 16.0)
    assert operators._EXACT[0] is False  # restored
    for out in (fast, exact):
        assert out.length() == pytest.approx(16.0, abs=0.3)
    assert np.abs(fast.controls() - exact.controls()).max() < 1.0


def test_box_least_squares_finds_the_box_minimum():
    rng = np.random.default_rng(1)
    grid = np.linspace(0.0, 1.0, 201)
    t0, t1 = np.meshgrid(grid, grid)
    for _ in range(200):
        a, b = rng.normal(size=(2, 2)), rng.normal(size=2) * 2
        x = box_least_squares(a, b)
        assert x is not None and np.all((x >= 0) & (x <= 1))

        def cost(u, v, a=a, b=b):
            return (a[0, 0] * u + a[0, 1] * v - b[0]) ** 2 + (a[1, 0] * u + a[1, 1] * v - b[1]) ** 2

        assert cost(*x) <= cost(t0, t1).min() + 1e-12
        # and no corner or edge point of the box is better
        for u, v in itertools.product((0.0, 1.0), repeat=2):
            assert cost(*x) <= cost(u, v) + 1e-12
    assert box_least_squares(np.array([[1.0, 2.0], [2.0, 4.0]]), np.array([1.0, 1.0])) is None
