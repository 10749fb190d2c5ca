"""The builder's one error type."""

from __future__ import annotations


class GarmentError(ValueError):
    """A design the builder cannot turn into a pattern; ``reason`` is one line.

    Reasons start with ``not implemented:`` (outside what is built yet),
    ``rejected:`` (GarmentCode would refuse it), ``invalid design:`` or
    ``invalid body:``.
    """

    def __init__(self, reason: str):
        self.reason = " ".join(str(reason).split())
        super().__init__(self.reason)
