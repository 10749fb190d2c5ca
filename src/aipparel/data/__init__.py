"""Data: the GCD-MM text annotations built from GarmentCode designs.

``rules`` reads a design into a title and keywords, ``captions`` writes them up
as a seeded description and an occasion sentence, and ``rewrite`` optionally
passes a caption through an OpenAI-compatible chat endpoint (off by default).
"""

from aipparel.data.captions import Caption, caption, describe, occasion
from aipparel.data.dataset import (
    SCHEMA,
    DatasetError,
    GarmentSample,
    build_dataset,
    read_dataset,
    split_of,
    write_samples,
)
from aipparel.data.edits import EditError, EditPair, Modification, make_edit, rule_counts
from aipparel.data.gcd import iter_gcd
from aipparel.data.images import garment_images
from aipparel.data.rewrite import LLMConfig, Rewrite, rewrite
from aipparel.data.rules import Trait, band, traits

__all__ = [
    "SCHEMA",
    "DatasetError",
    "GarmentSample",
    "build_dataset",
    "garment_images",
    "iter_gcd",
    "read_dataset",
    "split_of",
    "write_samples",
    "Caption",
    "EditError",
    "EditPair",
    "Modification",
    "make_edit",
    "rule_counts",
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
