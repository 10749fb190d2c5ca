"""The dataset builder: rows, shards, splits, the card, resuming, the command line.

Sampled builds here draw from GarmentCode's design space narrowed to garments
without a top and with a circle, asymmetric circle or pencil skirt, which the
builder makes in milliseconds; everything else about the build is the real one.
"""

from __future__ import annotations

import copy
import gzip
import io
import json
import os
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pyarrow.parquet as pq
import pytest
import yaml
from PIL import Image

from aipparel.data.dataset import (
    SCHEMA,
    DatasetError,
    GarmentSample,
    build_dataset,
    read_dataset,
    sampled_id,
    split_of,
)
from aipparel.garments import DesignSpace, build
from aipparel.pattern import from_spec, to_spec, validate

CLI = [sys.executable, "-c", "from aipparel.cli import main; main()"]


def skirt_space_dict() -> dict:
    d = DesignSpace.default().to_dict()
    meta = d["design"]["meta"]
    meta["upper"]["default_prob"] = 1.0  # always the default: no top
    meta["bottom"] = {
        "v": "PencilSkirt",
        "range": ["SkirtCircle", "AsymmSkirtCircle", "PencilSkirt"],
        "type": "select",
    }
    return d


@pytest.fixture(scope="module")
def skirts() -> DesignSpace:
    return DesignSpace.from_dict(skirt_space_dict())


@pytest.fixture(scope="module")
def small_build(tmp_path_factory, skirts):
    out = tmp_path_factory.mktemp("ds") / "skirts"
    report = build_dataset(out, num=14, seed=3, space=skirts, block=8, shard_rows=5)
    return out, report


def _shard_bytes(out: Path) -> dict[str, bytes]:
    files = sorted((out / "data").glob("*.parquet"))
    return {p.name: p.read_bytes() for p in files} | {
        "README.md": (out / "README.md").read_bytes(),
        "build.json": (out / "build.json").read_bytes(),
    }


# --------------------------------------------------------------------------- ids and splits


def test_split_is_stable_and_90_5_5():
    assert split_of("rand_OQJRDHCAAR") == "train"
    assert split_of("g5") == "test"
    counts = Counter(split_of(f"rand_{i}") for i in range(20000))
    assert abs(counts["train"] / 20000 - 0.90) < 0.01
    assert abs(counts["validation"] / 20000 - 0.05) < 0.006
    assert abs(counts["test"] / 20000 - 0.05) < 0.006


def test_sampled_ids_look_like_garmentcodes():
    ids = {sampled_id(0, k) for k in range(1000)}
    assert len(ids) == 1000
    assert all(len(i) == 15 and i.startswith("rand_") and i[5:].isalnum() for i in ids)
    assert sampled_id(0, 5) == sampled_id(0, 5) != sampled_id(1, 5)


# --------------------------------------------------------------------------- a build


def test_every_row_is_complete_and_valid(small_build):
    out, report = small_build
    assert report.rows == 14 and report.complete
    rows = list(read_dataset(out))
    assert len(rows) == 14 and len({r.id for r in rows}) == 14
    for r in rows:
        assert r.split == split_of(r.id) and r.source == "sampled"
        pattern = r.pattern()
        assert not [f for f in validate(pattern) if f.severity == "error"]
        assert to_spec(build(r.design)) == r.specification  # the design's own pattern
        assert r.title and r.keywords and r.description and r.occasion
        assert r.edit_rule and r.edit_modification.startswith(r.edit_rule)
        assert r.edit_forward and r.edit_reverse and r.edit_forward != r.edit_reverse
        assert r.edited_design != r.design
        edited = r.edited_pattern()
        assert not [f for f in validate(edited) if f.severity == "error"]
        assert to_spec(build(r.edited_design)) == r.edited_specification
        for png in (r.front_png, r.back_png):
            img = Image.open(io.BytesIO(png))
            assert img.format == "PNG" and img.size == (256, 256)
    # the text varies between garments
    assert len({r.description for r in rows}) == 14


def test_shards_layout_schema_and_manifest(small_build):
    out, report = small_build
    files = sorted(p.name for p in (out / "data").glob("*.parquet"))
    assert report.shards == [f"data/{f}" for f in _ordered(files)]
    per_split = Counter()
    for name in files:
        split, idx, _, total = name[: -len(".parquet")].split("-")
        table = pq.read_table(out / "data" / name)
        assert table.schema.names == SCHEMA.names
        assert table.num_rows <= 5
        assert set(table.column("split").to_pylist()) == {split}
        per_split[split] += table.num_rows
        assert int(idx) < int(total)
    assert dict(per_split) == {k: v for k, v in report.splits.items() if v}
    manifest = json.loads((out / "build.json").read_text())
    assert manifest["rows"] == 14 and manifest["args"]["seed"] == 3
    assert sum(s["rows"] for s in manifest["shards"]) == 14
    assert not (out / ".work").exists()  # the blocks are removed once the shards exist


def _ordered(names):
    rank = {"train": 0, "validation": 1, "test": 2}
    return sorted(names, key=lambda n: (rank[n.split("-")[0]], n))


def test_card_counts_and_image_statement(small_build):
    out, report = small_build
    card = (out / "README.md").read_text()
    assert card.startswith("---\nconfigs:")
    assert "stand in for GarmentCodeData's draped renders" in card
    assert f"| all | {report.rows} |" in card
    assert f"{report.attempts} designs were tried and 14 kept" in card
    for reason, n in report.skipped.items():
        assert f"| {reason} | {n} |" in card
    assert "## Edit pairs" in card and "| panels |" in card


def test_second_run_is_a_no_op(small_build, skirts):
    out, _ = small_build
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()}
    report = build_dataset(out, num=14, seed=3, space=skirts, block=8, shard_rows=5)
    assert report.up_to_date and report.rows == 14
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()} == before
    assert "up to date" in report.summary()


def test_interrupted_build_resumes_to_the_same_bytes(small_build, skirts, tmp_path):
    out, _ = small_build
    part = tmp_path / "part"
    with pytest.raises(KeyboardInterrupt):
        build_dataset(
            part, num=14, seed=3, space=skirts, block=8, shard_rows=5, _stop_after_blocks=2
        )
    assert len(list((part / ".work").glob("block-*.json"))) == 2
    assert not (part / "build.json").exists()
    report = build_dataset(part, num=14, seed=3, space=skirts, block=8, shard_rows=5, workers=2)
    assert report.blocks_reused == 2 and report.blocks_run >= 1
    assert _shard_bytes(part) == _shard_bytes(out)


def test_other_settings_in_the_same_folder_are_refused(small_build, skirts, tmp_path):
    out, _ = small_build
    with pytest.raises(DatasetError, match="other settings"):
        build_dataset(out, num=14, seed=4, space=skirts, block=8, shard_rows=5)
    copy_dir = tmp_path / "copy"
    build_dataset(copy_dir, num=3, seed=3, space=skirts, block=8)
    report = build_dataset(copy_dir, num=4, seed=3, space=skirts, block=8, overwrite=True)
    assert report.rows == 4 and len(list(read_dataset(copy_dir))) == 4


def test_reload_through_datasets(small_build, tmp_path):
    datasets = pytest.importorskip("datasets")
    out, report = small_build
    files = {k: str(out / "data" / f"{k}-*.parquet") for k, v in report.splits.items() if v}
    ds = datasets.load_dataset("parquet", data_files=files, cache_dir=str(tmp_path / "hf"))
    assert sum(len(ds[k]) for k in ds) == 14
    train = ds["train"]
    assert train.column_names == SCHEMA.names
    row = train[0]
    assert isinstance(row["front_png"], bytes) and row["front_png"][:4] == b"\x89PNG"
    assert json.loads(row["specification"])["pattern"]["panels"]
    assert isinstance(row["keywords"], list)
    sample = GarmentSample.from_row(row)
    assert sample.pattern().panels


# --------------------------------------------------------------------------- --designs


def _reference_lines(records, n):
    picked = [r for r in records if r["design"]["meta"]["upper"]["v"] is None]
    picked = [
        r for r in picked if r["design"]["meta"]["bottom"]["v"] in ("PencilSkirt", "SkirtCircle")
    ]
    return picked[:n]


@pytest.mark.reference
def test_designs_file_uses_the_records_own_specification(reference_records, tmp_path):
    recs = copy.deepcopy(_reference_lines(reference_records, 4))
    # move one panel: the row must carry the record's pattern, not a rebuilt one
    first = recs[0]["specification"]["pattern"]["panels"]
    name = sorted(first)[0]
    first[name]["translation"][0] += 1.5
    src = tmp_path / "designs.jsonl.gz"
    with gzip.open(src, "wt") as f:
        for r in recs:
            f.write(json.dumps(r) + "\n")
    report = build_dataset(tmp_path / "out", designs=src, block=2)
    assert report.rows == 4 and not report.skipped
    rows = {r.id: r for r in read_dataset(tmp_path / "out")}
    assert set(rows) == {r["id"] for r in recs}
    for r in recs:
        row = rows[r["id"]]
        assert row.source == "designs"
        assert row.specification == to_spec(from_spec(r["specification"]))
        assert row.title and row.description and row.edit_forward
    moved = rows[recs[0]["id"]].specification["pattern"]["panels"][name]["translation"][0]
    assert moved == pytest.approx(first[name]["translation"][0])


# --------------------------------------------------------------------------- the command line


def _cli(*args, cwd=None):
    return subprocess.run([*CLI, *args], capture_output=True, text=True, cwd=cwd, timeout=300)


def _space_file(tmp_path: Path) -> Path:
    p = tmp_path / "skirts.yaml"
    p.write_text(yaml.safe_dump(skirt_space_dict(), sort_keys=False))
    return p


def test_cli_build_kill_and_resume_is_byte_identical(tmp_path):
    space = _space_file(tmp_path)
    args = ["data", "build", "--num", "12", "--seed", "5", "--space", str(space), "--block", "3"]
    whole = _cli(*args, "--out", str(tmp_path / "whole"))
    assert whole.returncode == 0, whole.stderr
    assert whole.stdout.startswith("wrote 12 garments")
    killed = tmp_path / "killed"
    proc = subprocess.Popen([*CLI, *args, "--out", str(killed)], stderr=subprocess.DEVNULL)
    deadline = time.time() + 240
    while time.time() < deadline and proc.poll() is None:
        if list((killed / ".work").glob("block-*.json")):
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the build finished before it could be killed"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (killed / "build.json").exists()
    done = len(list((killed / ".work").glob("block-*.json")))
    assert done >= 1
    again = _cli(*args, "--out", str(killed))
    assert again.returncode == 0, again.stderr
    assert not (killed / ".work").exists()
    assert _shard_bytes(killed) == _shard_bytes(tmp_path / "whole")
    noop = _cli(*args, "--out", str(killed))
    assert noop.returncode == 0 and "up to date" in noop.stdout


@pytest.mark.parametrize(
    "args, message",
    [
        (["--out", "X"], "--num"),
        (["--num", "0", "--out", "X"], "--num: must be at least 1"),
        (["--num", "2", "--workers", "0", "--out", "X"], "--workers"),
        (["--designs", "missing.jsonl", "--out", "X"], "missing.jsonl: file not found"),
        (["--designs", "bad.jsonl", "--out", "X"], "bad.jsonl:2: invalid JSON"),
        (["--designs", "wrong.jsonl", "--out", "X"], "wrong.jsonl:1: design.meta.bottom"),
        (["--num", "2", "--out", "afile"], "afile: exists and is not a folder"),
    ],
)
def test_cli_bad_input_is_one_line_and_exit_2(tmp_path, args, message):
    (tmp_path / "bad.jsonl").write_text('{"design": {}}\n{not json\n')
    (tmp_path / "wrong.jsonl").write_text('{"design": {"meta": {"bottom": "Kilt"}}}\n')
    (tmp_path / "afile").write_text("x")
    res = _cli("data", "build", *args, cwd=tmp_path)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and message in lines[0], res.stderr
