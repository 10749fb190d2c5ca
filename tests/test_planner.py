"""The garment planner: generation keeps to a plan, an edit's source is read back
from its prompt, the planner saves and loads, and `aipparel train-planner` learns
a tiny build's plans."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
import torch
from typer.testing import CliRunner

from aipparel.cli import app
from aipparel.data.dataset import build_dataset
from aipparel.demo import flared_skirt
from aipparel.model.model import AIpparelModel
from aipparel.model.pipeline import prepare
from aipparel.model.planner import (
    Planner,
    PlannerConfig,
    pattern_items,
    plan_inputs,
    prompt_source_items,
)
from aipparel.tokenizer.commands import canonical_order
from aipparel.train.planner import score_plans

runner = CliRunner()


@pytest.fixture(scope="module")
def model(tiny_model_dir) -> AIpparelModel:
    return AIpparelModel.from_pretrained(tiny_model_dir)


def _items(pattern) -> list[tuple[str, int]]:
    return [(n, len(pattern.panels[n].edges)) for n in canonical_order(pattern.panels)]


def test_an_untrained_model_writes_exactly_the_plan(model) -> None:
    plans = [
        [("skirt_front", 4), ("skirt_back", 6)],
        [("right_ftorso", 7), ("left_ftorso", 5), ("wb_front", 3)],
    ]
    prompts = [prepare("a long skirt", model=model).prompt for _ in plans]
    got = model.generate(
        prompts,
        max_new_tokens=600,
        texts=["a long skirt"] * 2,
        plans=plans,
        temperature=1.0,
        seed=3,
    )
    for plan, g in zip(plans, got, strict=True):
        assert _items(g.pattern) == canonical_order_items(plan)
        structural = [p for p in g.problems if getattr(p, "structural", True)]
        assert not structural, g.problems


def canonical_order_items(plan):
    d = dict(plan)
    return [(n, d[n]) for n in canonical_order(d)]


def test_without_a_planner_nothing_is_forced(model) -> None:
    prompt = prepare("a long skirt", model=model).prompt
    a = model.generate([prompt], max_new_tokens=200, texts=["a long skirt"])[0]
    b = model.generate([prompt], max_new_tokens=200, texts=["a long skirt"], plans=None)[0]
    assert model.planner is None
    assert list(a.ids) == list(b.ids)


def test_an_edits_source_is_read_back_from_its_prompt(model) -> None:
    skirt = flared_skirt()
    req = prepare(pattern=skirt, instruction="make it shorter", model=model)
    items = prompt_source_items(model.tokenizer, req.prompt.input_ids, req.prompt.source_span)
    assert sorted(items) == sorted(pattern_items(skirt))
    assert prompt_source_items(model.tokenizer, req.prompt.input_ids, None) is None


def test_the_planner_saves_loads_and_plans_in_canonical_order(tmp_path) -> None:
    torch.manual_seed(0)
    cfg = PlannerConfig(threshold=0.0)  # every class present
    p = Planner(cfg)
    img, rest = plan_inputs(cfg, np.ones((16, 1280)), np.ones(768), [("skirt_front", 4)])
    img, rest = torch.from_numpy(img)[None], torch.from_numpy(rest)[None]
    plan = p.plan(img, rest)[0]
    assert [n for n, _ in plan] == canonical_order(cfg.classes)
    assert all(3 <= e < cfg.max_edges for _, e in plan)
    p.save(tmp_path)
    q = Planner.load(tmp_path)
    assert q.plan(img, rest) == [plan]
    assert Planner.load(tmp_path / "nothing") is None
    strict = Planner(PlannerConfig(threshold=1.1))  # nothing passes: one panel, never none
    assert len(strict.plan(img, rest)[0]) == 1


def test_score_plans_counts_sets_panels_and_edges() -> None:
    truth = [[("skirt_front", 4), ("skirt_back", 4)], [("wb_front", 4)]]
    plans = [[("skirt_front", 4), ("skirt_back", 5)], [("wb_front", 4), ("wb_back", 4)]]
    s = score_plans(plans, truth)
    assert s["set"] == 50.0 and s["count"] == 50.0
    assert s["edges"] == 50.0  # (1/2 + 1/2) / 2
    assert s["accuracy"] == 25.0


def test_train_planner_learns_a_tiny_build_and_generation_uses_it(tiny_model_dir, tmp_path) -> None:
    data = tmp_path / "ds"
    build_dataset(data, num=6, seed=4, edits_per_garment=1, image_size=64)
    model_dir = tmp_path / "m"
    shutil.copytree(tiny_model_dir, model_dir)
    r = runner.invoke(
        app, ["train-planner", str(model_dir), "--data", str(data), "--epochs", "60",
              "--batch-size", "8", "--lr", "3e-3"],
    )  # fmt: skip
    assert r.exit_code == 0, r.output
    report = json.loads((model_dir / "planner_report.json").read_text())
    assert report["validation"]["all"]["set"] >= 80.0, report["validation"]
    m = AIpparelModel.from_pretrained(model_dir)
    assert m.planner is not None
    from aipparel.data.dataset import read_dataset

    row = next(iter(read_dataset(data, split="train")))
    req = prepare(row.description, model=m)
    g = m.generate([req.prompt], max_new_tokens=1500, texts=[row.description])[0]
    from aipparel.pattern.spec import from_spec

    truth = from_spec(row.specification)
    assert sorted(g.pattern.panels) == sorted(truth.panels)


def test_train_planner_answers_bad_input_in_one_line(tmp_path) -> None:
    r = runner.invoke(app, ["train-planner", str(tmp_path), "--data", str(tmp_path)])
    assert r.exit_code != 0
    assert "not a saved AIpparel model" in r.output
    assert "Traceback" not in r.output


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("I'd rather have 5 tiers instead of 6.", [(5, "tier", False), (6, "tier", False)]),
        ("Go for a 15-panel skirt.", [(15, "panel", False)]),
        ("change the tiered skirt from 2 to 3 levels", [(2, "tier", False), (3, "tier", False)]),
        ("increase the number of inserts in the skirt by 8", [(8, "godet", True)]),
        ("add two more godets, 6 in total", [(2, "godet", False), (6, "godet", False)]),
        (
            "A one-shoulder dress, 12 triangular godets. Cut from 14 pattern pieces, about 88 cm "
            "long, 15% longer. 40 panels",
            [(12, "godet", False), (14, "piece", False), (24, "panel", False)],
        ),
        ("Make the sleeves about 8 cm longer", []),
        ("", []),
    ],
)
def test_text_numbers_reads_counts_not_measures(text: str, expected: list) -> None:
    from aipparel.model.planner import NUMBER_KINDS, NUMBER_MAX, NUMBER_SLOTS, text_numbers

    v = text_numbers(text)
    width = NUMBER_MAX + len(NUMBER_KINDS) + 2
    assert v.shape == (NUMBER_SLOTS * width + 4,)
    kinds = [*NUMBER_KINDS, "other"]
    got = []
    for slot in range(NUMBER_SLOTS):
        seg = v[slot * width : (slot + 1) * width]
        if seg.any():
            assert seg[:NUMBER_MAX].sum() == 1 and seg[NUMBER_MAX : width - 1].sum() == 1
            n = int(seg[:NUMBER_MAX].argmax()) + 1
            got.append((n, kinds[int(seg[NUMBER_MAX : width - 1].argmax())], bool(seg[-1])))
    assert got == expected


@pytest.mark.parametrize(
    ("text", "cm", "pct"),
    [
        ("Make the sleeves about 8 cm longer", 8, None),
        ("about 88 cm long, 15% longer, then 30 cm", 88, 15),
        ("lengthen them by about 20 percent", None, 20),
        ("a 4-tier skirt", None, None),
    ],
)
def test_text_numbers_reads_the_first_length_and_percentage(text, cm, pct) -> None:
    from aipparel.model.planner import NUMBER_FEATURES, text_numbers

    tail = text_numbers(text)[NUMBER_FEATURES - 4 :]
    for (present, value), want in zip(tail.reshape(2, 2), (cm, pct), strict=True):
        assert present == (want is not None)
        assert value == pytest.approx(0.0 if want is None else want / 100)


def test_a_planner_with_numbers_reads_them() -> None:
    """The number features sit between the pooled states and the source, so an
    edit's source (and the designer's plan) stay where they were counted from."""
    from aipparel.model.planner import (
        NUMBER_FEATURES,
        Planner,
        PlannerConfig,
        plan_inputs,
        text_input,
    )

    cfg = PlannerConfig(image_cells=4, source_skip=True, numbers=NUMBER_FEATURES)
    pooled = np.ones(2 * cfg.text_dim, dtype=np.float32)
    source = [("skirt_front", 4)]
    a = plan_inputs(cfg, None, text_input(cfg, pooled, "a 4-tier skirt"), source)[1]
    b = plan_inputs(cfg, None, text_input(cfg, pooled, "a 5-tier skirt"), source)[1]
    none = plan_inputs(cfg, None, None, source)[1]
    assert len(a) == len(none) == cfg.in_dim - cfg.image_cells * cfg.cell_dim
    assert not np.array_equal(a, b)
    assert np.array_equal(a[-3 - 2 * cfg.n :], b[-3 - 2 * cfg.n :])  # the source part
    net = Planner(cfg)
    img = torch.zeros((2, cfg.image_cells, cfg.image_dim))
    present, _ = net(img, torch.from_numpy(np.stack([a, b])))
    assert present.shape == (2, cfg.n)
    # without number features the text part is the pooled states alone
    assert text_input(PlannerConfig(), pooled, "a 4-tier skirt") is pooled
