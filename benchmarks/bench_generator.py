"""Generator throughput on one core: sample a design, build it, validate it.

Draws designs from GarmentCode's design space with a fixed seed until
``--num`` patterns are accepted (refused designs are drawn again, as
GarmentCode's sampler does), building each on the mean body; every accepted
pattern is validated again here (with warnings), so the figure covers the
whole loop. Prints accepted patterns per second, attempts per second and the
refusal mix; the last line is one JSON object. GarmentCode itself needed about
0.87 s per accepted pattern on these machines.

    python benchmarks/bench_generator.py [--num 300] [--seed 0]
"""

from __future__ import annotations

import argparse
import json
import time

from _reference import one_core
from aipparel.garments.generate import Tally, generate
from aipparel.pattern import validate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--num", type=int, default=300)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    one_core()
    # warm up imports and caches outside the timing
    list(generate(3, args.seed + 1000))
    tally = Tally()
    errors = 0
    t = time.perf_counter()
    for garment in generate(args.num, args.seed, tally=tally):
        errors += sum(1 for f in validate(garment.pattern) if f.severity == "error")
    dt = time.perf_counter() - t
    out = {
        "accepted": tally.accepted,
        "attempts": tally.attempts,
        "seconds": round(dt, 2),
        "patterns_per_s": round(tally.accepted / dt, 1),
        "attempts_per_s": round(tally.attempts / dt, 1),
        "validation_errors": errors,
        "refusals": dict(tally.reasons.most_common()),
    }
    print(
        f"{out['patterns_per_s']} accepted patterns/s, {out['attempts_per_s']} designs/s (one core)"
    )
    print(json.dumps(out))


if __name__ == "__main__":
    main()
