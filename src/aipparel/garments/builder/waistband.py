"""Waistbands: ``StraightWB`` (two rectangles) and ``FittedWB`` (two arc strips).

Parameters: ``waistband.waist`` (ease: the band's girth is this times the body
girth at its level) and ``waistband.width`` (band height as a fraction of
``hips_line``, the waist-to-hip distance).

Geometry (GarmentCode's rules, restated):

- The band sits on the bottoms' rise ``r`` (1 = natural waist, 0 = hip line).
  When ``r + width > 1`` the band would reach above the waist, so ``r`` becomes
  ``1 - width``. Girths at a level ``f`` (0 = hips, 1 = waist) are linear
  interpolations ``hips + (waist - hips) * f``, both times ``waistband.waist``;
  the back share interpolates ``hip_back_width / hips`` and
  ``waist_back_width / waist`` the same way.
- Top girth at ``r + width``; for ``FittedWB`` also a bottom girth at ``r``.
  Front = girth minus the back share.
- ``StraightWB``: rectangles front/back width x ``width * hips_line`` tall,
  pivoted at the integer part of their top-edge midpoint, centred on x = 0, top
  at the waist level. Front at z = 20, back at z = -15.
- ``FittedWB``: each half is a ring sector whose inner (top) arc has the top
  width and outer (bottom) arc the bottom width over the band height ``h``: the
  sector angle is ``(bottom - top) / h`` and the top radius ``top / angle``
  (:func:`aipparel.garments.builder.circle_skirt.arc_panel`); top arc ends at the
  waist level.
- Stitches: the two side seams (front left/right to back left/right). The
  band's ``top`` edges carry the label ``lower_interface`` (set by the caller,
  since it belongs to the topmost piece of the bottoms).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aipparel.garments.builder.circle_skirt import arc_panel_from_widths, waist_interface
from aipparel.garments.builder.draft import Draft, Interface, Seam, lerp, line, stitch_interfaces


@dataclass
class Band:
    """A built waistband: its two drafts, interfaces and internal stitches."""

    front: Draft
    back: Draft
    top: Interface
    bottom: Interface
    stitches: list[Seam]
    height: float

    @property
    def drafts(self) -> list[Draft]:
        return [self.front, self.back]

    def length(self) -> float:
        """GarmentCode's band length: that of its first sub-component in name
        order, the back panel, whose length is its height (a rectangle) or its
        side seam (an arc strip): the band height either way."""
        return self.height


def _rectangle(name: str, width: float, depth: float) -> tuple[Draft, dict]:
    segs = [
        line([0, 0], [0, depth]),  # right side
        line([0, depth], [width, depth]),  # top
        line([width, depth], [width, 0]),  # left side
        line([width, 0], [0, 0]),  # bottom
    ]
    draft = Draft(name, segs)
    # pivot: the integer part of the top-edge midpoint
    draft.shift_vertices([-math.trunc(width / 2), -math.trunc(depth)])
    return draft, dict(zip(("right", "top", "left", "bottom"), segs, strict=True))


def _center_x(draft: Draft, segs: list) -> None:
    """Put the panel centre (mean of its 3-per-edge linearised outline) on x = 0."""
    pts = []
    for s in segs:
        for t in np.linspace(0.0, 1.0, 4, endpoint=False):
            pts.append(s.start + t * (s.end - s.start))
    center = np.mean(pts, axis=0)
    draft.translation[0] -= draft.translation[0] + center[0]


def build_band(kind: str, body: dict, design: dict, rise: float) -> Band:
    """``kind`` is ``StraightWB`` or ``FittedWB``; ``rise`` that of the bottoms."""
    ease = design["waistband"]["waist"]
    waist, hips = ease * body["waist"], ease * body["hips"]
    waist_back = body["waist_back_width"] / body["waist"]
    hips_back = body["hip_back_width"] / body["hips"]
    width = design["waistband"]["width"]
    if rise + width > 1:
        rise = 1 - width
    top = lerp(hips, waist, rise + width)
    top_back = lerp(hips_back, waist_back, rise + width)
    height = width * body["hips_line"]
    level = body["_waist_level"]

    if kind == "StraightWB":
        back_w = top * top_back
        front, fs = _rectangle("wb_front", top - back_w, height)
        back, bs = _rectangle("wb_back", back_w, height)
        for draft, segs, z in ((front, fs, 20.0), (back, bs, -15.0)):
            draft.translate_by([0.0, level, z])
            _center_x(draft, list(segs.values()))
    else:
        bottom = lerp(hips, waist, rise)
        bottom_back = lerp(hips_back, waist_back, rise)
        front, fs = arc_panel_from_widths(
            "wb_front", height, top * (1 - top_back), bottom * (1 - bottom_back)
        )
        back, bs = arc_panel_from_widths("wb_back", height, top * top_back, bottom * bottom_back)
        front.translate_by([0.0, level, 20.0])
        back.translate_by([0.0, level, -15.0])

    stitches = stitch_interfaces(
        [(front, fs["right"]), (front, fs["left"])], [(back, bs["right"]), (back, bs["left"])]
    )
    return Band(
        front,
        back,
        top=waist_interface(body, (front, fs["top"]), (back, bs["top"]), flip=True),
        bottom=waist_interface(body, (front, fs["bottom"]), (back, bs["bottom"])),
        stitches=stitches,
        height=height,
    )
