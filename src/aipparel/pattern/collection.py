"""Many specifications at once: files, folders and JSON Lines (optionally gzipped).

:func:`read_records` turns paths into :class:`Record` values (an id, the raw
specification dict, the other fields of a JSON Lines row, and where it came
from). It raises :class:`SpecError` naming the file (and line) for input it
cannot read at all; whether a specification inside is a valid pattern is left
to :func:`aipparel.load_pattern`, so callers choose to fail or to count it.

- ``X.json``: one specification; id = the file stem without ``_specification``.
- a folder: every ``*.json`` below it (GarmentCodeData's
  ``<id>/<id>_specification.json`` layout included), sorted.
- ``X.jsonl`` / ``X.jsonl.gz`` (gzip told by its magic bytes): one object per
  line, either a specification or a row holding it under ``specification`` (or
  ``pattern``; as an object or as JSON text; a bare ``{"panels": ...}`` body too)
  with an ``id`` and any other fields.
"""

from __future__ import annotations

import gzip
import json
import os
import zlib
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from aipparel.pattern.errors import SpecError
from aipparel.pattern.spec import read_json


@dataclass
class Record:
    id: str
    spec: Any  # the raw specification (None when ``error``)
    fields: dict = field(default_factory=dict)  # a JSON Lines row's other fields
    source: str = ""  # the file, or "file:line"
    line: int | None = None
    error: SpecError | None = None  # an unreadable file, with ``tolerant``


def spec_id(path: Path) -> str:
    name = path.name
    for suffix in (".jsonl.gz", ".json.gz", ".ndjson", ".jsonl", ".json", ".gz"):
        if name.endswith(suffix):
            name = name[: -len(suffix)]
            break
    stem = name
    return stem[: -len("_specification")] if stem.endswith("_specification") else stem


def _is_jsonl(path: Path) -> bool:
    return path.name.endswith((".jsonl", ".jsonl.gz", ".ndjson", ".gz"))


def text_lines(path: Path) -> Iterator[tuple[int, str]]:
    """(line number, text) of a plain or gzip-compressed (by its magic bytes) UTF-8
    file; read errors propagate (OSError, EOFError, UnicodeDecodeError, zlib.error)."""
    with open(path, "rb") as fh:
        gz = fh.read(2) == b"\x1f\x8b"
    with (gzip.open if gz else open)(path, "rt", encoding="utf-8") as fh:
        yield from enumerate(fh, 1)


def _lines(path: Path) -> Iterator[tuple[int, str]]:
    """:func:`text_lines`, with read errors as one-line SpecErrors."""
    try:
        yield from text_lines(path)
    except FileNotFoundError:
        raise SpecError("", "file not found", str(path)) from None
    except (OSError, EOFError, UnicodeDecodeError, zlib.error) as err:
        raise SpecError("", f"cannot read: {err}", str(path)) from None


_SPEC_KEYS = ("pattern", "parameters", "parameter_order", "properties")


def _row_spec(row: dict, src: str, where: str) -> tuple[Any, dict]:
    """(specification, other fields) of a JSON Lines row."""
    if "specification" in row:
        key = "specification"
        spec, rest = row[key], {k: v for k, v in row.items() if k != key}
    elif "pattern" in row:  # the row is itself a specification, with extra fields
        key = "pattern"
        spec = {k: row[k] for k in _SPEC_KEYS if k in row}
        rest = {k: v for k, v in row.items() if k not in _SPEC_KEYS}
    else:
        raise SpecError(where, "no 'specification' or 'pattern' field", src)
    inner = spec.get("pattern") if key == "pattern" else spec
    if isinstance(inner, str):  # a specification stored as JSON text
        try:
            inner = json.loads(inner)
        except json.JSONDecodeError as err:
            raise SpecError(f"{where}.{key}", f"invalid JSON text: {err.msg}", src) from None
        spec = inner if key == "specification" or "pattern" in inner else {**spec, "pattern": inner}
    elif (
        key == "specification"
        and isinstance(spec, dict)
        and "pattern" not in spec
        and "panels" in spec
    ):
        spec = {"pattern": spec}  # a pattern body without the specification around it
    return spec, rest


def read_jsonl_records(path: str | os.PathLike) -> Iterator[Record]:
    """Records of one JSON Lines file (plain or gzip), whatever its name."""
    path = Path(path)
    src = str(path)
    for n, line in _lines(path):
        if not line.strip():
            continue
        where = f"line {n}"
        try:
            row = json.loads(line)
        except json.JSONDecodeError as err:
            raise SpecError(where, f"invalid JSON at column {err.colno}: {err.msg}", src) from None
        except RecursionError:
            raise SpecError(where, "invalid JSON: nested too deeply", src) from None
        if not isinstance(row, dict):
            raise SpecError(where, "expected a JSON object", src)
        spec, rest = _row_spec(row, src, where)
        rid = rest.get("id", f"{spec_id(path)}:{n}")
        yield Record(str(rid), spec, rest, f"{src}:{n}", n)


def _file_record(path: Path, tolerant: bool) -> Record:
    try:
        return Record(spec_id(path), read_json(path), {}, str(path))
    except SpecError as err:
        if not tolerant:
            raise
        return Record(spec_id(path), None, {}, str(path), error=err)


def read_records(paths: Iterable[str | os.PathLike], tolerant: bool = False) -> Iterator[Record]:
    """Records from each path in turn (files, folders, JSON Lines). With
    ``tolerant``, a specification file that cannot be parsed becomes a record
    carrying its ``error`` instead of stopping the reading."""
    for raw in paths:
        path = Path(raw)
        if path.is_dir():
            for f in sorted(p for p in path.rglob("*.json") if p.is_file()):
                yield _file_record(f, tolerant)
        elif _is_jsonl(path):
            yield from read_jsonl_records(path)
        else:
            yield _file_record(path, tolerant)
