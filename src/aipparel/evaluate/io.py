"""Reading predictions and ground truth, running the metrics over them, writing reports.

A *source* is either

- a folder of specification files (``*.json``, searched recursively, so the
  GarmentCodeData layout ``<id>/<id>_specification.json`` works), each sample's
  id being its file stem less a ``_specification`` suffix; or
- a JSON Lines file (gzip-compressed or not), one object per line with an ``id``,
  the specification under ``specification`` (or ``pattern``: a whole
  specification, a pattern body ``{"panels": ...}``, or either as JSON text), and
  optional ``task`` and ``garment_type``. Without ``garment_type``, a line with
  GarmentCode's sampled ``design`` gets the ``upper`` and ``bottom`` garment
  values of ``design.meta`` joined by ``+`` (``FittedShirt+Skirt2``, ``Pants``).

Faults of the input itself (a missing file, a JSON Lines line that is not a JSON
object, a missing or repeated id, an unreadable ground truth) raise one
:class:`SpecError` naming the file and the line. A *prediction* that cannot be
read as a pattern is not a fault of the input: it is a sample scored as a
failure, with the reason recorded.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

from aipparel.evaluate.metrics import PAPER_MATCHES, compare, failure, report
from aipparel.pattern.collection import read_jsonl_records, read_records
from aipparel.pattern.errors import SpecError
from aipparel.pattern.spec import Pattern, load_pattern
from aipparel.pattern.validate import pattern_is_valid


@dataclass(frozen=True, slots=True)
class Record:
    """One sample of a source: its pattern, or why there is none."""

    id: str
    pattern: Pattern | None
    error: str | None = None
    task: str | None = None
    garment_type: str | None = None


def _garment_type(record: dict) -> str | None:
    given = record.get("garment_type")
    if given is not None:
        return str(given)
    meta = record.get("design", {})
    meta = meta.get("meta") if isinstance(meta, dict) else None
    if not isinstance(meta, dict):
        return None
    parts = []
    for key in ("upper", "bottom"):
        entry = meta.get(key)
        value = entry.get("v") if isinstance(entry, dict) else None
        if value:
            parts.append(str(value))
    return "+".join(parts) or None


def read_source(path: str | os.PathLike, *, strict: bool) -> dict[str, Record]:
    """Records by id from a folder of specification files or a JSON Lines file.

    ``strict`` (ground truth): a pattern that cannot be loaded is a fault of the
    input; otherwise (predictions) it is recorded as the sample's error.
    """
    path = Path(path)
    src = str(path)
    if not path.exists():
        raise SpecError(
            "", "not found (expected a folder of specification files or a JSON Lines file)", src
        )
    if not path.is_dir() and path.suffix.lower() == ".json":
        raise SpecError(
            "", "is one specification file; give a folder of them or a JSON Lines file", src
        )
    rows = read_records([path], tolerant=not strict) if path.is_dir() else read_jsonl_records(path)
    out: dict[str, Record] = {}
    for row in rows:
        where = f"line {row.line}" if row.line is not None else ""
        if row.line is not None:
            rid = row.fields.get("id")
            if not isinstance(rid, (str, int)) or isinstance(rid, bool) or rid == "":
                raise SpecError(f"{where}.id", "missing (each line needs a string id)", src)
        rid = str(row.id)
        if rid in out:
            raise SpecError(
                f"{where}.id" if where else "",
                f"id {rid!r} repeats an earlier {'line' if where else 'file'}",
                src if where else row.source,
            )
        task = row.fields.get("task")
        meta = dict(
            task=None if task is None else str(task), garment_type=_garment_type(row.fields)
        )
        try:
            if row.error is not None:
                raise row.error
            pattern = load_pattern(row.spec)
        except SpecError as err:
            if strict:
                if not where:
                    raise err.with_source(row.source) from None
                path_ = f"{where} (id {rid})" + (f": {err.path}" if err.path else "")
                raise SpecError(path_, err.message, src) from None
            out[rid] = Record(rid, None, str(err), **meta)
            continue
        out[rid] = Record(rid, pattern, None, **meta)
    return out


def evaluate_sources(
    pred: str | os.PathLike,
    gt: str | os.PathLike,
    match: str = "name",
    progress=None,
    *,
    protocol: str = "project",
) -> dict:
    """The report of predictions against ground truth (see :func:`read_source`).

    ``progress`` (optional) gets ``start(total)`` and one ``advance()`` per sample.
    ``protocol``: ``"project"`` (under ``match``) or ``"paper"`` (the authors'
    evaluator, :mod:`aipparel.evaluate.paper`; ``match`` is then ``"paper"``, panels
    listed by class as the paper's tables, or ``"paper-file"``, by each file's order).
    Every ground-truth id is a sample; one without a prediction is scored as a
    ``missing`` failure, an unreadable prediction as ``undecodable``. Predictions
    with ids not in the ground truth are counted (``extra_predictions``).
    """
    if protocol == "paper" and match not in PAPER_MATCHES:
        match = "paper"
    truth = read_source(gt, strict=True)
    if not truth:
        raise SpecError("", "no ground-truth patterns", str(gt))
    preds = read_source(pred, strict=False)
    samples = []
    if progress is not None:
        progress.start(len(truth))
    for rid, g in truth.items():
        if progress is not None:
            progress.advance()
        p = preds.get(rid)
        meta = dict(
            id=rid,
            task=g.task or (p.task if p else None),
            garment_type=g.garment_type or (p.garment_type if p else None),
        )
        if p is None:
            samples.append(
                failure(
                    g.pattern,
                    "missing",
                    "no prediction with this id",
                    match,
                    protocol=protocol,
                    **meta,
                )
            )
        elif p.pattern is None:
            samples.append(
                failure(g.pattern, "undecodable", p.error or "", match, protocol=protocol, **meta)
            )
        else:
            valid = pattern_is_valid(p.pattern)
            samples.append(
                compare(p.pattern, g.pattern, match, protocol=protocol, valid=valid, **meta)
            )
    out = report(
        samples, match, protocol=protocol, extra_predictions=sorted(set(preds) - set(truth))
    )
    return {"pred": str(pred), "gt": str(gt), **out}


def write_report(report_: dict, path: str | os.PathLike) -> Path:
    """Write the report as JSON atomically (temp file + rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        tmp.write_text(json.dumps(report_, indent=1) + "\n", encoding="utf-8")
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


# --------------------------------------------------------------------------- table

_ROWS = (  # key, label, kind
    ("accuracy", "Accuracy (#Panel x #Edge)", "%"),
    ("panel_acc", "#Panel Acc", "%"),
    ("edge_acc", "#Edge Acc", "%"),
    ("edge_in_correct_acc", "#Edge Acc by position", "%"),
    ("panel_l2", "Panel L2 (cm)", "cm"),
    ("rot_l2", "Rot L2", "q"),
    ("transl_l2", "Transl L2 (cm)", "cm"),
    ("stitch_acc", "#Stitch Acc (recall)", "%"),
    ("stitch_precision", "Stitch precision", "%"),
    ("stitch_f1", "Stitch F1", "%"),
    ("validity", "Valid patterns", "%"),
)


def format_value(value: float | None, kind: str) -> str:
    """A metric as the tables print it: percent, cm or a quaternion distance."""
    if value is None:
        return "-"
    if kind == "%":
        return f"{100 * value:.1f}"
    if kind == "q":
        return f"{value:.3f}"
    return f"{value:.2f}"


def format_table(report_: dict) -> str:
    """The report as plain text: the overall metrics (percentages, cm), the count of
    samples behind each, and one line per task / garment type."""
    n = report_["samples"]
    fails = report_["failures"]
    protocol = report_.get("protocol", "project")
    lines = [
        f"protocol: {protocol} ({report_.get('protocol_description', '')})",
        f"{n} samples, panel matching: {report_['match']} ({report_['match_description']})",
        "failures: "
        + ", ".join(f"{k} {v}" for k, v in fails.items())
        + f"; extra predictions (ignored) {report_['extra_predictions']}",
        "",
        f"{'metric':<28}{'value':>8}{'samples':>9}",
    ]
    m, c = report_["metrics"], report_["counts"]
    for key, label, kind in _ROWS:
        lines.append(f"{label:<28}{format_value(m[key], kind):>8}{c.get(key, n):>9}")
    excl = c["panel_l2_excluded_pairs"]
    if excl:
        lines.append(
            f"(Panel L2 left out {excl} matched panel pairs with different edge counts; "
            f"compared {c['panel_l2_pairs']})"
        )
    for title, key in (("task", "by_task"), ("garment type", "by_garment_type")):
        groups = report_.get(key)
        if not groups:
            continue
        width = max(len(title), *(len(g) for g in groups)) + 2
        lines += [
            "",
            f"{title:<{width}}{'n':>6}{'Acc':>7}{'#Panel':>8}{'#Edge':>7}{'PanelL2':>9}"
            f"{'RotL2':>7}{'TranslL2':>9}{'Stitch':>8}",
        ]
        for name, g in groups.items():
            gm = g["metrics"]
            lines.append(
                f"{name:<{width}}{g['counts']['samples']:>6}{format_value(gm['accuracy'], '%'):>7}"
                f"{format_value(gm['panel_acc'], '%'):>8}{format_value(gm['edge_acc'], '%'):>7}"
                f"{format_value(gm['panel_l2'], 'cm'):>9}{format_value(gm['rot_l2'], 'q'):>7}"
                f"{format_value(gm['transl_l2'], 'cm'):>9}{format_value(gm['stitch_acc'], '%'):>8}"
            )
    lines.append("")
    lines.append(
        f"accuracies in %, L2 in cm (rotation: quaternion); protocol: {protocol}; "
        f"matching: {report_['match']}"
    )
    return "\n".join(lines)
