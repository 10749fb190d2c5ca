"""The picture reader: a small convolutional network, trained from scratch on the
dataset's pictures, that reads a garment's design parameters from its picture.

Why: the frozen EfficientNet's last feature map, pooled to 4 x 4 cells, is what
the planner and the designer read, and it tells a skirt from pants well, but not
a skirt's length from its picture: on the validation pictures the designer's
error on the measures a garment uses (:func:`aipparel.garments.read_parameters`)
was 0.173 of their ranges, where the training mean gives 0.211. The pictures are
renders, framed alike, with the body beside the garment as a ruler, so a network
that keeps where things are in the picture measures them.

- The input is the picture the image encoder gets, resized to ``size`` px
  (:func:`picture_input`; rounded to 8-bit levels, the same at training and at
  generation).
- Five stride-2 stages of two 3 x 3 convolutions (batch-norm, GELU); the last
  map (4 x 4 at 128 px) is flattened, position and all, into ``dim`` features.
- Heads as the designer's (:class:`aipparel.model.designer._Heads`): per discrete
  parameter its option logits, per numeric one its value in [0, 1]; trained on
  the measures each garment uses only.
- The designer reads the ``dim`` features (:meth:`PictureReader.embed`) beside
  the encoders' (:class:`aipparel.model.designer.DesignerConfig.picture_dim`).

Stored as float16 (read back as float32).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from aipparel.model.designer import DesignCodec, _Heads

__all__ = ["PICTURE_READER_CONFIG", "PictureReader", "PictureReaderConfig", "picture_input"]

PICTURE_READER_WEIGHTS = "picture_reader.safetensors"
PICTURE_READER_CONFIG = "picture_reader.json"


def picture_input(pixel_values: torch.Tensor, size: int = 128) -> torch.Tensor:
    """Pictures as the image encoder gets them ((B, 3, H, W) in [-1, 1]) ->
    (B, 3, size, size) in [-1, 1], area-smoothed and rounded to 8-bit levels."""
    x = pixel_values.float()
    if x.shape[-2:] != (size, size):
        x = nn.functional.interpolate(
            x, size=(size, size), mode="bilinear", antialias=True, align_corners=False
        )
    return torch.round((x.clamp(-1, 1) + 1) * 127.5) / 127.5 - 1


@dataclass
class PictureReaderConfig:
    size: int = 128
    channels: tuple[int, ...] = (16, 32, 64, 128, 192)
    dim: int = 512
    dropout: float = 0.2
    n_logits: int = 0
    n_numeric: int = 0


def _stage(c_in: int, c_out: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(c_in, c_out, 3, 2, 1, bias=False),
        nn.BatchNorm2d(c_out),
        nn.GELU(),
        nn.Conv2d(c_out, c_out, 3, 1, 1, bias=False),
        nn.BatchNorm2d(c_out),
        nn.GELU(),
    )


class PictureReader(_Heads):
    """(B, 3, size, size) pictures (:func:`picture_input`) -> (option logits, values)."""

    WEIGHTS, CONFIG = PICTURE_READER_WEIGHTS, PICTURE_READER_CONFIG

    def __init__(self, config: PictureReaderConfig | None = None):
        super().__init__()
        if config is None:
            codec = DesignCodec()
            config = PictureReaderConfig(n_logits=codec.n_logits, n_numeric=len(codec.numeric))
        self.config = c = config
        side = c.size // 2 ** len(c.channels)
        if side < 1:
            raise ValueError(
                f"PictureReader: {c.size} px is too small for {len(c.channels)} stages"
            )
        stages, width = [], 3
        for out in c.channels:
            stages.append(_stage(width, out))
            width = out
        self.features = nn.Sequential(
            *stages, nn.Flatten(), nn.Linear(width * side * side, c.dim), nn.GELU()
        )
        self.drop = nn.Dropout(c.dropout)
        self._heads(c, c.dim)

    def embed(self, pictures: torch.Tensor) -> torch.Tensor:
        """(B, dim) features of (B, 3, size, size) pictures."""
        return self.features(pictures)

    def forward(self, pictures: torch.Tensor):
        h = self.drop(self.embed(pictures))
        return self.logits(h), torch.sigmoid(self.values(h))

    @torch.no_grad()
    def embed_pixels(self, pixel_values: torch.Tensor, batch: int = 64) -> torch.Tensor:
        """(B, dim) features of the image encoder's input pictures, in eval mode."""
        was = self.training
        self.eval()
        out = [
            self.embed(picture_input(pixel_values[s : s + batch], self.config.size))
            for s in range(0, len(pixel_values), batch)
        ]
        self.train(was)
        return torch.cat(out) if out else torch.zeros((0, self.config.dim))


PictureReader.CONFIG_CLS = PictureReaderConfig
