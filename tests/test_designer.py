"""The garment designer: design codes round-trip GarmentCode's own designs, a
certain prediction builds the design's own pattern, the network learns a handful
of designs, and `aipparel train-planner --only designer` trains one that
generation then uses."""

from __future__ import annotations

import json
import shutil

import numpy as np
import torch
from typer.testing import CliRunner

from aipparel.cli import app
from aipparel.garments import DesignSpace, build, sample_many
from aipparel.model.designer import DesignCodec, Designer, DesignerConfig, build_design

runner = CliRunner()


def _codes(codec: DesignCodec, design) -> tuple[np.ndarray, np.ndarray]:
    """A prediction that is certain of ``design``: one-hot options, exact values."""
    cats, nums = codec.encode(design)
    probs = np.zeros(codec.n_logits, dtype=np.float32)
    probs[codec.offsets[:-1] + cats] = 1.0
    return probs, nums


def _built(codec: DesignCodec, n: int, seed: int):
    """(design, its pattern, a certain prediction of it) for the sampled designs
    that GarmentCode builds (the sampler's caller skips the others)."""
    for design in sample_many(DesignSpace.default(), n, seed=seed):
        try:
            pattern = build(design)
        except Exception:  # a draw GarmentCode refuses
            continue
        yield design, pattern, *_codes(codec, design)


def _flat_close(space, a, b) -> list[str]:
    fa, fb = space.to_flat(a, complete=True), space.to_flat(b, complete=True)
    return [
        k
        for k in fa
        if not (
            fa[k] == fb[k]
            or (isinstance(fa[k], float) and abs(fa[k] - fb[k]) <= 1e-6 * (1 + abs(fa[k])))
        )
    ]


def test_codes_round_trip_garmentcodes_own_designs(reference_records) -> None:
    """GarmentCode's 1,500 sampled designs (the reference) come back from their codes,
    and a certain prediction of one builds the pattern GarmentCode made of it."""
    codec = DesignCodec()
    space = codec.space
    for rec in reference_records:
        design = space.to_values(rec["design"], complete=True)
        cats, nums = codec.encode(design)
        assert cats.shape == (len(codec.discrete),) and nums.shape == (len(codec.numeric),)
        assert ((nums >= 0) & (nums <= 1)).all()
        assert _flat_close(space, design, codec.decode(cats, nums)) == [], rec["id"]
    rec = reference_records[0]
    probs, nums = _codes(codec, space.to_values(rec["design"], complete=True))
    _, pattern, used = build_design(codec, probs, nums)
    assert used == 1
    assert sorted(pattern.panels) == sorted(rec["specification"]["pattern"]["panels"])


def test_a_certain_prediction_builds_the_designs_own_pattern() -> None:
    codec = DesignCodec()
    space = DesignSpace.default()
    built = 0
    for design in sample_many(space, 40, seed=11):
        try:
            truth = build(design)
        except Exception:  # GarmentCode refuses some draws; the sampler's caller skips them
            continue
        probs, nums = _codes(codec, design)
        got, pattern, used = build_design(codec, probs, nums)
        if got is None:  # the design builds but does not validate: no candidate may be it
            continue
        built += 1
        if used == 1:
            assert pattern.same_as(truth, tol=1e-6)
    assert built >= 10


def test_fitting_a_source_moves_a_loose_reading_to_its_design() -> None:
    """fit_source: a reading of an edit source with an option wrong and its
    measures 0.15 of their ranges off (the design reader's typical error) comes
    back nearer to the source, most of the way, within its build budget; the
    source's own design is at distance 0 and stays where it is."""
    from aipparel.model.designer import fit_source, source_distance

    codec = DesignCodec()
    rng = np.random.default_rng(3)
    checked = 0
    for design, source, probs, nums in _built(codec, 30, seed=5):
        assert source_distance(source, source) == 0.0
        cats, same = fit_source(codec, probs, nums, source, builds=30)
        np.testing.assert_array_equal(same, nums)  # nothing builds nearer than 0
        used = codec.used(design) > 0
        loose = np.clip(nums + np.where(used, rng.choice([-0.15, 0.15], len(nums)), 0), 0, 1)
        # a discrete parameter read wrong, its true option the second likeliest
        wrong = probs.copy()
        parts = codec.split_logits(wrong)
        i = int(np.argmax([len(p) for p in parts]))
        true = int(parts[i].argmax())
        parts[i][:] = 0.0
        parts[i][(true + 1) % len(parts[i])], parts[i][true] = 0.7, 0.3
        try:
            before = source_distance(build(codec.decode(
                np.array([int(p.argmax()) for p in parts]), loose)), source)  # fmt: skip
        except Exception:
            continue
        cats, fitted = fit_source(codec, wrong, loose, source, builds=120)
        after = source_distance(build(codec.decode(cats, fitted)), source)
        assert after <= before
        if before > 1.0:
            checked += 1
            assert after < 0.5 * before, (before, after)
        if checked == 3:
            break
    assert checked == 3


def test_a_picture_picks_the_candidate_that_draws_like_it() -> None:
    """build_design with the input picture: where the designer is wrong about a
    part (the true option second likeliest), the candidate drawn like the picture
    is the answer; a picture no candidate draws like (a blank one) leaves the
    choice as it was."""
    from aipparel.data.images import garment_images
    from aipparel.model.designer import match_picture
    from aipparel.model.tasks import pixels

    codec = DesignCodec()
    for design, truth, probs, nums in _built(codec, 30, seed=8):
        parts = codec.split_logits(probs)
        cats, _ = codec.encode(design)
        for i, p in enumerate(parts):  # a part whose other option builds other panels
            if len(p) != 2:
                continue
            other = cats.copy()
            other[i] = 1 - cats[i]
            try:
                wrong = build(codec.decode(other, nums))
            except Exception:
                continue
            if sorted(wrong.panels) != sorted(truth.panels):
                break
        else:
            continue
        p[:] = 0.0
        p[1 - cats[i]], p[cats[i]] = 0.6, 0.4
        _, chosen, _ = build_design(codec, probs, nums)
        assert sorted(chosen.panels) == sorted(wrong.panels)  # the likelier reading
        picture = match_picture(pixels([garment_images(truth, size=256).front], 256)[0])
        _, chosen, _ = build_design(codec, probs, nums, picture=picture)
        assert sorted(chosen.panels) == sorted(truth.panels)
        assert chosen.same_as(truth, tol=1e-6)
        blank = np.full_like(picture, 0.5)
        _, chosen, _ = build_design(codec, probs, nums, picture=blank)
        assert sorted(chosen.panels) == sorted(wrong.panels)
        return
    raise AssertionError("no sampled design with a two-option part that changes its panels")


def test_measures_are_refined_toward_the_picture() -> None:
    """build_design with the input picture and a search budget: where the
    designer's measures are off, stepping them toward the candidate that draws
    more like the picture brings the pattern nearer to the pictured one (cm),
    with the same panels; without a budget the measures stay as predicted."""
    from aipparel.data.images import garment_images
    from aipparel.model.designer import match_picture, picture_difference, source_distance
    from aipparel.model.tasks import pixels

    codec = DesignCodec()
    for design, truth, probs, nums in _built(codec, 30, seed=11):
        used = np.flatnonzero(codec.used(design) > 0)
        if len(used) < 4:
            continue
        off = nums.copy()
        off[used[:4]] = np.clip(off[used[:4]] + 0.1, 0.0, 1.0)
        try:
            wrong = build(codec.decode(codec.encode(design)[0], off))
        except Exception:
            continue
        if sorted(wrong.panels) != sorted(truth.panels):
            continue
        picture = match_picture(pixels([garment_images(truth, size=256).front], 256)[0])
        _, as_is, _ = build_design(codec, probs, off, picture=picture)
        _, refined, _ = build_design(codec, probs, off, picture=picture, refine=60)
        assert sorted(refined.panels) == sorted(truth.panels)
        before, after = source_distance(as_is, truth), source_distance(refined, truth)
        assert after < 0.7 * before, (before, after)
        assert picture_difference(refined, picture) < picture_difference(as_is, picture)
        return
    raise AssertionError("no sampled design with four used measures to put off")


def test_a_measure_that_decides_edge_counts_is_swept_against_the_picture() -> None:
    """Where the designer's measure puts a design on the wrong side of a measure
    that decides an edge count (a skirt's slit, where a sleeve meets the
    bodice) and the front picture shows the difference, sweeping that measure
    finds the pictured structure; without the sweep the structure stays as
    predicted."""
    import aipparel.model.designer as designer
    from aipparel.data.images import garment_images
    from aipparel.model.designer import match_picture, picture_difference
    from aipparel.model.tasks import pixels

    def counts(pattern):
        return sorted((n, len(p.edges)) for n, p in pattern.panels.items())

    codec = DesignCodec()
    for design, _, probs, nums in _built(codec, 40, seed=12):
        cats = codec.encode(design)[0]
        for k in np.flatnonzero(codec.used(design) > 0):
            if codec.numeric[k].type == "int":
                continue
            # the pictured garment has the measure at the bottom of its range,
            # the prediction at the top
            at, off = nums.copy(), nums.copy()
            at[k], off[k] = 0.0, 1.0
            try:
                truth = build(codec.decode(cats, at))
                wrong = build(codec.decode(cats, off))
            except Exception:
                continue
            if sorted(wrong.panels) != sorted(truth.panels) or counts(wrong) == counts(truth):
                continue
            picture = match_picture(pixels([garment_images(truth, size=256).front], 256)[0])
            if picture_difference(wrong, picture) > 0.01:  # the front picture shows it
                break
        else:
            continue
        saved = designer.SWEEP_PICTURES
        try:
            designer.SWEEP_PICTURES = False
            _, kept, _ = build_design(codec, probs, off, picture=picture)
            designer.SWEEP_PICTURES = True
            _, swept, _ = build_design(codec, probs, off, picture=picture)
        finally:
            designer.SWEEP_PICTURES = saved
        assert counts(kept) == counts(wrong)
        assert counts(swept) == counts(truth)
        return
    raise AssertionError("no sampled design with a measure that changes an edge count")


def test_the_network_learns_a_handful_of_designs() -> None:
    codec = DesignCodec()
    space = DesignSpace.default()
    designs = sample_many(space, 6, seed=5)
    cfg = DesignerConfig(image_cells=2, image_dim=8, text_dim=4, n_classes=75, hidden=64,
                         dropout=0.0, n_logits=codec.n_logits, n_numeric=len(codec.numeric))  # fmt: skip
    torch.manual_seed(0)
    net = Designer(cfg)
    image = torch.randn(6, 2, 8)
    rest = torch.randn(6, 2 * 4 + 2 * 75 + 3)
    codes = [codec.encode(d) for d in designs]
    cats = torch.from_numpy(np.stack([c for c, _ in codes]))
    nums = torch.from_numpy(np.stack([n for _, n in codes]).astype(np.float32))
    opt = torch.optim.Adam(net.parameters(), lr=3e-3)
    for _ in range(400):
        loss = net.loss(image, rest, cats=cats, nums=nums)
        opt.zero_grad()
        loss.backward()
        opt.step()
    probs, values = net.predict(image, rest)
    guess = np.stack([p.argmax(-1) for p in codec.split_logits(probs)], axis=1)
    assert (guess == cats.numpy()).all()
    assert np.abs(values - nums.numpy()).max() < 0.05


def test_save_and_load_keep_the_network(tmp_path) -> None:
    codec = DesignCodec()
    net = Designer(DesignerConfig(n_logits=codec.n_logits, n_numeric=len(codec.numeric)))
    net.save(tmp_path)
    again = Designer.load(tmp_path)
    assert again is not None
    for k, v in net.state_dict().items():  # kept as float16, read back as float32
        assert again.state_dict()[k].dtype == torch.float32
        assert torch.equal(v.half().float(), again.state_dict()[k])
    assert (tmp_path / "designer.safetensors").stat().st_size < 2.1 * sum(
        v.numel() for v in net.state_dict().values()
    )
    assert Designer.load(tmp_path / "none") is None


def test_train_designer_learns_a_tiny_build_and_generation_uses_it(
    tiny_model_dir, tmp_path
) -> None:
    from aipparel.data.dataset import build_dataset, read_dataset
    from aipparel.model.model import AIpparelModel
    from aipparel.model.pipeline import generate

    data = tmp_path / "ds"
    build_dataset(data, num=6, seed=4, edits_per_garment=1, image_size=64)
    model_dir = tmp_path / "m"
    shutil.copytree(tiny_model_dir, model_dir)
    r = runner.invoke(
        app, ["train-planner", str(model_dir), "--data", str(data), "--only", "picture-reader",
              "--epochs", "3", "--batch-size", "4"],
    )  # fmt: skip
    assert r.exit_code == 0, r.output
    assert "picture reader saved" in r.output
    pr = json.loads((model_dir / "picture_reader_report.json").read_text())
    assert pr["train_pictures"] > 0 and len(pr["history"]) == 3
    assert not (model_dir / "picture_reader.resume.pt").exists()
    r = runner.invoke(
        app, ["train-planner", str(model_dir), "--data", str(data), "--only", "designer",
              "--epochs", "80", "--batch-size", "8", "--lr", "3e-3"],
    )  # fmt: skip
    assert r.exit_code == 0, r.output
    assert "garment designer saved" in r.output
    r = runner.invoke(
        app, ["train-planner", str(model_dir), "--data", str(data), "--only", "design-edits",
              "--epochs", "80", "--batch-size", "8", "--lr", "3e-3"],
    )  # fmt: skip
    assert r.exit_code == 0, r.output
    assert "design reader and editor saved" in r.output
    report = json.loads((model_dir / "designer_report.json").read_text())
    assert report["train_samples"] > 0
    m = AIpparelModel.from_pretrained(model_dir)
    assert m.designer is not None and m.picture_reader is not None
    assert m.designer.config.picture_dim == m.picture_reader.config.dim
    row = next(iter(read_dataset(data, split="train")))
    # a picture: the designer reads the picture reader's features beside the encoder's
    png = tmp_path / "front.png"
    png.write_bytes(row.front_png)
    (gi,) = generate(image=png, model=m)
    assert gi.valid, gi.findings
    assert sorted(gi.pattern.panels) == sorted(build(row.design).panels)
    (g,) = generate(row.description, model=m)
    assert g.valid, g.findings
    assert sorted(g.pattern.panels) == sorted(build(row.design).panels)
    assert m.generate([g_prompt(m, row.description)], texts=[row.description])[0].text == (
        "(designed)"
    )
    # switched off, the decoder writes it
    got = m.generate([g_prompt(m, row.description)], texts=[row.description], design=False)[0]
    assert got.text != "(designed)"
    # an edit: the source read back from the prompt, its design read and changed
    assert m.design_reader is not None and m.design_editor is not None
    edited = [r for r in read_dataset(data, split="train") if r.edits]
    assert edited
    r0 = edited[0]
    from aipparel.pattern.spec import from_spec

    pair = r0.edits[0]
    (e,) = generate(pattern=from_spec(r0.specification), instruction=pair["forward"], model=m)
    assert e.valid, e.findings
    assert sorted(e.pattern.panels) == sorted(build(pair["edited_design"]).panels)


def g_prompt(model, text):
    from aipparel.model.pipeline import prepare

    return prepare(text, model=model).prompt


def test_the_plan_goes_where_an_edits_source_panels_go() -> None:
    from aipparel.model.designer import plan_input
    from aipparel.model.planner import PlannerConfig, plan_inputs

    cfg = PlannerConfig(image_cells=16)
    plan = [("skirt_front", 4), ("skirt_back", 6)]
    _, rest = plan_inputs(cfg, None, np.ones(2 * cfg.text_dim, dtype=np.float32), None)
    _, as_source = plan_inputs(cfg, None, np.ones(2 * cfg.text_dim, dtype=np.float32), plan)
    got = plan_input(rest, plan)
    assert np.array_equal(got[:-3], as_source[:-3])  # text, then the panels and edges
    assert np.array_equal(got[-3:], rest[-3:])  # the flags say no source
    assert plan_input(rest, None) is rest


def test_train_designer_answers_bad_input_in_one_line(tiny_model_dir, tmp_path) -> None:
    from aipparel.data.dataset import build_dataset

    data = tmp_path / "ds"
    build_dataset(data, num=3, seed=4, edits_per_garment=0, image_size=64)
    r = runner.invoke(
        app, ["train-planner", str(tiny_model_dir), "--data", str(data), "--only", "nope"]
    )
    assert r.exit_code != 0 and "not one of" in r.output and "Traceback" not in r.output
    model_dir = tmp_path / "m"
    shutil.copytree(tiny_model_dir, model_dir)
    r = runner.invoke(
        app, ["train-planner", str(model_dir), "--data", str(data), "--only", "design-edits"]
    )
    assert r.exit_code != 0, r.output
    assert "no edit pairs" in r.output.strip().splitlines()[-1]
    assert "Traceback" not in r.output
