"""Circle skirts: ``SkirtCircle`` and ``AsymmSkirtCircle`` (front and back panel).

Parameters (group ``flare-skirt``): ``rise`` (1 = waist, 0.5 = halfway to the
hip line), ``length`` (added below the hip line, a fraction of the leg length),
``suns`` (the skirt's full flare: 1 = a full circle), ``asymm.front_length``
(asymmetric skirt: front length as a fraction of the back's) and the optional
hem slit ``cut.{add, place, width, depth}``.

Geometry (GarmentCode's rules, restated):

- Top girth ``W = lerp(hips, waist, rise)``; skirt length
  ``L = max(5, rise * hips_line + length * leg_length)``.
- ``SkirtCircle``: each half is a ring sector of angle ``a = suns * pi`` whose
  inner arc is ``W / 2`` long, so its radius is ``r = W / (2 a)``. Local frame:
  the top chord is horizontal at y = 0, centred on x = 0, the side seams are
  radial lines of length ``L``, and the hem arc has radius ``r + L``; both arcs
  bulge downwards. Edge order before orientation: top (left to right), right
  side (down), hem (right to left), left side (up).
- ``AsymmSkirtCircle``: a full circle skirt (1 sun) whose waist hole is shifted
  towards the front. Each half has a semicircular top of radius ``W / (2 pi)``;
  the hem is the arc through the two side points ``+-(r + s)`` on y = 0 and the
  point ``(0, -(r + l))``, where ``l`` is the half's length (front
  ``front_length * L``, back ``L``) and the side length ``s`` makes front and
  back hems meet at the side seams.
- Front at z = 15, back at z = -15; top arcs end at the waist level.
- Slit (``cut.add``): a triangular dart of width ``cut.width * L`` and depth
  ``cut.depth * L`` cut into the hem of the front (``place > 0``) or back,
  centred ``|place|`` of the hem's length from the hem's start (clamped to keep
  the slit on the hem), pointing into the panel. The hem arc is split into the
  part before the slit (left out when the slit starts within 1% of the hem's
  start), the two slit sides and the part after it. Slit sides are not stitched.
- Stitches: front and back side seams, right to right and left to left.
"""

from __future__ import annotations

import math

import numpy as np

from aipparel.garments.builder.draft import (
    Bottom,
    Draft,
    Interface,
    Seg,
    arc,
    arc_through,
    lerp,
    line,
)
from aipparel.garments.builder.draft import stitch_interfaces as _pair
from aipparel.garments.builder.errors import GarmentError


def arc_panel(name: str, top_rad: float, length: float, angle: float) -> tuple[Draft, dict]:
    """A ring sector: inner radius ``top_rad``, radial length ``length``, ``angle`` rad."""
    half = angle / 2
    w = 2 * top_rad * math.sin(half)
    out = 2 * (top_rad + length) * math.sin(half)
    drop = length * math.cos(half)
    large = half > math.pi / 2
    top = arc([-w / 2, 0], [w / 2, 0], top_rad, large, right=True)
    right = line([w / 2, 0], [out / 2, -drop])
    hem = arc([out / 2, -drop], [-out / 2, -drop], top_rad + length, large, right=False)
    left = line([-out / 2, -drop], [-w / 2, 0])
    segs = {"top": top, "left": right, "bottom": hem, "right": left}
    # GarmentCode's interface names: 'left' is the +x side seam, 'right' the -x one
    return Draft(name, [top, right, hem, left]), segs


def arc_panel_from_widths(name: str, length: float, top_w: float, bottom_w: float):
    """A ring sector with the given inner/outer arc lengths and radial length."""
    angle = (bottom_w - top_w) / length
    if angle <= 0:
        raise GarmentError("rejected: a fitted piece whose bottom is not wider than its top")
    return arc_panel(name, top_w / angle, length, angle)


def asym_half_panel(name: str, top_rad: float, length: float, side: float):
    """Half of an asymmetric full circle skirt (see the module notes)."""
    out = top_rad + side
    top = arc([-top_rad, 0], [top_rad, 0], top_rad, False, right=True)
    right = line([top_rad, 0], [out, 0])
    hem = arc_through([out, 0], [-out, 0], [0, -(top_rad + length)])
    left = line([-out, 0], [-top_rad, 0])
    segs = {"top": top, "left": right, "bottom": hem, "right": left}
    return Draft(name, [top, right, hem, left]), segs


def _split_arc(seg: Seg, t0: float, t1: float) -> Seg:
    """The part of an arc between parameters t0 < t1 (angle-linear)."""
    g = seg.geometry()
    a, b = g.point(t0), g.point(t1)
    if t0 == 0.0:
        a = seg.start
    if t1 == 1.0:
        b = seg.end
    return Seg(a, b, (seg.arc[0], abs(g.sweep) * (t1 - t0) > math.pi, seg.arc[2]))


def cut_slit(draft: Draft, hem: Seg, offset: float, width: float, depth: float, right: bool):
    """Cut a triangular slit into the arc ``hem``; returns the hem's new pieces
    that stay on the hem (the interface part)."""
    g = hem.geometry()
    total = g.length
    if offset < width / 2 - 1e-2 or offset > total - width / 2 + 1e-2:
        raise GarmentError("rejected: the hem slit is wider than the hem")
    t = offset / total
    ratio = width / (2 * g.radius)
    if ratio > 1:
        raise GarmentError("rejected: the hem slit is wider than the hem's circle")
    s = math.asin(ratio) / abs(g.sweep)
    if t - s < -1e-2 or t + s > 1 + 1e-2:
        raise GarmentError("rejected: the hem slit runs past the hem's ends")
    tol = 1e-2
    ins = g.point(t - s) if t - s > tol else hem.start
    fin = g.point(t + s) if t + s < 1 - tol else hem.end
    d = fin - ins
    normal = np.array([d[1], -d[0]]) / np.hypot(*d)  # right of ins -> fin
    apex = (ins + fin) / 2 + (normal if right else -normal) * depth
    pieces, keep = [], []
    if ins is not hem.start:
        first = _split_arc(hem, 0.0, t - s)
        first.end = ins
        pieces.append(first)
        keep.append(first)
    pieces += [line(ins, apex), line(apex, fin)]
    if fin is not hem.end:
        last = _split_arc(hem, t + s, 1.0)
        last.start = fin
        pieces.append(last)
        keep.append(last)
    draft.substitute(hem, pieces)
    return keep


def waist_parts(body: dict, front, back) -> tuple[Interface, Interface]:
    """The front and back waist edges as two interfaces whose ruffles make them
    project onto the body's front and back waist (``waist - waist_back_width``
    and ``waist_back_width``): GarmentCode matches skirts, bands and tops this
    way. ``front``/``back``: (draft, seg or list of segs)."""
    matches = (body["waist"] - body["waist_back_width"], body["waist_back_width"])
    parts = []
    for (draft, segs), match in zip((front, back), matches, strict=True):
        segs = [segs] if isinstance(segs, Seg) else list(segs)
        parts.append(Interface.of(draft, segs, sum(s.length() for s in segs) / match))
    return parts[0], parts[1]


def waist_interface(body: dict, front, back, flip: bool = False) -> Interface:
    """:func:`waist_parts` joined, front first; ``flip`` marks every edge as
    running against the interface (GarmentCode's reversed single-edge tops)."""
    one, two = waist_parts(body, front, back)
    if flip:
        one.flip_edges()
        two.flip_edges()
    return Interface.join(one, two)


def build_circle_skirt(kind: str, body: dict, design: dict, rise: float | None = None) -> Bottom:
    """``kind`` is ``SkirtCircle`` or ``AsymmSkirtCircle``; ``rise`` overrides the
    design's (MetaGarment passes 1 under a fitted top)."""
    p = design["flare-skirt"]
    rise = p["rise"] if rise is None else rise
    waist = lerp(body["hips"], body["waist"], rise)
    length = rise * body["hips_line"] + p["length"] * body["_leg_length"]
    length = max(length, 5.0)
    level = body["_waist_level"]

    if kind == "SkirtCircle":
        angle = p["suns"] * math.pi
        rad = waist / 2 / angle
        front, fs = arc_panel("skirt_front", rad, length, angle)
        back, bs = arc_panel("skirt_back", rad, length, angle)
    else:
        w_rad = waist / 2 / math.pi
        f_len = p["asymm"]["front_length"] * length
        total = 2 * w_rad + length + f_len
        del_r = total / 2 - f_len - w_rad
        side = math.sqrt((total / 2) ** 2 - del_r**2) - w_rad
        front, fs = asym_half_panel("skirt_front", w_rad, f_len, side)
        back, bs = asym_half_panel("skirt_back", w_rad, length, side)
    front.translate_by([0.0, level, 15.0])
    back.translate_by([0.0, level, -15.0])

    cut = p["cut"]
    if cut["add"]:
        draft, segs = (front, fs) if cut["place"] > 0 else (back, bs)
        hem = segs["bottom"]
        width, depth = cut["width"] * length, cut["depth"] * length
        hem_len = hem.length()
        offset = abs(cut["place"] * hem_len)
        offset = min(max(offset, width / 2), hem_len - width / 2)
        cut_slit(draft, hem, offset, width, depth, right=hem.start[0] > hem.end[0])

    stitches = _pair(
        [(front, fs["right"]), (front, fs["left"])], [(back, bs["right"]), (back, bs["left"])]
    )
    # GarmentCode's skirt length: the front's 'right' side seam
    return Bottom(
        front,
        back,
        top=waist_interface(body, (front, fs["top"]), (back, bs["top"]), flip=True),
        stitches=stitches,
        length=fs["right"].length(),
        rise=rise,
    )


def build_skirt_circle(body: dict, design: dict, rise: float | None = None) -> Bottom:
    return build_circle_skirt("SkirtCircle", body, design, rise)


def build_asymm_skirt_circle(body: dict, design: dict, rise: float | None = None) -> Bottom:
    return build_circle_skirt("AsymmSkirtCircle", body, design, rise)
