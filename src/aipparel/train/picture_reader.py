"""Training the picture reader (:mod:`aipparel.model.picture_reader`) of a saved model.

``aipparel train-planner MODEL_DIR --data out/gcdmm --only picture-reader``: the
front pictures of the training garments, resized as at generation
(:func:`aipparel.model.picture_reader.picture_input`), each with its design's
codes (:class:`aipparel.model.designer.DesignCodec`) and the measures its
pattern is drawn from (:meth:`DesignCodec.used`); AdamW with warm-up and cosine
decay, each batch shifted by up to 4 px. After each epoch the validation
pictures are scored and a checkpoint is written (``picture_reader.resume.pt`` in
the model folder): a stopped run started again goes on from the last epoch. The
best epoch's weights (lowest validation loss) are saved; the report is
``picture_reader_report.json``.

Figures (validation): ``discrete``, the share of discrete parameters right;
``used_mae``, the mean absolute error (0 to 1 of their ranges) of the numeric
parameters the garment uses; ``mean_mae``, the same for the training split's
mean of each, for scale.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import torch

__all__ = ["PICTURE_REPORT", "picture_arrays", "train_picture_reader"]

PICTURE_REPORT = "picture_reader_report.json"
RESUME = "picture_reader.resume.pt"


def picture_arrays(
    rows, image_size: int, size: int, codec, log: Callable[[str], None] = print, what: str = ""
):
    """(pictures (N, 3, size, size) uint8, option indices (N, d), values (N, n),
    used (N, n)) of dataset rows with a front picture and a design."""
    from aipparel.model.picture_reader import picture_input
    from aipparel.train.data import pixels

    pics, cats, nums, used = [], [], [], []
    for start in range(0, len(rows), 256):
        part = rows[start : start + 256]
        x = picture_input(pixels([r.front_png for r in part], image_size), size)
        pics.append(torch.round((x + 1) * 127.5).to(torch.uint8).numpy())
        for r in part:
            c, n = codec.encode(r.design)
            cats.append(c)
            nums.append(n)
            used.append(codec.used(r.design))
        log(f"  {what}pictures {min(start + 256, len(rows))}/{len(rows)}")
    return (
        np.concatenate(pics),
        np.stack(cats),
        np.stack(nums).astype(np.float32),
        np.stack(used).astype(np.float32),
    )


def _as_float(pics: np.ndarray) -> torch.Tensor:
    return torch.from_numpy(pics).float() / 127.5 - 1.0


def _rows(model, shards, split: str):
    """The split's garments that have a front picture and a design (the training
    split without those the data checker flagged, as every training here)."""
    from aipparel.train.planner import split_or_none

    data = split_or_none(model, shards, split, None)
    if data is None:
        return []
    return [r for r in data.rows if r.design is not None and r.front_png]


def _evaluate(net, arrays, mean: np.ndarray, batch: int = 256) -> dict:
    pics, cats, nums, used = arrays
    codec = net.codec
    losses, probs, values = [], [], []
    net.eval()
    with torch.no_grad():
        for s in range(0, len(pics), batch):
            sl = slice(s, s + batch)
            x = _as_float(pics[sl])
            c, n, u = (torch.from_numpy(a[sl]) for a in (cats, nums, used))
            losses.append(float(net.loss(x, cats=c, nums=n, used=u)) * len(x))
            p, v = net.predict(x)
            probs.append(p)
            values.append(v)
    probs, values = np.concatenate(probs), np.concatenate(values)
    guess = np.stack([p.argmax(-1) for p in codec.split_logits(probs)], axis=1)
    total = max(float(used.sum()), 1.0)
    return {
        "loss": sum(losses) / max(len(pics), 1),
        "discrete": round(100 * float((guess == cats).mean()), 2),
        "used_mae": round(float((np.abs(values - nums) * used).sum() / total), 4),
        "mean_mae": round(float((np.abs(mean - nums) * used).sum() / total), 4),
    }


def train_picture_reader(
    model_dir: str | os.PathLike,
    shards: Sequence[str | os.PathLike],
    *,
    epochs: int = 12,
    batch_size: int = 128,
    lr: float = 2e-3,
    seed: int = 0,
    log: Callable[[str], None] = print,
) -> dict:
    """Train the picture reader of the model saved in ``model_dir`` on the front
    pictures of ``shards``' training garments and save it there; returns the
    report (also written as ``picture_reader_report.json``)."""
    from aipparel.model.designer import DesignCodec
    from aipparel.model.model import AIpparelModel
    from aipparel.model.picture_reader import PictureReader, PictureReaderConfig
    from aipparel.train.planner import warmup_cosine

    t0 = time.time()
    model_dir = Path(model_dir)
    model = AIpparelModel.from_pretrained(model_dir)
    if model.vision is None:
        raise ValueError(f"{model_dir}: the model reads no pictures (no image encoder)")
    image_size = int(model.config.image_size)
    codec = DesignCodec()
    torch.manual_seed(seed)
    net = PictureReader(PictureReaderConfig(n_logits=codec.n_logits, n_numeric=len(codec.numeric)))
    arrays = {}
    for split in ("train", "validation"):
        log(f"{split}: reading the pictures and their designs")
        rows = _rows(model, shards, split)
        if not rows:
            if split == "train":
                raise ValueError(f"train: no garments with pictures in {[str(s) for s in shards]}")
            log("validation: no garments; the training split is scored instead")
            arrays[split] = arrays["train"]
            continue
        arrays[split] = picture_arrays(rows, image_size, net.config.size, codec, log, f"{split} ")
    pics, cats, nums, used = arrays["train"]
    mean = (nums * used).sum(0) / np.maximum(used.sum(0), 1.0)
    n = len(pics)
    opt = torch.optim.AdamW(net.parameters(), lr=lr, weight_decay=1e-4)
    total = epochs * math.ceil(n / batch_size)
    sched = warmup_cosine(opt, total, warmup=200)
    history, best, best_state, start = [], math.inf, None, 0
    resume = model_dir / RESUME
    if resume.exists():
        ck = torch.load(resume, weights_only=False)
        if ck.get("epochs") == epochs and ck.get("n") == n and ck.get("seed") == seed:
            net.load_state_dict(ck["net"])
            opt.load_state_dict(ck["opt"])
            sched.load_state_dict(ck["sched"])
            history, best, best_state, start = (
                ck["history"],
                ck["best"],
                ck["best_state"],
                ck["epoch"],
            )
            log(f"resuming after epoch {start} ({resume})")
    for epoch in range(start, epochs):
        rng = np.random.default_rng([seed, epoch])
        net.train()
        order = rng.permutation(n)
        losses = []
        for s in range(0, n, batch_size):
            idx = np.sort(order[s : s + batch_size])
            x = _as_float(pics[idx])
            dy, dx = (int(v) for v in rng.integers(-4, 5, 2))
            x = torch.roll(x, shifts=(dy, dx), dims=(2, 3))
            c, m, u = (torch.from_numpy(a[idx]) for a in (cats, nums, used))
            loss = net.loss(x, cats=c, nums=m, used=u)
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            losses.append(float(loss.detach()))
        scores = _evaluate(net, arrays["validation"], mean)
        history.append(
            {
                "epoch": epoch + 1,
                "loss": float(np.mean(losses)),
                "validation": scores["loss"],
                **{k: v for k, v in scores.items() if k != "loss"},
            }
        )
        log(
            f"picture reader epoch {epoch + 1}/{epochs}: loss {np.mean(losses):.4f}, "
            f"validation {scores['loss']:.4f}, {scores['discrete']}% of options, "
            f"used-measure error {scores['used_mae']} (the mean's {scores['mean_mae']})"
        )
        if scores["loss"] < best:
            best = scores["loss"]
            best_state = {k: v.detach().clone() for k, v in net.state_dict().items()}
        tmp = resume.with_name(RESUME + ".tmp")
        torch.save(
            {
                "net": net.state_dict(),
                "opt": opt.state_dict(),
                "sched": sched.state_dict(),
                "history": history,
                "best": best,
                "best_state": best_state,
                "epoch": epoch + 1,
                "epochs": epochs,
                "n": n,
                "seed": seed,
            },
            tmp,
        )
        os.replace(tmp, resume)
    net.load_state_dict(best_state)
    net.eval()
    final = _evaluate(net, arrays["validation"], mean)
    net.save(model_dir)
    report = {
        "shards": [str(s) for s in shards],
        "train_pictures": int(n),
        "validation_pictures": int(len(arrays["validation"][0])),
        "epochs": epochs,
        "batch_size": batch_size,
        "lr": lr,
        "seed": seed,
        "parameters": sum(p.numel() for p in net.parameters()),
        "seconds": round(time.time() - t0, 1),
        "validation": {k: v for k, v in final.items() if k != "loss"},
        "history": history,
    }
    path = model_dir / PICTURE_REPORT
    tmp = path.with_name(PICTURE_REPORT + ".tmp")
    tmp.write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    os.replace(tmp, path)
    resume.unlink(missing_ok=True)
    return report
