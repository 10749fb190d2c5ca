"""Random garments: the generate loop and ``aipparel sample``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from aipparel.cli import app
from aipparel.garments import DesignSpace
from aipparel.garments.builder import GarmentError, build
from aipparel.garments.generate import Tally, generate, reason_kind
from aipparel.garments.sampling import sample
from aipparel.pattern import from_spec, load_pattern, validate

runner = CliRunner()
SPACE = DesignSpace.default()


def _files(folder: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()
    }


def test_generate_is_deterministic_and_counts_refusals():
    t1, t2 = Tally(), Tally()
    one = list(generate(4, 11, tally=t1))
    two = list(generate(4, 11, tally=t2))
    assert [g.id for g in one] == [g.id for g in two]
    assert [g.design for g in one] == [g.design for g in two]
    assert all(a.pattern.same_as(b.pattern) for a, b in zip(one, two, strict=True))
    assert t1.accepted == 4 and t1.attempts == 4 + sum(t1.reasons.values())
    assert t1.reasons == t2.reasons
    for g in one:
        assert g.id.startswith("rand_") and len(g.id) == 15
        assert not [f for f in validate(g.pattern) if f.severity == "error"]
        assert SPACE.validate(g.design) == []
        # generate skips re-reading the sampled design: the same pattern as build's
        assert build(g.design).same_as(g.pattern)
    assert [g.id for g in generate(4, 12)] != [g.id for g in one]


def test_reason_kind_drops_numbers_and_names():
    assert reason_kind("rejected: total length 190.2 cm reaches below the floor (145.7 cm)") == (
        "rejected: total length reaches below the floor"
    )
    assert reason_kind("rejected: self-intersecting panel right_ftorso (self_intersection)") == (
        "rejected: self-intersecting panel"
    )


def test_generate_refuses_negative_counts_and_gives_up():
    with pytest.raises(ValueError):
        list(generate(-1, 0))
    from aipparel.garments.builder import GarmentError

    empty = DesignSpace.from_dict(
        {
            "meta": {
                "upper": {
                    "v": None,
                    "range": ["Shirt", None],
                    "type": "select_null",
                    "default_prob": 1.0,
                },
                "wb": {
                    "v": None,
                    "range": ["StraightWB", None],
                    "type": "select_null",
                    "default_prob": 1.0,
                },
                "bottom": {
                    "v": None,
                    "range": ["Pants", None],
                    "type": "select_null",
                    "default_prob": 1.0,
                },
            }
        }
    )
    with pytest.raises(GarmentError, match="only 0 of 2 garments built in 5 attempts"):
        list(generate(2, 0, space=empty, max_attempts=5))


def test_sample_folders_layout_and_determinism(tmp_path):
    out1, out2 = tmp_path / "a", tmp_path / "b"
    for out in (out1, out2):
        result = runner.invoke(app, ["sample", "--num", "3", "--seed", "5", "--out", str(out)])
        assert result.exit_code == 0, result.output
        assert f"wrote 3 garments to {out}" in result.output
    assert _files(out1) == _files(out2)
    ids = sorted(p.name for p in out1.iterdir())
    assert len(ids) == 3 and not [p for p in out1.iterdir() if p.name.startswith(".")]
    for gid in ids:
        pattern = load_pattern(out1 / gid / f"{gid}_specification.json")
        assert pattern.panels
        params = yaml.safe_load((out1 / gid / f"{gid}_design_params.yaml").read_text())
        values = SPACE.to_values(params["design"])  # GarmentCode's full form
        assert values["meta"]["upper"] in ("Shirt", "FittedShirt", None)


def test_sample_jsonl_matches_folders(tmp_path):
    jl = tmp_path / "g.jsonl"
    result = runner.invoke(
        app, ["sample", "--num", "3", "--seed", "5", "--out", str(jl), "--format", "jsonl"]
    )
    assert result.exit_code == 0, result.output
    records = [json.loads(line) for line in jl.read_text().splitlines()]
    folders = tmp_path / "f"
    runner.invoke(app, ["sample", "--num", "3", "--seed", "5", "--out", str(folders)])
    assert sorted(r["id"] for r in records) == sorted(p.name for p in folders.iterdir())
    for r in records:
        on_disk = load_pattern(folders / r["id"] / f"{r['id']}_specification.json")
        assert from_spec(r["specification"]).same_as(on_disk)
    assert not list(tmp_path.glob(".*partial"))


def test_sample_with_garmentcode_fits(tmp_path):
    """``--garmentcode-fits`` builds every garment with GarmentCode's own fit
    numerics, and leaves the default on afterwards."""
    from aipparel.garments.builder import operators

    jl = tmp_path / "g.jsonl"
    args = ["sample", "--num", "4", "--seed", "2", "--out", str(jl), "--format", "jsonl"]
    result = runner.invoke(app, [*args, "--garmentcode-fits"])
    assert result.exit_code == 0, result.output
    assert operators._EXACT[0] is False
    records = [json.loads(line) for line in jl.read_text().splitlines()]
    assert any("right_sleeve_f" in r["specification"]["pattern"]["panels"] for r in records)
    for r in records:
        with operators.garmentcode_fits():
            want = build(SPACE.to_values(r["design"]))
        assert from_spec(r["specification"]).same_as(want), r["id"]


@pytest.mark.parametrize(
    "args, message",
    [
        (["--num", "0", "--out", "x"], "--num: must be at least 1, got 0"),
        (["--num", "2", "--out", "x.txt", "--format", "jsonl"], "give a path ending in .jsonl"),
        (
            ["--num", "2", "--out", "x", "--body", "missing.yaml"],
            "missing.yaml: cannot read body file",
        ),
    ],
)
def test_sample_bad_input_is_one_line(tmp_path, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    result = runner.invoke(app, ["sample", *args])
    assert result.exit_code == 2
    assert message in result.output
    assert len(result.output.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_sample_reads_a_body_file(tmp_path, reference_dir):
    body = reference_dir / "garmentcode" / "mean_all.yaml"
    a, b = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    for out, extra in ((a, ["--body", str(body)]), (b, [])):
        result = runner.invoke(
            app,
            ["sample", "--num", "2", "--seed", "1", "--out", str(out), "--format", "jsonl", *extra],
        )
        assert result.exit_code == 0, result.output
    assert a.read_bytes() == b.read_bytes()  # the reference file is the default body


def test_sample_folders_read_as_garmentcodedata(tmp_path):
    """``aipparel sample``'s layout is GarmentCodeData's: the dataset's loader reads it."""
    from aipparel.data.gcd import iter_gcd

    out = tmp_path / "garments_5000_0" / "default_body"
    result = runner.invoke(app, ["sample", "--num", "2", "--seed", "2", "--out", str(out)])
    assert result.exit_code == 0, result.output
    rows = list(iter_gcd(tmp_path))
    assert sorted(r.id for r in rows) == sorted(p.name for p in out.iterdir())
    for r in rows:
        on_disk = load_pattern(out / r.id / f"{r.id}_specification.json")
        assert r.pattern().same_as(on_disk)
        assert r.design == SPACE.to_values(r.design) and r.title and r.front_png


def test_early_refusals_change_no_verdict(monkeypatch):
    """The bodice refuses a torso folded clearly over itself, or a top that makes
    the garment clearly too long, before the rest of the garment is built; the
    final checks would refuse each of those designs too, and no design they
    accept is refused early."""
    import math

    import aipparel.garments.builder.shirt as shirt

    space = DesignSpace.default()
    rng = np.random.default_rng(11)
    designs = [sample(space, rng) for _ in range(160)]

    def verdicts() -> tuple[list[bool], list[str]]:
        out, reasons = [], []
        for d in designs:
            try:
                build(d)
                out.append(True)
            except GarmentError as err:
                out.append(False)
                reasons.append(err.reason)
        return out, reasons

    real, folded = shirt._folded, []

    def counting(torso):
        if real(torso):
            folded.append(torso)
            return True
        return False

    monkeypatch.setattr(shirt, "_folded", counting)
    early, reasons = verdicts()
    monkeypatch.setattr(shirt, "_folded", lambda torso: False)
    monkeypatch.setattr(shirt, "LENGTH_MARGIN", math.inf)
    late, _ = verdicts()
    assert early == late
    assert len(folded) >= 10  # the early refusals did happen
    assert sum("the top alone" in r for r in reasons) >= 2
    assert 40 < late.count(False) < 120  # a fair share of the draws is refused
