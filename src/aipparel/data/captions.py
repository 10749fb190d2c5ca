"""Captions of a garment as worn, the way GCD-MM builds its text, in the words
people use.

1. ``aipparel.data.rules`` reads the design and the pattern's measured geometry
   (:mod:`aipparel.data.measure`) and returns a title and keywords (each keyword
   a ``Trait`` with synonymous phrases). Lengths and components come from the
   pattern, so they hold for the garment as sewn.
2. **Description**: :mod:`aipparel.data.phrasing` writes the traits in one of
   several styles (complete, catalogue listing, partial, request, construction)
   with everyday names and synonyms, drawn from a seeded generator.
3. **Occasion**: :mod:`aipparel.data.occasions` names an event the garment suits,
   as a user's question or a stylist's answer, for reasons the traits give.

:attr:`Caption.attributes` keeps what the text was made from (measurements,
keywords, the description's style and mentioned keywords, the occasion's event
and tag), so that faithfulness can be checked (``aipparel data check``).
"""

from __future__ import annotations

import random
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from aipparel.data import occasions, phrasing
from aipparel.data.measure import Measures, measure
from aipparel.data.rules import (
    MEASURED_SLEEVE_LENGTHS,
    PANTS_LENGTHS,
    SHIRT_LENGTHS,
    SKIRT_LENGTHS,
    SLEEVE_LENGTHS,
    Trait,
    band,
    traits,
    with_article,
)
from aipparel.garments import DesignError, DesignSpace, GarmentError, build
from aipparel.pattern import Pattern

__all__ = [
    "MEASURED_SLEEVE_LENGTHS",
    "PANTS_LENGTHS",
    "SHIRT_LENGTHS",
    "SKIRT_LENGTHS",
    "SLEEVE_LENGTHS",
    "Caption",
    "Trait",
    "attributes_of",
    "band",
    "caption",
    "traits",
    "with_article",
]


@dataclass(frozen=True)
class Caption:
    """The text of one garment: a title, keywords, a description, an occasion, and
    the structured attributes they were made from."""

    title: str
    keywords: tuple[str, ...]
    description: str
    occasion: str
    attributes: Mapping = field(default_factory=dict)


def _rng(rng_or_seed: int | random.Random | np.random.Generator) -> random.Random:
    if isinstance(rng_or_seed, random.Random):
        return rng_or_seed
    if isinstance(rng_or_seed, np.random.Generator):
        return random.Random(int(rng_or_seed.integers(0, 2**63 - 1)))
    return random.Random(int(rng_or_seed))


def _r(x: float | None) -> float | None:
    return None if x is None else round(float(x), 3)


def attributes_of(m: Measures) -> dict:
    """The measured facts of a garment as plain JSON values."""
    return {
        "parts": sorted(m.parts),
        "top_hem_cm": _r(m.top_hem_y),
        "top_length": _r(m.top_length),
        "bottom": m.bottom,
        "bottom_hem_cm": _r(m.bottom_hem_y),
        "bottom_length": _r(m.bottom_length),
        "sleeves": {
            side: None
            if s is None
            else {
                "length_cm": _r(s.length_cm),
                "fraction": _r(s.fraction),
                "cuff_cm": _r(s.cuff_cm),
            }
            for side, s in sorted(m.sleeves.items())
        },
        "shoulders": dict(sorted(m.shoulders.items())),
        "asymmetric": bool(m.asymmetric),
        "chest_ease": _r(m.torso_width_ratio),
        "skirt_panels": m.n_skirt_panels,
        "godets": m.n_godets,
        "tiers": m.n_tiers,
    }


def caption(
    design: dict,
    rng_or_seed: int | random.Random | np.random.Generator = 0,
    space: DesignSpace | None = None,
    *,
    pattern: Pattern | None = None,
    body: Mapping | None = None,
    style: str | None = None,
    measures: Measures | None = None,
) -> Caption:
    """The caption of a design (values, flat or full form) as its ``pattern`` is
    worn (the pattern the design builds to on ``body`` when not given).

    The title and keywords depend on the design and pattern only; the description
    and the occasion also on ``rng_or_seed`` (an int seed, a ``random.Random`` or
    a numpy ``Generator``, the last two advanced in place). The same seed gives
    the same text. ``style`` forces a description style (``phrasing.STYLES``).
    ``measures``: the pattern's :func:`~aipparel.data.measure.measure`, where the
    caller has it already.
    """
    rng = _rng(rng_or_seed)
    if pattern is None:
        try:
            pattern = build((space or DesignSpace.default()).to_values(design), body)
        except GarmentError as err:
            raise DesignError("meta", f"cannot build the design to caption it: {err}") from None
    m = measures if measures is not None else measure(pattern, body)
    title, items, facts = traits(design, space, m)
    seams = phrasing.construction(m.roles, pattern.stitches, rng)
    phrased = phrasing.describe(
        title, items, facts, rng, seams=seams, style=style, n_panels=len(pattern.panels)
    )
    name = rng.choice(phrasing.names(facts, items))
    occ_text, occ = occasions.occasion(name, facts, {t.keyword for t in items}, rng)
    attrs = {
        "measured": attributes_of(m),
        "title": title,
        "keywords": [t.keyword for t in items],
        "description": {
            "style": phrased.style,
            "spelling": phrased.spelling,
            "mentioned": list(phrased.mentioned),
        },
        "occasion": occ,
    }
    return Caption(
        title=title,
        keywords=tuple(t.keyword for t in items),
        description=phrased.text,
        occasion=occ_text,
        attributes=attrs,
    )
