"""What the metrics compare of each panel: its 2E+1 outline points and its placement.

A panel of E edges becomes 2E+1 panel-local 2D points (cm): the start vertex of
edge 0, then for each edge its *curvature point* and its end vertex. The
curvature point is

- a straight edge: its midpoint;
- a quadratic Bezier: its control point (absolute coordinates);
- a cubic Bezier: the curve's point at t = 0.5 (one point, so every edge gives
  two points and panels of equal edge count compare point by point);
- a circular arc: its apex, the arc's point farthest from its chord.

The points are centred on their mean, so Panel L2 measures shape only: where the
panel's frame puts vertex 0 does not matter, and where the panel sits in 3D is
Rot L2's and Transl L2's business.

Placement is the rotation as a unit quaternion (x, y, z, w), w >= 0, and the
universal translation (the 3D position of the panel's highest bounding-box side
mid-point), both from :mod:`aipparel.pattern.placement`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aipparel.pattern.geometry import arc_apex, bezier_controls, edge_point
from aipparel.pattern.placement import euler_to_quaternion, panel_universal_translation
from aipparel.pattern.spec import Circle, Curvature, Panel, Pattern, Quadratic

#: points per outline in the Hungarian matching's shape samples
SHAPE_SAMPLES = 32


@dataclass(frozen=True, slots=True, eq=False)
class PanelFeatures:
    name: str
    n_edges: int
    points: np.ndarray  # (2E+1, 2) centred on their mean, cm
    quaternion: np.ndarray  # (4,) x, y, z, w with w >= 0
    translation: np.ndarray  # (3,) universal translation, cm
    outline: np.ndarray  # (2E+1, 2) the same points before centring


def curvature_point(start, end, curvature: Curvature | None) -> np.ndarray:
    """The one point that stands for the edge's bend (see the module docstring)."""
    s, e = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
    if curvature is None:
        return (s + e) / 2
    if isinstance(curvature, Quadratic):
        return bezier_controls(s, e, curvature)[1]
    if isinstance(curvature, Circle):
        if np.array_equal(s, e):  # an arc between coincident points has no apex
            return s
        return arc_apex(s, e, curvature.radius, curvature.large_arc, curvature.right)
    return edge_point(s, e, curvature, 0.5)


def panel_points(panel: Panel) -> np.ndarray:
    """The panel's 2E+1 points (not centred): start vertex, then (curvature point,
    end vertex) per edge, following the edges as listed."""
    edges = panel.edges
    if not edges:
        first = panel.vertices[0] if panel.vertices else (0.0, 0.0)
        return np.asarray([first], dtype=float)
    v = np.asarray(panel.vertices, dtype=float)
    starts = v[[e.start for e in edges]]  # (E, 2)
    ends = v[[e.end for e in edges]]  # (E, 2)
    bends = (starts + ends) / 2  # straight edges; curved ones replaced below
    for i, edge in enumerate(edges):
        if edge.curvature is not None:
            bends[i] = curvature_point(starts[i], ends[i], edge.curvature)
    points = np.empty((2 * len(edges) + 1, 2))
    points[0] = starts[0]
    points[1::2] = bends
    points[2::2] = ends
    return points


def pattern_features(pattern: Pattern) -> dict[str, PanelFeatures]:
    """Features of every panel, by name, in the pattern's panel order."""
    names = pattern.ordered_panel_names()
    if not names:
        return {}
    panels = [pattern.panels[n] for n in names]
    quaternions = euler_to_quaternion(np.array([p.rotation for p in panels], dtype=float))
    out = {}
    for name, panel, q in zip(names, panels, quaternions, strict=True):
        outline = panel_points(panel)
        translation = (
            panel_universal_translation(panel)
            if panel.vertices
            else np.asarray(panel.translation, dtype=float)
        )
        out[name] = PanelFeatures(
            name,
            len(panel.edges),
            outline - outline.mean(axis=0),
            q,
            translation,
            outline,
        )
    return out


def point_distance(a: PanelFeatures, b: PanelFeatures) -> float:
    """Panel L2 of one pair: mean distance between corresponding centred points.
    Only defined for panels with the same edge count."""
    if a.n_edges != b.n_edges:
        raise ValueError(f"edge counts differ: {a.n_edges} != {b.n_edges}")
    d = a.points - b.points
    return float(np.mean(np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2)))


def shape_samples(outlines: list[np.ndarray], k: int = SHAPE_SAMPLES) -> np.ndarray:
    """(len(outlines), k, 2): for each outline, ``k`` points evenly spaced by arc
    length along the closed polyline through its 2E+1 points (from point 0),
    centred on their mean. A shape descriptor that does not depend on the edge
    count. All outlines are resampled in one interpolation: their arc lengths are
    laid end to end, one unit apart, so no sample falls between two outlines."""
    if not outlines:
        return np.zeros((0, k, 2))
    pts = np.concatenate(outlines)  # (N, 2)
    sizes = np.array([len(o) for o in outlines])
    step = np.sqrt(np.sum(np.diff(pts, axis=0) ** 2, axis=1))
    starts = np.cumsum(sizes)[:-1]  # index of each outline's first point
    step[starts - 1] = 0.0  # no length from one outline's end to the next's start
    cum = np.concatenate([[0.0], np.cumsum(step)])
    first = np.concatenate([[0], starts])
    last = first + sizes - 1
    offset = np.arange(len(outlines), dtype=float)  # one unit between outlines
    cum += np.repeat(offset, sizes)
    total = cum[last] - cum[first]  # (M,) each outline's length
    s = cum[first][:, None] + total[:, None] * (np.arange(k) / k)[None]  # (M, k)
    out = np.stack([np.interp(s, cum, pts[:, 0]), np.interp(s, cum, pts[:, 1])], axis=-1)
    return out - out.mean(axis=1, keepdims=True)
