"""How closely the builder reproduces GarmentCode on the 1,500 reference designs.

Every reference design is rebuilt on the mean body and compared with
GarmentCode's own pattern by ``aipparel.evaluate.compare(pred, gt, "name")``.
Per ``meta.bottom``, ``meta.upper`` and ``meta.wb`` option, and overall, it
prints: designs, build failures, the share with exactly the same set of panel
names, the share with the same edge count in every panel, the share whose
stitches are all reproduced, and the mean Panel L2 and Transl L2 (cm) over the
patterns with matching panel sets; then the failure reasons. Shares are over
all designs of the group (a design that fails to build counts as a miss). The
last line is one JSON object. ``--garmentcode-fits`` solves the tangent fits
with GarmentCode's own numerics (slower, closer; see ``builder.operators``).

    python benchmarks/fidelity.py [--reference ../shared/reference] [--workers 2] [--every 1]
                                  [--garmentcode-fits]
"""

from __future__ import annotations

import argparse
import contextlib
import gzip
import json
import multiprocessing
import sys
import time
from collections import defaultdict
from pathlib import Path

from aipparel.evaluate import compare
from aipparel.garments.builder import GarmentError, build
from aipparel.garments.builder.operators import garmentcode_fits
from aipparel.pattern import from_spec

DEFAULT_REFERENCE = Path(__file__).resolve().parents[2] / "shared" / "reference"


_EXACT = [False]


def _init(exact: bool) -> None:
    _EXACT[0] = exact


def score(record: dict) -> dict:
    gt = from_spec(record["specification"])
    try:
        with garmentcode_fits() if _EXACT[0] else contextlib.nullcontext():
            pred = build(record["design"])
    except GarmentError as err:
        return {"built": False, "reason": err.reason[:90]}
    except Exception as err:  # a builder bug: count it, do not stop the run
        return {"built": False, "reason": f"crash: {type(err).__name__}: {err}"[:90]}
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
    ap.add_argument("--workers", type=int, default=1, help="processes (default 1)")
    ap.add_argument("--every", type=int, default=1, help="score every k-th design only")
    ap.add_argument(
        "--garmentcode-fits", action="store_true", help="fit curves with GarmentCode's numerics"
    )
    args = ap.parse_args()
    src = args.reference / "garmentcode" / "patterns.jsonl.gz"
    if not src.exists():
        print(f"error: {src}: not found (needs the shared reference data)", file=sys.stderr)
        return 2
    with gzip.open(src, "rt", encoding="utf-8") as fh:
        records = [json.loads(line) for line in fh if line.strip()]

    records = records[:: max(1, args.every)]
    t0 = time.perf_counter()
    if args.workers > 1:
        with multiprocessing.Pool(
            args.workers, initializer=_init, initargs=(args.garmentcode_fits,)
        ) as pool:
            rows = pool.map(score, records, chunksize=4)
    else:
        _init(args.garmentcode_fits)
        rows = [score(rec) for rec in records]
    seconds = time.perf_counter() - t0
    by_bottom: dict[str, list] = defaultdict(list)
    by_upper: dict[str, list] = defaultdict(list)
    by_wb: dict[str, list] = defaultdict(list)
    failures: dict[str, int] = defaultdict(int)
    for rec, row in zip(records, rows, strict=True):
        meta = rec["design"]["meta"]
        by_bottom[str(meta["bottom"]["v"])].append(row)
        by_upper[str(meta["upper"]["v"])].append(row)
        by_wb[str(meta["wb"]["v"])].append(row)
        if not row["built"]:
            failures[row["reason"]] += 1
    everything = rows

    groups = {f"bottom={k}": summary(v) for k, v in sorted(by_bottom.items())}
    groups.update({f"upper={k}": summary(v) for k, v in sorted(by_upper.items())})
    groups.update({f"wb={k}": summary(v) for k, v in sorted(by_wb.items())})
    groups["all"] = summary(everything)
    keys = list(groups["all"])
    print(f"{'group':28s} " + " ".join(f"{k[:7]:>7s}" for k in keys))
    for name, g in groups.items():
        print(f"{name:28s} " + " ".join(_fmt(g[k]) for k in keys))
    for reason, count in sorted(failures.items(), key=lambda kv: -kv[1])[:30]:
        print(f"failed ({count}): {reason}")
    print(f"{len(everything)} designs built and compared in {seconds:.2f} s")
    result = {
        "designs": len(everything),
        "groups": groups,
        "failures": dict(failures),
        "seconds": round(seconds, 3),
        "garmentcode_fits": args.garmentcode_fits,
    }
    print(json.dumps(result, sort_keys=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
