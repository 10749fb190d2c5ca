"""Many specifications at once: files, folders and JSON Lines (optionally gzipped).

:func:`read_records` turns paths into :class:`Record` values (an id, the raw
specification dict, the other fields of a JSON Lines row, and where it came
from). It raises :class:`SpecError` naming the file (and line) for input it
cannot read at all; whether a specification inside is a valid pattern is left
to :func:`aipparel.load_pattern`, so callers choose to fail or to count it.

- ``X.json``: one specification; id = the file stem without ``_specification``.
- a folder: every ``*.json`` below it (GarmentCodeData's
  ``<id>/<id>_specification.json`` layout included), sorted.
- ``X.jsonl`` / ``X.jsonl.gz``: one object per line, either a specification or
  a row holding it under ``specification`` (or ``pattern``) with an ``id``.
"""

from __future__ import annotations

import gzip
import json
import os
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from aipparel.pattern.errors import SpecError
from aipparel.pattern.spec import read_json


@dataclass
class Record:
    id: str
    spec: Any
    fields: dict = field(default_factory=dict)
    source: str = ""


def spec_id(path: Path) -> str:
    stem = path.name[: -len(".json")] if path.name.endswith(".json") else path.stem
    return stem[: -len("_specification")] if stem.endswith("_specification") else stem


def _is_jsonl(path: Path) -> bool:
    return path.name.endswith((".jsonl", ".jsonl.gz", ".ndjson"))


def _jsonl_records(path: Path) -> Iterator[Record]:
    opener = gzip.open if path.name.endswith(".gz") else open
    try:
        with opener(path, "rt", encoding="utf-8") as fh:
            for n, line in enumerate(fh, 1):
                if not line.strip():
                    continue
                where = f"{path}:{n}"
                try:
                    row = json.loads(line)
                except json.JSONDecodeError as err:
                    raise SpecError(
                        "", f"line {n}: invalid JSON at column {err.colno}: {err.msg}", str(path)
                    ) from None
                if not isinstance(row, dict):
                    raise SpecError("", f"line {n}: expected a JSON object", str(path))
                if (
                    "pattern" in row
                    and isinstance(row.get("pattern"), dict)
                    and "panels" in row["pattern"]
                ):
                    spec, rest = row, {}
                else:
                    key = (
                        "specification"
                        if "specification" in row
                        else "pattern"
                        if "pattern" in row
                        else None
                    )
                    if key is None:
                        raise SpecError(
                            "",
                            f"line {n}: no specification (expected a 'specification' key)",
                            str(path),
                        )
                    spec = row[key]
                    rest = {k: v for k, v in row.items() if k != key}
                rid = rest.get("id", row.get("id", f"{spec_id(path)}:{n}"))
                yield Record(str(rid), spec, rest, where)
    except FileNotFoundError:
        raise SpecError("", "file not found", str(path)) from None
    except (OSError, EOFError, UnicodeDecodeError) as err:
        raise SpecError("", f"cannot read: {err}", str(path)) from None


def read_records(paths: Iterable[str | os.PathLike]) -> Iterator[Record]:
    """Records from each path in turn (files, folders, JSON Lines)."""
    for raw in paths:
        path = Path(raw)
        if path.is_dir():
            files = sorted(p for p in path.rglob("*.json") if p.is_file())
            if not files:
                raise SpecError("", "folder holds no .json specification files", str(path))
            for f in files:
                yield Record(spec_id(f), read_json(f), {}, str(f))
        elif _is_jsonl(path):
            yield from _jsonl_records(path)
        else:
            yield Record(spec_id(path), read_json(path), {}, str(path))
