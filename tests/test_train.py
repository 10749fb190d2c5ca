"""aipparel train: a tiny model trains from a built dataset, stops, resumes to the
same losses, and logs what it did."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from typer.testing import CliRunner

from aipparel.cli import app
from aipparel.data.dataset import build_dataset
from aipparel.train.config import load_config
from aipparel.train.loop import train

runner = CliRunner()
TINY = [
    "model.image_encoder=null",
    "model.text_encoder=null",
    "model.small.hidden=32",
    "model.small.layers=1",
    "model.small.heads=2",
    "optim.batch_size=3",
    "optim.warmup_steps=2",
    "log.log_every=1",
    "log.save_every=100",
    "log.val_batches=0",
    "data.max_length=2048",
]


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ds") / "ds"
    build_dataset(out, num=10, seed=4, edits_per_garment=1, image_size=64)
    return out


SHIPPED = Path(__file__).resolve().parents[1] / "configs" / "default_cpu.yaml"


def cfg(built: Path, out: Path, *more: str):
    """The shipped configuration, shrunk: what ``_cli`` runs in a subprocess."""
    return load_config(SHIPPED, [f"data.shards=[{built}]", f"log.out_dir={out}", *TINY, *more])


def test_a_stopped_run_resumes_to_the_uninterrupted_losses(built, tmp_path) -> None:
    whole = train(cfg(built, tmp_path / "a", "optim.max_steps=6"))
    assert sorted(whole.losses) == list(range(6)) and not whole.interrupted
    first = train(cfg(built, tmp_path / "b", "optim.max_steps=6"), stop_after=3)
    assert first.interrupted and first.end_step == 3
    assert (tmp_path / "b" / "checkpoints" / "step-3").is_dir()
    rest = train(cfg(built, tmp_path / "b", "optim.max_steps=6"))
    assert rest.start_step == 3 and rest.end_step == 6
    resumed = {**first.losses, **rest.losses}
    assert resumed == pytest.approx(whole.losses, rel=1e-6)
    # the same run folder again: finished, nothing to do
    again = train(cfg(built, tmp_path / "b", "optim.max_steps=6"))
    assert again.start_step == 6 and again.losses == {}


def test_the_run_folder_says_what_happened(built, tmp_path) -> None:
    out = tmp_path / "run"
    train(cfg(built, out, "optim.max_steps=4", "log.save_every=2", "log.keep_last=1"))
    rows = [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]
    assert [r["step"] for r in rows] == [1, 2, 3, 4]
    for r in rows:
        assert r["loss"] > 0 and r["ce"] > 0 and r["regression"] >= 0
        assert r["tokens_per_s"] > 0 and 0 <= r["padding_waste"] < 1
        assert set(r["tasks"]) <= {"description", "occasion", "edit"}
    assert rows[0]["lr"] < rows[1]["lr"]  # warming up
    assert rows[-1]["lr"] == pytest.approx(0.0, abs=1e-12)  # decayed to zero
    assert [p.name for p in (out / "checkpoints").iterdir()] == ["step-4"]  # keep_last 1
    assert list((out / "tensorboard").glob("events.out.tfevents.*"))
    assert load_config(out / "config.yaml") == cfg(built, out, "optim.max_steps=4",
                                                   "log.save_every=2", "log.keep_last=1")  # fmt: skip
    info = json.loads((out / "run.json").read_text())
    assert info["torch"] and info["processes"] == 1
    assert (out / "final" / "config.json").exists() or any((out / "final").iterdir())


def test_sigint_stops_after_the_step_and_the_next_run_continues(built, tmp_path) -> None:
    out = tmp_path / "sig"
    args = [
        sys.executable,
        "-m",
        "aipparel.cli",
        "train",
        str(Path(__file__).resolve().parents[1] / "configs" / "default_cpu.yaml"),
        f"data.shards=[{built}]",
        f"log.out_dir={out}",
        *TINY,
        "optim.max_steps=400",
    ]
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    proc = subprocess.Popen(
        args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
    )
    metrics = out / "metrics.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline and (
        not metrics.exists() or len(metrics.read_text().splitlines()) < 3
    ):
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 0, stderr[-2000:]
    assert "stopped at step" in stdout
    steps = [int(p.name[5:]) for p in (out / "checkpoints").iterdir()]
    assert len(steps) == 1 and 3 <= steps[0] < 400
    done = len(metrics.read_text().splitlines())
    assert done == steps[0]  # nothing was lost: every step logged is in the checkpoint


def test_bad_configs_are_one_line(tmp_path) -> None:
    cfg_file = tmp_path / "bad.yaml"
    cfg_file.write_text("optim:\n  lrr: 1\n")
    r = runner.invoke(app, ["train", str(cfg_file)])
    assert r.exit_code == 2 and "optim.lrr: unknown key" in r.output
    good = Path(__file__).resolve().parents[1] / "configs" / "default_cpu.yaml"
    r = runner.invoke(app, ["train", str(good), f"data.shards=[{tmp_path / 'nope'}]"])
    assert r.exit_code == 2 and "is not a built dataset" in r.output
    r = runner.invoke(app, ["train", str(tmp_path / "missing.yaml")])
    assert r.exit_code == 2 and "no such file" in r.output
    assert "Traceback" not in r.output


def _train_rows(run: Path) -> dict[int, float]:
    rows = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]
    return {r["step"]: r["loss"] for r in rows if r["kind"] == "train"}


def _cli(built: Path, out: Path, *more: str) -> list[str]:
    return [
        sys.executable,
        "-m",
        "aipparel.cli",
        "train",
        str(SHIPPED),
        f"data.shards=[{built}]",
        f"log.out_dir={out}",
        *TINY,
        *more,
    ]


def test_a_run_killed_at_a_random_step_resumes_to_the_same_curve(built, tmp_path) -> None:
    more = ("optim.max_steps=10", "log.save_every=2")
    whole = train(cfg(built, tmp_path / "whole", *more))
    kill_at = random.Random().randint(3, 8)  # any step: the curve must not care
    out = tmp_path / "killed"
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    proc = subprocess.Popen(_cli(built, out, *more), env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)  # fmt: skip
    metrics = out / "metrics.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        if metrics.exists() and len(metrics.read_text().splitlines()) >= kill_at:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL, f"finished before the kill at {kill_at}"
    done = _train_rows(out)
    assert max(done) >= kill_at
    r = subprocess.run(
        [sys.executable, "-m", "aipparel.cli", "train", "--resume", str(out)],
        env=env, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    assert "finished at step 10" in r.stdout
    resumed = _train_rows(out)
    assert sorted(resumed) == list(range(1, 11)), f"killed at {kill_at}"  # no step twice
    expected = {k + 1: v for k, v in whole.losses.items()}
    assert resumed == pytest.approx(expected, rel=1e-5), f"killed at {kill_at}"


def test_two_gloo_processes_match_one_process_with_twice_the_batch(built, tmp_path) -> None:
    """``accelerate launch`` with two CPU processes: each takes one micro-batch of
    the step's global batch, so the losses are those of one process that
    accumulates the same two micro-batches."""
    more = ("optim.max_steps=4",)
    one = train(cfg(built, tmp_path / "one", *more, "optim.grad_accum=2"))
    out = tmp_path / "two"
    launch = Path(sys.executable).parent / "accelerate"
    env = {**os.environ, "PYTHONWARNINGS": "ignore", "ACCELERATE_USE_CPU": "true",
           "OMP_NUM_THREADS": "1"}  # fmt: skip
    args = [str(launch), "launch", "--multi_gpu", "--num_processes", "2", "--num_machines", "1",
            "--mixed_precision", "no", "--dynamo_backend", "no", "--main_process_port",
            str(29500 + os.getpid() % 1000), *_cli(built, out, *more)[1:]]  # fmt: skip
    r = subprocess.run(args, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    assert json.loads((out / "run.json").read_text())["processes"] == 2
    assert r.stdout.count("finished at step 4") == 1  # one report, from the main process
    two = _train_rows(out)
    assert two == pytest.approx({k + 1: v for k, v in one.losses.items()}, rel=1e-5)
    assert (out / "final").is_dir()


def test_validation_loss_and_drawn_samples(built, tmp_path) -> None:
    out = tmp_path / "val"
    train(cfg(built, out, "optim.max_steps=4", "log.eval_every=2", "data.val_split=train",
              "log.val_batches=2", "log.num_render=2", "log.render_max_tokens=48"))  # fmt: skip
    rows = [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]
    val = [r for r in rows if r["kind"] == "validation"]
    assert [r["step"] for r in val] == [2, 4]
    for r in val:
        assert r["loss"] > 0 and r["ce"] > 0 and r["regression"] >= 0
        assert 0 <= r["valid"] <= r["decoded"] <= 1
    # the same fixed batches: the loss moves only because the model learned
    assert val[0]["loss"] != val[1]["loss"]
    with Image.open(out / "samples" / "step-4.png") as sheet:
        assert sheet.width == 2 * 320 and sheet.height > 2 * 320
        assert len(np.unique(np.asarray(sheet.convert("L")))) > 10  # drawn, not blank


def test_a_run_can_start_from_a_saved_model(built, tmp_path) -> None:
    import torch

    from aipparel.model import AIpparelModel
    from aipparel.train.loop import build_for

    first = train(cfg(built, tmp_path / "first", "optim.max_steps=2"))
    saved = first.out_dir / "final"
    warm = cfg(built, tmp_path / "second", "optim.max_steps=2", f"model.init_from={saved}")
    model, _ = build_for(warm)
    want = AIpparelModel.from_pretrained(saved).state_dict()
    got = model.state_dict()
    assert set(got) == set(want) and all(torch.equal(got[k], want[k]) for k in want)
    second = train(warm)
    # the warm start begins where the first run ended, below a fresh start's first loss
    assert second.losses[0] < first.losses[0]
    bad = cfg(built, tmp_path / "third", f"model.init_from={tmp_path}")
    with pytest.raises(ValueError, match="not a saved AIpparel model"):
        build_for(bad)


def test_a_warm_start_fits_loop_starts_and_counts_its_stitch_table_again(built, tmp_path) -> None:
    """A model trained before loop starts existed: warm-started with
    ``model.loop_starts``, the run fits the table, saves it, counts the carried
    stitch table again in the tokens' new edge numbering, and carries the
    planner's and keeper's reports along (without the table's stale figures)."""
    from aipparel.model import AIpparelModel
    from aipparel.model.stitches import StitchTable, pattern_topology
    from aipparel.tokenizer.starts import FILE_NAME
    from aipparel.train.data import split_garments

    first = train(cfg(built, tmp_path / "first", "optim.max_steps=1", "model.loop_starts=false"))
    saved = first.out_dir / "final"
    assert not (saved / FILE_NAME).exists()
    garments = list(split_garments([built], "train", skip_flagged=True))
    old = AIpparelModel.from_pretrained(saved)
    old.stitch_table = StitchTable.count(garments)
    old.save_pretrained(saved)
    (saved / "planner_report.json").write_text(json.dumps({"epochs": 3, "stitch_table": {"stitches": 50.0}}))
    (saved / "keeper_report.json").write_text(json.dumps({"epochs": 2}))
    second = train(cfg(built, tmp_path / "second", "optim.max_steps=1", f"model.init_from={saved}"))
    final = AIpparelModel.from_pretrained(second.out_dir / "final")
    starts = final.tokenizer.starts
    assert starts is not None and (second.out_dir / "final" / FILE_NAME).exists()
    assert starts.panels == sum(len(g.panels) for g in garments)
    want = StitchTable.count(starts.canonical(g) for g in garments)
    for g in garments:
        plan = pattern_topology(starts.canonical(g))[0]
        assert final.stitch_table.stitches(plan) == want.stitches(plan)
    # the carried parts' reports come along; the recounted table's old figures do not
    done = second.out_dir / "final"
    assert json.loads((done / "planner_report.json").read_text()) == {"epochs": 3}
    assert json.loads((done / "keeper_report.json").read_text()) == {"epochs": 2}
