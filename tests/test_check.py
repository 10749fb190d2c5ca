"""The data checker (aipparel.data.check): claims read from texts and judged
against the pattern alone, the language figures, and ``aipparel data check``
on a tiny build."""

from __future__ import annotations

import json
import shutil
from dataclasses import replace
from pathlib import Path

import pytest
from typer.testing import CliRunner

from aipparel.cli import app
from aipparel.data.check import (
    check_dataset,
    check_sample,
    check_text,
    claims,
    garment_facts,
    language_stats,
    report_markdown,
    summarize,
)
from aipparel.data.dataset import build_dataset, make_sample, read_dataset, write_samples
from aipparel.garments import DesignSpace, build

SPACE = DesignSpace.default()
runner = CliRunner()


def design(changes: dict[str, object]) -> dict:
    """The default design (values form) with a few dotted-path values changed."""
    return SPACE.to_values(changes)


#: garments the claims are judged against, built from designs
GARMENTS = {
    "floor-length skirt": {
        "meta.bottom": "SkirtCircle",
        "meta.wb": "FittedWB",
        "waistband.width": 0.4,
        "flare-skirt.length": 0.95,
    },
    "short-sleeved top": {"meta.upper": "Shirt", "sleeve.sleeveless": False, "sleeve.length": 0.45},
    "four godets": {"meta.bottom": "GodetSkirt", "godet-skirt.num_inserts": 4},
    "sleeveless mini dress": {
        "meta.upper": "FittedShirt",
        "meta.bottom": "SkirtCircle",
        "flare-skirt.length": 0.0,
    },
    "hooded top": {
        "meta.upper": "Shirt",
        "sleeve.sleeveless": False,
        "sleeve.length": 1.0,
        "collar.component.style": "Hood2Panels",
    },
    "asymmetric top": {
        "meta.upper": "Shirt",
        "left.enable_asym": True,
        "left.collar.f_collar": "VNeckHalf",
        "sleeve.sleeveless": False,
        "sleeve.length": 0.3,
        "left.sleeve.sleeveless": False,
        "left.sleeve.length": 1.0,
    },
    "one-sleeve top": {
        "meta.upper": "Shirt",
        "left.enable_asym": True,
        "sleeve.sleeveless": False,
        "sleeve.length": 0.5,
    },
    "full-length trousers": {"meta.bottom": "Pants", "pants.length": 0.9},
}


@pytest.fixture(scope="module")
def facts() -> dict:
    return {name: garment_facts(build(design(ch))) for name, ch in GARMENTS.items()}


def test_the_garments_measure_as_named(facts: dict) -> None:
    assert facts["floor-length skirt"].bottom_bands == {"floor-length"}
    assert facts["short-sleeved top"].sleeve_bands == {"right": {"short"}, "left": {"short"}}
    assert facts["short-sleeved top"].necklines["front"] == "arc"
    assert facts["four godets"].measures.n_godets == 4
    assert facts["sleeveless mini dress"].bottom_bands == {"mini"}
    assert not facts["sleeveless mini dress"].sleeve_bands
    assert "hood" in facts["hooded top"].measures.parts
    asym = facts["asymmetric top"]
    assert asym.necklines["left front"] == "v" and asym.necklines["front"] == "arc"
    assert asym.sleeve_bands["left"] == {"long"} and "long" not in asym.sleeve_bands["right"]
    assert set(facts["one-sleeve top"].sleeve_bands) == {"right"}


WRONG = [
    ("floor-length skirt", "A mini skirt with a fitted waistband.", "mini skirt", "floor-length"),
    ("floor-length skirt", "a very short skirt", "very short skirt", "floor-length"),
    ("floor-length skirt", "A midi skirt.", "midi skirt", "floor-length"),
    ("short-sleeved top", "A top with long sleeves.", "long sleeves", "measures short"),
    ("short-sleeved top", "a long-sleeved blouse", "long-sleeved", "measures short"),
    ("short-sleeved top", "a tee with a hood", "hood", "no hood panels"),
    ("short-sleeved top", "a hooded top", "hooded", "no hood panels"),
    ("short-sleeved top", "A V-neck tee.", "v-neck", "drawn as arc"),
    ("short-sleeved top", "a square neckline", "square neckline", "drawn as arc"),
    ("short-sleeved top", "A sleeveless top.", "sleeveless", "has sleeves"),
    ("short-sleeved top", "a top with a skirt", "skirt", "no skirt"),
    ("four godets", "A skirt with 3 godets.", "3 godets", "has 4 godets"),
    ("four godets", "a skirt with 5 triangular godets", "5 triangular godets", "has 4 godets"),
    ("four godets", "a skirt with lapels", "lapels", "no collar panels"),
    (
        "sleeveless mini dress",
        "What should I wear to a winter walk?",
        "winter",
        "cold-weather occasion",
    ),
    ("sleeveless mini dress", "A dress for a christmas market.", "christmas", "cold-weather"),
    ("sleeveless mini dress", "Any ideas for a snowball fight?", "snowball", "cold-weather"),
    ("sleeveless mini dress", "for a northern lights tour", "northern lights", "cold-weather"),
    ("sleeveless mini dress", "a maxi dress", "maxi dress", "mini"),
    ("sleeveless mini dress", "a gown", "gown", "mini"),
    ("sleeveless mini dress", "a dress with cuffs", "cuffs", "no cuffs"),
    ("hooded top", "a hoodie for the beach", "beach", "covered-up"),
    ("hooded top", "a hoodie with a V-neck", "v-neck", "hood replaces the neckline"),
    ("asymmetric top", "A V-neck on the right.", "v-neck on the right", "drawn as arc"),
    ("asymmetric top", "long sleeves on the right", "long sleeves on the right", "right sleeve"),
    ("asymmetric top", "a top with long sleeves", "long sleeves", "right sleeve"),
    ("asymmetric top", "a round neckline on the left", "on the left", "left front neckline"),
    ("asymmetric top", "sleeveless on the left", "sleeveless on the left", "left has a sleeve"),
    ("one-sleeve top", "short sleeves on the left", "on the left", "no sleeve"),
    ("one-sleeve top", "a top with two sleeves, sleeveless", "sleeveless", "has sleeves"),
    ("full-length trousers", "a pair of shorts", "shorts", "legs measure full-length"),
    ("full-length trousers", "capri pants", "capri", "full-length"),
    ("full-length trousers", "a midi skirt", "midi skirt", "no skirt"),
]


@pytest.mark.parametrize(("garment", "text", "claim", "why"), WRONG)
def test_wrong_claims_are_flagged(
    facts: dict, garment: str, text: str, claim: str, why: str
) -> None:
    found = check_text(text, facts[garment], "description")
    assert found, text
    assert all(f.field == "description" for f in found)
    assert any(claim in f.claim and why in f.why for f in found), found


RIGHT = [
    ("floor-length skirt", "A floor-length circle skirt with a fitted waistband."),
    ("floor-length skirt", "a long skirt, floor-sweeping"),
    ("floor-length skirt", "A floor-length skirt for a black-tie gala."),
    ("short-sleeved top", "A short-sleeved tee with a crew neck."),
    ("short-sleeved top", "a top with short sleeves and a round neckline"),
    ("four godets", "A skirt with 4 godets."),
    ("sleeveless mini dress", "A sleeveless mini dress for a beach walk."),
    ("sleeveless mini dress", "a fitted dress with bare arms, for a pool party"),
    ("hooded top", "A long-sleeved hoodie for a winter walk."),
    ("hooded top", "a top with an attached hood and long sleeves"),
    ("hooded top", "Wear this hoodie to a frosty hike."),
    ("asymmetric top", "A V-neck on the left and long sleeves on the left."),
    ("asymmetric top", "a crew neck, cap sleeves on the right"),
    ("one-sleeve top", "a one-sleeve top, sleeveless on the left"),
    ("one-sleeve top", "a top with a single sleeve, half sleeves on the right"),
    ("full-length trousers", "Full-length trousers for a job interview."),
    ("full-length trousers", "slacks"),
]


@pytest.mark.parametrize(("garment", "text"), RIGHT)
def test_true_claims_pass(facts: dict, garment: str, text: str) -> None:
    assert claims(text), text  # something is claimed and judged
    assert check_text(text, facts[garment], "description") == []


def test_claims_read_sides_counts_and_kinds() -> None:
    said = {(c.kind, c.value, c.side) for c in claims("V-neck on the left, 3 godets, 4 tiers")}
    assert ("neck", "v", "left") in said
    assert ("count_godets", "3", None) in said and ("count_tiers", "4", None) in said
    said = claims("long sleeves on the right and short sleeves")
    sleeves = {(c.value, c.side) for c in said if c.kind == "sleeve_len"}
    assert sleeves == {("long", "right"), ("short", None)}
    assert claims("") == [] and check_text(None, None, "title") == []


def test_check_sample_reads_every_field() -> None:
    values = design(GARMENTS["short-sleeved top"])
    row, _ = make_sample(values, garment_id="rand_CHECK00001", seed=3, editor=None, image_size=32)
    assert check_sample(row) == []
    bad = replace(row, title="hooded shirt", occasion="Wear it to a ski lodge evening.")
    fields = {f.field for f in check_sample(bad)}
    assert fields == {"title", "occasion"}
    bad = replace(row, keywords=(*row.keywords, "3 godets"), description="A mini skirt.")
    assert {f.field for f in check_sample(bad)} == {"keywords", "description"}


# --- counts and language ----------------------------------------------------------


def test_language_stats_on_known_texts() -> None:
    st = language_stats(["A b c d.", "a b c e", "", None])
    assert st["texts"] == 2
    assert st["distinct_words"] == 5
    assert st["distinct_3gram_share"] == pytest.approx(3 / 4)  # abc bcd abc bce
    assert st["top_openings"] == [["a b c", 2, 1.0]]
    st = language_stats(["one two three four", "five six"])
    assert st["distinct_words"] == 6 and st["distinct_3gram_share"] == 1.0
    assert st["top_openings"][0][2] == pytest.approx(0.5)
    assert language_stats([])["distinct_3gram_share"] == 0.0


def test_summarize_counts_garments_fields_and_reasons(facts: dict) -> None:
    g = facts["four godets"]
    results = [
        ("a", check_text("3 godets", g, "description") + check_text("a hood", g, "title")),
        ("b", []),
        ("c", check_text("5 godets", g, "edits[1]")),
        ("d", []),
    ]
    s = summarize(results)
    assert (s["garments"], s["with_contradiction"], s["share"]) == (4, 2, 0.5)
    assert s["by_field"] == {"description": 1, "title": 1, "edits": 1}
    assert s["by_reason"]["the pattern has N godets"] == 2
    assert [e["id"] for e in s["examples"]] == ["a", "c"]
    s["language"] = {
        k: language_stats(["a b c"])
        for k in ("descriptions", "occasions", "instructions", "all_text")
    }
    s["language"]["description_styles"] = {"partial": 1}
    md = report_markdown(s)
    assert "2 of 4 garments (50.00%)" in md and '"3 godets"' in md


# --- aipparel data check -----------------------------------------------------------


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("tiny") / "ds"
    build_dataset(out, num=12, seed=1, edits_per_garment=2, image_size=64)
    return out


def invoke(*args: str):
    result = runner.invoke(app, list(args))
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise AssertionError(
            f"exception escaped the CLI: {result.exception!r}"
        ) from result.exception
    return result


def test_check_dataset_on_a_tiny_build(tiny: Path) -> None:
    report = check_dataset(tiny)
    assert report["garments"] == 12
    assert report["edit_pairs"] == sum(len(s.edits) for s in read_dataset(tiny)) > 12
    print(
        f"\ntiny build: {report['with_contradiction']} of 12 with a finding; {report['by_reason']}"
    )
    assert report["with_contradiction"] <= 1
    lang = report["language"]
    assert lang["descriptions"]["texts"] == 12 and lang["occasions"]["texts"] == 12
    assert lang["instructions"]["texts"] == 2 * report["edit_pairs"]
    assert sum(lang["description_styles"].values()) == 12
    assert check_dataset(tiny, limit=3)["garments"] == 3
    assert check_dataset(tiny, split="train")["garments"] < 12


def test_cli_check_writes_the_report(tiny: Path, tmp_path: Path) -> None:
    out = tmp_path / "report"
    result = invoke("data", "check", str(tiny), "--out", str(out))
    assert result.exit_code == 0, result.output
    lines = [ln for ln in result.stdout.splitlines() if ln.strip()]
    assert len(lines) == 1 and "of 12 garments" in lines[0] and str(out) in lines[0]
    report = json.loads((out / "check.json").read_text())
    assert report["garments"] == 12
    assert (out / "check.md").read_text().startswith("# Data check")
    strict = invoke("data", "check", str(tiny), "--out", str(out), "--max-share", "0")
    assert strict.exit_code == (1 if report["with_contradiction"] else 0)
    # the default report folder is FOLDER/check
    copy_ = tmp_path / "copy"
    shutil.copytree(tiny, copy_)
    assert invoke("data", "check", str(copy_)).exit_code == 0
    assert (copy_ / "check" / "check.json").is_file()


def test_cli_check_max_share_fails_on_a_tampered_row(tiny: Path, tmp_path: Path) -> None:
    rows = list(read_dataset(tiny))
    clean = [r for r in rows if not check_sample(r)]
    target = next(r for r in clean if "hood" not in r.keywords)
    tampered = [
        replace(r, description="A sewing pattern with an attached hood and 7 godets.")
        if r.id == target.id
        else r
        for r in clean
    ]
    out = tmp_path / "tampered"
    write_samples(tampered, out)
    result = invoke("data", "check", str(out), "--max-share", "0")
    assert result.exit_code == 1, result.output
    report = json.loads((out / "check" / "check.json").read_text())
    assert report["with_contradiction"] == 1
    assert report["examples"][0]["id"] == target.id
    assert {f["field"] for f in report["examples"][0]["findings"]} == {"description"}
    assert f"1 of {len(clean)} garments" in result.stdout
    assert invoke("data", "check", str(out), "--max-share", "0.5").exit_code == 0


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["{missing}"], "not a dataset folder"),
        (["{tiny}", "--split", "dev"], "--split"),
        (["{tiny}", "--limit", "0"], "--limit"),
    ],
)
def test_cli_check_bad_input_is_one_line(
    tiny: Path, tmp_path: Path, args: list[str], words: str
) -> None:
    filled = [a.format(tiny=tiny, missing=tmp_path / "nowhere") for a in args]
    result = invoke("data", "check", *filled)
    assert result.exit_code != 0
    lines = [ln for ln in result.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and words in lines[0], result.stderr
    assert "Traceback" not in result.output
