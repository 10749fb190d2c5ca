"""Paneled skirts: ``Skirt2`` (a gathered front and back) and ``SkirtManyPanels``.

``Skirt2`` (group ``skirt``): ``rise``, ``length`` (below the hip line, a
fraction of the leg length), ``ruffle`` (gathering at the waist), ``flare``
(cm added to each side of the hem) and ``bottom_cut`` (side-seam openings at
the hem).

- Top girth ``W = lerp(hips, waist, rise)`` and back share ``B =
  lerp(hip_back_width, waist_back_width, rise)``; length ``L = max(5, rise *
  hips_line + length * leg_length)`` unless the caller fixes it.
- Each panel is a trapezoid: a waist line ``ruffle * w`` wide (``w = W - B``
  front, ``B`` back), a hem ``2 * flare`` wider, both centred, ``L`` apart.
  Loop before orientation: right side seam (hem -> waist), waist (left to
  right), left side seam (waist -> hem), hem (right to left).
- Side-seam openings: GarmentCode scales ``bottom_cut`` by the ``length``
  *parameter* and reads the product ``c`` as centimetres: each side seam gets
  an extra vertex ``c`` cm above the hem (a few mm; none when ``c`` is not
  positive). Only the upper pieces are stitched.
- The panel is pivoted at the integer part of its top-midpoint and placed at
  the waist level, the front at z = 25, the back at z = -20.
- The waist interface gathers: its ruffle is the waist edge's length over the
  body's own (unadjusted) front or back waist width, so a waistband sewn to it
  meets the body's proportions. The top interface is front then back.

``SkirtManyPanels`` (group ``flare-skirt``: ``rise``, ``length``, ``suns``,
``skirt-many-panels.{n_panels, panel_curve}``): ``n`` identical gores around the
body.

- ``L`` as for ``Skirt2``; each gore is a trapezoid with top ``W / n`` and hem
  ``W / n * (1 + suns * 2 pi L / W)``, vertices (0, 0), (f, L), (f + top, L),
  (2 f + top, 0) for ``f`` half the width difference; the hem is straight, or
  for ``panel_curve = c != 0`` the circular arc through the point ``c`` hem
  lengths off the hem's midpoint (to the hem's left, going from the last
  vertex back to the first). Pivot: the integer part of (f, L).
- The first gore is placed at ``(-d, waist_level, 0)``, ``d = hem / (2 tan(pi /
  n))`` (the distance that lets the hems close into a polygon), turned -90
  degrees about y, then turned so that its normal points along ``(-d, 0, top /
  2)``. The others are copies, each turned a further ``360 / n`` degrees about
  the body axis (rotation and position), named ``skirt_panel_0 .. n-1``.
- Gore ``i``'s left side is stitched to gore ``i + 1``'s right, the last to the
  first; the top interface runs over all gores in order.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from aipparel.garments.builder.draft import (
    Draft,
    Interface,
    Part,
    Seg,
    arc_through,
    connect,
    lerp,
    line,
)
from aipparel.garments.builder.errors import GarmentError


def eval_rise(body: dict, rise: float) -> tuple[float, float, float]:
    """(top girth, hip depth, back share of the girth) at ``rise``."""
    waist = lerp(body["hips"], body["waist"], rise)
    back = lerp(body["hip_back_width"], body["waist_back_width"], rise)
    return waist, rise * body["hips_line"], back


def top_pivot(draft: Draft) -> None:
    """GarmentCode's ``top_center_pivot`` for a panel with no rotation or
    translation yet: shift by the integer part of the top edge midpoint of the
    vertices' bounding box."""
    verts = np.array([s.start for s in draft.segs])
    lo, hi = verts.min(axis=0), verts.max(axis=0)
    draft.shift_vertices([-math.trunc((lo[0] + hi[0]) / 2), -math.trunc(hi[1])])


def _check_edge(a, b) -> None:
    """GarmentCode refuses edges whose ends coincide (within 1e-4 per coordinate)."""
    if np.all(np.abs(np.asarray(a) - np.asarray(b)) < 1e-4):
        raise GarmentError("rejected: an edge of zero length")


def _side(start, end, start_cut: float = 0.0, end_cut: float = 0.0) -> list[Seg]:
    """A side seam from ``start`` to ``end`` with an optional extra vertex
    ``start_cut`` (share of the chord) after the start or ``end_cut`` before
    the end (GarmentCode's ``side_with_cut``)."""
    start, end = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
    pts = [start]
    if start_cut > 0:
        pts.append(start + start_cut * (end - start))
    if end_cut > 0:
        pts.append(end - end_cut * (end - start))
    pts.append(end)
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        _check_edge(a, b)
    segs = [line(pts[0], pts[1])]
    for p in pts[2:]:
        segs.append(line(segs[-1].end, p))
    return segs


def skirt_panel(
    name: str,
    waist_length: float,
    length: float,
    ruffles: float,
    match_top: float,
    bottom_cut: float = 0.0,
    flare: float = 0.0,
) -> tuple[Draft, dict[str, Interface]]:
    """One ``Skirt2`` panel and its interfaces (right, top, left, bottom)."""
    top_w = waist_length * ruffles
    low_w = top_w + 2 * flare
    shift = (low_w - top_w) / 2
    cut = bottom_cut / length if bottom_cut else 0.0
    right = _side([0.0, 0.0], [shift, length], start_cut=cut)
    waist = line(right[-1].end, [shift + top_w, length])
    _check_edge(waist.start, waist.end)
    left = _side(waist.end, [low_w, 0.0], end_cut=cut)
    bottom = line(left[-1].end, right[0].start)
    draft = Draft(name, [*right, waist, *left, bottom])
    interfaces = {
        "right": Interface.of(draft, right[-1]),
        "top": Interface.of(draft, waist, ruffle=waist.length() / match_top).reverse(True),
        "left": Interface.of(draft, left[0]),
        "bottom": Interface.of(draft, bottom),
    }
    top_pivot(draft)
    return draft, interfaces


def skirt2_part(
    body: dict,
    design: dict,
    rise: float | None = None,
    length: float | None = None,
    tag: str = "",
    slit: bool = True,
    top_ruffles: bool = True,
) -> Part:
    """GarmentCode's ``Skirt2`` with its constructor's overrides (``length`` in cm
    replaces the design's, ``slit=False`` drops the side openings,
    ``top_ruffles=False`` the waist gathers, ``tag`` suffixes the panel names)."""
    p = design["skirt"]
    rise = p["rise"] if rise is None else rise
    waist, hip_depth, back_waist = eval_rise(body, rise)
    if length is None:
        length = hip_depth + p["length"] * body["_leg_length"]
    length = max(length, 5.0)
    ruffle = p["ruffle"] if top_ruffles else 1.0
    cut = p["bottom_cut"] * p["length"] if slit else 0.0
    suffix = f"_{tag}" if tag else ""
    level = body["_waist_level"]
    front, fi = skirt_panel(
        f"skirt_front{suffix}",
        waist - back_waist,
        length,
        ruffle,
        body["waist"] - body["waist_back_width"],
        cut,
        p["flare"],
    )
    back, bi = skirt_panel(
        f"skirt_back{suffix}",
        back_waist,
        length,
        ruffle,
        body["waist_back_width"],
        cut,
        p["flare"],
    )
    front.translate_to([0.0, level, 25.0])
    back.translate_to([0.0, level, -20.0])
    stitches = connect(fi["right"], bi["right"]) + connect(fi["left"], bi["left"])
    interfaces = {
        "top": Interface.join(fi["top"], bi["top"]),
        "bottom_f": fi["bottom"],
        "bottom_b": bi["bottom"],
        "bottom": Interface.join(fi["bottom"], bi["bottom"]),
    }
    return Part([front, back], interfaces, stitches, front.length(), rise)


def build_skirt2(body: dict, design: dict, rise: float | None = None) -> Part:
    """GarmentCode's ``Skirt2`` on ``body`` (``rise`` overrides the design's)."""
    return skirt2_part(body, design, rise)


# --------------------------------------------------------------------------- many panels


def _gore(name: str, top: float, bottom: float, length: float, curve: float):
    """One ``SkirtManyPanels`` gore: (draft, {right, top, left, bottom} segs)."""
    flare = (bottom - top) / 2
    p0, p1 = np.array([0.0, 0.0]), np.array([flare, length])
    p2, p3 = np.array([flare + top, length]), np.array([2 * flare + top, 0.0])
    for a, b in ((p0, p1), (p1, p2), (p2, p3)):
        _check_edge(a, b)
    right = line(p0, p1)
    waist = line(right.end, p2)
    left = line(waist.end, p3)
    if abs(curve) < 1e-4:
        hem = line(left.end, right.start)
    else:
        d = right.start - left.end
        through = left.end + 0.5 * d + curve * np.array([-d[1], d[0]])
        hem = arc_through(left.end, right.start, through)
    draft = Draft(name, [right, waist, left, hem])
    draft.shift_vertices([-math.trunc(flare), -math.trunc(length)])
    return draft, {"right": right, "top": waist, "left": left, "bottom": hem}


def _copy(draft: Draft, segs: dict[str, Seg], name: str):
    """A copy of ``draft`` (its own Segs, placement and rotation) and its named segs."""
    clones = {id(s): s.copy() for s in draft.segs}
    out = Draft(name, [clones[id(s)] for s in draft.segs], draft.translation.copy(), draft.label)
    out.rotation = draft.rotation
    return out, {key: clones[id(s)] for key, s in segs.items()}


def _align(normal: np.ndarray, target: np.ndarray) -> Rotation:
    """The rotation about normal x target that takes ``normal`` onto ``target``."""
    cos = float(normal @ target / (np.linalg.norm(normal) * np.linalg.norm(target)))
    angle = math.acos(min(max(cos, -1.0), 1.0))
    axis = np.cross(normal, target)
    return Rotation.from_rotvec(axis / np.linalg.norm(axis) * angle)


def build_skirt_many_panels(body: dict, design: dict, rise: float | None = None) -> Part:
    """GarmentCode's ``SkirtManyPanels`` on ``body`` (``rise`` overrides the design's)."""
    p = design["flare-skirt"]
    rise = p["rise"] if rise is None else rise
    waist, hip_depth, _ = eval_rise(body, rise)
    n = int(p["skirt-many-panels"]["n_panels"])
    length = max(hip_depth + p["length"] * body["_leg_length"], 5.0)
    flare = 1 + p["suns"] * length * 2 * math.pi / waist
    width = waist / n
    first, segs = _gore(
        "skirt_panel_0", width, width * flare, length, p["skirt-many-panels"]["panel_curve"]
    )
    dist = segs["bottom"].length() / (2 * math.tan(math.pi / n))
    first.translate_to([-dist, body["_waist_level"], 0.0])
    first.rotate_by(Rotation.from_euler("XYZ", [0.0, -90.0, 0.0], degrees=True))
    target = np.array([-dist, 0.0, width / 2])
    first.rotate_by(_align(first.normal(), target / np.linalg.norm(target)))

    step = Rotation.from_euler("XYZ", [0.0, 360.0 / n, 0.0], degrees=True)
    gores = [(first, segs)]
    for i in range(1, n):
        draft, named = _copy(*gores[-1], f"skirt_panel_{i}")
        draft.rotate_by(step)
        draft.translate_to(step.apply(draft.translation))
        gores.append((draft, named))

    # gore i's left side to gore i + 1's right, and the last gore's to the first's
    stitches = []
    for (da, sa), (db, sb) in zip(gores, gores[1:] + gores[:1], strict=True):
        stitches += connect(Interface.of(da, sa["left"]), Interface.of(db, sb["right"]))
    top = Interface.join(*[Interface.of(d, s["top"]).reverse(True) for d, s in gores])
    return Part([d for d, _ in gores], {"top": top}, stitches, first.length(), rise)


__all__ = [
    "build_skirt2",
    "build_skirt_many_panels",
    "eval_rise",
    "skirt2_part",
    "skirt_panel",
    "top_pivot",
]
