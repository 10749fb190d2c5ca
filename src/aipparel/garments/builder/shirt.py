"""The upper garments ``Shirt`` and ``FittedShirt``: two mirrored bodice halves.

A shirt is a right half and a left half (GarmentCode's ``BodiceHalf``), each a
front and a back torso panel (:mod:`bodice`: T-shirt panels for ``Shirt``, the
fitted block for ``FittedShirt``) with, unless it is strapless, a sleeve cut
into its shoulder corners and a neckline (and collar) cut into its neck
corners. The left half is built the same way, as a right half named ``left``,
then mirrored about the body's mid-plane (:meth:`Draft.mirror`); for a
symmetric top that build would repeat the right half's every step with the
same numbers, so the left half is the right half's renamed copy
(:meth:`Half.copy`, tested equal to building it).

A top is built in two stages (:func:`start_shirt`, then ``.finish()``): the
right half's torso is cut for its armhole and neckline and checked for folds
first; ``.finish()`` checks the top's length, then refuses a folded torso
(GarmentCode checks the length before the panels), so that the sleeves and
collar are made only for a top that can be made.

One half, in order (the order matters: stitches split edges as they are made):

1. Dependent parameters, from the half's torso panels: the armhole's
   connecting width is ``_armscye_depth * (1 + sleeve.connecting_width)``,
   at most the front side's top piece less 1 cm; the neck width is
   ``collar.width`` mapped from [0, 1] onto [neck_w, _base_sleeve_balance - 2]
   (negative values: from [-1, 0] onto [0, neck_w]); the neckline depths
   ``fc_depth`` / ``bc_depth`` (times ``_bust_line``) are capped at the centre
   line's length less the shoulder slope over the panel's top width and 1 cm
   (kept as the *strapless depths*), then deepened by the slope between the
   panel's top width and the neck's half width. Sleeves and collars are drafted
   from these values.
2. Strapless (``shirt.strapless``, fitted shirts only): no sleeve and no
   collar; the tops of both panels are lowered. The back's outer corner drops
   by the connecting width less the shoulder slope over the back's top width
   minus half the sleeve balance, sliding along the side seam; its centre
   corner drops by the strapless depth below the lower shoulder end. The front
   gets the same treatment except that its outer drop is corrected so that its
   side seam loses exactly as much more than the back's as it was longer.
   The shoulder edges become the top edges, labelled ``strapless_top``.
3. Otherwise: the sleeve's front and back armhole shapes are cut into the
   panels' shoulder corners (:func:`cut_corner.cut_corner`), then the collar's
   front and back neckline shapes into the neck corners. Neither shape depends
   on the sleeve's or the collar's panels, so a top already too long for the
   garment, or else a torso these cuts fold over itself, is refused here,
   before those panels and their fitted curves are made. Then, with a sleeve, its
   ``in`` interface is stitched to the armhole (front part reversed in order
   and direction, back part reversed in order) and the sleeve is placed against
   it, tops aligned, ``-1 - arm_pose_angle / 10`` cm away; the armhole edges are
   labelled ``<half>_armhole``. A collar with a ``bottom`` is stitched to the
   neckline (``<half>_collar``), and a collar's ``front`` / ``back`` pieces join
   the centre lines. Shoulders are stitched front to back. (The armhole and the
   neckline are different edges, so cutting both before either is stitched
   gives GarmentCode's result.)
4. The side seams are stitched front to back.

The shirt then stitches the halves' centre lines (front to front, back to
back) and offers ``bottom``: the right front hem reversed, the left front, the
left back reversed, the right back (what a waistband or skirt joins). Its
``length`` is the height of the right back panel.

With ``left.enable_asym`` the left half takes its own ``shirt``, ``collar``
and ``sleeve`` groups (the shirt's length and neckline depths stay shared) and
both halves lose their collar components (GarmentCode cannot combine them).
Labels are given after the stitches were made, to the edges that were cut,
as GarmentCode does: a piece split off by a later stitch keeps no label.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from aipparel.garments.builder.bodice import Torso, fitted_back, fitted_front, tee_back, tee_front
from aipparel.garments.builder.collars import build_collar, neckline_shapes
from aipparel.garments.builder.cut_corner import cut_corner
from aipparel.garments.builder.draft import (
    Copier,
    Draft,
    Interface,
    Part,
    Seam,
    Seg,
    connect,
    lerp,
    place_by_interface,
)
from aipparel.garments.builder.errors import GarmentError
from aipparel.garments.builder.sleeves import armhole, sleeve_part
from aipparel.garments.design import copy_values
from aipparel.pattern.validate import FOLD_FRACTION, fold_share

FRONT_Z, BACK_Z = 30.0, -25.0
#: how far (cm) the top must exceed its length budget to be refused early: the
#: final check decides closer cases (measured: the early length is the final one)
LENGTH_MARGIN = 0.5
#: how many times the share of its area that ``validate`` allows a torso must
#: fold over itself to be refused early. Measured on the 5,458 torsos of 4,000
#: sampled designs: near the threshold (0.3 to 3 times it, 175 torsos) the final
#: share, after the seams split the edges, is 0.998 to 1.0015 times the early
#: one (0.88 at the least, on a sliver a thousand times below the threshold), so
#: no early refusal is one the final check would accept
FOLD_MARGIN = 1.01


@dataclass
class Half:
    """A built bodice half: its drafts, seams, the back torso (for the length),
    and the interfaces the shirt joins."""

    drafts: list[Draft]
    seams: list[Seam]
    back: Torso
    interfaces: dict[str, Interface] = field(default_factory=dict)

    def copy(self, name: str) -> Half:
        """This half as the half ``name`` builds: the same edges, with every panel
        name and edge label of this half's name (``right`` -> ``left``) renamed.
        Building a symmetric top's left half repeats its right half's every step
        with the same numbers; the copy is that result without the work."""
        old = self.back.draft.name.split("_", 1)[0]
        word = re.compile(rf"(?<![a-z]){old}(?![a-z])")
        c = Copier(lambda text: word.sub(name, text, count=1))
        back = self.back
        return Half(
            [c.draft(d) for d in self.drafts],
            [c.seam(st) for st in self.seams],
            Torso(
                c.draft(back.draft),
                {k: [c.seg(sg) for sg in v] for k, v in back.groups.items()},
                back.body,
                back.width,
                back.kind,
                [c.seam(st) for st in back.seams],
                back.bottom_ruffle,
            ),
            {k: c.interface(v) for k, v in self.interfaces.items()},
        )


def _tan(body: dict) -> float:
    return math.tan(math.radians(body["_shoulder_incl"]))


def dependent_params(body: dict, design: dict, front: Torso, back: Torso) -> dict:
    """A copy of ``design`` with the sleeve and collar values in cm (step 1)."""
    d = copy_values(design)
    sleeve, collar = d["sleeve"], d["collar"]
    widest = front.groups["shoulder_corner"][0].length() - 1
    least = body["_armscye_depth"]
    sleeve["connecting_width"] = min(least + least * sleeve["connecting_width"], widest)

    w = collar["width"]
    if w >= 0:
        width = lerp(body["neck_w"], body["_base_sleeve_balance"] - 2, w)
    else:
        width = lerp(0.0, body["neck_w"], 1 + w)
    collar["width"] = width

    tg = _tan(body)
    for key, torso in (("f", front), ("b", back)):
        top = torso.get_width(0)
        deepest = torso.groups["collar_corner"][1].length() - tg * top - 1
        strapless = min(collar[f"{key}c_depth"] * body["_bust_line"], deepest)
        collar[f"{key}_strapless_depth"] = strapless
        collar[f"{key}c_depth"] = strapless + tg * (top - width / 2)
    return d


def _move(draft: Draft, old: np.ndarray, new) -> None:
    """Move the panel vertex at ``old`` to ``new`` (every edge end there)."""
    where = np.array(old, dtype=float)
    new = np.asarray(new, dtype=float)
    for s in draft.segs:
        for end in (s.start, s.end):
            if np.all(np.abs(end - where) <= 1e-9):
                end[:] = new


def _lower_top(torso: Torso, out_drop: float, in_drop: float, remove: float | None = None):
    """Lower a panel's top for a strapless design (step 2): the centre corner
    ``in_drop`` below the lower end of the shoulder, the outer corner
    ``out_drop`` below it along the side seam; with ``remove``, the outer drop
    is set so that the side seam loses ``remove`` cm."""
    top = torso.groups["shoulder"][0]
    low_y = min(top.start[1], top.end[1])
    inner, outer = (top.start, top.end) if top.start[1] >= top.end[1] else (top.end, top.start)
    inner, outer = inner.copy(), outer.copy()
    side = torso.groups["outside"][-1]
    below = side.end if np.allclose(side.start, outer, atol=1e-9) else side.start
    rise = abs(outer[1] - below[1])
    if remove is not None:
        sin = rise / side.length()
        out_drop += (remove - out_drop / sin) * sin
    run = abs(outer[0] - below[0]) / rise
    _move(torso.draft, inner, [inner[0], low_y - in_drop])
    _move(torso.draft, outer, [outer[0] - out_drop * run, low_y - out_drop])


def _strapless(body: dict, d: dict, front: Torso, back: Torso) -> None:
    out_drop = d["sleeve"]["connecting_width"]
    out_drop -= _tan(body) * (back.get_width(0) - body["_base_sleeve_balance"] / 2)
    _lower_top(back, out_drop, d["collar"]["b_strapless_depth"])
    len_back = sum(s.length() for s in back.groups["outside"])
    len_front = sum(s.length() for s in front.groups["outside"])
    _lower_top(front, out_drop, d["collar"]["f_strapless_depth"], remove=len_front - len_back)
    for torso in (front, back):
        torso.groups["shoulder"][0].label = "strapless_top"


def _cut(torso: Torso, shape: list[Seg], corner: str) -> list[Seg]:
    cut = cut_corner(shape, torso.draft, torso.groups[corner])
    for old in list(torso.groups[corner]):
        if id(old) in cut.replaced:
            torso.replace(old, cut.replaced[id(old)])
    return cut.inserted


def _attach_sleeve(
    name: str, body: dict, d: dict, sleeve: Part, front: Torso, back: Torso, cuts, half: Half
) -> None:
    """The sleeve's panels and seams, sewn into the armhole the torso was cut with."""
    f_arm, b_arm = cuts
    half.drafts += sleeve.drafts
    half.seams += sleeve.stitches
    if not d["sleeve"]["sleeveless"]:
        armhole = Interface.join(
            Interface.of(front.draft, f_arm).reverse(with_edge_dir_reverse=True),
            Interface.of(back.draft, b_arm).reverse(),
        )
        half.seams += connect(sleeve.interfaces["in"], armhole)
        gap = -1 - body["arm_pose_angle"] / 10
        place_by_interface(
            sleeve.drafts, sleeve.interfaces["in"], armhole, gap=gap, alignment="top"
        )
    for seg in f_arm + b_arm:
        seg.label = f"{name}_armhole"


def _attach_collar(name: str, collar: Part, front: Torso, back: Torso, cuts, half: Half) -> None:
    """The collar's panels and seams, sewn into the neckline the torso was cut with."""
    f_neck, b_neck = cuts
    half.drafts += collar.drafts
    half.seams += collar.stitches
    if "bottom" in collar.interfaces:
        neck = Interface.join(Interface.of(front.draft, f_neck), Interface.of(back.draft, b_neck))
        half.seams += connect(neck, collar.interfaces["bottom"])
    for side in ("front", "back"):
        if side in collar.interfaces:
            half.interfaces[f"{side}_collar"] = collar.interfaces[side]
    for seg in f_neck + b_neck:
        seg.label = f"{name}_collar"


def _folded(torso: Torso) -> bool:
    """Whether the armhole or neckline cut folded a torso clearly over itself
    (:data:`FOLD_MARGIN` times the share ``validate`` allows): the final check
    on the whole pattern would refuse it too, so the rest of the garment need
    not be built. Closer cases are left to the final check, which sees the
    edges after the seams have split them."""
    return fold_share(torso.draft.to_panel()) > FOLD_MARGIN * FOLD_FRACTION


def _self_intersecting(name: str) -> GarmentError:
    return GarmentError(f"rejected: self-intersecting panel {name} (self_intersection)")


@dataclass
class HalfStart:
    """A bodice half cut for its armhole and neckline, before its sleeve and
    collar are made (steps 1-3 up to the early checks)."""

    name: str
    body: dict
    design: dict
    front: Torso
    back: Torso
    half: Half
    cuts: tuple | None = None  # (armhole, armhole cuts, neckline cuts); None: strapless
    #: the torso panel the cuts folded over itself (refused once the length is checked)
    folded: str | None = None


def start_half(
    name: str, body: dict, design: dict, fitted: bool, check_folds: bool = True
) -> HalfStart:
    """A bodice half's torso panels, cut for the armhole and the neckline, and
    checked for a cut that folded a panel clearly over itself (``folded``;
    :func:`finish_half` refuses it after the length check, GarmentCode's
    order). ``check_folds=False`` skips that check (a symmetric top's left
    half folds exactly where its right half does)."""
    if fitted:
        front, back = fitted_front(f"{name}_ftorso", body), fitted_back(f"{name}_btorso", body)
    else:
        shirt = design["shirt"]
        front = tee_front(f"{name}_ftorso", body, shirt)
        back = tee_back(f"{name}_btorso", body, shirt)
    front.draft.translate_by([0.0, 0.0, FRONT_Z])
    back.draft.translate_by([0.0, 0.0, BACK_Z])

    half = Half([front.draft, back.draft], front.seams + back.seams, back)
    d = dependent_params(body, design, front, back)
    start = HalfStart(name, body, d, front, back, half)
    if d["shirt"]["strapless"] and fitted:
        _strapless(body, d, front, back)
        return start
    # the torso is cut for the armhole and the neckline first: a torso that
    # folds over itself is refused (after the length check) before the
    # sleeve's and the hood's fitted curves are made
    arm = armhole(body, d, front.get_width, back.get_width)
    f_neck, b_neck = neckline_shapes(d)
    # the front first: a folded front is the one named (the back is cut all
    # the same: the top's length is the cut back's height)
    f_arm = _cut(front, arm.interfaces["in_front_shape"].segs, "shoulder_corner")
    f_neck_cut = _cut(front, f_neck, "collar_corner")
    if check_folds and _folded(front):
        start.folded = front.draft.name
    b_arm = _cut(back, arm.interfaces["in_back_shape"].segs, "shoulder_corner")
    b_neck_cut = _cut(back, b_neck, "collar_corner")
    if check_folds and start.folded is None and _folded(back):
        start.folded = back.draft.name
    start.cuts = (arm, (f_arm, b_arm), (f_neck_cut, b_neck_cut))
    return start


def finish_half(start: HalfStart, max_length: float | None = None) -> Half:
    """The rest of a bodice half: sleeve, collar and seams. ``max_length``:
    refuse the half first if its cut back panel is clearly longer (the top's
    length is that panel's height; the seams sewn later only split its edges),
    then if a cut folded a torso panel (GarmentCode checks the length before
    the panels; a folded top longer than ``max_length`` at all is refused for
    its length)."""
    name, body, d, front, back, half = (
        start.name, start.body, start.design, start.front, start.back, start.half
    )  # fmt: skip
    if start.cuts is not None:
        margin = 0.0 if start.folded else LENGTH_MARGIN
        if max_length is not None and back.draft.length() > max_length + margin:
            raise GarmentError(
                "rejected: total length reaches below the floor (the top alone is "
                f"{back.draft.length():.1f} cm of at most {max_length:.1f} cm)"
            )
        if start.folded:
            raise _self_intersecting(start.folded)
        arm, arm_cuts, neck_cuts = start.cuts
        _attach_sleeve(name, body, d, sleeve_part(name, body, d, arm), front, back, arm_cuts, half)
        _attach_collar(name, build_collar(name, body, d), front, back, neck_cuts, half)
        half.seams += connect(
            Interface.of(front.draft, front.groups["shoulder"]),
            Interface.of(back.draft, back.groups["shoulder"]),
        )
    half.seams += connect(
        Interface.of(front.draft, front.groups["outside"]),
        Interface.of(back.draft, back.groups["outside"]),
    )
    # the groups have followed the cuts; a collar's centre pieces extend the
    # centre lines
    half.interfaces.update(
        f_bottom=Interface.of(front.draft, front.groups["bottom"], ruffle=front.bottom_ruffle),
        b_bottom=Interface.of(back.draft, back.groups["bottom"], ruffle=back.bottom_ruffle),
        front_in=Interface.of(front.draft, front.groups["inside"]),
        back_in=Interface.of(back.draft, back.groups["inside"]),
    )
    for side in ("front", "back"):
        if f"{side}_collar" in half.interfaces:
            half.interfaces[f"{side}_in"] = Interface.join(
                half.interfaces[f"{side}_in"], half.interfaces[f"{side}_collar"]
            )
    return half


def build_half(
    name: str,
    body: dict,
    design: dict,
    fitted: bool,
    check_folds: bool = True,
    max_length: float | None = None,
) -> Half:
    """One bodice half (GarmentCode's ``BodiceHalf``), not yet mirrored:
    :func:`start_half`, then :func:`finish_half`."""
    return finish_half(start_half(name, body, design, fitted, check_folds), max_length)


def left_design(design: dict) -> dict:
    """The design the left half is built from: the shirt's own, or with
    ``left.enable_asym`` the ``left`` groups (shared length and neckline
    depths, no collar component)."""
    if not design["left"]["enable_asym"]:
        return design
    d = copy_values(design)
    left = d["left"]
    d["shirt"] = {**left["shirt"], "length": design["shirt"]["length"]}
    d["collar"] = {
        **left["collar"],
        "fc_depth": design["collar"]["fc_depth"],
        "bc_depth": design["collar"]["bc_depth"],
        "component": {**design["collar"]["component"], "style": None},
    }
    d["sleeve"] = left["sleeve"]
    return d


@dataclass
class ShirtStart:
    """A top whose right half is cut and checked (see :func:`start_shirt`)."""

    body: dict
    design: dict
    fitted: bool
    right: HalfStart

    def finish(self, max_length: float | None = None) -> Part:
        """The whole top; ``max_length``: the most it may add to the garment's
        length (refused first when clearly over)."""
        design = self.design
        right = finish_half(self.right, max_length)
        if design["left"]["enable_asym"]:
            left = build_half("left", self.body, left_design(design), self.fitted)
        else:  # built exactly as the right half (tests check the copy)
            left = right.copy("left")
        for draft in left.drafts:
            draft.mirror()

        seams = right.seams + left.seams
        seams += connect(right.interfaces["front_in"], left.interfaces["front_in"])
        seams += connect(right.interfaces["back_in"], left.interfaces["back_in"])
        bottom = Interface.join(
            right.interfaces["f_bottom"].reverse(),
            left.interfaces["f_bottom"],
            left.interfaces["b_bottom"].reverse(),
            right.interfaces["b_bottom"],
        )
        return Part(
            right.drafts + left.drafts,
            {"bottom": bottom},
            seams,
            length=right.back.draft.length(),
        )


def start_shirt(body: dict, design: dict, fitted: bool) -> ShirtStart:
    """The first stage of a top: its right half's torso cut and checked for
    folds. ``.finish()`` checks the length, refuses a folded torso and builds
    the rest."""
    right_d = design
    if design["left"]["enable_asym"]:
        right_d = copy_values(design)
        right_d["collar"]["component"]["style"] = None
    return ShirtStart(body, design, fitted, start_half("right", body, right_d, fitted))


def build_shirt(body: dict, design: dict, fitted: bool, max_length: float | None = None) -> Part:
    """GarmentCode's ``Shirt`` (``fitted=False``) or ``FittedShirt``: see the
    module notes. ``design`` in values form, complete. ``max_length``: the most
    the top may add to the garment's length (refused early when clearly over)."""
    return start_shirt(body, design, fitted).finish(max_length)


__all__ = [
    "build_half",
    "build_shirt",
    "dependent_params",
    "finish_half",
    "left_design",
    "start_half",
    "start_shirt",
]
