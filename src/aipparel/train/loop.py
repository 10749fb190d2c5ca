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
from aipparel.train.data import TrainingData, split_garments

__all__ = ["TrainResult", "bf16_is_fast", "build_for", "deepspeed_config", "train"]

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
    """(model, pattern tokenizer) for a configuration (the small Llama, a local
    Hugging Face causal-LM folder, or a saved AIpparel model to continue from:
    ``model.init_from``, whose architecture then overrides ``model``)."""
    from aipparel.model import AIpparelConfig, AIpparelModel, add_image_token, add_text_token
    from aipparel.model.model import small_llama
    from aipparel.model.prompts import IMAGE_TOKEN
    from aipparel.tokenizer import PatternTokenizer, build_text_tokenizer

    m = cfg.model
    if m.init_from:  # a warm start: the saved model, its tokenizer and towers as they are
        path = Path(m.init_from)
        if not (path / "aipparel_config.json").exists():
            raise ValueError(f"model.init_from: {path} is not a saved AIpparel model")
        model = AIpparelModel.from_pretrained(path)
        model.config.regression_weight = cfg.optim.regression_weight
        return model, model.tokenizer
    image = m.image_encoder is not None
    if m.backbone == "small_llama":
        text = build_text_tokenizer()
        if image:
            add_image_token(text)
        if m.text_encoder:
            add_text_token(text)
        tok = PatternTokenizer(text)
        backbone = small_llama(
            tok,
            hidden=m.small.hidden,
            layers=m.small.layers,
            heads=m.small.heads,
            intermediate=m.small.intermediate,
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
        if m.text_encoder:
            add_text_token(text)
        tok = PatternTokenizer(text)
        backbone = AutoModelForCausalLM.from_pretrained(path)
    config = AIpparelConfig(
        hidden_size=backbone.get_input_embeddings().weight.shape[1],
        regression_weight=cfg.optim.regression_weight,
        image_token=IMAGE_TOKEN if image else None,
        image_encoder=m.image_encoder,
        image_size=m.image_size,
        freeze_vision=m.freeze_image_tower,
        text_encoder=m.text_encoder,
        text_max_tokens=m.text_max_tokens,
    )
    return AIpparelModel(backbone, tok, config), tok


def _carry_reports(src: Path, dst: Path, stitches_recounted: bool) -> None:
    """The planner's and keeper's reports of a warm start's model, beside the parts
    the run carried along unchanged; the stitch table's figures are left out when
    the run counted the table again."""
    from aipparel.train.planner import KEEPER_REPORT, REPORT

    for name in (REPORT, KEEPER_REPORT):
        if not (src / name).exists() or (dst / name).exists():
            continue
        try:
            report = json.loads((src / name).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if stitches_recounted and isinstance(report, dict):
            report.pop("stitch_table", None)
        (dst / name).write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")


def deepspeed_config(cfg: TrainConfig) -> dict | None:
    """The DeepSpeed JSON that ``cfg.deepspeed`` names, with this run's figures in
    place of ``"auto"``: the micro-batch (``optim.batch_size``), the accumulation
    and the clipping. (``accelerate`` fills ``train_batch_size`` and ``bf16`` from
    the launch.) None without one; ValueError naming the file when unreadable."""
    if not cfg.deepspeed:
        return None
    path = Path(cfg.deepspeed)
    try:
        ds = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(f"deepspeed: {path}: no such file") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ValueError(f"deepspeed: {path}: not a readable JSON file ({err})") from None
    if not isinstance(ds, dict):
        raise ValueError(f"deepspeed: {path}: expected a JSON object")
    o = cfg.optim
    filled = {
        "train_micro_batch_size_per_gpu": o.batch_size,
        "gradient_accumulation_steps": o.grad_accum,
        "gradient_clipping": o.clip if o.clip is not None else 0.0,
    }
    for key, value in filled.items():
        if ds.get(key, "auto") == "auto":
            ds[key] = value
    return ds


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


def _version(package: str) -> str | None:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(package)
    except PackageNotFoundError:
        return None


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


def feature_folder(shards, feature_cache, name: str) -> Path:
    """Where a frozen encoder's features are kept: ``name`` (the encoder and its
    input size) under ``feature_cache``, or under ``.features`` beside the first
    dataset of ``shards``."""
    root = Path(feature_cache) if feature_cache else None
    return (root or Path(shards[0]) / ".features") / name


def _feature_cache(cfg: TrainConfig, name: str) -> Path:
    return feature_folder(cfg.data.shards, cfg.data.feature_cache, name)


def _checkpoints(out: Path) -> list[tuple[int, Path]]:
    found = []
    for p in (out / _CHECKPOINTS).glob("step-*"):
        if p.is_dir() and p.name[5:].isdigit():
            found.append((int(p.name[5:]), p))
    return sorted(found)


def _data(cfg: TrainConfig, model, tok, split: str, quiet: bool) -> TrainingData:
    """The samples of one split, shaped for ``model`` (its encoders and sizes)."""
    mc = model.config
    vision = getattr(model, "vision", None)
    text = getattr(model, "text_tower", None)
    with warnings.catch_warnings():
        if quiet:
            warnings.simplefilter("ignore")
        return TrainingData(
            cfg.data.shards,
            tok,
            cfg.data.task_mix,
            split=split,
            seed=cfg.optim.seed,
            n_image_tokens=mc.n_image_tokens,
            image_size=mc.image_size,
            max_length=cfg.data.max_length,
            bucket=cfg.data.bucket,
            features=vision,
            cache=None
            if vision is None
            else _feature_cache(cfg, f"{mc.image_encoder}-{mc.image_size}"),
            encoder=str(mc.image_encoder),
            text_encoder=text,
            text_cache=None
            if text is None
            else _feature_cache(cfg, f"{mc.text_encoder}-{mc.text_max_tokens}"),
            skip_flagged=cfg.data.skip_flagged,
        )


def _inputs(batch, device) -> dict:
    """The model's keyword arguments for a batch, on ``device``."""
    kw = {k: v.to(device) for k, v in batch.tensors.items()}
    kw["pixel_values"] = None if batch.pixel_values is None else batch.pixel_values.to(device)
    kw["encoder_features"] = (
        None if batch.encoder_features is None else batch.encoder_features.to(device)
    )
    if batch.text_features is not None:
        kw["text_features"] = batch.text_features.to(device)
        kw["text_mask"] = batch.text_mask.to(device)
    return kw


def _truncate_metrics(path: Path, start: int) -> None:
    """Keep the rows of ``metrics.jsonl`` up to step ``start`` (atomically)."""
    if not path.exists():
        return
    keep = []
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            if json.loads(line)["step"] <= start:
                keep.append(line)
        except (ValueError, KeyError, TypeError):  # a line cut by a kill
            continue
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text("".join(line + "\n" for line in keep), encoding="utf-8")
    os.replace(tmp, path)


@torch.no_grad()
def _validation_loss(model, val: TrainingData, cfg: TrainConfig, acc) -> dict:
    """The mean loss and parts over the first ``log.val_batches`` validation
    batches (the same batches at every validation), split over the processes."""
    model.eval()
    sums = torch.zeros(4, dtype=torch.float64)
    for k in range(acc.process_index, cfg.log.val_batches, acc.num_processes):
        parts = model(**_inputs(val.batch(k, cfg.optim.batch_size), acc.device))["parts"]
        sums += torch.tensor(
            [parts["loss"], parts["ce"], parts["regression"], 1.0], dtype=torch.float64
        )
    if acc.num_processes > 1:
        sums = acc.reduce(sums.to(acc.device), "sum").cpu()
    n = max(float(sums[3]), 1.0)
    return {"loss": float(sums[0]) / n, "ce": float(sums[1]) / n, "regression": float(sums[2]) / n}


@torch.no_grad()
def _draw_samples(model, val: TrainingData, cfg: TrainConfig, step: int, out: Path, writer) -> dict:
    """Generate (greedy, constrained) the patterns of ``log.num_render`` fixed
    validation samples, draw each beside its ground truth in
    ``samples/step-K.png`` and TensorBoard, and return the share that decodes
    without problems and the share that passes validation."""
    from aipparel.pattern.render import contact_sheet
    from aipparel.pattern.validate import is_valid, validate

    picks = val.showcase(cfg.log.num_render)
    if not picks:
        return {}
    model.eval()
    device = next(model.parameters()).device
    rows, decoded, valid = [], 0, 0
    for task, sample in picks:
        prompt, pixels, truth, text = val.prompt(task, sample)
        budget = max(16, cfg.data.max_length - len(prompt.input_ids))
        if cfg.log.render_max_tokens is not None:
            budget = min(budget, cfg.log.render_max_tokens)
        got = model.generate(
            [prompt],
            max_new_tokens=budget,
            seed=0,
            pixel_values=None if pixels is None else pixels.to(device),
            texts=None if text is None else [text],
        )[0]
        ok = not got.problems
        good = ok and bool(got.pattern.panels) and is_valid(validate(got.pattern))
        decoded += ok
        valid += good
        state = "valid" if good else ("decoded" if ok else f"{len(got.problems)} problems")
        rows.append((f"{task} #{sample.row}: {state}", [truth, got.pattern]))
    sheet = contact_sheet(
        rows, out / "samples" / f"step-{step}.png", headers=("ground truth", "generated")
    )
    if writer is not None:
        import numpy as np

        writer.add_image("validation/samples", np.asarray(sheet), step, dataformats="HWC")
    return {"decoded": decoded / len(picks), "valid": valid / len(picks)}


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
    from accelerate.utils import DistributedDataParallelKwargs, set_seed

    o, lg = cfg.optim, cfg.log
    bf16 = o.bf16 and bf16_is_fast()
    # a batch of one task leaves the other tasks' parts (the image projector on a
    # text batch) without gradients: DDP must not wait for them
    ddp = DistributedDataParallelKwargs(find_unused_parameters=True)
    plugin = None
    ds = deepspeed_config(cfg)
    if ds is not None and torch.cuda.is_available():
        from accelerate.utils import DeepSpeedPlugin

        plugin = DeepSpeedPlugin(hf_ds_config=ds)
    elif ds is not None:
        warnings.warn(
            f"deepspeed: {cfg.deepspeed} needs CUDA GPUs; training without DeepSpeed",
            stacklevel=2,
        )
    acc = Accelerator(
        mixed_precision="bf16" if bf16 else "no",
        gradient_accumulation_steps=o.grad_accum,
        step_scheduler_with_optimizer=False,
        kwargs_handlers=[ddp],
        deepspeed_plugin=plugin,
    )
    out = Path(lg.out_dir)
    if acc.is_main_process:
        out.mkdir(parents=True, exist_ok=True)
        (out / "config.yaml").write_text(yaml.safe_dump(cfg.to_dict(), sort_keys=False))
        info = {
            "git_commit": _git_commit(),
            "python": platform.python_version(),
            "torch": torch.__version__,
            "transformers": _version("transformers"),
            "accelerate": _version("accelerate"),
            "aipparel": _version("aipparel"),
            "platform": platform.platform(),
            "cpus": os.cpu_count(),
            "threads": torch.get_num_threads(),
            "bf16_fast": bf16_is_fast(),
            "processes": acc.num_processes,
            "device": str(acc.device),
            "mixed_precision": acc.mixed_precision,
        }
        (out / "run.json").write_text(json.dumps(info, indent=2))
    acc.wait_for_everyone()

    set_seed(o.seed)
    model, tok = build_for(cfg)
    recounted = False  # the carried stitch table counted again (its report is then stale)
    if cfg.model.loop_starts and tok.starts is None:
        from aipparel.tokenizer.starts import LoopStarts

        garments = list(
            split_garments(cfg.data.shards, cfg.data.train_split, cfg.data.skip_flagged)
        )
        tok.starts = LoopStarts.fit(garments)
        if acc.is_main_process:
            print(
                f"loop starts: {tok.starts.panels} training panels, {len(tok.starts.names)} "
                f"panel names written from their lowest vertex ({len(tok.starts.exact)} shapes)",
                flush=True,
            )
        if getattr(model, "stitch_table", None) is not None:
            # a carried stitch table numbers edges as the old tokens did: count it again
            from aipparel.model.stitches import StitchTable

            model.stitch_table = StitchTable.count(tok.starts.canonical(p) for p in garments)
            recounted = True
            if acc.is_main_process:
                print(
                    f"stitch table counted again in the new numbering: {model.stitch_table.garments} "
                    f"garments, {len(model.stitch_table.exact)} plans",
                    flush=True,
                )
    data = _data(cfg, model, tok, cfg.data.train_split, quiet=not acc.is_main_process)
    val = None
    if lg.val_batches > 0:
        try:
            val = _data(cfg, model, tok, cfg.data.val_split, quiet=True)
        except ValueError:
            if acc.is_main_process:
                warnings.warn(
                    f"data.val_split {cfg.data.val_split!r}: no samples of the task mix; "
                    "validation skipped",
                    stacklevel=2,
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

    writer = metrics = None
    if acc.is_main_process:
        # a run killed after its last checkpoint logged steps it will run again
        _truncate_metrics(out / "metrics.jsonl", start)
        metrics = open(out / "metrics.jsonl", "a", encoding="utf-8")
        if lg.tensorboard:
            from torch.utils.tensorboard import SummaryWriter

            writer = SummaryWriter(str(out / "tensorboard"), purge_step=start + 1)

    def log(row: dict) -> None:
        metrics.write(json.dumps(row) + "\n")
        metrics.flush()
        if writer is not None:
            prefix = "validation" if row["kind"] == "validation" else "train"
            for k, v in row.items():
                if (
                    k not in ("step", "kind", "elapsed_s", "tokens")
                    and isinstance(v, float)
                    and math.isfinite(v)
                ):
                    writer.add_scalar(f"{prefix}/{k}", v, row["step"])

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

    def validate(step: int) -> None:
        row = _validation_loss(model, val, cfg, acc)
        if acc.is_main_process:
            row.update(_draw_samples(acc.unwrap_model(model), val, cfg, step, out, writer))
            log({"step": step, "kind": "validation", **row})
            if progress:
                progress({"step": step, "kind": "validation", **row})
        acc.wait_for_everyone()

    losses: dict[int, float] = {}
    step = start
    interrupted = False
    world, rank = acc.num_processes, acc.process_index
    t0, tokens = time.perf_counter(), 0
    try:
        while step < o.max_steps:
            model.train()
            sums = torch.zeros(5, dtype=torch.float64)  # loss, ce, regression, tokens, padded
            tasks = []
            grad_norm = None
            for micro in range(o.grad_accum):
                # the step's global batch is grad_accum x world micro-batches
                index = (step * o.grad_accum + micro) * world + rank
                batch = data.batch(index, o.batch_size)
                with acc.accumulate(model):
                    result = model(**_inputs(batch, acc.device))
                    acc.backward(result["loss"])
                    if acc.sync_gradients and o.clip is not None:
                        grad_norm = acc.clip_grad_norm_(trainable, o.clip)
                    optimizer.step()
                    optimizer.zero_grad()
                parts = result["parts"]
                sums += torch.tensor(
                    [parts["loss"], parts["ce"], parts["regression"], batch.tokens, batch.padded],
                    dtype=torch.float64,
                )
                tasks.append(batch.task)
            scheduler.step()
            if world > 1:  # every process's micro-batches: the global batch's figures
                sums = acc.reduce(sums.to(acc.device), "sum").cpu()
            n_micro = o.grad_accum * world
            step_loss = float(sums[0]) / n_micro
            tokens += float(sums[3])
            losses[step] = step_loss
            step += 1
            if acc.is_main_process and (step % lg.log_every == 0 or step == o.max_steps):
                elapsed = max(time.perf_counter() - t0, 1e-9)
                row = {
                    "step": step,
                    "kind": "train",
                    "loss": step_loss,
                    "ce": float(sums[1]) / n_micro,
                    "regression": float(sums[2]) / n_micro,
                    "lr": float(scheduler.get_last_lr()[0]),
                    "grad_norm": None if grad_norm is None else float(grad_norm),
                    "tokens_per_s": tokens / elapsed,
                    "elapsed_s": elapsed,
                    "tokens": tokens,
                    "tasks": tasks,
                    "padding_waste": 1.0 - float(sums[3] / sums[4]) if sums[4] else 0.0,
                }
                log(row)
                if progress:
                    progress(row)
            done_here = stop_after is not None and step - start >= stop_after
            if val is not None and (step % lg.eval_every == 0 or step == o.max_steps):
                validate(step)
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
        if cfg.model.init_from:
            _carry_reports(Path(cfg.model.init_from), out / "final", recounted)
    acc.wait_for_everyone()
    return TrainResult(out, start, step, losses, interrupted)
