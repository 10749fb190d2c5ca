"""aipparel: sewing patterns from text, images and edit instructions (AIpparel, CVPR 2025)."""

import os

# The garment builder runs many tiny scipy optimisations; a multi-threaded BLAS
# makes each of them several times slower on a busy machine. Set before numpy
# loads its BLAS; a user's own setting wins.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from aipparel.pattern import Pattern, SpecError, load_pattern, validate  # noqa: E402

__version__ = "0.1.0"
__all__ = ["Pattern", "SpecError", "load_pattern", "validate", "__version__"]
