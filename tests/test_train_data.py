"""Training batches from a built dataset: one task a batch, mixed by share, similar
lengths, a pure function of (seed, step)."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
import torch

from aipparel.data.dataset import build_dataset
from aipparel.model import add_image_token
from aipparel.model.prompts import IMAGE_TOKEN
from aipparel.tokenizer import PatternTokenizer, build_text_tokenizer
from aipparel.train.config import PAPER_TASK_MIX
from aipparel.train.data import TrainingData, padding_waste


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ds") / "ds"
    build_dataset(out, num=16, seed=3, edits_per_garment=2, image_size=64)
    return out


@pytest.fixture(scope="module")
def tok() -> PatternTokenizer:
    text = build_text_tokenizer()
    add_image_token(text)
    return PatternTokenizer(text)


def data(built, tok, **kw) -> TrainingData:
    kw.setdefault("n_image_tokens", 4)
    kw.setdefault("image_size", 64)
    return TrainingData([built], tok, PAPER_TASK_MIX, **kw)


def test_batches_are_a_pure_function_of_seed_and_step(built, tok) -> None:
    a, b = data(built, tok, seed=5), data(built, tok, seed=5)
    for step in (0, 7, 3):  # any order: no loader state
        x, y = a.batch(step, 4), b.batch(step, 4)
        assert x.task == y.task
        assert all(torch.equal(x.tensors[k], y.tensors[k]) for k in x.tensors)
    other = data(built, tok, seed=6)
    assert any(
        not torch.equal(a.batch(s, 4).tensors["input_ids"], other.batch(s, 4).tensors["input_ids"])
        for s in range(5)
    )


def test_one_task_a_batch_mixed_by_share(built, tok) -> None:
    d = data(built, tok)
    tasks = [d.task_of(s) for s in range(4000)]
    for t, share in zip(d.tasks, d.shares, strict=True):
        assert abs(tasks.count(t) / len(tasks) - share) < 0.03
    assert d.shares == pytest.approx([PAPER_TASK_MIX[t] / 10 for t in d.tasks])


def test_image_batches_carry_pictures_and_placeholders(built, tok) -> None:
    d = data(built, tok)
    image_id = tok.text.convert_tokens_to_ids(IMAGE_TOKEN)
    seen = set()
    for step in range(40):
        b = d.batch(step, 3)
        n_img = (b.tensors["input_ids"] == image_id).sum(dim=1)
        if b.task in ("image", "image_text"):
            assert b.pixel_values.shape == (3, 3, 64, 64)
            assert float(b.pixel_values.min()) >= -1.0 and float(b.pixel_values.max()) <= 1.0
            assert torch.all(n_img == 4)
        else:
            assert b.pixel_values is None and torch.all(n_img == 0)
        seen.add(b.task)
    assert seen == set(PAPER_TASK_MIX)


def test_bucketing_wastes_less_padding(built, tok) -> None:
    plain = data(built, tok, bucket=1)
    bucketed = data(built, tok, bucket=8)
    w1 = padding_waste([plain.batch(s, 4) for s in range(30)])
    w8 = padding_waste([bucketed.batch(s, 4) for s in range(30)])
    assert w8 < w1


def test_tasks_without_data_are_left_out_with_a_warning(tmp_path, tok) -> None:
    out = tmp_path / "noedits"
    build_dataset(out, num=6, seed=2, edits_per_garment=0, image_size=64)
    with pytest.warns(UserWarning, match="task edit: no data"):
        d = TrainingData([out], tok, PAPER_TASK_MIX, n_image_tokens=4, image_size=64)
    assert "edit" not in d.tasks and sum(d.shares) == pytest.approx(1.0)
    with pytest.warns(UserWarning, match="takes no images"):
        d = TrainingData([out], tok, PAPER_TASK_MIX, n_image_tokens=0)
    assert set(d.tasks) == {"description", "occasion"}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(ValueError, match="no task of the mix has data"):
            TrainingData([out], tok, {"edit": 1.0})


def test_samples_longer_than_max_length_are_not_drawn(built, tok) -> None:
    d = data(built, tok, max_length=100000)
    lengths = sorted(len(e) for s in range(20) for e in d.batch(s, 4).examples)
    cut = int(np.median(lengths))
    short = data(built, tok, max_length=cut)
    drawn = 0
    for step in range(40):
        try:
            b = short.batch(step, 4)
        except ValueError:  # every candidate of this step's task is too long
            continue
        assert all(short.length(b.task, x) <= cut for x in b.samples)
        drawn += 1
    assert drawn > 0
    tiny = data(built, tok, max_length=20)
    with pytest.raises(ValueError, match="longer than data.max_length 20"):
        tiny.batch(0, 4)


def test_frozen_features_are_computed_once_and_cached(built, tok, tmp_path) -> None:
    calls = []

    def features(pixels):  # a stand-in encoder: one 2 x 3 feature map per picture
        calls.append(len(pixels))
        return pixels.mean(dim=(2, 3))[:, None, :].repeat(1, 2, 1)

    def make():
        return data(built, tok, features=features, cache=tmp_path / "cache", encoder="fake")

    d = make()
    image_steps = [s for s in range(30) if d.task_of(s) in ("image", "image_text")][:4]
    first = [d.batch(s, 3) for s in image_steps]
    assert all(b.pixel_values is None and b.encoder_features.shape == (3, 2, 3) for b in first)
    computed = sum(calls)
    assert computed > 0 and len(list((tmp_path / "cache").glob("*.npy"))) > 0
    again = [make().batch(s, 3) for s in image_steps]  # a second run: all from the cache
    assert sum(calls) == computed
    for a, b in zip(first, again, strict=True):
        assert torch.equal(a.encoder_features, b.encoder_features)


def test_sentence_encoder_states_are_computed_once_and_cached(built, tmp_path) -> None:
    from aipparel.model import add_text_token
    from aipparel.model.text_encoder import FrozenMiniLM

    text = build_text_tokenizer()
    add_image_token(text)
    add_text_token(text)
    ttok = PatternTokenizer(text)
    encoder = FrozenMiniLM(max_tokens=32)
    calls = []
    real = encoder.forward

    def counted(texts):
        calls.append(len(texts))
        return real(texts)

    encoder.forward = counted

    def make():
        return data(built, ttok, text_encoder=encoder, text_cache=tmp_path / "text")

    d = make()
    steps = [s for s in range(40) if d.task_of(s) in ("description", "occasion", "edit")][:4]
    first = [d.batch(s, 3) for s in steps]
    text_id = text.convert_tokens_to_ids("<text>")
    for b in first:
        ids = b.tensors["input_ids"]
        # as many placeholders in each row as the encoder gives states for its text
        assert torch.equal((ids == text_id).sum(dim=1), b.text_mask.sum(dim=1))
        assert b.text_features.shape[-1] == 384 and b.text_features.shape[1] <= 32
    assert sum(calls) > 0 and list((tmp_path / "text").glob("*.npy"))
    computed = sum(calls)
    again = [make().batch(s, 3) for s in steps]
    assert sum(calls) == computed  # all from the cache
    for a, b in zip(first, again, strict=True):
        assert torch.equal(a.text_features, b.text_features)
    image = next(s for s in range(40) if d.task_of(s) == "image")
    assert d.batch(image, 3).text_features is None  # a picture alone has no text
