"""The torso panels of the upper garments: one half of the front and of the back.

Two families, as in GarmentCode: the fitted bodice block (``FittedShirt``:
:func:`fitted_front`, :func:`fitted_back`, with darts) and the straight
T-shirt panels (``Shirt``: :func:`tee_front`, :func:`tee_back`, scaled by the
design's ``shirt.width``/``flare``/``length``). Each is drafted as the right
half of the body in a local frame whose x = 0 is the centre line and x < 0 the
side, y up from the hem, then lifted so that its top sits at the neck base
(``height - head_l``). The caller moves fronts to z = 30 and backs to z = -25,
which (by the orientation rule of :mod:`draft`) reverses the front loops.

Outlines (loop order as drafted, before any reversal), with ``tan`` the tangent
of the shoulder slope ``_shoulder_incl`` and ``sw = shoulder_w / 2``:

- fitted front, ``w = (bust - back_width) / 2``: hem (0, 0) -> (-w, 0), side
  up to (-w, H), shoulder to (0, H + tan * w), centre line down. ``H`` is the
  waist-over-bust length less the slope over ``w - sw``. A side dart (width =
  ``H`` minus the side length GarmentCode wants, its sides ``0.75 (w -
  bust_points / 2)`` long) is cut into the side ``waist_line - _bust_line +
  width / 2`` above the hem; then the shoulder end of the side moves in by ``w -
  sw`` (and up the slope). A waist dart (width two thirds of ``w`` minus the
  front half-waist, sides ``0.9 (waist_line - _bust_line)``) is cut into the hem
  ``bust_points / 2 + width / 2`` from the centre, and the hem's side end then
  moves to ``-(front half-waist + dart width)``.
- fitted back, ``w = back_width / 2``: a quadratic hem from (0, tan * w / 4)
  leaving horizontally to (-max(w, half back waist), 0); the side in two
  straight pieces, kinked at the bust level, up to (-w, L); shoulder to (0, L +
  tan * w); centre line down. When the half back waist is narrower than ``w``
  the difference (less a sixth of it, taken from the side when it is 4 cm or
  more) goes into two waist darts around ``bum_points / 2``.
- T-shirt, front and back alike: hem (0, 0) -> (-flare * W, 0), a straight side
  to (-W, L), shoulder, centre line, with ``W`` the share of ``shirt.width *
  bust`` that the front or back takes on the body and ``L = shirt.length *
  waist_line`` (the front shortened by the slope over the front/back
  difference). The hem interface carries the ruffle that gathers it to the
  body's half-waist.

Each panel keeps its named edge groups (GarmentCode's interfaces): ``outside``
(side seam), ``inside`` (centre line), ``shoulder``, ``bottom`` (hem pieces),
and the two corners that armholes and necklines are cut into,
``shoulder_corner`` (side top piece, shoulder) and ``collar_corner``
(shoulder, centre line). The groups follow the edges through later cuts
(:meth:`Torso.replace`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from aipparel.garments.builder.draft import Draft, Seam, Seg, line
from aipparel.garments.builder.operators import add_dart, curve_from_tangents, dart_shape

GROUPS = ("outside", "inside", "shoulder", "bottom", "shoulder_corner", "collar_corner")


def polygon(points) -> list[Seg]:
    """A closed loop of straight edges whose neighbours share their end arrays
    (so that moving a vertex in place moves both edges, as in GarmentCode)."""
    pts = [np.asarray(p, dtype=float).copy() for p in points]
    return [line(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))]


@dataclass(eq=False)
class Torso:
    """A drafted torso half-panel, its edge groups and its dart seams."""

    draft: Draft
    groups: dict[str, list[Seg]]
    body: dict
    width: float
    kind: str  # "fitted_front", "fitted_back", "tee_front" or "tee_back"
    seams: list[Seam] = field(default_factory=list)
    bottom_ruffle: float = 1.0

    def replace(self, old: Seg, new: Seg | list[Seg]) -> None:
        """Put ``new`` in place of ``old`` in every edge group."""
        new = [new] if isinstance(new, Seg) else list(new)
        for name, segs in self.groups.items():
            out: list[Seg] = []
            for s in segs:
                out += new if s is old else [s]
            self.groups[name] = out

    def get_width(self, level: float) -> float:
        """GarmentCode's panel width ``level`` cm below the top (without darts):
        the side's slope continued from half the shoulder width; the T-shirt
        panels add their excess width over it, the fitted back is ``w``."""
        if self.kind == "fitted_back":
            return self.width
        side = self.groups["outside"][-1]
        x, y = side.end - side.start
        if y < 0:
            x, y = -x, -y
        out = level * x / y + self.body["shoulder_w"] / 2
        if self.kind.startswith("tee"):
            out += self.width - self.body["shoulder_w"] / 2
        return float(out)

    def lift(self, height: float) -> None:
        self.draft.translate_by([0.0, self.body["height"] - self.body["head_l"] - height, 0.0])


def _shoulder_tan(body: dict) -> float:
    return math.tan(math.radians(body["_shoulder_incl"]))


def fitted_front(name: str, body: dict) -> Torso:
    tan = _shoulder_tan(body)
    w = (body["bust"] - body["back_width"]) / 2
    half_waist = (body["waist"] - body["waist_back_width"]) / 2
    slope = tan * w
    bust_point = body["bust_points"] / 2
    top = body["waist_over_bust_line"] - tan * (w - body["shoulder_w"] / 2)
    # the side is shortened for the sleeve to fit: the front/back width
    # difference and the back's own shoulder slope come off it
    front_back = (w / body["bust"] - (0.5 - w / body["bust"])) * body["bust"]
    back_slope = tan * (body["back_width"] / 2 - body["shoulder_w"] / 2)
    side_len = body["waist_line"] - back_slope - tan * front_back
    hem, side, shoulder, centre = polygon([[0, 0], [-w, 0], [-w, top], [0, top + slope]])
    draft = Draft(name, [hem, side, shoulder, centre])

    bust_level = body["waist_line"] - body["_bust_line"]
    side_dart = top - side_len
    new_side, side_keep, side_seam = add_dart(
        draft,
        dart_shape(side_dart, 0.75 * (w - bust_point)),
        side,
        offset=bust_level + side_dart / 2,
    )
    # narrow the shoulder end to the shoulder width, along the slope
    shift = w - body["shoulder_w"] / 2
    new_side[-1].end += np.array([shift, tan * shift])

    waist_dart = (w - half_waist) * 2 / 3
    new_hem, hem_keep, hem_seam = add_dart(
        draft,
        dart_shape(waist_dart, 0.9 * bust_level),
        hem,
        offset=bust_point + waist_dart / 2,
    )
    new_hem[-1].end[0] = -(half_waist + waist_dart)

    groups = {
        "outside": side_keep,
        "inside": [centre],
        "shoulder": [shoulder],
        "bottom": hem_keep,
        "shoulder_corner": [new_side[-1], shoulder],
        "collar_corner": [shoulder, centre],
    }
    torso = Torso(draft, groups, body, w, "fitted_front", [side_seam, hem_seam])
    torso.lift(top + slope)
    return torso


def fitted_back(name: str, body: dict) -> Torso:
    tan = _shoulder_tan(body)
    w = body["back_width"] / 2
    half_waist = body["waist_back_width"] / 2
    hem_width = w if half_waist < w else half_waist
    slope = tan * w
    length = body["waist_line"] - tan * (w - body["shoulder_w"] / 2)
    hem = curve_from_tangents([0.0, slope / 4], [-hem_width, 0.0], tan0=[-1.0, 0.0])
    low, high, shoulder, centre = polygon(
        [
            [-hem_width, 0],
            [-w, body["waist_line"] - body["_bust_line"]],
            [-w, length],
            [0, length + slope],
            [0, slope / 4],
        ]
    )[:4]
    centre.end = hem.start
    hem.end = low.start
    draft = Draft(name, [hem, low, high, shoulder, centre])
    groups = {
        "outside": [low, high],
        "inside": [centre],
        "shoulder": [shoulder],
        "bottom": [hem],
        "shoulder_corner": [high, shoulder],
        "collar_corner": [shoulder, centre],
    }
    torso = Torso(draft, groups, body, w, "fitted_back")

    if half_waist < w:
        diff = hem_width - half_waist
        side_take = 0.0 if diff < 4 else diff / 6
        dart_w = (diff - side_take) / 2
        depth = length - body["_bust_line"]
        centre_at = body["bum_points"] / 2
        spacing = centre_at * 0.5
        new_hem, keep, seam_out = add_dart(
            draft,
            dart_shape(dart_w, 0.9 * depth),
            hem,
            offset=centre_at + spacing / 2 + dart_w + dart_w / 2,
        )
        head = new_hem[0]
        new_head, keep_head, seam_in = add_dart(
            draft, dart_shape(dart_w, depth), head, offset=centre_at - spacing / 2 + dart_w / 2
        )
        new_hem[0:1] = new_head
        keep = [*keep_head, *keep[1:]] if keep and keep[0] is head else keep
        groups["bottom"] = keep
        torso.seams += [seam_out, seam_in]
        new_hem[-1].end[0] += side_take

    torso.lift(length + slope)
    return torso


def _tee(name: str, body: dict, shirt: dict, share: float, front: bool) -> Torso:
    tan = _shoulder_tan(body)
    frac = share / body["bust"]
    width = frac * shirt["width"] * body["bust"]
    hem_width = frac * shirt["flare"] * shirt["width"] * body["bust"]
    slope = tan * width
    length = shirt["length"] * body["waist_line"]
    if front:
        length -= tan * (frac - (0.5 - frac)) * body["bust"]
    hem, side, shoulder, centre = polygon(
        [[0, 0], [-hem_width, 0], [-width, length], [0, length + slope]]
    )
    draft = Draft(name, [hem, side, shoulder, centre])
    groups = {
        "outside": [side],
        "inside": [centre],
        "shoulder": [shoulder],
        "bottom": [hem],
        "shoulder_corner": [side, shoulder],
        "collar_corner": [shoulder, centre],
    }
    kind = "tee_front" if front else "tee_back"
    half_waist = (
        (body["waist"] - body["waist_back_width"]) / 2 if front else body["waist_back_width"] / 2
    )
    torso = Torso(draft, groups, body, width, kind, bottom_ruffle=hem.length() / half_waist)
    torso.lift(length + slope)
    return torso


def tee_front(name: str, body: dict, shirt: dict) -> Torso:
    return _tee(name, body, shirt, (body["bust"] - body["back_width"]) / 2, front=True)


def tee_back(name: str, body: dict, shirt: dict) -> Torso:
    return _tee(name, body, shirt, body["back_width"] / 2, front=False)
