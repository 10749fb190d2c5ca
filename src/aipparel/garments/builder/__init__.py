"""The garment builder: a design (+ body) -> a GarmentCode-style sewing pattern.

``build(design, body=None)`` reads a design in any of the forms
:class:`aipparel.garments.DesignSpace` accepts (missing parameters take their
defaults), measures it on ``body`` (GarmentCode's ``mean_all`` by default; see
:mod:`aipparel.garments.body`) and returns a :class:`aipparel.pattern.Pattern`
with GarmentCode's panel names, edge order, edge labels and stitches.

Implemented so far (``meta.upper`` null only):

=====================  ===================================================
``meta.bottom``        ``SkirtCircle``, ``AsymmSkirtCircle``, ``PencilSkirt``
``meta.wb``            ``StraightWB``, ``FittedWB``, null
=====================  ===================================================

Assembly, as GarmentCode's ``MetaGarment`` does it without an upper garment: the
waistband (if any) is built for the skirt's rise and stays where it is built;
the skirt is then placed 5 cm below it (:func:`draft.place_by_interface`) and
its top stitched to the band's bottom, front to front and back to back; where
the skirt's waist is in several pieces (between darts) the band's edge is split
to match (:func:`draft.join_waist`). The
topmost piece's top edges get the label ``lower_interface``. Panels are
labelled ``body`` (waistband) and ``leg`` (skirt), and ``panel_order`` is
GarmentCode's (:func:`draft.panel_order`).

Anything else raises :class:`GarmentError` with a one-line named reason:
``not implemented: meta.upper=Shirt``, ``rejected: ...`` for designs GarmentCode
refuses (its ``assert_param_combinations``, total-length and
self-intersection checks, and geometry it cannot build), ``invalid design: ...`` for designs outside the
design space.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

from aipparel.garments.body import BodyError, load_body, make_body
from aipparel.garments.builder.circle_skirt import build_circle_skirt
from aipparel.garments.builder.draft import join_waist, panel_order, place_by_interface, resolve
from aipparel.garments.builder.errors import GarmentError
from aipparel.garments.builder.pencil_skirt import build_pencil_skirt
from aipparel.garments.builder.waistband import build_band
from aipparel.garments.design import DesignError, DesignSpace
from aipparel.pattern.spec import Pattern
from aipparel.pattern.validate import validate

BOTTOMS = ("SkirtCircle", "AsymmSkirtCircle", "PencilSkirt")
BANDS = ("StraightWB", "FittedWB")
FLARE_SKIRTS = ("SkirtCircle", "AsymmSkirtCircle", "SkirtManyPanels")


def _values(design: Any) -> dict:
    try:
        return DesignSpace.default().to_values(design)
    except DesignError as err:
        raise GarmentError(f"invalid design: {err}") from None


def check_design(d: Mapping) -> None:
    """Raise GarmentError unless the design is in scope and GarmentCode accepts it."""
    meta = d["meta"]
    upper, wb, bottom = meta["upper"], meta["wb"], meta["bottom"]
    if upper is not None:
        raise GarmentError(f"not implemented: meta.upper={upper}")
    if bottom is None:
        # GarmentCode: "Empty pattern or singular belt"
        raise GarmentError("rejected: no upper garment and no bottom (empty pattern or belt only)")
    if bottom not in BOTTOMS:
        raise GarmentError(f"not implemented: meta.bottom={bottom}")
    if wb is not None and wb not in BANDS:
        raise GarmentError(f"not implemented: meta.wb={wb}")
    if bottom in FLARE_SKIRTS:
        band = d["waistband"]
        loose = wb is None or band["waist"] > 1.0 or band["width"] <= 0.25
        heavy = d["flare-skirt"]["length"] > 0.5 or d["flare-skirt"]["suns"] > 0.75
        if loose and heavy:
            raise GarmentError(
                "rejected: a heavy flared skirt without a fitted waistband would slide off"
            )


def build(design: Any, body: Mapping | str | os.PathLike | None = None) -> Pattern:
    """The sewing pattern of ``design`` on ``body``: a mapping of measurements, a
    body YAML file in GarmentCode's schema, or None for ``mean_all``."""
    d = _values(design)
    check_design(d)
    try:
        b = load_body(body) if isinstance(body, (str, os.PathLike)) else make_body(body)
    except BodyError as err:
        raise GarmentError(f"invalid body: {err}") from None
    meta = d["meta"]
    try:
        if meta["bottom"] == "PencilSkirt":
            skirt = build_pencil_skirt(b, d)
        else:
            skirt = build_circle_skirt(meta["bottom"], b, d)
        for draft in skirt.drafts:
            draft.label = "leg"
        drafts, stitches = list(skirt.drafts), list(skirt.stitches)
        length, top = skirt.length, skirt.top
        if meta["wb"] is not None:
            band = build_band(meta["wb"], b, d, skirt.rise)
            for draft in band.drafts:
                draft.label = "body"
            place_by_interface(skirt.drafts, skirt.top, band.bottom, gap=5.0)
            drafts = band.drafts + drafts
            stitches = band.stitches + stitches + join_waist(band.bottom, skirt.top)
            length, top = length + band.length(), band.top
    except GarmentError:
        raise
    except (ValueError, ZeroDivisionError) as err:
        raise GarmentError(f"rejected: geometry cannot be built ({err})") from None
    for _, seg in top:
        seg.label = "lower_interface"
    # GarmentCode's total-length check: no longer than from the neck to the floor
    floor = b["height"] - b["head_l"]
    if length > floor + 1:
        raise GarmentError(
            f"rejected: total length {length:.1f} cm reaches below the floor ({floor:.1f} cm)"
        )
    panels = {draft.name: draft.to_panel() for draft in drafts}
    resolved = tuple(resolve(s) for s in stitches)
    pattern = Pattern(panels, resolved, tuple(panel_order(panels)))
    # GarmentCode's sampler drops designs with a self-intersecting panel
    for finding in validate(pattern, warnings=False):
        if finding.severity == "error":
            kind = "self-intersecting" if finding.code == "self_intersection" else "invalid"
            raise GarmentError(f"rejected: {kind} panel {finding.panel} ({finding.code})")
    return pattern


__all__ = ["BANDS", "BOTTOMS", "GarmentError", "build", "check_design"]
