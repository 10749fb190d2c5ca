"""The training configuration: shipped configs, overrides, and one-line errors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from aipparel.train import ConfigError, TrainConfig, load_config

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"


@pytest.mark.parametrize("name", ["default_cpu.yaml", "llava7b_deepspeed.yaml"])
def test_shipped_configs_load_with_the_papers_task_mix(name: str) -> None:
    c = load_config(CONFIGS / name)
    shares = c.data.shares()
    assert shares == pytest.approx(
        {"image": 0.3, "description": 0.1, "occasion": 0.1, "image_text": 0.4, "edit": 0.1}
    )
    assert c.optim.betas == (0.9, 0.95) and c.optim.weight_decay == 0.0
    assert c.optim.clip == 1.0 and c.optim.bf16
    # the paper's 100 warm-up steps; our small model warms a little longer
    assert c.optim.warmup_steps == (150 if name == "default_cpu.yaml" else 100)


def test_the_paper_recipe_is_the_original_codes() -> None:
    c = load_config(CONFIGS / "llava7b_deepspeed.yaml")
    assert c.optim.lr == 6e-4 and c.optim.max_steps == 12750
    assert c.deepspeed == "configs/deepspeed_zero2.json"
    ds = json.loads((ROOT / c.deepspeed).read_text())
    assert ds["zero_optimization"]["stage"] == 2
    assert ds["bf16"]["enabled"] == "auto"


def test_defaults_without_a_file_and_a_round_trip() -> None:
    c = load_config()
    assert isinstance(c, TrainConfig)
    assert TrainConfig.model_validate(c.to_dict()) == c


def test_overrides_set_nested_values_read_as_yaml(tmp_path: Path) -> None:
    c = load_config(
        CONFIGS / "default_cpu.yaml",
        ["optim.lr=3e-4", "data.task_mix.edit=2", "optim.betas=[0.8, 0.9]", "log.out_dir=x/y"],
    )
    assert c.optim.lr == 3e-4
    assert c.data.task_mix["edit"] == 2.0
    assert c.optim.betas == (0.8, 0.9)
    assert c.log.out_dir == "x/y"
    assert (
        load_config(None, ["model.small.hidden=128", "model.small.heads=2"]).model.small.heads == 2
    )


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("optim:\n  lrr: 1\n", "optim.lrr: unknown key"),
        ("optimiser: {}\n", "optimiser: unknown key"),
        ("optim:\n  lr: fast\n", "optim.lr:"),
        ("optim:\n  lr: -1\n", "optim.lr: Input should be greater than 0"),
        ("data:\n  task_mix: {hats: 1}\n", "data.task_mix: Value error, unknown task 'hats'"),
        ("data:\n  task_mix: {edit: 0}\n", "at least one task needs a positive ratio"),
        ("model:\n  small: {hidden: 100, heads: 3}\n", "must be a multiple of heads"),
        ("optim:\n  lr: [1\n", "invalid YAML"),
        ("- a\n- b\n", "expected a mapping at the top level"),
    ],
)
def test_bad_files_give_one_line_naming_the_file_and_key(
    tmp_path: Path, text: str, expected: str
) -> None:
    path = tmp_path / "run.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as err:
        load_config(path)
    message = str(err.value)
    assert "\n" not in message
    assert message.startswith(str(path))
    assert expected in message


def test_a_missing_file_and_bad_overrides(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="no such file"):
        load_config(tmp_path / "nope.yaml")
    with pytest.raises(ConfigError, match="expected dotted.key=value"):
        load_config(None, ["lr"])
    with pytest.raises(ConfigError, match="optim.lr is not a section"):
        load_config(CONFIGS / "default_cpu.yaml", ["optim.lr.x=1"])
    with pytest.raises(ConfigError, match="optim.lr: Input should be a valid number"):
        load_config(None, ["optim.lr.x=1"])
    with pytest.raises(ConfigError, match=r"optim.lrr: unknown key"):
        load_config(None, ["optim.lrr=1"])


def test_the_deepspeed_config_gets_this_runs_batch_figures(tmp_path) -> None:
    from aipparel.train.loop import deepspeed_config

    shipped = Path(__file__).resolve().parents[1] / "configs"
    cfg = load_config(
        shipped / "llava7b_deepspeed.yaml", [f"deepspeed={shipped / 'deepspeed_zero2.json'}"]
    )
    ds = deepspeed_config(cfg)
    assert ds["zero_optimization"]["stage"] == 2
    assert ds["train_micro_batch_size_per_gpu"] == 10 and ds["gradient_accumulation_steps"] == 1
    assert ds["gradient_clipping"] == 1.0
    assert deepspeed_config(load_config(None)) is None
    broken = tmp_path / "ds.json"
    broken.write_text("{not json")
    with pytest.raises(ValueError, match="ds.json: not a readable JSON"):
        deepspeed_config(load_config(None, [f"deepspeed={broken}"]))
