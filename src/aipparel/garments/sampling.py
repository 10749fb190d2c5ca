"""Random designs with the semantics of GarmentCode's ``DesignSampler.randomize()``.

For each parameter, in the space's order (pygarment 2.0.2,
``pygarment/garmentcode/params.py``):

- with ``default_prob`` p: draw u in [0, 1); if u < p keep the default ``v``;
  otherwise draw a value *other than the default*: discrete types pick uniformly
  among the options without the default, ``int`` redraws a uniform integer in
  [lo, hi] (both ends included) until it differs from the default, ``float``
  redraws a uniform float in [lo, hi] until it is at least 1e-4 away from it;
- without ``default_prob``: no coin is drawn, the value is drawn from the whole
  range, the default included.

``select_null`` adds ``null`` to its options when its range lacks it. So where
the default is ``null`` and ``default_prob`` is set (``meta.upper``), ``null``
comes out with probability p exactly, and each other option with (1 - p) / k.
A ``bool`` with ``default_prob`` p is its default with probability p and the
other value with 1 - p.

Randomness comes from a numpy ``Generator`` (or an int seed for one): every coin
and every draw takes one ``Generator.random()`` double (ints and options by
``floor(u * count)``). A ``random.Random`` instead makes the very calls
GarmentCode makes on the ``random`` module (``random()``, ``choice``,
``randint``, ``uniform``), so ``random.Random(s)`` gives the designs GarmentCode
gives after ``random.seed(s)``.
"""

from __future__ import annotations

import functools
import random as _pyrandom
from collections.abc import Callable, Iterator

import numpy as np

from aipparel.garments.design import DesignSpace, Parameter, Value

#: GarmentCode's ``close_enough`` tolerance: a float draw this near the default
#: counts as the default and is drawn again (only where ``default_prob`` is set)
DEFAULT_EXCLUSION = 1e-4

Source = int | np.random.Generator | _pyrandom.Random


class _Draws:
    """The four primitive draws, over one of the two generators."""

    def __init__(self, rng: Source):
        if isinstance(rng, _pyrandom.Random):
            self.unit: Callable[[], float] = rng.random
            self.integer: Callable[[int, int], int] = rng.randint
            self.uniform: Callable[[float, float], float] = rng.uniform
            self.choice: Callable[[tuple], Value] = rng.choice
            return
        if isinstance(rng, bool) or not isinstance(rng, int | np.random.Generator):
            raise TypeError(
                "sample needs an int seed, a numpy Generator or a random.Random, "
                f"got {type(rng).__name__}"
            )
        if isinstance(rng, np.random.Generator):
            unit = rng.random  # the caller's generator advances by what is used
        else:  # our own generator: read its doubles in blocks (the same doubles)
            unit = functools.partial(next, _doubles(np.random.default_rng(rng)))
        self.unit = unit
        self.integer = lambda lo, hi: min(lo + int(unit() * (hi - lo + 1)), hi)
        self.uniform = lambda lo, hi: lo + (hi - lo) * unit()
        self.choice = lambda options: options[min(int(unit() * len(options)), len(options) - 1)]


def _doubles(gen: np.random.Generator, block: int = 8192) -> Iterator[float]:
    """``gen.random()``, ``gen.random()``, ... read ``block`` at a time."""
    while True:
        yield from gen.random(block).tolist()


def draw(parameter: Parameter, draws: _Draws) -> Value:
    """One value of ``parameter``."""
    p = parameter
    prob = p.default_prob
    if prob is not None and draws.unit() < prob:
        return p.default
    avoid = prob is not None  # the non-default branch excludes the default
    if p.type == "float":
        lo, hi = p.range
        while True:
            value = draws.uniform(lo, hi)
            if not (avoid and abs(value - p.default) < DEFAULT_EXCLUSION):
                return value
    if p.type == "int":
        lo, hi = p.range
        while True:
            value = draws.integer(lo, hi)
            if not (avoid and value == p.default):
                return value
    return draws.choice(p.other_options if avoid else p.options)


def sample(space: DesignSpace, rng: Source) -> dict:
    """A random design of ``space`` in the values form ``{"meta": {"upper": ...}}``.

    ``rng``: an int seed, a numpy ``Generator`` (advanced in place) or a
    ``random.Random`` (GarmentCode's own stream). The same seed gives the same
    design. ``space.to_full(design)`` gives GarmentCode's form.
    """
    draws = _Draws(rng)
    return space.nest_ordered([draw(p, draws) for p in space.parameters])


def sample_many(space: DesignSpace, n: int, seed: Source) -> list[dict]:
    """``n`` designs from one generator: ``sample`` ``n`` times in a row."""
    if n < 0:
        raise ValueError(f"n must be >= 0, got {n}")
    draws = _Draws(seed)
    return [space.nest_ordered([draw(p, draws) for p in space.parameters]) for _ in range(n)]
