"""Which predicted panel is compared with which ground-truth panel.

Three policies, each returning (predicted name, ground-truth name) pairs, at
most one pair per panel on either side, in the ground truth's panel order:

- ``name`` (default): panels with the same name. Sound whenever the model
  writes GarmentCode's panel names, as AIpparel does.
- ``position``: the i-th predicted panel with the i-th ground-truth panel, both in
  their pattern's panel order (``panel_order``, then any unlisted panels by
  placement). It is only as good as the order the model writes panels in. The
  original code used it for Panel/Rot/Transl L2 only, and names for #Edge and
  #Stitch Acc; :mod:`aipparel.evaluate.paper` reproduces that mix.
- ``hungarian``: the assignment of least total cost
  (:func:`scipy.optimize.linear_sum_assignment`), for predictions whose names are
  wrong or missing. The cost of pairing two panels, in cm, is

      shape + placement + EDGE_COUNT_COST * |E_pred - E_gt|

  ``shape``: mean distance between the two outlines sampled at 32 points evenly
  spaced by arc length along the polyline through the panel's 2E+1 points
  (from vertex 0, centred); ``placement``: distance between the universal
  translations. Names play no part. When the counts differ the extra panels are
  left unmatched.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from aipparel.evaluate.features import PanelFeatures, pattern_features, shape_samples
from aipparel.pattern.spec import Pattern

POLICIES = ("name", "position", "hungarian")

#: cost (cm) of each edge of difference between two panels in the Hungarian matching
EDGE_COUNT_COST = 10.0

Pairs = list[tuple[str, str]]


def match_by_name(pred: Pattern, gt: Pattern) -> Pairs:
    return [(n, n) for n in gt.ordered_panel_names() if n in pred.panels]


def match_by_position(pred: Pattern, gt: Pattern) -> Pairs:
    return list(zip(pred.ordered_panel_names(), gt.ordered_panel_names(), strict=False))


def hungarian_cost(pred: list[PanelFeatures], gt: list[PanelFeatures]) -> np.ndarray:
    """(len(pred), len(gt)) matrix of pairing costs in cm (see the module docstring)."""
    ps = shape_samples([f.outline for f in pred])  # (P, K, 2)
    gs = shape_samples([f.outline for f in gt])  # (G, K, 2)
    d = ps[:, None] - gs[None]  # (P, G, K, 2)
    shape = np.mean(np.sqrt(np.sum(d * d, axis=-1)), axis=-1)  # (P, G)
    pt = np.stack([f.translation for f in pred])  # (P, 3)
    gt_t = np.stack([f.translation for f in gt])  # (G, 3)
    placement = np.sqrt(np.sum((pt[:, None] - gt_t[None]) ** 2, axis=-1))
    edges = np.abs(
        np.array([f.n_edges for f in pred])[:, None] - np.array([f.n_edges for f in gt])[None]
    )
    return shape + placement + EDGE_COUNT_COST * edges


def match_hungarian(pred: dict[str, PanelFeatures], gt: dict[str, PanelFeatures]) -> Pairs:
    if not pred or not gt:
        return []
    p, g = list(pred.values()), list(gt.values())
    rows, cols = linear_sum_assignment(hungarian_cost(p, g))
    pairs = sorted(zip(cols.tolist(), rows.tolist(), strict=True))  # ground-truth order
    return [(p[r].name, g[c].name) for c, r in pairs]


def match_panels(
    pred: Pattern,
    gt: Pattern,
    policy: str = "name",
    pred_features: dict[str, PanelFeatures] | None = None,
    gt_features: dict[str, PanelFeatures] | None = None,
) -> Pairs:
    """(predicted name, ground-truth name) pairs under ``policy``. The Hungarian
    policy needs the panels' features (computed here when not given)."""
    if policy == "name":
        return match_by_name(pred, gt)
    if policy == "position":
        return match_by_position(pred, gt)
    if policy == "hungarian":
        return match_hungarian(
            pred_features if pred_features is not None else pattern_features(pred),
            gt_features if gt_features is not None else pattern_features(gt),
        )
    raise ValueError(f"unknown panel matching {policy!r} (use {', '.join(POLICIES)})")
