"""The one exception type of the pattern layer: a fault with a JSON path."""

from __future__ import annotations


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
        return f"{head}{where}{self.message}"
