"""Captions from GarmentCode design parameters, the way GCD-MM builds its text.

1. ``aipparel.data.rules`` reads the design and returns a title and keywords
   (each keyword a ``Trait`` with synonymous phrases).
2. **Description**: the traits turned into sentences offline, with templates,
   sentence orders and synonyms drawn from a seeded generator. Every keyword
   shows up in the text through one of its phrases, and no phrase belongs to two
   keywords, so designs with different keyword sets never share a description.
3. **Occasion**: one sentence naming an event the garment suits, chosen by rules
   on the same traits (long and full -> an evening event, short and bare ->
   summer, hood -> a cold day, trousers -> office or travel ...).

The thresholds live in ``aipparel.data.rules`` and are re-exported here.
"""

from __future__ import annotations

import random
from dataclasses import dataclass

import numpy as np

from aipparel.data.rules import (
    PANTS_LENGTHS,
    SHIRT_LENGTHS,
    SKIRT_LENGTHS,
    SLEEVE_LENGTHS,
    Trait,
    band,
    traits,
    with_article,
)
from aipparel.garments import DesignSpace

__all__ = [
    "PANTS_LENGTHS",
    "SHIRT_LENGTHS",
    "SKIRT_LENGTHS",
    "SLEEVE_LENGTHS",
    "Caption",
    "Trait",
    "band",
    "caption",
    "describe",
    "occasion",
    "traits",
]


@dataclass(frozen=True)
class Caption:
    """The text of one garment: a title, keywords, a description, an occasion."""

    title: str
    keywords: tuple[str, ...]
    description: str
    occasion: str


def _rng(rng_or_seed: int | random.Random | np.random.Generator) -> random.Random:
    if isinstance(rng_or_seed, random.Random):
        return rng_or_seed
    if isinstance(rng_or_seed, np.random.Generator):
        return random.Random(int(rng_or_seed.integers(0, 2**63 - 1)))
    return random.Random(int(rng_or_seed))


# --- description -------------------------------------------------------------

_OPENINGS = (
    "This is {a_title}.",
    "The garment is {a_title}.",
    "A design for {a_title}.",
    "Pictured here: {a_title}.",
    "This pattern makes {a_title}.",
    "{A_title}, described part by part.",
)
_PART_NOUNS = {
    "top": ("upper part", "upper body", "top half"),
    "neck": ("neckline area", "neck", "collar area"),
    "sleeve": ("sleeve area", "shoulder line", "armhole area"),
    "waist": ("waist", "waistline"),
    "bottom": ("lower part", "bottom half", "lower section"),
}
# {head}: the part's head phrase with an article; {list}: the other phrases;
# {noun}: a name of the part.
_WITH_HEAD = (
    "The {noun} consists of {head} with {list}.",
    "As its {noun} it has {head}, with {list}.",
    "For the {noun} it uses {head}, showing {list}.",
    "It uses {head} for the {noun}; note {list}.",
)
_HEAD_ONLY = (
    "The {noun} consists of {head}.",
    "As its {noun} it has {head}.",
    "For the {noun} it uses {head}.",
)
_LIST_ONLY = (
    "The {noun} has {list}.",
    "At the {noun} it shows {list}.",
    "Details at the {noun}: {list}.",
    "It is finished with {list} at the {noun}.",
    "{List} define the {noun}.",
)


def _join(items: list[str]) -> str:
    if len(items) == 1:
        return items[0]
    return ", ".join(items[:-1]) + " and " + items[-1]


def _cap(text: str) -> str:
    return text[:1].upper() + text[1:]


_PLURALS = frozenset(
    "sleeves armholes cuffs bands caps heads shoulders lapels legs seams inserts godets gores"
    " panels tiers levels gathers shorts trousers pants halves sides cuts wedges ends openings"
    " cuts".split()
)


def _is_plural(phrase: str) -> bool:
    if phrase[:1].isdigit() or phrase.startswith("no "):
        return True
    core = phrase
    for cut in (", ", " with ", " on ", " at ", " narrowing", " tapering", " rising"):
        core = core.split(cut)[0]
    return core.split()[-1] in _PLURALS


def _phrase(trait: Trait, rng: random.Random) -> str:
    """One of the trait's phrases, with an article where it is singular."""
    p = rng.choice(trait.phrases)
    return p if _is_plural(p) else with_article(p)


def _part_sentence(part: str, items: list[Trait], rng: random.Random) -> str:
    head = next((t for t in items if t.head), None)
    rest = [_phrase(t, rng) for t in items if not t.head]
    rng.shuffle(rest)
    noun = rng.choice(_PART_NOUNS[part])
    fields = {"noun": noun, "list": _join(rest) if rest else ""}
    if head is not None:
        h = _phrase(head, rng)
        fields.update(head=h, Head=_cap(h))
        template = rng.choice(_WITH_HEAD if rest else _HEAD_ONLY)
    else:
        fields["List"] = _cap(fields["list"])
        # "{List} define ..." needs a plural subject.
        template = rng.choice(_LIST_ONLY if len(rest) > 1 else _LIST_ONLY[:-1])
    return template.format(**fields)


def describe(title: str, items: list[Trait], rng: random.Random) -> str:
    """Sentences from the traits: an opening, then one sentence per part in a
    drawn order (top to bottom half of the time)."""
    plural = _is_plural(title)
    a_title = title if plural else with_article(title)
    # The first two openings ("This is", "The garment is") need a singular title.
    opening = rng.choice(_OPENINGS[2:] if plural else _OPENINGS).format(
        a_title=a_title, A_title=_cap(a_title)
    )
    parts = [p for p in _PART_NOUNS if any(t.part == p for t in items)]
    if rng.random() < 0.5:
        rng.shuffle(parts)
    body = [_part_sentence(p, [t for t in items if t.part == p], rng) for p in parts]
    return " ".join([opening, *body])


# --- occasion ----------------------------------------------------------------

# (rule name, occasions, reason); the first rule that holds gives the occasion.
_OCCASIONS: dict[str, tuple[tuple[str, ...], str]] = {
    "long_full": (
        ("a formal evening gala", "a black-tie dinner", "an evening wedding reception"),
        "the long, full skirt moves gracefully and reads as formal",
    ),
    "hood": (
        ("a casual outing on a cold day", "a windy walk in the park", "a chilly autumn outing"),
        "the hood keeps the head warm",
    ),
    "turtle": (
        ("a winter afternoon in a café", "an autumn museum visit"),
        "the turtleneck covers the neck against the cold",
    ),
    "strapless": (
        ("a cocktail party", "a summer evening party", "a rooftop celebration"),
        "the strapless top leaves the shoulders bare for a dressy look",
    ),
    "short_bare": (
        ("a summer beach day", "a music festival in the heat", "a seaside holiday"),
        "its short length and bare arms keep it cool",
    ),
    "mini": (
        ("a night out dancing", "a birthday party", "a casual date"),
        "the short hemline is playful and easy to move in",
    ),
    "long": (
        ("an elegant dinner", "a classical concert", "an evening at the theatre"),
        "the long length looks refined",
    ),
    "lapel": (
        ("a business meeting", "a job interview", "a smart office day"),
        "the lapel collar gives it a tailored look",
    ),
    "pencil": (
        ("a day at the office", "a business lunch", "a client presentation"),
        "the slim pencil shape looks polished and professional",
    ),
    "trousers": (
        ("a day at the office", "a long flight", "a business trip"),
        "full-length trousers are practical and comfortable for hours",
    ),
    "shorts": (
        ("a summer hike", "a weekend market trip in warm weather", "a picnic in the park"),
        "shorts keep the legs free and cool",
    ),
    "swing": (
        ("a semi-formal garden party", "a daytime wedding", "a dance class"),
        "the skirt swings nicely with every step",
    ),
    "dress": (
        ("a brunch with friends", "a daytime family celebration", "a summer garden lunch"),
        "a one-piece dress is easy and put-together",
    ),
    "long_sleeves": (
        (
            "a weekend walk on a cool spring day",
            "an autumn stroll through the city",
            "a day of sightseeing in mild weather",
        ),
        "the longer sleeves add warmth",
    ),
    "crop": (
        ("a summer festival", "a day at an amusement park", "a warm evening out with friends"),
        "the cropped length is light and casual",
    ),
    "default": (
        ("a relaxed weekend", "a casual day in town", "a coffee with friends"),
        "it is simple and comfortable",
    ),
}


def _occasion_rule(facts: dict) -> str:
    kw = facts["keywords"]
    length = facts.get("bottom_length")
    full = bool(kw & {"full flare", "very full flare", "flared", "A-line", "wide godets"}) or (
        facts["bottom"] in ("GodetSkirt", "SkirtLevels")
    )
    bare = facts["upper"] and (facts["strapless"] or facts["sleeves"] in (None, "cap"))
    rules = (
        ("long_full", length in ("maxi", "floor-length") and full),
        ("hood", "hood" in kw),
        ("turtle", "turtleneck" in kw),
        ("strapless", facts["strapless"]),
        ("short_bare", bare and length in ("micro-mini", "mini", "shorts")),
        ("mini", length in ("micro-mini", "mini")),
        ("long", length in ("maxi", "floor-length")),
        ("lapel", bool(kw & {"lapel collar", "standing lapel collar"})),
        ("pencil", facts["bottom"] == "PencilSkirt"),
        ("trousers", length == "trousers"),
        ("shorts", length == "shorts"),
        ("swing", full and facts["bottom"] not in (None, "Pants")),
        ("dress", bool(facts["upper"] and facts["bottom"] and facts["bottom"] != "Pants")),
        ("long_sleeves", facts["sleeves"] in ("long", "three-quarter")),
        ("crop", facts.get("shirt_length") == "cropped"),
    )
    return next((name for name, holds in rules if holds), "default")


_OCCASION_TEMPLATES = (
    "What should I wear to {occ}? This {noun} is a good choice: {reason}.",
    "Suited to {occ}, since {reason}.",
    "A fitting pick for {occ}; {reason}.",
    "Wear it to {occ}: {reason}.",
    "Ideal for {occ}, because {reason}.",
    "Heading to {occ}? This {noun} works well, as {reason}.",
)


def occasion(title: str, facts: dict, rng: random.Random) -> str:
    """One sentence naming an occasion the garment suits, and why."""
    occasions, reason = _OCCASIONS[_occasion_rule(facts)]
    noun = title.split(" with ")[0].split()[-1]
    if noun in ("shorts", "trousers"):
        noun = f"pair of {noun}"
    template = rng.choice(_OCCASION_TEMPLATES)
    return _cap(template.format(occ=rng.choice(occasions), noun=noun, reason=reason))


def caption(
    design: dict,
    rng_or_seed: int | random.Random | np.random.Generator = 0,
    space: DesignSpace | None = None,
) -> Caption:
    """The caption of a design (values, flat or full form).

    The title and keywords depend on the design only; the description and the
    occasion also on ``rng_or_seed`` (an int seed, a ``random.Random`` or a numpy
    ``Generator``, the last two advanced in place). The same seed gives the same
    text.
    """
    rng = _rng(rng_or_seed)
    title, items, facts = traits(design, space)
    return Caption(
        title=title,
        keywords=tuple(t.keyword for t in items),
        description=describe(title, items, rng),
        occasion=occasion(title, facts, rng),
    )
