"""The training configuration: one YAML file, validated, with command-line overrides.

A run is described by a :class:`TrainConfig` with four sections, every field
named once with its default:

- ``data``: the dataset folders ``aipparel data build`` wrote, the splits, the
  task mix (ratios; tasks with no data in the shards are left out with a
  warning by the trainer), the longest sequence and how batches are formed;
- ``model``: the backbone (``small_llama`` built from ``small``, or the path of a
  local Hugging Face causal-LM or LLaVA folder), the frozen towers;
- ``optim``: AdamW, warm-up then decay to zero, clipping, accumulation, bf16;
- ``log``: the run folder and how often to log, validate and checkpoint.

``deepspeed`` names a DeepSpeed JSON config for ``accelerate launch
--use_deepspeed``.

:func:`load_config` reads a file and applies ``key=value`` overrides
(``optim.lr=3e-4``, ``data.task_mix.edit=2``; the value is read as YAML). Any
fault (a missing file, broken YAML, an unknown key, a value of the wrong type or
range) raises :class:`ConfigError` whose text is one line naming the file and the
dotted key.

The task mix defaults to the paper's image : text : image+text : editing =
3 : 2 : 4 : 1, the text share split evenly between descriptions and occasions
(``../shared/SPEC.md`` section 5).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from aipparel.model.tasks import TASKS

__all__ = [
    "TASKS",
    "ConfigError",
    "DataConfig",
    "LogConfig",
    "ModelConfig",
    "OptimConfig",
    "SmallModel",
    "TrainConfig",
    "apply_override",
    "load_config",
]

#: the tasks a configuration can mix (the text task split in its two kinds)
PAPER_TASK_MIX = {"image": 3.0, "description": 1.0, "occasion": 1.0, "image_text": 4.0, "edit": 1.0}


class ConfigError(ValueError):
    """A configuration that cannot be used; ``str()`` is one line."""

    def __init__(self, message: str):
        super().__init__(" ".join(str(message).split()))


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)


class DataConfig(_Section):
    shards: list[str] = Field(default_factory=list, description="dataset folders (data build)")
    train_split: str = "train"
    val_split: str = "validation"
    task_mix: dict[str, float] = Field(default_factory=lambda: dict(PAPER_TASK_MIX))
    max_length: int = Field(2048, ge=16, le=65536)
    batching: Literal["bucket"] = "bucket"
    bucket: int = Field(8, ge=1, le=64)  # candidates per batch slot (aipparel.train.data)
    feature_cache: str | None = None  # frozen-encoder features; default beside the shards
    skip_flagged: bool = True  # leave out garments `aipparel data check` contradicted

    @field_validator("task_mix")
    @classmethod
    def _known_tasks(cls, mix: dict[str, float]) -> dict[str, float]:
        unknown = sorted(set(mix) - set(TASKS))
        if unknown:
            raise ValueError(f"unknown task {unknown[0]!r} (tasks: {', '.join(TASKS)})")
        if any(v < 0 for v in mix.values()):
            raise ValueError("ratios must not be negative")
        if not any(v > 0 for v in mix.values()):
            raise ValueError("at least one task needs a positive ratio")
        return mix

    def shares(self) -> dict[str, float]:
        """The task mix as shares that sum to 1 (tasks at 0 left out)."""
        total = sum(self.task_mix.values())
        return {t: v / total for t, v in self.task_mix.items() if v > 0}


class SmallModel(_Section):
    """A Llama-architecture decoder built from a config (no download)."""

    hidden: int = Field(256, ge=16)
    layers: int = Field(4, ge=1)
    heads: int = Field(4, ge=1)
    intermediate: int | None = Field(None, ge=16)

    @field_validator("heads")
    @classmethod
    def _divides(cls, heads: int, info) -> int:
        hidden = info.data.get("hidden")
        if hidden is not None and hidden % heads:
            raise ValueError(f"hidden ({hidden}) must be a multiple of heads ({heads})")
        return heads


class ModelConfig(_Section):
    backbone: str = "small_llama"  # or the path of a local HF causal-LM / LLaVA folder
    init_from: str | None = None  # a saved AIpparel model to start from (its own architecture)
    small: SmallModel = Field(default_factory=SmallModel)
    text_encoder: Literal["all-minilm-l6-v2"] | None = None  # frozen sentence encoder (PyPI)
    text_max_tokens: int = Field(64, ge=4, le=512)
    image_encoder: str | None = "efficientnet-lite0"
    freeze_image_tower: bool = True
    image_size: int = Field(224, ge=32, le=1024)
    # write each panel's loop from its lowest vertex and restore GarmentCode's
    # start on decoding (aipparel.tokenizer.starts); the table is fitted on the
    # training split when the tokenizer (fresh, or init_from's) has none
    loop_starts: bool = False


class OptimConfig(_Section):
    lr: float = Field(6e-4, gt=0, le=1.0)
    betas: tuple[float, float] = (0.9, 0.95)
    weight_decay: float = Field(0.0, ge=0)
    warmup_steps: int = Field(100, ge=0)
    schedule: Literal["cosine", "linear"] = "cosine"
    max_steps: int = Field(1000, ge=1)
    batch_size: int = Field(16, ge=1)  # per device
    grad_accum: int = Field(1, ge=1)
    clip: float | None = Field(1.0, gt=0)
    bf16: bool = True  # where the device supports it
    seed: int = Field(0, ge=0)
    regression_weight: float = Field(0.1, ge=0)  # the model's default (AIpparelConfig)

    @field_validator("betas")
    @classmethod
    def _betas(cls, betas: tuple[float, float]) -> tuple[float, float]:
        if not all(0 <= b < 1 for b in betas):
            raise ValueError("each beta must be in [0, 1)")
        return betas


class LogConfig(_Section):
    out_dir: str = "runs/default"
    log_every: int = Field(10, ge=1)
    eval_every: int = Field(200, ge=1)
    val_batches: int = Field(8, ge=0)  # validation batches of optim.batch_size (0: no validation)
    save_every: int = Field(200, ge=1)
    keep_last: int = Field(3, ge=1)
    num_render: int = Field(4, ge=0)  # decoded validation patterns drawn at each validation
    render_max_tokens: int | None = Field(None, ge=16)  # their token budget (default: max_length)
    tensorboard: bool = True


class TrainConfig(_Section):
    data: DataConfig = Field(default_factory=DataConfig)
    model: ModelConfig = Field(default_factory=ModelConfig)
    optim: OptimConfig = Field(default_factory=OptimConfig)
    log: LogConfig = Field(default_factory=LogConfig)
    deepspeed: str | None = None  # a DeepSpeed JSON config (accelerate --use_deepspeed)

    def to_dict(self) -> dict:
        return self.model_dump(mode="json")


# --------------------------------------------------------------------------- reading


def _where(loc: tuple) -> str:
    return ".".join(str(x) for x in loc) or "(top level)"


def _validated(raw: Any, source: str) -> TrainConfig:
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise ConfigError(
            f"{source}: expected a mapping at the top level, got {type(raw).__name__}"
        )
    try:
        return TrainConfig.model_validate(raw)
    except ValidationError as err:
        first = err.errors()[0]
        kind = first.get("type", "")
        key = _where(first.get("loc", ()))
        if kind == "extra_forbidden":
            raise ConfigError(f"{source}: {key}: unknown key") from None
        raise ConfigError(f"{source}: {key}: {first.get('msg', 'invalid value')}") from None


def apply_override(raw: dict, override: str) -> dict:
    """``raw`` with one ``dotted.key=value`` set (the value read as YAML)."""
    key, sep, text = override.partition("=")
    key = key.strip()
    if not sep or not key or any(not part for part in key.split(".")):
        raise ConfigError(f"override {override!r}: expected dotted.key=value")
    try:
        value = yaml.safe_load(text) if text.strip() else None
    except yaml.YAMLError:
        value = text
    node = raw
    *heads, leaf = key.split(".")
    for i, part in enumerate(heads):
        child = node.get(part)
        if child is None:
            child = node[part] = {}
        if not isinstance(child, dict):
            raise ConfigError(f"override {override!r}: {'.'.join(heads[: i + 1])} is not a section")
        node = child
    node[leaf] = value
    return raw


def load_config(
    path: str | os.PathLike | None = None, overrides: list[str] | tuple[str, ...] = ()
) -> TrainConfig:
    """The configuration in ``path`` (defaults only when None) with ``overrides``."""
    source = "defaults" if path is None else str(path)
    raw: Any = {}
    if path is not None:
        p = Path(path)
        try:
            text = p.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise ConfigError(f"{source}: no such file") from None
        except (OSError, UnicodeDecodeError) as err:
            raise ConfigError(f"{source}: cannot read: {err}") from None
        try:
            raw = yaml.safe_load(text)
        except yaml.YAMLError as err:
            mark = getattr(err, "problem_mark", None)
            at = f":{mark.line + 1}:{mark.column + 1}" if mark is not None else ""
            problem = getattr(err, "problem", None) or "invalid YAML"
            raise ConfigError(f"{source}{at}: invalid YAML: {problem}") from None
        if raw is None:
            raw = {}
        if not isinstance(raw, dict):
            raise ConfigError(
                f"{source}: expected a mapping at the top level, got {type(raw).__name__}"
            )
    for override in overrides:
        raw = apply_override(raw, override)
    return _validated(raw, source if not overrides else f"{source} (with overrides)")
