"""``aipparel evaluate-model``: the paper's per-task tables for a model or a baseline.

For every sample of a built dataset's split and of each task
(:mod:`aipparel.model.tasks`), a *predictor* writes a pattern; the harness
writes it as ``OUT/<task>/pred/<sample>_specification.json`` beside the ground
truth ``OUT/<task>/gt/<sample>_specification.json``, then scores the two
folders with :func:`aipparel.evaluate.io.evaluate_sources` under both metric
protocols, so that ``aipparel evaluate --pred OUT/<task>/pred --gt
OUT/<task>/gt`` gives the same figures from the files alone.

Predictors:

- :class:`ModelPredictor`: a saved AIpparel model, batched constrained
  decoding (greedy unless a temperature is given, seed fixed);
- :class:`RetrievalBaseline`: the answer of the training sample whose input is
  nearest (text: the frozen all-MiniLM-L6-v2 sentence embedding; image: the
  frozen EfficientNet-Lite0's pooled features; image + text: the sum of both
  similarities; edit: the nearest instruction plus the nearest source pattern
  by its panel names);
- :class:`CopySource`: an edit's source pattern unchanged (edits only);
- :class:`MeanGarment`: the most frequent garment of the training split (the
  medoid of the commonest set of panel names) for every input.

Resumable: a sample whose prediction file exists is not predicted again (its
seconds and decoding status are read back from ``OUT/<task>/meta.jsonl``).
"""

from __future__ import annotations

import json
import os
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from aipparel.data.dataset import GarmentSample, read_dataset
from aipparel.evaluate.io import evaluate_sources, format_value
from aipparel.evaluate.metrics import SampleMetrics, summarize
from aipparel.model.tasks import (
    IMAGE_TASKS,
    PROMPT_TASK,
    TASKS,
    Sample,
    pixels,
    prompt_fields,
    sample_id,
    task_pools,
    text_of,
)
from aipparel.pattern.errors import SpecError
from aipparel.pattern.spec import Pattern, from_spec

__all__ = [
    "BASELINES",
    "CopySource",
    "Item",
    "MeanGarment",
    "ModelPredictor",
    "Prediction",
    "RetrievalBaseline",
    "evaluate_model",
    "garment_type",
]

PROTOCOL_MATCH = {"project": "name", "paper": "paper"}


@dataclass
class Item:
    """One sample to predict: its inputs and its ground truth."""

    id: str
    task: str
    row: GarmentSample
    sample: Sample
    source: Pattern  # the row's pattern (an edit's source)
    truth: Pattern  # the expected answer

    @property
    def text(self) -> str | None:
        return text_of(self.row, self.task, self.sample)

    @property
    def family(self) -> str:
        return garment_type(self.row.design)

    @property
    def edit_rule(self) -> str | None:
        return self.row.edits[self.sample.edit].get("rule") if self.task == "edit" else None


@dataclass
class Prediction:
    pattern: Pattern | None
    decodable: bool = True  # the token stream decoded without structural problems
    seconds: float = 0.0


def garment_type(design) -> str:
    """``upper``, ``waistband`` and ``bottom`` parts of a design, joined by ``+``."""
    meta = (design or {}).get("meta", {}) if isinstance(design, dict) else {}
    parts = [
        name
        for key, name in (("upper", "upper"), ("wb", "waistband"), ("bottom", "bottom"))
        if _value(meta.get(key))
    ]
    return "+".join(parts) or "(none)"


def _value(entry):
    return entry.get("v") if isinstance(entry, dict) else entry


def _items(rows: list[GarmentSample], task: str, limit: int | None) -> list[Item]:
    out = []
    for s in task_pools(rows)[task][: limit if limit else None]:
        row = rows[s.row]
        source = from_spec(row.specification)
        truth = from_spec(row.edits[s.edit]["edited_specification"]) if task == "edit" else source
        out.append(Item(sample_id(row, task, s), task, row, s, source, truth))
    return out


# --------------------------------------------------------------------------- predictors


class ModelPredictor:
    """A saved AIpparel model, batched, constrained, greedy by default."""

    name = "model"

    def __init__(
        self,
        model,
        batch_size: int = 8,
        max_new_tokens: int = 1500,
        temperature: float = 0.0,
        seed: int = 0,
        design: bool = True,
    ):
        self.model = model.eval()
        self.batch_size = max(1, int(batch_size))
        self.max_new_tokens = int(max_new_tokens)
        self.temperature = float(temperature)
        self.seed = int(seed)
        self.design = bool(design)  # False: the decoder writes every pattern

    def supports(self, task: str) -> bool:
        if task in IMAGE_TASKS:
            return self.model.config.n_image_tokens > 0 or self.model.is_llava
        return True

    def predict(self, items: Sequence[Item]) -> list[Prediction]:
        from aipparel.model.prompts import build_prompt

        m, tok = self.model, self.model.tokenizer
        out: list[Prediction] = []
        for start in range(0, len(items), self.batch_size):
            chunk = items[start : start + self.batch_size]
            task = chunk[0].task
            n_img = m.config.n_image_tokens if task in IMAGE_TASKS else 0
            texts = [it.text for it in chunk]
            prompts = [
                build_prompt(
                    tok,
                    PROMPT_TASK[task],
                    n_image_tokens=n_img,
                    text_tokens=m.text_token_count(t) if t is not None else 0,
                    **prompt_fields(it.row, task, it.sample, it.source),
                )
                for it, t in zip(chunk, texts, strict=True)
            ]
            px = None
            if n_img:
                px = pixels([it.row.front_png for it in chunk], m.config.image_size)
            t0 = time.perf_counter()
            got = m.generate(
                prompts,
                max_new_tokens=self.max_new_tokens,
                temperature=self.temperature,
                seed=self.seed,
                pixel_values=px,
                texts=texts if m.text_tower is not None and texts[0] is not None else None,
                design=self.design,
            )
            each = (time.perf_counter() - t0) / len(chunk)
            for g in got:
                structural = [p for p in g.problems if getattr(p, "structural", True)]
                out.append(Prediction(g.pattern, decodable=not structural, seconds=each))
        return out


class CopySource:
    """An edit's source pattern, unchanged: the floor an edit model must clear."""

    name = "copy-source"

    def supports(self, task: str) -> bool:
        return task == "edit"

    def predict(self, items: Sequence[Item]) -> list[Prediction]:
        return [Prediction(it.source) for it in items]


def _panel_set(pattern: Pattern) -> tuple[str, ...]:
    return tuple(sorted(pattern.panels))


class MeanGarment:
    """The training split's most frequent garment for every input: among the
    patterns with the commonest set of panel names, the one nearest the mean
    of their panels' vertices (a medoid)."""

    name = "mean-garment"

    def __init__(self, train_rows: Sequence[GarmentSample]):
        patterns = [from_spec(r.specification) for r in train_rows]
        if not patterns:
            raise ValueError("mean-garment: the training split is empty")
        common, _ = Counter(_panel_set(p) for p in patterns).most_common(1)[0]
        group = [p for p in patterns if _panel_set(p) == common]
        vectors = [_shape_vector(p) for p in group]
        width = min(len(v) for v in vectors)
        stack = np.stack([v[:width] for v in vectors])
        mean = stack.mean(axis=0)
        self.pattern = group[int(np.argmin(((stack - mean) ** 2).sum(axis=1)))]
        self.panels = common

    def supports(self, task: str) -> bool:
        return True

    def predict(self, items: Sequence[Item]) -> list[Prediction]:
        return [Prediction(self.pattern) for _ in items]


def _shape_vector(pattern: Pattern) -> np.ndarray:
    out = []
    for name in sorted(pattern.panels):
        p = pattern.panels[name]
        out.extend(np.asarray(p.vertices, dtype=float).ravel().tolist())
        out.extend(list(p.translation))
    return np.asarray(out, dtype=float)


class RetrievalBaseline:
    """The answer of the nearest training sample of the same task."""

    name = "retrieval"

    def __init__(
        self,
        train_rows: Sequence[GarmentSample],
        cache: str | os.PathLike | None = None,
        index_limit: int | None = None,
        progress: Callable[[str], None] | None = None,
    ):
        self.rows = list(train_rows)[: index_limit if index_limit else None]
        self.pools = task_pools(self.rows)
        self.cache = None if cache is None else Path(cache)
        self.progress = progress or (lambda msg: None)
        self._text_encoder = None
        self._image_encoder = None
        self._index: dict[str, np.ndarray] = {}

    def supports(self, task: str) -> bool:
        return bool(self.pools[task])

    # ---------------------------------------------------------------- embeddings
    def _texts(self, texts: Sequence[str]) -> np.ndarray:
        """Unit sentence embeddings (the mean of MiniLM's token states, at most 96
        tokens), kept where the trainer keeps its text states, so that both share
        them."""
        from aipparel.model.tasks import text_cache
        from aipparel.model.text_encoder import NAME, FrozenMiniLM

        if self._text_encoder is None:
            self._text_encoder = FrozenMiniLM(max_tokens=96)
        enc = self._text_encoder
        cache = text_cache(None if self.cache is None else self.cache / f"{NAME}-96", enc)

        def compute(missing: list[int]) -> list[np.ndarray]:
            out = []
            for start in range(0, len(missing), 64):
                part = [texts[i] for i in missing[start : start + 64]]
                states, mask = enc(part)
                out.extend(states[j][mask[j]].numpy() for j in range(len(part)))
            return out

        states = cache.get([t.encode("utf-8") for t in texts], compute)
        v = np.stack([s.astype(np.float32).mean(axis=0) for s in states])
        return v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-9)

    def _images(self, pngs: Sequence[bytes]) -> np.ndarray:
        """Unit EfficientNet-Lite0 features of pictures at 256 px, averaged over the
        4 x 4 grid the model reads; kept where the trainer keeps them."""
        import torch

        from aipparel.model.tasks import image_cache
        from aipparel.model.vision import FrozenEfficientNet

        if self._image_encoder is None:
            self._image_encoder = FrozenEfficientNet(pool=2)
        net = self._image_encoder
        name = "efficientnet-lite0"
        cache = image_cache(None if self.cache is None else self.cache / f"{name}-256", name, 256)

        def compute(missing: list[int]) -> list[np.ndarray]:
            out = []
            for start in range(0, len(missing), 32):
                part = [pngs[i] for i in missing[start : start + 32]]
                with torch.no_grad():
                    out.extend(net(pixels(part, 256)).numpy())
            return out

        v = np.stack([a.mean(axis=0) for a in cache.get(list(pngs), compute)]).astype(np.float32)
        return v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-9)

    def _panel_names(self, patterns: Sequence[Pattern]) -> np.ndarray:
        if "names" not in self._index:
            names = sorted({n for r in self.rows for n in from_spec(r.specification).panels})
            self._index["names"] = np.array(names)
        vocab = {n: i for i, n in enumerate(self._index["names"].tolist())}
        v = np.zeros((len(patterns), len(vocab) + 1), dtype=np.float32)
        for i, p in enumerate(patterns):
            for n in p.panels:
                v[i, vocab.get(n, len(vocab))] = 1.0
        return v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-9)

    def _train_side(self, task: str) -> np.ndarray:
        """The training samples' input embeddings of a task (built once)."""
        if task in self._index:
            return self._index[task]
        pool = self.pools[task]
        self.progress(f"retrieval: embedding {len(pool)} training inputs of {task}")
        rows = [self.rows[s.row] for s in pool]
        if task == "image":
            v = self._images([r.front_png for r in rows])
        elif task == "image_text":
            v = np.concatenate(
                [self._images([r.front_png for r in rows]),
                 self._texts([text_of(r, task, s) for r, s in zip(rows, pool, strict=True)])],
                axis=1,
            )  # fmt: skip
        elif task == "edit":
            v = np.concatenate(
                [self._texts([text_of(r, task, s) for r, s in zip(rows, pool, strict=True)]),
                 self._panel_names([from_spec(r.specification) for r in rows])],
                axis=1,
            )  # fmt: skip
        else:
            v = self._texts([text_of(r, task, s) for r, s in zip(rows, pool, strict=True)])
        self._index[task] = v
        return v

    def _query_side(self, items: Sequence[Item]) -> np.ndarray:
        task = items[0].task
        if task == "image":
            return self._images([it.row.front_png for it in items])
        if task == "image_text":
            return np.concatenate(
                [self._images([it.row.front_png for it in items]), self._texts([it.text for it in items])],
                axis=1,
            )  # fmt: skip
        if task == "edit":
            return np.concatenate(
                [self._texts([it.text for it in items]), self._panel_names([it.source for it in items])],
                axis=1,
            )  # fmt: skip
        return self._texts([it.text for it in items])

    def predict(self, items: Sequence[Item]) -> list[Prediction]:
        task = items[0].task
        index = self._train_side(task)
        t0 = time.perf_counter()
        nearest = np.argmax(self._query_side(items) @ index.T, axis=1)
        each = (time.perf_counter() - t0) / len(items)
        out = []
        for k in nearest:
            s = self.pools[task][int(k)]
            row = self.rows[s.row]
            spec = (
                row.edits[s.edit]["edited_specification"] if task == "edit" else row.specification
            )
            out.append(Prediction(from_spec(spec), seconds=each))
        return out


BASELINES = ("retrieval", "copy-source", "mean-garment")


# --------------------------------------------------------------------------- the run


def _write_json(path: Path, obj) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    tmp.write_text(json.dumps(obj, indent=1) + "\n", encoding="utf-8")
    os.replace(tmp, path)


def _spec_of(pattern: Pattern | None) -> dict:
    if pattern is None:
        return {"pattern": {"panels": {}, "stitches": []}}
    return pattern.to_spec()


def _read_meta(path: Path) -> dict[str, dict]:
    out = {}
    if path.exists():
        for line in path.read_text(encoding="utf-8").splitlines():
            try:
                row = json.loads(line)
                out[row["id"]] = row
            except (ValueError, KeyError, TypeError):
                continue
    return out


def _grouped(per_sample: list[dict], key_of: dict[str, str | None]) -> dict:
    groups: dict[str, list[SampleMetrics]] = {}
    for d in per_sample:
        key = key_of.get(d["id"])
        if key is None:
            continue
        groups.setdefault(key, []).append(SampleMetrics(**d))
    return {k: summarize(v) for k, v in sorted(groups.items())}


def evaluate_model(
    predictor,
    data: str | os.PathLike,
    out: str | os.PathLike,
    *,
    split: str = "test",
    tasks: Sequence[str] = TASKS,
    limit: int | None = None,
    chunk: int = 8,
    progress: Callable[[str, int, int], None] | None = None,
    label: str | None = None,
    extra: dict | None = None,
) -> dict:
    """Predict, write and score every sample of ``split`` for each task of
    ``tasks`` that the predictor supports; returns (and writes to
    ``OUT/report.json`` and ``OUT/report.md``) the figures."""
    out = Path(out)
    rows = list(read_dataset(data, split=split))
    if not rows:
        raise ValueError(f"{data}: the {split} split has no rows")
    result: dict = {
        "predictor": label or predictor.name,
        "data": str(data),
        "split": split,
        "limit": limit,
        "tasks": {},
        **(extra or {}),
    }
    sheet_rows: list[tuple[str, list]] = []
    for task in tasks:
        if not predictor.supports(task):
            result["tasks"][task] = {"skipped": f"{predictor.name} does not do {task}"}
            continue
        items = _items(rows, task, limit)
        if not items:
            result["tasks"][task] = {"skipped": f"no {task} samples in the {split} split"}
            continue
        folder = out / task
        meta_path = folder / "meta.jsonl"
        meta = _read_meta(meta_path)
        for it in items:
            gt_file = folder / "gt" / f"{it.id}_specification.json"
            if not gt_file.exists():
                _write_json(gt_file, it.truth.to_spec())
        todo = [
            it
            for it in items
            if it.id not in meta or not (folder / "pred" / f"{it.id}_specification.json").exists()
        ]
        done = len(items) - len(todo)
        if progress:
            progress(task, done, len(items))
        with open(meta_path, "a", encoding="utf-8") as log:
            for start in range(0, len(todo), chunk):
                part = todo[start : start + chunk]
                for it, pred in zip(part, predictor.predict(part), strict=True):
                    _write_json(
                        folder / "pred" / f"{it.id}_specification.json", _spec_of(pred.pattern)
                    )
                    row = {"id": it.id, "decodable": pred.decodable, "seconds": pred.seconds}
                    log.write(json.dumps(row) + "\n")
                    log.flush()
                    meta[it.id] = row
                done += len(part)
                if progress:
                    progress(task, done, len(items))
        figures: dict = {"samples": len(items)}
        for protocol, match in PROTOCOL_MATCH.items():
            rep = evaluate_sources(folder / "pred", folder / "gt", match, protocol=protocol)
            per = rep.pop("per_sample")
            rep["by_garment_type"] = _grouped(per, {it.id: it.family for it in items})
            if task == "edit":
                rep["by_edit_family"] = _grouped(per, {it.id: it.edit_rule for it in items})
            figures[protocol] = rep
            _write_json(folder / f"per_sample_{protocol}.json", per)
        ids = [it.id for it in items]
        figures["decodable"] = float(np.mean([bool(meta[i]["decodable"]) for i in ids]))
        figures["seconds_per_garment"] = float(np.mean([float(meta[i]["seconds"]) for i in ids]))
        result["tasks"][task] = figures
        quota = -(-24 // len(tasks))  # the first samples of every task
        for it in items[: max(0, min(quota, 24 - len(sheet_rows)))]:
            pred = _load_pred(folder / "pred" / f"{it.id}_specification.json")
            sheet_rows.append((f"{task} {it.id}", [it.truth, pred]))
    if sheet_rows:
        from aipparel.pattern.render import contact_sheet

        contact_sheet(sheet_rows, out / "contact_sheet.png", cell=240,
                      headers=("ground truth", result["predictor"]))  # fmt: skip
    _keep_earlier_tasks(out / "report.json", result)
    _write_json(out / "report.json", result)
    (out / "report.md").write_text(report_markdown(result), encoding="utf-8")
    return result


def _keep_earlier_tasks(path: Path, result: dict) -> None:
    """A run of some tasks into a folder that holds a report of the same
    predictor, data, split and limit keeps that report's other tasks (listed
    first, in their order), so that ``--task occasion`` then ``--task edit``
    leave one report of both."""
    try:
        earlier = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return
    same = all(earlier.get(k) == result.get(k) for k in ("predictor", "data", "split", "limit"))
    if not same or not isinstance(earlier.get("tasks"), dict):
        return
    merged = {t: f for t, f in earlier["tasks"].items() if t not in result["tasks"]}
    merged.update(result["tasks"])
    result["tasks"] = {t: merged[t] for t in TASKS if t in merged} | {
        t: f for t, f in merged.items() if t not in TASKS
    }


def _load_pred(path: Path) -> Pattern | None:
    try:
        return from_spec(json.loads(path.read_text(encoding="utf-8")))
    except (OSError, ValueError, SpecError):  # an unreadable prediction is drawn as a cross
        return None


# --------------------------------------------------------------------------- tables

_COLUMNS = (  # key, label, kind
    ("panel_acc", "#Panel Acc", "%"),
    ("edge_acc", "#Edge Acc", "%"),
    ("accuracy", "Accuracy", "%"),
    ("panel_l2", "Panel L2 (cm)", "cm"),
    ("rot_l2", "Rot L2", "q"),
    ("transl_l2", "Transl L2 (cm)", "cm"),
    ("stitch_acc", "#Stitch Acc", "%"),
    ("edge_in_correct_acc", "edge_in_correct_acc", "%"),
    ("validity", "Valid", "%"),
)


def report_markdown(result: dict) -> str:
    """The figures as Markdown: one table per protocol, a row per task, then the
    breakdowns by garment type and edit family (project protocol)."""
    lines = [
        f"# {result['predictor']} on {result['data']} ({result['split']} split"
        + (f", at most {result['limit']} samples a task" if result.get("limit") else "")
        + ")",
        "",
    ]
    done = {t: f for t, f in result["tasks"].items() if "skipped" not in f}
    for protocol in PROTOCOL_MATCH:
        title = "the project's metrics" if protocol == "project" else "the paper's evaluator"
        lines += [f"## Protocol: {protocol} ({title})", ""]
        head = "| task | n | " + " | ".join(c[1] for c in _COLUMNS) + " | decodable | s / garment |"
        lines += [head, "|" + "---|" * (len(_COLUMNS) + 4)]
        for task, f in done.items():
            m = f[protocol]["metrics"]
            cells = " | ".join(format_value(m.get(k), kind) for k, _, kind in _COLUMNS)
            lines.append(
                f"| {task} | {f['samples']} | {cells} | {100 * f['decodable']:.1f} | "
                f"{f['seconds_per_garment']:.3f} |"
            )
        lines.append("")
    for task, f in done.items():
        for key, title in (("by_garment_type", "garment type"), ("by_edit_family", "edit family")):
            groups = f["project"].get(key)
            if not groups:
                continue
            lines += [f"### {task} by {title} (project protocol)", "",
                      f"| {title} | n | Accuracy | Panel L2 (cm) | #Stitch Acc |", "|---|---|---|---|---|"]  # fmt: skip
            for name, g in groups.items():
                m = g["metrics"]
                lines.append(
                    f"| {name} | {g['counts']['samples']} | {format_value(m['accuracy'], '%')} | "
                    f"{format_value(m['panel_l2'], 'cm')} | {format_value(m['stitch_acc'], '%')} |"
                )
            lines.append("")
    pr = result.get("prompts")
    if pr:
        lines += [f"## Hand-written prompts ({pr['file']})", "",
                  f"{pr['met']} of {pr['checks']} structural expectations met "
                  f"({100 * pr['share']:.1f}%) over {pr['prompts']} prompts.", "",
                  "| prompt | task | met |", "|---|---|---|"]  # fmt: skip
        for row in pr["per_prompt"]:
            lines.append(f"| {row['id']} | {row['task']} | {row['met']}/{row['checks']} |")
        lines.append("")
    skipped = {t: f["skipped"] for t, f in result["tasks"].items() if "skipped" in f}
    if skipped:
        lines += ["Not run: " + "; ".join(f"{t} ({why})" for t, why in skipped.items()), ""]
    return "\n".join(lines)


def compare_markdown(reports: Sequence[dict], protocol: str = "paper") -> str:
    """Several predictors' reports side by side: one table, a row per (task,
    predictor), under one protocol."""
    keys = (
        "panel_acc",
        "edge_acc",
        "accuracy",
        "panel_l2",
        "rot_l2",
        "transl_l2",
        "stitch_acc",
        "validity",
    )
    labels = {k: label for k, label, _ in _COLUMNS}
    kinds = {k: kind for k, _, kind in _COLUMNS}
    lines = [
        "| task | predictor | n | " + " | ".join(labels[k] for k in keys) + " | decodable |",
        "|" + "---|" * (len(keys) + 4),
    ]
    for task in TASKS:
        for rep in reports:
            f = rep["tasks"].get(task)
            if not f or "skipped" in f:
                continue
            m = f[protocol]["metrics"]
            cells = " | ".join(format_value(m.get(k), kinds[k]) for k in keys)
            lines.append(
                f"| {task} | {rep['predictor']} | {f['samples']} | {cells} | {100 * f['decodable']:.1f} |"
            )
    return "\n".join(lines) + "\n"
