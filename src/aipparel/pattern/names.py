"""Panel names of GarmentCode and what follows from them.

GarmentCode labels every panel by the body part it dresses: ``arm`` (sleeves and
their cuffs), ``body`` (torso, collar, hood, waistband) or ``leg`` (skirts, pants,
godet inserts, pant cuffs). On all 15,391 panels of the 1,500 reference patterns
the label is a function of the name, so it can be restored from the name alone.

Some edge labels and the ``right_wrong`` stitch flags (which a simulator needs)
follow from the names of the panels a seam joins: :func:`restore_seams`.
"""

from __future__ import annotations

from dataclasses import replace

from aipparel.pattern.placement import rotation_angle_between
from aipparel.pattern.spec import Pattern

_ARM = ("sleeve", "sl_")
_BODY = ("torso", "collar", "hood", "wb_")
_LEG = ("skirt", "pant", "ins_")


def panel_label(name: str) -> str | None:
    """GarmentCode's body-part label for a panel name, or None when unknown."""
    if any(k in name for k in _ARM):
        return "arm"
    if any(k in name for k in _BODY):
        return "body"
    if any(k in name for k in _LEG):
        return "leg"
    return None


# --------------------------------------------------------------------------- seams


#: edge labels that follow from what an edge is stitched to (GarmentCode's names)
_BOTTOM = ("wb_", "skirt_", "pant_")


def _side(name: str) -> str | None:
    for side in ("left", "right"):
        if name.startswith(side + "_"):
            return side
    return None


def seam_edge_label(panel: str, partner: str) -> str | None:
    """The label GarmentCode gives an edge of ``panel`` stitched to ``partner``,
    where the pair decides it, else None.

    Three rules, each exact on every stitched edge of the 1,500 reference
    patterns that it covers (tests/test_names.py):

    - a waistband, skirt or trouser edge stitched to a torso: ``lower_interface``;
    - a torso edge stitched to a collar or hood panel of its side: ``<side>_collar``;
    - a *back* torso edge stitched to its side's back sleeve: ``<side>_armhole``.

    Not covered: front armholes (GarmentCode labels the front torso's sleeve seam
    in about a third of the designs only, by a rule the names do not show), and
    every unstitched edge (a sleeveless armhole, a bare neckline, a strapless top
    edge, the waist of a bottom without a top): those need the design.
    """
    side = _side(panel)
    if panel.startswith(_BOTTOM) and "torso" in partner:
        return "lower_interface"
    if side is None or "torso" not in panel or _side(partner) != side:
        return None
    if "collar" in partner or "hood" in partner:
        return f"{side}_collar"
    if panel == f"{side}_btorso" and partner == f"{side}_sleeve_b":
        return f"{side}_armhole"
    return None


def lapel_right_wrong(stitched: set[frozenset[str]], rotated: set[str]) -> set[frozenset[str]]:
    """The panel pairs whose stitches GarmentCode marks ``right_wrong``.

    ``stitched``: the unordered panel-name pairs that share a stitch; ``rotated``:
    the panels whose rotation is not the identity. Only a lapel collar's seams
    are marked (a turtleneck's two front collar halves are stitched to each
    other, a lapel's are not; a hood has no collar panels): each front collar to
    its front torso, and either each back collar to the back torso (a lapel that
    lies down: the back collar is rotated) or to its front collar (a standing
    lapel). Exact on all 43,684 stitches of the reference patterns.
    """
    if frozenset({"left_collar_front", "right_collar_front"}) in stitched:
        return set()
    out = set()
    for side in ("left", "right"):
        front, back = f"{side}_collar_front", f"{side}_collar_back"
        pair = frozenset({front, f"{side}_ftorso"})
        if pair not in stitched:
            continue
        out.add(pair)
        if back in rotated:
            out.add(frozenset({back, f"{side}_btorso"}))
        else:
            out.add(frozenset({back, front}))
    return out & stitched


def restore_seams(pattern: Pattern) -> Pattern:
    """``pattern`` with the edge labels and ``right_wrong`` flags that its panel
    names and stitches determine (:func:`seam_edge_label`,
    :func:`lapel_right_wrong`). Labels already present are kept; a flag is only
    ever added. For GarmentCode's garments (and ours, which use its names); a
    pattern with other names comes back unchanged."""
    partners: dict[tuple[str, int], str] = {}
    for s in pattern.stitches:
        partners[(s.a.panel, s.a.edge)] = s.b.panel
        partners[(s.b.panel, s.b.edge)] = s.a.panel
    panels = {}
    for name, panel in pattern.panels.items():
        edges = tuple(
            e
            if e.label is not None or (name, i) not in partners
            else replace(e, label=seam_edge_label(name, partners[(name, i)]))
            for i, e in enumerate(panel.edges)
        )
        panels[name] = panel if edges == panel.edges else replace(panel, edges=edges)
    stitched = {frozenset({s.a.panel, s.b.panel}) for s in pattern.stitches}
    rotated = {
        n for n, p in pattern.panels.items() if rotation_angle_between(p.rotation, (0, 0, 0)) > 1e-6
    }
    marked = lapel_right_wrong(stitched, rotated)
    stitches = tuple(
        s
        if s.right_wrong or frozenset({s.a.panel, s.b.panel}) not in marked
        else replace(s, right_wrong=True)
        for s in pattern.stitches
    )
    return pattern.replace(panels=panels, stitches=stitches)
