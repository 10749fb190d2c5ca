"""Data: the GCD-MM text annotations built from GarmentCode designs.

``rules`` reads a design into a title and keywords, ``captions`` writes them up
as a seeded description and an occasion sentence, and ``rewrite`` optionally
passes a caption through an OpenAI-compatible chat endpoint (off by default).
"""

from aipparel.data.captions import Caption, caption, describe, occasion
from aipparel.data.rewrite import LLMConfig, Rewrite, rewrite
from aipparel.data.rules import Trait, band, traits

__all__ = [
    "Caption",
    "LLMConfig",
    "Rewrite",
    "Trait",
    "band",
    "caption",
    "describe",
    "occasion",
    "rewrite",
    "traits",
]
