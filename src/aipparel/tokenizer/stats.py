"""Normalisation statistics of the continuous values, and the positional-embedding
quantisation.

Every value is normalised per axis, ``z = (x - shift) / scale``:

- edge points (end point, Bezier controls, arc apex; panel-local cm relative to
  vertex 0) with the ``vertex`` statistics (x, y);
- the universal translation (cm) with the ``translation`` statistics (x, y, z);
- the rotation quaternion (x, y, z, w) with the ``rotation`` statistics (by
  default shift 0, scale 1: quaternions already lie in [-1, 1]).

:data:`GCD_STATS` are the values the original AIpparel tokenizer used on
GarmentCodeData; :func:`compute_stats` derives them from any set of patterns.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from aipparel.pattern.spec import Pattern


@dataclass(frozen=True)
class NormStats:
    vertex_shift: tuple[float, float]
    vertex_scale: tuple[float, float]
    translation_shift: tuple[float, float, float]
    translation_scale: tuple[float, float, float]
    rotation_shift: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    rotation_scale: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)

    # --- vectors in the 8-channel edge layout and the 7-channel MOVE layout
    def edge_shift(self) -> np.ndarray:
        return np.tile(np.asarray(self.vertex_shift, dtype=float), 4)

    def edge_scale(self) -> np.ndarray:
        return np.tile(np.asarray(self.vertex_scale, dtype=float), 4)

    def move_shift(self) -> np.ndarray:
        return np.concatenate([self.translation_shift, self.rotation_shift, [0.0]])

    def move_scale(self) -> np.ndarray:
        return np.concatenate([self.translation_scale, self.rotation_scale, [1.0]])

    def to_dict(self) -> dict:
        return {k: list(v) for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, d: dict) -> NormStats:
        fields = {k: tuple(float(x) for x in d[k]) for k in cls.__dataclass_fields__ if k in d}
        stats = cls(**fields)
        for k, v in asdict(stats).items():
            if not all(np.isfinite(v)) or (k.endswith("scale") and min(v) <= 0):
                raise ValueError(f"normalisation statistics: {k} = {list(v)} is not usable")
        return stats

    def save(self, path: str | os.PathLike) -> Path:
        path = Path(path)
        path.write_text(json.dumps(self.to_dict(), indent=2) + "\n")
        return path

    @classmethod
    def load(cls, path: str | os.PathLike) -> NormStats:
        return cls.from_dict(json.loads(Path(path).read_text()))


#: the original AIpparel tokenizer's statistics on GarmentCodeData (cm)
GCD_STATS = NormStats(
    vertex_shift=(8.44428116, 16.84081321),
    vertex_scale=(24.4920733, 26.60402835),
    translation_shift=(-0.0125378371, 113.507532, 2.63046369),
    translation_scale=(26.06867645, 32.42920198, 22.29905009),
)


def compute_stats(patterns: Iterable[Pattern]) -> NormStats:
    """Mean and standard deviation of panel vertices (relative to vertex 0) and of
    universal translations over ``patterns``; quaternions keep shift 0, scale 1."""
    from aipparel.pattern.placement import panel_universal_translation

    verts, trans = [], []
    for pattern in patterns:
        for panel in pattern:
            v = np.asarray(panel.vertices, dtype=float)
            if len(v):
                verts.append(v - v[0])
            trans.append(panel_universal_translation(panel))
    if not verts:
        raise ValueError("no panels to compute statistics from")
    v = np.vstack(verts)
    t = np.vstack(trans)
    vs = np.where(v.std(axis=0) > 1e-9, v.std(axis=0), 1.0)
    ts = np.where(t.std(axis=0) > 1e-9, t.std(axis=0), 1.0)
    return NormStats(
        tuple(float(x) for x in v.mean(axis=0)),
        tuple(float(x) for x in vs),
        tuple(float(x) for x in t.mean(axis=0)),
        tuple(float(x) for x in ts),
    )


# --------------------------------------------------------------------------- quantisation

QUANT_LEVELS = 256
EDGE_RANGE = (-4.0, 4.0)  # normalised edge coordinates
QUAT_RANGE = (-1.0, 1.0)  # quaternion components


def quantize(z, lo: float, hi: float, levels: int = QUANT_LEVELS) -> tuple[np.ndarray, np.ndarray]:
    """(bin index, bin centre) of values ``z`` clipped to [lo, hi], ``levels`` bins."""
    z = np.nan_to_num(np.asarray(z, dtype=float), nan=0.0, posinf=hi, neginf=lo)
    width = (hi - lo) / levels
    idx = np.clip(np.floor((np.clip(z, lo, hi) - lo) / width), 0, levels - 1).astype(np.int64)
    return idx, lo + (idx + 0.5) * width


def dequantize(idx, lo: float, hi: float, levels: int = QUANT_LEVELS) -> np.ndarray:
    idx = np.clip(np.asarray(idx, dtype=np.int64), 0, levels - 1)
    return lo + (idx + 0.5) * (hi - lo) / levels
