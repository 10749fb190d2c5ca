"""Necklines and collars of one half of a top (GarmentCode's ``collars.py``).

A top half (``BodiceHalf``) asks its collar for two things: the *neckline
shapes* to cut out of the front and back torso panels, and, for some styles,
extra panels sewn onto the cut. :func:`build_collar` returns both as a
:class:`~aipparel.garments.builder.draft.Part`.

Parameters (group ``collar``; the torso first turns the fractions into cm with
:func:`adjust_collar_params`):

- ``width``: the neck opening's full width. A value ``w >= 0`` spans from the
  body's ``neck_w`` (0) to ``_base_sleeve_balance - 2`` (1); ``w < 0`` narrows
  from ``neck_w`` (0) towards nothing (-1).
- ``fc_depth`` / ``bc_depth``: front and back depth below the shoulder-top, in
  units of ``_bust_line``. The depth is capped 1 cm above the bottom of the
  torso's centre line (its length minus the shoulder slope's rise over the
  torso width), and the slope's rise over the part of the shoulder outside the
  opening (``tan(_shoulder_incl) * (torso width - width / 2)``) is added, since
  the opening is measured from the shoulder line, not from the neck point. The
  capped depth without that rise is kept as ``f_strapless_depth`` /
  ``b_strapless_depth`` (what a strapless top cuts away instead).
- ``f_collar`` / ``b_collar``: the neckline style (below); ``fc_angle`` /
  ``bc_angle`` (degrees) for the trapezoid and arc styles, ``f_flip_curve`` /
  ``b_flip_curve`` to bend the curved styles the other way, ``f_bezier_x``,
  ``f_bezier_y`` (and ``b_...``) for the quadratic one.
- ``component.style``: ``Turtle``, ``SimpleLapel``, ``Hood2Panels`` or None
  (no panels; any unknown name is treated as None too), with
  ``component.depth`` (band height, cm), ``component.lapel_standing``,
  ``component.hood_depth`` and ``component.hood_length``.

Neckline shapes. Each half-neckline is a chain of edges in the torso's frame
from the origin, where the opening meets the shoulder line, to the centre line
at ``(width / 2, -depth)``:

- ``VNeckHalf``: a straight line.
- ``SquareNeckHalf``: straight down to ``(0, -depth)``, then across.
- ``TrapezoidNeckHalf``: down along a side at ``angle`` to the horizontal,
  reaching ``y = -depth`` at ``x = -depth / tan(angle)``, then across. When
  that point lies past the centre, or the angle is within 1 degree of 0 or 180,
  it becomes a V.
- ``CurvyNeckHalf``: a cubic with edge-relative controls ``(0.4, 0.3)`` and
  ``(0.8, -0.3)`` (the v signs swapped when flipped).
- ``CircleArcNeckHalf``: a circular arc sweeping ``angle``, bulging to the
  right of its direction (to the left when flipped).
- ``CircleNeckHalf``: half of the circle through both neck points
  ``(0, 0)``, ``(width, 0)`` and the bottom ``(width / 2, -depth)``, so that the
  two halves join into one smooth arc at the centre. When that circle's squared
  radius is within 1e-3 cm^2 of ``(width / 2)^2``, GarmentCode makes the full arc
  an exact half circle, so the half ends at ``(width / 2, -width / 2)``.
- ``Bezier2NeckHalf``: a quadratic with control ``(x, -y)`` (``(x, y)`` when
  flipped).

Components (``tag`` is the half's name, e.g. ``right``):

- None: the shapes only. Every neckline parameter is used.
- ``Turtle``: both shapes are ``CircleNeckHalf``. Two bands of
  ``component.depth`` height and the front / back neckline's length, built as
  GarmentCode's ``StraightBandPanel`` (a rectangle, edges up the side at
  x = 0, along the top, down the far side, back along the bottom; pivot at
  the integer part of the top middle; centred on x = 0), moved by
  ``(-length / 2, height - head_l + depth, +-10)``: ``<tag>_collar_front`` and
  ``<tag>_collar_back``. Their x = 0 sides are stitched together; interfaces
  ``front`` / ``back`` (the far sides, sewn to the other half's collar) and
  ``bottom`` (front band's bottom, then the back's; sewn to the necklines).
- ``SimpleLapel``: the front shape is ``f_collar`` with ``fc_angle`` and
  ``f_flip_curve`` but GarmentCode's default Bezier controls (0.5, 0.3), the
  back one ``CircleNeckHalf``. Front panel ``<tag>_collar_front``: a triangle
  (0, 0) -> (depth, 0) -> (depth, -L) and a quadratic back to the start with
  control (0.7, 0.2), L the front neckline's length, moved by
  ``(-2 depth, height - head_l + 2 depth, 35)``. Its first edge is sewn to the
  back panel's ``right`` side, its second to the bodice (right to wrong side).
  Back panel ``<tag>_collar_back``: standing, a band as for the turtle (its
  ``right`` side sewn right to wrong); otherwise a ring sector
  (:func:`~aipparel.garments.builder.circle_skirt.arc_panel`) with the back
  neckline's radius and sweep and radial length ``depth``, moved by
  ``(-L_back, height - head_l + 2 depth, -10)`` and then rotated by the
  intrinsic XYZ Euler angles (90, 45, 0) degrees. Interfaces ``back`` (the
  panel's far side) and ``bottom`` (the lapel's bodice edge, then the band's
  bottom or the sector's inner arc, reversed, right to wrong side).
- ``Hood2Panels``: both shapes ``CircleNeckHalf``. One panel ``<tag>_hood``
  in a frame with half the width ``w = width / 2``: a cubic from
  ``(-w, -bc_depth)`` to (0, 0) (the back neckline, controls (0.3, -0.2),
  (0.6, 0.2)), a cubic on to ``(w, -fc_depth)`` (the front one, controls
  (0.3, 0.2), (0.6, -0.2)), each then reshaped to leave and arrive horizontally
  with the length of its neckline (:func:`operators.curve_match_tangents`); a line up to
  ``(1.2 w, L)`` with ``L = head_l * hood_length + w / 2``, a line across to
  ``(1.2 w - w * hood_depth, L)`` and a quadratic back to the start with
  control (0.2, -0.5). Rotated by -90 degrees about y and moved by
  ``(-w, height - head_l + 10, 0)``. Interfaces ``back`` (the last two
  edges, sewn to the other half's hood) and ``bottom`` (the two neckline
  edges, front first).

Interfaces ``front_proj`` / ``back_proj`` hold the neckline shapes: plain
edges, not on any panel (their draft is None; take ``.segs``).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from aipparel.garments.builder.circle_skirt import arc_panel
from aipparel.garments.builder.draft import (
    Draft,
    Interface,
    Part,
    Seg,
    arc,
    connect,
    cubic,
    line,
    quad,
)
from aipparel.garments.builder.errors import GarmentError
from aipparel.garments.builder.operators import curve_match_tangents
from aipparel.garments.design import copy_values

NECKLINES = (
    "CircleNeckHalf",
    "CurvyNeckHalf",
    "VNeckHalf",
    "SquareNeckHalf",
    "TrapezoidNeckHalf",
    "CircleArcNeckHalf",
    "Bezier2NeckHalf",
)
COLLAR_STYLES = ("Turtle", "SimpleLapel", "Hood2Panels")


# --------------------------------------------------------------------------- neckline shapes


def _v_neck(depth: float, width: float) -> list[Seg]:
    return [line([0.0, 0.0], [width / 2, -depth])]


def _square_neck(depth: float, width: float) -> list[Seg]:
    corner = np.array([0.0, -depth])
    return [line([0.0, 0.0], corner), line(corner, [width / 2, -depth])]


def _trapezoid_neck(depth: float, width: float, angle: float) -> list[Seg]:
    if abs(angle - 180) < 1 or abs(angle) < 1:
        return _v_neck(depth, width)
    rad = math.radians(angle)
    corner_x = -depth * math.cos(rad) / math.sin(rad)
    if corner_x > width / 2:  # the sides would cross: GarmentCode falls back to a V
        return _v_neck(depth, width)
    corner = np.array([corner_x, -depth])
    return [line([0.0, 0.0], corner), line(corner, [width / 2, -depth])]


def _curvy_neck(depth: float, width: float, flip: bool) -> list[Seg]:
    s = -1.0 if flip else 1.0
    return [cubic([0.0, 0.0], [width / 2, -depth], (0.4, 0.3 * s), (0.8, -0.3 * s))]


def _circle_arc_neck(depth: float, width: float, angle: float, flip: bool) -> list[Seg]:
    sweep = math.radians(angle)
    chord = math.hypot(width / 2, depth)
    small = 2 * math.pi - sweep if sweep > math.pi else sweep
    radius = chord / (2 * math.sin(small / 2))
    return [arc([0.0, 0.0], [width / 2, -depth], radius, sweep > math.pi, right=not flip)]


def _circle_neck(depth: float, width: float) -> list[Seg]:
    if depth <= 0:
        raise GarmentError("rejected: a round neckline of no depth (collinear circle points)")
    # circle through (0, 0), (width, 0), (width / 2, -depth): centre on x = width / 2
    radius = (width**2 / 4 + depth**2) / (2 * depth)
    if abs(radius**2 - width**2 / 4) < 1e-3:
        # GarmentCode puts the centre on the chord when the radius is within this
        # of half the chord: the full arc is a half circle, each half a quarter
        radius = depth = width / 2
    # the half from the neck point to the bottom keeps the full arc's side (right)
    return [arc([0.0, 0.0], [width / 2, -depth], radius, False, right=True)]


def _bezier2_neck(depth: float, width: float, flip: bool, x: float, y: float) -> list[Seg]:
    s = 1.0 if flip else -1.0
    return [quad([0.0, 0.0], [width / 2, -depth], (x, s * y))]


def neckline(
    style: str,
    depth: float,
    width: float,
    angle: float = 90.0,
    flip: bool = False,
    bezier: tuple[float, float] = (0.5, 0.3),
) -> list[Seg]:
    """One half-neckline of ``style`` (see the module notes) in the torso's frame:
    a chain from (0, 0) to ``(width / 2, -depth)``, cm; ``angle`` in degrees."""
    if style == "VNeckHalf":
        return _v_neck(depth, width)
    if style == "SquareNeckHalf":
        return _square_neck(depth, width)
    if style == "TrapezoidNeckHalf":
        return _trapezoid_neck(depth, width, angle)
    if style == "CurvyNeckHalf":
        return _curvy_neck(depth, width, flip)
    if style == "CircleArcNeckHalf":
        return _circle_arc_neck(depth, width, angle, flip)
    if style == "CircleNeckHalf":
        return _circle_neck(depth, width)
    if style == "Bezier2NeckHalf":
        return _bezier2_neck(depth, width, flip, *bezier)
    raise GarmentError(f"invalid design: unknown neckline collar style {style!r}")


def _shape(segs: list[Seg]) -> Interface:
    """A neckline shape as an interface of free edges: its items' draft is None
    (the shape belongs to no panel until it is cut into one)."""
    return Interface([(None, s) for s in segs])


def _chain_length(segs: list[Seg]) -> float:
    return float(sum(s.length() for s in segs))


# --------------------------------------------------------------------------- parameters


def _mix(a: float, b: float, f: float) -> float:
    """``a`` at f = 0, ``b`` at f = 1, computed as ``(1 - f) a + f b`` like
    GarmentCode (the hood's fitted curves react to the last bit of their inputs)."""
    if not 0.0 <= f <= 1.0:
        raise GarmentError(f"rejected: interpolation factor {f:.4g} outside [0, 1]")
    return (1 - f) * a + f * b


def adjust_collar_params(
    body: dict,
    design: dict,
    front_width: float,
    back_width: float,
    front_center_len: float,
    back_center_len: float,
) -> dict:
    """A copy of ``design`` with ``collar.width``, ``fc_depth`` and ``bc_depth`` in
    cm, and ``collar.f_strapless_depth`` / ``b_strapless_depth`` added (GarmentCode's
    ``BodiceHalf.eval_dep_params``; see the module notes).

    ``front_width`` / ``back_width``: the torso panels' width at the shoulder
    line (``get_width(0)``: ``shoulder_w / 2`` for the fitted front, the
    panel's width otherwise); ``front_center_len`` / ``back_center_len``: the
    length of each torso panel's centre-line edge (the collar corner's second
    edge). GarmentCode reads both off its torso panels; the hood's curves are
    sensitive enough that these should be computed in its order of operations
    (e.g. the shirt's ``get_width(0)`` as ``shoulder_w / 2 + width - shoulder_w / 2``)."""
    out = copy_values(design)
    c = out["collar"]
    neck = body["neck_w"]
    w = c["width"]
    if w >= 0:
        width = _mix(neck, body["_base_sleeve_balance"] - 2, w)
    else:
        width = _mix(0.0, neck, 1 + w)
    tg = math.tan(math.radians(body["_shoulder_incl"]))
    f_cap = front_center_len - tg * front_width - 1
    b_cap = back_center_len - tg * back_width - 1
    c["width"] = width
    c["f_strapless_depth"] = min(c["fc_depth"] * body["_bust_line"], f_cap)
    c["b_strapless_depth"] = min(c["bc_depth"] * body["_bust_line"], b_cap)
    c["fc_depth"] = c["f_strapless_depth"] + tg * (front_width - width / 2)
    c["bc_depth"] = c["b_strapless_depth"] + tg * (back_width - width / 2)
    return out


# --------------------------------------------------------------------------- curve tools


# --------------------------------------------------------------------------- panels


def _band(name: str, length: float, depth: float) -> tuple[Draft, dict[str, Seg]]:
    """GarmentCode's ``StraightBandPanel``: a ``length`` x ``depth`` rectangle,
    pivot at the integer part of its top middle, centred on x = 0."""
    corners = [np.array(p, dtype=float) for p in ([0, 0], [0, depth], [length, depth], [length, 0])]
    segs = [line(corners[k], corners[(k + 1) % 4]) for k in range(4)]
    draft = Draft(name, segs)
    draft.shift_vertices([-math.trunc(length / 2), -math.trunc(depth)])
    centre = np.mean([s.start for s in segs], axis=0)
    draft.translation[0] -= centre[0]
    return draft, dict(zip(("right", "top", "left", "bottom"), segs, strict=True))


def _lapel(name: str, length: float, depth: float) -> tuple[Draft, dict[str, Seg]]:
    top = line([0.0, 0.0], [depth, 0.0])
    side = line([depth, 0.0], [depth, -length])
    curve = quad([depth, -length], [0.0, 0.0], (0.7, 0.2))
    return Draft(name, [top, side, curve]), {"to_collar": top, "to_bodice": side}


def _hood(
    name: str, c: dict, comp: dict, head_l: float, f_len: float, b_len: float
) -> tuple[Draft, dict[str, Seg]]:
    w = c["width"] / 2
    top = head_l * comp["hood_length"] + w / 2
    depth = w * comp["hood_depth"]
    back_in = cubic([-w, -c["bc_depth"]], [0.0, 0.0], (0.3, -0.2), (0.6, 0.2))
    back = curve_match_tangents(back_in, (1.0, 0.0), (1.0, 0.0), b_len)
    front_in = cubic(back.end, [w, -c["fc_depth"]], (0.3, 0.2), (0.6, -0.2))
    front = curve_match_tangents(front_in, (1.0, 0.0), (1.0, 0.0), f_len)
    front.start = back.end
    corner, tip = np.array([1.2 * w, top]), np.array([1.2 * w - depth, top])
    rise, across = line(front.end, corner), line(corner, tip)
    crown = quad(tip, back.start, (0.2, -0.5))
    segs = {"back": back, "front": front, "across": across, "crown": crown}
    return Draft(name, [back, front, rise, across, crown]), segs


def _no_panels(design: dict) -> Part:
    front, back = neckline_shapes(design)
    return Part([], {"front_proj": _shape(front), "back_proj": _shape(back)})


def _turtle(tag: str, body: dict, design: dict) -> Part:
    c = design["collar"]
    depth = c["component"]["depth"]
    f_shape, b_shape = neckline_shapes(design)
    f_len, b_len = _chain_length(f_shape), _chain_length(b_shape)
    level = body["height"] - body["head_l"] + depth
    front, fs = _band(f"{tag}_collar_front", f_len, depth)
    back, bs = _band(f"{tag}_collar_back", b_len, depth)
    front.translate_by([-f_len / 2, level, 10.0])
    back.translate_by([-b_len / 2, level, -10.0])
    stitches = connect(Interface.of(front, fs["right"]), Interface.of(back, bs["right"]))
    interfaces = {
        "front_proj": _shape(f_shape),
        "back_proj": _shape(b_shape),
        "front": Interface.of(front, fs["left"]),
        "back": Interface.of(back, bs["left"]),
        "bottom": Interface.join(
            Interface.of(front, fs["bottom"]), Interface.of(back, bs["bottom"])
        ),
    }
    return Part([front, back], interfaces, stitches, length=bs["left"].length())


def _simple_lapel(tag: str, body: dict, design: dict) -> Part:
    c = design["collar"]
    depth = c["component"]["depth"]
    standing = c["component"]["lapel_standing"]
    f_shape, b_shape = neckline_shapes(design)
    f_len, b_len = _chain_length(f_shape), _chain_length(b_shape)
    level = body["height"] - body["head_l"] + 2 * depth

    front, fs = _lapel(f"{tag}_collar_front", f_len, depth)
    front.translate_by([-2 * depth, level, 35.0])
    if standing:
        back, bs = _band(f"{tag}_collar_back", b_len, depth)
        back.translate_by([-b_len / 2, level, -10.0])
        back_right = Interface.of(back, bs["right"], right_wrong=True)
        back_bottom = Interface.of(back, bs["bottom"])
    else:
        geometry = b_shape[0].geometry()
        back, bs = arc_panel(f"{tag}_collar_back", geometry.radius, depth, abs(geometry.sweep))
        back.translate_by([-b_len, level, -10.0])
        back.rotate_by(Rotation.from_euler("XYZ", [90, 45, 0], degrees=True))
        back_right = Interface.of(back, bs["right"])
        back_bottom = Interface.of(back, bs["top"]).reverse(True).set_right_wrong(True)
    stitches = connect(Interface.of(front, fs["to_collar"]), back_right)
    interfaces = {
        "front_proj": _shape(f_shape),
        "back_proj": _shape(b_shape),
        "back": Interface.of(back, bs["left"]),
        "bottom": Interface.join(
            Interface.of(front, fs["to_bodice"], right_wrong=True), back_bottom
        ),
    }
    return Part([front, back], interfaces, stitches, length=bs["left"].length())


def _hood2(tag: str, body: dict, design: dict) -> Part:
    c = design["collar"]
    f_shape, b_shape = neckline_shapes(design)
    f_len, b_len = _chain_length(f_shape), _chain_length(b_shape)
    hood, hs = _hood(f"{tag}_hood", c, c["component"], body["head_l"], f_len, b_len)
    hood.rotate_by(Rotation.from_euler("XYZ", [0, -90, 0], degrees=True))
    hood.translate_by([-c["width"] / 2, 0.0, 0.0])
    hood.translate_by([0.0, body["height"] - body["head_l"] + 10, 0.0])
    interfaces = {
        "front_proj": _shape(f_shape),
        "back_proj": _shape(b_shape),
        "back": Interface.of(hood, [hs["across"], hs["crown"]]),
        "bottom": Interface.of(hood, [hs["back"], hs["front"]]).reverse(),
    }
    return Part([hood], interfaces, [], length=hood.length())


def neckline_shapes(design: dict) -> tuple[list[Seg], list[Seg]]:
    """The front and back neckline shapes the torso is cut with (the collar's
    ``front_proj`` and ``back_proj``): the turtle and the hood sit on circular
    necklines, the lapel on a circular back, and without panels both follow the
    design's neckline parameters."""
    c = design["collar"]
    style = c["component"]["style"]
    if style in ("Turtle", "Hood2Panels"):
        return _circle_neck(c["fc_depth"], c["width"]), _circle_neck(c["bc_depth"], c["width"])
    if style == "SimpleLapel":
        # GarmentCode passes the angle and flip only: a quadratic front keeps its defaults
        front = neckline(c["f_collar"], c["fc_depth"], c["width"], c["fc_angle"], c["f_flip_curve"])
        return front, _circle_neck(c["bc_depth"], c["width"])
    front = neckline(
        c["f_collar"],
        c["fc_depth"],
        c["width"],
        c["fc_angle"],
        c["f_flip_curve"],
        (c["f_bezier_x"], c["f_bezier_y"]),
    )
    back = neckline(
        c["b_collar"],
        c["bc_depth"],
        c["width"],
        c["bc_angle"],
        c["b_flip_curve"],
        (c["b_bezier_x"], c["b_bezier_y"]),
    )
    return front, back


def build_collar(name: str, body: dict, design: dict) -> Part:
    """The collar of the top half ``name`` (e.g. ``right``), on a design whose
    collar parameters :func:`adjust_collar_params` has already turned into cm.

    Interfaces: always ``front_proj`` and ``back_proj`` (the neckline shapes, see
    the module notes); ``bottom`` (to stitch to the cut necklines, front then
    back) for every style with panels; ``back`` for them all and ``front`` for
    the turtle (to stitch to the other half's collar)."""
    style = design["collar"]["component"]["style"]
    if style == "Turtle":
        return _turtle(name, body, design)
    if style == "SimpleLapel":
        return _simple_lapel(name, body, design)
    if style == "Hood2Panels":
        return _hood2(name, body, design)
    return _no_panels(design)


__all__ = [
    "COLLAR_STYLES",
    "NECKLINES",
    "adjust_collar_params",
    "build_collar",
    "neckline",
    "neckline_shapes",
]
