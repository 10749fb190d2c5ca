"""Sewing patterns: the GarmentCode specification, geometry, validation, rendering."""

from aipparel.pattern.errors import SpecError
from aipparel.pattern.spec import (
    Circle,
    Cubic,
    Edge,
    Panel,
    Pattern,
    Quadratic,
    Stitch,
    StitchSide,
    differences,
    from_spec,
    load_pattern,
    to_spec,
)
from aipparel.pattern.validate import Finding, is_valid, validate

__all__ = [
    "Circle",
    "Cubic",
    "Edge",
    "Finding",
    "Panel",
    "Pattern",
    "Quadratic",
    "SpecError",
    "Stitch",
    "StitchSide",
    "differences",
    "from_spec",
    "is_valid",
    "load_pattern",
    "to_spec",
    "validate",
]
