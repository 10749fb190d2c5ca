"""The garment builder: a design (+ body) -> a GarmentCode-style sewing pattern.

``build(design, body=None)`` reads a design in any of the forms
:class:`aipparel.garments.DesignSpace` accepts (missing parameters take their
defaults), measures it on ``body`` (GarmentCode's ``mean_all`` by default; see
:mod:`aipparel.garments.body`) and returns a :class:`aipparel.pattern.Pattern`
with GarmentCode's panel names, edge order, edge labels and stitches.

Each garment family lives in its own module and returns a
:class:`~aipparel.garments.builder.draft.Part`; :data:`UPPERS` and
:data:`BOTTOMS` name the function for each ``meta.upper`` / ``meta.bottom``
option (imported when first used).

Assembly, as GarmentCode's ``MetaGarment`` does it: the upper garment (if any)
is built and its panels labelled ``body``; the bottom is built with rise 1
under a fitted top; the waistband (if any) is built for the bottom's rise (1
without a bottom), placed 5 cm below the upper garment's ``bottom`` interface
and connected to it (:func:`draft.connect`, which splits edges where the two
sides are cut differently); the bottom is placed 5 cm below the piece above it
and connected the same way. The top edges of the topmost lower piece (band, or
bottom without band) get the label ``lower_interface``; bottom panels are
labelled ``leg``. ``panel_order`` is GarmentCode's (:func:`aipparel.pattern.placement.garmentcode_panel_order`).

Anything else raises :class:`GarmentError` with a one-line named reason:
``not implemented: ...`` for what is not built yet, ``rejected: ...`` for
designs GarmentCode refuses (its element checks, total length, self-intersecting
panels and geometry it cannot build), ``invalid design: ...`` for designs
outside the design space, ``invalid body: ...``.
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Mapping
from typing import Any

from aipparel.garments.body import BodyError, load_body, make_body
from aipparel.garments.builder.draft import (
    Part,
    as_interface,
    connect,
    place_by_interface,
    resolve,
)
from aipparel.garments.builder.errors import GarmentError
from aipparel.garments.builder.waistband import build_band
from aipparel.garments.design import DesignError, DesignSpace
from aipparel.pattern.placement import garmentcode_panel_order
from aipparel.pattern.spec import Pattern
from aipparel.pattern.validate import validate

#: ``meta.upper`` option -> (module, function); called as f(body, design, fitted=...),
#: it returns the top's first stage, whose ``finish(max_length)`` gives the Part
UPPERS = {
    "Shirt": ("shirt", "start_shirt"),
    "FittedShirt": ("shirt", "start_shirt"),
}
#: ``meta.bottom`` option -> (module, function); called as f(body, design, rise=...)
BOTTOMS = {
    "SkirtCircle": ("circle_skirt", "build_skirt_circle"),
    "AsymmSkirtCircle": ("circle_skirt", "build_asymm_skirt_circle"),
    "PencilSkirt": ("pencil_skirt", "build_pencil_skirt"),
    "Skirt2": ("skirt_paneled", "build_skirt2"),
    "SkirtManyPanels": ("skirt_paneled", "build_skirt_many_panels"),
    "GodetSkirt": ("godet", "build_godet_skirt"),
    "SkirtLevels": ("skirt_levels", "build_skirt_levels"),
    "Pants": ("pants", "build_pants"),
}
BANDS = ("StraightWB", "FittedWB")
FLARE_SKIRTS = ("SkirtCircle", "AsymmSkirtCircle", "SkirtManyPanels")


#: the family functions already looked up, by (module, function)
_FUNCTIONS: dict[tuple[str, str], Any] = {}


def _function(table: dict, option: str, path: str):
    where = table[option]
    f = _FUNCTIONS.get(where)
    if f is None:
        try:
            f = getattr(importlib.import_module(f"{__name__}.{where[0]}"), where[1])
        except (ImportError, AttributeError):
            raise GarmentError(f"not implemented: {path}={option}") from None
        _FUNCTIONS[where] = f
    return f


def implemented(option: str) -> bool:
    """Whether the builder has the module for a ``meta.upper``/``meta.bottom`` option."""
    table = UPPERS if option in UPPERS else BOTTOMS
    try:
        _function(table, option, "meta")
    except GarmentError:
        return False
    return True


def _values(design: Any) -> dict:
    try:
        return DesignSpace.default().to_values(design)
    except DesignError as err:
        raise GarmentError(f"invalid design: {err}") from None


def check_design(d: Mapping) -> None:
    """Raise GarmentError if GarmentCode's sampler would refuse the design's
    combination of parts (its ``assert_param_combinations``). Garments with an
    upper part hang from the shoulders and pass; without one:

    - no bottom: an empty pattern (or a lone waistband);
    - a gathered ``Skirt2`` waist (the bottom, or the base of a godet or tiered
      skirt) with ``skirt.ruffle > 1`` needs a waistband with no ease;
    - a flared skirt (``SkirtCircle``, ``AsymmSkirtCircle``, ``SkirtManyPanels``,
      or a tiered skirt on one of them) that is long (its length parameter
      above 0.5) or full (``flare-skirt.suns > 0.75``) needs a waistband with no
      ease and a width above 0.25, or it would slide off.
    """
    meta = d["meta"]
    upper, wb, bottom = meta["upper"], meta["wb"], meta["bottom"]
    if upper is not None:
        return
    if bottom is None:
        raise GarmentError("rejected: no upper garment and no bottom (empty pattern or belt only)")
    band = d["waistband"]
    base = {"GodetSkirt": d["godet-skirt"]["base"], "SkirtLevels": d["levels-skirt"]["base"]}
    if "Skirt2" in (bottom, base.get(bottom)) and d["skirt"]["ruffle"] > 1:
        if wb is None or band["waist"] > 1.0:
            raise GarmentError("rejected: a gathered Skirt2 waist needs a waistband without ease")
    levels = bottom == "SkirtLevels"
    if bottom in FLARE_SKIRTS or (levels and d["levels-skirt"]["base"] in FLARE_SKIRTS):
        loose = wb is None or band["waist"] > 1.0 or band["width"] <= 0.25
        length = d["levels-skirt" if levels else "flare-skirt"]["length"]
        if loose and (length > 0.5 or d["flare-skirt"]["suns"] > 0.75):
            raise GarmentError(
                "rejected: a heavy flared skirt without a fitted waistband would slide off"
            )


def _band_part(kind: str, body: dict, d: dict, rise: float) -> Part:
    band = build_band(kind, body, d, rise)
    return Part(
        band.drafts,
        {"top": as_interface(band.top), "bottom": as_interface(band.bottom)},
        list(band.stitches),
        band.length(),
    )


def assemble(
    body: dict, d: Mapping, length_limit: float | None = None
) -> tuple[list[Part], list, float]:
    """Build and join the parts of a checked design: (parts, seams between them,
    total length).

    The top's torso is cut first and checked for folds; then the bottom and
    the waistband are built (nothing in them depends on the top), so that with
    ``length_limit`` a top that makes the garment clearly longer than that is
    refused before its sleeves and collar are made, and a folded torso after
    that length check (GarmentCode's order: length, then panels)."""
    meta = d["meta"]
    upper, wb, bottom = meta["upper"], meta["wb"], meta["bottom"]
    start = lower = band = None
    if upper is not None:
        start = _function(UPPERS, upper, "meta.upper")(body, d, fitted=upper == "FittedShirt")
    if bottom is not None:
        rise = 1.0 if upper is not None and "Fitted" in upper else None
        lower = _function(BOTTOMS, bottom, "meta.bottom")(body, d, rise=rise)
    if wb is not None:
        band = _band_part(wb, body, d, lower.rise if lower is not None else 1.0)
    parts: list[Part] = []
    seams: list = []
    if start is not None:
        limit = None
        if length_limit is not None:
            limit = length_limit - sum(p.length for p in (band, lower) if p is not None)
        top = start.finish(max_length=limit)
        top.set_label("body")
        parts.append(top)
    if band is not None:
        if parts:
            place_by_interface(
                band.drafts, band.interfaces["top"], parts[-1].interfaces["bottom"], 5.0
            )
            seams += connect(parts[-1].interfaces["bottom"], band.interfaces["top"])
        band.interfaces["top"].label("lower_interface")
        band.set_label("body")
        parts.append(band)
    if lower is not None:
        if parts:
            above = parts[-1].interfaces["bottom"]
            place_by_interface(lower.drafts, lower.interfaces["top"], above, 5.0)
            seams += connect(above, lower.interfaces["top"])
        if wb is None:
            lower.interfaces["top"].label("lower_interface")
        lower.set_label("leg")
        parts.append(lower)
    return parts, seams, sum(p.length for p in parts)


def clear_memos() -> None:
    """Forget the remembered fits and edge measures (results never depend on
    them; benchmarks clear them between runs)."""
    from aipparel.garments.builder import draft, operators

    operators._FITS.clear()
    draft._MEASURES.clear()


def build(design: Any, body: Mapping | str | os.PathLike | None = None) -> Pattern:
    """The sewing pattern of ``design`` on ``body``: a mapping of measurements, a
    body YAML file in GarmentCode's schema, or None for ``mean_all``."""
    return build_values(_values(design), body)


#: the bottoms' length parameters, shortened by :func:`build_accepted` where a
#: garment reaches below the floor
_LENGTHS = {
    "Pants": ("pants", "length"),
    "Skirt2": ("skirt", "length"),
    "SkirtCircle": ("flare-skirt", "length"),
    "AsymmSkirtCircle": ("flare-skirt", "length"),
    "SkirtManyPanels": ("flare-skirt", "length"),
    "PencilSkirt": ("pencil-skirt", "length"),
    "SkirtLevels": ("levels-skirt", "length"),
}


def _accepted(d: dict, message: str) -> bool:
    """Change ``d`` (values form) as little as GarmentCode's sampler rule that
    ``message`` names needs; False where no change of measures can satisfy it."""
    meta, band = d["meta"], d["waistband"]
    if "needs a waistband without ease" in message:
        if meta["wb"] is not None and band["waist"] > 1.0:
            band["waist"] = 1.0
        else:
            d["skirt"]["ruffle"] = 1.0
        return True
    if "without a fitted waistband would slide off" in message:
        if meta["wb"] is not None:
            band["waist"] = 1.0
            band["width"] = max(band["width"], 0.3)
        else:
            group = "levels-skirt" if meta["bottom"] == "SkirtLevels" else "flare-skirt"
            d[group]["length"] = min(d[group]["length"], 0.5)
            d["flare-skirt"]["suns"] = min(d["flare-skirt"]["suns"], 0.75)
        return True
    bottom = meta["bottom"]
    if bottom == "GodetSkirt":  # the base's length
        bottom = d["godet-skirt"]["base"]
    if "reaches below the floor" in message and bottom in _LENGTHS:
        group, key = _LENGTHS[bottom]
        d[group][key] *= 0.85
        return True
    return False


def build_accepted(
    design: Any, body: Mapping | str | os.PathLike | None = None, tries: int = 4
) -> tuple[dict, Pattern]:
    """(design, pattern): ``design`` built, or where GarmentCode's sampler refuses
    it for a rule about measures, the nearest design it accepts: a waistband
    without ease under a gathered or a heavy flared skirt (a wider one under the
    latter), a flared skirt without a waistband no longer than half and no
    fuller than 0.75 suns, a bottom shortened by 15% at a time (at most
    ``tries`` changes) where the garment reaches below the floor. The parts and
    options stay as they are. Raises the last GarmentError where that fails."""
    from aipparel.garments.design import copy_values

    d = copy_values(_values(design))
    for k in range(tries + 1):
        try:
            return d, build_values(d, body)
        except GarmentError as err:
            if k == tries or not _accepted(d, str(err)):
                raise
    raise AssertionError("unreachable")


def read_parameters(design: Any, body: Mapping | str | os.PathLike | None = None) -> set[str]:
    """The dotted paths of the design parameters the builder reads to draw the
    pattern of ``design`` (its panels, seams and darts; not the sampler's
    refusals): the others (a sleeve's for a sleeveless top, the pants' for a
    skirt) leave the pattern as it is. Raises GarmentError where it cannot be built."""
    from aipparel.garments.design import ReadRecorder

    d = ReadRecorder(_values(design))
    try:
        b = load_body(body) if isinstance(body, (str, os.PathLike)) else make_body(body)
    except BodyError as err:
        raise GarmentError(f"invalid body: {err}") from None
    try:
        assemble(b, d)
    except (ValueError, ZeroDivisionError, FloatingPointError) as err:
        raise GarmentError(f"rejected: geometry cannot be built ({err})") from None
    return set(d.read)


def build_values(d: Mapping, body: Mapping | str | os.PathLike | None = None) -> Pattern:
    """:func:`build` for a design already in the complete values form that
    :meth:`DesignSpace.to_values` returns (what the sampler draws), which is
    not checked again; ``d`` is not changed."""
    check_design(d)
    try:
        b = load_body(body) if isinstance(body, (str, os.PathLike)) else make_body(body)
    except BodyError as err:
        raise GarmentError(f"invalid body: {err}") from None
    # GarmentCode's total-length check: no longer than from the neck to the floor
    floor = b["height"] - b["head_l"]
    try:
        parts, seams, length = assemble(b, d, length_limit=floor + 1)
    except GarmentError:
        raise
    except (ValueError, ZeroDivisionError, FloatingPointError) as err:
        raise GarmentError(f"rejected: geometry cannot be built ({err})") from None
    if length > floor + 1:
        raise GarmentError(
            f"rejected: total length {length:.1f} cm reaches below the floor ({floor:.1f} cm)"
        )
    drafts = [dr for p in parts for dr in p.drafts]
    panels = {dr.name: dr.to_panel() for dr in drafts}
    if len(panels) != len(drafts):
        raise GarmentError("rejected: two panels with the same name")
    stitches = [st for p in parts for st in p.stitches] + seams
    resolved = tuple(resolve(st) for st in stitches)
    pattern = Pattern(panels, resolved, tuple(garmentcode_panel_order(panels)))
    # GarmentCode's sampler drops designs with a self-intersecting panel (two
    # edges that cross by its own test: validate's self_intersection)
    for finding in validate(pattern, warnings=False, locate=False):
        if finding.severity == "error":
            kind = "self-intersecting" if finding.code == "self_intersection" else "invalid"
            raise GarmentError(f"rejected: {kind} panel {finding.panel} ({finding.code})")
    return pattern


__all__ = [
    "BANDS",
    "BOTTOMS",
    "UPPERS",
    "GarmentError",
    "assemble",
    "build",
    "build_accepted",
    "build_values",
    "check_design",
    "clear_memos",
    "implemented",
    "read_parameters",
]
