"""The garment designer: GarmentCode design parameters read from the same frozen
features the planner reads, built into a pattern by the garment builder.

Why: the small decoder writes the right panels for most pictures, but its
outlines are rough. 19 to 43% of its outputs on the test split had an edge
crossing another inside a panel (mostly at darts and skirt hems), which no
sewing or simulation survives. Every garment of the training data is a point of
GarmentCode's design space (122 parameters: the garment's parts, its collar,
sleeves, skirt and their measures), and the builder (:func:`aipparel.garments.build`)
turns an accepted point into a pattern whose panels, seams and darts are drawn
by construction. Which point a picture or a sentence shows is a regression and
classification that a small network learns in minutes from the cached encoder
features.

- The codec (:class:`DesignCodec`): every discrete parameter (``select``,
  ``select_null``, ``bool``) is a classification over its options; every
  numeric one (``float``, ``int``) a value in [0, 1] across its range (an
  ``int`` rounded back).
- The designer (:class:`Designer`) reads the planner's inputs (the picture's 4 x
  4 grid, the text's pooled token states; :func:`aipparel.model.planner.plan_inputs`)
  and the garment planner's plan (:func:`plan_input`), and gives per discrete
  parameter its option logits and per numeric one its value.
- An edit: the source's design is read from its panels (:class:`DesignReader`
  on :func:`pattern_features`), changed as the instruction says
  (:class:`DesignEditor`), built, and the panels the edit keeper keeps are the
  source's own.
- :func:`build_design` builds the most likely designs that differ in the
  parameters that decide the panels (:func:`structural_parameters`), in order
  of likelihood, and takes the first valid one that has the planner's panels
  and edge counts (or the nearest). Generation
  (:func:`aipparel.model.generation.generate`) answers with it (an edit's only
  where it has the plan); elsewhere the decoder writes the plan, and the design
  is the answer where the decoder's pattern does not validate.
- A picture is also read by the picture reader
  (:mod:`aipparel.model.picture_reader`), whose features the designer reads
  beside the encoders' where it was trained with them.

The three networks are stored as float16 (read back as float32).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from aipparel.garments import DesignSpace
from aipparel.garments.design import same_value

__all__ = [
    "DESIGNER_CONFIG",
    "DESIGNER_WEIGHTS",
    "PLAN_SLACK",
    "DesignCodec",
    "DesignEditor",
    "DesignReader",
    "Designer",
    "DesignerConfig",
    "EditorConfig",
    "ReaderConfig",
    "build_design",
    "designed",
    "pattern_features",
    "plan_distance",
    "plan_input",
    "source_codes",
    "structural_parameters",
]

#: how far from the planner's plan (:func:`plan_distance`) a design may be and
#: still be generation's answer without the decoder; None: any design that
#: builds (the decoder writes only where none does). With the picture reader and
#: the nearest accepted measures, on the first 100 validation samples a task
#: (paper protocol) None against 1 gave Accuracy 69.6 / 67.7 and Panel L2 5.91 /
#: 6.32 cm on pictures, 67.8 / 66.5 and 5.89 / 6.25 on picture + text, 25.8 /
#: 24.2 and 14.48 / 15.10 on descriptions, 7.4 / 10.3 and 15.10 / 18.42 on
#: occasions, in a half to a quarter of the time. An edit, whose plan reads the
#: source's panels, always keeps to it exactly (0): on the first 100 test edits
#: 0 gave 84.3 and 4.49 cm, 1 gave 83.9 and 4.67 (before the picture reader)
PLAN_SLACK: int | None = None

#: builds :func:`fit_source` may spend on one edit source: options, then measures
FIT_OPTION_BUILDS = 40
FIT_BUILDS = 120
#: cm :func:`source_distance` counts for a panel only one pattern has, or has
#: with another edge count
MISSING_PANEL_CM = 30.0
#: px: the side at which a candidate's front picture is compared with the input
MATCH_SIZE = 96
#: mean absolute difference (of [0, 1] RGB) under which a candidate's picture
#: counts as a drawing of the input: a garment's own render is 0.002 to 0.005
#: from its dataset picture, another garment's 0.13 to 0.19; on the validation
#: pictures 94.7% of the candidates drawn are within it (0.08: 81.4%, and
#: Accuracy 69.4 against 69.9)
MATCH_LIMIT = 0.12
#: what one step of :func:`plan_distance` adds to a candidate's picture difference
MATCH_PLAN_WEIGHT = 0.01
#: pictures :func:`_refine_measures` may draw to step the chosen candidate's
#: measures toward the input picture; on the first 192 validation pictures
#: (paper Panel L2) 0 gave 5.77 cm, 40 gave 5.23 (0.27 s more a garment), 120
#: gave 5.03 (0.96 s more)
REFINE_PICTURES = 40
#: before that, try the designs whose measures, swept across their ranges,
#: change the chosen candidate's panels or edge counts (:func:`_swept_structures`);
#: on the first 192 validation pictures (with the 40 steps after it) Accuracy
#: 69.5 -> 71.5, #Edge 80.4 -> 82.7, Panel L2 5.23 -> 5.32 cm, 0.36 s more a garment
SWEEP_PICTURES = True

DESIGNER_WEIGHTS = "designer.safetensors"
DESIGNER_CONFIG = "designer.json"


class DesignCodec:
    """Design dicts <-> arrays: per discrete parameter an option index, per numeric
    one a value in [0, 1] across its range (the space's parameter order)."""

    def __init__(self, space: DesignSpace | None = None):
        self.space = space or DesignSpace.default()
        self.discrete = [p for p in self.space if not p.numeric]
        self.numeric = [p for p in self.space if p.numeric]
        self.sizes = [len(p.options) for p in self.discrete]
        self.offsets = np.concatenate([[0], np.cumsum(self.sizes)]).astype(int)

    @property
    def n_logits(self) -> int:
        return int(self.offsets[-1])

    def encode(self, design) -> tuple[np.ndarray, np.ndarray]:
        """(option index per discrete parameter, value in [0, 1] per numeric one)."""
        flat = self.space.to_flat(design, complete=True)
        cats = np.array(
            [
                next(k for k, o in enumerate(p.options) if same_value(o, flat[p.path]))
                for p in self.discrete
            ],
            dtype=np.int64,
        )
        nums = np.array(
            [
                (float(flat[p.path]) - p.range[0]) / max(p.range[1] - p.range[0], 1e-12)
                for p in self.numeric
            ],
            dtype=np.float64,
        )
        return cats, np.clip(nums, 0.0, 1.0)

    def decode(self, cats: np.ndarray, nums: np.ndarray) -> dict:
        """The design (values form) of option indices ``cats`` and values ``nums``."""
        flat = {}
        for p, k in zip(self.discrete, cats, strict=True):
            flat[p.path] = p.options[int(k)]
        for p, u in zip(self.numeric, nums, strict=True):
            lo, hi = p.range
            v = lo + float(np.clip(u, 0.0, 1.0)) * (hi - lo)
            flat[p.path] = int(round(v)) if p.type == "int" else float(v)
        return self.space.nest(flat)

    def used(self, design) -> np.ndarray:
        """Per numeric parameter 1.0 where the builder reads it to draw ``design``
        (:func:`aipparel.garments.read_parameters`), else 0.0: all ones for a design
        it cannot build."""
        from aipparel.garments import GarmentError, read_parameters

        try:
            read = read_parameters(design)
        except GarmentError:
            return np.ones(len(self.numeric), dtype=np.float32)
        return np.array([p.path in read for p in self.numeric], dtype=np.float32)

    def split_logits(self, logits: np.ndarray) -> list[np.ndarray]:
        """(..., n_logits) -> per discrete parameter its (..., options) logits."""
        o = self.offsets
        return [logits[..., o[i] : o[i + 1]] for i in range(len(self.discrete))]


def _mlp(in_dim: int, hidden: int, dropout: float) -> nn.Sequential:
    """Two GELU layers of ``hidden`` with dropout: the body of each network here."""
    return nn.Sequential(
        nn.Linear(in_dim, hidden),
        nn.GELU(),
        nn.Dropout(dropout),
        nn.Linear(hidden, hidden),
        nn.GELU(),
        nn.Dropout(dropout),
    )


class _Heads(nn.Module):
    """What the designer, the reader and the editor share: option logits and
    numeric values from a hidden vector, their loss, their prediction, and saving
    (float16) and loading under the subclass's file names."""

    WEIGHTS = CONFIG = ""
    CONFIG_CLS: type = object

    def _heads(self, c, hidden: int) -> None:
        self.codec = DesignCodec()
        if (self.codec.n_logits, len(self.codec.numeric)) != (c.n_logits, c.n_numeric):
            raise ValueError(
                f"{type(self).__name__}: made for {c.n_logits} option logits and "
                f"{c.n_numeric} numeric parameters, the design space has "
                f"{self.codec.n_logits} and {len(self.codec.numeric)}"
            )
        self.logits = nn.Linear(hidden, c.n_logits)
        self.values = nn.Linear(hidden, c.n_numeric)

    def loss(self, *inputs, cats: torch.Tensor, nums: torch.Tensor, used=None, numeric_weight=4.0):
        """Mean cross-entropy over the discrete parameters plus ``numeric_weight``
        times the mean absolute error of the numeric ones (values in [0, 1]);
        ``used`` (B, n_numeric), where given: only over the values each garment's
        pattern is drawn from (:meth:`DesignCodec.used`)."""
        logits, values = self(*inputs)
        o = self.codec.offsets
        ce = sum(
            nn.functional.cross_entropy(logits[:, o[i] : o[i + 1]], cats[:, i])
            for i in range(len(self.codec.discrete))
        ) / len(self.codec.discrete)
        err = (values - nums).abs()
        if used is None:
            return ce + numeric_weight * err.mean()
        return ce + numeric_weight * (err * used).sum() / used.sum().clamp(min=1.0)

    @torch.no_grad()
    def predict(self, *inputs) -> tuple[np.ndarray, np.ndarray]:
        """(option probabilities (B, n_logits), each parameter's softmaxed;
        numeric values (B, n_numeric))."""
        was = self.training
        self.eval()
        logits, values = self(*inputs)
        self.train(was)
        o = self.codec.offsets
        probs = torch.cat(
            [logits[:, o[i] : o[i + 1]].softmax(-1) for i in range(len(self.codec.discrete))],
            dim=-1,
        )
        return probs.numpy(), values.numpy()

    def save(self, folder: str | os.PathLike) -> None:
        from aipparel.model.planner import save_net

        save_net(self, folder, self.WEIGHTS, self.CONFIG, half=True)

    @classmethod
    def load(cls, folder: str | os.PathLike):
        """The network saved in ``folder``, or None where there is none."""
        from aipparel.model.planner import load_net

        return load_net(cls, cls.CONFIG_CLS, folder, cls.WEIGHTS, cls.CONFIG)


@dataclass
class DesignerConfig:
    image_cells: int = 16
    image_dim: int = 1280
    text_dim: int = 384
    n_classes: int = 75  # the planner's rest vector carries per class presence and edges
    cell_dim: int = 64
    hidden: int = 768
    dropout: float = 0.1
    n_logits: int = 0
    n_numeric: int = 0
    #: the parameters that decide the panels (:func:`structural_parameters`)
    structural: tuple[int, ...] = ()
    #: trained with the garment planner's plans in its input (:func:`plan_input`)
    reads_plan: bool = False
    #: width of the picture reader's features it reads (0: none;
    #: :class:`aipparel.model.picture_reader.PictureReader`)
    picture_dim: int = 0
    #: width of the text's number features (0: none; :func:`aipparel.model.planner.text_numbers`)
    numbers: int = 0

    @property
    def in_dim(self) -> int:
        return (
            self.image_cells * self.cell_dim
            + 2 * self.text_dim
            + self.numbers
            + 2 * self.n_classes
            + 3
            + self.picture_dim
        )


class Designer(_Heads):
    """The network: the planner's inputs -> (option logits, numeric values in [0, 1])."""

    WEIGHTS, CONFIG = DESIGNER_WEIGHTS, DESIGNER_CONFIG

    def __init__(self, config: DesignerConfig | None = None):
        super().__init__()
        if config is None:
            codec = DesignCodec()
            config = DesignerConfig(n_logits=codec.n_logits, n_numeric=len(codec.numeric))
        self.config = c = config
        self.cell = nn.Linear(c.image_dim, c.cell_dim)
        self.body = _mlp(c.in_dim, c.hidden, c.dropout)
        self._heads(c, c.hidden)

    def forward(self, image: torch.Tensor, rest: torch.Tensor, picture=None):
        """``image`` (B, cells, image_dim), ``rest`` the planner's rest vector,
        ``picture`` (B, picture_dim) the picture reader's features (zeros for
        none; None: all zeros): (option logits (B, n_logits), numeric values (B,
        n_numeric) in [0, 1])."""
        parts = [self.cell(image).flatten(1), rest]
        if self.config.picture_dim:
            if picture is None:
                picture = rest.new_zeros((len(rest), self.config.picture_dim))
            parts.append(picture)
        x = torch.cat(parts, dim=-1)
        h = self.body(x)
        return self.logits(h), torch.sigmoid(self.values(h))


Designer.CONFIG_CLS = DesignerConfig


def plan_input(rest: np.ndarray, plan) -> np.ndarray:
    """The planner's rest vector (:func:`aipparel.model.planner.plan_inputs`) with
    the garment planner's ``plan`` ((name, edge count) pairs) where an edit's
    source panels go, for the designer to read: it is trained on the planner's
    plans, so it takes the planner's panels and edge counts (87% right on the
    test pictures) as evidence beside the features. None leaves it as it is."""
    if plan is None:
        return rest
    from aipparel.model.planner import source_plan

    present, edges = source_plan(plan)
    out = np.array(rest, dtype=np.float32, copy=True)
    at = len(out) - 3 - 2 * len(present)
    out[at : at + len(present)] = present
    out[at + len(present) : at + 2 * len(present)] = edges
    return out


def structural_parameters(codec: DesignCodec, designs, log=None) -> list[int]:
    """The parameters that decide which panels a garment has and how many edges each:
    those of which another option (a discrete one) or one step up or down (an
    ``int``) changes a built pattern's (name, edge count) list for at least one of
    ``designs``. Indices into ``codec.discrete`` then, after them,
    ``len(codec.discrete) + k`` for ``codec.numeric[k]``."""
    from aipparel.garments import GarmentError, build

    def items(design):
        try:
            return _structure(build(design))
        except GarmentError:
            return None

    found: set[int] = set()
    n_disc = len(codec.discrete)
    for j, design in enumerate(designs):
        cats, nums = codec.encode(design)
        base = items(design)
        if base is None:
            continue
        for i, p in enumerate(codec.discrete):
            if i in found:
                continue
            for k in range(len(p.options)):
                if k != cats[i]:
                    alt = cats.copy()
                    alt[i] = k
                    if items(codec.decode(alt, nums)) not in (base, None):
                        found.add(i)
                        break
        for k, p in enumerate(codec.numeric):
            if p.type != "int" or n_disc + k in found:
                continue
            lo, hi = p.range
            step = 1.0 / max(hi - lo, 1)
            for d in (-step, step):
                alt = nums.copy()
                alt[k] = np.clip(alt[k] + d, 0.0, 1.0)
                if items(codec.decode(cats, alt)) not in (base, None):
                    found.add(n_disc + k)
                    break
        if log is not None and (j + 1) % 10 == 0:
            log(f"  structural parameters: {len(found)} after {j + 1} designs")
    return sorted(found)


def _candidates(codec: DesignCodec, probs, values, n: int, structural=()):
    """Up to ``n`` (option indices, values, log-probability) to try, the most likely
    first: the designs that differ in the structural parameters
    (:func:`structural_parameters`; every discrete one where none are given), in
    order of their joint likelihood (the heads are independent, so it is a sum),
    a structural ``int`` taking the steps nearest its prediction (each step off
    costing as much as a tenfold less likely option); the numeric values drawn a
    third of the way to their ranges' middle come second, for a design that fails
    on its measures rather than on its structure."""
    import heapq

    parts = codec.split_logits(probs)
    best = np.array([int(p.argmax()) for p in parts])
    n_disc = len(codec.discrete)
    structural = list(structural) or list(range(n_disc))
    # per structural parameter its choices, most likely first: (log-prob, value)
    choices = []
    for i in structural:
        if i < n_disc:
            lp = np.log(np.clip(parts[i], 1e-9, None))
            order = np.argsort(-lp)
            choices.append([(float(lp[k] - lp[order[0]]), int(k)) for k in order[:3]])
        else:
            k = i - n_disc
            lo, hi = codec.numeric[k].range
            span = max(hi - lo, 1)
            at = float(values[k]) * span
            steps = sorted(
                {min(max(round(at) + d, 0), span) for d in (-2, -1, 0, 1, 2)},
                key=lambda v: abs(at - v),
            )
            first = abs(at - steps[0])
            choices.append([(-2.3 * (abs(at - v) - first), v / span) for v in steps[:3]])

    def design_of(state):
        cats, nums = best.copy(), values.copy()
        for (i, opts), r in zip(zip(structural, choices, strict=True), state, strict=True):
            if i < n_disc:
                cats[i] = opts[r][1]
            else:
                nums[i - n_disc] = opts[r][1]
        return cats, nums

    start = (0,) * len(choices)
    heap = [(-0.0, start)]
    seen = {start}
    tried = 0
    while heap and tried < n:
        neg, state = heapq.heappop(heap)
        cats, nums = design_of(state)
        yield cats, nums, -neg
        tried += 1
        if tried == 1 and tried < n:
            yield cats, values + (0.5 - values) / 3, -neg
            tried += 1
        for j, opts in enumerate(choices):
            if state[j] + 1 < len(opts):
                nxt = state[:j] + (state[j] + 1,) + state[j + 1 :]
                if nxt not in seen:
                    seen.add(nxt)
                    score = -neg + opts[state[j] + 1][0] - opts[state[j]][0]
                    heapq.heappush(heap, (-score, nxt))


def plan_distance(pattern, plan) -> int:
    """How far a pattern is from a plan ((name, edge count) pairs): 2 per panel only
    one of them has, 1 per panel both have with different edge counts."""
    want = dict(plan)
    have = {n: len(p.edges) for n, p in pattern.panels.items()}
    missing = len(set(want) ^ set(have))
    return 2 * missing + sum(want[n] != have[n] for n in set(want) & set(have))


def match_picture(pixel_values) -> np.ndarray:
    """An input picture as the image encoder got it ((3, H, W) in [-1, 1]) as
    :func:`picture_difference` compares it: (MATCH_SIZE, MATCH_SIZE, 3) in [0, 1]."""
    x = torch.as_tensor(pixel_values, dtype=torch.float32)[None]
    x = torch.nn.functional.interpolate(
        x, size=(MATCH_SIZE, MATCH_SIZE), mode="bilinear", antialias=True, align_corners=False
    )
    return ((x[0].clamp(-1, 1) + 1) / 2).permute(1, 2, 0).numpy()


def picture_difference(pattern, target: np.ndarray) -> float | None:
    """Mean absolute difference between ``pattern``'s front picture, drawn as the
    dataset draws its pictures (:func:`aipparel.data.images.garment_images`),
    and ``target`` (:func:`match_picture`); None where it cannot be drawn."""
    from aipparel.data.images import garment_images
    from aipparel.model.tasks import pixels

    try:
        front = garment_images(pattern, size=2 * MATCH_SIZE).front
    except Exception:  # noqa: BLE001 - a pattern the 3D renderer cannot place
        return None
    return float(np.abs(match_picture(pixels([front], 2 * MATCH_SIZE)[0]) - target).mean())


def build_design(
    codec: DesignCodec,
    probs,
    values,
    tries: int = 8,
    plan=None,
    structural=(),
    picture=None,
    refine: int = 0,
):
    """(design, pattern, candidates tried): the first candidate (:func:`_candidates`)
    that builds into a valid pattern or, with a ``plan`` ((name, edge count)
    pairs, the garment planner's), the valid one nearest to it
    (:func:`plan_distance`; the more likely where two are as near), looking no
    further once one matches it. A candidate GarmentCode's sampler would refuse
    for its measures is built as the nearest design it accepts
    (:func:`aipparel.garments.builder.build_accepted`). (None, None, tries) where
    none builds.

    ``picture`` (:func:`match_picture` of the input picture): every candidate is
    built and drawn as the dataset draws its pictures, and the one whose picture
    is nearest to the input (:func:`picture_difference`, plus
    :data:`MATCH_PLAN_WEIGHT` a step of plan distance) is the answer, where it
    is within :data:`MATCH_LIMIT` (a picture the renderer could have drawn);
    otherwise the choice above. ``refine``: then up to this many more pictures
    are drawn to step that answer's measures toward the input
    (:func:`_refine_measures`)."""
    from aipparel.garments import GarmentError
    from aipparel.garments.builder import build_accepted
    from aipparel.pattern.validate import is_valid, validate

    used = 0
    chosen = None
    drawn = None
    for cats, nums, _ in _candidates(codec, probs, values, tries, structural):
        used += 1
        try:  # a measure GarmentCode's sampler refuses is moved to the nearest it accepts
            design, pattern = build_accepted(codec.decode(cats, nums))
        except GarmentError:
            continue
        if not (pattern.panels and is_valid(validate(pattern, warnings=False))):
            continue
        if plan is None and picture is None:
            return design, pattern, used
        d = 0 if plan is None else plan_distance(pattern, plan)
        if chosen is None or d < chosen[0]:
            chosen = (d, design, pattern)
        if picture is not None:
            diff = picture_difference(pattern, picture)
            if diff is not None and diff <= MATCH_LIMIT:
                score = diff + MATCH_PLAN_WEIGHT * d
                if drawn is None or score < drawn[0]:
                    drawn = (score, design, pattern, cats, nums)
        elif d == 0:
            break
    if drawn is not None:
        if SWEEP_PICTURES:
            drawn = _swept_structures(codec, drawn, picture, plan)
        if refine:
            drawn = _refine_measures(codec, drawn, picture, plan, refine)
        return drawn[1], drawn[2], used
    if chosen is None:
        return None, None, used
    return chosen[1], chosen[2], used


def _structure(pattern) -> list:
    """A pattern's (panel name, edge count) pairs, sorted: what decides Accuracy."""
    return sorted((n, len(p.edges)) for n, p in pattern.panels.items())


def _drawn_candidate(codec, cats, nums, picture, plan, keep):
    """Build ``(cats, nums)`` and, where it builds into a valid pattern whose
    (name, edge count) list ``keep`` accepts, draw it against ``picture``.
    Returns (whether a picture was drawn, its difference, the candidate as
    (score, design, pattern, cats, nums), score = difference plus
    :data:`MATCH_PLAN_WEIGHT` a step of plan distance); None for what is missing."""
    from aipparel.garments import GarmentError
    from aipparel.garments.builder import build_accepted
    from aipparel.pattern.validate import is_valid, validate

    try:
        design, pattern = build_accepted(codec.decode(cats, nums))
    except GarmentError:
        return False, None, None
    if not keep(_structure(pattern)) or not is_valid(validate(pattern, warnings=False)):
        return False, None, None
    diff = picture_difference(pattern, picture)
    if diff is None:
        return True, None, None
    score = diff + (0 if plan is None else MATCH_PLAN_WEIGHT * plan_distance(pattern, plan))
    return True, diff, (score, design, pattern, cats, nums)


def _swept_structures(codec, drawn, picture, plan, values=(0.0, 0.25, 0.5, 0.75, 1.0)):
    """From ``drawn`` (score, design, pattern, cats, nums), the candidate whose
    picture is nearest to ``picture``: set each measure the design uses to each
    of ``values`` (fractions of its range) in turn, and draw the designs whose
    panels or edge counts that changes (a skirt's slits and darts, where a
    sleeve meets the bodice: edge counts that follow measures); the nearest
    picture of them all is the answer."""
    _, design, pattern, cats, nums = drawn
    best = drawn
    have = _structure(pattern)
    for k in np.flatnonzero(codec.used(design) > 0):
        if codec.numeric[k].type == "int":
            continue
        for v in values:
            if abs(v - nums[k]) < 1e-6:
                continue
            u = nums.copy()
            u[k] = v
            _, diff, cand = _drawn_candidate(codec, cats, u, picture, plan, lambda s: s != have)
            if cand is not None and diff <= MATCH_LIMIT and cand[0] < best[0]:
                best = cand
    return best


def _refine_measures(codec, drawn, picture, plan, budget: int):
    """From ``drawn`` (score, design, pattern, cats, nums), the candidate whose
    picture is nearest to ``picture``: step each numeric measure the design uses
    up and down (by a tenth of its range, then a thirtieth) and keep a step
    whose picture is nearer and whose panels and edge counts stay the same;
    until no step helps or ``budget`` pictures are drawn."""
    _, design, pattern, cats, nums = drawn
    best = drawn
    have = _structure(pattern)
    used = np.flatnonzero(codec.used(design) > 0)
    count = 0
    for step in (0.1, 1.0 / 30.0):
        improved = True
        while improved and count < budget:
            improved = False
            for k in used:
                for d in (step, -step):
                    if count >= budget:
                        break
                    u = nums.copy()
                    u[k] = np.clip(u[k] + d, 0.0, 1.0)
                    if u[k] == nums[k]:
                        continue
                    drew, _, cand = _drawn_candidate(
                        codec, cats, u, picture, plan, lambda s: s == have
                    )
                    count += drew
                    if cand is not None and cand[0] < best[0]:
                        best, nums, improved = cand, u, True
                        break
    return best


def _sampled(codec: DesignCodec, probs, values, temperature: float, rng: np.random.Generator):
    """``probs`` and ``values`` with each discrete parameter's option drawn (at
    ``temperature``) and made certain, and the numeric values moved by a little
    noise (a twentieth of their range at temperature 1)."""
    probs = probs.copy()
    o = codec.offsets
    for i in range(len(codec.discrete)):
        p = np.clip(probs[o[i] : o[i + 1]], 1e-12, None) ** (1.0 / temperature)
        k = int(rng.choice(len(p), p=p / p.sum()))
        probs[o[i] : o[i + 1]] = 0.0
        probs[o[i] + k] = 1.0
    noisy = values + rng.normal(0.0, 0.05 * temperature, size=values.shape)
    return probs, np.clip(noisy, 0.0, 1.0).astype(np.float32)


def designed(
    model,
    prompts,
    encoder_features,
    text_features,
    text_mask,
    temperature=0.0,
    seed=0,
    plans="auto",
    pixel_values=None,
    fit_builds: int = FIT_BUILDS,
    match_pictures: bool = True,
    texts=None,
):
    """Per prompt the pattern the model's designer builds, or None: where the model
    has no designer (for an edit: no design reader and editor), or where no
    candidate builds into a valid pattern.

    An edit's source is read back from its prompt's tokens, its design read from
    its panels (:class:`DesignReader`), changed as the instruction says
    (:class:`DesignEditor`) and built; the panels the model's edit keeper says the
    instruction leaves alone, and that the result has with the same edge count,
    are then the source's own.

    ``plans``: the garment planner's plans (``"auto"``: this model's planner's,
    where it has one), which the designer reads and its candidates are held to
    (:func:`build_design`). ``pixel_values``: the prompts' pictures as the image
    encoder got them, for the model's picture reader where the designer reads
    its features (:class:`aipparel.model.picture_reader.PictureReader`).
    ``fit_builds``: the builds :func:`fit_source` may spend on an edit source's
    design (0: the design reader's reading as it is). ``match_pictures``: a
    picture's answer is the candidate whose own picture is nearest to it
    (:func:`build_design`'s ``picture``); False: the candidate nearest to the plan.
    ``texts``: the prompts' texts (None where a prompt has none), whose numbers
    the networks trained with them read (:func:`aipparel.model.planner.text_numbers`).
    Returns (patterns, the plans used or None)."""
    from aipparel.model.generation import plans_for
    from aipparel.model.planner import plan_inputs, pooled_text, text_input

    designer = getattr(model, "designer", None)
    reader = getattr(model, "design_reader", None)
    editor = getattr(model, "design_editor", None)
    out = [None] * len(prompts)
    rng = np.random.default_rng(seed)
    if isinstance(plans, str):
        plans = plans_for(model, prompts, encoder_features, text_features, text_mask, texts)
    structural = tuple(designer.config.structural) if designer is not None else ()

    def pooled(i):
        if text_features is None or prompts[i].text_positions is None:
            return None
        return pooled_text(text_features[i][text_mask[i]].float().cpu().numpy())

    def raw(i):
        return None if texts is None else texts[i]

    def build(codec, probs, values, i, picture=None):
        if temperature > 0:
            probs, values = _sampled(codec, probs, values, temperature, rng)
        plan = None if plans is None else plans[i]
        return build_design(
            codec,
            probs,
            values,
            plan=plan,
            structural=structural,
            picture=picture,
            refine=REFINE_PICTURES if picture is not None else 0,
        )[1]

    pictures = None
    if (
        designer is not None
        and designer.config.picture_dim
        and getattr(model, "picture_reader", None) is not None
        and pixel_values is not None
    ):
        pictures = model.picture_reader.embed_pixels(pixel_values.float().cpu()).numpy()
    rows, imgs, rests, pics, edits, edit_texts, edit_pooled = [], [], [], [], [], [], []
    for i, p in enumerate(prompts):
        if p.source_span is not None:
            text = pooled(i) if reader is not None and editor is not None else None
            if text is not None:
                edits.append(i)
                edit_pooled.append(text)
                edit_texts.append(text_input(editor.config, text, raw(i)))
            continue
        if designer is None:
            continue
        image = None
        if encoder_features is not None and len(p.image_positions):
            image = encoder_features[i].float().cpu().numpy()
        text = text_input(designer.config, pooled(i), raw(i))
        if image is None and text is None:
            continue
        img, rest = plan_inputs(designer.config, image, text, None)
        if designer.config.reads_plan and plans is not None:
            rest = plan_input(rest, plans[i])
        rows.append(i)
        imgs.append(img)
        rests.append(rest)
        if designer.config.picture_dim:
            pic = np.zeros(designer.config.picture_dim, dtype=np.float32)
            if image is not None and pictures is not None:
                pic = pictures[i]
            pics.append(pic)
    if rows:
        probs, values = designer.predict(
            torch.from_numpy(np.stack(imgs)),
            torch.from_numpy(np.stack(rests)),
            torch.from_numpy(np.stack(pics)) if pics else None,
        )
        for k, i in enumerate(rows):
            picture = None
            if match_pictures and pixel_values is not None and len(prompts[i].image_positions):
                picture = match_picture(pixel_values[i].float().cpu())
            out[i] = build(designer.codec, probs[k], values[k], i, picture)
    if edits:
        tok = model.tokenizer
        sources = []
        for i in edits:
            a, b = prompts[i].source_span
            ids = np.asarray(prompts[i].input_ids)[a:b]
            sources.append(tok.decode(ids, np.asarray(prompts[i].params)[a:b]).pattern)
        feats = np.stack([pattern_features(src) for src in sources])
        probs, values = reader.predict(torch.from_numpy(feats))
        if fit_builds:
            for k, src in enumerate(sources):
                cats, nums = fit_source(reader.codec, probs[k], values[k], src, fit_builds)
                probs[k] = _one_hot(reader.codec, cats, probs[k])
                values[k] = nums
        codes = np.stack(
            [source_codes(reader.codec, probs[k], values[k]) for k in range(len(edits))]
        )
        instructions = np.stack(edit_texts).astype(np.float32)
        probs, values = editor.predict(torch.from_numpy(instructions), torch.from_numpy(codes))
        kept = _kept(model, np.stack(edit_pooled).astype(np.float32), sources)
        for k, i in enumerate(edits):
            pattern = build(editor.codec, probs[k], values[k], i)
            if pattern is not None and kept is not None:
                pattern = _with_source_panels(pattern, sources[k], kept[k])
            out[i] = pattern
    return out, plans


def _kept(model, texts: np.ndarray, sources) -> list[set[str]] | None:
    """Per edit the panel names the model's edit keeper keeps (None: no keeper)."""
    keeper = getattr(model, "keeper", None)
    if keeper is None:
        return None
    from aipparel.model.keeper import keeper_input
    from aipparel.model.planner import pattern_items

    xs = [
        keeper_input(keeper.config, t, pattern_items(s))
        for t, s in zip(texts, sources, strict=True)
    ]
    return keeper.keep(torch.from_numpy(np.stack(xs)))


def _with_source_panels(pattern, source, names: set[str]):
    """``pattern`` with each panel in ``names`` that ``source`` has with the same
    edge count replaced by the source's; still valid (each panel is valid, and a
    stitch refers to an edge index both have), else ``pattern`` as it was."""
    from aipparel.pattern.validate import is_valid, validate

    panels = dict(pattern.panels)
    swapped = False
    for name in names:
        mine, theirs = panels.get(name), source.panels.get(name)
        if mine is not None and theirs is not None and len(mine.edges) == len(theirs.edges):
            panels[name] = theirs
            swapped = True
    if not swapped:
        return pattern
    mixed = pattern.replace(panels=panels)
    return mixed if is_valid(validate(mixed, warnings=False)) else pattern


# --------------------------------------------------------------------------- edits

#: per panel class: present, edges / 16, where its outline's lowest point is in
#: the world / 100 (3), its rotation's first two columns (6: Euler angles have
#: more than one spelling), width and height / 100, perimeter /
#: 300, area / 5,000, and the outline at 16 points evenly spaced along it from
#: that point, counter-clockwise, relative to it, / 100 (32). None of it depends
#: on which vertex a loop starts at or where a panel's own origin lies.
OUTLINE_POINTS = 16
PANEL_FEATURES = 15 + 2 * OUTLINE_POINTS


def _outline_points(outline: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(``n`` points evenly spaced along a closed outline, from its leftmost point of
    those within 5 mm of its lowest, counter-clockwise, relative to that point; that point): the
    same whatever vertex the panel's loop starts at or which way it runs."""
    pts = np.asarray(outline, dtype=float)
    x, y = pts[:, 0], pts[:, 1]
    if 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y)) < 0:
        pts = pts[::-1]
    low = np.flatnonzero(pts[:, 1] <= pts[:, 1].min() + 0.5)  # within 5 mm: a level hem
    start = int(low[np.argmin(pts[low, 0])])
    pts = np.roll(pts, -start, axis=0)
    closed = np.vstack([pts, pts[:1]])
    seg = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    at = np.concatenate([[0.0], np.cumsum(seg)])
    if at[-1] <= 0:
        return np.zeros((n, 2)), pts[0]
    t = np.linspace(0.0, at[-1], n, endpoint=False)
    out = np.stack([np.interp(t, at, closed[:, 0]), np.interp(t, at, closed[:, 1])], axis=1)
    return out - pts[0], pts[0]


def pattern_features(pattern) -> np.ndarray:
    """A pattern as one vector (:data:`PANEL_FEATURES` per panel class, zero where
    absent), what the design reader reads; panels outside the classes are left out."""
    from aipparel.pattern.geometry import panel_outline
    from aipparel.pattern.placement import rotation_matrix
    from aipparel.tokenizer.commands import PANEL_CLASSES

    index = {n: i for i, n in enumerate(PANEL_CLASSES)}
    out = np.zeros((len(PANEL_CLASSES), PANEL_FEATURES), dtype=np.float32)
    for name, panel in pattern.panels.items():
        if name not in index:
            continue
        outline = panel_outline(panel, tolerance=0.5)
        lo, hi = outline.min(0), outline.max(0)
        closed = np.vstack([outline, outline[:1]])
        perimeter = float(np.linalg.norm(np.diff(closed, axis=0), axis=1).sum())
        x, y = outline[:, 0], outline[:, 1]
        area = 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y)))
        points, low = _outline_points(outline, OUTLINE_POINTS)
        rot = rotation_matrix(panel.rotation)
        world = rot @ np.array([low[0], low[1], 0.0]) + np.asarray(panel.translation, dtype=float)
        row = [1.0, len(panel.edges) / 16.0]
        row += [float(v) / 100.0 for v in world]
        row += [float(v) for v in rot[:, :2].T.ravel()]
        row += [float(hi[0] - lo[0]) / 100.0, float(hi[1] - lo[1]) / 100.0]
        row += [perimeter / 300.0, area / 5000.0]
        out[index[name], :15] = row
        out[index[name], 15:] = (points / 100.0).ravel()
    return out.ravel()


@dataclass
class ReaderConfig:
    n_classes: int = 75
    hidden: int = 1024
    dropout: float = 0.1
    n_logits: int = 0
    n_numeric: int = 0

    @property
    def in_dim(self) -> int:
        return self.n_classes * PANEL_FEATURES


class DesignReader(_Heads):
    """A pattern's design read from its panels (:func:`pattern_features`): what an
    edit's source is, where only its pattern is given."""

    WEIGHTS, CONFIG = "design_reader.safetensors", "design_reader.json"

    def __init__(self, config: ReaderConfig):
        super().__init__()
        self.config = c = config
        self.body = _mlp(c.in_dim, c.hidden, c.dropout)
        self._heads(c, c.hidden)

    def forward(self, x: torch.Tensor):
        h = self.body(x)
        return self.logits(h), torch.sigmoid(self.values(h))


DesignReader.CONFIG_CLS = ReaderConfig


@dataclass
class EditorConfig:
    text_dim: int = 384
    hidden: int = 768
    dropout: float = 0.1
    n_logits: int = 0
    n_numeric: int = 0
    #: width of the instruction's number features (0: none; :func:`aipparel.model.planner.text_numbers`)
    numbers: int = 0

    @property
    def in_dim(self) -> int:
        return 2 * self.text_dim + self.numbers + self.n_logits + self.n_numeric


class DesignEditor(_Heads):
    """An edit's result design from its instruction (pooled token states) and its
    source's design (option probabilities and values): each discrete parameter's
    logits get the source's option added through one learned weight, and each
    numeric value is the source's unless a learned gate moves it, so what the
    instruction does not name comes through as it was."""

    WEIGHTS, CONFIG = "design_editor.safetensors", "design_editor.json"

    def __init__(self, config: EditorConfig):
        super().__init__()
        self.config = c = config
        self.body = _mlp(c.in_dim, c.hidden, c.dropout)
        self._heads(c, c.hidden)
        self.gate = nn.Linear(c.hidden, c.n_numeric)
        self.keep_option = nn.Parameter(torch.full((c.n_logits,), 4.0))

    def forward(self, text: torch.Tensor, source: torch.Tensor):
        """``text`` (B, 2 text_dim + numbers): the instruction's pooled states and
        number features; ``source`` (B, n_logits + n_numeric): the source's option
        probabilities then its values."""
        c = self.config
        h = self.body(torch.cat([text, source], dim=-1))
        src_probs, src_values = source[:, : c.n_logits], source[:, c.n_logits :]
        logits = self.logits(h) + self.keep_option * src_probs
        gate = torch.sigmoid(self.gate(h))
        values = src_values + gate * (torch.sigmoid(self.values(h)) - src_values)
        return logits, values


DesignEditor.CONFIG_CLS = EditorConfig


def _centred_vertices(panel) -> np.ndarray:
    v = np.asarray(panel.vertices, dtype=float)
    v = v[[e.start for e in panel.edges]] if panel.edges else v
    return v - v.mean(axis=0) if len(v) else v


def source_distance(pattern, source) -> float:
    """How far a built pattern is from an edit's source: per panel of either, the
    mean distance (cm) between corresponding vertices, both centred, where both
    have it with the same edge count (the paper's Panel L2 on vertices), else
    :data:`MISSING_PANEL_CM`; averaged over the panels."""
    names = set(pattern.panels) | set(source.panels)
    if not names:
        return 0.0
    total = 0.0
    for name in names:
        a, b = pattern.panels.get(name), source.panels.get(name)
        if a is None or b is None or len(a.edges) != len(b.edges) or not a.edges:
            total += MISSING_PANEL_CM
            continue
        d = _centred_vertices(a) - _centred_vertices(b)
        total += float(np.mean(np.sqrt((d**2).sum(axis=1))))
    return total / len(names)


def fit_source(codec: DesignCodec, probs, values, source, builds: int = FIT_BUILDS):
    """(option indices, values): the design reader's reading of an edit source
    (``probs``, ``values``) moved to the design whose build is nearest to the
    source itself (:func:`source_distance`), by building candidates: each
    discrete parameter's next likely options (those above 5%, the least certain
    parameters first, at most :data:`FIT_OPTION_BUILDS` builds), then each
    measure the design uses stepped by a tenth, 3% and 1% of its range while the
    build comes nearer, ``builds`` builds in all. The reader alone is 0.15 of a
    measure's range off on average, and that error goes into every panel an edit
    changes; a reading that does not build is returned as it is."""
    from aipparel.garments import GarmentError
    from aipparel.garments.builder import build_accepted

    parts = codec.split_logits(np.asarray(probs))
    cats = np.array([int(p.argmax()) for p in parts])
    nums = np.asarray(values, dtype=np.float64).copy()
    spent = 0

    def distance(c, u) -> float | None:
        nonlocal spent
        spent += 1
        try:
            return source_distance(build_accepted(codec.decode(c, u))[1], source)
        except GarmentError:
            return None

    best = distance(cats, nums)
    if best is None:
        return cats, nums
    second = [float(np.sort(p)[-2]) if len(p) > 1 else 0.0 for p in parts]
    for i in np.argsort(second)[::-1]:
        options = [int(k) for k in np.argsort(-parts[i])[1:3] if parts[i][k] > 0.05]
        for k in options:
            if spent >= min(FIT_OPTION_BUILDS, builds):
                break
            trial = cats.copy()
            trial[i] = k
            d = distance(trial, nums)
            if d is not None and d < best - 1e-6:
                best, cats = d, trial
                break
    used = np.flatnonzero(codec.used(codec.decode(cats, nums)) > 0)
    for step in (0.1, 0.03, 0.01):
        moved = True
        while moved and spent < builds:
            moved = False
            for j in used:
                for sign in (1.0, -1.0):
                    if spent >= builds:
                        break
                    trial = nums.copy()
                    trial[j] = float(np.clip(trial[j] + sign * step, 0.0, 1.0))
                    if trial[j] == nums[j]:
                        continue
                    d = distance(cats, trial)
                    if d is not None and d < best - 1e-6:
                        best, nums, moved = d, trial, True
                        break
    return cats, nums


def _one_hot(codec: DesignCodec, cats: np.ndarray, like: np.ndarray) -> np.ndarray:
    out = np.zeros_like(like)
    out[codec.offsets[:-1] + np.asarray(cats)] = 1.0
    return out


def source_codes(codec: DesignCodec, probs: np.ndarray, values: np.ndarray) -> np.ndarray:
    """The editor's source input: the most likely option of each discrete
    parameter as one-hot, then the values."""
    onehot = np.zeros_like(probs)
    for i, p in enumerate(codec.split_logits(probs)):
        onehot[codec.offsets[i] + int(p.argmax())] = 1.0
    return np.concatenate([onehot, values]).astype(np.float32)
