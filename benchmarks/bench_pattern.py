"""Throughput of the pattern core on the 1,500 reference patterns, one core.

Prints patterns per second for load+save (parse the specification dict into a
Pattern, write it back to JSON text) and for load+validate. The last line is one
JSON object with the figures.

    python benchmarks/bench_pattern.py [--reference ../shared/reference] [--repeat 3]
"""

from __future__ import annotations

import json
import time

from _reference import one_core, parser, specification_texts
from aipparel.pattern import load_pattern, validate
from aipparel.pattern.validate import summarize


def main() -> None:
    args = parser(__doc__, repeat=3).parse_args()
    texts = specification_texts(args.reference)
    one_core()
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
