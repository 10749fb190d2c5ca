"""Descriptions the way people write them: many names, many shapes of sentence.

A user types "loose short-sleeved tee with a round neck", "I need a pattern for
a midi skirt with godets", or a catalogue line; a dataset whose every caption
lists every attribute in one style teaches a model none of that. This module
turns a garment's traits (:mod:`aipparel.data.rules`, all measured on the
pattern) into one description in a drawn *style*:

- ``complete``: every trait, part by part, in varied sentence frames;
- ``listing``: a catalogue line, the name then its features;
- ``partial``: the garment's everyday name and two or three salient traits, as
  users write;
- ``request``: a partial description inside a request ("can you make me ...");
- ``construction``: a short description and how the panels are sewn together
  (read from the pattern's seams).

Everyday names depend on the garment as measured: a loose top with short or
cap sleeves may be a "tee", a cropped loose one a "crop top", full-length
trousers are also "pants" or "slacks", shorts that reach the knee "bermudas", a
floor-length dress a "gown" (:func:`names`). Trait phrases get everyday
synonyms ("V-neck", "crew neck" for a plain round neck, "3/4 sleeves",
"short-sleeved"). Spelling is British or American per description, casing and
punctuation as people type (all lower case, no full stop, a trailing "!").

Every phrase says exactly what its trait says, so the data checker
(:mod:`aipparel.data.check`) can re-read each claim; :class:`Phrased` keeps the
keywords a description mentions and its style.
"""

from __future__ import annotations

import random
import re
from collections.abc import Mapping
from dataclasses import dataclass

from aipparel.data.rules import Trait, with_article

__all__ = ["STYLES", "Phrased", "construction", "describe", "names"]

STYLES = ("complete", "listing", "partial", "request", "construction")
STYLE_WEIGHTS = (0.3, 0.15, 0.25, 0.2, 0.1)


@dataclass(frozen=True)
class Phrased:
    """A description, its style and the trait keywords it mentions."""

    text: str
    style: str
    mentioned: tuple[str, ...]
    spelling: str  # "british" / "american"


# --------------------------------------------------------------------------- names


def names(facts: Mapping, traits: list[Trait]) -> tuple[str, ...]:
    """Everyday names of the garment (singular or plural noun phrases), the most
    neutral first; each true of the measured garment."""
    kw = {t.keyword for t in traits}
    upper, bottom = facts.get("upper"), facts.get("bottom")
    sleeves = facts.get("sleeves")
    length = facts.get("bottom_band")
    fitted = facts.get("fitted")
    hood = "hood" in kw
    out: list[str] = []
    if upper and bottom == "Pants":
        out += ["jumpsuit", "one-piece", "all-in-one"]
        if length in ("short", "knee-length"):
            out += ["playsuit", "romper"]
        return tuple(out)
    if upper and bottom:
        out += ["dress", "frock"]
        if length in ("maxi", "floor-length"):
            out += ["gown", "long dress", "maxi dress" if length == "maxi" else "floor-length dress"]
            if fitted and kw & {"full flare", "very full flare", "flared"}:
                out.append("ball gown")
        if length == "midi":
            out += ["midi dress", "mid-length dress"]
        if length in ("mini", "micro-mini"):
            out += ["mini dress", "short dress"]
        if length == "knee-length":
            out += ["knee-length dress"]
        if (facts.get("strapless") or sleeves is None) and length in (
            "mini",
            "knee-length",
            "midi",
        ):
            out.append("sundress")
        if fitted and bottom == "PencilSkirt":
            out += ["sheath dress", "pencil dress"]
        if bottom == "SkirtLevels":
            out.append("tiered dress")
        if fitted and bottom in ("SkirtCircle", "AsymmSkirtCircle") and length in (
            "mini",
            "knee-length",
        ):
            out.append("skater dress")
        if hood:
            out.append("hooded dress")
        return tuple(out)
    if upper:
        shirt_length = facts.get("shirt_length")
        if fitted:
            out += ["fitted top", "bodice", "close-fitting top"]
            if facts.get("strapless"):
                out += ["strapless top", "bustier top", "tube top", "bandeau top"]
        else:
            if shirt_length == "dress-length":
                return ("shirt dress", "long shirt", "dress-length top", "shift")
            if shirt_length == "tunic-length":
                out += ["tunic", "long top", "tunic top"]
            elif shirt_length == "cropped":
                out += ["crop top", "cropped top"]
            else:
                out += ["top", "shirt"]
            if sleeves in ("short", "cap") and not hood and shirt_length != "tunic-length":
                out += ["tee", "t-shirt", "T-shirt"]
            if sleeves is None and not facts.get("strapless"):
                out += ["tank top", "sleeveless top", "vest top"]
            if sleeves in ("long", "three-quarter", "elbow-length"):
                out += ["blouse", "shirt"]
            if hood and sleeves in ("long", "three-quarter"):
                out += ["hoodie", "hooded top"]
        if "turtleneck" in kw:
            out += ["turtleneck top", "polo-neck top"]
        return tuple(dict.fromkeys(out))
    if bottom == "Pants":
        if length == "short":
            return ("shorts", "short shorts", "hot pants")
        if length == "knee-length":
            return ("shorts", "knee-length shorts", "bermuda shorts", "bermudas")
        if length == "cropped":
            out += ["cropped trousers", "cropped pants", "capri pants", "capris", "pedal pushers"]
        else:
            out += ["trousers", "pants", "slacks"]
        if "wide legs" in kw:
            out += ["wide-leg trousers", "wide-leg pants"]
            if length == "full-length":
                out.append("palazzo pants")
            if length == "cropped":
                out.append("culottes")
        if "flared legs" in kw:
            out += ["flares", "bell-bottoms"]
        return tuple(out)
    if bottom:
        out += ["skirt"]
        if length in ("mini", "micro-mini"):
            out += ["mini skirt", "miniskirt", "short skirt"]
        if length == "midi":
            out += ["midi skirt", "mid-length skirt"]
        if length in ("maxi", "floor-length"):
            out += ["long skirt", "maxi skirt" if length == "maxi" else "floor-length skirt"]
        if bottom in ("SkirtCircle",) and length in ("mini", "knee-length"):
            out.append("skater skirt")
        return tuple(out)
    return ("waistband",)


# --------------------------------------------------------------------------- synonyms

#: everyday phrasings of trait keywords, beside the traits' own phrases
_SYNONYMS: dict[str, tuple[str, ...]] = {
    "round neckline": ("round neck", "crew neck", "crew neckline", "rounded neck"),
    "V-neckline": ("V-neck", "v-neck", "V neck", "vee neckline", "V-shaped neck"),
    "square neckline": ("square neck", "squared-off neckline"),
    "scoop neckline": ("scoop neck", "scooped neckline"),
    "trapezoid neckline": ("trapezoid neck", "angular trapezoid neckline"),
    "curvy neckline": ("curvy neck", "wavy neckline"),
    "sweetheart-curve neckline": ("sweetheart-style neckline", "sweetheart curve at the neck"),
    "sleeveless": ("no sleeves", "bare arms", "a sleeveless cut"),
    "cap sleeves": ("cap sleeves", "tiny cap sleeves", "cap-sleeved"),
    "short sleeves": ("short sleeves", "short-sleeved", "short sleeve", "short-sleeve"),
    "elbow-length sleeves": ("elbow-length sleeves", "half sleeves", "sleeves to the elbow"),
    "three-quarter sleeves": ("3/4 sleeves", "three-quarter-length sleeves", "bracelet sleeves"),
    "long sleeves": ("long sleeves", "long-sleeved", "full-length sleeves", "long sleeve"),
    "hood": ("hood", "attached hood", "sewn-on hood"),
    "turtleneck": ("turtleneck", "turtle neck", "polo neck", "roll neck"),
    "lapel collar": ("lapels", "lapel collar", "notch-style lapels"),
    "standing lapel collar": ("standing lapels", "stand-up lapel collar"),
    "loose fit": ("loose fit", "relaxed fit", "oversized fit", "roomy cut", "boxy fit"),
    "fitted bodice": ("fitted bodice", "darted bodice", "close-fitting bodice", "shaped bodice"),
    "strapless": ("a strapless neckline", "bare shoulders", "a strapless top edge"),
    "band cuffs": ("band cuffs", "cuffed sleeves", "straight cuffs"),
    "flared cuffs": ("flared cuffs", "ruffled cuffs", "frilly cuffs"),
    "banded flared cuffs": ("banded ruffle cuffs", "cuff bands with a flare"),
    "bell sleeves": ("bell sleeves", "flared sleeves", "trumpet sleeves"),
    "tapered sleeves": ("tapered sleeves", "slim sleeves", "narrow sleeves"),
    "gathered sleeve caps": ("puff sleeves", "puffed shoulders", "gathered sleeve heads"),
    "A-line": ("A-line", "A-line shape", "A-line cut"),
    "gathered waist": ("gathered waist", "gathered at the waist", "waist gathers"),
    "wide legs": ("wide legs", "wide-leg", "roomy legs"),
    "flared legs": ("flared legs", "flares at the hem", "bell-bottom legs"),
    "tapered legs": ("tapered legs", "slim-fit legs", "legs that narrow to the ankle"),
    "low rise": ("low rise", "low-rise", "low waist", "hip-hugging waist"),
}
_LENGTH_WORDS: dict[str, tuple[str, ...]] = {
    "micro-mini": ("micro-mini", "very short", "micro"),
    "mini": ("mini", "short", "above-the-knee", "thigh-length"),
    "knee-length": ("knee-length", "knee length", "knee-grazing", "knee-skimming"),
    "midi": ("midi", "mid-calf", "calf-length", "below-the-knee"),
    "maxi": ("maxi", "ankle-length", "ankle-grazing", "long"),
    "floor-length": ("floor-length", "floor-sweeping", "full-length", "long"),
}
_SLEEVE_ADJ = {
    "cap": ("cap-sleeved", "cap-sleeve"),
    "short": ("short-sleeved", "short-sleeve", "short sleeve"),
    "elbow-length": ("elbow-sleeved", "half-sleeved", "elbow-length-sleeve"),
    "three-quarter": ("three-quarter-sleeved", "3/4-sleeve", "three-quarter-sleeve"),
    "long": ("long-sleeved", "long-sleeve", "long sleeve"),
}

_BRITISH_AMERICAN = (
    ("trousers", "pants"),
    ("favourite", "favorite"),
    ("centre", "center"),
    ("colour", "color"),
    ("theatre", "theater"),
    ("travelling", "traveling"),
    ("jewellery", "jewelry"),
    ("neighbour", "neighbor"),
    ("organise", "organize"),
    ("personalise", "personalize"),
    ("autumn", "fall"),
    ("holiday", "vacation"),
    ("flat", "apartment"),
    ("metres", "meters"),
    ("tailored", "tailored"),
)


def _spell(text: str, spelling: str) -> str:
    if spelling == "british":
        return text
    for gb, us in _BRITISH_AMERICAN[1:]:
        text = re.sub(rf"\b{gb}\b", us, text)
    return text


def _say(trait: Trait, rng: random.Random, synonyms: bool = True) -> str:
    """One phrase of a trait: its own phrases or an everyday synonym."""
    options = list(trait.phrases)
    if synonyms:
        base = trait.keyword
        for suffix in (" on the left", " on the right"):
            base = base.removesuffix(suffix)
        extra = _SYNONYMS.get(base, ())
        if trait.keyword != base:
            side = trait.keyword.split()[-1]
            extra = tuple(f"{e} on the {side}" for e in extra if not e.endswith("ed"))
        options += [e for e in extra if not e.endswith(("-sleeved", "hooded"))]
    return rng.choice(options)


# --------------------------------------------------------------------------- styles


def _join(items: list[str], rng: random.Random) -> str:
    if len(items) == 1:
        return items[0]
    last = rng.choice((" and ", ", and ", " & ")) if len(items) > 2 else " and "
    return ", ".join(items[:-1]) + last + items[-1]


def _plural(phrase: str) -> bool:
    head = re.split(r",| with | on | at | to ", phrase)[0].split()
    if not head:
        return False
    word = head[-1].lower()
    return word.endswith(("s", "ies")) and not word.endswith(("ss", "dress", "us")) or word in (
        "jeans",
    )


def _a(phrase: str) -> str:
    if _plural(phrase) or phrase.startswith(("no ", "bare ", "a ", "an ", "one ", "just ", "only ")):
        return phrase
    return with_article(phrase)


_PART_NOUNS = {
    "top": ("top", "upper part", "bodice area", "body"),
    "neck": ("neckline", "neck", "collar area"),
    "sleeve": ("sleeve area", "armhole area", "shoulder line"),
    "waist": ("waist", "waistline"),
    "bottom": ("lower part", "bottom half", "lower section"),
}
_OPEN = (
    "This is {a_name}.",
    "Here is {a_name}.",
    "{A_name}.",
    "The pattern makes {a_name}.",
    "A sewing pattern for {a_name}.",
    "Meet {a_name}.",
    "It's {a_name}.",
    "This design is {a_name}.",
    "What you see is {a_name}.",
    "Pattern: {a_name}.",
)
_PART_FRAMES = (
    "The {noun} has {list}.",
    "At the {noun} there {be} {list}.",
    "It comes with {list}.",
    "It features {list}.",
    "You get {list}.",
    "There {be} {list} at the {noun}.",
    "{List} finish the {noun}.",
    "The {noun} is cut with {list}.",
    "Look for {list}.",
    "It is made with {list}.",
    "Expect {list}.",
    "Details: {list}.",
    "{List} complete{s} the look.",
    "The {noun} shows {list}.",
)
_REQUESTS = (
    "Can you make me {a_desc}?",
    "could you design {a_desc}",
    "I need a pattern for {a_desc}.",
    "i want {a_desc}",
    "Looking for {a_desc}.",
    "looking for {a_desc}, any ideas?",
    "Make {a_desc}, please.",
    "Please create {a_desc}.",
    "I'd like {a_desc}.",
    "Generate {a_desc}.",
    "Do you have {a_desc}?",
    "sewing pattern for {a_desc}",
    "My dream outfit: {a_desc}.",
    "Help me sew {a_desc}.",
    "Draft {a_desc} for me.",
    "I'm after {a_desc}.",
    "Searching for {a_desc}!",
    "need {a_desc} asap",
)
_PARTIAL_JOIN = (" with ", ", ", " that has ", " featuring ", " and ")


def _salient(traits: list[Trait], rng: random.Random, k: int) -> list[Trait]:
    """Up to ``k`` traits people would name first: sleeves, neckline or collar,
    length-bearing heads are said by the name; then features."""
    order = {"sleeve": 0, "neck": 1, "bottom": 2, "top": 3, "waist": 4}
    pool = [t for t in traits if not t.head]
    pool.sort(key=lambda t: (order.get(t.part, 5), rng.random()))
    firsts = [t for t in pool if order.get(t.part) in (0, 1)][:2]
    rest = [t for t in pool if t not in firsts]
    rng.shuffle(rest)
    return (firsts + rest)[:k]


def _name_phrase(
    name: str, facts: Mapping, traits: list[Trait], rng: random.Random
) -> tuple[str, set[str]]:
    """The garment's name with, at times, a length or sleeve adjective before it."""
    said: set[str] = set()
    adjectives = []
    band = facts.get("bottom_band")
    n = name.lower()
    length_free = not any(w in n for w in ("mini", "midi", "maxi", "knee", "long", "short", "gown", "length", "mid-", "bermuda", "capri", "cropped", "crop", "tunic", "hot pants", "pedal"))
    if band in _LENGTH_WORDS and facts.get("bottom") != "Pants" and length_free and rng.random() < 0.7:
        adjectives.append(rng.choice(_LENGTH_WORDS[band]))
        said.add(band)
    sleeves = facts.get("sleeves")
    single = any(t.keyword == "single sleeve" for t in traits)
    sided = any(t.keyword.endswith(("on the left", "on the right")) and "sleeve" in t.keyword for t in traits)
    if (
        facts.get("upper")
        and sleeves in _SLEEVE_ADJ
        and not single
        and not sided
        and "tee" not in n
        and rng.random() < 0.6
    ):
        adjectives.append(rng.choice(_SLEEVE_ADJ[sleeves]))
        said.update(t.keyword for t in traits if t.part == "sleeve" and t.keyword.endswith("sleeves") and t.keyword.split()[0] in (sleeves, "cap"))
    if facts.get("loose") and rng.random() < 0.5:
        adjectives.insert(0, rng.choice(("loose", "relaxed", "oversized", "roomy")))
        said.add("loose fit")
    if facts.get("upper") and facts.get("sleeves") is None and not facts.get("strapless") and not single and rng.random() < 0.3 and "sleeveless" not in n and "tank" not in n:
        adjectives.append("sleeveless")
        said.add("sleeveless")
    if facts.get("strapless") and "strapless" not in n and rng.random() < 0.5:
        adjectives.append("strapless")
        said.add("strapless")
    return " ".join([*adjectives, name]), said


def _complete(title: str, name: str, traits: list[Trait], rng: random.Random) -> tuple[str, set]:
    a_name = _a(rng.choice((title, title, name)))
    opening = rng.choice(_OPEN).format(a_name=a_name, A_name=a_name[:1].upper() + a_name[1:])
    parts = [p for p in _PART_NOUNS if any(t.part == p and not t.head for t in traits)]
    if rng.random() < 0.5:
        rng.shuffle(parts)
    sentences = [opening]
    mentioned = {t.keyword for t in traits if t.head}
    for part in parts:
        items = [t for t in traits if t.part == part and not t.head]
        phrases = [_a(_say(t, rng)) for t in items]
        mentioned.update(t.keyword for t in items)
        rng.shuffle(phrases)
        text = _join(phrases, rng)
        frame = rng.choice(_PART_FRAMES)
        plural = len(phrases) > 1 or _plural(phrases[0])
        sentences.append(
            frame.format(
                noun=rng.choice(_PART_NOUNS[part]),
                list=text,
                List=text[:1].upper() + text[1:],
                be="are" if plural else "is",
                s="" if plural else "s",
            )
        )
    return " ".join(sentences), mentioned


def _listing(title: str, traits: list[Trait], rng: random.Random) -> tuple[str, set]:
    items = [t for t in traits if not t.head]
    phrases = [_say(t, rng) for t in items]
    head = title[:1].upper() + title[1:]
    sep = rng.choice((" - ", " — ", ": ", ". ", " | "))
    style = rng.random()
    if not phrases:
        return head + ".", {t.keyword for t in traits}
    if style < 0.4:
        body = "; ".join(phrases)
    elif style < 0.7:
        body = ", ".join(phrases)
    else:
        body = "Features: " + ", ".join(phrases)
    return f"{head}{sep}{body}.", {t.keyword for t in traits}


def _partial(name_phrase: str, traits: list[Trait], rng: random.Random, k: int) -> tuple[str, set]:
    chosen = _salient(traits, rng, k)
    phrases = [_a(_say(t, rng)) for t in chosen]
    if not phrases:
        return name_phrase, set()
    joiner = rng.choice(_PARTIAL_JOIN)
    if joiner == " and ":
        joiner = " with "
    return name_phrase + joiner + _join(phrases, rng), {t.keyword for t in chosen}


def _typed(text: str, rng: random.Random) -> str:
    """Casing and punctuation as people type."""
    r = rng.random()
    if r < 0.25:
        text = text.lower().rstrip(".")
    elif r < 0.32:
        text = text.rstrip(".") + "!"
    elif r < 0.4:
        text = text.rstrip(".")
    return text


def describe(
    title: str,
    traits: list[Trait],
    facts: Mapping,
    rng: random.Random,
    seams: list[str] | None = None,
    style: str | None = None,
) -> Phrased:
    """One description of the garment in a drawn (or given) style."""
    style = style or rng.choices(STYLES, STYLE_WEIGHTS)[0]
    if style == "construction" and not seams:
        style = "complete"
    spelling = rng.choice(("british", "american"))
    everyday = names(facts, traits)
    name = rng.choice(everyday)
    if spelling == "american" and name == "trousers":
        name = "pants"
    if style == "complete":
        text, mentioned = _complete(title, name, traits, rng)
    elif style == "listing":
        text, mentioned = _listing(title, traits, rng)
    else:
        phrase, said = _name_phrase(name, facts, traits, rng)
        k = rng.choice((1, 2, 2, 3, 3)) if style != "construction" else 1
        text, mentioned = _partial(phrase, [t for t in traits if t.keyword not in said], rng, k)
        mentioned |= said
        if style == "request":
            a_desc = _a(text)
            text = rng.choice(_REQUESTS).format(a_desc=a_desc)
        elif style == "partial":
            text = _a(text) if rng.random() < 0.5 else text
            text = text[:1].upper() + text[1:]
            if rng.random() < 0.5:
                text += "."
        else:  # construction
            text = _a(text)
            text = text[:1].upper() + text[1:] + ". " + " ".join(seams or [])
    text = _spell(_typed(text, rng) if style in ("partial", "request") else text, spelling)
    mentioned |= {t.keyword for t in traits if t.head}
    return Phrased(text, style, tuple(sorted(mentioned)), spelling)


# --------------------------------------------------------------------------- seams

_JOINS = {
    ("sleeve", "torso"): (
        "The sleeves are set into the armholes.",
        "Each sleeve is sewn into its armhole.",
    ),
    ("sleeve_cuff", "sleeve"): (
        "Cuffs are stitched to the sleeve ends.",
        "Each sleeve ends in a sewn-on cuff.",
    ),
    ("collar", "torso"): (
        "The collar is attached along the neckline.",
        "A collar is sewn around the neck edge.",
    ),
    ("hood", "torso"): (
        "The hood is sewn to the neckline.",
        "Two hood panels join the neck edge.",
    ),
    ("skirt", "torso"): (
        "The skirt is sewn to the bodice.",
        "The skirt joins the top at its hem.",
    ),
    ("pants", "torso"): (
        "The trousers are joined to the top.",
        "The legs are sewn straight to the bodice.",
    ),
    ("waistband", "torso"): (
        "A waistband joins the top and bottom.",
        "The bodice meets a waistband.",
    ),
    ("skirt", "waistband"): (
        "The skirt hangs from a waistband.",
        "The waistband is sewn to the skirt's top edge.",
    ),
    ("pants", "waistband"): (
        "The trousers are finished with a waistband.",
        "A waistband is stitched to the top of the legs.",
    ),
    ("godet", "skirt"): (
        "Godets are inserted between the skirt panels.",
        "Triangular godets are set into the skirt seams.",
    ),
    ("pants_cuff", "pants"): (
        "Cuffs finish the trouser legs.",
        "Each leg ends in a sewn cuff.",
    ),
    ("skirt", "skirt"): (
        "The skirt panels are joined side by side.",
        "Its panels are sewn together along vertical seams.",
    ),
}


def construction(roles: Mapping[str, str], stitches, rng: random.Random) -> list[str]:
    """Sentences saying how the parts are sewn together, from the seams joining
    panels of different roles (and the skirt's own panels)."""
    pairs = set()
    for s in stitches:
        a, b = roles.get(s.a.panel), roles.get(s.b.panel)
        if a is None or b is None:
            continue
        pairs.add((a, b))
        pairs.add((b, a))
    out = [rng.choice(text) for key, text in _JOINS.items() if key in pairs]
    return out
