"""The paper protocol computes what the authors' evaluator computes.

The 40 constructed cases of ``../shared/reference/aipparel_eval_cases`` carry,
per prediction / ground-truth pair, the seven figures the authors' public
evaluator returned for them (``official.json``; -1 where it leaves a figure
undefined). They were made by calling the evaluator on two files, so they are
checked under the ``file`` listing (each file's ``panel_order``): every figure
must come out the same, through the Python API and through ``aipparel evaluate
--protocol paper --match paper-file``; the split-level means follow the training
script's rule. The ``classes`` listing (the default, what the training script
hands the evaluator) differs only in how the panels are listed. The hand-made cases below pin the rules the 40 cases
do not reach (an empty prediction, a name missing from the ground truth, a
duplicated predicted stitch).
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import pytest
from typer.testing import CliRunner

from aipparel.cli import app
from aipparel.demo import flared_skirt
from aipparel.evaluate import compare, report
from aipparel.evaluate.paper import FIGURES, listed_panels, paper_figures
from aipparel.pattern.spec import Circle, Pattern, Stitch, load_pattern

runner = CliRunner()


def _close(got: float | None, want: float) -> bool:
    if want == -1.0:
        return got is None
    return got is not None and (abs(got - want) <= 1e-5 or abs(got - want) <= 1e-4 * abs(want))


@pytest.fixture(scope="module")
def cases(reference_dir: Path):
    root = reference_dir / "aipparel_eval_cases"
    official_path = root / "official.json"
    if not official_path.exists():
        pytest.skip(f"{official_path} not found: the shared reference folder is incomplete")
    official = json.loads(official_path.read_text(encoding="utf-8"))
    assert len(official) == 40
    return root, official


@pytest.mark.reference
def test_every_figure_of_the_40_cases(cases):
    root, official = cases
    wrong = []
    for case, want in sorted(official.items()):
        pred = load_pattern(root / "pred" / f"{case}.json")
        gt = load_pattern(root / "gt" / f"{case}.json")
        got = paper_figures(pred, gt, "file")
        for key in FIGURES:
            if not _close(getattr(got, key), want[key]):
                wrong.append(f"{case} {key}: {getattr(got, key)} != {want[key]}")
    assert not wrong, "\n".join(wrong)


@pytest.mark.reference
def test_the_protocol_differs_from_ours_where_the_readme_says(cases):
    """A shuffled panel order: the authors' #Edge Acc is by name (1.0), their
    edge_in_correct_acc by position; the project's name matching is untouched."""
    root, official = cases
    case = "ref__shuffle_order"
    pred, gt = (
        load_pattern(root / "pred" / f"{case}.json"),
        load_pattern(root / "gt" / f"{case}.json"),
    )
    paper = compare(pred, gt, "paper-file", protocol="paper")
    ours = compare(pred, gt, "name")
    assert paper.edge_acc == 1.0 and paper.edge_in_correct_acc == pytest.approx(0.2)
    assert paper.panel_l2 == pytest.approx(official[case]["panel_l2"], rel=1e-4)
    assert ours.panel_l2 == 0.0 and ours.transl_l2 == 0.0 and ours.stitch_acc == 1.0
    assert ours.edge_in_correct_acc == pytest.approx(0.2)  # position, in both protocols


@pytest.mark.reference
def test_cli_paper_protocol_and_split_means(cases, tmp_path):
    root, official = cases
    out = tmp_path / "report.json"
    result = runner.invoke(
        app,
        ["evaluate", "--pred", str(root / "pred"), "--gt", str(root / "gt"), "--protocol", "paper", "--match", "paper-file", "--out", str(out)],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "protocol: paper" in result.output
    rep = json.loads(out.read_text())
    assert rep["protocol"] == "paper" and rep["match"] == "paper-file"
    by_id = {s["id"]: s for s in rep["per_sample"]}
    assert set(by_id) == set(official)
    for case, want in official.items():
        for key in FIGURES:
            got = (
                float(by_id[case]["panel_count_correct"])
                if key == "panel_acc"
                else by_id[case][key]
            )
            assert _close(got, want[key]), (case, key)
    # the training script's rule: #Panel Acc over all, the rest where not -1
    for key in FIGURES:
        values = [w[key] for w in official.values()]
        if key != "panel_acc":
            values = [v for v in values if v != -1.0]
        assert rep["metrics"][key] == pytest.approx(sum(values) / len(values), rel=1e-4, abs=1e-6)
        assert rep["counts"].get(key, len(official)) == len(values)
    assert rep["metrics"]["accuracy"] == pytest.approx(
        rep["metrics"]["panel_acc"] * rep["metrics"]["edge_acc"]
    )
    # the default protocol says so too
    plain = runner.invoke(
        app, ["evaluate", "--pred", str(root / "pred"), "--gt", str(root / "gt"), "--json"]
    )
    assert plain.exit_code == 0
    assert json.loads(plain.output.strip().splitlines()[-1])["protocol"] == "project"


@pytest.mark.reference
def test_listed_by_class_as_the_training_script_does(cases, reference_dir):
    """The training script reads ground truths with the GarmentCodeData panel
    classifier and decodes predictions in token (class) order: the file's
    ``panel_order`` does not reach the evaluator. Shuffling or reversing it
    changes nothing then, while the file listing scores those cases 19-35 cm."""
    root, official = cases
    classes_path = reference_dir / "aipparel_outputs" / "panel_classes_garmentcodedata.json"
    if not classes_path.exists():
        pytest.skip(f"{classes_path} not found: the shared reference folder is incomplete")
    rank = {n: i for i, n in enumerate(json.loads(classes_path.read_text(encoding="utf-8")))}
    for base in ("ref", "coll", "out0", "out1"):
        gt = load_pattern(root / "gt" / f"{base}__identical.json")
        names = listed_panels(gt)
        assert names == sorted(gt.panels, key=rank.__getitem__)
        same = paper_figures(gt, gt)
        for change in ("shuffle_order", "reverse_order"):
            case = f"{base}__{change}"
            if case not in official:
                continue
            pred = load_pattern(root / "pred" / f"{case}.json")
            assert paper_figures(pred, gt) == same, case
            assert paper_figures(pred, gt, "file").panel_l2 == pytest.approx(
                official[case]["panel_l2"], rel=1e-4
            )
            assert official[case]["panel_l2"] > 1.0
    # the other 36 cases change one panel, not the order: both listings agree
    # wherever the file lists the panels as GarmentCode orders them
    agree = 0
    for case in official:
        if case.endswith(("shuffle_order", "reverse_order")):
            continue
        pred = load_pattern(root / "pred" / f"{case}.json")
        gt = load_pattern(root / "gt" / f"{case}.json")
        by_class, by_file = paper_figures(pred, gt), paper_figures(pred, gt, "file")
        assert by_class.panel_acc == by_file.panel_acc and by_class.edge_acc == by_file.edge_acc
        assert by_class.stitch_acc == by_file.stitch_acc
        agree += 1
    assert agree >= 30


# --------------------------------------------------------------------------- rules by hand


SKIRT = flared_skirt()


def test_identical_and_empty():
    f = paper_figures(SKIRT, SKIRT)
    assert (f.panel_acc, f.edge_acc, f.edge_in_correct_acc, f.stitch_acc) == (1.0, 1.0, 1.0, 1.0)
    assert f.panel_l2 == f.transl_l2 == f.rot_l2 == 0.0
    empty = paper_figures(Pattern({}), SKIRT)
    assert empty.panel_acc == 0.0 and all(
        getattr(empty, k) is None for k in FIGURES if k != "panel_acc"
    )
    # the split mean leaves the empty sample's #Edge Acc out, not as 0
    rep = report([compare(SKIRT, SKIRT, protocol="paper"), compare(Pattern({}), SKIRT, protocol="paper")], "paper", protocol="paper")  # fmt: skip
    assert rep["metrics"]["panel_acc"] == 0.5 and rep["metrics"]["edge_acc"] == 1.0


def test_edge_acc_by_name_over_listed_predicted_panels():
    names = listed_panels(SKIRT)
    first = SKIRT.panels[names[0]]
    renamed = replace(first, name="not_in_truth")
    panels = {("not_in_truth" if n == names[0] else n): (renamed if n == names[0] else p) for n, p in SKIRT.panels.items()}  # fmt: skip
    order = tuple("not_in_truth" if n == names[0] else n for n in names)
    pred = SKIRT.replace(panels=panels, panel_order=order, stitches=())
    f = paper_figures(pred, SKIRT, "file")
    assert f.edge_acc == pytest.approx((len(names) - 1) / len(names))
    assert f.edge_in_correct_acc == 1.0  # by position the renamed panel is still compared
    assert f.stitch_acc == 0.0
    # a panel the file's order does not list is not counted at all
    shorter = SKIRT.replace(panel_order=tuple(names[1:]))
    g = paper_figures(shorter, SKIRT, "file")
    assert g.panel_acc == 0.0 and g.edge_acc == 1.0
    # listed by class, the file's order plays no part
    assert paper_figures(shorter, SKIRT) == paper_figures(SKIRT, SKIRT)


def test_a_later_stitch_of_the_same_edge_replaces_the_earlier():
    s, other = SKIRT.stitches[0], SKIRT.stitches[1]
    clash = Stitch(s.a, other.b)  # after all others: s.a -> other.b, other.b -> s.a
    pred = SKIRT.replace(stitches=(*SKIRT.stitches, clash))
    n = len(SKIRT.stitches)
    # s is lost (its first side's partner was replaced); other survives, since
    # only its *first* side's partner is looked up, and that is untouched
    assert paper_figures(pred, SKIRT).stitch_acc == pytest.approx((n - 1) / n)
    # the reverse lookup: a stitch written the other way round still counts
    flipped = SKIRT.replace(stitches=tuple(Stitch(t.b, t.a) for t in SKIRT.stitches))
    assert paper_figures(flipped, SKIRT).stitch_acc == 1.0


def test_an_arc_narrower_than_its_chord_drops_panel_l2_only():
    name = listed_panels(SKIRT)[0]
    panel = SKIRT.panels[name]
    edge = panel.edges[0]
    bad = replace(edge, curvature=Circle(radius=0.01, large_arc=False, right=False))
    pred = SKIRT.replace(
        panels={**SKIRT.panels, name: replace(panel, edges=(bad, *panel.edges[1:]))}
    )
    f = paper_figures(pred, SKIRT)
    assert f.panel_l2 is None and f.transl_l2 == 0.0 and f.rot_l2 == 0.0
    assert not math.isnan(f.edge_acc)


def test_paper_protocol_refuses_a_matching_policy():
    with pytest.raises(ValueError, match="own matching"):
        compare(SKIRT, SKIRT, "hungarian", protocol="paper")


def test_cli_bad_protocol_and_match(tmp_path):
    SKIRT.save(tmp_path / "p" / "a.json")
    SKIRT.save(tmp_path / "g" / "a.json")
    base = ["evaluate", "--pred", str(tmp_path / "p"), "--gt", str(tmp_path / "g")]
    bad = runner.invoke(app, [*base, "--protocol", "nope"])
    assert bad.exit_code == 2 and "--protocol" in bad.stderr and "Traceback" not in bad.output
    both = runner.invoke(app, [*base, "--protocol", "paper", "--match", "hungarian"])
    assert both.exit_code == 2 and "--match" in both.stderr
    ok = runner.invoke(app, [*base, "--protocol", "paper"])
    assert ok.exit_code == 0 and "protocol: paper" in ok.output
    listed = runner.invoke(app, [*base, "--protocol", "paper", "--match", "paper-file", "--json"])
    assert listed.exit_code == 0
    assert json.loads(listed.output.strip().splitlines()[-1])["match"] == "paper-file"
    with pytest.raises(ValueError, match="unknown panel listing"):
        listed_panels(SKIRT, "placement")


def test_q_and_minus_q_are_one_rotation_in_both_protocols():
    """A full turn about x is no turn: its quaternion comes out as -identity."""
    name = listed_panels(SKIRT)[0]
    panel = SKIRT.panels[name]
    rx, ry, rz = panel.rotation
    turned = SKIRT.replace(panels={**SKIRT.panels, name: replace(panel, rotation=(rx + 360.0, ry, rz))})  # fmt: skip
    assert paper_figures(turned, SKIRT).rot_l2 == pytest.approx(0.0, abs=1e-12)
    assert compare(turned, SKIRT, "name").rot_l2 == pytest.approx(0.0, abs=1e-12)
