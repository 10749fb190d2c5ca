"""The training loop of ``aipparel train``, on Hugging Face ``accelerate``.

One program for a laptop and a cluster: ``accelerate`` places the model, wraps
the optimizer for gradient accumulation, runs bf16 autocast where the device
supports it, and, under ``accelerate launch``, splits the work over processes
(gloo on CPUs, NCCL and DeepSpeed on GPUs).

- **Optimisation**: AdamW on the trainable parameters (a frozen encoder's are
  not), warm-up then cosine or linear decay to zero, gradient clipping,
  ``grad_accum`` micro-batches a step; ``optim.bf16`` turns bf16 autocast on
  only where the device has bf16 arithmetic (:func:`bf16_is_fast`).
- **Data**: :class:`aipparel.train.data.TrainingData`; micro-batch ``m`` of
  process ``r`` at step ``s`` is the data's batch ``(s * grad_accum + m) *
  world + r``, so every sample is seen once however many processes run.
- **Logging**: ``metrics.jsonl`` (one JSON object every ``log_every`` steps:
  step, loss and its parts, learning rate, gradient norm, tokens/s, the
  micro-batches' tasks, padding waste), TensorBoard event files with the same
  scalars, and in the run folder ``config.yaml`` (resolved), ``run.json`` (git
  commit, versions, devices).
- **Checkpoints**: every ``save_every`` steps, at the end and on SIGINT /
  SIGTERM (after the step in progress), ``accelerate``'s full state (model,
  optimizer, scheduler, random generators) is written to
  ``checkpoints/step-K.tmp`` and renamed to ``step-K``; the last ``keep_last``
  are kept. A run started again with the same folder continues from the last
  checkpoint, and because batches are a function of the step, its losses are
  those of an uninterrupted run.
"""

from __future__ import annotations

import json
import math
import os
import platform
import shutil
import signal
import subprocess
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import torch
import yaml

from aipparel.train.config import TrainConfig
from aipparel.train.data import TrainingData

__all__ = ["TrainResult", "bf16_is_fast", "build_for", "train"]

_CHECKPOINTS = "checkpoints"


@dataclass
class TrainResult:
    """What a call to :func:`train` did."""

    out_dir: Path
    start_step: int
    end_step: int
    losses: dict[int, float]  # step -> loss (this process's, of the steps run now)
    interrupted: bool = False


def build_for(cfg: TrainConfig):
    """(model, pattern tokenizer) for a configuration (the small Llama, or a local
    Hugging Face causal-LM folder)."""
    from aipparel.model import AIpparelConfig, AIpparelModel, add_image_token
    from aipparel.model.model import small_llama
    from aipparel.model.prompts import IMAGE_TOKEN
    from aipparel.tokenizer import PatternTokenizer, build_text_tokenizer

    m = cfg.model
    image = m.image_encoder is not None
    if m.backbone == "small_llama":
        text = build_text_tokenizer()
        if image:
            add_image_token(text)
        tok = PatternTokenizer(text)
        backbone = small_llama(
            tok,
            hidden=m.small.hidden,
            layers=m.small.layers,
            heads=m.small.heads,
            max_positions=max(cfg.data.max_length, 64),
            seed=cfg.optim.seed,
        )
    else:
        from transformers import AutoModelForCausalLM, AutoTokenizer

        path = Path(m.backbone)
        if not path.is_dir():
            raise ValueError(f"model.backbone: {path} is not a local model folder")
        text = AutoTokenizer.from_pretrained(path)
        if image:
            add_image_token(text)
        tok = PatternTokenizer(text)
        backbone = AutoModelForCausalLM.from_pretrained(path)
    config = AIpparelConfig(
        hidden_size=backbone.get_input_embeddings().weight.shape[1],
        regression_weight=cfg.optim.regression_weight,
        image_token=IMAGE_TOKEN if image else None,
        image_encoder=m.image_encoder,
        image_size=m.image_size,
        freeze_vision=m.freeze_image_tower,
    )
    return AIpparelModel(backbone, tok, config), tok


def bf16_is_fast() -> bool:
    """Whether bf16 autocast pays on this device: a CUDA GPU that supports it, or a
    CPU with bf16 instructions (AVX512-BF16 or AMX). Without them a CPU emulates
    bf16 and a training step runs about 20 times slower than in fp32 (measured on
    an AVX2-only AMD EPYC: 25.0 s against 1.2 s for a batch of 16 x 266 tokens)."""
    if torch.cuda.is_available():
        return torch.cuda.is_bf16_supported()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            flags = f.read()
    except OSError:
        return False
    return "avx512_bf16" in flags or "amx_bf16" in flags


def _git_commit() -> str | None:
    try:
        return subprocess.run(
            ["git", "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
            cwd=Path(__file__).resolve().parent,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None


def _feature_cache(cfg: TrainConfig) -> Path:
    """Where the frozen encoder's features are kept: ``data.feature_cache``, or a
    folder beside the first dataset."""
    if cfg.data.feature_cache:
        return Path(cfg.data.feature_cache)
    name = f"{cfg.model.image_encoder}-{cfg.model.image_size}"
    return Path(cfg.data.shards[0]) / ".features" / name


def _checkpoints(out: Path) -> list[tuple[int, Path]]:
    found = []
    for p in (out / _CHECKPOINTS).glob("step-*"):
        if p.is_dir() and p.name[5:].isdigit():
            found.append((int(p.name[5:]), p))
    return sorted(found)


def _schedule(cfg: TrainConfig, optimizer):
    from transformers import get_cosine_schedule_with_warmup, get_linear_schedule_with_warmup

    make = (
        get_cosine_schedule_with_warmup
        if cfg.optim.schedule == "cosine"
        else get_linear_schedule_with_warmup
    )
    return make(optimizer, cfg.optim.warmup_steps, cfg.optim.max_steps)


def train(
    cfg: TrainConfig,
    *,
    stop_after: int | None = None,
    progress: Callable[[dict], None] | None = None,
) -> TrainResult:
    """Train (or continue training) as ``cfg`` says; ``stop_after`` ends the call
    after that many steps of this call (a checkpoint is written), as an
    interruption would."""
    from accelerate import Accelerator
    from accelerate.utils import set_seed

    o, lg = cfg.optim, cfg.log
    bf16 = o.bf16 and bf16_is_fast()
    acc = Accelerator(
        mixed_precision="bf16" if bf16 else "no",
        gradient_accumulation_steps=o.grad_accum,
        step_scheduler_with_optimizer=False,
    )
    out = Path(lg.out_dir)
    if acc.is_main_process:
        out.mkdir(parents=True, exist_ok=True)
        (out / "config.yaml").write_text(yaml.safe_dump(cfg.to_dict(), sort_keys=False))
        info = {
            "git_commit": _git_commit(),
            "python": platform.python_version(),
            "torch": torch.__version__,
            "processes": acc.num_processes,
            "device": str(acc.device),
            "mixed_precision": acc.mixed_precision,
        }
        (out / "run.json").write_text(json.dumps(info, indent=2))
    acc.wait_for_everyone()

    set_seed(o.seed)
    model, tok = build_for(cfg)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore" if not acc.is_main_process else "default")
        data = TrainingData(
            cfg.data.shards,
            tok,
            cfg.data.task_mix,
            split=cfg.data.train_split,
            seed=o.seed,
            n_image_tokens=model.config.n_image_tokens,
            image_size=cfg.model.image_size,
            max_length=cfg.data.max_length,
            bucket=cfg.data.bucket,
            features=None if model.vision is None else model.vision,
            cache=_feature_cache(cfg) if model.vision is not None else None,
            encoder=str(cfg.model.image_encoder),
        )
    trainable = [p for p in model.parameters() if p.requires_grad]
    optimizer = torch.optim.AdamW(trainable, lr=o.lr, betas=o.betas, weight_decay=o.weight_decay)
    scheduler = _schedule(cfg, optimizer)
    model, optimizer, scheduler = acc.prepare(model, optimizer, scheduler)

    start = 0
    found = _checkpoints(out)
    if found:
        start, path = found[-1]
        acc.load_state(str(path))

    stop = {"now": False}

    def _ask_to_stop(signum, frame):  # finish the step, save, leave
        stop["now"] = True

    old_handlers = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        try:
            old_handlers[sig] = signal.signal(sig, _ask_to_stop)
        except ValueError:  # not the main thread
            pass

    writer = None
    if lg.tensorboard and acc.is_main_process:
        from torch.utils.tensorboard import SummaryWriter

        writer = SummaryWriter(str(out / "tensorboard"))
    metrics = open(out / "metrics.jsonl", "a", encoding="utf-8") if acc.is_main_process else None

    def save(step: int) -> None:
        acc.wait_for_everyone()
        final = out / _CHECKPOINTS / f"step-{step}"
        tmp = out / _CHECKPOINTS / f"step-{step}.tmp"
        if acc.is_main_process:
            shutil.rmtree(tmp, ignore_errors=True)
        acc.wait_for_everyone()
        acc.save_state(str(tmp))
        acc.wait_for_everyone()
        if acc.is_main_process:
            shutil.rmtree(final, ignore_errors=True)
            os.replace(tmp, final)
            for _, old in _checkpoints(out)[: -lg.keep_last]:
                shutil.rmtree(old, ignore_errors=True)
        acc.wait_for_everyone()

    losses: dict[int, float] = {}
    step = start
    interrupted = False
    world, rank = acc.num_processes, acc.process_index
    t0, tokens = time.perf_counter(), 0
    try:
        while step < o.max_steps:
            model.train()
            step_loss, parts_sum, tasks, padded, real = 0.0, {}, [], 0, 0
            for micro in range(o.grad_accum):
                index = (step * o.grad_accum + micro) * world + rank
                batch = data.batch(index, o.batch_size)
                tensors = {k: v.to(acc.device) for k, v in batch.tensors.items()}
                pixels = None if batch.pixel_values is None else batch.pixel_values.to(acc.device)
                feats = (
                    None
                    if batch.encoder_features is None
                    else batch.encoder_features.to(acc.device)
                )
                with acc.accumulate(model):
                    result = model(**tensors, pixel_values=pixels, encoder_features=feats)
                    acc.backward(result["loss"])
                    grad_norm = None
                    if acc.sync_gradients and o.clip is not None:
                        grad_norm = acc.clip_grad_norm_(trainable, o.clip)
                    optimizer.step()
                    optimizer.zero_grad()
                step_loss += float(result["loss"].detach()) / o.grad_accum
                for k, v in result["parts"].items():
                    parts_sum[k] = parts_sum.get(k, 0.0) + v / o.grad_accum
                tasks.append(batch.task)
                padded += batch.padded
                real += batch.tokens
            scheduler.step()
            tokens += real
            losses[step] = step_loss
            step += 1
            if acc.is_main_process and (step % lg.log_every == 0 or step == o.max_steps):
                elapsed = max(time.perf_counter() - t0, 1e-9)
                row = {
                    "step": step,
                    "loss": step_loss,
                    "ce": parts_sum.get("ce"),
                    "regression": parts_sum.get("regression"),
                    "lr": float(scheduler.get_last_lr()[0]),
                    "grad_norm": None if grad_norm is None else float(grad_norm),
                    "tokens_per_s": tokens * world / elapsed,
                    "tasks": tasks,
                    "padding_waste": 1.0 - real / padded if padded else 0.0,
                }
                metrics.write(json.dumps(row) + "\n")
                metrics.flush()
                if writer is not None:
                    for k in ("loss", "ce", "regression", "lr", "grad_norm", "tokens_per_s"):
                        if row[k] is not None and math.isfinite(row[k]):
                            writer.add_scalar(f"train/{k}", row[k], step)
                if progress:
                    progress(row)
            done_here = stop_after is not None and step - start >= stop_after
            if stop["now"] or done_here or step % lg.save_every == 0 or step == o.max_steps:
                save(step)
            if stop["now"] or done_here:
                interrupted = step < o.max_steps
                break
    finally:
        for sig, handler in old_handlers.items():
            signal.signal(sig, handler)
        if writer is not None:
            writer.close()
        if metrics is not None:
            metrics.close()
    if acc.is_main_process and step >= o.max_steps:
        from transformers.utils import logging as hf_logging

        hf_logging.disable_progress_bar()
        acc.unwrap_model(model).save_pretrained(out / "final")
    acc.wait_for_everyone()
    return TrainResult(out, start, step, losses, interrupted)
