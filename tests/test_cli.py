"""The command line on good input: validate, render, demo."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from PIL import Image
from typer.testing import CliRunner

from aipparel.cli import app
from aipparel.demo import flared_skirt

REFERENCE = Path(__file__).resolve().parents[2] / "shared" / "reference"
runner = CliRunner()


@pytest.fixture()
def skirt_file(tmp_path) -> Path:
    return flared_skirt().save(tmp_path / "skirt_specification.json")


def test_validate_valid_pattern_exits_0(skirt_file):
    result = runner.invoke(app, ["validate", str(skirt_file)])
    assert result.exit_code == 0, result.output
    assert "valid: 4 panels, 6 stitches, 0 errors" in result.output


def test_validate_json_is_one_object(skirt_file):
    result = runner.invoke(app, ["validate", str(skirt_file), "--json"])
    assert result.exit_code == 0
    report = json.loads(result.output)
    assert report["valid"] is True and report["errors"] == 0 and report["findings"] == []


def test_validate_reports_warnings_but_exits_0(tmp_path):
    spec = flared_skirt().to_spec()
    spec["pattern"]["panels"]["wb_front"]["vertices"][1][0] *= (
        1.5  # waistband now 50% longer than the waist
    )
    spec["pattern"]["panels"]["wb_front"]["vertices"][2][0] *= 1.5
    path = tmp_path / "gathered.json"
    path.write_text(json.dumps(spec))
    result = runner.invoke(app, ["validate", str(path), "--json"])
    assert result.exit_code == 0
    report = json.loads(result.output)
    assert report["counts"].get("stitch_length_mismatch", 0) >= 1 and report["errors"] == 0


@pytest.mark.parametrize("view", ["flat", "front", "back"])
@pytest.mark.parametrize("suffix", [".png", ".svg"])
def test_render_writes_each_view(skirt_file, tmp_path, view, suffix):
    out = tmp_path / f"skirt_{view}{suffix}"
    result = runner.invoke(
        app, ["render", str(skirt_file), "-o", str(out), "--view", view, "--names", "--stitches"]
    )
    assert result.exit_code == 0, result.output
    assert f"wrote {out}" in result.output
    if suffix == ".png":
        with Image.open(out) as img:
            assert img.width == 1200
    else:
        assert out.read_text().startswith("<svg")


def test_render_refuses_unknown_format_in_one_line(skirt_file, tmp_path):
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "aipparel.cli",
            "render",
            str(skirt_file),
            "-o",
            str(tmp_path / "x.gif"),
        ],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "x.gif" in lines[0] and "Traceback" not in proc.stderr
    assert not (tmp_path / "x.gif").exists()


def test_demo_writes_what_it_says(tmp_path):
    out = tmp_path / "demo"
    result = runner.invoke(app, ["demo", "--out", str(out)])
    assert result.exit_code == 0, result.output
    for name in (
        "skirt_specification.json",
        "skirt_flat.svg",
        "skirt_flat.png",
        "skirt_front.png",
        "skirt_back.png",
    ):
        assert (out / name).exists(), name
        assert str(out / name) in result.output
    assert "validated: valid" in result.output


@pytest.mark.reference
def test_validate_exits_0_on_the_examples():
    examples = sorted((REFERENCE / "garmentcode" / "examples").glob("*.json"))
    outputs = sorted((REFERENCE / "aipparel_outputs").glob("*_specification.json"))
    if not examples:
        pytest.skip(
            "../shared/reference not found: reference-data tests need the shared reference folder"
        )
    for path in examples + outputs:
        result = runner.invoke(app, ["validate", str(path)])
        assert result.exit_code == 0, (path, result.output)


def test_version() -> None:
    r = runner.invoke(app, ["--version"])
    assert r.exit_code == 0 and r.output.startswith("aipparel ")


def test_a_huge_integer_literal_is_one_line(tmp_path) -> None:
    """json.loads raises a bare ValueError past 4,300 digits; it must read as a SpecError."""
    bad = tmp_path / "huge.json"
    bad.write_text('{"pattern": {"panels": {"a": {"vertices": [[' + "9" * 5000 + ", 0]]}}}}")
    for args in (["validate", str(bad)], ["render", str(bad), "-o", str(tmp_path / "x.png")],
                 ["tokenize", str(bad)]):  # fmt: skip
        r = runner.invoke(app, args)
        assert r.exit_code == 2, (args, r.output)
        assert "4300 digits" in r.output and "Traceback" not in r.output, args
        assert len(r.output.strip().splitlines()) == 1, args


def test_sample_to_a_jsonl_path_writes_jsonl(tmp_path) -> None:
    out = tmp_path / "x.jsonl"
    r = runner.invoke(app, ["sample", "--num", "2", "--seed", "1", "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert out.is_file() and len(out.read_text().splitlines()) == 2
    r = runner.invoke(
        app, ["sample", "--num", "1", "--out", str(tmp_path / "y.jsonl"), "--format", "folders"]
    )
    assert r.exit_code == 2 and "drop the .jsonl suffix" in r.output
