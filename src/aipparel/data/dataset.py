"""The GCD-MM-style dataset: one row per garment, written as Parquet shards.

A row (:class:`GarmentSample`) holds a garment's design parameters, its sewing
pattern, the text of :mod:`aipparel.data.captions` (title, keywords,
description, occasion), one edit pair of :mod:`aipparel.data.edits` (the rule,
the forward and reverse instructions, the edited design and pattern), front
and back pictures (:mod:`aipparel.data.images`) and its split.

How a build works (:func:`build_dataset`):

- **Attempts.** Sampled builds number their attempts 0, 1, 2, ...; attempt k
  draws its design from a generator seeded by ``(seed, k)`` and everything
  random after that (the caption's wording, the edit rule) from seeds derived
  from ``seed`` and the garment's id. An attempt is therefore a pure function of
  ``(seed, k)``: the worker that runs it and the order in which attempts finish
  change nothing. A design the builder cannot build yet (or that GarmentCode
  would reject) is skipped and counted by its reason. With ``designs`` the
  attempts are the file's records in order, and a record's own specification is
  used when it has one.
- **Blocks.** Attempts run in blocks of ``block`` attempts. A finished block is
  written to ``OUT/.work/`` (its rows as Parquet and its counts as JSON, each
  written to a temporary name and renamed), so an interrupted build starts again
  at the first unfinished block. The block in which the ``num``-th garment is
  made stops there.
- **Shards.** Once enough blocks are done, the first ``num`` garments in attempt
  order are split 90/5/5 by a hash of their id (:func:`split_of`) and written to
  ``OUT/data/{split}-{i:05d}-of-{n:05d}.parquet``, ``shard_rows`` rows a shard.
  Then the dataset card ``OUT/README.md`` and the manifest ``OUT/build.json``
  (arguments, counts, each shard's size and SHA-256) are written, and the
  blocks removed. Nothing in these files depends on time, workers or
  interruptions, so an interrupted build gives the same bytes as an
  uninterrupted one, and a second run with the same arguments finds the
  manifest and its shards intact and does nothing.

Columns (JSON values stored as compact JSON text, so any Parquet reader and
``datasets.load_dataset("parquet", ...)`` read them as strings): see
:data:`SCHEMA`.
"""

from __future__ import annotations

import hashlib
import json
import math
import multiprocessing
import os
import random
import re
import shutil
import zlib
from collections import Counter
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from aipparel.data.captions import caption
from aipparel.data.images import DEFAULT_SIZE, garment_images
from aipparel.data.measure import measure
from aipparel.garments import DesignError, DesignSpace, GarmentError, build, sample
from aipparel.pattern.collection import text_lines
from aipparel.pattern.errors import SpecError
from aipparel.pattern.spec import Pattern, from_spec, to_spec
from aipparel.pattern.validate import validate as validate_pattern

__all__ = [
    "SCHEMA",
    "SPLITS",
    "BuildReport",
    "DatasetError",
    "GarmentSample",
    "build_dataset",
    "design_disagreement",
    "make_sample",
    "read_dataset",
    "sampled_id",
    "split_of",
    "write_samples",
]

SPLITS = ("train", "validation", "test")
FORMAT = 1  # the layout of the output folder and of build.json
DEFAULT_BLOCK = 256
DEFAULT_SHARD_ROWS = 1000
ROW_GROUP = 100
ID_ALPHABET = "ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789"

EDIT_TYPE = pa.struct(
    [
        ("rule", pa.string()),
        ("modification", pa.string()),
        ("forward", pa.string()),
        ("reverse", pa.string()),
        ("edited_design", pa.string()),  # JSON
        ("edited_specification", pa.string()),  # JSON, null where not built
        ("front_png", pa.binary()),  # pictures of the edited garment (null where not built)
        ("back_png", pa.binary()),
        ("image_frame", pa.list_(pa.float64())),  # the edited pictures' own frame
    ]
)
EDIT_FIELDS = tuple(f.name for f in EDIT_TYPE)

SCHEMA = pa.schema(
    [
        ("id", pa.string()),
        ("split", pa.string()),
        ("source", pa.string()),  # sampled | designs | gcd
        ("design", pa.string()),  # JSON: the design in the values form
        ("specification", pa.string()),  # JSON: GarmentCode specification
        ("title", pa.string()),
        ("keywords", pa.list_(pa.string())),
        ("description", pa.string()),
        ("occasion", pa.string()),
        ("attributes", pa.string()),  # JSON: what the text was made from, measured
        ("front_png", pa.binary()),
        ("back_png", pa.binary()),
        ("image_frame", pa.list_(pa.float64())),  # [x_min, y_min, side] in cm
        ("edits", pa.list_(EDIT_TYPE)),  # empty where the garment has no edit pair
    ]
)
_JSON_COLUMNS = ("design", "specification", "attributes")
_EDIT_JSON = ("edited_design", "edited_specification")


class DatasetError(ValueError):
    """Input the dataset builder cannot use; ``str()`` is one line, ``code`` the exit
    status a command line should give (2: unreadable input or options, 1: an invalid
    pattern)."""

    def __init__(self, message: str, code: int = 2):
        self.code = code
        super().__init__(" ".join(str(message).split()))


# --------------------------------------------------------------------------- the row


@dataclass(frozen=True)
class GarmentSample:
    """One garment of the dataset (built here or read from GarmentCodeData).

    ``design`` is the values form (``{"meta": {"upper": ...}}``) or None where
    no design parameters are known; ``specification`` the GarmentCode
    specification dict. The edit fields are None for a garment without an edit
    pair. ``front_png`` / ``back_png`` are PNG file bytes.
    """

    id: str
    split: str
    source: str
    design: dict | None
    specification: dict
    title: str | None  # None where unknown (a GarmentCodeData garment without a design)
    keywords: tuple[str, ...]
    description: str | None  # None where unknown (no GCD-MM caption)
    occasion: str | None
    attributes: dict | None
    front_png: bytes
    back_png: bytes
    image_frame: tuple[float, ...] | None
    edits: tuple[dict, ...] = ()

    # the first edit pair, for readers of one pair per garment
    def _first(self, key: str) -> Any:
        return self.edits[0].get(key) if self.edits else None

    @property
    def edit_rule(self) -> str | None:
        return self._first("rule")

    @property
    def edit_modification(self) -> str | None:
        return self._first("modification")

    @property
    def edit_forward(self) -> str | None:
        return self._first("forward")

    @property
    def edit_reverse(self) -> str | None:
        return self._first("reverse")

    @property
    def edited_design(self) -> dict | None:
        return self._first("edited_design")

    @property
    def edited_specification(self) -> dict | None:
        return self._first("edited_specification")

    def pattern(self) -> Pattern:
        return from_spec(self.specification)

    def edited_pattern(self, i: int = 0) -> Pattern | None:
        """The ``i``-th edit's pattern (None where there is none or it is not built)."""
        if i >= len(self.edits) or self.edits[i].get("edited_specification") is None:
            return None
        return from_spec(self.edits[i]["edited_specification"])

    @property
    def has_edit(self) -> bool:
        return self.edited_specification is not None and self.edit_forward is not None

    def to_row(self) -> dict:
        """The Parquet row: JSON columns as compact text."""
        row = {name: getattr(self, name) for name in SCHEMA.names}
        for key in _JSON_COLUMNS:
            row[key] = None if row[key] is None else _dumps(row[key])
        row["keywords"] = list(self.keywords)
        row["image_frame"] = None if self.image_frame is None else list(self.image_frame)
        row["edits"] = [
            {
                k: (_dumps(e.get(k)) if k in _EDIT_JSON and e.get(k) is not None else e.get(k))
                for k in EDIT_FIELDS
            }
            for e in self.edits
        ]
        return row

    @classmethod
    def from_row(cls, row: Mapping) -> GarmentSample:
        values = {name: row.get(name) for name in SCHEMA.names}
        for key in _JSON_COLUMNS:
            if values[key] is not None:
                values[key] = json.loads(values[key])
        values["keywords"] = tuple(values["keywords"] or ())
        frame = values["image_frame"]
        values["image_frame"] = None if frame is None else tuple(float(x) for x in frame)
        values["edits"] = tuple(
            {
                k: (json.loads(e[k]) if k in _EDIT_JSON and e.get(k) is not None else e.get(k))
                for k in EDIT_FIELDS
            }
            for e in (values["edits"] or ())
        )
        return cls(**values)


def _dumps(value: Any) -> str:
    return json.dumps(value, separators=(",", ":"), ensure_ascii=False, allow_nan=False)


def _digest(*parts: object) -> bytes:
    return hashlib.sha256("\x1f".join(map(str, parts)).encode("utf-8")).digest()


def split_of(garment_id: str) -> str:
    """train / validation / test, 90/5/5, from a hash of the id (stable forever)."""
    h = int.from_bytes(hashlib.sha256(garment_id.encode("utf-8")).digest()[:8], "big") % 100
    return "train" if h < 90 else "validation" if h < 95 else "test"


def sampled_id(seed: int, attempt: int) -> str:
    """``rand_`` + 10 characters, GarmentCode's id shape, from ``(seed, attempt)``."""
    n = int.from_bytes(_digest("id", seed, attempt)[:8], "big")
    chars = []
    for _ in range(10):
        n, r = divmod(n, len(ID_ALPHABET))
        chars.append(ID_ALPHABET[r])
    return "rand_" + "".join(chars)


def _sub_seed(seed: int, garment_id: str, what: str) -> int:
    return int.from_bytes(_digest(what, seed, garment_id)[:8], "big")


# --------------------------------------------------------------------------- one garment


def _default_editor() -> Callable | None:
    try:
        from aipparel.data.edits import make_edit
    except ImportError:
        return None
    return make_edit


@dataclass(frozen=True)
class _Edit:
    """An edit, whatever the editor calls its fields; ``pattern`` None where the
    edited design is described but not built (a garment type the builder lacks)."""

    rule: str
    modification: str
    edited_design: dict
    pattern: Pattern | None
    forward: str
    reverse: str


def _field(pair: Any, *names: str) -> Any:
    for name in names:
        if hasattr(pair, name):
            return getattr(pair, name)
    raise AttributeError(f"edit pair has none of {names}")


def _described_only(values: dict, err: Exception, rng: random.Random) -> _Edit | None:
    """Where every modification failed only because the builder lacks a garment
    type, the first one tried is still a valid edit of the design: keep its text
    and edited design, without an edited pattern."""
    try:
        from aipparel.data import edits
    except ImportError:
        return None
    missing = [
        n for n, why in getattr(err, "reasons", []) if str(why).startswith("not implemented")
    ]
    if not missing:
        return None
    by_name = {m.name: m for m in edits.MODIFICATIONS}
    m = by_name.get(missing[0])
    if m is None:
        return None
    forward, reverse = edits.instructions(values, m, rng)
    return _Edit(m.rule, m.name, edits.apply(values, m), None, forward, reverse)


def _pair(pair: Any) -> _Edit:
    return _Edit(
        rule=str(_field(pair, "rule")),
        modification=str(_field(pair, "modification")),
        edited_design=_values_form(_field(pair, "edited_design", "edited")),
        pattern=_field(pair, "edited_pattern", "pattern"),
        forward=str(_field(pair, "forward")),
        reverse=str(_field(pair, "reverse")),
    )


def _edit_of(
    values: dict, seed: int, gid: str, body, editor, source=None, k: int = 1, measures=None
) -> tuple[list[_Edit], str | None]:
    """(edits, None) or ([], the reason there is none). An edit whose edited
    pattern could not be built still comes back, with the reason. The default
    editor gives up to ``k`` pairs of distinct modifications; another editor one."""
    if editor is None:
        return [], "unpaired: aipparel.data.edits is not available"
    rng = random.Random(_sub_seed(seed, gid, "edit"))
    default = editor is _default_editor()
    try:
        if default:
            from aipparel.data.edits import make_edits

            # with the source pattern, edits that would change nothing are skipped
            pairs = make_edits(
                values, rng, k, body=body, source_pattern=source, source_measures=measures
            )
        else:
            pairs = [editor(values, rng, body=body)]
    except (GarmentError, DesignError, ValueError, LookupError) as err:
        reason = " ".join(str(getattr(err, "reason", None) or err).split())
        text_only = (
            None
            if not default
            else _described_only(values, err, random.Random(_sub_seed(seed, gid, "edit-text")))
        )
        if text_only is not None:
            return [text_only], "not built: the edited garment type is not implemented yet"
        return [], f"unpaired: {reason.split(':')[0]}"
    return [_pair(p) for p in pairs], None


def make_sample(
    design: Any,
    *,
    garment_id: str,
    seed: int = 0,
    specification: Mapping | None = None,
    body: Mapping | None = None,
    image_size: int = DEFAULT_SIZE,
    source: str = "sampled",
    editor: Callable | None | str = "default",
    edits_per_garment: int = 1,
    drape: bool = False,
) -> tuple[GarmentSample, str | None]:
    """One row, and why it has no edit pair (None when it has one).

    ``design`` in any form :class:`DesignSpace` reads. With ``specification``
    that pattern is used instead of building the design (the reference records
    carry GarmentCode's own). The caption is written from the design and the
    pattern as worn (:func:`aipparel.data.captions.caption`). ``editor``:
    ``make_edit(design, rng, body=None)``, by default
    :func:`aipparel.data.edits.make_edits` with up to ``edits_per_garment``
    pairs of distinct modifications, or None for no edits. Every built edit gets
    its own pictures. ``drape``: the pictures show the garment draped on the body
    (:func:`aipparel.drape.drape`, same renderer and framing) instead of its
    placed panels; a garment or edit whose drape is not sound is refused. Raises
    :class:`GarmentError` when the design cannot be built or read.
    """
    try:
        values = DesignSpace.default().to_values(design)
    except DesignError as err:
        raise GarmentError(f"invalid design: {err}") from None
    if specification is not None:
        try:
            pattern = from_spec(specification)
        except SpecError as err:
            raise GarmentError(f"invalid specification: {err}") from None
    else:
        pattern = build(values, body)
    measures = measure(pattern, body)
    try:
        text = caption(
            values,
            random.Random(_sub_seed(seed, garment_id, "caption")),
            pattern=pattern,
            body=body,
            measures=measures,
        )
    except DesignError as err:
        raise GarmentError(f"invalid design: {err}") from None
    if editor == "default":
        editor = _default_editor()
    pairs, unpaired = _edit_of(
        values, seed, garment_id, body, editor, pattern, k=edits_per_garment, measures=measures
    )
    pictures_of = _draped_pictures if drape else garment_images
    images = pictures_of(pattern, image_size)
    edits = []
    for pair in pairs:
        built = pair.pattern is not None
        pictures = pictures_of(pair.pattern, image_size) if built else None
        edits.append(
            {
                "rule": pair.rule,
                "modification": pair.modification,
                "forward": pair.forward,
                "reverse": pair.reverse,
                "edited_design": pair.edited_design,
                "edited_specification": to_spec(pair.pattern) if built else None,
                "front_png": pictures.front if built else None,
                "back_png": pictures.back if built else None,
                "image_frame": [float(x) for x in pictures.frame] if built else None,
            }
        )
    row = GarmentSample(
        id=garment_id,
        split=split_of(garment_id),
        source=source,
        design=values,
        specification=to_spec(pattern),
        title=text.title,
        keywords=tuple(text.keywords),
        description=text.description,
        occasion=text.occasion,
        attributes=dict(text.attributes),
        front_png=images.front,
        back_png=images.back,
        image_frame=tuple(float(x) for x in images.frame),
        edits=tuple(edits),
    )
    return row, unpaired


def _rewritten(row: GarmentSample, config: Any, body: Mapping | None) -> GarmentSample:
    """The row with its description and occasion rewritten by the LLM endpoint,
    where the rewrite comes back and the checker finds nothing in it that the
    pattern contradicts; else the row as it was, with the reason in its
    attributes (``attributes.rewrite``)."""
    from aipparel.data.captions import Caption
    from aipparel.data.check import check_text, garment_facts
    from aipparel.data.rewrite import rewrite

    draft = Caption(row.title or "", row.keywords, row.description or "", row.occasion or "")
    got = rewrite(draft, config, image_png=row.front_png)
    attrs = dict(row.attributes or {})
    if not got.rewritten:
        attrs["rewrite"] = {"used": False, "reason": got.reason}
        return replace(row, attributes=attrs)
    facts = garment_facts(row.pattern(), body)
    found = check_text(got.caption.description, facts, "description") + check_text(
        got.caption.occasion, facts, "occasion"
    )
    if found:
        attrs["rewrite"] = {
            "used": False,
            "reason": "contradicted: " + "; ".join(f"{f.claim}: {f.why}" for f in found[:3]),
        }
        return replace(row, attributes=attrs)
    attrs["rewrite"] = {"used": True, "rule_description": row.description}
    return replace(
        row,
        description=got.caption.description,
        occasion=got.caption.occasion,
        attributes=attrs,
    )


def _values_form(design: Any) -> dict:
    return DesignSpace.default().to_values(design)


def _reason_key(reason: str) -> str:
    """A reason with its numbers and names blanked, for counting."""
    reason = re.sub(r"-?\d+(\.\d+)?", "#", reason)
    return re.sub(r"panel \S+", "panel *", reason)[:160]


def _row_stats(s: GarmentSample) -> dict:
    pat = s.specification["pattern"]
    meta = (s.design or {}).get("meta", {})
    return {
        "split": s.split,
        "panels": len(pat["panels"]),
        "edges": sum(len(p["edges"]) for p in pat["panels"].values()),
        "stitches": len(pat["stitches"]),
        "upper": meta.get("upper"),
        "bottom": meta.get("bottom"),
        "wb": meta.get("wb"),
        "title": s.title,
        "keywords": list(s.keywords),
        "words": len((s.description or "").split()),
        "rule": s.edit_rule,
        "edited_built": s.edited_specification is not None,
        "modification": s.edit_modification,
        "rules": [e["rule"] for e in s.edits],
        "edits_built": sum(e.get("edited_specification") is not None for e in s.edits),
        "style": (s.attributes or {}).get("description", {}).get("style"),
    }


def _draped_pictures(pattern: Pattern, size: int):
    """Front and back pictures of ``pattern`` draped on the mean body; a drape that
    is not sound is a :class:`GarmentError` (the garment is not kept)."""
    from aipparel.data.images import draped_images
    from aipparel.drape import DrapeError, drape

    try:
        result = drape(pattern)
    except DrapeError as err:
        raise GarmentError(f"drape: {err}") from None
    if not result.report.sound:
        raise GarmentError(f"drape not sound: {result.report.reasons[0]}")
    return draped_images(result, size)


# --------------------------------------------------------------------------- attempts


@dataclass(frozen=True)
class _Job:
    """What every attempt of one build shares (sent to the workers)."""

    seed: int
    image_size: int
    body: dict | None
    source: str
    space: DesignSpace | None = None  # sampled builds: the space drawn from
    edits_per_garment: int = 1
    rewrite: Any = None  # an LLMConfig, or None
    drape: bool = False  # pictures of the garment draped on the body


def _run_attempt(job: _Job, item: tuple[str, Any, Any]) -> tuple[str, Any, Any]:
    """('ok', row, (stats, unpaired reason)), ('skip', reason, None) or, for a
    record whose design and specification disagree, ('refuse', gid, why)."""
    gid, design, spec = item
    unchecked = None
    if design is None:  # a sampled attempt: the design is drawn here, from its index
        space = job.space or DesignSpace.default()
        design = sample(space, np.random.default_rng([job.seed, int(spec)]))
        spec = None
    elif spec is not None:
        try:
            why = design_disagreement(design, from_spec(spec), job.body)
        except GarmentError as err:  # the builder cannot build it: kept unchecked
            why, unchecked = None, err.reason
        except (SpecError, DesignError) as err:
            why = str(err)
        if why is not None:
            return "refuse", gid, why
    try:
        row, unpaired = make_sample(
            design,
            garment_id=gid,
            seed=job.seed,
            specification=spec,
            body=job.body,
            image_size=job.image_size,
            source=job.source,
            editor="default" if job.edits_per_garment > 0 else None,
            edits_per_garment=max(1, job.edits_per_garment),
            drape=job.drape,
        )
    except GarmentError as err:
        return "skip", err.reason, None
    if job.rewrite is not None:
        row = _rewritten(row, job.rewrite, job.body)
    stats = _row_stats(row)
    if unchecked is not None:
        stats["unchecked"] = _reason_key(unchecked)
    return "ok", row.to_row(), (stats, unpaired)


class _Runner:
    """Runs attempts in this process or in a pool of workers, in order."""

    def __init__(self, job: _Job, workers: int):
        self.job = job
        self.pool = None
        if workers > 1:
            ctx = multiprocessing.get_context("fork" if os.name == "posix" else "spawn")
            self.pool = ctx.Pool(workers)

    def map(self, items: list) -> Iterator:
        if self.pool is None:
            return (_run_attempt(self.job, it) for it in items)
        import functools

        return self.pool.imap(functools.partial(_run_attempt, self.job), items, chunksize=4)

    def close(self) -> None:
        if self.pool is not None:
            self.pool.terminate()
            self.pool.join()


# --------------------------------------------------------------------------- files


def _atomic_bytes(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def _write_parquet(table: pa.Table, path: Path) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    pq.write_table(
        table.combine_chunks(),
        tmp,
        compression="zstd",
        row_group_size=ROW_GROUP,
        write_statistics=False,
    )
    os.replace(tmp, path)


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _read_lines(path: Path) -> Iterator[tuple[int, str]]:
    try:
        yield from text_lines(path)
    except FileNotFoundError:
        raise DatasetError(f"{path}: file not found") from None
    except IsADirectoryError:
        raise DatasetError(f"{path}: is a folder, expected a .jsonl or .jsonl.gz file") from None
    except (OSError, EOFError, UnicodeDecodeError, zlib.error) as err:
        raise DatasetError(f"{path}: cannot read: {err}") from None


def read_designs(
    path: str | os.PathLike, lines: dict[str, int] | None = None
) -> list[tuple[str, Any, Any]]:
    """(id, design, specification or None) of each line of a JSON Lines file.

    A line is ``{"id", "design", "specification"?}`` (the reference records) or a
    bare design. Every design is checked against the design space and every
    specification read and validated (:func:`aipparel.pattern.validate`) first,
    so bad input stops the build before it starts, naming the file, line and
    parameter; a specification that is not a valid pattern raises with
    ``code`` 1. ``lines``, when given, is filled with each id's line number.
    """
    path = Path(path)
    space = DesignSpace.default()
    out: list[tuple[str, Any, Any]] = []
    seen: set[str] = set()
    for n, line in _read_lines(path):
        if not line.strip():
            continue
        where = f"{path}:{n}"
        try:
            row = json.loads(line)
        except json.JSONDecodeError as err:
            raise DatasetError(f"{where}: invalid JSON at column {err.colno}: {err.msg}") from None
        if not isinstance(row, dict):
            raise DatasetError(f"{where}: expected a JSON object, got {type(row).__name__}")
        design = row["design"] if "design" in row else row
        gid = (
            str(row.get("id", f"{_stem(path)}_{n:06d}"))
            if "design" in row
            else f"{_stem(path)}_{n:06d}"
        )
        if not isinstance(design, dict):
            raise DatasetError(f"{where}: design: expected an object")
        errors = space.validate(design)
        if errors:
            raise DatasetError(f"{where}: design.{errors[0]}")
        spec = row.get("specification") if "design" in row else None
        if spec is not None:
            _check_specification(spec, where)
        if gid in seen:
            raise DatasetError(f"{where}: id {gid!r} appears twice")
        seen.add(gid)
        out.append((gid, design, spec))
        if lines is not None:
            lines[gid] = n
    if not out:
        raise DatasetError(f"{path}: no designs (the file has no JSON lines)")
    return out


def _check_specification(spec: Any, where: str) -> None:
    """Refuse (exit 1) a record's specification that is not a valid pattern."""
    try:
        pattern = from_spec(spec)
    except SpecError as err:
        raise DatasetError(f"{where}: specification: {err}", code=1) from None
    errors = [f for f in validate_pattern(pattern, warnings=False) if f.severity == "error"]
    if errors:
        first = errors[0]
        at = f".{first.path}" if first.path else ""
        more = f" (and {len(errors) - 1} more errors)" if len(errors) > 1 else ""
        raise DatasetError(
            f"{where}: specification{at}: not a valid pattern: {first.message} "
            f"[{first.code}]{more}",
            code=1,
        )


#: design and specification agree when the panel names are the same and each
#: panel's width and height (of its vertices) differ by at most
#: ``PANEL_SIZE_TOLERANCE[0]`` cm plus ``PANEL_SIZE_TOLERANCE[1]`` of the larger
PANEL_SIZE_TOLERANCE = (1.0, 0.15)


def _names(names: Iterable[str], n: int = 6) -> str:
    names = sorted(names)
    more = f" (+{len(names) - n} more)" if len(names) > n else ""
    return ", ".join(names[:n]) + more if names else "none"


def design_disagreement(design: Any, pattern: Pattern, body: Mapping | None = None) -> str | None:
    """Why ``pattern`` is not the pattern of ``design`` (None when they agree).

    The design is built (:func:`aipparel.garments.build`, on ``body``) and
    compared with ``pattern``: the panel names must be the same, and each panel's
    width and height within :data:`PANEL_SIZE_TOLERANCE` (loose enough for
    GarmentCode's own numerics and a nearby body, tight enough for another
    length or garment). Placement (translation, rotation) is not compared.
    Raises :class:`GarmentError` when the design cannot be built (the caller
    decides what that means).
    """
    values = _values_form(design)
    built = build(values, body)
    if set(built.panels) != set(pattern.panels):
        meta = values.get("meta", {})
        parts = "/".join(str(meta.get(k) or "-") for k in ("upper", "wb", "bottom"))
        return (
            f"the design ({parts}) and its specification disagree: panels only in the "
            f"specification: {_names(set(pattern.panels) - set(built.panels))}; only in "
            f"the design's pattern: {_names(set(built.panels) - set(pattern.panels))}"
        )
    absolute, share = PANEL_SIZE_TOLERANCE
    for name in built.panels:
        a = np.asarray(built.panels[name].vertices, dtype=float)
        b = np.asarray(pattern.panels[name].vertices, dtype=float)
        if not len(a) or not len(b):
            continue
        size_a, size_b = np.ptp(a, axis=0), np.ptp(b, axis=0)
        for axis, x, y in zip(("width", "height"), size_a, size_b, strict=True):
            if abs(x - y) > absolute + share * max(x, y):
                return (
                    f"the design and its specification disagree: panel {name} is {y:.1f} cm "
                    f"in {axis} in the specification and {x:.1f} cm built from the design"
                )
    return None


def _stem(path: Path) -> str:
    name = path.name
    for suffix in (".jsonl.gz", ".jsonl", ".gz", ".json"):
        if name.endswith(suffix):
            return name[: -len(suffix)]
    return name


# --------------------------------------------------------------------------- the build


@dataclass
class BuildReport:
    """What a build did: rows per split, attempts, skips and unpaired rows by reason."""

    out: Path
    rows: int
    splits: dict[str, int]
    attempts: int
    skipped: dict[str, int]
    unpaired: dict[str, int]
    shards: list[str]
    up_to_date: bool = False
    complete: bool = True  # False when max_attempts ran out before ``num`` rows
    blocks_run: int = 0
    blocks_reused: int = 0
    extra: dict = field(default_factory=dict)

    def summary(self) -> str:
        if self.up_to_date:
            return f"{self.out}: up to date ({self.rows} garments in {len(self.shards)} shards)"
        parts = ", ".join(f"{k} {self.splits.get(k, 0)}" for k in SPLITS)
        skipped = sum(self.skipped.values())
        line = (
            f"wrote {self.rows} garments ({parts}) in {len(self.shards)} shards to {self.out}; "
            f"{skipped} of {self.attempts} attempts skipped"
        )
        if self.skipped:
            top = max(self.skipped.items(), key=lambda kv: kv[1])
            line += f" (most: {top[1]} {top[0]})"
        paired = self.rows - sum(self.unpaired.values())
        line += f"; {paired} with an edit pair"
        if not self.complete:
            line += "; stopped at the attempt limit before reaching --num"
        return line


def _check_out(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise DatasetError(f"{out}: exists and is not a folder")


def build_dataset(
    out: str | os.PathLike,
    num: int | None = None,
    seed: int = 0,
    workers: int = 1,
    designs: str | os.PathLike | None = None,
    image_size: int = DEFAULT_SIZE,
    body: Mapping | None = None,
    space: DesignSpace | None = None,
    block: int = DEFAULT_BLOCK,
    shard_rows: int = DEFAULT_SHARD_ROWS,
    max_attempts: int | None = None,
    overwrite: bool = False,
    progress: Callable[[int, int], None] | None = None,
    edits_per_garment: int = 1,
    rewrite: Any = None,
    drape: bool = False,
    _stop_after_blocks: int | None = None,
) -> BuildReport:
    """Build (or resume, or find up to date) the dataset in ``out``.

    ``num``: garments wanted (sampled builds; required there), or at most this
    many records of ``designs`` (default: all). ``max_attempts`` bounds the
    designs sampled (default ``100 * num``, rounded up to whole blocks).
    ``space``: the design space sampled (default GarmentCode's).
    ``progress(done, total)`` is called as garments are made.
    ``edits_per_garment``: edit pairs of distinct modifications per garment.
    ``rewrite``: an :class:`aipparel.data.rewrite.LLMConfig` (``--rewrite URL``):
    each description and occasion is passed through that endpoint, cached,
    checked by re-reading its claims and kept only when nothing is contradicted.
    ``drape``: pictures of each garment draped on the body (Newton, about 20 to 40 s
    a garment on two CPU cores; meant for a GPU); garments whose drape is not
    sound are left out, counted under their reason.
    See the module docstring for the layout and the guarantees.
    """
    out = Path(out)
    _check_out(out)
    if seed < 0 or seed >= 2**63:
        raise DatasetError(f"--seed: must be between 0 and 2^63 - 1, got {seed}")
    if workers < 1:
        raise DatasetError(f"--workers: must be at least 1, got {workers}")
    if image_size < 16 or image_size > 4096:
        raise DatasetError(f"--image-size: must be between 16 and 4096, got {image_size}")
    if block < 1 or shard_rows < 1:
        raise DatasetError("block and shard_rows must be at least 1")
    if edits_per_garment < 0 or edits_per_garment > 32:
        raise DatasetError(
            f"--edits-per-garment: must be between 0 and 32, got {edits_per_garment}"
        )
    records = None
    lines: dict[str, int] = {}
    if designs is not None:
        records = read_designs(designs, lines)
        if num is not None:
            if num < 1:
                raise DatasetError(f"--num: must be at least 1, got {num}")
            records = records[:num]
        total = len(records)
        max_attempts = total
        source = "designs"
        designs_hash = hashlib.sha256(Path(designs).read_bytes()).hexdigest()
    else:
        if num is None or num < 1:
            raise DatasetError(f"--num: must be at least 1, got {num}")
        total = num
        if max_attempts is None:
            max_attempts = 100 * num
        max_attempts = max(block, math.ceil(max_attempts / block) * block)
        source = "sampled"
        designs_hash = None
    recipe = {
        "format": FORMAT,
        "source": source,
        "seed": seed,
        "designs_sha256": designs_hash,
        "image_size": image_size,
        "body": None if body is None else {k: body[k] for k in sorted(body)},
        "space_sha256": None
        if space is None or records is not None
        else hashlib.sha256(_dumps(space.to_dict()).encode()).hexdigest()[:16],
        "block": block,
        "edits_per_garment": edits_per_garment,
        "rewrite": None if rewrite is None else rewrite.identity(),
        "max_attempts": max_attempts,
        "num": total,  # the last block stops where ``num`` garments exist
    }
    if drape:  # only when asked, so that builds from before the option stay up to date
        recipe["drape"] = True
    args = {**recipe, "shard_rows": shard_rows}
    manifest_path = out / "build.json"
    work = out / ".work"
    if manifest_path.exists() and not overwrite:
        found = _up_to_date(out, manifest_path, args)
        if found is not None:
            if progress:
                progress(found.rows, found.rows)
            return found
    if work.exists():
        old = _read_json(work / "recipe.json")
        if old != recipe:
            if not overwrite:
                raise DatasetError(
                    f"{out}: holds an unfinished build with other settings "
                    f"({_diff(old, recipe)}); give --overwrite to start over"
                )
            shutil.rmtree(work)
    if manifest_path.exists() and not overwrite:
        old = _read_json(manifest_path).get("args", {})
        if old != args:
            raise DatasetError(
                f"{out}: holds a build with other settings ({_diff(old, args)}); "
                "give --overwrite to replace it"
            )
    out_existed = out.exists()
    work.mkdir(parents=True, exist_ok=True)
    _atomic_bytes(work / "recipe.json", (_dumps(recipe) + "\n").encode())

    if rewrite is not None and rewrite.cache_dir is None:
        rewrite = replace(rewrite, cache_dir=str(out / ".rewrite-cache"))
    job = _Job(
        seed,
        image_size,
        None if body is None else dict(body),
        source,
        space,
        edits_per_garment,
        rewrite,
        drape,
    )
    n_blocks = math.ceil(max_attempts / block)
    rows_done = 0
    blocks: list[dict] = []
    runner = None
    reused = run = 0
    try:
        for b in range(n_blocks):
            if rows_done >= total:
                break
            meta_path = work / f"block-{b:06d}.json"
            if meta_path.exists() and (work / f"block-{b:06d}.parquet").exists():
                meta = _read_json(meta_path)
                reused += 1
            else:
                if _stop_after_blocks is not None and run >= _stop_after_blocks:
                    raise KeyboardInterrupt
                if runner is None:
                    runner = _Runner(job, workers)
                lo, hi = b * block, min((b + 1) * block, max_attempts)
                if records is not None:
                    items = records[lo:hi]
                else:
                    items = [(sampled_id(seed, k), None, k) for k in range(lo, hi)]
                meta = _run_block(runner, items, work, b, progress, rows_done, total)
                run += 1
            blocks.append(meta)
            rows_done += meta["rows"]
            if progress:
                progress(min(rows_done, total), total)
    except _Refused as err:
        # nothing of this build is kept; an earlier build in ``out`` is left as it was
        if runner is not None:
            runner.close()
            runner = None
        shutil.rmtree(work, ignore_errors=True)
        if not out_existed:
            shutil.rmtree(out, ignore_errors=True)
        where = f"{designs}:{lines[err.gid]}" if err.gid in lines else str(designs)
        raise DatasetError(f"{where}: {err.gid}: {err.why}", code=1) from None
    finally:
        if runner is not None:
            runner.close()
    report = _assemble(out, work, blocks, total, args, shard_rows)
    report.complete = report.rows >= total or records is not None
    report.blocks_run, report.blocks_reused = run, reused
    shutil.rmtree(work, ignore_errors=True)
    return report


def _diff(old: Mapping, new: Mapping) -> str:
    keys = [k for k in new if old.get(k) != new.get(k)]
    return ", ".join(f"{k} {old.get(k)!r} -> {new.get(k)!r}" for k in keys[:3]) or "unreadable"


def _read_json(path: Path) -> dict:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError):
        return {}
    return data if isinstance(data, dict) else {}


class _Refused(Exception):
    """A record whose design and specification disagree (``gid``, ``why``)."""

    def __init__(self, gid: str, why: str):
        self.gid, self.why = gid, why
        super().__init__(gid, why)


def _run_block(runner: _Runner, items: list, work: Path, b: int, progress, done, total) -> dict:
    """Run one block's attempts in order; stop early once ``total`` rows exist (only
    the last block stops early, and where it does depends on the arguments alone)."""
    rows, stats = [], []
    skipped: Counter = Counter()
    attempts = 0
    for status, value, extra in runner.map(items):
        attempts += 1
        if status == "refuse":
            raise _Refused(value, extra)
        if status == "skip":
            skipped[_reason_key(value)] += 1
        else:
            rows.append(value)
            st, why = extra
            st["unpaired"] = None if why is None else _reason_key(why)
            stats.append(st)
            if progress:
                progress(min(done + len(rows), total), total)
        if done + len(rows) >= total:
            break
    _write_parquet(pa.Table.from_pylist(rows, schema=SCHEMA), work / f"block-{b:06d}.parquet")
    meta = {
        "block": b,
        "attempts": attempts,
        "rows": len(rows),
        "skipped": dict(sorted(skipped.items())),
        "stats": stats,
    }
    _atomic_bytes(work / f"block-{b:06d}.json", (_dumps(meta) + "\n").encode())
    return meta


def _up_to_date(out: Path, manifest_path: Path, args: dict) -> BuildReport | None:
    m = _read_json(manifest_path)
    if m.get("args") != args:
        return None
    for shard in m.get("shards", []):
        p = out / shard["path"]
        if not p.is_file() or p.stat().st_size != shard["bytes"] or _sha256(p) != shard["sha256"]:
            return None
    if not (out / "README.md").is_file():
        return None
    return BuildReport(
        out=out,
        rows=m["rows"],
        splits=m["splits"],
        attempts=m["attempts"],
        skipped=m["skipped"],
        unpaired=m["unpaired"],
        shards=[s["path"] for s in m["shards"]],
        up_to_date=True,
        complete=m["rows"] >= args["num"] or args["source"] == "designs",
    )


def _assemble(
    out: Path, work: Path, blocks: list[dict], total: int, args: dict, shard_rows: int
) -> BuildReport:
    """The first ``total`` rows of the blocks, in order, as split shards + card + manifest."""
    # which rows are kept, and the statistics of those
    stats: list[dict] = []
    attempts = 0
    skipped: Counter = Counter()
    for meta in blocks:
        stats += meta["stats"][: total - len(stats)]
        attempts += meta["attempts"]
        skipped.update(meta["skipped"])
    counts = Counter(s["split"] for s in stats)
    n_shards = {k: math.ceil(counts[k] / shard_rows) for k in SPLITS}
    data = out / "data"
    data.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    buffers: dict[str, list[pa.Table]] = {k: [] for k in SPLITS}
    buffered = dict.fromkeys(SPLITS, 0)
    index = dict.fromkeys(SPLITS, 0)

    def flush(split: str, final: bool) -> None:
        while buffered[split] >= shard_rows or (final and buffered[split] > 0):
            table = pa.concat_tables(buffers[split])
            n = min(shard_rows, table.num_rows)
            path = data / f"{split}-{index[split]:05d}-of-{n_shards[split]:05d}.parquet"
            _write_parquet(table.slice(0, n), path)
            written.append(path)
            index[split] += 1
            rest = table.slice(n)
            buffers[split] = [rest] if rest.num_rows else []
            buffered[split] = rest.num_rows

    kept = 0
    for meta in blocks:
        if kept >= total:
            break
        table = pq.read_table(work / f"block-{meta['block']:06d}.parquet", schema=SCHEMA)
        table = table.slice(0, total - kept)
        kept += table.num_rows
        split_col = table.column("split").to_pylist()
        for split in SPLITS:
            idx = [i for i, s in enumerate(split_col) if s == split]
            if idx:
                buffers[split].append(table.take(pa.array(idx, pa.int64())))
                buffered[split] += len(idx)
                flush(split, final=False)
    for split in SPLITS:
        flush(split, final=True)
    keep = {p.name for p in written}
    for old in data.glob("*.parquet"):  # shards of an earlier, replaced build
        if old.name not in keep:
            old.unlink()
    unpaired = Counter(s["unpaired"] for s in stats if s["unpaired"])
    shards = [
        {
            "path": f"data/{p.name}",
            "rows": pq.ParquetFile(p).metadata.num_rows,
            "bytes": p.stat().st_size,
            "sha256": _sha256(p),
        }
        for p in written
    ]
    card = dataset_card(stats, attempts, dict(skipped), dict(unpaired), args)
    _atomic_bytes(out / "README.md", card.encode("utf-8"))
    manifest = {
        "format": FORMAT,
        "args": args,
        "rows": len(stats),
        "splits": {k: counts[k] for k in SPLITS},
        "attempts": attempts,
        "skipped": dict(sorted(skipped.items())),
        "unpaired": dict(sorted(unpaired.items())),
        "shards": shards,
    }
    if args["source"] == "designs":  # records kept without the design-vs-pattern check
        unchecked = Counter(s["unchecked"] for s in stats if s.get("unchecked"))
        manifest["unchecked"] = dict(sorted(unchecked.items()))
    _atomic_bytes(out / "build.json", (json.dumps(manifest, indent=1) + "\n").encode())
    return BuildReport(
        out=out,
        rows=len(stats),
        splits=manifest["splits"],
        attempts=attempts,
        skipped=manifest["skipped"],
        unpaired=manifest["unpaired"],
        shards=[s["path"] for s in shards],
    )


# --------------------------------------------------------------------------- the card

IMAGE_NOTE = (
    "The front and back images stand in for GarmentCodeData's draped renders. "
    "GarmentCodeData shows each garment simulated on a body; these pictures are the "
    "pattern's panels placed in 3D by their rotation and translation (before draping), "
    "shaded as surfaces under a fixed light, in front of GarmentCode's mean body, seen "
    "from the front and from the back by a camera turned 22 degrees and raised 10, "
    "framed to fill the picture (the square is in `image_frame`), {size} x {size} px PNG."
)

COLUMN_DOCS = (
    ("id", "string", "garment id (`rand_` + 10 characters for sampled garments)"),
    ("split", "string", "train / validation / test, 90/5/5 from a hash of the id"),
    ("source", "string", "`sampled`, `designs` (given design file) or `gcd`"),
    ("design", "string (JSON)", "the design parameters, values form"),
    ("specification", "string (JSON)", "the sewing pattern, GarmentCode specification"),
    ("title", "string or null", "rule-based garment title (null: no design known)"),
    ("keywords", "list of strings", "rule-based keywords"),
    ("description", "string or null", "natural-language description (null: none known)"),
    ("occasion", "string or null", "an occasion the garment suits (null: none known)"),
    (
        "attributes",
        "string (JSON) or null",
        "what the text was made from: the measured garment, keywords, the description's "
        "style and mentioned keywords, the occasion's event and tag",
    ),
    ("front_png", "binary", "front picture, PNG bytes"),
    ("back_png", "binary", "back picture, PNG bytes"),
    ("image_frame", "list of 3 floats or null", "the pictures' square: x_min, y_min, side (cm)"),
    (
        "edits",
        "list of structs",
        "edit pairs: rule, modification, forward and reverse instructions, edited design "
        "and pattern (JSON), pictures of the edited garment and their frame",
    ),
)


def _describe_numbers(name: str, values: list[float]) -> tuple:
    if not values:
        return (name, "-", "-", "-", "-")
    a = np.asarray(values, dtype=float)
    return (name, f"{a.min():g}", f"{a.mean():.1f}", f"{np.median(a):g}", f"{a.max():g}")


def _table(rows: Iterable[tuple], head: tuple[str, ...]) -> list[str]:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return lines


def _top(counter: Counter, n: int) -> list[tuple[str, int]]:
    return sorted(counter.items(), key=lambda kv: (-kv[1], str(kv[0])))[:n]


def dataset_card(
    stats: list[dict],
    attempts: int,
    skipped: dict,
    unpaired: dict,
    args: dict,
    missing: Mapping | None = None,
) -> str:
    """The README.md of a built dataset: how it was made, counts and statistics.

    Only counts and the build's arguments go in (no times, no paths), so the same
    build always writes the same card. For GarmentCodeData (``args["source"]``
    ``gcd``) ``attempts`` counts the garment folders found and ``missing`` what
    was missing by what.
    """

    n = len(stats)
    splits = Counter(s["split"] for s in stats)
    present = [k for k in SPLITS if splits[k]]
    lines = ["---", "configs:", "- config_name: default", "  data_files:"]
    for k in present:
        lines += [f"  - split: {k}", f"    path: data/{k}-*"]
    lines += ["---", "", "# GCD-MM-style garment dataset", ""]
    gcd = args.get("source") == "gcd"
    if args.get("source") == "sampled" and "seed" in args:
        how = (
            f"{n} garments sampled from GarmentCode's design space with seed {args['seed']} "
            f"(`aipparel data build --num {args['num']} --seed {args['seed']}`)"
        )
    elif args.get("source") == "designs" and "designs_sha256" in args:
        how = (
            f"{n} garments annotated from a given design file (sha256 "
            f"`{str(args['designs_sha256'])[:16]}`, `aipparel data build --designs ...`)"
        )
    else:
        how = f"{n} garments"
    if gcd:
        lines += [
            f"{n} garments of GarmentCodeData (Korosteleva et al. 2024) with the GCD-MM "
            "annotations published with AIpparel (CVPR 2025), read by `aipparel data gcd`: "
            "each garment's sewing pattern, design parameters, renders, description, "
            "occasion and edit pair as published, where present (null where missing), "
            "and a title and keywords computed from the design parameters by the "
            "`aipparel` package.",
            "",
        ]
    else:
        lines += [
            f"{how}, each with a sewing pattern, a title, keywords, a description, an "
            "occasion, an edit pair where one could be made, and front and back pictures. "
            "Built offline by the `aipparel` package in the manner of GCD-MM (AIpparel, "
            "CVPR 2025, section 3.1).",
            "",
        ]
    image_note = IMAGE_NOTE.format(size=args.get("image_size", DEFAULT_SIZE))
    if gcd:
        image_note = (
            "The front and back images are GarmentCodeData's own renders of the draped "
            "garment. Where a render is missing it is replaced by a stand-in: " + image_note
        )
    made = (
        f"{attempts} designs were tried and {n} kept. A design is skipped when the "
        "garment builder does not build its garment type yet (`not implemented`) or "
        "when GarmentCode itself would refuse it (`rejected`)."
    )
    if gcd:
        made = (
            f"{attempts} garment folders were found and {n} read. A garment is skipped "
            "when its sewing pattern is missing or unreadable."
        )
    lines += [
        "## Splits",
        "",
        *_table([(k, splits[k]) for k in SPLITS] + [("all", n)], ("split", "garments")),
        "",
        "## Images",
        "",
        image_note,
        "",
        "## How the garments were made",
        "",
        made,
        "",
    ]
    if skipped:
        lines += [*_table(_top(Counter(skipped), 25), ("skipped because", "designs")), ""]
    if missing:
        lines += [
            "Missing or unreadable annotations (the row keeps null there):",
            "",
            *_table(_top(Counter(missing), 25), ("missing", "garments")),
            "",
        ]
    if args["source"] == "designs":
        unchecked = Counter(s["unchecked"] for s in stats if s.get("unchecked"))
        tol = PANEL_SIZE_TOLERANCE
        lines += [
            "Every record's specification was validated, and its design built and "
            "compared with it: the same panel names, and each panel's width and height "
            f"within {tol[0]:g} cm + {tol[1]:.0%}. "
            f"{sum(unchecked.values())} records were kept without that comparison "
            "because the builder cannot build their design.",
            "",
        ]
        if unchecked:
            lines += [*_table(_top(unchecked, 15), ("not compared because", "records")), ""]
    parts = Counter((s["upper"] or "-", s["wb"] or "-", s["bottom"] or "-") for s in stats)
    lines += [
        "## Statistics",
        "",
        "Garment parts (`meta.upper`, `meta.wb`, `meta.bottom`):",
        "",
        *_table(
            [(*k, v) for k, v in _top(parts, 30)], ("upper", "waistband", "bottom", "garments")
        ),
        "",
        "Per pattern:",
        "",
        *_table(
            [
                _describe_numbers("panels", [s["panels"] for s in stats]),
                _describe_numbers("edges", [s["edges"] for s in stats]),
                _describe_numbers("stitches", [s["stitches"] for s in stats]),
                _describe_numbers("description words", [s["words"] for s in stats]),
                _describe_numbers("keywords", [len(s["keywords"]) for s in stats]),
            ],
            ("per pattern", "min", "mean", "median", "max"),
        ),
        "",
        f"Titles ({len({s['title'] for s in stats if s['title'] is not None})} distinct), "
        "the most common:",
        "",
        *_table(
            _top(Counter(s["title"] for s in stats if s["title"] is not None), 12),
            ("title", "garments"),
        ),
        "",
        "Keywords, the most common:",
        "",
        *_table(
            _top(Counter(k for s in stats for k in s["keywords"]), 15), ("keyword", "garments")
        ),
        "",
    ]
    paired = [s for s in stats if s.get("paired", s["rule"] is not None)]
    if gcd:
        lines += [
            "## Edit pairs",
            "",
            f"{len(paired)} of {n} garments have an edit pair (edited pattern, forward and "
            "reverse instructions).",
            "",
        ]
    else:
        lines += [
            "## Edit pairs",
            "",
            f"{len(paired)} of {n} garments have an edit (rule, forward and reverse "
            f"instructions, edited design), {sum(s['edited_built'] for s in paired)} of them "
            "with the edited pattern built, with "
            f"{len({s['modification'] for s in paired})} distinct modifications.",
            "",
        ]
    if paired and not gcd:
        lines += [*_table(_top(Counter(s["rule"] for s in paired), 30), ("rule", "pairs")), ""]
    if unpaired:
        lines += [*_table(_top(Counter(unpaired), 15), ("no edit pair because", "garments")), ""]
    lines += [
        "## Columns",
        "",
        *_table(COLUMN_DOCS, ("column", "type", "what")),
        "",
        "## Loading",
        "",
        "```python",
        "import datasets",
        'ds = datasets.load_dataset("parquet", data_files={"train": "data/train-*.parquet"})',
        "",
        "from aipparel.data.dataset import read_dataset",
        'for garment in read_dataset("."):  # GarmentSample values',
        "    pattern = garment.pattern()",
        "```",
        "",
    ]
    return "\n".join(lines)


# --------------------------------------------------------------------------- reading and writing


def read_dataset(path: str | os.PathLike, split: str | None = None) -> Iterator[GarmentSample]:
    """The rows of a built dataset folder (or of one shard file), in shard order."""
    path = Path(path)
    if path.is_file():
        files = [path]
    else:
        folder = path / "data" if (path / "data").is_dir() else path
        files = sorted(folder.glob("*.parquet"), key=lambda p: (_split_rank(p.name), p.name))
        if split is not None:
            files = [f for f in files if f.name.startswith(f"{split}-")]
    if not files:
        raise DatasetError(f"{path}: no Parquet shards found")
    for f in files:
        pf = pq.ParquetFile(f)
        for batch in pf.iter_batches(batch_size=ROW_GROUP):
            for row in batch.to_pylist():
                yield GarmentSample.from_row(row)


def _split_rank(name: str) -> int:
    for i, s in enumerate(SPLITS):
        if name.startswith(f"{s}-"):
            return i
    return len(SPLITS)


def write_samples(
    samples: Iterable[GarmentSample],
    out: str | os.PathLike,
    shard_rows: int = DEFAULT_SHARD_ROWS,
    *,
    args: Mapping | None = None,
    counts: Callable[[], Mapping] | None = None,
) -> list[Path]:
    """Write any samples (e.g. read from GarmentCodeData by :mod:`aipparel.data.gcd`)
    as split shards ``out/data/{split}-*.parquet`` in the dataset's schema, with the
    dataset card ``out/README.md`` and the manifest ``out/build.json``.

    Rows are written to ``out/.writing/`` as they come (``shard_rows`` a file) and
    moved into ``data/`` only once every sample has been read, so a failure while
    reading leaves an earlier dataset in ``out`` as it was. ``args``: the
    manifest's arguments (``source`` and ``image_size`` also shape the card).
    ``counts()`` is called once every sample is read (a tally filled while
    reading) and gives ``found`` (garments looked at), ``skipped`` and ``missing``
    (``{reason: n}``) for the card and the manifest. Returns the shards written.
    """
    out = Path(out)
    _check_out(out)
    if shard_rows < 1:
        raise DatasetError("shard_rows must be at least 1")
    out_existed = out.exists()
    staging = out / ".writing"
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir(parents=True)
    buffers: dict[str, list[dict]] = {k: [] for k in SPLITS}
    parts = dict.fromkeys(SPLITS, 0)
    stats: list[dict] = []
    sources: Counter = Counter()

    def flush(split: str) -> None:
        path = staging / f"{split}-{parts[split]:05d}.parquet"
        _write_parquet(pa.Table.from_pylist(buffers[split], schema=SCHEMA), path)
        parts[split] += 1
        buffers[split] = []

    try:
        for s in samples:
            if s.split not in buffers:
                raise DatasetError(f"{s.id}: unknown split {s.split!r}")
            buffers[s.split].append(s.to_row())
            stats.append({**_row_stats(s), "paired": s.has_edit})
            sources[s.source] += 1
            if len(buffers[s.split]) >= shard_rows:
                flush(s.split)
        for split in SPLITS:
            if buffers[split]:
                flush(split)
        found = dict(counts() if counts is not None else {})
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        if not out_existed:
            shutil.rmtree(out, ignore_errors=True)
        raise
    source = next(iter(sources)) if len(sources) == 1 else "mixed"
    args = {"source": source, "image_size": DEFAULT_SIZE, **(args or {})}
    args["shard_rows"] = shard_rows
    data = out / "data"
    data.mkdir(parents=True, exist_ok=True)
    written = []
    for split in SPLITS:
        n = parts[split]
        for i in range(n):
            path = data / f"{split}-{i:05d}-of-{n:05d}.parquet"
            os.replace(staging / f"{split}-{i:05d}.parquet", path)
            written.append(path)
    keep = {p.name for p in written}
    for old in data.glob("*.parquet"):  # shards of an earlier, replaced dataset
        if old.name not in keep:
            old.unlink()
    shutil.rmtree(staging, ignore_errors=True)
    skipped = dict(sorted(Counter(found.get("skipped", {})).items()))
    missing = dict(sorted(Counter(found.get("missing", {})).items()))
    splits = Counter(s["split"] for s in stats)
    card = dataset_card(
        stats, int(found.get("found", len(stats))), skipped, {}, args, missing=missing
    )
    _atomic_bytes(out / "README.md", card.encode("utf-8"))
    manifest = {
        "format": FORMAT,
        "args": args,
        "rows": len(stats),
        "splits": {k: splits[k] for k in SPLITS},
        "found": int(found.get("found", len(stats))),
        "skipped": skipped,
        "missing": missing,
        "shards": [
            {
                "path": f"data/{p.name}",
                "rows": pq.ParquetFile(p).metadata.num_rows,
                "bytes": p.stat().st_size,
                "sha256": _sha256(p),
            }
            for p in written
        ],
    }
    _atomic_bytes(out / "build.json", (json.dumps(manifest, indent=1) + "\n").encode())
    return written
