"""Trousers (``Pants``): two legs, each a front and a back panel, with optional cuffs.

Parameters (group ``pants``): ``length`` (outside leg below the hip line, a
fraction of the leg length), ``width`` (crotch extension: 1 = the narrowest
leg that still goes round the thigh), ``flare`` (hem width factor), ``rise``
(1 = natural waist, 0.5 = halfway to the hip line) and ``cuff.{type,
top_ruffle, cuff_len, skirt_fraction, skirt_flare, skirt_ruffle}``
(:mod:`aipparel.garments.builder.cuffs`).

Measurements (GarmentCode's rules, restated): at rise ``r`` the top girth is
``lerp(hips, waist, r)``, its back share ``lerp(hip_back_width,
waist_back_width, r)`` and the hip depth ``r * hips_line``. The crotch
extension of a leg is ``e = (leg_circ - hips / 2 + 5) * width``; the front
takes a quarter of the front half-hip, the back the rest. With a cuff, its
share comes off the leg: ``cuff_len`` (shortened so that at least the
smallest allowed ``length`` is left for the leg) is subtracted from
``length``; both are then multiplied by the leg length.

One panel, in a local frame with the hem at y = 0 (``h`` = quarter hip, ``w``
= quarter top girth, ``e`` = the panel's crotch extension, ``d`` = hip depth,
times 1.1 on the back, ``L`` = leg length, ``f = leg_circ * (flare - 1) / 4``,
``c`` = ``crotch_hip_diff``):

- the hip-to-waist excess ``h - w`` goes first into the side seam, which leans
  in by ``tan(hip_inclination / 2) * d`` (at most the excess), the rest into
  darts;
- outline (clockwise): the outside seam from the hem corner ``(-f, 0)`` up to
  ``(0, L)`` (a line, or for ``flare != 1`` a quadratic ending vertical) and on
  to the waist (a quadratic starting vertical); the straight waist to ``(h,
  L + d)``; the crotch: a vertical line down to ``L + 0.45 d`` and a quadratic
  that leaves it vertically and arrives horizontally at the crotch point ``(h
  + e, L - c)``; the inside seam, a quadratic from there to ``(h + e - 2 +
  f, y)``, ``y = min(0, L - 1.5 c)``, arriving in the direction ``(f, y - (L -
  c))`` (straight down without flare); the straight hem back to the start,
  ``h + e - 2 + 2 f`` wide. The quadratics' control points are fitted to the
  end tangents from the same starting guesses as GarmentCode's;
- the outline is pivoted at the integer part of the crotch point and placed at
  ``(-0.5, waist_level - d - c, +-z)``, the front at z = 25, the back at z = -20;
- darts (only where the side seam does not absorb the excess), cut into the
  waist line, pointing down, their sides stitched together. With ``x`` the
  remaining excess and ``q`` = ``bust_points / 2`` (front) or ``bum_points /
  2`` (back), distances measured along the waist from its centre-front or
  centre-back end: the front has one dart ``x`` wide centred at ``q + x / 2``;
  the back two darts ``x / 2`` wide centred at ``1.25 q + 0.75 x`` (the outer
  one, 0.9 times as long) and ``0.75 q + x / 4``. A dart's sides are ``0.8 d``
  long (the "depth" GarmentCode passes is the side length).

Interfaces and seams of a leg: outside seam (both outside edges; the back's
upper edge gathers by 1.1), inside seam, crotch (the two crotch edges), hem
and waist. The waist gathers by ``w`` over the body's own quarter waist, so a
waistband meets the body's proportions. Front and back are joined at the
outside and inside seams; with a cuff, the hem (front then back) is sewn to
the cuff's top, the cuff built ``hem girth / top_ruffle`` round and placed 5 cm
below the hem with the largest x of the two aligned (GarmentCode's ``left``
alignment).

The right leg (``pant_f_r``, ``pant_b_r``, cuffs ``pant_r_...``) is built at
the body's right (-x); the left leg is built the same way and mirrored. The
crotch seams join the legs front to front and back to back. The waist interface
``top`` runs round the body from the front right: right front, left front,
left back, right back (edge directions flipped where GarmentCode flips them).
``length`` is the front panel's height plus the cuff's; ``rise`` the rise used.
"""

from __future__ import annotations

import math

import numpy as np

from aipparel.garments.builder.cuffs import build_cuff
from aipparel.garments.builder.draft import (
    Draft,
    Interface,
    Part,
    Seam,
    Seg,
    connect,
    lerp,
    line,
    place_by_interface,
)
from aipparel.garments.builder.errors import GarmentError
from aipparel.garments.builder.operators import add_dart, curve_from_tangents, dart_shape
from aipparel.garments.design import DesignSpace


def _min_length() -> float:
    """The smallest ``pants.length`` of the design space (what a cuff must leave)."""
    return float(DesignSpace.default()["pants.length"].range[0])


def _waist_darts(
    draft: Draft,
    top: Seg,
    width: float,
    side: float,
    position: float,
    double: bool,
) -> tuple[list[Seg], list[Seam]]:
    """Cut the waist darts into ``top`` (see the module notes): returns the
    pieces left on the waist line and the seams closing the darts."""
    if double:
        gap = position * 0.5
        # (distance of the dart centre from the waist's end, dart width, side length)
        darts = [
            (position + gap / 2 + width / 2 + width / 4, width / 2, side * 0.9),
            (position - gap / 2 + width / 4, width / 2, side),
        ]
    else:
        darts = [(position + width / 2, width, side)]
    edges, keep, seams = [top], [top], []
    for from_end, w, s in darts:
        last = edges[-1]
        new, kept, seam = add_dart(draft, dart_shape(w, s), last, last.length() - from_end)
        i = edges.index(last)
        edges[i : i + 1] = new
        k = keep.index(last)
        keep[k : k + 1] = kept
        seams.append(seam)
    return keep, seams


def pant_panel(
    name: str,
    body: dict,
    p: dict,
    length: float,
    waist: float,
    hips: float,
    hips_depth: float,
    crotch_width: float,
    dart_position: float,
    match_top: float,
    hipline_ext: float = 1.0,
    double_dart: bool = False,
) -> tuple[Draft, dict[str, Interface], list[Seam]]:
    """One trouser panel (unplaced, pivoted): (draft, interfaces, dart seams)."""
    flare = body["leg_circ"] * (p["flare"] - 1) / 4
    depth = hips_depth * hipline_ext
    dart_side = depth * 0.8
    crotch_drop = body["crotch_hip_diff"]
    excess = hips - waist
    lean = min(math.tan(math.radians(body["_hip_inclination"])) * depth, excess)
    top_y = length + depth

    if abs(p["flare"] - 1) < 1e-4:
        out_low = line([-flare, 0.0], [0.0, length])
    else:
        out_low = curve_from_tangents([-flare, 0.0], [0.0, length], tan1=[0, 1], guess=(0.75, 0))
    out_high = curve_from_tangents(out_low.end, [lean, top_y], tan0=[0, 1])
    top = line(out_high.end, [excess + waist, top_y])
    crotch_high = line(top.end, [hips, length + 0.45 * depth])
    crotch_low = curve_from_tangents(
        crotch_high.end,
        [hips + crotch_width, length - crotch_drop],
        tan0=[0, -1],
        tan1=[1, 0],
        guess=(0.5, -0.5),
    )
    fork = crotch_low.end
    inside_y = min(0.0, length - crotch_drop * 1.5)
    inside = curve_from_tangents(
        fork, [fork[0] - 2 + flare, inside_y], tan1=[flare, inside_y - fork[1]], guess=(0.3, 0)
    )
    hem = line(inside.end, out_low.start)
    segs = [out_low, out_high, top, crotch_high, crotch_low, inside, hem]
    draft = Draft(name, segs)
    draft.shift_vertices([-math.trunc(fork[0]), -math.trunc(fork[1])])
    draft.translation = np.array([-0.5, -depth - crotch_drop + 5, 0.0])

    interfaces = {
        "outside": Interface.of(draft, [out_low, out_high], ruffle=[1.0, hipline_ext]),
        "crotch": Interface.of(draft, [crotch_high, crotch_low]),
        "inside": Interface.of(draft, inside),
        "bottom": Interface.of(draft, hem),
    }
    seams: list[Seam] = []
    waist_line = [top]
    if excess > lean:
        waist_line, seams = _waist_darts(
            draft, top, excess - lean, dart_side, dart_position, double_dart
        )
    interfaces["top"] = Interface.of(draft, waist_line, ruffle=waist / match_top)
    return draft, interfaces, seams


def pants_half(tag: str, body: dict, design: dict, rise: float | None = None) -> Part:
    """One leg (``tag`` ``r`` or ``l``), built at the body's right; the left leg
    is mirrored by the caller. Interfaces: ``crotch_f``, ``crotch_b``, ``top_f``,
    ``top_b``."""
    p = design["pants"]
    cuff = p["cuff"]
    rise = p["rise"] if rise is None else rise
    waist = lerp(body["hips"], body["waist"], rise)
    back_waist = lerp(body["hip_back_width"], body["waist_back_width"], rise)
    hips_depth = rise * body["hips_line"]

    min_ext = body["leg_circ"] - body["hips"] / 2 + 5
    front_hip = (body["hips"] - body["hip_back_width"]) / 2
    crotch_ext = min_ext * p["width"]
    front_ext = front_hip / 4

    length, cuff_len = p["length"], cuff["cuff_len"]
    if cuff["type"]:
        shortest = _min_length()
        if length - cuff_len < shortest:
            cuff_len = length - shortest
        length -= cuff_len
    length *= body["_leg_length"]
    cuff_len *= body["_leg_length"]

    level = body["_waist_level"]
    front, fi, f_darts = pant_panel(
        f"pant_f_{tag}",
        body,
        p,
        length,
        (waist - back_waist) / 2,
        front_hip,
        hips_depth,
        front_ext,
        body["bust_points"] / 2,
        (body["waist"] - body["waist_back_width"]) / 2,
    )
    front.translate_by([0.0, level - 5, 25.0])
    back, bi, b_darts = pant_panel(
        f"pant_b_{tag}",
        body,
        p,
        length,
        back_waist / 2,
        body["hip_back_width"] / 2,
        hips_depth,
        crotch_ext - front_ext,
        body["bum_points"] / 2,
        body["waist_back_width"] / 2,
        hipline_ext=1.1,
        double_dart=True,
    )
    back.translate_by([0.0, level - 5, -20.0])

    drafts = [front, back]
    stitches = f_darts + b_darts
    stitches += connect(fi["outside"], bi["outside"])
    stitches += connect(fi["inside"], bi["inside"])
    leg_length = front.length()
    if cuff["type"]:
        if cuff_len <= 0:
            raise GarmentError(
                "rejected: no length left for the cuff (pants.length at its minimum)"
            )
        hem = Interface.join(fi["bottom"], bi["bottom"])
        girth = float(hem.lengths().sum()) / cuff["top_ruffle"]
        part = build_cuff(f"pant_{tag}", cuff, girth, cuff_len)
        place_by_interface(part.drafts, part.interfaces["top"], hem, gap=5.0, alignment="left")
        stitches += part.stitches + connect(hem, part.interfaces["top"])
        drafts += part.drafts
        leg_length += part.length
    interfaces = {
        "crotch_f": fi["crotch"],
        "crotch_b": bi["crotch"],
        "top_f": fi["top"],
        "top_b": bi["top"],
    }
    return Part(drafts, interfaces, stitches, leg_length, rise)


def build_pants(body: dict, design: dict, rise: float | None = None) -> Part:
    """GarmentCode's ``Pants`` on ``body`` (``rise`` overrides ``pants.rise``;
    GarmentCode passes 1 under a fitted top). See the module notes."""
    right = pants_half("r", body, design, rise)
    left = pants_half("l", body, design, rise).mirror()
    ri, li = right.interfaces, left.interfaces
    stitches = right.stitches + left.stitches
    stitches += connect(ri["crotch_f"], li["crotch_f"])
    stitches += connect(ri["crotch_b"], li["crotch_b"])
    interfaces = {
        "top_f": Interface.join(ri["top_f"], li["top_f"]),
        "top_b": Interface.join(ri["top_b"], li["top_b"]),
        # round the body from the front right
        "top": Interface.join(
            ri["top_f"].copy().flip_edges(),
            li["top_f"].copy().reverse(True),
            li["top_b"].copy().flip_edges(),
            ri["top_b"].copy().reverse(True),
        ),
    }
    return Part(right.drafts + left.drafts, interfaces, stitches, right.length, right.rise)


__all__ = ["build_pants", "pant_panel", "pants_half"]
