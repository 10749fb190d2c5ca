"""The picture reader: its input is the encoder's picture resized and rounded the
same way at training and at generation, it learns a handful of pictures'
designs (on the measures each uses only), and float16 saving keeps it."""

from __future__ import annotations

import numpy as np
import torch

from aipparel.garments import DesignSpace, GarmentError, build, sample_many
from aipparel.model.designer import DesignCodec
from aipparel.model.picture_reader import PictureReader, PictureReaderConfig, picture_input


def _small(codec: DesignCodec, dropout: float = 0.0) -> PictureReader:
    return PictureReader(
        PictureReaderConfig(size=32, channels=(8, 16, 16), dim=32, dropout=dropout,
                            n_logits=codec.n_logits, n_numeric=len(codec.numeric))
    )  # fmt: skip


def test_picture_input_resizes_and_rounds_to_8_bit_levels() -> None:
    torch.manual_seed(0)
    x = torch.rand(2, 3, 256, 256) * 2 - 1
    y = picture_input(x, 128)
    assert y.shape == (2, 3, 128, 128)
    levels = (y + 1) * 127.5
    assert torch.allclose(levels, levels.round(), atol=1e-4)
    assert y.min() >= -1 and y.max() <= 1
    # a flat picture stays flat; resizing an already sized one only rounds
    flat = torch.full((1, 3, 256, 256), 0.25)
    assert torch.allclose(
        picture_input(flat, 128), torch.full((1, 3, 128, 128), 0.25), atol=1 / 255
    )
    assert torch.equal(picture_input(y, 128), y)


def test_the_reader_learns_a_handful_of_pictures_on_the_measures_they_use() -> None:
    codec = DesignCodec()
    designs = []
    for d in sample_many(DesignSpace.default(), 40, seed=5):
        try:
            build(d)
        except GarmentError:
            continue
        designs.append(d)
        if len(designs) == 6:
            break
    codes = [codec.encode(d) for d in designs]
    cats = torch.from_numpy(np.stack([c for c, _ in codes]))
    nums = torch.from_numpy(np.stack([n for _, n in codes]).astype(np.float32))
    used = torch.from_numpy(np.stack([codec.used(d) for d in designs]))
    assert 0 < float(used.mean()) < 0.6  # each garment uses a part of the space
    torch.manual_seed(0)
    pictures = picture_input(torch.rand(len(designs), 3, 64, 64) * 2 - 1, 32)
    net = _small(codec)
    opt = torch.optim.Adam(net.parameters(), lr=3e-3)
    for _ in range(300):
        loss = net.loss(pictures, cats=cats, nums=nums, used=used)
        opt.zero_grad()
        loss.backward()
        opt.step()
    probs, values = net.predict(pictures)
    guess = np.stack([p.argmax(-1) for p in codec.split_logits(probs)], axis=1)
    assert (guess == cats.numpy()).all()
    err = np.abs(values - nums.numpy())[used.numpy() > 0]
    assert err.max() < 0.05
    feats = net.embed_pixels(torch.rand(3, 3, 64, 64) * 2 - 1)
    assert feats.shape == (3, 32) and torch.isfinite(feats).all()


def test_save_and_load_keep_the_reader(tmp_path) -> None:
    codec = DesignCodec()
    net = _small(codec, dropout=0.2)
    net.save(tmp_path)
    again = PictureReader.load(tmp_path)
    assert again is not None and not again.training
    for k, v in net.state_dict().items():
        if v.is_floating_point():
            assert torch.equal(v.half().float(), again.state_dict()[k])
        else:
            assert torch.equal(v, again.state_dict()[k])
    assert PictureReader.load(tmp_path / "none") is None
