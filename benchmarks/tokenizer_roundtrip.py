"""What a token round trip keeps, measured on the 1,500 reference patterns.

Every pattern is encoded and decoded twice, with and without the decoder's
restoration (GarmentCode's panel order, seam labels and ``right_wrong`` flags,
``tok.decode(..., restore=...)``), and compared with the original:

- kept: the panel set, each panel's edge kinds, the stitches (as pairs of
  sides), the placed geometry (largest distance between a vertex placed in 3D by
  the original and by the decoded panel, cm), curvature (largest difference of
  a relative control coordinate or of an arc radius), rotation (largest angle
  between the two rotations, degrees);
- rewritten: panels whose vertex 0 was not at the origin (the decoded one always
  is), panels whose Euler triple changed numbers while keeping its matrix;
- restored or not: ``panel_order``, edge labels (right / wrong / missing) and
  ``right_wrong`` flags.

The last line is one JSON object.

    python benchmarks/tokenizer_roundtrip.py [--reference ../shared/reference]
"""

from __future__ import annotations

import json
import sys
import time
from collections import Counter

import numpy as np

from _reference import parser, specification_texts
from aipparel.pattern import load_pattern
from aipparel.pattern.placement import rotation_angle_between, to_world
from aipparel.tokenizer import PatternTokenizer, build_text_tokenizer


def _curvature_error(a, b) -> float:
    ca, cb = a.curvature, b.curvature
    if ca is None:
        return 0.0
    if ca.type == "circle":
        return (
            abs(float(ca.radius) - float(cb.radius))
            + float((ca.large_arc, ca.right) != (cb.large_arc, cb.right)) * 1e9
        )
    if ca.type == "quadratic":
        return float(np.abs(np.subtract(ca.control, cb.control)).max())
    return float(np.abs(np.subtract(ca.control1 + ca.control2, cb.control1 + cb.control2)).max())


def compare(original, decoded, tally: Counter, worst: dict, tag: str) -> None:
    tally[f"{tag}.patterns"] += 1
    same_panels = set(decoded.panels) == set(original.panels)
    tally[f"{tag}.same_panels"] += same_panels
    pairs = lambda p: {s.key()[0] for s in p.stitches}  # noqa: E731
    tally[f"{tag}.same_stitches"] += pairs(decoded) == pairs(original)
    tally[f"{tag}.same_panel_order"] += tuple(decoded.ordered_panel_names()) == tuple(
        original.ordered_panel_names()
    )
    if not same_panels:
        return
    kinds = True
    for name, a in original.panels.items():
        b = decoded.panels[name]
        tally[f"{tag}.panels"] += 1
        kinds &= [e.kind for e in a.edges] == [e.kind for e in b.edges]
        va, vb = np.asarray(a.vertices, float), np.asarray(b.vertices, float)
        worst["placed_cm"] = max(
            worst["placed_cm"], float(np.abs(to_world(a, va) - to_world(b, vb)).max())
        )
        worst["rotation_deg"] = max(
            worst["rotation_deg"], rotation_angle_between(a.rotation, b.rotation)
        )
        tally[f"{tag}.vertex0_moved"] += bool(np.any(va[0] != 0))
        tally[f"{tag}.euler_rewritten"] += bool(
            np.abs(np.subtract(a.rotation, b.rotation)).max() > 1e-9
        )
        for ea, eb in zip(a.edges, b.edges, strict=False):
            worst["curvature"] = max(worst["curvature"], _curvature_error(ea, eb))
            tally[f"{tag}.edges"] += 1
            if ea.label is not None:
                tally[f"{tag}.labels"] += 1
                if eb.label == ea.label:
                    tally[f"{tag}.labels_restored"] += 1
            if eb.label is not None and eb.label != ea.label:
                tally[f"{tag}.labels_wrong"] += 1
    tally[f"{tag}.same_edge_kinds"] += kinds
    flags = {s.key()[0]: s.right_wrong for s in original.stitches}
    for s in decoded.stitches:
        want = flags.get(s.key()[0])
        if want:
            tally[f"{tag}.right_wrong_restored"] += s.right_wrong
        elif s.right_wrong:
            tally[f"{tag}.right_wrong_wrong"] += 1
    tally[f"{tag}.right_wrong"] += sum(flags.values())
    tally[f"{tag}.stitches"] += len(original.stitches)


def main() -> None:
    args = parser(__doc__, repeat=1).parse_args()
    texts = specification_texts(args.reference)
    tok = PatternTokenizer(build_text_tokenizer())
    tally: Counter = Counter()
    worst = {"placed_cm": 0.0, "rotation_deg": 0.0, "curvature": 0.0}
    t0 = time.perf_counter()
    for k, text in enumerate(texts):
        original = load_pattern(text)
        enc = tok.encode(original)
        for tag, restore in (("restored", True), ("bare", False)):
            compare(original, tok.decode(enc.ids, enc.params, restore=restore).pattern, tally, worst, tag)  # fmt: skip
        if (k + 1) % 300 == 0:
            print(f"{k + 1}/{len(texts)} patterns", file=sys.stderr)
    seconds = time.perf_counter() - t0
    for tag in ("restored", "bare"):
        t = {k.split(".", 1)[1]: v for k, v in tally.items() if k.startswith(tag + ".")}
        print(
            f"{tag:>9}: panels/stitches/edge kinds same in {t['same_panels']}/{t['same_stitches']}/"
            f"{t['same_edge_kinds']} of {t['patterns']}; panel_order {t['same_panel_order']}; "
            f"edge labels {t.get('labels_restored', 0)} of {t['labels']} restored, "
            f"{t.get('labels_wrong', 0)} wrong; right_wrong {t.get('right_wrong_restored', 0)} "
            f"of {t['right_wrong']}, {t.get('right_wrong_wrong', 0)} wrong"
        )
    print(
        f"placed vertices within {worst['placed_cm']:.2e} cm, curvature within "
        f"{worst['curvature']:.2e}, rotations within {worst['rotation_deg']:.2e} deg; "
        f"{seconds:.1f} s"
    )
    figures = {k: v for k, v in sorted(tally.items())}
    print(json.dumps({**figures, **{f"max_{k}": v for k, v in worst.items()}, "seconds": round(seconds, 1)}))  # fmt: skip


if __name__ == "__main__":
    main()
