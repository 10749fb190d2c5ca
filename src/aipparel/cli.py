"""The ``aipparel`` command line.

Every command answers bad input with one line naming the file and the JSON path
of the fault, and a non-zero exit: 1 for an invalid pattern, 2 for a file that
cannot be read or an impossible option. Never a traceback.
"""

from __future__ import annotations

import json
import os
import sys
from enum import StrEnum
from pathlib import Path

import typer
from typer.exceptions import TyperException

from aipparel.pattern.errors import SpecError

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="AIpparel: sewing patterns (GarmentCode specification JSON) from the command line.",
)

EXIT_INVALID = 1  # the input was read and is not a valid pattern
EXIT_UNREADABLE = 2  # bad input or usage: a missing or broken file, an impossible value
EXIT_CRASH = 3  # a fault of aipparel itself (the traceback goes to a file)


def _show_version(value: bool) -> None:
    if value:
        from importlib.metadata import PackageNotFoundError, version

        try:
            typer.echo(f"aipparel {version('aipparel')}")
        except PackageNotFoundError:
            typer.echo("aipparel (not installed)")
        raise typer.Exit(0)


@app.callback()
def _root(
    version: bool = typer.Option(
        False, "--version", callback=_show_version, is_eager=True, help="print the version and exit"
    ),
) -> None:
    """AIpparel: sewing patterns (GarmentCode specification JSON) from the command line."""


def _fail(message: str, code: int = EXIT_UNREADABLE) -> None:
    typer.echo(f"error: {' '.join(message.splitlines())}", err=True)
    raise typer.Exit(code)


class View(StrEnum):
    flat = "flat"
    front = "front"
    back = "back"


@app.command()
def validate(
    spec: Path = typer.Argument(..., help="GarmentCode specification JSON"),
    as_json: bool = typer.Option(False, "--json", help="print the findings as one JSON object"),
) -> None:
    """Check that a pattern can be sewn: exit 0 valid (warnings allowed), 1 invalid, 2 unreadable."""
    from aipparel.pattern.spec import load_pattern
    from aipparel.pattern.validate import is_valid, summarize
    from aipparel.pattern.validate import validate as run_validation

    try:
        pattern = load_pattern(spec, check=False)
    except SpecError as err:
        _fail(str(err))
    findings = run_validation(pattern)
    valid = is_valid(findings)
    if as_json:
        typer.echo(
            json.dumps(
                {
                    "file": str(spec),
                    "valid": valid,
                    "errors": sum(f.severity == "error" for f in findings),
                    "warnings": sum(f.severity == "warning" for f in findings),
                    "counts": summarize(findings),
                    "findings": [f.to_dict() for f in findings],
                }
            )
        )
    else:
        for f in findings:
            typer.echo(f"{spec}: {f}")
        n_err = sum(f.severity == "error" for f in findings)
        n_warn = len(findings) - n_err
        status = "valid" if valid else "INVALID"
        typer.echo(
            f"{spec}: {status}: {len(pattern.panels)} panels, {len(pattern.stitches)} stitches, {n_err} errors, {n_warn} warnings"
        )
    if not valid:
        raise typer.Exit(EXIT_INVALID)


def _load_valid(spec: Path):
    """Load for commands that need a usable pattern: unreadable -> 2, invalid -> 1."""
    from aipparel.pattern.spec import load_pattern
    from aipparel.pattern.validate import validate as run_validation

    try:
        pattern = load_pattern(spec, check=False)
    except SpecError as err:
        _fail(str(err))
    errors = [f for f in run_validation(pattern) if f.severity == "error"]
    if errors:
        first = errors[0]
        more = f" (and {len(errors) - 1} more errors)" if len(errors) > 1 else ""
        _fail(f"{spec}: {first.path}: {first.message}{more}", EXIT_INVALID)
    return pattern


@app.command()
def render(
    spec: Path = typer.Argument(..., help="GarmentCode specification JSON"),
    out: Path = typer.Option(..., "-o", "--out", help="output file, .svg or .png"),
    names: bool = typer.Option(False, "--names", help="write each panel's name on it"),
    stitches: bool = typer.Option(
        False, "--stitches", help="mark stitched edge pairs with matching colours and numbers"
    ),
    view: View = typer.Option(
        View.flat,
        "--view",
        help="flat: panels laid out as cut; front/back: panels placed in 3D, projected",
    ),
    width: int = typer.Option(1200, "--width", help="PNG width in pixels", min=64, max=8000),
    markings: bool = typer.Option(
        False,
        "--markings",
        help="flat view: grain lines, notches, edge numbers (as validate reports them), piece names and cut counts",
    ),
    force: bool = typer.Option(
        False,
        "--force",
        help="draw an invalid pattern with its faults in red instead of refusing it",
    ),
) -> None:
    """Draw a pattern to SVG or PNG."""
    suffix = out.suffix.lower()
    if suffix not in (".svg", ".png"):
        _fail(f"{out}: unknown output format {suffix or '(none)'!r}; use .svg or .png")
    faults = None
    if force:
        from aipparel.pattern.spec import load_pattern
        from aipparel.pattern.validate import validate as run_validation

        try:
            pattern = load_pattern(spec, check=False)
        except SpecError as err:
            _fail(str(err))
        faults = [f for f in run_validation(pattern) if f.severity == "error"]
    else:
        pattern = _load_valid(spec)
    from aipparel.pattern.render import render_file

    try:
        written = render_file(
            pattern,
            out,
            view=view.value,
            names=names,
            stitches=stitches,
            width=width,
            markings=markings,
            faults=faults,
        )
    except OSError as err:
        _fail(f"{out}: cannot write: {err.strerror or err}")
    except (ValueError, IndexError) as err:  # a pattern too broken to draw even with --force
        _fail(f"{spec}: cannot draw: {err}", EXIT_INVALID)
    note = f" ({len(faults)} faults drawn in red)" if faults else ""
    typer.echo(f"wrote {written}{note}")


class ExportFormat(StrEnum):
    dxf = "dxf"
    pdf = "pdf"
    svg = "svg"
    glb = "glb"
    obj = "obj"


class Paper(StrEnum):
    a4 = "a4"
    letter = "letter"
    a0 = "a0"
    plotter = "plotter"


class Corners(StrEnum):
    mitre = "mitre"
    square = "square"


@app.command()
def export(
    spec: Path = typer.Argument(..., help="GarmentCode specification JSON"),
    to: ExportFormat = typer.Option(
        None,
        "--to",
        help="dxf (AAMA/ASTM CAD), pdf (print at 1:1), svg (1:1), glb or obj (3D); default: the suffix of -o",
    ),
    out: Path = typer.Option(..., "-o", "--out", help="output file"),
    seam_allowance: float = typer.Option(
        1.0, "--seam-allowance", help="cm added outside the sew line for the cut line (0 for none)"
    ),
    corners: Corners = typer.Option(Corners.mitre, "--corners", help="seam allowance corners"),
    paper: Paper = typer.Option(
        Paper.a4, "--paper", help="pdf: a4 or letter tiles, a0 sheets, or one plotter sheet"
    ),
    body: str = typer.Option(
        "mean_all", "--body", help="glb/obj: the body mesh beside the garment ('none' for no body)"
    ),
    draped: bool = typer.Option(
        False, "--draped", help="glb/obj: the garment draped on the body (aipparel drape)"
    ),
) -> None:
    """Export a pattern for CAD (DXF), printing (PDF, SVG) or 3D (GLB, OBJ)."""
    fmt = to.value if to is not None else out.suffix.lower().lstrip(".")
    if fmt not in [f.value for f in ExportFormat]:
        _fail(
            f"{out}: cannot tell the format from the suffix {out.suffix or '(none)'!r}; pass --to dxf|pdf|svg|glb|obj"
        )
    if not 0 <= seam_allowance <= 10:
        _fail(f"--seam-allowance: {seam_allowance:g} cm is outside 0 to 10 cm")
    if draped and fmt not in ("glb", "obj"):
        _fail(f"--draped: only for glb or obj, not {fmt}")
    pattern = _load_valid(spec)
    if draped:
        from aipparel.drape.output import write_draped

        result = _run_drape(pattern, str(spec), "mean_all" if body.lower() == "none" else body)
        try:
            written = write_draped(result, out, body=body.lower() != "none")
        except OSError as err:
            _fail(f"{out}: cannot write: {err.strerror or err}")
        r = result.report
        typer.echo(
            f"wrote {written} (drape {'sound' if r.sound else 'NOT SOUND: ' + '; '.join(r.reasons)})"
        )
        return
    mesh = None
    if fmt in ("glb", "obj") and body.lower() != "none":
        from aipparel.garments.body import BodyError, body_mesh

        try:
            mesh = body_mesh(body)
        except BodyError as err:
            _fail(f"--body: {err}")
    from aipparel.pattern.export import export_pattern

    try:
        written = export_pattern(
            pattern,
            out,
            to=fmt,
            seam_allowance=seam_allowance,
            corners=corners.value,
            paper=paper.value,
            body=mesh,
            title=spec.name.removesuffix("_specification.json").removesuffix(".json"),
        )
    except OSError as err:
        _fail(f"{out}: cannot write: {err.strerror or err}")
    typer.echo(f"wrote {written}")


@app.command()
def tokenize(
    inputs: list[Path] = typer.Argument(
        ..., help="specification files, folders or JSON Lines (.jsonl, .jsonl.gz)"
    ),
    stats: bool = typer.Option(
        False, "--stats", help="tokens per pattern for each scheme instead of the token text"
    ),
    as_json: bool = typer.Option(False, "--json", help="with --stats: one JSON object"),
    tokenizer: Path | None = typer.Option(
        None, "--tokenizer", help="a Hugging Face tokenizer folder (default: the built-in one)"
    ),
) -> None:
    """Tokenize patterns: print their AIpparel token text, or with --stats the token counts
    of the AIpparel, no-regression and DressCode schemes."""
    from aipparel.pattern.collection import read_records
    from aipparel.pattern.spec import load_pattern

    _quiet_transformers()
    from aipparel.tokenizer.text import build_text_tokenizer, load_text_tokenizer

    if tokenizer is not None:
        try:
            load_text_tokenizer(tokenizer)
        except (OSError, ValueError) as err:
            _fail(f"{tokenizer}: cannot load a tokenizer: {' '.join(str(err).split())[:200]}")

    def factory():
        return load_text_tokenizer(tokenizer) if tokenizer is not None else build_text_tokenizer()

    patterns = []
    try:
        for rec in read_records(inputs):
            try:
                patterns.append((rec.id, load_pattern(rec.spec)))
            except SpecError as err:
                _fail(f"{rec.source}: {err}")
    except SpecError as err:
        _fail(str(err))
    if not patterns:
        _fail(
            f"{' '.join(map(str, inputs))}: no specification found (no .json file, no JSON Lines row)"
        )
    if not stats:
        from aipparel.tokenizer.commands import EncodeError, PatternTokenizer

        tok = PatternTokenizer(factory())
        for pid, pattern in patterns:
            try:
                enc = tok.encode(pattern)
            except EncodeError as err:
                _fail(f"{pid}: {err}")
            typer.echo(f"{_one_field(pid)}\t{len(enc)}\t{_one_field(tok.to_text(enc.ids))}")
        return
    from aipparel.tokenizer.report import SCHEMES, token_lengths

    with _ProgressBar("tokenizing") as bar:
        bar.start(len(patterns))
        result = token_lengths((p for _, p in patterns), factory, bar.advance)
    if as_json:
        typer.echo(json.dumps(result))
        return
    typer.echo(f"{len(patterns)} patterns, tokens per pattern")
    typer.echo(f"{'scheme':15s} {'mean':>9s} {'median':>8s} {'p95':>8s} {'max':>7s} {'count':>6s}")
    for key in SCHEMES:
        r = result[key]
        if r["count"] == 0:
            typer.echo(f"{key:15s} {'-':>9s} (no pattern expressible)")
            continue
        typer.echo(
            f"{key:15s} {r['mean']:9.1f} {r['median']:8.1f} {r['p95']:8.1f} {r['max']:7d} {r['count']:6d}"
        )


def _one_field(text: str) -> str:
    """Backslash-escape what would break a tab-separated line."""
    return text.replace("\\", "\\\\").replace("\t", "\\t").replace("\n", "\\n").replace("\r", "\\r")


def _quiet_transformers() -> None:
    """transformers warns on import when torch is absent; tokenizers need no torch."""
    import logging
    import os

    os.environ.setdefault("TRANSFORMERS_VERBOSITY", "error")
    logging.getLogger("transformers").setLevel(logging.ERROR)


class _ProgressBar:
    """A transient progress bar on stderr: ``start(total)``, then ``advance()``."""

    def __init__(self, what: str):
        from rich.progress import Progress

        self.what = what
        self.progress = Progress(transient=True, console=_stderr_console())
        self.task = None

    def __enter__(self):
        self.progress.start()
        return self

    def __exit__(self, *exc):
        self.progress.stop()
        return False

    def start(self, total: int) -> None:
        self.task = self.progress.add_task(self.what, total=total)

    def advance(self) -> None:
        if self.task is not None:
            self.progress.advance(self.task)


def _body_option(body: Path | None) -> dict | None:
    """The measurements of ``--body FILE`` (None for the default body)."""
    from aipparel.garments.body import BodyError, load_body

    if body is None:
        return None
    try:
        return load_body(body)
    except BodyError as err:
        _fail(str(err))


def _stderr_console():
    from rich.console import Console

    return Console(stderr=True)


class SampleFormat(StrEnum):
    folders = "folders"
    jsonl = "jsonl"


@app.command()
def sample(
    num: int = typer.Option(..., "--num", help="how many garments to write"),
    seed: int = typer.Option(
        0, "--seed", help="random seed (the same seed gives the same garments)"
    ),
    out: Path = typer.Option(..., "--out", help="output folder (folders) or .jsonl file (jsonl)"),
    fmt: SampleFormat | None = typer.Option(
        None,
        "--format",
        help="folders: GarmentCodeData's layout; jsonl: one file (default: jsonl for a .jsonl --out, else folders)",
    ),
    body: Path | None = typer.Option(
        None, "--body", help="body measurements YAML (GarmentCode's schema); default mean_all"
    ),
    garmentcode_fits: bool = typer.Option(
        False,
        "--garmentcode-fits",
        help="solve the sleeve and hood fits with GarmentCode's own numerics (slower, closer)",
    ),
) -> None:
    """Sample random designs from GarmentCode's design space and build their
    sewing patterns; designs the builder refuses are drawn again and counted."""
    import contextlib

    from aipparel.garments.builder import GarmentError
    from aipparel.garments.builder.operators import garmentcode_fits as exact_fits
    from aipparel.garments.generate import Tally, generate, write_folders, write_jsonl

    if num < 1:
        _fail(f"--num: must be at least 1, got {num}")
    if fmt is None:
        fmt = SampleFormat.jsonl if out.suffix.lower() == ".jsonl" else SampleFormat.folders
    if fmt is SampleFormat.folders and out.suffix.lower() == ".jsonl":
        _fail(
            f"{out}: --format folders writes a folder; drop the .jsonl suffix or use --format jsonl"
        )
    if fmt is SampleFormat.jsonl and out.suffix.lower() != ".jsonl":
        _fail(f"{out}: --format jsonl writes one .jsonl file; give a path ending in .jsonl")
    if fmt is SampleFormat.folders and out.exists() and not out.is_dir():
        _fail(f"{out}: exists and is not a folder")
    measurements = _body_option(body)
    tally = Tally()
    writer = write_folders if fmt is SampleFormat.folders else write_jsonl
    fits = exact_fits() if garmentcode_fits else contextlib.nullcontext()
    try:
        with fits, _ProgressBar("sampling garments") as bar:
            bar.start(num)
            count = writer(
                generate(num, seed, body=measurements, tally=tally), out, progress=bar.advance
            )
    except GarmentError as err:
        _fail(err.reason)
    except OSError as err:
        _fail(f"{out}: cannot write: {err.strerror or err}")
    refused = tally.attempts - tally.accepted
    typer.echo(
        f"wrote {count} garments to {out} ({tally.attempts} designs drawn, {refused} refused)"
    )
    for reason, n in tally.reasons.most_common():
        typer.echo(f"  {n:6d}  {n / tally.attempts:6.1%}  {reason}")


@app.command()
def demo(
    out: Path = typer.Option(Path("out/demo"), "--out", help="folder for the outputs"),
) -> None:
    """The main job on shipped defaults: build a pattern, validate it, save and render it."""
    from aipparel.demo import run_demo

    try:
        run_demo(out, echo=typer.echo)
    except OSError as err:
        _fail(f"{out}: cannot write: {err.strerror or err}")


@app.command()
def evaluate(
    pred: Path = typer.Option(
        ...,
        "--pred",
        help="predictions: a folder of specification files (matched by file stem) or a JSON Lines file (matched by id)",
    ),
    gt: Path = typer.Option(..., "--gt", help="ground truth, in either form"),
    match: str | None = typer.Option(
        None,
        "--match",
        help="panel matching: name (default), position or hungarian; under --protocol paper, paper (default: panels listed by class, as the paper's tables) or paper-file (each file's panel_order)",
    ),
    protocol: str = typer.Option(
        "project",
        "--protocol",
        help="project (default: our metrics under --match) or paper (what the authors' evaluator computes, comparable with the paper's tables)",
    ),
    as_json: bool = typer.Option(False, "--json", help="print the report as one JSON object"),
    out: Path | None = typer.Option(None, "--out", help="also write the JSON report to this file"),
) -> None:
    """Score predicted patterns against ground truth with the paper's metrics
    (#Panel/#Edge Acc, Panel/Rot/Transl L2, #Stitch Acc, validity)."""
    from aipparel.evaluate.io import evaluate_sources, format_table, write_report
    from aipparel.evaluate.matching import POLICIES
    from aipparel.evaluate.metrics import PAPER_MATCHES, PROTOCOLS

    if protocol not in PROTOCOLS:
        _fail(f"--protocol: unknown metric protocol {protocol!r} (use {', '.join(PROTOCOLS)})")
    if protocol == "paper" and match is not None and match not in PAPER_MATCHES:
        _fail(
            "--match: the paper protocol has its own matching (by name for #Edge and "
            "#Stitch, by position for the rest): paper (panels listed by class) or "
            "paper-file (each file's panel_order)"
        )
    match = match or ("paper" if protocol == "paper" else "name")
    if protocol == "project" and match not in POLICIES:
        _fail(f"--match: unknown panel matching {match!r} (use {', '.join(POLICIES)})")
    if out is not None and out.suffix.lower() != ".json":
        _fail(f"{out}: the report is JSON; give a .json file")
    try:
        with _ProgressBar("evaluating") as bar:
            report = evaluate_sources(pred, gt, match, progress=bar, protocol=protocol)
    except SpecError as err:
        _fail(str(err))
    if out is not None:
        try:
            write_report(report, out)
        except OSError as err:
            _fail(f"{out}: cannot write: {err.strerror or err}")
    if as_json:
        typer.echo(json.dumps(report))
    else:
        typer.echo(format_table(report))
        if out is not None:
            typer.echo(f"wrote {out}")


@app.command("generate")
def generate_command(
    text: str | None = typer.Option(None, "--text", help="a description of the garment"),
    image: Path | None = typer.Option(None, "--image", help="a picture of the garment"),
    occasion: str | None = typer.Option(
        None, "--occasion", help="what it is for, e.g. 'a garden party'"
    ),
    pattern: Path | None = typer.Option(None, "--pattern", help="a specification to edit"),
    instruction: str | None = typer.Option(None, "--instruction", help="how to change --pattern"),
    model: Path | None = typer.Option(
        None, "--model", help="model folder (default: the shipped one)"
    ),
    num_samples: int = typer.Option(1, "--num-samples", help="patterns to draw (valid ones first)"),
    temperature: float | None = typer.Option(
        None, "--temperature", help="0: greedy (default for one sample; 0.7 for several)"
    ),
    seed: int = typer.Option(0, "--seed", help="sampling seed"),
    out: Path = typer.Option(Path("out/generate"), "--out", help="output folder"),
    name: str = typer.Option("garment", "--name", help="file name stem of the outputs"),
    drape: bool = typer.Option(
        False, "--drape", help="also simulate each pattern on the body (aipparel drape)"
    ),
    decoder_only: bool = typer.Option(
        False,
        "--decoder-only",
        help="the pattern decoder writes every pattern (no garment designer), as in the paper",
    ),
) -> None:
    """A sewing pattern from a sentence, a picture, both, an occasion, or a pattern
    and an edit instruction: specification, flat SVG and PNG, front and back
    pictures, validation findings and the prompt."""
    import warnings

    from aipparel.model.pipeline import GenerateError, generate, write_outputs

    if image is not None and not image.is_file():
        _fail(f"--image: {image}: no such file")
    if pattern is not None and not pattern.is_file():
        _fail(f"--pattern: {pattern}: no such file")
    if not name or any(c in name for c in "/\\\0"):
        _fail(f"--name: {name!r} is not a file name stem")
    warnings.simplefilter("ignore")
    try:
        results = generate(
            text,
            image=image,
            occasion=occasion,
            pattern=pattern,
            instruction=instruction,
            model=model,
            num_samples=num_samples,
            temperature=temperature,
            seed=seed,
            design=not decoder_only,
        )
    except GenerateError as err:
        _fail(str(err))
    for k, r in enumerate(results):
        stem = name if k == 0 else f"{name}_{k + 1}"
        try:
            paths = write_outputs(r, out, stem)
        except OSError as err:
            _fail(f"{out}: cannot write: {err.strerror or err}")
        state = "valid" if r.valid else "INVALID (see the findings)"
        typer.echo(f"{r.task}: {len(r.pattern.panels)} panels, {state}: {paths['specification']}")
        shown = ", ".join(str(p.name) for key, p in paths.items() if key != "specification")
        typer.echo(f"  also {shown} in {out}")
        if drape and not r.valid:
            typer.echo("  not draped: the pattern is not valid (aipparel drape takes valid ones)")
        elif drape:
            result = _run_drape(r.pattern, stem)
            try:
                _say_drape(result, _drape_files(result, out, stem, str(paths["specification"])))
            except OSError as err:
                _fail(f"{out}: cannot write: {err.strerror or err}")


def _drape_files(result, out: Path, stem: str, source: str | None = None) -> dict[str, Path]:
    """The drape's GLB, OBJ (+ MTL), front and back PNG and JSON report in ``out``."""
    from aipparel.data.images import draped_images
    from aipparel.drape.output import write_draped, write_report

    out.mkdir(parents=True, exist_ok=True)
    paths = {
        "glb": write_draped(result, out / f"{stem}_draped.glb"),
        "obj": write_draped(result, out / f"{stem}_draped.obj"),
    }
    pics = draped_images(result, size=512)
    for view in ("front", "back"):
        path = out / f"{stem}_draped_{view}.png"
        tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
        tmp.write_bytes(getattr(pics, view))
        os.replace(tmp, path)
        paths[view] = path
    extra = {"specification": source} if source else {}
    paths["report"] = write_report(result, out / f"{stem}_drape_report.json", extra)
    return paths


def _run_drape(pattern, label: str, body: str = "mean_all", **options):
    """Drape with progress lines on stderr; ``options`` override :class:`DrapeSettings`'
    defaults; bad settings or an unmeshable pattern -> exit 2."""
    from aipparel.drape import DrapeError, DrapeSettings, drape

    try:
        settings = DrapeSettings(**options)
    except ValueError as err:
        _fail(f"--resolution/--time-limit: {err}")

    def progress(phase: str, step: int, total: int) -> None:
        if step % 100 == 0:
            typer.echo(f"  {label}: {phase}, step {step} of at most {total}", err=True)

    typer.echo(
        f"{label}: draping (Newton VBD on the CPU; the first run compiles its kernels)", err=True
    )
    try:
        return drape(pattern, body=body, settings=settings, progress=progress, device="cpu")
    except DrapeError as err:
        _fail(f"{label}: {err}")


def _say_drape(result, paths: dict[str, Path]) -> None:
    r = result.report
    typer.echo(
        f"drape: {'sound' if r.sound else 'NOT SOUND'}: seam gap max {r.seam_gap_max:.2f} cm, "
        f"inside the body {r.inside_share * 100:.2f}%, stretch max {r.stretch_max:.2f}, "
        f"{r.steps} steps in {r.time_s:.0f} s"
    )
    for reason in r.reasons:
        typer.echo(f"  because {reason}")
    typer.echo(f"  wrote {paths['glb']}, {paths['obj'].name}, {paths['front'].name}, "
               f"{paths['back'].name}, {paths['report'].name}")  # fmt: skip


@app.command("drape")
def drape_command(
    spec: Path = typer.Argument(..., help="GarmentCode specification JSON"),
    out: Path = typer.Option(Path("out/drape"), "-o", "--out", help="output folder"),
    body: str = typer.Option("mean_all", "--body", help="the body mesh to drape on"),
    resolution: float = typer.Option(
        3.0, "--resolution", help="mesh edge length in cm (finer is slower)", min=0.5, max=20.0
    ),
    time_limit: float = typer.Option(
        300.0, "--time-limit", help="seconds the simulation may run", min=1.0
    ),
) -> None:
    """Simulate the pattern as a garment on a body: GLB and OBJ of the draped garment
    (the body as its own node), front and back pictures, and a JSON report. Exit 0
    when the drape is sound, 1 when it is not (the report says why)."""
    pattern = _load_valid(spec)
    stem = spec.name.removesuffix("_specification.json").removesuffix(".json") or "garment"
    result = _run_drape(pattern, str(spec), body, resolution=resolution, time_limit=time_limit)
    try:
        paths = _drape_files(result, out, stem, str(spec))
    except OSError as err:
        _fail(f"{out}: cannot write: {err.strerror or err}")
    _say_drape(result, paths)
    if not result.report.sound:
        raise typer.Exit(EXIT_INVALID)


@app.command("serve")
def serve_command(
    host: str = typer.Option("127.0.0.1", "--host", help="address to listen on"),
    port: int = typer.Option(8000, "--port", help="port", min=1, max=65535),
    model: Path | None = typer.Option(
        None, "--model", help="model folder (default: the shipped one)"
    ),
) -> None:
    """The web page and JSON API (http://HOST:PORT/, API docs at /docs)."""
    import socket

    if model is not None and not (model / "aipparel_config.json").is_file():
        _fail(f"--model: {model}: not a saved AIpparel model (no aipparel_config.json)")
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        try:
            probe.bind((host, port))
        except OSError as err:
            _fail(f"--host/--port: cannot listen on {host}:{port}: {err.strerror or err}")
    from aipparel.app.server import serve

    typer.echo(f"aipparel: serving on http://{host}:{port}/ (API docs at /docs); Ctrl-C stops")
    serve(host, port, model)


@app.command("evaluate-model")
def evaluate_model_command(
    model: Path | None = typer.Argument(
        None, help="a saved AIpparel model folder (leave out with --baseline)"
    ),
    data: Path = typer.Option(
        ..., "--data", help="a dataset folder written by `aipparel data build`"
    ),
    split: str = typer.Option("test", "--split", help="train, validation or test"),
    task: str = typer.Option(
        "all", "--task", help="text, occasion, image, image_text, edit or all"
    ),
    limit: int | None = typer.Option(None, "--limit", help="at most this many samples a task"),
    out: Path | None = typer.Option(
        None, "--out", help="report folder (default out/eval/<model or baseline>)"
    ),
    baseline: str | None = typer.Option(
        None, "--baseline", help="retrieval, copy-source or mean-garment instead of a model"
    ),
    batch_size: int = typer.Option(8, "--batch-size", help="prompts generated together"),
    max_new_tokens: int = typer.Option(1500, "--max-new-tokens", help="token budget a garment"),
    temperature: float = typer.Option(0.0, "--temperature", help="0: greedy"),
    seed: int = typer.Option(0, "--seed", help="sampling seed"),
    decoder_only: bool = typer.Option(
        False, "--decoder-only", help="the pattern decoder writes every pattern (no designer)"
    ),
    index_limit: int | None = typer.Option(
        None, "--index-limit", help="retrieval: index only the first N training garments"
    ),
    index_data: Path | None = typer.Option(
        None,
        "--index-data",
        help="retrieval, mean-garment: the built dataset whose train split they draw on (default --data; give the training build when --data is a separately built test set)",
    ),
    prompts: Path | None = typer.Option(
        None, "--prompts", help="also score hand-written prompts (JSON Lines with expectations)"
    ),
) -> None:
    """Generate for every sample of a split and task, write each prediction beside
    its ground truth, and report the paper's metrics under both protocols (or the
    same for a baseline)."""
    import warnings

    from aipparel.data.dataset import DatasetError, read_dataset
    from aipparel.evaluate import harness as H
    from aipparel.model.tasks import TASKS

    names = {"text": "description"}
    if task == "all":
        tasks = list(TASKS)
    elif names.get(task, task) in TASKS:
        tasks = [names.get(task, task)]
    else:
        _fail(f"--task: expected text, occasion, image, image_text, edit or all, got {task!r}")
    if split not in ("train", "validation", "test"):
        _fail(f"--split: expected train, validation or test, got {split!r}")
    if (model is None) == (baseline is None):
        _fail("give a model folder or --baseline NAME (one of them)")
    if baseline is not None and baseline not in H.BASELINES:
        _fail(f"--baseline: expected {', '.join(H.BASELINES)}, got {baseline!r}")
    for name, value in (("--limit", limit), ("--batch-size", batch_size),
                        ("--max-new-tokens", max_new_tokens), ("--index-limit", index_limit)):  # fmt: skip
        if value is not None and value < 1:
            _fail(f"{name}: must be at least 1, got {value}")
    if temperature < 0:
        _fail(f"--temperature: must be >= 0, got {temperature}")
    if not (data / "data").is_dir():
        _fail(f"{data}: not a built dataset (no data/ folder)")
    if prompts is not None and not prompts.is_file():
        _fail(f"--prompts: {prompts}: no such file")
    index_data = index_data or data
    if not (index_data / "data").is_dir():
        _fail(f"--index-data: {index_data}: not a built dataset (no data/ folder)")
    warnings.simplefilter("ignore")
    label = baseline or (model.name if model.name != "final" else model.parent.name)
    out = out or Path("out") / "eval" / label

    def say(msg: str) -> None:
        typer.echo(msg, err=True)

    try:
        if model is not None:
            from aipparel.model import AIpparelModel

            try:
                loaded = AIpparelModel.from_pretrained(model)
            except (OSError, ValueError) as err:
                _fail(f"{model}: cannot load the model: {err}")
            predictor = H.ModelPredictor(
                loaded,
                batch_size,
                max_new_tokens,
                temperature=temperature,
                seed=seed,
                design=not decoder_only,
            )
        elif baseline == "copy-source":
            predictor = H.CopySource()
        else:
            train_rows = list(read_dataset(index_data, split="train"))
            if baseline == "mean-garment":
                predictor = H.MeanGarment(train_rows)
            else:
                predictor = H.RetrievalBaseline(
                    train_rows, cache=index_data / ".features", index_limit=index_limit,
                    progress=say,
                )  # fmt: skip
        last = {}

        def progress(t: str, done: int, total: int) -> None:
            if done == total or done - last.get(t, -(10**9)) >= max(1, total // 10):
                say(f"{t}: {done}/{total}")
                last[t] = done

        extra = {}
        if prompts is not None:
            from aipparel.evaluate.prompts import score_prompts

            if model is None:
                _fail("--prompts needs a model (the baselines answer dataset samples)")
            say(f"scoring the prompts of {prompts}")
            extra["prompts"] = score_prompts(
                loaded, prompts, out / "prompts", seed=seed, max_new_tokens=max_new_tokens
            )
        result = H.evaluate_model(
            predictor, data, out, split=split, tasks=tasks, limit=limit,
            chunk=batch_size, progress=progress, label=label, extra=extra,
        )  # fmt: skip
    except (DatasetError, SpecError) as err:
        _fail(str(err))
    except ValueError as err:
        _fail(f"{data}: {err}")
    typer.echo(H.report_markdown(result))
    typer.echo(f"wrote {out / 'report.md'}, {out / 'report.json'} and {out / 'contact_sheet.png'}")


# --- data (the dataset builder) --------------------------------------------------

data_app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="The GCD-MM-style dataset: build Parquet shards of annotated garments.",
)
app.add_typer(data_app, name="data")


@data_app.command("build")
def data_build(
    num: int | None = typer.Option(
        None, "--num", help="garments to make (with --designs: at most this many records)"
    ),
    seed: int = typer.Option(0, "--seed", help="random seed (the same seed, the same shards)"),
    out: Path = typer.Option(..., "--out", help="output folder (shards, README.md, build.json)"),
    workers: int = typer.Option(1, "--workers", help="worker processes"),
    designs: Path | None = typer.Option(
        None,
        "--designs",
        help="annotate the designs of this .jsonl(.gz) file instead of sampling "
        '(lines {"id", "design", "specification"?} or bare designs)',
    ),
    image_size: int = typer.Option(256, "--image-size", help="square PNG side in pixels"),
    body: Path | None = typer.Option(
        None, "--body", help="body measurements YAML (GarmentCode's schema); default mean_all"
    ),
    space: Path | None = typer.Option(
        None, "--space", help="design space YAML to sample (GarmentCode's schema); default its own"
    ),
    overwrite: bool = typer.Option(
        False, "--overwrite", help="replace a build with other settings in --out"
    ),
    block: int = typer.Option(
        256, "--block", help="designs tried per resumable block (kept in OUT/.work until done)"
    ),
    edits_per_garment: int = typer.Option(
        1, "--edits-per-garment", help="edit pairs of distinct modifications per garment (0: none)"
    ),
    rewrite: str | None = typer.Option(
        None,
        "--rewrite",
        help="OpenAI-compatible endpoint URL: rewrite descriptions and occasions there "
        "(model from --rewrite-model or AIPPAREL_LLM_MODEL, key from AIPPAREL_LLM_KEY); "
        "answers cached in OUT/.rewrite-cache, kept only where the checker passes them",
    ),
    rewrite_model: str | None = typer.Option(
        None, "--rewrite-model", help="model name for --rewrite"
    ),
    rewrite_images: bool = typer.Option(
        False, "--rewrite-images", help="send the front picture with each --rewrite request"
    ),
    drape: bool = typer.Option(
        False,
        "--drape",
        help="pictures of each garment draped on the body (aipparel drape; 20 to 40 s a "
        "garment on a CPU, meant for a GPU); garments whose drape is not sound are left out",
    ),
) -> None:
    """Build the dataset: designs, sewing patterns, captions, edit pairs and front/back
    pictures, as train/validation/test Parquet shards. Resumes an interrupted build;
    a finished one with the same arguments is left as it is."""
    import warnings

    from aipparel.data.dataset import DatasetError, build_dataset
    from aipparel.garments.design import DesignError, DesignSpace

    if designs is None and num is None:
        _fail("--num: give the number of garments to make (or --designs FILE)")
    design_space = None
    if space is not None:
        try:
            design_space = DesignSpace.load(space)
        except (OSError, DesignError, ValueError) as err:
            _fail(f"{space}: cannot read the design space: {err}")
    measurements = _body_option(body)
    llm = None
    if rewrite is not None:
        import os

        from aipparel.data.rewrite import LLMConfig

        model = rewrite_model or os.environ.get("AIPPAREL_LLM_MODEL", "")
        if not rewrite.startswith(("http://", "https://")):
            _fail(f"--rewrite: expected an http(s) URL, got {rewrite!r}")
        if not model:
            _fail("--rewrite-model: give the model name (or set AIPPAREL_LLM_MODEL)")
        llm = LLMConfig(
            url=rewrite,
            model=model,
            api_key=os.environ.get("AIPPAREL_LLM_KEY") or None,
            enabled=True,
            images=rewrite_images,
        )
    warnings.simplefilter("ignore")  # scipy's gimbal-lock notes would break the bar
    from rich.progress import Progress

    try:
        with Progress(transient=True, console=_stderr_console()) as bar:
            task = bar.add_task("building garments", total=None)

            def progress(done: int, total: int) -> None:
                bar.update(task, completed=done, total=total)

            report = build_dataset(
                out,
                num=num,
                seed=seed,
                workers=workers,
                designs=designs,
                image_size=image_size,
                body=measurements,
                space=design_space,
                block=block,
                overwrite=overwrite,
                progress=progress,
                edits_per_garment=edits_per_garment,
                rewrite=llm,
                drape=drape,
            )
    except DatasetError as err:
        _fail(str(err), err.code)
    except OSError as err:
        _fail(f"{out}: cannot write: {err.strerror or err}")
    typer.echo(report.summary())


@app.command("train")
def train_command(
    config: str | None = typer.Argument(
        None, help="training configuration (YAML), e.g. configs/default_cpu.yaml"
    ),
    overrides: list[str] = typer.Argument(
        None, help="dotted.key=value overrides, e.g. optim.lr=3e-4"
    ),
    resume: Path | None = typer.Option(
        None,
        "--resume",
        help="continue the run in this folder (its config.yaml, then the overrides)",
    ),
) -> None:
    """Train a model as CONFIG says (resuming from the last checkpoint in its run
    folder). Writes metrics.jsonl, TensorBoard events and checkpoints there."""
    import warnings

    from aipparel.train.config import ConfigError, load_config

    overrides = list(overrides or ())
    if resume is not None:
        if config is not None:  # with --resume every positional is an override
            overrides.insert(0, config)
        config = str(resume / "config.yaml")
        if not Path(config).is_file():
            _fail(f"--resume: {resume} is not a run folder (no config.yaml)")
        overrides.append(f"log.out_dir={resume}")
    elif config is None:
        _fail("give a training configuration (e.g. configs/default_cpu.yaml) or --resume RUN_DIR")
    try:
        cfg = load_config(config, overrides)
    except ConfigError as err:
        _fail(str(err))
    if not cfg.data.shards:
        _fail(f"{config}: data.shards: give the dataset folders to train on")
    for folder in cfg.data.shards:
        if not (Path(folder) / "data").is_dir():
            _fail(f"{config}: data.shards: {folder} is not a built dataset (no data/ folder)")
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    from aipparel.train.loop import train

    warnings.simplefilter("ignore", FutureWarning)
    columns = (
        TextColumn("step {task.completed}/{task.total}"),
        BarColumn(),
        TextColumn("{task.description}"),
        TimeRemainingColumn(),
    )
    try:
        with Progress(*columns, console=_stderr_console(), transient=True) as bar:
            task = bar.add_task("", total=cfg.optim.max_steps)

            def progress(row: dict) -> None:
                if row["kind"] == "validation":
                    shown = "" if "valid" not in row else f", {row['valid']:.0%} of samples valid"
                    bar.console.print(
                        f"step {row['step']}: validation loss {row['loss']:.4f} "
                        f"(ce {row['ce']:.4f}, l2 {row['regression']:.4f}){shown}"
                    )
                    return
                bar.update(
                    task,
                    completed=row["step"],
                    description=(
                        f"loss {row['loss']:.3f} ce {row['ce']:.3f} l2 {row['regression']:.3f} "
                        f"lr {row['lr']:.2e} {row['tokens_per_s']:.0f} tok/s"
                    ),
                )

            result = train(cfg, progress=progress)
    except ValueError as err:
        _fail(f"{config}: {err}")
    if os.environ.get("RANK", "0") != "0":  # one report for a multi-process run
        return
    state = "stopped at" if result.interrupted else "finished at"
    typer.echo(
        f"{state} step {result.end_step} of {cfg.optim.max_steps} (started at "
        f"{result.start_step}); run folder {result.out_dir}"
    )


@app.command("train-planner")
def train_planner_command(
    model: Path = typer.Argument(
        ..., help="a saved AIpparel model folder (the planner is written there)"
    ),
    data: list[Path] = typer.Option(
        ..., "--data", help="built dataset folders (their train and validation splits)"
    ),
    epochs: int = typer.Option(12, "--epochs", help="passes over the training samples"),
    batch_size: int | None = typer.Option(
        None, "--batch-size", help="samples a step (default: 256, the picture reader 128)"
    ),
    lr: float = typer.Option(2e-3, "--lr", help="peak learning rate (cosine decay)"),
    seed: int = typer.Option(0, "--seed"),
    only: str | None = typer.Option(
        None,
        "--only",
        help="stitches: only count the stitch table (which edges a plan sews "
        "together); keeper: only train the edit keeper (which source panels an "
        "edit leaves alone); designer: only train the garment designer (design "
        "parameters from a picture or a text, built into a pattern); design-edits: "
        "only train the design reader and editor (an edit's source design and "
        "its result); picture-reader: only train the picture reader (design "
        "features of a picture, which the designer trained after it reads); the "
        "rest is left as it is",
    ),
) -> None:
    """Train MODEL's garment planner (which panels, how many edges each) on the
    frozen features cached beside the data, count its stitch table (which edges
    each plan sews together), train its edit keeper (which source panels an edit
    keeps), and save them into MODEL with planner_report.json and
    keeper_report.json."""
    from aipparel.model.model import CONFIG_NAME

    if not (model / CONFIG_NAME).is_file():
        _fail(f"{model}: not a saved AIpparel model (no {CONFIG_NAME})")
    for folder in data:
        if not (folder / "data").is_dir():
            _fail(f"--data: {folder} is not a built dataset (no data/ folder)")
    if epochs < 1 or (batch_size is not None and batch_size < 1) or lr <= 0:
        _fail("--epochs and --batch-size must be >= 1 and --lr > 0")
    onlies = ("stitches", "keeper", "designer", "design-edits", "picture-reader")
    if only is not None and only not in onlies:
        _fail(f"--only: {only!r} is not one of {', '.join(onlies)}")
    from aipparel.train.planner import (
        KEEPER_REPORT,
        REPORT,
        recount_stitches,
        train_keeper,
        train_planner,
    )

    def keeper(required: bool = True) -> None:
        try:
            k = train_keeper(model, data, seed=seed, log=lambda m: typer.echo(m, err=True))
        except ValueError as err:
            if required:
                _fail(f"train-planner: {err}")
            typer.echo(f"no edit keeper: {err}", err=True)
            return
        v = k["validation"]
        typer.echo(
            f"edit keeper saved in {model} ({k['parameters']:,} parameters, "
            f"{k['seconds']:.0f} s); validation: precision {v['precision']}%, recall "
            f"{v['recall']}% of kept panels; report {model / KEEPER_REPORT}"
        )

    if only == "keeper":
        _quiet_transformers()
        keeper()
        return

    def trained(fn):
        """``fn(model, data, ...)`` with this command's options; bad data fails in one line."""
        _quiet_transformers()
        try:
            sizes = {} if batch_size is None else {"batch_size": batch_size}
            return fn(
                model,
                data,
                epochs=epochs,
                **sizes,
                lr=lr,
                seed=seed,
                log=lambda m: typer.echo(m, err=True),
            )
        except ValueError as err:
            _fail(f"train-planner: {err}")

    if only == "designer":
        from aipparel.train.designer import REPORT as DESIGNER_REPORT
        from aipparel.train.designer import train_designer

        r = trained(train_designer)
        built = ", ".join(f"{t} {v.get('built', 0)}%" for t, v in r["validation"].items())
        typer.echo(
            f"garment designer saved in {model} ({r['parameters']:,} parameters, "
            f"{r['seconds']:.0f} s); validation designs built into valid patterns: {built}; "
            f"report {model / DESIGNER_REPORT}"
        )
        return
    if only == "picture-reader":
        from aipparel.train.picture_reader import PICTURE_REPORT, train_picture_reader

        r = trained(train_picture_reader)
        v = r["validation"]
        typer.echo(
            f"picture reader saved in {model} ({r['parameters']:,} parameters, "
            f"{r['seconds']:.0f} s); validation: {v['discrete']}% of options, error on the "
            f"measures a garment uses {v['used_mae']} (the training mean's {v['mean_mae']}); "
            f"retrain the designer (--only designer) to read it; report {model / PICTURE_REPORT}"
        )
        return
    if only == "design-edits":
        from aipparel.train.designer import train_design_edits

        e = trained(train_design_edits)
        rv, ev = e["reader"]["validation"], e["editor"]["validation"]
        typer.echo(
            f"design reader and editor saved in {model} ({e['seconds']:.0f} s); validation: "
            f"reader {rv['discrete']}% of options, numeric error {rv['numeric_mae']}; editor "
            f"{ev['discrete']}% of options, numeric error {ev['numeric_mae']}"
        )
        return
    if only == "stitches":
        scores = recount_stitches(model, data, log=lambda m: typer.echo(m, err=True))
        typer.echo(
            f"stitch table saved in {model}: {scores['stitches']}% of the {scores['split']} "
            f"split's stitches reproduced from their true plans; report {model / REPORT}"
        )
        return
    report = trained(train_planner)
    v = report["validation"]["all"]
    typer.echo(
        f"planner saved in {model} ({report['parameters']:,} parameters, {report['seconds']:.0f} s); "
        f"validation: panel set {v['set']}%, #Panel {v['count']}%, #Edge {v['edges']}%, "
        f"Accuracy {v['accuracy']}%; report {model / REPORT}"
    )
    keeper(required=False)


@data_app.command("check")
def data_check(
    folder: Path = typer.Argument(..., help="a dataset folder written by `aipparel data build`"),
    out: Path | None = typer.Option(
        None, "--out", help="report folder (check.json, check.md); default FOLDER/check"
    ),
    split: str | None = typer.Option(None, "--split", help="train, validation or test only"),
    limit: int | None = typer.Option(None, "--limit", help="check at most this many garments"),
    body: Path | None = typer.Option(None, "--body", help="body measurements YAML of the build"),
    max_share: float | None = typer.Option(
        None, "--max-share", help="exit 1 when more than this share of garments has a finding"
    ),
) -> None:
    """Re-read every claim of the dataset's titles, keywords, descriptions, occasions
    and edit instructions against the patterns alone, and report the contradictions
    and how varied the language is."""
    import json as _json

    from aipparel.data.check import check_dataset, report_markdown
    from aipparel.data.dataset import DatasetError

    if not (folder / "build.json").exists() and not (folder / "data").is_dir():
        _fail(f"{folder}: not a dataset folder (no build.json or data/)")
    if split is not None and split not in ("train", "validation", "test"):
        _fail(f"--split: expected train, validation or test, got {split!r}")
    if limit is not None and limit < 1:
        _fail(f"--limit: must be at least 1, got {limit}")
    measurements = _body_option(body)
    from rich.progress import Progress

    try:
        with Progress(transient=True, console=_stderr_console()) as bar:
            task = bar.add_task("checking garments", total=limit)

            def progress(done: int) -> None:
                bar.update(task, completed=done)

            report = check_dataset(folder, split, limit, measurements, progress)
    except (DatasetError, OSError, ValueError) as err:
        _fail(f"{folder}: cannot read the dataset: {err}")
    target = out or folder / "check"
    target.mkdir(parents=True, exist_ok=True)
    for name, text in (
        ("check.json", _json.dumps(report, indent=2)),
        ("check.md", report_markdown(report)),
    ):
        tmp = target / f".{name}.tmp"
        tmp.write_text(text, encoding="utf-8")
        tmp.replace(target / name)
    lang = report["language"]["descriptions"]
    typer.echo(
        f"{report['with_contradiction']} of {report['garments']} garments "
        f"({100 * report['share']:.2f}%) with a contradicted claim; descriptions: "
        f"{lang['distinct_words']} distinct words, "
        f"{100 * lang['distinct_3gram_share']:.1f}% distinct 3-grams; report in {target}"
    )
    if max_share is not None and report["share"] > max_share:
        raise typer.Exit(1)


@data_app.command("gcd")
def data_gcd(
    root: Path = typer.Argument(
        ..., help="GarmentCodeData folder (garments_5000_*/default_body/<name>/)"
    ),
    out: Path = typer.Option(..., "--out", help="output folder (shards, README.md, build.json)"),
    captions: Path | None = typer.Option(
        None, "--captions", help="GCD-MM captions folder (<name>/captions.json)"
    ),
    editing: Path | None = typer.Option(
        None,
        "--editing",
        help="GCD-MM editing folder (<name>/edited_specification.json, editing_caption.json)",
    ),
    split_file: Path | None = typer.Option(
        None, "--split-file", help="split JSON (train / val / test lists of garment names)"
    ),
    body: str = typer.Option("default_body", "--body-folder", help="body folder of each batch"),
    shard_rows: int = typer.Option(1000, "--shard-rows", help="rows per Parquet shard"),
    overwrite: bool = typer.Option(False, "--overwrite", help="replace a dataset already in --out"),
) -> None:
    """Write the real GarmentCodeData with its GCD-MM annotations as a dataset folder
    (the layout of `data build`); prints what was read, skipped and missing."""
    from aipparel.data.dataset import DatasetError
    from aipparel.data.gcd import write_gcd

    if out.exists() and not out.is_dir():
        _fail(f"{out}: exists and is not a folder")
    if (out / "build.json").exists() and not overwrite:
        _fail(f"{out}: holds a dataset already; give --overwrite to replace it")
    if shard_rows < 1:
        _fail(f"--shard-rows: must be at least 1, got {shard_rows}")
    from rich.progress import Progress

    try:
        with Progress(transient=True, console=_stderr_console()) as bar:
            task = bar.add_task("reading garments", total=None)

            def progress(done: int, total: int) -> None:
                bar.update(task, completed=done, total=total)

            written, tally = write_gcd(
                root,
                out,
                captions=captions,
                editing=editing,
                split_file=split_file,
                body=body,
                shard_rows=shard_rows,
                progress=progress,
            )
    except DatasetError as err:
        _fail(str(err), err.code)
    except OSError as err:
        _fail(f"{out}: cannot write: {err.strerror or err}")
    typer.echo(f"wrote {tally.read} garments in {len(written)} shards to {out}")
    typer.echo(tally.summary())


def main() -> None:
    """Entry point: usage errors, like bad files, are one line on stderr."""
    try:
        rc = app(standalone_mode=False)
    except TyperException as err:  # a usage error: missing argument, bad option value
        ctx = getattr(err, "ctx", None)
        cmd = ctx.command_path if ctx is not None else "aipparel"
        message = err.format_message() if hasattr(err, "format_message") else str(err)
        if not message.strip():  # no command given: the help was shown
            sys.exit(EXIT_UNREADABLE)
        typer.echo(f"error: {cmd}: {' '.join(message.split())} (see '{cmd} --help')", err=True)
        sys.exit(getattr(err, "exit_code", EXIT_UNREADABLE) or EXIT_UNREADABLE)
    except (KeyboardInterrupt, typer.Abort):
        typer.echo("interrupted", err=True)
        sys.exit(130)
    except Exception as err:  # a bug of ours: one line here, the traceback in a file
        sys.exit(_crashed(err))
    sys.exit(rc if isinstance(rc, int) else 0)


def _crashed(err: BaseException) -> int:
    """Log ``err``'s traceback to a file, print one line naming it, return EXIT_CRASH."""
    import tempfile
    import time
    import traceback

    log = (
        Path(tempfile.gettempdir())
        / f"aipparel-crash-{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}.log"
    )
    try:
        log.write_text(
            f"aipparel {' '.join(sys.argv[1:])}\n\n"
            + "".join(traceback.format_exception(type(err), err, err.__traceback__)),
            encoding="utf-8",
            errors="replace",
        )
        where = f"the traceback is in {log}"
    except OSError:
        where = "the traceback could not be written"
    what = " ".join(str(err).split())[:200]
    typer.echo(
        f"error: aipparel crashed ({type(err).__name__}: {what}); {where}; "
        "please report it with that file",
        err=True,
    )
    return EXIT_CRASH


if __name__ == "__main__":
    main()
