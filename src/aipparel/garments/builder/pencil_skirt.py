"""The pencil skirt (``PencilSkirt``): a fitted front and back with waist darts.

Parameters (group ``pencil-skirt``): ``rise``, ``length`` (fraction of the leg
length, below the hip line), ``flare`` (hem width factor), ``low_angle`` (hem
tilt, degrees), ``front_slit`` / ``back_slit`` (centre-back/front hem slit depth,
fraction of the length), ``left_slit`` / ``right_slit`` (side seam openings,
fraction of the lower side seam). ``style_side_cut`` is always null in
GarmentCode's space and is not implemented.

Geometry of one panel (GarmentCode's ``FittedSkirtPanel`` rules, restated) for
a quarter hip girth ``h``, quarter waist ``w``, hip depth ``d`` (``rise *
hips_line``, times ``hipline_ext`` = 1.05 on the back) and length ``L`` below the
hip line:

- hem half-width ``h + hips * (flare - 1) / 4``; the hip-to-waist excess
  ``h - w`` goes first into the side seams, which lean in by
  ``tan(hip_inclination / 2) * d`` (at most the excess), and the rest into
  waist darts;
- outline, clockwise in the local frame (y up): right side seam from the hem
  up to the hip line (a straight line, or for ``flare != 1`` a quadratic that
  ends vertical) and on to the waist (a quadratic that starts vertical); the
  straight waist line; the left side seam mirrored; the straight hem. The
  quadratics' control points minimise the squared differences between their
  end tangents and the targets, from GarmentCode's initial guesses (BFGS);
- a hem slit is a 2 cm wide, ``slit * L`` deep notch in the hem's middle; a side
  slit splits the lower side seam by length, and only the upper part is
  stitched;
- darts (only where the excess is not absorbed by the side seams): the front
  has one pair ``bust_points / 2`` from the centre, the back a double pair
  around ``bum_points / 2`` (outer darts half the width and 0.9 the depth);
  each dart's two sides are stitched together. The computed dart "depth"
  (``0.8`` front, ``0.85 + 0.05`` back, times the hip depth) is, as in
  GarmentCode, the length of the dart's sides, not its height;
- the panel is pivoted at the integer part of its top-midpoint and placed at
  the waist level, the front at z = 25, the back at z = -20.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aipparel.garments.builder.circle_skirt import waist_parts
from aipparel.garments.builder.draft import Bottom, Draft, Interface, Seg, lerp, line, stitch
from aipparel.garments.builder.errors import GarmentError
from aipparel.garments.builder.operators import curve_from_tangents, subdivide_len


def cut_into_line(seg: Seg, width: float, depth: float, offset: float, right: bool = True):
    """A triangular notch of ``width`` x ``depth`` centred ``offset`` along a
    straight ``seg``, pointing to its right (or left): (all pieces, the two notch
    sides, the pieces that stay on the line)."""
    total = seg.length()
    if offset < width / 2 - 1e-2 or offset > total - width / 2 + 1e-2:
        raise GarmentError("rejected: a dart or slit does not fit on its edge")
    u = (seg.end - seg.start) / total
    t, s = offset / total, width / 2 / total
    ins = seg.start + (offset - width / 2) * u if t - s > 1e-2 else seg.start
    fin = seg.start + (offset + width / 2) * u if t + s < 1 - 1e-2 else seg.end
    d = fin - ins
    normal = np.array([d[1], -d[0]]) / math.hypot(d[0], d[1])
    apex = (ins + fin) / 2 + (normal if right else -normal) * depth
    sides = [line(ins, apex), line(apex, fin)]
    pieces, keep = list(sides), []
    if ins is not seg.start:
        pieces.insert(0, line(seg.start, ins))
        keep.append(pieces[0])
    if fin is not seg.end:
        pieces.append(line(fin, seg.end))
        keep.append(pieces[-1])
    return pieces, sides, keep


def _replace(seq: list[Seg], old: Seg, new: list[Seg]) -> None:
    i = next(k for k, s in enumerate(seq) if s is old)
    seq[i : i + 1] = new


@dataclass
class FittedPanel:
    draft: Draft
    right: list[Seg]
    left: list[Seg]
    top: list[Seg]
    darts: list[tuple[Seg, Seg]]


def fitted_panel(
    name: str,
    body: dict,
    p: dict,
    waist: float,
    hips: float,
    hips_depth: float,
    length: float,
    hipline_ext: float = 1.0,
    dart_position: float = 0.0,
    dart_frac: float = 0.5,
    double_dart: bool = False,
    slit: float = 0.0,
    left_slit: float = 0.0,
    right_slit: float = 0.0,
) -> FittedPanel:
    incline = math.radians(body["hip_inclination"] / 2)
    flare = p["flare"]
    low_width = body["hips"] * (flare - 1) / 4 + hips
    adj_depth = hips_depth * hipline_ext
    dart_depth = max(hips_depth * dart_frac - (hips_depth - adj_depth), 0.0)
    w_diff = hips - waist
    hw_shift = min(math.tan(incline) * adj_depth, w_diff)
    angle_shift = math.tan(math.radians(p["low_angle"])) * low_width
    straight = abs(flare - 1) < 1e-4
    top_y = length + adj_depth

    a = [hips - low_width, angle_shift]
    if straight:
        rb = line(a, [0, length])
    else:
        rb = curve_from_tangents(a, [0, length], tan1=[0, 1], guess=(0.75, 0))
    rt = curve_from_tangents([0, length], [hw_shift, top_y], tan0=[0, 1])
    top = line([hw_shift, top_y], [hips * 2 - hw_shift, top_y])
    lt = curve_from_tangents(top.end, [hips * 2, length], tan1=[0, -1])
    b = [hips + low_width, -angle_shift]
    if straight:
        lb = line(lt.end, b)
    else:
        lb = curve_from_tangents(lt.end, b, tan0=[0, -1], guess=(0.25, 0))
    bottom = line(lb.end, rb.start)
    segs = [rb, rt, top, lt, lb, bottom]
    right, left = [rb, rt], [lt, lb]

    if slit:
        pieces, _, _ = cut_into_line(bottom, 2.0, slit * length, bottom.length() / 2)
        _replace(segs, bottom, pieces)
    if left_slit:
        new = subdivide_len(lb, [1 - left_slit, left_slit])
        _replace(segs, lb, new)
        left = [lt, new[0]]
    if right_slit:
        new = subdivide_len(rb, [right_slit, 1 - right_slit])
        _replace(segs, rb, new)
        right = [new[1], rt]

    draft = Draft(name, segs)
    verts = np.array([s.start for s in segs])
    lo, hi = verts.min(axis=0), verts.max(axis=0)
    draft.shift_vertices([-math.trunc((lo[0] + hi[0]) / 2), -math.trunc(hi[1])])

    tops, darts = [top], []
    if w_diff > hw_shift:
        width = w_diff - hw_shift
        if double_dart:
            dist = dart_position * 0.5
            offsets = [
                -(dart_position + dist / 2 + width / 2) - width / 4,
                -(dart_position - dist / 2) - width / 4,
                dart_position - dist / 2 + width / 4,
                dart_position + dist / 2 + width / 2 + width / 4,
            ]
            small, big = (width / 2, dart_depth * 0.9), (width / 2, dart_depth)
            shapes = [small, big, big, small]
        else:
            offsets = [-dart_position - width / 2, dart_position + width / 2]
            shapes = [(width, dart_depth), (width, dart_depth)]
        full = top.length()
        for off, (w, side) in zip(offsets, shapes, strict=True):
            # GarmentCode passes the dart "depth" where its dart shape takes the
            # side length, so the dart's true depth is the triangle's height
            if w / 2 > side:
                raise GarmentError("rejected: a waist dart wider than twice its side")
            dep = math.sqrt(side**2 - (w / 2) ** 2)
            last = tops[-1]
            pieces, sides, keep = cut_into_line(last, w, dep, last.length() - full / 2 + off)
            _replace(segs, last, pieces)
            _replace(tops, last, keep)
            darts.append((sides[0], sides[1]))
    return FittedPanel(draft, right, left, tops, darts)


def _top_parts(body: dict, f: Draft, front: list[Seg], b: Draft, back: list[Seg]):
    """The waist interfaces in GarmentCode's order: the front's pieces flagged as
    running against the interface, then the back's in reverse order and
    direction; ruffled to project onto the body's front and back waist."""
    one, two = waist_parts(body, (f, front), (b, back))
    return one.flip_edges(), two.reverse(with_edge_dir_reverse=True)


def build_pencil_skirt(body: dict, design: dict, rise: float | None = None) -> Bottom:
    """``rise`` overrides the design's (MetaGarment passes 1 under a fitted top)."""
    p = design["pencil-skirt"]
    if p["style_side_cut"] is not None:
        raise GarmentError(f"not implemented: pencil-skirt.style_side_cut={p['style_side_cut']}")
    rise = p["rise"] if rise is None else rise
    waist = lerp(body["hips"], body["waist"], rise)
    back_waist = lerp(body["hip_back_width"], body["waist_back_width"], rise)
    hips_depth = rise * body["hips_line"]
    length = p["length"] * body["_leg_length"]
    common = dict(hips_depth=hips_depth, length=length)
    sides = dict(left_slit=p["left_slit"], right_slit=p["right_slit"])
    front = fitted_panel(
        "skirt_front",
        body,
        p,
        (waist - back_waist) / 2,
        (body["hips"] - body["hip_back_width"]) / 2,
        dart_position=body["bust_points"] / 2,
        dart_frac=0.8,
        slit=p["front_slit"],
        **common,
        **sides,
    )
    back = fitted_panel(
        "skirt_back",
        body,
        p,
        back_waist / 2,
        body["hip_back_width"] / 2,
        hipline_ext=1.05,
        dart_position=body["bum_points"] / 2,
        dart_frac=0.85,
        double_dart=True,
        slit=p["back_slit"],
        **common,
        **sides,
    )
    level = body["_waist_level"]
    for panel, z in ((front, 25.0), (back, -20.0)):
        panel.draft.translation = np.array([0.0, level, z])
        panel.draft.autonorm()
    f, b = front.draft, back.draft
    stitches = [stitch((f, x), (f, y)) for x, y in front.darts]
    stitches += [stitch((b, x), (b, y)) for x, y in back.darts]
    for name in ("right", "left"):
        fs, bs = getattr(front, name), getattr(back, name)
        if len(fs) != len(bs):
            raise GarmentError(f"rejected: {name} side seams of different edge counts")
        stitches += [stitch((f, x), (b, y)) for x, y in zip(fs, bs, strict=True)]
    lo, hi = f.bbox3d()
    return Bottom(
        f,
        b,
        # GarmentCode's order: the front's pieces flagged as running against the
        # interface, then the back's in reverse order and direction
        top=Interface.join(*_top_parts(body, f, front.top, b, back.top)),
        stitches=stitches,
        length=float(hi[1] - lo[1]),
        rise=rise,
    )
