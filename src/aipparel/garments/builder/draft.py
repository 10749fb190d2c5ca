"""Drafting: mutable panel outlines while a garment is built, then a Panel value.

The builder works the way GarmentCode's panels do, so that edge order, vertex 0
and placement come out the same:

- A :class:`Seg` is one edge: straight, a circular arc given by radius and
  the SVG flags (``large_arc``; ``right`` = bulges to the right of start -> end,
  y up) or a quadratic Bezier (edge-relative control point). Interfaces (edge
  groups that get stitched) and seams hold Seg objects, so they follow an edge
  through reversal and later cuts; edge indices are looked up at assembly.
- A :class:`Draft` is a closed loop of Segs in a local 2D frame, placed by a 3D
  translation (no rotation: the bottoms built so far are all parallel to the
  body's XY plane). Every translation re-checks orientation ("autonorm"): the
  panel normal (+z for a counter-clockwise loop) must point away from the body
  axis (the sign of the translation's z); otherwise the loop is reversed, i.e.
  the edge order and every edge's direction flip. Front panels (z > 0) are
  therefore counter-clockwise and back panels clockwise.
- Assembly (:meth:`Draft.to_panel`): the first edge's start becomes vertex 0.
  GarmentCode moves the translation to that point exactly but shifts the
  vertices only by its integer part (``int()``, truncation toward 0), so a
  written vertex 0 is the fractional part of the start point. We reproduce this
  on purpose: it is what the reference files hold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from aipparel.garments.builder.errors import GarmentError
from aipparel.pattern.geometry import Arc, arc_geometry
from aipparel.pattern.names import panel_label
from aipparel.pattern.placement import panel_universal_translation
from aipparel.pattern.spec import Circle, Edge, Panel, Quadratic, Stitch, StitchSide


def lerp(a: float, b: float, f: float) -> float:
    """``a`` at f = 0, ``b`` at f = 1 (GarmentCode refuses f outside [0, 1])."""
    if not 0.0 <= f <= 1.0:
        raise GarmentError(f"rejected: interpolation factor {f:.4g} outside [0, 1]")
    return a + (b - a) * f


@dataclass(eq=False)
class Seg:
    """One edge while drafting: a line, an arc ``(radius, large_arc, right)`` or a
    quadratic Bezier whose control point ``quad`` is edge-relative (u, v)."""

    start: np.ndarray
    end: np.ndarray
    arc: tuple[float, bool, bool] | None = None
    label: str | None = None
    quad: tuple[float, float] | None = None

    def reverse(self) -> None:
        self.start, self.end = self.end, self.start
        if self.arc is not None:
            r, large, right = self.arc
            self.arc = (r, large, not right)
        if self.quad is not None:
            self.quad = (1.0 - self.quad[0], -self.quad[1])

    def geometry(self) -> Arc:
        assert self.arc is not None
        return arc_geometry(self.start, self.end, *self.arc)

    def controls(self) -> np.ndarray:
        """A quadratic's three absolute control points."""
        assert self.quad is not None
        d = self.end - self.start
        c = self.start + self.quad[0] * d + self.quad[1] * np.array([-d[1], d[0]])
        return np.vstack([self.start, c, self.end])

    def at(self, t) -> np.ndarray:
        t = np.asarray(t, dtype=float)[..., None]
        if self.arc is not None:
            return self.geometry().point(t[..., 0])
        if self.quad is not None:
            p0, p1, p2 = self.controls()
            return (1 - t) ** 2 * p0 + 2 * (1 - t) * t * p1 + t**2 * p2
        return self.start + t * (self.end - self.start)

    def length(self) -> float:
        if self.arc is not None:
            return self.geometry().length
        if self.quad is not None:
            p = self.at(np.linspace(0.0, 1.0, 2001))
            return float(np.sum(np.hypot(*np.diff(p, axis=0).T)))
        return float(np.hypot(*(self.end - self.start)))

    def points(self, inner: int = 9) -> np.ndarray:
        """Start, ``inner`` evenly spaced points (by parameter), end; a line: its ends.

        GarmentCode's bounding boxes use this linearisation (9 inner points on
        curves, none on lines)."""
        if self.arc is None and self.quad is None:
            return np.vstack([self.start, self.end])
        pts = self.at(np.linspace(0.0, 1.0, inner + 2))
        pts[0], pts[-1] = self.start, self.end
        return pts


def line(a, b, label: str | None = None) -> Seg:
    return Seg(np.asarray(a, dtype=float), np.asarray(b, dtype=float), None, label)


def arc(a, b, radius: float, large_arc: bool = False, right: bool = True) -> Seg:
    """An arc through ``a`` and ``b`` of the given radius (SVG flags)."""
    return Seg(
        np.asarray(a, dtype=float),
        np.asarray(b, dtype=float),
        (float(radius), bool(large_arc), bool(right)),
    )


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


@dataclass(eq=False)
class Draft:
    """A panel being drafted: a closed chain of Segs and a 3D translation."""

    name: str
    segs: list[Seg]
    translation: np.ndarray = field(default_factory=lambda: np.zeros(3))
    label: str | None = None

    def outline(self) -> np.ndarray:
        return np.vstack([s.points()[:-1] for s in self.segs])

    def signed_area(self) -> float:
        p = self.outline()
        x, y = p[:, 0], p[:, 1]
        return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))

    def reverse(self) -> None:
        self.segs.reverse()
        for s in self.segs:
            s.reverse()

    def autonorm(self) -> None:
        normal_z = 1.0 if self.signed_area() > 0 else -1.0
        if normal_z * self.translation[2] < 0:
            self.reverse()

    def translate_by(self, delta) -> Draft:
        self.translation = self.translation + np.asarray(delta, dtype=float)
        self.autonorm()
        return self

    def shift_vertices(self, delta) -> None:
        """Move the local frame's content by ``delta`` (2D); shared ends move once."""
        d = np.asarray(delta, dtype=float)
        for s in self.segs:
            s.start = s.start + d
            s.end = s.end + d

    def to_3d(self, pts) -> np.ndarray:
        pts = np.atleast_2d(np.asarray(pts, dtype=float))
        return np.column_stack([pts, np.zeros(len(pts))]) + self.translation

    def bbox3d(self) -> tuple[np.ndarray, np.ndarray]:
        pts = self.to_3d(np.vstack([s.points() for s in self.segs]))
        return pts.min(axis=0), pts.max(axis=0)

    def substitute(self, old: Seg, new: list[Seg]) -> None:
        i = self.segs.index(old)
        self.segs[i : i + 1] = new

    def index(self, seg: Seg) -> int:
        return next(i for i, s in enumerate(self.segs) if s is seg)

    def to_panel(self) -> Panel:
        """The Panel value (GarmentCode's assembly; see the module notes)."""
        pivot = self.segs[0].start
        translation = self.translation + np.array([pivot[0], pivot[1], 0.0])
        shift = np.array([math.trunc(pivot[0]), math.trunc(pivot[1])], dtype=float)
        vertices = [tuple(float(c) for c in s.start - shift) for s in self.segs]
        n = len(self.segs)
        edges = []
        for i, s in enumerate(self.segs):
            curvature = None
            if s.arc is not None:
                curvature = Circle(s.arc[0], s.arc[1], s.arc[2])
            elif s.quad is not None:
                curvature = Quadratic((float(s.quad[0]), float(s.quad[1])))
            edges.append(Edge(i, (i + 1) % n, curvature, s.label))
        return Panel(
            self.name,
            tuple(vertices),
            tuple(edges),
            tuple(float(c) for c in translation),
            (0.0, 0.0, 0.0),
            self.label or panel_label(self.name),
        )


#: an interface: (draft, seg) pairs, in order
Interface = list[tuple[Draft, Seg]]


def interface_bbox(interface: Interface) -> tuple[np.ndarray, np.ndarray]:
    pts = np.vstack([d.to_3d(s.points()) for d, s in interface])
    return pts.min(axis=0), pts.max(axis=0)


def group_bbox(drafts: list[Draft]) -> tuple[np.ndarray, np.ndarray]:
    boxes = [d.bbox3d() for d in drafts]
    return np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0)


def place_by_interface(
    drafts: list[Draft], own: Interface, other: Interface, gap: float = 5.0
) -> None:
    """Move ``drafts`` as one block so that the centre of ``own``'s bounding box
    sits ``gap`` cm away from the centre of ``other``'s, the gap pointing from
    the block's centre towards ``own`` (so a skirt hangs below its waistband)."""
    lo, hi = interface_bbox(own)
    olo, ohi = interface_bbox(other)
    mid_own, mid_other = (lo + hi) / 2, (olo + ohi) / 2
    blo, bhi = group_bbox(drafts)
    direction = mid_own - (blo + bhi) / 2
    direction = gap * direction / np.linalg.norm(direction)
    delta = mid_other - (mid_own + direction)
    for d in drafts:
        d.translate_by(delta)


#: a stitch while drafting: two (draft, seg) sides, resolved to edge indices
#: only at assembly (:func:`resolve`), since later cuts renumber the edges
Seam = tuple[tuple[Draft, Seg], tuple[Draft, Seg]]


@dataclass
class Bottom:
    """A drafted skirt: front and back panels, the waist interface a waistband (or
    the garment's top) joins, the seams between its panels, and its length and rise."""

    front: Draft
    back: Draft
    top: Interface
    stitches: list[Seam]
    length: float
    rise: float

    @property
    def drafts(self) -> list[Draft]:
        return [self.front, self.back]


def stitch(a: tuple[Draft, Seg], b: tuple[Draft, Seg]) -> Seam:
    return (a, b)


def resolve(seam: Seam) -> Stitch:
    """The stitch of two drafted edges, by their final edge indices."""
    (da, sa), (db, sb) = seam
    return Stitch(StitchSide(da.name, da.index(sa)), StitchSide(db.name, db.index(sb)))


def stitch_interfaces(one: Interface, two: Interface) -> list[Seam]:
    """Edge i of ``one`` to edge i of ``two`` (same edge counts in all our cases)."""
    if len(one) != len(two):
        raise ValueError(f"interfaces of {len(one)} and {len(two)} edges cannot be paired")
    return [stitch(a, b) for a, b in zip(one, two, strict=True)]


def split_by_length(seg: Seg, cuts) -> list[Seg]:
    """``seg`` (a line or an arc) cut at the given shares of its length."""
    bounds = [0.0, *(float(c) for c in cuts), 1.0]
    pts = [seg.start] + [seg.at(t) for t in bounds[1:-1]] + [seg.end]
    if seg.arc is None:
        return [line(pts[i], pts[i + 1]) for i in range(len(bounds) - 1)]
    sweep = abs(seg.geometry().sweep)
    radius, _, right = seg.arc
    return [
        Seg(pts[i], pts[i + 1], (radius, sweep * (bounds[i + 1] - bounds[i]) > math.pi, right))
        for i in range(len(bounds) - 1)
    ]


def join_waist(band_bottom: Interface, skirt_top: Interface) -> list[Seam]:
    """Stitch a band's bottom to a skirt's top, panel by panel (front to front,
    back to back, in order). Where the skirt's side is in several pieces (the
    gaps between waist darts), the band's straight edge is split into as many
    pieces, with the same shares of its length, and pieces are paired in their
    order along the body's x axis (GarmentCode splits the longer side the same
    way, since its files cannot hold a T-junction)."""
    stitches = []
    for draft, seg in band_bottom:
        side = "front" if draft.name.endswith("front") else "back"
        pieces = [(d, s) for d, s in skirt_top if d.name.endswith(side)]
        if len(pieces) == 1:
            stitches.append(stitch((draft, seg), pieces[0]))
            continue
        if seg.quad is not None:
            raise GarmentError("not implemented: splitting a Bezier waistband edge")
        direction = 1.0 if seg.end[0] > seg.start[0] else -1.0
        pieces.sort(key=lambda p: direction * float(p[0].to_3d((p[1].start + p[1].end) / 2)[0, 0]))
        lengths = np.array([s.length() for _, s in pieces])
        new = split_by_length(seg, np.cumsum(lengths)[:-1] / lengths.sum())
        draft.substitute(seg, new)
        stitches += [stitch((draft, n), p) for n, p in zip(new, pieces, strict=True)]
    return stitches


def panel_order(panels: dict[str, Panel], tolerance: float = 10.0) -> list[str]:
    """GarmentCode's panel order: panels sorted by their universal translation
    (top-middle point in 3D), left to right; runs of panels within ``tolerance``
    cm of the run's first one in x are sorted bottom to top, and likewise in y,
    back to front (ties by name)."""
    where = {name: panel_universal_translation(p) for name, p in panels.items()}

    def order(names: list[str], dim: int) -> list[str]:
        names = sorted(names, key=lambda n: (float(where[n][dim]), n))
        if dim == 2 or len(names) < 2:
            return names
        out: list[str] = []
        run = [names[0]]
        for name in names[1:]:
            if where[name][dim] - where[run[0]][dim] >= tolerance:
                out += order(run, dim + 1)
                run = [name]
            else:
                run.append(name)
        return out + order(run, dim + 1)

    return order(list(panels), 0)
