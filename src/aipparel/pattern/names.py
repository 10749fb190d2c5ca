"""Panel names of GarmentCode and what follows from them.

GarmentCode labels every panel by the body part it dresses: ``arm`` (sleeves and
their cuffs), ``body`` (torso, collar, hood, waistband) or ``leg`` (skirts, pants,
godet inserts, pant cuffs). On all 15,391 panels of the 1,500 reference patterns
the label is a function of the name, so it can be restored from the name alone.
"""

from __future__ import annotations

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
