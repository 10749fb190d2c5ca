"""Random garments: sample designs, build them, keep the ones that build.

This is GarmentCode's data-generation loop (``pattern_sampler``): draw a design
from the design space, build it on the body, and when the builder refuses it
(a named :class:`~aipparel.garments.builder.GarmentError`), count the reason and
draw again, until ``n`` garments are accepted. Everything is drawn from one
numpy generator seeded by ``seed``, so a seed always gives the same garments,
ids included: an id is ``rand_`` and 10 characters from ``A-Z0-9``, drawn
from the same generator after each accepted design.

Outputs (:func:`write_folders`, :func:`write_jsonl`):

- ``folders``: GarmentCodeData's layout, ``<out>/<id>/<id>_specification.json``
  and ``<out>/<id>/<id>_design_params.yaml`` (the design in GarmentCode's full
  form under a ``design:`` key). Each garment's folder is written under a
  temporary name and renamed when complete.
- ``jsonl``: one file of ``{"id", "design", "specification"}`` lines (the layout
  of the reference data), written to a temporary file and renamed at the end.
"""

from __future__ import annotations

import json
import os
import re
from collections import Counter
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from aipparel.garments.builder import GarmentError, build, build_values
from aipparel.garments.design import DesignSpace
from aipparel.garments.sampling import sample
from aipparel.pattern.spec import Pattern, to_spec

ID_ALPHABET = "ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789"


@dataclass(frozen=True)
class Garment:
    """One accepted garment: its id, design (values form) and pattern."""

    id: str
    design: dict
    pattern: Pattern


@dataclass
class Tally:
    """What a generation run did: accepted garments and refusals by reason."""

    accepted: int = 0
    attempts: int = 0
    reasons: Counter = field(default_factory=Counter)

    def rejection_rates(self) -> dict[str, float]:
        """Share of all attempts refused for each reason (most common first)."""
        return (
            {r: c / self.attempts for r, c in self.reasons.most_common()} if self.attempts else {}
        )


def reason_kind(reason: str) -> str:
    """A reason without its numbers, panel names and parentheses, to count like
    reasons together: ``rejected: total length 190.2 cm reaches below the floor
    (145.7 cm)`` -> ``rejected: total length reaches below the floor``."""
    head, _, rest = reason.partition(": ")
    rest = re.sub(r"\([^)]*\)", " ", rest)
    words = [w for w in rest.split() if not re.search(r"[0-9_]", w) and w != "cm"]
    return f"{head}: {' '.join(words[:10])}".strip()


def new_id(rng: np.random.Generator) -> str:
    return "rand_" + "".join(ID_ALPHABET[k] for k in rng.integers(0, len(ID_ALPHABET), 10))


def generate(
    n: int,
    seed: int,
    space: DesignSpace | None = None,
    body: Mapping | None = None,
    tally: Tally | None = None,
    max_attempts: int | None = None,
) -> Iterator[Garment]:
    """Yield ``n`` garments that build, drawing designs from ``space`` with
    ``seed``; refused designs are counted in ``tally`` by :func:`reason_kind`.

    Stops with a GarmentError after ``max_attempts`` draws (default 50 n + 100)."""
    if n < 0:
        raise ValueError(f"--num must be at least 0, got {n}")
    space = space or DesignSpace.default()
    rng = np.random.default_rng(seed)
    tally = tally if tally is not None else Tally()
    limit = max_attempts if max_attempts is not None else 50 * n + 100
    # designs drawn from the builder's own space are complete values already
    make = build_values if space is DesignSpace.default() else build
    while tally.accepted < n:
        if tally.attempts >= limit:
            raise GarmentError(
                f"rejected: only {tally.accepted} of {n} garments built in {limit} attempts"
            )
        tally.attempts += 1
        design = sample(space, rng)
        try:
            pattern = make(design, body)
        except GarmentError as err:
            tally.reasons[reason_kind(err.reason)] += 1
            continue
        tally.accepted += 1
        yield Garment(new_id(rng), design, pattern)


def design_yaml(space: DesignSpace, design: Mapping) -> str:
    """GarmentCode's ``design_params.yaml`` text for a design."""
    return yaml.safe_dump({"design": space.to_full(design)}, sort_keys=False)


def write_folders(
    garments: Iterator[Garment],
    out: Path,
    space: DesignSpace | None = None,
    progress: Callable[[], None] | None = None,
) -> int:
    """GarmentCodeData's layout under ``out``; returns the number written."""
    space = space or DesignSpace.default()
    out.mkdir(parents=True, exist_ok=True)
    count = 0
    for g in garments:
        final = out / g.id
        tmp = out / f".{g.id}.partial"
        tmp.mkdir(exist_ok=True)
        (tmp / f"{g.id}_specification.json").write_text(
            g.pattern.to_json() + "\n", encoding="utf-8"
        )
        (tmp / f"{g.id}_design_params.yaml").write_text(
            design_yaml(space, g.design), encoding="utf-8"
        )
        if final.exists():
            for child in final.iterdir():
                child.unlink()
            final.rmdir()
        os.replace(tmp, final)
        count += 1
        if progress:
            progress()
    return count


def write_jsonl(
    garments: Iterator[Garment],
    out: Path,
    space: DesignSpace | None = None,
    progress: Callable[[], None] | None = None,
) -> int:
    """One JSON Lines file ``{"id", "design", "specification"}``; returns the count."""
    space = space or DesignSpace.default()
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.partial")
    count = 0
    with open(tmp, "w", encoding="utf-8") as fh:
        for g in garments:
            record = {
                "id": g.id,
                "design": space.to_full(g.design),
                "specification": to_spec(g.pattern),
            }
            fh.write(json.dumps(record))
            fh.write("\n")
            count += 1
            if progress:
                progress()
    os.replace(tmp, out)
    return count


__all__ = [
    "Garment",
    "Tally",
    "design_yaml",
    "generate",
    "new_id",
    "reason_kind",
    "write_folders",
    "write_jsonl",
]
