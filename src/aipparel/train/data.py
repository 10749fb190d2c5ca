"""Training batches from built datasets: task mixing, length bucketing, resumable order.

The rows of the Parquet shards ``aipparel data build`` wrote become samples of
the five tasks as :mod:`aipparel.model.tasks` reads them (the paper's, with
text split in descriptions and occasions).

**Mixing.** Every batch is of one task (so a batch's rows all have the same
number of image placeholders, as the model needs), drawn by the configured
shares; a task with no data in the shards is left out with a warning and the
shares of the others renormalised.

**Bucketing.** A batch's rows are drawn as ``bucket x batch_size`` candidates
of its task, those longer than ``max_length`` dropped (with the first phrasings;
another phrasing may add a few tokens), sorted by token length, and the run of
``batch_size`` neighbours starting at a drawn place is taken: rows of similar
length, little padding. Token lengths are computed once per (row, task).

**Frozen features, once.** Given ``features`` (the frozen image encoder, as a
function of pictures) and ``cache``, an image task's batch carries the
encoder's output instead of pictures; each picture's features are computed once
and kept in ``cache`` as ``<sha256 of encoder name and PNG>.npy`` (written
under a temporary name and renamed), so an epoch does not run the encoder
again, nor does a resumed or a second run.

**Resumable.** Batch ``k`` is a pure function of ``(seed, k)``: the task, the
rows, the phrasings and stitch permutations are drawn from
``numpy.random.default_rng([seed, k, ...])``. A run resumed at step ``k`` sees
exactly the batches an uninterrupted one would, with no data-loader state.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from aipparel.data.check import flagged_ids
from aipparel.data.dataset import GarmentSample, read_dataset
from aipparel.model.prompts import Example, build_example, build_prompt, collate
from aipparel.model.tasks import (
    IMAGE_TASKS,
    PROMPT_TASK,
    TEXT_FIELD,
    Sample,
    image_cache,
    pixels,
    prompt_fields,
    task_pools,
    text_cache,
    text_of,
)
from aipparel.pattern.spec import Pattern, from_spec
from aipparel.tokenizer.commands import PatternTokenizer

__all__ = ["BUCKET", "Batch", "TrainingData", "padding_waste"]

BUCKET = 8  # candidates per batch slot drawn to find rows of similar length (8: 8.9% padding on 60 batches of 16, 4: 13.8%, 1: 43.4%)
_Sample = Sample  # a (row, edit) sample of a task


@dataclass
class Batch:
    """One step's batch: the task, the collated tensors, the examples."""

    task: str
    tensors: dict
    examples: list[Example]
    pixel_values: object | None = None  # (B, 3, S, S) in [-1, 1] for image tasks
    samples: tuple = ()  # the (row, edit) samples drawn
    encoder_features: object | None = None  # (B, N, F) cached frozen-encoder output
    text_features: object | None = None  # (B, T, 384) sentence-encoder states (zero-padded)
    text_mask: object | None = None  # (B, T) which of them are real

    @property
    def tokens(self) -> int:
        return int(sum(len(e) for e in self.examples))

    @property
    def padded(self) -> int:
        return int(self.tensors["input_ids"].numel())


def padding_waste(batches: Sequence[Batch]) -> float:
    """Share of the padded positions of ``batches`` that carry no token."""
    padded = sum(b.padded for b in batches)
    return 1.0 - sum(b.tokens for b in batches) / padded if padded else 0.0


class TrainingData:
    """The samples of ``split`` in ``folders`` and the batches drawn from them."""

    def __init__(
        self,
        folders: Sequence[str | os.PathLike],
        tokenizer: PatternTokenizer,
        shares: Mapping[str, float],
        *,
        split: str = "train",
        seed: int = 0,
        n_image_tokens: int = 0,
        image_size: int = 224,
        max_length: int = 1024,
        bucket: int = BUCKET,
        features: Callable | None = None,
        cache: str | os.PathLike | None = None,
        encoder: str = "encoder",
        text_encoder=None,
        text_cache: str | os.PathLike | None = None,
        skip_flagged: bool = False,
    ):
        self.tok = tokenizer
        self.seed = int(seed)
        self.n_image_tokens = int(n_image_tokens)
        self.image_size = int(image_size)
        self.max_length = int(max_length)
        self.bucket = max(1, int(bucket))
        self.features = features
        self.cache = None if cache is None else Path(cache)
        self.encoder = encoder
        self.text_encoder = text_encoder
        self.text_cache = None if text_cache is None else Path(text_cache)
        self._text_counts: dict[str, int] = {}
        self.rows: list[GarmentSample] = []
        self.skipped = 0
        for folder in folders:
            flagged = flagged_ids(folder) if skip_flagged else None
            if skip_flagged and flagged is None:
                warnings.warn(
                    f"{folder}: not checked (run aipparel data check {folder}); "
                    "every garment is used",
                    stacklevel=2,
                )
            for s in read_dataset(folder, split=split):
                if flagged and s.id in flagged:
                    self.skipped += 1
                    continue
                self.rows.append(s)
        self._patterns: dict[tuple[int, int], Pattern] = {}
        self._lengths: dict[tuple[str, _Sample], int] = {}
        pools = self._pools()
        wanted = {t: float(v) for t, v in shares.items() if v > 0}
        if self.n_image_tokens <= 0:
            for t in ("image", "image_text"):
                if t in wanted:
                    warnings.warn(f"task {t}: the model takes no images; left out", stacklevel=2)
                    wanted.pop(t)
        for t in list(wanted):
            if not pools.get(t):
                warnings.warn(f"task {t}: no data in the shards; left out", stacklevel=2)
                wanted.pop(t)
        if not wanted:
            raise ValueError("no task of the mix has data in the shards")
        total = sum(wanted.values())
        self.tasks = tuple(sorted(wanted))
        self.shares = np.array([wanted[t] / total for t in self.tasks])
        self.pools = {t: pools[t] for t in self.tasks}

    # ------------------------------------------------------------------ samples

    def _pools(self) -> dict[str, list[_Sample]]:
        return task_pools(self.rows)

    def _pattern(self, row: int, edit: int = -1) -> Pattern:
        key = (row, edit)
        if key not in self._patterns:
            r = self.rows[row]
            spec = r.specification if edit < 0 else r.edits[edit]["edited_specification"]
            self._patterns[key] = from_spec(spec)
        return self._patterns[key]

    def text_of(self, task: str, s: _Sample) -> str | None:
        """The text a sentence encoder reads for this sample (None: none, or no encoder)."""
        return None if self.text_encoder is None else text_of(self.rows[s.row], task, s)

    def _text_tokens(self, text: str | None) -> int:
        if text is None:
            return 0
        if text not in self._text_counts:
            self._text_counts[text] = self.text_encoder.count(text)
        return self._text_counts[text]

    def _inputs(self, task: str, s: _Sample) -> tuple[dict, Pattern, int]:
        """(the prompt's inputs, the answer pattern, image placeholders) of a sample."""
        source = self._pattern(s.row)
        kw = prompt_fields(self.rows[s.row], task, s, source)
        answer = self._pattern(s.row, s.edit) if task == "edit" else source
        n_img = self.n_image_tokens if task in IMAGE_TASKS else 0
        kw["text_tokens"] = self._text_tokens(self.text_of(task, s))
        return kw, answer, n_img

    def example(self, task: str, s: _Sample, rng: np.random.Generator | None = None) -> Example:
        """The tokenized sample (phrasings drawn from ``rng``; the first ones without)."""
        kw, answer, n_img = self._inputs(task, s)
        stitch = None if rng is None else int(rng.integers(0, 2**31 - 1))
        return build_example(
            self.tok,
            PROMPT_TASK[task],
            answer,
            n_image_tokens=n_img,
            rng=rng,
            stitch_seed=stitch,
            **kw,
        )

    def prompt(self, task: str, s: _Sample):
        """(the prompt to generate from, its pictures or None, the expected pattern,
        the sentence encoder's text or None)."""
        kw, answer, n_img = self._inputs(task, s)
        prompt = build_prompt(self.tok, PROMPT_TASK[task], n_image_tokens=n_img, **kw)
        pixels = self.pixels([s.row]) if n_img else None
        return prompt, pixels, answer, self.text_of(task, s)

    def showcase(self, n: int) -> list[tuple[str, _Sample]]:
        """``n`` fixed samples to draw at each validation, the tasks taken in turn."""
        picked: list[tuple[str, _Sample]] = []
        for k in range(n):
            task = self.tasks[k % len(self.tasks)]
            pool = self.pools[task]
            picked.append((task, pool[(k // len(self.tasks)) % len(pool)]))
        return picked

    def length(self, task: str, s: _Sample) -> int:
        """Token length of a sample (with the first phrasings), computed once."""
        key = (task, s)
        if key not in self._lengths:
            self._lengths[key] = len(self.example(task, s))
        return self._lengths[key]

    def pixels(self, rows: Sequence[int]):
        """Front pictures as a (B, 3, S, S) float tensor in [-1, 1]."""
        return pixels([self.rows[r].front_png for r in rows], self.image_size)

    def encoded(self, rows: Sequence[int]):
        """The frozen encoder's features of the rows' front pictures, (B, N, F),
        from the cache where they are, computed (and kept) where not."""
        import torch

        def compute(missing: list[int]) -> list[np.ndarray]:
            with torch.no_grad():
                out = self.features(self.pixels([rows[i] for i in missing])).float().numpy()
            return list(out)

        cache = image_cache(self.cache, self.encoder, self.image_size)
        found = cache.get([self.rows[r].front_png for r in rows], compute)
        return torch.from_numpy(np.stack(found).astype(np.float32))

    def encoded_texts(self, texts: Sequence[str]):
        """The sentence encoder's states of ``texts``: (B, T, 384) zero-padded and the
        (B, T) mask of real ones; each text's states kept in ``text_cache`` (float16)
        and computed once."""
        import torch

        def compute(missing: list[int]) -> list[np.ndarray]:
            states, mask = self.text_encoder([texts[i] for i in missing])
            return [states[j][mask[j]].numpy() for j in range(len(missing))]

        cache = text_cache(self.text_cache, self.text_encoder)
        found = [
            a.astype(np.float32) for a in cache.get([t.encode("utf-8") for t in texts], compute)
        ]
        width = max(len(a) for a in found)
        feats = np.zeros((len(texts), width, found[0].shape[-1]), dtype=np.float32)
        mask = np.zeros((len(texts), width), dtype=bool)
        for i, a in enumerate(found):
            feats[i, : len(a)] = a
            mask[i, : len(a)] = True
        return torch.from_numpy(feats), torch.from_numpy(mask)

    # ------------------------------------------------------------------ batches

    def task_of(self, step: int) -> str:
        rng = np.random.default_rng([self.seed, int(step), 0])
        return self.tasks[int(rng.choice(len(self.tasks), p=self.shares))]

    def batch(self, step: int, batch_size: int) -> Batch:
        """The batch of step ``step`` (a pure function of the seed and the step)."""
        task = self.task_of(step)
        pool = self.pools[task]
        rng = np.random.default_rng([self.seed, int(step), 1])
        n = min(len(pool), self.bucket * batch_size)
        picks = rng.choice(len(pool), size=n, replace=len(pool) < n)
        candidates = sorted(
            (s for s in (pool[int(i)] for i in picks) if self.length(task, s) <= self.max_length),
            key=lambda s: self.length(task, s),
        )
        if not candidates:
            raise ValueError(
                f"step {step}: every {task} sample drawn is longer than data.max_length "
                f"{self.max_length}"
            )
        k = min(batch_size, len(candidates))
        start = int(rng.integers(0, len(candidates) - k + 1))
        chosen = candidates[start : start + k]
        if len(chosen) < batch_size:  # a pool smaller than a batch: repeat it
            chosen = [chosen[i % len(chosen)] for i in range(batch_size)]
        examples = []
        for j, s in enumerate(chosen):
            examples.append(
                self.example(task, s, np.random.default_rng([self.seed, int(step), 2, j]))
            )
        tensors = collate(examples, self.tok.text.pad_token_id)
        pixels = feats = None
        if task in IMAGE_TASKS:
            rows = [s.row for s in chosen]
            if self.features is not None:
                feats = self.encoded(rows)
            else:
                pixels = self.pixels(rows)
        text_feats = text_mask = None
        if self.text_encoder is not None and task in TEXT_FIELD:
            text_feats, text_mask = self.encoded_texts([self.text_of(task, s) for s in chosen])
        return Batch(task, tensors, examples, pixels, tuple(chosen), feats, text_feats, text_mask)


def split_garments(shards: Sequence[str | os.PathLike], split: str, skip_flagged: bool):
    """Every garment of ``split`` (each source and each edit's result) as a Pattern."""
    for folder in shards:
        flagged = (flagged_ids(folder) or set()) if skip_flagged else set()
        for row in read_dataset(folder, split=split):
            if row.id in flagged:
                continue
            yield from_spec(row.specification)
            for edit in row.edits:
                yield from_spec(edit["edited_specification"])
