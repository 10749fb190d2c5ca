"""``make demo``: the most complete job the project can run on its shipped defaults.

Today: build a flared skirt with a waistband in code, validate it, save its
GarmentCode specification, render it flat (SVG + PNG) and placed in 3D (front and
back PNG), and tokenize it as the model reads it, decoding and scoring the round
trip. Later stages (generator, trained model) extend this job.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

from aipparel.pattern.spec import Circle, Edge, Panel, Pattern, Quadratic, Stitch, StitchSide
from aipparel.pattern.validate import is_valid, summarize, validate


def _hem_radius(chord: float, sagitta: float) -> float:
    """Radius of the circle whose arc over ``chord`` rises ``sagitta``."""
    return chord * chord / (8 * sagitta) + sagitta / 2


def flared_skirt(
    waist: float = 72.0,
    length: float = 60.0,
    flare: float = 14.0,
    waist_height: float = 104.0,
    band: float = 4.0,
) -> Pattern:
    """A two-panel flared skirt with a two-panel waistband, in GarmentCode's conventions.

    ``waist`` is the full waist girth (cm), ``flare`` the extra half-width each panel
    gains at the hem, ``waist_height`` the height of the waist above the floor.
    """
    ww = waist / 4  # half of one panel's waist width
    hw = ww + flare  # half of one panel's hem width
    sag = 0.04 * 2 * hw

    def skirt(name: str, z: float, ry: float, tx: float) -> Panel:
        vertices = ((0.0, 0.0), (2 * hw, 0.0), (hw + ww, length), (hw - ww, length))
        edges = (
            Edge(0, 1, Circle(_hem_radius(2 * hw, sag), False, True), "lower_interface"),
            Edge(1, 2),
            Edge(2, 3, Quadratic((0.5, 0.04))),
            Edge(3, 0),
        )
        return Panel(name, vertices, edges, (tx, waist_height - length, z), (0.0, ry, 0.0), "leg")

    w = 2 * ww * 1.01  # a little ease over the waist seam

    def waistband(name: str, z: float, ry: float, tx: float) -> Panel:
        vertices = ((0.0, 0.0), (w, 0.0), (w, band), (0.0, band))
        dip = 0.04 * 2 * ww / w  # follows the skirt's curved waist
        edges = (
            Edge(0, 1, Quadratic((0.5, -dip))),
            Edge(1, 2),
            Edge(2, 3, Quadratic((0.5, dip))),
            Edge(3, 0),
        )
        return Panel(name, vertices, edges, (tx, waist_height, z), (0.0, ry, 0.0), "body")

    panels = {
        "skirt_front": skirt("skirt_front", 15.0, 0.0, -hw),
        "skirt_back": skirt("skirt_back", -15.0, 180.0, hw),
        "wb_front": waistband("wb_front", 16.0, 0.0, -w / 2),
        "wb_back": waistband("wb_back", -16.0, 180.0, w / 2),
    }

    def st(a: str, i: int, b: str, j: int) -> Stitch:
        return Stitch(StitchSide(a, i), StitchSide(b, j))

    stitches = (
        st("skirt_front", 1, "skirt_back", 3),  # side seams
        st("skirt_front", 3, "skirt_back", 1),
        st("wb_front", 0, "skirt_front", 2),  # waistband onto the waist
        st("wb_back", 0, "skirt_back", 2),
        st("wb_front", 1, "wb_back", 3),  # waistband side seams
        st("wb_front", 3, "wb_back", 1),
    )
    return Pattern(panels, stitches, ("wb_front", "wb_back", "skirt_front", "skirt_back"))


def _tokenize(pattern: Pattern, path: Path, echo: Callable[[str], None]) -> Path:
    """Tokenize the pattern as the model reads it, decode it back and score the round trip."""
    import logging
    import os

    os.environ.setdefault("TRANSFORMERS_VERBOSITY", "error")
    logging.getLogger("transformers").setLevel(logging.ERROR)
    from aipparel.evaluate import compare
    from aipparel.tokenizer import PatternTokenizer, build_text_tokenizer

    tok = PatternTokenizer(build_text_tokenizer())
    enc = tok.encode(pattern)
    decoded = tok.decode(enc.ids, enc.params)
    m = compare(decoded.pattern, pattern, "name")
    echo(
        f"tokenized: {len(enc)} tokens; decoded back with {len(decoded.problems)} problems, "
        f"panel L2 {m.panel_l2:.2g} cm, stitches {m.stitch_acc:.0%}"
    )
    path.write_text(tok.to_text(enc.ids) + "\n", encoding="utf-8")
    return path


def run_demo(out: Path, echo: Callable[[str], None] = print) -> dict[str, Path]:
    from aipparel.pattern.render import render_file

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    echo("building a flared skirt with a waistband in code")
    pattern = flared_skirt()
    findings = validate(pattern)
    counts = summarize(findings)
    echo(f"validated: {'valid' if is_valid(findings) else 'INVALID'}, findings {counts or 'none'}")
    written = {"specification": pattern.save(out / "skirt_specification.json")}
    (out / "skirt_findings.json").write_text(
        json.dumps([f.to_dict() for f in findings], indent=2) + "\n"
    )
    written["findings"] = out / "skirt_findings.json"
    written["flat_svg"] = render_file(
        pattern, out / "skirt_flat.svg", view="flat", names=True, stitches=True
    )
    written["flat_png"] = render_file(
        pattern, out / "skirt_flat.png", view="flat", names=True, stitches=True
    )
    written["front_png"] = render_file(pattern, out / "skirt_front.png", view="front")
    written["back_png"] = render_file(pattern, out / "skirt_back.png", view="back")
    written["tokens"] = _tokenize(pattern, out / "skirt_tokens.txt", echo)
    for key, path in written.items():
        echo(f"  {key:14s} {path}")
    echo(f"outputs are in {out.resolve()}")
    return written
