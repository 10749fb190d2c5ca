"""The godet skirt (``GodetSkirt``): a base skirt with triangular inserts in its hem.

Parameters (group ``godet-skirt``): ``base`` (``Skirt2`` or ``PencilSkirt``,
built with its own group's parameters but without slits or hem cuts),
``insert_w`` and ``insert_depth`` (cm: the godet triangle's base and height),
``num_inserts`` (in total; half go into the front hem, half into the back)
and ``cuts_distance`` (cm of hem left between neighbouring cuts).

Construction of one panel's godets (GarmentCode's rules, restated), for ``n``
inserts into a hem of length ``H``:

- Cut width ``c = (H - n * cuts_distance) / n``; when that is under 1 cm the
  cuts are 1 cm wide and the distance shrinks to ``(H - n) / n``.
- Each insert is the triangle (0, 0), (w/2, d), (w, 0) (``w`` = insert_w,
  ``d`` = insert_depth), pivoted at the integer part of its top-middle and
  centred on x = 0. The first sits ``d`` above the panel's lowest point, 5 cm
  further from the body than the panel, its x shifted to ``panel centre - n *
  w / 2 + w / 2``; the others follow ``w`` apart in +x. They are named
  ``ins_<panel>_<k>``.
- The cut is a triangle of width ``c`` whose sides have the insert's side
  length ``s = sqrt((w/2)^2 + d^2)``, i.e. depth ``sqrt(s^2 - (c/2)^2)``; when
  ``s <= c / 2`` the depth is 1 cm and the width ``2 sqrt(s^2 - 1)``.
- Cuts go into the hem one after another, each centred ``c / 2`` plus the
  distance (half of it for the first) from the end of the previous one, into
  the panel (to the right of the hem's direction on the back, z < 0, to its
  left on the front). An opening end within 1% of the hem's end snaps to it
  (:func:`cut_opening`; with GarmentCode's shift of the rest of the hem).
- The ``k``-th cut is stitched to insert ``k`` on the front and to insert ``n -
  1 - k`` on the back (its two sides in reverse order there), the insert's two
  slanted sides in their drawing order.

The skirt's waist, ``length()`` and rise are the base's.
"""

from __future__ import annotations

import math

import numpy as np

from aipparel.garments.builder.draft import Draft, Interface, Part, Seam, Seg, connect, line
from aipparel.garments.builder.errors import GarmentError
from aipparel.garments.builder.skirt_levels import stackable_skirt


def _insert(name: str, width: float, depth: float) -> tuple[Draft, list[Seg]]:
    """The godet triangle, pivoted and centred; returns it and its two slanted sides."""
    a = line([0.0, 0.0], [width / 2, depth])
    b = line(a.end, [width, 0.0])
    c = line(b.end, a.start)
    draft = Draft(name, [a, b, c])
    draft.shift_vertices([-math.trunc(width / 2), -math.trunc(depth)])
    # GarmentCode's centre: the mean of each edge's points at t = 0, 1/4, 1/2, 3/4
    ts = np.linspace(0.0, 1.0, 4, endpoint=False)
    pts = [s.start + t * (s.end - s.start) for s in draft.segs for t in ts]
    draft.translation[0] = -float(np.mean(pts, axis=0)[0])
    return draft, [a, b]


def cut_opening(
    seg: Seg, width: float, depth: float, offset: float, right: bool, tol: float = 1e-2
) -> tuple[list[Seg], list[Seg]]:
    """Cut a triangular opening ``width`` wide and ``depth`` deep into the straight
    ``seg``, centred ``offset`` cm from its start, pointing to the right of the
    edge's direction (or to its left): (the edges replacing ``seg``, the two
    sides of the opening).

    As GarmentCode does it: the opening's ends are first found at ``offset -+
    width / 2``; an end within ``tol`` (a share of the edge) of the edge's own
    end snaps to it. The triangle is then laid from the first end along the
    edge with its exact width, so when only the first end snapped, the
    opening's far end (and the rest of the edge after it) is the snapped
    distance closer to the start than asked.
    """
    if seg.arc is not None or seg.is_curve:
        raise GarmentError("not implemented: godet openings in a curved hem")
    total = seg.length()
    if offset < width / 2 - tol or offset > total - width / 2 + tol:
        raise GarmentError("rejected: a godet opening does not fit on its hem")
    t, s = offset / total, width / 2 / total
    if t + s > 1 + tol or t - s < -tol:
        raise GarmentError("rejected: a godet opening runs past the end of its hem")
    along = seg.end - seg.start
    ins = seg.start + (t - s) * along if t - s > tol else seg.start
    fin = seg.start + (t + s) * along if t + s < 1 - tol else seg.end
    u = (fin - ins) / math.hypot(*(fin - ins))
    left = np.array([-u[1], u[0]])
    apex = ins + width / 2 * u + depth * (-left if right else left)
    far = seg.end if fin is seg.end else ins + width * u
    sides = [line(ins, apex), line(apex, far)]
    new = list(sides)
    if ins is not seg.start:
        new.insert(0, line(seg.start, ins))
    if far is not seg.end:
        new.append(line(far, seg.end))
    return new, sides


def add_godets(
    draft: Draft,
    hem: Seg,
    width: float,
    depth: float,
    count: int,
    cuts_dist: float,
) -> tuple[list[Draft], list[Seam]]:
    """Cut ``count`` godet openings into ``draft``'s ``hem`` and make the inserts:
    (the insert drafts, the seams joining them to the openings)."""
    hem_len = hem.length()
    lo, hi = draft.bbox3d()
    z = draft.translation[2] + np.sign(draft.translation[2]) * 5
    cut_w = (hem_len - cuts_dist * count) / count
    if cut_w < 1:
        cut_w = 1.0
        cuts_dist = (hem_len - cut_w * count) / count

    first, first_sides = _insert(f"ins_{draft.name}_0", width, depth)
    first.translate_by([(lo[0] + hi[0]) / 2 - count * width / 2 + width / 2, lo[1] + depth, z])
    inserts = [(first, first_sides)]
    for k in range(1, count):
        prev, prev_sides = inserts[-1]
        segs = [s.copy() for s in prev.segs]
        sides = [segs[prev.index(s)] for s in prev_sides]
        clone = Draft(f"ins_{draft.name}_{k}", segs, prev.translation.copy(), prev.label)
        clone.translate_by([width, 0.0, 0.0])
        inserts.append((clone, sides))

    side = math.sqrt((width / 2) ** 2 + depth**2)
    if side > cut_w / 2:
        cut_d = math.sqrt(side**2 - (cut_w / 2) ** 2)
    else:
        cut_d = 1.0
        cut_w = 2 * math.sqrt(side**2 - cut_d**2)

    right = z < 0
    seams: list[Seam] = []
    for k in range(count):
        offset = cut_w / 2 + (cuts_dist / 2 if k == 0 else cuts_dist)
        new, opening = cut_opening(hem, cut_w, cut_d, offset, right)
        draft.substitute(hem, new)
        hem = new[-1]
        cut = Interface.of(draft, opening)
        if right:
            cut.reverse()
        ins, sides = inserts[count - 1 - k] if right else inserts[k]
        seams += connect(Interface.of(ins, sides), cut)
    return [d for d, _ in inserts], seams


def build_godet_skirt(body: dict, design: dict, rise: float | None = None) -> Part:
    """GarmentCode's ``GodetSkirt`` on ``body`` (``rise`` overrides the base's)."""
    g = design["godet-skirt"]
    base = stackable_skirt(g["base"], body, design, rise=rise, slit=False)
    bottom = base.interfaces["bottom"]
    count = int(g["num_inserts"] / len(bottom))
    drafts, stitches = list(base.drafts), list(base.stitches)
    for draft, hem in list(bottom.items):
        inserts, seams = add_godets(
            draft, hem, g["insert_w"], g["insert_depth"], count, g["cuts_distance"]
        )
        drafts += inserts
        stitches += seams
    return Part(drafts, {"top": base.interfaces["top"]}, stitches, base.length, base.rise)


__all__ = ["add_godets", "build_godet_skirt"]
