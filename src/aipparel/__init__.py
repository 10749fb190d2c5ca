"""aipparel: sewing patterns from text, images and edit instructions (AIpparel, CVPR 2025)."""

import os

# The garment builder runs many tiny scipy optimisations; a multi-threaded BLAS
# makes each of them several times slower on a busy machine. Set before numpy
# loads its BLAS; a user's own setting wins.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from aipparel.pattern import Pattern, SpecError, load_pattern, validate  # noqa: E402

__version__ = "0.1.0"
__all__ = ["Pattern", "SpecError", "generate", "load_pattern", "validate", "__version__"]


def __getattr__(name: str):
    # aipparel.generate loads torch and the model: only when asked for
    if name == "generate":
        from aipparel.model.pipeline import generate

        return generate
    raise AttributeError(f"module 'aipparel' has no attribute {name!r}")
