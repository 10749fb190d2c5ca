"""Edit pairs for GCD-MM: a design, one rule-based modification, the rebuilt twin.

The paper (supplementary "Details on GCD-MM") pairs each garment with an edited
copy: it lists which transformation rules apply to the design parameters, picks
one at random, applies it, regenerates the pattern and describes the change in
a templated instruction, forward (source -> edited) and reverse (edited ->
source). This module does the same on the GarmentCode design space.

Vocabulary
----------
A **rule** is a family of edits (``"skirt_length"``, ``"front_neckline"``); a
:class:`Modification` is one describable edit of a rule, its direction or
target (``skirt_length: longer``, ``front_neckline: VNeckHalf -> SquareNeckHalf``).
``MODIFICATIONS`` lists all of them (163), ``RULES`` the rule names.

Rules
-----
- ``sleeve_length``, ``pants_length``, ``skirt_length``, ``top_length``
  (longer / shorter): the garment's length changes by 50% (``LENGTH_STEP``) up or
  down, clipped to the parameter's range. Sleeves, trousers and the loose
  ``Shirt`` are proportional to their parameter (``sleeve.length`` of the arm,
  ``pants.length`` of the leg, ``shirt.length`` of the shoulder-to-waist
  distance), so the parameter itself is scaled. A skirt's length parameter is
  measured below the hip line; GarmentCode's skirt is ``rise * hips_line +
  length * _leg_length`` long (full rise under a fitted top), and never shorter
  than 5 cm. That length, on the mean body, is what changes by half. Where
  clipping (or the 5 cm floor) leaves less than ``MIN_SHARE`` of the intended
  change the edit is not applicable (a floor-length skirt gets no "longer").
- ``front_neckline`` / ``back_neckline``: each of the seven neckline shapes to
  each other (42 + 42). Only where the shape is drawn: a Turtle collar and a
  hood cut a round neck front and back, a lapel collar a round back.
- ``collar``: no collar / turtleneck / lapel collar (added, removed, swapped) and
  a lapel collar raised or folded down. ``hood``: added (to a plain neckline, or
  replacing a turtleneck or lapel collar) or removed. Collar components exist
  only on symmetric tops with shoulders (GarmentCode drops them otherwise).
- ``symmetry`` (``left.enable_asym``): an asymmetric top made symmetric (the
  right half wins), or a symmetric one made asymmetric in one describable way:
  the left strap removed (one-shoulder, fitted tops) or the left sleeve removed.
  To make it asymmetric the left half is first set to a copy of the right one.
- ``sleeves`` (sleeveless <-> sleeves), ``strapless`` (fitted tops),
  ``sleeve_cuff`` / ``pants_cuff`` (each cuff type added or removed),
  ``waistband`` (straight / fitted added, removed, swapped), ``godet_inserts``
  (each insert count to each other), ``slit`` (pencil skirts: a slit on each
  side added or closed), ``hem_cutout`` (circle skirts; GarmentCode's paneled
  skirt ignores ``flare-skirt.cut``), ``tiers`` (tiered skirts, one tier more
  or less), ``skirt_panels`` (paneled skirts, ``PANEL_STEP`` panels more or less).

A top's halves are handled together: on a symmetric top the left half copies
the right one, so only the right's parameters change; on an asymmetric one an
edit of the neckline, sleeves or cuffs changes every half that has shoulders,
and applies only where those halves agree (so that the reverse instruction
really undoes it).

Measured texts and visible edits
--------------------------------
Amounts and length words in the texts come from the built patterns
(:func:`aipparel.data.measure.measure`), never from design parameters: a sleeve
change is stated in cm and as the percentage of the measured sleeve length
(shoulder point to sleeve end, cuff included), a skirt, trouser or top change
as the cm its hem moves; cm are whole below 30 cm and to the nearest 5 cm
above, percentages to the nearest 5%. Length words are the measured bands of
the pattern they describe: ``MEASURED_SLEEVE_LENGTHS`` of ``Sleeve.fraction``
(defined here while ``aipparel.data.rules`` lacks it), ``SKIRT_LENGTHS`` of
``Measures.bottom_length``; trousers are "shorts" when measured short or
knee-length. Without patterns (:func:`instructions` called on designs alone)
the texts leave amounts and length words out.

An edit is made only where it shows as its text says
(``aipparel.data.check_edits``): a length must move at least ``LENGTH_MIN_CM``
(2 cm) the stated way; a neckline edit must move the torso outline (symmetric
Hausdorff distance of the world outlines) at least ``OUTLINE_MIN_CM`` (2 cm,
chosen from the distribution, see there); a symmetry edit names every category
in which the built asymmetric top's left half differs from its mirrored right
half (strap, front and back neckline, armhole, bodice, sleeve presence, sleeve
length in cm, cuff, sleeve shape), in both directions, and is not made where
the built halves look alike.

Instructions come from templates: rule-specific verb phrases and noun phrases
(the part names of ``aipparel.data.rules``: "V-neckline", "band cuffs",
"circle skirt" ...) inside imperative, polite, first-person and wish frames
("Please shorten the sleeves.", "I'd prefer a square neckline instead of the
V-neckline."). The reverse instruction is the edit that turns the edited design
back into the source.

API
---
``applicable(design) -> list[Modification]``
    The modifications that apply to a design (any form ``DesignSpace.to_values``
    reads), in ``MODIFICATIONS`` order.
``changes(design, modification) -> dict``
    The parameters the modification sets on this design (dotted path -> new
    value); every one differs from the design's value and is among
    ``modification.params``. Raises :class:`EditError` where it does not apply.
``apply(design, modification) -> dict``
    The edited design in the values form (complete, inside the design space).
``instructions(design, modification, rng, *, source_pattern=None, edited_pattern=None, body=None)``
    The two instruction sentences (forward, reverse); measured with both patterns.
``make_edits(design, rng, k, body=None, build=build, source_pattern=None) -> list[EditPair]``
    Up to ``k`` pairs with distinct modifications, of distinct rules where the
    design has enough. Rules come in a seeded *weighted* random order
    (``RULE_WEIGHTS``: the inverse of how often a rule applies over the design
    space, so that no family takes much more than its share: on 2,000 sampled
    garments none exceeds 8%), the modifications of a rule shuffled within it;
    a modification gives a pair when the edited design builds, validates
    (``aipparel.pattern.validate``; the package's builder validates its
    patterns itself, so only another ``build`` is validated again), changes
    the source pattern and shows as its text says (above). The source pattern
    is built here when not given. Raises :class:`EditError` naming each
    attempt's reason when none works.
``make_edit(design, rng, body=None, build=build, source_pattern=None) -> EditPair``
    ``make_edits`` with ``k=1``.
``rule_counts(designs, seed=0, body=None, build=build) -> dict[str, int]``
    How often ``make_edit`` picks each rule over ``designs`` (design ``i`` uses
    the seed ``seed * 1_000_003 + i``); designs that get no pair count under
    ``"unpaired"``. ``applicable_counts(designs)`` counts, per rule, the designs
    it applies to; ``rule_weights(designs)`` turns that into ``RULE_WEIGHTS``.

``rng`` is an ``int`` seed, a ``random.Random`` or a numpy ``Generator`` (the
last two advanced in place); the same seed gives the same pair and text.
"""

from __future__ import annotations

import random
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np

from aipparel.data.measure import Measures, Sleeve, measure
from aipparel.data.rules import (
    BACKS,
    CUFFS,
    NECKLINES,
    PANTS_LENGTHS,
    SKIRT_LENGTHS,
    SKIRT_NOUNS,
    SLIT,
    WIDE_BAND,
    band,
    pants_keyword,
    with_article,
)
from aipparel.garments import DesignError, DesignSpace, GarmentError, make_body
from aipparel.garments import build as build_garment
from aipparel.pattern import Pattern, differences, validate

__all__ = [
    "LENGTH_STEP",
    "MEASURED_SLEEVE_LENGTHS",
    "MIN_SHARE",
    "MODIFICATIONS",
    "RULES",
    "RULE_WEIGHTS",
    "EditError",
    "EditPair",
    "Modification",
    "applicable",
    "applicable_counts",
    "apply",
    "changes",
    "instructions",
    "make_edit",
    "make_edits",
    "rule_counts",
    "rule_weights",
]

from aipparel.data.rules import MEASURED_SLEEVE_LENGTHS  # noqa: E402  (the captions' bands)

LENGTH_STEP = 0.5  # lengths change by 50% of the garment's length, up or down
MIN_SHARE = 0.5  # a clipped length change must keep this share of the intended one
SLIT_ADDED = 0.4  # pencil-skirt slit depth when a slit is added (fraction of the length)
PANEL_STEP = 2  # panels added to / removed from a paneled skirt
DIGITS = 4  # edited continuous values are rounded to this many decimals

#: How likely :func:`make_edits` tries a rule first: a rule's chance is its weight
#: over the sum of the weights of the rules that apply to the design. The weights
#: are the inverse of how often a rule applies over the design space:
#: ``rule_weights(sample_many(DesignSpace.default(), 4000, 2024))`` (3,636 of the
#: 4,000 sampled designs have a modification; waistband applies to all of them,
#: pants_length to 9.4%), to two decimals. With equal weights waistband took
#: 19.7% of the first choices and skirt_length 13.7%; with these no rule takes
#: more than 7.6% (skirt_length).
RULE_WEIGHTS: dict[str, float] = {
    "sleeve_length": 4.09,
    "pants_length": 10.60,
    "skirt_length": 1.47,
    "top_length": 2.60,
    "front_neckline": 2.20,
    "back_neckline": 2.24,
    "collar": 2.11,
    "hood": 1.83,
    "symmetry": 2.90,
    "sleeves": 1.53,
    "strapless": 3.31,
    "sleeve_cuff": 4.26,
    "pants_cuff": 10.60,
    "waistband": 1.00,
    "godet_inserts": 10.18,
    "slit": 9.96,
    "hem_cutout": 5.17,
    "tiers": 10.07,
    "skirt_panels": 10.51,
}

SHAPES = tuple(NECKLINES)  # the seven neckline shapes, in GarmentCode's order
CUFF_TYPES = tuple(CUFFS)
SIDES = ("front", "back", "left", "right")  # pencil-skirt slits
_LENGTH_GROUPS = {
    "Skirt2": "skirt",
    "PencilSkirt": "pencil-skirt",
    "SkirtLevels": "levels-skirt",
    "SkirtCircle": "flare-skirt",
    "AsymmSkirtCircle": "flare-skirt",
    "SkirtManyPanels": "flare-skirt",
}
_SKIRT_LENGTHS = frozenset(g + ".length" for g in _LENGTH_GROUPS.values())
_CUT_BOTTOMS = ("SkirtCircle", "AsymmSkirtCircle")  # SkirtManyPanels ignores flare-skirt.cut
_LEFT = "left."


class EditError(ValueError):
    """No edit for a design: ``reasons`` holds ``(modification name, reason)``."""

    def __init__(self, message: str, reasons: Iterable[tuple[str, str]] = ()):
        self.reasons = list(reasons)
        super().__init__(message)


@dataclass(frozen=True)
class Modification:
    """One describable edit: a rule and its direction or target.

    ``change`` reads like ``"longer"`` or ``"VNeckHalf -> SquareNeckHalf"``;
    ``params`` are every parameter the edit may set (on a given design it sets
    a subset, see :func:`changes`).
    """

    rule: str
    change: str
    params: tuple[str, ...]

    @property
    def name(self) -> str:
        return f"{self.rule}: {self.change}"

    def __str__(self) -> str:
        return self.name


@dataclass(frozen=True)
class EditPair:
    """A design, the modification applied to it and the rebuilt edited garment."""

    rule: str
    modification: Modification
    source: dict  # values form
    edited: dict  # values form
    pattern: Pattern  # the edited design's pattern
    forward: str  # source -> edited
    reverse: str  # edited -> source


# --- small helpers -------------------------------------------------------------


@cache
def _space() -> DesignSpace:
    return DesignSpace.default()


@cache
def _mean_body() -> tuple[float, float]:
    b = make_body()
    return float(b["hips_line"]), float(b["_leg_length"])


def _rng(seed: int | random.Random | np.random.Generator) -> random.Random:
    if isinstance(seed, random.Random):
        return seed
    if isinstance(seed, np.random.Generator):
        return random.Random(int(seed.integers(0, 2**63 - 1)))
    return random.Random(int(seed))


def _flat(design: Any) -> dict[str, Any]:
    try:
        return _space().to_flat(design)
    except DesignError as err:
        raise EditError(f"invalid design: {err}") from None


def _a(phrase: str) -> str:
    """An article before a singular noun phrase, also for letter names ("an S-curve")."""
    if len(phrase) > 1 and phrase[1] == "-" and phrase[0] in "FHLMNRSX":
        return "an " + phrase
    return with_article(phrase)


def _cap(text: str) -> str:
    return text[:1].upper() + text[1:]


def _plural(noun: str) -> bool:
    return noun.split()[-1] in ("sleeves", "trousers", "shorts", "pants", "legs", "cuffs")


def _round(value: float, lo: float, hi: float) -> float:
    return float(min(max(round(value, DIGITS), lo), hi))


def _fitted(f: Mapping) -> bool:
    return f["meta.upper"] == "FittedShirt"


def _shoulder_sides(f: Mapping) -> tuple[str, ...]:
    """Prefixes ("" right half, "left." left half) of the halves that have
    shoulders; a symmetric top answers only "" (the left half copies it)."""
    if f["meta.upper"] is None:
        return ()
    fitted = _fitted(f)
    if not f["left.enable_asym"]:
        return () if fitted and f["shirt.strapless"] else ("",)
    return tuple(p for p in ("", _LEFT) if not (fitted and f[p + "shirt.strapless"]))


def _sleeved_sides(f: Mapping) -> tuple[str, ...]:
    return tuple(p for p in _shoulder_sides(f) if not f[p + "sleeve.sleeveless"])


def _n_sleeves(f: Mapping) -> int:
    sides = _sleeved_sides(f)
    return 2 if sides == ("",) and not f["left.enable_asym"] else len(sides)


def _common(f: Mapping, sides: tuple[str, ...], name: str) -> Any:
    """The value of ``name`` shared by all ``sides``, or ``_MIXED``."""
    values = {repr(f[p + name]) for p in sides}
    return f[sides[0] + name] if len(values) == 1 else _MIXED


_MIXED = object()


def _collar_allowed(f: Mapping) -> str | None:
    """Why a collar component cannot go on this top, or None."""
    if f["meta.upper"] is None:
        return "no top"
    if f["left.enable_asym"]:
        return "asymmetric top (GarmentCode builds no collar component)"
    if not _shoulder_sides(f):
        return "strapless top"
    return None


@dataclass(frozen=True)
class _Say:
    """Ways to say one edit: verb phrases ("shorten the sleeves") and noun
    phrases of the result ("shorter sleeves")."""

    actions: tuple[str, ...]
    wishes: tuple[str, ...] = ()


@dataclass(frozen=True)
class _Measured:
    """What the built patterns say, for the texts: the source's and the edited
    pattern's :class:`Measures` (None where not built) and, for the symmetry
    rule, the half differences of the asymmetric one of the two."""

    before: Measures | None = None
    after: Measures | None = None
    halves: Mapping[str, float] | None = None

    def of(self, f: Mapping, b: Mapping) -> Measures | None:
        """The measures of design ``f``: the source's when ``f`` is ``b``."""
        return self.before if f is b else self.after


_UNMEASURED = _Measured()


_ACTION_FRAMES = (
    "{X}.",
    "{X}, please.",
    "Please {x}.",
    "Could you {x}?",
    "Can you {x}?",
    "Would you {x}?",
    "I'd like you to {x}.",
    "I want to {x}.",
    "I would like to {x}.",
    "Let's {x}.",
    "Edit the pattern to {x}.",
    "Modify the garment: {x}.",
    "Go ahead and {x}.",
    "Help me {x}.",
)
_WISH_FRAMES = (
    "I'd prefer {x}.",
    "It should have {x}.",
    "I want {x}.",
    "How about {x}?",
    "Go for {x}.",
    "Make a version with {x}.",
    "I'd rather have {x}.",
)


def _sentence(say: _Say, rng: random.Random) -> str:
    if say.wishes and rng.random() < 0.3:
        frame, phrase = rng.choice(_WISH_FRAMES), rng.choice(say.wishes)
    else:
        frame, phrase = rng.choice(_ACTION_FRAMES), rng.choice(say.actions)
    return frame.format(x=phrase, X=_cap(phrase))


# --- rule: lengths ----------------------------------------------------------------


def _length_target(f: Mapping, path: str, m: Modification) -> float | str:
    """The new value of a length parameter, or the reason the change is too small.

    Sleeve, trouser and shirt lengths are proportional to their parameter; a
    skirt's length is :func:`_skirt_cm` of it.
    """
    lo, hi = _space()[path].range
    v = f[path]
    sign = 1.0 if m.change == "longer" else -1.0
    skirt = path in _SKIRT_LENGTHS
    if skirt:
        top, leg = _skirt_top(f, path), _mean_body()[1]
        length = _skirt_cm(f, path, v)
        new = _round((length * (1 + sign * LENGTH_STEP) - top) / leg, lo, hi)
        wanted, got = LENGTH_STEP * length, abs(_skirt_cm(f, path, new) - length)
    else:
        new = _round(v * (1 + sign * LENGTH_STEP), lo, hi)
        wanted, got = LENGTH_STEP * abs(v), abs(new - v)
    if got < MIN_SHARE * wanted or new == v:
        limit = "maximum" if sign > 0 else "minimum"
        return f"{path}={v:g} is too close to its {limit} for a 50% change"
    return new


MIN_SKIRT_CM = 5.0  # GarmentCode's shortest skirt (its min_len)


def _skirt_top(f: Mapping, path: str) -> float:
    """How far below the waist the skirt's length is counted from: the hip line
    scaled by the rise (full rise under a fitted top, as GarmentCode forces)."""
    rise = 1.0 if _fitted(f) else f[path.replace(".length", ".rise")]
    return rise * _mean_body()[0]


def _skirt_cm(f: Mapping, path: str, value: float) -> float:
    """A skirt's length in cm on the mean body: GarmentCode's ``rise * hips_line +
    length * _leg_length``, at least ``MIN_SKIRT_CM``."""
    return max(_skirt_top(f, path) + value * _mean_body()[1], MIN_SKIRT_CM)


def _skirt_length_path(f: Mapping) -> str | None:
    bottom = f["meta.bottom"]
    if bottom is None or bottom == "Pants":
        return None
    if bottom == "GodetSkirt":
        bottom = f["godet-skirt.base"]
    return _LENGTH_GROUPS[bottom] + ".length"


def _sleeve_length_changes(f: Mapping, m: Modification) -> dict | str:
    sides = _sleeved_sides(f)
    if not sides:
        return "no sleeves"
    out = {}
    for p in sides:
        new = _length_target(f, p + "sleeve.length", m)
        if isinstance(new, str):
            return new
        out[p + "sleeve.length"] = new
    return out


def _pants_length_changes(f: Mapping, m: Modification) -> dict | str:
    if f["meta.bottom"] != "Pants":
        return "no trousers"
    new = _length_target(f, "pants.length", m)
    return new if isinstance(new, str) else {"pants.length": new}


def _skirt_length_changes(f: Mapping, m: Modification) -> dict | str:
    path = _skirt_length_path(f)
    if path is None:
        return "no skirt"
    new = _length_target(f, path, m)
    return new if isinstance(new, str) else {path: new}


def _top_length_changes(f: Mapping, m: Modification) -> dict | str:
    if f["meta.upper"] != "Shirt":
        return "only a loose Shirt has a length (a fitted bodice ends at the waist)"
    new = _length_target(f, "shirt.length", m)
    return new if isinstance(new, str) else {"shirt.length": new}


def _skirt_nouns(f: Mapping) -> tuple[str, ...]:
    bottom = f["meta.bottom"]
    if bottom == "GodetSkirt" and f["godet-skirt.base"] == "PencilSkirt":
        return ("pencil godet skirt", "skirt")
    return (*SKIRT_NOUNS[bottom][1][:1], "skirt")


def _pants_noun(m: Measures | None) -> tuple[str, ...]:
    """ "shorts" for measured short or knee-length trousers, else trousers / pants."""
    if m is not None and m.bottom_length is not None:
        if band(m.bottom_length, PANTS_LENGTHS) in ("short", "knee-length"):
            return ("shorts",)
    return ("trousers", "pants")


_SLEEVE_BANDS = {
    "cap": "cap sleeves",
    "short": "short sleeves",
    "elbow-length": "elbow-length sleeves",
    "three-quarter": "three-quarter sleeves",
    "long": "long sleeves",
}


def _sleeve_list(m: Measures | None) -> list[Sleeve]:
    return [] if m is None else [s for s in m.sleeves.values() if s is not None]


def _sleeve_band(m: Measures | None) -> str | None:
    """The measured sleeves' length words ("short sleeves"; ``MEASURED_SLEEVE_LENGTHS``
    of ``Sleeve.fraction``) if all sleeves share them; None unmeasured."""
    sleeves = _sleeve_list(m)
    words = {band(s.fraction, MEASURED_SLEEVE_LENGTHS) for s in sleeves}
    if len(words) != 1:
        return None
    phrase = _SLEEVE_BANDS[words.pop()]
    return phrase if len(sleeves) > 1 else phrase.replace("sleeves", "sleeve")


def _about_cm(cm: float) -> str:
    """A length change in words: whole cm below 30 cm, else to the nearest 5 cm."""
    cm = abs(cm)
    n = round(cm) if cm < 30 else 5 * round(cm / 5)
    return f"about {max(n, 1)} cm"


def _about_pct(before: float, after: float) -> str | None:
    """A relative change to the nearest 5%, or None (under 5%, or no base)."""
    if before <= 0:
        return None
    n = 5 * round(abs(after / before - 1) * 20)
    return f"about {n}%" if n >= 5 else None


def _length_say(nouns: tuple[str, ...], longer: bool, amounts: list[str], bands: tuple) -> _Say:
    """Verb and noun phrases for a length change of the part called ``nouns``.

    ``amounts``: measured sizes of the change ("about 8 cm", "about 15%"), may be
    empty; ``bands``: (words before, words after) naming the length class, or empty.
    """
    comp = "longer" if longer else "shorter"
    actions, wishes = [], []
    for noun in nouns:
        the = f"the {noun}"
        actions.append(f"make {the} {comp}")
        actions += [f"make {the} {x} {comp}" for x in amounts]
        if longer:
            actions += [f"lengthen {the}", f"add length to {the}", f"extend {the}"]
            actions += [f"lengthen {the} by {x}" for x in amounts if x.endswith("cm")]
        else:
            actions += [f"shorten {the}", f"cut {the} shorter", f"take up the hem of {the}"]
            actions += [f"shorten {the} by {x}" for x in amounts if x.endswith("cm")]
        wish = f"{comp} {noun}" if _plural(noun) else f"a {comp} {noun}"
        wishes.append(wish)
        wishes += [f"{wish}, {x} {comp} than now" for x in amounts]
    if bands:
        before, after = bands
        actions.append(f"turn the {before} into {after if _plural(after) else _a(after)}")
        wishes.append(after if _plural(after) else _a(after))
    return _Say(tuple(actions), tuple(wishes))


def _mean(values: list[float]) -> float | None:
    return sum(values) / len(values) if values else None


def _sleeve_cm(m: Measures | None) -> float | None:
    """The mean measured sleeve length (cm, cuff included) of a pattern's sleeves."""
    return _mean([s.length_cm for s in _sleeve_list(m)])


def _part_cm(rule: str, m: Measures | None) -> float | None:
    """A length of the part a length rule changes, in cm, growing with the part:
    the sleeve length, or minus the hem height of the bottom or the top."""
    if m is None:
        return None
    if rule == "sleeve_length":
        return _sleeve_cm(m)
    if rule in ("skirt_length", "pants_length"):
        return None if m.bottom_hem_y is None else -m.bottom_hem_y
    return None if m.top_hem_y is None else -m.top_hem_y


def _amounts(rule: str, g: _Measured, reverse: bool = False) -> list[str]:
    """The measured size of a length change ("about 8 cm", for sleeves also
    "about 15%"), source to edited (``reverse``: edited to source)."""
    x, y = _part_cm(rule, g.before), _part_cm(rule, g.after)
    if x is None or y is None:
        return []
    if reverse:
        x, y = y, x
    out = [_about_cm(y - x)]
    if rule == "sleeve_length":
        pct = _about_pct(x, y)
        out += [pct] if pct else []
    return out


def _bands(words: tuple[str | None, str | None]) -> tuple:
    return words if None not in words and words[0] != words[1] else ()


def _sleeve_length_say(
    b: Mapping, a: Mapping, m: Modification, g: _Measured = _UNMEASURED
) -> tuple[_Say, _Say]:
    noun = ("sleeves",) if _n_sleeves(b) > 1 else ("sleeve",)
    bands = _bands((_sleeve_band(g.before), _sleeve_band(g.after)))
    longer = m.change == "longer"
    return (
        _length_say(noun, longer, _amounts(m.rule, g), bands),
        _length_say(noun, not longer, _amounts(m.rule, g, True), bands[::-1]),
    )


def _pants_length_say(
    b: Mapping, a: Mapping, m: Modification, g: _Measured = _UNMEASURED
) -> tuple[_Say, _Say]:
    longer = m.change == "longer"
    bands = _bands((_pants_band(g.before), _pants_band(g.after)))
    fwd = _length_say(_pants_noun(g.before), longer, _amounts(m.rule, g), bands)
    rev = _length_say(_pants_noun(g.after), not longer, _amounts(m.rule, g, True), bands[::-1])
    return fwd, rev


def _pants_band(m: Measures | None) -> str | None:
    """The measured trousers' length keyword, as the captions say it ("knee-length
    shorts", "full-length trousers"); None unmeasured."""
    if m is None or m.bottom_length is None:
        return None
    return pants_keyword(band(m.bottom_length, PANTS_LENGTHS))


def _measured_band(m: Measures | None, table: tuple, top: bool = False) -> str | None:
    value = None if m is None else m.top_length if top else m.bottom_length
    return None if value is None else band(value, table)


def _skirt_length_say(
    b: Mapping, a: Mapping, m: Modification, g: _Measured = _UNMEASURED
) -> tuple[_Say, _Say]:
    nouns = _skirt_nouns(b)
    words = _bands(
        (_measured_band(g.before, SKIRT_LENGTHS), _measured_band(g.after, SKIRT_LENGTHS))
    )
    bands = tuple(f"{w} {nouns[0]}" for w in words)
    longer = m.change == "longer"
    return (
        _length_say(nouns, longer, _amounts(m.rule, g), bands),
        _length_say(nouns, not longer, _amounts(m.rule, g, True), bands[::-1]),
    )


def _top_length_say(
    b: Mapping, a: Mapping, m: Modification, g: _Measured = _UNMEASURED
) -> tuple[_Say, _Say]:
    nouns = ("bodice", "top part") if b["meta.bottom"] else ("shirt", "top")
    longer = m.change == "longer"
    return (
        _length_say(nouns, longer, _amounts(m.rule, g), ()),
        _length_say(nouns, not longer, _amounts(m.rule, g, True), ()),
    )


# --- rule: necklines -------------------------------------------------------------


def _neckline_changes(f: Mapping, m: Modification, back: bool) -> dict | str:
    sides = _shoulder_sides(f)
    if not sides:
        return "no neckline (no top, or strapless)"
    if not f["left.enable_asym"]:
        style = f["collar.component.style"]
        if style in ("Turtle", "Hood2Panels") or (back and style == "SimpleLapel"):
            return f"the {style} collar cuts its own round neckline"
    name = "collar.b_collar" if back else "collar.f_collar"
    source, target = m.change.split(" -> ")
    if _common(f, sides, name) != source:
        return f"the neckline is not {source} on every half"
    return {p + name: target for p in sides}


def _neckline_say(b: Mapping, a: Mapping, m: Modification, back: bool) -> tuple[_Say, _Say]:
    table = BACKS if back else NECKLINES
    source, target = m.change.split(" -> ")
    where = "back neckline" if back else "neckline"

    def say(src: str, tgt: str) -> _Say:
        s, t = table[src][1], table[tgt][1]
        actions, wishes = [], []
        for sp, tp in zip(s, t, strict=True):
            actions += [
                f"change the {sp} to {_a(tp)}",
                f"replace the {sp} with {_a(tp)}",
                f"turn the {sp} into {_a(tp)}",
                f"switch the {where} from {_a(sp)} to {_a(tp)}",
                f"give it {_a(tp)} instead of {_a(sp)}",
                f"reshape the {where} into {_a(tp)}",
            ]
            wishes += [f"{_a(tp)} instead of the {sp}", _a(tp)]
        return _Say(tuple(actions), tuple(wishes))

    return say(source, target), say(target, source)


# --- rules: collar components and hoods -------------------------------------------

_COLLARS = {
    "Turtle": ("turtleneck collar", "tall turtle collar", "turtleneck"),
    "SimpleLapel": ("lapel collar", "folded-down lapel collar"),
    "standing": ("standing lapel collar", "upright lapel collar"),
    "Hood2Panels": ("hood", "two-panel hood", "attached hood"),
}


def _collar_key(f: Mapping, style: str | None) -> str | None:
    if style == "SimpleLapel" and f["collar.component.lapel_standing"]:
        return "standing"
    return style


def _collar_changes(f: Mapping, m: Modification) -> dict | str:
    reason = _collar_allowed(f)
    if reason:
        return reason
    style = f["collar.component.style"]
    if m.change.startswith("lapel "):
        if style != "SimpleLapel":
            return "no lapel collar"
        standing = m.change == "lapel flat -> standing"
        if f["collar.component.lapel_standing"] == standing:
            return "the lapels already " + ("stand" if standing else "lie flat")
        return {"collar.component.lapel_standing": standing}
    source, target = (None if s == "None" else s for s in m.change.split(" -> "))
    if style != source:
        return f"the collar is not {source}"
    return {"collar.component.style": target}


def _style_phrases(f: Mapping, style: str | None) -> tuple[str, ...]:
    key = _collar_key(f, style)
    return _COLLARS[key] if key else ()


def _component_say(b: Mapping, a: Mapping) -> _Say:
    """Adding, removing or swapping the collar component from ``b`` to ``a``."""
    old = _style_phrases(b, b["collar.component.style"])
    new = _style_phrases(a, a["collar.component.style"])
    actions, wishes = [], []
    if not old:
        for n in new:
            actions += [f"add {_a(n)}", f"give it {_a(n)}", f"attach {_a(n)} at the neckline"]
            wishes += [_a(n), f"{_a(n)} at the neck"]
    elif not new:
        for o in old:
            actions += [f"remove the {o}", f"take off the {o}", f"leave out the {o}"]
            wishes += [f"no {o}", f"a plain neckline without the {o}"]
    else:
        for o, n in zip(old, new, strict=False):
            actions += [
                f"replace the {o} with {_a(n)}",
                f"swap the {o} for {_a(n)}",
                f"change the {o} into {_a(n)}",
            ]
            wishes += [f"{_a(n)} instead of the {o}"]
    return _Say(tuple(actions), tuple(wishes))


def _collar_say(
    b: Mapping, a: Mapping, m: Modification, g: _Measured = _UNMEASURED
) -> tuple[_Say, _Say]:
    if m.change.startswith("lapel "):
        up = _Say(
            (
                "make the lapels stand up",
                "raise the lapel collar into a standing collar",
                "turn the folded-down lapels into upright ones",
            ),
            ("standing lapels", "an upright lapel collar"),
        )
        down = _Say(
            (
                "fold the lapels down",
                "make the lapel collar lie flat",
                "turn the standing lapels into folded-down ones",
            ),
            ("folded-down lapels", "a flat lapel collar"),
        )
        return (up, down) if m.change == "lapel flat -> standing" else (down, up)
    return _component_say(b, a), _component_say(a, b)


# --- rule: symmetry ---------------------------------------------------------------


def _left_copy(f: Mapping) -> dict:
    """The left half's parameters set to the right half's (clipped to their range)."""
    out = {}
    for path in _space().paths:
        if path.startswith(_LEFT) and path != "left.enable_asym":
            p = _space()[path]
            value = f[path[len(_LEFT) :]]
            if p.numeric:
                value = p.canonical(min(max(value, p.range[0]), p.range[1]))
            out[path] = value
    return out


def _sides_differ(f: Mapping) -> bool:
    """Whether the left half of an asymmetric top differs visibly from the right."""
    fitted = _fitted(f)
    if fitted and f["shirt.strapless"] != f["left.shirt.strapless"]:
        return True
    names = ["collar.f_collar", "collar.b_collar", "collar.width", "sleeve.sleeveless"]
    if not fitted:
        names += ["shirt.width", "shirt.flare"]
    if not f["sleeve.sleeveless"] or not f["left.sleeve.sleeveless"]:
        names += [n for n in _space().paths if n.startswith("sleeve.") and "armhole" not in n]
    else:
        names.append("sleeve.armhole_shape")
    for name in names:
        x, y = f[name], f[_LEFT + name]
        if x != y and not (isinstance(x, float) and abs(x - y) < 1e-3):
            return True
    return False


def _symmetry_changes(f: Mapping, m: Modification) -> dict | str:
    if f["meta.upper"] is None:
        return "no top"
    asym = f["left.enable_asym"]
    right_off = _fitted(f) and f["shirt.strapless"]
    if m.change == "asymmetric -> symmetric":
        if not asym:
            return "already symmetric"
        if right_off:
            return "the right half is strapless (symmetric would be fully strapless)"
        if not _sides_differ(f):
            return "the halves already look alike"
        out = {"left.enable_asym": False}
        if f["collar.component.style"] is not None:
            out["collar.component.style"] = None  # hidden on the asymmetric top; stays off
        return out
    if asym:
        return "already asymmetric"
    reason = _collar_allowed(f)
    if reason:
        return reason
    if f["collar.component.style"] is not None:
        return "an asymmetric top loses its collar component"
    out = _left_copy(f)
    if m.change == "symmetric -> one-shoulder":
        if not _fitted(f):
            return "only a fitted bodice can drop a strap"
        out["left.shirt.strapless"] = True
    else:  # one sleeve
        if f["sleeve.sleeveless"]:
            return "no sleeves"
        if f["collar.width"] < _space()["left.collar.width"].range[0]:
            return "the left half cannot copy this narrow neck opening"
        out["left.sleeve.sleeveless"] = True
    out["left.enable_asym"] = True
    return {k: v for k, v in out.items() if f[k] != v}


_NECK_SHAPE = ("collar.width", "collar.fc_angle", "collar.f_bezier_x", "collar.f_bezier_y")
_BACK_SHAPE = ("collar.width", "collar.bc_angle", "collar.b_bezier_x", "collar.b_bezier_y")
_SLEEVE_SHAPE = (
    "sleeve.connecting_width",
    "sleeve.end_width",
    "sleeve.sleeve_angle",
    "sleeve.opening_dir_mix",
    "sleeve.standing_shoulder",
    "sleeve.connect_ruffle",
    "sleeve.smoothing_coeff",
)


def _differs(f: Mapping, name: str, rel: float = 0.02) -> bool:
    """Whether the right and left values of ``name`` differ (numbers by more than
    ``rel`` of the parameter's range)."""
    x, y = f[name], f[_LEFT + name]
    if isinstance(x, bool) or not isinstance(x, int | float) or not isinstance(y, int | float):
        return x != y
    lo, hi = _space()[_LEFT + name].range
    return abs(x - y) > rel * (hi - lo)


def _design_halves(f: Mapping) -> dict[str, float]:
    """The categories of ``check_edits.half_differences`` read from an asymmetric
    design, for texts of designs that are not built."""
    out: dict[str, float] = {}
    fitted = _fitted(f)
    strap = {p: not (fitted and f[p + "shirt.strapless"]) for p in ("", _LEFT)}
    if strap[""] != strap[_LEFT]:
        out["strap"] = 1.0 if strap[""] else -1.0
    sleeve = {p: strap[p] and not f[p + "sleeve.sleeveless"] for p in ("", _LEFT)}
    if sleeve[""] != sleeve[_LEFT]:
        out["sleeve"] = 1.0 if sleeve[""] else -1.0
    if "strap" not in out:
        if any(_differs(f, n) for n in ("collar.f_collar", *_NECK_SHAPE)):
            out["neckline"] = 1.0
        if any(_differs(f, n) for n in ("collar.b_collar", *_BACK_SHAPE)):
            out["back neckline"] = 1.0
        if not sleeve[""] and not sleeve[_LEFT] and _differs(f, "sleeve.armhole_shape"):
            out["armhole"] = 1.0
        if not fitted and (_differs(f, "shirt.width") or _differs(f, "shirt.flare")):
            out["bodice"] = 1.0
    if sleeve[""] and sleeve[_LEFT]:
        if _differs(f, "sleeve.length", 0.05):
            out["sleeve length"] = f[_LEFT + "sleeve.length"] - f["sleeve.length"]
        if _differs(f, "sleeve.cuff.type"):
            cuffs = f["sleeve.cuff.type"], f[_LEFT + "sleeve.cuff.type"]
            out["cuff"] = 0.0 if None not in cuffs else 1.0 if cuffs[0] else -1.0
        if "sleeve length" not in out and any(_differs(f, n) for n in _SLEEVE_SHAPE):
            out["sleeve shape"] = 1.0
    return out


def _wider(f: Mapping, name: str, to_left: bool) -> str | None:
    """ "wider" / "narrower": how the left value of ``name`` becomes (``to_left``: the
    left's own from the right's; else the right's from the left's)."""
    if not _differs(f, name):
        return None
    x, y = f[name], f[_LEFT + name]
    grows = y > x if to_left else x > y
    return "wider" if grows else "narrower"


def _half_clauses(
    f: Mapping, halves: Mapping[str, float], to_left: bool, m: Measures | None
) -> list[str]:
    """One verb phrase per category of ``halves`` (the left/right differences of
    the asymmetric design ``f``): how the left half of a symmetric top becomes
    ``f``'s left half (``to_left``), or how ``f``'s left half becomes a copy of
    its right half. ``m``: the measures of the pattern that has the sleeve
    where only one half has one."""
    out = []
    src, dst = ("", _LEFT) if to_left else (_LEFT, "")
    for cat in ("strap", "sleeve"):
        if cat not in halves:
            continue
        gains = (halves[cat] > 0) != to_left  # the left half gets the part
        if cat == "strap":
            out.append("add a left shoulder strap" if gains else "remove the left shoulder strap")
        elif gains:
            words = _sleeve_band(m)
            what = words.replace("sleeves", "sleeve") if words else "sleeve"
            out.append(f"add {_a(what)} on the left")
        else:
            out.append("remove the left sleeve")
    for cat, key, table, place in (
        ("neckline", "collar.f_collar", NECKLINES, "front"),
        ("back neckline", "collar.b_collar", BACKS, "back"),
    ):
        if cat not in halves:
            continue
        if f[key] != f[_LEFT + key]:
            phrase = table[f[dst + key]][1][0]
            out.append(f"give the left {place} {_a(phrase)}")
        else:
            wider = _wider(f, "collar.width", to_left)
            what = "neckline" if place == "front" else "back neckline"
            out.append(f"make the left {what} {wider}" if wider else f"reshape the left {what}")
    if "armhole" in halves:
        out.append("reshape the left armhole")
    if "bodice" in halves:
        wider = None if _fitted(f) else _wider(f, "shirt.width", to_left)
        out.append(
            f"make the left side of the bodice {wider}"
            if wider
            else "recut the left side of the bodice"
        )
    if "sleeve length" in halves:
        dl = halves["sleeve length"] if to_left else -halves["sleeve length"]
        comp = "longer" if dl > 0 else "shorter"
        amount = f" {_about_cm(dl)}" if m is not None else ""
        out.append(f"make the left sleeve{amount} {comp}")
    if "cuff" in halves:
        cuff = f[dst + "sleeve.cuff.type"]
        one = CUFFS[cuff][0][:-1] if cuff else None  # "band cuff"
        if cuff is None:
            out.append("remove the cuff from the left sleeve")
        elif halves["cuff"] == 0.0:
            out.append(f"change the left cuff to {_a(one)}")
        else:
            out.append(f"add {_a(one)} to the left sleeve")
    if "sleeve shape" in halves:
        out.append("reshape the left sleeve")
    return out


_TO_SYMMETRIC = (
    "make the top symmetric",
    "make the left half match the right half",
    "mirror the right half onto the left",
)
_TO_ASYMMETRIC = (
    "make the top asymmetric",
    "change only the left half",
    "make the left half differ from the right",
)


def _halves_say(intros: tuple[str, ...], clauses: list[str]) -> _Say:
    """The intros followed by every clause: "make the top symmetric: remove the
    left sleeve and give the left front a V-neckline"."""
    if not clauses:
        return _Say(intros)
    body = _join(clauses)
    return _Say(tuple(f"{i}: {body}" for i in intros))


def _symmetry_say(
    b: Mapping, a: Mapping, m: Modification, g: _Measured = _UNMEASURED
) -> tuple[_Say, _Say]:
    to_sym = m.change == "asymmetric -> symmetric"
    asym = b if to_sym else a
    halves = g.halves if g.halves is not None else _design_halves(asym)
    # the pattern whose sleeve a one-sided sleeve is: the asymmetric one
    ms = g.before if to_sym else g.after
    sym_say = _halves_say(_TO_SYMMETRIC, _half_clauses(asym, halves, False, ms))
    asym_say = _halves_say(_TO_ASYMMETRIC, _half_clauses(asym, halves, True, ms))
    return (sym_say, asym_say) if to_sym else (asym_say, sym_say)


# --- rules: sleeves, strapless, cuffs ---------------------------------------------


def _sleeves_changes(f: Mapping, m: Modification) -> dict | str:
    sides = _shoulder_sides(f)
    if not sides:
        return "no shoulders (no top, or strapless)"
    adding = m.change == "sleeveless -> sleeves"
    state = _common(f, sides, "sleeve.sleeveless")
    if state is _MIXED:
        return "one half has a sleeve and the other not"
    if state != adding:
        return "already " + ("sleeved" if not state else "sleeveless")
    return {p + "sleeve.sleeveless": not adding for p in sides}


def _sleeve_extras(f: Mapping, m: Measures | None) -> str:
    """ " with band cuffs" when the sleeves have cuffs (in the design and, where
    measured, in the pattern), else ""."""
    sides = _sleeved_sides(f)
    cuff = _common(f, sides, "sleeve.cuff.type") if sides else None
    if m is not None and not all(s.cuff for s in _sleeve_list(m)):
        cuff = None
    return f" with {CUFFS[cuff][1][0]}" if cuff not in (None, _MIXED) else ""


def _sleeves_phrase(f: Mapping, m: Measures | None) -> str:
    """The sleeves of ``f`` (measured as ``m``) as a noun phrase: "long sleeves
    with band cuffs", "a short sleeve" (one sleeve); no length word unmeasured."""
    what = _sleeve_band(m) or "sleeves"
    if _n_sleeves(f) == 1:
        what = _a(what.replace("sleeves", "sleeve"))
    return what + _sleeve_extras(f, m)


def _add_sleeves_say(f: Mapping, m: Measures | None) -> _Say:
    """Sleeves (as ``f`` has them) added to the sleeveless version of ``f``."""
    what = _sleeves_phrase(f, m)
    return _Say(
        (f"add {what}", f"give it {what}", f"attach {what} at the armholes", f"put {what} on it"),
        (what, f"{what} instead of a sleeveless cut"),
    )


def _remove_sleeves_say(f: Mapping) -> _Say:
    """The sleeves of ``f`` removed."""
    one = _n_sleeves(f) == 1
    the = "the sleeve" if one else "the sleeves"
    return _Say(
        (
            f"remove {the}",
            "make it sleeveless",
            f"take {the} off",
            f"cut {the} away and leave {'a bare armhole' if one else 'bare armholes'}",
        ),
        ("no sleeves", "a sleeveless cut", f"bare armholes instead of {the[4:]}"),
    )


def _sleeves_say(
    b: Mapping, a: Mapping, m: Modification, g: _Measured = _UNMEASURED
) -> tuple[_Say, _Say]:
    if m.change == "sleeveless -> sleeves":
        return _add_sleeves_say(a, g.after), _remove_sleeves_say(a)
    return _remove_sleeves_say(b), _add_sleeves_say(b, g.before)


def _strapless_changes(f: Mapping, m: Modification) -> dict | str:
    if not _fitted(f):
        return "only a fitted bodice can be strapless"
    if f["left.enable_asym"]:
        return "asymmetric top (see the symmetry rule)"
    making = m.change == "straps -> strapless"
    if f["shirt.strapless"] == making:
        return "already " + ("strapless" if making else "with straps")
    return {"shirt.strapless": making}


def _join(items: list[str]) -> str:
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def _strap_extras(f: Mapping, ms: Measures | None, article: bool = True) -> list[str]:
    """What a strapped fitted top ``f`` has above the bust: its neckline or collar,
    and its sleeves (["a V-neckline", "short sleeves"])."""
    key = _collar_key(f, f["collar.component.style"])
    first = _COLLARS[key][0] if key else NECKLINES[f["collar.f_collar"]][0]
    parts = [_a(first) if article else first]
    if not f["sleeve.sleeveless"]:
        parts.append(_sleeves_phrase(f, ms))
    return parts


def _strapless_say(
    b: Mapping, a: Mapping, m: Modification, g: _Measured = _UNMEASURED
) -> tuple[_Say, _Say]:
    off_first = m.change == "straps -> strapless"
    strapped, ms = (b, g.before) if off_first else (a, g.after)
    extras = _join(_strap_extras(strapped, ms))
    off = _Say(
        (
            "make the bodice strapless",
            "remove the shoulder straps",
            f"make it strapless, dropping the {_join(_strap_extras(strapped, ms, article=False))}",
            "cut the top straight across the bust without straps",
        ),
        ("a strapless bodice", "a strapless top edge instead of shoulder straps"),
    )
    on = _Say(
        (
            f"add shoulder straps with {extras}",
            f"give the bodice {_join(['shoulder straps', *_strap_extras(strapped, ms)])}",
            f"extend the bodice over the shoulders with {extras}",
        ),
        (f"shoulder straps with {extras}",),
    )
    return (off, on) if off_first else (on, off)


def _sleeve_cuff_changes(f: Mapping, m: Modification) -> dict | str:
    sides = _sleeved_sides(f)
    if not sides:
        return "no sleeves"
    source, target = (None if s == "None" else s for s in m.change.split(" -> "))
    if _common(f, sides, "sleeve.cuff.type") != source:
        return f"the sleeves do not all have {source} cuffs"
    return {p + "sleeve.cuff.type": target for p in sides}


def _pants_cuff_changes(f: Mapping, m: Modification) -> dict | str:
    if f["meta.bottom"] != "Pants":
        return "no trousers"
    source, target = (None if s == "None" else s for s in m.change.split(" -> "))
    if f["pants.cuff.type"] != source:
        return f"the trousers do not have {source} cuffs"
    return {"pants.cuff.type": target}


def _cuff_say(m: Modification, where: tuple[str, ...]) -> tuple[_Say, _Say]:
    source, target = m.change.split(" -> ")
    cuff = CUFFS[target if source == "None" else source][1]

    add = _Say(
        tuple(
            x
            for c in cuff
            for w in where
            for x in (f"add {c} to {w}", f"finish {w} with {c}", f"sew {c} onto {w}")
        ),
        tuple(f"{c} on {w}" for c in cuff for w in where),
    )
    remove = _Say(
        tuple(
            x
            for c in cuff
            for w in where
            for x in (f"remove the {c} from {w}", f"take the cuffs off {w}", f"leave {w} uncuffed")
        ),
        tuple(f"{w[4:]} without {c}" for c in cuff for w in where),
    )
    return (add, remove) if source == "None" else (remove, add)


def _sleeve_cuff_say(
    b: Mapping, a: Mapping, m: Modification, g: _Measured = _UNMEASURED
) -> tuple[_Say, _Say]:
    where = ("the sleeves", "the sleeve ends") if _n_sleeves(b) > 1 else ("the sleeve",)
    return _cuff_say(m, where)


def _pants_cuff_say(
    b: Mapping, a: Mapping, m: Modification, g: _Measured = _UNMEASURED
) -> tuple[_Say, _Say]:
    noun = _pants_noun(g.before)[0]
    return _cuff_say(m, (f"the {noun}", "the leg hems"))


# --- rules: waistband, godets, slits, cut-outs, tiers, panels ----------------------

_BANDS = {"StraightWB": "straight waistband", "FittedWB": "fitted waistband"}


def _waistband_changes(f: Mapping, m: Modification) -> dict | str:
    if f["meta.bottom"] is None and f["meta.upper"] is None:
        return "no garment to carry a waistband"
    source, target = (None if s == "None" else s for s in m.change.split(" -> "))
    if f["meta.wb"] != source:
        return f"the waistband is not {source}"
    return {"meta.wb": target}


def _band_phrase(f: Mapping) -> str:
    width = f["waistband.width"]
    size = "wide " if width > WIDE_BAND[1] else "narrow " if width < WIDE_BAND[0] else ""
    return size + _BANDS[f["meta.wb"]]


def _band_place(f: Mapping) -> str:
    """Where a waistband sits: the top of the bottoms, or the hem of a top alone."""
    if f["meta.bottom"] is None:
        return "hem of the top"
    return f"top of the {'trousers' if f['meta.bottom'] == 'Pants' else 'skirt'}"


def _waistband_say(
    b: Mapping, a: Mapping, m: Modification, g: _Measured = _UNMEASURED
) -> tuple[_Say, _Say]:
    def say(x: Mapping, y: Mapping) -> _Say:
        if x["meta.wb"] is None:
            n = _band_phrase(y)
            return _Say(
                (f"add {_a(n)}", f"give the waist {_a(n)}", f"sew {_a(n)} on at the waist"),
                (
                    _a(n),
                    f"{_a(n)} at the {_band_place(y)}",
                ),
            )
        o = _band_phrase(x)
        if y["meta.wb"] is None:
            return _Say(
                (f"remove the {o}", "take off the waistband", "leave out the waistband"),
                ("no waistband", f"a plain waist without the {o}"),
            )
        n = _band_phrase(y)
        return _Say(
            (f"replace the {o} with {_a(n)}", f"swap the {o} for {_a(n)}"),
            (f"{_a(n)} instead of the {o}",),
        )

    return say(b, a), say(a, b)


def _godet_changes(f: Mapping, m: Modification) -> dict | str:
    if f["meta.bottom"] != "GodetSkirt":
        return "not a godet skirt"
    source, target = (int(s) for s in m.change.split(" -> "))
    if f["godet-skirt.num_inserts"] != source:
        return f"the skirt does not have {source} inserts"
    return {"godet-skirt.num_inserts": _space()["godet-skirt.num_inserts"].canonical(target)}


def _godet_say(
    b: Mapping, a: Mapping, m: Modification, g: _Measured = _UNMEASURED
) -> tuple[_Say, _Say]:
    def say(n: int, k: int) -> _Say:
        d = abs(k - n)
        more = "increase" if k > n else "reduce"
        actions = [
            f"{more} the number of inserts in the skirt by {d}",
            f"{more} the number of godets from {n} to {k}",
            f"use {k} godet inserts instead of {n}",
            f"change the skirt to {k} godets",
        ]
        if k > n:
            actions.append(f"add {d} more godets, {k} in total")
        else:
            actions.append(f"remove {d} of the godets, leaving {k}")
        return _Say(tuple(actions), (f"{k} godets instead of {n}", f"{k} godet inserts"))

    n, k = b["godet-skirt.num_inserts"], a["godet-skirt.num_inserts"]
    return say(n, k), say(k, n)


def _slit_changes(f: Mapping, m: Modification) -> dict | str:
    if f["meta.bottom"] != "PencilSkirt":
        return "slits are read only on a pencil skirt"
    side, action = m.change.split()
    path = f"pencil-skirt.{side}_slit"
    has = f[path] > SLIT
    if action == "add":
        return f"there is a {side} slit already" if has else {path: SLIT_ADDED}
    return {path: 0.0} if has else f"no {side} slit"


def _slit_say(
    b: Mapping, a: Mapping, m: Modification, g: _Measured = _UNMEASURED
) -> tuple[_Say, _Say]:
    side = m.change.split()[0]
    at = f"at the {side}" if side in ("front", "back") else f"on the {side} side"
    add = _Say(
        (
            f"add a slit {at}",
            f"cut a slit into the skirt {at}",
            f"open a {side} slit in the hem",
            f"give the pencil skirt a {side} slit",
        ),
        (f"a {side} slit", f"a slit {at} of the skirt"),
    )
    close = _Say(
        (
            f"close the {side} slit",
            f"remove the slit {at}",
            f"sew the {side} slit shut",
        ),
        (f"no slit {at}", f"a closed hem {at}"),
    )
    return (add, close) if m.change.endswith("add") else (close, add)


def _cutout_changes(f: Mapping, m: Modification) -> dict | str:
    if f["meta.bottom"] not in _CUT_BOTTOMS:
        return "no circle skirt (only SkirtCircle and AsymmSkirtCircle cut their hem)"
    adding = m.change == "add"
    if f["flare-skirt.cut.add"] == adding:
        return "the hem cut-out is " + ("there already" if adding else "absent")
    return {"flare-skirt.cut.add": adding}


def _cutout_say(
    b: Mapping, a: Mapping, m: Modification, g: _Measured = _UNMEASURED
) -> tuple[_Say, _Say]:
    add = _Say(
        ("add a cut-out at the hem", "cut a notch into the hem", "open the hem with a cut-out"),
        ("a cut-out at the hem", "a notched hem opening"),
    )
    remove = _Say(
        ("remove the hem cut-out", "close the notch in the hem", "make the hem continuous"),
        ("an unbroken hem", "no cut-out at the hem"),
    )
    return (add, remove) if m.change == "add" else (remove, add)


def _step_changes(f: Mapping, m: Modification, bottom: str, path: str, step: int) -> dict | str:
    if f["meta.bottom"] != bottom:
        return f"not a {bottom}"
    lo, hi = _space()[path].range
    new = min(max(f[path] + (step if m.change == "more" else -step), lo), hi)
    if new == f[path]:
        return f"{path}={f[path]} is at its limit"
    return {path: int(new)}


def _tiers_say(
    b: Mapping, a: Mapping, m: Modification, g: _Measured = _UNMEASURED
) -> tuple[_Say, _Say]:
    def say(n: int, k: int) -> _Say:
        verb = "add a tier to" if k > n else "remove one tier from"
        return _Say(
            (
                f"{verb} the skirt",
                f"give the skirt {k} tiers instead of {n}",
                f"change the tiered skirt from {n} to {k} levels",
            ),
            (f"{k} tiers instead of {n}", f"a {k}-tier skirt"),
        )

    n, k = b["levels-skirt.num_levels"] + 1, a["levels-skirt.num_levels"] + 1
    return say(n, k), say(k, n)


def _panels_say(
    b: Mapping, a: Mapping, m: Modification, g: _Measured = _UNMEASURED
) -> tuple[_Say, _Say]:
    def say(n: int, k: int) -> _Say:
        word = "more" if k > n else "fewer"
        return _Say(
            (
                f"use {k} panels instead of {n}",
                f"cut the skirt from {word} panels, {k} in all",
                f"change the number of skirt panels from {n} to {k}",
                f"make the skirt with {abs(k - n)} {word} gores",
            ),
            (f"{k} skirt panels instead of {n}", f"a {k}-panel skirt"),
        )

    n, k = b["flare-skirt.skirt-many-panels.n_panels"], a["flare-skirt.skirt-many-panels.n_panels"]
    return say(n, k), say(k, n)


# --- the table of rules --------------------------------------------------------------


@dataclass(frozen=True)
class _Rule:
    changes: Callable[[Mapping, Modification], dict | str]
    say: Callable[[Mapping, Mapping, Modification], tuple[_Say, _Say]]
    modifications: tuple[Modification, ...]


def _mods(rule: str, changes: Iterable[str], params: Iterable[str]) -> tuple[Modification, ...]:
    params = tuple(params)
    return tuple(Modification(rule, c, params) for c in changes)


def _pairs(options: Iterable) -> list[str]:
    options = list(options)
    return [f"{x} -> {y}" for x in options for y in options if x != y]


def _both_halves(*names: str) -> tuple[str, ...]:
    return tuple(p + n for n in names for p in ("", _LEFT))


_LONGER_SHORTER = ("longer", "shorter")
_LEFT_PATHS = tuple(p for p in DesignSpace.default().paths if p.startswith(_LEFT))

_TABLE: dict[str, _Rule] = {
    "sleeve_length": _Rule(
        _sleeve_length_changes,
        _sleeve_length_say,
        _mods("sleeve_length", _LONGER_SHORTER, _both_halves("sleeve.length")),
    ),
    "pants_length": _Rule(
        _pants_length_changes,
        _pants_length_say,
        _mods("pants_length", _LONGER_SHORTER, ["pants.length"]),
    ),
    "skirt_length": _Rule(
        _skirt_length_changes,
        _skirt_length_say,
        _mods(
            "skirt_length",
            _LONGER_SHORTER,
            sorted({g + ".length" for g in _LENGTH_GROUPS.values()}),
        ),
    ),
    "top_length": _Rule(
        _top_length_changes,
        _top_length_say,
        _mods("top_length", _LONGER_SHORTER, ["shirt.length"]),
    ),
    "front_neckline": _Rule(
        lambda f, m: _neckline_changes(f, m, back=False),
        lambda b, a, m, g: _neckline_say(b, a, m, back=False),
        _mods("front_neckline", _pairs(SHAPES), _both_halves("collar.f_collar")),
    ),
    "back_neckline": _Rule(
        lambda f, m: _neckline_changes(f, m, back=True),
        lambda b, a, m, g: _neckline_say(b, a, m, back=True),
        _mods("back_neckline", _pairs(SHAPES), _both_halves("collar.b_collar")),
    ),
    "collar": _Rule(
        _collar_changes,
        _collar_say,
        _mods("collar", _pairs(["None", "Turtle", "SimpleLapel"]), ["collar.component.style"])
        + _mods(
            "collar",
            ["lapel flat -> standing", "lapel standing -> flat"],
            ["collar.component.lapel_standing"],
        ),
    ),
    "hood": _Rule(
        _collar_changes,
        _collar_say,
        _mods(
            "hood",
            [
                "None -> Hood2Panels",
                "Hood2Panels -> None",
                "Turtle -> Hood2Panels",
                "SimpleLapel -> Hood2Panels",
            ],
            ["collar.component.style"],
        ),
    ),
    "symmetry": _Rule(
        _symmetry_changes,
        _symmetry_say,
        _mods(
            "symmetry",
            ["asymmetric -> symmetric", "symmetric -> one-shoulder", "symmetric -> one sleeve"],
            ("collar.component.style", *_LEFT_PATHS),
        ),
    ),
    "sleeves": _Rule(
        _sleeves_changes,
        _sleeves_say,
        _mods(
            "sleeves",
            ["sleeveless -> sleeves", "sleeves -> sleeveless"],
            _both_halves("sleeve.sleeveless"),
        ),
    ),
    "strapless": _Rule(
        _strapless_changes,
        _strapless_say,
        _mods("strapless", ["straps -> strapless", "strapless -> straps"], ["shirt.strapless"]),
    ),
    "sleeve_cuff": _Rule(
        _sleeve_cuff_changes,
        _sleeve_cuff_say,
        _mods(
            "sleeve_cuff",
            [f"None -> {c}" for c in CUFF_TYPES] + [f"{c} -> None" for c in CUFF_TYPES],
            _both_halves("sleeve.cuff.type"),
        ),
    ),
    "pants_cuff": _Rule(
        _pants_cuff_changes,
        _pants_cuff_say,
        _mods(
            "pants_cuff",
            [f"None -> {c}" for c in CUFF_TYPES] + [f"{c} -> None" for c in CUFF_TYPES],
            ["pants.cuff.type"],
        ),
    ),
    "waistband": _Rule(
        _waistband_changes,
        _waistband_say,
        _mods("waistband", _pairs(["None", "StraightWB", "FittedWB"]), ["meta.wb"]),
    ),
    "godet_inserts": _Rule(
        _godet_changes,
        _godet_say,
        _mods("godet_inserts", _pairs([4, 6, 8, 10, 12]), ["godet-skirt.num_inserts"]),
    ),
    "slit": _Rule(
        _slit_changes,
        _slit_say,
        _mods(
            "slit",
            [f"{s} {a}" for s in SIDES for a in ("add", "close")],
            [f"pencil-skirt.{s}_slit" for s in SIDES],
        ),
    ),
    "hem_cutout": _Rule(
        _cutout_changes,
        _cutout_say,
        _mods("hem_cutout", ["add", "remove"], ["flare-skirt.cut.add"]),
    ),
    "tiers": _Rule(
        lambda f, m: _step_changes(f, m, "SkirtLevels", "levels-skirt.num_levels", 1),
        _tiers_say,
        _mods("tiers", ["more", "fewer"], ["levels-skirt.num_levels"]),
    ),
    "skirt_panels": _Rule(
        lambda f, m: _step_changes(
            f, m, "SkirtManyPanels", "flare-skirt.skirt-many-panels.n_panels", PANEL_STEP
        ),
        _panels_say,
        _mods("skirt_panels", ["more", "fewer"], ["flare-skirt.skirt-many-panels.n_panels"]),
    ),
}

RULES: tuple[str, ...] = tuple(_TABLE)
MODIFICATIONS: tuple[Modification, ...] = tuple(m for r in _TABLE.values() for m in r.modifications)


# --- API -----------------------------------------------------------------------------


def _changes(f: Mapping, m: Modification) -> dict | str:
    if f["meta.upper"] is None and f["meta.bottom"] is None:
        return "empty garment"
    return _TABLE[m.rule].changes(f, m)


def applicable(design: Any) -> list[Modification]:
    """The modifications that apply to ``design``, in ``MODIFICATIONS`` order."""
    f = _flat(design)
    return [m for m in MODIFICATIONS if not isinstance(_changes(f, m), str)]


def _checked_changes(f: Mapping, m: Modification) -> dict:
    if m not in _KNOWN:
        raise EditError(f"unknown modification {m!r} (not one of MODIFICATIONS)")
    out = _changes(f, m)
    if isinstance(out, str):
        raise EditError(f"{m.name} does not apply: {out}", [(m.name, out)])
    return out


_KNOWN = frozenset(MODIFICATIONS)


def changes(design: Any, modification: Modification) -> dict[str, Any]:
    """The parameters ``modification`` sets on ``design`` (dotted path -> value)."""
    return _checked_changes(_flat(design), modification)


def _edited(f: Mapping, m: Modification) -> dict:
    return {**f, **_checked_changes(f, m)}


def apply(design: Any, modification: Modification) -> dict:
    """The design with ``modification`` applied, in the values form."""
    return _space().nest(_edited(_flat(design), modification))


def _texts(
    b: Mapping, a: Mapping, m: Modification, rng: random.Random, g: _Measured = _UNMEASURED
) -> tuple[str, str]:
    fwd, rev = _TABLE[m.rule].say(b, a, m, g)
    return _sentence(fwd, rng), _sentence(rev, rng)


def _measured(
    m: Modification,
    source: Pattern | None,
    edited: Pattern | None,
    body: Mapping | None,
    before: Measures | None = None,
) -> _Measured:
    """The measures of the two patterns (and the halves for the symmetry rule)."""
    if source is None or edited is None:
        return _UNMEASURED
    before = before if before is not None else measure(source, body)
    after = measure(edited, body)
    halves = None
    if m.rule == "symmetry":
        to_sym = m.change == "asymmetric -> symmetric"
        halves = _ce().half_differences(source if to_sym else edited, before if to_sym else after)
    return _Measured(before, after, halves)


def instructions(
    design: Any,
    modification: Modification,
    rng: int | random.Random | np.random.Generator = 0,
    *,
    source_pattern: Pattern | None = None,
    edited_pattern: Pattern | None = None,
    body: Mapping | None = None,
) -> tuple[str, str]:
    """The forward and reverse instruction of ``modification`` on ``design``.

    With both patterns (the design's and the edited design's, built on ``body``)
    amounts and length words are the measured ones; without them the texts
    leave them out.
    """
    f = _flat(design)
    g = _measured(modification, source_pattern, edited_pattern, body)
    return _texts(f, _edited(f, modification), modification, _rng(rng), g)


_LENGTH_RULES = ("sleeve_length", "pants_length", "skirt_length", "top_length")
#: the rules whose texts or visibility read the patterns' measures
_MEASURED_RULES = frozenset({*_LENGTH_RULES, "sleeves", "strapless", "symmetry", "pants_cuff"})


def _invisible(m: Modification, source: Pattern, edited: Pattern, g: _Measured) -> str | None:
    """Why the built edit does not show as its text would say, or None: a length
    that moves less than ``LENGTH_MIN_CM`` or the wrong way, a neckline whose
    outline moves less than ``OUTLINE_MIN_CM``, halves that look alike."""
    ce = _ce()
    if m.rule in _LENGTH_RULES:
        if g.before is None or g.after is None:
            return None
        x, y = _part_cm(m.rule, g.before), _part_cm(m.rule, g.after)
        if x is None or y is None:
            return "the length is not measurable on the pattern"
        d = y - x
        if abs(d) < ce.LENGTH_MIN_CM:
            return f"measured length moves {abs(d):.1f} cm (< {ce.LENGTH_MIN_CM:g} cm)"
        if (d > 0) != (m.change == "longer"):
            return f"measured {'longer' if d > 0 else 'shorter'} by {abs(d):.1f} cm"
    elif m.rule in ("front_neckline", "back_neckline"):
        moved = ce.outline_change(source, edited, ("torso",))
        if moved < ce.OUTLINE_MIN_CM:
            return f"neckline outline moves {moved:.1f} cm (< {ce.OUTLINE_MIN_CM:g} cm)"
    elif m.rule == "symmetry" and g.halves is not None and not g.halves:
        return "the built halves look alike"
    return None


def _ce():
    from aipparel.data import check_edits

    return check_edits


def _weight(rule: str) -> float:
    return RULE_WEIGHTS.get(rule, 1.0)


def _order(mods: list[Modification], rng: random.Random) -> list[list[Modification]]:
    """The applicable rules in a seeded weighted random order (``RULE_WEIGHTS``:
    sampling without replacement, a rule's chance to come first is its weight
    over the sum of the applicable rules' weights), each rule's modifications
    shuffled within it."""
    by_rule: dict[str, list[Modification]] = {}
    for m in mods:
        by_rule.setdefault(m.rule, []).append(m)
    keyed = []
    for r in by_rule:  # Efraimidis-Spirakis: the largest u ** (1 / w) first
        u = rng.random()
        keyed.append((u ** (1.0 / _weight(r)), r))
    keyed.sort(key=lambda kv: -kv[0])
    out = []
    for _, r in keyed:
        group = by_rule[r]
        rng.shuffle(group)
        out.append(group)
    return out


def _errors(pattern: Pattern) -> list:
    return [x for x in validate(pattern, warnings=False) if x.severity == "error"]


def make_edits(
    design: Any,
    rng: int | random.Random | np.random.Generator = 0,
    k: int = 1,
    body: Mapping | None = None,
    build: Callable[..., Pattern] = build_garment,
    source_pattern: Pattern | None = None,
    source_measures: Measures | None = None,
) -> list[EditPair]:
    """Up to ``k`` edit pairs of ``design`` with distinct modifications.

    Rules come in a seeded weighted order (:func:`_order`); the first
    modification of each rule whose edited design builds on ``body``, validates
    without errors, changes the pattern and shows as its text says
    (:func:`_invisible`) gives a pair, one rule after the other, so the pairs
    are of distinct rules; where fewer than ``k`` rules give one, further
    modifications of the rules used fill up. Texts state measured amounts and
    length words (``source_pattern``, or the design built here; without a
    source pattern they leave them out). Raises :class:`EditError` naming each
    failed attempt when no pair comes out; fewer than ``k`` pairs are returned
    where no more work.
    """
    if k < 1:
        raise ValueError(f"k must be at least 1, got {k}")
    r = _rng(rng)
    f = _flat(design)
    mods = [m for m in MODIFICATIONS if not isinstance(_changes(f, m), str)]
    if not mods:
        raise EditError("no modification applies to this design")
    if source_pattern is None:
        try:
            source_pattern = build(_space().nest(f), body)
        except GarmentError:
            source_pattern = None
    # measured when a rule's text needs it (or given: the caller's own measures)
    measured_source: list[Measures] = [] if source_measures is None else [source_measures]

    def before() -> Measures | None:
        if source_pattern is None:
            return None
        if not measured_source:
            measured_source.append(measure(source_pattern, body))
        return measured_source[0]

    source_values = _space().nest(f)
    reasons: list[tuple[str, str]] = []
    pairs: list[EditPair] = []

    def attempt(m: Modification) -> EditPair | None:
        edited = _edited(f, m)
        values = _space().nest(edited)
        if any(p.edited == values for p in pairs):
            reasons.append((m.name, "the same edited design as an earlier pair"))
            return None
        try:
            pattern = build(values, body)
        except GarmentError as err:
            reasons.append((m.name, err.reason))
            return None
        # the package's builder has validated already (it rejects patterns with errors)
        errors = [] if build is build_garment else _errors(pattern)
        if errors:
            reasons.append((m.name, f"invalid pattern: {errors[0].code} {errors[0].message}"))
            return None
        if source_pattern is not None and not differences(source_pattern, pattern):
            reasons.append((m.name, "unchanged: the edited pattern equals the source pattern"))
            return None
        g = (
            _measured(m, source_pattern, pattern, body, before())
            if m.rule in _MEASURED_RULES
            else _UNMEASURED
        )
        why = _invisible(m, source_pattern, pattern, g) if source_pattern is not None else None
        if why:
            reasons.append((m.name, f"not visible: {why}"))
            return None
        forward, reverse = _texts(f, edited, m, r, g)
        return EditPair(m.rule, m, source_values, values, pattern, forward, reverse)

    rest: list[list[Modification]] = []
    for group in _order(mods, r):
        if len(pairs) >= k:
            break
        for i, m in enumerate(group):
            pair = attempt(m)
            if pair is not None:
                pairs.append(pair)
                rest.append(group[i + 1 :])
                break
    for group in rest:  # fewer rules than k: more modifications of the rules used
        for m in group:
            if len(pairs) >= k:
                break
            pair = attempt(m)
            if pair is not None:
                pairs.append(pair)
    if pairs:
        return pairs
    shown = "; ".join(f"{name} ({why})" for name, why in reasons[:6])
    more = f"; and {len(reasons) - 6} more" if len(reasons) > 6 else ""
    raise EditError(f"no edit of this design builds: {shown}{more}", reasons)


def make_edit(
    design: Any,
    rng: int | random.Random | np.random.Generator = 0,
    body: Mapping | None = None,
    build: Callable[..., Pattern] = build_garment,
    source_pattern: Pattern | None = None,
) -> EditPair:
    """An edit pair for ``design``: :func:`make_edits` with ``k=1``.

    ``source_pattern``: the design's own pattern, where the caller has it (else
    it is built here, to measure); an edit that leaves the given pattern
    unchanged is skipped (GarmentCode clamps some values, e.g. a sleeve
    shortened below 5 cm by its cuff stays 5 cm long).
    """
    return make_edits(design, rng, 1, body, build, source_pattern)[0]


def rule_counts(
    designs: Iterable[Any],
    seed: int = 0,
    body: Mapping | None = None,
    build: Callable[..., Pattern] = build_garment,
) -> dict[str, int]:
    """How many of ``designs`` ``make_edit`` pairs under each rule (design ``i``
    seeded with ``seed * 1_000_003 + i``), plus ``"unpaired"``; sorted by count."""
    counts = dict.fromkeys([*RULES, "unpaired"], 0)
    for i, d in enumerate(designs):
        try:
            counts[make_edit(d, seed * 1_000_003 + i, body, build).rule] += 1
        except EditError:
            counts["unpaired"] += 1
    return dict(sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])))


def applicable_counts(designs: Iterable[Any]) -> dict[str, int]:
    """For each rule, how many of ``designs`` it applies to (with no build)."""
    counts = dict.fromkeys(RULES, 0)
    for d in designs:
        for rule in {m.rule for m in applicable(d)}:
            counts[rule] += 1
    return counts


def rule_weights(designs: Iterable[Any]) -> dict[str, float]:
    """Each rule's weight for :data:`RULE_WEIGHTS`: the number of ``designs`` with
    a modification over the number the rule applies to (rules that apply to
    none get the largest weight found), to two decimals."""
    sets = [{m.rule for m in applicable(d)} for d in designs]
    sets = [s for s in sets if s]
    counts = dict.fromkeys(RULES, 0)
    for s in sets:
        for r in s:
            counts[r] += 1
    out = {r: len(sets) / n for r, n in counts.items() if n}
    top = max(out.values(), default=1.0)
    return {r: round(out.get(r, top), 2) for r in RULES}
