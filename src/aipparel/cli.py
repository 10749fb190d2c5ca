"""The ``aipparel`` command line.

Every command answers bad input with one line naming the file and the JSON path
of the fault, and a non-zero exit: 1 for an invalid pattern, 2 for a file that
cannot be read or an impossible option. Never a traceback.
"""

from __future__ import annotations

import json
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

EXIT_INVALID = 1
EXIT_UNREADABLE = 2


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
) -> None:
    """Draw a pattern to SVG or PNG."""
    suffix = out.suffix.lower()
    if suffix not in (".svg", ".png"):
        _fail(f"{out}: unknown output format {suffix or '(none)'!r}; use .svg or .png")
    pattern = _load_valid(spec)
    from aipparel.pattern.render import render_file

    try:
        written = render_file(
            pattern, out, view=view.value, names=names, stitches=stitches, width=width
        )
    except OSError as err:
        _fail(f"{out}: cannot write: {err.strerror or err}")
    typer.echo(f"wrote {written}")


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
    sys.exit(rc if isinstance(rc, int) else 0)


if __name__ == "__main__":
    main()
