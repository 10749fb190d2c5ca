"""A visual check of the generator: a dozen garment families beside GarmentCode's.

For twelve reference designs of different families (the six that come with a
GarmentCode render first), the builder rebuilds the design and one contact
sheet per garment is written to ``--out``: GarmentCode's simulated render (when
there is one), GarmentCode's pattern and ours in the front view, and ours laid
flat. All pattern drawings use this project's renderer, so the two front views
differ only where the patterns do. Also writes ``index.png`` with every sheet.
The last line is one JSON object listing the files and each design's Panel L2.

``--contact-sheet PATH`` instead writes one sheet of the dataset's pictures
(:func:`aipparel.data.images.garment_images`, front beside back) for garments
sampled from the design space, three of every family in :data:`SHEET_FAMILIES`
(each skirt type, pants, fitted and loose tops, dresses, jumpsuits, hoods,
turtlenecks, lapels, cuffs, asymmetric tops); it needs no reference data.

    python benchmarks/render_families.py [--out out/families]
    python benchmarks/render_families.py --contact-sheet out/contact.png [--per-family 3]
"""

from __future__ import annotations

import argparse
import gzip
import json
import sys
from pathlib import Path

from PIL import Image, ImageDraw

from aipparel.evaluate import compare
from aipparel.garments.builder import GarmentError, build
from aipparel.pattern import from_spec
from aipparel.pattern.render import build_scene, write_png

DEFAULT_REFERENCE = Path(__file__).resolve().parents[2] / "shared" / "reference"

#: (label, test on the design values) in the order they are picked
FAMILIES = [
    ("fitted top, strapless", lambda m, d: m["upper"] == "FittedShirt" and d["shirt.strapless"]),
    (
        "shirt with a collar",
        lambda m, d: (
            m["upper"] == "Shirt" and d["collar.component.style"] not in (None, "Hood2Panels")
        ),
    ),
    (
        "asymmetric top",
        lambda m, d: m["upper"] is not None and d["left.enable_asym"] and m["bottom"] is None,
    ),
    ("pants", lambda m, d: m["upper"] is None and m["bottom"] == "Pants"),
    (
        "pencil skirt + band",
        lambda m, d: m["upper"] is None and m["bottom"] == "PencilSkirt" and m["wb"],
    ),
    ("skirt2 dress", lambda m, d: m["upper"] is not None and m["bottom"] == "Skirt2"),
    ("circle skirt dress", lambda m, d: m["upper"] is not None and m["bottom"] == "SkirtCircle"),
]
SIZE = 360


def _skirt(kind):
    return lambda d: d["meta.upper"] is None and d["meta.bottom"] == kind


def _top(d) -> bool:
    return d["meta.upper"] is not None and d["meta.bottom"] is None


#: (label, test on the flat design values) of the contact sheet's families
SHEET_FAMILIES = [
    *[
        (k, _skirt(k))
        for k in (
            "SkirtCircle",
            "AsymmSkirtCircle",
            "GodetSkirt",
            "Skirt2",
            "SkirtManyPanels",
            "PencilSkirt",
            "SkirtLevels",
        )
    ],
    ("pants", _skirt("Pants")),
    ("fitted top", lambda d: _top(d) and d["meta.upper"] == "FittedShirt"),
    ("loose shirt", lambda d: _top(d) and d["meta.upper"] == "Shirt"),
    (
        "dress",
        lambda d: d["meta.upper"] is not None and d["meta.bottom"] not in (None, "Pants"),
    ),
    ("jumpsuit", lambda d: d["meta.upper"] is not None and d["meta.bottom"] == "Pants"),
    ("hood", lambda d: d["meta.upper"] and d["collar.component.style"] == "Hood2Panels"),
    ("turtleneck", lambda d: d["meta.upper"] and d["collar.component.style"] == "Turtle"),
    ("lapel", lambda d: d["meta.upper"] and d["collar.component.style"] == "SimpleLapel"),
    (
        "cuffs",
        lambda d: (
            d["meta.upper"] and not d["sleeve.sleeveless"] and d["sleeve.cuff.type"] is not None
        ),
    ),
    ("asymmetric top", lambda d: d["meta.upper"] and d["left.enable_asym"]),
]
TILE = 192


def sampled_families(per_family: int = 3, seed: int = 0, limit: int = 20000):
    """[(family, seed, pattern)]: the first ``per_family`` garments that build, per
    family of :data:`SHEET_FAMILIES` (a garment counts for one family only)."""
    import random

    from aipparel.garments import DesignSpace, sample

    space = DesignSpace.default()
    found = {label: [] for label, _ in SHEET_FAMILIES}
    for k in range(seed, seed + limit):
        if all(len(v) >= per_family for v in found.values()):
            break
        design = sample(space, random.Random(k))
        d = _flat(design)
        label = next(
            (lab for lab, test in SHEET_FAMILIES if len(found[lab]) < per_family and test(d)),
            None,
        )
        if label is None:
            continue
        try:
            found[label].append((k, build(design)))
        except GarmentError:
            continue
    return [(label, k, p) for label, _ in SHEET_FAMILIES for k, p in found[label]]


def contact_sheet(path: Path, per_family: int = 3, seed: int = 0, columns: int = 5) -> dict:
    """Write the dataset pictures of :func:`sampled_families` as one PNG sheet."""
    import io
    import time

    from aipparel.data.images import garment_images

    picks = sampled_families(per_family, seed)
    cell_w, cell_h = 2 * TILE + 8, TILE + 16
    rows = (len(picks) + columns - 1) // columns
    sheet = Image.new("RGB", (columns * cell_w, rows * cell_h), (235, 235, 235))
    draw = ImageDraw.Draw(sheet)
    seconds, out = 0.0, []
    for i, (label, k, pattern) in enumerate(picks):
        t = time.perf_counter()
        imgs = garment_images(pattern, TILE)
        seconds += time.perf_counter() - t
        x, y = (i % columns) * cell_w, (i // columns) * cell_h
        for j, png in enumerate((imgs.front, imgs.back)):
            with Image.open(io.BytesIO(png)) as img:
                sheet.paste(img, (x + 2 + j * (TILE + 2), y + 14))
        draw.text((x + 4, y + 1), f"{label} (seed {k})", fill="black")
        out.append({"family": label, "seed": k, "frame_cm": [round(v, 2) for v in imgs.frame]})
    path.parent.mkdir(parents=True, exist_ok=True)
    sheet.save(path)
    ms = 1000 * seconds / max(1, len(picks))
    return {"contact_sheet": str(path), "garments": out, "ms_per_garment": round(ms, 2)}


def _flat(values: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in values.items():
        if isinstance(v, dict) and "v" not in v:
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v["v"] if isinstance(v, dict) else v
    return out


def _tile(img: Image.Image, caption: str) -> Image.Image:
    img = img.convert("RGB")
    img.thumbnail((SIZE, SIZE - 24))
    tile = Image.new("RGB", (SIZE, SIZE), "white")
    tile.paste(img, ((SIZE - img.width) // 2, 24 + (SIZE - 24 - img.height) // 2))
    ImageDraw.Draw(tile).text((6, 4), caption, fill="black")
    return tile


def _drawing(pattern, view: str, scratch: Path) -> Image.Image:
    write_png(build_scene(pattern, view), scratch, width=SIZE * 2)
    with Image.open(scratch) as img:
        return img.copy()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reference", type=Path, default=DEFAULT_REFERENCE)
    ap.add_argument("--out", type=Path, default=Path("out/families"))
    ap.add_argument("--contact-sheet", type=Path, help="write the dataset pictures' sheet here")
    ap.add_argument("--per-family", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0, help="first sampling seed of the sheet")
    args = ap.parse_args()
    if args.contact_sheet is not None:
        print(json.dumps(contact_sheet(args.contact_sheet, args.per_family, args.seed)))
        return 0
    src = args.reference / "garmentcode" / "patterns.jsonl.gz"
    if not src.exists():
        print(f"error: {src}: not found (needs the shared reference data)", file=sys.stderr)
        return 2
    with gzip.open(src, "rt", encoding="utf-8") as fh:
        records = {r["id"]: r for r in map(json.loads, fh)}
    renders = {
        p.stem.split("__")[1]: p
        for p in (args.reference / "garmentcode" / "sample_renders").glob("*.png")
    }
    picks = [(p.stem.split("__")[0].replace("_", " "), rid) for rid, p in sorted(renders.items())]
    for label, test in FAMILIES:
        for rid, rec in records.items():
            d = _flat(rec["design"])
            meta = {k.split(".")[1]: v for k, v in d.items() if k.startswith("meta.")}
            if rid not in {r for _, r in picks} and test(meta, d):
                picks.append((label, rid))
                break
    args.out.mkdir(parents=True, exist_ok=True)
    sheets, result = [], []
    scratch = args.out / ".drawing.png"
    for label, rid in picks[:12]:
        rec = records[rid]
        gt = from_spec(rec["specification"])
        try:
            ours = build(rec["design"])
        except GarmentError as err:
            result.append({"id": rid, "family": label, "error": err.reason})
            continue
        tiles = []
        if rid in renders:
            tiles.append(_tile(Image.open(renders[rid]), "GarmentCode, simulated"))
        tiles += [
            _tile(_drawing(gt, "front", scratch), "GarmentCode pattern, front"),
            _tile(_drawing(ours, "front", scratch), "ours, front"),
            _tile(_drawing(ours, "flat", scratch), "ours, flat"),
        ]
        sheet = Image.new("RGB", (SIZE * 4, SIZE + 28), "white")
        for i, t in enumerate(tiles):
            sheet.paste(t, (SIZE * i, 28))
        ImageDraw.Draw(sheet).text((6, 8), f"{label}  ({rid})", fill="black")
        path = args.out / f"{len(sheets):02d}_{label.replace(' ', '_').replace(',', '')}.png"
        sheet.save(path)
        sheets.append(sheet)
        m = compare(ours, gt, "name")
        result.append({"id": rid, "family": label, "file": str(path), "panel_l2_cm": m.panel_l2})
        print(f"{path}  Panel L2 {m.panel_l2:.4f} cm", flush=True)
    scratch.unlink(missing_ok=True)
    if sheets:
        index = Image.new("RGB", (SIZE * 4, (SIZE + 28) * len(sheets)), "white")
        for i, s in enumerate(sheets):
            index.paste(s, (0, (SIZE + 28) * i))
        index.thumbnail((1440, 100_000))
        index.save(args.out / "index.png")
    print(json.dumps({"sheets": result, "index": str(args.out / "index.png")}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
