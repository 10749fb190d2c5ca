"""Load -> save -> load reproduces every real GarmentCode pattern we have.

Two comparisons side by side: ``aipparel.pattern.differences`` (the code under
test) and ``_raw_differences`` below, written here directly on the JSON dicts so
that a bug shared by the loader and its own comparison cannot hide.
"""

from __future__ import annotations

import json
from collections import Counter

import pytest

from aipparel.pattern import Finding, Pattern, differences, load_pattern, validate

pytestmark = pytest.mark.reference

TOL = 1e-9  # cm

#: the properties dict exactly as GarmentCode writes it
GARMENTCODE_PROPERTIES = {
    "curvature_coords": "relative",
    "normalize_panel_translation": False,
    "normalized_edge_loops": True,
    "units_in_meter": 100,
}


# --------------------------------------------------------------------------- independent comparison


def _curvature(raw):
    """(type, flat numeric params, flags) of a raw curvature entry, or None."""
    if raw is None:
        return None
    if isinstance(raw, list):  # legacy bare [u, v]
        return ("quadratic", [float(x) for x in raw], ())
    if raw["type"] == "circle":
        radius, large, right = raw["params"]
        return ("circle", [float(radius)], (bool(large), bool(right)))
    return (raw["type"], [float(x) for point in raw["params"] for x in point], ())


def _stitch_multiset(raw_stitches) -> Counter:
    out: Counter = Counter()
    for st in raw_stitches:
        sides = frozenset((side["panel"], side["edge"]) for side in st[:2])
        out[(sides, len(st) == 3 and st[2] == "right_wrong")] += 1
    return out


def _close(a, b) -> bool:
    return len(a) == len(b) and all(
        abs(float(x) - float(y)) <= TOL for x, y in zip(a, b, strict=True)
    )


def _raw_differences(a: dict, b: dict) -> list[str]:
    """Differences between two specification dicts in cm (both units_in_meter 100):
    panels by name, stitches as multisets."""
    out = []
    for spec in (a, b):
        assert spec.get("properties", {}).get("units_in_meter", 100) == 100
    pa, pb = a["pattern"]["panels"], b["pattern"]["panels"]
    if set(pa) != set(pb):
        out.append(f"panel names: {sorted(set(pa) ^ set(pb))}")
    for name in sorted(set(pa) & set(pb)):
        x, y = pa[name], pb[name]
        vx, vy = x["vertices"], y["vertices"]
        if len(vx) != len(vy) or not all(_close(u, v) for u, v in zip(vx, vy, strict=False)):
            out.append(f"{name}: vertices")
        for key in ("translation", "rotation"):
            if not _close(x.get(key, [0, 0, 0]), y.get(key, [0, 0, 0])):
                out.append(f"{name}: {key}")
        if x.get("label") != y.get("label"):
            out.append(f"{name}: label")
        ex, ey = x["edges"], y["edges"]
        if len(ex) != len(ey):
            out.append(f"{name}: {len(ex)} != {len(ey)} edges")
            continue
        for i, (e, f) in enumerate(zip(ex, ey, strict=True)):
            if list(e["endpoints"]) != list(f["endpoints"]):
                out.append(f"{name}.edges[{i}]: endpoints")
            if e.get("label") != f.get("label"):
                out.append(f"{name}.edges[{i}]: label")
            ce, cf = _curvature(e.get("curvature")), _curvature(f.get("curvature"))
            if (ce is None) != (cf is None) or (
                ce is not None and (ce[0] != cf[0] or ce[2] != cf[2] or not _close(ce[1], cf[1]))
            ):
                out.append(f"{name}.edges[{i}]: curvature {ce} != {cf}")
    sa = _stitch_multiset(a["pattern"].get("stitches", []))
    sb = _stitch_multiset(b["pattern"].get("stitches", []))
    if sa != sb:
        out.append(
            f"stitches: {sum((sa - sb).values())} only in first, {sum((sb - sa).values())} only in second"
        )
    return out


def _number_types(spec: dict) -> dict[str, str]:
    """JSON path -> 'int' / 'float' for every number of every panel (name-keyed, order-free)."""
    types = {}

    def walk(value, path):
        if isinstance(value, dict):
            for k, v in value.items():
                walk(v, f"{path}.{k}")
        elif isinstance(value, list):
            for i, v in enumerate(value):
                walk(v, f"{path}[{i}]")
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            types[path] = type(value).__name__

    for name, panel in spec["pattern"]["panels"].items():
        walk(panel, f"panels.{name}")
    return types


def _roundtrip_problems(name: str, spec: dict) -> list[str]:
    """Everything that goes wrong in spec -> load -> to_spec -> JSON -> load."""
    first = load_pattern(spec)
    out = json.loads(json.dumps(first.to_spec(), allow_nan=False))
    second = load_pattern(out)
    problems = [f"{name}: {d}" for d in differences(first, second, TOL)]
    problems += [f"{name}: (raw) {d}" for d in _raw_differences(spec, out)]
    if _number_types(spec) != _number_types(out):
        changed = sorted(
            k for k, v in _number_types(spec).items() if _number_types(out).get(k) != v
        )
        problems.append(f"{name}: number types changed at {changed[:3]}")
    if out["properties"] != GARMENTCODE_PROPERTIES:
        problems.append(f"{name}: properties {out['properties']}")
    order = out["pattern"].get("panel_order")
    if order is None or sorted(order) != sorted(spec["pattern"]["panels"]):
        problems.append(f"{name}: panel_order {order}")
    elif "panel_order" in spec["pattern"] and order != spec["pattern"]["panel_order"]:
        problems.append(f"{name}: panel_order changed")
    if (out["parameters"], out["parameter_order"]) != (
        spec.get("parameters", {}),
        spec.get("parameter_order", []),
    ):
        problems.append(f"{name}: parameters changed")
    return problems


# --------------------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def reference_patterns(reference_records) -> list[tuple[str, dict, Pattern]]:
    return [
        (r["id"], r["specification"], load_pattern(r["specification"])) for r in reference_records
    ]


def _by_name(example_specs, name: str) -> dict:
    found = [spec for n, spec in example_specs if n == name]
    assert found, f"{name} missing from the reference examples"
    return found[0]


# --------------------------------------------------------------------------- round trips


def test_reference_set_is_complete(reference_records, example_specs):
    assert len(reference_records) == 1500
    assert len({r["id"] for r in reference_records}) == 1500
    assert [n for n, _ in example_specs] == [
        "dress_pencil_specification",
        "hoody_mean_specification",
        "js_mean_all_specification",
        "shirt_mean_specification",
        "sample_0_NNSewingPattern_pred_specification",
        "sample_1_NNSewingPattern_pred_specification",
    ]


def test_roundtrip_all_reference_patterns(reference_records):
    problems = []
    for record in reference_records:
        problems += _roundtrip_problems(record["id"], record["specification"])
    assert not problems, f"{len(problems)} problems, first: {problems[:10]}"


def test_roundtrip_examples_and_aipparel_outputs(example_specs):
    problems = []
    for name, spec in example_specs:
        problems += _roundtrip_problems(name, spec)
    assert not problems, problems[:10]


def test_comparisons_detect_changes(reference_records):
    """Both comparisons used above do report a difference when there is one."""
    spec = reference_records[0]["specification"]
    original = load_pattern(spec)
    name = next(iter(spec["pattern"]["panels"]))

    moved = json.loads(json.dumps(spec))
    moved["pattern"]["panels"][name]["vertices"][1][0] += 1e-6
    dropped = json.loads(json.dumps(spec))
    dropped["pattern"]["stitches"].pop()
    relabelled = json.loads(json.dumps(spec))
    relabelled["pattern"]["panels"][name]["edges"][0]["label"] = "something_else"
    flipped = json.loads(json.dumps(spec))
    st = flipped["pattern"]["stitches"][0]
    st[:] = st[:2] if len(st) == 3 else [*st, "right_wrong"]

    for changed in (moved, dropped, relabelled, flipped):
        assert differences(original, load_pattern(changed)), changed
        assert _raw_differences(spec, changed)
        assert not original.same_as(load_pattern(changed))

    # and reordering stitches or mirroring one is no difference at all
    shuffled = json.loads(json.dumps(spec))
    stitches = shuffled["pattern"]["stitches"]
    stitches.reverse()
    stitches[0][0], stitches[0][1] = stitches[0][1], stitches[0][0]
    assert differences(original, load_pattern(shuffled)) == []
    assert _raw_differences(spec, shuffled) == []


def test_panel_order_is_always_written(example_specs):
    hoody = _by_name(example_specs, "hoody_mean_specification")
    assert "panel_order" not in hoody["pattern"]
    out = load_pattern(hoody).to_spec()
    order = out["pattern"]["panel_order"]
    assert sorted(order) == sorted(hoody["pattern"]["panels"])
    assert len(order) == len(set(order))
    # what was derived is stable: saving the reloaded pattern writes the same order
    assert load_pattern(out).to_spec()["pattern"]["panel_order"] == order


def test_properties_are_garmentcodes(example_specs, reference_records):
    for spec in [s for _, s in example_specs] + [reference_records[7]["specification"]]:
        assert load_pattern(spec).to_spec()["properties"] == GARMENTCODE_PROPERTIES


def test_save_then_load(tmp_path, reference_records, example_specs):
    for spec in (
        reference_records[3]["specification"],
        _by_name(example_specs, "hoody_mean_specification"),
    ):
        pattern = load_pattern(spec)
        path = tmp_path / "nested" / "dir" / "pattern_specification.json"
        returned = pattern.save(path)
        assert returned == path
        text = path.read_text(encoding="utf-8")
        assert text.startswith('{\n  "pattern": {\n    "panels": {\n')  # indented JSON
        assert text.endswith("}\n")
        assert json.loads(text) == json.loads(json.dumps(pattern.to_spec()))
        for source in (path, str(path)):
            reloaded = load_pattern(source)
            assert differences(pattern, reloaded) == []
            assert _raw_differences(spec, json.loads(text)) == []
        assert sorted(p.name for p in path.parent.iterdir()) == [path.name]  # no temp file left


# --------------------------------------------------------------------------- validation


def test_validate_reference_patterns_has_no_errors(reference_patterns, example_specs):
    errors: list[str] = []
    warnings: Counter = Counter()
    garmentcode_examples = [(n, s) for n, s in example_specs if not n.startswith("sample_")]
    assert len(garmentcode_examples) == 4
    items = [(i, p) for i, _, p in reference_patterns]
    items += [(n, load_pattern(s)) for n, s in garmentcode_examples]
    assert len(items) == 1504
    for name, pattern in items:
        for f in validate(pattern):
            assert isinstance(f, Finding)
            if f.severity == "error":
                errors.append(f"{name}: {f}")
            else:
                assert f.severity == "warning", f
                warnings[f.code] += 1
    print(f"\nwarnings over {len(items)} GarmentCode patterns: {dict(sorted(warnings.items()))}")
    assert errors == [], errors[:10]


def test_aipparel_outputs_load_and_validate(example_specs):
    outputs = [(n, s) for n, s in example_specs if n.startswith("sample_")]
    assert len(outputs) == 2
    for name, spec in outputs:
        pattern = load_pattern(spec)
        assert len(pattern) == len(spec["pattern"]["panels"]) > 0
        findings = validate(pattern)
        assert all(isinstance(f, Finding) and f.severity in ("error", "warning") for f in findings)
        print(f"\n{name}: {Counter(f.code for f in findings)}")
