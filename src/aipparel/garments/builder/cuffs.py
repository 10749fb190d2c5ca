"""Cuffs: ``CuffBand``, ``CuffSkirt`` and ``CuffBandSkirt``, for trouser legs and sleeves.

Call :func:`build_cuff` with the cuff's name prefix, the design's ``cuff``
group (values form: ``type``, ``skirt_fraction``, ``skirt_flare``,
``skirt_ruffle``; ``top_ruffle`` and ``cuff_len`` are the caller's business),
the cuff's girth and its length in cm::

    part = build_cuff("pant_r", design["pants"]["cuff"], width, length)

The caller works out ``width`` and ``length`` (GarmentCode's ``b_width`` and the
adjusted ``cuff_len``): trousers take the hem girth over ``top_ruffle`` and the
length share that the leg gave up; sleeves the opening over ``top_ruffle``, at
least the wrist. The returned :class:`~aipparel.garments.builder.draft.Part`
is built around the origin (not yet placed at the opening) with interfaces
``top`` (front then back; what the opening is sewn to), ``top_front``,
``top_back`` and ``bottom``, the seams inside the cuff, and ``length`` =
GarmentCode's ``length()`` of the cuff. Place it (``place_by_interface``) and
``connect`` the opening to ``part.interfaces["top"]``; the top interface has
no gathers of its own (ruffle 1), so a narrower cuff simply draws the opening in.

Geometry (GarmentCode's rules, restated):

- ``CuffBand``: two rectangles ``<tag>_cuff_f`` / ``<tag>_cuff_b``, each half
  the girth wide and ``length`` tall. Loop before orientation: right side (up),
  top (left to right), left side (down), bottom. Each is pivoted at the integer
  part of its top-edge midpoint and centred on x = 0 (the mean of its outline
  sampled at the quarter points of every edge), then moved to z = 15 (front)
  or z = -15 (back), which orients the loops (front counter-clockwise). The
  side seams are stitched right to right and left to left. The top interface
  runs against the panels' top edges (they are flipped in it).
- ``CuffSkirt``: two trapezoids ``<tag>_cuff_skirt_f`` / ``_b``: a top edge
  ``skirt_ruffle`` times half the girth (gathered back to half the girth: its
  ruffle is ``skirt_ruffle``), a hem ``(skirt_flare - 1) * girth`` wider, both
  centred, ``length`` apart. Same loop order, pivot, centring, placement and
  side seams as the band.
- ``CuffBandSkirt``: a band of ``(1 - skirt_fraction) * length`` with a skirt
  of ``skirt_fraction * length`` hung 2 cm below it (the skirt block's top 2 cm
  under the band's lowest point), the band's bottom sewn to the skirt's top.
  Its top interfaces are the band's, its bottom the skirt's, its length the sum
  of both.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from aipparel.garments.builder.draft import Draft, Interface, Part, connect, group_bbox, line
from aipparel.garments.builder.errors import GarmentError

KINDS = ("CuffBand", "CuffSkirt", "CuffBandSkirt")


def _pivot_top_centre(draft: Draft) -> None:
    """Shift the outline by the integer part of its vertex box's top-edge midpoint
    (the panel is not placed yet, so its local top is also the highest point)."""
    verts = np.array([s.start for s in draft.segs])
    lo, hi = verts.min(axis=0), verts.max(axis=0)
    draft.shift_vertices([-math.trunc((lo[0] + hi[0]) / 2), -math.trunc(hi[1])])


def _centre_x(draft: Draft) -> None:
    """Move the panel along x so that the mean of its outline, sampled at every
    edge's start and quarter points, lies on the body's mid-plane."""
    samples = [s.start + t * (s.end - s.start) for s in draft.segs for t in (0.0, 0.25, 0.5, 0.75)]
    centre = draft.to_3d(np.mean(samples, axis=0))[0]
    draft.translation = draft.translation - np.array([centre[0], 0.0, 0.0])


def _panel(name: str, top: float, bottom: float, height: float):
    """A symmetric trapezoid with a ``top``-wide upper edge and ``bottom``-wide
    lower edge, ``height`` apart: (draft, {right, top, left, bottom} segs)."""
    if min(top, bottom, height) <= 0:
        raise GarmentError(f"rejected: cuff panel {name} has no width or no height")
    shift = (bottom - top) / 2
    right = line([0.0, 0.0], [shift, height])
    upper = line(right.end, [shift + top, height])
    left = line(upper.end, [bottom, 0.0])
    lower = line(left.end, right.start)
    draft = Draft(name, [right, upper, left, lower])
    _pivot_top_centre(draft)
    _centre_x(draft)
    return draft, {"right": right, "top": upper, "left": left, "bottom": lower}


def _pair(name: str, top: float, bottom: float, height: float, ruffle: float = 1.0) -> Part:
    """Front (z = 15) and back (z = -15) panels ``<name>_f`` / ``<name>_b``
    joined at the sides."""
    front, fs = _panel(f"{name}_f", top, bottom, height)
    back, bs = _panel(f"{name}_b", top, bottom, height)
    front.translate_by([0.0, 0.0, 15.0])
    back.translate_by([0.0, 0.0, -15.0])
    stitches = connect(Interface.of(front, fs["right"]), Interface.of(back, bs["right"]))
    stitches += connect(Interface.of(front, fs["left"]), Interface.of(back, bs["left"]))
    top_f = Interface.of(front, fs["top"], ruffle=ruffle).reverse(True)
    top_b = Interface.of(back, bs["top"], ruffle=ruffle).reverse(True)
    interfaces = {
        "top": Interface.join(top_f, top_b),
        "top_front": top_f,
        "top_back": top_b,
        "bottom": Interface.join(
            Interface.of(front, fs["bottom"]), Interface.of(back, bs["bottom"])
        ),
    }
    return Part([front, back], interfaces, stitches, front.length())


def cuff_band(tag: str, width: float, length: float) -> Part:
    """``CuffBand``: two straight strips, each half of ``width``."""
    return _pair(f"{tag}_cuff", width / 2, width / 2, length)


def cuff_skirt(tag: str, width: float, length: float, flare: float, ruffle: float) -> Part:
    """``CuffSkirt``: two flared pieces gathered (``ruffle``) onto half of ``width``."""
    top = width / 2 * ruffle
    bottom = top + (flare - 1) * width
    return _pair(f"{tag}_cuff_skirt", top, bottom, length, ruffle)


def cuff_band_skirt(tag: str, design_cuff: Mapping, width: float, length: float) -> Part:
    """``CuffBandSkirt``: a band with a flared skirt sewn under it."""
    share = design_cuff["skirt_fraction"]
    band = cuff_band(tag, width, length * (1 - share))
    skirt = cuff_skirt(
        tag, width, length * share, design_cuff["skirt_flare"], design_cuff["skirt_ruffle"]
    )
    band_lo, _ = group_bbox(band.drafts)
    _, skirt_hi = group_bbox(skirt.drafts)
    skirt.translate_by([0.0, band_lo[1] - skirt_hi[1] - 2.0, 0.0])
    stitches = band.stitches + skirt.stitches
    stitches += connect(band.interfaces["bottom"], skirt.interfaces["top"])
    interfaces = {
        "top": band.interfaces["top"],
        "top_front": band.interfaces["top_front"],
        "top_back": band.interfaces["top_back"],
        "bottom": skirt.interfaces["bottom"],
    }
    return Part(band.drafts + skirt.drafts, interfaces, stitches, band.length + skirt.length)


def build_cuff(tag: str, design_cuff: Mapping, width: float, length: float) -> Part:
    """The cuff ``design_cuff["type"]`` named ``<tag>_cuff...``, ``width`` cm round
    and ``length`` cm long (see the module notes)."""
    kind = design_cuff["type"]
    if kind == "CuffBand":
        return cuff_band(tag, width, length)
    if kind == "CuffSkirt":
        return cuff_skirt(
            tag, width, length, design_cuff["skirt_flare"], design_cuff["skirt_ruffle"]
        )
    if kind == "CuffBandSkirt":
        return cuff_band_skirt(tag, design_cuff, width, length)
    raise GarmentError(f"invalid design: unknown cuff type {kind!r} (expected one of {KINDS})")


__all__ = ["KINDS", "build_cuff", "cuff_band", "cuff_band_skirt", "cuff_skirt"]
