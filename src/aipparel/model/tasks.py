"""The five tasks as samples of a built dataset: which rows serve which task, and
what each sample gives the prompt and expects back.

Shared by training (:mod:`aipparel.train.data`) and evaluation
(:mod:`aipparel.evaluate.harness`), so that both read a dataset row the same way.

| task | needs in the row | the prompt gives | the answer |
|---|---|---|---|
| ``image`` | a front picture | the picture | the pattern |
| ``description`` | a description | the description (the prompt's ``text`` task) | the pattern |
| ``occasion`` | an occasion | the occasion | the pattern |
| ``image_text`` | a picture and a description | both | the pattern |
| ``edit`` | an edit pair with a built edited pattern | the pattern and the forward instruction | the edited pattern |

Each edit pair of a row is a sample of its own (``Sample(row, edit=k)``).
"""

from __future__ import annotations

import hashlib
import io
import os
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from aipparel.model.prompts import TEXT_FIELD as _PROMPT_TEXT_FIELD

TASKS = ("image", "description", "occasion", "image_text", "edit")
IMAGE_TASKS = ("image", "image_text")
PROMPT_TASK = {t: ("text" if t == "description" else t) for t in TASKS}  # ours -> the prompt's
#: the text a sentence encoder reads, per task
TEXT_FIELD = {
    t: _PROMPT_TEXT_FIELD[PROMPT_TASK[t]] for t in TASKS if PROMPT_TASK[t] in _PROMPT_TEXT_FIELD
}


@dataclass(frozen=True, order=True)
class Sample:
    row: int
    edit: int = -1  # which edit pair of the row (edit task)


def task_pools(rows: Sequence) -> dict[str, list[Sample]]:
    """The samples of every task among ``rows`` (``GarmentSample`` values), in row order."""
    pools: dict[str, list[Sample]] = {t: [] for t in TASKS}
    for i, r in enumerate(rows):
        picture = bool(r.front_png)
        if picture:
            pools["image"].append(Sample(i))
        if r.description:
            pools["description"].append(Sample(i))
            if picture:
                pools["image_text"].append(Sample(i))
        if r.occasion:
            pools["occasion"].append(Sample(i))
        for k, e in enumerate(r.edits):
            if e.get("edited_specification") is not None and e.get("forward"):
                pools["edit"].append(Sample(i, k))
    return pools


def text_of(row, task: str, s: Sample) -> str | None:
    """The sample's text (the description, occasion or instruction); None for ``image``."""
    field = TEXT_FIELD.get(task)
    if field == "description":
        return row.description
    if field == "occasion":
        return row.occasion
    if field == "instruction":
        return row.edits[s.edit]["forward"]
    return None


def sample_id(row, task: str, s: Sample) -> str:
    """A file-name-safe id: the garment id, and the pair index for an edit."""
    return f"{row.id}-e{s.edit}" if task == "edit" else str(row.id)


def prompt_fields(row, task: str, s: Sample, source) -> dict:
    """``build_prompt`` / ``build_example`` keyword arguments of a sample (``source``:
    the row's pattern, needed by an edit)."""
    kw: dict = {}
    if task in ("description", "image_text"):
        kw["description"] = row.description
    if task == "occasion":
        kw["occasion"] = row.occasion
    if task == "edit":
        kw["instruction"] = row.edits[s.edit]["forward"]
        kw["source"] = source
    return kw


def pixels(pngs: Sequence[bytes], size: int):
    """Pictures (PNG bytes) as a (B, 3, size, size) float tensor in [-1, 1]."""
    import torch
    from PIL import Image

    out = np.empty((len(pngs), 3, size, size), dtype=np.float32)
    for i, png in enumerate(pngs):
        img = Image.open(io.BytesIO(png)).convert("RGB")
        if img.size != (size, size):
            img = img.resize((size, size), Image.Resampling.BILINEAR)
        out[i] = (np.asarray(img, dtype=np.float32) / 127.5 - 1.0).transpose(2, 0, 1)
    return torch.from_numpy(out)


class FeatureCache:
    """A frozen encoder's output per input, kept in ``folder`` as
    ``<sha256 of prefix + input>.npy`` (written under a temporary name and
    renamed, so a killed run leaves no half file). ``folder`` None: nothing kept."""

    def __init__(self, folder, prefix: bytes, store_dtype=np.float32):
        from pathlib import Path

        self.folder = None if folder is None else Path(folder)
        self.prefix = prefix
        self.store_dtype = store_dtype

    def key(self, data: bytes) -> str:
        return hashlib.sha256(self.prefix + data).hexdigest()[:32]

    def get(self, inputs: Sequence[bytes], compute) -> list[np.ndarray]:
        """The features of ``inputs``: read where kept, else ``compute(missing
        indices)`` (a list of arrays) and kept. Returned as stored (a float16
        store gives float16 values, fresh or not)."""
        keys = [self.key(d) for d in inputs]
        found: dict[int, np.ndarray] = {}
        if self.folder is not None:
            for i, k in enumerate(keys):
                path = self.folder / f"{k}.npy"
                if path.exists():
                    found[i] = np.load(path)
        missing = [i for i in range(len(inputs)) if i not in found]
        if missing and self.folder is not None:
            self.folder.mkdir(parents=True, exist_ok=True)
        for start in range(0, len(missing), 256):  # kept as they come: a stop loses little
            part = missing[start : start + 256]
            for i, a in zip(part, compute(part), strict=True):
                a = np.asarray(a).astype(self.store_dtype)
                found[i] = a
                if self.folder is not None:
                    tmp = self.folder / f".{keys[i]}.{os.getpid()}.npy"
                    np.save(tmp, a)
                    os.replace(tmp, self.folder / f"{keys[i]}.npy")
        return [found[i] for i in range(len(inputs))]


def image_cache(folder, encoder: str, size: int) -> FeatureCache:
    """Where an image encoder's features of pictures at ``size`` px are kept."""
    return FeatureCache(folder, encoder.encode() + b"\0" + str(size).encode() + b"\0")


def text_cache(folder, encoder) -> FeatureCache:
    """Where a sentence encoder's token states are kept (float16)."""
    tag = f"{type(encoder).__name__}-{encoder.max_tokens}".encode()
    return FeatureCache(folder, tag + b"\0", np.float16)
