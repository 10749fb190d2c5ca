"""Garments: GarmentCode's design parameter space, random designs, bodies and the builder."""

from aipparel.garments.body import MEAN_ALL, BodyError, default_body, load_body, make_body
from aipparel.garments.builder import GarmentError, build, read_parameters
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
    "MEAN_ALL",
    "BodyError",
    "GarmentError",
    "build",
    "default_body",
    "load_body",
    "make_body",
    "read_parameters",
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
