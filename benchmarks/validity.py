"""Validity of the generator on random designs.

Draws ``--num`` designs (default 10,000) from GarmentCode's design space with a
fixed seed and builds each on the mean body. Every design must end in one of
two ways: a pattern that ``aipparel.pattern.validate`` passes with no errors,
or a :class:`GarmentError` whose reason names why GarmentCode would refuse the
design. Counted as defects: an exception that is not a GarmentError (an
unnamed failure), a pattern with validation errors, and the builder's own
"invalid panel" refusals (a pattern it made but could not validate). Prints
the rejection rate per reason; the last line is one JSON object.

    python benchmarks/validity.py [--num 10000] [--seed 0] [--workers 2]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import sys
import time
from collections import Counter

import numpy as np

from aipparel.garments import DesignSpace, sample
from aipparel.garments.builder import GarmentError, build
from aipparel.garments.generate import reason_kind
from aipparel.pattern import validate


def judge(design: dict) -> tuple[str, str]:
    """(outcome, reason): outcome is ok, rejected, not_implemented, invalid or crash."""
    try:
        pattern = build(design)
    except GarmentError as err:
        kind = reason_kind(err.reason)
        if err.reason.startswith("not implemented"):
            return "not_implemented", kind
        if "invalid panel" in err.reason or "geometry cannot be built" in err.reason:
            return "invalid", err.reason[:120]
        return "rejected", kind
    except Exception as err:  # an unnamed failure: a defect to report, not to hide
        return "crash", f"{type(err).__name__}: {err}"[:160]
    errors = [f for f in validate(pattern) if f.severity == "error"]
    if errors:
        return "invalid", f"validation: {errors[0].code}"
    return "ok", ""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--num", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    space = DesignSpace.default()
    rng = np.random.default_rng(args.seed)
    designs = [sample(space, rng) for _ in range(args.num)]
    t = time.perf_counter()
    if args.workers > 1:
        with multiprocessing.Pool(args.workers) as pool:
            results = pool.map(judge, designs, chunksize=16)
    else:
        results = [judge(d) for d in designs]
    seconds = time.perf_counter() - t
    outcomes = Counter(o for o, _ in results)
    reasons = Counter(
        f"{o}: {r}" if o in ("crash", "invalid") else r for o, r in results if o != "ok"
    )
    n = len(designs)
    print(
        f"{n} designs in {seconds:.1f} s: "
        + ", ".join(f"{k} {v}" for k, v in outcomes.most_common())
    )
    for reason, count in reasons.most_common():
        print(f"  {count:6d}  {count / n:7.2%}  {reason}")
    out = {
        "designs": n,
        "seconds": round(seconds, 1),
        "outcomes": dict(outcomes),
        "defects": outcomes["crash"] + outcomes["invalid"],
        "reasons": {r: c for r, c in reasons.most_common()},
    }
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
