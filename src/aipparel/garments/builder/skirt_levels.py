"""Tiered skirts (``SkirtLevels``) and the stackable skirts they are made of.

Parameters (group ``levels-skirt``): ``base`` (the top tier: ``Skirt2``,
``PencilSkirt``, ``SkirtCircle`` or ``AsymmSkirtCircle``), ``level`` (the skirt
each lower tier is cut like: ``Skirt2``, ``SkirtCircle`` or
``AsymmSkirtCircle``), ``num_levels``, ``level_ruffle`` (gathering of each tier
onto the one above), ``length`` (total length below the hip line, a fraction
of the leg length), ``rise`` and ``base_length_frac`` (the base's share of the
length). The tiers read their other parameters from their own groups
(``skirt``, ``pencil-skirt``, ``flare-skirt``), including their own rise.

Construction (GarmentCode's rules, restated):

- Total ``T = length * leg_length``; the base is ``rise * hips_line +
  base_length_frac * T`` long (from the top), each tier ``(1 -
  base_length_frac) * T / num_levels``. The base is built with the levels'
  rise (or the caller's), without slits or hem cuts.
- Tier ``i`` (panels suffixed ``_i``) is the ``level`` skirt built on a body
  whose ``waist`` is ``level_ruffle`` times the length of the hem above and
  whose ``waist_back_width`` is ``level_ruffle`` times that hem's back part
  (so its top gathers onto the hem), with the tier length and without slits or
  waist gathers. When the base is a pencil skirt with a tilted hem, each tier
  is turned by ``-low_angle`` about z around the top-middle of its bounding box.
  It is then placed 5 cm below the hem above (:func:`draft.place_by_interface`)
  and its top stitched to that hem (:func:`draft.connect`): front to front,
  back to back.
- The skirt's waist is the base's; its ``length()`` is the sum of the tiers'
  and the base's (GarmentCode's component length), its rise the levels'.

:func:`stackable_skirt` builds any of the four skirts with GarmentCode's
constructor overrides (length, rise, slits, waist gathers, name tag) and
returns a :class:`draft.Part` with the interfaces ``top``, ``bottom_f``,
``bottom_b`` and ``bottom`` (front then back); the godet skirt uses it too.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from aipparel.garments.builder.circle_skirt import build_circle_skirt
from aipparel.garments.builder.draft import (
    Draft,
    Interface,
    Part,
    Seg,
    connect,
    group_bbox,
    place_by_interface,
)
from aipparel.garments.builder.errors import GarmentError
from aipparel.garments.builder.pencil_skirt import build_pencil_skirt
from aipparel.garments.builder.skirt_paneled import (
    skirt2_part,
)
from aipparel.garments.design import copy_values

CIRCLES = ("SkirtCircle", "AsymmSkirtCircle")
FLARE_BASES = ("SkirtCircle", "AsymmSkirtCircle", "SkirtManyPanels")


def _hems(part: Part) -> list[tuple[Draft, Seg]]:
    """The edge of each panel that is neither on the waist nor in a seam: the
    hem of a circle or pencil skirt built without slits."""
    used = {id(s) for s in part.interfaces["top"].segs}
    for seam in part.stitches:
        used.update((id(seam[0][1]), id(seam[1][1])))
    hems = []
    for draft in part.drafts:
        free = [s for s in draft.segs if id(s) not in used]
        if len(free) != 1:
            raise GarmentError(f"rejected: panel {draft.name} has no single hem edge")
        hems.append((draft, free[0]))
    return hems


def _with_bottoms(part: Part) -> Part:
    front, back = _hems(part)
    part.interfaces["bottom_f"] = Interface([front])
    part.interfaces["bottom_b"] = Interface([back])
    part.interfaces["bottom"] = Interface([front, back])
    return part


def stackable_skirt(
    kind: str,
    body: dict,
    design: dict,
    rise: float | None = None,
    length: float | None = None,
    tag: str = "",
    slit: bool = True,
    top_ruffles: bool = True,
) -> Part:
    """``kind`` (``Skirt2``, ``PencilSkirt``, ``SkirtCircle``, ``AsymmSkirtCircle``)
    with GarmentCode's constructor overrides: ``length`` in cm from the top,
    ``rise``, ``slit=False`` (no slits or hem cuts), ``top_ruffles=False`` (no
    waist gathers; only ``Skirt2`` has them) and ``tag`` (circle and ``Skirt2``
    panel names get ``_tag``; the pencil skirt ignores it, as in GarmentCode)."""
    if kind == "Skirt2":
        return skirt2_part(body, design, rise, length, tag, slit, top_ruffles)
    d = copy_values(design)
    if kind == "PencilSkirt":
        p = d["pencil-skirt"]
        rise = p["rise"] if rise is None else rise
        if length is not None:
            # GarmentCode measures the override from the top; the design's from the hips
            p["length"] = (length - rise * body["hips_line"]) / body["_leg_length"]
        if not slit:
            p.update(front_slit=0.0, back_slit=0.0, left_slit=0.0, right_slit=0.0)
        return _with_bottoms(build_pencil_skirt(body, d, rise=rise))
    if kind not in CIRCLES:
        raise GarmentError(f"not implemented: stacking a {kind}")
    p = d["flare-skirt"]
    rise = p["rise"] if rise is None else rise
    if length is not None:
        p["length"] = (length - rise * body["hips_line"]) / body["_leg_length"]
    if not slit:
        p["cut"]["add"] = False
    part = build_circle_skirt(kind, body, d, rise=rise)
    if tag:
        for draft in part.drafts:
            draft.name = f"{draft.name}_{tag}"
    # the waist gathers onto the (given) body's front and back waist widths
    matches = (body["waist"] - body["waist_back_width"], body["waist_back_width"])
    tops = [
        Interface.of(dr, s, ruffle=s.length() / m).reverse(True)
        for (dr, s), m in zip(part.interfaces["top"].items, matches, strict=True)
    ]
    part.interfaces["top"] = Interface.join(*tops)
    return _with_bottoms(part)


def rotate_group(drafts: list[Draft], rotation: Rotation) -> None:
    """GarmentCode's ``Component.rotate_by``: turn every panel, and its position
    around the top-middle of the group's bounding box."""
    lo, hi = group_bbox(drafts)
    pivot = np.array([(lo[0] + hi[0]) / 2, hi[1], (lo[2] + hi[2]) / 2])
    for draft in drafts:
        rel = draft.translation - pivot
        draft.rotate_by(rotation)
        draft.translate_by(rotation.apply(rel) - rel)


def build_skirt_levels(body: dict, design: dict, rise: float | None = None) -> Part:
    """GarmentCode's ``SkirtLevels`` on ``body`` (``rise`` overrides the levels' rise)."""
    p = design["levels-skirt"]
    n = int(p["num_levels"])
    total = p["length"] * body["_leg_length"]
    base_len = total * p["base_length_frac"]
    level_len = (total - base_len) / n
    base_len = body["hips_line"] * p["rise"] + base_len
    rise = p["rise"] if rise is None else rise

    base = stackable_skirt(p["base"], body, design, rise=rise, length=base_len, slit=False)
    angle = design["pencil-skirt"]["low_angle"] if p["base"] == "PencilSkirt" else 0.0
    tiers = [base]
    stitches = list(base.stitches)
    tier_body = dict(body)
    for i in range(n):
        above = tiers[-1]
        tier_body["waist"] = p["level_ruffle"] * float(above.interfaces["bottom"].lengths().sum())
        tier_body["waist_back_width"] = p["level_ruffle"] * float(
            above.interfaces["bottom_b"].lengths().sum()
        )
        tier = stackable_skirt(
            p["level"],
            tier_body,
            design,
            length=level_len,
            tag=str(i),
            slit=False,
            top_ruffles=False,
        )
        if angle:
            rotate_group(tier.drafts, Rotation.from_euler("XYZ", [0.0, 0.0, -angle], degrees=True))
        place_by_interface(tier.drafts, tier.interfaces["top"], above.interfaces["bottom"], 5.0)
        stitches += tier.stitches + connect(above.interfaces["bottom"], tier.interfaces["top"])
        tiers.append(tier)
    return Part(
        [d for t in tiers for d in t.drafts],
        {"top": base.interfaces["top"]},
        stitches,
        sum(t.length for t in tiers),
        rise,
    )


__all__ = ["build_skirt_levels", "rotate_group", "stackable_skirt"]
