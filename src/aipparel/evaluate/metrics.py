"""The paper's reconstruction metrics, for one (predicted, ground-truth) pair and a data set.

Per pair, after matching panels under a policy (:mod:`aipparel.evaluate.matching`):

- **#Panel Acc**: 1 when the two patterns have the same number of panels.
- **#Edge Acc**: the fraction of *predicted* panels matched to a ground-truth
  panel with the same edge count (0 for a prediction with no panels).
- Only when the panel counts are equal:

  - **Panel L2** (cm): per matched pair with equal edge counts, the mean distance
    between the two panels' 2E+1 centred points (:mod:`aipparel.evaluate.features`);
    the pair mean over those pairs. Matched pairs whose edge counts differ cannot
    be compared point by point: they are left out of Panel L2 and counted
    (``panel_l2_excluded``); they already cost #Edge Acc.
  - **Rot L2**: mean over matched pairs of the L2 distance between the rotation
    quaternions, the smaller over the sign of one.
  - **Transl L2** (cm): mean over matched pairs of the distance between the
    universal translations.
  - **#Stitch Acc**: the fraction of ground-truth stitches reproduced (recall). A
    stitch is reproduced when a predicted stitch's two (panel, edge) sides map,
    through the panel matching and with the same edge index, onto its two sides,
    in either order; ``right_wrong`` is not compared. Also **stitch precision**
    (reproduced / predicted stitches, duplicates counting) and **F1**
    (2 reproduced / (predicted + ground truth)).

  A pair with no matched panel (or no comparable one, for Panel L2) has no L2
  value; a ground truth with no stitches has no #Stitch Acc.
- **edge_in_correct_acc**: only when the panel counts are equal, the share of
  *position* pairs (the i-th panel of each pattern in panel order) with equal
  edge counts, whatever the matching policy: the original's figure, kept so the
  two can be compared.
- **validity**: the prediction passes :func:`aipparel.pattern.validate.validate`
  with no error.

Two protocols. ``project`` (the default) is the above, under a matching policy.
``paper`` computes what the authors' evaluator computes
(:mod:`aipparel.evaluate.paper`: #Edge and #Stitch Acc by name, the L2 figures by
position, a different point set and averaging); its samples have ``match ==
"paper"`` (panels listed in panel-class order, as the authors' training script
lists them: the paper's tables) or ``"paper-file"`` (each file's ``panel_order``,
the evaluator on two files), no stitch precision or F1, and no #Edge Acc for an empty or failed
prediction (the original's -1). Every report names its protocol.

Over a data set (:func:`summarize`), as the paper reports them: #Panel Acc,
#Edge Acc and validity are means over *all* samples, a missing, undecodable or
empty prediction counting 0 (under the paper protocol #Edge Acc is a mean over
the samples where it is defined, as the authors' script takes it); the L2
metrics, edge_in_correct_acc and the stitch metrics are means over the samples
where they are defined, each reported with that count.
**Accuracy** = #Panel Acc x #Edge Acc, the product of the two data-set means
(the paper's "85.2 x 82.7"). Accuracies are fractions in [0, 1]; L2 values cm
(rotation: unitless). The NeuralTailor/SewFormer names are given as aliases
(:data:`ALIASES`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass

from aipparel.evaluate.features import PanelFeatures, pattern_features, point_distance
from aipparel.evaluate.matching import POLICIES, match_panels
from aipparel.evaluate.paper import LISTINGS, paper_figures
from aipparel.pattern.placement import quaternion_distance
from aipparel.pattern.spec import Pattern, Stitch
from aipparel.pattern.validate import pattern_is_valid

#: the NeuralTailor / SewFormer key names -> ours
ALIASES = {
    "panel_shape_l2": "panel_l2",
    "num_panels_accuracy": "panel_acc",
    "num_edges_accuracy": "edge_acc",
    "rotation_l2": "rot_l2",
    "translation_l2": "transl_l2",
}

#: what each policy means, for the report
POLICY_DESCRIPTIONS = {
    "name": "panels matched by name",
    "position": "i-th predicted panel with i-th ground-truth panel in panel order",
    "hungarian": "optimal assignment on shape + placement + edge-count cost (names ignored)",
    "paper": "as the authors' evaluator in their training script: #Edge and #Stitch Acc by "
    "name, Panel/Rot/Transl L2 and edge_in_correct_acc by position, both patterns' panels "
    "listed in GarmentCodeData panel-class order",
    "paper-file": "as the authors' evaluator called on two files: #Edge and #Stitch Acc by "
    "name, Panel/Rot/Transl L2 and edge_in_correct_acc by position in each file's panel_order",
}

#: the paper protocol's two matchings -> how they list panels (aipparel.evaluate.paper)
PAPER_MATCHES = {"paper": "classes", "paper-file": "file"}
assert set(PAPER_MATCHES.values()) == set(LISTINGS)

PROTOCOLS = ("project", "paper")

#: what each protocol is, for the report
PROTOCOL_DESCRIPTIONS = {
    "project": "the project's metrics (2E+1 outline points, pairs with equal edge counts, "
    "stitch recall through the panel matching)",
    "paper": "what the authors' public evaluator computes (AIpparel-Code 8ae652d; "
    "reproduced on its 40 reference cases), comparable with the paper's tables",
}

#: metrics averaged over the samples where they are defined
DEFINED_WHERE = (
    "edge_in_correct_acc",
    "panel_l2",
    "rot_l2",
    "transl_l2",
    "stitch_acc",
    "stitch_precision",
    "stitch_f1",
)

STATUSES = ("ok", "empty", "undecodable", "missing")


@dataclass(frozen=True, slots=True)
class SampleMetrics:
    """The metrics of one sample; ``None`` where a metric is not defined."""

    id: str | None = None
    status: str = "ok"  # ok | empty | undecodable | missing
    reason: str | None = None
    match: str = "name"
    protocol: str = "project"
    panels_pred: int = 0
    panels_gt: int = 0
    panels_matched: int = 0
    panel_count_correct: bool = False
    edge_acc: float | None = 0.0
    edge_in_correct_acc: float | None = None
    panel_l2: float | None = None
    panel_l2_pairs: int = 0
    panel_l2_excluded: int = 0
    rot_l2: float | None = None
    transl_l2: float | None = None
    stitches_gt: int = 0
    stitches_pred: int = 0
    stitches_reproduced: int = 0
    stitch_acc: float | None = None
    stitch_precision: float | None = None
    stitch_f1: float | None = None
    valid: bool = False
    task: str | None = None
    garment_type: str | None = None

    def to_dict(self) -> dict:
        return asdict(self)


def _check_policy(match: str, protocol: str = "project") -> None:
    if protocol not in PROTOCOLS:
        raise ValueError(f"unknown metric protocol {protocol!r} (use {', '.join(PROTOCOLS)})")
    if protocol == "paper":
        if match not in PAPER_MATCHES:
            raise ValueError(
                "the paper protocol has its own matching (match='paper' or 'paper-file')"
            )
    elif match not in POLICIES:
        raise ValueError(f"unknown panel matching {match!r} (use {', '.join(POLICIES)})")


def _position_edge_acc(pred: Pattern, gt: Pattern) -> float | None:
    """Share of position pairs with equal edge counts; None unless the counts agree."""
    a, b = pred.ordered_panel_names(), gt.ordered_panel_names()
    if not a or len(a) != len(b):
        return None
    same = sum(
        len(pred.panels[p].edges) == len(gt.panels[g].edges) for p, g in zip(a, b, strict=True)
    )
    return same / len(a)


def _stitch_key(stitch: Stitch) -> tuple:
    """Order-free identity of a stitch's two sides (``right_wrong`` ignored)."""
    a, b = (stitch.a.panel, stitch.a.edge), (stitch.b.panel, stitch.b.edge)
    return (a, b) if a <= b else (b, a)


def stitch_counts(
    pred: Pattern, gt: Pattern, pairs: Sequence[tuple[str, str]]
) -> tuple[int, int, int]:
    """(reproduced, predicted, ground truth) stitches, predicted sides mapped onto
    ground-truth panels through ``pairs``; ground-truth duplicates count once."""
    to_gt = dict(pairs)
    truth = {_stitch_key(s) for s in gt.stitches}
    mapped = set()
    for s in pred.stitches:
        a, b = to_gt.get(s.a.panel), to_gt.get(s.b.panel)
        if a is not None and b is not None:
            sa, sb = (a, s.a.edge), (b, s.b.edge)
            mapped.add((sa, sb) if sa <= sb else (sb, sa))
    return len(truth & mapped), len(pred.stitches), len(truth)


def _mean(values: list[float]) -> float | None:
    return sum(values) / len(values) if values else None


def compare(
    pred: Pattern,
    gt: Pattern,
    match: str = "name",
    *,
    protocol: str = "project",
    valid: bool | None = None,
    features: tuple[dict[str, PanelFeatures], dict[str, PanelFeatures]] | None = None,
    id: str | None = None,
    task: str | None = None,
    garment_type: str | None = None,
) -> SampleMetrics:
    """All metrics of one pair, under ``protocol`` (``"paper"`` takes ``match="paper"``
    or ``"paper-file"``).

    Neither the prediction's validity nor the panels' features depend on the
    policy: to score a pair under several policies, pass ``valid`` and
    ``features`` (``(pattern_features(pred), pattern_features(gt))``) once
    computed; otherwise they are computed here.
    """
    if protocol == "paper" and match == "name":
        match = "paper"
    _check_policy(match, protocol)
    if valid is None:
        valid = pattern_is_valid(pred)
    if protocol == "paper":
        return _compare_paper(
            pred, gt, valid, match, id=id, task=task, garment_type=garment_type
        )
    n_pred, n_gt = len(pred.panels), len(gt.panels)
    if features is None:
        pf = pattern_features(pred)
        gf = pf if gt is pred else pattern_features(gt)
    else:
        pf, gf = features
    pairs = match_panels(pred, gt, match, pf, gf)
    same_edges = [(p, g) for p, g in pairs if pf[p].n_edges == gf[g].n_edges]
    common = dict(
        id=id,
        status="ok" if n_pred else "empty",
        match=match,
        panels_pred=n_pred,
        panels_gt=n_gt,
        panels_matched=len(pairs),
        panel_count_correct=n_pred == n_gt,
        edge_acc=len(same_edges) / n_pred if n_pred else 0.0,
        edge_in_correct_acc=_position_edge_acc(pred, gt),
        valid=valid,
        task=task,
        garment_type=garment_type,
    )
    if n_pred != n_gt:
        return SampleMetrics(
            **common,
            stitches_gt=len({_stitch_key(s) for s in gt.stitches}),
            stitches_pred=len(pred.stitches),
        )

    shape = [point_distance(pf[p], gf[g]) for p, g in same_edges]
    rot = [quaternion_distance(pf[p].quaternion, gf[g].quaternion) for p, g in pairs]
    transl = [math.dist(pf[p].translation, gf[g].translation) for p, g in pairs]
    tp, n_sp, n_sg = stitch_counts(pred, gt, pairs)
    return SampleMetrics(
        **common,
        panel_l2=_mean(shape),
        panel_l2_pairs=len(shape),
        panel_l2_excluded=len(pairs) - len(shape),
        rot_l2=_mean(rot),
        transl_l2=_mean(transl),
        stitches_gt=n_sg,
        stitches_pred=n_sp,
        stitches_reproduced=tp,
        stitch_acc=tp / n_sg if n_sg else None,
        stitch_precision=tp / n_sp if n_sp else None,
        stitch_f1=2 * tp / (n_sp + n_sg) if n_sp + n_sg else None,
    )


def _compare_paper(
    pred: Pattern, gt: Pattern, valid: bool, match: str, **meta
) -> SampleMetrics:
    f = paper_figures(pred, gt, PAPER_MATCHES[match])
    return SampleMetrics(
        **meta,
        status="ok" if pred.panels else "empty",
        match=match,
        protocol="paper",
        panels_pred=len(pred.panels),
        panels_gt=len(gt.panels),
        panel_count_correct=f.panel_acc == 1.0,
        edge_acc=f.edge_acc,
        edge_in_correct_acc=f.edge_in_correct_acc,
        panel_l2=f.panel_l2,
        rot_l2=f.rot_l2,
        transl_l2=f.transl_l2,
        stitches_gt=len(gt.stitches),
        stitches_pred=len(pred.stitches),
        stitch_acc=f.stitch_acc,
        valid=valid,
    )


def failure(
    gt: Pattern,
    status: str,
    reason: str,
    match: str = "name",
    *,
    protocol: str = "project",
    id: str | None = None,
    task: str | None = None,
    garment_type: str | None = None,
) -> SampleMetrics:
    """The metrics of a sample without a usable prediction (``missing`` or
    ``undecodable``): every accuracy 0, every other metric undefined (under the
    paper protocol #Edge Acc is undefined too, the original's -1)."""
    if protocol == "paper" and match == "name":
        match = "paper"
    _check_policy(match, protocol)
    if status not in ("missing", "undecodable"):
        raise ValueError(f"a failure is 'missing' or 'undecodable', not {status!r}")
    return SampleMetrics(
        id=id,
        status=status,
        reason=reason,
        match=match,
        protocol=protocol,
        edge_acc=None if protocol == "paper" else 0.0,
        panels_gt=len(gt.panels),
        stitches_gt=len({_stitch_key(s) for s in gt.stitches}),
        task=task,
        garment_type=garment_type,
    )


# --------------------------------------------------------------------------- data set


def summarize(samples: Sequence[SampleMetrics]) -> dict:
    """One group's figures: ``metrics`` (with aliases), ``counts`` (the number of
    samples behind each mean) and ``failures`` by status."""
    n = len(samples)
    edge = [s.edge_acc for s in samples if s.edge_acc is not None]
    metrics: dict[str, float | None] = {
        "panel_acc": _mean([float(s.panel_count_correct) for s in samples]),
        "edge_acc": _mean(edge),
    }
    metrics["accuracy"] = (
        metrics["panel_acc"] * metrics["edge_acc"]  # type: ignore[operator]
        if n and metrics["edge_acc"] is not None
        else None
    )
    counts = {"samples": n, "edge_acc": len(edge)}
    for key in DEFINED_WHERE:
        values = [v for s in samples if (v := getattr(s, key)) is not None]
        metrics[key] = _mean(values)
        counts[key] = len(values)
    metrics["validity"] = _mean([float(s.valid) for s in samples])
    for alias, key in ALIASES.items():
        metrics[alias] = metrics[key]
    counts["panel_l2_pairs"] = sum(s.panel_l2_pairs for s in samples)
    counts["panel_l2_excluded_pairs"] = sum(s.panel_l2_excluded for s in samples)
    counts["stitches_gt"] = sum(s.stitches_gt for s in samples)
    counts["stitches_reproduced"] = sum(s.stitches_reproduced for s in samples)
    failures = {k: sum(s.status == k for s in samples) for k in STATUSES if k != "ok"}
    return {"metrics": metrics, "counts": counts, "failures": failures}


def _breakdown(samples: Sequence[SampleMetrics], field: str) -> dict | None:
    """Per-value summaries of ``field`` (samples without it under ``"(none)"``),
    or None when no sample has the field."""
    if all(getattr(s, field) is None for s in samples):
        return None
    groups: dict[str, list[SampleMetrics]] = {}
    for s in samples:
        groups.setdefault(getattr(s, field) or "(none)", []).append(s)
    return {k: summarize(groups[k]) for k in sorted(groups)}


def report(
    samples: Iterable[SampleMetrics],
    match: str,
    *,
    protocol: str = "project",
    extra_predictions: Sequence[str] = (),
    per_sample: bool = True,
) -> dict:
    """The data-set report: the protocol and policy, the overall summary,
    breakdowns by task and garment type (when given), and the per-sample metrics."""
    if protocol == "paper" and match == "name":
        match = "paper"
    _check_policy(match, protocol)
    samples = list(samples)
    mixed = {s.protocol for s in samples} - {protocol}
    if mixed:
        raise ValueError(f"samples scored under {sorted(mixed)} in a {protocol!r} report")
    out: dict = {
        "protocol": protocol,
        "protocol_description": PROTOCOL_DESCRIPTIONS[protocol],
        "match": match,
        "match_description": POLICY_DESCRIPTIONS[match],
        "samples": len(samples),
        **summarize(samples),
        "extra_predictions": len(extra_predictions),
        "aliases": dict(ALIASES),
    }
    for field, key in (("task", "by_task"), ("garment_type", "by_garment_type")):
        groups = _breakdown(samples, field)
        if groups is not None:
            out[key] = groups
    if per_sample:
        out["per_sample"] = [s.to_dict() for s in samples]
    return out


def evaluate_patterns(
    pairs: Iterable[tuple[Pattern, Pattern]],
    match: str = "name",
    *,
    protocol: str = "project",
    **kwargs,
) -> dict:
    """Shortcut: the report of (predicted, ground-truth) pattern pairs."""
    return report(
        [compare(p, g, match, protocol=protocol) for p, g in pairs],
        match,
        protocol=protocol,
        **kwargs,
    )
