"""The pattern grammar as an explicit state machine, for constrained decoding.

One :class:`PatternGrammar` per tokenizer precomputes a boolean mask over the
vocabulary for each state; one :class:`GrammarState` per generated sequence
tracks where it is and which stitch tags it has used. ``state.allowed()`` is the
mask of the tokens that may come next (a copy is never made on the hot path
except where stitch tags are involved), ``state.advance(token_id)`` moves on and
returns False (leaving the state unchanged) for a token the grammar forbids.

States and what may follow::

    START        <pattern_start>
    PROMPT       any text (at most max_prefix_tokens), or <pattern_start>
                 (``start(in_prompt=True)``: the answer's words before the pattern)
    PATTERN      <panel_start>
    NAME         name text (at least 1 token, not starting with whitespace, at most
                 max_name_tokens), then MOVE unless the name repeats an earlier one
    MOVED        an edge command (not a closing one)
    TAG          a stitch tag: <stitch_tag_null> or a tag used fewer than twice
    EDGED        another edge command; a closing one once the panel has 2 edges
    CLOSED_TAG   (after a closing command's tag) <panel_end>
    PANELS       <panel_start>, or <pattern_end> when every used tag is paired
    DONE         end-of-sequence (when an eos id is known), nothing else

A panel therefore has at least 3 vertices, every edge exactly one tag, every tag
at most two edges, and a panel closes only with a closing command.
"""

from __future__ import annotations

import numpy as np

from aipparel.tokenizer import vocab as V

START, PROMPT, PATTERN, NAME, MOVED, TAG, EDGED, CLOSED_TAG, PANELS, DONE = range(10)
STATE_NAMES = [
    "START",
    "PROMPT",
    "PATTERN",
    "NAME",
    "MOVED",
    "TAG",
    "EDGED",
    "CLOSED_TAG",
    "PANELS",
    "DONE",
]


class PatternGrammar:
    def __init__(
        self,
        tokenizer,
        vocab_size: int | None = None,
        eos_id: int | None = None,
        require_paired: bool = True,
        max_name_tokens: int = 16,
        max_edges: int = 64,
        max_prefix_tokens: int = 48,
    ):
        ids = tokenizer.token_ids
        self.vocab_size = vocab_size or len(tokenizer.text)
        self.eos_id = eos_id if eos_id is not None else tokenizer.text.eos_token_id
        self.require_paired = require_paired
        self.max_name_tokens = max_name_tokens
        self.max_edges = max_edges
        self.max_prefix_tokens = max_prefix_tokens
        self.ids = ids
        self.kind_of: dict[int, tuple[str, bool]] = {
            ids[c]: V.COMMAND_KIND[c] for c in V.COMMAND_KIND
        }
        self.tag_index = {ids[t]: k for k, t in enumerate(V.STITCH_TAGS)}
        self.null_tag = ids[V.STITCH_NULL]

        def mask(token_ids) -> np.ndarray:
            m = np.zeros(self.vocab_size, dtype=bool)
            m[list(token_ids)] = True
            return m

        special = set(ids.values()) | set(getattr(tokenizer.text, "all_special_ids", []))
        for name in ("bos_token_id", "eos_token_id", "pad_token_id", "unk_token_id"):
            value = getattr(tokenizer.text, name, None)
            if value is not None:
                special.add(value)
        self.text_mask = ~mask(special)
        # a name may not start with whitespace (the decoder would strip it to nothing)
        blank = np.zeros(self.vocab_size, dtype=bool)
        for i in np.flatnonzero(self.text_mask[: len(tokenizer.text)]):
            blank[i] = tokenizer.is_blank(int(i))
        open_cmds = [ids[V.EDGE_COMMANDS[k][0]] for k in V.EDGE_COMMANDS]
        close_cmds = [ids[V.EDGE_COMMANDS[k][1]] for k in V.EDGE_COMMANDS]
        self.masks = {
            PATTERN: mask([ids[V.PANEL_START]]),
            "name_first": self.text_mask & ~blank,
            "name_more": self.text_mask | mask([ids[V.MOVE]]),
            "name_full": mask([ids[V.MOVE]]),
            MOVED: mask(open_cmds),
            "edged_open": mask(open_cmds),
            "edged_any": mask(open_cmds + close_cmds),
            "edged_close": mask(close_cmds),
            TAG: mask([self.null_tag] + [ids[t] for t in V.STITCH_TAGS]),
            CLOSED_TAG: mask([ids[V.PANEL_END]]),
            "panels_any": mask([ids[V.PANEL_START], ids[V.PATTERN_END]]),
            "panels_open": mask([ids[V.PANEL_START]]),
            DONE: mask([self.eos_id])
            if self.eos_id is not None
            else np.zeros(self.vocab_size, dtype=bool),
        }
        self.masks[PROMPT] = self.text_mask | mask([ids[V.PATTERN_START]])
        self.masks[START] = mask([ids[V.PATTERN_START]])

    def start(self, in_prompt: bool = False) -> GrammarState:
        """A fresh state: at ``<pattern_start>`` (or in free text before it)."""
        return GrammarState(self, PROMPT if in_prompt else START)

    def first_error(self, ids, in_prompt: bool = False) -> int | None:
        """Index of the first token the grammar rejects, or None if all are accepted."""
        state = self.start(in_prompt)
        for k, i in enumerate(ids):
            if not state.advance(int(i)):
                return k
        return None


class GrammarState:
    __slots__ = (
        "g",
        "state",
        "name",
        "prefix",
        "names",
        "edges",
        "tag_uses",
        "open_tags",
        "closing",
        "_tag_mask",
    )

    def __init__(self, grammar: PatternGrammar, state: int):
        self.g = grammar
        self.state = state
        self.name: list[int] = []  # the current panel name's tokens
        self.names: set[tuple[int, ...]] = set()  # finished names: no panel may repeat one
        self.edges = 0
        self.prefix = 0  # free-text tokens before <pattern_start>
        self.tag_uses = np.zeros(V.N_STITCH_TAGS, dtype=np.int8)
        self.open_tags = 0  # tags used exactly once
        self.closing = False
        self._tag_mask: np.ndarray | None = None

    @property
    def done(self) -> bool:
        return self.state == DONE

    @property
    def state_name(self) -> str:
        return STATE_NAMES[self.state]

    def allowed(self) -> np.ndarray:
        """Boolean mask over the vocabulary of the tokens that may come next."""
        g, s = self.g, self.state
        if s == NAME:
            n = len(self.name)
            if n == 0:
                return g.masks["name_first"]
            if n >= g.max_name_tokens:
                return g.masks["name_full"]
            if tuple(self.name) in self.names:  # a repeated name must go on
                return g.masks["name_first"]
            return g.masks["name_more"]
        if s == EDGED:
            if self.edges >= g.max_edges - 1:
                return g.masks["edged_close"]
            return g.masks["edged_any"] if self.edges >= 2 else g.masks["edged_open"]
        if s == TAG:
            if self._tag_mask is None:
                m = g.masks[TAG].copy()
                full = np.flatnonzero(self.tag_uses >= 2)
                if len(full):
                    m[[g.ids[V.STITCH_TAGS[k]] for k in full]] = False
                self._tag_mask = m
            return self._tag_mask
        if s == PROMPT and self.prefix >= g.max_prefix_tokens:
            return g.masks[START]
        if s == PANELS:
            paired = not g.require_paired or self.open_tags == 0
            return g.masks["panels_any"] if paired else g.masks["panels_open"]
        return g.masks[s]

    def finishing(self) -> np.ndarray:
        """The allowed tokens that lead to ``<pattern_end>`` by the shortest path: what
        generation uses when its token budget runs out. Open tags are paired on the
        next edges, a panel closes once it has 3 vertices, no new panel starts unless
        a tag still waits for its partner."""
        g, s = self.g, self.state
        if s in (START, PROMPT):
            return g.masks[START]
        allowed = self.allowed()
        if s == NAME and self.name and tuple(self.name) not in self.names:
            return g.masks["name_full"]
        if s == EDGED and self.edges < g.max_edges - 1:
            if self.edges >= 2 and self.open_tags == 0:
                return g.masks["edged_close"]
            return g.masks["edged_open"]  # pair the open tags in this panel
        if s == TAG:
            m = np.zeros_like(allowed)
            if self.open_tags:
                open_ids = [g.ids[V.STITCH_TAGS[k]] for k in np.flatnonzero(self.tag_uses == 1)]
                m[open_ids] = True
            else:
                m[g.null_tag] = True
            return m & allowed
        if s == PANELS and self.open_tags == 0:
            return allowed & ~g.masks["panels_open"]  # <pattern_end>
        return allowed

    def finishing_cost(self) -> int:
        """An upper bound on the tokens :meth:`finishing` needs to reach end-of-sequence."""
        # pair every open tag (2 tokens an edge), 3 edges for a new panel, its name,
        # and the markers: <panel_start>, MOVE, <panel_end>, <pattern_end>, eos
        return 2 * self.open_tags + 2 * 3 + self.g.max_name_tokens + 6

    def allowed_ids(self) -> list[int]:
        return np.flatnonzero(self.allowed()).tolist()

    def advance(self, token_id: int) -> bool:
        """Consume one token; False (state unchanged) when the grammar forbids it."""
        if not (0 <= token_id < self.g.vocab_size) or not self.allowed()[token_id]:
            return False
        g, s = self.g, self.state
        if s in (START, PROMPT):
            if token_id == g.ids[V.PATTERN_START]:
                self.state = PATTERN
            else:
                self.prefix += 1
        elif s == PATTERN or s == PANELS:
            if token_id == g.ids[V.PATTERN_END]:
                self.state = DONE
            else:
                self.state, self.name, self.edges = NAME, [], 0
        elif s == NAME:
            if token_id == g.ids[V.MOVE]:
                self.names.add(tuple(self.name))
                self.state = MOVED
            else:
                self.name.append(token_id)
        elif s in (MOVED, EDGED):
            self.closing = g.kind_of[token_id][1]
            self.edges += 1
            self.state = TAG
        elif s == TAG:
            k = g.tag_index.get(token_id)
            if k is not None:
                self.tag_uses[k] += 1
                self.open_tags += 1 if self.tag_uses[k] == 1 else -1
                self._tag_mask = None
            self.state = CLOSED_TAG if self.closing else EDGED
        elif s == CLOSED_TAG:
            self.state = PANELS
        return True
