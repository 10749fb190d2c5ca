"""The one exception type of the pattern layer: a fault with a JSON path."""

from __future__ import annotations

import json
import re

_PLAIN_KEY = re.compile(r"^[A-Za-z0-9_\-]+$")


def panel_path(name: str) -> str:
    """``panels.NAME``, or ``panels["odd name"]`` when the name is not plain."""
    return f"panels.{name}" if _PLAIN_KEY.match(name) else f"panels[{json.dumps(name)}]"


class SpecError(ValueError):
    """A specification that cannot be read, with the JSON path of the fault.

    ``path`` is relative to ``pattern`` for everything inside it, e.g.
    ``panels.left_ftorso.edges[3].endpoints``; ``source`` names the file (or is
    ``None`` for an in-memory dict). ``str(err)`` is the one line a CLI prints.
    """

    def __init__(self, path: str, message: str, source: str | None = None):
        self.path = path
        self.message = message
        self.source = source
        super().__init__(str(self))

    def with_source(self, source: str) -> SpecError:
        return SpecError(self.path, self.message, source)

    def __str__(self) -> str:
        where = f"{self.path}: " if self.path else ""
        head = f"{self.source}: " if self.source else ""
        return " ".join(f"{head}{where}{self.message}".splitlines())  # always one line
