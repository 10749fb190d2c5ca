"""Pattern pieces as a pattern maker marks them.

A :class:`Piece` is one panel laid out flat as :func:`aipparel.pattern.render.flat_layout`
places it (turned to stand as it does on the body, seen from the fabric's right
side), in drawing centimetres with y up, with what a cutting table needs:

- the **sew line** (the panel's outline) and the **cut line**: the sew line offset
  outwards by the seam allowance, with mitred or squared corners (the same line
  when the allowance is 0);
- the **grain line**: the direction that hangs straight down on the body, drawn
  through the piece;
- **notches** at the ends of every stitched edge and at its middle (the two
  edges of a seam are joined end to end, so their middles match);
- **edge numbers**, the indices ``aipparel validate`` reports ("edge 7");
- the piece's **name** and **cut count**: "cut 1", "cut 1 on fold" for a panel
  that is its own mirror image about its grain line, and the name of its
  mirror-image partner where there is one (a left and a right sleeve).

Labels are placed so that they do not overlap each other, the grain line or the
piece's name (:func:`place_labels`). Every export (DXF, PDF, SVG) and the flat
drawing of ``aipparel render --markings`` draw the same pieces.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely
import shapely.affinity
import shapely.ops

from aipparel.pattern.geometry import edge_polyline, panel_outline
from aipparel.pattern.placement import rotation_matrix
from aipparel.pattern.spec import Pattern

#: depth of a notch cut into the piece from its cut line, cm (1/4 inch)
NOTCH_DEPTH = 0.635
#: corner styles of the seam allowance
CORNERS = ("mitre", "square")
#: how far the drawn outline may stray from the true curve, cm
OUTLINE_TOLERANCE = 0.004


@dataclass
class Notch:
    at: np.ndarray  # (2,) point on the cut line
    inward: np.ndarray  # (2,) unit direction into the piece
    edge: int

    def segment(self, depth: float = NOTCH_DEPTH) -> np.ndarray:
        return np.array([self.at, self.at + self.inward * depth])


@dataclass
class PlacedLabel:
    at: tuple[float, float]  # centre of the text, drawing cm
    text: str
    height: float  # text height, cm
    kind: str  # "name", "count", "edge", "grain"


@dataclass
class Piece:
    name: str
    index: int  # position in the pattern's panel order
    linear: np.ndarray  # 2x2: panel-local cm -> drawing cm (with ``offset``)
    offset: np.ndarray  # (2,)
    sew: np.ndarray  # (N, 2) closed outline, first point not repeated
    cut: np.ndarray  # (M, 2) cut line, first point not repeated
    edges: list[np.ndarray]  # per edge index: its polyline from start to end vertex
    stitched: set[int]
    grain: np.ndarray  # (2, 2) the grain line's two ends
    notches: list[Notch]
    quantity: int = 1
    on_fold: bool = False
    mirror_of: str | None = None
    fold: np.ndarray | None = None  # (2, 2) the fold line of a symmetric piece
    labels: list[PlacedLabel] = field(default_factory=list)

    @property
    def cut_note(self) -> str:
        """ "cut 1", "cut 1 on fold" for a piece symmetric about its grain line (its
        fold line is drawn; fold the fabric there and cut half), "cut 1 (pair:
        NAME)" where another piece is its mirror image."""
        note = "cut 1 on fold" if self.on_fold else f"cut {self.quantity}"
        if self.mirror_of:
            note += f" (pair: {self.mirror_of})"
        return note

    def moved(self, shift) -> Piece:
        """The same piece moved by ``shift`` cm in the drawing."""
        d = np.asarray(shift, dtype=float)
        return Piece(
            self.name,
            self.index,
            self.linear,
            self.offset + d,
            self.sew + d,
            self.cut + d,
            [e + d for e in self.edges],
            set(self.stitched),
            self.grain + d,
            [Notch(n.at + d, n.inward, n.edge) for n in self.notches],
            self.quantity,
            self.on_fold,
            self.mirror_of,
            None if self.fold is None else self.fold + d,
            [
                PlacedLabel((lab.at[0] + d[0], lab.at[1] + d[1]), lab.text, lab.height, lab.kind)
                for lab in self.labels
            ],
        )

    def to_drawing(self, local: np.ndarray) -> np.ndarray:
        return np.asarray(local, dtype=float) @ self.linear.T + self.offset


def _ccw(outline: np.ndarray) -> bool:
    x, y = outline[:, 0], outline[:, 1]
    return float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y)) >= 0


def _clean_ring(pts: np.ndarray) -> np.ndarray:
    """Drop repeated consecutive points (and a repeated first point)."""
    if len(pts) == 0:
        return pts
    keep = np.ones(len(pts), dtype=bool)
    keep[1:] = np.any(np.abs(np.diff(pts, axis=0)) > 1e-9, axis=1)
    pts = pts[keep]
    if len(pts) > 1 and np.allclose(pts[0], pts[-1], atol=1e-9):
        pts = pts[:-1]
    return pts


def cut_line(sew: np.ndarray, allowance: float, corners: str = "mitre") -> np.ndarray:
    """The sew line offset outwards by ``allowance`` cm: mitred corners (a mitre
    longer than 3 allowances is cut short) or squared ones (cut off square at the
    allowance's distance from the corner)."""
    if corners not in CORNERS:
        raise ValueError(f"corners must be one of {', '.join(CORNERS)}, got {corners!r}")
    if allowance < 0:
        raise ValueError(f"seam allowance must be >= 0 cm, got {allowance:g}")
    if allowance == 0 or len(sew) < 3:
        return sew.copy()
    poly = shapely.Polygon(sew)
    if not poly.is_valid:
        poly = poly.buffer(0)
    limit = 3.0 if corners == "mitre" else 1.0
    grown = poly.buffer(allowance, join_style="mitre", mitre_limit=limit)
    if grown.geom_type == "MultiPolygon":  # a self-touching panel: keep the largest part
        grown = max(grown.geoms, key=lambda g: g.area)
    if grown.is_empty:
        return sew.copy()
    ring = np.asarray(grown.exterior.coords)[:-1]
    ring = _clean_ring(ring)
    if _ccw(ring) != _ccw(sew):
        ring = ring[::-1]
    return ring


def _up_direction(pattern: Pattern, name: str, linear: np.ndarray) -> np.ndarray:
    """The drawing-frame direction that hangs straight down the body (world -y,
    drawn pointing up): the grain. Panels lying flat keep their drawing's up."""
    rot = rotation_matrix(pattern.panels[name].rotation)
    d_local = np.array([rot[1, 0], rot[1, 1]])  # world-y component of local x, y
    if np.linalg.norm(d_local) < 0.3:
        return np.array([0.0, 1.0])
    d = linear @ d_local
    d /= np.linalg.norm(d)
    return d if d[1] >= 0 else -d


def _chord_through(poly: shapely.Polygon, point: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """The part of the line through ``point`` along ``direction`` inside ``poly``
    that contains the point (or the longest one), as its two ends."""
    x0, y0, x1, y1 = poly.bounds
    reach = 2 * max(x1 - x0, y1 - y0, 1.0)
    line = shapely.LineString([point - direction * reach, point + direction * reach])
    inside = line.intersection(poly)
    parts = [g for g in getattr(inside, "geoms", [inside]) if g.geom_type == "LineString"]
    if not parts:
        return np.array([point, point])
    p = shapely.Point(point)
    best = min(parts, key=lambda g: (g.distance(p), -g.length))
    a, b = np.asarray(best.coords)[[0, -1]]
    return np.array([a, b]) if (b - a) @ direction >= 0 else np.array([b, a])


def grain_line(poly: shapely.Polygon, direction: np.ndarray) -> np.ndarray:
    """A grain line inside the piece: through its pole of inaccessibility, along
    ``direction``, 70% of the chord there (at most 40 cm), centred on the chord."""
    if poly.is_empty or poly.area <= 0:
        c = np.asarray(poly.centroid.coords[0]) if not poly.is_empty else np.zeros(2)
        return np.array([c, c])
    pole = shapely.ops.polylabel(poly, tolerance=0.2)
    centre = np.array([pole.x, pole.y])
    a, b = _chord_through(poly, centre, direction)
    mid, length = (a + b) / 2, min(np.linalg.norm(b - a) * 0.7, 40.0)
    return np.array([mid - direction * length / 2, mid + direction * length / 2])


def _is_own_mirror(outline: np.ndarray, axis_point: np.ndarray, direction: np.ndarray) -> bool:
    """Whether the outline is symmetric about the line through ``axis_point``
    along ``direction`` (to 0.2 cm, by area of the symmetric difference)."""
    poly = shapely.Polygon(outline).buffer(0)
    if poly.area <= 0:
        return False
    d = direction / np.linalg.norm(direction)
    n = np.array([-d[1], d[0]])
    rel = outline - axis_point
    mirrored = axis_point + np.outer(rel @ d, d) - np.outer(rel @ n, n)
    other = shapely.Polygon(mirrored).buffer(0)
    return poly.symmetric_difference(other).area <= 0.2 * poly.length


def _shape_key(outline: np.ndarray) -> shapely.Polygon:
    poly = shapely.Polygon(outline).buffer(0)
    c = poly.centroid
    return shapely.affinity.translate(poly, -c.x, -c.y) if not c.is_empty else poly


def _mirror_partners(pieces: list[Piece]) -> None:
    """Name each piece's mirror-image partner: another piece whose outline, seen
    mirrored left to right, is this one (a left and a right sleeve)."""
    shapes = {p.name: _shape_key(p.sew) for p in pieces}
    for p in pieces:
        if p.mirror_of:
            continue
        flipped = shapely.affinity.scale(shapes[p.name], -1.0, 1.0, origin=(0, 0))
        for q in pieces:
            if q is p or q.mirror_of:
                continue
            other = shapes[q.name]
            if abs(other.area - flipped.area) > 0.01 * max(flipped.area, 1e-9):
                continue
            if flipped.symmetric_difference(other).area <= 0.2 * max(other.length, 1e-9):
                p.mirror_of, q.mirror_of = q.name, p.name
                break


def _inward_normals(ring: np.ndarray) -> np.ndarray:
    """Per vertex of a closed ring: the unit bisector pointing into the polygon."""
    ccw = _ccw(ring)
    prev = ring - np.roll(ring, 1, axis=0)
    nxt = np.roll(ring, -1, axis=0) - ring

    def left(v):
        n = np.stack([-v[:, 1], v[:, 0]], axis=1)
        norm = np.linalg.norm(n, axis=1, keepdims=True)
        return np.divide(n, norm, out=np.zeros_like(n), where=norm > 0)

    n = left(prev) + left(nxt)
    norm = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.divide(n, norm, out=np.zeros_like(n), where=norm > 0)
    return n if ccw else -n


def _notch_at(point: np.ndarray, sew: np.ndarray, cut: np.ndarray, normals: np.ndarray, edge: int):
    """A notch at ``point`` of the sew line: moved out to the cut line along the
    local outward direction, cutting inwards."""
    k = int(np.argmin(np.linalg.norm(sew - point, axis=1)))
    inward = normals[k]
    if not inward.any():
        return None
    if len(cut) >= 3 and not np.array_equal(cut, sew):
        ring = shapely.LinearRing(cut)
        ray = shapely.LineString([point, point - inward * 50.0])
        hit = ray.intersection(ring)
        if not hit.is_empty:
            pts = [np.asarray(g.coords[0]) for g in getattr(hit, "geoms", [hit])]
            point = min(pts, key=lambda q: np.linalg.norm(q - point))
    return Notch(np.asarray(point, dtype=float), inward, edge)


def pieces(
    pattern: Pattern,
    seam_allowance: float = 0.0,
    corners: str = "mitre",
    tolerance: float = OUTLINE_TOLERANCE,
    label_height: float = 1.0,
) -> list[Piece]:
    """Every panel as a marked :class:`Piece`, laid out flat with room for the
    seam allowance between pieces (pattern order)."""
    from aipparel.pattern.render import drawable, flat_layout  # as every flat drawing

    if seam_allowance < 0:
        raise ValueError(f"seam allowance must be >= 0 cm, got {seam_allowance:g}")
    pattern = drawable(pattern)  # a panel without extent or placement is no piece
    layout = flat_layout(pattern, margin=seam_allowance + 1.0 if seam_allowance > 0 else 0.0)
    stitched: dict[str, set[int]] = {}
    for st in pattern.stitches:
        for side in (st.a, st.b):
            stitched.setdefault(side.panel, set()).add(side.edge)
    out: list[Piece] = []
    for index, name in enumerate(pattern.ordered_panel_names()):
        panel = pattern.panels[name]
        linear, offset = layout[name]
        to_d = lambda pts, q=linear, o=offset: np.asarray(pts, dtype=float) @ q.T + o  # noqa: E731
        sew = _clean_ring(to_d(panel_outline(panel, tolerance)))
        cut = cut_line(sew, seam_allowance, corners) if len(sew) >= 3 else sew.copy()
        edges = [to_d(edge_polyline(panel, i, tolerance)) for i in range(len(panel.edges))]
        poly = shapely.Polygon(sew).buffer(0) if len(sew) >= 3 else shapely.Polygon()
        direction = _up_direction(pattern, name, linear)
        grain = grain_line(poly, direction)
        piece = Piece(
            name, index, linear, offset, sew, cut, edges, stitched.get(name, set()), grain, []
        )
        if len(sew) >= 3:
            c = poly.centroid  # a symmetric outline's centroid lies on its axis
            centre = np.array([c.x, c.y]) if not c.is_empty else grain.mean(axis=0)
            piece.on_fold = _is_own_mirror(sew, centre, direction)
            if piece.on_fold:
                piece.fold = _chord_through(poly, centre, direction)
            normals = _inward_normals(sew)
            points: list[tuple[np.ndarray, int]] = []
            for i in sorted(piece.stitched):
                if i < len(edges):
                    line = edges[i]
                    points += [(line[0], i), (_at_fraction(line, 0.5)[0], i), (line[-1], i)]
            kept: list[tuple[np.ndarray, int]] = []
            for p, i in points:
                if all(np.linalg.norm(p - q) > 0.1 for q, _ in kept):
                    kept.append((p, i))
            for p, i in kept:
                notch = _notch_at(p, sew, cut, normals, i)
                if notch is not None:
                    piece.notches.append(notch)
        out.append(piece)
    _mirror_partners(out)
    drawn = [shapely.Polygon(p.sew).buffer(0) for p in out if len(p.sew) >= 3]
    placed: list[shapely.Polygon] = []
    for piece in out:
        others = [g for p, g in zip(out, drawn, strict=False) if p is not piece]
        piece.labels = place_labels(piece, label_height, placed + others)
        placed += [_text_box(lab.at, lab.text, lab.height) for lab in piece.labels]
    return out


# --------------------------------------------------------------------------- labels


def _text_box(at, text: str, height: float) -> shapely.Polygon:
    w = 0.6 * height * max(len(text), 1)
    x, y = at
    return shapely.box(x - w / 2, y - height / 2, x + w / 2, y + height / 2)


def _choose(candidates, text, height, occupied, inside) -> tuple[float, float]:
    """The first candidate whose text box is inside the piece and clear of what
    is already drawn there; else the one overlapping least."""
    if not len(candidates):
        return 0.0, 0.0
    if inside is not None:
        shapely.prepare(inside)
    for o in occupied:
        shapely.prepare(o)
    bounds = np.array([o.bounds for o in occupied]).reshape(-1, 4)
    w = 0.6 * height * max(len(text), 1)
    boxes = []
    for at in candidates:  # first pass: cheap predicates only
        x, y = float(at[0]), float(at[1])
        x0, y0, x1, y1 = x - w / 2, y - height / 2, x + w / 2, y + height / 2
        near = np.flatnonzero(
            (bounds[:, 0] < x1) & (bounds[:, 2] > x0) & (bounds[:, 1] < y1) & (bounds[:, 3] > y0)
        )
        box = shapely.box(x0, y0, x1, y1)
        hits = [i for i in near if occupied[i].intersects(box)]
        fits = inside is None or inside.contains(box)
        if fits and not hits:
            return x, y
        boxes.append(((x, y), box, hits, fits))
    best, best_cost = None, None
    for at, box, hits, fits in boxes[:60]:  # nothing is free: the least overlap
        cost = sum(box.intersection(occupied[i]).area for i in hits)
        if not fits:
            cost += box.difference(inside).area
        if best_cost is None or cost < best_cost:
            best, best_cost = at, cost
    return best


def _interior_grid(poly: shapely.Polygon, centre: np.ndarray, step: float) -> list[np.ndarray]:
    """Points of a grid over the polygon's inside, nearest ``centre`` first."""
    x0, y0, x1, y1 = poly.bounds
    step = max(step, max(x1 - x0, y1 - y0) / 40)
    xs, ys = np.arange(x0, x1, step), np.arange(y0, y1, step)
    if not len(xs) or not len(ys):
        return []
    gx, gy = np.meshgrid(xs, ys)
    pts = np.stack([gx.ravel(), gy.ravel()], axis=1)
    pts = pts[shapely.contains_xy(poly, pts[:, 0], pts[:, 1])]
    return list(pts[np.argsort(np.linalg.norm(pts - centre, axis=1))][:400])


#: a piece with more edges than this (GarmentCode's have at most about 40) gets
#: its edge numbers just inside each edge's middle, without the overlap search
MAX_SEARCHED_EDGES = 150


def place_labels(
    piece: Piece, height: float = 1.0, occupied: list | None = None
) -> list[PlacedLabel]:
    """The piece's name and cut count beside its grain line (elsewhere inside the
    piece when there is no room there), and every edge's number just inside the
    middle of the edge (or along it when crowded), none overlapping another, the
    grain line or what ``occupied`` holds (other pieces and their labels)."""
    if len(piece.sew) < 3:
        at = tuple(float(c) for c in piece.sew.mean(axis=0)) if len(piece.sew) else (0.0, 0.0)
        return [PlacedLabel(at, piece.name, height, "name")]
    poly = shapely.Polygon(piece.sew).buffer(0)
    inside = poly.buffer(-0.1 * height)
    occupied = list(occupied or [])
    if np.ptp(piece.grain, axis=0).any():
        occupied.append(shapely.LineString(piece.grain).buffer(0.15 * height))
    labels: list[PlacedLabel] = []
    g0, g1 = piece.grain
    d = g1 - g0
    length = float(np.linalg.norm(d))
    d = d / length if length > 0 else np.array([0.0, 1.0])
    n = np.array([-d[1], d[0]])
    mid = (g0 + g1) / 2
    # name and cut count: beside the grain line's middle, either side, sliding along it
    for text, kind, h in ((piece.name, "name", 1.2 * height), (piece.cut_note, "count", height)):
        w = 0.6 * h * len(text)
        cands = []
        for slide in (0.0, 0.15, -0.15, 0.3, -0.3, 0.45, -0.45):
            for side in (1, -1):
                off = side * (w / 2 + 0.4 * h) if abs(n[0]) > 0.5 else side * 0.9 * h
                cands.append(mid + d * slide * length + n * off)
        cands += _interior_grid(inside if not inside.is_empty else poly, mid, h / 2)
        at = _choose(cands, text, h, occupied, inside)
        labels.append(PlacedLabel(at, text, h, kind))
        occupied.append(_text_box(at, text, h))
    # edge numbers: just inside each edge, at its middle first
    eh = 0.8 * height
    outer = poly.buffer(0.05 * height)
    ccw = _ccw(piece.sew)
    crowded = len(piece.edges) > MAX_SEARCHED_EDGES
    for i, line in enumerate(piece.edges):
        text = f"e{i}"
        cands, outside = [], []
        for t in (0.5,) if crowded else (0.5, 0.35, 0.65, 0.2, 0.8, 0.1, 0.9):
            p, tangent = _at_fraction(line, t)
            norm = np.linalg.norm(tangent)
            if norm == 0:
                cands.append(p)
                continue
            inward = np.array([-tangent[1], tangent[0]]) / norm
            if not ccw:
                inward = -inward
            for depth in (0.9, 1.6, 2.4):
                cands.append(p + inward * depth * eh)
            outside += [p - inward * depth * eh for depth in (0.9, 1.6)]
        if not cands:
            cands = [line[0]]
        if crowded:  # the overlap search is quadratic in the labels: no room to look
            labels.append(PlacedLabel(tuple(float(c) for c in cands[0]), text, eh, "edge"))
            continue
        at = _choose(cands, text, eh, occupied, inside)
        box = _text_box(at, text, eh)
        if outside and (
            box.difference(inside).area > 1e-9
            or any(box.intersection(o).area > 1e-9 for o in occupied)
        ):
            # no room inside: just outside the edge, clear of this and other pieces
            alt = _choose(outside, text, eh, occupied + [outer], None)
            alt_box = _text_box(alt, text, eh)
            if not any(alt_box.intersection(o).area > 1e-9 for o in occupied + [outer]):
                at = alt
        labels.append(PlacedLabel(at, text, eh, "edge"))
        occupied.append(_text_box(at, text, eh))
    return labels


def _at_fraction(line: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    seg = np.hypot(*np.diff(line, axis=0).T)
    total = seg.sum()
    if total == 0 or len(line) < 2:
        return line[0], np.zeros(2)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    k = int(np.clip(np.searchsorted(cum, t * total) - 1, 0, len(seg) - 1))
    u = (t * total - cum[k]) / seg[k] if seg[k] > 0 else 0.0
    return line[k] + u * (line[k + 1] - line[k]), line[k + 1] - line[k]


def overlapping_labels(labels: list[PlacedLabel]) -> list[tuple[int, int]]:
    """Pairs of labels whose text boxes overlap (for tests and reports)."""
    boxes = [_text_box(lab.at, lab.text, lab.height) for lab in labels]
    return [
        (i, j)
        for i in range(len(boxes))
        for j in range(i + 1, len(boxes))
        if boxes[i].intersection(boxes[j]).area > 1e-6
    ]


def shelf_pack(pieces: list[Piece], width: float, gap: float = 1.5) -> list[Piece]:
    """The pieces moved (never turned: the grain stays where it is) into rows no
    wider than ``width`` cm, tallest first, ``gap`` cm apart; pattern order kept
    in the result."""
    boxes = {}
    for p in pieces:
        pts = p.cut if len(p.cut) else p.sew
        boxes[p.name] = (
            (pts.min(axis=0), pts.max(axis=0)) if len(pts) else (np.zeros(2), np.zeros(2))
        )
    order = sorted(pieces, key=lambda p: -(boxes[p.name][1][1] - boxes[p.name][0][1]))
    moved: dict[str, Piece] = {}
    x, top, row_h = 0.0, 0.0, 0.0
    for p in order:
        lo, hi = boxes[p.name]
        w, h = hi - lo
        if x > 0 and x + w > width:
            top -= row_h + gap
            x, row_h = 0.0, 0.0
        moved[p.name] = p.moved(np.array([x, top - h]) - lo)
        x += w + gap
        row_h = max(row_h, h)
    return [moved[p.name] for p in pieces]
