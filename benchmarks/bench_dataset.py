"""Dataset build throughput: garments per second on one core, end to end.

The whole of ``aipparel data build`` (sampling with retries, building, measuring,
captions, one edit pair, two pictures of the garment and two of the edited one,
Parquet shards and the card) runs in a fresh
folder with one worker pinned to one core, ``--repeat`` times (best pass
reported: other jobs on the machine only slow it down); then the stages are
timed again one by one on the garments it made, to show where the time goes.
The last line is one JSON object.

    python benchmarks/bench_dataset.py [--num 300] [--repeat 3] [--families all|skirts]

``--families skirts`` samples only what the first builder stage covers (no top;
circle, asymmetric circle and pencil skirts); ``all`` (default) samples
GarmentCode's whole design space.
"""

from __future__ import annotations

import json
import random
import sys
import tempfile
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _reference import one_core, parser  # noqa: E402


def skirt_space():
    from aipparel.garments import DesignSpace

    d = DesignSpace.default().to_dict()
    meta = d["design"]["meta"]
    meta["upper"]["default_prob"] = 1.0
    meta["bottom"] = {
        "v": "PencilSkirt",
        "range": ["SkirtCircle", "AsymmSkirtCircle", "PencilSkirt"],
        "type": "select",
    }
    return DesignSpace.from_dict(d)


def main() -> None:
    ap = parser(__doc__, repeat=3)
    ap.add_argument("--num", type=int, default=300, help="garments to build")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--families", choices=("all", "skirts"), default="all")
    args = ap.parse_args()
    one_core()
    warnings.simplefilter("ignore")

    from aipparel.data.captions import caption
    from aipparel.data.dataset import build_dataset, read_dataset
    from aipparel.data.edits import make_edit
    from aipparel.data.images import garment_images
    from aipparel.data.measure import measure
    from aipparel.garments import build
    from aipparel.garments.builder import clear_memos

    space = skirt_space() if args.families == "skirts" else None
    walls = []
    for _ in range(max(1, args.repeat)):
        clear_memos()  # each pass starts with nothing remembered
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            report = build_dataset(Path(tmp) / "ds", num=args.num, seed=args.seed, space=space)
            walls.append(time.perf_counter() - t0)
            rows = list(read_dataset(Path(tmp) / "ds"))
            size = sum(p.stat().st_size for p in (Path(tmp) / "ds" / "data").glob("*.parquet"))
    wall = min(walls)

    stages = {
        "build": 0.0,
        "measure": 0.0,
        "caption": 0.0,
        "edit pair": 0.0,
        "two pictures": 0.0,
        "edited pictures": 0.0,
    }
    for r in rows:
        t = time.perf_counter()
        pattern = build(r.design)
        stages["build"] += time.perf_counter() - t
        t = time.perf_counter()
        m = measure(pattern)
        stages["measure"] += time.perf_counter() - t
        t = time.perf_counter()
        caption(r.design, 0, pattern=pattern, measures=m)
        stages["caption"] += time.perf_counter() - t
        t = time.perf_counter()
        try:
            pair = make_edit(r.design, random.Random(0), source_pattern=pattern)
        except ValueError:
            pair = None
        stages["edit pair"] += time.perf_counter() - t
        t = time.perf_counter()
        garment_images(pattern)
        stages["two pictures"] += time.perf_counter() - t
        t = time.perf_counter()
        if pair is not None:
            garment_images(pair.pattern)
        stages["edited pictures"] += time.perf_counter() - t
    n = max(len(rows), 1)
    per_stage_ms = {k: round(1000 * v / n, 1) for k, v in stages.items()}
    rest = 1000 * wall / n - sum(per_stage_ms.values())
    figures = {
        "families": args.families,
        "garments": report.rows,
        "attempts": report.attempts,
        "skipped": sum(report.skipped.values()),
        "wall_s": round(wall, 2),
        "passes_s": [round(w, 2) for w in walls],
        "garments_per_s_one_core": round(report.rows / wall, 2),
        "ms_per_garment": round(1000 * wall / n, 1),
        "ms_per_garment_by_stage": per_stage_ms,
        "ms_per_garment_other": round(rest, 1),
        "bytes_per_garment": round(size / n),
    }
    print(
        f"{report.rows} garments ({args.families}) from {report.attempts} attempts in "
        f"{wall:.1f} s on one core (best of {len(walls)}): {report.rows / wall:.2f} garments/s"
    )
    for k, v in per_stage_ms.items():
        print(f"  {k:15s} {v:8.1f} ms per garment")
    print(f"  {'other':15s} {rest:8.1f} ms per garment (refused designs, writing, shards, card)")
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
