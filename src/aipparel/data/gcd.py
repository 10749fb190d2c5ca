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
texts). A garment missing an annotation gets empty text (captions) or no edit
pair (editing); one missing its pattern is skipped and counted. The split
comes from a split file (``{"train": [names], "val" or "validation": [...],
"test": [...]}``, entries either bare names or ``garments_5000_k/default_body/name``
paths) or else from :func:`aipparel.data.dataset.split_of`.
"""

from __future__ import annotations

import json
import os
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from aipparel.data.dataset import DatasetError, GarmentSample, split_of
from aipparel.data.images import garment_images
from aipparel.data.rules import traits
from aipparel.garments import DesignError, DesignSpace
from aipparel.pattern.errors import SpecError
from aipparel.pattern.spec import from_spec, to_spec

__all__ = ["GCDItem", "GCDTally", "find_garments", "iter_gcd", "read_split_file"]

BATCH_GLOB = "garments_5000_*"
_SPLIT_NAMES = {"train": "train", "val": "validation", "validation": "validation", "test": "test"}


@dataclass(frozen=True)
class GCDItem:
    """Where one garment of GarmentCodeData lives."""

    name: str
    folder: Path  # .../garments_5000_k/<body>/<name>
    batch: str  # garments_5000_k


@dataclass
class GCDTally:
    """What :func:`iter_gcd` found: garments read, skipped (by reason), and how many
    had each annotation."""

    read: int = 0
    skipped: Counter = field(default_factory=Counter)
    captions: int = 0
    edits: int = 0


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
    except (OSError, json.JSONDecodeError) as err:
        raise DatasetError(f"{path}: cannot read the split file: {err}") from None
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


def _read_json(path: Path) -> dict | None:
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError, UnicodeDecodeError):
        return None
    return data if isinstance(data, dict) else None


def _read_design(path: Path) -> dict | None:
    if not path.is_file():
        return None
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
        return DesignSpace.default().to_values(data)
    except (OSError, yaml.YAMLError, DesignError, UnicodeDecodeError):
        return None


def _spec_file(item: GCDItem) -> Path | None:
    for suffix in ("_specification.json", "_specification_shifted.json"):
        p = item.folder / f"{item.name}{suffix}"
        if p.is_file():
            return p
    return None


def iter_gcd(
    root: str | os.PathLike,
    captions: str | os.PathLike | None = None,
    editing: str | os.PathLike | None = None,
    split_file: str | os.PathLike | None = None,
    body: str = "default_body",
    render_missing: bool = True,
    tally: GCDTally | None = None,
) -> Iterator[GarmentSample]:
    """The garments under ``root`` with their GCD-MM annotations, as rows.

    ``captions`` / ``editing``: the annotation folders (each holding one folder
    per garment name); None looks for the files in the garment's own folder.
    The renders are GarmentCodeData's own PNG bytes; where one is missing, with
    ``render_missing``, this package's stand-in picture is drawn instead
    (:mod:`aipparel.data.images`), else the garment is skipped.
    """
    tally = tally if tally is not None else GCDTally()
    splits = read_split_file(split_file) if split_file is not None else {}
    cap_root = None if captions is None else Path(captions)
    edit_root = None if editing is None else Path(editing)
    for item in find_garments(root, body):
        spec_path = _spec_file(item)
        if spec_path is None:
            tally.skipped["no specification file"] += 1
            continue
        try:
            pattern = from_spec(_read_json(spec_path) or {})
        except SpecError:
            tally.skipped["unreadable specification"] += 1
            continue
        design = _read_design(item.folder / f"{item.name}_design_params.yaml")
        title, keywords = "", ()
        if design is not None:
            try:
                title, found, _ = traits(design)
                keywords = tuple(t.keyword for t in found)
            except DesignError:
                pass
        cap = _read_json((cap_root / item.name if cap_root else item.folder) / "captions.json")
        edit_dir = (edit_root / item.name) if edit_root is not None else item.folder
        edited_spec = _read_json(edit_dir / "edited_specification.json")
        edit_text = _read_json(edit_dir / "editing_caption.json")
        edited = None
        if edited_spec is not None and edit_text is not None:
            try:
                edited = to_spec(from_spec(edited_spec))
            except SpecError:
                edited = None
        images = []
        for view in ("front", "back"):
            p = item.folder / f"{item.name}_render_{view}.png"
            images.append(p.read_bytes() if p.is_file() else None)
        if None in images:
            if not render_missing:
                tally.skipped["no render"] += 1
                continue
            drawn = garment_images(pattern)
            images = [images[0] or drawn.front, images[1] or drawn.back]
        tally.read += 1
        tally.captions += cap is not None
        tally.edits += edited is not None
        has_edit = edited is not None
        yield GarmentSample(
            id=item.name,
            split=splits.get(item.name) or split_of(item.name),
            source="gcd",
            design=design,
            specification=to_spec(pattern),
            title=title,
            keywords=keywords,
            description=str((cap or {}).get("description", "")),
            occasion=str((cap or {}).get("occasion", "")),
            edit_rule=str(edit_text.get("rule")) if has_edit and edit_text.get("rule") else None,
            edit_modification=None,
            edit_forward=str(edit_text.get("editing_description_forward", ""))
            if has_edit
            else None,
            edit_reverse=str(edit_text.get("editing_description_reverse", ""))
            if has_edit
            else None,
            edited_design=None,
            edited_specification=edited,
            front_png=images[0],
            back_png=images[1],
        )
