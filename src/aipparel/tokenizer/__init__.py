"""Pattern tokenizers: the AIpparel drawing-command scheme, its grammar, and the
paper's ablation baselines."""

from aipparel.tokenizer.commands import (
    PANEL_CLASSES,
    EncodedPattern,
    EncodeError,
    PatternTokenizer,
    canonical_order,
)
from aipparel.tokenizer.decode import Decoded, Problem
from aipparel.tokenizer.stats import GCD_STATS, NormStats, compute_stats, dequantize, quantize
from aipparel.tokenizer.text import build_text_tokenizer, load_text_tokenizer
from aipparel.tokenizer.vocab import ALL_TOKENS

__all__ = [
    "ALL_TOKENS",
    "GCD_STATS",
    "PANEL_CLASSES",
    "Decoded",
    "EncodeError",
    "EncodedPattern",
    "NormStats",
    "PatternTokenizer",
    "Problem",
    "build_text_tokenizer",
    "canonical_order",
    "compute_stats",
    "dequantize",
    "load_text_tokenizer",
    "quantize",
]
