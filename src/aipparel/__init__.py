"""aipparel: sewing patterns from text, images and edit instructions (AIpparel, CVPR 2025)."""

from aipparel.pattern import Pattern, SpecError, load_pattern, validate

__version__ = "0.1.0"
__all__ = ["Pattern", "SpecError", "load_pattern", "validate", "__version__"]
