"""``make demo``: the most complete job the project can run on its shipped defaults.

Build a flared skirt with a waistband in code, validate it, save its GarmentCode
specification, render it flat (SVG + PNG) and placed in 3D (front and back PNG),
and tokenize it as the model reads it, decoding and scoring the round trip. Then,
with the shipped model (``models/aipparel-small``), generate a garment from a
sentence, one from a picture of a test-split garment made here, and edit the
first with an instruction.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

from aipparel.pattern.spec import (
    Circle,
    Edge,
    Panel,
    Pattern,
    Quadratic,
    Stitch,
    StitchSide,
    from_spec,
)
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
    made = run_model_demo(out, echo)
    if made:
        for key, path in made.items():
            echo(f"  {key:22s} {path}")
        written.update(made)
    echo(f"outputs are in {out.resolve()}")
    return written


DEMO_TEXT = "A fitted sleeveless dress with a round neckline and a knee-length flared skirt"
DEMO_EDIT = "Make the skirt longer, down to the ankles."


def picture_of_a_test_garment(max_attempts: int = 400) -> tuple[str, bytes, Pattern]:
    """(id, front picture, pattern) of the first garment that ``aipparel data
    build --seed 0`` would put in its test split and that has a bottom (so that
    the picture shows a whole garment), made here from its design."""
    import numpy as np

    from aipparel.data.dataset import make_sample, sampled_id, split_of
    from aipparel.garments import DesignSpace
    from aipparel.garments.builder import GarmentError
    from aipparel.garments.sampling import sample

    space = DesignSpace.default()
    for attempt in range(max_attempts):
        gid = sampled_id(0, attempt)
        if split_of(gid) != "test":
            continue
        design = sample(space, np.random.default_rng([0, attempt]))
        try:
            row, _ = make_sample(design, garment_id=gid, seed=0, editor=None)
        except GarmentError:
            continue
        if row.front_png and any(
            n.startswith(("skirt", "pant")) for n in row.specification["pattern"]["panels"]
        ):
            return gid, row.front_png, from_spec(row.specification)
    raise RuntimeError("no test-split garment with a bottom among the first attempts")


def run_model_demo(
    out: Path, echo: Callable[[str], None] = print, model=None
) -> dict[str, Path] | None:
    """With the shipped model (or ``model``): a garment from a sentence, one from a
    picture of a test-split garment made here, and the first edited by an
    instruction. None (and a note) when no model is there."""
    from aipparel.model.pipeline import (
        GenerateError,
        generate,
        load_model,
        model_path,
        write_outputs,
    )

    try:
        m = load_model(model)
    except GenerateError as err:
        echo(f"no trained model ({err}); train one with `aipparel train configs/default_cpu.yaml`")
        return None
    out = Path(out)
    written: dict[str, Path] = {}
    echo(f"generating with {model_path(model)}")
    echo(f"from a sentence: {DEMO_TEXT!r}")
    (first,) = generate(DEMO_TEXT, model=m)
    written.update({f"text_{k}": v for k, v in write_outputs(first, out, "from_text").items()})
    gid, png, truth = picture_of_a_test_garment()
    picture = out / "demo_picture.png"
    picture.write_bytes(png)
    echo(f"from a picture of test-split garment {gid} ({picture})")
    (second,) = generate(image=picture, model=m)
    written.update({f"image_{k}": v for k, v in write_outputs(second, out, "from_picture").items()})
    echo(f"editing the first: {DEMO_EDIT!r}")
    (third,) = generate(pattern=first.pattern, instruction=DEMO_EDIT, model=m)
    written.update({f"edit_{k}": v for k, v in write_outputs(third, out, "edited").items()})
    for r, what in ((first, "from text"), (second, "from the picture"), (third, "edited")):
        echo(f"  {what}: {len(r.pattern.panels)} panels, {'valid' if r.valid else 'INVALID'}")
    return written
