"""Generator throughput on one core: sample a design, build it, validate it.

Draws designs from GarmentCode's design space with a fixed seed until
``--num`` patterns are accepted (refused designs are drawn again, as
GarmentCode's sampler does), building each on the mean body. Building
validates every pattern (errors only: that is how self-intersecting panels are
refused), so the timed loop is sampling + building + validating. Afterwards,
outside the timing, every accepted pattern is validated again with warnings to
count errors (must be 0) and warnings. The loop runs ``--repeat`` times and
the best run is reported (other jobs on the machine only ever slow it down).
Prints accepted patterns per second, attempts per second and the refusal mix;
the last line is one JSON object. GarmentCode itself needed about 0.87 s per
accepted pattern on these machines.

    python benchmarks/bench_generator.py [--num 300] [--seed 0] [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import time

from _reference import one_core
from aipparel.garments.builder import clear_memos
from aipparel.garments.generate import Tally, generate
from aipparel.pattern import validate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--num", type=int, default=300)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeat", type=int, default=3, help="runs; the best is reported")
    args = ap.parse_args()
    one_core()
    # warm up imports and caches outside the timing
    list(generate(3, args.seed + 1000))
    runs = []
    for _ in range(max(1, args.repeat)):
        clear_memos()
        tally = Tally()
        t = time.perf_counter()
        garments = list(generate(args.num, args.seed, tally=tally))
        runs.append(time.perf_counter() - t)
    dt = min(runs)
    findings = [f for g in garments for f in validate(g.pattern)]
    errors = sum(1 for f in findings if f.severity == "error")
    out = {
        "accepted": tally.accepted,
        "attempts": tally.attempts,
        "seconds": round(dt, 2),
        "patterns_per_s": round(tally.accepted / dt, 1),
        "attempts_per_s": round(tally.attempts / dt, 1),
        "runs_s": [round(r, 2) for r in runs],
        "validation_errors": errors,
        "validation_warnings": len(findings) - errors,
        "refusals": dict(tally.reasons.most_common()),
    }
    print(
        f"{out['patterns_per_s']} accepted patterns/s, {out['attempts_per_s']} designs/s (one core)"
    )
    print(json.dumps(out))


if __name__ == "__main__":
    main()
