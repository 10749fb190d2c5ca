"""The stitch plan: which edges of a planned garment are sewn together.

The garment planner (:mod:`aipparel.model.planner`) says which panels a garment
has and how many edges each; this module says, for such a plan, which edge of
which panel is sewn to which. It is learned by counting, from the training split:

- **whole plans**: for every plan (the panels with their edge counts, in canonical
  order) seen in training, the stitches most of its garments have;
- **pairs of panels**: for a plan never seen whole, every two panels of it (a
  panel with itself included) take the stitches most training garments with both
  panels, at those edge counts, have between them. The pairs are taken in the
  order of how often their choice held in training; a stitch is left out where
  one of its edges is already sewn.

Why counting and not the decoder: a stitch is a pair of tags drawn from a random
permutation, so the small decoder's stitch tokens are mostly noise (3% of the
ground-truth stitches reproduced by the first shipped model), while the
GarmentCode programs sew the same plan the same way nearly always. Generation
(:func:`aipparel.model.generation.generate`) writes each edge's tag from this
plan; the outline of every edge, and hence whether the sewn lengths agree, stays
the decoder's.

A stitch is ``((i, e), (j, f))``: edge ``e`` of the ``i``-th planned panel and edge
``f`` of the ``j``-th, with ``(i, e) < (j, f)``.
"""

from __future__ import annotations

import os
import zipfile
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import numpy as np

from aipparel.tokenizer.commands import canonical_order

__all__ = ["STITCHES_NAME", "StitchTable", "pattern_topology", "plan_key"]

STITCHES_NAME = "stitches.npz"

Plan = Sequence[tuple[str, int]]
Stitch = tuple[tuple[int, int], tuple[int, int]]


def plan_key(plan: Plan) -> str:
    return "|".join(f"{name}:{int(n)}" for name, n in plan)


def _pair_key(a: tuple[str, int], b: tuple[str, int]) -> str:
    return f"{a[0]}:{int(a[1])}|{b[0]}:{int(b[1])}"


def pattern_topology(pattern) -> tuple[list[tuple[str, int]], list[Stitch]]:
    """A pattern's plan (canonical order) and its stitches as plan indices."""
    order = canonical_order(pattern.panels)
    index = {name: i for i, name in enumerate(order)}
    plan = [(name, len(pattern.panels[name].edges)) for name in order]
    out = []
    for st in pattern.stitches:
        a, b = (index[st.a.panel], st.a.edge), (index[st.b.panel], st.b.edge)
        out.append((a, b) if a <= b else (b, a))
    return plan, sorted(out)


class StitchTable:
    """Counted stitch plans (see the module notes); :meth:`stitches` answers a plan."""

    def __init__(self, exact: dict | None = None, pairs: dict | None = None, garments: int = 0):
        #: plan key -> [stitches as [i, e, j, f], garments with that plan, garments with it sewn so]
        self.exact: Mapping[str, list] = exact if exact is not None else {}
        #: pair key -> [stitches as [e, f], garments with both panels, garments with them sewn so]
        self.pairs: Mapping[str, list] = pairs if pairs is not None else {}
        self.garments = int(garments)
        self._by_names: dict[tuple[str, ...], list[str]] | None = None  # see _nearest

    # ------------------------------------------------------------------ counting
    @classmethod
    def count(cls, patterns: Iterable) -> StitchTable:
        """The table of ``patterns`` (the training split's garments)."""
        whole: dict[str, Counter] = {}
        pairs: dict[str, Counter] = {}
        n = 0
        for pattern in patterns:
            n += 1
            plan, stitches = pattern_topology(pattern)
            whole.setdefault(plan_key(plan), Counter())[tuple(stitches)] += 1
            between: dict[tuple[int, int], list] = {}
            for (i, e), (j, f) in stitches:
                between.setdefault((i, j), []).append((e, f))
            for i in range(len(plan)):
                for j in range(i, len(plan)):
                    key = _pair_key(plan[i], plan[j])
                    pairs.setdefault(key, Counter())[tuple(sorted(between.get((i, j), [])))] += 1
        exact = {}
        for key, c in whole.items():
            best, k = c.most_common(1)[0]
            exact[key] = [[[a[0], a[1], b[0], b[1]] for a, b in best], sum(c.values()), k]
        pair_table = {}
        for key, c in pairs.items():
            best, k = c.most_common(1)[0]
            if best:  # a pair mostly not sewn adds nothing to a plan
                pair_table[key] = [[list(s) for s in best], sum(c.values()), k]
        return cls(exact, pair_table, n)

    # ------------------------------------------------------------------ answering
    def stitches(self, plan: Plan) -> list[Stitch]:
        """The stitches for ``plan`` (canonical order, as the planner gives it)."""
        plan = [(str(name), int(n)) for name, n in plan]
        hit = self.exact.get(plan_key(plan))
        if hit is not None:
            return [((i, e), (j, f)) for i, e, j, f in hit[0]]
        used: set[tuple[int, int]] = set()
        out: list[Stitch] = []
        near = self._nearest(plan)
        if near is not None:  # a seen plan with the same panels: its stitches where counts agree
            other, rows = near
            for i, e, j, f in rows:
                if other[i][1] != plan[i][1] or other[j][1] != plan[j][1]:
                    continue
                a, b = (i, e), (j, f)
                if a not in used and b not in used:
                    used.update((a, b))
                    out.append((a, b))
        choices = []
        for i in range(len(plan)):
            for j in range(i, len(plan)):
                entry = self.pairs.get(_pair_key(plan[i], plan[j]))
                if entry is None:
                    continue
                stitches, total, held = entry
                choices.append((held / total, total, i, j, stitches))
        choices.sort(key=lambda c: (-c[0], -c[1], c[2], c[3]))
        for _share, _total, i, j, stitches in choices:
            for e, f in stitches:
                a, b = (i, int(e)), (j, int(f))
                if a == b or a in used or b in used:
                    continue
                if a[1] >= plan[i][1] or b[1] >= plan[j][1]:
                    continue
                used.update((a, b))
                out.append((a, b) if a <= b else (b, a))
        return sorted(out)

    def _nearest(self, plan: list[tuple[str, int]]):
        """The seen plan with the same panel names whose edge counts differ least
        (then the most common), as (its plan, its stitch rows); None if none."""
        if self._by_names is None:
            by_names: dict[tuple[str, ...], list[str]] = {}
            for key in self.exact:
                names = tuple(part.rsplit(":", 1)[0] for part in key.split("|"))
                by_names.setdefault(names, []).append(key)
            self._by_names = by_names
        keys = self._by_names.get(tuple(name for name, _ in plan))
        if not keys:
            return None
        best = None
        for key in keys:
            other = [(p.rsplit(":", 1)[0], int(p.rsplit(":", 1)[1])) for p in key.split("|")]
            off = sum(abs(a[1] - b[1]) for a, b in zip(plan, other, strict=True))
            rank = (off, -self.exact[key][1], key)
            if best is None or rank < best[0]:
                best = (rank, other, key)
        return best[1], self.exact[best[2]][0]

    def known(self, plan: Plan) -> bool:
        """Whether ``plan`` was seen whole in training."""
        return plan_key([(str(n), int(e)) for n, e in plan]) in self.exact

    # ------------------------------------------------------------------ save / load
    def save(self, folder: str | os.PathLike) -> Path:
        """Write ``stitches.npz``: per table its keys, the counts and the stitches
        packed in one integer array (it loads in milliseconds)."""
        path = Path(folder) / STITCHES_NAME
        tmp = path.with_name(STITCHES_NAME + ".tmp.npz")
        arrays = {"garments": np.array(self.garments, dtype=np.int64)}
        for name, table, width in (("exact", self.exact, 4), ("pairs", self.pairs, 2)):
            keys = list(table)
            rows = [np.asarray(table[k][0], dtype=np.int16).reshape(-1, width) for k in keys]
            arrays[f"{name}_keys"] = np.frombuffer("\n".join(keys).encode("utf-8"), dtype=np.uint8)
            arrays[f"{name}_counts"] = np.array(
                [[table[k][1], table[k][2]] for k in keys], dtype=np.int64
            ).reshape(-1, 2)
            arrays[f"{name}_offsets"] = np.cumsum([0] + [len(r) for r in rows]).astype(np.int64)
            arrays[f"{name}_data"] = (
                np.concatenate(rows) if rows else np.zeros((0, width), dtype=np.int16)
            )
        np.savez_compressed(tmp, **arrays)
        os.replace(tmp, path)
        return path

    @classmethod
    def load(cls, folder: str | os.PathLike) -> StitchTable | None:
        """The table saved in ``folder``, or None where there is none."""
        path = Path(folder) / STITCHES_NAME
        if not path.exists():
            return None
        try:
            with np.load(path) as z:
                raw = {k: z[k] for k in z.files}
            tables = [_Packed(raw, name) for name in ("exact", "pairs")]
            return cls(tables[0], tables[1], int(raw["garments"]))
        except (OSError, ValueError, KeyError, zipfile.BadZipFile) as err:
            raise ValueError(f"{path}: not a stitch table ({err})") from None


class _Packed(Mapping):
    """One table as saved: key -> [stitches, garments, garments sewn so], each
    entry unpacked when asked for."""

    def __init__(self, raw: dict, name: str):
        text = raw[f"{name}_keys"].tobytes().decode("utf-8")
        keys = text.split("\n") if text else []
        self._index = {k: i for i, k in enumerate(keys)}
        self._counts = raw[f"{name}_counts"]
        self._offsets = raw[f"{name}_offsets"]
        self._data = raw[f"{name}_data"]
        if len(self._counts) != len(keys) or len(self._offsets) != len(keys) + 1:
            raise ValueError(f"{name}: {len(keys)} keys but {len(self._counts)} counts")

    def __getitem__(self, key: str) -> list:
        i = self._index[key]
        rows = self._data[self._offsets[i] : self._offsets[i + 1]].tolist()
        return [rows, int(self._counts[i, 0]), int(self._counts[i, 1])]

    def __iter__(self):
        return iter(self._index)

    def __len__(self) -> int:
        return len(self._index)

    def __contains__(self, key) -> bool:
        return key in self._index
