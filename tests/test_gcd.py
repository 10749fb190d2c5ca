"""The GarmentCodeData + GCD-MM loader, on small fake trees this test writes.

The garments are skirts made by this package's builder (milliseconds each), laid
out as GarmentCodeData and GCD-MM lay theirs out; nothing here needs the shared
reference folder.
"""

from __future__ import annotations

import io
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image

from aipparel.data.dataset import DatasetError, read_dataset, split_of, write_samples
from aipparel.data.gcd import GCDTally, find_garments, iter_gcd, read_split_file, write_gcd
from aipparel.data.rules import traits
from aipparel.garments import DesignSpace, GarmentError, build, sample
from aipparel.pattern import from_spec, to_spec

CLI = [sys.executable, "-c", "from aipparel.cli import main; main()"]


def _png(colour: tuple[int, int, int]) -> bytes:
    buf = io.BytesIO()
    Image.new("RGB", (40, 40), colour).save(buf, format="PNG")
    return buf.getvalue()


def _skirts(n: int) -> list[tuple[dict, dict]]:
    """``n`` (design, specification) pairs of skirts without a top."""
    d = DesignSpace.default().to_dict()
    d["design"]["meta"]["upper"]["default_prob"] = 1.0
    d["design"]["meta"]["bottom"] = {
        "v": "PencilSkirt",
        "range": ["SkirtCircle", "PencilSkirt"],
        "type": "select",
    }
    space = DesignSpace.from_dict(d)
    rng = np.random.default_rng(7)
    out = []
    while len(out) < n:
        design = sample(space, rng)
        try:
            out.append((design, to_spec(build(design))))
        except GarmentError:
            continue
    return out


@pytest.fixture(scope="module")
def garments() -> list[tuple[dict, dict]]:
    return _skirts(14)


def _names(n: int) -> list[str]:
    return [f"rand_GARMENT{i:04d}" for i in range(n)]


def _write_garment(root: Path, batch: int, name: str, design, spec, *, shifted=False) -> Path:
    folder = root / f"garments_5000_{batch}" / "default_body" / name
    folder.mkdir(parents=True)
    spec_name = "_specification_shifted.json" if shifted else "_specification.json"
    (folder / f"{name}{spec_name}").write_text(json.dumps(spec))
    if design is not None:
        full = DesignSpace.default().to_full(design)
        (folder / f"{name}_design_params.yaml").write_text(yaml.safe_dump({"design": full}))
    return folder


def _write_caption(caps: Path, name: str, i: int) -> None:
    (caps / name).mkdir(parents=True, exist_ok=True)
    (caps / name / "captions.json").write_text(
        json.dumps({"description": f"garment {i} described", "occasion": f"occasion {i}"})
    )


def _write_edit(edits: Path, name: str, i: int, spec=None, caption=True) -> None:
    (edits / name).mkdir(parents=True, exist_ok=True)
    if spec is not None:
        (edits / name / "edited_specification.json").write_text(json.dumps(spec))
    if caption:
        (edits / name / "editing_caption.json").write_text(
            json.dumps(
                {
                    "editing_description_forward": f"make {i} longer",
                    "editing_description_reverse": f"make {i} shorter",
                }
            )
        )


@pytest.fixture(scope="module")
def gcd_tree(garments, tmp_path_factory):
    """Two batches of GarmentCodeData with GCD-MM annotations beside them:

    - garments 0..5 in garments_5000_0 / _1, each with spec, design and renders;
    - captions for all but garment 1; edits for garments 0, 2 and 3;
    - garment 4 has only the ``_specification_shifted.json`` file and no back render;
    - a folder without any specification (skipped).
    """
    root = tmp_path_factory.mktemp("gcd")
    caps, edits = root / "captions", root / "editing"
    names = _names(6)
    for i, (design, spec) in enumerate(garments[:6]):
        folder = _write_garment(root, i % 2, names[i], design, spec, shifted=i == 4)
        (folder / f"{names[i]}_render_front.png").write_bytes(_png((200, 10 * i, 0)))
        if i != 4:
            (folder / f"{names[i]}_render_back.png").write_bytes(_png((0, 10 * i, 200)))
        if i != 1:
            _write_caption(caps, names[i], i)
        if i in (0, 2, 3):
            _write_edit(edits, names[i], i, garments[10 + i // 2][1])
    (root / "garments_5000_1" / "default_body" / "rand_EMPTYEMPTY").mkdir()
    return root, names


def test_finds_both_batches(gcd_tree):
    root, _ = gcd_tree
    items = find_garments(root)
    assert len(items) == 7
    assert {i.batch for i in items} == {"garments_5000_0", "garments_5000_1"}
    assert len(find_garments(root / "garments_5000_0")) == 3


def test_rows_carry_the_files_and_annotations(gcd_tree, garments):
    root, names = gcd_tree
    tally = GCDTally()
    rows = {
        r.id: r
        for r in iter_gcd(root, captions=root / "captions", editing=root / "editing", tally=tally)
    }
    assert set(rows) == set(names)
    assert tally.found == 7 and tally.read == 6 and tally.captions == 5 and tally.edits == 3
    assert tally.skipped == {"no specification file": 1}
    assert tally.missing == {
        "captions: no file": 1,
        "edit pair: no files": 3,
        "render back: no file (stand-in drawn)": 1,
    }
    space = DesignSpace.default()
    for i, (design, spec) in enumerate(garments[:6]):
        row = rows[names[i]]
        assert row.source == "gcd" and row.split == split_of(names[i])
        assert row.specification == to_spec(from_spec(spec))
        assert row.design == space.to_values(design)
        title, found, _ = traits(design)
        assert row.title == title and row.keywords == tuple(t.keyword for t in found)
        if i == 1:  # no captions: null, not empty text
            assert row.description is None and row.occasion is None
        else:
            assert row.description == f"garment {i} described" and row.occasion == f"occasion {i}"
        if i in (0, 2, 3):
            assert row.has_edit
            assert row.edit_forward == f"make {i} longer"
            assert row.edit_reverse == f"make {i} shorter"
            assert row.edited_specification == to_spec(from_spec(garments[10 + i // 2][1]))
        else:
            assert not row.has_edit and row.edit_forward is None
        front = Image.open(io.BytesIO(row.front_png)).convert("RGB")
        assert front.size == (40, 40) and front.getpixel((5, 5)) == (200, 10 * i, 0)
        back = Image.open(io.BytesIO(row.back_png))
        if i == 4:  # no back render: this package's stand-in picture
            assert back.size == (256, 256)
        else:
            assert back.convert("RGB").getpixel((5, 5)) == (0, 10 * i, 200)


def test_split_file_and_round_trip_through_shards(gcd_tree, tmp_path):
    root, names = gcd_tree
    split_file = tmp_path / "split.json"
    split_file.write_text(
        json.dumps(
            {
                "train": [f"garments_5000_0/default_body/{names[0]}", names[1], names[2]],
                "val": [names[3]],
                "test": [names[4], names[5]],
            }
        )
    )
    assert read_split_file(split_file)[names[3]] == "validation"
    tally = GCDTally()
    rows = list(iter_gcd(root, captions=root / "captions", split_file=split_file, tally=tally))
    assert "split: not in the split file" not in tally.missing
    by_id = {r.id: r.split for r in rows}
    assert by_id == dict(zip(names, ["train"] * 3 + ["validation"] + ["test"] * 2, strict=True))
    written = write_samples(rows, tmp_path / "out")
    assert sorted(p.name for p in written) == [
        "test-00000-of-00001.parquet",
        "train-00000-of-00001.parquet",
        "validation-00000-of-00001.parquet",
    ]
    back = {r.id: r for r in read_dataset(tmp_path / "out")}
    assert back == {r.id: r for r in rows}
    assert (tmp_path / "out" / "README.md").is_file()
    assert (tmp_path / "out" / "build.json").is_file()
    assert not (tmp_path / "out" / ".writing").exists()


def test_annotations_inside_the_garment_folders(gcd_tree):
    """With no annotation folders given, the files are looked for beside the pattern."""
    root, _ = gcd_tree
    tally = GCDTally()
    rows = list(iter_gcd(root, tally=tally))
    assert all(r.description is None and not r.has_edit for r in rows)
    assert tally.missing["captions: no file"] == 6 and tally.missing["edit pair: no files"] == 6


# --------------------------------------------------------------------------- what is missing


@pytest.fixture()
def patchy_tree(garments, tmp_path):
    """One batch, each garment missing something:

    0 complete; 1 no design file; 2 an unreadable design file; 3 unreadable
    captions; 4 an edited pattern without its caption; 5 an edit caption without
    its edited pattern; 6 captions without an occasion; 7 an edit caption without
    the reverse text; 8 an unreadable specification (skipped).
    """
    root = tmp_path / "gcd"
    caps, edits = tmp_path / "captions", tmp_path / "editing"
    caps.mkdir()
    edits.mkdir()
    names = _names(9)
    for i, name in enumerate(names):
        design, spec = garments[i]
        folder = _write_garment(root, 0, name, None if i == 1 else design, spec)
        for view in ("front", "back"):
            (folder / f"{name}_render_{view}.png").write_bytes(_png((i, i, i)))
        _write_caption(caps, name, i)
        _write_edit(edits, name, i, garments[13][1], caption=i != 4)
    (
        root / "garments_5000_0/default_body" / names[2] / f"{names[2]}_design_params.yaml"
    ).write_text("design: [unclosed\n")
    (caps / names[3] / "captions.json").write_text("{not json")
    (edits / names[5] / "edited_specification.json").unlink()
    (caps / names[6] / "captions.json").write_text(json.dumps({"description": "only this"}))
    (edits / names[7] / "editing_caption.json").write_text(
        json.dumps({"editing_description_forward": "longer"})
    )
    folder8 = root / "garments_5000_0/default_body" / names[8]
    (folder8 / f"{names[8]}_specification.json").write_text('{"pattern": 3}')
    return root, caps, edits, names


def test_missing_parts_are_null_and_counted(patchy_tree, garments):
    root, caps, edits, names = patchy_tree
    tally = GCDTally()
    rows = {r.id: r for r in iter_gcd(root, captions=caps, editing=edits, tally=tally)}
    assert set(rows) == set(names[:8])
    assert tally.skipped == {"unreadable specification": 1}
    assert tally.missing == {
        "design: no file": 1,
        "design: unreadable": 1,
        "captions: unreadable": 1,
        "captions: no occasion": 1,
        "edit caption: no file": 1,
        "edited specification: no file": 1,
        "edit caption: no forward or reverse text": 1,
    }
    assert tally.read == 8 and tally.edits == 5 and tally.captions == 7
    full = rows[names[0]]
    assert full.title and full.description and full.has_edit
    for i in (1, 2):  # no design: no design, no title (never an empty string)
        assert rows[names[i]].design is None and rows[names[i]].title is None
        assert rows[names[i]].keywords == ()
    assert rows[names[3]].description is None and rows[names[3]].occasion is None
    kept = rows[names[4]]  # the edited pattern is kept, its instructions null
    assert kept.edited_specification == to_spec(from_spec(garments[13][1]))
    assert kept.edit_forward is None and kept.edit_reverse is None and not kept.has_edit
    text_only = rows[names[5]]
    assert text_only.edited_specification is None and text_only.edit_forward == "make 5 longer"
    assert rows[names[6]].description == "only this" and rows[names[6]].occasion is None
    assert rows[names[7]].edit_forward == "longer" and rows[names[7]].edit_reverse is None
    assert "missing:" in tally.summary() and "design: no file 1" in tally.summary()


def test_write_gcd_writes_shards_card_and_manifest(patchy_tree, tmp_path):
    root, caps, edits, names = patchy_tree
    out = tmp_path / "out"
    seen = []
    written, tally = write_gcd(
        root, out, captions=caps, editing=edits, progress=lambda d, t: seen.append((d, t))
    )
    assert seen[-1] == (9, 9)
    rows = {r.id: r for r in read_dataset(out)}
    assert len(rows) == 8 and rows[names[1]].title is None and rows[names[3]].description is None
    manifest = json.loads((out / "build.json").read_text())
    assert manifest["args"]["source"] == "gcd" and manifest["rows"] == 8
    assert manifest["found"] == 9 and manifest["skipped"] == {"unreadable specification": 1}
    assert manifest["missing"] == dict(sorted(tally.missing.items()))
    assert sum(s["rows"] for s in manifest["shards"]) == 8
    assert sorted(s["path"] for s in manifest["shards"]) == sorted(
        f"data/{p.name}" for p in written
    )
    card = (out / "README.md").read_text()
    assert "GarmentCodeData" in card and "9 garment folders were found and 8 read" in card
    assert "| design: no file | 1 |" in card
    assert str(tmp_path) not in card and str(tmp_path) not in json.dumps(manifest)
    assert not (out / ".writing").exists()


def test_a_failure_while_reading_leaves_the_previous_dataset(patchy_tree, tmp_path):
    root, caps, edits, _ = patchy_tree
    out = tmp_path / "out"
    write_gcd(root, out, captions=caps, editing=edits)
    before = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}

    def failing():
        yield from iter_gcd(root, captions=caps, editing=edits)
        raise DatasetError("something broke half-way")

    with pytest.raises(DatasetError, match="half-way"):
        write_samples(failing(), out)
    after = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    assert after == before
    fresh = tmp_path / "fresh"
    with pytest.raises(DatasetError, match="half-way"):
        write_samples(failing(), fresh)
    assert not fresh.exists()


def test_bad_roots(tmp_path):
    with pytest.raises(DatasetError, match="not a folder"):
        list(iter_gcd(tmp_path / "nowhere"))
    bad = tmp_path / "split.json"
    bad.write_text('{"holdout": []}')
    with pytest.raises(DatasetError, match="holdout"):
        read_split_file(bad)
    assert list(iter_gcd(tmp_path)) == []
    with pytest.raises(DatasetError, match="no garment folders"):
        write_gcd(tmp_path, tmp_path / "out")
    assert not (tmp_path / "out").exists()
    with pytest.raises(DatasetError, match="captions: not a folder"):
        list(iter_gcd(tmp_path, captions=tmp_path / "nope"))


# --------------------------------------------------------------------------- the command line


def _cli(*args, cwd=None):
    return subprocess.run([*CLI, *args], capture_output=True, text=True, cwd=cwd, timeout=300)


def test_cli_data_gcd(patchy_tree, tmp_path):
    root, caps, edits, _ = patchy_tree
    split = tmp_path / "split.json"
    split.write_text(json.dumps({"train": _names(4), "val": _names(6)[4:], "test": []}))
    out = tmp_path / "out"
    args = ["data", "gcd", str(root), "--captions", str(caps), "--editing", str(edits)]
    res = _cli(*args, "--split-file", str(split), "--out", str(out))
    assert res.returncode == 0, res.stderr
    lines = res.stdout.strip().splitlines()
    assert lines[0].startswith("wrote 8 garments in ") and str(out) in lines[0]
    assert lines[1].startswith("read 8 of 9 garments (7 with captions, 5 with an edit pair)")
    assert "skipped: unreadable specification 1" in lines[1]
    assert "split: not in the split file 2" in lines[1]
    assert {r.split for r in read_dataset(out)} == {"train", "validation"}
    assert (out / "README.md").is_file() and (out / "build.json").is_file()
    again = _cli(*args, "--out", str(out))
    assert again.returncode == 2 and "--overwrite" in again.stderr
    replaced = _cli(*args, "--out", str(out), "--overwrite")
    assert replaced.returncode == 0, replaced.stderr


@pytest.mark.parametrize(
    "extra, message",
    [
        (["ROOT_MISSING"], "nowhere: not a folder"),
        (["--split-file", "bad.json"], "bad.json: cannot read the split file: invalid JSON"),
        (["--split-file", "gone.json"], "gone.json: cannot read the split file: file not found"),
        (["--captions", "gone"], "gone: captions: not a folder"),
        (["--shard-rows", "0"], "--shard-rows"),
    ],
)
def test_cli_data_gcd_bad_input(patchy_tree, tmp_path, extra, message):
    root, *_ = patchy_tree
    (tmp_path / "bad.json").write_text("{oops")
    if extra == ["ROOT_MISSING"]:
        args, extra = ["data", "gcd", "nowhere"], []
    else:
        args = ["data", "gcd", str(root)]
    res = _cli(*args, *extra, "--out", "out", cwd=tmp_path)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and message in lines[0], res.stderr
    assert "Traceback" not in res.stderr
    assert not (tmp_path / "out").exists()
