"""The stitch plan (aipparel.model.stitches): counted from real GarmentCode
patterns it sews their plans as they are sewn, falls back on pairs of panels for
plans never seen whole, saves and loads, and generation writes its tags."""

from __future__ import annotations

import pytest

from aipparel.model.model import AIpparelModel
from aipparel.model.pipeline import prepare
from aipparel.model.stitches import StitchTable, pattern_topology
from aipparel.pattern.spec import from_spec
from aipparel.tokenizer.commands import canonical_order
from aipparel.train.planner import score_stitch_plans


@pytest.fixture(scope="module")
def reference_patterns(reference_records):
    return [from_spec(r["specification"]) for r in reference_records]


def test_a_pattern_topology_names_edges_by_plan_index(reference_patterns) -> None:
    p = reference_patterns[0]
    plan, stitches = pattern_topology(p)
    order = canonical_order(p.panels)
    assert [n for n, _ in plan] == order
    assert len(stitches) == len(p.stitches)
    for (i, e), (j, f) in stitches:
        assert (i, e) < (j, f)
        assert e < plan[i][1] and f < plan[j][1]
    sewn = {frozenset({(s.a.panel, s.a.edge), (s.b.panel, s.b.edge)}) for s in p.stitches}
    assert {frozenset({(order[i], e), (order[j], f)}) for (i, e), (j, f) in stitches} == sewn


def test_counted_plans_sew_real_garments_as_garmentcode_does(reference_patterns) -> None:
    train, held = reference_patterns[:1200], reference_patterns[1200:]
    table = StitchTable.count(train)
    assert table.garments == 1200
    seen = score_stitch_plans(table, train)
    assert seen["plans_seen"] == 100.0
    assert seen["stitches"] >= 90.0, seen  # measured 95.9
    new = score_stitch_plans(table, held)
    assert 20.0 < new["plans_seen"] < 90.0, new  # measured 54.7
    # plans never seen whole: the nearest seen plan with the same panels, then
    # pairs of panels (measured 74.4%)
    assert new["stitches_unseen_plans"] >= 60.0, new


def test_a_stitch_plan_sews_each_edge_at_most_once(reference_patterns) -> None:
    table = StitchTable.count(reference_patterns[:300])
    for p in reference_patterns[300:400]:
        plan, _ = pattern_topology(p)
        got = table.stitches(plan)
        edges = [side for st in got for side in st]
        assert len(edges) == len(set(edges))
        assert all(e < plan[i][1] for i, e in edges)
    assert table.stitches([("no_such_panel", 4)]) == []


def test_the_table_saves_and_loads(reference_patterns, tmp_path) -> None:
    table = StitchTable.count(reference_patterns[:50])
    table.save(tmp_path)
    back = StitchTable.load(tmp_path)
    plan, _ = pattern_topology(reference_patterns[60])
    assert back.stitches(plan) == table.stitches(plan)
    assert StitchTable.load(tmp_path / "none") is None
    assert len(back.exact) == len(table.exact) and back.garments == 50
    (tmp_path / "stitches.npz").write_bytes(b"{broken")
    with pytest.raises(ValueError, match="stitches.npz"):
        StitchTable.load(tmp_path)


def test_generation_writes_the_planned_stitches(tiny_model_dir, reference_patterns, tmp_path):
    """An untrained decoder, kept to a real garment's plan and its stitch plan,
    writes exactly that garment's panels and stitches."""
    model = AIpparelModel.from_pretrained(tiny_model_dir)
    truth = reference_patterns[7]
    plan, stitches = pattern_topology(truth)
    model.stitch_table = StitchTable.count([truth])
    prompt = prepare("a garment", model=model).prompt
    g = model.generate([prompt], max_new_tokens=1500, texts=["a garment"], plans=[plan])[0]
    assert pattern_topology(g.pattern) == (plan, stitches)
    loose = model.generate(
        [prompt], max_new_tokens=1500, texts=["a garment"], plans=[plan], stitch_plans=False
    )[0]
    assert pattern_topology(loose.pattern)[1] != stitches
    model.save_pretrained(tmp_path / "m")
    assert AIpparelModel.from_pretrained(tmp_path / "m").stitch_table is not None


def test_feeding_forced_tokens_together_changes_nothing(tiny_model_dir, reference_patterns):
    """Planned names, tags and panel markers fed with the token before them give
    the same tokens and values as one token a step (greedy), alone and in a
    batch; sampling still writes exactly the plan."""
    import numpy as np

    model = AIpparelModel.from_pretrained(tiny_model_dir)
    model.stitch_table = StitchTable.count(reference_patterns[:200])
    plans = [pattern_topology(p)[0] for p in reference_patterns[3:6]]
    texts = ["a dress", "something for a walk", "wide trousers"]
    prompts = [prepare(t, model=model).prompt for t in texts]
    kw = dict(max_new_tokens=1500, texts=texts, plans=plans)
    slow = model.generate(prompts, feed_forced=False, **kw)
    fast = model.generate(prompts, feed_forced=True, **kw)
    alone = model.generate(prompts[1:2], feed_forced=True, **{**kw, "texts": texts[1:2],
                                                                "plans": plans[1:2]})  # fmt: skip
    for a, b in zip(slow, fast, strict=True):
        assert list(a.ids) == list(b.ids)
        np.testing.assert_allclose(a.params, b.params, atol=1e-4)
        assert pattern_topology(b.pattern)[0] == pattern_topology(a.pattern)[0]
    assert list(alone[0].ids) == list(fast[1].ids)
    sampled = model.generate(prompts, feed_forced=True, temperature=0.8, seed=5, **kw)
    for plan, g in zip(plans, sampled, strict=True):
        assert pattern_topology(g.pattern)[0] == plan
