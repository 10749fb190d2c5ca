"""The real GarmentCodeData with the published GCD-MM annotations, as dataset rows.

GarmentCodeData (Korosteleva et al. 2024) ships its garments in batches:

    <root>/garments_5000_<k>/default_body/<name>/
        <name>_specification.json      the sewing pattern (GarmentCode JSON)
        <name>_design_params.yaml      the design, GarmentCode's full form under ``design:``
        <name>_render_front.png        the draped garment seen from the front
        <name>_render_back.png         ... and from the back

(AIpparel's own training reads ``<name>_specification_shifted.json``, the same
pattern with its panels moved; it is used when the plain file is missing.)
GCD-MM adds, per garment name, in folders of their own:

    <captions>/<name>/captions.json              {"description": ..., "occasion": ...}
    <editing>/<name>/edited_specification.json   the edited pattern
    <editing>/<name>/editing_caption.json        {"editing_description_forward": ...,
                                                  "editing_description_reverse": ...}

:func:`iter_gcd` walks that layout and yields :class:`GarmentSample` rows, the
type the dataset builder writes, so the real data and a built dataset feed the
same training code. The title and keywords are computed from the design
parameters by :mod:`aipparel.data.rules` (GCD-MM publishes only the longer
texts). Nothing missing is made up: a garment without a design file has a null
design and title, one without captions a null description and occasion, an
edited pattern without its instructions is kept with null instructions (and
instructions without their edited pattern with a null pattern); each of these
is counted in :class:`GCDTally` by what was missing. A garment missing its
pattern is skipped and counted. The split comes from a split file
(``{"train": [names], "val" or "validation": [...], "test": [...]}``, entries
either bare names or ``garments_5000_k/default_body/name`` paths) or else from
:func:`aipparel.data.dataset.split_of`. :func:`write_gcd` writes the rows as a
dataset folder (shards, card, manifest), like ``aipparel data build``.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from aipparel.data.dataset import (
    DEFAULT_SHARD_ROWS,
    DEFAULT_SIZE,
    DatasetError,
    GarmentSample,
    split_of,
    write_samples,
)
from aipparel.data.images import garment_images
from aipparel.data.rules import traits
from aipparel.garments import DesignError, DesignSpace
from aipparel.pattern.errors import SpecError
from aipparel.pattern.spec import from_spec, to_spec

__all__ = [
    "GCDItem",
    "GCDTally",
    "find_garments",
    "iter_gcd",
    "read_split_file",
    "write_gcd",
]

BATCH_GLOB = "garments_5000_*"
_SPLIT_NAMES = {"train": "train", "val": "validation", "validation": "validation", "test": "test"}

_MISSING, _UNREADABLE = "no file", "unreadable"


@dataclass(frozen=True)
class GCDItem:
    """Where one garment of GarmentCodeData lives."""

    name: str
    folder: Path  # .../garments_5000_k/<body>/<name>
    batch: str  # garments_5000_k


@dataclass
class GCDTally:
    """What :func:`iter_gcd` found: garment folders looked at (``found``), garments
    read, skipped (by reason), how many had captions and a complete edit pair, and
    what was missing or unreadable (``missing``, by what: ``design: no file``,
    ``captions: unreadable``, ``edit caption: no file``, ...; such a row holds
    null there)."""

    found: int = 0
    read: int = 0
    skipped: Counter = field(default_factory=Counter)
    captions: int = 0
    edits: int = 0
    missing: Counter = field(default_factory=Counter)

    def to_dict(self) -> dict:
        """``found``, ``read``, ``captions``, ``edits``, ``skipped``, ``missing``."""
        return {
            "found": self.found,
            "read": self.read,
            "captions": self.captions,
            "edits": self.edits,
            "skipped": dict(sorted(self.skipped.items())),
            "missing": dict(sorted(self.missing.items())),
        }

    def summary(self) -> str:
        """One line: read of found, with captions / edit pairs, skipped and missing."""
        line = (
            f"read {self.read} of {self.found} garments ({self.captions} with captions, "
            f"{self.edits} with an edit pair)"
        )
        for what, counts in (("skipped", self.skipped), ("missing", self.missing)):
            if counts:
                parts = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
                line += f"; {what}: {parts}"
        return line


def find_garments(root: str | os.PathLike, body: str = "default_body") -> list[GCDItem]:
    """Every ``garments_5000_*/<body>/<name>`` folder under ``root``, sorted by batch
    and name. ``root`` may also be one batch folder or one ``<body>`` folder."""
    root = Path(root)
    if not root.is_dir():
        raise DatasetError(f"{root}: not a folder")
    if root.name == body:
        bodies = [root]
    elif (root / body).is_dir():
        bodies = [root / body]
    else:
        bodies = sorted(p / body for p in root.glob(BATCH_GLOB) if (p / body).is_dir())
    items = []
    for b in bodies:
        for folder in sorted(p for p in b.iterdir() if p.is_dir()):
            items.append(GCDItem(folder.name, folder, b.parent.name))
    return items


def read_split_file(path: str | os.PathLike) -> dict[str, str]:
    """name -> split from a split file (see the module docstring)."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise DatasetError(f"{path}: cannot read the split file: file not found") from None
    except json.JSONDecodeError as err:
        raise DatasetError(
            f"{path}: cannot read the split file: invalid JSON at line {err.lineno} "
            f"column {err.colno}: {err.msg}"
        ) from None
    except (OSError, UnicodeDecodeError) as err:
        why = getattr(err, "strerror", None) or err
        raise DatasetError(f"{path}: cannot read the split file: {why}") from None
    if not isinstance(data, dict):
        raise DatasetError(f"{path}: expected an object of split name -> list of garments")
    out: dict[str, str] = {}
    for key, names in data.items():
        split = _SPLIT_NAMES.get(str(key).lower())
        if split is None or not isinstance(names, list):
            raise DatasetError(f"{path}: {key}: expected train/val/validation/test -> a list")
        for entry in names:
            out[str(entry).rstrip("/").split("/")[-1]] = split
    return out


def _read_json(path: Path) -> tuple[dict | None, str | None]:
    """(the object, None), or (None, ``no file`` / ``unreadable``)."""
    if not path.is_file():
        return None, _MISSING
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError, UnicodeDecodeError):
        return None, _UNREADABLE
    return (data, None) if isinstance(data, dict) else (None, _UNREADABLE)


def _read_design(path: Path) -> tuple[dict | None, str | None]:
    if not path.is_file():
        return None, _MISSING
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
        return DesignSpace.default().to_values(data), None
    except (OSError, yaml.YAMLError, DesignError, UnicodeDecodeError, TypeError, ValueError):
        return None, _UNREADABLE


def _text(data: dict | None, key: str) -> str | None:
    """``data[key]`` as text; None where absent, null or blank."""
    value = None if data is None else data.get(key)
    if value is None or not str(value).strip():
        return None
    return str(value)


def _spec_file(item: GCDItem) -> Path | None:
    for suffix in ("_specification.json", "_specification_shifted.json"):
        p = item.folder / f"{item.name}{suffix}"
        if p.is_file():
            return p
    return None


def _folder(option: str, path: str | os.PathLike | None) -> Path | None:
    if path is None:
        return None
    path = Path(path)
    if not path.is_dir():
        raise DatasetError(f"{path}: {option}: not a folder")
    return path


def iter_gcd(
    root: str | os.PathLike,
    captions: str | os.PathLike | None = None,
    editing: str | os.PathLike | None = None,
    split_file: str | os.PathLike | None = None,
    body: str = "default_body",
    render_missing: bool = True,
    tally: GCDTally | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Iterator[GarmentSample]:
    """The garments under ``root`` with their GCD-MM annotations, as rows.

    ``captions`` / ``editing``: the annotation folders (each holding one folder
    per garment name); None looks for the files in the garment's own folder.
    The renders are GarmentCodeData's own PNG bytes; where one is missing, with
    ``render_missing``, this package's stand-in picture is drawn instead
    (:mod:`aipparel.data.images`), else the garment is skipped. What is missing
    is null in the row and counted in ``tally``. ``progress(done, total)`` is
    called after each garment folder.
    """
    tally = tally if tally is not None else GCDTally()
    splits = read_split_file(split_file) if split_file is not None else None
    cap_root = _folder("captions", captions)
    edit_root = _folder("editing", editing)
    items = find_garments(root, body)
    for done, item in enumerate(items, 1):
        tally.found += 1
        row = _garment(item, cap_root, edit_root, splits, render_missing, tally)
        if progress:
            progress(done, len(items))
        if row is not None:
            yield row


def _garment(
    item: GCDItem,
    cap_root: Path | None,
    edit_root: Path | None,
    splits: dict[str, str] | None,
    render_missing: bool,
    tally: GCDTally,
) -> GarmentSample | None:
    """One garment's row, or None (skipped, counted)."""
    missing: list[str] = []
    spec_path = _spec_file(item)
    if spec_path is None:
        tally.skipped["no specification file"] += 1
        return None
    spec, _ = _read_json(spec_path)
    try:
        pattern = from_spec(spec) if spec is not None else None
    except SpecError:
        pattern = None
    if pattern is None:
        tally.skipped["unreadable specification"] += 1
        return None
    if not pattern.panels:
        tally.skipped["specification without panels"] += 1
        return None

    design, why = _read_design(item.folder / f"{item.name}_design_params.yaml")
    title, keywords = None, ()
    if why is not None:
        missing.append(f"design: {why}")
    else:
        try:
            title, found, _ = traits(design, pattern=pattern)
            keywords = tuple(t.keyword for t in found)
        except DesignError:
            missing.append("title: design not understood")

    cap, why = _read_json((cap_root / item.name if cap_root else item.folder) / "captions.json")
    if why is not None:
        missing.append(f"captions: {why}")
    description, occasion = _text(cap, "description"), _text(cap, "occasion")
    if cap is not None:
        missing += [
            f"captions: no {k}"
            for k, v in (("description", description), ("occasion", occasion))
            if v is None
        ]

    edit_dir = (edit_root / item.name) if edit_root is not None else item.folder
    edited_spec, spec_why = _read_json(edit_dir / "edited_specification.json")
    edit_text, text_why = _read_json(edit_dir / "editing_caption.json")
    edited = None
    if edited_spec is not None:
        try:
            edited = to_spec(from_spec(edited_spec))
        except SpecError:
            spec_why = _UNREADABLE
    forward = _text(edit_text, "editing_description_forward")
    reverse = _text(edit_text, "editing_description_reverse")
    if spec_why == _MISSING and text_why == _MISSING:
        missing.append("edit pair: no files")
    else:
        if spec_why is not None:
            missing.append(f"edited specification: {spec_why}")
        if text_why is not None:
            missing.append(f"edit caption: {text_why}")
        elif forward is None or reverse is None:
            missing.append("edit caption: no forward or reverse text")

    images: list[bytes | None] = []
    for view in ("front", "back"):
        p = item.folder / f"{item.name}_render_{view}.png"
        images.append(p.read_bytes() if p.is_file() else None)
    if None in images:
        if not render_missing:
            tally.skipped["no render"] += 1
            return None
        drawn = garment_images(pattern)
        for view, image in zip(("front", "back"), images, strict=True):
            if image is None:
                missing.append(f"render {view}: no file (stand-in drawn)")
        images = [images[0] or drawn.front, images[1] or drawn.back]
    split = None if splits is None else splits.get(item.name)
    if splits is not None and split is None:
        missing.append("split: not in the split file")

    tally.read += 1
    tally.captions += description is not None or occasion is not None
    tally.edits += edited is not None and forward is not None and reverse is not None
    tally.missing.update(missing)
    has_text = forward is not None or reverse is not None
    return GarmentSample(
        id=item.name,
        split=split or split_of(item.name),
        source="gcd",
        design=design,
        specification=to_spec(pattern),
        title=title,
        keywords=keywords,
        description=description,
        occasion=occasion,
        attributes=None,
        front_png=images[0],
        back_png=images[1],
        image_frame=None,  # GarmentCodeData's own renders: their camera, not ours
        edits=(
            {
                "rule": _text(edit_text, "rule"),
                "modification": None,
                "forward": forward,
                "reverse": reverse,
                "edited_design": None,
                "edited_specification": edited,
                "front_png": None,
                "back_png": None,
                "image_frame": None,
            },
        )
        if has_text or edited is not None
        else (),
    )


def _sha256_file(path: str | os.PathLike | None) -> str | None:
    if path is None:
        return None
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def write_gcd(
    root: str | os.PathLike,
    out: str | os.PathLike,
    captions: str | os.PathLike | None = None,
    editing: str | os.PathLike | None = None,
    split_file: str | os.PathLike | None = None,
    body: str = "default_body",
    render_missing: bool = True,
    shard_rows: int = DEFAULT_SHARD_ROWS,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[list[Path], GCDTally]:
    """Read GarmentCodeData (:func:`iter_gcd`) and write it to ``out`` as a dataset
    folder: split shards, the card ``README.md`` and the manifest ``build.json``
    (its arguments, the tally, each shard's size and SHA-256), like ``aipparel
    data build``. Every input is checked before anything is written, and the
    shards are moved into place only once all garments are read."""
    tally = GCDTally()
    rows = iter_gcd(
        root,
        captions=captions,
        editing=editing,
        split_file=split_file,
        body=body,
        render_missing=render_missing,
        tally=tally,
        progress=progress,
    )
    rows = _started(rows)  # the inputs' checks run here, before ``out`` is touched
    if tally.read == 0:
        if tally.found == 0:
            raise DatasetError(f"{root}: no garment folders ({BATCH_GLOB}/{body}/<name>) found")
        raise DatasetError(f"{root}: no garment could be read ({tally.summary()})")
    args: dict[str, Any] = {
        "source": "gcd",
        "body": body,
        "captions": captions is not None,
        "editing": editing is not None,
        "split_file_sha256": _sha256_file(split_file),
        "render_missing": render_missing,
        "image_size": DEFAULT_SIZE,
    }
    written = write_samples(rows, out, shard_rows, args=args, counts=tally.to_dict)
    return written, tally


def _started(rows: Iterator[GarmentSample]) -> Iterator[GarmentSample]:
    """``rows`` with its first item already read (so its argument checks have run)."""
    first = next(rows, None)

    def chain() -> Iterator[GarmentSample]:
        if first is not None:
            yield first
            yield from rows

    return chain()
