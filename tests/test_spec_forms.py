"""Every input form the loader accepts, and what it writes back."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from aipparel.pattern import (
    Circle,
    Cubic,
    Quadratic,
    SpecError,
    Stitch,
    StitchSide,
    differences,
    is_valid,
    load_pattern,
    validate,
)
from aipparel.pattern.geometry import panel_signed_area, sample_edge


def _spec() -> dict:
    """A small two-panel pattern in full GarmentCode form, ints and floats mixed."""
    return {
        "pattern": {
            "panels": {
                "front": {
                    "translation": [0, 100.5, 20],
                    "rotation": [0, 0, 0],
                    "vertices": [[0, 0], [40, 0], [42.5, 30], [20, 38.25], [-2.5, 30]],
                    "edges": [
                        {"endpoints": [0, 1], "label": "lower_interface"},
                        {
                            "endpoints": [1, 2],
                            "curvature": {"type": "quadratic", "params": [[0.5, 0.1]]},
                        },
                        {
                            "endpoints": [2, 3],
                            "curvature": {"type": "circle", "params": [30, 0, 1]},
                        },
                        {
                            "endpoints": [3, 4],
                            "curvature": {"type": "cubic", "params": [[0.3, -0.1], [0.7, 0.05]]},
                            "label": "left_collar",
                        },
                        {"endpoints": [4, 0]},
                    ],
                    "label": "body",
                },
                "back": {
                    "translation": [0.0, 100.5, -20.0],
                    "rotation": [0, 180, 0],
                    "vertices": [[0, 0], [40, 0], [40, 35], [0, 35]],
                    "edges": [
                        {"endpoints": [0, 1]},
                        {"endpoints": [1, 2]},
                        {
                            "endpoints": [2, 3],
                            "curvature": {"type": "circle", "params": [25.5, 1, 1]},
                        },
                        {"endpoints": [3, 0]},
                    ],
                    "label": "body",
                },
            },
            "stitches": [
                [{"panel": "front", "edge": 1}, {"panel": "back", "edge": 3}],
                [{"panel": "front", "edge": 4}, {"panel": "back", "edge": 1}, "right_wrong"],
            ],
            "panel_order": ["front", "back"],
        },
        "parameters": {},
        "parameter_order": [],
        "properties": {
            "curvature_coords": "relative",
            "normalize_panel_translation": False,
            "normalized_edge_loops": True,
            "units_in_meter": 100,
        },
    }


def _roundtrip(spec) -> dict:
    return json.loads(load_pattern(spec).to_json())


# --------------------------------------------------------------------------- numbers and defaults


def test_int_and_float_numbers_are_preserved():
    out = _roundtrip(_spec())
    front = out["pattern"]["panels"]["front"]
    assert front["vertices"][0] == [0, 0] and all(type(c) is int for c in front["vertices"][0])
    assert type(front["vertices"][2][0]) is float and front["vertices"][2][0] == 42.5
    assert front["translation"] == [0, 100.5, 20]
    assert [type(c) for c in front["translation"]] == [int, float, int]
    assert [type(c) for c in out["pattern"]["panels"]["back"]["translation"]] == [float] * 3
    assert front["edges"][2]["curvature"] == {"type": "circle", "params": [30, 0, 1]}
    assert type(front["edges"][2]["curvature"]["params"][0]) is int
    # in the text itself: an int 0 is written 0, not 0.0
    text = load_pattern(_spec()).to_json(indent=None)
    assert '"vertices": [[0, 0], [40, 0], [42.5, 30], [20, 38.25], [-2.5, 30]]' in text
    assert '"rotation": [0, 180, 0]' in text


def test_full_form_roundtrips_unchanged():
    spec = _spec()
    assert _roundtrip(spec) == spec
    assert json.dumps(_roundtrip(spec), sort_keys=True) == json.dumps(spec, sort_keys=True)


def test_missing_optional_keys():
    spec = _spec()
    del spec["pattern"]["panel_order"]
    del spec["parameters"], spec["parameter_order"], spec["properties"]
    for panel in spec["pattern"]["panels"].values():
        del panel["translation"], panel["rotation"], panel["label"]
        for edge in panel["edges"]:
            edge.pop("label", None)
    pattern = load_pattern(spec)
    assert pattern.panels["front"].translation == (0, 0, 0)
    assert pattern.panels["front"].rotation == (0, 0, 0)
    assert pattern.panels["front"].label is None
    assert all(e.label is None for e in pattern.panels["front"].edges)
    assert pattern.panel_order is None

    out = json.loads(pattern.to_json())
    front = out["pattern"]["panels"]["front"]
    assert front["translation"] == [0, 0, 0] and front["rotation"] == [0, 0, 0]
    assert "label" not in front
    assert all("label" not in e for e in front["edges"])
    assert sorted(out["pattern"]["panel_order"]) == ["back", "front"]
    assert out["parameters"] == {} and out["parameter_order"] == []
    assert out["properties"] == _spec()["properties"]
    assert [s.right_wrong for s in pattern.stitches] == [False, True]


def test_missing_stitches_means_none():
    spec = _spec()
    del spec["pattern"]["stitches"]
    pattern = load_pattern(spec)
    assert pattern.stitches == ()
    assert json.loads(pattern.to_json())["pattern"]["stitches"] == []


def test_derived_panel_order_goes_by_placement():
    spec = _spec()
    del spec["pattern"]["panel_order"]
    panels = spec["pattern"]["panels"]
    panels["front"]["translation"] = [15, 100, 0]
    panels["back"]["translation"] = [-15, 100, 0]
    assert load_pattern(spec).to_spec()["pattern"]["panel_order"] == ["back", "front"]
    # an explicit order wins over placement
    spec["pattern"]["panel_order"] = ["front", "back"]
    assert load_pattern(spec).to_spec()["pattern"]["panel_order"] == ["front", "back"]


def test_legacy_bare_list_quadratic():
    spec = _spec()
    spec["pattern"]["panels"]["front"]["edges"][1]["curvature"] = [0.5, 0.2]
    pattern = load_pattern(spec)
    assert pattern.panels["front"].edges[1].curvature == Quadratic((0.5, 0.2))
    out = json.loads(pattern.to_json())
    assert out["pattern"]["panels"]["front"]["edges"][1]["curvature"] == {
        "type": "quadratic",
        "params": [[0.5, 0.2]],
    }


def test_curvature_values():
    edges = load_pattern(_spec()).panels["front"].edges
    assert edges[0].curvature is None and edges[0].kind == "line"
    assert edges[1].curvature == Quadratic((0.5, 0.1))
    assert edges[2].curvature == Circle(30, False, True)
    assert edges[3].curvature == Cubic((0.3, -0.1), (0.7, 0.05))
    assert [e.kind for e in edges] == ["line", "quadratic", "circle", "cubic", "line"]
    assert [e.label for e in edges] == ["lower_interface", None, None, "left_collar", None]


# --------------------------------------------------------------------------- units


@pytest.mark.parametrize(("units", "factor"), [(1000, 0.1), (1, 100.0), (100, 1.0)])
def test_units_are_scaled_to_cm(units, factor):
    cm = _spec()
    spec = copy.deepcopy(cm)
    spec["properties"]["units_in_meter"] = units
    for panel in spec["pattern"]["panels"].values():
        panel["vertices"] = [[c / factor for c in v] for v in panel["vertices"]]
        panel["translation"] = [c / factor for c in panel["translation"]]
        for edge in panel["edges"]:
            c = edge.get("curvature")
            if c and c["type"] == "circle":
                c["params"][0] = c["params"][0] / factor
    pattern = load_pattern(spec)
    reference = load_pattern(cm)
    assert differences(pattern, reference, tol=1e-9) == []
    front, ref = pattern.panels["front"], reference.panels["front"]
    np.testing.assert_allclose(front.vertices, ref.vertices, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(front.translation, ref.translation, rtol=1e-12)
    assert front.edges[2].curvature.radius == pytest.approx(30, rel=1e-12)
    # relative Bezier controls and rotations are not lengths: unchanged
    assert front.edges[1].curvature == Quadratic((0.5, 0.1))
    assert front.edges[3].curvature == Cubic((0.3, -0.1), (0.7, 0.05))
    assert pattern.panels["back"].rotation == (0, 180, 0)
    # always saved in cm, and reloading does not scale a second time
    out = json.loads(pattern.to_json())
    assert out["properties"]["units_in_meter"] == 100
    assert differences(load_pattern(out), reference, tol=1e-9) == []


def test_unit_scale_in_mm_by_value():
    spec = _spec()
    spec["properties"]["units_in_meter"] = 1000
    front = load_pattern(spec).panels["front"]
    assert front.vertices[1] == pytest.approx((4.0, 0.0))
    assert front.translation == pytest.approx((0.0, 10.05, 2.0))
    assert front.edges[2].curvature.radius == pytest.approx(3.0)
    assert front.edges[1].curvature == Quadratic((0.5, 0.1))
    metres = _spec()
    metres["properties"]["units_in_meter"] = 1
    back = load_pattern(metres).panels["back"]
    assert back.vertices[2] == pytest.approx((4000.0, 3500.0))
    assert back.edges[2].curvature.radius == pytest.approx(2550.0)
    assert back.rotation == (0, 180, 0)


# --------------------------------------------------------------------------- unnormalised edge loops


def _shuffled(spec: dict, panel: str, vertex_order: list[int], edge_order: list[int], extra_vertex):
    """The same pattern written with ``normalized_edge_loops: false``: vertices listed
    in ``vertex_order`` (plus an unused one), edges in ``edge_order``."""
    out = copy.deepcopy(spec)
    raw = out["pattern"]["panels"][panel]
    old_vertices, old_edges = raw["vertices"], raw["edges"]
    vertices = [old_vertices[i] for i in vertex_order]
    vertices.insert(2, extra_vertex)
    new_index = {old: (k if k < 2 else k + 1) for k, old in enumerate(vertex_order)}
    edges = []
    for j in edge_order:
        e = copy.deepcopy(old_edges[j])
        e["endpoints"] = [new_index[v] for v in e["endpoints"]]
        edges.append(e)
    raw["vertices"], raw["edges"] = vertices, edges
    for st in out["pattern"]["stitches"]:
        for side in st[:2]:
            if side["panel"] == panel:
                side["edge"] = edge_order.index(side["edge"])
    out["properties"]["normalized_edge_loops"] = False
    return out


def test_unnormalized_edge_loops_are_rechained():
    spec = _spec()
    spec["pattern"]["stitches"].append(
        [{"panel": "front", "edge": 0}, {"panel": "front", "edge": 3}]
    )
    original = load_pattern(spec)
    edge_order = [2, 4, 0, 3, 1]  # the file starts with the original edge 2
    messy = _shuffled(spec, "front", [3, 0, 4, 1, 2], edge_order, [99.0, 99.0])
    assert messy["pattern"]["panels"]["front"]["edges"][0]["endpoints"] != [0, 1]

    pattern = load_pattern(messy)
    got, want = pattern.panels["front"], original.panels["front"]
    n = len(want.edges)
    assert len(got.vertices) == n  # the unused vertex is dropped
    assert [(e.start, e.end) for e in got.edges] == [(k, (k + 1) % n) for k in range(n)]

    # the loop starts at the file's first edge, in its direction: a rotation of the original
    offset = edge_order[0]
    for k in range(n):
        old = (k + offset) % n
        assert got.vertices[k] == want.vertices[old]
        assert got.edges[k].curvature == want.edges[old].curvature
        assert got.edges[k].label == want.edges[old].label
    assert panel_signed_area(got) == pytest.approx(panel_signed_area(want), rel=1e-12)
    got_outline = np.vstack(
        [sample_edge(got.vertices[e.start], got.vertices[e.end], e.curvature, 8) for e in got.edges]
    )
    want_outline = np.vstack(
        [
            sample_edge(want.vertices[e.start], want.vertices[e.end], e.curvature, 8)
            for e in want.edges
        ]
    )
    np.testing.assert_allclose(got_outline, np.roll(want_outline, -9 * offset, axis=0), atol=1e-9)

    # stitches still join the same physical edges
    def physical(pat, side):
        p = pat.panels[side.panel]
        e = p.edges[side.edge]
        return side.panel, p.vertices[e.start], p.vertices[e.end], e.curvature

    assert len(pattern.stitches) == len(original.stitches) == 3
    for new, old in zip(pattern.stitches, original.stitches, strict=True):
        assert new.right_wrong == old.right_wrong
        assert physical(pattern, new.a) == physical(original, old.a)
        assert physical(pattern, new.b) == physical(original, old.b)
    expected = {
        Stitch(
            StitchSide(s.a.panel, (s.a.edge - offset) % n if s.a.panel == "front" else s.a.edge),
            StitchSide(s.b.panel, (s.b.edge - offset) % n if s.b.panel == "front" else s.b.edge),
            s.right_wrong,
        ).key()
        for s in original.stitches
    }
    assert {s.key() for s in pattern.stitches} == expected

    # the untouched panel is unchanged, and the result is saved as normalised
    assert pattern.panels["back"] == original.panels["back"]
    out = json.loads(pattern.to_json())
    assert out["properties"]["normalized_edge_loops"] is True
    assert differences(load_pattern(out), pattern) == []
    assert not [f for f in validate(pattern) if f.severity == "error" or f.code == "unused_vertex"]


def test_unnormalized_flag_on_normalised_file_changes_nothing():
    spec = _spec()
    spec["properties"]["normalized_edge_loops"] = False
    assert differences(load_pattern(spec), load_pattern(_spec())) == []


def test_unnormalized_loop_with_bad_vertex_index_is_reported_not_crashed():
    spec = _spec()
    spec["properties"]["normalized_edge_loops"] = False
    edges = spec["pattern"]["panels"]["back"]["edges"]
    edges[1]["endpoints"] = [1, 9]
    edges[2]["endpoints"] = [9, 3]
    with pytest.raises(SpecError):
        load_pattern(spec)
    pattern = load_pattern(spec, check=False)
    assert "index_out_of_range" in {f.code for f in validate(pattern)}


# --------------------------------------------------------------------------- stitches


def test_right_wrong_roundtrip():
    pattern = load_pattern(_spec())
    assert [s.right_wrong for s in pattern.stitches] == [False, True]
    out = json.loads(pattern.to_json())["pattern"]["stitches"]
    assert out[0] == [{"panel": "front", "edge": 1}, {"panel": "back", "edge": 3}]
    assert out[1] == [{"panel": "front", "edge": 4}, {"panel": "back", "edge": 1}, "right_wrong"]


def test_stitch_key_is_order_free():
    a, b = StitchSide("front", 1), StitchSide("back", 3)
    assert Stitch(a, b).key() == Stitch(b, a).key()
    assert Stitch(a, b).key() != Stitch(a, b, right_wrong=True).key()
    assert Stitch(a, b).key() != Stitch(a, StitchSide("back", 2)).key()

    spec = _spec()
    mirrored = copy.deepcopy(spec)
    stitches = mirrored["pattern"]["stitches"]
    stitches.reverse()
    stitches[0][0], stitches[0][1] = stitches[0][1], stitches[0][0]
    assert load_pattern(spec).same_as(load_pattern(mirrored))
    flag_lost = copy.deepcopy(spec)
    flag_lost["pattern"]["stitches"][1] = flag_lost["pattern"]["stitches"][1][:2]
    assert not load_pattern(spec).same_as(load_pattern(flag_lost))
    duplicated = copy.deepcopy(spec)
    duplicated["pattern"]["stitches"].append(copy.deepcopy(spec["pattern"]["stitches"][0]))
    assert differences(load_pattern(spec), load_pattern(duplicated))


# --------------------------------------------------------------------------- sources and checks


def test_load_from_path_dict_and_json_string(tmp_path):
    spec = _spec()
    path = tmp_path / "p_specification.json"
    path.write_text(json.dumps(spec), encoding="utf-8")
    reference = load_pattern(spec)
    for source in (path, str(path), json.dumps(spec), "  \n" + json.dumps(spec, indent=2)):
        assert differences(load_pattern(source), reference) == [], source
    assert load_pattern(reference) is reference
    # the dict is not modified by loading
    assert spec == _spec()


def _bad_index_spec() -> dict:
    spec = _spec()
    panel = spec["pattern"]["panels"]["back"]
    panel["vertices"] += [[-5, 20], [-5, 10]]  # 6 vertices
    panel["edges"][3]["endpoints"] = [3, 9]
    return spec


def test_check_raises_spec_error_with_json_path(tmp_path):
    with pytest.raises(SpecError) as info:
        load_pattern(_bad_index_spec())
    err = info.value
    assert err.path == "panels.back.edges[3].endpoints[1]"
    assert str(err) == "panels.back.edges[3].endpoints[1]: vertex 9 does not exist (6 vertices)"
    assert isinstance(err, ValueError)

    path = tmp_path / "bad.json"
    path.write_text(json.dumps(_bad_index_spec()), encoding="utf-8")
    with pytest.raises(SpecError) as info:
        load_pattern(path)
    assert info.value.source == str(path)
    assert (
        str(info.value)
        == f"{path}: panels.back.edges[3].endpoints[1]: vertex 9 does not exist (6 vertices)"
    )


def test_check_false_leaves_it_to_validate():
    pattern = load_pattern(_bad_index_spec(), check=False)
    assert pattern.panels["back"].edges[3].end == 9
    findings = validate(pattern)
    bad = [f for f in findings if f.code == "index_out_of_range"]
    assert len(bad) == 1
    assert bad[0].severity == "error"
    assert bad[0].path == "panels.back.edges[3].endpoints[1]"
    assert (bad[0].panel, bad[0].edge) == ("back", 3)
    assert not is_valid(findings)
    assert is_valid(validate(load_pattern(_spec())))


def test_check_refuses_stitch_to_missing_edge():
    spec = _spec()
    spec["pattern"]["stitches"][1][1]["edge"] = 7
    with pytest.raises(SpecError) as info:
        load_pattern(spec)
    assert info.value.path == "stitches[1][1].edge"
    codes = {f.code for f in validate(load_pattern(spec, check=False))}
    assert "stitch_missing_edge" in codes
