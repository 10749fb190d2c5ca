"""Training the garment designer (:mod:`aipparel.model.designer`) of a saved model.

Like the planner it reads the frozen encoders' features cached beside the
shards, so it trains on its own in minutes: ``aipparel train-planner MODEL_DIR
--data out/gcdmm --only designer``. The samples are those of the four tasks that
make a garment from nothing (picture, description, occasion, picture + text);
the target is the garment's design. After each epoch the validation loss is
measured and the best epoch's weights are kept. At the end a share of the
validation samples of each task is built (:func:`aipparel.model.designer.build_design`)
and scored; the report is ``designer_report.json`` in the model folder.

Figures per task (the validation split):

- ``parts``: the garment's parts (upper garment, waistband, bottom) all right;
- ``discrete``: the share of discrete parameters right (over all of them, also
  those the garment does not use);
- ``numeric_mae``: the mean absolute error of the numeric parameters across
  their ranges (0 to 1);
- ``built``: the share of samples the builder turned into a valid pattern, and
  ``first``: the share where the most likely design itself did.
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

from aipparel.model.designer import (
    DesignCodec,
    Designer,
    DesignerConfig,
    EditorConfig,
    build_design,
    plan_input,
    structural_parameters,
)
from aipparel.model.planner import NUMBER_FEATURES, PlannerConfig, text_input
from aipparel.model.tasks import TASKS
from aipparel.train.planner import (
    PlannerData,
    planner_data,
    pooled_texts,
    split_or_none,
    warmup_cosine,
)

__all__ = ["DESIGN_TASKS", "train_designer"]

REPORT = "designer_report.json"
#: the design editor's numeric loss weighs a measure the edit changes this much
#: more than one it keeps: with the same weight (one changed measure among ~16
#: used ones) its gates stayed shut for sleeve, bodice and skirt lengths, and
#: "make the sleeves longer" kept the source's sleeves
CHANGED_WEIGHT = 15.0
DESIGN_TASKS = ("image", "description", "occasion", "image_text")
_PARTS = ("meta.upper", "meta.wb", "meta.bottom")


def _targets(data, codec: DesignCodec, used: bool = False):
    """Per sample of ``planner_data(data)`` (the same order) the answer's design
    codes; with ``used`` also the numeric parameters its pattern is drawn from
    (:meth:`DesignCodec.used`, once per design)."""
    cats, nums, masks, seen = [], [], [], {}
    for task in data.tasks:
        for s in data.pools[task]:
            row = data.rows[s.row]
            design = row.edits[s.edit]["edited_design"] if task == "edit" else row.design
            c, n = codec.encode(design)
            cats.append(c)
            nums.append(n)
            if used:
                key = (s.row, s.edit if task == "edit" else None)
                if key not in seen:
                    seen[key] = codec.used(design)
                masks.append(seen[key])
    out = np.stack(cats), np.stack(nums).astype(np.float32)
    return (*out, np.stack(masks)) if used else out


def _with_pictures(reader, data, pdata: PlannerData, log, batch: int = 256) -> None:
    """``pdata.pictures``: per picture of ``pdata.images`` (the same index) the
    picture reader's features, float16."""
    rows: dict[int, int] = {}
    k = 0
    for task in data.tasks:
        for s in data.pools[task]:
            if pdata.image_index[k] >= 0:
                rows[int(pdata.image_index[k])] = s.row
            k += 1
    pictures = np.zeros((len(pdata.images), reader.config.dim), dtype=np.float16)
    order = sorted(rows)
    for start in range(0, len(order), batch):
        part = order[start : start + batch]
        feats = reader.embed_pixels(data.pixels([rows[i] for i in part]))
        pictures[part] = feats.numpy().astype(np.float16)
        log(f"  picture reader features {min(start + batch, len(order))}/{len(order)}")
    pdata.pictures = pictures


def _pictures(data: PlannerData, idx: np.ndarray):
    """The picture reader's features of samples ``idx`` (zeros without a picture), or None."""
    pictures = getattr(data, "pictures", None)
    if pictures is None:
        return None
    where = data.image_index[idx]
    out = np.zeros((len(idx), pictures.shape[1]), dtype=np.float32)
    has = where >= 0
    out[has] = pictures[where[has]].astype(np.float32)
    return torch.from_numpy(out)


def _garments(shards, split: str, n: int):
    """The first ``n`` garments of ``split`` that have a design."""
    from aipparel.data.dataset import read_dataset

    out = []
    for folder in shards:
        for row in read_dataset(folder, split=split):
            if row.design is not None:
                out.append(row)
                if len(out) >= n:
                    return out
    return out


def _with_numbers(pooled: np.ndarray, text: str) -> np.ndarray:
    """An instruction's editor input: its pooled states and its numbers."""
    return text_input(EditorConfig(numbers=NUMBER_FEATURES), pooled, text)


def _with_plans(planner, data: PlannerData, rows: np.ndarray, batch: int = 2048) -> None:
    """Write the garment planner's plan for each of ``rows`` into its rest vector
    where an edit's source panels go (:func:`plan_input`): the designer reads it."""
    for start in range(0, len(rows), batch):
        idx = rows[start : start + batch]
        img, rest, _, _ = data.batch(idx)
        for k, plan in zip(idx, planner.plan(img, rest), strict=True):
            data.rest[k] = plan_input(data.rest[k], plan)


def _loss_of(net: Designer, data: PlannerData, cats, nums, used, idx):
    img, rest, _, _ = data.batch(idx)
    return net.loss(
        img,
        rest,
        _pictures(data, idx),
        cats=torch.from_numpy(cats[idx]),
        nums=torch.from_numpy(nums[idx]),
        used=torch.from_numpy(used[idx]),
    )


def _loss(net: Designer, data, cats, nums, used, pick, batch: int = 1024) -> float:
    net.eval()
    total = 0.0
    with torch.no_grad():
        for start in range(0, len(pick), batch):
            idx = pick[start : start + batch]
            total += float(_loss_of(net, data, cats, nums, used, idx)) * len(idx)
    return total / max(len(pick), 1)


def _scores(net: Designer, data, cats, nums, used, pick, build_n: int) -> dict:
    codec = net.codec
    img, rest, _, _ = data.batch(pick)
    probs, values = net.predict(img, rest, _pictures(data, pick))
    parts = codec.split_logits(probs)
    guess = np.stack([p.argmax(-1) for p in parts], axis=1)
    part_cols = [i for i, p in enumerate(codec.discrete) if p.path in _PARTS]
    out = {
        "n": int(len(pick)),
        "parts": round(
            100 * float((guess[:, part_cols] == cats[pick][:, part_cols]).all(1).mean()), 1
        ),
        "discrete": round(100 * float((guess == cats[pick]).mean()), 1),
        "numeric_mae": round(float(np.abs(values - nums[pick]).mean()), 4),
        "used_mae": round(
            float((np.abs(values - nums[pick]) * used[pick]).sum() / max(used[pick].sum(), 1.0)),
            4,
        ),
    }
    built = first = 0
    n = min(build_n, len(pick))
    for k in range(n):
        design, _, used = build_design(codec, probs[k], values[k], structural=net.config.structural)
        built += design is not None
        first += design is not None and used == 1
    if n:
        out["built"] = round(100 * built / n, 1)
        out["first"] = round(100 * first / n, 1)
        out["built_n"] = n
    return out


def train_designer(
    model_dir: str | os.PathLike,
    shards: Sequence[str | os.PathLike],
    *,
    epochs: int = 16,
    batch_size: int = 256,
    lr: float = 2e-3,
    weight_decay: float = 1e-4,
    seed: int = 0,
    build_n: int = 200,
    feature_cache: str | os.PathLike | None = None,
    log: Callable[[str], None] = print,
) -> dict:
    """Train the designer of the model saved in ``model_dir`` on ``shards`` and save
    it there; returns the report (also written as ``designer_report.json``)."""
    from aipparel.model.model import AIpparelModel

    t0 = time.time()
    model = AIpparelModel.from_pretrained(model_dir)
    reader = getattr(model, "picture_reader", None)
    cells = model.config.n_image_tokens if model.vision is not None else 1
    # the designer reads the rest vector the planner reads (numbers included)
    numbers = model.planner.config.numbers if model.planner is not None else NUMBER_FEATURES
    pconfig = PlannerConfig(image_cells=max(int(cells), 1), numbers=numbers)
    codec = DesignCodec()
    splits = {}
    for split in ("train", "validation"):
        log(f"{split}: reading the samples and their cached features")
        data = split_or_none(model, shards, split, feature_cache)
        if data is None:
            if split == "train":
                raise ValueError(f"train: no samples in {[str(s) for s in shards]}")
            log("validation: no samples; the training split is scored instead")
            splits[split] = splits["train"]
            continue
        pdata = planner_data(data, pconfig, log)
        log(f"{split}: the designs and the measures each garment uses")
        cats, nums, used = _targets(data, codec, used=True)
        keep = np.flatnonzero(np.isin(pdata.tasks, DESIGN_TASKS))
        if model.planner is not None:
            log(f"{split}: the planner's plans")
            _with_plans(model.planner, pdata, keep)
        if reader is not None and data.features is not None:
            log(f"{split}: the picture reader's features")
            _with_pictures(reader, data, pdata, log)
        splits[split] = (pdata, cats, nums, used, keep)
        log(f"{split}: {len(keep)} samples")
    (train, tc, tn, tu, tkeep) = splits["train"]
    (val, vc, vn, vu, vkeep) = splits["validation"]
    torch.manual_seed(seed)
    net = Designer(
        DesignerConfig(
            image_cells=pconfig.image_cells,
            n_logits=codec.n_logits,
            n_numeric=len(codec.numeric),
            reads_plan=model.planner is not None,
            picture_dim=reader.config.dim if getattr(train, "pictures", None) is not None else 0,
            numbers=pconfig.numbers,
        )
    )
    opt = torch.optim.AdamW(net.parameters(), lr=lr, weight_decay=weight_decay)
    steps = math.ceil(len(tkeep) / batch_size)
    total = epochs * steps
    sched = warmup_cosine(opt, total)
    rng = np.random.default_rng(seed)
    best, best_state, history = math.inf, None, []
    for epoch in range(epochs):
        net.train()
        order = tkeep[rng.permutation(len(tkeep))]
        losses = []
        for start in range(0, len(order), batch_size):
            loss = _loss_of(net, train, tc, tn, tu, order[start : start + batch_size])
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            losses.append(float(loss.detach()))
        vloss = _loss(net, val, vc, vn, vu, vkeep)
        history.append({"epoch": epoch + 1, "loss": float(np.mean(losses)), "validation": vloss})
        log(f"epoch {epoch + 1}/{epochs}: loss {np.mean(losses):.4f}, validation {vloss:.4f}")
        if vloss < best:
            best = vloss
            best_state = {k: v.detach().clone() for k, v in net.state_dict().items()}
    net.load_state_dict(best_state)
    net.eval()
    log("finding the parameters that decide the panels (40 training designs)")
    designs = [train_row.design for train_row in _garments(shards, "train", 40)]
    net.config.structural = tuple(structural_parameters(codec, designs, log))
    log(f"  {len(net.config.structural)} structural parameters")
    scores = {}
    for task in DESIGN_TASKS:
        pick = vkeep[val.tasks[vkeep] == task]
        if len(pick):
            scores[task] = _scores(net, val, vc, vn, vu, pick, build_n)
            log(f"validation {task}: {scores[task]}")
    net.save(model_dir)
    report = {
        "shards": [str(s) for s in shards],
        "train_samples": int(len(tkeep)),
        "validation_samples": int(len(vkeep)),
        "epochs": epochs,
        "batch_size": batch_size,
        "lr": lr,
        "seed": seed,
        "parameters": sum(p.numel() for p in net.parameters()),
        "seconds": round(time.time() - t0, 1),
        "validation": scores,
        "history": history,
        "tasks": [t for t in TASKS if t in DESIGN_TASKS],
    }
    path = Path(model_dir) / REPORT
    tmp = path.with_name(REPORT + ".tmp")
    tmp.write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    os.replace(tmp, path)
    return report


# --------------------------------------------------------------------------- edits


def _fit(
    net, inputs, cats, nums, used, train_idx, val_idx, epochs, batch_size, lr, seed, log, what
):
    """AdamW with warm-up and cosine decay, the numeric error over the measures each
    answer uses (``used``); the best validation epoch's weights kept."""
    torch.manual_seed(seed)
    opt = torch.optim.AdamW(net.parameters(), lr=lr, weight_decay=1e-4)
    total = epochs * math.ceil(len(train_idx) / batch_size)
    sched = warmup_cosine(opt, total)
    rng = np.random.default_rng(seed)

    def batch(idx):
        return (
            [torch.from_numpy(x[idx]) for x in inputs],
            torch.from_numpy(cats[idx]),
            torch.from_numpy(nums[idx]),
            torch.from_numpy(used[idx]),
        )

    best, best_state, history = math.inf, None, []
    for epoch in range(epochs):
        net.train()
        order = train_idx[rng.permutation(len(train_idx))]
        losses = []
        for start in range(0, len(order), batch_size):
            x, c, n, u = batch(order[start : start + batch_size])
            loss = net.loss(*x, cats=c, nums=n, used=u)
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            losses.append(float(loss.detach()))
        net.eval()
        with torch.no_grad():
            vl = []
            for start in range(0, len(val_idx), 2048):
                x, c, n, u = batch(val_idx[start : start + 2048])
                vl.append(float(net.loss(*x, cats=c, nums=n, used=u)) * len(x[0]))
        vloss = sum(vl) / max(len(val_idx), 1)
        history.append({"epoch": epoch + 1, "loss": float(np.mean(losses)), "validation": vloss})
        log(
            f"{what} epoch {epoch + 1}/{epochs}: loss {np.mean(losses):.4f}, validation {vloss:.4f}"
        )
        if vloss < best:
            best, best_state = vloss, {k: v.detach().clone() for k, v in net.state_dict().items()}
    net.load_state_dict(best_state)
    net.eval()
    return history


def _code_scores(codec, probs, values, cats, nums, used) -> dict:
    guess = np.stack([p.argmax(-1) for p in codec.split_logits(probs)], axis=1)
    err = np.abs(values - nums)
    return {
        "discrete": round(100 * float((guess == cats).mean()), 2),
        "all_discrete": round(100 * float((guess == cats).all(1).mean()), 1),
        "numeric_mae": round(float(err.mean()), 4),
        "used_mae": round(float((err * used).sum() / max(float(used.sum()), 1.0)), 4),
    }


def train_design_edits(
    model_dir: str | os.PathLike,
    shards: Sequence[str | os.PathLike],
    *,
    epochs: int = 16,
    batch_size: int = 256,
    lr: float = 2e-3,
    seed: int = 0,
    feature_cache: str | os.PathLike | None = None,
    log: Callable[[str], None] = print,
) -> dict:
    """Train the design reader (a pattern's design from its panels) and the design
    editor (an edit's result design from its instruction and its source's design)
    of the model in ``model_dir``; save both there. Returns their report."""
    from aipparel.model.designer import (
        DesignEditor,
        DesignReader,
        ReaderConfig,
        pattern_features,
        source_codes,
    )
    from aipparel.model.model import AIpparelModel

    t0 = time.time()
    model = AIpparelModel.from_pretrained(model_dir)
    codec = DesignCodec()
    parts = {}
    for split in ("train", "validation"):
        log(f"{split}: reading the garments, their edits and the instructions' features")
        data = split_or_none(model, shards, split, feature_cache)
        if data is None or "edit" not in data.tasks:
            if split == "train":
                raise ValueError(f"train: no edit pairs in {[str(s) for s in shards]}")
            log("validation: no edit pairs; the training split is scored instead")
            parts[split] = parts["train"]
            break
        rows = sorted({s.row for s in data.pools["edit"]})
        feats, rcats, rnums, rused = [], [], [], []
        for k, r in enumerate(rows):
            feats.append(pattern_features(data._pattern(r)))
            c, n = codec.encode(data.rows[r].design)
            rcats.append(c)
            rnums.append(n)
            rused.append(codec.used(data.rows[r].design))
            if (k + 1) % 2000 == 0:
                log(f"  {split}: {k + 1}/{len(rows)} garments read")
        where = {r: k for k, r in enumerate(rows)}
        pooled = pooled_texts(data, sorted({data.text_of("edit", s) for s in data.pools["edit"]}))
        edits = [
            (where[s.row], _with_numbers(pooled[t], t), s)
            for s in data.pools["edit"]
            if (t := data.text_of("edit", s)) is not None
        ]
        ecats, enums, eused = [], [], []
        for k, _, s in edits:
            edited = data.rows[s.row].edits[s.edit]["edited_design"]
            c, n = codec.encode(edited)
            ecats.append(c)
            enums.append(n)
            used = codec.used(edited)
            changed = (np.abs(n - rnums[k]) > 1e-6) & (used > 0)
            eused.append(used + CHANGED_WEIGHT * changed)
        parts[split] = {
            "features": np.stack(feats),
            "cats": np.stack(rcats),
            "nums": np.stack(rnums).astype(np.float32),
            "used": np.stack(rused).astype(np.float32),
            "source": np.array([k for k, _, _ in edits]),
            "text": np.stack([t for _, t, _ in edits]).astype(np.float32),
            "ecats": np.stack(ecats),
            "enums": np.stack(enums).astype(np.float32),
            "eused": np.stack(eused).astype(np.float32),
        }
        log(f"{split}: {len(rows)} garments, {len(edits)} edits")
    tr, va = parts["train"], parts["validation"]
    n_tr, n_va = len(tr["features"]), len(va["features"])
    reader = DesignReader(ReaderConfig(n_logits=codec.n_logits, n_numeric=len(codec.numeric)))
    cat = lambda key: np.concatenate([tr[key], va[key]])  # noqa: E731
    reader_history = _fit(
        reader, [cat("features")], cat("cats"), cat("nums"), cat("used"),
        np.arange(n_tr), np.arange(n_tr, n_tr + n_va), epochs, batch_size, lr, seed, log, "reader",
    )  # fmt: skip
    with torch.no_grad():
        probs, values = reader.predict(torch.from_numpy(va["features"]))
    reader_scores = _code_scores(codec, probs, values, va["cats"], va["nums"], va["used"])
    log(f"reader, validation garments: {reader_scores}")

    def truth_codes(p):
        onehot = np.zeros((len(p["cats"]), codec.n_logits), dtype=np.float32)
        for i in range(len(codec.discrete)):
            onehot[np.arange(len(p["cats"])), codec.offsets[i] + p["cats"][:, i]] = 1.0
        return np.concatenate([onehot, p["nums"]], axis=1)

    # the editor learns on true source designs; it is scored on the reader's
    src_all = np.concatenate([truth_codes(tr)[tr["source"]], truth_codes(va)[va["source"]]])
    editor = DesignEditor(
        EditorConfig(n_logits=codec.n_logits, n_numeric=len(codec.numeric), numbers=NUMBER_FEATURES)
    )
    e_tr, e_va = len(tr["source"]), len(va["source"])
    editor_history = _fit(
        editor, [cat("text"), src_all], cat("ecats"), cat("enums"), cat("eused"),
        np.arange(e_tr), np.arange(e_tr, e_tr + e_va), epochs, batch_size, lr, seed, log, "editor",
    )  # fmt: skip
    read = np.stack([source_codes(codec, probs[k], values[k]) for k in range(n_va)])
    with torch.no_grad():
        ep, ev = editor.predict(torch.from_numpy(va["text"]), torch.from_numpy(read[va["source"]]))
    editor_scores = _code_scores(
        codec, ep, ev, va["ecats"], va["enums"], (va["eused"] > 0).astype(np.float32)
    )
    changed = va["eused"] > 1.0  # the measures each edit changes
    editor_scores["changed_mae"] = round(
        float(np.abs(ev - va["enums"])[changed].mean()) if changed.any() else 0.0, 4
    )
    src_values = va["nums"][va["source"]]
    editor_scores["changed_mae_kept"] = round(  # had it kept the source's value
        float(np.abs(src_values - va["enums"])[changed].mean()) if changed.any() else 0.0, 4
    )
    log(f"editor, validation edits (sources as read): {editor_scores}")
    reader.save(model_dir)
    editor.save(model_dir)
    report = {
        "reader": {"validation": reader_scores, "history": reader_history},
        "editor": {"validation": editor_scores, "history": editor_history},
        "garments": n_tr,
        "edits": e_tr,
        "seconds": round(time.time() - t0, 1),
    }
    path = Path(model_dir) / "design_edit_report.json"
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    os.replace(tmp, path)
    return report
