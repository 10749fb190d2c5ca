"""The edit keeper (aipparel.model.keeper): which source panels an edit keeps,
learned from edit pairs; generation copies the kept panels from the source."""

from __future__ import annotations

import dataclasses
import json
import shutil

import numpy as np
import torch
from typer.testing import CliRunner

from aipparel.cli import app
from aipparel.data.dataset import build_dataset, read_dataset
from aipparel.demo import flared_skirt
from aipparel.model.keeper import Keeper, KeeperConfig, kept_panels, same_panel
from aipparel.model.model import AIpparelModel
from aipparel.model.pipeline import prepare
from aipparel.model.planner import pattern_items
from aipparel.model.stitches import StitchTable, pattern_topology
from aipparel.pattern.spec import from_spec

runner = CliRunner()


def test_kept_panels_compare_geometry_and_placement() -> None:
    skirt = flared_skirt()
    assert all(kept_panels(skirt, skirt).values()) and kept_panels(skirt, skirt)
    name, panel = next(iter(skirt.panels.items()))
    shifted = dataclasses.replace(panel, translation=(0.0, 0.0, 9.0))
    moved = skirt.replace(panels={**skirt.panels, name: shifted})
    got = kept_panels(skirt, moved)
    assert got[name] is False and sum(got.values()) == len(got) - 1
    assert same_panel(panel, panel) and not same_panel(panel, moved.panels[name])


def test_a_keeper_that_keeps_everything_copies_the_source(tiny_model_dir, tmp_path) -> None:
    """An untrained decoder with a keeper that keeps every panel writes an edit
    of a skirt, planned as the skirt, as the skirt itself (to float32), sewn as
    the skirt is (the source's stitches come first, an empty table adds none)."""
    model = AIpparelModel.from_pretrained(tiny_model_dir)
    model.stitch_table = StitchTable.count([])
    torch.manual_seed(0)
    model.keeper = Keeper(KeeperConfig(threshold=0.0))  # sigmoid >= 0: all kept
    skirt = flared_skirt()
    plan = pattern_topology(skirt)[0]
    req = prepare(pattern=skirt, instruction="make it longer", model=model)
    g = model.generate([req.prompt], max_new_tokens=1500, texts=[req.words], plans=[plan])[0]
    for name, panel in skirt.panels.items():
        got = g.pattern.panels[name]
        assert [e.kind for e in got.edges] == [e.kind for e in panel.edges]
        np.testing.assert_allclose(got.vertices, panel.vertices, atol=0.05)
        np.testing.assert_allclose(got.translation, panel.translation, atol=0.05)
    assert pattern_topology(g.pattern) == pattern_topology(skirt)
    free = model.generate(
        [req.prompt], max_new_tokens=1500, texts=[req.words], plans=[plan], keep=False
    )[0]
    assert not all(kept_panels(skirt, free.pattern).values())
    model.save_pretrained(tmp_path / "m")
    assert AIpparelModel.from_pretrained(tmp_path / "m").keeper is not None


def test_train_planner_only_keeper_learns_a_tiny_build(tiny_model_dir, tmp_path) -> None:
    data = tmp_path / "ds"
    build_dataset(data, num=6, seed=4, edits_per_garment=2, image_size=64)
    model_dir = tmp_path / "m"
    shutil.copytree(tiny_model_dir, model_dir)
    r = runner.invoke(
        app, ["train-planner", str(model_dir), "--data", str(data), "--only", "keeper"]
    )
    assert r.exit_code == 0, r.output
    report = json.loads((model_dir / "keeper_report.json").read_text())
    assert report["train_edits"] == 2 * sum(1 for _ in read_dataset(data, split="train"))
    assert report["validation"]["panels"] > 0
    # the panels the edits keep are learned on the training edits themselves
    assert report["validation"]["accuracy"] >= 70.0, report["validation"]
    assert AIpparelModel.from_pretrained(model_dir).keeper is not None
    row = next(iter(read_dataset(data, split="train")))
    src = from_spec(row.specification)
    assert pattern_items(src)


def test_train_planner_only_answers_a_bad_choice_in_one_line(tiny_model_dir) -> None:
    r = runner.invoke(
        app, ["train-planner", str(tiny_model_dir), "--data", str(tiny_model_dir), "--only", "x"]
    )
    assert r.exit_code != 0
    assert "--data" in r.output or "--only" in r.output
