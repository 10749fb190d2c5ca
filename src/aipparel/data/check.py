"""The data checker: every claim a row's text makes, re-read against its pattern.

``aipparel data check DIR`` reads a built dataset and, for every garment,
re-derives what the garment is from its **specification alone** (never the
design parameters, never the templates that wrote the text) and reports each
claim of the title, keywords, description, occasion and edit instructions that
the geometry contradicts.

What the geometry says (:func:`garment_facts`)
----------------------------------------------
From :func:`aipparel.data.measure.measure` (panel roles from GarmentCode's
names, lengths measured along the cloth) and the neckline edges:

- *parts*: bodice, skirt or trousers, waistband, hood, collar (a turtleneck or
  lapels), sleeve cuffs per side, trouser cuffs, godets, tiers, skirt panels;
- *lengths as bands with a tolerance*: the skirt or trouser hem
  (``SKIRT_LENGTHS`` / ``PANTS_LENGTHS`` on the fraction of the leg below the
  hip line), a top's hem (``SHIRT_LENGTHS``), each sleeve's reach with its cuff
  (``MEASURED_SLEEVE_LENGTHS``). A value within ``BAND_TOLERANCE`` of a bound
  accepts the words on both sides;
- *straps*: which shoulders are covered (strapless, one-shoulder);
- *fit*: the chest ease (:attr:`Measures.torso_width_ratio`);
- *neckline shape* from the front (and back) neckline edges GarmentCode labels
  ``<side>_collar``: one straight line is a V, two straight lines a square
  (a corner within 20 degrees of square) or trapezoid neck, a circular arc a
  round or scoop neck, a cubic curve a curvy neck, a quadratic one a
  sweetheart curve. A hood or turtleneck replaces the neckline.

What the text claims (:func:`claims`)
-------------------------------------
A lexicon of regular expressions over the lower-cased text: garment nouns
(dress, gown, jumpsuit, playsuit, skirt, trousers, shorts, top, tee ...), length
words bound to what they describe ("short-sleeved", "sleeves to the elbow",
"midi skirt", "knee-length shorts", "crop top"), parts (hood, turtleneck,
lapels, cuffs, waistband, godets and their number, tiers, panels), straps
(strapless, one-shoulder), sleevelessness, fit words (loose, relaxed, oversized,
fitted), neckline shapes, and occasion words (cold-weather events need warmth:
a hood, a turtleneck or long sleeves; beach and heat events cannot have long
sleeves with a long bottom, a hood or a turtleneck; office events no micro-mini
or shorts). A claim "on the left" / "on the right" is about that half.

Edit instructions are checked by :func:`aipparel.data.check_edits.check_edit`.
Claims the checker cannot verify (a neckline's depth or width, hem flare) are
not reported; the rules above are the whole of it.
"""

from __future__ import annotations

import json
import re
from collections import Counter
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

from aipparel.data.measure import Measures, measure
from aipparel.data.rules import (
    MEASURED_SLEEVE_LENGTHS,
    PANTS_LENGTHS,
    SHIRT_LENGTHS,
    SKIRT_LENGTHS,
)
from aipparel.pattern import Pattern

__all__ = [
    "BAND_TOLERANCE",
    "Finding",
    "GarmentFacts",
    "check_dataset",
    "check_sample",
    "check_text",
    "claims",
    "garment_facts",
    "language_stats",
    "report_markdown",
    "summarize",
]

BAND_TOLERANCE = 0.03  # a measured value this close to a band's bound accepts both words


@dataclass(frozen=True)
class Finding:
    """One contradicted claim: the field it is in, the words, and why."""

    field: str
    claim: str
    why: str

    def to_dict(self) -> dict:
        return {"field": self.field, "claim": self.claim, "why": self.why}


# --------------------------------------------------------------------------- geometry


@dataclass(frozen=True)
class GarmentFacts:
    measures: Measures
    bottom_bands: frozenset[str] = frozenset()
    top_bands: frozenset[str] = frozenset()
    sleeve_bands: Mapping[str, frozenset[str]] = field(default_factory=dict)
    necklines: Mapping[str, str | None] = field(default_factory=dict)  # "front"/"back"/"left front"
    collar_kind: str | None = None  # "turtle" / "lapel"


def _bands(value: float | None, table) -> frozenset[str]:
    if value is None:
        return frozenset()
    out = set()
    for v in (value - BAND_TOLERANCE, value, value + BAND_TOLERANCE):
        for bound, word in table:
            if v < bound:
                out.add(word)
                break
    return frozenset(out)


def garment_facts(pattern: Pattern, body: Mapping | None = None) -> GarmentFacts:
    """What the pattern says, as the checker reads it."""
    m = measure(pattern, body)
    table = PANTS_LENGTHS if m.bottom == "pants" else SKIRT_LENGTHS
    necks = {
        "front": m.necklines.get("right front"),
        "back": m.necklines.get("right back"),
        "left front": m.necklines.get("left front"),
        "left back": m.necklines.get("left back"),
    }
    if necks["front"] is None and not m.shoulders.get("right", True):
        necks["front"], necks["back"] = necks["left front"], necks["left back"]
    return GarmentFacts(
        collar_kind=_collar_kind(m, pattern),
        measures=m,
        bottom_bands=_bands(m.bottom_length, table),
        top_bands=_bands(m.top_length, SHIRT_LENGTHS),
        sleeve_bands={
            side: _bands(s.fraction, MEASURED_SLEEVE_LENGTHS)
            for side, s in m.sleeves.items()
            if s is not None
        },
        necklines=necks,
    )


# --------------------------------------------------------------------------- claims

_SKIRT_LEN = {
    "micro-mini": r"micro-mini|micro mini|very short",
    "mini": r"(?<!micro-)(?<!micro )mini|above-the-knee|thigh-length|(?<!very )short",
    "knee-length": r"knee-length|knee length|knee-grazing|knee-skimming",
    "midi": r"midi|mid-calf|calf-length|below-the-knee|mid-length",
    "maxi": r"maxi|ankle-length|ankle-grazing",
    "floor-length": r"floor-length|floor-sweeping",
}
_BOTTOM_NOUN = r"(?:skirts?|dress|gown|frock|sundress|hem|hemline|sweep)"
_SLEEVE_LEN = {
    "cap": r"cap",
    "short": r"short",
    "elbow-length": r"elbow-length|elbow|half",
    "three-quarter": r"three-quarter-length|three-quarter|3/4|bracelet",
    "long": r"long|full-length",
}
_PANTS_LEN = {
    "short": r"short shorts|hot pants",
    "knee-length": r"knee-length shorts|bermuda|bermudas",
    "cropped": r"cropped (?:trousers|pants)|capri|capris|pedal pushers|culottes",
    "full-length": r"full-length (?:trousers|pants)|palazzo pants|slacks",
}
_TOP_LEN = {
    "cropped": r"crop top|cropped top|cropped shirt",
    "waist-length": r"waist-length",
    "hip-length": r"hip-length",
    "tunic-length": r"tunic",
    "dress-length": r"shirt dress|dress-length",
}
_SIDE = r"(?: on the (left|right))?"
_NECK = {
    "v": r"v-neck(?:line)?|v neck|vee neckline|v-shaped neck(?:line)?",
    "square": r"square(?:d)? neck(?:line)?|squared-off neckline|squared neckline",
    "trapezoid": r"trapezoid(?:-shaped)? neck(?:line)?",
    "arc": r"round(?:ed)? neck(?:line)?|crew neck(?:line)?|scoop(?:ed)? neck(?:line)?"
    r"|arched scoop neck",
    "cubic": r"curvy neck(?:line)?|wavy (?:curved )?neckline",
    "quadratic": r"sweetheart[- ](?:curve|style)|s-curve neckline",
}
_BACK = {
    "v": r"v-back|v-shaped back",
    "square": r"square(?:d)? back",
    "trapezoid": r"trapezoid back",
    "arc": r"round(?:ed)? back|scoop back|arched back",
    "cubic": r"curvy back|wavy back",
    "quadratic": r"s-curved back|curved back neckline",
}
_COLD = (
    r"\b(?:winter|snow|snowy|ski|christmas|chilly|cold|rainy|windy|stargazing|camping|frost|freezing"
    r"|snowball|frosty|ice skating|northern lights|storm-watching|bonfire night|mountain cabin"
    r"|foggy)\b"
)
_HOT = (
    r"\b(?:beach|pool|seaside|tropical|heatwave|hot morning|boat trip|sailing|surf"
    r"|snorkelling|snorkeling|desert safari)\b"
)
_OFFICE = (
    r"\b(?:job interview|board meeting|client pitch|conference|business lunch|(?<!registry )office"
    r"|sales conference|trade fair|court hearing|bank appointment|team offsite|press launch"
    r"|radio interview|new job|networking event|thesis defen[cs]e)\b"
)


@dataclass(frozen=True)
class Claim:
    kind: str  # what is claimed: "bottom_len", "sleeve_len", "part", "noun" ...
    value: str
    side: str | None
    words: str


def claims(text: str) -> list[Claim]:
    """Every claim the checker can read in a text (lower-cased lexicon matches)."""
    t = " " + text.lower().replace("’", "'") + " "
    out: list[Claim] = []

    def add(kind, value, m, side=None):
        out.append(Claim(kind, value, side, m.group(0).strip()))

    for band, words in _SLEEVE_LEN.items():
        rx = rf"\b(?:{words})[- ](?:sleeves?|sleeved)\b{_SIDE}"
        for m in re.finditer(rx, t):
            add("sleeve_len", band, m, m.group(1))
    for m in re.finditer(rf"sleeves to the elbow{_SIDE}", t):
        add("sleeve_len", "elbow-length", m, m.group(1))
    for m in re.finditer(
        r"\b(?:sleeveless|no sleeves|bare arms|tank top|vest top)\b(?: cut)?" + _SIDE, t
    ):
        add("sleeveless", "yes", m, m.group(1))
    for m in re.finditer(
        r"\b(?:one-sleeve|single sleeve|one sleeve|sleeve on the (?:left|right) only)\b", t
    ):
        add("single_sleeve", "yes", m)
    for band, words in _SKIRT_LEN.items():
        rx = rf"\b(?:{words})\b(?:[- ][a-z-]+){{0,3}}? {_BOTTOM_NOUN}\b"
        for m in re.finditer(rx, t):
            if re.search(r"sleeve|trouser|pants|shorts|top\b|shirt\b", m.group(0)):
                continue
            add("bottom_len", band, m)
    for m in re.finditer(r"\b(long) (?:skirt|dress|gown)\b", t):
        add("bottom_len", "long", m)
    for m in re.finditer(r"\b(?:gown|ball gown)\b", t):
        add("bottom_len", "long", m)
    for band, words in _PANTS_LEN.items():
        for m in re.finditer(rf"\b(?:{words})\b", t):
            add("pants_len", band, m)
    for m in re.finditer(r"\b(?:shorts|romper|playsuit)\b", t):
        add("pants_len", "shorts", m)
    for band, words in _TOP_LEN.items():
        for m in re.finditer(rf"\b(?:{words})\b", t):
            add("top_len", band, m)
    nouns = {
        "dress": r"(?<!shirt )(?:dress|gown|frock|sundress)(?!-length| code)",
        "jumpsuit": r"jumpsuit|playsuit|romper|all-in-one|one-piece",
        "skirt": r"skirts?|miniskirt",
        "trousers": r"trousers|pants|slacks|shorts|bermudas|capris|culottes|flares|bell-bottoms",
        "top": r"top(?! edge| half| part| seam)|shirt|tee|t-shirt|blouse|tunic|bodice|hoodie",
    }
    for noun, words in nouns.items():
        for m in re.finditer(rf"\b(?:{words})\b", t):
            add("noun", noun, m)
    parts = {
        "hood": r"hood|hooded|hoodie",
        "collar": r"turtleneck|turtle neck|turtle collar|polo neck|polo-neck|roll neck|lapels?"
        r"|lapel collar|collar is|collar area|a collar",
        "sleeve_cuff": r"cuffs?|cuffed sleeves|cuff bands?",
        "waistband": r"waistband|waist band",
        "godet": r"godets?",
        "tier": r"tiers?|tiered|stacked levels",
    }
    for part, words in parts.items():
        for m in re.finditer(rf"\b(?:{words})\b{_SIDE}", t):
            words_ = m.group(0)
            if part == "collar" and "collar area" in words_:
                continue
            kind_part = part
            if part == "sleeve_cuff":
                tail = t[m.end() : m.end() + 12]
                head = t[max(0, m.start() - 10) : m.start()]
                if tail.startswith((" on the legs", " on the trouser")) or head.endswith(
                    ("leg ", "trouser ", "pants ")
                ):
                    kind_part = "pants_cuff"
            add("part", kind_part, m, m.group(1))
    for m in re.finditer(r"\b(\d+) (?:godet|triangular godet|godet insert)s?\b", t):
        add("count_godets", m.group(1), m)
    for m in re.finditer(r"\b(\d+) (?:tiers|stacked levels)\b", t):
        add("count_tiers", m.group(1), m)
    for m in re.finditer(r"\b(\d+) (?:vertical panels|gores|panels)\b", t):
        add("count_panels", m.group(1), m)
    for m in re.finditer(
        r"\b(?:strapless|bare shoulders|bare-shouldered|bandeau|tube top|bustier)\b", t
    ):
        add("strapless", "yes", m)
    for m in re.finditer(r"\b(?:one-shoulder|single-shoulder)\b", t):
        add("one_shoulder", "yes", m)
    for m in re.finditer(r"\b(?:loose|relaxed|oversized|roomy|boxy)\b(?! wide-leg| legs)", t):
        add("fit", "loose", m)
    for m in re.finditer(r"\b(?:fitted|darted|close-fitting|bodycon)\b(?! waist)", t):
        add("fit", "fitted", m)
    for shape, words in _NECK.items():
        for m in re.finditer(rf"\b(?:deep )?(?:{words})(?: neckline| neck)?{_SIDE}", t):
            add("neck", shape, m, m.group(1))
    for shape, words in _BACK.items():
        for m in re.finditer(rf"\b(?:low )?(?:{words})(?: neckline)?{_SIDE}", t):
            add("back", shape, m, m.group(1))
    for rx, kind in ((_COLD, "cold"), (_HOT, "hot"), (_OFFICE, "office")):
        for m in re.finditer(rx, t):
            add("event", kind, m)
    return out


# --------------------------------------------------------------------------- judging


def _sides(g: GarmentFacts, side: str | None) -> list[str]:
    present = sorted(g.sleeve_bands)
    return present if side is None else [side]


def judge(claim: Claim, g: GarmentFacts) -> str | None:
    """Why the geometry contradicts a claim, or None."""
    m = g.measures
    parts = m.parts
    k, v = claim.kind, claim.value
    has_top, bottom = "torso" in parts, m.bottom
    if k == "noun":
        need = {
            "dress": has_top and bottom == "skirt",
            "jumpsuit": has_top and bottom == "pants",
            "skirt": bottom == "skirt",
            "trousers": bottom == "pants",
            "top": has_top,
        }[v]
        return None if need else f"the pattern has no {v} (parts: {', '.join(sorted(parts))})"
    if k == "bottom_len":
        if bottom != "skirt":
            return "a skirt length, but the pattern has no skirt"
        if v == "long":
            ok = bool(g.bottom_bands & {"maxi", "floor-length", "midi"})
        elif v == "mini":  # a micro-mini is a mini too
            ok = bool(g.bottom_bands & {"mini", "micro-mini"})
        else:
            ok = v in g.bottom_bands
        return None if ok else f"the hem measures {_bands_text(g.bottom_bands)}"
    if k == "pants_len":
        if bottom != "pants":
            return "trousers or shorts, but the pattern has none"
        if v == "shorts":
            ok = bool(g.bottom_bands & {"short", "knee-length"})
        else:
            ok = v in g.bottom_bands
        return None if ok else f"the legs measure {_bands_text(g.bottom_bands)}"
    if k == "top_len":
        if not has_top:
            return "a top length, but the pattern has no bodice"
        return None if v in g.top_bands else f"the top measures {_bands_text(g.top_bands)}"
    if k == "sleeve_len":
        sides = _sides(g, claim.side)
        if not sides or any(s not in g.sleeve_bands for s in sides):
            return "a sleeve length where the pattern has no sleeve"
        bad = [s for s in sides if v not in g.sleeve_bands[s]]
        return (
            None
            if not bad
            else f"the {bad[0]} sleeve measures {_bands_text(g.sleeve_bands[bad[0]])}"
        )
    if k == "sleeveless":
        if claim.side:
            return None if claim.side not in g.sleeve_bands else f"the {claim.side} has a sleeve"
        return None if not g.sleeve_bands else "the pattern has sleeves"
    if k == "single_sleeve":
        return None if len(g.sleeve_bands) == 1 else f"{len(g.sleeve_bands)} sleeves"
    if k == "part":
        if v == "sleeve_cuff":
            cuffed = {s for s, x in m.sleeves.items() if x is not None and x.cuff}
            if claim.side:
                return None if claim.side in cuffed else f"no cuff on the {claim.side} sleeve"
            return None if cuffed or "pants_cuff" in parts else "the pattern has no cuffs"
        if v in ("hood", "collar", "waistband", "godet", "pants_cuff"):
            return None if v in parts else f"the pattern has no {v} panels"
        if v == "tier":
            return None if m.n_tiers >= 2 else "the skirt has no tiers"
    if k == "count_godets":
        return None if int(v) == m.n_godets else f"the pattern has {m.n_godets} godets"
    if k == "count_tiers":
        return None if int(v) == m.n_tiers else f"the skirt has {m.n_tiers} tiers"
    if k == "count_panels":
        return None if int(v) == m.n_skirt_panels else f"the skirt has {m.n_skirt_panels} panels"
    if k == "strapless":
        covered = [s for s, x in m.shoulders.items() if x]
        return None if has_top and not covered else "a shoulder is covered"
    if k == "one_shoulder":
        covered = [s for s, x in m.shoulders.items() if x]
        return None if len(covered) == 1 else f"{len(covered)} shoulders covered"
    if k == "fit":
        ease = m.torso_width_ratio
        if v == "loose" and has_top:
            return None if ease is None or ease > 1.15 else f"the chest ease is {ease:.2f}"
        if v == "fitted" and has_top:
            return None if ease is None or ease <= 1.2 else f"the chest ease is {ease:.2f}"
        return None
    if k in ("neck", "back"):
        if "hood" in parts:
            return "a hood replaces the neckline"
        if "collar" in parts and _turtle(g):
            return "a turtleneck replaces the neckline"
        where = ("left " if claim.side == "left" else "") + ("front" if k == "neck" else "back")
        shape = g.necklines.get(where)
        if shape is None:
            return None
        ok = v == shape or (
            v in ("square", "trapezoid") and shape in ("square", "trapezoid", "angular")
        )
        return None if ok else f"the {where} neckline is drawn as {shape}"
    if k == "event":
        sleeves = [x for x in m.sleeves.values() if x is not None]
        long_sleeves = bool(sleeves) and all(
            {"long", "three-quarter"} & g.sleeve_bands.get(s, frozenset())
            for s, x in m.sleeves.items()
            if x is not None
        )
        long_bottom = bool(g.bottom_bands & {"maxi", "floor-length", "full-length"})
        warm = "hood" in parts or ("collar" in parts and _turtle(g)) or long_sleeves
        if v == "cold":
            return (
                None
                if warm
                else "a cold-weather occasion for a garment with no hood, turtleneck or long sleeves"
            )
        if v == "hot":
            hot_bad = (
                "hood" in parts
                or ("collar" in parts and _turtle(g))
                or (long_sleeves and (long_bottom or not bottom))
            )
            return "a beach or heat occasion for a covered-up garment" if hot_bad else None
        if v == "office":
            bad = bool(g.bottom_bands & {"micro-mini"}) or (
                bottom == "pants" and g.bottom_bands <= {"short"}
            )
            return "an office occasion for a very short garment" if bad else None
    return None


def _turtle(g: GarmentFacts) -> bool:
    return g.collar_kind == "turtle"


def _bands_text(bands: frozenset[str]) -> str:
    return " / ".join(sorted(bands)) if bands else "nothing"


# --------------------------------------------------------------------------- rows


def check_text(text: str | None, g: GarmentFacts, where: str) -> list[Finding]:
    if not text:
        return []
    out = []
    seen = set()
    for c in claims(text):
        why = judge(c, g)
        if why and (c.words, why) not in seen:
            seen.add((c.words, why))
            out.append(Finding(where, c.words, why))
    return out


def check_sample(sample, body: Mapping | None = None) -> list[Finding]:
    """Every contradicted claim of one :class:`GarmentSample` (its title, keywords,
    description, occasion and edit instructions)."""
    pattern = sample.pattern()
    g = garment_facts(pattern, body)
    out = []
    out += check_text(sample.title, g, "title")
    out += check_text(", ".join(sample.keywords or ()), g, "keywords")
    out += check_text(sample.description, g, "description")
    out += check_text(sample.occasion, g, "occasion")
    for i, e in enumerate(_edits_of(sample)):
        if e.get("edited_specification") is None:
            continue
        from aipparel.data.check_edits import check_edit
        from aipparel.pattern import from_spec

        target = from_spec(e["edited_specification"])
        for why in check_edit(
            pattern,
            target,
            e.get("rule") or "",
            e.get("forward") or "",
            e.get("reverse") or "",
            body,
        ):
            out.append(Finding(f"edits[{i}]", e.get("modification") or "", why))
    return out


def _edits_of(sample) -> list[dict]:
    edits = getattr(sample, "edits", None)
    if edits is not None:
        return list(edits)
    if getattr(sample, "edited_specification", None) is None:
        return []
    return [
        {
            "rule": sample.edit_rule,
            "modification": sample.edit_modification,
            "forward": sample.edit_forward,
            "reverse": sample.edit_reverse,
            "edited_specification": sample.edited_specification,
        }
    ]


def _collar_kind(m: Measures, pattern: Pattern) -> str | None:
    """Tell a turtleneck from lapels: lapels fold back over the chest, so their
    seams are right-to-wrong; a turtleneck's are not."""
    names = {n for n, r in m.roles.items() if r == "collar"}
    if not names:
        return None
    folded = any(
        s.right_wrong and (s.a.panel in names or s.b.panel in names) for s in pattern.stitches
    )
    return "lapel" if folded else "turtle"


def summarize(results: Iterable[tuple[str, list[Finding]]]) -> dict:
    """Counts over (id, findings) pairs: garments with any contradiction, by field
    and by reason."""
    n = bad = 0
    by_field: Counter = Counter()
    by_why: Counter = Counter()
    examples = []
    flagged = []
    for gid, findings in results:
        n += 1
        if findings:
            bad += 1
            flagged.append(gid)
            if len(examples) < 40:
                examples.append({"id": gid, "findings": [f.to_dict() for f in findings]})
        for f in findings:
            by_field[f.field.split("[")[0]] += 1
            by_why[re.sub(r"\d+(\.\d+)?", "N", f.why)] += 1
    return {
        "garments": n,
        "with_contradiction": bad,
        "share": bad / n if n else 0.0,
        "by_field": dict(by_field.most_common()),
        "by_reason": dict(by_why.most_common(30)),
        "examples": examples,
        "flagged": flagged,  # every garment with a contradiction (training leaves them out)
    }


def flagged_ids(folder) -> set[str] | None:
    """The ids of the garments ``aipparel data check`` found a contradiction in
    (``FOLDER/check/check.json``); None when the folder was never checked."""
    import json
    from pathlib import Path

    path = Path(folder) / "check" / "check.json"
    if not path.exists():
        return None
    report = json.loads(path.read_text(encoding="utf-8"))
    if "flagged" in report:
        return set(report["flagged"])
    # a report written before "flagged" existed: its examples, when they are all
    examples = report.get("examples", [])
    if report.get("with_contradiction", 0) > len(examples):
        return None
    return {e["id"] for e in examples}


def language_stats(texts: Iterable[str]) -> dict:
    """How varied a set of texts is: distinct words, the share of distinct word
    3-grams among all 3-grams, and how often the most common openings (first
    three words) start a text."""
    words: Counter = Counter()
    grams: Counter = Counter()
    openings: Counter = Counter()
    n = 0
    for text in texts:
        if not text:
            continue
        n += 1
        toks = re.findall(r"[a-z0-9][a-z0-9'/-]*", text.lower())
        words.update(toks)
        grams.update(zip(toks, toks[1:], toks[2:], strict=False))
        openings[" ".join(toks[:3])] += 1
    total = sum(grams.values())
    return {
        "texts": n,
        "distinct_words": len(words),
        "distinct_3gram_share": len(grams) / total if total else 0.0,
        "top_openings": [[o, c, c / n] for o, c in openings.most_common(5)] if n else [],
    }


def check_dataset(
    path,
    split: str | None = None,
    limit: int | None = None,
    body: Mapping | None = None,
    progress=None,
) -> dict:
    """Check every garment of a built dataset folder; the report of
    :func:`summarize` with the language figures of the descriptions and
    occasions and the edit pairs' counts added."""
    from aipparel.data.dataset import read_dataset

    results = []
    descriptions, occasions_, instructions = [], [], []
    styles: Counter = Counter()
    rules: Counter = Counter()
    n_edits = 0
    for i, sample in enumerate(read_dataset(path, split=split)):
        if limit is not None and i >= limit:
            break
        results.append((sample.id, check_sample(sample, body)))
        descriptions.append(sample.description)
        occasions_.append(sample.occasion)
        styles[((sample.attributes or {}).get("description") or {}).get("style")] += 1
        for e in _edits_of(sample):
            n_edits += 1
            rules[e.get("rule")] += 1
            instructions += [e.get("forward"), e.get("reverse")]
        if progress:
            progress(i + 1)
    report = summarize(results)
    report["edit_pairs"] = n_edits
    report["edit_rule_shares"] = {r: c / n_edits for r, c in rules.most_common()} if n_edits else {}
    report["language"] = {
        "descriptions": language_stats(descriptions),
        "occasions": language_stats(occasions_),
        "instructions": language_stats(instructions),
        "all_text": language_stats(descriptions + occasions_ + instructions),
        "description_styles": dict(styles.most_common()),
    }
    return report


def report_markdown(report: Mapping) -> str:
    """The report as Markdown (what ``aipparel data check`` writes beside the JSON)."""
    lines = [
        "# Data check",
        "",
        f"{report['with_contradiction']} of {report['garments']} garments "
        f"({100 * report['share']:.2f}%) have a claim the pattern contradicts "
        f"({report.get('edit_pairs', 0)} edit pairs checked with them).",
        "",
        "| field | contradicted claims |",
        "|---|---|",
        *[f"| {k} | {v} |" for k, v in report["by_field"].items()],
        "",
        "| reason | claims |",
        "|---|---|",
        *[f"| {k} | {v} |" for k, v in report["by_reason"].items()],
        "",
    ]
    lang = report.get("language")
    if lang:
        lines += [
            "| texts | count | distinct words | distinct 3-grams | most common opening |",
            "|---|---|---|---|---|",
        ]
        for name in ("descriptions", "occasions", "instructions", "all_text"):
            st = lang[name]
            top = st["top_openings"][0] if st["top_openings"] else ["", 0, 0.0]
            lines.append(
                f"| {name} | {st['texts']} | {st['distinct_words']} | "
                f'{100 * st["distinct_3gram_share"]:.1f}% | "{top[0]}" ({100 * top[2]:.1f}%) |'
            )
        lines += [
            "",
            "Description styles: "
            + ", ".join(f"{k} {v}" for k, v in lang["description_styles"].items()),
            "",
        ]
    if report.get("edit_rule_shares"):
        top = max(report["edit_rule_shares"].items(), key=lambda kv: kv[1])
        lines += [f"Largest edit family: {top[0]} ({100 * top[1]:.1f}% of pairs).", ""]
    for ex in report.get("examples", [])[:10]:
        for f in ex["findings"]:
            lines.append(f'- `{ex["id"]}` {f["field"]}: "{f["claim"]}": {f["why"]}')
    return "\n".join(lines) + "\n"


def to_json(report: Mapping) -> str:
    return json.dumps(report, indent=2, sort_keys=False)
