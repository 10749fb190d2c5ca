"""``aipparel evaluate`` end to end, and the metrics on the 1,500 reference patterns.

Folder mode (specification files matched by file stem) and JSON Lines mode
(matched by ``id``, gzip or not) through typer's ``CliRunner``, on the demo's
four-panel skirt; bad input gives one ``error:`` line on stderr and exit 2. The
reference tests skip when ``../shared/reference`` is absent.
"""

from __future__ import annotations

import gzip
import json
import random
from dataclasses import replace
from pathlib import Path

import pytest
from typer.testing import CliRunner

from aipparel.cli import app
from aipparel.demo import flared_skirt
from aipparel.evaluate import compare, report
from aipparel.evaluate.features import pattern_features
from aipparel.pattern.spec import Pattern, Stitch, StitchSide, load_pattern
from aipparel.pattern.validate import is_valid, validate

runner = CliRunner()
SKIRT = flared_skirt()


def shuffled_renamed(pattern: Pattern, rng: random.Random) -> Pattern:
    """The same garment with panels in a random order under meaningless names."""
    names = list(pattern.panels)
    rng.shuffle(names)
    new = {n: f"panel_{i}" for i, n in enumerate(names)}
    panels = {new[n]: replace(pattern.panels[n], name=new[n]) for n in names}

    def side(s: StitchSide) -> StitchSide:
        return StitchSide(new[s.panel], s.edge)

    stitches = tuple(Stitch(side(s.a), side(s.b), s.right_wrong) for s in pattern.stitches)
    order = list(panels)
    rng.shuffle(order)
    return pattern.replace(panels=panels, stitches=stitches, panel_order=tuple(order))


def shifted(pattern: Pattern, name: str, dz: float) -> Pattern:
    panel = pattern.panels[name]
    x, y, z = panel.translation
    return pattern.replace(
        panels={**pattern.panels, name: replace(panel, translation=(x, y, z + dz))}
    )


def run(*args: str):
    result = runner.invoke(app, ["evaluate", *args])
    assert "Traceback" not in result.output + result.stderr
    return result


def refused(result) -> str:
    """The one stderr line of a refusal (exit 2)."""
    assert result.exit_code == 2, result.output
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), lines
    return lines[0]


# --------------------------------------------------------------------------- folder mode


@pytest.fixture()
def folders(tmp_path) -> tuple[Path, Path]:
    """gt/{a,b,c,d}.json; pred/a.json identical, b.json a panel 3 cm back, c.json
    not JSON, d missing, e.json extra."""
    gt, pred = tmp_path / "gt", tmp_path / "pred"
    gt.mkdir()
    pred.mkdir()
    for name in "abcd":
        SKIRT.save(gt / f"{name}.json")
    SKIRT.save(pred / "a.json")
    shifted(SKIRT, "skirt_front", 3.0).save(pred / "b.json")
    (pred / "c.json").write_text("{not json", encoding="utf-8")
    SKIRT.save(pred / "e.json")
    return pred, gt


def test_folder_mode_json(folders):
    pred, gt = folders
    result = run("--pred", str(pred), "--gt", str(gt), "--json")
    assert result.exit_code == 0, result.output
    r = json.loads(result.output)
    assert r["match"] == "name" and r["samples"] == 4
    assert r["failures"] == {"empty": 0, "undecodable": 1, "missing": 1}
    assert r["extra_predictions"] == 1
    m, c = r["metrics"], r["counts"]
    assert m["panel_acc"] == 0.5 and m["edge_acc"] == 0.5 and m["accuracy"] == 0.25
    assert m["validity"] == 0.5
    # b: one panel of four 3 cm off, a: none -> (3/4 + 0) / 2
    assert m["transl_l2"] == pytest.approx(3 / 8) and c["transl_l2"] == 2
    assert m["panel_l2"] == 0.0 and m["stitch_acc"] == 1.0
    assert m["num_panels_accuracy"] == m["panel_acc"] and m["translation_l2"] == m["transl_l2"]
    by_id = {s["id"]: s for s in r["per_sample"]}
    assert by_id["c"]["status"] == "undecodable" and "c.json" in by_id["c"]["reason"]
    assert by_id["d"]["status"] == "missing"


def test_folder_mode_table_and_out_file(folders, tmp_path):
    pred, gt = folders
    out = tmp_path / "reports" / "eval.json"
    result = run("--pred", str(pred), "--gt", str(gt), "--match", "hungarian", "--out", str(out))
    assert result.exit_code == 0, result.output
    assert "panel matching: hungarian" in result.output
    assert "#Panel Acc" in result.output and "Panel L2 (cm)" in result.output
    assert f"wrote {out}" in result.output
    saved = json.loads(out.read_text())
    assert saved["match"] == "hungarian" and saved["samples"] == 4
    assert not list(out.parent.glob(".*tmp*"))  # the temporary file is gone


@pytest.mark.parametrize("match", ["name", "position", "hungarian"])
def test_self_evaluation_is_perfect_under_each_policy(tmp_path, match):
    gt = tmp_path / "gt"
    gt.mkdir()
    SKIRT.save(gt / "skirt.json")
    r = json.loads(run("--pred", str(gt), "--gt", str(gt), "--match", match, "--json").output)
    m = r["metrics"]
    assert r["match"] == match
    assert (m["accuracy"], m["stitch_acc"], m["stitch_f1"], m["validity"]) == (1.0, 1.0, 1.0, 1.0)
    assert (m["panel_l2"], m["rot_l2"], m["transl_l2"]) == (0.0, 0.0, 0.0)


# --------------------------------------------------------------------------- JSON Lines mode


def test_jsonl_mode_with_tasks_gzip_and_pattern_forms(tmp_path):
    gt = tmp_path / "gt.jsonl.gz"
    rows = [
        {"id": "s1", "task": "image", "garment_type": "skirt", "specification": SKIRT.to_spec()},
        {"id": "s2", "task": "text", "garment_type": "skirt", "specification": SKIRT.to_spec()},
        {"id": "s3", "task": "text", "specification": SKIRT.to_spec()},
    ]
    with gzip.open(gt, "wt", encoding="utf-8") as f:
        f.writelines(json.dumps(row) + "\n" for row in rows)
    spec = SKIRT.to_spec()
    pred = tmp_path / "pred.jsonl"
    pred.write_text(
        json.dumps({"id": "s1", "pattern": spec["pattern"]})  # a bare pattern body
        + "\n\n"
        + json.dumps({"id": "s2", "specification": json.dumps(spec)})  # JSON text
        + "\n"
        + json.dumps({"id": "s3", "specification": {"pattern": {"panels": {"x": 1}}}})
        + "\n",
        encoding="utf-8",
    )
    result = run("--pred", str(pred), "--gt", str(gt), "--json")
    assert result.exit_code == 0, result.output
    r = json.loads(result.output)
    assert r["samples"] == 3 and r["failures"]["undecodable"] == 1
    assert r["metrics"]["panel_acc"] == pytest.approx(2 / 3)
    assert r["by_task"]["image"]["metrics"]["accuracy"] == 1.0
    assert r["by_task"]["text"]["metrics"]["panel_acc"] == 0.5
    assert set(r["by_garment_type"]) == {"skirt", "(none)"}
    bad = next(s for s in r["per_sample"] if s["id"] == "s3")
    assert "panels.x" in bad["reason"]
    table = run("--pred", str(pred), "--gt", str(gt)).output
    assert "task" in table and "garment type" in table and "image" in table


def test_garment_type_from_garmentcode_design(tmp_path):
    gt = tmp_path / "gt.jsonl"
    design = {"meta": {"upper": {"v": "Shirt"}, "bottom": {"v": "Pants"}, "wb": {"v": None}}}
    gt.write_text(json.dumps({"id": "g", "design": design, "specification": SKIRT.to_spec()}))
    r = json.loads(run("--pred", str(gt), "--gt", str(gt), "--json").output)
    assert list(r["by_garment_type"]) == ["Shirt+Pants"]


# --------------------------------------------------------------------------- bad input


def test_missing_folder(tmp_path):
    line = refused(run("--pred", str(tmp_path / "nope"), "--gt", str(tmp_path / "nope")))
    assert "nope" in line and "not found" in line


def test_unknown_policy(folders):
    pred, gt = folders
    assert "--match" in refused(run("--pred", str(pred), "--gt", str(gt), "--match", "slots"))


def test_broken_jsonl_line(tmp_path):
    gt = tmp_path / "gt.jsonl"
    gt.write_text(json.dumps({"id": "a", "specification": SKIRT.to_spec()}) + "\n{oops\n")
    line = refused(run("--pred", str(gt), "--gt", str(gt)))
    assert f"{gt}: line 2: invalid JSON" in line


@pytest.mark.parametrize(
    "row, expected",
    [
        ({"specification": {}}, "line 1.id: missing"),
        ([1, 2], "line 1: expected a JSON object"),
        ({"id": "a"}, "no 'specification' or 'pattern' field"),
    ],
)
def test_bad_ground_truth_lines(tmp_path, row, expected):
    gt = tmp_path / "gt.jsonl"
    gt.write_text(json.dumps(row) + "\n")
    assert expected in refused(run("--pred", str(gt), "--gt", str(gt)))


def test_repeated_id(tmp_path):
    gt = tmp_path / "gt.jsonl"
    row = json.dumps({"id": "a", "specification": SKIRT.to_spec()})
    gt.write_text(row + "\n" + row + "\n")
    assert "repeats an earlier line" in refused(run("--pred", str(gt), "--gt", str(gt)))


def test_unreadable_ground_truth_file_names_its_path(folders):
    pred, gt = folders
    spec = SKIRT.to_spec()
    spec["pattern"]["panels"]["skirt_front"]["edges"][0]["endpoints"] = [0, 9]
    (gt / "b.json").write_text(json.dumps(spec))
    line = refused(run("--pred", str(pred), "--gt", str(gt)))
    assert "b.json" in line and "skirt_front.edges[0].endpoints[1]" in line


def test_single_specification_file_and_empty_ground_truth(tmp_path):
    spec = SKIRT.save(tmp_path / "one.json")
    assert "folder of them" in refused(run("--pred", str(spec), "--gt", str(spec)))
    empty = tmp_path / "empty"
    empty.mkdir()
    assert "no ground-truth patterns" in refused(run("--pred", str(empty), "--gt", str(empty)))


def test_bad_out_file(folders, tmp_path):
    pred, gt = folders
    assert ".json" in refused(
        run("--pred", str(pred), "--gt", str(gt), "--out", str(tmp_path / "r.txt"))
    )
    (tmp_path / "dir.json").mkdir()
    line = refused(run("--pred", str(pred), "--gt", str(gt), "--out", str(tmp_path / "dir.json")))
    assert "cannot write" in line


# --------------------------------------------------------------------------- the reference patterns

POLICY_NAMES = ("name", "position", "hungarian")


@pytest.fixture(scope="module")
def reference_patterns(reference_records) -> list[tuple[Pattern, bool, dict]]:
    """(pattern, validity, panel features) of each of the 1,500 reference patterns."""
    out = []
    for record in reference_records:
        pattern = load_pattern(record["specification"])
        out.append((pattern, is_valid(validate(pattern)), pattern_features(pattern)))
    return out


@pytest.mark.reference
def test_reference_self_evaluation_is_perfect(reference_patterns):
    assert len(reference_patterns) == 1500
    for match in POLICY_NAMES:
        samples = [compare(p, p, match, valid=v, features=(f, f)) for p, v, f in reference_patterns]
        r = report(samples, match)
        m, c = r["metrics"], r["counts"]
        assert (m["panel_acc"], m["edge_acc"], m["accuracy"], m["validity"]) == (1, 1, 1, 1), match
        assert (m["panel_l2"], m["rot_l2"], m["transl_l2"]) == (0, 0, 0), match
        assert (m["stitch_acc"], m["stitch_precision"], m["stitch_f1"]) == (1, 1, 1), match
        assert c["panel_l2"] == c["stitch_acc"] == 1500 and c["panel_l2_excluded_pairs"] == 0


@pytest.mark.reference
def test_reference_shuffled_renamed_copy(reference_patterns):
    """Panels shuffled and renamed: the Hungarian matching finds them again; names
    match nothing."""
    rng = random.Random(4)
    pairs = []
    for p, v, f in reference_patterns:
        q = shuffled_renamed(p, rng)
        pairs.append((q, p, v, (pattern_features(q), f)))
    h = [compare(q, p, "hungarian", valid=v, features=fs) for q, p, v, fs in pairs]
    h = report(h, "hungarian")["metrics"]
    assert h["panel_acc"] == 1.0 and h["edge_acc"] >= 0.99 and h["stitch_acc"] >= 0.99
    assert h["panel_l2"] < 0.1 and h["transl_l2"] < 0.5 and h["rot_l2"] < 0.01
    n = [compare(q, p, "name", valid=v, features=fs) for q, p, v, fs in pairs]
    n = report(n, "name")["metrics"]
    assert n["edge_acc"] == 0.0 and n["stitch_acc"] == 0.0 and n["panel_l2"] is None


@pytest.mark.reference
def test_reference_jsonl_through_the_cli(reference_dir, tmp_path):
    """The reference file itself as ground truth (garment types from ``design``),
    against the first 100 of its patterns as a folder of predictions."""
    src = reference_dir / "garmentcode" / "patterns.jsonl.gz"
    pred = tmp_path / "pred"
    pred.mkdir()
    with gzip.open(src, "rt", encoding="utf-8") as f:
        for _, line in zip(range(100), f, strict=False):
            row = json.loads(line)
            (pred / f"{row['id']}.json").write_text(json.dumps(row["specification"]))
    gt = tmp_path / "gt.jsonl.gz"
    with gzip.open(src, "rt", encoding="utf-8") as f, gzip.open(gt, "wt", encoding="utf-8") as g:
        g.writelines(line for _, line in zip(range(150), f, strict=False))
    result = run("--pred", str(pred), "--gt", str(gt), "--json")
    assert result.exit_code == 0, result.output
    r = json.loads(result.output)
    assert r["samples"] == 150 and r["failures"]["missing"] == 50
    assert r["metrics"]["panel_acc"] == pytest.approx(100 / 150)
    assert r["metrics"]["panel_l2"] == 0.0 and r["counts"]["panel_l2"] == 100
    assert "Shirt" in r["by_garment_type"] or "FittedShirt" in r["by_garment_type"]
