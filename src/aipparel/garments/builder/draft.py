"""Drafting: mutable panel outlines while a garment is built, then a Panel value.

The builder works the way GarmentCode's panels do, so that edge order, vertex 0
and placement come out the same:

- A :class:`Seg` is one edge: straight, a circular arc given by radius and
  the SVG flags (``large_arc``; ``right`` = bulges to the right of start -> end,
  y up), or a quadratic or cubic Bezier (edge-relative control points).
  Interfaces and seams hold Seg objects, so they follow an edge through
  reversal and later cuts; edge indices are looked up at assembly.
- A :class:`Draft` is a closed loop of Segs in a local 2D frame, placed by a 3D
  rotation (scipy) and translation. Every move re-checks orientation
  ("autonorm"): the panel normal (local +z for a counter-clockwise loop,
  rotated) must not point towards the body axis (its dot product with the
  translation must not be negative); otherwise the loop is reversed, i.e. the
  edge order and every edge's direction flip. Unrotated front panels (z > 0)
  are therefore counter-clockwise and back panels clockwise.
- An :class:`Interface` is an ordered group of edges that is stitched as one,
  with GarmentCode's ruffle, direction and right/wrong flags per edge;
  :func:`connect` stitches two of them, splitting edges where the two sides
  are cut differently. A :class:`Part` is a built component (drafts,
  interfaces, inner seams, length, rise).
- Assembly (:meth:`Draft.to_panel`): the first edge's start becomes vertex 0.
  GarmentCode moves the translation to that point exactly but shifts the
  vertices only by its integer part (``int()``, truncation toward 0), so a
  written vertex 0 is the fractional part of the start point. We reproduce this
  on purpose: it is what the reference files hold.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from aipparel.garments.builder.errors import GarmentError
from aipparel.pattern.geometry import (
    Arc,
    abs_to_rel,
    arc_geometry,
    edge_area_term,
    edge_length,
    even_steps,
)
from aipparel.pattern.names import panel_label
from aipparel.pattern.spec import Circle, Cubic, Edge, Panel, Quadratic, Stitch, StitchSide


def lerp(a: float, b: float, f: float) -> float:
    """``a`` at f = 0, ``b`` at f = 1 (GarmentCode refuses f outside [0, 1])."""
    if not 0.0 <= f <= 1.0:
        raise GarmentError(f"rejected: interpolation factor {f:.4g} outside [0, 1]")
    return a + (b - a) * f


@dataclass(eq=False)
class Seg:
    """One edge: a line, an arc ``(radius, large_arc, right)``, a quadratic Bezier
    whose control point ``quad`` is edge-relative (u, v), or a cubic Bezier with
    two edge-relative controls ``cubic``."""

    start: np.ndarray
    end: np.ndarray
    arc: tuple[float, bool, bool] | None = None
    label: str | None = None
    quad: tuple[float, float] | None = None
    cubic: tuple[tuple[float, float], tuple[float, float]] | None = None

    @property
    def is_curve(self) -> bool:
        return self.quad is not None or self.cubic is not None

    def rel_controls(self) -> list[tuple[float, float]]:
        if self.quad is not None:
            return [tuple(self.quad)]
        if self.cubic is not None:
            return [tuple(c) for c in self.cubic]
        return []

    def set_rel_controls(self, controls) -> None:
        controls = [(float(u), float(v)) for u, v in controls]
        self.quad = controls[0] if len(controls) == 1 else None
        self.cubic = (controls[0], controls[1]) if len(controls) == 2 else None

    def reverse(self) -> None:
        self.start, self.end = self.end, self.start
        if self.arc is not None:
            r, large, right = self.arc
            self.arc = (r, large, not right)
        controls = self.rel_controls()
        if controls:
            self.set_rel_controls([(1.0 - u, -v) for u, v in reversed(controls)])

    def reflect_features(self) -> None:
        """After the end points were mirrored: mirror the bulge too."""
        if self.arc is not None:
            r, large, right = self.arc
            self.arc = (r, large, not right)
        controls = self.rel_controls()
        if controls:
            self.set_rel_controls([(u, -v) for u, v in controls])

    def geometry(self) -> Arc:
        assert self.arc is not None
        return arc_geometry(self.start, self.end, *self.arc)

    def curvature(self):
        """The spec curvature of this edge (None for a line)."""
        if self.arc is not None:
            return Circle(self.arc[0], self.arc[1], self.arc[2])
        if self.quad is not None:
            return Quadratic((float(self.quad[0]), float(self.quad[1])))
        if self.cubic is not None:
            (u1, v1), (u2, v2) = self.cubic
            return Cubic((float(u1), float(v1)), (float(u2), float(v2)))
        return None

    def controls(self) -> np.ndarray:
        """A Bezier's absolute control points, ends included."""
        d = self.end - self.start
        normal = np.array([-d[1], d[0]])
        inner = [self.start + u * d + v * normal for u, v in self.rel_controls()]
        return np.array([self.start, *inner, self.end])

    def at(self, t) -> np.ndarray:
        if self.is_curve and np.ndim(t) == 0:  # one point: the same sums on floats
            return _bezier_point(self.controls().tolist(), float(t))
        t = np.asarray(t, dtype=float)[..., None]
        if self.arc is not None:
            return self.geometry().point(t[..., 0])
        if self.is_curve:
            cp = self.controls()
            return _bernstein_sum(_bernstein(len(cp) - 1, t), cp)
        return self.start + t * (self.end - self.start)

    def key(self) -> tuple:
        """The edge's geometry as a hashable value (for :data:`_MEASURES`)."""
        return (self.start.tobytes(), self.end.tobytes(), self.arc, self.quad, self.cubic)

    def length(self) -> float:
        if self.arc is None and not self.is_curve:
            (sx, sy), (ex, ey) = self.start.tolist(), self.end.tolist()
            return math.hypot(ex - sx, ey - sy)
        key = ("length", *self.key())
        out = _MEASURES.get(key)
        if out is None:
            if self.arc is not None:
                out = self.geometry().length
            else:
                out = edge_length(self.start, self.end, self.curvature())
            _remember(key, out)
        return out

    def area_term(self) -> float:
        """This edge's share of twice the loop's signed area
        (:func:`~aipparel.pattern.geometry.edge_area_term`)."""
        if self.arc is None and not self.is_curve:
            (sx, sy), (ex, ey) = self.start.tolist(), self.end.tolist()
            return sx * ey - ex * sy
        key = ("area", *self.key())
        out = _MEASURES.get(key)
        if out is None:
            out = edge_area_term(self.start, self.end, self.curvature())
            _remember(key, out)
        return out

    def points(self, inner: int = 9) -> np.ndarray:
        """Start, ``inner`` evenly spaced points (by length), end; a line: its ends.

        GarmentCode's bounding boxes use this linearisation (9 inner points on
        curves, none on lines)."""
        if self.arc is None and not self.is_curve:
            return np.array([self.start, self.end])
        return self._curve_points(inner).copy()

    def _curve_points(self, inner: int = 9) -> np.ndarray:
        """:meth:`points` of an arc or Bezier, remembered (not to be changed)."""
        key = ("points", inner, *self.key())
        pts = _MEASURES.get(key)
        if pts is None:
            if self.arc is not None:
                ts = even_steps(inner + 1)
            else:
                ts = param_at_lengths(self, even_steps(inner + 1))
            pts = self.at(ts)
            pts[0], pts[-1] = self.start, self.end
            _remember(key, pts)
        return pts

    def copy(self) -> Seg:
        return Seg(self.start.copy(), self.end.copy(), self.arc, self.label, self.quad, self.cubic)


def _stacked_points(segs: list[Seg]) -> np.ndarray:
    """The :meth:`Seg.points` of ``segs`` one after another, as one array."""
    rows: list[np.ndarray] = []
    for s in segs:
        if s.arc is None and not s.is_curve:
            rows += (s.start, s.end)
        else:
            rows.append(s._curve_points())
    return np.vstack(rows)


#: lengths and sample points of edges by their exact geometry: a garment measures
#: the same unchanged edge many times while it is placed and stitched
_MEASURES: dict[tuple, object] = {}


def _remember(key: tuple, value) -> None:
    if len(_MEASURES) >= 20000:
        _MEASURES.clear()
    _MEASURES[key] = value


def param_at_lengths(seg: Seg, shares) -> np.ndarray:
    """Curve parameters at the given shares of a Bezier's length (0 and 1 exact),
    from a table of 4,097 points (about 1e-7 of the length)."""
    shares = np.asarray(shares, dtype=float)
    key = ("params", shares.tobytes(), *seg.key())
    out = _MEASURES.get(key)
    if out is None:
        out = _param_at_lengths(seg, shares)
        _remember(key, out)
    return out.copy()


def _bernstein(n: int, t: np.ndarray) -> list[np.ndarray]:
    """The degree-n Bernstein weights at parameters ``t`` (shape (..., 1))."""
    return [math.comb(n, k) * (1 - t) ** (n - k) * t**k for k in range(n + 1)]


def _bezier_point(cp: list[list[float]], t: float) -> np.ndarray:
    """:func:`_bernstein_sum` of :func:`_bernstein` at one parameter, on floats."""
    n = len(cp) - 1
    x = y = 0.0
    for k, (cx, cy) in enumerate(cp):
        w = math.comb(n, k) * _power(1 - t, n - k) * _power(t, k)
        x = x + w * cx
        y = y + w * cy
    return np.array([x, y])


def _power(x: float, k: int) -> float:
    """``x ** k`` as numpy computes it for an array (whose cube is its own pow's,
    not always the C library's)."""
    if k == 0:
        return 1.0
    if k == 1:
        return x
    if k == 2:
        return x * x
    return float(np.power(x, k))


def _bernstein_sum(weights: list[np.ndarray], cp: np.ndarray) -> np.ndarray:
    out = 0.0
    for w, c in zip(weights, cp, strict=True):
        out = out + w * c
    return out


_TABLE_T = np.linspace(0.0, 1.0, 4097)
#: the Bernstein weights on the length table's parameters, for degrees 2 and 3
_TABLE_W = {n: np.ascontiguousarray(np.hstack(_bernstein(n, _TABLE_T[:, None]))) for n in (2, 3)}


def _param_at_lengths(seg: Seg, shares: np.ndarray) -> np.ndarray:
    from aipparel.pattern.compiled import params_at_shares

    weights = _TABLE_W[2 if seg.quad is not None else 3]
    return params_at_shares(seg.controls(), np.ascontiguousarray(shares), _TABLE_T, weights)


def crop_bezier(cp: np.ndarray, a: float, b: float) -> np.ndarray:
    """Control points of the part of a Bezier between parameters a < b."""

    def split(points: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
        left, right, level = [points[0]], [points[-1]], points
        while len(level) > 1:
            level = (1 - t) * level[:-1] + t * level[1:]
            left.append(level[0])
            right.append(level[-1])
        return np.array(left), np.array(right[::-1])

    _, tail = split(np.asarray(cp, dtype=float), a)
    if b >= 1.0:
        return tail
    head, _ = split(tail, (b - a) / (1 - a) if a < 1 else 0.0)
    return head


def _curvature_of(cp: np.ndarray):
    start, end = cp[0], cp[-1]
    rel = [tuple(abs_to_rel(start, end, c)) for c in cp[1:-1]]
    return Quadratic(rel[0]) if len(rel) == 1 else Cubic(rel[0], rel[1])


def bezier_from_points(cp: np.ndarray, label: str | None = None) -> Seg:
    """A Seg from absolute Bezier control points (3: quadratic, 4: cubic)."""
    cp = np.asarray(cp, dtype=float)
    seg = Seg(cp[0].copy(), cp[-1].copy(), label=label)
    seg.set_rel_controls([abs_to_rel(cp[0], cp[-1], c) for c in cp[1:-1]])
    return seg


def line(a, b, label: str | None = None) -> Seg:
    return Seg(np.asarray(a, dtype=float), np.asarray(b, dtype=float), None, label)


def arc(a, b, radius: float, large_arc: bool = False, right: bool = True) -> Seg:
    """An arc through ``a`` and ``b`` of the given radius (SVG flags)."""
    return Seg(
        np.asarray(a, dtype=float),
        np.asarray(b, dtype=float),
        (float(radius), bool(large_arc), bool(right)),
    )


def quad(a, b, control, label: str | None = None) -> Seg:
    """A quadratic Bezier with an edge-relative control point (u, v)."""
    seg = Seg(np.asarray(a, dtype=float), np.asarray(b, dtype=float), label=label)
    seg.set_rel_controls([control])
    return seg


def cubic(a, b, c1, c2, label: str | None = None) -> Seg:
    """A cubic Bezier with two edge-relative control points."""
    seg = Seg(np.asarray(a, dtype=float), np.asarray(b, dtype=float), label=label)
    seg.set_rel_controls([c1, c2])
    return seg


def arc_through(a, b, point) -> Seg:
    """The arc from ``a`` to ``b`` through ``point`` (not on the chord)."""
    a, b, p = (np.asarray(v, dtype=float) for v in (a, b, point))
    d, q = b - a, p - a
    cross = d[0] * q[1] - d[1] * q[0]
    dd, qq = float(d @ d), float(q @ q)
    cx = (q[1] * dd - d[1] * qq) / (2 * cross)
    cy = (d[0] * qq - q[0] * dd) / (2 * cross)
    radius = math.hypot(cx, cy)
    mid_dist = float(np.hypot(*(p - (a + b) / 2)))
    return Seg(a, b, (radius, mid_dist > radius, cross < 0))


#: the rotation of an unrotated draft, one object for all (scipy's rotations are
#: values: composing makes a new one), so that it is made and read only once
_NO_ROTATION = Rotation.identity()
_NO_ROTATION_MATRIX = _NO_ROTATION.as_matrix()
_NO_ROTATION_MATRIX.flags.writeable = False


def _euler(rotation: Rotation, degrees: bool) -> np.ndarray:
    """Intrinsic XYZ angles; at gimbal lock scipy sets the third to zero (as
    GarmentCode gets it), which is not worth a warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return rotation.as_euler("XYZ", degrees=degrees)


@dataclass(eq=False)
class Draft:
    """A panel being drafted: a closed chain of Segs, a 3D rotation and translation."""

    name: str
    segs: list[Seg]
    translation: np.ndarray = field(default_factory=lambda: np.zeros(3))
    label: str | None = None
    rotation: Rotation = field(default_factory=lambda: _NO_ROTATION)

    def outline(self) -> np.ndarray:
        return np.vstack([s.points()[:-1] for s in self.segs])

    def signed_area(self) -> float:
        """Exact signed area of the loop (> 0 counter-clockwise)."""
        return 0.5 * sum(s.area_term() for s in self.segs)

    def reverse(self) -> None:
        self.segs.reverse()
        for s in self.segs:
            s.reverse()

    def normal(self) -> np.ndarray:
        """The outward side of the fabric in 3D: +z of the local frame for a
        counter-clockwise loop, rotated."""
        side = 1.0 if self.signed_area() > 0 else -1.0
        return side * self._matrix()[:, 2]

    def _matrix(self) -> np.ndarray:
        """The rotation as a matrix, kept while the rotation object stays."""
        if self.rotation is _NO_ROTATION:
            return _NO_ROTATION_MATRIX
        cached = self.__dict__.get("_rot")
        if cached is None or cached[0] is not self.rotation:
            cached = (self.rotation, self.rotation.as_matrix())
            self.__dict__["_rot"] = cached
        return cached[1]

    def _euler_degrees(self) -> tuple[float, float, float]:
        """The rotation as a spec's intrinsic XYZ angles in degrees (zeros for no
        rotation), kept while the rotation object stays."""
        if self.rotation is _NO_ROTATION:
            return (0.0, 0.0, 0.0)
        cached = self.__dict__.get("_euler")
        if cached is None or cached[0] is not self.rotation:
            angles = (0.0, 0.0, 0.0)
            if self.rotation.as_quat().tolist() != [0.0, 0.0, 0.0, 1.0]:
                angles = tuple(float(c) for c in _euler(self.rotation, degrees=True))
            cached = (self.rotation, angles)
            self.__dict__["_euler"] = cached
        return cached[1]

    def autonorm(self) -> None:
        """GarmentCode's rule: the normal must not point towards the body axis
        (its dot product with the translation must not be negative)."""
        if float(self.normal() @ self.translation) < 0:
            self.reverse()

    def translate_by(self, delta) -> Draft:
        self.translation = self.translation + np.asarray(delta, dtype=float)
        self.autonorm()
        return self

    def translate_to(self, position) -> Draft:
        self.translation = np.asarray(position, dtype=float).copy()
        self.autonorm()
        return self

    def rotate_by(self, rotation: Rotation) -> Draft:
        self.rotation = rotation * self.rotation
        self.autonorm()
        return self

    def rotate_to(self, rotation: Rotation) -> Draft:
        self.rotation = rotation
        self.autonorm()
        return self

    def mirror(self) -> Draft:
        """The mirror image about the body's vertical mid-plane: local x -> -x
        (bulges mirrored too), translation x -> -x, and the rotation's Y and Z
        Euler angles (intrinsic XYZ) negated; then the orientation rule."""
        for s in self.segs:
            s.start = np.array([-s.start[0], s.start[1]])
            s.end = np.array([-s.end[0], s.end[1]])
            s.reflect_features()
        self.translation = self.translation * np.array([-1.0, 1.0, 1.0])
        if self._euler_degrees() != (0.0, 0.0, 0.0):  # no rotation mirrors to none
            euler = _euler(self.rotation, degrees=False)
            euler[1] *= -1
            euler[2] *= -1
            self.rotation = Rotation.from_euler("XYZ", euler)
        self.autonorm()
        return self

    def shift_vertices(self, delta) -> None:
        """Move the local frame's content by ``delta`` (2D); shared ends move once."""
        d = np.asarray(delta, dtype=float)
        for s in self.segs:
            s.start = s.start + d
            s.end = s.end + d

    def to_3d(self, pts) -> np.ndarray:
        """Local 2D points placed in 3D (rotated, then translated)."""
        pts = np.asarray(pts, dtype=float)
        if pts.ndim == 1:
            pts = pts[None]
        m = self._matrix()
        return pts[:, :1] * m[:, 0] + pts[:, 1:2] * m[:, 1] + self.translation

    def bbox2d(self) -> tuple[np.ndarray, np.ndarray]:
        pts = _stacked_points(self.segs)
        return pts.min(axis=0), pts.max(axis=0)

    def bbox3d(self) -> tuple[np.ndarray, np.ndarray]:
        pts = self.to_3d(_stacked_points(self.segs))
        return pts.min(axis=0), pts.max(axis=0)

    def length(self) -> float:
        """GarmentCode's panel length: the height of the local bounding box."""
        lo, hi = self.bbox2d()
        return float(hi[1] - lo[1])

    def substitute(self, old: Seg, new: list[Seg]) -> None:
        i = self.index(old)
        self.segs[i : i + 1] = new

    def index(self, seg: Seg) -> int:
        try:  # Segs compare by identity (eq=False)
            return self.segs.index(seg)
        except ValueError:
            raise GarmentError(
                f"rejected: an edge of panel {self.name} was replaced before stitching"
            ) from None

    def to_panel(self) -> Panel:
        """The Panel value (GarmentCode's assembly; see the module notes)."""
        pivot = self.segs[0].start
        translation = self.to_3d(pivot)[0]
        shift = np.array([math.trunc(pivot[0]), math.trunc(pivot[1])], dtype=float)
        starts = np.array([s.start for s in self.segs], dtype=float) - shift
        vertices = [tuple(v) for v in starts.tolist()]
        n = len(self.segs)
        edges = [Edge(i, (i + 1) % n, s.curvature(), s.label) for i, s in enumerate(self.segs)]
        return Panel(
            self.name,
            tuple(vertices),
            tuple(edges),
            tuple(translation.tolist()),
            self._euler_degrees(),
            self.label or panel_label(self.name),
        )


class Interface:
    """Edges that are stitched as one unit, in order: (draft, seg) items with a
    ruffle coefficient, a direction flag and a right/wrong flag per edge.

    The ruffle of an edge says how much longer it is than what it is sewn to:
    its *projecting length* is ``length / ruffle`` (GarmentCode's gathers).
    ``flip[i]`` marks an edge that runs against the interface's direction
    (set by :meth:`reverse` with ``with_edge_dir_reverse`` or :meth:`flip_edges`);
    splitting such an edge lists its pieces in the interface's direction.
    """

    def __init__(self, items=(), ruffle: float | list[float] = 1.0, right_wrong: bool = False):
        self.items: list[tuple[Draft, Seg]] = list(items)
        n = len(self.items)
        if isinstance(ruffle, (list, tuple, np.ndarray)):
            if len(ruffle) != n:
                raise ValueError(f"{len(ruffle)} ruffle coefficients for {n} edges")
            self.ruffle = [float(r) for r in ruffle]
        else:
            self.ruffle = [float(ruffle)] * n
        self.flip = [False] * n
        self.right_wrong = [bool(right_wrong)] * n

    @classmethod
    def of(cls, draft: Draft, segs, ruffle: float | list[float] = 1.0, right_wrong=False):
        """The interface of one draft's edges (a Seg or a list of Segs)."""
        segs = [segs] if isinstance(segs, Seg) else list(segs)
        return cls([(draft, s) for s in segs], ruffle, right_wrong)

    @classmethod
    def join(cls, *parts: Interface) -> Interface:
        """One interface of several, their edges in the given order."""
        out = cls()
        for part in parts:
            part = as_interface(part)
            out.items += part.items
            out.ruffle += part.ruffle
            out.flip += part.flip
            out.right_wrong += part.right_wrong
        return out

    def copy(self) -> Interface:
        return Interface.join(self)

    def __len__(self) -> int:
        return len(self.items)

    def __iter__(self):
        return iter(self.items)

    def __getitem__(self, i):
        return self.items[i]

    @property
    def segs(self) -> list[Seg]:
        return [s for _, s in self.items]

    @property
    def drafts(self) -> list[Draft]:
        return [d for d, _ in self.items]

    def reverse(self, with_edge_dir_reverse: bool = False) -> Interface:
        """Reverse the order of the edges (in place; the edges themselves stay)."""
        for values in (self.items, self.ruffle, self.flip, self.right_wrong):
            values.reverse()
        if with_edge_dir_reverse:
            self.flip = [not f for f in self.flip]
        return self

    def flip_edges(self) -> Interface:
        self.flip = [not f for f in self.flip]
        return self

    def set_right_wrong(self, value: bool) -> Interface:
        self.right_wrong = [bool(value)] * len(self.items)
        return self

    def label(self, label: str) -> None:
        for _, seg in self.items:
            seg.label = label

    def lengths(self) -> np.ndarray:
        return np.array([s.length() for _, s in self.items])

    def projecting_lengths(self) -> np.ndarray:
        """Each edge's length over its ruffle (coefficients within 1e-3 of 1 count as 1)."""
        out = self.lengths()
        for i, r in enumerate(self.ruffle):
            if abs(r - 1.0) >= 1e-3:
                out[i] = out[i] / r
        return out

    def projecting_fractions(self) -> np.ndarray:
        lengths = self.projecting_lengths()
        return lengths / lengths.sum()

    def bbox(self) -> tuple[np.ndarray, np.ndarray]:
        # one placement per panel (each point is placed on its own, so the same)
        by_draft: dict[int, tuple[Draft, list[Seg]]] = {}
        for d, s in self.items:
            by_draft.setdefault(id(d), (d, []))[1].append(s)
        pts = np.vstack([d.to_3d(_stacked_points(segs)) for d, segs in by_draft.values()])
        return pts.min(axis=0), pts.max(axis=0)

    def substitute(self, i: int, segs: list[Seg], draft: Draft) -> None:
        """Put ``segs`` (all of ``draft``) in place of item ``i``; they inherit its flags."""
        r, f, rw = self.ruffle[i], self.flip[i], self.right_wrong[i]
        k = len(segs)
        self.items[i : i + 1] = [(draft, s) for s in segs]
        self.ruffle[i : i + 1] = [r] * k
        self.flip[i : i + 1] = [f] * k
        self.right_wrong[i : i + 1] = [rw] * k


def as_interface(value) -> Interface:
    """An Interface from an Interface or a plain list of (draft, seg) pairs."""
    return value if isinstance(value, Interface) else Interface(value)


def interface_bbox(interface) -> tuple[np.ndarray, np.ndarray]:
    return as_interface(interface).bbox()


def group_bbox(drafts: list[Draft]) -> tuple[np.ndarray, np.ndarray]:
    boxes = [d.bbox3d() for d in drafts]
    return np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0)


def place_by_interface(
    drafts: list[Draft],
    own,
    other,
    gap: float = 2.0,
    alignment: str = "center",
    gap_dir=None,
) -> None:
    """Move ``drafts`` as one block so that ``own``'s bounding-box centre sits
    ``gap`` cm from ``other``'s (GarmentCode's ``place_by_interface``).

    ``alignment`` ``top``/``bottom`` align the boxes' highest/lowest y instead of
    their centres' y, ``left``/``right`` their largest/smallest x. The gap points
    along ``gap_dir``, by default from the block's centre towards ``own`` (so a
    skirt hangs below its waistband)."""
    lo, hi = interface_bbox(own)
    olo, ohi = interface_bbox(other)
    point_own, point_other = (lo + hi) / 2, (olo + ohi) / 2
    if alignment == "top":
        point_own[1], point_other[1] = hi[1], ohi[1]
    elif alignment == "bottom":
        point_own[1], point_other[1] = lo[1], olo[1]
    elif alignment == "right":
        point_own[0], point_other[0] = lo[0], olo[0]
    elif alignment == "left":
        point_own[0], point_other[0] = hi[0], ohi[0]
    elif alignment != "center":
        raise ValueError(f"unknown alignment {alignment!r}")
    if gap_dir is None:
        blo, bhi = group_bbox(drafts)
        gap_dir = (lo + hi) / 2 - (blo + bhi) / 2
    gap_dir = np.asarray(gap_dir, dtype=float)
    delta = point_other - (point_own + gap * gap_dir / np.linalg.norm(gap_dir))
    for d in drafts:
        d.translate_by(delta)


#: a stitch while drafting: two (draft, seg) sides and the right/wrong flag,
#: resolved to edge indices only at assembly (:func:`resolve`), since later cuts
#: renumber the edges
Seam = tuple


@dataclass
class Part:
    """A built component: its drafts, named interfaces, the seams inside it, and
    GarmentCode's ``length()`` and (for bottoms) ``get_rise()``."""

    drafts: list[Draft]
    interfaces: dict[str, Interface]
    stitches: list[Seam] = field(default_factory=list)
    length: float = 0.0
    rise: float | None = None

    def translate_by(self, delta) -> Part:
        for d in self.drafts:
            d.translate_by(delta)
        return self

    def rotate_by(self, rotation: Rotation) -> Part:
        for d in self.drafts:
            d.rotate_by(rotation)
        return self

    def mirror(self) -> Part:
        for d in self.drafts:
            d.mirror()
        return self

    def bbox3d(self) -> tuple[np.ndarray, np.ndarray]:
        return group_bbox(self.drafts)

    def set_label(self, label: str) -> None:
        """Label the panels that have no label yet."""
        for d in self.drafts:
            if not d.label:
                d.label = label

    # the old skirt API
    @property
    def top(self) -> Interface:
        return self.interfaces["top"]

    @property
    def front(self) -> Draft:
        return self.drafts[0]

    @property
    def back(self) -> Draft:
        return self.drafts[1]


def Bottom(front, back, top, stitches, length, rise) -> Part:  # noqa: N802
    """A two-panel skirt (the form the first skirts were written in)."""
    return Part([front, back], {"top": as_interface(top)}, list(stitches), length, rise)


class Copier:
    """Copies of drafts and of what refers to their edges (interfaces, seams),
    with the references kept consistent: an edge copied twice is one copy, and
    edge ends shared by neighbours stay shared. ``rename`` maps each panel
    name and edge label (not None) to the copy's."""

    def __init__(self, rename=lambda name: name):
        self.rename = rename
        self._arrays: dict[int, np.ndarray] = {}
        self._segs: dict[int, Seg] = {}
        self._drafts: dict[int, Draft] = {}

    def _array(self, a: np.ndarray) -> np.ndarray:
        out = self._arrays.get(id(a))
        if out is None:
            out = self._arrays[id(a)] = a.copy()
        return out

    def seg(self, seg: Seg) -> Seg:
        out = self._segs.get(id(seg))
        if out is None:
            label = None if seg.label is None else self.rename(seg.label)
            out = Seg(
                self._array(seg.start), self._array(seg.end), seg.arc, label, seg.quad, seg.cubic
            )
            self._segs[id(seg)] = out
        return out

    def draft(self, draft: Draft) -> Draft:
        out = self._drafts.get(id(draft))
        if out is None:
            out = Draft(
                self.rename(draft.name),
                [self.seg(s) for s in draft.segs],
                draft.translation.copy(),
                draft.label,
                draft.rotation,
            )
            self._drafts[id(draft)] = out
        return out

    def item(self, item: tuple[Draft, Seg]) -> tuple[Draft, Seg]:
        return (self.draft(item[0]), self.seg(item[1]))

    def interface(self, interface: Interface) -> Interface:
        out = Interface([self.item(it) for it in interface.items])
        out.ruffle, out.flip = list(interface.ruffle), list(interface.flip)
        out.right_wrong = list(interface.right_wrong)
        return out

    def seam(self, seam: Seam) -> Seam:
        return (self.item(seam[0]), self.item(seam[1]), *seam[2:])


def stitch(a: tuple[Draft, Seg], b: tuple[Draft, Seg], right_wrong: bool = False) -> Seam:
    return (a, b, right_wrong) if right_wrong else (a, b)


def resolve(seam: Seam) -> Stitch:
    """The stitch of two drafted edges, by their final edge indices."""
    (da, sa), (db, sb) = seam[0], seam[1]
    right_wrong = bool(seam[2]) if len(seam) > 2 else False
    return Stitch(StitchSide(da.name, da.index(sa)), StitchSide(db.name, db.index(sb)), right_wrong)


def stitch_interfaces(one, two) -> list[Seam]:
    """Edge i of ``one`` to edge i of ``two`` (same edge counts in all our cases)."""
    if len(one) != len(two):
        raise ValueError(f"interfaces of {len(one)} and {len(two)} edges cannot be paired")
    return [stitch(a, b) for a, b in zip(one, two, strict=True)]


def _matching(one: Interface, two: Interface, tol: float = 0.05) -> bool:
    if len(one) != len(two):
        return False
    # np.allclose(a, b, atol=tol) without its overhead: |a - b| <= tol + 1e-5 |b|
    a, b = one.projecting_fractions(), two.projecting_fractions()
    return bool(np.all(np.abs(a - b) <= tol + 1e-5 * np.abs(b)))


def _split_to_fractions(inter: Interface, targets, tol: float) -> None:
    """Insert vertices into ``inter`` so that its projecting fractions include
    every boundary of ``targets`` (GarmentCode's ``_match_to_fractions``): walk
    both fraction lists, and where a target boundary falls inside an edge, split
    that edge by length there (in the panel, and in the interface in the
    interface's direction)."""
    i = j = 0
    covered, covered_target = 0.0, 0.0
    fractions = inter.projecting_fractions()
    while i < len(inter) and j < len(targets):
        nxt = min(covered + fractions[i], 1.0)
        nxt_target = min(covered_target + targets[j], 1.0)
        if abs(nxt - nxt_target) < tol:
            i, j = i + 1, j + 1
            covered, covered_target = nxt, nxt_target
        elif nxt < nxt_target:
            i += 1
            covered = nxt
        else:
            share = (fractions[i] - (nxt - nxt_target)) / fractions[i]
            draft, seg = inter.items[i]
            if inter.flip[i]:
                share = 1 - share
            pieces = subdivide_len(seg, [share, 1 - share])
            for piece in pieces:
                piece.label = seg.label
            draft.substitute(seg, pieces)
            if inter.flip[i]:
                pieces = pieces[::-1]
            inter.substitute(i, pieces, draft)
            fractions = inter.projecting_fractions()
            covered += fractions[i]
            covered_target = nxt_target
            i, j = i + 1, j + 1
    if j != len(targets):
        names = sorted({d.name for d in inter.drafts})
        raise GarmentError(f"rejected: stitch projection onto {', '.join(names)} failed")


def connect(one, two) -> list[Seam]:
    """Stitch two interfaces edge to edge (GarmentCode's ``StitchingRule``).

    When they differ in edge count, or their projecting fractions differ by
    more than 0.05, each side is split at the other's fractions (taken before
    either is split), with a tolerance of min(0.01, half the smallest
    fraction). Edges are then paired in order; a pair is ``right_wrong`` when
    either side asks for it."""
    one, two = as_interface(one), as_interface(two)
    if not _matching(one, two):
        f1, f2 = one.projecting_fractions(), two.projecting_fractions()
        tol = min(1e-2, min(f1.min(), f2.min()) / 2)
        _split_to_fractions(one, f2, tol)
        _split_to_fractions(two, f1, tol)
    return [
        stitch(one.items[k], two.items[k], one.right_wrong[k] or two.right_wrong[k])
        for k in range(min(len(one), len(two)))
    ]


def bezier_pieces(seg: Seg, ts) -> list[Seg]:
    """A Bezier ``seg`` cut at the increasing curve parameters ``ts`` (from 0 to 1):
    the pieces share their inner end points and keep ``seg``'s two ends."""
    cp = seg.controls()
    pieces = [bezier_from_points(crop_bezier(cp, ts[k], ts[k + 1])) for k in range(len(ts) - 1)]
    pieces[0].start = seg.start
    for k in range(1, len(pieces)):
        pieces[k].start = pieces[k - 1].end
    pieces[-1].end = seg.end
    return pieces


def subdivide_len(seg: Seg, fractions) -> list[Seg]:
    """``seg`` cut into pieces with the given shares of its length (GarmentCode's
    ``subdivide_len``); the pieces share their inner end points, the first
    starts at ``seg.start`` and the last ends at ``seg.end`` (the same arrays).
    Pieces carry no label."""
    fractions = [abs(float(f)) for f in fractions]
    if abs(sum(fractions) - 1.0) >= 1e-4:
        raise ValueError(f"subdivision shares sum to {sum(fractions)}, not 1")
    bounds = np.concatenate([[0.0], np.cumsum(fractions)])
    bounds[-1] = 1.0
    if seg.arc is not None:
        g = seg.geometry()
        radius, _, right = seg.arc
        pts = [seg.start] + [g.point(t) for t in bounds[1:-1]] + [seg.end]
        pieces = [
            Seg(pts[k], pts[k + 1], (radius, abs(g.sweep) * fractions[k] > math.pi, right))
            for k in range(len(fractions))
        ]
    elif seg.is_curve:
        pieces = bezier_pieces(seg, param_at_lengths(seg, bounds))
    else:
        d = seg.end - seg.start
        pts = [seg.start] + [seg.start + t * d for t in bounds[1:-1]] + [seg.end]
        pieces = [line(pts[k], pts[k + 1]) for k in range(len(fractions))]
    return pieces
