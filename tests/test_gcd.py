"""The GarmentCodeData + GCD-MM loader, on a tree this test writes from reference patterns."""

from __future__ import annotations

import io
import json

import pytest
import yaml
from PIL import Image

from aipparel.data.dataset import DatasetError, read_dataset, split_of, write_samples
from aipparel.data.gcd import GCDTally, find_garments, iter_gcd, read_split_file
from aipparel.data.rules import traits
from aipparel.garments import DesignSpace
from aipparel.pattern import from_spec, to_spec

pytestmark = pytest.mark.reference


def _png(colour: tuple[int, int, int]) -> bytes:
    buf = io.BytesIO()
    Image.new("RGB", (40, 40), colour).save(buf, format="PNG")
    return buf.getvalue()


@pytest.fixture(scope="module")
def gcd_tree(reference_records, tmp_path_factory):
    """Two batches of GarmentCodeData with GCD-MM annotations beside them:

    - garment 0..5 in garments_5000_0 / _1, each with spec, design and renders;
    - captions for all but garment 1; edits for garments 0, 2 and 3;
    - garment 4 has only the ``_specification_shifted.json`` file and no back render;
    - a folder without any specification (skipped).
    """
    root = tmp_path_factory.mktemp("gcd")
    recs = reference_records[:6]
    caps, edits = root / "captions", root / "editing"
    for i, rec in enumerate(recs):
        name = rec["id"]
        folder = root / f"garments_5000_{i % 2}" / "default_body" / name
        folder.mkdir(parents=True)
        spec_name = "_specification_shifted.json" if i == 4 else "_specification.json"
        (folder / f"{name}{spec_name}").write_text(json.dumps(rec["specification"]))
        (folder / f"{name}_design_params.yaml").write_text(
            yaml.safe_dump({"design": rec["design"]})
        )
        (folder / f"{name}_render_front.png").write_bytes(_png((200, 10 * i, 0)))
        if i != 4:
            (folder / f"{name}_render_back.png").write_bytes(_png((0, 10 * i, 200)))
        if i != 1:
            (caps / name).mkdir(parents=True)
            (caps / name / "captions.json").write_text(
                json.dumps({"description": f"garment {i} described", "occasion": f"occasion {i}"})
            )
        if i in (0, 2, 3):
            (edits / name).mkdir(parents=True)
            edited = reference_records[10 + i]["specification"]
            (edits / name / "edited_specification.json").write_text(json.dumps(edited))
            (edits / name / "editing_caption.json").write_text(
                json.dumps(
                    {
                        "editing_description_forward": f"make {i} longer",
                        "editing_description_reverse": f"make {i} shorter",
                    }
                )
            )
    (root / "garments_5000_1" / "default_body" / "rand_EMPTYEMPTY").mkdir()
    return root, recs


def test_finds_both_batches(gcd_tree):
    root, recs = gcd_tree
    items = find_garments(root)
    assert len(items) == 7
    assert {i.batch for i in items} == {"garments_5000_0", "garments_5000_1"}
    assert len(find_garments(root / "garments_5000_0")) == 3


def test_rows_carry_the_files_and_annotations(gcd_tree, reference_records):
    root, recs = gcd_tree
    tally = GCDTally()
    rows = {
        r.id: r
        for r in iter_gcd(root, captions=root / "captions", editing=root / "editing", tally=tally)
    }
    assert set(rows) == {r["id"] for r in recs}
    assert tally.read == 6 and tally.captions == 5 and tally.edits == 3
    assert tally.skipped == {"no specification file": 1}
    space = DesignSpace.default()
    for i, rec in enumerate(recs):
        row = rows[rec["id"]]
        assert row.source == "gcd" and row.split == split_of(rec["id"])
        assert row.specification == to_spec(from_spec(rec["specification"]))
        assert row.design == space.to_values(rec["design"])
        title, found, _ = traits(rec["design"])
        assert row.title == title and row.keywords == tuple(t.keyword for t in found)
        if i == 1:
            assert row.description == "" and row.occasion == ""
        else:
            assert row.description == f"garment {i} described" and row.occasion == f"occasion {i}"
        if i in (0, 2, 3):
            assert row.has_edit
            assert row.edit_forward == f"make {i} longer"
            assert row.edit_reverse == f"make {i} shorter"
            edited = reference_records[10 + i]["specification"]
            assert row.edited_specification == to_spec(from_spec(edited))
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
    root, recs = gcd_tree
    split_file = tmp_path / "split.json"
    names = [r["id"] for r in recs]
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
    rows = list(iter_gcd(root, captions=root / "captions", split_file=split_file))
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


def test_annotations_inside_the_garment_folders(gcd_tree, tmp_path):
    """With no annotation folders given, the files are looked for beside the pattern."""
    root, recs = gcd_tree
    rows = list(iter_gcd(root))
    assert all(r.description == "" and not r.has_edit for r in rows)


def test_bad_roots(tmp_path):
    with pytest.raises(DatasetError, match="not a folder"):
        list(iter_gcd(tmp_path / "nowhere"))
    bad = tmp_path / "split.json"
    bad.write_text('{"holdout": []}')
    with pytest.raises(DatasetError, match="holdout"):
        read_split_file(bad)
    assert list(iter_gcd(tmp_path)) == []
