"""The edit keeper: which panels of an edit's source the instruction leaves alone.

An edit in GarmentCodeData changes a few design parameters, so most panels of
the result are the source's panels, unchanged to the millimetre (53% of the
result panels of the seed-0 test split's edits; 80% keep their name and edge
count). The small decoder, asked to write such a panel again, writes it with the
same rough geometry as a new one. The keeper says which planned panels to copy:
generation (:func:`aipparel.model.generation.generate`) then writes a kept panel
with the source's edge kinds and values instead of regressed ones, and leaves
every other panel (new ones, and those the instruction changes) to the decoder.

One input vector per edit: the frozen sentence encoder's token states of the
instruction (their mean and maximum, as the planner reads them) and the source's
panels (per class, present or not, and its edge count / 16). Out: per panel
class a logit for "kept as it is". Only panels present in the source with the
planned edge count can be kept.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from aipparel.tokenizer.commands import PANEL_CLASSES

__all__ = [
    "KEEPER_CONFIG",
    "KEEPER_WEIGHTS",
    "Keeper",
    "KeeperConfig",
    "keeper_input",
    "kept_panels",
    "same_panel",
]

KEEPER_WEIGHTS = "keeper.safetensors"
KEEPER_CONFIG = "keeper.json"


@dataclass
class KeeperConfig:
    classes: tuple[str, ...] = tuple(PANEL_CLASSES)
    text_dim: int = 384
    hidden: int = 256
    dropout: float = 0.1
    threshold: float = 0.5

    @property
    def n(self) -> int:
        return len(self.classes)

    @property
    def in_dim(self) -> int:
        return 2 * self.text_dim + 2 * self.n


class Keeper(nn.Module):
    """The network; :meth:`keep` turns its outputs into sets of panel names."""

    def __init__(self, config: KeeperConfig | None = None):
        super().__init__()
        self.config = c = config or KeeperConfig()
        self.body = nn.Sequential(
            nn.Linear(c.in_dim, c.hidden),
            nn.GELU(),
            nn.Dropout(c.dropout),
            nn.Linear(c.hidden, c.hidden),
            nn.GELU(),
            nn.Dropout(c.dropout),
            nn.Linear(c.hidden, c.n),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """``x`` (B, in_dim) -> (B, n) logits of "kept as it is"."""
        return self.body(x)

    @torch.no_grad()
    def keep(self, x: torch.Tensor) -> list[set[str]]:
        """Per edit, the panel classes predicted kept (present in the source or not)."""
        was = self.training
        self.eval()
        prob = torch.sigmoid(self(x))
        self.train(was)
        out = []
        for row in prob:
            idx = (row >= self.config.threshold).nonzero(as_tuple=True)[0].tolist()
            out.append({self.config.classes[i] for i in idx})
        return out

    # ------------------------------------------------------------------ save / load
    def save(self, folder: str | os.PathLike) -> None:
        from aipparel.model.planner import save_net

        save_net(self, folder, KEEPER_WEIGHTS, KEEPER_CONFIG)

    @classmethod
    def load(cls, folder: str | os.PathLike) -> Keeper | None:
        """The keeper saved in ``folder``, or None where there is none."""
        from aipparel.model.planner import load_net

        return load_net(cls, KeeperConfig, folder, KEEPER_WEIGHTS, KEEPER_CONFIG)


def keeper_input(config: KeeperConfig, text: np.ndarray, source) -> np.ndarray:
    """One edit's input: ``text`` the instruction's pooled token states
    (:func:`aipparel.model.planner.pooled_text`), ``source`` the source's
    (name, edge count) pairs."""
    from aipparel.model.planner import source_plan

    present, edges = source_plan(source or [])
    return np.concatenate([np.asarray(text, dtype=np.float32), present, edges])


def same_panel(a, b, tol: float = 0.05) -> bool:
    """Whether two panels are the same to ``tol`` (cm, degrees): edge kinds,
    vertices, translation and rotation."""
    if len(a.edges) != len(b.edges) or [e.kind for e in a.edges] != [e.kind for e in b.edges]:
        return False
    for x, y in (
        (a.vertices, b.vertices),
        (a.translation, b.translation),
        (a.rotation, b.rotation),
    ):
        if np.abs(np.asarray(x, dtype=float) - np.asarray(y, dtype=float)).max() > tol:
            return False
    return True


def kept_panels(source, result) -> dict[str, bool]:
    """Per panel of ``result`` that ``source`` has with the same edge count:
    whether it is the source's panel unchanged (:func:`same_panel`)."""
    out = {}
    for name, panel in result.panels.items():
        other = source.panels.get(name)
        if other is not None and len(other.edges) == len(panel.edges):
            out[name] = same_panel(other, panel)
    return out
