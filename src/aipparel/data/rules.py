"""Rules from a garment to a title and keywords (GCD-MM step 1).

The *kind* of each part comes from the design parameters (a godet skirt, a V
neckline, band cuffs), but **every length and every component is read from the
pattern as worn** (:mod:`aipparel.data.measure`): skirt, trouser and top length
words from where the hem ends on the body, sleeve words from the sleeve's reach
with its cuff, and a hood, collar, cuff or waistband is named only where the
pattern has its panels. A neckline that a hood or turtleneck replaces is not
named (both cut their own round neck), nor the back of a lapel collar; an
asymmetric top is described half by half.

As in the paper's supplementary "Details on GCD-MM": categorical parameters give
labels (``meta.bottom: GodetSkirt`` -> "godet skirt"), continuous ones go through
the thresholds below, and dependent parameters are read only when the parameter
that enables them is set (insert count only for a godet skirt, sleeve words only
when there are sleeves, no neckline or collar when the top is strapless).

Each keyword is a ``Trait``: the part it belongs to, the keyword and synonymous
noun phrases that ``aipparel.data.captions`` uses to write the description.

Lengths are fractions of body measurements, read from GarmentCode's programs
(``assets/garment_programs``): every skirt length is a fraction of the leg
length *below the hip line* (Skirt2: ``skirt.length``; SkirtCircle,
AsymmSkirtCircle, SkirtManyPanels: ``flare-skirt.length``; PencilSkirt:
``pencil-skirt.length``; GodetSkirt: the length of its base skirt; SkirtLevels:
``levels-skirt.length``), trousers use ``pants.length`` of the leg length,
sleeves ``sleeve.length`` of the arm length, and the loose ``Shirt`` uses
``shirt.length`` of the shoulder-to-waist distance (a ``FittedShirt`` always ends
at the waist and ignores ``shirt.length``, ``width`` and ``flare``). Strapless
tops exist only for ``FittedShirt``; ``armhole_shape`` matters only without
sleeves; an asymmetric top (``left.enable_asym``) has no collar component.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from aipparel.data.measure import Measures, measure
from aipparel.garments import DesignError, DesignSpace, GarmentError, build

# --- thresholds: (upper bound, word); a value below the bound gets the word ---

SKIRT_LENGTHS: tuple[tuple[float, str], ...] = (
    (0.05, "micro-mini"),
    (0.30, "mini"),
    (0.55, "knee-length"),
    (0.75, "midi"),
    (0.90, "maxi"),
    (float("inf"), "floor-length"),
)
"""Skirt length, fraction of the leg length below the hip line."""

PANTS_LENGTHS: tuple[tuple[float, str], ...] = (
    (0.30, "short"),
    (0.55, "knee-length"),
    (0.80, "cropped"),
    (float("inf"), "full-length"),
)
"""``pants.length``, fraction of the leg length."""

MEASURED_SLEEVE_LENGTHS: tuple[tuple[float, str], ...] = (
    (0.38, "cap"),
    (0.53, "short"),
    (0.68, "elbow-length"),
    (0.86, "three-quarter"),
    (float("inf"), "long"),
)
"""Sleeve length words on the *measured* reach (shoulder point to the sleeve's end,
cuff included) as a fraction of the arm length: :attr:`Sleeve.fraction`. The
bounds are ``SLEEVE_LENGTHS``' carried through GarmentCode's sleeve geometry
(a cuffless sleeve of ``sleeve.length`` 0.2 / 0.4 / 0.6 / 0.85 reaches 0.38 /
0.53 / 0.68 / 0.86 of the arm, fitted on the 56 cuffless reference sleeves)."""

SLEEVE_LENGTHS: tuple[tuple[float, str], ...] = (
    (0.20, "cap"),
    (0.40, "short"),
    (0.60, "elbow-length"),
    (0.85, "three-quarter"),
    (float("inf"), "long"),
)
"""``sleeve.length``, fraction of the arm length."""

SHIRT_LENGTHS: tuple[tuple[float, str], ...] = (
    (0.95, "cropped"),
    (1.30, "waist-length"),
    (1.70, "hip-length"),
    (2.30, "tunic-length"),
    (float("inf"), "dress-length"),
)
"""``shirt.length`` of a loose Shirt, multiple of the shoulder-to-waist distance."""

DEEP_NECK = 1.0  # collar.fc_depth / bc_depth (x bust line) above this: deep / low back
WIDE_NECK = 0.6  # collar.width above this: wide neckline; below 0: narrow
LOOSE_SHIRT = 1.2  # measured chest reach (x bust / 4, Measures.torso_width_ratio) above: loose
SHIRT_FLARE = (0.9, 1.25)  # shirt.flare below / above: tapered / flared hem
SLEEVE_END = (0.6, 1.5)  # sleeve.end_width below / above: tapered / bell sleeves
PUFF_RUFFLE = 1.4  # sleeve.connect_ruffle above this: gathered sleeve cap
SUNS = (0.4, 0.8, 1.3)  # flare-skirt.suns: slight / flared / full / very full
A_LINE_FLARE = 8  # skirt.flare (Skirt2, int) at or above this: A-line
GATHER_RUFFLE = 1.3  # skirt.ruffle / levels-skirt.level_ruffle above this: gathered
PENCIL_FLARE = (0.9, 1.2)  # pencil-skirt.flare below / above: tapered / flared hem
SLIT = 0.15  # pencil-skirt slits and Skirt2 bottom_cut above this count
LOW_RISE = 0.75  # *.rise below this: low-rise (ignored under a fitted top)
WIDE_LEG = 1.25  # pants.width above this: wide-leg
PANTS_FLARE = (0.8, 1.1)  # pants.flare below / above: tapered / flared legs
WIDE_BAND = (0.2, 0.5)  # waistband.width below / above: narrow / wide
WIDE_GODET = 30  # godet-skirt.insert_w (cm) above this: wide godets
HIGH_LOW = 0.5  # flare-skirt.asymm.front_length below this: high-low hem


@dataclass(frozen=True)
class Trait:
    """One keyword, the part it belongs to and the phrases that can say it.

    ``part`` is one of ``top``, ``neck``, ``sleeve``, ``waist``, ``bottom``; a
    ``head`` trait names the part itself ("a midi circle skirt") and opens its
    sentence. ``phrases`` are noun phrases, synonyms of each other.
    """

    part: str
    keyword: str
    phrases: tuple[str, ...]
    head: bool = False


def band(value: float, table: tuple[tuple[float, str], ...]) -> str:
    """The word of the first band whose upper bound exceeds ``value``."""
    for bound, word in table:
        if value < bound:
            return word
    return table[-1][1]


def with_article(phrase: str) -> str:
    """``a`` or ``an`` before a singular noun phrase ("an A-line", "a one-shoulder")."""
    vowel = phrase[:1].lower() in "aeiou" and not phrase.lower().startswith(("one", "uni", "eu"))
    return ("an " if vowel else "a ") + phrase


# --- rules: design values -> traits -----------------------------------------

NECKLINES = {
    "CircleNeckHalf": ("round neckline", ("round neckline", "rounded neckline")),
    "CurvyNeckHalf": ("curvy neckline", ("curvy neckline", "wavy curved neckline")),
    "VNeckHalf": ("V-neckline", ("V-neckline", "V-shaped neckline")),
    "SquareNeckHalf": ("square neckline", ("square neckline", "squared neckline")),
    "TrapezoidNeckHalf": ("trapezoid neckline", ("trapezoid neckline", "trapezoid-shaped neck")),
    "CircleArcNeckHalf": ("scoop neckline", ("scoop neckline", "arched scoop neck")),
    "Bezier2NeckHalf": (
        "sweetheart-curve neckline",
        ("sweetheart-curve neckline", "soft S-curve neckline"),
    ),
}
BACKS = {
    "CircleNeckHalf": ("round back", ("round back neckline", "rounded back")),
    "CurvyNeckHalf": ("curvy back", ("curvy back neckline", "wavy back")),
    "VNeckHalf": ("V-back", ("V-back", "V-shaped back")),
    "SquareNeckHalf": ("square back", ("square back", "squared back neckline")),
    "TrapezoidNeckHalf": ("trapezoid back", ("trapezoid back", "trapezoid back neckline")),
    "CircleArcNeckHalf": ("scoop back", ("scoop back", "arched back neckline")),
    "Bezier2NeckHalf": ("curved back", ("S-curved back", "curved back neckline")),
}
_ARMHOLES = {
    "ArmholeSquare": ("square armholes", ("square armholes", "squared-off armholes")),
    "ArmholeAngle": ("angled armholes", ("angled armholes", "slanted armholes")),
    "ArmholeCurve": ("curved armholes", ("curved armholes", "rounded armholes")),
}
CUFFS = {
    "CuffBand": ("band cuffs", ("band cuffs", "straight cuff bands")),
    "CuffSkirt": ("flared cuffs", ("flared cuffs", "frilled cuffs")),
    "CuffBandSkirt": ("banded flared cuffs", ("banded flared cuffs", "cuff bands with a frill")),
}
SKIRT_NOUNS = {
    "SkirtCircle": ("circle skirt", ("circle skirt", "circular skirt")),
    "AsymmSkirtCircle": (
        "asymmetric circle skirt",
        ("asymmetric circle skirt", "uneven circle skirt"),
    ),
    "GodetSkirt": ("godet skirt", ("godet skirt", "skirt with godet inserts")),
    "Skirt2": ("two-panel skirt", ("two-panel skirt", "front-and-back panel skirt")),
    "SkirtManyPanels": ("paneled skirt", ("paneled skirt", "gored skirt")),
    "PencilSkirt": ("pencil skirt", ("pencil skirt", "fitted pencil skirt")),
    "SkirtLevels": ("tiered skirt", ("tiered skirt", "layered tier skirt")),
}
_SLEEVE_TITLES = {
    "cap": "cap-sleeve",
    "short": "short-sleeve",
    "elbow-length": "elbow-sleeve",
    "three-quarter": "three-quarter-sleeve",
    "long": "long-sleeve",
}
_LENGTH_SYNONYMS = {
    "micro-mini": ("micro-mini", "very short"),
    "mini": ("mini", "short"),
    "knee-length": ("knee-length", "knee-grazing"),
    "midi": ("midi", "mid-calf"),
    "maxi": ("maxi", "ankle-grazing"),
    "floor-length": ("floor-length", "floor-sweeping"),
}


def _t(part: str, keyword: str, *phrases: str, head: bool = False) -> Trait:
    return Trait(part, keyword, tuple(phrases) or (keyword,), head)


def _bottom_length(v: dict, bottom: str) -> float:
    if bottom == "Skirt2":
        return v["skirt"]["length"]
    if bottom == "PencilSkirt":
        return v["pencil-skirt"]["length"]
    if bottom == "GodetSkirt":
        return _bottom_length(v, v["godet-skirt"]["base"])
    if bottom == "SkirtLevels":
        return v["levels-skirt"]["length"]
    return v["flare-skirt"]["length"]


def _measured_bottom(v: dict, bottom: str, m: Measures) -> float:
    """The bottom's measured length (fraction of the leg below the hip line); the
    length parameter only where the pattern gives no hem (never for a built one)."""
    if m.bottom_length is not None:
        return m.bottom_length
    return v["pants"]["length"] if bottom == "Pants" else _bottom_length(v, bottom)


def _bottom_rise(v: dict, bottom: str) -> float:
    group = {
        "Skirt2": "skirt",
        "PencilSkirt": "pencil-skirt",
        "SkirtLevels": "levels-skirt",
        "Pants": "pants",
    }.get(bottom, "flare-skirt")
    if bottom == "GodetSkirt":
        return _bottom_rise(v, v["godet-skirt"]["base"])
    return v[group]["rise"]


def _top_traits(v: dict, m: Measures) -> tuple[list[Trait], dict]:
    """Bodice, neckline and sleeve traits, and the facts the title needs."""
    upper = v["meta"]["upper"]
    fitted = upper == "FittedShirt"
    asym = v["left"]["enable_asym"]
    shoulders = dict(m.shoulders) or {"right": True, "left": True}
    right_off, left_off = not shoulders.get("right", True), not shoulders.get("left", True)
    traits: list[Trait] = []
    facts: dict[str, Any] = {"fitted": fitted, "sleeves": None, "loose": False}
    if fitted:
        traits.append(
            _t("top", "fitted bodice", "fitted bodice", "close-fitting darted bodice", head=True)
        )
    else:
        length = band(m.top_length if m.top_length is not None else 1.0, SHIRT_LENGTHS)
        facts["shirt_length"] = length
        traits.append(_t("top", f"{length} shirt", f"{length} shirt", f"{length} top", head=True))
        if m.torso_width_ratio is not None and m.torso_width_ratio > LOOSE_SHIRT:
            facts["loose"] = True
            traits.append(_t("top", "loose fit", "loose, roomy fit", "relaxed wide cut"))
        if v["shirt"]["flare"] < SHIRT_FLARE[0]:
            traits.append(_t("top", "tapered top hem", "inward-tapered hem", "narrowed hem"))
        elif v["shirt"]["flare"] > SHIRT_FLARE[1]:
            traits.append(_t("top", "flared top hem", "outward-flared hem", "swinging flared hem"))
    if right_off and left_off:
        traits.append(
            _t("top", "strapless", "strapless neckline", "bare-shouldered strapless top edge")
        )
        facts["strapless"] = True
        return traits, facts
    facts["strapless"] = False
    if right_off != left_off:
        bare = "right" if right_off else "left"
        traits.append(
            _t(
                "top",
                "one-shoulder",
                f"one-shoulder cut, bare on the {bare}",
                f"single-shoulder cut with the {bare} shoulder bare",
            )
        )
    elif asym and m.asymmetric:
        traits.append(
            _t("top", "asymmetric bodice", "asymmetric left and right halves", "mismatched sides")
        )
    # The halves with shoulders decide necklines and sleeves, each described.
    halves = [("right", v)] if not right_off else []
    if asym and not left_off:
        halves.append(("left", v["left"]))
    elif not asym and not left_off:
        halves.append(("left", v))
    collar = _collar_kind(v, m)
    facts["collar"] = collar
    first = halves[0][1] if halves else v
    at = halves[0][0] if halves else "right"
    own = _neck_traits(first, v, collar, None, m, at)
    traits += own
    if len(halves) == 2 and halves[1][1] is not first:
        left_neck = _neck_traits(halves[1][1], v, collar, "left", m, "left")
        right_keys = {t.keyword for t in own}
        traits += [t for t in left_neck if t.keyword.removesuffix(" on the left") not in right_keys]
    sleeves = {side: m.sleeves.get(side) for side, _ in halves}
    facts["sleeve_sides"] = sorted(k for k, x in sleeves.items() if x is not None)
    words = {}
    for side, _half in halves:
        words[side] = (
            None if sleeves[side] is None else band(sleeves[side].fraction, MEASURED_SLEEVE_LENGTHS)
        )
    present = [side for side, _ in halves if sleeves[side] is not None]
    facts["all_sleeves"] = {words[side] for side, _ in halves}
    same = (
        len(present) == len(halves)
        and len({words[x] for x in present}) <= 1
        and (len({bool(sleeves[x].cuff) for x in present}) <= 1)
    )
    if len(present) == 2 and same:
        # the halves' sleeves say the same only if their shapes read alike too
        said = [_sleeve_traits(h["sleeve"], sleeves[side], words[side]) for side, h in halves]
        same = {t.keyword for t in said[0][0]} == {t.keyword for t in said[1][0]}
    if len(present) == 2 and same:
        sl, facts["sleeves"] = said[0]
        traits += sl
    elif not present:
        sl, _ = _sleeve_traits({**first["sleeve"], "sleeveless": True}, None, None)
        traits += sl
    else:
        # one sleeve, or two different ones: each side said
        facts["sleeves"] = words[present[0]] if len(present) == 1 else words.get("right")
        if len(present) == 1 and len(halves) == 2:
            traits.append(
                _t(
                    "sleeve",
                    "single sleeve",
                    f"sleeve on the {present[0]} only",
                    f"one sleeve, on the {present[0]}",
                )
            )
        for side, half in halves:
            sl, _ = _sleeve_traits(
                half["sleeve"]
                if sleeves[side] is not None
                else {**half["sleeve"], "sleeveless": True},
                sleeves[side],
                words[side],
            )
            traits += [_sided(t, side) for t in sl]
    return traits, facts


def _sided(t: Trait, side: str) -> Trait:
    """A trait of one half: ``long sleeves on the left``."""
    return Trait(
        t.part, f"{t.keyword} on the {side}", tuple(f"{p} on the {side}" for p in t.phrases)
    )


def _collar_kind(v: dict, m: Measures) -> str | None:
    """The collar component the pattern really has: hood, turtleneck, lapel or None."""
    style = v["collar"]["component"]["style"]
    if "hood" in m.parts:
        return "hood"
    if "collar" in m.parts:
        if style == "Turtle":
            return "turtleneck"
        if style == "SimpleLapel":
            return "standing lapel" if v["collar"]["component"]["lapel_standing"] else "lapel"
        return "collar"
    return None


_DRAWN = {
    "CircleNeckHalf": "arc",
    "CircleArcNeckHalf": "arc",
    "CurvyNeckHalf": "cubic",
    "SquareNeckHalf": "square",
    "TrapezoidNeckHalf": "trapezoid",
    "VNeckHalf": "v",
    "Bezier2NeckHalf": "quadratic",
}
_BY_DRAWING = {
    "arc": "CircleNeckHalf",
    "cubic": "CurvyNeckHalf",
    "square": "SquareNeckHalf",
    "trapezoid": "TrapezoidNeckHalf",
    "angular": "TrapezoidNeckHalf",
    "v": "VNeckHalf",
    "quadratic": "Bezier2NeckHalf",
}


def _drawn_shape(named: str, drawn: str | None) -> str:
    """The neckline shape to name: the design's, unless the pattern draws another
    (a trapezoid whose sides meet in a point is a V)."""
    if drawn is None or _DRAWN.get(named) == drawn:
        return named
    if {_DRAWN.get(named), drawn} == {"square", "trapezoid"}:
        return named
    return _BY_DRAWING.get(drawn, named)


def _neck_traits(
    half: dict, v: dict, collar: str | None, side: str | None, m: Measures, at: str = "right"
) -> list[Trait]:
    """Neckline traits of one half (``side`` None: the garment's, or the right
    half's). A hood or turtleneck replaces the neckline: only the component is
    named. A lapel collar folds along the front neckline and cuts a round back."""
    traits: list[Trait] = []
    if side is None:
        if collar == "hood":
            traits.append(_t("neck", "hood", "two-panel hood", "attached hood"))
        elif collar == "turtleneck":
            traits.append(_t("neck", "turtleneck", "turtleneck collar", "tall turtle collar"))
        elif collar == "standing lapel":
            traits.append(
                _t("neck", "standing lapel collar", "standing lapel collar", "upright lapels")
            )
        elif collar == "lapel":
            traits.append(_t("neck", "lapel collar", "lapel collar", "folded-down lapels"))
    if collar in ("hood", "turtleneck"):
        return traits
    shape = half["collar"]
    front = _drawn_shape(shape["f_collar"], m.necklines.get(f"{at} front"))
    back = _drawn_shape(shape["b_collar"], m.necklines.get(f"{at} back"))
    keyword, phrases = NECKLINES[front]
    if v["collar"]["fc_depth"] > DEEP_NECK:
        keyword, phrases = f"deep {keyword}", tuple(f"deep {p}" for p in phrases)
    neck = [_t("neck", keyword, *phrases)]
    if collar is None and (back != front or v["collar"]["bc_depth"] > DEEP_NECK):
        keyword, phrases = BACKS[back]
        if v["collar"]["bc_depth"] > DEEP_NECK:
            keyword, phrases = f"low {keyword}", tuple(f"low {p}" for p in phrases)
        neck.append(_t("neck", keyword, *phrases))
    if side is None:
        if shape["width"] > WIDE_NECK:
            neck.append(_t("neck", "wide neck opening", "wide neck opening", "broad neck opening"))
        elif shape["width"] < 0:
            neck.append(
                _t("neck", "narrow neck opening", "narrow neck opening", "small neck opening")
            )
    return traits + (neck if side is None else [_sided(t, side) for t in neck])


def _sleeve_traits(s: dict, measured, length: str | None) -> tuple[list[Trait], str | None]:
    """Sleeve traits of one half: the shape from the design, the length word from
    the measured reach (``length``), the cuff where the pattern has one."""
    if s["sleeveless"] or measured is None:
        keyword, phrases = _ARMHOLES[s["armhole_shape"]]
        return [
            _t("sleeve", "sleeveless", "sleeveless cut", "no sleeves"),
            _t("sleeve", keyword, *phrases),
        ], None
    noun = "cap sleeves" if length == "cap" else f"{length} sleeves"
    traits = [_t("sleeve", noun, noun, noun.replace("sleeves", "set-in sleeves"))]
    if s["end_width"] < SLEEVE_END[0]:
        traits.append(
            _t("sleeve", "tapered sleeves", "sleeves narrowing to the wrist", "tapered sleeve ends")
        )
    elif s["end_width"] > SLEEVE_END[1]:
        traits.append(
            _t("sleeve", "bell sleeves", "bell-shaped sleeve ends", "wide bell sleeve openings")
        )
    if s["connect_ruffle"] > PUFF_RUFFLE:
        traits.append(
            _t("sleeve", "gathered sleeve caps", "gathered sleeve caps", "puffed sleeve heads")
        )
    if s["standing_shoulder"]:
        traits.append(
            _t("sleeve", "standing shoulders", "standing shoulders", "raised structured shoulders")
        )
    if measured.cuff and s["cuff"]["type"]:
        keyword, phrases = CUFFS[s["cuff"]["type"]]
        traits.append(_t("sleeve", keyword, *phrases))
    return traits, length


def _skirt_traits(v: dict, bottom: str, m: Measures) -> tuple[list[Trait], str]:
    length = band(_measured_bottom(v, bottom, m), SKIRT_LENGTHS)
    noun_kw, nouns = SKIRT_NOUNS[bottom]
    if bottom == "GodetSkirt" and v["godet-skirt"]["base"] == "PencilSkirt":
        noun_kw, nouns = (
            "pencil godet skirt",
            ("pencil godet skirt", "pencil skirt with godet inserts"),
        )
    heads = tuple(f"{word} {n}" for word in _LENGTH_SYNONYMS[length] for n in nouns)
    traits = [
        _t("bottom", noun_kw, *heads, head=True),
        _t("bottom", length, f"{length} hemline", f"{length} hem"),
    ]
    fs = v["flare-skirt"]
    if bottom in ("SkirtCircle", "AsymmSkirtCircle", "SkirtManyPanels"):
        i = sum(fs["suns"] >= t for t in SUNS)
        word, adjective = (
            ("slight flare", "slightly flared"),
            ("flared", "flared"),
            ("full flare", "full, flowing"),
            ("very full flare", "very full"),
        )[i]
        traits.append(_t("bottom", word, f"{adjective} silhouette", f"{adjective} sweep"))
        # GarmentCode cuts the hem of circle skirts only (SkirtManyPanels ignores it)
        if fs["cut"]["add"] and bottom != "SkirtManyPanels":
            traits.append(_t("bottom", "hem cut-out", "cut-out at the hem", "notched hem opening"))
    if bottom == "AsymmSkirtCircle":
        if fs["asymm"]["front_length"] < HIGH_LOW:
            traits.append(
                _t(
                    "bottom",
                    "high-low hem",
                    "high-low hem, shorter in front",
                    "hem rising at the front",
                )
            )
        else:
            traits.append(
                _t(
                    "bottom",
                    "slightly uneven hem",
                    "slightly uneven hem",
                    "gently asymmetric hemline",
                )
            )
    if bottom == "SkirtManyPanels":
        n = fs["skirt-many-panels"]["n_panels"]
        traits.append(_t("bottom", f"{n} panels", f"{n} vertical panels", f"{n} gores"))
        if fs["skirt-many-panels"]["panel_curve"] != 0:
            traits.append(
                _t("bottom", "curved panel seams", "curved panel seams", "curving gore seams")
            )
    base = v["godet-skirt"]["base"] if bottom == "GodetSkirt" else bottom
    if bottom == "SkirtLevels":
        base = v["levels-skirt"]["base"]
    if base == "Skirt2" and bottom != "SkirtLevels":
        sk = v["skirt"]
        if sk["flare"] >= A_LINE_FLARE:
            traits.append(_t("bottom", "A-line", "A-line shape", "widening A-line cut"))
        if sk["ruffle"] > GATHER_RUFFLE:  # Skirt2 always gathers its top by skirt.ruffle
            traits.append(_t("bottom", "gathered waist", "gathered waist", "waist gathers"))
        if sk["bottom_cut"] > SLIT and bottom == "Skirt2":
            traits.append(_t("bottom", "side hem cuts", "cut-away side hem", "side hem cuts"))
    if base == "PencilSkirt" and bottom != "SkirtLevels":
        ps = v["pencil-skirt"]
        if ps["flare"] < PENCIL_FLARE[0]:
            traits.append(
                _t("bottom", "tapered skirt hem", "hem tapering inward", "narrow tapered hem")
            )
        elif ps["flare"] > PENCIL_FLARE[1]:
            traits.append(
                _t("bottom", "flared skirt hem", "hem flaring outward", "slightly flared hem")
            )
        if bottom == "PencilSkirt":
            for side in ("front", "back", "left", "right"):
                if ps[f"{side}_slit"] > SLIT:
                    traits.append(
                        _t("bottom", f"{side} slit", f"{side} slit", f"slit at the {side}")
                    )
    if bottom == "GodetSkirt":
        g = v["godet-skirt"]
        n = g["num_inserts"]
        traits.append(_t("bottom", f"{n} godets", f"{n} godet inserts", f"{n} triangular godets"))
        if g["insert_w"] > WIDE_GODET:
            traits.append(_t("bottom", "wide godets", "wide godet wedges", "broad godets"))
    if bottom == "SkirtLevels":
        lv = v["levels-skirt"]
        tiers = lv["num_levels"] + 1
        traits.append(_t("bottom", f"{tiers} tiers", f"{tiers} tiers", f"{tiers} stacked levels"))
        if lv["level_ruffle"] > GATHER_RUFFLE:
            traits.append(_t("bottom", "ruffled tiers", "ruffled tier seams", "gathered tiers"))
    return traits, length


def pants_keyword(length: str) -> str:
    """The keyword of trousers in a ``PANTS_LENGTHS`` band ("knee-length shorts",
    "full-length trousers")."""
    return {"short": "shorts", "knee-length": "knee-length shorts"}.get(
        length, f"{length} trousers"
    )


def _pants_traits(v: dict, m: Measures) -> tuple[list[Trait], str]:
    p = v["pants"]
    length = band(_measured_bottom(v, "Pants", m), PANTS_LENGTHS)
    noun = "shorts" if length in ("short", "knee-length") else "trousers"
    kw = pants_keyword(length)
    syn = {"short": "short shorts", "knee-length": "bermuda shorts"}.get(length, f"{length} pants")
    traits = [_t("bottom", kw, kw, syn, head=True)]
    if p["width"] > WIDE_LEG:
        traits.append(_t("bottom", "wide legs", "wide legs", "roomy wide-leg cut"))
    if p["flare"] < PANTS_FLARE[0]:
        traits.append(_t("bottom", "tapered legs", "legs tapering to the hem", "tapered legs"))
    elif p["flare"] > PANTS_FLARE[1]:
        traits.append(_t("bottom", "flared legs", "flared legs", "bell-bottom flare"))
    if p["cuff"]["type"] and "pants_cuff" in m.parts:
        keyword, phrases = CUFFS[p["cuff"]["type"]]
        traits.append(
            _t(
                "bottom",
                keyword.replace("cuffs", "leg cuffs"),
                *(x + " on the legs" for x in phrases),
            )
        )
    return traits, noun


def traits(
    design: dict,
    space: DesignSpace | None = None,
    measures: Measures | None = None,
    *,
    pattern=None,
    body=None,
) -> tuple[str, list[Trait], dict]:
    """Title, traits and facts of a design (any form ``space.to_values`` reads) as
    its pattern is worn: ``measures`` of its pattern, else measured on ``pattern``,
    else on the pattern the design builds to (on ``body``).

    Raises ``DesignError`` for a faulty design or one with no parts at all.
    """
    v = (space or _default_space()).to_values(design)
    upper, bottom, wb = v["meta"]["upper"], v["meta"]["bottom"], v["meta"]["wb"]
    if not (upper or bottom or wb):
        raise DesignError("meta", "empty garment: upper, bottom and wb are all null")
    if measures is None:
        if pattern is None:
            try:
                pattern = build(v, body)
            except GarmentError as err:
                raise DesignError("meta", f"cannot build the design to measure it: {err}") from None
        measures = measure(pattern, body)
    m = measures
    out: list[Trait] = []
    facts: dict[str, Any] = {
        "upper": upper,
        "bottom": bottom,
        "strapless": False,
        "sleeves": None,
        "measures": m,
    }
    if upper:
        top, top_facts = _top_traits(v, m)
        out += top
        facts.update(top_facts)
    if wb and "waistband" in m.parts:
        width = v["waistband"]["width"]
        size = "wide " if width > WIDE_BAND[1] else "narrow " if width < WIDE_BAND[0] else ""
        kind = "fitted" if wb == "FittedWB" else "straight"
        kw = f"{size}{kind} waistband"
        out.append(_t("waist", kw, kw, f"{size}{kind} waist band"))
    if bottom == "Pants":
        bt, facts["bottom_length"] = _pants_traits(v, m)
        facts["bottom_band"] = band(_measured_bottom(v, bottom, m), PANTS_LENGTHS)
        out += bt
    elif bottom:
        bt, facts["bottom_length"] = _skirt_traits(v, bottom, m)
        facts["bottom_band"] = facts["bottom_length"]
        out += bt
    if bottom and not (upper == "FittedShirt") and _bottom_rise(v, bottom) < LOW_RISE:
        out.append(_t("bottom", "low rise", "low-rise waistline", "low-slung waist"))
    facts["keywords"] = {t.keyword for t in out}
    return _title(v, facts, out), out, facts


def _title(v: dict, facts: dict, out: list[Trait]) -> str:
    upper, bottom = facts["upper"], facts["bottom"]
    lead = ""
    kw = facts["keywords"]
    if upper:
        if facts["strapless"]:
            lead = "strapless "
        elif facts["sleeves"] is None and not any("single sleeve" == k for k in kw):
            lead = "sleeveless "
        else:
            lead = _SLEEVE_TITLES.get(facts["sleeves"], "") + " " if facts["sleeves"] else ""
        if "one-shoulder" in kw:
            lead = "one-shoulder " + ("" if facts["sleeves"] is None else lead)
        if "single sleeve" in kw:
            lead = "one-sleeve "
        elif len(facts.get("sleeve_sides", ())) == 2 and any(
            k.endswith(" on the left") and "sleeve" in k for k in kw
        ):
            lead = "asymmetric-sleeve "
        if "hood" in kw:
            lead += "hooded "
    fit = "fitted " if facts.get("fitted") else "loose " if facts.get("loose") else ""
    heads = {t.part: t.keyword for t in out if t.head}
    heads["bottom_length"] = facts.get("bottom_length", "")
    if upper and bottom == "Pants":
        return f"{lead}{fit}jumpsuit with {heads['bottom']}"
    if upper and bottom:
        return f"{lead}{fit}dress with {with_article(_skirt_phrase(v, bottom, heads))}"
    if upper:
        length = facts.get("shirt_length")
        noun = {"cropped": "crop top", "tunic-length": "tunic", "dress-length": "shirt dress"}.get(
            length, "fitted top" if facts.get("fitted") else "shirt"
        )
        if noun == "fitted top":
            fit = ""
        return f"{lead}{fit}{noun}"
    if bottom == "Pants":
        return heads["bottom"]
    if bottom:
        return _skirt_phrase(v, bottom, heads)
    # a lone waistband (GarmentCode rejects these as empty)
    return next((t.keyword for t in out if t.part == "waist"), "waistband")


def _skirt_phrase(v: dict, bottom: str, heads: dict[str, str]) -> str:
    """The length word and the skirt's head keyword, as in "midi circle skirt"."""
    return f"{heads['bottom_length']} {heads['bottom']}"


_SPACE: DesignSpace | None = None


def _default_space() -> DesignSpace:
    global _SPACE
    if _SPACE is None:
        _SPACE = DesignSpace.default()
    return _SPACE
