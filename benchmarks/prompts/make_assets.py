"""Write the pictures and source patterns the hand-written prompts refer to.

They are garments of the test split of our own build (``aipparel data build
--num 16000 --seed 0 --out out/gcdmm --edits-per-garment 2``), chosen by id;
the expectations in ``freeform.jsonl`` were written by hand after looking at
them. Run from the repository root:

    python benchmarks/prompts/make_assets.py [--data out/gcdmm]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from aipparel.data.dataset import read_dataset

HERE = Path(__file__).resolve().parent
IMAGES = {  # name -> garment id
    "long_sleeve_shirt": "rand_V2EIR39F2U",
    "floor_length_dress": "rand_HNPUXDW9IZ",
    "cropped_jumpsuit": "rand_J7SYS7IDUW",
    "knee_shorts": "rand_UB11B3FIRG",
    "midi_pencil_skirt": "rand_G0J33TXC9J",
    "crop_top": "rand_WJ77MCO4HM",
}
SOURCES = {
    "long_sleeve_shirt": "rand_V2EIR39F2U",
    "midi_pencil_skirt": "rand_G0J33TXC9J",
    "short_sleeve_dress": "rand_0J8YYX2882",
    "knee_shorts": "rand_UB11B3FIRG",
    "sleeveless_dress": "rand_TILC0VWX4G",
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=Path("out/gcdmm"))
    args = ap.parse_args()
    wanted = set(IMAGES.values()) | set(SOURCES.values())
    rows = {r.id: r for r in read_dataset(args.data, split="test") if r.id in wanted}
    missing = sorted(wanted - set(rows))
    if missing:
        raise SystemExit(f"{args.data}: test split lacks {', '.join(missing)} (another build?)")
    (HERE / "images").mkdir(exist_ok=True)
    (HERE / "sources").mkdir(exist_ok=True)
    for name, gid in IMAGES.items():
        (HERE / "images" / f"{name}.png").write_bytes(rows[gid].front_png)
    for name, gid in SOURCES.items():
        spec = rows[gid].specification
        (HERE / "sources" / f"{name}_specification.json").write_text(json.dumps(spec, indent=1))
    print(f"wrote {len(IMAGES)} pictures and {len(SOURCES)} source patterns under {HERE}")


if __name__ == "__main__":
    main()
