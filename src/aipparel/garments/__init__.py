"""Garments: GarmentCode's design parameter space and random designs from it."""

from aipparel.garments.design import (
    PARAM_TYPES,
    DesignError,
    DesignSpace,
    Parameter,
    ParamType,
    Value,
)
from aipparel.garments.sampling import DEFAULT_EXCLUSION, draw, sample, sample_many

__all__ = [
    "DEFAULT_EXCLUSION",
    "PARAM_TYPES",
    "DesignError",
    "DesignSpace",
    "ParamType",
    "Parameter",
    "Value",
    "draw",
    "sample",
    "sample_many",
]
