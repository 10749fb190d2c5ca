"""Training the garment planner (:mod:`aipparel.model.planner`) of a saved model.

The planner reads the frozen encoders' features, which training has already
cached beside the shards (``.features/``), so it trains on its own, after or
beside the decoder, in minutes: ``aipparel train-planner MODEL_DIR --data
out/gcdmm``. Every task's samples of the training split are used once per
epoch; after each epoch the validation split is scored and the best epoch's
weights are kept. The planner is written into ``MODEL_DIR`` with a report
(``planner_report.json``).

Figures, per task and over all (the validation split):

- ``set``: the planned panel names are exactly the garment's;
- ``count``: as many panels as the garment's (the paper's #Panel Acc);
- ``edges``: the share of planned panels that the garment has with the planned
  edge count (the paper's #Edge Acc);
- ``accuracy``: ``count x edges`` (the paper's Accuracy).
"""

from __future__ import annotations

import json
import math
import os
import time
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import torch

from aipparel.model.planner import (
    NUMBER_FEATURES,
    Planner,
    PlannerConfig,
    pattern_items,
    plan_inputs,
    pooled_text,
    target_arrays,
    text_input,
)
from aipparel.model.tasks import IMAGE_TASKS, TASKS
from aipparel.train.data import TrainingData, split_garments

__all__ = [
    "PlannerData",
    "count_stitches",
    "planner_data",
    "pooled_texts",
    "recount_stitches",
    "score_plans",
    "score_stitch_plans",
    "train_keeper",
    "train_planner",
    "warmup_cosine",
]

REPORT = "planner_report.json"


def warmup_cosine(opt, total: int, warmup: int = 100):
    """The small networks' schedule: linear warm-up over ``warmup`` steps, then
    cosine decay to 0 at step ``total``."""
    return torch.optim.lr_scheduler.LambdaLR(
        opt,
        lambda k: (
            min(1.0, (k + 1) / warmup) * 0.5 * (1 + math.cos(math.pi * min(k, total) / total))
        ),
    )


class PlannerData:
    """A split's samples as arrays: per sample its task, its row's picture (an
    index into ``images``, -1 for none), the rest of its input and its targets."""

    def __init__(self, tasks, image_index, images, rest, present, edges, items):
        self.tasks = np.asarray(tasks)
        self.image_index = np.asarray(image_index, dtype=np.int64)
        self.images = images  # (R, cells, dim) float16
        self.rest = rest  # (S, rest) float32
        self.present = present  # (S, n) float32
        self.edges = edges  # (S, n) int64, -1 where absent
        self.items = items  # per sample the target's (name, edge count) pairs

    def __len__(self) -> int:
        return len(self.tasks)

    def batch(self, idx: np.ndarray):
        img_idx = self.image_index[idx]
        shape = (len(idx), *self.images.shape[1:])
        img = np.zeros(shape, dtype=np.float32)
        has = img_idx >= 0
        if has.any():
            img[has] = self.images[img_idx[has]].astype(np.float32)
        return (
            torch.from_numpy(img),
            torch.from_numpy(self.rest[idx]),
            torch.from_numpy(self.present[idx]),
            torch.from_numpy(self.edges[idx]),
        )


def pooled_texts(data: TrainingData, texts: Sequence[str], log=None) -> dict[str, np.ndarray]:
    """Per text its :func:`pooled_text` of the sentence encoder's token states
    (cached beside the shards), 1,024 texts at a time."""
    out: dict[str, np.ndarray] = {}
    for start in range(0, len(texts), 1024):
        part = texts[start : start + 1024]
        feats, mask = data.encoded_texts(part)
        for j, t in enumerate(part):
            out[t] = pooled_text(feats[j][mask[j]].numpy())
        if log is not None:
            log(f"  text features {min(start + 1024, len(texts))}/{len(texts)}")
    return out


def planner_data(
    data: TrainingData, config: PlannerConfig, log: Callable[[str], None] = print
) -> PlannerData:
    """Every sample of every task of ``data`` (a :class:`TrainingData` with the
    model's encoders and caches) as :class:`PlannerData`."""
    images = None
    image_rows: dict[int, int] = {}
    if data.features is not None and any(t in IMAGE_TASKS for t in data.tasks):
        wanted = sorted({s.row for t in data.tasks if t in IMAGE_TASKS for s in data.pools[t]})
        parts = []
        for start in range(0, len(wanted), 512):
            part = wanted[start : start + 512]
            parts.append(data.encoded(part).numpy().astype(np.float16))
            log(f"  picture features {min(start + 512, len(wanted))}/{len(wanted)}")
        images = np.concatenate(parts) if parts else None
        image_rows = {r: i for i, r in enumerate(wanted)}
    if images is None:
        images = np.zeros((1, config.image_cells, config.image_dim), dtype=np.float16)
    texts: dict[str, np.ndarray] = {}
    if data.text_encoder is not None:
        wanted_texts = sorted(
            {
                t
                for task in data.tasks
                for s in data.pools[task]
                if (t := data.text_of(task, s)) is not None
            }
        )
        texts = pooled_texts(data, wanted_texts, log)
    tasks, image_index, rest, present, edges, items = [], [], [], [], [], []
    for task in data.tasks:
        for s in data.pools[task]:
            text = data.text_of(task, s)
            source = pattern_items(data._pattern(s.row)) if task == "edit" else None
            answer = data._pattern(s.row, s.edit) if task == "edit" else data._pattern(s.row)
            _, r = plan_inputs(config, None, text_input(config, texts.get(text), text), source)
            r[-3] = float(task in IMAGE_TASKS)  # the picture flag (its features come by index)
            target = pattern_items(answer)
            p, e = target_arrays(target, config.max_edges)
            tasks.append(task)
            image_index.append(image_rows.get(s.row, -1) if task in IMAGE_TASKS else -1)
            rest.append(r)
            present.append(p)
            edges.append(e)
            items.append(target)
    return PlannerData(
        tasks, image_index, images, np.stack(rest), np.stack(present), np.stack(edges), items
    )


def score_plans(plans: Sequence[list[tuple[str, int]]], truths: Sequence[list[tuple[str, int]]]):
    """``set``, ``count``, ``edges`` and ``accuracy`` (see the module notes) in percent."""
    n = len(plans)
    if n == 0:
        return {"n": 0}
    same_set = count = 0
    edge_share = []
    for plan, truth in zip(plans, truths, strict=True):
        t = dict(truth)
        same_set += {p for p, _ in plan} == set(t)
        count += len(plan) == len(t)
        if plan:
            edge_share.append(sum(t.get(name) == e for name, e in plan) / len(plan))
    panel = count / n
    edges = float(np.mean(edge_share)) if edge_share else 0.0
    return {
        "n": n,
        "set": round(100 * same_set / n, 1),
        "count": round(100 * panel, 1),
        "edges": round(100 * edges, 1),
        "accuracy": round(100 * panel * edges, 1),
    }


def _evaluate(planner: Planner, data: PlannerData, batch: int = 1024) -> dict:
    plans = []
    for start in range(0, len(data), batch):
        idx = np.arange(start, min(start + batch, len(data)))
        img, rest, _, _ = data.batch(idx)
        plans.extend(planner.plan(img, rest))
    out = {"all": score_plans(plans, data.items)}
    for task in TASKS:
        pick = np.nonzero(data.tasks == task)[0]
        if len(pick):
            out[task] = score_plans([plans[i] for i in pick], [data.items[i] for i in pick])
    return out


def split_or_none(model, shards, split: str, feature_cache) -> TrainingData | None:
    """:func:`_split_data` without its warnings; None where the split has no sample."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return _split_data(model, shards, split, feature_cache)
        except ValueError:
            return None


def _split_data(model, shards, split: str, feature_cache) -> TrainingData:
    """A split's samples with ``model``'s encoders and the caches beside ``shards``."""
    from aipparel.train.loop import feature_folder

    mc = model.config
    return TrainingData(
        shards,
        model.tokenizer,
        dict.fromkeys(TASKS, 1.0),
        split=split,
        n_image_tokens=mc.n_image_tokens,
        image_size=mc.image_size,
        features=model.vision,
        cache=None
        if model.vision is None
        else feature_folder(shards, feature_cache, f"{mc.image_encoder}-{mc.image_size}"),
        encoder=str(mc.image_encoder),
        text_encoder=model.text_tower,
        text_cache=None
        if model.text_tower is None
        else feature_folder(shards, feature_cache, f"{mc.text_encoder}-{mc.text_max_tokens}"),
        skip_flagged=split == "train",
    )


def train_planner(
    model_dir: str | os.PathLike,
    shards: Sequence[str | os.PathLike],
    *,
    epochs: int = 12,
    batch_size: int = 256,
    lr: float = 2e-3,
    weight_decay: float = 1e-4,
    seed: int = 0,
    feature_cache: str | os.PathLike | None = None,
    log: Callable[[str], None] = print,
) -> dict:
    """Train the planner of the model saved in ``model_dir`` on ``shards`` and save
    it there with its stitch table (:func:`count_stitches`); returns the report
    (also written as ``planner_report.json``)."""
    from aipparel.model.model import AIpparelModel

    t0 = time.time()
    model = AIpparelModel.from_pretrained(model_dir)
    # the picture grid the model's encoder gives (4 x 4 at 256 px)
    cells = model.config.n_image_tokens if model.vision is not None else 1
    config = PlannerConfig(
        image_cells=max(int(cells), 1), source_skip=True, numbers=NUMBER_FEATURES
    )
    splits = {}
    for split in ("train", "validation"):
        log(f"{split}: reading the samples and their cached features")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                data = _split_data(model, shards, split, feature_cache)
            except ValueError:  # no sample of any task in this split
                if split == "train":
                    raise
                log("validation: no samples; the training split is scored instead")
                splits[split] = splits["train"]
                continue
        splits[split] = planner_data(data, config, log)
        log(f"{split}: {len(splits[split])} samples")
    train, val = splits["train"], splits["validation"]
    torch.manual_seed(seed)
    planner = Planner(config)
    opt = torch.optim.AdamW(planner.parameters(), lr=lr, weight_decay=weight_decay)
    steps_per_epoch = math.ceil(len(train) / batch_size)
    total = epochs * steps_per_epoch
    sched = warmup_cosine(opt, total)
    rng = np.random.default_rng(seed)
    best, best_state, history = -1.0, None, []
    bce = torch.nn.BCEWithLogitsLoss()
    ce = torch.nn.CrossEntropyLoss(ignore_index=-1)
    for epoch in range(epochs):
        planner.train()
        order = rng.permutation(len(train))
        losses = []
        for start in range(0, len(order), batch_size):
            img, rest, present, edges = train.batch(order[start : start + batch_size])
            p_logits, e_logits = planner(img, rest)
            loss = bce(p_logits, present) + ce(
                e_logits.reshape(-1, config.max_edges), edges.reshape(-1)
            )
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            losses.append(float(loss.detach()))
        scores = _evaluate(planner, val)
        history.append({"epoch": epoch + 1, "loss": float(np.mean(losses)), **scores["all"]})
        log(
            f"epoch {epoch + 1}/{epochs}: loss {np.mean(losses):.4f}, validation set "
            f"{scores['all']['set']}%, count {scores['all']['count']}%, edges "
            f"{scores['all']['edges']}%, accuracy {scores['all']['accuracy']}%"
        )
        if scores["all"]["accuracy"] > best:
            best = scores["all"]["accuracy"]
            best_state = {k: v.detach().clone() for k, v in planner.state_dict().items()}
    planner.load_state_dict(best_state)
    planner.eval()
    final = _evaluate(planner, val)
    planner.save(model_dir)
    stitch_scores = count_stitches(model_dir, shards, log)
    report = {
        "shards": [str(s) for s in shards],
        "train_samples": len(train),
        "validation_samples": len(val),
        "epochs": epochs,
        "batch_size": batch_size,
        "lr": lr,
        "seed": seed,
        "parameters": sum(p.numel() for p in planner.parameters()),
        "seconds": round(time.time() - t0, 1),
        "validation": final,
        "stitch_table": stitch_scores,
        "history": history,
    }
    path = Path(model_dir) / REPORT
    tmp = path.with_name(REPORT + ".tmp")
    tmp.write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    os.replace(tmp, path)
    return report


# --------------------------------------------------------------------------- stitch plans


def score_stitch_plans(table, patterns) -> dict:
    """How well ``table`` sews the true plans of ``patterns``: the share of plans
    seen whole, and of ground-truth stitches reproduced (all plans, and plans
    not seen whole), in percent."""
    from aipparel.model.stitches import pattern_topology

    n = seen = 0
    hit = total = hit_new = total_new = 0
    for pattern in patterns:
        plan, truth = pattern_topology(pattern)
        known = table.known(plan)
        got = set(table.stitches(plan))
        right = sum(s in got for s in truth)
        n += 1
        seen += known
        hit += right
        total += len(truth)
        if not known:
            hit_new += right
            total_new += len(truth)
    return {
        "garments": n,
        "plans_seen": round(100 * seen / max(n, 1), 1),
        "stitches": round(100 * hit / max(total, 1), 1),
        "stitches_unseen_plans": round(100 * hit_new / max(total_new, 1), 1),
    }


def count_stitches(
    model_dir: str | os.PathLike,
    shards: Sequence[str | os.PathLike],
    log: Callable[[str], None] = print,
) -> dict:
    """Count the stitch table (:mod:`aipparel.model.stitches`) of the training
    split's garments (edit results included) into ``model_dir``; returns its
    scores on the validation split (:func:`score_stitch_plans`)."""
    from aipparel.model.stitches import StitchTable
    from aipparel.tokenizer.starts import LoopStarts

    t0 = time.time()
    # the table speaks of edges as the tokens number them: from each loop's
    # lowest vertex when the model's tokenizer writes loops so
    starts = LoopStarts.load(model_dir)

    def garments(split: str, skip_flagged: bool):
        for pattern in split_garments(shards, split, skip_flagged=skip_flagged):
            yield pattern if starts is None else starts.canonical(pattern)

    table = StitchTable.count(garments("train", True))
    path = table.save(model_dir)
    log(
        f"stitch table: {table.garments} training garments, {len(table.exact)} plans, "
        f"{len(table.pairs)} panel pairs ({path.stat().st_size / 1e6:.1f} MB)"
    )
    from aipparel.data.dataset import DatasetError

    try:
        scores = score_stitch_plans(table, garments("validation", False))
        scores["split"] = "validation"
    except DatasetError:  # no validation shards (a tiny build)
        log("stitch table: no validation split; the training split is scored instead")
        scores = score_stitch_plans(table, garments("train", True))
        scores["split"] = "train"
    scores["seconds"] = round(time.time() - t0, 1)
    log(
        f"stitch table on the {scores['split']} split's true plans: {scores['plans_seen']}% seen "
        f"whole, {scores['stitches']}% of stitches reproduced "
        f"({scores['stitches_unseen_plans']}% on plans not seen whole)"
    )
    return scores


def recount_stitches(
    model_dir: str | os.PathLike,
    shards: Sequence[str | os.PathLike],
    log: Callable[[str], None] = print,
) -> dict:
    """:func:`count_stitches` alone, its scores written into the planner's
    report (``stitch_table``) beside what is there."""
    scores = count_stitches(model_dir, shards, log)
    path = Path(model_dir) / REPORT
    try:
        report = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        report = {}
    report["stitch_table"] = scores
    tmp = path.with_name(REPORT + ".tmp")
    tmp.write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    os.replace(tmp, path)
    return scores


# --------------------------------------------------------------------------- the edit keeper

KEEPER_REPORT = "keeper_report.json"


def _keeper_arrays(data: TrainingData, config, log: Callable[[str], None]):
    """(inputs (S, in_dim), labels (S, n): 1 kept, 0 changed, -1 not keepable) of
    ``data``'s edit samples."""
    from aipparel.model.keeper import keeper_input, kept_panels

    samples = list(data.pools.get("edit", []))
    texts = sorted({data.text_of("edit", s) for s in samples})
    pooled = pooled_texts(data, texts, log)
    index = {n: i for i, n in enumerate(config.classes)}
    xs, ys = [], []
    for s in samples:
        source, result = data._pattern(s.row), data._pattern(s.row, s.edit)
        xs.append(keeper_input(config, pooled[data.text_of("edit", s)], pattern_items(source)))
        y = np.full(config.n, -1.0, dtype=np.float32)
        for name, kept in kept_panels(source, result).items():
            if name in index:
                y[index[name]] = float(kept)
        ys.append(y)
    return np.stack(xs), np.stack(ys)


def _keeper_scores(keeper, x: np.ndarray, y: np.ndarray) -> dict:
    with torch.no_grad():
        keeper.eval()
        prob = torch.sigmoid(keeper(torch.from_numpy(x))).numpy()
    pred = prob >= keeper.config.threshold
    known = y >= 0
    tp = int((pred & (y == 1) & known).sum())
    fp = int((pred & (y == 0) & known).sum())
    fn = int((~pred & (y == 1) & known).sum())
    return {
        "panels": int(known.sum()),
        "kept_share": round(100 * float((y == 1).sum()) / max(int(known.sum()), 1), 1),
        "precision": round(100 * tp / max(tp + fp, 1), 1),
        "recall": round(100 * tp / max(tp + fn, 1), 1),
        "accuracy": round(
            100 * float(((pred == (y == 1)) & known).sum()) / max(int(known.sum()), 1), 1
        ),
    }


def train_keeper(
    model_dir: str | os.PathLike,
    shards: Sequence[str | os.PathLike],
    *,
    epochs: int = 20,
    batch_size: int = 256,
    lr: float = 2e-3,
    seed: int = 0,
    feature_cache: str | os.PathLike | None = None,
    log: Callable[[str], None] = print,
) -> dict:
    """Train the edit keeper (:mod:`aipparel.model.keeper`) of the model saved in
    ``model_dir`` on the edits of ``shards`` and save it there; the epoch with the
    best validation accuracy is kept. Returns the report (also written as
    ``keeper_report.json``)."""
    from aipparel.model.keeper import Keeper, KeeperConfig
    from aipparel.model.model import AIpparelModel

    t0 = time.time()
    model = AIpparelModel.from_pretrained(model_dir)
    if model.text_tower is None:
        raise ValueError(f"{model_dir}: the model has no sentence encoder to read instructions")
    config = KeeperConfig()
    arrays = {}
    for split in ("train", "validation"):
        log(f"{split}: reading the edits and their cached features")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                data = _split_data(model, shards, split, feature_cache)
            except ValueError:
                if split == "train":
                    raise
                log("validation: no samples; the training split is scored instead")
                arrays[split] = arrays["train"]
                continue
        if not data.pools.get("edit"):
            if split == "train":
                raise ValueError("no edit samples in the training split")
            arrays[split] = arrays["train"]
            continue
        arrays[split] = _keeper_arrays(data, config, log)
        log(f"{split}: {len(arrays[split][0])} edits")
    (xt, yt), (xv, yv) = arrays["train"], arrays["validation"]
    torch.manual_seed(seed)
    keeper = Keeper(config)
    opt = torch.optim.AdamW(keeper.parameters(), lr=lr, weight_decay=1e-4)
    rng = np.random.default_rng(seed)
    best, best_state, history = -1.0, None, []
    for epoch in range(epochs):
        keeper.train()
        losses = []
        order = rng.permutation(len(xt))
        for start in range(0, len(order), batch_size):
            idx = order[start : start + batch_size]
            x, y = torch.from_numpy(xt[idx]), torch.from_numpy(yt[idx])
            known = y >= 0
            if not known.any():  # no keepable panel in this batch
                continue
            logits = keeper(x)
            loss = torch.nn.functional.binary_cross_entropy_with_logits(logits[known], y[known])
            opt.zero_grad()
            loss.backward()
            opt.step()
            losses.append(float(loss.detach()))
        scores = _keeper_scores(keeper, xv, yv)
        history.append({"epoch": epoch + 1, "loss": float(np.mean(losses)), **scores})
        log(
            f"epoch {epoch + 1}/{epochs}: loss {np.mean(losses):.4f}, validation precision "
            f"{scores['precision']}%, recall {scores['recall']}%, accuracy {scores['accuracy']}%"
        )
        if scores["accuracy"] > best:
            best = scores["accuracy"]
            best_state = {k: v.detach().clone() for k, v in keeper.state_dict().items()}
    keeper.load_state_dict(best_state)
    keeper.eval()
    keeper.save(model_dir)
    report = {
        "shards": [str(s) for s in shards],
        "train_edits": len(xt),
        "validation_edits": len(xv),
        "epochs": epochs,
        "parameters": sum(p.numel() for p in keeper.parameters()),
        "seconds": round(time.time() - t0, 1),
        "validation": _keeper_scores(keeper, xv, yv),
        "history": history,
    }
    path = Path(model_dir) / KEEPER_REPORT
    tmp = path.with_name(KEEPER_REPORT + ".tmp")
    tmp.write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    os.replace(tmp, path)
    return report
