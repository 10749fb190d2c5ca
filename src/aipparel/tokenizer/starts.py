"""Where GarmentCode starts a panel's edge loop, so that a tokenizer can write
every loop from one canonical corner and put GarmentCode's start back.

GarmentCode begins the loop of one and the same panel at different corners,
by design: a straight waistband (``StraightWB``) starts at a bottom corner
going up, a fitted one (``FittedWB``) going along; skirt fronts and backs and
collars split the same way by the skirt or collar type. On the 1,500 reference
patterns the first edge of ``wb_back`` points up in 392 and along in 375. The
tokens carry every vertex relative to vertex 0, so for such a panel a picture
has two answers that differ in *every* value, and a decoder trained by
regression writes their average: a twisted outline. In the shipped model's
image outputs the four panel classes with two starts (waistbands, skirt fronts
and backs) had 11 to 13 cm Panel L2 against 4 to 5 cm for the torso, and 59
of its 96 self-crossing panels.

The two waistbands also run opposite ways round (the straight one clockwise).
With a :class:`LoopStarts` the tokenizer writes such a panel's loop
counter-clockwise from its *lowest* vertex (smallest ``x + y``,
:func:`~aipparel.pattern.loops.lowest_vertex`): one answer per shape. It does so
only for the panel names whose first edges this makes more alike (the table
decides per name when it is fitted); a sleeve, which GarmentCode always starts
alike but whose two lowest corners nearly tie, keeps GarmentCode's loop. On
decoding the loop is turned back to GarmentCode's start and direction: the
table gives, for a panel name and the canonical loop's edge kinds (so its edge
count too), the start and direction most training panels had. A key never seen
falls back to the name and edge count, then to the canonical loop as it is.
"""

from __future__ import annotations

import json
import math
import os
from collections import Counter, defaultdict
from collections.abc import Iterable
from pathlib import Path

from aipparel.pattern.geometry import panel_signed_area
from aipparel.pattern.loops import lowest_vertex, reloop, reloop_pattern
from aipparel.pattern.spec import Panel, Pattern

#: one letter per edge kind in a table key
_KIND = {"line": "L", "quadratic": "Q", "cubic": "C", "circle": "A"}

FILE_NAME = "loop_starts.json"
FORMAT = "aipparel-loop-starts/2"

#: a name is written canonically when that lowers the share of its first edges
#: pointing more than 45 degrees off their mean direction by at least this much
MARGIN = 0.05


def _kinds(panel: Panel) -> str:
    return "".join(_KIND[e.kind] for e in panel.edges)


def canonical_loop(panel: Panel) -> tuple[Panel, tuple[bool, int]] | None:
    """(the loop counter-clockwise from its lowest vertex, (reversed, the
    lowest vertex's index in the loop run that way)); None for a panel that is
    not one normalised loop."""
    if lowest_vertex(panel) is None:
        return None
    rev = panel_signed_area(panel) < 0
    turned, _ = reloop(panel, 0, rev)
    low = lowest_vertex(turned)
    out, _ = reloop(turned, low)
    return out, (rev, low)


def _first_angle(panel: Panel) -> float:
    e = panel.edges[0]
    (x0, y0), (x1, y1) = panel.vertices[e.start], panel.vertices[e.end]
    return math.atan2(float(y1) - float(y0), float(x1) - float(x0))


def _spread(angles: list[float]) -> float:
    """The share of directions more than 45 degrees off their mean."""
    cx = sum(math.cos(a) for a in angles) / len(angles)
    cy = sum(math.sin(a) for a in angles) / len(angles)
    norm = math.hypot(cx, cy) or 1.0
    cos45 = math.cos(math.pi / 4)
    return sum((math.cos(a) * cx + math.sin(a) * cy) / norm < cos45 for a in angles) / len(angles)


class LoopStarts:
    """GarmentCode's loop starts and directions, learnt from patterns (:meth:`fit`).

    ``names``: the panel names written canonically. ``exact`` maps
    ``"name|kinds"`` (the canonical loop's edge kinds) to ``[reversed, start]``:
    whether GarmentCode runs that loop clockwise, and where in the loop run
    counter-clockwise its lowest vertex is; ``by_count`` maps ``"name|edges"``
    likewise, for kinds never seen.
    """

    def __init__(
        self,
        names: Iterable[str] = (),
        exact: dict[str, list[int]] | None = None,
        by_count: dict[str, list[int]] | None = None,
        panels: int = 0,
    ):
        self.names = frozenset(names)
        self.exact = dict(exact or {})
        self.by_count = dict(by_count or {})
        self.panels = panels

    @classmethod
    def fit(cls, patterns: Iterable[Pattern], names: Iterable[str] | None = None) -> LoopStarts:
        """The table of ``patterns`` (the training split's garments). ``names``:
        the panel names to write canonically (default: those whose first edges
        this makes more alike, by :data:`MARGIN`)."""
        exact: dict[str, Counter] = defaultdict(Counter)
        by_count: dict[str, Counter] = defaultdict(Counter)
        kept: dict[str, list[float]] = defaultdict(list)
        canon: dict[str, list[float]] = defaultdict(list)
        panels = 0
        for pattern in patterns:
            for name, panel in pattern.panels.items():
                found = canonical_loop(panel)
                if found is None:
                    continue
                loop, how = found
                panels += 1
                exact[f"{name}|{_kinds(loop)}"][how] += 1
                by_count[f"{name}|{len(loop.edges)}"][how] += 1
                kept[name].append(_first_angle(panel))
                canon[name].append(_first_angle(loop))
        if names is None:
            names = {n for n in kept if _spread(canon[n]) + MARGIN <= _spread(kept[n])}
        names = set(names)

        def mode(c: Counter) -> list[int]:  # the most common, the first of equals
            rev, low = min(c, key=lambda k: (-c[k], k))
            return [int(rev), int(low)]

        def mine(key: str) -> bool:
            return key.rsplit("|", 1)[0] in names

        return cls(
            names,
            {k: mode(c) for k, c in exact.items() if mine(k)},
            {k: mode(c) for k, c in by_count.items() if mine(k)},
            panels,
        )

    # ------------------------------------------------------------------ use
    def how(self, name: str, canonical: Panel) -> tuple[bool, int]:
        """(reversed, start): how GarmentCode's loop of this canonical panel
        differs from it (``(False, 0)``: not at all)."""
        got = self.exact.get(f"{name}|{_kinds(canonical)}")
        if got is None:
            got = self.by_count.get(f"{name}|{len(canonical.edges)}", (0, 0))
        return bool(got[0]), int(got[1])

    def canonical(self, pattern: Pattern) -> Pattern:
        """The canonical names' loops counter-clockwise from their lowest vertex,
        stitches renumbered."""
        loops = {}
        for name in self.names & set(pattern.panels):
            found = canonical_loop(pattern.panels[name])
            if found is not None:
                rev, low = found[1]
                loops[name] = (low, rev)  # reverse first, then start at the lowest
        return reloop_pattern(pattern, loops)

    def restore(self, pattern: Pattern) -> Pattern:
        """Canonical loops turned back to GarmentCode's start and direction."""
        back, flip = {}, {}
        for name in self.names & set(pattern.panels):
            panel = pattern.panels[name]
            if panel.edges:
                rev, low = self.how(name, panel)
                back[name] = (-low, False)
                if rev:
                    flip[name] = (0, True)
        return reloop_pattern(reloop_pattern(pattern, back), flip)

    # ------------------------------------------------------------------ files
    def to_dict(self) -> dict:
        return {
            "format": FORMAT,
            "panels": self.panels,
            "names": sorted(self.names),
            "exact": self.exact,
            "by_count": self.by_count,
        }

    @classmethod
    def from_dict(cls, data: dict) -> LoopStarts:
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise ValueError(f"format: not an {FORMAT} table")
        names = data.get("names")
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            raise ValueError("names: must be a list of panel names")
        for field in ("exact", "by_count"):
            table = data.get(field)
            if not isinstance(table, dict) or not all(
                isinstance(v, list)
                and len(v) == 2
                and all(isinstance(x, int) and x >= 0 for x in v)
                for v in table.values()
            ):
                raise ValueError(f"{field}: must map keys to [reversed, start] pairs")
        return cls(names, data["exact"], data["by_count"], int(data.get("panels", 0)))

    def save(self, folder: str | os.PathLike) -> Path:
        path = Path(folder) / FILE_NAME
        tmp = path.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(self.to_dict(), sort_keys=True) + "\n", encoding="utf-8")
        tmp.replace(path)
        return path

    @classmethod
    def load(cls, folder: str | os.PathLike) -> LoopStarts | None:
        """The table saved in ``folder``, None when there is none; ValueError
        naming the file when it is unreadable."""
        path = Path(folder) / FILE_NAME
        if not path.exists():
            return None
        try:
            return cls.from_dict(json.loads(path.read_text(encoding="utf-8")))
        except (json.JSONDecodeError, UnicodeDecodeError) as err:
            raise ValueError(f"{path}: not JSON ({err})") from None
        except ValueError as err:
            raise ValueError(f"{path}: {err}") from None
