"""`aipparel generate` end to end, process start included, with the shipped model.

Runs the command as a user does (a new process each time, the six output files
written) from a sentence, a picture (the front picture the first run wrote) and
an edit of the first run's pattern, ``--repeat`` times each, and prints each
wall time and the median per input; the last line is one JSON object. The first
run of all also pays for anything a fresh checkout compiles once (numba's cache),
so it is reported apart and left out of the medians.

    python benchmarks/bench_start.py [--repeat 5] [--model DIR]
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _run(args: list[str]) -> float:
    start = time.perf_counter()
    done = subprocess.run(args, capture_output=True, text=True)
    wall = time.perf_counter() - start
    if done.returncode != 0:
        sys.exit(f"bench_start: {' '.join(args)} failed: {done.stderr.strip()[-400:]}")
    return wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--model", help="a model folder (default: the shipped one)")
    a = ap.parse_args()
    exe = shutil.which("aipparel", path=str(Path(sys.executable).parent)) or "aipparel"
    model = ["--model", a.model] if a.model else []
    work = Path(tempfile.mkdtemp(prefix="bench-start-"))
    first = work / "first"
    inputs = {
        "text": ["--text", "Loose short-sleeved tee with a round neck"],
        "image": ["--image", str(first / "garment_front.png")],
        "edit": [
            "--pattern",
            str(first / "garment_specification.json"),
            "--instruction",
            "make the sleeves long",
        ],
    }
    warm = _run([exe, "generate", *inputs["text"], *model, "--out", str(first)])
    print(f"first run (compiles what is not cached yet): {warm:.2f} s")
    walls: dict[str, list[float]] = {k: [] for k in inputs}
    for i in range(a.repeat):
        for kind, args in inputs.items():
            out = work / f"{kind}-{i}"
            walls[kind].append(_run([exe, "generate", *args, *model, "--out", str(out)]))
            print(f"{kind:5s} run {i + 1}: {walls[kind][-1]:.2f} s")
    shutil.rmtree(work, ignore_errors=True)
    result = {
        "first_run_s": round(warm, 2),
        **{f"{k}_median_s": round(statistics.median(v), 2) for k, v in walls.items()},
        **{f"{k}_max_s": round(max(v), 2) for k, v in walls.items()},
        "repeat": a.repeat,
    }
    print(json.dumps(result))


if __name__ == "__main__":
    main()
