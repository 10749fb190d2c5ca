"""Edit pairs (aipparel.data.edits): the modifications on the design level, their
instructions, and make_edit with the builder on the designs it builds today."""

from __future__ import annotations

import copy
import random
from collections import Counter

import numpy as np
import pytest

from aipparel.data import edits, traits
from aipparel.data.edits import MODIFICATIONS, RULES, EditError, Modification
from aipparel.garments import DesignSpace, GarmentError, build, make_body
from aipparel.pattern import differences, validate

SPACE = DesignSpace.default()
MODS = {m.name: m for m in MODIFICATIONS}


def design(changes: dict[str, object]) -> dict:
    """The default design (values form) with a few dotted-path values changed."""
    flat = {**SPACE.to_flat(SPACE.defaults()), **changes}
    return SPACE.nest(flat)


def diff(a: dict, b: dict) -> set[str]:
    fa, fb = SPACE.to_flat(a), SPACE.to_flat(b)
    return {p for p in fa if repr(fa[p]) != repr(fb[p])}


FITTED_TOP = {"meta.upper": "FittedShirt", "sleeve.sleeveless": False, "sleeve.length": 0.4}
SHIRT_DRESS = {"meta.upper": "Shirt", "meta.bottom": "SkirtCircle", "meta.wb": "FittedWB"}


# --- the catalogue -------------------------------------------------------------------


def test_catalogue_has_the_paper_families_and_at_least_52_modifications() -> None:
    assert len(MODIFICATIONS) >= 52
    assert len(MODS) == len(MODIFICATIONS), "modification names are unique"
    for rule in ("sleeve_length", "pants_length", "skirt_length", "front_neckline", "symmetry"):
        assert rule in RULES
    for rule in ("hood", "godet_inserts", "collar", "back_neckline", "sleeves", "strapless"):
        assert rule in RULES
    counts = Counter(m.rule for m in MODIFICATIONS)
    assert set(counts) == set(RULES)
    assert counts["front_neckline"] == counts["back_neckline"] == 42  # 7 shapes, each to each
    assert counts["godet_inserts"] == 20
    for m in MODIFICATIONS:
        assert m.params and all(p in SPACE for p in m.params), m.name


# --- design level on the reference designs ---------------------------------------------


@pytest.fixture(scope="module")
def reference_applicable(reference_records: list[dict]) -> list[tuple[dict, dict, list]]:
    """(record, flat design, applicable modifications) for the 1,500 designs."""
    return [
        (r, SPACE.to_flat(r["design"]), edits.applicable(r["design"])) for r in reference_records
    ]


def test_every_reference_design_has_an_applicable_modification_and_each_applies(
    reference_applicable: list[tuple[dict, dict, list]],
) -> None:
    seen: Counter[str] = Counter()
    for i, (r, before, mods) in enumerate(reference_applicable):
        assert mods, f"{r['id']}: no modification applies"
        for m in mods:
            seen[m.name] += 1
            changed = edits._changes(before, m)  # what changes() returns, without re-reading
            assert changed, m.name
            assert set(changed) <= set(m.params), (r["id"], m.name, changed)
            for path, value in changed.items():
                assert repr(value) != repr(before[path]), (r["id"], m.name, path)
                # only these values change, so the edited design is in the space iff they are
                assert SPACE[path].problem(value) is None, (r["id"], m.name, path, value)
        if i % 5:
            continue
        # the full round trip through the public API on one modification of every 5th design
        m = random.Random(i).choice(mods)
        edited = edits.apply(r["design"], m)
        assert SPACE.validate(edited, complete=True) == []
        assert diff(r["design"], edited) == set(edits.changes(r["design"], m))
        forward, reverse = edits.instructions(r["design"], m, i)
        assert forward and reverse and forward != reverse
    never = [m.name for m in MODIFICATIONS if not seen[m.name]]
    assert not never, f"never applicable on the reference designs: {never}"


def test_texts_of_every_modification_differ_and_name_the_change(
    reference_applicable: list[tuple[dict, dict, list]],
) -> None:
    examples: dict[str, dict] = {}
    for _, flat, mods in reference_applicable:
        for m in mods:
            examples.setdefault(m.name, flat)
    for name, d in examples.items():
        m = MODS[name]
        texts = {edits.instructions(d, m, seed) for seed in range(12)}
        assert len({f for f, _ in texts}) >= 3, f"{name}: too little variety"
        for forward, reverse in texts:
            assert forward.strip() and reverse.strip() and forward != reverse, name
            assert forward[0].isupper() and forward[-1] in ".?", forward
            assert "{" not in forward + reverse and "  " not in forward + reverse
        if m.rule == "godet_inserts":
            n, k = m.change.split(" -> ")
            step = str(abs(int(k) - int(n)))
            assert all(k in f or step in f for f, _ in texts), (name, texts)
            assert all(n in r or step in r for _, r in texts), (name, texts)


def test_swaps_are_undone_by_the_opposite_swap(
    reference_applicable: list[tuple[dict, dict, list]],
) -> None:
    """Where "A -> B" has an "B -> A" in the same rule, that one applies to the
    edited design and restores the source exactly (what the reverse text says)."""
    undone = 0
    for i, (_, flat, mods) in enumerate(reference_applicable):
        if i % 3:
            continue
        for m in mods:
            if " -> " not in m.change or m.rule == "symmetry":
                continue
            a, b = m.change.split(" -> ")
            back = MODS.get(f"{m.rule}: {b} -> {a}")
            if back is None:
                continue
            edited = {**flat, **edits._changes(flat, m)}
            assert back in edits.applicable(edited), (m.name, back.name)
            assert {**edited, **edits._changes(edited, back)} == flat, m.name
            undone += 1
    assert undone > 1000


def test_applicable_counts_cover_every_rule(
    reference_applicable: list[tuple[dict, dict, list]],
) -> None:
    counts = edits.applicable_counts(flat for _, flat, _ in reference_applicable[:300])
    assert set(counts) == set(RULES)
    for rule, n in counts.items():
        assert n == sum(
            any(m.rule == rule for m in mods) for *_, mods in reference_applicable[:300]
        )
    assert counts["front_neckline"] > 50 and counts["waistband"] > 100


# --- the rules on chosen designs ---------------------------------------------------------


def test_lengths_change_by_half_and_clip_to_the_range() -> None:
    d = design({**FITTED_TOP, "sleeve.length": 0.4})
    assert edits.changes(d, MODS["sleeve_length: longer"]) == {"sleeve.length": 0.6}
    assert edits.changes(d, MODS["sleeve_length: shorter"]) == {"sleeve.length": 0.2}
    # 1.0 * 1.5 clips to 1.15: a change of 0.15 < half of the intended 0.5
    d = design({**FITTED_TOP, "sleeve.length": 1.0})
    assert MODS["sleeve_length: longer"] not in edits.applicable(d)
    with pytest.raises(EditError, match="too close to its maximum"):
        edits.changes(d, MODS["sleeve_length: longer"])
    # 0.9 * 1.5 clips to 1.15: 0.25 of 0.45 is more than half, still applicable
    d = design({**FITTED_TOP, "sleeve.length": 0.9})
    assert edits.changes(d, MODS["sleeve_length: longer"]) == {"sleeve.length": 1.15}
    # a skirt's length counts from the top of the skirt: hip line + length * leg
    body = make_body()
    hips, leg = body["hips_line"], body["_leg_length"]
    d = design({"meta.bottom": "PencilSkirt", "pencil-skirt.length": 0.5})
    new = edits.changes(d, MODS["skirt_length: longer"])["pencil-skirt.length"]
    # (values keep 4 decimals)
    assert hips + new * leg == pytest.approx(1.5 * (hips + 0.5 * leg), abs=0.01)
    assert MODS["skirt_length: shorter"] in edits.applicable(d)  # 0.11 clips to 0.2: 77%
    # from 0.3, shorter would go to 0.01, clipped to the pencil skirt's 0.2: 35% of the change
    d = design({"meta.bottom": "PencilSkirt", "pencil-skirt.length": 0.3})
    assert MODS["skirt_length: shorter"] not in edits.applicable(d)
    # the rise moves the top of the skirt: rise * hip line + length * leg
    d = design({"meta.bottom": "PencilSkirt", "pencil-skirt.length": 0.5, "pencil-skirt.rise": 0.6})
    new = edits.changes(d, MODS["skirt_length: longer"])["pencil-skirt.length"]
    assert 0.6 * hips + new * leg == pytest.approx(1.5 * (0.6 * hips + 0.5 * leg), abs=0.01)
    # ... but not under a fitted top, which forces full rise
    d = design({**FITTED_TOP, "meta.bottom": "PencilSkirt", "pencil-skirt.rise": 0.6})
    new = edits.changes(d, MODS["skirt_length: longer"])["pencil-skirt.length"]
    assert hips + new * leg == pytest.approx(1.5 * (hips + 0.4 * leg), abs=0.01)
    # a low-rise circle skirt at GarmentCode's 5 cm minimum cannot get shorter
    d = design(
        {"meta.bottom": "SkirtCircle", "flare-skirt.length": -0.16, "flare-skirt.rise": 0.52}
    )
    assert 0.52 * hips - 0.16 * leg < 5
    assert MODS["skirt_length: shorter"] not in edits.applicable(d)
    d = design({"meta.bottom": "Pants", "pants.length": 0.8})
    assert MODS["pants_length: longer"] not in edits.applicable(d)
    assert edits.changes(d, MODS["pants_length: shorter"]) == {"pants.length": 0.4}
    d = design({"meta.bottom": "GodetSkirt", "godet-skirt.base": "Skirt2", "skirt.length": 0.3})
    assert set(edits.changes(d, MODS["skirt_length: shorter"])) == {"skirt.length"}


def test_necklines_only_where_the_shape_is_drawn() -> None:
    top = {**FITTED_TOP, "collar.f_collar": "VNeckHalf", "collar.b_collar": "VNeckHalf"}
    v_to_square = MODS["front_neckline: VNeckHalf -> SquareNeckHalf"]
    back = MODS["back_neckline: VNeckHalf -> CircleNeckHalf"]
    assert {v_to_square, back} <= set(edits.applicable(design(top)))
    edited = edits.apply(design(top), v_to_square)
    assert "square neckline" in {t.keyword for t in traits(edited)[1]}
    # a lapel collar keeps the front shape but cuts a round back; a hood cuts both
    lapel = design({**top, "collar.component.style": "SimpleLapel"})
    assert v_to_square in edits.applicable(lapel) and back not in edits.applicable(lapel)
    hood = design({**top, "collar.component.style": "Hood2Panels"})
    assert not {v_to_square, back} & set(edits.applicable(hood))
    # strapless: no neckline at all
    strapless = design({**top, "shirt.strapless": True})
    assert not any(m.rule.endswith("neckline") for m in edits.applicable(strapless))
    # asymmetric: both halves change, and only when they agree
    asym = {**top, "left.enable_asym": True, "left.collar.f_collar": "VNeckHalf"}
    assert edits.changes(design(asym), v_to_square) == {
        "collar.f_collar": "SquareNeckHalf",
        "left.collar.f_collar": "SquareNeckHalf",
    }
    asym["left.collar.f_collar"] = "CurvyNeckHalf"
    assert v_to_square not in edits.applicable(design(asym))


def test_collars_hoods_and_their_captions() -> None:
    d = design(FITTED_TOP)
    for name, keyword in (
        ("hood: None -> Hood2Panels", "hood"),
        ("collar: None -> Turtle", "turtleneck"),
        ("collar: None -> SimpleLapel", "lapel collar"),
    ):
        edited = edits.apply(d, MODS[name])
        assert keyword in {t.keyword for t in traits(edited)[1]}, name
    hooded = design({**FITTED_TOP, "collar.component.style": "Hood2Panels"})
    assert edits.apply(hooded, MODS["hood: Hood2Panels -> None"])["collar"]["component"] == {
        **SPACE.to_values(hooded)["collar"]["component"],
        "style": None,
    }
    assert MODS["hood: None -> Hood2Panels"] not in edits.applicable(hooded)
    # no collar component on an asymmetric top (GarmentCode drops it)
    asym = design({**FITTED_TOP, "left.enable_asym": True})
    assert not {m.rule for m in edits.applicable(asym)} & {"hood", "collar"}
    forward, reverse = edits.instructions(d, MODS["hood: None -> Hood2Panels"], 3)
    assert "hood" in forward.lower() and "hood" in reverse.lower()


def test_symmetry_toggles_left_enable_asym() -> None:
    d = design({**FITTED_TOP, "collar.width": 0.3, "left.sleeve.length": 0.9})
    one_shoulder = edits.apply(d, MODS["symmetry: symmetric -> one-shoulder"])
    flat = SPACE.to_flat(one_shoulder)
    assert flat["left.enable_asym"] and flat["left.shirt.strapless"]
    assert flat["left.sleeve.length"] == 0.4  # the left half copies the right one first
    assert "one-shoulder" in {t.keyword for t in traits(one_shoulder)[1]}
    one_sleeve = edits.apply(d, MODS["symmetry: symmetric -> one sleeve"])
    assert "single sleeve" in {t.keyword for t in traits(one_sleeve)[1]}
    # and back: the right half wins
    back = edits.apply(one_sleeve, MODS["symmetry: asymmetric -> symmetric"])
    assert diff(back, one_sleeve) == {"left.enable_asym"}
    assert traits(back)[1] == traits(d)[1]
    # not asymmetric when the left half is a copy already, nor for a loose Shirt's strap
    assert MODS["symmetry: asymmetric -> symmetric"] not in edits.applicable(
        design(
            {
                **FITTED_TOP,
                "left.enable_asym": True,
                "left.sleeve.sleeveless": False,
                "left.sleeve.length": 0.4,
                "left.collar.width": 0.2,
                "left.sleeve.opening_dir_mix": 0.1,
            }
        )
    )
    shirt = design({**FITTED_TOP, "meta.upper": "Shirt"})
    assert MODS["symmetry: symmetric -> one-shoulder"] not in edits.applicable(shirt)
    # a hidden collar component of an asymmetric top stays hidden once symmetric
    hidden = {**SPACE.to_flat(one_sleeve), "collar.component.style": "Turtle"}
    assert edits.changes(hidden, MODS["symmetry: asymmetric -> symmetric"]) == {
        "left.enable_asym": False,
        "collar.component.style": None,
    }


def test_structural_rules() -> None:
    godet = design({"meta.bottom": "GodetSkirt", "godet-skirt.num_inserts": 6})
    names = {m.name for m in edits.applicable(godet)}
    assert {f"godet_inserts: 6 -> {k}" for k in (4, 8, 10, 12)} <= names
    assert "godet_inserts: 4 -> 8" not in names
    forward, reverse = edits.instructions(godet, MODS["godet_inserts: 6 -> 10"], 0)
    assert "10" in forward and "6" in reverse
    pencil = design({"meta.bottom": "PencilSkirt", "pencil-skirt.back_slit": 0.5})
    names = {m.name for m in edits.applicable(pencil)}
    assert {"slit: back close", "slit: front add"} <= names and "slit: back add" not in names
    pants = design({"meta.bottom": "Pants", "meta.wb": "StraightWB"})
    names = {m.name for m in edits.applicable(pants)}
    assert {"pants_cuff: None -> CuffBand", "waistband: StraightWB -> None"} <= names
    assert "waistband: None -> FittedWB" not in names
    levels = design({"meta.bottom": "SkirtLevels", "levels-skirt.num_levels": 5})
    names = {m.name for m in edits.applicable(levels)}
    assert "tiers: fewer" in names and "tiers: more" not in names
    sleeveless = design({**FITTED_TOP, "sleeve.sleeveless": True})
    names = {m.name for m in edits.applicable(sleeveless)}
    assert "sleeves: sleeveless -> sleeves" in names and "sleeve_length: longer" not in names
    strapped = edits.apply(sleeveless, MODS["strapless: straps -> strapless"])
    assert "strapless" in {t.keyword for t in traits(strapped)[1]}
    forward, reverse = edits.instructions(
        design(FITTED_TOP), MODS["sleeves: sleeves -> sleeveless"]
    )
    assert "sleeve" in reverse.lower()


def test_instructions_are_seeded() -> None:
    d, m = design(FITTED_TOP), MODS["sleeve_length: longer"]
    assert edits.instructions(d, m, 5) == edits.instructions(d, m, random.Random(5))
    g1, g2 = np.random.default_rng(1), np.random.default_rng(1)
    assert edits.instructions(d, m, g1) == edits.instructions(d, m, g2)
    assert len({edits.instructions(d, m, s) for s in range(40)}) > 20


def test_bad_input() -> None:
    with pytest.raises(EditError, match="invalid design"):
        edits.applicable({"meta": {"upper": "Cape"}})
    empty = design({})
    assert edits.applicable(empty) == []
    with pytest.raises(EditError, match="no modification applies"):
        edits.make_edit(empty, 0)
    with pytest.raises(EditError, match="does not apply"):
        edits.apply(empty, MODS["hood: None -> Hood2Panels"])
    with pytest.raises(EditError):
        edits.apply(design(FITTED_TOP), Modification("hood", "None -> Hood2Panels", ()))


# --- make_edit with the builder ------------------------------------------------------------


@pytest.fixture(scope="module")
def buildable(reference_records: list[dict]) -> list[dict]:
    """Reference designs the builder builds today: up to 3 per bottom family without
    a top and 4 with a top (tops are slow to build)."""
    quota: Counter[str] = Counter()
    out = []
    for r in reference_records:
        flat = SPACE.to_flat(r["design"])
        kind = "top" if flat["meta.upper"] else str(flat["meta.bottom"])
        if quota[kind] >= (3 if kind == "top" else 3):
            continue
        try:
            build(r["design"])
        except GarmentError:
            continue
        quota[kind] += 1
        out.append(r["design"])
    if not out:
        pytest.skip("the builder builds none of the reference designs yet")
    return out


def test_make_edit_builds_and_validates(buildable: list[dict]) -> None:
    rules = Counter()
    for i, d in enumerate(buildable):
        pair = edits.make_edit(d, i)
        rules[pair.rule] += 1
        assert pair.rule == pair.modification.rule
        assert pair.edited == edits.apply(d, pair.modification)
        assert pair.source == SPACE.to_values(d)
        assert SPACE.validate(pair.edited, complete=True) == []
        assert not [x for x in validate(pair.pattern) if x.severity == "error"]
        assert pair.forward and pair.reverse and pair.forward != pair.reverse
        # the edit shows in the pattern
        assert differences(build(d), pair.pattern), (pair.modification.name, "changed nothing")
        if i < 8:  # the same seed, as an int or a random.Random, gives the same pair
            again = edits.make_edit(copy.deepcopy(d), random.Random(i))
            assert (again.modification, again.forward, again.reverse) == (
                pair.modification,
                pair.forward,
                pair.reverse,
            )
    assert len(rules) >= 3, rules


def test_make_edit_reports_every_failed_attempt(buildable: list[dict]) -> None:
    def refuse(values: dict, body: object = None) -> object:
        raise GarmentError("rejected: test refuses everything")

    d = buildable[0]
    with pytest.raises(EditError, match="no edit of this design builds") as info:
        edits.make_edit(d, 0, build=refuse)
    assert {name for name, _ in info.value.reasons} == {m.name for m in edits.applicable(d)}
    assert all(why == "rejected: test refuses everything" for _, why in info.value.reasons)


def test_make_edit_skips_edits_that_change_nothing(buildable: list[dict]) -> None:
    d = buildable[0]
    same = build(d)
    with pytest.raises(EditError) as info:
        edits.make_edit(d, 0, build=lambda values, body=None: same, source_pattern=same)
    assert {why for _, why in info.value.reasons} == {
        "unchanged: the edited pattern equals the source pattern"
    }
    pair = edits.make_edit(d, 0, source_pattern=same)
    assert differences(same, pair.pattern)


def test_rule_counts(buildable: list[dict]) -> None:
    bottoms = [d for d in buildable if not SPACE.to_flat(d)["meta.upper"]]  # quick to build
    counts = edits.rule_counts(bottoms, seed=0)
    assert sum(counts.values()) == len(bottoms)
    assert set(counts) == {*RULES, "unpaired"}
    assert list(counts.values()) == sorted(counts.values(), reverse=True)
    # design i is paired with the seed seed * 1_000_003 + i
    expected = Counter(edits.make_edit(d, 1_000_003 + i).rule for i, d in enumerate(bottoms))
    assert {k: v for k, v in edits.rule_counts(bottoms, seed=1).items() if v} == dict(expected)
    print("\nrule counts on", len(bottoms), "buildable reference bottoms:", counts)


# --- measured instructions, visibility, weights, several pairs, the checker ----------------

from aipparel.data import check_edits  # noqa: E402
from aipparel.data.measure import measure  # noqa: E402
from aipparel.garments import sample  # noqa: E402

_ABOUT_CM = r"about (\d+) cm"
_ABOUT_PCT = r"about (\d+)%"


def _pair(d: dict, name: str) -> tuple:
    m = MODS[name]
    return build(d), build(edits.apply(d, m)), m


def _sampled(n: int, seed: int, tops: bool | None = None) -> list[tuple[dict, object]]:
    """``n`` sampled designs that build, with their patterns."""
    gen = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        d = SPACE.to_values(sample(SPACE, gen))
        if tops is not None and bool(d["meta"]["upper"]) != tops:
            continue
        try:
            out.append((d, build(d)))
        except GarmentError:
            continue
    return out


@pytest.mark.parametrize(
    ("changes", "name"),
    [
        ({**FITTED_TOP, "sleeve.length": 0.4}, "sleeve_length: shorter"),
        (
            {**FITTED_TOP, "sleeve.length": 0.4, "sleeve.cuff.type": "CuffBand"},
            "sleeve_length: longer",
        ),
        ({"meta.bottom": "PencilSkirt", "pencil-skirt.length": 0.5}, "skirt_length: longer"),
        ({"meta.bottom": "Pants", "pants.length": 0.8}, "pants_length: shorter"),
        ({**SHIRT_DRESS, "shirt.length": 1.2}, "top_length: longer"),
    ],
)
def test_stated_amounts_are_the_measured_ones(changes: dict, name: str) -> None:
    import re

    d = design(changes)
    src, dst, m = _pair(d, name)
    ms, mt = measure(src), measure(dst)
    if m.rule == "sleeve_length":
        x, y = (np.mean([s.length_cm for s in mm.sleeves.values() if s]) for mm in (ms, mt))
    elif m.rule == "top_length":
        x, y = -ms.top_hem_y, -mt.top_hem_y
    else:
        x, y = -ms.bottom_hem_y, -mt.bottom_hem_y
    stated = 0
    for seed in range(40):
        for text, a, b in zip(
            edits.instructions(d, m, seed, source_pattern=src, edited_pattern=dst),
            (x, y),
            (y, x),
            strict=True,
        ):
            for n in re.findall(_ABOUT_CM, text):
                assert abs(int(n) - abs(b - a)) <= max(1.0, 0.1 * abs(b - a)), (text, b - a)
                stated += 1
            for n in re.findall(_ABOUT_PCT, text):
                assert abs(int(n) - abs(b / a - 1) * 100) <= 2.5, (text, b / a)
                stated += 1
            longer = "longer" in text or "lengthen" in text or "extend" in text
            assert not (longer and ("shorter" in text or "shorten" in text)), text
    assert stated > 5
    # the unbuilt texts leave amounts out
    for seed in range(20):
        forward, reverse = edits.instructions(d, m, seed)
        assert "cm" not in forward + reverse and "%" not in forward + reverse


def test_sleeve_band_words_are_the_measured_ones() -> None:
    d = design({**FITTED_TOP, "sleeve.length": 0.4})
    src, dst, m = _pair(d, "sleeve_length: longer")
    words = {
        mm: check_edits.band(s.fraction, edits.MEASURED_SLEEVE_LENGTHS)
        for mm, s in (
            ("src", measure(src).sleeves["right"]),
            ("dst", measure(dst).sleeves["right"]),
        )
    }
    turned = [
        f
        for seed in range(60)
        for f, _ in [edits.instructions(d, m, seed, source_pattern=src, edited_pattern=dst)]
        if " into " in f
    ]
    assert turned
    for f in turned:
        assert f"{words['src']} sleeves into" in f and f"into {words['dst']} sleeves" in f, f


@pytest.mark.parametrize(("length", "change"), [(0.6, "longer"), (0.6, "shorter")])
def test_pants_band_words_are_the_measured_ones(length: float, change: str) -> None:
    """A length edit that takes trousers into another band names both, as the
    captions do ("turn the cropped trousers into full-length trousers")."""
    d = design({"meta.bottom": "Pants", "pants.length": length})
    src, dst, m = _pair(d, f"pants_length: {change}")
    before, after = (
        edits.pants_keyword(edits.band(measure(p).bottom_length, edits.PANTS_LENGTHS))
        for p in (src, dst)
    )
    assert before != after
    turned = [
        (f, r)
        for seed in range(60)
        for f, r in [edits.instructions(d, m, seed, source_pattern=src, edited_pattern=dst)]
        if " into " in f or " into " in r
    ]
    assert turned
    for f, r in turned:
        assert check_edits.check_edit(src, dst, m.rule, f, r) == [], (f, r)
        if " into " in f:
            assert f"{before} into {after}" in f, f
        if " into " in r:
            assert f"{after} into {before}" in r, r
    # a wrong band is flagged, in the trousers' words
    wrong = "knee-length shorts" if after != "knee-length shorts" else "full-length trousers"
    found = check_edits.check_edit(src, dst, m.rule, f"Turn the {before} into {wrong}.", r)
    assert found and all("skirt" not in x for x in found), found


def test_symmetry_names_every_difference() -> None:
    asym = design(
        {
            **FITTED_TOP,
            "collar.f_collar": "VNeckHalf",
            "collar.b_collar": "CircleNeckHalf",
            "left.enable_asym": True,
            "left.collar.f_collar": "SquareNeckHalf",
            "left.collar.b_collar": "VNeckHalf",
            "left.collar.width": 0.2,
            "left.sleeve.sleeveless": False,
            "left.sleeve.length": 0.9,
            "left.sleeve.cuff.type": "CuffBand",
            "left.sleeve.opening_dir_mix": 0.1,
        }
    )
    src, dst, m = _pair(asym, "symmetry: asymmetric -> symmetric")
    halves = check_edits.half_differences(src)
    assert {"neckline", "back neckline", "sleeve length", "cuff"} <= set(halves)
    assert check_edits.half_differences(dst) == {}
    for seed in range(10):
        forward, reverse = edits.instructions(asym, m, seed, source_pattern=src, edited_pattern=dst)
        for text in (forward, reverse):
            low = text.lower()
            assert "square neckline" in low or "v-neckline" in low, text
            assert "back" in low and "cuff" in low and "sleeve" in low and " cm " in low, text
        assert check_edits.check_edit(src, dst, m.rule, forward, reverse) == []
    # a text that names only one of the differences is flagged
    found = check_edits.check_edit(
        src,
        dst,
        m.rule,
        "Make the top symmetric.",
        "Make the top asymmetric: remove the left sleeve.",
    )
    assert any("does not name" in x for x in found) and any("names a sleeve" in x for x in found)


def test_neckline_edits_below_the_outline_threshold_are_dropped() -> None:
    """On sampled tops, all neckline edits are offered: make_edits keeps exactly
    those whose torso outline moves at least OUTLINE_MIN_CM."""
    dropped = kept = 0
    for d, source in _sampled(40, 3, tops=True):
        moved = {}
        for m in edits.applicable(d):
            if m.rule.endswith("neckline"):
                try:
                    moved[m] = check_edits.outline_change(source, build(edits.apply(d, m)))
                except GarmentError:
                    continue
        if not moved:
            continue
        allowed = [edits.apply(d, m) for m in moved]

        def only_necklines(values: dict, body: object = None, allowed: list = allowed) -> object:
            if values not in allowed:
                raise GarmentError("rejected: not a neckline edit")
            return build(values, body)

        visible = {m for m, cm in moved.items() if cm >= check_edits.OUTLINE_MIN_CM}
        try:
            pairs = edits.make_edits(d, 0, len(moved), build=only_necklines, source_pattern=source)
        except EditError as err:
            pairs = []
            assert any(why.startswith("not visible") for _, why in err.reasons)
        assert {p.modification for p in pairs} == visible
        kept += len(visible)
        dropped += len(moved) - len(visible)
        if dropped and kept > 10:
            break
    assert kept > 10 and dropped >= 1


def test_rule_weights_cap_the_family_shares() -> None:
    designs = [SPACE.to_values(d) for d in sample_many_designs(1500, 11)]
    weights = edits.rule_weights(designs)
    for rule, w in edits.RULE_WEIGHTS.items():
        assert weights[rule] == pytest.approx(w, rel=0.35), rule
    # the first choice of the weighted order, on the design level
    first = Counter()
    for i, d in enumerate(designs):
        mods = edits.applicable(d)
        if mods:
            first[edits._order(mods, random.Random(i))[0][0].rule] += 1
    total = sum(first.values())
    assert max(first.values()) / total <= 0.12, first.most_common(3)
    # and built: make_edit on sampled garments
    counts = Counter()
    for i, (d, p) in enumerate(_sampled(150, 5)):
        try:
            counts[edits.make_edit(d, i, source_pattern=p).rule] += 1
        except EditError:
            pass
    assert max(counts.values()) / sum(counts.values()) <= 0.20, counts.most_common(3)


def sample_many_designs(n: int, seed: int) -> list[dict]:
    from aipparel.garments import sample_many

    return sample_many(SPACE, n, seed)


def test_make_edits_gives_k_distinct_pairs() -> None:
    for i, (d, p) in enumerate(_sampled(6, 21)):
        pairs = edits.make_edits(d, i, 3, source_pattern=p)
        rules = {m.rule for m in edits.applicable(d)}
        assert len(pairs) == min(3, len(pairs)) and len(pairs) >= min(2, len(rules))
        assert len({x.modification for x in pairs}) == len(pairs)
        if len(rules) >= 3:
            assert len({x.rule for x in pairs}) == len(pairs)
        for x in pairs:
            assert x.edited == edits.apply(d, x.modification)
            assert differences(p, x.pattern)
            assert not [f for f in validate(x.pattern) if f.severity == "error"]
            assert check_edits.check_edit(p, x.pattern, x.rule, x.forward, x.reverse) == []
        again = edits.make_edits(copy.deepcopy(d), i, 3, source_pattern=p)
        assert [(x.modification, x.forward, x.reverse) for x in again] == [
            (x.modification, x.forward, x.reverse) for x in pairs
        ]
        first = edits.make_edit(d, i, source_pattern=p)
        assert (first.modification, first.forward) == (pairs[0].modification, pairs[0].forward)
    with pytest.raises(ValueError):
        edits.make_edits(design(FITTED_TOP), 0, 0)


def test_check_edit_flags_wrong_instructions() -> None:
    d = design({**FITTED_TOP, "sleeve.length": 0.4})
    src, dst, m = _pair(d, "sleeve_length: longer")
    ms, mt = (
        np.mean([s.length_cm for s in x.sleeves.values() if s])
        for x in (measure(src), measure(dst))
    )
    cm, pct = round(mt - ms), round((mt / ms - 1) * 100)
    right = (f"Make the sleeves about {cm} cm longer.", f"Make the sleeves about {cm} cm shorter.")
    assert check_edits.check_edit(src, dst, m.rule, *right) == []
    check = check_edits.check_edit
    assert check(src, dst, m.rule, "Make the sleeves shorter.", right[1])  # wrong direction
    assert check(src, dst, m.rule, f"Make the sleeves about {cm + 10} cm longer.", right[1])
    assert not check(src, dst, m.rule, f"Make the sleeves about {pct}% longer.", right[1])
    assert check(src, dst, m.rule, f"Make the sleeves about {pct + 20}% longer.", right[1])
    band = check_edits.band(measure(dst).sleeves["right"].fraction, edits.MEASURED_SLEEVE_LENGTHS)
    wrong = "cap" if band != "cap" else "long"
    assert not check(src, dst, m.rule, f"I'd prefer {band} sleeves.", right[1])
    assert check(src, dst, m.rule, f"I'd prefer {wrong} sleeves.", right[1])
    assert check(src, dst, m.rule, "Add a hood.", right[1])  # a part that did not change
    assert check(src, dst, m.rule, "Remove the sleeves.", right[1])
    # a neckline whose outline does not move
    assert check(src, src, "front_neckline", "Change the round neckline to a V-neckline.", "x")


def test_check_edit_agrees_with_sampled_pairs() -> None:
    pairs = bad = 0
    for i, (d, p) in enumerate(_sampled(60, 8)):
        for x in edits.make_edits(d, i, 2, source_pattern=p):
            pairs += 1
            bad += bool(check_edits.check_edit(p, x.pattern, x.rule, x.forward, x.reverse))
    assert pairs >= 100 and bad <= 0.01 * pairs
