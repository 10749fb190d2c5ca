"""How closely the builder reproduces GarmentCode on the 1,500 reference designs.

Every reference design in the builder's scope (``meta.upper`` null, a
``meta.bottom`` the builder implements, any ``meta.wb``) is rebuilt on the mean
body and compared with GarmentCode's own pattern by
``aipparel.evaluate.compare(pred, gt, "name")``. Per ``meta.bottom`` and per
``meta.wb`` option it prints: designs, build failures, the share with exactly
the same set of panel names, the share with the same edge count in every
panel, the share whose stitches are all reproduced, and the mean Panel L2 and
Transl L2 (cm) over the patterns with matching panel sets; then how many
reference designs are out of scope. The last line is one JSON object.

    python benchmarks/fidelity.py [--reference ../shared/reference]
"""

from __future__ import annotations

import argparse
import gzip
import json
import sys
import time
from collections import defaultdict
from pathlib import Path

from aipparel.evaluate import compare
from aipparel.garments.builder import BANDS, BOTTOMS, GarmentError, build
from aipparel.pattern import from_spec

DEFAULT_REFERENCE = Path(__file__).resolve().parents[2] / "shared" / "reference"


def in_scope(design: dict) -> bool:
    meta = design["meta"]
    return (
        meta["upper"]["v"] is None
        and meta["bottom"]["v"] in BOTTOMS
        and meta["wb"]["v"] in (*BANDS, None)
    )


def score(record: dict) -> dict:
    gt = from_spec(record["specification"])
    try:
        pred = build(record["design"])
    except GarmentError as err:
        return {"built": False, "reason": err.reason}
    m = compare(pred, gt, "name")
    same_names = set(pred.panels) == set(gt.panels)
    same_edges = same_names and all(
        len(pred.panels[n].edges) == len(gt.panels[n].edges) for n in gt.panels
    )
    return {
        "built": True,
        "same_names": same_names,
        "same_edges": same_edges,
        "stitches_all": m.stitch_acc == 1.0 and m.stitches_pred == m.stitches_gt,
        "panel_l2": m.panel_l2 if same_names else None,
        "transl_l2": m.transl_l2 if same_names else None,
    }


def summary(rows: list[dict]) -> dict:
    n = len(rows)
    built = [r for r in rows if r["built"]]
    matched = [r for r in built if r["same_names"]]

    def mean(key: str) -> float | None:
        vals = [r[key] for r in matched if r[key] is not None]
        return sum(vals) / len(vals) if vals else None

    def share(key: str) -> float:
        return sum(1 for r in built if r[key]) / n if n else 0.0

    return {
        "designs": n,
        "failed": n - len(built),
        "same_panel_names": share("same_names"),
        "same_edge_counts": share("same_edges"),
        "same_stitches": share("stitches_all"),
        "panel_l2_cm": mean("panel_l2"),
        "transl_l2_cm": mean("transl_l2"),
    }


def _fmt(v) -> str:
    if v is None:
        return "   -   "
    if isinstance(v, int):
        return f"{v:7d}"
    return f"{v:7.4f}" if v == 0 or abs(v) >= 1e-3 else f"{v:7.0e}"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reference", type=Path, default=DEFAULT_REFERENCE)
    args = ap.parse_args()
    src = args.reference / "garmentcode" / "patterns.jsonl.gz"
    if not src.exists():
        print(f"error: {src}: not found (needs the shared reference data)", file=sys.stderr)
        return 2
    with gzip.open(src, "rt", encoding="utf-8") as fh:
        records = [json.loads(line) for line in fh if line.strip()]

    t0 = time.perf_counter()
    by_bottom: dict[str, list] = defaultdict(list)
    by_wb: dict[str, list] = defaultdict(list)
    everything, failures = [], defaultdict(int)
    for rec in records:
        if not in_scope(rec["design"]):
            continue
        row = score(rec)
        meta = rec["design"]["meta"]
        by_bottom[meta["bottom"]["v"]].append(row)
        by_wb[str(meta["wb"]["v"])].append(row)
        everything.append(row)
        if not row["built"]:
            failures[row["reason"]] += 1
    seconds = time.perf_counter() - t0

    groups = {f"bottom={k}": summary(v) for k, v in sorted(by_bottom.items())}
    groups.update({f"wb={k}": summary(v) for k, v in sorted(by_wb.items())})
    groups["all"] = summary(everything)
    keys = list(groups["all"])
    print(f"{'group':28s} " + " ".join(f"{k[:7]:>7s}" for k in keys))
    for name, g in groups.items():
        print(f"{name:28s} " + " ".join(_fmt(g[k]) for k in keys))
    out_of_scope = len(records) - len(everything)
    print(f"out of scope: {out_of_scope} of {len(records)} reference designs")
    for reason, count in sorted(failures.items()):
        print(f"failed ({count}): {reason}")
    print(f"{len(everything)} designs built and compared in {seconds:.2f} s")
    result = {
        "in_scope": len(everything),
        "out_of_scope": out_of_scope,
        "groups": groups,
        "failures": dict(failures),
        "seconds": round(seconds, 3),
    }
    print(json.dumps(result, sort_keys=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
