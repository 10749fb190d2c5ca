"""The garment planner: which panels a garment has and how many edges each, read
from the same frozen features the decoder reads. Generation then writes exactly
that plan (:func:`aipparel.model.generation.generate` with a planned model).

Why a planner: the small decoder writes recognisable panels, but on its own it
does not know when a garment is complete. Trained on 51,200 samples it wrote the
right number of panels for 2.5 to 5% of the test split, going on with sleeves
and skirt panels the garment does not have. Which of the 75 GarmentCodeData
panel classes a garment has, and how many edges each, is a classification that a
small network learns in minutes from the cached encoder features; the decoder
keeps the part that needs it: the geometry, the stitches and the placement of
every planned panel.

One input vector per sample, each part zero where the sample has none:

- the picture: the 4 x 4 EfficientNet-Lite0 grid, each cell through a shared
  linear map to 64 channels, flattened;
- the text (description, occasion or instruction): the frozen sentence
  encoder's token states, their mean and their maximum over the real tokens;
- an edit's source pattern: per panel class, present or not, and its edge count
  / 16;
- the integers the text names (:func:`text_numbers`: "13 panels", "a 4-tier
  skirt", "5 tiers instead of 6"), where the planner was trained with them
  (``PlannerConfig.numbers``): pooled states blur one number into another;
- three flags: a picture, a text, a source.

Out: per panel class a presence logit and logits over 0 to ``max_edges - 1``
edges. The plan is the classes above ``threshold`` in the tokenizer's canonical
order, each with its most likely edge count (at least 3).
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
from torch import nn

from aipparel.tokenizer import vocab as V
from aipparel.tokenizer.commands import PANEL_CLASSES, canonical_order

__all__ = [
    "NUMBER_FEATURES",
    "PLANNER_CONFIG",
    "PLANNER_WEIGHTS",
    "Planner",
    "PlannerConfig",
    "load_net",
    "pattern_items",
    "plan_inputs",
    "pooled_text",
    "prompt_source",
    "prompt_source_items",
    "save_net",
    "source_plan",
    "target_arrays",
    "text_input",
    "text_numbers",
]

PLANNER_WEIGHTS = "planner.safetensors"
PLANNER_CONFIG = "planner.json"
SOURCE_EDGE_SCALE = 16.0
_CLASS_INDEX = {n: i for i, n in enumerate(PANEL_CLASSES)}


@dataclass
class PlannerConfig:
    classes: tuple[str, ...] = tuple(PANEL_CLASSES)
    max_edges: int = 40
    image_cells: int = 16
    image_dim: int = 1280
    text_dim: int = 384
    cell_dim: int = 64
    hidden: int = 512
    dropout: float = 0.1
    threshold: float = 0.5
    #: an edit's source panels and edge counts also go straight to the outputs,
    #: through one learned weight per class (keeping a panel is then easy to learn)
    source_skip: bool = False
    #: width of the text's number features after its pooled states (0: none;
    #: NUMBER_FEATURES: :func:`text_numbers`)
    numbers: int = 0

    @property
    def n(self) -> int:
        return len(self.classes)

    @property
    def in_dim(self) -> int:
        return self.image_cells * self.cell_dim + 2 * self.text_dim + self.numbers + 2 * self.n + 3


class Planner(nn.Module):
    """The network; :meth:`plan` turns its outputs into (name, edge count) lists."""

    def __init__(self, config: PlannerConfig | None = None):
        super().__init__()
        self.config = c = config or PlannerConfig()
        self.cell = nn.Linear(c.image_dim, c.cell_dim)
        self.body = nn.Sequential(
            nn.Linear(c.in_dim, c.hidden),
            nn.GELU(),
            nn.Dropout(c.dropout),
            nn.Linear(c.hidden, c.hidden),
            nn.GELU(),
            nn.Dropout(c.dropout),
        )
        self.present = nn.Linear(c.hidden, c.n)
        self.edges = nn.Linear(c.hidden, c.n * c.max_edges)
        if c.source_skip:
            self.keep_present = nn.Parameter(torch.ones(c.n))
            self.keep_edges = nn.Parameter(torch.ones(c.n))

    def forward(self, image: torch.Tensor, rest: torch.Tensor):
        """``image`` (B, cells, image_dim), ``rest`` (B, in_dim - cells * cell_dim):
        (presence logits (B, n), edge logits (B, n, max_edges))."""
        c = self.config
        x = torch.cat([self.cell(image).flatten(1), rest], dim=-1)
        h = self.body(x)
        present, edges = self.present(h), self.edges(h).view(-1, c.n, c.max_edges)
        if c.source_skip:
            at = 2 * c.text_dim + c.numbers
            src = rest[:, at : at + c.n]
            counts = (rest[:, at + c.n : at + 2 * c.n] * SOURCE_EDGE_SCALE).round().long()
            onehot = nn.functional.one_hot(counts.clamp(0, c.max_edges - 1), c.max_edges)
            present = present + self.keep_present * src
            edges = edges + (self.keep_edges * src)[..., None] * onehot.to(edges.dtype)
        return present, edges

    @torch.no_grad()
    def plan(self, image: torch.Tensor, rest: torch.Tensor) -> list[list[tuple[str, int]]]:
        """Per sample, the planned panels in canonical order with their edge counts."""
        was = self.training
        self.eval()
        present, edges = self(image, rest)
        self.train(was)
        c = self.config
        prob = torch.sigmoid(present)
        counts = edges[..., 3:].argmax(-1) + 3
        index = {n: i for i, n in enumerate(c.classes)}
        out = []
        for b in range(prob.shape[0]):
            keep = (prob[b] >= c.threshold).nonzero(as_tuple=True)[0].tolist()
            if not keep:  # never an empty garment: the most likely class alone
                keep = [int(prob[b].argmax())]
            names = canonical_order([c.classes[i] for i in keep])
            out.append([(n, int(counts[b, index[n]])) for n in names])
        return out

    # ------------------------------------------------------------------ save / load
    def save(self, folder: str | os.PathLike) -> None:
        save_net(self, folder, PLANNER_WEIGHTS, PLANNER_CONFIG)

    @classmethod
    def load(cls, folder: str | os.PathLike) -> Planner | None:
        """The planner saved in ``folder``, or None where there is none."""
        return load_net(cls, PlannerConfig, folder, PLANNER_WEIGHTS, PLANNER_CONFIG)


def save_net(net: nn.Module, folder, weights: str, config_name: str, half: bool = False) -> None:
    """Save a small network with a dataclass ``config`` (its ``classes``, if any, a tuple)
    as ``weights`` (safetensors, written atomically; ``half``: its floating-point
    tensors as float16, read back as float32) and ``config_name`` (JSON)."""
    from safetensors.torch import save_file

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    state = {k: v.detach().contiguous() for k, v in net.state_dict().items()}
    if half:
        state = {k: v.half() if v.is_floating_point() else v for k, v in state.items()}
    tmp = folder / (weights + ".tmp")
    save_file(state, str(tmp))
    os.replace(tmp, folder / weights)
    cfg = asdict(net.config)
    if "classes" in cfg:
        cfg["classes"] = list(cfg["classes"])
    (folder / config_name).write_text(json.dumps(cfg, indent=2) + "\n", encoding="utf-8")


def load_net(cls, config_cls, folder, weights: str, config_name: str):
    """The network :func:`save_net` wrote in ``folder`` (in eval mode), or None."""
    from safetensors.torch import load_file

    folder = Path(folder)
    if not (folder / weights).exists():
        return None
    raw = json.loads((folder / config_name).read_text(encoding="utf-8"))
    if "classes" in raw:
        raw["classes"] = tuple(raw["classes"])
    net = cls(config_cls(**raw))
    net.load_state_dict(load_file(str(folder / weights)))
    net.eval()
    return net


# --------------------------------------------------------------------------- inputs


def pooled_text(states: np.ndarray) -> np.ndarray:
    """(T, D) token states of one text -> (2D,) their mean and maximum."""
    states = np.asarray(states, dtype=np.float32)
    if len(states) == 0:
        return np.zeros(2 * states.shape[-1], dtype=np.float32)
    return np.concatenate([states.mean(0), states.max(0)])


#: the integers a text names, in up to NUMBER_SLOTS slots (those that count a
#: kind first, then the others, each in the order of the text): per slot a
#: one-hot of the number (1 to NUMBER_MAX, larger ones at NUMBER_MAX), one of
#: what it counts (NUMBER_KINDS: the first such word of the three after it, else
#: the last of the six before it; or something else) and whether "by" comes before
#: it ("increase the godets by 8"). Measures are not counts: after the slots
#: come the first length in cm ("about 8 cm longer", "about 88 cm long") and the
#: first percentage, each as (present, value / 100).
NUMBER_SLOTS = 3
NUMBER_MAX = 24
NUMBER_KINDS = {
    "panel": ("panel", "panels", "gore", "gores"),
    "piece": ("piece", "pieces"),
    "godet": ("godet", "godets", "insert", "inserts", "wedge", "wedges"),
    "tier": ("tier", "tiers", "level", "levels", "layer", "layers"),
}
NUMBER_FEATURES = NUMBER_SLOTS * (NUMBER_MAX + len(NUMBER_KINDS) + 2) + 4
_WORD_VALUES = {
    w: i
    for i, w in enumerate(
        "zero one two three four five six seven eight nine ten eleven twelve thirteen "
        "fourteen fifteen sixteen seventeen eighteen nineteen twenty".split()
    )
}
_UNITS = {"cm", "cms", "mm", "inch", "inches", "%", "percent", "per"}
_KIND_OF = {w: k for k, (name, words) in enumerate(NUMBER_KINDS.items()) for w in words}
_WORDS = re.compile(r"[a-z]+|\d+|%")


def text_numbers(text: str | None) -> np.ndarray:
    """(NUMBER_FEATURES,) the integers ``text`` names (see ``NUMBER_SLOTS``)."""
    out = np.zeros(NUMBER_FEATURES, dtype=np.float32)
    words = _WORDS.findall((text or "").lower())
    found = []
    measures: dict[str, int] = {}
    for i, w in enumerate(words):
        n = int(w) if w.isdigit() else _WORD_VALUES.get(w)
        unit = words[i + 1] if i + 1 < len(words) else None
        if n is not None and unit in _UNITS:
            measures.setdefault("%" if unit in ("%", "percent", "per") else "cm", n)
            continue
        if not n:
            continue
        ahead = [x for x in words[i + 1 : i + 4] if x in _KIND_OF]
        behind = [x for x in words[max(i - 6, 0) : i] if x in _KIND_OF]
        kind = _KIND_OF[ahead[0]] if ahead else _KIND_OF[behind[-1]] if behind else None
        found.append((kind is None, i, n, kind, i > 0 and words[i - 1] == "by"))
    width = NUMBER_MAX + len(NUMBER_KINDS) + 2
    for slot, (_, _, n, kind, by) in enumerate(sorted(found)[:NUMBER_SLOTS]):
        at = slot * width
        out[at + min(n, NUMBER_MAX) - 1] = 1.0
        out[at + NUMBER_MAX + (len(NUMBER_KINDS) if kind is None else kind)] = 1.0
        out[at + width - 1] = float(by)
    for k, unit in enumerate(("cm", "%")):
        if unit in measures:
            out[NUMBER_FEATURES - 4 + 2 * k] = 1.0
            out[NUMBER_FEATURES - 3 + 2 * k] = measures[unit] / 100.0
    return out


def text_input(config, pooled: np.ndarray | None, text: str | None) -> np.ndarray | None:
    """The text part of a network's input: ``pooled`` (:func:`pooled_text`, None
    for no text), followed by :func:`text_numbers` of ``text`` where ``config``
    (any config with a ``numbers`` width) reads them."""
    if pooled is None:
        return None
    width = getattr(config, "numbers", 0)
    if not width:
        return pooled
    if width != NUMBER_FEATURES:
        raise ValueError(f"numbers: {width} wide, this code writes {NUMBER_FEATURES}")
    return np.concatenate([np.asarray(pooled, dtype=np.float32), text_numbers(text)])


def source_plan(items) -> tuple[np.ndarray, np.ndarray]:
    """(presence, edge count / 16) per class of a pattern given as (name, edge
    count) pairs; names outside the classes are left out."""
    index = _CLASS_INDEX
    present = np.zeros(len(PANEL_CLASSES), dtype=np.float32)
    edges = np.zeros(len(PANEL_CLASSES), dtype=np.float32)
    for name, n_edges in items:
        if name in index:
            present[index[name]] = 1.0
            edges[index[name]] = n_edges / SOURCE_EDGE_SCALE
    return present, edges


def plan_inputs(
    config: PlannerConfig,
    image: np.ndarray | None,
    text: np.ndarray | None,
    source: list[tuple[str, int]] | None,
) -> tuple[np.ndarray, np.ndarray]:
    """One sample's (image (cells, image_dim), rest) arrays: ``image`` the grid
    features or None, ``text`` :func:`text_input` or None, ``source`` an edit's
    (name, edge count) pairs or None."""
    img = np.zeros((config.image_cells, config.image_dim), dtype=np.float32)
    if image is not None:
        img[:] = np.asarray(image, dtype=np.float32).reshape(config.image_cells, config.image_dim)
    width = 2 * config.text_dim + getattr(config, "numbers", 0)
    txt = np.zeros(width, dtype=np.float32) if text is None else text
    present, edges = source_plan(source or [])
    flags = np.array([image is not None, text is not None, source is not None], dtype=np.float32)
    return img, np.concatenate([txt.astype(np.float32), present, edges, flags])


def target_arrays(items, max_edges: int) -> tuple[np.ndarray, np.ndarray]:
    """(presence (n,), edge count class (n,), -1 where absent) of a target pattern."""
    index = _CLASS_INDEX
    present = np.zeros(len(PANEL_CLASSES), dtype=np.float32)
    edges = np.full(len(PANEL_CLASSES), -1, dtype=np.int64)
    for name, n_edges in items:
        if name in index:
            present[index[name]] = 1.0
            edges[index[name]] = min(int(n_edges), max_edges - 1)
    return present, edges


def pattern_items(pattern) -> list[tuple[str, int]]:
    """A Pattern's (name, edge count) pairs."""
    return [(name, len(p.edges)) for name, p in pattern.panels.items()]


def prompt_source(tok, input_ids, span, params=None) -> list[tuple[str, list[tuple]]]:
    """The source pattern written in a prompt's tokens ``input_ids[span[0]:span[1]]``
    (an edit's), read from the tokens alone: per panel its name and its commands
    in order (MOVE first), each as (token id, its normalised values from
    ``params`` or None, the stitch tag that follows it or None)."""
    if span is None:
        return []
    ids = [int(t) for t in np.asarray(input_ids)[span[0] : span[1]]]
    values = None if params is None else np.asarray(params, dtype=np.float32)[span[0] : span[1]]
    start, move = tok.id(V.PANEL_START), tok.id(V.MOVE)
    end_panel = tok.id(V.PANEL_END)
    commands = {tok.id(c) for c in V.COMMANDS}
    tags = {tok.id(t) for t in V.STITCH_TAGS}
    out: list[tuple[str, list[tuple]]] = []
    i = 0
    while i < len(ids):
        if ids[i] == start:
            j = i + 1
            while j < len(ids) and ids[j] != move:
                j += 1
            name = tok.text.decode(ids[i + 1 : j]).strip()
            k, cmds = j, []
            while k < len(ids) and ids[k] != end_panel:
                if ids[k] in commands:
                    tag = ids[k + 1] if k + 1 < len(ids) and ids[k + 1] in tags else None
                    cmds.append((ids[k], None if values is None else values[k].copy(), tag))
                k += 1
            out.append((name, cmds))
            i = k
        i += 1
    return out


def prompt_source_items(tok, input_ids, span) -> list[tuple[str, int]] | None:
    """The (name, edge count) pairs of the source pattern written in a prompt's
    tokens ``input_ids[span[0]:span[1]]`` (an edit's), read from the tokens alone."""
    if span is None:
        return None
    return [(name, max(len(cmds) - 1, 0)) for name, cmds in prompt_source(tok, input_ids, span)]
