"""Data: the GCD-MM annotations and dataset built from GarmentCode designs.

``measure`` reads the garment as worn from its pattern, ``rules`` reads a
design and those measures into a title and keywords, ``captions`` writes them
up (``phrasing``: descriptions in many styles; ``occasions``: events and
reasons), ``check`` re-reads every claim against the geometry, ``rewrite`` passes
a caption through an OpenAI-compatible chat endpoint (off by default),
``edits`` makes edit pairs with forward and reverse instructions, ``images``
draws the front and back pictures, ``dataset`` builds and reads the Parquet
shards, and ``gcd`` reads the real GarmentCodeData with its GCD-MM annotations.

The dataset, image and loader names are imported on first use, so that reading
captions does not load pyarrow.
"""

from importlib import import_module

from aipparel.data.captions import Caption, caption
from aipparel.data.edits import EditError, EditPair, Modification, make_edit, rule_counts
from aipparel.data.rewrite import LLMConfig, Rewrite, rewrite
from aipparel.data.rules import Trait, band, traits

_LAZY = {
    "SCHEMA": "dataset",
    "DatasetError": "dataset",
    "GarmentSample": "dataset",
    "build_dataset": "dataset",
    "read_dataset": "dataset",
    "split_of": "dataset",
    "write_samples": "dataset",
    "iter_gcd": "gcd",
    "garment_images": "images",
}


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(import_module(f"aipparel.data.{_LAZY[name]}"), name)
    raise AttributeError(f"module 'aipparel.data' has no attribute {name!r}")


__all__ = [
    *_LAZY,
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
    "rewrite",
    "traits",
]
