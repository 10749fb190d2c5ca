"""Sleeves: the armhole cut-outs of a bodice and the two-panel sleeve sewn into them.

:func:`build_sleeve` is GarmentCode's ``Sleeve`` for the ``sleeve.*`` design
parameters. It returns a :class:`Part` whose drafts are the sleeve panels
``<name>_sleeve_f`` / ``<name>_sleeve_b`` (and a cuff's, if any), none for a
sleeveless design.

What the caller (the bodice half) must do
-----------------------------------------
1. Pass ``design["sleeve"]["connecting_width"]`` already adjusted, as BodiceHalf
   does: ``min(a + a * v, side - 1)`` with ``a = body["_armscye_depth"]``, ``v``
   the design value and ``side`` the length of the first edge of the front
   torso's ``shoulder_corner`` (its side seam next to the shoulder). ``front_w``
   and ``back_w`` are the torso halves' widths, numbers or callables of the
   level below the shoulder (``get_width``); they are read at the connecting
   width.
2. Cut each torso's ``shoulder_corner`` (side edge, shoulder edge) with
   ``part.interfaces["in_front_shape"]`` / ``["in_back_shape"]``: cut_corner
   on the front and back torso. Those two interfaces hold Segs in their own
   frame (the draft is ``None``): the curve or polyline from (0, 0) to
   (``w - shoulder_w / 2 + 1``, connecting width), ``w`` the torso width.
3. Label the cut edges ``<half>_armhole`` (both torsos), also when sleeveless.
4. With panels (not sleeveless): join the cut edges as
   ``Interface.join(front_cut.reverse(with_edge_dir_reverse=True),
   back_cut.reverse())``, ``connect(part.interfaces["in"], that)`` and place
   the sleeve with ``place_by_interface(part.drafts, part.interfaces["in"],
   that, gap=-1 - body["arm_pose_angle"] / 10, alignment="top")``.
   ``part.interfaces["out"]`` is the opening at the wrist (the cuff's bottom
   when there is a cuff).

Geometry (GarmentCode's rules, restated)
----------------------------------------
Rest angle ``a = max(sleeve_angle, shoulder_incl)`` (radians below). Each torso
half loses a corner whose horizontal extent is ``incl = w - sleeve_balance``
(``sleeve_balance = _base_sleeve_balance / 2``) and whose height is the
connecting width ``c``:

- ``ArmholeSquare``: (0, 0) -> (incl, 0) -> (incl, c);
- ``ArmholeAngle``: (0, 0) -> (incl (1 - k), k c) -> (incl, c), ``k`` the
  smoothing coefficient;
- ``ArmholeCurve``: a cubic from (0, 0) to (incl, c) with relative controls
  (0.2, -0.35), (0.5, -0.2).

Sleeves with panels always use the curve (the other two only cut sleeveless
armholes). The sleeve's side of the seam (its *opening*) is the curve's
"inverse": a cubic that starts at (incl, c) and runs straight down for the
corner's chord length, relative controls (0.2, -0.35), (0.5, 0.2), then turned
clockwise by ``a`` about its start. Its shape is then refined (GarmentCode's
``curve_match_tangents``, here :func:`operators.curve_match_tangents`): the inner controls and
the far end (along the chord) move to minimise the sum of the squared length
error (target: the armhole curve's length), the squared differences of the unit
tangents at the ends from the targets (straight down at the start; at the end
the chord direction mixed with down (``opening_dir_mix > 0``) or left
(``< 0``)), the squared maximum curvature over 70 samples and 0.001 times the
squared end shift, by L-BFGS-B from zero. The opening is then reversed so it
climbs to (incl, c).

When front and back widths differ, the openings are evened out
(``even_armhole_openings``): with the back opening mirrored about the x axis,
reversed and hung below the front one, the perpendicular bisector of the chord
from the front's start to the back's end is intersected with the front
opening. Unless the crossing is within 0.2 cm (as a share of the front
opening's length) of either end, the front opening is cut there and its upper
piece moves to the back: mirrored, reversed and appended to the back opening's
top. Finally both openings are turned so that that chord is vertical (front by
``-s``, back by ``+s``, ``s = atan(-dx / dy)`` of the chord, each about its
first point).

Each sleeve panel (front at z = +15, back at z = -15) is then, in its local
frame, y up:

- ``out``: (0, 0) -> (0, -e), the wrist; ``e = max(end_width * h, wrist / 2)``,
  ``h`` the opening's height (before gathers);
- ``bottom``: (0, -e) -> (L, -h'), the underarm seam; ``L = max(length *
  (arm_length - o) - cuff, 5)``, ``o`` and ``h'`` the opening's width and height
  after gathers: with ``connect_ruffle != 1`` the opening's points are pulled
  towards its start along its chord to ``1 / connect_ruffle`` (so the armhole
  seam gathers the longer sleeve side); ``cuff`` is the length taken by a cuff
  (``min(cuff_len * arm_length, 0.7 * length * arm_length)``);
- the opening, moved to start at (L, -h'), ending at y = 0;
- optionally the standing shoulder (``standing_shoulder`` and ``a`` more than 5
  degrees above the shoulder inclination): a line of ``standing_shoulder_len``
  from the opening's end, at angle ``a - shoulder_incl`` above the -x axis;
- ``top``: back to (0, 0).

The local frame is then shifted by the integer part of the top edge's start
(GarmentCode's ``set_pivot``) and the panel placed at (-shoulder_w / 2,
height - head_l, 0) before the z offset; the back panel's loop is therefore
reversed (it faces -z). Seams inside the sleeve: top to top (standing shoulder
included) and bottom to bottom. Interfaces: ``in`` = the front opening, then the
back one in reverse order and direction (gathered by ``connect_ruffle``);
``out`` = front ``out`` then back ``out`` (gathered by ``cuff.top_ruffle``).

A cuff (``sleeve.cuff.type``) of girth ``max(out length / top_ruffle, wrist)``
and length ``cuff`` is turned by -90 degrees about z and placed 2 cm beyond the
opening (top alignment), its top stitched to ``out``; ``out`` becomes its bottom.
Last, the whole sleeve turns by ``arm_pose_angle`` about z (about the top centre
of its bounding box); panels are labelled ``arm``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from aipparel.garments.builder.cuffs import build_cuff
from aipparel.garments.builder.draft import (
    Draft,
    Interface,
    Part,
    Seg,
    bezier_from_points,
    connect,
    crop_bezier,
    cubic,
    group_bbox,
    line,
    place_by_interface,
)
from aipparel.garments.builder.errors import GarmentError
from aipparel.garments.builder.operators import cubic_length, curve_match_tangents

MIN_LENGTH = 5.0  # cm: the shortest sleeve body
STANDING_MARGIN = math.radians(5)  # rest angle above the shoulder slope for a standing shoulder
ARMHOLE_CURVE = ((0.2, -0.35), (0.5, -0.2))  # the armhole cubic, (0, 0) -> (incl, c)
OPENING_START = ((0.2, -0.35), (0.5, 0.2))  # the sleeve opening's first guess


def _line_crossings(cp: np.ndarray, a: np.ndarray, b: np.ndarray) -> list[float]:
    """Curve parameters in [0, 1] where the cubic crosses the segment a-b."""
    d = b - a
    length = math.hypot(d[0], d[1])
    along = (cp - a) @ (d / length)
    across = (cp - a) @ (np.array([-d[1], d[0]]) / length)
    # power-basis coefficients (highest first) of the across-distance polynomial
    p0, p1, p2, p3 = across
    coeffs = [-p0 + 3 * p1 - 3 * p2 + p3, 3 * p0 - 6 * p1 + 3 * p2, -3 * p0 + 3 * p1, p0]
    roots = [r.real for r in np.roots(coeffs) if np.isclose(r.imag, 0)]
    roots = [r for r in roots if 0 <= r <= 1]
    unique = [r for i, r in enumerate(roots) if not any(np.isclose(r, q) for q in roots[:i])]
    out = []
    for t in sorted(unique):
        s = 1 - t
        x = s**3 * along[0] + 3 * s**2 * t * along[1] + 3 * s * t**2 * along[2] + t**3 * along[3]
        if 0 <= x <= length:
            out.append(t)
    return out


# ---- chains of edges (the openings), moved as GarmentCode moves edge sequences ----


def _chain_points(chain: list[Seg]) -> list[np.ndarray]:
    return [chain[0].start] + [s.end for s in chain]


def _set_chain_points(chain: list[Seg], pts: list[np.ndarray]) -> None:
    for k, seg in enumerate(chain):
        seg.start = np.array(pts[k], dtype=float)
        seg.end = np.array(pts[k + 1], dtype=float)


def _translate(chain: list[Seg], delta) -> None:
    _set_chain_points(chain, [p + delta for p in _chain_points(chain)])


def _snap(chain: list[Seg], point) -> None:
    _translate(chain, np.asarray(point, dtype=float) - chain[0].start)


def _rotate(chain: list[Seg], angle: float) -> None:
    """Turn counter-clockwise by ``angle`` about the first point (controls are
    edge-relative, so they follow)."""
    c, s = math.cos(angle), math.sin(angle)
    turn = np.array([[c, -s], [s, c]])
    origin = chain[0].start.copy()
    _set_chain_points(chain, [origin + turn @ (p - origin) for p in _chain_points(chain)])


def _mirror_x(chain: list[Seg]) -> None:
    """Mirror about the x axis (y -> -y), bulges included."""
    _set_chain_points(chain, [p * np.array([1.0, -1.0]) for p in _chain_points(chain)])
    for seg in chain:
        seg.reflect_features()


def _reverse(chain: list[Seg]) -> None:
    chain.reverse()
    for seg in chain:
        seg.reverse()


def _stretch(chain: list[Seg], factor: float) -> None:
    """Scale every point's offset along the chord (first start -> last end) by
    ``factor``, keeping the first point (GarmentCode's ``extend``)."""
    pts = _chain_points(chain)
    axis = pts[-1] - pts[0]
    axis = axis / np.linalg.norm(axis)
    fixed = pts[0].copy()
    _set_chain_points(chain, [p - (1 - factor) * ((p - fixed) @ axis) * axis for p in pts])


def _copy(chain: list[Seg]) -> list[Seg]:
    return [s.copy() for s in chain]


# ---- armhole shapes ----


def armhole_shape(kind: str, incl: float, width: float, smoothing: float) -> list[Seg]:
    """The corner a torso half loses: from (0, 0) to (incl, width)."""
    corner = np.array([incl, width])
    if kind == "ArmholeSquare":
        return [line((0, 0), (incl, 0)), line((incl, 0), corner)]
    if kind == "ArmholeAngle":
        mid = np.array([incl * (1 - smoothing), smoothing * width])
        return [line((0, 0), mid), line(mid, corner)]
    if kind == "ArmholeCurve":
        return [cubic((0, 0), corner, *ARMHOLE_CURVE)]
    raise GarmentError(f"invalid design: sleeve.armhole_shape={kind}")


def sleeve_opening(incl: float, width: float, angle: float, mix: float) -> list[Seg]:
    """The sleeve's side of the armhole curve: a cubic ending at (incl, width)."""
    top = np.array([incl, width])
    drop = math.hypot(incl, width)
    guess = cubic(top, top + np.array([0.0, -drop]), *OPENING_START)
    c, s = math.cos(-angle), math.sin(-angle)
    guess.end = top + np.array([[c, -s], [s, c]]) @ (guess.end - top)
    chord = (guess.end - top) / np.linalg.norm(guess.end - top)
    down, left = np.array([0.0, -1.0]), np.array([-1.0, 0.0])
    target_end = (1 - mix) * chord + (mix * down if mix > 0 else -mix * left)
    target_len = cubic_length(cubic((0, 0), top, *ARMHOLE_CURVE).controls())
    fitted = curve_match_tangents(guess, down, target_end, target_len)
    fitted.reverse()
    return [fitted]


def even_openings(front: list[Seg], back: list[Seg], tol: float) -> None:
    """GarmentCode's ``even_armhole_openings`` (in place; see the module notes)."""
    probe_front, probe_back = _copy(front), _copy(back)
    _mirror_x(probe_back)
    _reverse(probe_back)
    _snap(probe_back, probe_front[-1].end)
    a, b = probe_front[0].start, probe_back[-1].end
    chord = b - a
    normal = np.array([-chord[1], chord[0]])
    mid = (a + b) / 2
    last = probe_front[-1]
    if last.cubic is None:
        raise GarmentError("not implemented: evening out a sleeve opening that is not a cubic")
    hits = _line_crossings(last.controls(), mid - 20 * normal, mid + 20 * normal)
    if hits and not (abs(hits[0]) < tol or abs(hits[0] - 1) < tol):
        t = hits[0]
        cp = front[-1].controls()
        lower = bezier_from_points(crop_bezier(cp, 0.0, t))
        upper = bezier_from_points(crop_bezier(cp, t, 1.0))
        lower.start = front[-1].start
        front[-1] = lower
        moved = [upper]
        _mirror_x(moved)
        _reverse(moved)
        _snap(moved, back[-1].end)
        back.append(moved[0])
    turn = math.atan(-chord[0] / chord[1])
    _rotate(front, -turn)
    _rotate(back, turn)


# ---- the sleeve ----


def _sleeve_panel(name: str, body: dict, sd: dict, opening: list[Seg], cuff_len: float, z: float):
    """One sleeve half (see the module notes): the draft and its interfaces."""
    shoulder = math.radians(body["_shoulder_incl"])
    rest = max(math.radians(sd["sleeve_angle"]), shoulder)
    height = abs(opening[0].start[1] - opening[-1].end[1])
    end_width = max(sd["end_width"] * height, body["wrist"] / 2)
    ruffle = sd["connect_ruffle"]
    if abs(ruffle - 1) >= 1e-4:
        _stretch(opening, ruffle)
    reach = abs(opening[0].start[0] - opening[-1].end[0])
    height = abs(opening[0].start[1] - opening[-1].end[1])
    length = max(sd["length"] * (body["arm_length"] - reach) - cuff_len, MIN_LENGTH)

    out = line((0, 0), (0, -end_width))
    bottom = line((0, -end_width), (length, -height))
    _snap(opening, bottom.end)
    top_start = opening[-1].end
    standing = []
    if sd["standing_shoulder"] and rest > shoulder + STANDING_MARGIN:
        shelf = sd["standing_shoulder_len"]
        step = np.array([-shelf * math.cos(rest - shoulder), shelf * math.sin(rest - shoulder)])
        standing = [line(top_start, top_start + step)]
        top_start = standing[0].end
    top = line(top_start, (0, 0))
    draft = Draft(name, [out, bottom, *opening, *standing, top], label="arm")
    draft.shift_vertices(-np.trunc(top.start))
    draft.translate_to([-body["shoulder_w"] / 2, body["height"] - body["head_l"], 0.0])
    draft.translate_by([0.0, 0.0, z])
    interfaces = {
        "in": Interface.of(draft, opening, ruffle=ruffle),
        "out": Interface.of(draft, out, ruffle=sd["cuff"]["top_ruffle"]),
        "top": Interface.of(draft, [*standing, top]),
        "bottom": Interface.of(draft, bottom),
    }
    return draft, interfaces


def _cuff_length(body: dict, sd: dict) -> float:
    if not sd["cuff"]["type"]:
        return 0.0
    return min(sd["cuff"]["cuff_len"] * body["arm_length"], 0.7 * sd["length"] * body["arm_length"])


def _attach_cuff(name: str, body: dict, sd: dict, out: Interface, cuff_len: float) -> Part:
    """The cuff, placed at the sleeve's opening (see the module notes)."""
    girth = max(sum(s.length() for s in out.segs) / sd["cuff"]["top_ruffle"], body["wrist"])
    cuff = build_cuff(f"sl_{name}", sd["cuff"], girth, cuff_len)
    _rotate_part(cuff.drafts, Rotation.from_euler("XYZ", [0, 0, -90], degrees=True))
    place_by_interface(cuff.drafts, cuff.interfaces["top"], out, gap=2, alignment="top")
    return cuff


def _rotate_part(drafts: list[Draft], rotation: Rotation) -> None:
    """Turn drafts as one rigid block about its top centre (GarmentCode's
    component rotation: x and z mid-box, y at the top)."""
    lo, hi = group_bbox(drafts)
    pivot = np.array([(lo[0] + hi[0]) / 2, hi[1], (lo[2] + hi[2]) / 2])
    for d in drafts:
        rel = d.translation - pivot
        d.rotate_by(rotation)
        d.translate_by(rotation.apply(rel) - rel)


@dataclass
class Armhole:
    """What the torso needs of a sleeve before the sleeve exists: the widths the
    sleeve is built for and the shapes its armhole cuts (``in_front_shape`` and
    ``in_back_shape`` interfaces, without panels)."""

    front_w: float
    back_w: float
    interfaces: dict[str, Interface]


def armhole(body: dict, design: dict, front_w, back_w) -> Armhole:
    """The armhole shapes of a sleeve on torso widths ``front_w``/``back_w`` (numbers,
    or callables of the connecting width, evaluated now)."""
    sd = design["sleeve"]
    balance = body["_base_sleeve_balance"] / 2
    width = sd["connecting_width"]
    front_w = front_w(width) if callable(front_w) else front_w
    back_w = back_w(width) if callable(back_w) else back_w
    kind = sd["armhole_shape"] if sd["sleeveless"] else "ArmholeCurve"
    smoothing = sd["smoothing_coeff"]
    interfaces = {
        "in_front_shape": Interface(
            [(None, s) for s in armhole_shape(kind, front_w - balance, width, smoothing)]
        ),
        "in_back_shape": Interface(
            [(None, s) for s in armhole_shape(kind, back_w - balance, width, smoothing)]
        ),
    }
    return Armhole(front_w, back_w, interfaces)


def sleeve_part(
    name: str, body: dict, design: dict, arm: Armhole, *, attach_cuff: bool = True
) -> Part:
    """The sleeve's panels for an :func:`armhole` (no panels when sleeveless)."""
    sd = design["sleeve"]
    interfaces = dict(arm.interfaces)
    if sd["sleeveless"]:
        return Part([], interfaces)
    balance = body["_base_sleeve_balance"] / 2
    rest = max(math.radians(sd["sleeve_angle"]), math.radians(body["_shoulder_incl"]))
    width = sd["connecting_width"]
    front_w, back_w = arm.front_w, arm.back_w

    mix = sd["opening_dir_mix"]
    front = sleeve_opening(front_w - balance, width, rest, mix)
    back = sleeve_opening(back_w - balance, width, rest, mix)
    if front_w != back_w:
        even_openings(front, back, tol=0.2 / front[0].length())

    cuff_len = _cuff_length(body, sd)
    f_draft, f_int = _sleeve_panel(f"{name}_sleeve_f", body, sd, front, cuff_len, 15.0)
    b_draft, b_int = _sleeve_panel(f"{name}_sleeve_b", body, sd, back, cuff_len, -15.0)
    stitches = connect(f_int["top"], b_int["top"]) + connect(f_int["bottom"], b_int["bottom"])
    interfaces["in"] = Interface.join(f_int["in"], b_int["in"].reverse(with_edge_dir_reverse=True))
    interfaces["out"] = Interface.join(f_int["out"], b_int["out"])
    drafts = [f_draft, b_draft]
    length = f_int["bottom"].segs[0].length()
    if sd["cuff"]["type"] and attach_cuff:
        cuff = _attach_cuff(name, body, sd, interfaces["out"], cuff_len)
        stitches += cuff.stitches + connect(cuff.interfaces["top"], interfaces["out"])
        interfaces["out"] = cuff.interfaces["bottom"]
        drafts += cuff.drafts
        length += cuff.length
    _rotate_part(drafts, Rotation.from_euler("XYZ", [0, 0, body["arm_pose_angle"]], degrees=True))
    for d in drafts:
        d.label = "arm"
    return Part(drafts, interfaces, stitches, length)


def build_sleeve(
    name: str, body: dict, design: dict, front_w, back_w, *, attach_cuff: bool = True
) -> Part:
    """GarmentCode's ``Sleeve`` for one bodice half (``name``: ``right`` or
    ``left``); see the module notes for what the caller does with it.
    ``attach_cuff=False`` leaves a design's cuff out (the sleeve panels are the
    same: they are shortened for the cuff either way). The bodice builds it in
    two steps, :func:`armhole` and :func:`sleeve_part`, to cut the torso first."""
    return sleeve_part(
        name, body, design, armhole(body, design, front_w, back_w), attach_cuff=attach_cuff
    )
