"""The garment as worn, measured from its sewing pattern alone.

Captions, edit instructions and the data checker need facts about the assembled
garment (where a skirt ends on the legs, how far a sleeve reaches down the arm
with its cuff, whether a hood replaces the neckline), not about the one design
parameter that most influences them: a skirt sewn to the hem of a long loose
shirt ends far below what its own length parameter says. This module reads them
from the pattern and the body measurements, never from design parameters.

How lengths are measured
------------------------
GarmentCode places every panel flat around the body before simulation. Upright
panels (bodices, trousers, straight skirts) stand where they are worn; a circle
skirt lies flat as a ring sector, so its world height says nothing of its hem.
Hanging is therefore measured *along the cloth*: from the seam a part hangs from
(the anchor edges), the distance across each panel to every outline point, and on
across stitched seams to the next panel (a lower tier, a godet, a cuff). For a
point ``x`` of a panel, ``value(x) = max over anchor points a (value(a) - |x - a|)``:
the point hangs as low as the cloth allows below its highest anchor.

- **Bottoms** (skirts, trousers, with their godets, tiers and cuffs) hang from
  what they are sewn to. GarmentCode leaves gaps between stacked parts before
  simulation, so the chain starts at the part that stands where it is worn: the
  bodice (its seams to what hangs below at one level, the back's height), then
  the waistband, then the bottom; with no bodice the waistband, its top at the
  body's waist; a lone bottom from its own waist seam (edges labelled
  ``lower_interface``, else its highest edge) at its world height. The lowest
  value is the hem height above the floor.
- **Sleeves** are measured from the shoulder point (the highest end of the
  armhole seam) along the sleeve's axis to its end; a cuff then hangs from the
  sleeve's end seam, so the length includes it.
- **Tops**: bodice panels stand upright, so the hem is their lowest world point.

Body landmarks (:class:`Landmarks`) come from GarmentCode's measurements: the
waist at ``height - head_l - waist_line``, the hip line ``hips_line`` below it,
the leg length is the hip line's height above the floor.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cache

import numpy as np
import shapely
from scipy.spatial.distance import cdist

from aipparel.garments.body import MEAN_ALL, make_body
from aipparel.pattern.geometry import edge_polyline, panel_outline
from aipparel.pattern.placement import to_world
from aipparel.pattern.spec import Circle, Cubic, Panel, Pattern

__all__ = [
    "Landmarks",
    "Measures",
    "Sleeve",
    "landmarks",
    "measure",
    "neckline_shape",
    "panel_role",
    "side_of",
]

SPACING = 2.0  # cm between the sample points of an outline
#: the loose shirt's length starts this many waist_line above the waist (GarmentCode's
#: Shirt hem lies at ``waist + 0.714 waist_line - shirt.length * waist_line``, fitted
#: on the 455 loose shirts of the reference patterns to 1.9 cm)
SHIRT_TOP = 0.714


@dataclass(frozen=True)
class Landmarks:
    """Heights above the floor (cm) and lengths of the body a garment is measured on."""

    waist: float
    hip: float
    leg: float  # the hip line's height above the floor
    arm: float
    waist_line: float
    shirt_top: float  # where a loose shirt's length is counted from
    bust: float
    bust_y: float
    waist_circ: float
    hips_circ: float

    def below_hip(self, y: float) -> float:
        """How far below the hip line a height is, as a fraction of the leg length."""
        return (self.hip - y) / self.leg

    def top_length(self, y: float) -> float:
        """A top's hem height as a multiple of the shoulder-to-waist distance."""
        return (self.shirt_top - y) / self.waist_line


def landmarks(body: Mapping[str, float] | None = None) -> Landmarks:
    b = make_body(body) if body is not None else dict(MEAN_ALL)
    return _landmarks(tuple(sorted(b.items())))


@cache
def _landmarks(items: tuple) -> Landmarks:
    b = dict(items)
    waist = b["height"] - b["head_l"] - b["waist_line"]
    hip = waist - b["hips_line"]
    return Landmarks(
        waist=waist,
        hip=hip,
        leg=hip,
        arm=b["arm_length"],
        waist_line=b["waist_line"],
        shirt_top=waist + SHIRT_TOP * b["waist_line"],
        bust=b["bust"],
        bust_y=b["height"] - b["head_l"] - b["bust_line"],
        waist_circ=b["waist"],
        hips_circ=b["hips"],
    )


# --------------------------------------------------------------------------- roles

_ROLES = (
    (re.compile(r"^sl_(left|right)_cuff"), "sleeve_cuff"),
    (re.compile(r"(left|right)_sleeve"), "sleeve"),
    (re.compile(r"^pant_[lr]_cuff|^pant_.*cuff"), "pants_cuff"),
    (re.compile(r"^pant_"), "pants"),
    (re.compile(r"^ins_"), "godet"),
    (re.compile(r"^skirt"), "skirt"),
    (re.compile(r"^wb_"), "waistband"),
    (re.compile(r"(left|right)_collar"), "collar"),
    (re.compile(r"(left|right)_hood"), "hood"),
    (re.compile(r"(left|right)_[fb]torso"), "torso"),
)
BOTTOM_ROLES = frozenset({"skirt", "godet", "pants", "pants_cuff"})
ARM_ROLES = frozenset({"sleeve", "sleeve_cuff"})


def panel_role(name: str) -> str | None:
    """What a panel is, from its GarmentCode name: ``torso``, ``sleeve``,
    ``sleeve_cuff``, ``collar``, ``hood``, ``waistband``, ``skirt``, ``godet``,
    ``pants``, ``pants_cuff``; None for a name GarmentCode does not use."""
    for rx, role in _ROLES:
        if rx.search(name):
            return role
    return None


def side_of(name: str) -> str | None:
    """``left`` / ``right`` for the wearer's side a panel is on, from its name."""
    if "left" in name or re.search(r"_l(_|$)", name):
        return "left"
    if "right" in name or re.search(r"_r(_|$)", name):
        return "right"
    return None


# --------------------------------------------------------------------------- hanging


def _resample(line: np.ndarray, spacing: float = SPACING) -> np.ndarray:
    d = np.diff(line, axis=0)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(d[:, 0], d[:, 1]))])
    total = float(s[-1])
    if total <= 0:
        return line[:1]
    n = max(2, int(np.ceil(total / spacing)) + 1)
    t = _unit(n) * total
    return np.column_stack([np.interp(t, s, line[:, 0]), np.interp(t, s, line[:, 1])])


@cache
def _unit(n: int) -> np.ndarray:
    """``n`` evenly spaced numbers from 0 to 1 (shared, read-only)."""
    out = np.linspace(0.0, 1.0, n)
    out.flags.writeable = False
    return out


def _closed(panel: Panel) -> np.ndarray:
    line = panel_outline(panel, 0.2)
    return np.vstack([line, line[:1]])


class _Geometry:
    """Cached outlines and edge polylines of a pattern's panels."""

    def __init__(self, pattern: Pattern):
        self.pattern = pattern
        self._outline: dict[str, np.ndarray] = {}
        self._edge: dict[tuple[str, int], np.ndarray] = {}
        self.partner: dict[tuple[str, int], list[tuple[str, int, bool]]] = {}
        for s in pattern.stitches:
            a, b = (s.a.panel, s.a.edge), (s.b.panel, s.b.edge)
            self.partner.setdefault(a, []).append((*b, s.right_wrong))
            self.partner.setdefault(b, []).append((*a, s.right_wrong))

    def outline(self, name: str) -> np.ndarray:
        if name not in self._outline:
            self._outline[name] = _resample(_closed(self.pattern.panels[name]))
        return self._outline[name]

    def edge(self, name: str, index: int) -> np.ndarray:
        key = (name, index)
        if key not in self._edge:
            line = edge_polyline(self.pattern.panels[name], index, 0.2)
            self._edge[key] = _resample(line, SPACING / 2)
        return self._edge[key]

    def world(self, name: str, points: np.ndarray) -> np.ndarray:
        return to_world(self.pattern.panels[name], points)


def _values(points: np.ndarray, anchors: np.ndarray, values: np.ndarray) -> np.ndarray:
    return (values[None, :] - cdist(points, anchors)).max(axis=1)


def _hang(
    geo: _Geometry,
    roots: dict[str, tuple[np.ndarray, np.ndarray]],
    members: set[str],
    tops: dict[str, float] | None = None,
) -> dict[str, float]:
    """The lowest value each member panel reaches, hanging from ``roots`` (panel ->
    (anchor points, anchor values)) and on across stitches to other members.

    Panels are visited in layers outwards from the roots (a tier below a tier,
    a cuff below a sleeve); a panel takes its anchors from the seams to every
    panel of earlier layers, and seams inside one layer (a side seam between the
    front and back of a tier) carry nothing, as both sides hang alike. ``tops``,
    when given, receives each reached panel's highest anchor value."""
    anchors: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {n: [a] for n, a in roots.items()}
    lowest: dict[str, float] = {}
    top = {} if tops is None else tops
    layer = sorted(roots)
    while layer:
        nxt: set[str] = set()
        for name in layer:
            pts = np.concatenate([a[0] for a in anchors[name]])
            vals = np.concatenate([a[1] for a in anchors[name]])
            lowest[name] = float(_values(geo.outline(name), pts, vals).min())
            if name not in roots:
                top[name] = float(vals.max())
            for i in range(len(geo.pattern.panels[name].edges)):
                for other, j, right_wrong in geo.partner.get((name, i), ()):
                    if other not in members or other in lowest or other in layer:
                        continue
                    here, there = geo.edge(name, i), geo.edge(other, j)
                    v_here = _values(here, pts, vals)
                    # stitched edges run against each other unless the seam is right-to-wrong
                    v_there = np.interp(
                        _unit(len(there)), _unit(len(here)), v_here if right_wrong else v_here[::-1]
                    )
                    anchors.setdefault(other, []).append((there, v_there))
                    nxt.add(other)
        layer = sorted(nxt)
    return lowest


# --------------------------------------------------------------------------- measures


@dataclass(frozen=True)
class Sleeve:
    """One sleeve as worn: length from the armhole seam (cuff included) and its cuff."""

    length_cm: float
    fraction: float  # of the arm length
    cuff_cm: float  # how far the cuff reaches (0 without one)
    cuff: bool


@dataclass(frozen=True)
class Measures:
    """What the pattern says about the garment as worn (see the module docstring)."""

    roles: Mapping[str, str]  # panel -> role
    parts: frozenset[str]  # roles present
    top_hem_y: float | None = None
    top_length: float | None = None  # x waist_line from the shirt top
    bottom: str | None = None  # "skirt" / "pants"
    bottom_top_y: float | None = None  # height of the seam the bottom hangs from
    bottom_hem_y: float | None = None
    bottom_length: float | None = None  # below the hip line, x leg length
    sleeves: Mapping[str, Sleeve | None] = field(default_factory=dict)
    shoulders: Mapping[str, bool] = field(default_factory=dict)  # a strap/shoulder per side
    asymmetric: bool = False
    torso_width_ratio: float | None = (
        None  # the armhole's low point from the centre front / (bust / 4)
    )
    necklines: Mapping[str, str | None] = field(default_factory=dict)  # "right front" ...
    n_skirt_panels: int = 0
    n_godets: int = 0
    n_tiers: int = 0


def measure(pattern: Pattern, body: Mapping[str, float] | None = None) -> Measures:
    """The :class:`Measures` of a pattern on a body (``mean_all`` by default)."""
    lm = landmarks(body)
    geo = _Geometry(pattern)
    roles = {n: r for n in pattern.panels if (r := panel_role(n)) is not None}
    parts = frozenset(roles.values())
    out: dict = {"roles": roles, "parts": parts}

    torso = [n for n, r in roles.items() if r == "torso"]
    if torso:
        low = min(float(geo.world(n, geo.outline(n))[:, 1].min()) for n in torso)
        out["top_hem_y"] = low
        out["top_length"] = lm.top_length(low)
        out.update(_top_shape(geo, torso, lm))
        out["necklines"] = {
            f"{side} {view}": neckline_shape(pattern, f"{side}_{p}torso", f"{side}_collar")
            for side in ("right", "left")
            for view, p in (("front", "f"), ("back", "b"))
        }

    bottoms = {n for n, r in roles.items() if r in BOTTOM_ROLES}
    if bottoms:
        out["bottom"] = "pants" if any(roles[n] == "pants" for n in bottoms) else "skirt"
        hem, seam = _bottom_hem(geo, bottoms, roles, lm)
        if hem is not None:
            out["bottom_top_y"] = seam
            out["bottom_hem_y"] = hem
            out["bottom_length"] = lm.below_hip(hem)
        out["n_godets"] = sum(1 for n in bottoms if roles[n] == "godet" and "front" in n) + sum(
            1 for n in bottoms if roles[n] == "godet" and "back" in n
        )
        skirts = [n for n in bottoms if roles[n] == "skirt"]
        out["n_skirt_panels"] = len(skirts)
        out["n_tiers"] = _tiers(skirts)

    out["sleeves"] = sl = {side: _sleeve(geo, roles, side, lm) for side in ("right", "left")}
    if torso and not out.get("asymmetric"):
        r, l_ = sl["right"], sl["left"]
        out["asymmetric"] = (r is None) != (l_ is None) or (
            r is not None
            and l_ is not None
            and (abs(r.length_cm - l_.length_cm) > 1.0 or abs(r.cuff_cm - l_.cuff_cm) > 1.0)
        )
    return Measures(**out)


def neckline_shape(pattern: Pattern, panel: str, label: str) -> str | None:
    """How a bodice panel's neckline (its edges labelled ``label``) is drawn: ``v``
    (one straight line), ``square`` (two lines meeting within 20 degrees of a right
    angle), ``trapezoid`` (two lines), ``angular`` (more lines), ``arc`` (a circular
    arc), ``cubic`` / ``quadratic`` (Bezier curves); None without such edges."""
    p = pattern.panels.get(panel)
    if p is None:
        return None
    edges = [e for e in p.edges if e.label == label]
    if not edges:
        return None
    kinds = []
    for e in edges:
        c = e.curvature
        if c is None:
            kinds.append("line")
        elif isinstance(c, Circle):
            kinds.append("arc")
        elif isinstance(c, Cubic):
            kinds.append("cubic")
        else:
            kinds.append("quadratic")
    if kinds == ["line"]:
        return "v"
    if kinds == ["line", "line"]:
        (a, b), (c_, d) = (
            [np.asarray(p.vertices[i], dtype=float) for i in (e.start, e.end)] for e in edges
        )
        u, w = b - a, d - c_
        cos = abs(float(u @ w)) / max(1e-9, float(np.linalg.norm(u) * np.linalg.norm(w)))
        return "square" if cos < math.sin(math.radians(20)) else "trapezoid"
    if set(kinds) == {"line"}:
        return "angular"
    if "arc" in kinds:
        return "arc"
    if "cubic" in kinds:
        return "cubic"
    return "quadratic"


def _top_shape(geo: _Geometry, torso: list[str], lm: Landmarks) -> dict:
    """Shoulders per side, asymmetry and fit, from the bodice panels."""
    pattern = geo.pattern
    shoulders = {}
    for side in ("right", "left"):
        panels = [n for n in torso if side_of(n) == side]
        shoulders[side] = any(
            "strapless_top" not in {e.label for e in pattern.panels[n].edges} for n in panels
        )
    # chest width: how far from the centre front (world x = 0) the armhole's lowest
    # point lies, against a quarter of the bust
    reach = []
    for n in torso:
        if "ftorso" not in n:
            continue
        panel = pattern.panels[n]
        # the armhole: edges GarmentCode labels so, or (with a sleeve set in, where
        # the labels are gone) the edges stitched to a sleeve
        ends = [
            panel.vertices[v]
            for i, e in enumerate(panel.edges)
            if (e.label and e.label.endswith("armhole"))
            or any(panel_role(o) == "sleeve" for o, _, _ in geo.partner.get((n, i), ()))
            for v in (e.start, e.end)
        ]
        if ends:
            w = geo.world(n, np.asarray(ends, dtype=float))
            reach.append(abs(float(w[int(np.argmin(w[:, 1])), 0])))
    width = float(np.mean(reach)) / (lm.bust / 4) if reach else None
    asym = False
    for kind in ("ftorso", "btorso"):
        r, l_ = f"right_{kind}", f"left_{kind}"
        if r in pattern.panels and l_ in pattern.panels:
            asym |= not _mirror_equal(pattern.panels[r], pattern.panels[l_])
        elif (r in pattern.panels) != (l_ in pattern.panels):
            asym = True
    return {"shoulders": shoulders, "asymmetric": asym, "torso_width_ratio": width}


def _mirror_equal(a: Panel, b: Panel, tol: float = 0.1) -> bool:
    """Whether two panels are mirror images of each other: their outlines, the
    second mirrored and both moved to the same corner, differ by less than a band
    ``tol`` cm wide around the outline (symmetric-difference area / perimeter)."""
    pa, pb = panel_outline(a, 0.2), panel_outline(b, 0.2).copy()
    pb[:, 0] *= -1.0
    pa = pa - pa.min(axis=0)
    pb = pb - pb.min(axis=0)
    ga, gb = shapely.Polygon(pa).buffer(0), shapely.Polygon(pb).buffer(0)
    if ga.is_empty or gb.is_empty:
        return False
    return ga.symmetric_difference(gb).area <= tol * max(ga.length, 1e-9)


def _tiers(skirts: list[str]) -> int:
    """Tiers of a tiered skirt: GarmentCode numbers them ``skirt_front_0``, ``_1`` ..."""
    levels = {m.group(1) for n in skirts if (m := re.match(r"skirt_(?:front|back)_(\d+)$", n))}
    plain = any(re.match(r"skirt_(front|back)$", n) for n in skirts)
    if not levels:
        return 0
    return len(levels) + (1 if plain else 0)


def _bottom_hem(
    geo: _Geometry, bottoms: set[str], roles: Mapping[str, str], lm: Landmarks
) -> tuple[float | None, float | None]:
    """(hem height, height of the seam it hangs from) of the bottom. GarmentCode
    places stacked parts apart before simulation (a skirt under a waistband under
    a bodice sits up to 20 cm low), so a bottom hangs from what it is sewn to:
    the bodice, which stands where it is worn, through the waistband; or, with no
    bodice, the waistband, worn with its top at the body's waist; or, alone, its
    own waist seam."""
    carriers = sorted(n for n, r in roles.items() if r == "torso") or sorted(
        n for n, r in roles.items() if r == "waistband"
    )
    if carriers:
        lift = 0.0
        if roles[carriers[0]] == "waistband":  # a waistband alone is worn at the waist
            top = max(float(geo.world(n, geo.outline(n))[:, 1].max()) for n in carriers)
            lift = lm.waist - top
        roots = {}
        members = set(carriers) | bottoms | {n for n, r in roles.items() if r == "waistband"}
        for n in carriers:
            # the carrier stands where it is worn: its seams to what hangs below
            # are anchored at their own height
            lines = [
                geo.edge(n, i)
                for i in range(len(geo.pattern.panels[n].edges))
                if any(
                    o in members and o not in carriers for o, _, _ in geo.partner.get((n, i), ())
                )
            ]
            if lines:
                pts = np.concatenate(lines)
                roots[n] = (pts, geo.world(n, pts)[:, 1] + lift)
        if roles[carriers[0]] == "torso" and roots:
            # worn, the seam under a bodice is level, at the height of its highest
            # part: the back's (a front lies lower only by what the bust takes up)
            level = max(float(v.min()) for _, v in roots.values())
            roots = {n: (pts, np.full(len(pts), level)) for n, (pts, _) in roots.items()}
        tops: dict[str, float] = {}
        low = _hang(geo, roots, members, tops)
        reached = [n for n in bottoms if n in low]
        if reached:
            return min(low[n] for n in reached), max(tops[n] for n in reached)
    roots = _bottom_roots(geo, bottoms, roles)
    if not roots:
        return None, None
    return min(_hang(geo, roots, bottoms).values()), max(float(a[1].max()) for a in roots.values())


def _bottom_roots(geo: _Geometry, bottoms: set[str], roles: Mapping[str, str]) -> dict:
    pattern = geo.pattern
    roots: dict[str, list[np.ndarray]] = {}
    for n in sorted(bottoms):
        for i, e in enumerate(pattern.panels[n].edges):
            attached = any(
                roles.get(o) in ("waistband", "torso") for o, _, _ in geo.partner.get((n, i), ())
            )
            if e.label == "lower_interface" or attached:
                roots.setdefault(n, []).append(geo.edge(n, i))
    if not roots:  # a bottom on its own with no labels: it hangs from its highest edge
        best = None
        for n in sorted(bottoms):
            for i in range(len(pattern.panels[n].edges)):
                y = float(geo.world(n, geo.edge(n, i))[:, 1].mean())
                if best is None or y > best[0] + 1e-9:
                    best = (y, n, i)
        if best is None:
            return {}
        roots[best[1]] = [geo.edge(best[1], best[2])]
    out = {}
    for n, lines in roots.items():
        pts = np.concatenate(lines)
        out[n] = (pts, geo.world(n, pts)[:, 1])
    return out


def _sleeve(geo: _Geometry, roles: Mapping[str, str], side: str, lm: Landmarks) -> Sleeve | None:
    """A sleeve's length as a pattern maker measures it: from the shoulder point
    (the highest end of the armhole seam) along the sleeve's axis to its end, then
    on through the cuff."""
    pattern = geo.pattern
    arm = {n for n, r in roles.items() if r in ARM_ROLES and side_of(n) == side}
    sleeves = sorted(n for n in arm if roles[n] == "sleeve")
    lengths: dict[str, float] = {}
    ends: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for n in sleeves:
        seam = [
            i
            for i in range(len(pattern.panels[n].edges))
            if any(roles.get(o) == "torso" for o, _, _ in geo.partner.get((n, i), ()))
        ]
        if not seam:
            continue
        lines = [geo.edge(n, i) for i in seam]
        pts = np.concatenate(lines)
        world_y = geo.world(n, pts)[:, 1]
        shoulder = pts[int(np.argmax(world_y))]
        outline = geo.outline(n)
        far = cdist(outline, pts).min(axis=1)
        tip = outline[far >= far.max() - SPACING].mean(axis=0)
        axis = tip - pts.mean(axis=0)
        norm = float(np.hypot(*axis))
        if norm <= 0:
            continue
        axis /= norm
        proj = (outline - shoulder) @ axis
        lengths[n] = float(proj.max())
        ends[n] = (shoulder, axis)
    if not lengths:
        return None
    length = max(lengths.values())
    # the cuff hangs from the sleeve's end seam: anchors at the sleeve's length there
    roots = {}
    for n in lengths:
        shoulder, axis = ends[n]
        for i in range(len(pattern.panels[n].edges)):
            for other, j, right_wrong in geo.partner.get((n, i), ()):
                if roles.get(other) != "sleeve_cuff" or other not in arm:
                    continue
                here, there = geo.edge(n, i), geo.edge(other, j)
                v = -((here - shoulder) @ axis)
                v_there = np.interp(
                    _unit(len(there)), _unit(len(here)), v if right_wrong else v[::-1]
                )
                old = roots.get(other)
                roots[other] = (
                    (there, v_there)
                    if old is None
                    else (np.concatenate([old[0], there]), np.concatenate([old[1], v_there]))
                )
    cuffs = {n for n in arm if roles[n] == "sleeve_cuff"}
    total = length
    if roots:
        total = max(length, -min(_hang(geo, roots, cuffs).values()))
    return Sleeve(
        length_cm=total,
        fraction=total / lm.arm,
        cuff_cm=total - length,
        cuff=bool(cuffs),
    )
