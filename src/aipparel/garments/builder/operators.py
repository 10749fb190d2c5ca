"""Operations on drafted edges that several garments share.

- :func:`curve_from_tangents`: a quadratic between two points whose end tangents
  come as close as possible to given directions (GarmentCode fits the control
  point by minimising the squared tangent differences from a starting guess;
  so do we, with BFGS on scipy's line search: :func:`bfgs`).
- :func:`subdivide_len` / :func:`subdivide_param`: cut an edge by shares of its
  length or of its curve parameter.
- :func:`cut_into_edge`: insert a shape (a dart, a slit, a godet's opening) into
  an edge. The shape's chord (first start -> last end) is laid along the edge so
  that its two ends lie on the edge, symmetric about the point ``offset`` cm
  from the edge's start (by length), on the requested side of the edge
  (``right`` of start -> end, y up). Where an end falls within ``tol`` (in curve
  parameter) of the edge's own end, the edge's end point is used instead and no
  leftover piece is made there. The shape keeps its own width, laid from its
  start point; the remaining piece of the edge begins at the shape's end.
- :func:`dart_shape` / :func:`add_dart`: the triangular dart and its insertion,
  with the seam that closes it (the dart's two sides stitched together).
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator

import numpy as np
from scipy.integrate import quad
from scipy.optimize import least_squares, minimize

from aipparel.garments.builder.draft import (
    Draft,
    Seg,
    bezier_from_points,
    bezier_pieces,
    line,
    param_at_lengths,
    stitch,
    subdivide_len,
)
from aipparel.garments.builder.errors import GarmentError

#: finished numerical fits by their exact inputs. A garment's left half is built
#: like its right half and then mirrored, so it repeats every fit of the right
#: half with the same numbers; each is solved once.
_FITS: dict[tuple, np.ndarray] = {}


#: whether the fits follow GarmentCode's numerics (see :func:`garmentcode_fits`);
#: the remembered fits are kept apart by mode (their kinds differ)
_EXACT = [False]


@contextlib.contextmanager
def garmentcode_fits() -> Iterator[None]:
    """Within this block, the fits follow GarmentCode's numerics to the last bit
    they can: finite differences, adaptive quadrature, L-BFGS-B on the corner
    cuts (slow; see the notes on ``curve_match_tangents``)."""
    before = _EXACT[0]
    _EXACT[0] = True
    try:
        yield
    finally:
        _EXACT[0] = before


def remembered_fit(kind: str, inputs: tuple, solve) -> np.ndarray:
    """``solve()``'s result (an array), computed once per exact ``inputs``."""
    key = (kind, *(v.tobytes() if isinstance(v, np.ndarray) else v for v in inputs))
    x = _FITS.get(key)
    if x is None:
        x = np.array(solve(), dtype=float)
        if len(_FITS) >= 4096:
            _FITS.clear()
        _FITS[key] = x
    return x.copy()


def to_rel(start, end, vec) -> np.ndarray:
    """A vector in the edge-relative frame (u along the edge, v along (-dy, dx))."""
    d = np.asarray(end, dtype=float) - np.asarray(start, dtype=float)
    dd = float(d @ d)
    return np.array([vec @ d / dd, vec @ np.array([-d[1], d[0]]) / dd])


def unit(v: np.ndarray) -> np.ndarray:
    n = math.hypot(v[0], v[1])
    return v / n if n > 0 else v


def _unit_misfit(v: np.ndarray, target: np.ndarray) -> tuple[float, np.ndarray]:
    """|v/|v| - target|^2 and its gradient by v."""
    n = math.hypot(v[0], v[1])
    u = v / n
    r = u - target
    return float(r @ r), 2 * (r - u * float(u @ r)) / n


def curve_from_tangents(start, end, tan0=None, tan1=None, guess=(0.5, 0.0)) -> Seg:
    """A quadratic from ``start`` to ``end`` whose end tangents match the targets."""
    t0 = None if tan0 is None else unit(to_rel(start, end, np.asarray(tan0, dtype=float)))
    t1 = None if tan1 is None else unit(to_rel(start, end, np.asarray(tan1, dtype=float)))
    far = np.array([1.0, 0.0])

    def cost(cp: np.ndarray) -> float:
        out = 0.0
        if t0 is not None:
            out += float(np.sum((unit(cp) - t0) ** 2))
        if t1 is not None:
            out += float(np.sum((unit(far - cp) - t1) ** 2))
        return out

    def cost_and_grad(cp: np.ndarray) -> tuple[float, np.ndarray]:
        out, grad = 0.0, np.zeros(2)
        if t0 is not None:
            f, g = _unit_misfit(cp, t0)
            out, grad = out + f, grad + g
        if t1 is not None:
            f, g = _unit_misfit(far - cp, t1)
            out, grad = out + f, grad - g
        return out, grad

    x0 = np.asarray(guess, dtype=float)
    inputs = (np.asarray(start, dtype=float), np.asarray(end, dtype=float))
    inputs += (None if t0 is None else t0, None if t1 is None else t1, x0)
    if _EXACT[0]:  # GarmentCode's BFGS with finite differences
        cp = remembered_fit("tangents-exact", inputs, lambda: minimize(cost, x0).x)
    else:
        cp = remembered_fit("tangents", inputs, lambda: bfgs(cost_and_grad, x0))
    return Seg(np.asarray(start, dtype=float), np.asarray(end, dtype=float), quad=(cp[0], cp[1]))


def subdivide_param(seg: Seg, fractions) -> list[Seg]:
    """``seg`` cut at shares of its curve parameter (by length for lines and arcs)."""
    if not seg.is_curve:
        return subdivide_len(seg, fractions)
    bounds = np.concatenate([[0.0], np.cumsum([abs(float(f)) for f in fractions])])
    bounds[-1] = 1.0
    return bezier_pieces(seg, bounds)


def _param_at_length(seg: Seg, distance: float) -> float:
    total = seg.length()
    share = distance / total
    if seg.is_curve:
        return float(param_at_lengths(seg, [min(max(share, 0.0), 1.0)])[0])
    return share


def _piece(seg: Seg, t0: float, t1: float) -> Seg:
    """The part of ``seg`` between curve parameters t0 < t1."""
    if t0 <= 0.0 and t1 >= 1.0:
        return seg.copy()
    if t0 <= 0.0:
        return subdivide_param(seg, [t1, 1 - t1])[0]
    if t1 >= 1.0:
        return subdivide_param(seg, [t0, 1 - t0])[-1]
    return subdivide_param(seg, [t0, t1 - t0, 1 - t1])[1]


def _reflect(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    d = unit(b - a)
    rel = points - a
    along = rel @ d
    return a + 2 * np.outer(along, d) - rel


def cut_into_edge(
    shape: list[Seg], seg: Seg, offset: float, right: bool = True, tol: float = 1e-2
) -> tuple[list[Seg], list[Seg], list[Seg]]:
    """Insert ``shape`` (chained Segs, any position/orientation) into ``seg``.

    Returns (the new edges replacing ``seg``, the inserted shape's edges, the
    pieces of ``seg`` that remain on the original edge)."""
    shape = [s.copy() for s in shape]
    first = shape[0].start.copy()
    for s in shape:
        s.start, s.end = s.start - first, s.end - first
    chord = shape[-1].end - shape[0].start
    width = float(np.hypot(*chord))
    total = seg.length()
    if offset < width / 2 - tol or offset > total - width / 2 + tol:
        raise GarmentError("rejected: a dart or cut does not fit on its edge")
    t = _param_at_length(seg, offset)
    centre = seg.at(t)

    def residual(x: np.ndarray) -> np.ndarray:
        p1, p2 = seg.at(t + x[0]), seg.at(t - x[1])
        return np.array(
            [
                np.hypot(*(p1 - p2)) - width,
                np.hypot(*(p1 - centre)) - np.hypot(*(p2 - centre)),
            ]
        )

    guess = width / 2 / total
    if seg.arc is None and not seg.is_curve:
        ahead = behind = guess
    else:

        def solve() -> np.ndarray:
            sol = least_squares(residual, [guess, guess], xtol=1e-14, ftol=1e-14, gtol=1e-14)
            return [*sol.x, float(np.max(np.abs(sol.fun)))]

        geometry = (seg.start, seg.end, seg.arc, seg.quad, seg.cubic, float(t), width)
        ahead, behind, miss = remembered_fit("cut", geometry, solve)
        if miss >= 1e-2:
            raise GarmentError("rejected: a dart or cut cannot be placed on its curved edge")
    if t + ahead > 1 + tol or t - behind < -tol:
        raise GarmentError("rejected: a dart or cut runs past the end of its edge")
    t_in, t_out = t - behind, t + ahead
    ins = seg.at(t_in) if t_in > tol else seg.start
    fin = seg.at(t_out) if t_out < 1 - tol else seg.end

    # turn the shape so that its chord runs along ins -> fin, then move it there
    along = fin - ins
    angle = math.atan2(along[1], along[0]) - math.atan2(chord[1], chord[0])
    c, s_ = math.cos(angle), math.sin(angle)
    turn = np.array([[c, -s_], [s_, c]])
    for s in shape:
        s.start, s.end = turn @ s.start + ins, turn @ s.end + ins
    verts = np.array([s.start for s in shape] + [shape[-1].end])
    mean = verts.mean(axis=0)
    rel = mean - shape[0].start
    on_right = np.sign(along[0] * rel[1] - along[1] * rel[0]) == -1
    if on_right != right:
        a, b = shape[0].start.copy(), shape[-1].end.copy()
        for s in shape:
            s.start, s.end = _reflect(np.vstack([s.start, s.end]), a, b)
            s.reflect_features()
    # the shape keeps its own width from ``ins``; only an end that snapped to
    # the edge's end is moved onto it
    if fin is seg.end:
        shape[-1].end = seg.end
    for k in range(1, len(shape)):
        shape[k].start = shape[k - 1].end

    new, keep = list(shape), []
    if ins is not seg.start:
        head = _piece(seg, 0.0, t_in)
        head.start, head.end = seg.start, shape[0].start
        new.insert(0, head)
        keep.append(head)
    if fin is not seg.end:
        tail = _piece(seg, t_out, 1.0)
        tail.start, tail.end = shape[-1].end, seg.end
        new.append(tail)
        keep.append(tail)
    return new, shape, keep


def dart_shape(width: float, side_len: float | None = None, depth: float | None = None):
    """A triangular dart ``width`` wide, given its side length or its depth."""
    if depth is None:
        if side_len is None:
            raise ValueError("a dart needs a side length or a depth")
        if width / 2 > side_len:
            raise GarmentError("rejected: a dart's sides are shorter than half its width")
        depth = math.sqrt(side_len**2 - (width / 2) ** 2)
    return [line([0.0, 0.0], [width / 2, -depth]), line([width / 2, -depth], [width, 0.0])]


def add_dart(draft: Draft, shape: list[Seg], seg: Seg, offset: float, right: bool = True):
    """Cut ``shape`` into ``draft``'s ``seg`` and close it: returns (the new edges,
    the pieces left on the original edge, the seam joining the dart's sides)."""
    new, sides, keep = cut_into_edge(shape, seg, offset, right)
    draft.substitute(seg, new)
    return new, keep, stitch((draft, sides[0]), (draft, sides[1]))


# ---- reshaping a cubic to meet end tangents (GarmentCode's curve_match_tangents) ----
#
# GarmentCode minimises the cost below with L-BFGS-B and numerical gradients. The
# cost takes a maximum over samples, so it is flat along a valley and the point
# where the optimiser stops moves with the last bits of every evaluation. Two ways
# to solve it:
#
# - by default, with the cost's exact gradient (the curvature term's gradient is
#   that of the sample that holds the maximum) and the length by 32-point
#   Gauss-Legendre quadrature: about 6x faster. The result lands elsewhere in the
#   valley than GarmentCode's (0.4 cm median over the reference sleeves, same
#   cost to 0.3%), which changes whether a sleeve opening is split in about 1% of
#   the reference designs;
# - inside ``with garmentcode_fits():``, GarmentCode's own procedure, every cost
#   evaluated in its order of operations (adaptive quadrature for the length,
#   finite differences for the gradient): 0.05 cm median from GarmentCode's.


def _complex(cp: np.ndarray) -> list[complex]:
    return [complex(p[0], p[1]) for p in cp]


def _speed(z: list[complex], t: float) -> complex:
    s = 1 - t
    return 3 * (z[1] - z[0]) * s**2 + 6 * (z[2] - z[1]) * s * t + 3 * (z[3] - z[2]) * t**2


def cubic_length(cp: np.ndarray) -> float:
    """A cubic's length from its 4 absolute control points, by adaptive
    quadrature of the speed (absolute error 1e-12), the way GarmentCode's curve
    library measures it; the exact fit is sensitive to the last digits, so the
    speed is evaluated in exactly :func:`_speed`'s order of operations."""
    z = _complex(cp)
    a, b, c = 3 * (z[1] - z[0]), 6 * (z[2] - z[1]), 3 * (z[3] - z[2])

    def speed(t: float) -> float:
        s = 1 - t
        return abs(a * s**2 + b * s * t + c * t**2)

    return quad(speed, 0, 1, epsabs=1e-12, limit=1000)[0]


_CURVE_T = np.linspace(0, 1, 70)
_CURVE_S = 1 - _CURVE_T


def _max_curvature(z: list[complex]) -> float:
    """The largest curvature at 70 evenly spaced parameters."""
    t, s = _CURVE_T, _CURVE_S
    d1 = 3 * (z[1] - z[0]) * s**2 + 6 * (z[2] - z[1]) * s * t + 3 * (z[3] - z[2]) * t**2
    d2 = 6 * (s * (z[2] - 2 * z[1] + z[0]) + t * (z[3] - 2 * z[2] + z[1]))
    dx, dy, ddx, ddy = d1.real, d1.imag, d2.real, d2.imag
    kappa = np.abs(dx * ddy - dy * ddx) / np.sqrt(dx * dx + dy * dy) ** 3
    return float(kappa.max())


def _basis(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows of weights that give a cubic's first and second derivatives at ``t``
    from its 4 control points: B'(t) = C @ P, B''(t) = E @ P."""
    s = 1 - t
    first = np.stack([-3 * s * s, 3 * s * s - 6 * s * t, 6 * s * t - 3 * t * t, 3 * t * t], 1)
    second = np.stack([6 * s, 6 * (t - 2 * s), 6 * (s - 2 * t), 6 * t], 1)
    return first, second


_GL_X, _GL_W = np.polynomial.legendre.leggauss(32)
_GL_W = _GL_W / 2
_LEN_C, _ = _basis((_GL_X + 1) / 2)
_CURV_C, _CURV_E = _basis(_CURVE_T)
#: one product gives the speed samples, then B' and B'' at the curvature samples
_ALL = np.vstack([_LEN_C, _CURV_C, _CURV_E])
_N_LEN, _N_CURV = len(_LEN_C), len(_CURV_C)
_LEN_CW = (_LEN_C * _GL_W[:, None]).T


def lbfgsb(fun_and_grad, x0: np.ndarray, maxiter: int = 15000, maxfun: int = 15000) -> np.ndarray:
    """``scipy.optimize.minimize(fun_and_grad, x0, jac=True, method="L-BFGS-B").x``
    without bounds, driving scipy's L-BFGS-B routine directly: the same iterates
    (tests check), without the per-evaluation bookkeeping of ``minimize``, which
    costs as much as the tangent fit's cost itself. Uses scipy's private
    ``_lbfgsb.setulb`` (scipy is pinned); defaults as ``minimize``'s."""
    from scipy.optimize import _lbfgsb

    m, n = 10, len(x0)
    x = np.array(x0, dtype=np.float64)
    f = np.array(0.0, dtype=np.float64)
    g = np.zeros(n, dtype=np.float64)
    bounds = np.zeros(n, np.float64)
    nbd = np.zeros(n, np.int32)
    wa = np.zeros(2 * m * n + 5 * n + 11 * m * m + 8 * m, np.float64)
    iwa = np.zeros(3 * n, np.int32)
    task, ln_task = np.zeros(2, np.int32), np.zeros(2, np.int32)
    lsave, isave, dsave = np.zeros(4, np.int32), np.zeros(44, np.int32), np.zeros(29, np.float64)
    factr = 2.2204460492503131e-09 / np.finfo(float).eps
    nfev = iterations = 0
    last_x = None
    while True:
        _lbfgsb.setulb(
            m, x, bounds, bounds, nbd, f, g, factr, 1e-5, wa, iwa, task, lsave, isave, dsave,
            20, ln_task,
        )  # fmt: skip
        if task[0] == 3:
            # a new point (compared by its bytes: a -0.0 for 0.0 costs the same)
            if last_x is None or x.tobytes() != last_x.tobytes():
                last_x = x.copy()
                f, g = fun_and_grad(last_x)
                f, g = float(f), np.array(g, dtype=np.float64)
                nfev += 1
        elif task[0] == 1:
            iterations += 1
            if iterations >= maxiter or nfev > maxfun:
                break
        else:
            break
    return last_x if last_x is not None else x


def bfgs(fun_and_grad, x0: np.ndarray, gtol: float = 1e-5) -> np.ndarray:
    """``scipy.optimize.minimize(fun_and_grad, x0, jac=True).x`` (BFGS with
    scipy's defaults): the same textbook BFGS iterates on scipy's Wolfe line
    search (``scalar_search_wolfe1``, scipy is pinned; tests check the results
    are equal), without ``minimize``'s per-call setup and per-evaluation
    bookkeeping, which cost several times the small fits themselves. Where that
    line search fails, ``minimize`` itself solves the problem (it then tries
    another line search)."""
    from scipy.optimize._linesearch import scalar_search_wolfe1

    x = np.asarray(x0, dtype=float).flatten()
    n = len(x)
    f, g = fun_and_grad(x)
    f, g = float(f), np.asarray(g, dtype=float)
    eye = np.eye(n, dtype=int)
    h = eye
    older = f + np.linalg.norm(g) / 2
    last: list = [None, 0.0, g]  # the last point evaluated (bytes), its value and gradient

    def evaluate(point: np.ndarray) -> None:
        if point.tobytes() != last[0]:
            value, grad = fun_and_grad(point)
            last[:] = [point.tobytes(), float(value), np.asarray(grad, dtype=float)]

    for _ in range(200 * n):
        if np.max(np.abs(g)) <= gtol:
            break
        p = -np.dot(h, g)
        last[2] = g

        def phi(step: float, x=x, p=p) -> float:
            evaluate(x + step * p)
            return last[1]

        def derphi(step: float, x=x, p=p) -> float:
            evaluate(x + step * p)
            return float(np.dot(last[2], p))

        step, f_new, f = scalar_search_wolfe1(
            phi, derphi, f, older, float(np.dot(g, p)), amax=1e100, amin=1e-100
        )
        if step is None:
            return minimize(fun_and_grad, x0, jac=True).x
        older, f = f, f_new
        sk = step * p
        x = x + sk
        yk = last[2] - g
        g = last[2]
        if np.max(np.abs(g)) <= gtol or step * np.linalg.norm(p) <= 0 or not np.isfinite(f):
            break
        rho_inv = float(np.dot(yk, sk))
        rho = 1000.0 if rho_inv == 0.0 else 1.0 / rho_inv
        a1 = eye - sk[:, None] * yk[None, :] * rho
        a2 = eye - yk[:, None] * sk[None, :] * rho
        h = np.dot(a1, np.dot(h, a2)) + rho * sk[:, None] * sk[None, :]
    return x


def match_cost(p: np.ndarray, t0, t1, target_len: float) -> tuple[float, np.ndarray]:
    """GarmentCode's tangent-fit cost of the cubic with control points ``p`` (4x2)
    without the slide term, and its gradient by ``p`` (4x2). ``t0``/``t1`` are
    unit target tangents as (x, y) tuples."""
    q = _ALL @ p
    d = q[:_N_LEN]
    speed = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])
    miss = float(_GL_W @ speed) - target_len
    grad = (2 * miss) * (_LEN_CW @ (d / speed[:, None]))
    cost = miss * miss
    # unit end tangents against their targets
    for a, b, (tx, ty) in ((0, 1, t0), (2, 3, t1)):
        dx, dy = 3 * (p[b, 0] - p[a, 0]), 3 * (p[b, 1] - p[a, 1])
        n = math.hypot(dx, dy)
        ux, uy = dx / n, dy / n
        rx, ry = ux - tx, uy - ty
        cost += rx * rx + ry * ry
        along = ux * rx + uy * ry
        gx, gy = 6 * (rx - ux * along) / n, 6 * (ry - uy * along) / n
        grad[b, 0] += gx
        grad[b, 1] += gy
        grad[a, 0] -= gx
        grad[a, 1] -= gy
    # the largest curvature over the samples, differentiated where it is taken
    d1 = q[_N_LEN : _N_LEN + _N_CURV]
    d2 = q[_N_LEN + _N_CURV :]
    cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    sq = d1[:, 0] * d1[:, 0] + d1[:, 1] * d1[:, 1]
    kappa = np.abs(cross) / (sq * np.sqrt(sq))
    j = int(kappa.argmax())
    k = float(kappa[j])
    cost += k * k
    dx, dy = float(d1[j, 0]), float(d1[j, 1])
    ddx, ddy = float(d2[j, 0]), float(d2[j, 1])
    n2 = dx * dx + dy * dy
    sign = 1.0 if cross[j] >= 0 else -1.0
    inv3 = sign / (n2 * math.sqrt(n2))
    fac = 3 * abs(float(cross[j])) / (n2 * n2 * math.sqrt(n2))
    c, e = _CURV_C[j], _CURV_E[j]
    gx = inv3 * (c * ddy - e * dy) - fac * dx * c
    gy = inv3 * (e * dx - c * ddx) - fac * dy * c
    grad[:, 0] += 2 * k * gx
    grad[:, 1] += 2 * k * gy
    return cost, grad


def _match_terms(x, cp, chord, targets, target_len, rows, glw, lencw, n_len, n_curv):
    """:func:`match_cost` of the cubic ``cp`` moved by ``x`` (its inner controls
    by x[0:4], its end along ``chord`` by x[4]), plus the slide term, and the
    gradient by ``x``: the cost L-BFGS-B minimises in the default mode, written
    as loops over the samples for numba (:func:`match_kernel`). The same terms
    as :func:`match_cost`, summed in another order (tests compare them)."""
    p = cp.copy()
    p[1, 0] += x[0]
    p[1, 1] += x[1]
    p[2, 0] += x[2]
    p[2, 1] += x[3]
    p[3, 0] += chord[0] * x[4]
    p[3, 1] += chord[1] * x[4]
    n_rows = rows.shape[0]
    qx, qy = np.empty(n_rows), np.empty(n_rows)
    for i in range(n_rows):  # B' at the length samples, then B' and B'' at the curvature ones
        qx[i] = (
            rows[i, 0] * p[0, 0]
            + rows[i, 1] * p[1, 0]
            + rows[i, 2] * p[2, 0]
            + rows[i, 3] * p[3, 0]
        )
        qy[i] = (
            rows[i, 0] * p[0, 1]
            + rows[i, 1] * p[1, 1]
            + rows[i, 2] * p[2, 1]
            + rows[i, 3] * p[3, 1]
        )
    g = np.zeros((4, 2))
    total = 0.0
    for i in range(n_len):
        total += glw[i] * math.sqrt(qx[i] * qx[i] + qy[i] * qy[i])
    miss = total - target_len
    for i in range(n_len):
        scale = 2 * miss / math.sqrt(qx[i] * qx[i] + qy[i] * qy[i])
        for k in range(4):
            g[k, 0] += lencw[k, i] * qx[i] * scale
            g[k, 1] += lencw[k, i] * qy[i] * scale
    cost = miss * miss
    for end in range(2):  # unit end tangents against their targets
        a, b = 2 * end, 2 * end + 1
        dx, dy = 3 * (p[b, 0] - p[a, 0]), 3 * (p[b, 1] - p[a, 1])
        n = math.hypot(dx, dy)
        ux, uy = dx / n, dy / n
        rx, ry = ux - targets[end, 0], uy - targets[end, 1]
        cost += rx * rx + ry * ry
        along = ux * rx + uy * ry
        gx, gy = 6 * (rx - ux * along) / n, 6 * (ry - uy * along) / n
        g[b, 0] += gx
        g[b, 1] += gy
        g[a, 0] -= gx
        g[a, 1] -= gy
    best, j = -1.0, 0  # the largest curvature, differentiated where it is taken
    for i in range(n_len, n_len + n_curv):
        d1x, d1y, d2x, d2y = qx[i], qy[i], qx[i + n_curv], qy[i + n_curv]
        sq = d1x * d1x + d1y * d1y
        kappa = abs(d1x * d2y - d1y * d2x) / (sq * math.sqrt(sq))
        if kappa > best:
            best, j = kappa, i
    dx, dy, ddx, ddy = qx[j], qy[j], qx[j + n_curv], qy[j + n_curv]
    cross = dx * ddy - dy * ddx
    cost += best * best
    n2 = dx * dx + dy * dy
    inv3 = (1.0 if cross >= 0 else -1.0) / (n2 * math.sqrt(n2))
    fac = 3 * abs(cross) / (n2 * n2 * math.sqrt(n2))
    for m in range(4):
        c, e = rows[j, m], rows[j + n_curv, m]
        g[m, 0] += 2 * best * (inv3 * (c * ddy - e * dy) - fac * dx * c)
        g[m, 1] += 2 * best * (inv3 * (e * dx - c * ddx) - fac * dy * c)
    out = np.empty(5)
    out[0], out[1], out[2], out[3] = g[1, 0], g[1, 1], g[2, 0], g[2, 1]
    out[4] = g[3, 0] * chord[0] + g[3, 1] * chord[1] + 0.002 * x[4]
    return cost + 0.001 * x[4] * x[4], out


#: the sample rows and weights as contiguous arrays, the layout numba compiles for
_ROWS, _LENCW = np.ascontiguousarray(_ALL), np.ascontiguousarray(_LEN_CW)
_KERNEL: list = []


def match_kernel():
    """:func:`_match_terms` compiled by numba on first use (about 2 s, then
    loaded from numba's cache next to this file): about 15 times faster than
    the same cost in numpy, which decides the speed of the sleeve and hood fits."""
    if not _KERNEL:
        import numba

        _KERNEL.append(numba.njit(cache=True)(_match_terms))
    return _KERNEL[0]


def curve_match_tangents(seg: Seg, tan0, tan1, target_len: float) -> Seg:
    """The cubic ``seg`` reshaped to leave along ``tan0``, arrive along ``tan1``
    and be ``target_len`` long.

    The start stays; both inner control points may move freely and the end may
    slide along the chord. Minimised by L-BFGS-B from no change, as GarmentCode
    does: the squared length error, the squared distances of the unit end
    tangents from their targets, the squared largest curvature over 70 samples
    and 0.001 times the squared slide. See the notes above for the two ways it
    is solved (exact gradient by default, GarmentCode's numerics on request)."""
    if seg.cubic is None:
        raise GarmentError("not implemented: matching tangents of a curve that is not a cubic")
    cp = seg.controls()
    chord = (cp[3] - cp[0]) / np.linalg.norm(cp[3] - cp[0])
    tan0 = np.asarray(tan0, dtype=float) / np.linalg.norm(tan0)
    tan1 = np.asarray(tan1, dtype=float) / np.linalg.norm(tan1)

    def moved(x: np.ndarray) -> np.ndarray:
        out = cp.copy()
        out[1:3] += x[0:4].reshape(2, 2)
        out[3] += chord * x[4]
        return out

    if _EXACT[0]:
        t0, t1 = complex(*tan0), complex(*tan1)

        def cost(x: np.ndarray) -> float:
            p = moved(x)
            z = _complex(p)
            d0, d1 = _speed(z, 0.0), _speed(z, 1.0)
            return (
                (cubic_length(p) - target_len) ** 2
                + abs(d0 / abs(d0) - t0) ** 2
                + abs(d1 / abs(d1) - t1) ** 2
                + _max_curvature(z) ** 2
                + 0.001 * x[4] ** 2
            )

        def solve() -> np.ndarray:
            return minimize(cost, np.zeros(5), method="L-BFGS-B").x

    else:
        kernel = match_kernel()
        args = (
            np.ascontiguousarray(cp),
            np.ascontiguousarray(chord),
            np.array([tan0, tan1], dtype=float),
            float(target_len),
            _ROWS,
            _GL_W,
            _LENCW,
            _N_LEN,
            _N_CURV,
        )

        def solve() -> np.ndarray:
            return lbfgsb(lambda x: kernel(x, *args), np.zeros(5))

    kind = "match-exact" if _EXACT[0] else "match"
    x = remembered_fit(kind, (cp, tan0, tan1, float(target_len)), solve)
    return bezier_from_points(moved(x))


__all__ = [
    "add_dart",
    "bfgs",
    "garmentcode_fits",
    "lbfgsb",
    "match_cost",
    "match_kernel",
    "remembered_fit",
    "cubic_length",
    "curve_match_tangents",
    "curve_from_tangents",
    "cut_into_edge",
    "dart_shape",
    "subdivide_len",
    "subdivide_param",
    "to_rel",
    "unit",
]
