"""Tokens per pattern under each scheme: the paper's sequence-length comparison."""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np

from aipparel.pattern.spec import Pattern
from aipparel.tokenizer.baselines import DressCodeTokenizer, NoRegressionTokenizer
from aipparel.tokenizer.commands import EncodeError, PatternTokenizer
from aipparel.tokenizer.text import build_text_tokenizer

SCHEMES = ("aipparel", "no_regression", "dresscode")


def summary(lengths: list[int], failed: int = 0) -> dict:
    if not lengths:
        return {
            "mean": None,
            "median": None,
            "p95": None,
            "max": None,
            "count": 0,
            "not_expressible": failed,
        }
    a = np.asarray(lengths, dtype=float)
    return {
        "mean": round(float(a.mean()), 2),
        "median": float(np.median(a)),
        "p95": float(np.percentile(a, 95)),
        "max": int(a.max()),
        "count": len(lengths),
        "not_expressible": failed,
    }


def token_lengths(
    patterns: Iterable[Pattern],
    text_tokenizer_factory: Callable = build_text_tokenizer,
    progress: Callable[[], None] | None = None,
) -> dict[str, dict]:
    """``{"aipparel": {...}, "no_regression": {...}, "dresscode": {...}}`` over ``patterns``.

    Each scheme gets its own text tokenizer from the factory (the baselines add
    tokens to theirs). A pattern a scheme cannot express (e.g. a panel name the
    DressCode slots do not know) is counted under ``not_expressible``.
    """
    schemes = {
        "aipparel": PatternTokenizer(text_tokenizer_factory()),
        "no_regression": NoRegressionTokenizer(text_tokenizer_factory()),
        "dresscode": DressCodeTokenizer(text_tokenizer_factory()),
    }
    lengths: dict[str, list[int]] = {k: [] for k in SCHEMES}
    failed = dict.fromkeys(SCHEMES, 0)
    for pattern in patterns:
        for key, scheme in schemes.items():
            try:
                lengths[key].append(len(scheme.encode(pattern)))
            except EncodeError:
                failed[key] += 1
        if progress:
            progress()
    out = {k: summary(lengths[k], failed[k]) for k in SCHEMES}
    out["dresscode"]["layout"] = {
        "max_panels": schemes["dresscode"].max_panels,
        "max_edges": schemes["dresscode"].max_edges,
        "tokens_per_edge": 10,
    }
    return out
