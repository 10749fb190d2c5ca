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
``instructions(design, modification, rng) -> (forward, reverse)``
    The two instruction sentences.
``make_edit(design, rng, body=None, build=build, source_pattern=None) -> EditPair``
    Tries the applicable modifications in a seeded random order (rules in a
    shuffled order, so each applicable rule is as likely as any other; the
    modifications of a rule shuffled within it) until the edited design builds
    and ``aipparel.pattern.validate`` finds no error (the package's builder
    validates its patterns itself, so only another ``build`` is validated
    again). Given the design's own ``source_pattern``, it also skips edits
    that leave the pattern unchanged. Raises :class:`EditError` naming each
    attempt's reason when none works.
``rule_counts(designs, seed=0, body=None, build=build) -> dict[str, int]``
    How often ``make_edit`` picks each rule over ``designs`` (design ``i`` uses
    the seed ``seed * 1_000_003 + i``); designs that get no pair count under
    ``"unpaired"``. ``applicable_counts(designs)`` counts, per rule, the designs
    it applies to.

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

from aipparel.data.rules import (
    BACKS,
    CUFFS,
    NECKLINES,
    PANTS_LENGTHS,
    SKIRT_LENGTHS,
    SKIRT_NOUNS,
    SLEEVE_LENGTHS,
    SLIT,
    WIDE_BAND,
    band,
    with_article,
)
from aipparel.garments import DesignError, DesignSpace, GarmentError, make_body
from aipparel.garments import build as build_garment
from aipparel.pattern import Pattern, differences, validate

__all__ = [
    "LENGTH_STEP",
    "MIN_SHARE",
    "MODIFICATIONS",
    "RULES",
    "EditError",
    "EditPair",
    "Modification",
    "applicable",
    "applicable_counts",
    "apply",
    "changes",
    "instructions",
    "make_edit",
    "rule_counts",
]

LENGTH_STEP = 0.5  # lengths change by 50% of the garment's length, up or down
MIN_SHARE = 0.5  # a clipped length change must keep this share of the intended one
SLIT_ADDED = 0.4  # pencil-skirt slit depth when a slit is added (fraction of the length)
PANEL_STEP = 2  # panels added to / removed from a paneled skirt
DIGITS = 4  # edited continuous values are rounded to this many decimals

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


def _pants_noun(f: Mapping) -> tuple[str, ...]:
    word = band(f["pants.length"], PANTS_LENGTHS)
    return ("shorts",) if word in ("short", "knee-length") else ("trousers", "pants")


_SLEEVE_BANDS = {
    "cap": "cap sleeves",
    "short": "short sleeves",
    "elbow-length": "elbow-length sleeves",
    "three-quarter": "three-quarter sleeves",
    "long": "long sleeves",
}


def _sleeve_band(f: Mapping) -> str | None:
    """The sleeves' length words ("short sleeves") if all sleeves share them."""
    sides = _sleeved_sides(f)
    words = {band(f[p + "sleeve.length"], SLEEVE_LENGTHS) for p in sides}
    if len(words) != 1:
        return None
    phrase = _SLEEVE_BANDS[words.pop()]
    return phrase if _n_sleeves(f) > 1 else phrase.replace("sleeves", "sleeve")


def _length_say(nouns: tuple[str, ...], longer: bool, pct: int, bands: tuple) -> _Say:
    """Verb and noun phrases for a length change of the part called ``nouns``.

    ``bands``: (words before, words after) naming the length class, or empty.
    """
    comp = "longer" if longer else "shorter"
    actions, wishes = [], []
    for noun in nouns:
        the = f"the {noun}"
        actions += [f"make {the} {comp}", f"make {the} about {pct}% {comp}"]
        if longer:
            actions += [f"lengthen {the}", f"add length to {the}", f"extend {the}"]
        else:
            actions += [f"shorten {the}", f"cut {the} shorter", f"take up the hem of {the}"]
        wish = f"{comp} {noun}" if _plural(noun) else f"a {comp} {noun}"
        wishes += [wish, f"{wish}, about {pct}% {comp} than now"]
    if bands:
        before, after = bands
        actions.append(f"turn the {before} into {after if _plural(after) else _a(after)}")
        wishes.append(after if _plural(after) else _a(after))
    return _Say(tuple(actions), tuple(wishes))


def _pct(before: float, after: float) -> int:
    change = abs(after / before - 1) * 100 if before else 50
    return max(5, int(round(change / 5) * 5))


def _sleeve_length_say(b: Mapping, a: Mapping, m: Modification) -> tuple[_Say, _Say]:
    p = _sleeved_sides(b)[0] + "sleeve.length"
    noun = ("sleeves",) if _n_sleeves(b) > 1 else ("sleeve",)
    fwd_pct = _pct(b[p], a[p])
    rev_pct = _pct(a[p], b[p])
    bands = (_sleeve_band(b), _sleeve_band(a))
    bands = bands if None not in bands and bands[0] != bands[1] else ()
    longer = m.change == "longer"
    return (
        _length_say(noun, longer, fwd_pct, bands),
        _length_say(noun, not longer, rev_pct, bands[::-1]),
    )


def _pants_length_say(b: Mapping, a: Mapping, m: Modification) -> tuple[_Say, _Say]:
    longer = m.change == "longer"
    fwd = _length_say(_pants_noun(b), longer, _pct(b["pants.length"], a["pants.length"]), ())
    rev = _length_say(_pants_noun(a), not longer, _pct(a["pants.length"], b["pants.length"]), ())
    return fwd, rev


def _skirt_length_say(b: Mapping, a: Mapping, m: Modification) -> tuple[_Say, _Say]:
    path = _skirt_length_path(b)
    lb, la = _skirt_cm(b, path, b[path]), _skirt_cm(a, path, a[path])
    wb, wa = band(b[path], SKIRT_LENGTHS), band(a[path], SKIRT_LENGTHS)
    nouns = _skirt_nouns(b)
    bands = (f"{wb} {nouns[0]}", f"{wa} {nouns[0]}") if wb != wa else ()
    longer = m.change == "longer"
    return (
        _length_say(nouns, longer, _pct(lb, la), bands),
        _length_say(nouns, not longer, _pct(la, lb), bands[::-1]),
    )


def _top_length_say(b: Mapping, a: Mapping, m: Modification) -> tuple[_Say, _Say]:
    nouns = ("bodice", "top part") if b["meta.bottom"] else ("shirt", "top")
    longer = m.change == "longer"
    return (
        _length_say(nouns, longer, _pct(b["shirt.length"], a["shirt.length"]), ()),
        _length_say(nouns, not longer, _pct(a["shirt.length"], b["shirt.length"]), ()),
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


def _collar_say(b: Mapping, a: Mapping, m: Modification) -> tuple[_Say, _Say]:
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


def _left_difference(f: Mapping) -> _Say:
    """How an asymmetric top's left half differs, as an edit of a symmetric top."""
    if _fitted(f) and f["left.shirt.strapless"] and not f["shirt.strapless"]:
        if not f["sleeve.sleeveless"]:  # the left sleeve goes with the strap
            return _Say(
                (
                    "remove the left shoulder strap and the left sleeve",
                    "make it a one-shoulder top with a single sleeve on the right",
                    "drop the strap and the sleeve on the left side",
                ),
                ("a one-shoulder cut with one sleeve", "only the right strap and sleeve"),
            )
        return _Say(
            (
                "remove the left shoulder strap",
                "make it a one-shoulder top",
                "drop the strap on the left side",
            ),
            ("a one-shoulder cut", "only the right shoulder strap"),
        )
    if f["left.sleeve.sleeveless"] and not f["sleeve.sleeveless"]:
        return _Say(
            ("remove the left sleeve", "keep only the right sleeve", "take off the left sleeve"),
            ("a single sleeve on the right", "only one sleeve"),
        )
    if not f["left.sleeve.sleeveless"] and f["sleeve.sleeveless"]:
        return _Say(
            ("add a sleeve on the left side only", "give only the left half a sleeve"),
            ("a single sleeve on the left",),
        )
    if f["left.collar.f_collar"] != f["collar.f_collar"]:
        left = NECKLINES[f["left.collar.f_collar"]][0]
        right = NECKLINES[f["collar.f_collar"]][0]
        return _Say(
            (
                f"cut the left half of the neckline as {_a(left)} and keep the right {right}",
                f"make the top asymmetric with {_a(left)} on the left side",
            ),
            (f"{_a(left)} on the left and {_a(right)} on the right",),
        )
    return _Say(
        (
            "make the left half different from the right",
            "make the top asymmetric",
            "cut the left half differently from the right",
        ),
        ("an asymmetric top", "mismatched left and right halves"),
    )


_SYMMETRIC = _Say(
    (
        "make the top symmetric",
        "make the left half match the right half",
        "mirror the right half onto the left",
        "make both halves of the top the same",
    ),
    ("a symmetric top", "matching left and right halves"),
)


def _symmetry_say(b: Mapping, a: Mapping, m: Modification) -> tuple[_Say, _Say]:
    if m.change == "asymmetric -> symmetric":
        return _SYMMETRIC, _left_difference(b)
    return _left_difference(a), _SYMMETRIC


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


def _sleeve_extras(f: Mapping) -> str:
    """ " with band cuffs" when the sleeves have cuffs, else ""."""
    sides = _sleeved_sides(f)
    cuff = _common(f, sides, "sleeve.cuff.type") if sides else None
    return f" with {CUFFS[cuff][1][0]}" if cuff not in (None, _MIXED) else ""


def _sleeves_phrase(f: Mapping) -> str:
    """The sleeves of ``f`` as a noun phrase: "long sleeves with band cuffs", "a
    short sleeve" (one sleeve)."""
    what = _sleeve_band(f) or "sleeves"
    if _n_sleeves(f) == 1:
        what = _a(what.replace("sleeves", "sleeve"))
    return what + _sleeve_extras(f)


def _add_sleeves_say(f: Mapping) -> _Say:
    """Sleeves (as ``f`` has them) added to the sleeveless version of ``f``."""
    what = _sleeves_phrase(f)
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


def _sleeves_say(b: Mapping, a: Mapping, m: Modification) -> tuple[_Say, _Say]:
    if m.change == "sleeveless -> sleeves":
        return _add_sleeves_say(a), _remove_sleeves_say(a)
    return _remove_sleeves_say(b), _add_sleeves_say(b)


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


def _strap_extras(f: Mapping, article: bool = True) -> list[str]:
    """What a strapped fitted top ``f`` has above the bust: its neckline or collar,
    and its sleeves (["a V-neckline", "short sleeves"])."""
    key = _collar_key(f, f["collar.component.style"])
    first = _COLLARS[key][0] if key else NECKLINES[f["collar.f_collar"]][0]
    parts = [_a(first) if article else first]
    if not f["sleeve.sleeveless"]:
        parts.append(_sleeves_phrase(f))
    return parts


def _strapless_say(b: Mapping, a: Mapping, m: Modification) -> tuple[_Say, _Say]:
    strapped = b if m.change == "straps -> strapless" else a
    extras = _join(_strap_extras(strapped))
    off = _Say(
        (
            "make the bodice strapless",
            "remove the shoulder straps",
            f"make it strapless, dropping the {_join(_strap_extras(strapped, article=False))}",
            "cut the top straight across the bust without straps",
        ),
        ("a strapless bodice", "a strapless top edge instead of shoulder straps"),
    )
    on = _Say(
        (
            f"add shoulder straps with {extras}",
            f"give the bodice {_join(['shoulder straps', *_strap_extras(strapped)])}",
            f"extend the bodice over the shoulders with {extras}",
        ),
        (f"shoulder straps with {extras}",),
    )
    return (off, on) if m.change == "straps -> strapless" else (on, off)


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


def _sleeve_cuff_say(b: Mapping, a: Mapping, m: Modification) -> tuple[_Say, _Say]:
    where = ("the sleeves", "the sleeve ends") if _n_sleeves(b) > 1 else ("the sleeve",)
    return _cuff_say(m, where)


def _pants_cuff_say(b: Mapping, a: Mapping, m: Modification) -> tuple[_Say, _Say]:
    noun = _pants_noun(b)[0]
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


def _waistband_say(b: Mapping, a: Mapping, m: Modification) -> tuple[_Say, _Say]:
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


def _godet_say(b: Mapping, a: Mapping, m: Modification) -> tuple[_Say, _Say]:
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


def _slit_say(b: Mapping, a: Mapping, m: Modification) -> tuple[_Say, _Say]:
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


def _cutout_say(b: Mapping, a: Mapping, m: Modification) -> tuple[_Say, _Say]:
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


def _tiers_say(b: Mapping, a: Mapping, m: Modification) -> tuple[_Say, _Say]:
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


def _panels_say(b: Mapping, a: Mapping, m: Modification) -> tuple[_Say, _Say]:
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
        lambda b, a, m: _neckline_say(b, a, m, back=False),
        _mods("front_neckline", _pairs(SHAPES), _both_halves("collar.f_collar")),
    ),
    "back_neckline": _Rule(
        lambda f, m: _neckline_changes(f, m, back=True),
        lambda b, a, m: _neckline_say(b, a, m, back=True),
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


def _texts(b: Mapping, a: Mapping, m: Modification, rng: random.Random) -> tuple[str, str]:
    fwd, rev = _TABLE[m.rule].say(b, a, m)
    return _sentence(fwd, rng), _sentence(rev, rng)


def instructions(
    design: Any, modification: Modification, rng: int | random.Random | np.random.Generator = 0
) -> tuple[str, str]:
    """The forward and reverse instruction of ``modification`` on ``design``."""
    f = _flat(design)
    return _texts(f, _edited(f, modification), modification, _rng(rng))


def _order(mods: list[Modification], rng: random.Random) -> list[Modification]:
    """Rules in a shuffled order, each rule's modifications shuffled within it."""
    by_rule: dict[str, list[Modification]] = {}
    for m in mods:
        by_rule.setdefault(m.rule, []).append(m)
    rules = list(by_rule)
    rng.shuffle(rules)
    out = []
    for r in rules:
        group = by_rule[r]
        rng.shuffle(group)
        out += group
    return out


def _errors(pattern: Pattern) -> list:
    return [x for x in validate(pattern, warnings=False) if x.severity == "error"]


def make_edit(
    design: Any,
    rng: int | random.Random | np.random.Generator = 0,
    body: Mapping | None = None,
    build: Callable[..., Pattern] = build_garment,
    source_pattern: Pattern | None = None,
) -> EditPair:
    """An edit pair for ``design``: the first modification, in a seeded random
    order, whose edited design builds on ``body`` and validates without errors.

    ``source_pattern``: the design's own pattern, where the caller has it; an
    edit that leaves it unchanged is then skipped (GarmentCode clamps some
    values, e.g. a sleeve shortened below 5 cm by its cuff stays 5 cm long).
    """
    r = _rng(rng)
    f = _flat(design)
    mods = [m for m in MODIFICATIONS if not isinstance(_changes(f, m), str)]
    if not mods:
        raise EditError("no modification applies to this design")
    reasons: list[tuple[str, str]] = []
    for m in _order(mods, r):
        edited = _edited(f, m)
        values = _space().nest(edited)
        try:
            pattern = build(values, body)
        except GarmentError as err:
            reasons.append((m.name, err.reason))
            continue
        # the package's builder has validated already (it rejects patterns with errors)
        errors = [] if build is build_garment else _errors(pattern)
        if errors:
            reasons.append((m.name, f"invalid pattern: {errors[0].code} {errors[0].message}"))
            continue
        if source_pattern is not None and not differences(source_pattern, pattern):
            reasons.append((m.name, "unchanged: the edited pattern equals the source pattern"))
            continue
        forward, reverse = _texts(f, edited, m, r)
        return EditPair(m.rule, m, _space().nest(f), values, pattern, forward, reverse)
    shown = "; ".join(f"{name} ({why})" for name, why in reasons[:6])
    more = f"; and {len(reasons) - 6} more" if len(reasons) > 6 else ""
    raise EditError(f"no edit of this design builds: {shown}{more}", reasons)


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
