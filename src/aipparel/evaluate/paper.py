"""The paper's evaluator: the figures the authors' public code computes for one
(prediction, ground truth) pair, so that our numbers can stand beside the
paper's tables.

Written from a reading of the authors' code (``GCDGarmentTokenizer.evaluate_patterns``
of georgeNakayama/AIpparel-Code, commit 8ae652d) and checked figure by figure
against its output on 40 constructed cases (``tests/test_paper_protocol.py``).
It differs from the project's own protocol (:mod:`aipparel.evaluate.metrics`) in
ways that matter:

- **Panels are listed** one of two ways (``listing``):

  - ``"classes"`` (the default): in the order of the 75 GarmentCodeData panel
    classes, unknown names last. This is what the authors' *training script*
    hands its evaluator, and so what the paper's tables measure: the dataset
    reads each ground truth with its panel classifier
    (``NNSewingPattern(spec, panel_classifier=...)``, whose ``panel_order()``
    ignores the file's list and sorts by class), and the decoder builds each
    prediction's list in token order, which the tokenizer writes in class
    order. The file's ``panel_order`` plays no part.
  - ``"file"``: the file's ``panel_order`` (only the names it lists; a name it
    lists twice counts twice), or, without one, GarmentCode's order by
    placement (:func:`~aipparel.pattern.placement.garmentcode_panel_order`):
    the evaluator called on two specification files, as the 40 reference cases
    were made. A listed name with no panel is skipped here (the original raises).

  Our decoder restores GarmentCode's placement order into ``panel_order``, and
  two panels a few centimetres apart swap places in it; under ``"file"`` that
  alone costs a prediction its Panel L2, which the authors' own pipeline never
  saw.
- **#Panel Acc**: 1 when both lists have the same length; 0 for an empty prediction.
- **#Edge Acc** matches panels **by name**: the share of listed predicted panels
  whose name is listed in the ground truth with the same edge count. Not defined
  for an empty prediction.
- Everything else only when the panel counts are equal, and it matches panels
  **by position** in the two lists, so (under ``"file"``) a prediction listing
  the right panels in another order is scored against the wrong panels:

  - **edge_in_correct_acc**: the share of position pairs with equal edge counts;
  - **Panel L2** (cm): per pair, each panel as ``2E + 1`` points -- vertex 0, then
    per edge its *bend point* and its end vertex, chained from the edge vectors
    -- the shorter panel padded with zero edges, both centred on their own mean,
    the mean point distance. The bend point is the edge's start vertex for a
    straight edge, 2/3 of the way to the control for a quadratic, the first
    control for a cubic (the second is never looked at), and for an arc the
    point at edge-relative ``(0.5, y / |chord|)`` with ``y = r +- sqrt(r^2 -
    (|chord|/2)^2)``; an arc whose radius is below half its chord gives NaN,
    and the sample has no Panel L2;
  - **Rot L2**: the distance between the rotations' quaternions (Euler angles read
    as ``Rz @ Ry @ Rx``), the smaller over the sign;
  - **Transl L2** (cm): the distance between the universal translations (the
    highest of the 2D box's top, bottom, right and left side mid-points in 3D;
    ties to the first);
  - the three above are per-panel sums divided by the number of predicted panels;
  - **#Stitch Acc** matches stitches **by name and edge index**: the share of
    ground-truth stitches whose first side is, in the prediction, stitched to
    their second side (a later predicted stitch of the same edge replaces an
    earlier one); ``right_wrong`` is ignored.

Over a split, as the authors' training script aggregates: #Panel Acc is the
mean over all samples, every other figure the mean over the samples where it is
defined.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aipparel.pattern.placement import euler_to_quaternion, garmentcode_panel_order
from aipparel.pattern.spec import Circle, Cubic, Panel, Pattern, Quadratic
from aipparel.tokenizer.commands import canonical_order

#: the figures, in the order the authors' evaluator returns them
FIGURES = (
    "panel_acc",
    "edge_acc",
    "edge_in_correct_acc",
    "panel_l2",
    "transl_l2",
    "rot_l2",
    "stitch_acc",
)


@dataclass(frozen=True, slots=True)
class PaperFigures:
    """One sample's figures; ``None`` where the authors' evaluator writes -1."""

    panel_acc: float
    edge_acc: float | None = None
    edge_in_correct_acc: float | None = None
    panel_l2: float | None = None
    transl_l2: float | None = None
    rot_l2: float | None = None
    stitch_acc: float | None = None


#: how a pattern's panels are listed for the by-position figures (module notes)
LISTINGS = {
    "classes": "GarmentCodeData panel-class order, as the authors' training script "
    "lists ground truths and predictions (the paper's tables)",
    "file": "each file's panel_order, as the evaluator called on two specification files",
}


def listed_panels(pattern: Pattern, listing: str = "classes") -> list[str]:
    """The panel names the evaluator walks through, in its order (see the module notes)."""
    if listing not in LISTINGS:
        raise ValueError(f"unknown panel listing {listing!r} (use {', '.join(LISTINGS)})")
    if listing == "classes":
        return canonical_order(pattern.panels)
    if pattern.panel_order is None:
        return garmentcode_panel_order(pattern.panels)
    return [name for name in pattern.panel_order if name in pattern.panels]


# --------------------------------------------------------------------------- per panel


def _bend(start: np.ndarray, end: np.ndarray, curvature) -> tuple[float, float]:
    """The edge-relative (u, v) of the one point that stands for an edge's bend."""
    if curvature is None:
        return 0.0, 0.0
    if isinstance(curvature, Quadratic):
        u, v = curvature.control
        return 2.0 / 3.0 * float(u), 2.0 / 3.0 * float(v)
    if isinstance(curvature, Cubic):
        u, v = curvature.control1
        return float(u), float(v)
    assert isinstance(curvature, Circle)
    chord = float(np.linalg.norm(end - start))
    radius = float(curvature.radius)
    under = radius**2 - (chord / 2) ** 2
    if under < 0 or chord == 0:
        return 0.5, math.nan
    rise = math.sqrt(under)
    y = radius + (rise if curvature.large_arc else -rise)
    if curvature.right:
        y = -y
    return 0.5, y / chord


def _edge_rows(panel: Panel) -> np.ndarray:
    """(E, 4): per edge its vector (end - start) and its bend's (u, v)."""
    vertices = np.asarray(panel.vertices, dtype=float)
    rows = []
    for edge in panel.edges:
        start, end = vertices[edge.start], vertices[edge.end]
        rows.append([*(end - start), *_bend(start, end, edge.curvature)])
    return np.asarray(rows, dtype=float).reshape(-1, 4)


def _chained_points(rows: np.ndarray) -> np.ndarray:
    """(2E+1, 2) points from vertex 0 at the origin, centred on their mean."""
    points = [np.zeros(2)]
    for dx, dy, u, v in rows:
        prev = points[-1]
        vec = np.array([dx, dy])
        points.append(prev + u * vec + v * np.array([-dy, dx]))
        points.append(prev + vec)
    pts = np.stack(points)
    return pts - pts.mean(axis=0)


def _padded_distance(a: np.ndarray, b: np.ndarray) -> float:
    n = max(len(a), len(b))
    a = np.vstack([a, np.zeros((n - len(a), 4))])
    b = np.vstack([b, np.zeros((n - len(b), 4))])
    return float(np.linalg.norm(_chained_points(a) - _chained_points(b), axis=1).mean())


def _simulator_matrix(euler) -> np.ndarray:
    """``Rz @ Ry @ Rx`` of degrees, multiplied in that order as the original does.

    Not :func:`aipparel.pattern.placement.rotation_matrix` (the same rotation in
    closed form, different last bits on 186 of the 15,391 reference panels): the
    universal translation below takes the *exact* first maximum of four heights,
    and an exact tie must break as the original's does."""
    x, y, z = (float(np.deg2rad(float(a))) for a in euler)
    rx = np.array([[1, 0, 0], [0, math.cos(x), -math.sin(x)], [0, math.sin(x), math.cos(x)]])
    ry = np.array([[math.cos(y), 0, math.sin(y)], [0, 1, 0], [-math.sin(y), 0, math.cos(y)]])
    rz = np.array([[math.cos(z), -math.sin(z), 0], [math.sin(z), math.cos(z), 0], [0, 0, 1]])
    return (rz @ ry) @ rx


def _universal_translation(panel: Panel) -> np.ndarray:
    v = np.asarray(panel.vertices, dtype=float)
    (x0, y0), (x1, y1) = v.min(axis=0), v.max(axis=0)
    xm, ym = (x0 + x1) / 2, (y0 + y1) / 2
    mids = [(xm, y1), (xm, y0), (x1, ym), (x0, ym)]  # top, bottom, right, left
    rot = _simulator_matrix(panel.rotation)
    t = np.asarray(panel.translation, dtype=float)
    placed = np.stack([rot @ np.array([mx, my, 0.0]) + t for mx, my in mids])
    return placed[int(placed[:, 1].argmax())]


# --------------------------------------------------------------------------- per sample


def _stitch_acc(pred: Pattern, gt: Pattern) -> float:
    partner: dict[tuple[str, int], tuple[str, int]] = {}
    for s in pred.stitches:
        a, b = (s.a.panel, s.a.edge), (s.b.panel, s.b.edge)
        partner[a] = b
        partner[b] = a
    hits = sum(partner.get((s.a.panel, s.a.edge)) == (s.b.panel, s.b.edge) for s in gt.stitches)
    return hits / max(len(gt.stitches), 1)


def paper_figures(pred: Pattern, gt: Pattern, listing: str = "classes") -> PaperFigures:
    """The seven figures of one pair, as the authors' evaluator computes them,
    both patterns' panels listed by ``listing`` (see :data:`LISTINGS`)."""
    pred_names, gt_names = listed_panels(pred, listing), listed_panels(gt, listing)
    if not pred.panels or not pred_names:
        return PaperFigures(panel_acc=0.0)
    same_count = len(pred_names) == len(gt_names)
    gt_listed = set(gt_names)
    edge_hits = sum(
        bool(pred.panels[n].edges)
        and n in gt_listed
        and len(pred.panels[n].edges) == len(gt.panels[n].edges)
        for n in pred_names
    )
    edge_acc = edge_hits / len(pred_names)
    if not same_count:
        return PaperFigures(panel_acc=0.0, edge_acc=edge_acc)

    shape = transl = rot = 0.0
    in_correct = 0
    for p_name, g_name in zip(pred_names, gt_names, strict=True):
        p, g = pred.panels[p_name], gt.panels[g_name]
        in_correct += len(p.edges) == len(g.edges)
        shape += _padded_distance(_edge_rows(p), _edge_rows(g)) if p.edges else math.nan
        transl += float(np.linalg.norm(_universal_translation(p) - _universal_translation(g)))
        qp, qg = euler_to_quaternion(p.rotation), euler_to_quaternion(g.rotation)
        rot += min(float(np.linalg.norm(qp - qg)), float(np.linalg.norm(qp + qg)))
    n = len(pred_names)
    return PaperFigures(
        panel_acc=1.0,
        edge_acc=edge_acc,
        edge_in_correct_acc=in_correct / n,
        panel_l2=None if math.isnan(shape) else shape / n,
        transl_l2=transl / n,
        rot_l2=rot / n,
        stitch_acc=_stitch_acc(pred, gt),
    )
