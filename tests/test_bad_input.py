"""Malformed specifications: one line naming the file and the JSON path, never a traceback.

Every case starts from ``BASE`` (a valid four-gore skirt: four trapezoid panels with
a circular-arc hem, stitched side to side in a ring) and breaks one thing. Each is
checked through the command line (``validate`` and ``render``, in process with
typer's ``CliRunner``; a handful through a real subprocess) and at the library
level (``load_pattern`` raising ``SpecError`` with ``.path``; ``validate``
returning a finding with the right ``code``).

Exit codes: 2 for a file that cannot be read as a specification (form), 1 for a
readable pattern that cannot be sewn (meaning), 0 for a valid one.

``validate`` in text mode reports an *invalid* pattern as findings on stdout (one
line per finding, each starting with the file name, then a summary line), so
the "one line on stderr" rule is checked for ``validate`` on unreadable files
and for ``render`` on everything.
"""

from __future__ import annotations

import copy
import json
import math
import re
import subprocess
import sys
import types
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

import aipparel
from aipparel.cli import app

# --------------------------------------------------------------------------- the base pattern


def _gore(tx: float, tz: float, ry: float) -> dict[str, Any]:
    """A trapezoid (hem 40 cm, waist 20 cm, 60 cm tall), hem bulging down as an arc."""
    return {
        "translation": [tx, 80, tz],
        "rotation": [0, ry, 0],
        "vertices": [[-20, 0], [20, 0], [10, 60], [-10, 60]],
        "edges": [
            {"endpoints": [0, 1], "curvature": {"type": "circle", "params": [60, 0, 1]}},
            {"endpoints": [1, 2]},
            {"endpoints": [2, 3]},
            {"endpoints": [3, 0]},
        ],
    }


BASE: dict[str, Any] = {
    "pattern": {
        "panels": {
            "front_left": _gore(-15, 20, 0),
            "front_right": _gore(15, 20, 0),
            "back_right": _gore(15, -20, 180),
            "back_left": _gore(-15, -20, 180),
        },
        "stitches": [
            [{"panel": "front_left", "edge": 1}, {"panel": "front_right", "edge": 3}],
            [{"panel": "front_right", "edge": 1}, {"panel": "back_right", "edge": 3}],
            [{"panel": "back_right", "edge": 1}, {"panel": "back_left", "edge": 3}],
            [{"panel": "back_left", "edge": 1}, {"panel": "front_left", "edge": 3}],
        ],
        "panel_order": ["front_left", "front_right", "back_right", "back_left"],
    },
    "parameters": {},
    "parameter_order": [],
    "properties": {
        "curvature_coords": "relative",
        "normalize_panel_translation": False,
        "normalized_edge_loops": True,
        "units_in_meter": 100,
    },
}

FL = "pattern.panels.front_left"  # where most mutations land

# --------------------------------------------------------------------------- mutations

_TOKEN = re.compile(r"\[(\d+)\]|([^.\[\]]+)")


def _locate(spec: Any, where: str) -> tuple[Any, Any]:
    """(container, key) of ``where``, a dotted path with [i] indices."""
    keys: list[Any] = [int(i) if i else name for i, name in _TOKEN.findall(where)]
    node = spec
    for key in keys[:-1]:
        node = node[key]
    return node, keys[-1]


def put(where: str, value: Any) -> Callable[[dict], None]:
    def mutate(spec: dict) -> None:
        node, key = _locate(spec, where)
        node[key] = copy.deepcopy(value)

    return mutate


def drop(where: str) -> Callable[[dict], None]:
    def mutate(spec: dict) -> None:
        node, key = _locate(spec, where)
        del node[key]

    return mutate


def both(*mutations: Callable[[dict], None]) -> Callable[[dict], None]:
    def mutate(spec: dict) -> None:
        for m in mutations:
            m(spec)

    return mutate


def unstitch(panel: str) -> Callable[[dict], None]:
    """Remove the stitches touching ``panel`` (so a panel-level fault stays the only one)."""

    def mutate(spec: dict) -> None:
        body = spec["pattern"]
        body["stitches"] = [
            s for s in body["stitches"] if panel not in (s[0]["panel"], s[1]["panel"])
        ]

    return mutate


def _duplicate_first_stitch(spec: dict) -> None:
    spec["pattern"]["stitches"].append(copy.deepcopy(spec["pattern"]["stitches"][0]))


def _rename_panel(old: str, new: str) -> Callable[[dict], None]:
    def mutate(spec: dict) -> None:
        panels = spec["pattern"]["panels"]
        panels[new] = panels.pop(old)
        for s in spec["pattern"]["stitches"]:
            for side in s[:2]:
                if side["panel"] == old:
                    side["panel"] = new
        spec["pattern"]["panel_order"] = [
            new if n == old else n for n in spec["pattern"]["panel_order"]
        ]

    return mutate


def mutated(mutate: Callable[[dict], None] | None) -> dict:
    spec = copy.deepcopy(BASE)
    if mutate is not None:
        mutate(spec)
    return spec


# --------------------------------------------------------------------------- the cases


@dataclass(frozen=True)
class Case:
    id: str
    exit: int  # what `validate` (and `render`) must exit with
    path: str | None  # the JSON path the message must name; None for faults of the file itself
    mutate: Callable[[dict], None] | None = None  # applied to BASE, written with json.dumps
    raw: bytes | None = None  # the file's bytes instead of a mutated BASE
    kind: str = "file"  # "file", "dir" (a directory given) or "missing" (no such file)
    text: str = ""  # a substring the message must contain too
    code: str | None = None  # for exit 1: the code of the finding validate() must return
    bug: str | None = None  # xfail reason for the command-line checks
    render_bug: str | None = None  # xfail reason for `render` only
    lib_bug: str | None = None  # xfail reason for the library-level checks

    @property
    def spec(self) -> dict | None:
        return None if self.raw is not None or self.kind != "file" else mutated(self.mutate)


E1, E2 = 1, 2
CASES: list[Case] = [
    # ---- the file itself
    Case(
        "truncated_json",
        E2,
        None,
        raw=json.dumps(BASE).encode()[:-37],
        text="invalid JSON at line 1",
    ),
    Case("empty_file", E2, None, raw=b"", text="invalid JSON at line 1 column 1"),
    Case("whitespace_only", E2, None, raw=b" \n\t\n", text="invalid JSON"),
    Case("non_utf8", E2, None, raw=b'{"pattern": {"panels": {"caf\xe9": {}}}}', text="utf-8"),
    Case("trailing_garbage", E2, None, raw=json.dumps(BASE).encode() + b" }", text="Extra data"),
    Case(
        "nested_too_deeply", E2, None, raw=b"[" * 100_000 + b"]" * 100_000, text="nested too deeply"
    ),
    Case("directory", E2, None, kind="dir", text="is a directory"),
    Case("missing_file", E2, None, kind="missing", text="file not found"),
    # ---- top level
    Case(
        "top_level_list",
        E2,
        None,
        raw=json.dumps([BASE]).encode(),
        text="expected an object, got a list",
    ),
    Case("top_level_string", E2, None, raw=b'"pattern"', text="expected an object"),
    Case("missing_pattern", E2, "pattern", drop("pattern")),
    Case("pattern_null", E2, "pattern", put("pattern", None)),
    Case("missing_panels", E2, "panels", drop("pattern.panels"), text="missing"),
    Case("panels_not_object", E2, "panels", put("pattern.panels", []), text="expected an object"),
    Case("empty_panel_name", E2, "panels", _rename_panel("front_left", ""), text="empty name"),
    Case(
        "panel_name_with_newline",
        E2,
        None,
        both(_rename_panel("front_left", "front\nleft"), put("pattern.panels.front\nleft", 5)),
        text="expected an object",
    ),
    Case("stitches_not_list", E2, "stitches", put("pattern.stitches", {})),
    Case("properties_not_object", E2, "properties", put("properties", [])),
    Case("units_zero", E2, "properties.units_in_meter", put("properties.units_in_meter", 0)),
    Case("units_negative", E2, "properties.units_in_meter", put("properties.units_in_meter", -100)),
    Case("units_string", E2, "properties.units_in_meter", put("properties.units_in_meter", "cm")),
    Case(
        "units_denormal",
        E2,
        "properties.units_in_meter",
        put("properties.units_in_meter", 1e-320),
    ),
    Case(
        "curvature_coords_absolute",
        E2,
        "properties.curvature_coords",
        put("properties.curvature_coords", "absolute"),
    ),
    Case("panel_order_not_list", E2, "panel_order", put("pattern.panel_order", "front_left")),
    # ---- a panel's form
    Case(
        "panel_not_object", E2, "panels.front_left", put(FL, [1, 2, 3]), text="expected an object"
    ),
    Case("missing_vertices", E2, "panels.front_left.vertices", drop(f"{FL}.vertices")),
    Case(
        "vertices_not_list", E2, "panels.front_left.vertices", put(f"{FL}.vertices", {"0": [0, 0]})
    ),
    Case(
        "vertex_3_coords", E2, "panels.front_left.vertices[1]", put(f"{FL}.vertices[1]", [20, 0, 0])
    ),
    Case("vertex_not_list", E2, "panels.front_left.vertices[2]", put(f"{FL}.vertices[2]", 10)),
    Case("coord_string", E2, "panels.front_left.vertices[1][0]", put(f"{FL}.vertices[1][0]", "20")),
    Case(
        "coord_boolean", E2, "panels.front_left.vertices[1][1]", put(f"{FL}.vertices[1][1]", True)
    ),
    Case("coord_null", E2, "panels.front_left.vertices[1][0]", put(f"{FL}.vertices[1][0]", None)),
    Case(
        "coord_nan",
        E2,
        "panels.front_left.vertices[1][0]",
        put(f"{FL}.vertices[1][0]", math.nan),
    ),
    Case(
        "coord_inf",
        E2,
        "panels.front_left.vertices[2][1]",
        put(f"{FL}.vertices[2][1]", math.inf),
    ),
    Case(
        "coord_minus_inf",
        E2,
        "panels.front_left.vertices[0][0]",
        put(f"{FL}.vertices[0][0]", -math.inf),
    ),
    Case(
        "coord_huge",
        E2,
        "panels.front_left.vertices[1][0]",
        put(f"{FL}.vertices[1][0]", 1e300),
        text="out of range",
    ),
    Case(
        "coord_overflows_to_inf",  # 1e400 is parsed by Python as inf, without parse_constant
        E2,
        "panels.front_left.vertices[1][0]",
        raw=json.dumps(BASE).replace("[20, 0]", "[1e400, 0]", 1).encode(),
        text="finite",
    ),
    Case(
        "translation_string",
        E2,
        "panels.front_left.translation[2]",
        put(f"{FL}.translation[2]", "20"),
    ),
    Case("rotation_2_values", E2, "panels.front_left.rotation", put(f"{FL}.rotation", [0, 0])),
    Case("panel_label_number", E2, "panels.front_left.label", put(f"{FL}.label", 7)),
    # ---- an edge's form
    Case("edges_not_list", E2, "panels.front_left.edges", put(f"{FL}.edges", "0-1-2-3")),
    Case("edge_not_object", E2, "panels.front_left.edges[2]", put(f"{FL}.edges[2]", [2, 3])),
    Case(
        "missing_endpoints",
        E2,
        "panels.front_left.edges[2].endpoints",
        drop(f"{FL}.edges[2].endpoints"),
    ),
    Case(
        "endpoints_3_long",
        E2,
        "panels.front_left.edges[1].endpoints",
        put(f"{FL}.edges[1].endpoints", [1, 2, 3]),
    ),
    Case(
        "endpoints_1_long",
        E2,
        "panels.front_left.edges[1].endpoints",
        put(f"{FL}.edges[1].endpoints", [1]),
    ),
    Case(
        "endpoint_fraction",
        E2,
        "panels.front_left.edges[1].endpoints[1]",
        put(f"{FL}.edges[1].endpoints[1]", 1.5),
    ),
    Case(
        "endpoint_negative",
        E2,
        "panels.front_left.edges[1].endpoints[0]",
        put(f"{FL}.edges[1].endpoints[0]", -1),
    ),
    Case(
        "endpoint_string",
        E2,
        "panels.front_left.edges[1].endpoints[0]",
        put(f"{FL}.edges[1].endpoints[0]", "1"),
    ),
    Case(
        "endpoint_boolean",
        E2,
        "panels.front_left.edges[1].endpoints[1]",
        put(f"{FL}.edges[1].endpoints[1]", True),
    ),
    Case(
        "edge_label_list",
        E2,
        "panels.front_left.edges[1].label",
        put(f"{FL}.edges[1].label", ["side"]),
    ),
    # ---- curvature
    Case(
        "curvature_unknown_type",
        E2,
        "panels.front_left.edges[0].curvature.type",
        put(f"{FL}.edges[0].curvature.type", "spline"),
    ),
    Case(
        "curvature_missing_params",
        E2,
        "panels.front_left.edges[0].curvature.params",
        drop(f"{FL}.edges[0].curvature.params"),
    ),
    Case(
        "circle_2_params",
        E2,
        "panels.front_left.edges[0].curvature.params",
        put(f"{FL}.edges[0].curvature.params", [60, 0]),
    ),
    Case(
        "circle_negative_radius",
        E2,
        "panels.front_left.edges[0].curvature.params[0]",
        put(f"{FL}.edges[0].curvature.params[0]", -60),
    ),
    Case(
        "circle_zero_radius",
        E2,
        "panels.front_left.edges[0].curvature.params[0]",
        put(f"{FL}.edges[0].curvature.params[0]", 0),
    ),
    Case(
        "circle_flag_2",
        E2,
        "panels.front_left.edges[0].curvature.params[1]",
        put(f"{FL}.edges[0].curvature.params[1]", 2),
    ),
    Case(
        "circle_flag_string",
        E2,
        "panels.front_left.edges[0].curvature.params[2]",
        put(f"{FL}.edges[0].curvature.params[2]", "right"),
    ),
    Case(
        "quadratic_2_controls",
        E2,
        "panels.front_left.edges[1].curvature.params",
        put(f"{FL}.edges[1].curvature", {"type": "quadratic", "params": [[0.5, 0.1], [0.5, 0.2]]}),
    ),
    Case(
        "cubic_control_3_coords",
        E2,
        "panels.front_left.edges[1].curvature.params[1]",
        put(f"{FL}.edges[1].curvature", {"type": "cubic", "params": [[0.3, 0.1], [0.6, 0.1, 0.0]]}),
    ),
    Case(
        "legacy_curvature_1_coord",
        E2,
        "panels.front_left.edges[1].curvature",
        put(f"{FL}.edges[1].curvature", [0.5]),
    ),
    # ---- a stitch's form
    Case(
        "stitch_one_side",
        E2,
        "stitches[0]",
        put("pattern.stitches[0]", [{"panel": "front_left", "edge": 1}]),
    ),
    Case(
        "stitch_bad_third",
        E2,
        "stitches[0][2]",
        put("pattern.stitches[0]", [*BASE["pattern"]["stitches"][0], "wrong_right"]),
    ),
    Case(
        "stitch_side_missing_edge", E2, "stitches[1][1].edge", drop("pattern.stitches[1][1].edge")
    ),
    Case(
        "stitch_side_edge_fraction",
        E2,
        "stitches[1][0].edge",
        put("pattern.stitches[1][0].edge", 0.5),
    ),
    Case(
        "stitch_side_panel_number",
        E2,
        "stitches[2][0].panel",
        put("pattern.stitches[2][0].panel", 3),
    ),
    # ---- readable, but cannot be sewn (validate exits 1)
    Case(
        "empty_panel",
        E1,
        "panels.front_left.vertices",
        both(put(f"{FL}.vertices", []), put(f"{FL}.edges", []), unstitch("front_left")),
        code="too_few_vertices",
    ),
    Case(
        "two_vertices",
        E1,
        "panels.front_left.vertices",
        both(
            put(f"{FL}.vertices", [[0, 0], [10, 0]]),
            put(
                f"{FL}.edges",
                [
                    {"endpoints": [0, 1], "curvature": {"type": "circle", "params": [6, 0, 1]}},
                    {"endpoints": [1, 0], "curvature": {"type": "circle", "params": [6, 0, 1]}},
                ],
            ),
            unstitch("front_left"),
        ),
        code="too_few_vertices",
    ),
    Case(
        "one_edge",
        E1,
        "panels.front_left.edges",
        both(put(f"{FL}.edges", [{"endpoints": [0, 1]}]), unstitch("front_left")),
        code="too_few_edges",
    ),
    Case(
        "two_straight_edges_same_vertices",
        E1,
        "panels.front_left",
        both(
            put(f"{FL}.edges", [{"endpoints": [0, 1]}, {"endpoints": [1, 0]}]),
            unstitch("front_left"),
        ),
        code=None,  # any error: the outline encloses nothing
    ),
    Case(
        "loop_not_closed",
        E1,
        "panels.front_left.edges[3].endpoints",
        put(f"{FL}.edges[3].endpoints", [3, 1]),
        code="loop_not_closed",
    ),
    Case(
        "zero_length_edge",
        E1,
        "panels.front_left.edges[1].endpoints",
        put(f"{FL}.vertices[2]", [20, 0]),
        code="zero_length_edge",
    ),
    Case(
        "arc_radius_below_half_chord",
        E1,
        "panels.front_left.edges[0].curvature.params[0]",
        put(f"{FL}.edges[0].curvature.params[0]", 19.5),
        code="arc_radius_too_small",
    ),
    Case(
        "bow_tie",
        E1,
        "panels.front_left.edges[1]",
        put(f"{FL}.vertices", [[-20, 0], [20, 0], [-10, 60], [10, 60]]),
        code="self_intersection",
    ),
    Case(
        "vertex_index_out_of_range",
        E1,
        "panels.front_left.edges[3].endpoints[1]",
        put(f"{FL}.edges[3].endpoints[1]", 9),
        text="vertex 9 does not exist (4 vertices)",
        code="index_out_of_range",
    ),
    Case(
        "vertex_index_out_of_range_unnormalized",
        E1,
        "panels.front_left.edges[2].endpoints[1]",
        both(
            put("properties.normalized_edge_loops", False),
            put(f"{FL}.edges[2].endpoints[1]", 9),
            put(f"{FL}.edges[3].endpoints[0]", 9),
        ),
        code="index_out_of_range",  # loops.normalize_panel must leave the panel alone
    ),
    Case(
        "stitch_missing_panel",
        E1,
        "stitches[0][0].panel",
        put("pattern.stitches[0][0].panel", "front_middle"),
        code="stitch_missing_panel",
    ),
    Case(
        "stitch_edge_out_of_range",
        E1,
        "stitches[1][1].edge",
        put("pattern.stitches[1][1].edge", 7),
        code="stitch_missing_edge",
    ),
    Case(
        "duplicate_stitch",
        E1,
        "stitches[4][0]",
        _duplicate_first_stitch,
        code="edge_in_two_stitches",
    ),
    Case(
        "edge_in_two_stitches",
        E1,
        "stitches[1][0]",
        put("pattern.stitches[1][0]", {"panel": "front_left", "edge": 1}),
        code="edge_in_two_stitches",
    ),
    Case(
        "stitch_edge_to_itself",
        E1,
        "stitches[2]",
        put("pattern.stitches[2][1]", {"panel": "back_right", "edge": 1}),
        code="stitch_self",
    ),
    Case(
        "panel_order_unknown",
        E1,
        "panel_order[2]",
        put("pattern.panel_order[2]", "back_middle"),
        code="panel_order_unknown",
    ),
    Case(
        "no_panels",
        E1,
        "panels",
        both(
            put("pattern.panels", {}), put("pattern.stitches", []), put("pattern.panel_order", [])
        ),
        code="no_panels",
    ),
]

assert len({c.id for c in CASES}) == len(CASES)
STRUCTURAL = {"index_out_of_range", "stitch_missing_panel", "stitch_missing_edge"}


def _params(cases: list[Case], *, render: bool = False, lib: bool = False) -> list:
    out = []
    for c in cases:
        reason = c.lib_bug if lib else (c.bug or (c.render_bug if render else None))
        marks = [pytest.mark.xfail(strict=True, reason=reason)] if reason else []
        if c.id == "units_denormal":  # the geometry computes on inf before it fails
            marks.append(pytest.mark.filterwarnings("ignore::RuntimeWarning"))
        out.append(pytest.param(c, id=c.id, marks=marks))
    return out


def _by_id(*ids: str) -> list[Case]:
    index = {c.id: c for c in CASES}
    return [index[i] for i in ids]


# --------------------------------------------------------------------------- helpers


def write_case(case: Case, folder: Path) -> Path:
    path = folder / f"{case.id}.json"
    if case.kind == "dir":
        path.mkdir()
    elif case.kind == "missing":
        pass
    elif case.raw is not None:
        path.write_bytes(case.raw)
    else:
        path.write_text(json.dumps(case.spec), encoding="utf-8")  # NaN/Infinity written literally
    return path


def _lines(text: str) -> list[str]:
    return [line for line in text.splitlines() if line.strip()]


def check_refusal(case: Case, spec: Path, code: int, stdout: str, stderr: str) -> None:
    """A refusal: exit ``case.exit``, one line on stderr naming the file and the path."""
    assert "Traceback" not in stdout + stderr
    assert code == case.exit, f"exit {code}, expected {case.exit}: {stderr or stdout}"
    lines = _lines(stderr)
    assert len(lines) == 1, f"expected one line on stderr, got {lines!r}"
    line = lines[0]
    assert str(spec) in line, line
    if case.path is not None:
        assert f"{case.path}: " in line, f"path {case.path!r} not in {line!r}"
    assert case.text in line, f"{case.text!r} not in {line!r}"


def check_report(case: Case, spec: Path, code: int, stdout: str, stderr: str) -> None:
    """`validate` on a readable but invalid pattern: findings on stdout, exit 1."""
    assert "Traceback" not in stdout + stderr
    assert code == case.exit, f"exit {code}, expected {case.exit}: {stderr or stdout}"
    assert _lines(stderr) == []
    lines = _lines(stdout)
    assert lines, "no report"
    assert all(line.startswith(f"{spec}: ") for line in lines), lines
    assert "INVALID" in lines[-1], lines[-1]
    named = [
        line
        for line in lines[:-1]
        if f"{case.path}" in line and line.startswith(f"{spec}: error: ")
    ]
    assert named, f"no error line naming {case.path!r}: {lines!r}"
    if case.code is not None:
        assert any(f"[{case.code}]" in line for line in named), named
    assert any(case.text in line for line in named)


runner = CliRunner()


def invoke(*args: str):
    result = runner.invoke(app, list(args))
    # CliRunner swallows exceptions: anything but a plain exit is a traceback in real life
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise AssertionError(
            f"exception escaped the CLI: {result.exception!r}"
        ) from result.exception
    return result


@pytest.fixture
def no_rendering(monkeypatch):
    """Stand in for aipparel.pattern.render: malformed input must be refused before drawing."""
    calls: list = []
    stub = types.ModuleType("aipparel.pattern.render")

    def render_file(*args, **kwargs):
        calls.append((args, kwargs))
        raise AssertionError("render_file reached with a malformed pattern")

    stub.render_file = render_file  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "aipparel.pattern.render", stub)
    return calls


def run_cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "aipparel.cli", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=120,
    )


# --------------------------------------------------------------------------- the base is valid


def test_base_pattern_is_valid_and_clean():
    pattern = aipparel.load_pattern(copy.deepcopy(BASE))
    assert len(pattern.panels) == 4 and len(pattern.stitches) == 4
    assert aipparel.validate(pattern) == []


def test_base_pattern_validates_on_the_command_line(tmp_path):
    spec = tmp_path / "base.json"
    spec.write_text(json.dumps(BASE), encoding="utf-8")
    result = invoke("validate", str(spec))
    assert result.exit_code == 0, result.output
    assert result.stdout.strip() == f"{spec}: valid: 4 panels, 4 stitches, 0 errors, 0 warnings"
    result = invoke("validate", str(spec), "--json")
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["valid"] is True and report["errors"] == 0 and report["findings"] == []


def test_case_list_covers_enough():
    assert len(CASES) >= 30
    assert sum(c.exit == E2 for c in CASES) >= 20
    assert sum(c.exit == E1 for c in CASES) >= 10


# --------------------------------------------------------------------------- validate, in process


@pytest.mark.parametrize("case", _params(CASES))
def test_validate_refuses(case: Case, tmp_path):
    spec = write_case(case, tmp_path)
    result = invoke("validate", str(spec))
    if case.exit == E2:
        check_refusal(case, spec, result.exit_code, result.stdout, result.stderr)
        assert _lines(result.stdout) == []
    else:
        check_report(case, spec, result.exit_code, result.stdout, result.stderr)


@pytest.mark.parametrize("case", _params([c for c in CASES if c.exit == E2]))
def test_validate_json_refuses_unreadable(case: Case, tmp_path):
    spec = write_case(case, tmp_path)
    result = invoke("validate", str(spec), "--json")
    check_refusal(case, spec, result.exit_code, result.stdout, result.stderr)
    assert _lines(result.stdout) == []


FINDING_KEYS = {"severity", "code", "panel", "edge", "path", "message"}


@pytest.mark.parametrize("case", _params([c for c in CASES if c.exit == E1]))
def test_validate_json_reports_invalid(case: Case, tmp_path):
    spec = write_case(case, tmp_path)
    result = invoke("validate", str(spec), "--json")
    assert "Traceback" not in result.output
    assert result.exit_code == E1, result.output
    assert _lines(result.stderr) == []
    assert len(_lines(result.stdout)) == 1, "one JSON object on one line"
    report = json.loads(result.stdout)
    assert report["file"] == str(spec)
    assert report["valid"] is False
    assert report["errors"] >= 1
    assert report["errors"] == sum(f["severity"] == "error" for f in report["findings"])
    for f in report["findings"]:
        assert FINDING_KEYS <= set(f), f
        assert f["severity"] in ("error", "warning")
    errors = [f for f in report["findings"] if f["severity"] == "error"]
    assert any(case.path in f["path"] for f in errors), errors
    if case.code is not None:
        assert any(f["code"] == case.code and f["path"] == case.path for f in errors), errors
        assert report["counts"][case.code] >= 1


# --------------------------------------------------------------------------- render, in process


@pytest.mark.parametrize("case", _params(CASES, render=True))
def test_render_refuses(case: Case, tmp_path, no_rendering):
    spec = write_case(case, tmp_path)
    out = tmp_path / "tmp" / "out.png"
    result = invoke("render", str(spec), "-o", str(out))
    check_refusal(case, spec, result.exit_code, result.stdout, result.stderr)
    assert not no_rendering, "rendering was reached"
    assert not out.exists()


def test_render_refuses_malformed_input_before_importing_the_renderer(tmp_path, monkeypatch):
    # a None entry in sys.modules makes the import raise ImportError
    monkeypatch.setitem(sys.modules, "aipparel.pattern.render", None)
    (case,) = _by_id("coord_string")
    spec = write_case(case, tmp_path)
    result = invoke("render", str(spec), "-o", str(tmp_path / "out.png"))
    check_refusal(case, spec, result.exit_code, result.stdout, result.stderr)


# --------------------------------------------------------------------------- the real entry point


SUBPROCESS_VALIDATE = _by_id(
    "truncated_json",
    "non_utf8",
    "missing_file",
    "coord_string",
    "coord_nan",
    "stitch_bad_third",
    "loop_not_closed",
    "vertex_index_out_of_range",
    "two_straight_edges_same_vertices",
)
SUBPROCESS_RENDER = _by_id(
    "directory", "endpoint_fraction", "bow_tie", "stitch_missing_panel", "coord_inf"
)


@pytest.mark.parametrize("case", _params(SUBPROCESS_VALIDATE))
def test_validate_subprocess(case: Case, tmp_path):
    spec = write_case(case, tmp_path)
    proc = run_cli("validate", str(spec), cwd=tmp_path)
    if case.exit == E2:
        check_refusal(case, spec, proc.returncode, proc.stdout, proc.stderr)
    else:
        check_report(case, spec, proc.returncode, proc.stdout, proc.stderr)


@pytest.mark.parametrize("case", _params(SUBPROCESS_RENDER, render=True))
def test_render_subprocess(case: Case, tmp_path):
    spec = write_case(case, tmp_path)
    proc = run_cli("render", str(spec), "-o", "tmp/out.png", cwd=tmp_path)
    check_refusal(case, spec, proc.returncode, proc.stdout, proc.stderr)
    assert not (tmp_path / "tmp" / "out.png").exists()


def test_console_script_refuses_without_traceback(tmp_path):
    script = Path(sys.executable).with_name("aipparel")
    if not script.exists():
        pytest.skip("console script not installed next to the interpreter")
    (case,) = _by_id("vertex_3_coords")
    spec = write_case(case, tmp_path)
    for args in (["validate", str(spec)], ["render", str(spec), "-o", "tmp/out.png"]):
        proc = subprocess.run(
            [str(script), *args], capture_output=True, text=True, cwd=tmp_path, timeout=120
        )
        check_refusal(case, spec, proc.returncode, proc.stdout, proc.stderr)


def test_validate_json_subprocess_is_one_object(tmp_path):
    (case,) = _by_id("bow_tie")
    spec = write_case(case, tmp_path)
    proc = run_cli("validate", str(spec), "--json", cwd=tmp_path)
    assert "Traceback" not in proc.stdout + proc.stderr
    assert proc.returncode == E1
    report = json.loads(proc.stdout)
    assert report["valid"] is False
    assert [f["code"] for f in report["findings"] if f["severity"] == "error"] == [
        "self_intersection"
    ]


# --------------------------------------------------------------------------- the library


LIB_UNREADABLE = [c for c in CASES if c.exit == E2 and c.spec is not None]
LIB_INVALID = [c for c in CASES if c.exit == E1]


@pytest.mark.parametrize("case", _params(LIB_UNREADABLE, lib=True))
def test_load_pattern_raises_spec_error_with_path(case: Case):
    for check in (True, False):
        with pytest.raises(aipparel.SpecError) as info:
            aipparel.load_pattern(case.spec, check=check)
        err = info.value
        assert isinstance(err, ValueError)
        if case.path is not None:
            assert err.path == case.path, str(err)
        assert case.text in str(err)
        assert err.source is None
        assert "\n" not in str(err) or case.id == "panel_name_with_newline"


@pytest.mark.parametrize("case", _params(LIB_INVALID, lib=True))
def test_validate_returns_the_finding(case: Case):
    pattern = aipparel.load_pattern(case.spec, check=False)
    findings = aipparel.validate(pattern)
    assert not aipparel.pattern.is_valid(findings)
    errors = [f for f in findings if f.severity == "error"]
    if case.code is None:
        assert any(f.path.startswith(case.path) for f in errors), errors
    else:
        assert any(f.code == case.code and f.path == case.path for f in errors), errors
    assert any(case.text in f.message for f in errors)


@pytest.mark.parametrize(
    "case", _params([c for c in LIB_INVALID if c.code in STRUCTURAL], lib=True)
)
def test_load_pattern_checked_refuses_structural_faults(case: Case):
    with pytest.raises(aipparel.SpecError) as info:
        aipparel.load_pattern(case.spec)
    assert info.value.path == case.path


def test_load_pattern_from_file_names_the_file(tmp_path):
    (case,) = _by_id("coord_boolean")
    spec = write_case(case, tmp_path)
    with pytest.raises(aipparel.SpecError) as info:
        aipparel.load_pattern(spec)
    assert info.value.source == str(spec)
    assert info.value.path == case.path
    assert str(info.value).startswith(f"{spec}: {case.path}: ")


# --------------------------------------------------------------------------- data build: records and bodies
#
# ``aipparel data build --designs FILE``: a record whose specification is not a valid
# pattern, or whose design and specification disagree, is refused with exit 1 and one
# line naming the file and line; a corrupt ``--body`` file with exit 2, naming the file
# and the field. Either way nothing is written (an earlier build is left as it was).


def _design(**meta: Any) -> dict:
    from aipparel.garments import DesignSpace

    d = DesignSpace.default().defaults()
    d["meta"].update(meta)
    return d


def _skirt(length: float = 0.4) -> dict:
    d = _design(bottom="PencilSkirt")
    d["pencil-skirt"]["length"] = length
    return d


def _shorts() -> dict:
    d = _design(bottom="Pants")
    d["pants"]["length"] = 0.3
    return d


def _dress() -> dict:
    return _design(upper="FittedShirt", bottom="SkirtCircle")


def _spec_of(design: dict) -> dict:
    from aipparel.garments import build
    from aipparel.pattern import to_spec

    return to_spec(build(design))


def _records(path: Path, *records: dict) -> Path:
    path.write_text("".join(json.dumps(r) + "\n" for r in records))
    return path


def _files(folder: Path) -> dict[Path, bytes]:
    if not folder.exists():
        return {}
    return {p.relative_to(folder): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def _one_error_line(result, *needles: str) -> str:
    lines = _lines(result.stderr)
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("error: "), lines
    assert "Traceback" not in result.stderr and "Traceback" not in result.stdout
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    return lines[0]


def _build(*args: str):
    return invoke("data", "build", *args)


def test_designs_record_without_panels_exits_1_and_writes_nothing(tmp_path):
    good = {"id": "ok", "design": _skirt(), "specification": _spec_of(_skirt())}
    empty = {**BASE, "pattern": {**BASE["pattern"], "panels": {}, "stitches": []}}
    empty["pattern"]["panel_order"] = []
    src = _records(
        tmp_path / "d.jsonl", good, {"id": "bad", "design": _skirt(), "specification": empty}
    )
    out = tmp_path / "out"
    res = _build("--designs", str(src), "--out", str(out))
    assert res.exit_code == 1
    _one_error_line(res, f"{src}:2:", "not a valid pattern", "no_panels")
    assert not out.exists()


def test_designs_record_with_an_unsewable_specification_exits_1(tmp_path):
    spec = mutated(put(f"{FL}.edges[1].endpoints", [1, 7]))
    src = _records(tmp_path / "d.jsonl", {"id": "bad", "design": _skirt(), "specification": spec})
    res = _build("--designs", str(src), "--out", str(tmp_path / "out"))
    assert res.exit_code == 1
    _one_error_line(res, f"{src}:1:", "specification", "not a valid pattern")
    assert not (tmp_path / "out").exists()


def test_shorts_design_with_a_dress_pattern_is_refused(tmp_path):
    good = {"id": "ok", "design": _skirt(), "specification": _spec_of(_skirt())}
    wrong = {"id": "shorts", "design": _shorts(), "specification": _spec_of(_dress())}
    src = _records(tmp_path / "d.jsonl", good, wrong)
    out = tmp_path / "out"
    res = _build("--designs", str(src), "--out", str(out), "--block", "1")
    assert res.exit_code == 1
    line = _one_error_line(res, f"{src}:2:", "shorts", "disagree", "pant_f_l", "skirt_front")
    assert "Pants" in line
    assert not out.exists()  # not even the resumable blocks of the first record


def test_a_design_of_another_length_is_refused(tmp_path):
    wrong = {"id": "long", "design": _skirt(0.9), "specification": _spec_of(_skirt(0.3))}
    src = _records(tmp_path / "d.jsonl", wrong)
    res = _build("--designs", str(src), "--out", str(tmp_path / "out"))
    assert res.exit_code == 1
    _one_error_line(res, f"{src}:1:", "disagree", "in height")


def test_a_refused_record_leaves_the_previous_build_untouched(tmp_path):
    good = {"id": "ok", "design": _skirt(), "specification": _spec_of(_skirt())}
    out = tmp_path / "out"
    first = _build("--designs", str(_records(tmp_path / "a.jsonl", good)), "--out", str(out))
    assert first.exit_code == 0, first.stderr
    before = _files(out)
    assert Path("build.json") in before
    wrong = {"id": "shorts", "design": _shorts(), "specification": _spec_of(_dress())}
    src = _records(tmp_path / "b.jsonl", good, wrong)
    res = _build("--designs", str(src), "--out", str(out), "--overwrite")
    assert res.exit_code == 1
    _one_error_line(res, f"{src}:2:")
    assert _files(out) == before


def test_a_design_the_builder_cannot_build_keeps_its_specification_unchecked(tmp_path):
    """GarmentCode's own pattern of a design outside what the builder makes is still
    GarmentCode's pattern: kept, and counted as not compared."""
    from aipparel.data.dataset import read_dataset

    odd = _skirt()
    odd["pencil-skirt"]["style_side_cut"] = "Sun"
    src = _records(
        tmp_path / "d.jsonl", {"id": "sun", "design": odd, "specification": _spec_of(_skirt())}
    )
    out = tmp_path / "out"
    res = _build("--designs", str(src), "--out", str(out))
    assert res.exit_code == 0, res.stderr
    manifest = json.loads((out / "build.json").read_text())
    assert sum(manifest["unchecked"].values()) == 1
    assert "not implemented" in next(iter(manifest["unchecked"]))
    assert "1 records were kept without that comparison" in (out / "README.md").read_text()
    assert [r.id for r in read_dataset(out)] == ["sun"]


def test_refusals_through_a_real_process(tmp_path):
    wrong = {"id": "shorts", "design": _shorts(), "specification": _spec_of(_dress())}
    src = _records(tmp_path / "d.jsonl", wrong)
    res = run_cli("data", "build", "--designs", str(src), "--out", "out", cwd=tmp_path)
    assert res.returncode == 1
    _one_error_line(res, f"{src}:1:", "disagree")
    assert not (tmp_path / "out").exists()
    body = tmp_path / "body.yaml"
    body.write_text("body: {waist: [80\n")
    res = run_cli("data", "build", "--num", "1", "--body", str(body), "--out", "out", cwd=tmp_path)
    assert res.returncode == 2
    _one_error_line(res, f"{body}:2:", "invalid YAML")
    assert not (tmp_path / "out").exists()


def _mean_all_yaml(**changes: Any) -> str:
    from aipparel.garments import MEAN_ALL

    body = {**MEAN_ALL, **changes}
    return yaml_dump({"body": {k: v for k, v in body.items() if v is not _DROP}})


_DROP = object()


def yaml_dump(data: Any) -> str:
    import yaml

    return yaml.safe_dump(data)


BODY_CASES = [
    ("invalid_yaml", "body:\n  waist: 80\n   hips: 3\n", ["b.yaml:3:8:", "invalid YAML"]),
    ("unclosed_list", "body: [1, 2\n", ["b.yaml:2:1:", "invalid YAML"]),
    ("empty", "", ["b.yaml:", "empty"]),
    ("not_a_mapping", "- 1\n- 2\n", ["b.yaml:", "expected a mapping"]),
    ("body_not_a_mapping", "body: 5\n", ["b.yaml:", "body: expected a mapping"]),
    ("missing_measurement", _mean_all_yaml(waist=_DROP), ["b.yaml:", "missing measurements waist"]),
    ("non_numeric", _mean_all_yaml(hips="wide"), ["b.yaml:", "body.hips: expected a number"]),
    ("negative", _mean_all_yaml(waist=-3), ["b.yaml:", "body.waist: must be positive"]),
    ("zero", _mean_all_yaml(height=0), ["b.yaml:", "body.height: must be positive"]),
    ("not_finite", _mean_all_yaml(bust=float("nan")), ["b.yaml:", "body.bust: expected a finite"]),
    ("not_utf8", b"body: {waist: caf\xe9}\n", ["b.yaml:", "not UTF-8"]),
    ("missing_file", None, ["b.yaml:", "file not found"]),
]


@pytest.mark.parametrize("name, content, needles", BODY_CASES, ids=[c[0] for c in BODY_CASES])
def test_corrupt_body_file_is_one_line_exit_2(tmp_path, name, content, needles):
    body = tmp_path / "b.yaml"
    if isinstance(content, bytes):
        body.write_bytes(content)
    elif content is not None:
        body.write_text(content)
    out = tmp_path / "out"
    res = _build("--num", "1", "--body", str(body), "--out", str(out))
    assert res.exit_code == 2
    _one_error_line(res, *needles)
    assert not out.exists()


def test_corrupt_body_file_leaves_the_previous_build(tmp_path):
    good = {"id": "ok", "design": _skirt(), "specification": _spec_of(_skirt())}
    src = _records(tmp_path / "a.jsonl", good)
    out = tmp_path / "out"
    assert _build("--designs", str(src), "--out", str(out)).exit_code == 0
    before = _files(out)
    body = tmp_path / "b.yaml"
    body.write_text(_mean_all_yaml(waist=0))
    res = _build("--designs", str(src), "--out", str(out), "--body", str(body), "--overwrite")
    assert res.exit_code == 2
    _one_error_line(res, "b.yaml:", "body.waist")
    assert _files(out) == before


@pytest.mark.reference
def test_every_reference_record_agrees_with_its_design(reference_records):
    """The rule accepts GarmentCode's own patterns of all 1,500 reference designs."""
    from aipparel.data.dataset import design_disagreement
    from aipparel.pattern import from_spec

    refused = [
        (r["id"], why)
        for r in reference_records
        if (why := design_disagreement(r["design"], from_spec(r["specification"])))
    ]
    assert len(reference_records) == 1500 and refused == []


@pytest.mark.reference
def test_reference_shorts_with_a_reference_dress_disagree(reference_records):
    from aipparel.data.dataset import design_disagreement
    from aipparel.pattern import from_spec

    meta = [(r, r["design"]["meta"]) for r in reference_records]
    shorts = next(r for r, m in meta if m["bottom"]["v"] == "Pants" and m["upper"]["v"] is None)
    dress = next(r for r, m in meta if m["upper"]["v"] and m["bottom"]["v"] == "SkirtCircle")
    why = design_disagreement(shorts["design"], from_spec(dress["specification"]))
    assert why and "panels only in the specification" in why
