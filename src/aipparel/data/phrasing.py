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
            out += [
                "gown",
                "long dress",
                "maxi dress" if length == "maxi" else "floor-length dress",
            ]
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
        if (
            fitted
            and bottom in ("SkirtCircle", "AsymmSkirtCircle")
            and length
            in (
                "mini",
                "knee-length",
            )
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
            every = facts.get("all_sleeves") or {sleeves}
            if every <= {"short", "cap"} and not hood and shirt_length != "tunic-length":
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
    "sweetheart-curve neckline": ("sweetheart-style neckline", "sweetheart-curve neck"),
    "sleeveless": ("no sleeves", "bare arms", "a sleeveless cut"),
    "cap sleeves": ("cap sleeves", "tiny cap sleeves"),
    "short sleeves": ("short sleeves", "little short sleeves"),
    "elbow-length sleeves": ("elbow-length sleeves", "half sleeves", "sleeves to the elbow"),
    "three-quarter sleeves": ("3/4 sleeves", "three-quarter-length sleeves", "bracelet sleeves"),
    "long sleeves": ("long sleeves", "full-length sleeves"),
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
    "wide legs": ("wide legs", "wide-leg", "roomy legs"),
    "flared legs": ("flared legs", "flares at the hem", "bell-bottom legs"),
    "tapered legs": ("tapered legs", "slim-fit legs", "legs that narrow to the ankle"),
    "low rise": ("low rise", "low-rise", "low waist", "hip-hugging waist"),
    "curved armholes": ("curved armholes", "softly curved arm openings", "rounded arm openings"),
    "square armholes": ("square armholes", "square-cut arm openings", "square-cornered armholes"),
    "angled armholes": ("angled armholes", "slanted arm openings", "angled arm openings"),
    "wide neck opening": ("wide neckline", "broad neck", "wide-open neck"),
    "narrow neck opening": ("narrow neckline", "close neck", "small neck"),
    "flared top hem": ("flared hem", "hem that widens", "swingy hem"),
    "tapered top hem": ("tapered hem", "hem that narrows", "nipped-in hem"),
    "hem cut-out": ("hem cut-out", "cut-out in the hem", "notch at the hem"),
    "high-low hem": ("high-low hem", "hem that dips at the back", "dipped hem"),
    "slightly uneven hem": ("uneven hem", "asymmetric hemline", "off-kilter hem"),
    "side hem cuts": ("side hem cuts", "cut-away sides at the hem", "curved side cut-outs"),
    "curved panel seams": ("curved panel seams", "curving seams", "swirling panel seams"),
    "ruffled tiers": ("ruffled tiers", "gathered tiers", "frilled layers"),
    "wide godets": ("wide godets", "generous godets", "big godet wedges"),
    "standing shoulders": ("standing shoulders", "structured shoulders", "raised shoulders"),
    "asymmetric bodice": ("asymmetric bodice", "one-sided design", "mismatched halves"),
    "one-shoulder": ("one-shoulder cut", "single-shoulder neckline", "one bare shoulder"),
    "slight flare": ("slight flare", "gentle flare", "soft flare"),
    "flared": ("flared shape", "flare", "swing"),
    "full flare": ("full skirt", "full swing", "lots of volume"),
    "very full flare": ("very full skirt", "dramatic volume", "huge sweep"),
    "gathered waist": ("gathered waist", "gathered at the waist", "waist gathers", "ruched waist"),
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
    ("holidays", "vacations"),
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


_PLURAL_NOUNS = frozenset(
    "sleeves armholes cuffs bands caps heads shoulders lapels legs seams inserts godets gores"
    " panels tiers levels gathers shorts trousers pants halves sides cuts wedges ends openings"
    " flares bermudas capris culottes slacks bell-bottoms hot layers details".split()
)


def _plural(phrase: str) -> bool:
    """Whether a noun phrase is plural: its head noun (the last word before a
    "with", "on", "to" ...), or its first word ("legs tapering to the hem")."""
    head = re.split(r",| with | on | at | to | that ", phrase)[0].split()
    if not head:
        return False
    last, first = head[-1].lower(), head[0].lower()
    return last in _PLURAL_NOUNS or first in _PLURAL_NOUNS or phrase[:1].isdigit()


def _a(phrase: str) -> str:
    if _plural(phrase) or phrase.startswith(
        ("no ", "bare ", "a ", "an ", "one ", "just ", "only ")
    ):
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
    "Introducing {a_name}.",
    "Say hello to {a_name}.",
    "Our pattern: {a_name}.",
    "A pattern for {a_name}, cut to fit.",
    "Here's {a_name}.",
    "This pattern gives you {a_name}.",
    "{A_name}, ready to cut and sew.",
    "Today's make: {a_name}.",
    "You are looking at {a_name}.",
    "Sew {a_name}.",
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
    "On the {noun} you'll find {list}.",
    "Key details at the {noun}: {list}.",
    "Note {list}.",
    "{List} give{s} it character.",
    "Design details include {list}.",
    "The {noun} brings {list}.",
    "We added {list}.",
    "Along the {noun}: {list}.",
    "It is shaped with {list}.",
    "Other touches: {list}.",
    "Its {noun} offers {list}.",
    "Highlights are {list}.",
    "The {noun} has {list}.",
    "At the {noun} there {be} {list}.",
    "It comes with {list}.",
    "It features {list}.",
    "You get {list}.",
    "There {be} {list} at the {noun}.",
    "{List} finish{es} the {noun}.",
    "The {noun} is cut with {list}.",
    "Look for {list}.",
    "It is made with {list}.",
    "Expect {list}.",
    "Details: {list}.",
    "{List} complete{s} the look.",
    "The {noun} shows {list}.",
)
_REQUESTS = (
    "Would love {a_desc}.",
    "any chance of {a_desc}?",
    "Can I get {a_desc}?",
    "I'm dreaming of {a_desc}.",
    "Show me {a_desc}.",
    "I'd love to sew {a_desc} this weekend.",
    "Could you draft {a_desc} for my size?",
    "want to make {a_desc}",
    "Trying to find {a_desc}.",
    "idea: {a_desc}",
    "Please make {a_desc} for my holiday.",
    "What about {a_desc}?",
    "I'm thinking {a_desc}.",
    "Create {a_desc} for a beginner.",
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
    length_free = not any(
        w in n
        for w in (
            "mini",
            "midi",
            "maxi",
            "knee",
            "long",
            "short",
            "gown",
            "length",
            "mid-",
            "bermuda",
            "capri",
            "cropped",
            "crop",
            "tunic",
            "hot pants",
            "pedal",
        )
    )
    if (
        band in _LENGTH_WORDS
        and facts.get("bottom") != "Pants"
        and length_free
        and rng.random() < 0.7
    ):
        adjectives.append(rng.choice(_LENGTH_WORDS[band]))
        said.add(band)
    sleeves = facts.get("sleeves")
    single = any(t.keyword == "single sleeve" for t in traits)
    sided = any(
        t.keyword.endswith(("on the left", "on the right")) and "sleeve" in t.keyword
        for t in traits
    )
    if (
        facts.get("upper")
        and sleeves in _SLEEVE_ADJ
        and not single
        and not sided
        and "tee" not in n
        and rng.random() < 0.6
    ):
        adjectives.append(rng.choice(_SLEEVE_ADJ[sleeves]))
        said.update(
            t.keyword
            for t in traits
            if t.part == "sleeve"
            and t.keyword.endswith("sleeves")
            and t.keyword.split()[0] in (sleeves, "cap")
        )
    if facts.get("loose") and rng.random() < 0.5:
        adjectives.insert(0, rng.choice(("loose", "relaxed", "oversized", "roomy")))
        said.add("loose fit")
    if (
        facts.get("upper")
        and facts.get("sleeves") is None
        and not facts.get("strapless")
        and not single
        and rng.random() < 0.3
        and "sleeveless" not in n
        and "tank" not in n
    ):
        adjectives.append("sleeveless")
        said.add("sleeveless")
    if facts.get("strapless") and "strapless" not in n and rng.random() < 0.5:
        adjectives.append("strapless")
        said.add("strapless")
    return " ".join([*adjectives, name]), said


_FOR_WHOM = (
    "for myself",
    "for my daughter",
    "for my mum",
    "for my mom",
    "for my partner",
    "for my sister",
    "for my sewing class",
    "for my capsule wardrobe",
    "as a birthday present",
    "for a school project",
    "for my portfolio",
    "for a fashion student",
    "for everyday wear",
    "for weekends",
    "for work",
    "for a photo shoot",
    "for a cosplay",
    "for my first sewing project",
    "for my Etsy shop",
    "for a charity sale",
)


def _purpose(facts: Mapping, traits: list[Trait], rng: random.Random) -> str:
    """What the garment is for: a person, a use, or an event it suits."""
    from aipparel.data.occasions import event_for

    if rng.random() < 0.6:
        return "for " + event_for(facts, {t.keyword for t in traits}, rng)
    return rng.choice(_FOR_WHOM)


def _in_name(phrase: str, facts: Mapping, traits: list[Trait]) -> set[str]:
    """Keywords the garment's name already says ("maxi skirt": maxi; "sleeveless
    top": sleeveless; "hoodie": hood), so that they are not said twice."""
    p = phrase.lower()
    out = set()
    band = facts.get("bottom_band")
    if band and any(w in p for w in _LENGTH_WORDS.get(band, ()) if w not in ("long", "short")):
        out.add(band)
    if "sleeveless" in p or "tank" in p or "vest top" in p:
        out.add("sleeveless")
    if "hood" in p:
        out.add("hood")
    if "strapless" in p or "bustier" in p or "tube top" in p or "bandeau" in p:
        out.add("strapless")
    if "turtleneck" in p or "polo-neck" in p:
        out.add("turtleneck")
    return out & {t.keyword for t in traits}


def _complete(title: str, name: str, traits: list[Trait], rng: random.Random) -> tuple[str, set]:
    """Every trait said: the title says the heads; an everyday name in its place
    ("a dress") leaves the heads it does not contain to the part sentences."""
    opened = rng.choice((title, title, name))
    a_name = _a(opened)
    opening = rng.choice(_OPEN).format(a_name=a_name, A_name=a_name[:1].upper() + a_name[1:])
    named = {t.keyword for t in traits if t.head and (opened == title or t.keyword in opened)}
    said = [t for t in traits if t.keyword not in named]
    parts = [p for p in _PART_NOUNS if any(t.part == p for t in said)]
    if rng.random() < 0.5:
        rng.shuffle(parts)
    sentences = [opening]
    mentioned = set(named)
    frames = rng.sample(_PART_FRAMES, len(parts))
    for part, frame in zip(parts, frames, strict=True):
        items = [t for t in said if t.part == part]
        # a head by its keyword: its phrases open a title ("floor-sweeping fitted
        # pencil skirt") and would say again, or say wrongly, what traits say
        phrases = [_a(t.keyword if t.head else _say(t, rng)) for t in items]
        mentioned.update(t.keyword for t in items)
        rng.shuffle(phrases)
        text = _join(phrases, rng)
        plural = len(phrases) > 1 or _plural(phrases[0])
        sentences.append(
            frame.format(
                noun=rng.choice(_PART_NOUNS[part]),
                list=text,
                List=text[:1].upper() + text[1:],
                be="are" if plural else "is",
                s="" if plural else "s",
                es="" if plural else "es",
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
    n_panels: int = 0,
) -> Phrased:
    """One description of the garment in a drawn (or given) style; complete,
    listing and construction descriptions end with a few :func:`extras`."""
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
        said |= _in_name(phrase, facts, traits)
        k = rng.choice((1, 2, 2, 3, 3)) if style != "construction" else 1
        text, mentioned = _partial(phrase, [t for t in traits if t.keyword not in said], rng, k)
        mentioned |= said
        if style in ("request", "partial") and rng.random() < 0.4:
            text += " " + _purpose(facts, traits, rng)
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
    if style in ("complete", "listing", "construction") or rng.random() < 0.25:
        more = extras(facts, traits, rng, spelling, n_panels)
        if style in ("partial", "request"):
            more = more[:1]
        text = (
            text.rstrip()
            + (" " if text.rstrip().endswith((".", "!", "?")) else ". ")
            + " ".join(more)
        )
    text = _spell(_typed(text, rng) if style in ("partial", "request") else text, spelling)
    if style == "listing":  # the title says the heads
        mentioned |= {t.keyword for t in traits if t.head}
    elif style != "complete":  # a name says its heads only where it names them
        mentioned |= {t.keyword for t in traits if t.head and t.keyword in text.lower()}
    return Phrased(text, style, tuple(sorted(mentioned)), spelling)


# --------------------------------------------------------------------------- extras

#: fabric suggestions by the garment's character (suggestions, not claims)
_FABRICS = {
    "flowing": (
        "chiffon",
        "georgette",
        "viscose",
        "rayon challis",
        "crepe de chine",
        "silk habotai",
        "cotton voile",
        "double gauze",
        "tencel twill",
        "cupro",
        "lightweight linen",
        "batiste",
        "charmeuse",
        "satin-backed crepe",
    ),
    "structured": (
        "wool crepe",
        "gabardine",
        "cotton sateen",
        "stretch twill",
        "ponte",
        "denim",
        "suiting",
        "linen-cotton blend",
        "needlecord",
        "tweed",
        "brocade",
        "duchess satin",
        "canvas",
        "bull denim",
        "poplin",
        "taffeta",
        "jacquard",
    ),
    "knit": (
        "cotton jersey",
        "french terry",
        "sweatshirt fleece",
        "interlock",
        "modal jersey",
        "rib knit",
        "bamboo jersey",
        "scuba knit",
        "loopback jersey",
    ),
    "warm": (
        "flannel",
        "boiled wool",
        "melton",
        "polar fleece",
        "velvet",
        "velour",
        "wool blend",
        "brushed cotton",
        "quilted jersey",
        "moleskin",
    ),
    "casual": (
        "chambray",
        "seersucker",
        "gingham",
        "cotton lawn",
        "linen",
        "madras",
        "broderie anglaise",
        "eyelet cotton",
        "ripstop",
        "calico",
        "oxford cotton",
    ),
}
_FABRIC_FRAMES = (
    "Works well in {f}.",
    "Try it in {f}.",
    "Suggested fabrics: {f}.",
    "Sew it in {f}.",
    "Good fabric choices are {f}.",
    "We'd cut it from {f}.",
    "It shines in {f}.",
    "Lovely made up in {f}.",
    "Fabric ideas: {f}.",
)
_PAIRINGS = (
    "a denim jacket",
    "ankle boots",
    "ballet flats",
    "loafers",
    "strappy sandals",
    "a cropped cardigan",
    "a trench coat",
    "a leather belt",
    "a straw hat",
    "a tote bag",
    "espadrilles",
    "a silk scarf",
    "knee-high boots",
    "a bomber jacket",
    "mules",
    "a beret",
)
#: pairings named differently in British and American English
_PAIRINGS_SPELT = (
    ("trainers", "sneakers"),
    ("a chunky jumper", "a chunky sweater"),
    ("court shoes", "pumps"),
    ("wellies", "rain boots"),
    ("brogues", "oxfords"),
    ("a waistcoat", "a vest"),
    ("plimsolls", "canvas shoes"),
)


def _pairings(spelling: str) -> tuple[str, ...]:
    side = 0 if spelling == "british" else 1
    return _PAIRINGS + tuple(pair[side] for pair in _PAIRINGS_SPELT)


_PAIR_FRAMES = (
    "Pair it with {p} and {q}.",
    "Style it with {p}.",
    "It goes with {p} or {q}.",
    "Wear it with {p}.",
    "Team it with {p} for an easy look.",
    "Add {p} and you're set.",
    "Looks great with {p}.",
)
_MOODS = {
    "flowing": ("romantic", "breezy", "playful", "floaty", "feminine", "whimsical", "swishy"),
    "structured": ("polished", "sleek", "tailored", "sharp", "streamlined", "refined"),
    "knit": ("sporty", "laid-back", "cosy", "easygoing", "comfy"),
    "warm": ("cosy", "snug", "wintry", "practical"),
    "casual": ("everyday", "effortless", "simple", "versatile", "no-fuss"),
    "formal": ("elegant", "dramatic", "glamorous", "statement", "timeless", "sophisticated"),
}
_MOOD_FRAMES = (
    "{A_m} piece.",
    "The overall feel is {m} and {n}.",
    "Think {m}, {n}.",
    "It has a {m}, {n} vibe.",
    "{A_m} wardrobe staple.",
    "Simple to wear, {m} to look at.",
    "Very {m}.",
    "{A_m} take on a classic.",
)
_LEVELS = (
    (6, ("beginner-friendly", "a quick sew", "good for a first project", "an easy weekend make")),
    (12, ("a confident-beginner sew", "an intermediate project", "a steady afternoon's work")),
    (10**9, ("an advanced sew", "a project for experienced sewists", "a longer, rewarding make")),
)
_LEVEL_FRAMES = (
    "With {n} pattern pieces it is {level}.",
    "{N} pattern pieces; {level}.",
    "It has {n} pattern pieces, {level}.",
    "Cut from {n} pattern pieces, it is {level}.",
)
_SEASONS = {
    "warm": ("summer", "hot days", "warm evenings", "holidays in the sun", "late spring"),
    "cold": ("winter", "cold snaps", "chilly mornings", "the colder months", "late autumn"),
    "any": ("spring", "autumn", "every season", "transitional weather", "year-round wear"),
}
_SEASON_FRAMES = (
    "Made for {s}.",
    "Great for {s}.",
    "Perfect for {s}.",
    "A good pick for {s}.",
    "Ideal in {s}.",
)


def _character(facts: Mapping, kw: set[str]) -> tuple[str, ...]:
    """Which fabric and mood families suit the garment (from its traits)."""
    out = []
    if kw & {"full flare", "very full flare", "flared", "ruffled tiers", "wide godets"} or (
        facts.get("bottom") in ("SkirtCircle", "AsymmSkirtCircle", "SkirtLevels", "GodetSkirt")
    ):
        out.append("flowing")
    if (
        facts.get("fitted")
        or kw & {"lapel collar", "standing lapel collar"}
        or (facts.get("bottom") == "PencilSkirt")
    ):
        out.append("structured")
    if "hood" in kw or (facts.get("loose") and facts.get("sleeves") in ("short", "long")):
        out.append("knit")
    if "hood" in kw or "turtleneck" in kw or facts.get("all_sleeves") == {"long"}:
        out.append("warm")
    if facts.get("bottom_band") in ("maxi", "floor-length") and facts.get("bottom") != "Pants":
        out.append("formal")
    out.append("casual")
    return tuple(out)


def _pick(options, rng: random.Random, k: int) -> list[str]:
    options = list(dict.fromkeys(options))
    return rng.sample(options, min(k, len(options)))


def _measured(facts: Mapping, rng: random.Random) -> list[str]:
    """Sentences with measured numbers (cm, rounded to whole cm): the sleeve's
    reach, the skirt's or trousers' drop from their seam, the hem's height."""
    m = facts.get("measures")
    out: list[str] = []
    if m is None:
        return out
    sleeves = [s for s in m.sleeves.values() if s is not None]
    if sleeves and len({round(s.length_cm) for s in sleeves}) == 1 and len(sleeves) == 2:
        n = round(sleeves[0].length_cm)
        out.append(
            rng.choice(
                (
                    f"The sleeves are about {n} cm long from the shoulder.",
                    f"Sleeve length: about {n} cm, shoulder to hem.",
                    f"Each sleeve measures about {n} cm from the shoulder point.",
                )
            )
        )
    if m.bottom_top_y is not None and m.bottom_hem_y is not None:
        drop = round(m.bottom_top_y - m.bottom_hem_y)
        pants = m.bottom == "pants"
        part, verb, its = ("trousers", "hang", "their") if pants else ("skirt", "hangs", "its")
        if drop > 0:
            out.append(
                rng.choice(
                    (
                        f"The {part} {verb} about {drop} cm from {its} top seam to the hem.",
                        f"From the top seam the {part} {'drop' if pants else 'drops'} about {drop} cm.",
                        f"The {part} {'are' if pants else 'is'} about {drop} cm long, seam to hem.",
                    )
                )
            )
        if m.bottom_hem_y > 0.5:
            h = round(m.bottom_hem_y)
            out.append(
                rng.choice(
                    (
                        f"The hem ends about {h} cm above the floor.",
                        f"Hem height: about {h} cm off the ground.",
                    )
                )
            )
    return out


def extras(
    facts: Mapping, traits: list[Trait], rng: random.Random, spelling: str, n_panels: int
) -> list[str]:
    """Up to three sentences beyond the traits: measured numbers, fabric ideas,
    pairings, mood, season and sewing level. Numbers and the piece count are
    measured; the rest are suggestions that make no claim about the pattern."""
    kw = {t.keyword for t in traits}
    char = _character(facts, kw)
    pool: list[str] = []
    pool += _measured(facts, rng)
    fabrics = _pick([f for c in char for f in _FABRICS.get(c, ())], rng, rng.choice((2, 3)))
    joined = ", ".join(fabrics[:-1]) + " or " + fabrics[-1] if len(fabrics) > 1 else fabrics[0]
    pool.append(rng.choice(_FABRIC_FRAMES).format(f=joined))
    p, q = _pick(_pairings(spelling), rng, 2)
    pool.append(rng.choice(_PAIR_FRAMES).format(p=p, q=q))
    moods = _pick([x for c in char for x in _MOODS.get(c, ())], rng, 2)
    if len(moods) == 2:
        a_m = with_article(moods[0])
        pool.append(
            rng.choice(_MOOD_FRAMES).format(m=moods[0], n=moods[1], A_m=a_m[:1].upper() + a_m[1:])
        )
    level = next(words for bound, words in _LEVELS if n_panels <= bound)
    frame = rng.choice(_LEVEL_FRAMES)
    pool.append(frame.format(n=n_panels, N=n_panels, level=rng.choice(level)))
    season = "any"
    if "hood" in kw or "turtleneck" in kw:
        season = "cold"
    elif facts.get("upper") and (facts.get("all_sleeves") or {None}) <= {None, "cap", "short"}:
        season = (
            "warm"
            if facts.get("bottom_band") not in ("maxi", "floor-length", "full-length")
            else "any"
        )
    pool.append(rng.choice(_SEASON_FRAMES).format(s=rng.choice(_SEASONS[season])))
    return _pick(pool, rng, rng.choice((1, 2, 2, 3)))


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
        "A waistband is stitched to the legs at the waist.",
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
