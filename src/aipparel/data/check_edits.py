"""Check an edit pair's instructions against the two patterns.

:func:`check_edit` reads what an edit instruction claims (a keyword and regular
expression lexicon over the text, never the template or design that wrote it),
re-derives from the source and target patterns alone what changed (panel roles
of :func:`aipparel.data.measure.panel_role`, lengths of
:func:`aipparel.data.measure.measure`, outline distances) and returns one
message per claim the geometry contradicts. An empty list: nothing contradicts.

What is measured
----------------
- **Parts**: the panel roles of each pattern (``hood``, ``collar``, ``sleeve``,
  ``sleeve_cuff``, ``waistband``, ``godet`` ...), the strap per side
  (``Measures.shoulders``), the counts of godets, tiers and skirt panels.
- **Lengths** (cm): a sleeve's ``length_cm`` (shoulder point to sleeve end, cuff
  included), the bottom's hem height ``bottom_hem_y`` and the top's hem height
  ``top_hem_y``. A length that moves less than ``LENGTH_MIN_CM`` has not
  changed. The sleeve percentage is the change of ``length_cm``; a bottom's
  percentage is that of its length from the body's waist to the hem; a top's
  that of its length from the shirt top (``Landmarks.shirt_top``) to its hem.
- **Outlines**: :func:`outline_change`, the largest symmetric Hausdorff distance
  between a panel's world outline in the source and in the target, over the
  panels of some roles (torso panels for necklines).
- **Halves**: :func:`half_differences` compares an asymmetric top's left
  panels with the mirror image of its right ones: strap, front and back
  neckline (the torso edges GarmentCode labels ``<side>_collar``), armhole
  (``<side>_armhole`` edges), bodice (the rest of the torso outline), sleeve
  presence, sleeve length, cuff and sleeve shape.

Rules (each claim read from one instruction, forward: source -> target, reverse:
target -> source)
---------------------------------------------------------------------------
1. *Direction*: "longer", "lengthen", "extend", "add length" / "shorter",
   "shorten", "take up the hem" with a part noun (sleeve; skirt, trousers,
   pants, shorts; shirt, top, bodice): the part's measured length must change
   that way by at least ``LENGTH_MIN_CM``; else "wrong direction" or "did not
   change".
2. *Amounts*: "about N cm" must be within ``max(CM_TOL, CM_REL_TOL * change)``
   of the measured change; "about N%" within ``PCT_TOL`` points of the measured
   percentage.
3. *Length bands*: a band word of the part ("knee-length", "three-quarter
   sleeves", "cropped") names the target's measured band; in "turn the A into
   B", and after "dropping", the words before refer to the source. Sleeve bands
   are ``aipparel.data.edits.MEASURED_SLEEVE_LENGTHS`` of ``Sleeve.fraction``,
   skirt and trouser bands ``SKIRT_LENGTHS`` / ``PANTS_LENGTHS`` of
   ``bottom_length``, top bands ``SHIRT_LENGTHS`` of ``top_length``.
4. *Parts added or removed*: "add / attach / give it / put ... on X" needs X in
   the target and not in the source; "remove / take off / leave out / no X /
   without X / sleeveless / strapless" the reverse (hood, collar, turtleneck,
   lapel, sleeve, cuff, waistband, strap, slit, cut-out). "replace the X with
   Y" needs Y in the target.
5. *Counts*: "N godets" / "N tiers" / "N panels" (the number the text ends
   with, or after "to" / "instead of") must be the target's count.
6. *Outline*: a neckline shape change (a neckline word with change, replace,
   turn, switch, reshape, instead of) must move the torso outline by at least
   ``OUTLINE_MIN_CM``.
7. *Symmetry*: a text about the halves ("symmetric", "asymmetric", "left half",
   "left side", "one-shoulder", "single sleeve", "only the right") must name
   every category of :func:`half_differences` of the asymmetric pattern of the
   two, and name none that does not differ. Clauses are read by keyword:
   "strap"/"shoulder" strap, "back" + "neck" back neckline, "neck" neckline,
   "armhole" armhole, "bodice"/"side"/"wider"/"narrower"/"flare" bodice, "cuff"
   cuff, "sleeve" + "longer"/"shorter"/"cm" sleeve length, "sleeve" + "add"/
   "remove"/"no"/"single"/"only" sleeve presence, "reshape" + "sleeve" sleeve shape.

:func:`survey` runs :func:`check_edit` on the pairs of sampled garments
(``python -m aipparel.data.check_edits --garments 300``) and prints the
contradiction rate, the median error of stated percentages and the family
shares.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from scipy.spatial.distance import cdist

from aipparel.data.edits import MEASURED_SLEEVE_LENGTHS
from aipparel.data.measure import Measures, landmarks, measure, panel_role, side_of
from aipparel.data.rules import PANTS_LENGTHS, SKIRT_LENGTHS, band
from aipparel.pattern.geometry import panel_outline
from aipparel.pattern.placement import to_world
from aipparel.pattern.spec import Pattern, differences

__all__ = [
    "CM_REL_TOL",
    "CM_TOL",
    "HALF_TOL_CM",
    "LENGTH_MIN_CM",
    "MEASURED_SLEEVE_LENGTHS",
    "OUTLINE_MIN_CM",
    "PCT_TOL",
    "check_edit",
    "half_differences",
    "outline_change",
    "survey",
]

#: a neckline edit must move the torso outline at least this far (cm). On 150
#: sampled neckline edits (front and back, seed 7) the largest outline distance
#: was 0-1.25 cm for 6% of them (a shape the neck opening hides: a V of
#: depth 0, a scoop of a round), none fell in 1.3-1.9 cm, and the rest spread
#: continuously from 1.9 cm (median 5.9 cm): 2 cm separates the two groups.
OUTLINE_MIN_CM = 2.0
LENGTH_MIN_CM = 2.0  # a length that moves less has not changed
HALF_TOL_CM = 1.0  # mirrored halves further apart than this differ
CM_TOL = 1.5  # "about N cm": absolute tolerance (cm) ...
CM_REL_TOL = 0.2  # ... or this share of the measured change, whichever is larger
PCT_TOL = 5.0  # "about N%": tolerance in percentage points
SPACING = 1.0  # cm between outline sample points

# --------------------------------------------------------------------------- geometry


def _resample(line: np.ndarray, spacing: float = SPACING, closed: bool = True) -> np.ndarray:
    if closed and len(line) > 1:
        line = np.vstack([line, line[:1]])
    seg = np.linalg.norm(np.diff(line, axis=0), axis=1)
    total = float(seg.sum())
    if total <= 0:
        return line[:1]
    s = np.concatenate([[0.0], np.cumsum(seg)])
    t = np.linspace(0.0, total, max(2, int(np.ceil(total / spacing)) + 1))
    return np.column_stack([np.interp(t, s, line[:, k]) for k in range(line.shape[1])])


def world_outline(pattern: Pattern, name: str) -> np.ndarray:
    """A panel's outline in world coordinates (cm), a point every ``SPACING`` cm."""
    panel = pattern.panels[name]
    return to_world(panel, _resample(panel_outline(panel, 0.2)))


def _edge_points(pattern: Pattern, name: str, labels: set[str]) -> np.ndarray:
    """World points of a panel's edges whose label is in ``labels``."""
    panel = pattern.panels[name]
    outline = panel_outline(panel, 0.2)
    verts = np.asarray(panel.vertices, dtype=float)
    out = []
    for e in panel.edges:
        if e.label not in labels:
            continue
        s, t = verts[e.start], verts[e.end]
        # the outline points of this edge: from its start vertex to the next vertex
        i = int(np.argmin(np.linalg.norm(outline - s, axis=1)))
        j = int(np.argmin(np.linalg.norm(outline - t, axis=1)))
        seg = outline[i : j + 1] if j >= i else np.vstack([outline[i:], outline[: j + 1]])
        out.append(_resample(seg, SPACING, closed=False))
    if not out:
        return np.zeros((0, 3))
    return to_world(panel, np.vstack(out))


def hausdorff(a: np.ndarray, b: np.ndarray) -> float:
    """Symmetric Hausdorff distance of two point sets (inf if one is empty)."""
    if len(a) == 0 or len(b) == 0:
        return 0.0 if len(a) == len(b) else float("inf")
    d = cdist(a, b)
    return float(max(d.min(axis=0).max(), d.min(axis=1).max()))


def outline_change(source: Pattern, target: Pattern, roles: tuple[str, ...] = ("torso",)) -> float:
    """The largest outline distance (cm) between the source and target versions of
    the panels with these roles; a panel in only one of them counts as inf."""
    names = {n for p in (source, target) for n in p.panels if panel_role(n) in roles}
    worst = 0.0
    for n in sorted(names):
        if n not in source.panels or n not in target.panels:
            return float("inf")
        worst = max(worst, hausdorff(world_outline(source, n), world_outline(target, n)))
    return worst


def _mirror(points: np.ndarray) -> np.ndarray:
    out = points.copy()
    out[:, 0] *= -1.0
    return out


HALF_CATEGORIES = (
    "strap",
    "neckline",
    "back neckline",
    "armhole",
    "bodice",
    "sleeve",
    "sleeve length",
    "cuff",
    "sleeve shape",
)


def half_differences(pattern: Pattern, m: Measures | None = None) -> dict[str, float]:
    """How the left half of a top differs from the mirrored right half:
    category (``HALF_CATEGORIES``) -> size. ``strap``, ``sleeve``, ``cuff``: +1
    where only the right has it, -1 where only the left; ``sleeve length``:
    left minus right (cm, at least ``LENGTH_MIN_CM`` apart); the outline
    categories: their distance (cm, above ``HALF_TOL_CM``). Categories implied
    by another are left out: a strapless half has no neckline, armhole or
    sleeve to compare, a sleeve on one side only has no length to compare and
    reshapes its armhole."""
    m = m if m is not None else measure(pattern)
    out: dict[str, float] = {}
    sh = m.shoulders
    if not sh:
        return out
    if sh.get("right") != sh.get("left"):
        out["strap"] = 1.0 if sh.get("right") else -1.0
    sl_r, sl_l = m.sleeves.get("right"), m.sleeves.get("left")
    if (sl_r is None) != (sl_l is None):
        out["sleeve"] = 1.0 if sl_r is not None else -1.0
    both_strapped = sh.get("right") and sh.get("left")
    for kind, neck in (("ftorso", "neckline"), ("btorso", "back neckline")):
        r, lf = f"right_{kind}", f"left_{kind}"
        if r not in pattern.panels or lf not in pattern.panels:
            continue
        if both_strapped:
            d = hausdorff(
                _edge_points(pattern, r, {"right_collar"}),
                _mirror(_edge_points(pattern, lf, {"left_collar"})),
            )
            if d > HALF_TOL_CM:
                out[neck] = max(out.get(neck, 0.0), d)
            if "sleeve" not in out:
                d = hausdorff(
                    _edge_points(pattern, r, {"right_armhole"}),
                    _mirror(_edge_points(pattern, lf, {"left_armhole"})),
                )
                if d > HALF_TOL_CM and sl_r is None and sl_l is None:
                    out["armhole"] = max(out.get("armhole", 0.0), d)
        # the bodice: the outline away from the neckline and armholes
        a, b = world_outline(pattern, r), _mirror(world_outline(pattern, lf))
        skip_a = _edge_points(pattern, r, {"right_collar", "right_armhole"})
        skip_b = _mirror(_edge_points(pattern, lf, {"left_collar", "left_armhole"}))
        d = _directed_away(a, b, skip_a, skip_b)
        if d > HALF_TOL_CM and "strap" not in out:
            out["bodice"] = max(out.get("bodice", 0.0), d)
    if sl_r is not None and sl_l is not None:
        dl = sl_l.length_cm - sl_r.length_cm
        if abs(dl) >= LENGTH_MIN_CM:
            out["sleeve length"] = dl
        if sl_r.cuff != sl_l.cuff:
            out["cuff"] = 1.0 if sl_r.cuff else -1.0
        elif sl_r.cuff and abs(sl_r.cuff_cm - sl_l.cuff_cm) >= LENGTH_MIN_CM:
            out["cuff"] = 0.0  # both cuffed, different cuffs
        if "sleeve length" not in out:
            d = _panels_apart(pattern, "sleeve")
            if d > HALF_TOL_CM:
                out["sleeve shape"] = d
    return out


def _directed_away(a: np.ndarray, b: np.ndarray, skip_a: np.ndarray, skip_b: np.ndarray) -> float:
    """Hausdorff distance of two outlines over the points more than 4 cm from the
    skipped edges (neckline, armhole) of either."""
    zone = 4.0

    def keep(x: np.ndarray) -> np.ndarray:
        skip = (
            np.vstack([s for s in (skip_a, skip_b) if len(s)])
            if len(skip_a) + len(skip_b)
            else None
        )
        if skip is None:
            return x
        return x[cdist(x, skip).min(axis=1) > zone]

    ka, kb = keep(a), keep(b)
    if len(ka) == 0 or len(kb) == 0:
        return 0.0
    return float(max(cdist(ka, b).min(axis=1).max(), cdist(kb, a).min(axis=1).max()))


def _panels_apart(pattern: Pattern, role: str) -> float:
    """Largest mirrored distance between the right and left panels of a role."""
    worst = 0.0
    for n in pattern.panels:
        if panel_role(n) != role or side_of(n) != "right":
            continue
        other = n.replace("right", "left")
        if other not in pattern.panels:
            continue
        worst = max(
            worst, hausdorff(world_outline(pattern, n), _mirror(world_outline(pattern, other)))
        )
    return worst


# --------------------------------------------------------------------------- the checker


@dataclass(frozen=True)
class _Side:
    """One end of an instruction: a pattern and its measures."""

    pattern: Pattern
    m: Measures


_LONGER = re.compile(r"\b(longer|lengthen|extend(?! the bodice over)|add length)\b")
_SHORTER = re.compile(r"\b(shorter|shorten|take up the hem)\b")
_CM = re.compile(r"\babout (\d+(?:\.\d+)?) ?cm\b")
_PCT = re.compile(r"\babout (\d+(?:\.\d+)?) ?%")
_SLEEVE = re.compile(r"\bsleeves?\b")
_BOTTOM = re.compile(r"\b(skirt|trousers|pants|shorts)\b")
_TOP = re.compile(r"\b(shirt|top|bodice|top part)\b")
_HALVES = re.compile(
    r"\b(symmetric|asymmetric(?! circle)|left half|right half|one-shoulder|single sleeve|"
    r"left shoulder strap|left sleeve|left front|left back)\b"
)
_SLEEVE_BAND = re.compile(r"\b(cap|short|elbow-length|three-quarter|long) sleeves?\b")
# a band word before "shorts", "trousers" or "pants" is the trousers' (PANTS_LENGTHS)
_SKIRT_BAND = re.compile(
    r"\b(micro-mini|mini|knee-length|midi|maxi|floor-length)\b(?! (?:shorts|trousers|pants)\b)"
)
_PANTS_BAND = re.compile(r"\b(short|knee-length|cropped|full-length) (?:trousers|pants|shorts)\b")
_NECK_SHAPES = re.compile(
    r"\b(v-neckline|v-shaped|v-back|square|squared|round|rounded|scoop|curvy|wavy|"
    r"trapezoid|sweetheart|s-curve|s-curved|curved back|arched)\b"
)


def _sleeve_cm(m: Measures) -> float | None:
    s = [x.length_cm for x in m.sleeves.values() if x is not None]
    return sum(s) / len(s) if s else None


def _part(text: str) -> str | None:
    if _SLEEVE.search(text):
        return "sleeve"
    if _BOTTOM.search(text):
        return "bottom"
    if _TOP.search(text):
        return "top"
    return None


def _length(part: str, m: Measures, body: Mapping | None) -> tuple[float | None, float | None]:
    """(a length in cm that grows with the part, the part's own length for %)."""
    if part == "sleeve":
        cm = _sleeve_cm(m)
        return cm, cm
    lm = landmarks(body)
    if part == "bottom":
        y = m.bottom_hem_y
        return (None, None) if y is None else (-y, lm.waist - y)
    y = m.top_hem_y
    return (None, None) if y is None else (-y, lm.shirt_top - y)


def _check_length(text: str, a: _Side, b: _Side, body: Mapping | None) -> list[str]:
    longer, shorter = bool(_LONGER.search(text)), bool(_SHORTER.search(text))
    if longer == shorter:
        return []
    part = _part(text)
    if part is None:
        return ["a length change of an unnamed part"]
    (xa, pa), (xb, pb) = _length(part, a.m, body), _length(part, b.m, body)
    if xa is None or xb is None:
        return [f"a {part} length change, but the {part} is not in both patterns"]
    d = xb - xa
    said = "longer" if longer else "shorter"
    if abs(d) < LENGTH_MIN_CM:
        return [f"says {said}, but the {part} length moves only {abs(d):.1f} cm"]
    if (d > 0) != longer:
        return [f"says {said}, but the {part} is measured {abs(d):.1f} cm the other way"]
    out = []
    for hit in _CM.finditer(text):
        n = float(hit.group(1))
        if abs(n - abs(d)) > max(CM_TOL, CM_REL_TOL * abs(d)):
            out.append(f"says about {n:g} cm, but the {part} changes by {abs(d):.1f} cm")
    for hit in _PCT.finditer(text):
        n = float(hit.group(1))
        measured = abs(pb / pa - 1) * 100 if pa else float("inf")
        if abs(n - measured) > PCT_TOL:
            out.append(f"says about {n:g}%, but the {part} changes by {measured:.1f}%")
    return out


def _sleeve_band(m: Measures) -> set[str]:
    return {band(s.fraction, MEASURED_SLEEVE_LENGTHS) for s in m.sleeves.values() if s}


def _check_bands(text: str, a: _Side, b: _Side) -> list[str]:
    """Band words: before " into " or after "dropping" the source's, else the target's."""
    out = []
    cut = text.find(" into ")
    drop = text.find("dropping")
    for rx, what in ((_SLEEVE_BAND, "sleeve"), (_SKIRT_BAND, "skirt"), (_PANTS_BAND, "trouser")):
        for hit in rx.finditer(text):
            word = hit.group(1)
            side = b
            if (0 <= cut and hit.start() < cut) or (0 <= drop < hit.start()):
                side = a
            if what == "sleeve":
                if not _sleeve_band(side.m):  # the one with sleeves
                    side = a if side is b else b
                have = _sleeve_band(side.m)
            elif side.m.bottom_length is None:
                have = set()
            else:
                table = SKIRT_LENGTHS if what == "skirt" else PANTS_LENGTHS
                have = {band(side.m.bottom_length, table)}
            if have and word not in have:
                which = "source" if side is a else "target"
                out.append(f"says {word} {what}s, but the {which} is {'/'.join(sorted(have))}")
    return out


def _roles(m: Measures, role: str) -> int:
    return sum(1 for r in m.roles.values() if r == role)


def _n_sleeves(m: Measures) -> int:
    return sum(1 for s in m.sleeves.values() if s is not None)


def _n_straps(m: Measures) -> int:
    return sum(1 for v in m.shoulders.values() if v)


_OLD_VERBS = re.compile(
    r"\b(remove|take off|take the|leave out|no|without|dropping|close|sew the)\b"
)
_SWAP_SPAN = re.compile(r"\b(replace|swap|change|turn|switch)\b(.*?)\b(with|for|into|to)\b")


def _slot(text: str, pos: int) -> str:
    """Whether the part named at ``pos`` is the source's ("old": after "instead
    of", between "replace" and "with", after a removal verb) or the target's."""
    if re.match(r"[\w ]{0,12}\b(away|off)\b", text[pos:]):  # "cut the sleeves away"
        return "old"
    cut = text.find("instead of")
    if 0 <= cut < pos:
        return "old"
    for hit in _SWAP_SPAN.finditer(text):
        if hit.start(2) <= pos < hit.end(2):
            return "old"
    if _OLD_VERBS.search(text[:pos]):
        return "old"
    return "new"


#: part nouns -> (what is counted, whether the noun says the part is absent)
_PART_NOUNS = (
    (re.compile(r"\bhoods?\b"), "hood", False),
    (re.compile(r"\bwaistbands?\b"), "waistband", False),
    (re.compile(r"\bsleeveless\b|\bbare armholes?\b"), "sleeve", True),
    (re.compile(r"\bsleeves?\b(?! ends)"), "sleeve", False),
    (re.compile(r"\buncuffed\b"), "cuff", True),
    (re.compile(r"\bcuffs?\b"), "cuff", False),
    (re.compile(r"\bstrapless\b"), "strap", True),
    (re.compile(r"\bstraps?\b"), "strap", False),
)
_ADD_VERB = re.compile(r"\b(add|attach|give it|put|sew|extend)\b")
_SLEEVE_PLACE = re.compile(
    r"\b(to|on|onto|from|off|finish|leave) the sleeves?\b|\bsleeves? (ends )?without\b"
)


def _count(part: str, m: Measures, text: str) -> int:
    if part == "sleeve":
        return _n_sleeves(m)
    if part == "strap":
        return _n_straps(m)
    if part == "cuff":
        role = "sleeve_cuff" if _SLEEVE.search(text) else "pants_cuff"
        return _roles(m, role)
    return _roles(m, part)


def _check_parts(text: str, a: _Side, b: _Side) -> list[str]:
    """Parts the text names as the source's or the target's, by panel role and
    count: a part named for the target must be there, one named only for the
    target must be new (fewer in the source), and the reverse for the source."""
    slots: dict[str, set[str]] = {}
    for rx, part, absent in _PART_NOUNS:
        for hit in rx.finditer(text):
            if part == "sleeve" and not absent:
                if _SLEEVE_PLACE.search(text):
                    continue  # the sleeves as the place of a cuff
                if _SLEEVE_BAND.search(text) and not _ADD_VERB.search(text):
                    continue  # "I'd prefer long sleeves": a length word, see the bands
            slot = _slot(text, hit.start())
            if absent:  # "sleeveless" in the target: the part is in the source
                slot = "old" if slot == "new" else "new"
            slots.setdefault(part, set()).add(slot)
    out = []
    for part, where in slots.items():
        na, nb = _count(part, a.m, text), _count(part, b.m, text)
        if "new" in where and nb == 0:
            out.append(f"names a {part} in the target, which has none")
        if "old" in where and na == 0:
            out.append(f"names a {part} in the source, which has none")
        if where == {"new"} and nb <= na:
            out.append(f"says a {part} is added, but the target has no more ({na} -> {nb})")
        if where == {"old"} and nb >= na:
            out.append(f"says a {part} is removed, but the target has no fewer ({na} -> {nb})")
    if re.search(r"\b(turtle|turtleneck|lapel|lapels)\b", text):
        if outline_change(a.pattern, b.pattern, ("collar", "hood")) < HALF_TOL_CM:
            out.append("names a collar change, but the collar panels did not change")
    if re.search(r"\b(slit|cut-out|notch|hem opening|unbroken hem|closed hem)\b", text):
        if not differences(a.pattern, b.pattern):
            out.append("names a slit or cut-out, but the pattern did not change")
    return out


_COUNTED = (
    (re.compile(r"\b(godets?|inserts?)\b"), "n_godets", "godets"),
    (re.compile(r"\b(tiers?|levels)\b"), "n_tiers", "tiers"),
    (
        re.compile(r"\b(skirt panels|\d+ panels|\d+-panel skirt|(more|fewer) panels|gores)\b"),
        "n_skirt_panels",
        "skirt panels",
    ),
)


def _check_counts(text: str, a: _Side, b: _Side) -> list[str]:
    for rx, attr, name in _COUNTED:
        if not rx.search(text):
            continue
        na, nb = getattr(a.m, attr), getattr(b.m, attr)
        allowed = {na, nb, abs(nb - na)}
        numbers = [int(x) for x in re.findall(r"\b(\d+)\b(?! ?(?:cm|%))", text)]
        bad = [x for x in numbers if x not in allowed]
        out = []
        if bad:
            out.append(f"says {bad[0]} ({name}), but the counts are {na} -> {nb}")
        more = re.search(r"\b(more|increase|add)\b", text)
        fewer = re.search(r"\b(fewer|reduce|remove)\b", text)
        if more and not fewer and nb <= na:
            out.append(f"says more {name}, but they go {na} -> {nb}")
        if fewer and not more and nb >= na:
            out.append(f"says fewer {name}, but they go {na} -> {nb}")
        return out
    return []


def _check_neckline(text: str, a: _Side, b: _Side) -> list[str]:
    if not re.search(r"\b(neckline|neck|back)\b", text) or not _NECK_SHAPES.search(text):
        return []
    if re.search(r"\b(strap|straps|strapless)\b", text):
        return []
    moved = outline_change(a.pattern, b.pattern, ("torso",))
    if moved < OUTLINE_MIN_CM:
        return [f"names a neckline change, but the torso outline moves {moved:.1f} cm"]
    return []


_CLAUSE_CATEGORIES = (
    ("strap", re.compile(r"\b(strap|shoulder|one-shoulder)\b")),
    ("back neckline", re.compile(r"\bback\b")),
    ("neckline", re.compile(r"\b(neckline|neck|front)\b")),
    ("armhole", re.compile(r"\barmhole\b")),
    ("bodice", re.compile(r"\b(bodice|side of|wider|narrower|flare)\b")),
    ("cuff", re.compile(r"\bcuffs?\b")),
    ("sleeve length", re.compile(r"\bsleeve\b.*\b(longer|shorter|cm)\b")),
    ("sleeve shape", re.compile(r"\breshape the left sleeve\b")),
    ("sleeve", re.compile(r"\b(sleeve|sleeveless)\b")),
)


def _named_categories(text: str) -> dict[str, str]:
    """Category -> the clause naming it, from the clauses after the colon."""
    body = text.split(":", 1)[1] if ":" in text else text
    out: dict[str, str] = {}
    for clause in re.split(r",\s*|\s+and\s+", body):
        for cat, rx in _CLAUSE_CATEGORIES:
            if rx.search(clause):
                out.setdefault(cat, clause)
                break
    return out


def _check_halves(text: str, a: _Side, b: _Side) -> list[str]:
    ha, hb = half_differences(a.pattern, a.m), half_differences(b.pattern, b.m)
    if ha and hb:
        return ["a change of the halves, but neither pattern has alike halves"]
    if not ha and not hb:
        return ["a change of the halves, but both patterns have alike halves"]
    to_asym = bool(hb)
    halves = hb or ha
    named = _named_categories(text)
    out = []
    for cat in halves:
        if cat not in named:
            out.append(f"does not name the {cat} difference between the halves")
    for cat, clause in named.items():
        if cat not in halves:
            out.append(f"names a {cat} difference ({clause!r}) that the halves do not have")
            continue
        if cat in ("strap", "sleeve"):
            gains = (halves[cat] > 0) != to_asym  # the left half gets the part
            says_add = bool(re.search(r"\badd\b", clause))
            if says_add != gains:
                out.append(
                    f"says {clause!r}, but the left {cat} is {'added' if gains else 'removed'}"
                )
        if cat == "sleeve length":
            dl = halves[cat] if to_asym else -halves[cat]
            if ("longer" in clause) != (dl > 0):
                out.append(
                    f"says {clause!r}, but the left sleeve is {abs(dl):.1f} cm the other way"
                )
            for hit in _CM.finditer(clause):
                n = float(hit.group(1))
                if abs(n - abs(dl)) > max(CM_TOL, CM_REL_TOL * abs(dl)):
                    out.append(f"says about {n:g} cm, but the left sleeve moves {abs(dl):.1f} cm")
    return out


def _check_text(text: str, a: _Side, b: _Side, body: Mapping | None) -> list[str]:
    t = text.lower()
    if _HALVES.search(t):
        return _check_halves(t, a, b)
    out = _check_length(t, a, b, body)
    out += _check_bands(t, a, b)
    if not (_LONGER.search(t) or _SHORTER.search(t)):  # a length text names no new parts
        out += _check_parts(t, a, b)
        out += _check_counts(t, a, b)
    out += _check_neckline(t, a, b)
    return out


def check_edit(
    source: Pattern,
    target: Pattern,
    rule: str,
    forward: str,
    reverse: str,
    body: Mapping | None = None,
) -> list[str]:
    """The claims of ``forward`` (source -> target) and ``reverse`` (target ->
    source) that the two patterns contradict, one message each (see the module
    docstring for the rules). ``rule`` only labels the messages: what is
    checked is read from the texts."""
    a = _Side(source, measure(source, body))
    b = _Side(target, measure(target, body))
    out = [f"{rule} forward: {msg}" for msg in _check_text(forward, a, b, body)]
    out += [f"{rule} reverse: {msg}" for msg in _check_text(reverse, b, a, body)]
    return out


# --------------------------------------------------------------------------- survey


def _stated_errors(pair, body: Mapping | None) -> tuple[list[float], list[float]]:
    """|stated - measured| of the percentages (points) and cm amounts of a length pair."""
    pct, cm = [], []
    src = measure(pair.source_pattern, body)
    dst = measure(pair.pattern, body)
    for text, a, b in ((pair.forward, src, dst), (pair.reverse, dst, src)):
        t = text.lower()
        if _HALVES.search(t) or not (_LONGER.search(t) or _SHORTER.search(t)):
            continue
        part = _part(t)
        if part is None:
            continue
        (xa, pa), (xb, pb) = _length(part, a, body), _length(part, b, body)
        if xa is None or xb is None:
            continue
        for hit in _PCT.finditer(t):
            pct.append(abs(float(hit.group(1)) - abs(pb / pa - 1) * 100))
        for hit in _CM.finditer(t):
            cm.append(abs(float(hit.group(1)) - abs(xb - xa)))
    return pct, cm


def survey(garments: int = 300, seed: int = 0, k: int = 1, body: Mapping | None = None) -> dict:
    """Edit pairs of ``garments`` sampled designs that build (``DesignSpace``,
    numpy seed ``seed``; design ``i``'s edits seeded ``seed * 1_000_003 + i``),
    checked: pairs, contradicted pairs and their messages, the median errors of
    stated percentages and cm, the rule shares and ``make_edits``'s time per
    garment (ms)."""
    import random
    import time

    from aipparel.data import edits
    from aipparel.garments import DesignSpace, GarmentError, build, sample

    space = DesignSpace.default()
    gen = np.random.default_rng(seed)
    rules: dict[str, int] = {}
    pairs = bad = unpaired = 0
    messages: list[str] = []
    pct: list[float] = []
    cm: list[float] = []
    spent = 0.0
    i = 0
    while i < garments:
        values = sample(space, gen)
        try:
            pattern = build(values, body)
        except GarmentError:
            continue
        t = time.perf_counter()
        try:
            got = edits.make_edits(
                values, random.Random(seed * 1_000_003 + i), k, body, source_pattern=pattern
            )
        except edits.EditError:
            got = []
            unpaired += 1
        spent += time.perf_counter() - t
        i += 1
        for pair in got:
            pairs += 1
            rules[pair.rule] = rules.get(pair.rule, 0) + 1
            found = check_edit(pattern, pair.pattern, pair.rule, pair.forward, pair.reverse, body)
            if found:
                bad += 1
                messages += [f"{m} | {pair.forward} | {pair.reverse}" for m in found]
            if pair.rule.endswith("_length"):
                p, c = _stated_errors(_WithSource(pair, pattern), body)
                pct += p
                cm += c
    return {
        "garments": garments,
        "pairs": pairs,
        "unpaired": unpaired,
        "contradicted": bad,
        "rate": bad / pairs if pairs else 0.0,
        "messages": messages,
        "median_pct_error": float(np.median(pct)) if pct else None,
        "n_pct": len(pct),
        "median_cm_error": float(np.median(cm)) if cm else None,
        "n_cm": len(cm),
        "shares": {r: n / pairs for r, n in sorted(rules.items(), key=lambda kv: -kv[1])},
        "ms_per_garment": spent / garments * 1000,
    }


@dataclass(frozen=True)
class _WithSource:
    pair: object
    source_pattern: Pattern

    def __getattr__(self, name: str):
        return getattr(self.pair, name)


def main(argv: list[str] | None = None) -> None:
    import argparse
    import json

    ap = argparse.ArgumentParser(description="check the edit pairs of sampled garments")
    ap.add_argument("--garments", type=int, default=300)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--k", type=int, default=1, help="edits per garment")
    ap.add_argument("--show", type=int, default=20, help="contradictions to print")
    args = ap.parse_args(argv)
    out = survey(args.garments, args.seed, args.k)
    for line in out["messages"][: args.show]:
        print(line)
    out["messages"] = len(out["messages"])
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
