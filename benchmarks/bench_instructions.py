"""Generator cost in CPU instructions per accepted pattern, counted by valgrind.

Wall-clock figures on a shared machine drift by up to 40% from hour to hour;
an instruction count does not, so it compares two versions of the builder
from runs made at any time. The loop is ``bench_generator.py``'s (sampling,
building, validating) after a warm-up of 5 garments: valgrind's cachegrind
counts a run of ``--num`` patterns and a run of none, and the difference over
``--num`` is the cost of one pattern. A first run fills numba's cache for the
CPU valgrind presents (a compile there would count as work). Needs
``valgrind`` on the PATH (skipped without it); about 90 s for 60 patterns. The
last line is one JSON object.

    python benchmarks/bench_instructions.py [--num 60] [--seed 0]
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import time


def _child(num: int, seed: int) -> None:
    from aipparel.garments.generate import generate

    list(generate(5, seed + 1000))
    list(generate(num, seed))


def _count(num: int, seed: int) -> int:
    """Instructions of one run of :func:`_child` under cachegrind."""
    cmd = [
        "valgrind",
        "--tool=cachegrind",
        "--cache-sim=no",
        "--cachegrind-out-file=/dev/null",
        sys.executable,
        __file__,
        "--child",
        str(num),
        "--seed",
        str(seed),
    ]
    run = subprocess.run(cmd, capture_output=True, text=True, check=False)
    found = re.search(r"I\s+refs:\s+([\d,]+)", run.stderr)
    if run.returncode != 0 or not found:
        tail = run.stderr.strip().splitlines()[-1:] or ["no output"]
        print(f"error: valgrind run failed ({tail[0]})", file=sys.stderr)
        sys.exit(1)
    return int(found.group(1).replace(",", ""))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--num", type=int, default=60, help="patterns in the counted run")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--child", type=int, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child is not None:
        _child(args.child, args.seed)
        return
    if args.num < 1:
        print(f"error: --num must be at least 1, got {args.num}", file=sys.stderr)
        sys.exit(2)
    if shutil.which("valgrind") is None:  # skipped, so that `make bench` runs on
        print("skipped: valgrind is not on the PATH (apt install valgrind)")
        print(json.dumps({"skipped": "valgrind is not on the PATH"}))
        return
    t = time.perf_counter()
    print("filling numba's cache for valgrind's CPU ...", flush=True)
    _count(0, args.seed)
    print("counting the warm-up alone ...", flush=True)
    base = _count(0, args.seed)
    print(f"counting {args.num} patterns ...", flush=True)
    total = _count(args.num, args.seed)
    per = (total - base) / args.num
    print(f"{per / 1e6:.2f} M instructions per accepted pattern")
    out = {
        "patterns": args.num,
        "seed": args.seed,
        "instructions_per_pattern": round(per),
        "instructions_warm_up": base,
        "instructions_total": total,
        "seconds": round(time.perf_counter() - t, 1),
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
