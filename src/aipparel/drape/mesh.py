"""A sewing pattern as one triangle mesh, ready to be sewn: panels meshed, placed
around the body, and the vertices of every stitch paired.

- **Meshing.** Every edge of a panel is cut into segments of about
  ``resolution`` cm along its length (a curve by its arc length). The two edges
  of a stitch get the same number of segments, the longer edge's count, so their
  vertices pair one to one along both lengths. Inside, a triangular lattice of the
  same spacing, kept 0.6 spacings clear of the outline, fills the panel; the
  Delaunay triangulation of outline and lattice (scipy) keeps the triangles whose
  centroid lies inside the outline (shapely), which also leaves darts and other
  notches open.
- **Placement.** Each panel's vertices go where the pattern puts the panel:
  ``R = Rz @ Ry @ Rx`` of its rotation (degrees) about the local origin, then its
  translation, in cm (:func:`aipparel.pattern.placement.to_world`), as
  GarmentCode's simulator places its box mesh.
- **Pairing.** A stitch joins edge ``a`` to edge ``b`` running the other way
  (the two panels face outward, so a shared seam runs against itself), unless
  it is marked ``right_wrong``, when both run the same way. On GarmentCode's four
  examples this rule puts the paired ends nearer in 3D for 106 of 110 stitches;
  the other 4 are equally near either way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import shapely
from scipy.spatial import Delaunay

from aipparel.pattern.geometry import edge_polyline
from aipparel.pattern.placement import to_world
from aipparel.pattern.spec import Pattern

#: outline sampling tolerance (cm) before the edges are cut by arc length
CURVE_TOLERANCE = 0.01
#: lattice points stay this many spacings inside the outline
LATTICE_CLEARANCE = 0.6
#: triangles smaller than this many squared spacings are dropped (flat ones)
MIN_AREA = 1e-4


class MeshError(ValueError):
    """A pattern that cannot be meshed (a panel with no area, say)."""


@dataclass(frozen=True)
class GarmentMesh:
    """The garment as one mesh, before simulation.

    ``vertices`` (V, 3) cm, placed; ``rest`` (V, 2) cm, each vertex in its panel's
    plane; ``faces`` (F, 3); ``panel_of_vertex`` (V,) and ``panel_of_face`` (F,)
    index ``panels``; ``pairs`` (P, 2) vertex pairs to be sewn together, with
    ``stitch_of_pair`` (P,) the stitch each belongs to. ``labels``: each panel's
    label in the pattern (GarmentCode's ``body``, ``arm``, ``leg``), or None.
    ``waistline``: the vertices of free (unstitched) edges labelled
    ``lower_interface`` of panels sewn to others: the top of a skirt, trousers or
    waistband that nothing above holds, which the simulation holds at the waist's
    height as GarmentCode's simulator does. ``waist_length`` (cm): those edges'
    length in all.
    """

    vertices: np.ndarray
    rest: np.ndarray
    faces: np.ndarray
    panels: tuple[str, ...]
    panel_of_vertex: np.ndarray
    panel_of_face: np.ndarray
    pairs: np.ndarray
    stitch_of_pair: np.ndarray
    resolution: float
    labels: tuple[str | None, ...] = ()
    waistline: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    waist_length: float = 0.0

    def edges(self) -> np.ndarray:
        """(E, 2) unique mesh edges, lower index first."""
        f = self.faces
        e = np.vstack([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
        return np.unique(np.sort(e, axis=1), axis=0)


def _by_arc_length(polyline: np.ndarray, segments: int) -> np.ndarray:
    """``segments + 1`` points evenly spaced along the polyline's length."""
    step = np.linalg.norm(np.diff(polyline, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(step)])
    t = np.linspace(0.0, s[-1], segments + 1)
    return np.stack([np.interp(t, s, polyline[:, 0]), np.interp(t, s, polyline[:, 1])], axis=1)


def _polyline_length(polyline: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(polyline, axis=0), axis=1).sum())


def segment_counts(pattern: Pattern, resolution: float) -> dict[str, list[int]]:
    """{panel: segments per edge}: length / resolution rounded up, the longer
    edge's count on both edges of a stitch."""
    lengths = {
        name: [_polyline_length(edge_polyline(p, i, CURVE_TOLERANCE)) for i in range(len(p.edges))]
        for name, p in pattern.panels.items()
    }
    counts = {
        name: [max(1, math.ceil(length / resolution)) for length in ls]
        for name, ls in lengths.items()
    }
    for st in pattern.stitches:
        n = max(counts[st.a.panel][st.a.edge], counts[st.b.panel][st.b.edge])
        counts[st.a.panel][st.a.edge] = n
        counts[st.b.panel][st.b.edge] = n
    return counts


def mesh_panel(panel, counts: list[int], resolution: float):
    """(points (V, 2), faces (F, 3), vertex ids of each edge from start to end)
    of one panel, faces wound as its outline."""
    outline, edge_ids = [], []
    for i, n in enumerate(counts):
        pts = _by_arc_length(edge_polyline(panel, i, CURVE_TOLERANCE), n)
        edge_ids.append(list(range(len(outline), len(outline) + n)))
        outline.extend(pts[:-1])
    for i, ids in enumerate(edge_ids):  # every edge ends where the next one starts
        ids.append(edge_ids[(i + 1) % len(edge_ids)][0])
    boundary = np.asarray(outline, dtype=float)
    shape = shapely.Polygon(boundary)
    if not shape.is_valid:
        shape = shape.buffer(0)
    if shape.is_empty or shape.area <= 0:
        raise MeshError("has no area to mesh")
    inner = shape.buffer(-LATTICE_CLEARANCE * resolution)
    x0, y0, x1, y1 = shape.bounds
    dy = resolution * math.sqrt(3) / 2
    rows = []
    for k, y in enumerate(np.arange(y0, y1 + dy, dy)):
        xs = np.arange(x0 + (resolution / 2 if k % 2 else 0.0), x1 + resolution, resolution)
        rows.append(np.stack([xs, np.full_like(xs, y)], axis=1))
    lattice = np.vstack(rows)
    if inner.is_empty:
        lattice = lattice[:0]
    else:
        lattice = lattice[shapely.contains_xy(inner, lattice[:, 0], lattice[:, 1])]
    points = np.vstack([boundary, lattice])
    tri = Delaunay(points).simplices
    centre = points[tri].mean(axis=1)
    tri = tri[shapely.contains_xy(shape, centre[:, 0], centre[:, 1])]
    # no flat triangles: three outline points in a row give one of no area, whose
    # rest shape the cloth model cannot invert (it locks or tears the cloth there)
    a, b, c = points[tri[:, 0]], points[tri[:, 1]], points[tri[:, 2]]
    area = 0.5 * np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    tri = tri[area > MIN_AREA * resolution**2]
    if not len(tri):
        raise MeshError("has no area to mesh")
    # wind every face as the outline is wound: GarmentCode winds each outline so
    # that its normal points away from the body, so faces do too
    x, y = boundary[:, 0], boundary[:, 1]
    ccw = float(x @ np.roll(y, -1) - np.roll(x, -1) @ y) >= 0
    a, b, c = points[tri[:, 0]], points[tri[:, 1]], points[tri[:, 2]]
    cross = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
    flip = (cross < 0) if ccw else (cross > 0)
    tri[flip] = tri[flip][:, ::-1]
    return points, tri.astype(np.int64), edge_ids


def mesh_garment(pattern: Pattern, resolution: float = 3.0) -> GarmentMesh:
    """Mesh, place and pair ``pattern`` (see the module docstring)."""
    if not resolution > 0:
        raise MeshError(f"resolution must be positive, got {resolution}")
    if not pattern.panels:
        raise MeshError("the pattern has no panels to drape")
    counts = segment_counts(pattern, resolution)
    names = tuple(pattern.ordered_panel_names())
    verts, rest, faces, pv, pf, ids, waist = [], [], [], [], [], {}, set()
    waist_length = 0.0
    sewn = {(side.panel, side.edge) for st in pattern.stitches for side in (st.a, st.b)}
    joined = {panel for panel, _ in sewn}  # a panel sewn to nothing is not held up
    offset = 0
    for k, name in enumerate(names):
        panel = pattern.panels[name]
        try:
            points, tri, edge_ids = mesh_panel(panel, counts[name], resolution)
        except MeshError as err:
            raise MeshError(f"panel {name!r}: {err}") from None
        verts.append(to_world(panel, points))
        rest.append(points)
        faces.append(tri + offset)
        pv.append(np.full(len(points), k))
        pf.append(np.full(len(tri), k))
        ids[name] = [[offset + i for i in e] for e in edge_ids]
        for i, (e, ids_e) in enumerate(zip(panel.edges, ids[name], strict=True)):
            if e.label == "lower_interface" and (name, i) not in sewn and name in joined:
                waist.update(ids_e)
                waist_length += _polyline_length(edge_polyline(panel, i, CURVE_TOLERANCE))
        offset += len(points)
    pairs, owner = [], []
    for s, st in enumerate(pattern.stitches):
        a = ids[st.a.panel][st.a.edge]
        b = ids[st.b.panel][st.b.edge]
        if not st.right_wrong:
            b = b[::-1]
        for i, j in zip(a, b, strict=True):
            if i != j:
                pairs.append((i, j))
                owner.append(s)
    return GarmentMesh(
        vertices=np.vstack(verts),
        rest=np.vstack(rest),
        faces=np.vstack(faces),
        panels=names,
        panel_of_vertex=np.concatenate(pv),
        panel_of_face=np.concatenate(pf),
        pairs=np.asarray(pairs, dtype=np.int64).reshape(-1, 2),
        stitch_of_pair=np.asarray(owner, dtype=np.int64),
        resolution=float(resolution),
        labels=tuple(pattern.panels[name].label for name in names),
        waistline=np.asarray(sorted(waist), dtype=np.int64),
        waist_length=float(waist_length),
    )
