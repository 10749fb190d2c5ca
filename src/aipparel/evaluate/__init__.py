"""Evaluation: the paper's reconstruction metrics, panel matching, data-set reports."""

from aipparel.evaluate.matching import POLICIES, match_panels
from aipparel.evaluate.metrics import (
    ALIASES,
    SampleMetrics,
    compare,
    evaluate_patterns,
    failure,
    report,
    summarize,
)

__all__ = [
    "ALIASES",
    "POLICIES",
    "SampleMetrics",
    "compare",
    "evaluate_patterns",
    "failure",
    "match_panels",
    "report",
    "summarize",
]
