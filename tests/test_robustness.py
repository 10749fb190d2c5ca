"""Each crash the fuzzer found (issue 21) ends in a value or a documented error:
one case per fault, each of which raised something else before."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from aipparel.cli import EXIT_CRASH, _crashed, app
from aipparel.pattern.errors import SpecError
from aipparel.pattern.geometry import arc_geometry
from aipparel.pattern.render import build_scene, render_file
from aipparel.pattern.spec import LIMITS, load_pattern
from aipparel.pattern.validate import validate
from aipparel.tokenizer import PatternTokenizer, build_text_tokenizer
from aipparel.tokenizer.commands import EncodeError

runner = CliRunner()


@pytest.fixture(scope="module")
def hoodie(reference_dir) -> dict:
    path = reference_dir / "garmentcode" / "examples" / "hoody_mean_specification.json"
    return json.loads(path.read_text())


@pytest.fixture(scope="module")
def tok() -> PatternTokenizer:
    return PatternTokenizer(build_text_tokenizer())


def _write(tmp_path: Path, spec: dict, name: str = "case.json") -> Path:
    path = tmp_path / name
    path.write_text(json.dumps(spec))
    return path


def _views(pattern, tmp_path: Path) -> None:
    for view in ("flat", "front", "back"):
        build_scene(pattern, view, names=True, stitches=True)
    render_file(pattern, tmp_path / "x.svg", names=True, stitches=True)
    render_file(pattern, tmp_path / "x.png", names=True, width=300)


def test_a_panel_whose_vertices_coincide_is_left_out_of_drawings_and_exports(
    hoodie, tmp_path
) -> None:
    spec = copy.deepcopy(hoodie)
    name = next(iter(spec["pattern"]["panels"]))
    panel = spec["pattern"]["panels"][name]
    panel["vertices"] = [[0.0, 0.0]] * len(panel["vertices"])  # raised GEOSException / IndexError
    p = load_pattern(_write(tmp_path, spec))
    _views(p, tmp_path)
    assert any(f.panel == name for f in validate(p))
    from aipparel.pattern.export import export_pattern

    for fmt in ("dxf", "svg"):  # raised "A linearring requires at least 4 coordinates"
        export_pattern(p, tmp_path / f"x.{fmt}")


def test_an_arc_between_coincident_points_is_a_point() -> None:
    arc = arc_geometry((1.0, 2.0), (1.0, 2.0), 5.0, False, True)  # raised ValueError
    assert arc.length == 0.0
    assert np.allclose(arc.point(np.array([0.0, 0.5, 1.0])), [[1, 2]] * 3)


def test_an_unchecked_pattern_with_dangling_indices_draws_and_refuses_to_encode(
    hoodie, tmp_path, tok
) -> None:
    spec = copy.deepcopy(hoodie)
    spec["pattern"]["stitches"][0][0]["panel"] = "nowhere"  # raised KeyError in render
    panel = next(iter(spec["pattern"]["panels"].values()))
    panel["edges"][0]["endpoints"] = [0, 999]  # raised IndexError in geometry
    path = _write(tmp_path, spec)
    with pytest.raises(SpecError):
        load_pattern(path)
    p = load_pattern(path, check=False)
    _views(p, tmp_path)
    with pytest.raises(EncodeError):  # raised IndexError / TypeError
        tok.encode(p)


def test_a_lone_surrogate_in_a_panel_name_is_refused_with_its_path(hoodie, tmp_path) -> None:
    spec = copy.deepcopy(hoodie)
    panels = spec["pattern"]["panels"]
    name = next(iter(panels))
    panels["\ud800" + name] = panels.pop(name)
    path = tmp_path / "s.json"
    path.write_bytes(json.dumps(spec).encode("utf-8"))  # json writes the \ud800 escape
    with pytest.raises(SpecError, match="lone surrogate") as err:
        load_pattern(path, check=False)  # the SVG writer raised UnicodeEncodeError
    assert err.value.path == "panels"


def test_decode_text_refuses_a_lone_surrogate(tok) -> None:
    with pytest.raises(EncodeError, match="lone surrogate"):  # raised TypeError
        tok.decode_text("<pattern_start>\ud800<pattern_end>")


def test_a_duplicated_panel_key_is_refused_not_dropped(hoodie, tmp_path) -> None:
    text = json.dumps(hoodie)
    name = next(iter(hoodie["pattern"]["panels"]))
    key = json.dumps(name)
    text = text.replace(key + ":", key + ': {"vertices": [], "edges": []}, ' + key + ":", 1)
    path = tmp_path / "dup.json"
    path.write_text(text)
    with pytest.raises(SpecError, match="appears twice"):  # loaded as valid before
        load_pattern(path)
    with pytest.raises(SpecError, match="appears twice"):
        load_pattern(text)


def test_size_limits_refuse_before_the_work(hoodie, tmp_path, monkeypatch) -> None:
    spec = copy.deepcopy(hoodie)
    base = next(iter(spec["pattern"]["panels"].values()))
    for i in range(LIMITS.panels + 1):
        spec["pattern"]["panels"][f"copy_{i}"] = base  # 60,000 panels kept render busy
    with pytest.raises(SpecError, match="more than the limit"):
        load_pattern(_write(tmp_path, spec, "many.json"))
    spec = copy.deepcopy(hoodie)
    panel = next(iter(spec["pattern"]["panels"].values()))
    n = LIMITS.vertices + 1
    panel["vertices"] = [[np.cos(i / n * 6.28) * 30, np.sin(i / n * 6.28) * 30] for i in range(n)]
    panel["edges"] = [{"endpoints": [i, (i + 1) % n]} for i in range(n)]
    with pytest.raises(SpecError, match="vertices, more than the limit"):
        load_pattern(_write(tmp_path, spec, "dense.json"))
    monkeypatch.setattr(LIMITS, "file_bytes", 1000)  # a 50 MB file ran 80 s and 2.1 GB
    with pytest.raises(SpecError, match="larger than the limit"):
        load_pattern(_write(tmp_path, hoodie, "big.json"))


def test_huge_values_are_abbreviated_and_rotations_are_degrees(hoodie, tmp_path) -> None:
    spec = copy.deepcopy(hoodie)
    panel = next(iter(spec["pattern"]["panels"].values()))
    panel["translation"] = [10**400, 0, 0]
    with pytest.raises(SpecError) as err:
        load_pattern(_write(tmp_path, spec))
    assert len(str(err.value)) < 200 and "1.000e+400" in str(err.value)
    spec = copy.deepcopy(hoodie)
    next(iter(spec["pattern"]["panels"].values()))["rotation"] = [1e300, 0, 0]
    with pytest.raises(SpecError, match="degrees"):
        load_pattern(_write(tmp_path, spec))


def test_a_rotated_hood_renders_with_names(hoodie, tmp_path) -> None:
    spec = copy.deepcopy(hoodie)
    spec["pattern"]["panels"]["left_hood"]["rotation"] = [90, 90, 90]  # a 47-line traceback
    r = runner.invoke(app, ["render", str(_write(tmp_path, spec)), "--view", "front", "--names",
                            "-o", str(tmp_path / "h.png")])  # fmt: skip
    assert r.exit_code == 0, r.output


def test_a_crash_is_one_line_with_its_own_exit_code_and_a_log(tmp_path, capsys) -> None:
    try:
        raise RuntimeError("boom " + "x" * 500)
    except RuntimeError as err:
        code = _crashed(err)
    assert code == EXIT_CRASH and EXIT_CRASH not in (0, 1, 2)
    line = capsys.readouterr().err.strip()
    assert "\n" not in line and "RuntimeError: boom" in line and len(line) < 400
    log = Path(line.split("the traceback is in ")[1].split(";")[0])
    assert "Traceback" in log.read_text()
    log.unlink()


@pytest.mark.parametrize("command", ["validate", "render", "tokenize"])
def test_the_cli_answers_each_broken_file_in_one_line(command, hoodie, tmp_path) -> None:
    broken = {
        "digits": '{"pattern": {"panels": {"a": {"vertices": [[' + "1" * 100_000 + ", 0]]}}}}",
        "dup": json.dumps(hoodie).replace('"panels": {', '"panels": {"x": {}, "x": {}, ', 1),
        "surrogate": json.dumps({"pattern": {"panels": {"\ud800": {"vertices": [], "edges": []}}}}),
    }
    for name, text in broken.items():
        path = tmp_path / f"{name}.json"
        path.write_text(text, encoding="utf-8", errors="surrogatepass")
        args = [command, str(path)] + (
            ["-o", str(tmp_path / "o.png")] if command == "render" else []
        )
        r = runner.invoke(app, args)
        assert r.exit_code not in (0, EXIT_CRASH), (name, r.output)
        assert "Traceback" not in r.output
        assert len([ln for ln in r.output.splitlines() if ln.strip()]) == 1, (name, r.output)
