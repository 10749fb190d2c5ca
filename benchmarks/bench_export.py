"""Every export of GarmentCode's four examples and 50 generated garments, read
back and measured: DXF (ezdxf) and SVG (svgpathtools) against the true curves,
PDF (pdfplumber) for its test square and page count, GLB and OBJ (trimesh) for
one mesh per panel and the body; with no seam allowance and with 1 cm.

Prints one line per garment and, last, one JSON object: worst deviations,
failures (garment, format, reason), seconds per export by format.

    python benchmarks/bench_export.py [--reference ../shared/reference] [--generated 50] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

from _reference import DEFAULT_REFERENCE, one_core
from aipparel.garments.body import body_mesh
from aipparel.garments.generate import generate
from aipparel.pattern import load_pattern
from aipparel.pattern.export import export_pattern, verify
from aipparel.pattern.markings import pieces

TOL = 0.01  # cm


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reference", type=Path, default=DEFAULT_REFERENCE)
    ap.add_argument("--generated", type=int, default=50)
    ap.add_argument("--seed", type=int, default=2025)
    ap.add_argument("--out", type=Path, default=None, help="keep the exports here")
    ap.add_argument("--formats", default="dxf,svg,pdf,glb,obj", help="comma-separated subset")
    args = ap.parse_args()
    one_core()
    garments = []
    examples = args.reference / "garmentcode" / "examples"
    if examples.is_dir():
        garments += [
            (p.name.removesuffix("_specification.json"), load_pattern(p))
            for p in sorted(examples.glob("*.json"))
        ]
    else:
        print(f"note: {examples} not found; generated garments only", file=sys.stderr)
    garments += [(g.id, g.pattern) for g in generate(args.generated, seed=args.seed)]
    body = body_mesh()
    out = args.out or Path(tempfile.mkdtemp(prefix="bench_export_"))
    worst = {
        "dxf_sew_cm": 0.0,
        "dxf_cut_cm": 0.0,
        "svg_sew_cm": 0.0,
        "pdf_square_cm": 0.0,
        "mesh_area": 0.0,
    }
    seconds: dict[str, list[float]] = {}
    failures, pages = [], []
    for name, pattern in garments:
        for allowance in (0.0, 1.0):
            marked = pieces(pattern, allowance)
            tag = f"{name}_sa{allowance:g}"
            for fmt in args.formats.split(","):
                if fmt in ("glb", "obj") and allowance:
                    continue  # 3D has no seam allowance
                t = time.perf_counter()
                path = export_pattern(
                    pattern,
                    out / f"{tag}.{fmt}",
                    seam_allowance=allowance,
                    body=body if fmt in ("glb", "obj") else None,
                )
                seconds.setdefault(fmt, []).append(time.perf_counter() - t)
                if fmt == "dxf":
                    r = verify.check_dxf(pattern, marked, path, allowance)
                    worst["dxf_sew_cm"] = max(worst["dxf_sew_cm"], r["sew_deviation_cm"])
                    worst["dxf_cut_cm"] = max(worst["dxf_cut_cm"], r["cut_allowance_error_cm"])
                    ok = (
                        not r["missing"]
                        and r["sew_deviation_cm"] <= TOL
                        and r["cut_allowance_error_cm"] <= TOL
                    )
                elif fmt == "svg":
                    r = verify.check_svg(pattern, marked, path)
                    worst["svg_sew_cm"] = max(worst["svg_sew_cm"], r["sew_deviation_cm"])
                    ok = (
                        not r["missing"]
                        and r["sew_deviation_cm"] <= TOL
                        and abs(r["mm_per_unit"] - 10) < 1e-3
                    )
                elif fmt == "pdf":
                    r = verify.check_pdf(path)
                    sq = r["test_square_cm"]
                    err = max(abs(sq[0] - 10), abs(sq[1] - 10)) if sq else float("inf")
                    worst["pdf_square_cm"] = max(worst["pdf_square_cm"], err)
                    pages.append(r["pages"])
                    r = {k: v for k, v in r.items() if k != "cover_text"}
                    ok = err <= 1e-3
                else:
                    r = verify.check_mesh(pattern, path, True)
                    worst["mesh_area"] = max(worst["mesh_area"], r["max_area_error"])
                    ok = not r["missing"] and r["body"] and r["max_area_error"] < 0.01
                if not ok:
                    failures.append(
                        {"garment": name, "format": fmt, "allowance": allowance, "figures": r}
                    )
        print(f"{name}: {len(pattern.panels)} panels, failures so far {len(failures)}", flush=True)
    figures = {
        "garments": len(garments),
        "failures": failures,
        "worst": worst,
        "pdf_pages_a4": {
            "min": min(pages),
            "median": sorted(pages)[len(pages) // 2],
            "max": max(pages),
        }
        if pages
        else None,
        "seconds_per_export": {k: round(sum(v) / len(v), 3) for k, v in seconds.items()},
        "out": str(out),
    }
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
