"""aipparel evaluate-model: a tiny trained model and the baselines, scored per task
under both protocols from the files the harness writes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from aipparel.cli import app
from aipparel.data.dataset import build_dataset, read_dataset
from aipparel.demo import flared_skirt
from aipparel.evaluate.harness import MeanGarment
from aipparel.evaluate.prompts import check
from aipparel.train.config import load_config
from aipparel.train.loop import train

runner = CliRunner()
SHIPPED = Path(__file__).resolve().parents[1] / "configs" / "default_cpu.yaml"
TASKS = ("image", "description", "occasion", "image_text", "edit")


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ds") / "ds"
    build_dataset(out, num=8, seed=5, edits_per_garment=1, image_size=64)
    return out


@pytest.fixture(scope="module")
def trained(built, tmp_path_factory) -> Path:
    run = tmp_path_factory.mktemp("run") / "run"
    cfg = load_config(SHIPPED, [
        f"data.shards=[{built}]", f"log.out_dir={run}", "model.image_size=64",
        "model.small.hidden=32", "model.small.layers=1", "model.small.heads=2",
        "optim.batch_size=2", "optim.max_steps=3", "optim.warmup_steps=1",
        "log.val_batches=0", "data.max_length=2048", "data.skip_flagged=false",
    ])  # fmt: skip
    train(cfg)
    return run / "final"


def _evaluate(pred: Path, gt: Path, protocol: str) -> dict:
    args = ["evaluate", "--pred", str(pred), "--gt", str(gt), "--json", "--protocol", protocol]
    r = runner.invoke(app, args)
    assert r.exit_code == 0, r.output
    return json.loads(r.output)


def test_a_tiny_model_end_to_end_equals_evaluate_on_its_files(built, trained, tmp_path) -> None:
    out = tmp_path / "eval"
    args = [
        "evaluate-model", str(trained), "--data", str(built), "--split", "train",
        "--task", "all", "--limit", "2", "--out", str(out), "--max-new-tokens", "48",
    ]  # fmt: skip
    r = runner.invoke(app, args)
    assert r.exit_code == 0, r.output
    assert "Protocol: paper" in r.output and "Protocol: project" in r.output
    report = json.loads((out / "report.json").read_text())
    assert set(report["tasks"]) == set(TASKS)
    for task in TASKS:
        f = report["tasks"][task]
        assert f["samples"] == 2 and 0 <= f["decodable"] <= 1 and f["seconds_per_garment"] > 0
        assert len(list((out / task / "pred").glob("*_specification.json"))) == 2
        assert len(list((out / task / "gt").glob("*_specification.json"))) == 2
        for protocol in ("project", "paper"):
            alone = _evaluate(out / task / "pred", out / task / "gt", protocol)
            ours = f[protocol]
            assert ours["metrics"] == alone["metrics"] and ours["counts"] == alone["counts"]
            assert ours["by_garment_type"]
        if task == "edit":
            assert f["project"]["by_edit_family"]
    assert (out / "contact_sheet.png").stat().st_size > 1000
    # resumable: nothing is generated again
    stamps = {p: p.stat().st_mtime_ns for p in out.glob("*/pred/*.json")}
    r = runner.invoke(app, args)
    assert r.exit_code == 0, r.output
    assert {p: p.stat().st_mtime_ns for p in out.glob("*/pred/*.json")} == stamps


def test_the_baselines(built, tmp_path) -> None:
    # retrieval on the training split finds each sample itself: perfect scores
    out = tmp_path / "retrieval"
    r = runner.invoke(app, ["evaluate-model", "--baseline", "retrieval", "--data", str(built),
                            "--split", "train", "--limit", "3", "--out", str(out)])  # fmt: skip
    assert r.exit_code == 0, r.output
    rep = json.loads((out / "report.json").read_text())
    for task in TASKS:
        m = rep["tasks"][task]["project"]["metrics"]
        assert m["accuracy"] == 1.0 and m["panel_l2"] == pytest.approx(0.0, abs=1e-9), task
    # copy-source does edits only, and scores below a perfect edit
    out = tmp_path / "copy"
    r = runner.invoke(app, ["evaluate-model", "--baseline", "copy-source", "--data", str(built),
                            "--split", "train", "--out", str(out)])  # fmt: skip
    assert r.exit_code == 0, r.output
    rep = json.loads((out / "report.json").read_text())
    assert "skipped" in rep["tasks"]["image"] and "skipped" not in rep["tasks"]["edit"]
    edit = rep["tasks"]["edit"]["project"]["metrics"]
    assert edit["panel_l2"] is None or edit["panel_l2"] > 0 or edit["accuracy"] < 1
    # a second run of other tasks into the same folder keeps the first run's tasks
    out = tmp_path / "split_runs"
    for task in ("occasion", "edit"):
        r = runner.invoke(app, ["evaluate-model", "--baseline", "retrieval", "--data", str(built),
                                "--split", "train", "--limit", "2", "--task", task,
                                "--out", str(out)])  # fmt: skip
        assert r.exit_code == 0, r.output
    rep = json.loads((out / "report.json").read_text())
    assert list(rep["tasks"]) == ["occasion", "edit"]
    assert "| occasion |" in (out / "report.md").read_text()
    # mean-garment: one pattern of the commonest panel set for every input
    rows = list(read_dataset(built, split="train"))
    mean = MeanGarment(rows)
    assert tuple(sorted(mean.pattern.panels)) == mean.panels
    sets = [
        tuple(sorted(json.loads(json.dumps(r.specification))["pattern"]["panels"])) for r in rows
    ]
    assert sets.count(mean.panels) == max(sets.count(s) for s in set(sets))


def test_structural_expectations_read_the_pattern() -> None:
    skirt = flared_skirt(length=90)
    got = dict(check(skirt, {"bottom": "skirt", "no_parts": ["torso"], "sleeves": False,
                             "parts": ["pants"]}))  # fmt: skip
    assert got == {"bottom skirt": True, "no torso": True, "sleeves False": True,
                   "has pants": False}  # fmt: skip


def test_shipped_prompts_are_readable_and_cover_every_task() -> None:
    from aipparel.evaluate.prompts import read_prompts

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "prompts" / "freeform.jsonl"
    prompts = read_prompts(path)
    assert len(prompts) >= 40
    assert {p.task for p in prompts} == {"text", "occasion", "image", "image_text", "edit"}


def test_prompts_are_scored_with_a_model(trained, tmp_path) -> None:
    from aipparel.evaluate.prompts import score_prompts
    from aipparel.model import AIpparelModel

    f = tmp_path / "p.jsonl"
    f.write_text(
        '{"id": "a", "task": "text", "text": "a long skirt", "expect": {"bottom": "skirt"}}\n'
        '{"id": "b", "task": "occasion", "text": "a ski trip", "expect": {"sleeves": true, '
        '"parts": ["torso"]}}\n'
    )
    res = score_prompts(AIpparelModel.from_pretrained(trained), f, tmp_path / "o",
                        max_new_tokens=40)  # fmt: skip
    assert res["prompts"] == 2 and res["checks"] == 3 and 0 <= res["share"] <= 1
    assert (tmp_path / "o" / "a_specification.json").exists()


def test_bad_input_is_one_line(built, tmp_path) -> None:
    cases = [
        (["evaluate-model", "--data", str(built)], "give a model folder or --baseline"),
        (["evaluate-model", str(tmp_path / "nope"), "--data", str(built)], "cannot load the model"),
        (["evaluate-model", "--baseline", "magic", "--data", str(built)], "--baseline: expected"),
        (["evaluate-model", "--baseline", "retrieval", "--data", str(tmp_path)], "not a built dataset"),
        (["evaluate-model", "--baseline", "retrieval", "--data", str(built), "--task", "hats"], "--task"),
        (["evaluate-model", "--baseline", "retrieval", "--data", str(built), "--limit", "0"], "--limit"),
    ]  # fmt: skip
    for args, msg in cases:
        r = runner.invoke(app, args)
        assert r.exit_code != 0 and msg in r.output, (args, r.output)
        assert "Traceback" not in r.output


def test_baselines_can_draw_on_another_build(built, tmp_path) -> None:
    """--index-data: retrieval and mean-garment answer from another build's train
    split (the training build, when --data is a separately built test set)."""
    out = tmp_path / "indexed"
    r = runner.invoke(app, ["evaluate-model", "--baseline", "retrieval", "--data", str(built),
                            "--index-data", str(built), "--split", "train", "--limit", "2",
                            "--task", "image", "--out", str(out)])  # fmt: skip
    assert r.exit_code == 0, r.output
    m = json.loads((out / "report.json").read_text())["tasks"]["image"]["project"]["metrics"]
    assert m["accuracy"] == 1.0  # the index holds these very samples
    r = runner.invoke(app, ["evaluate-model", "--baseline", "mean-garment", "--data", str(built),
                            "--index-data", str(tmp_path), "--out", str(out)])  # fmt: skip
    assert r.exit_code == 2 and "--index-data" in r.output and "not a built dataset" in r.output
