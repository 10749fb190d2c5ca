"""GarmentCode's design space: the shipped copy, validation, forms and sampling.

The sampling statistics run on 20,000 designs drawn once per session; with a
fixed seed they are deterministic, and the tolerances (5 standard errors) are
wide enough that any seed should pass.
"""

from __future__ import annotations

import math
import random
import string
from collections import Counter

import numpy as np
import pytest
import yaml

from aipparel.garments import DesignError, DesignSpace, Parameter, sample, sample_many

N_SAMPLES = 20_000
Z = 5.0  # standard errors allowed in the statistical checks


@pytest.fixture(scope="module")
def space() -> DesignSpace:
    return DesignSpace.default()


@pytest.fixture(scope="module")
def flat_samples(space) -> dict[str, list]:
    """path -> the 20,000 sampled values of that parameter."""
    designs = sample_many(space, N_SAMPLES, seed=20240601)
    flats = [space.to_flat(d) for d in designs[:200]]  # the values form converts cleanly
    assert all(len(f) == len(space) for f in flats)
    columns: dict[str, list] = {p.path: [] for p in space}
    for d in designs:
        _collect(d, "", columns)
    return columns


def _collect(node: dict, prefix: str, out: dict[str, list]) -> None:
    for key, value in node.items():
        path = f"{prefix}.{key}" if prefix else key
        if isinstance(value, dict):
            _collect(value, path, out)
        else:
            out[path].append(value)


def _raw_leaves(node: dict, prefix: str = ""):
    """(path, leaf dict) of a GarmentCode YAML, read without aipparel."""
    for key, value in node.items():
        path = f"{prefix}.{key}" if prefix else key
        if "v" in value:
            yield path, value
        else:
            yield from _raw_leaves(value, path)


def _same(a, b) -> bool:
    """Equal, with null, bools and numbers kept apart (0 == 0.0, 0 != false)."""
    kinds = (a is None, isinstance(a, bool)), (b is None, isinstance(b, bool))
    return kinds[0] == kinds[1] and a == b


# ---- the shipped space ----
def test_default_space_shape(space):
    assert len(space) == 122
    assert Counter(p.type for p in space) == {
        "float": 76,
        "int": 14,
        "bool": 13,
        "select": 11,
        "select_null": 8,
    }
    assert space["meta.upper"].options == ("FittedShirt", "Shirt", None)
    assert space["collar.component.style"].default is None
    assert space["flare-skirt.skirt-many-panels.n_panels"].range == (4, 15)
    assert space["sleeve.length"] == Parameter("sleeve.length", "float", 0.3, (0.1, 1.15), None)
    assert "meta" not in space and "meta.upper" in space
    assert DesignSpace.default() is space  # loaded once, immutable
    with pytest.raises(KeyError, match="nope: unknown parameter"):
        space["nope"]


@pytest.mark.reference
def test_default_space_equals_garmentcode_default_yaml(space, reference_dir):
    file = reference_dir / "garmentcode" / "default.yaml"
    raw = yaml.safe_load(file.read_text(encoding="utf-8"))["design"]
    leaves = list(_raw_leaves(raw))
    assert [p for p, _ in leaves] == list(space.paths)  # same paths, same (sampling) order
    for path, leaf in leaves:
        p = space[path]
        assert p.type == leaf["type"], path
        assert _same(p.default, leaf["v"]), path
        assert len(p.range) == len(leaf["range"]), path
        assert all(_same(a, b) for a, b in zip(p.range, leaf["range"], strict=True)), path
        assert p.default_prob == leaf.get("default_prob"), path  # None where absent
    assert DesignSpace.load(file) == space


def test_space_round_trips_through_its_dict(space, tmp_path):
    assert DesignSpace.from_dict(space.to_dict()) == space
    assert DesignSpace.from_dict(space.to_dict()["design"]) == space  # wrapper optional
    f = tmp_path / "space.yaml"
    f.write_text(yaml.safe_dump(space.to_dict(), sort_keys=False), encoding="utf-8")
    assert DesignSpace.load(f) == space


@pytest.mark.parametrize(
    ("leaf", "where", "words"),
    [
        ({"v": 1, "range": [0, 2], "type": "number"}, "a.b.type", "is not one of"),
        ({"v": 3.0, "range": [0, 2], "type": "float"}, "a.b.v", "3.0 is outside [0.0, 2.0]"),
        ({"v": 1, "range": [0, 2], "type": "int", "weight": 2}, "a.b.weight", "unknown leaf key"),
        ({"v": 1, "range": [0, 2], "type": "int", "default_prob": 1.5}, "a.b.default_prob", ""),
        ({"v": "x", "range": [], "type": "select"}, "a.b.range", "non-empty list"),
        ({"v": "x", "range": ["y"], "type": "select"}, "a.b.v", '"x" is not one of ["y"]'),
        ({"v": None, "range": ["y", None], "type": "select"}, "a.b.range", "null"),
        ({"v": 1, "range": [2, 0], "type": "int"}, "a.b.range", "lo <= hi"),
        ({"v": 1, "range": [1, 1], "type": "int", "default_prob": 0.5}, "a.b.default_prob", ""),
        ({"v": "y", "range": ["y"], "type": "select", "default_prob": 0.2}, "a.b.default_prob", ""),
    ],
)
def test_bad_spaces_name_the_leaf(leaf, where, words):
    with pytest.raises(DesignError) as err:
        DesignSpace.from_dict({"design": {"a": {"b": leaf}}}, source="s.yaml")
    assert err.value.path == where
    assert str(err.value).startswith(f"s.yaml: {where}: ") and words in str(err.value)


def test_a_leaf_without_default_prob_is_fine_and_means_none():
    s = DesignSpace.from_dict({"x": {"v": 2, "range": [1, 3], "type": "int"}})
    assert s["x"].default_prob is None
    s = DesignSpace.from_dict({"x": {"v": 2, "range": [2, 2], "type": "int", "default_prob": 1}})
    assert sample(s, 0) == {"x": 2}  # default_prob 1 needs no alternative


# ---- validation ----
@pytest.mark.reference
def test_every_reference_design_validates(space, reference_records):
    assert len(reference_records) == 1500
    for record in reference_records:
        assert space.validate(record["design"], complete=True) == [], record["id"]


@pytest.mark.parametrize(
    ("design", "line"),
    [
        ({"sleeve": {"length": 1.5}}, "sleeve.length: 1.5 is outside [0.1, 1.15]"),
        ({"sleeve.length": -1}, "sleeve.length: -1 is outside [0.1, 1.15]"),
        ({"sleeve": {"lenght": 0.5}}, "sleeve.lenght: unknown parameter"),
        ({"hat": {"size": 2}}, "hat: unknown parameter"),
        ({"sleeve": {"length": "long"}}, 'sleeve.length: expected a float, got str "long"'),
        ({"sleeve": {"length": float("nan")}}, "sleeve.length: NaN is not a finite number"),
        ({"sleeve": {"length": True}}, "sleeve.length: expected a float, got bool true"),
        ({"sleeve": {"sleeveless": 1}}, "sleeve.sleeveless: expected a bool, got int 1"),
        ({"collar": {"fc_angle": 95.5}}, "collar.fc_angle: expected an int, got float 95.5"),
        ({"collar": {"fc_angle": 111}}, "collar.fc_angle: 111 is outside [70, 110]"),
        (
            {"meta": {"upper": "Blouse"}},
            'meta.upper: "Blouse" is not one of ["FittedShirt", "Shirt", null]',
        ),
        ({"collar.f_collar": None}, "collar.f_collar: null is not one of"),
        ({"godet-skirt": {"num_inserts": 5}}, "godet-skirt.num_inserts: 5 is not one of"),
        ({"flare-skirt.skirt-many-panels.panel_curve": True}, "panel_curve: true is not one of"),
        ({"sleeve": 0.5}, "sleeve: expected a group of parameters, got 0.5"),
        ({"sleeve": {"length": {"value": 0.5}}}, 'sleeve.length: expected a value or a {"v"'),
        (
            {"sleeve": {"length": {"v": 0.5, "type": "int"}}},
            'sleeve.length.type: "int" does not match the space\'s "float"',
        ),
        ({"sleeve": {"length": {"v": 0.5, "min": 0}}}, "sleeve.length.min: unknown leaf key"),
        ({"meta": {"upper": "Shirt"}, "meta.upper": "Shirt"}, "meta.upper: given twice"),
        ({1: 2}, "parameter names are strings, got 1"),
    ],
)
def test_validation_names_the_path_and_the_reason(space, design, line):
    errors = space.validate(design)
    assert len(errors) == 1, errors
    (err,) = errors
    assert line in str(err) and "\n" not in str(err)
    with pytest.raises(DesignError) as raised:
        space.to_values(design)
    assert raised.value == err


def test_validation_accepts_what_it_should(space):
    ok = [
        {},
        {"design": {"meta": {"upper": "Shirt"}}},  # GarmentCode's file wrapper
        {"meta": {"upper": None, "wb": "FittedWB"}, "meta.bottom": "Pants"},
        {"sleeve": {"length": 1}},  # an int for a float
        {"sleeve": {"length": np.float32(0.5), "sleeveless": np.True_}},
        {"collar": {"fc_angle": np.int64(80)}},
        {"flare-skirt": {"skirt-many-panels": {"panel_curve": 0.15}}},
        {"flare-skirt.skirt-many-panels.panel_curve": 0.0},  # option 0 given as 0.0
        {"sleeve": {"length": {"v": 0.5, "range": [0.2, 0.3], "type": "float"}}},  # range unread
    ]
    for design in ok:
        assert space.validate(design) == [], design
    values = space.to_flat({"sleeve": {"length": 1, "sleeveless": np.True_}})
    assert type(values["sleeve.length"]) is float and values["sleeve.sleeveless"] is True


def test_errors_come_all_and_in_parameter_order(space):
    design = {"sleeve": {"length": 9}, "meta": {"upper": 3}, "zzz": 1}
    paths = [e.path for e in space.validate(design)]
    assert paths == ["meta.upper", "sleeve.length", "zzz"]
    missing = space.validate({"meta": {"upper": "Shirt"}}, complete=True)
    assert len(missing) == len(space) - 1 and all(e.message == "missing" for e in missing)
    assert space.validate([1, 2]) == [DesignError("", "expected a mapping of parameters, got list")]


# ---- forms ----
def test_forms_round_trip(space):
    designs = sample_many(space, 50, seed=3) + [space.defaults()]
    for i, values in enumerate(designs):
        flat = space.to_flat(values, complete=True)
        full = space.to_full(values)
        assert list(flat) == list(space.paths)
        assert space.to_values(flat) == values
        assert space.to_values(full, complete=True) == values
        assert space.to_full(flat) == full
        if i < 3:  # through a YAML file and back (pure-Python YAML is slow)
            assert space.to_values(yaml.safe_load(yaml.safe_dump(full))) == values
    leaf = space.to_full({})["meta"]["upper"]
    assert leaf == {
        "v": None,
        "range": ["FittedShirt", "Shirt", None],
        "type": "select_null",
        "default_prob": 0.3,
    }
    assert "default_prob" not in space.to_full({})["sleeve"]["length"]
    assert space.to_values({}) == space.defaults()


@pytest.mark.reference
def test_reference_designs_round_trip(space, reference_records):
    for record in reference_records[:300]:
        design = record["design"]
        values = space.to_values(design, complete=True)
        again = space.to_full(values)
        assert space.to_flat(again) == space.to_flat(design)
        assert space.to_values(again) == values
    first = reference_records[0]["design"]["meta"]["upper"]
    # GarmentCode's sampler drops the default from `range` when it draws another
    # value; validation reads only `v` and `type`
    assert first["v"] == "FittedShirt" and None not in first["range"]


# ---- sampling ----
def test_sampling_is_deterministic_per_seed(space):
    assert sample(space, 7) == sample(space, 7)
    assert sample(space, 7) != sample(space, 8)
    assert sample(space, 7) == sample(space, np.random.default_rng(7))
    gen = np.random.default_rng(11)
    assert sample_many(space, 20, 11) == [sample(space, gen) for _ in range(20)]
    assert sample_many(space, 20, np.random.default_rng(11)) == sample_many(space, 20, 11)
    assert sample(space, random.Random(5)) == sample(space, random.Random(5))
    assert sample_many(space, 0, 1) == []
    many = sample_many(space, 100, 1)
    assert len({repr(d) for d in many}) == 100
    for d in many:
        assert space.validate(d, complete=True) == []
    for bad in (None, 1.5, True, "seed"):
        with pytest.raises(TypeError):
            sample(space, bad)


def _expected_default_share(p: Parameter) -> float:
    """P(value == default): default_prob, as the other branch never draws the
    default; without default_prob, the default's share of a uniform draw."""
    if p.default_prob is not None:
        return p.default_prob
    if p.type == "float":
        return 0.0
    if p.type == "int":
        return 1.0 / (p.range[1] - p.range[0] + 1)
    return 1.0 / len(p.options)


def test_default_share_matches_default_prob(space, flat_samples):
    for p in space:
        values = flat_samples[p.path]
        share = sum(1 for v in values if v == p.default and (v is None) == (p.default is None))
        share /= len(values)
        want = _expected_default_share(p)
        tol = Z * math.sqrt(want * (1 - want) / len(values)) + 1e-9
        assert abs(share - want) <= tol, (p.path, share, want)


def test_float_draws_are_uniform_in_range(space, flat_samples):
    for p in space:
        if p.type != "float":
            continue
        lo, hi = p.range
        values = np.array(flat_samples[p.path])
        assert values.min() >= lo and values.max() <= hi, p.path
        drawn = values[np.abs(values - p.default) >= 1e-4]  # the non-default branch
        if p.default_prob == 1.0:
            assert drawn.size == 0, p.path
            continue
        assert drawn.size > 0.5 * (1 - (p.default_prob or 0)) * len(values), p.path
        se = (hi - lo) / math.sqrt(12 * drawn.size)
        assert abs(drawn.mean() - (lo + hi) / 2) <= Z * se, p.path
        quarter = np.mean(drawn < lo + (hi - lo) / 4)
        assert abs(quarter - 0.25) <= Z * math.sqrt(0.25 * 0.75 / drawn.size), p.path


def test_int_draws_cover_the_inclusive_range(space, flat_samples):
    for p in space:
        if p.type != "int":
            continue
        lo, hi = p.range
        counts = Counter(flat_samples[p.path])
        assert all(type(v) is int for v in counts), p.path
        others = set(range(lo, hi + 1))
        if p.default_prob is not None:
            others.discard(p.default)
        assert set(counts) == others | {p.default}, p.path  # both ends, nothing outside
        drawn = sum(counts[v] for v in others)
        each = 1 / len(others)
        for v in others:
            assert abs(counts[v] / drawn - each) <= Z * math.sqrt(each * (1 - each) / drawn)


def test_discrete_draws_cover_all_options(space, flat_samples):
    for p in space:
        if p.numeric:
            continue
        counts = Counter(flat_samples[p.path])
        if p.default_prob == 1.0:
            assert list(counts) == [p.default], p.path
            continue
        assert set(counts) == set(p.options), p.path
        others = p.other_options if p.default_prob is not None else p.options
        drawn = sum(counts[v] for v in others)
        each = 1 / len(others)
        for v in others:
            assert abs(counts[v] / drawn - each) <= Z * math.sqrt(each * (1 - each) / drawn)
    # select_null with default null: null comes out at default_prob exactly
    upper = Counter(flat_samples["meta.upper"])
    assert abs(upper[None] / N_SAMPLES - 0.3) < 0.015
    assert abs(upper["Shirt"] / N_SAMPLES - 0.35) < 0.015


@pytest.mark.reference
def test_garment_parts_agree_loosely_with_the_reference(space, flat_samples, reference_records):
    """The reference went through rejection sampling (empty patterns, sliding
    skirts, self-intersections, too long), so only rough agreement is expected."""
    print(f"\n{'parameter':12} {'option':18} {'sampled':>8} {'reference':>10}")
    for path in ("meta.upper", "meta.wb", "meta.bottom"):
        sampled = Counter(flat_samples[path])
        name = path.split(".")[1]
        ref = Counter(r["design"]["meta"][name]["v"] for r in reference_records)
        for option in space[path].options:
            a = sampled[option] / N_SAMPLES
            b = ref[option] / len(reference_records)
            print(f"{path:12} {str(option):18} {a:8.3f} {b:10.3f}")
            assert abs(a - b) < 0.1, (path, option, a, b)


@pytest.mark.reference
def test_python_random_reproduces_garmentcode_exactly(space, reference_records):
    """random.Random(seed) makes GarmentCode's draws: replaying its generation loop
    (randomize, then a 10-character id from the same stream) finds every one of the
    1,500 reference designs, with the reference's id, in order, value for value."""
    chars = string.ascii_uppercase + string.digits
    attempts = 0
    for seed, records in ((1, reference_records[:750]), (2, reference_records[750:])):
        rng = random.Random(seed)
        for record in records:
            while True:
                attempts += 1
                design = sample(space, rng)
                if "rand_" + "".join(rng.choices(chars, k=10)) == record["id"]:
                    break
                assert attempts < 4000, "lost the reference stream"
            assert design == space.to_values(record["design"]), record["id"]
    assert attempts == 3326  # the README's count of accepted + rejected attempts
