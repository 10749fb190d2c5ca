"""Loops written from their lowest vertex (aipparel.tokenizer.starts): the
rotation keeps every outline and seam, the table puts GarmentCode's start back
on held-out reference patterns, and a model carries its table."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from aipparel.demo import flared_skirt
from aipparel.model.keeper import Keeper, KeeperConfig
from aipparel.model.model import AIpparelModel
from aipparel.model.pipeline import prepare
from aipparel.model.stitches import StitchTable, pattern_topology
from aipparel.pattern.geometry import panel_outline, panel_signed_area
from aipparel.pattern.loops import lowest_vertex, reloop_pattern, reverse_panel, rotate_panel
from aipparel.pattern.spec import from_spec
from aipparel.tokenizer import PatternTokenizer, build_text_tokenizer
from aipparel.tokenizer.starts import FILE_NAME, LoopStarts


def _loop(panel) -> np.ndarray:
    return np.asarray([panel.vertices[e.start] for e in panel.edges], dtype=float)


def rotate_loops(pattern, starts: dict):
    """Each named panel's loop begun at ``starts[name]``, stitches renumbered."""
    return reloop_pattern(pattern, {name: (k, False) for name, k in starts.items()})


def _stitch_points(pattern) -> set:
    """Each stitch as the unordered pair of its two edges, each edge as its
    unordered end points (rounded): what is sewn to what, whichever way round."""
    out = set()
    for s in pattern.stitches:
        sides = []
        for side in (s.a, s.b):
            p = pattern.panels[side.panel]
            e = p.edges[side.edge]
            ends = tuple(sorted(tuple(np.round(p.vertices[i], 6)) for i in (e.start, e.end)))
            sides.append((side.panel, ends))
        out.add(tuple(sorted(sides)))
    return out


def test_a_rotated_loop_is_the_same_outline_sewn_the_same() -> None:
    skirt = flared_skirt()
    starts = {name: k + 1 for k, name in enumerate(skirt.panels)}
    turned = rotate_loops(skirt, starts)
    for name, panel in skirt.panels.items():
        got = turned.panels[name]
        k = starts[name] % len(panel.edges)
        np.testing.assert_array_equal(_loop(got), np.roll(_loop(panel), -k, axis=0))
        assert [e.kind for e in got.edges] == [
            panel.edges[(i + k) % len(panel.edges)].kind for i in range(len(panel.edges))
        ]
        assert got.translation == panel.translation and got.rotation == panel.rotation
        back = rotate_panel(got, -k)
        assert back == panel
    assert _stitch_points(turned) == _stitch_points(skirt)


def test_a_reversed_loop_is_the_same_outline_run_the_other_way() -> None:
    skirt = flared_skirt()
    for panel in skirt.panels.values():
        back = reverse_panel(panel)
        assert panel_signed_area(back) == pytest.approx(-panel_signed_area(panel))
        a, b = panel_outline(panel), panel_outline(back)
        # the same curve, point for point, traced backwards (curvature mirrored)
        if len(a) == len(b) and np.allclose(a[0], a[-1]):
            np.testing.assert_allclose(a[::-1], b, atol=1e-6)
        else:
            np.testing.assert_allclose(a[[0, *range(len(a) - 1, 0, -1)]], b, atol=1e-6)
        assert reverse_panel(back) == panel


def test_the_canonical_loop_runs_counter_clockwise_from_the_lowest_vertex() -> None:
    skirt = flared_skirt()
    turned = rotate_loops(skirt, {name: k + 1 for k, name in enumerate(skirt.panels)})
    mirrored = turned.replace(panels={n: reverse_panel(p) for n, p in turned.panels.items()})
    for start in (turned, mirrored):
        table = LoopStarts.fit([start], names=start.panels)
        canon = table.canonical(start)
        assert all(lowest_vertex(p) == 0 for p in canon.panels.values())
        assert all(panel_signed_area(p) > 0 for p in canon.panels.values())
        assert table.canonical(canon) == canon
        assert table.restore(canon) == start  # GarmentCode's start and direction back
        assert _stitch_points(canon) == _stitch_points(start)


@pytest.fixture(scope="module")
def reference_patterns(reference_records):
    return [from_spec(r["specification"]) for r in reference_records]


@pytest.mark.reference
def test_the_table_restores_garmentcodes_start_on_held_out_patterns(reference_patterns):
    train, held = reference_patterns[:1200], reference_patterns[1200:]
    table = LoopStarts.fit(train)
    plain = PatternTokenizer(build_text_tokenizer())
    tok = PatternTokenizer(build_text_tokenizer(), starts=table)
    panels = restored = stitches = kept = 0
    for p in held:
        enc = tok.encode(p)
        got = tok.decode(enc.ids, enc.params).pattern
        ref_enc = plain.encode(p)
        ref = plain.decode(ref_enc.ids, ref_enc.params).pattern
        for name, panel in ref.panels.items():
            a, b = _loop(got.panels[name]), _loop(panel)
            panels += 1
            restored += a.shape == b.shape and np.allclose(a - a[0], b - b[0], atol=1e-3)
            # whatever the start and direction, the corners are the same
            np.testing.assert_allclose(
                np.sort(a - a.mean(0), axis=0), np.sort(b - b.mean(0), axis=0), atol=1e-3
            )
        truth = {s.key() for s in ref.stitches}
        stitches += len(truth)
        kept += len(truth & {s.key() for s in got.stitches})
    assert restored / panels >= 0.995, restored / panels
    assert kept / stitches >= 0.99, kept / stitches


@pytest.mark.reference
def test_canonical_waistbands_start_one_way(reference_records):
    """GarmentCode starts a straight waistband going up (clockwise) and a fitted
    one going along (counter-clockwise); written counter-clockwise from the
    lowest vertex, both go along, and fitting the table picks waistbands (and
    not sleeves, which GarmentCode starts alike) to be written so."""
    by_kind: dict[str, list[float]] = {}
    for r in reference_records:
        wb = r["design"]["meta"]["wb"]["v"]
        p = from_spec(r["specification"])
        if wb is None or "wb_back" not in p.panels:
            continue
        raw = p.panels["wb_back"]
        canon = LoopStarts(names={"wb_back"}).canonical(p).panels["wb_back"]
        for label, panel in (("raw", raw), ("canonical", canon)):
            v = np.asarray(panel.vertices, dtype=float)
            d = v[panel.edges[0].end] - v[panel.edges[0].start]
            by_kind.setdefault(f"{label} {wb}", []).append(float(np.arctan2(d[1], d[0])))
    up = lambda a: float(np.mean(np.abs(np.sin(a))))  # noqa: E731  1: vertical, 0: along
    assert up(by_kind["raw StraightWB"]) > 0.9 and up(by_kind["raw FittedWB"]) < 0.3
    assert up(by_kind["canonical StraightWB"]) < 0.3 and up(by_kind["canonical FittedWB"]) < 0.3
    table = LoopStarts.fit(from_spec(r["specification"]) for r in reference_records[:600])
    assert {"wb_back", "wb_front", "skirt_front", "skirt_back"} <= table.names
    assert not {"left_sleeve_f", "left_ftorso", "skirt_panel_0"} & table.names


def test_the_table_file_round_trips_and_a_broken_one_is_named(tmp_path) -> None:
    skirt = flared_skirt()
    table = LoopStarts.fit([rotate_loops(skirt, dict.fromkeys(skirt.panels, 1))], names=skirt.panels)
    table.save(tmp_path)
    again = LoopStarts.load(tmp_path)
    assert again.exact == table.exact and again.by_count == table.by_count
    assert again.names == table.names and table.exact
    assert LoopStarts.load(tmp_path / "nothing") is None
    (tmp_path / FILE_NAME).write_text("{not json")
    with pytest.raises(ValueError, match=FILE_NAME):
        LoopStarts.load(tmp_path)
    (tmp_path / FILE_NAME).write_text(json.dumps({"format": "aipparel-loop-starts/2", "names": [], "exact": {"a|LL": [0, -1]}, "by_count": {}}))  # fmt: skip
    with pytest.raises(ValueError, match="exact"):
        LoopStarts.load(tmp_path)


def test_a_model_carries_its_table_and_copies_an_edit_with_garmentcodes_start(
    tiny_model_dir, tmp_path
) -> None:
    """With loops written from their lowest vertex, a keeper that keeps every
    panel still writes the source back as it was, starts included."""
    skirt = flared_skirt()
    turned = rotate_loops(skirt, {name: 1 for name in skirt.panels})  # starts off the lowest
    model = AIpparelModel.from_pretrained(tiny_model_dir)
    model.tokenizer.starts = LoopStarts.fit([turned], names=turned.panels)
    model.save_pretrained(tmp_path / "m")
    model = AIpparelModel.from_pretrained(tmp_path / "m")
    assert model.tokenizer.starts is not None and (tmp_path / "m" / FILE_NAME).exists()
    model.stitch_table = StitchTable.count([])
    torch.manual_seed(0)
    model.keeper = Keeper(KeeperConfig(threshold=0.0))
    plan = pattern_topology(turned)[0]
    req = prepare(pattern=turned, instruction="make it longer", model=model)
    g = model.generate([req.prompt], max_new_tokens=1500, texts=[req.words], plans=[plan])[0]
    for name, panel in turned.panels.items():
        got = g.pattern.panels[name]
        assert [e.kind for e in got.edges] == [e.kind for e in panel.edges]
        a, b = _loop(got), _loop(panel)
        np.testing.assert_allclose(a - a[0], b - b[0], atol=0.05)
    assert pattern_topology(g.pattern) == pattern_topology(turned)
    # a model saved without a table leaves none behind
    model.tokenizer.starts = None
    model.save_pretrained(tmp_path / "m")
    assert not (tmp_path / "m" / FILE_NAME).exists()
