"""Drape speed and soundness: GarmentCode's four examples and generated garments of
every family, each settled on the mean body by ``aipparel.drape`` (Newton VBD on
the CPU).

Prints one line per garment (time, steps, the report's figures), a table per
family, and as the last line one JSON object: per-garment figures, the mean time
after the first drape (the first one also compiles Warp's kernels unless they are
cached) and the share of sound drapes.

    python benchmarks/bench_drape.py [--per-family 20] [--seed 0] [--resolution 3]
        [--only FAMILIES] [--names NAMES] [--shard K/N]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import defaultdict
from pathlib import Path

from aipparel.drape import DrapeError, DrapeSettings, drape
from aipparel.evaluate.harness import garment_type
from aipparel.garments.generate import generate
from aipparel.pattern.spec import load_pattern

DEFAULT_REFERENCE = Path(__file__).resolve().parents[2] / "shared" / "reference"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reference", type=Path, default=DEFAULT_REFERENCE)
    ap.add_argument("--per-family", type=int, default=20, help="generated garments per family")
    ap.add_argument("--families", type=int, default=0, help="at most this many families (0: all)")
    ap.add_argument("--only", default="", help="comma-separated families to run (default: all)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--resolution", type=float, default=3.0)
    ap.add_argument("--no-examples", action="store_true", help="skip GarmentCode's examples")
    ap.add_argument(
        "--names", default="", help="comma-separated garment names to run (default: all)"
    )
    ap.add_argument(
        "--shard",
        default="1/1",
        help="K/N: run every N-th garment from the K-th, to split a run across processes",
    )
    args = ap.parse_args()
    settings = DrapeSettings(resolution=args.resolution)

    cases: list[tuple[str, str, object]] = []
    examples = args.reference / "garmentcode" / "examples"
    if not args.no_examples:
        if examples.is_dir():
            for path in sorted(examples.glob("*_specification.json")):
                name = path.name.removesuffix("_specification.json")
                cases.append(("garmentcode example", name, load_pattern(path)))
        else:
            print(f"note: {examples}: not found, examples skipped", file=sys.stderr)
    if args.per_family > 0:
        by_family: dict[str, list] = defaultdict(list)
        for g in generate(40 * args.per_family, args.seed):
            fam = garment_type(g.design)
            if len(by_family[fam]) < args.per_family:
                by_family[fam].append(g)
        families = sorted(by_family)
        if args.only:
            families = [f for f in families if f in args.only.split(",")]
        if args.families:
            families = families[: args.families]
        for fam in families:
            for g in by_family[fam]:
                cases.append((fam, g.id, g.pattern))

    if args.names:
        wanted = set(args.names.split(","))
        cases = [c for c in cases if c[1] in wanted]
    shard, shards = (int(x) for x in args.shard.split("/"))
    if not 1 <= shard <= shards:
        sys.exit(f"--shard {args.shard}: K must be between 1 and N")
    cases = cases[shard - 1 :: shards]

    rows = []
    for k, (family, name, pattern) in enumerate(cases):
        t0 = time.perf_counter()
        try:
            result = drape(pattern, settings=settings, device="cpu")
        except DrapeError as err:
            print(f"{family} {name}: cannot drape: {err}", flush=True)
            rows.append({"family": family, "name": name, "error": str(err), "sound": False})
            continue
        r = result.report
        row = {
            "family": family,
            "name": name,
            "seconds": round(time.perf_counter() - t0, 2),
            "steps": r.steps,
            "vertices": r.vertices,
            "sound": r.sound,
            "seam_gap_max": r.seam_gap_max,
            "seam_gap_mean": r.seam_gap_mean,
            "inside_share": r.inside_share,
            "stretch_max": r.stretch_max,
            "stretch_p99": r.stretch_p99,
            "stable": r.stable,
            "stopped": r.stopped,
            "reasons": r.reasons,
            "first": k == 0,
        }
        rows.append(row)
        print(
            f"{family:28s} {name:22s} {row['seconds']:6.1f} s {r.steps:4d} steps "
            f"{r.vertices:5d} v  gap {r.seam_gap_max:5.2f}/{r.seam_gap_mean:4.2f} cm  "
            f"inside {r.inside_share * 100:5.2f}%  stretch p99 {r.stretch_p99:4.2f}  "
            f"{'sound' if r.sound else 'NOT SOUND: ' + '; '.join(r.reasons)}",
            flush=True,
        )
    timed = [r for r in rows if "seconds" in r and not r["first"]]
    summary = defaultdict(lambda: {"n": 0, "sound": 0, "seconds": 0.0})
    for r in rows:
        s = summary[r["family"]]
        s["n"] += 1
        s["sound"] += int(r["sound"])
        s["seconds"] += r.get("seconds", 0.0)
    print("\nfamily                        n  sound  mean s")
    for fam, s in summary.items():
        print(f"{fam:28s} {s['n']:3d} {s['sound']:5d}  {s['seconds'] / max(s['n'], 1):6.1f}")
    generated = [r for r in rows if r["family"] != "garmentcode example"]
    print(
        json.dumps(
            {
                "garments": len(rows),
                "sound_share": round(sum(r["sound"] for r in rows) / max(len(rows), 1), 3),
                "generated_sound_share": round(
                    sum(r["sound"] for r in generated) / max(len(generated), 1), 3
                ),
                "mean_seconds_after_first": round(
                    sum(r["seconds"] for r in timed) / max(len(timed), 1), 2
                ),
                "resolution_cm": args.resolution,
                "families": {k: dict(v) for k, v in summary.items()},
                "rows": rows,
            }
        )
    )


if __name__ == "__main__":
    main()
