"""Throughput of the pattern core on the 1,500 reference patterns, one core.

Prints patterns per second for load+save (parse the specification dict into a
Pattern, write it back to JSON text) and for load+validate. The last line is one
JSON object with the figures.

    python benchmarks/bench_pattern.py [--reference ../shared/reference] [--repeat 3]
"""

from __future__ import annotations

import argparse
import gzip
import json
import os
import sys
import time
from pathlib import Path

from aipparel.pattern import load_pattern, validate
from aipparel.pattern.validate import summarize


def _one_core() -> None:
    if hasattr(os, "sched_setaffinity"):
        try:
            os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
        except OSError:
            pass


def main() -> None:
    default = Path(__file__).resolve().parents[2] / "shared" / "reference"
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reference", type=Path, default=default)
    ap.add_argument("--repeat", type=int, default=3, help="best of N passes")
    args = ap.parse_args()
    src = args.reference / "garmentcode" / "patterns.jsonl.gz"
    if not src.exists():
        print(
            f"error: {src}: not found (the benchmark needs the shared reference data)",
            file=sys.stderr,
        )
        sys.exit(2)
    _one_core()
    texts = [json.dumps(json.loads(line)["specification"]) for line in gzip.open(src, "rt")]
    n = len(texts)

    def load_save() -> float:
        t = time.perf_counter()
        for text in texts:
            load_pattern(json.loads(text)).to_json()
        return time.perf_counter() - t

    counts: dict[str, int] = {}

    def load_validate() -> float:
        counts.clear()
        t = time.perf_counter()
        for text in texts:
            for code, k in summarize(validate(load_pattern(json.loads(text)))).items():
                counts[code] = counts.get(code, 0) + k
        return time.perf_counter() - t

    ls = min(load_save() for _ in range(args.repeat))
    lv = min(load_validate() for _ in range(args.repeat))
    print(f"{n} reference patterns, best of {args.repeat}, one core")
    print(f"load+save:     {n / ls:8.1f} patterns/s ({ls:.2f} s)")
    print(f"load+validate: {n / lv:8.1f} patterns/s ({lv:.2f} s)")
    print(f"findings on the reference set: {counts}")
    print(
        json.dumps(
            {
                "patterns": n,
                "load_save_per_s": round(n / ls, 1),
                "load_validate_per_s": round(n / lv, 1),
                "findings": counts,
            }
        )
    )


if __name__ == "__main__":
    main()
