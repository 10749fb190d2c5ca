"""The AIpparel tokenizer: vocabulary, exact round trips on real patterns, the
original model's token text, statistics, quantisation and the ablation schemes."""

from __future__ import annotations

import json

import numpy as np
import pytest

from aipparel.demo import flared_skirt
from aipparel.pattern import load_pattern
from aipparel.pattern.placement import rotation_angle_between, to_world
from aipparel.tokenizer import (
    ALL_TOKENS,
    GCD_STATS,
    PANEL_CLASSES,
    NormStats,
    PatternTokenizer,
    build_text_tokenizer,
    canonical_order,
    compute_stats,
    dequantize,
    quantize,
)
from aipparel.tokenizer import vocab as V
from aipparel.tokenizer.baselines import DressCodeTokenizer, NoRegressionTokenizer
from aipparel.tokenizer.commands import EncodeError


@pytest.fixture(scope="module")
def tok() -> PatternTokenizer:
    return PatternTokenizer(build_text_tokenizer())


@pytest.fixture(scope="module")
def reference_patterns(reference_records):
    return [load_pattern(r["specification"]) for r in reference_records]


def _stitch_pairs(pattern) -> set:
    return {s.key()[0] for s in pattern.stitches}


def assert_same_pattern(original, decoded, tol=1e-4):
    """The scheme's contract: names, order of edge kinds, placed geometry, stitches."""
    assert set(decoded.panels) == set(original.panels)
    assert _stitch_pairs(decoded) == _stitch_pairs(original)
    for name, a in original.panels.items():
        b = decoded.panels[name]
        assert [e.kind for e in a.edges] == [e.kind for e in b.edges], name
        va, vb = np.asarray(a.vertices, float), np.asarray(b.vertices, float)
        np.testing.assert_allclose(vb, va - va[0], atol=tol)  # vertex 0 moves to the origin
        np.testing.assert_allclose(
            to_world(b, vb), to_world(a, va), atol=tol
        )  # placed panel unchanged
        assert rotation_angle_between(a.rotation, b.rotation) < tol
        for ea, eb in zip(a.edges, b.edges, strict=True):
            ca, cb = ea.curvature, eb.curvature
            if ca is None:
                continue
            if ca.type == "circle":
                assert (ca.large_arc, ca.right) == (cb.large_arc, cb.right)
                assert cb.radius == pytest.approx(ca.radius, rel=tol)
            elif ca.type == "quadratic":
                np.testing.assert_allclose(cb.control, ca.control, atol=tol)
            else:
                np.testing.assert_allclose(
                    cb.control1 + cb.control2, ca.control1 + ca.control2, atol=tol
                )
        if a.label is not None:  # restored from the name
            assert b.label == a.label


def test_the_122_tokens():
    assert len(ALL_TOKENS) == len(set(ALL_TOKENS)) == 122
    for t in ("<pattern_start>", "<pattern_end>", "<panel_start>", "<panel_end>", "<pattern_cmd_MOVE>",
              "<pattern_cmd_CCUBIC>", "<pattern_cmd_CARC>", "<stitch_tag_0>", "<stitch_tag_107>", "<stitch_tag_null>"):  # fmt: skip
        assert t in ALL_TOKENS


def test_tokens_are_single_ids_of_the_text_tokenizer(tok):
    text = " ".join(ALL_TOKENS)
    ids = [i for i in tok.text.encode(text, add_special_tokens=False) if not tok.is_blank(i)]
    assert ids == [tok.id(t) for t in ALL_TOKENS]


def test_demo_round_trip_and_layout(tok):
    pattern = flared_skirt()
    enc = tok.encode(pattern)
    assert enc.ids[0] == tok.id(V.PATTERN_START) and enc.ids[-1] == tok.id(V.PATTERN_END)
    text = tok.to_text(enc.ids)
    assert (
        text.count("<panel_start>") == 4 and text.count("<pattern_cmd_CLINE>") == 4
    )  # every panel closes with a straight edge
    # only the used channels are marked, and MOVE carries 7 values
    move_rows = enc.mask[enc.ids == tok.id(V.MOVE)]
    assert move_rows.shape == (4, 8) and move_rows[:, :7].all() and not move_rows[:, 7].any()
    for cmd, channels in V.EDGE_CHANNELS.items():
        rows = enc.mask[enc.ids == tok.id(cmd)]
        for row in rows:
            assert tuple(np.flatnonzero(row)) == channels
    assert (enc.params[~enc.mask] == 0).all()
    decoded = tok.decode(enc.ids, enc.params)
    assert decoded.problems == []
    assert_same_pattern(pattern, decoded.pattern)


def test_canonical_panel_order():
    names = ["zeta", "skirt_back", "left_btorso", "alpha", "wb_front"]
    assert canonical_order(names) == ["left_btorso", "skirt_back", "wb_front", "alpha", "zeta"]
    assert len(PANEL_CLASSES) == 75


def test_stitch_tags_are_a_seeded_permutation(tok):
    pattern = flared_skirt()
    a, b, c = tok.encode(pattern, seed=1), tok.encode(pattern, seed=1), tok.encode(pattern, seed=2)
    assert (a.ids == b.ids).all() and not (a.ids == c.ids).all()
    tags = [
        t
        for t in a.ids.tolist()
        if tok.id_tokens.get(t, "").startswith("<stitch_tag_") and t != tok.id(V.STITCH_NULL)
    ]
    assert len(tags) == 2 * len(pattern.stitches)
    assert all(tags.count(t) == 2 for t in tags)
    # stitch k (in token order of its first edge) gets perm[k]
    first_uses = list(dict.fromkeys(tags))
    perm = tok.permutation(1)
    assert first_uses == [tok.id(V.STITCH_TAGS[perm[k]]) for k in range(len(first_uses))]


def test_too_many_stitches_is_refused(tok):
    from aipparel.pattern import Edge, Panel, Pattern, Stitch, StitchSide

    n = 2 * 110
    verts = tuple(
        (float(np.cos(2 * np.pi * k / n)) * 50, float(np.sin(2 * np.pi * k / n)) * 50)
        for k in range(n)
    )
    panel = Panel("p", verts, tuple(Edge(k, (k + 1) % n) for k in range(n)))
    stitches = tuple(Stitch(StitchSide("p", 2 * k), StitchSide("p", 2 * k + 1)) for k in range(110))
    with pytest.raises(EncodeError, match="108 stitch tags"):
        tok.encode(Pattern({"p": panel}, stitches))


@pytest.mark.reference
def test_reference_round_trip(tok, reference_patterns, example_specs):
    patterns = reference_patterns + [load_pattern(spec) for _, spec in example_specs[:4]]
    for pattern in patterns:
        enc = tok.encode(pattern)
        decoded = tok.decode(enc.ids, enc.params)
        assert decoded.problems == []
        assert_same_pattern(pattern, decoded.pattern)


@pytest.mark.reference
def test_reference_token_counts_match_the_paper(tok, reference_patterns):
    lengths = np.array([len(tok.encode(p)) for p in reference_patterns])
    print(
        f"tokens per pattern: mean {lengths.mean():.1f}, median {np.median(lengths)}, max {lengths.max()}"
    )
    assert lengths.mean() <= 250 and lengths.max() <= 838


@pytest.mark.reference
@pytest.mark.parametrize("sample", [0, 1])
def test_original_model_text_parses(tok, reference_dir, sample):
    out = reference_dir / "aipparel_outputs"
    text = (out / f"sample_{sample}_output.txt").read_text().split("Output Text:", 1)[1]
    decoded = tok.decode_text(text)
    spec = load_pattern(out / f"sample_{sample}_NNSewingPattern_pred_specification.json")
    assert [p.code for p in decoded.problems] == ["missing_parameters"]  # text carries no values
    assert set(decoded.pattern.panels) == set(spec.panels)
    for name, panel in spec.panels.items():
        assert [e.kind for e in decoded.pattern.panels[name].edges] == [e.kind for e in panel.edges]
    assert _stitch_pairs(decoded.pattern) == _stitch_pairs(spec)
    # and its panels come in the canonical order the original used
    assert list(decoded.pattern.panels) == canonical_order(spec.panels)


def test_stats_default_is_the_originals():
    assert GCD_STATS.vertex_shift == (8.44428116, 16.84081321)
    assert GCD_STATS.translation_scale == (26.06867645, 32.42920198, 22.29905009)
    assert GCD_STATS.rotation_shift == (0, 0, 0, 0) and GCD_STATS.rotation_scale == (1, 1, 1, 1)


def test_stats_compute_save_load(tmp_path, tok):
    pattern = flared_skirt()
    stats = compute_stats([pattern])
    verts = np.vstack([np.asarray(p.vertices, float) - p.vertices[0] for p in pattern])
    assert stats.vertex_shift == pytest.approx(verts.mean(axis=0))
    assert stats.vertex_scale == pytest.approx(verts.std(axis=0))
    loaded = NormStats.load(stats.save(tmp_path / "stats.json"))
    assert loaded == stats
    own = PatternTokenizer(build_text_tokenizer(), stats)
    enc = own.encode(pattern)
    edge_rows = enc.mask[:, 0] & (enc.ids != own.id(V.MOVE))
    assert abs(enc.params[edge_rows, 0].mean()) < 1.0  # normalised by its own data
    assert_same_pattern(pattern, own.decode(enc.ids, enc.params).pattern)
    with pytest.raises(ValueError, match="not usable"):
        NormStats.from_dict({**stats.to_dict(), "vertex_scale": [0.0, 1.0]})
    json.loads((tmp_path / "stats.json").read_text())


def test_quantisation_levels():
    idx, centre = quantize([-4.0, -3.99, 0.0, 3.99, 4.0, 100.0, np.nan], -4.0, 4.0)
    assert idx.tolist() == [0, 0, 128, 255, 255, 255, 128]
    assert centre[2] == pytest.approx(8 / 256 / 2)
    assert dequantize(idx, -4, 4) == pytest.approx(centre)
    z = np.linspace(-4, 4, 1001)
    _, c = quantize(z, -4, 4)
    assert np.abs(c - z).max() <= 8 / 256 / 2 + 1e-12


def test_no_regression_round_trip_within_a_bin():
    nr = NoRegressionTokenizer(build_text_tokenizer())
    pattern = flared_skirt()
    ids = nr.encode(pattern)
    ours = PatternTokenizer(build_text_tokenizer()).encode(pattern)
    n_values = int(ours.mask.sum())
    assert len(ids) == len(ours) + n_values
    decoded = nr.decode(ids)
    assert decoded.problems == []
    # a bin is 8/256 normalised units: about 0.8 cm on vertices
    half_bin_cm = 4 / 256 * max(GCD_STATS.vertex_scale)
    q = decoded.pattern
    assert set(q.panels) == set(pattern.panels) and _stitch_pairs(q) == _stitch_pairs(pattern)
    for name, a in pattern.panels.items():
        b = q.panels[name]
        va = np.asarray(a.vertices, float)
        assert np.abs(np.asarray(b.vertices, float) - (va - va[0])).max() <= half_bin_cm * 1.01


def test_dresscode_layout_is_fixed_and_invertible():
    dc = DressCodeTokenizer(build_text_tokenizer(), max_panels=6, max_edges=6)
    pattern = flared_skirt()
    tokens = dc.encode(pattern)
    assert len(tokens) == dc.length == 2 + 6 * (8 + 10 * 6)
    assert set(tokens) <= set(dc.vocab)
    decoded = dc.decode(tokens)
    assert set(decoded.pattern.panels) == set(pattern.panels)
    assert _stitch_pairs(decoded.pattern) == _stitch_pairs(pattern)
    assert [e.kind for e in decoded.pattern.panels["skirt_front"].edges] == [
        e.kind for e in pattern.panels["skirt_front"].edges
    ]
    with pytest.raises(EncodeError, match="panel slots"):
        DressCodeTokenizer(build_text_tokenizer(), max_panels=3).encode(pattern)


def test_a_saved_tokenizer_file_reads_as_transformers_reads_it(tmp_path):
    """TokenizerFile (tokenizers alone) gives the Hugging Face tokenizer's ids,
    texts, special tokens and sizes, on the shipped model's tokenizer and on a
    freshly built one saved and read back, and saves a folder both read alike."""
    from pathlib import Path

    from transformers import PreTrainedTokenizerFast

    from aipparel.model.prompts import add_image_token, add_text_token
    from aipparel.tokenizer.text import TokenizerFile, add_pattern_tokens, read_text_tokenizer

    built = build_text_tokenizer()
    add_pattern_tokens(built)
    built.save_pretrained(tmp_path / "built")
    folders = [tmp_path / "built"]
    shipped = Path(__file__).resolve().parents[1] / "models" / "aipparel-small" / "tokenizer"
    if shipped.is_dir():
        folders.append(shipped)
    spec = flared_skirt().to_json(indent=None)[:400]
    texts = ["", " ", "a midi skirt", "Loose tee, round neck!  ", "<image><text> x", spec,
             "naïve café 👗 ½", "<pattern_cmd_LINE>skirt_front<stitch_tag_3>"]  # fmt: skip
    for folder in folders:
        ours, theirs = (
            read_text_tokenizer(folder),
            PreTrainedTokenizerFast.from_pretrained(str(folder), local_files_only=True),
        )
        assert isinstance(ours, TokenizerFile)
        assert len(ours) == len(theirs) and ours.get_vocab() == theirs.get_vocab()
        assert sorted(ours.all_special_ids) == sorted(theirs.all_special_ids)
        for name in ("bos_token_id", "eos_token_id", "pad_token_id", "unk_token_id"):
            assert getattr(ours, name) == getattr(theirs, name), name
        for t in texts:
            for special in (True, False):
                ids = ours.encode(t, add_special_tokens=special)
                assert ids == theirs.encode(t, add_special_tokens=special), (t, special)
                for skip in (True, False):
                    assert ours.decode(ids, skip_special_tokens=skip) == theirs.decode(
                        ids, skip_special_tokens=skip
                    )
        every = list(range(len(ours)))
        assert ours.decode(every) == theirs.decode(every)
        assert ours.convert_tokens_to_ids(["<pattern_end>", "nope"]) == (
            theirs.convert_tokens_to_ids(["<pattern_end>", "nope"])
        )
        # a token added after reading, saved, reads back the same both ways
        add_image_token(ours), add_image_token(theirs), add_text_token(ours), add_text_token(theirs)
        ours.add_special_tokens({"additional_special_tokens": ["<new>"]}, False)
        theirs.add_special_tokens(
            {"additional_special_tokens": ["<new>"]}, replace_extra_special_tokens=False
        )
        ours.save_pretrained(tmp_path / "again")
        a = read_text_tokenizer(tmp_path / "again")
        b = PreTrainedTokenizerFast.from_pretrained(str(tmp_path / "again"), local_files_only=True)
        assert a.get_vocab() == b.get_vocab() == theirs.get_vocab()
        assert (
            sorted(a.all_special_ids) == sorted(b.all_special_ids) == sorted(theirs.all_special_ids)
        )
        assert a.encode("x <new> y") == b.encode("x <new> y") == theirs.encode("x <new> y")
        PatternTokenizer(a)  # the pattern tokens are there
