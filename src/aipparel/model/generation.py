"""Generation with the regression loop: KV cache, left padding, optional grammar.

At every step the backbone's last hidden state gives the next token's logits.
When the chosen token is a command, the matching head reads that same hidden
state (the position that predicts the command), its values are embedded by the
positional-embedding MLP and added to the command token's input embedding for
the next step, exactly as training feeds the ground truth. With ``constrained``
the tokenizer's grammar masks the logits, so every output decodes into a pattern
with paired stitch tags.

Batches are left-padded with explicit position ids, so a sequence gets the same
positions, and hence the same result, as it would alone.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch

from aipparel.tokenizer import vocab as V
from aipparel.tokenizer.grammar import EDGED, MOVED, NAME, PANELS, PATTERN, TAG, PatternGrammar


@dataclass
class Generated:
    pattern: object  # aipparel.pattern.Pattern
    problems: list = field(default_factory=list)
    text: str = ""
    ids: np.ndarray | None = None  # the generated tokens (answer only)
    params: np.ndarray | None = None  # (len(ids), 8) regressed values, normalised


class _GrowingLayer:
    """Mixed into Hugging Face's ``DynamicLayer``: the keys and values live in
    buffers that double when full, so a step copies only its new states (the
    stock layer concatenates the whole cache every step: at batch 16 that was
    40% of the generation time)."""

    def lazy_initialization(self, key_states, value_states) -> None:
        super().lazy_initialization(key_states, value_states)
        self._kbuf = self._vbuf = None
        self._n = 0

    def update(self, key_states, value_states, *args, **kwargs):
        if not self.is_initialized:
            self.lazy_initialization(key_states, value_states)
        n, add = self._n, key_states.shape[-2]
        if self._kbuf is None or n + add > self._kbuf.shape[-2]:
            cap = max(2 * (n + add), 64)
            shape = (*key_states.shape[:-2], cap, key_states.shape[-1])
            kbuf, vbuf = key_states.new_empty(shape), value_states.new_empty(shape)
            if n:
                kbuf[..., :n, :] = self._kbuf[..., :n, :]
                vbuf[..., :n, :] = self._vbuf[..., :n, :]
            self._kbuf, self._vbuf = kbuf, vbuf
        self._kbuf[..., n : n + add, :] = key_states
        self._vbuf[..., n : n + add, :] = value_states
        self._n = n + add
        self.keys, self.values = self._kbuf[..., : self._n, :], self._vbuf[..., : self._n, :]
        return self.keys, self.values


def _growing_cache():
    """A ``DynamicCache`` whose layers grow by doubling (:class:`_GrowingLayer`)."""
    from transformers.cache_utils import DynamicCache, DynamicLayer

    layer = type("GrowingLayer", (_GrowingLayer, DynamicLayer), {})
    cache = DynamicCache()
    cache.layer_class_to_replicate = layer
    return cache


def _grammar(model) -> PatternGrammar:
    g = getattr(model, "_grammar_cache", None)
    n_vocab = len(model.tokenizer.text)  # the model keeps its embeddings at this size
    if g is None or g.vocab_size != n_vocab:
        g = PatternGrammar(model.tokenizer, vocab_size=n_vocab)
        model._grammar_cache = g
    return g


def _sample(
    logits: torch.Tensor, temperature: float, top_p: float, gen: torch.Generator | None
) -> torch.Tensor:
    if temperature <= 0:
        return logits.argmax(-1)
    probs = torch.softmax(logits / temperature, dim=-1)
    if top_p < 1.0:
        sorted_p, order = probs.sort(dim=-1, descending=True)
        keep = sorted_p.cumsum(-1) - sorted_p < top_p
        sorted_p = sorted_p * keep
        probs = torch.zeros_like(probs).scatter(-1, order, sorted_p)
    probs = probs / probs.sum(-1, keepdim=True)
    return torch.multinomial(probs, 1, generator=gen).squeeze(-1)


def _values(model, hidden: torch.Tensor, token: torch.Tensor) -> torch.Tensor:
    """(B, 8) regressed values for the chosen tokens (zero for non-commands)."""
    edge = model.edge_head(hidden).float()
    move = torch.nn.functional.pad(model.predict_move(hidden), (0, 1))
    is_move = (token == model.move_id)[:, None]
    is_edge = model._is_command(token)[:, None]
    return torch.where(is_move, move, torch.where(is_edge, edge, torch.zeros_like(edge)))


def _channel_mask(model, token: torch.Tensor) -> torch.Tensor:
    out = torch.zeros(token.shape[0], V.N_CHANNELS, dtype=torch.bool, device=token.device)
    for cmd, channels in [(V.MOVE, V.MOVE_CHANNELS), *V.EDGE_CHANNELS.items()]:
        rows = token == model.tokenizer.id(cmd)
        if rows.any() and channels:
            out[
                rows.nonzero(as_tuple=True)[0][:, None], torch.tensor(channels, device=token.device)
            ] = True
    return out


def end_before_last_panel(tok, ids: list[int], params: list, eos_id: int | None):
    """The generated tokens (and their values) cut before the last
    ``<panel_start>`` and closed with ``<pattern_end>`` (and EOS): stitch tags
    left with one use become "no stitch", so that the stream decodes cleanly."""
    start = tok.id(V.PANEL_START)
    if start not in ids:
        return ids, params
    cut = len(ids) - 1 - ids[::-1].index(start)
    return close_pattern(tok, list(ids[:cut]), list(params[:cut]), eos_id)


def close_pattern(tok, ids: list[int], params: list, eos_id: int | None):
    """The generated tokens (after a ``<panel_end>``) closed with ``<pattern_end>``
    (and EOS), stitch tags left with one use turned into "no stitch"."""
    tags = {tok.id(t) for t in V.STITCH_TAGS}
    uses = {t: ids.count(t) for t in set(ids) if t in tags}
    null = tok.id(V.STITCH_NULL)
    ids = [null if uses.get(t) == 1 else t for t in ids]
    tail = [tok.id(V.PATTERN_END)] + ([eos_id] if eos_id is not None else [])
    zero = np.zeros(V.N_CHANNELS, dtype=np.float32)
    return ids + tail, params + [zero] * len(tail)


class PlanFollower:
    """Keeps one sequence to its plan (a list of (panel name, edge count)): the
    planned panels in order, each name spelled as planned, each panel closed by
    its planned edge, and the pattern ended after the last; with ``stitches``
    (:meth:`aipparel.model.stitches.StitchTable.stitches`) each edge's stitch tag
    as planned too. The edge kinds and every value are left to the model."""

    def __init__(self, tok, plan: list[tuple[str, int]], stitches=None, copies=None):
        self.tok = tok
        self.plan = [(tok.name_ids(n), max(3, int(e))) for n, e in plan]
        #: planned panel index -> the source panel's MOVE and edge commands, each
        #: (token id, values): panels an edit keeps (:mod:`aipparel.model.keeper`),
        #: written with the source's edge kinds and values
        self.copies: dict[int, list[tuple[int, np.ndarray]]] = dict(copies or {})
        #: edge (panel index, edge index) -> the edge it is sewn to, where the
        #: stitches are planned too (:mod:`aipparel.model.stitches`); None: the
        #: model's own tags
        self.partner: dict[tuple[int, int], tuple[int, int]] | None = None
        if stitches is not None:
            self.partner = {}
            for a, b in stitches:
                self.partner[tuple(a)] = tuple(b)
                self.partner[tuple(b)] = tuple(a)
        self.tag_of: dict[tuple[int, int], int] = {}  # tags written, waiting for their partner
        self.used_tags: set[int] = set()
        self.tag_order = [tok.id(V.STITCH_TAGS[k]) for k in tok.permutation()]
        self.null_tag = tok.id(V.STITCH_NULL)
        self._tag_set = set(self.tag_order) | {self.null_tag}
        self.k = 0  # the panel being written (or next)
        self.pos = -1  # tokens of its name written (-1: not in a name)
        self.edges = 0
        self.start, self.move = tok.id(V.PANEL_START), tok.id(V.MOVE)
        self.panel_end = tok.id(V.PANEL_END)
        self.open_ids = [tok.id(c) for c, _ in V.EDGE_COMMANDS.values()]
        self.close_ids = [tok.id(c) for _, c in V.EDGE_COMMANDS.values()]
        self._edge_set = set(self.open_ids) | set(self.close_ids)

    @property
    def finished(self) -> bool:
        return self.k >= len(self.plan)

    def mask(self, state: int, allowed: np.ndarray) -> np.ndarray:
        """``allowed`` (the grammar's mask) narrowed to what the plan permits; the
        grammar's own mask where the two share nothing."""
        want: list[int] | None = None
        if state in (PATTERN, PANELS) and not self.finished:
            want = [self.start]
        elif state == NAME and not self.finished:
            name = self.plan[self.k][0]
            want = [name[self.pos]] if self.pos < len(name) else [self.move]
        elif state in (MOVED, EDGED) and not self.finished:
            planned = self.plan[self.k][1]
            copy = self.copies.get(self.k)
            if copy is not None and self.edges + 1 < len(copy):
                want = [copy[self.edges + 1][0]]
            else:
                want = self.close_ids if self.edges >= planned - 1 else self.open_ids
        elif state == TAG and self.partner is not None and not self.finished:
            want = [self._planned_tag()]
        if want is None:
            return allowed
        out = np.zeros_like(allowed)
        idx = [w for w in want if w < len(allowed)]
        out[idx] = allowed[idx]
        return out if out.any() else allowed

    def copied(self, token: int) -> np.ndarray | None:
        """The source's values for ``token`` (about to be written) where the
        current panel is a kept one and ``token`` is its next command."""
        copy = self.copies.get(self.k)
        if copy is None or self.finished:
            return None
        at = 0 if token == self.move else self.edges + 1 if token in self._edge_set else -1
        if at < 0 or at >= len(copy) or copy[at][0] != token:
            return None
        return copy[at][1]

    def _planned_tag(self) -> int:
        edge = (self.k, self.edges - 1)
        if edge in self.tag_of:
            return self.tag_of[edge]
        if edge not in self.partner:
            return self.null_tag
        return next((t for t in self.tag_order if t not in self.used_tags), self.null_tag)

    def advance(self, token: int) -> None:
        if token in self._tag_set:
            if token != self.null_tag:
                self.used_tags.add(token)
                edge = (self.k, self.edges - 1)
                other = None if self.partner is None else self.partner.get(edge)
                if other is not None and edge not in self.tag_of:
                    self.tag_of[other] = token
            return
        if token == self.start:
            self.pos, self.edges = 0, 0
        elif token == self.move:
            self.pos = -1
        elif self.pos >= 0:
            self.pos += 1
        elif token in self._edge_set:
            self.edges += 1
        elif token == self.panel_end:
            self.k += 1


def plans_for(model, prompts, encoder_features, text_features, text_mask, texts=None):
    """The model's planner's plan for every prompt (None where the model has none);
    ``texts``: the prompts' texts, whose numbers a planner may read."""
    planner = getattr(model, "planner", None)
    if planner is None:
        return None
    from aipparel.model.planner import (
        plan_inputs,
        pooled_text,
        prompt_source_items,
        text_input,
    )

    cfg = planner.config
    imgs, rests = [], []
    for i, p in enumerate(prompts):
        image = None
        if encoder_features is not None and len(p.image_positions):
            image = encoder_features[i].float().cpu().numpy()
        text = None
        if text_features is not None and p.text_positions is not None:
            real = text_features[i][text_mask[i]].float().cpu().numpy()
            text = text_input(cfg, pooled_text(real), None if texts is None else texts[i])
        source = prompt_source_items(model.tokenizer, p.input_ids, p.source_span)
        img, rest = plan_inputs(cfg, image, text, source)
        imgs.append(img)
        rests.append(rest)
    device = next(planner.parameters()).device
    return planner.plan(
        torch.from_numpy(np.stack(imgs)).to(device), torch.from_numpy(np.stack(rests)).to(device)
    )


def edit_stitches(tok, prompt, plan, planned: list) -> list:
    """``planned`` (the stitch table's stitches for ``plan``), where ``prompt`` is
    an edit, with the source's own stitches between panels that the source has
    with the planned edge counts put first; the table's fill in where both
    edges are free."""
    if getattr(prompt, "source_span", None) is None:
        return planned
    from aipparel.model.planner import prompt_source

    source = prompt_source(tok, prompt.input_ids, prompt.source_span)
    edges = {name: len(cmds) - 1 for name, cmds in source}
    index = {name: k for k, (name, n) in enumerate(plan) if edges.get(name) == int(n)}
    sides: dict[int, list[tuple[int, int]]] = {}  # the source's tags -> their edges
    for name, cmds in source:
        for e, (_, _, tag) in enumerate(cmds[1:]):
            if tag is not None and name in index:
                sides.setdefault(tag, []).append((index[name], e))
    sourced = set(index.values())
    out, used = [], set()
    for pair in sides.values():
        if len(pair) == 2 and pair[0] != pair[1] and not used & set(pair):
            used.update(pair)
            out.append(tuple(sorted(pair)))
    for a, b in planned:
        if a[0] in sourced and b[0] in sourced:
            continue  # both panels are the source's: its stitches between them stand
        if tuple(a) not in used and tuple(b) not in used:
            used.update((tuple(a), tuple(b)))
            out.append((tuple(a), tuple(b)))
    return sorted(out)


def kept_copies(model, prompts, plans, text_features, text_mask) -> list:
    """Per prompt, the planned panels its edit keeps (:mod:`aipparel.model.keeper`)
    as {plan index: the source panel's commands}; None where the prompt is no
    edit or the model has no keeper."""
    keeper = getattr(model, "keeper", None)
    out: list = [None] * len(prompts)
    if keeper is None or text_features is None or plans is None:
        return out
    from aipparel.model.keeper import keeper_input
    from aipparel.model.planner import pooled_text, prompt_source

    rows, xs, sources = [], [], []
    for i, p in enumerate(prompts):
        if plans[i] is None or p.source_span is None or p.text_positions is None:
            continue
        text = pooled_text(text_features[i][text_mask[i]].float().cpu().numpy())
        source = dict(prompt_source(model.tokenizer, p.input_ids, p.source_span, p.params))
        rows.append(i)
        sources.append(source)
        items = [(name, len(cmds) - 1) for name, cmds in source.items()]
        xs.append(keeper_input(keeper.config, text, items))
    if not rows:
        return out
    device = next(keeper.parameters()).device
    kept = keeper.keep(torch.from_numpy(np.stack(xs)).to(device))
    for i, names, source in zip(rows, kept, sources, strict=True):
        copies = {}
        for k, (name, n_edges) in enumerate(plans[i]):
            cmds = source.get(name)
            if name in names and cmds is not None and len(cmds) == int(n_edges) + 1:
                copies[k] = [(t, v) for t, v, _ in cmds]
        out[i] = copies
    return out


def generate(
    model,
    prompts,
    max_new_tokens,
    temperature,
    top_p,
    constrained,
    seed,
    pixel_values,
    use_cache,
    texts=None,
    stop_on_repeat=True,
    plans="auto",
    stitch_plans=True,
    feed_forced=True,
    keep=True,
    design=True,
    features=None,
):
    """See :meth:`AIpparelModel.generate`. ``stop_on_repeat`` (constrained
    decoding only): when the model finishes the name of a new panel with a name
    it has already written (it would emit MOVE where the grammar, which forbids
    repeated names, makes the name go on), the garment is taken as complete: the
    panel just opened is dropped, stitch tags left without their partner become
    "no stitch", and the pattern ends there.

    ``plans`` (constrained decoding only): per prompt a list of (panel name, edge
    count) to write (:class:`PlanFollower`), None for none, or ``"auto"``: the
    model's planner's (:mod:`aipparel.model.planner`) where it has one. A planned
    sequence ends after its last planned panel (``stop_on_repeat`` does not apply).

    ``stitch_plans``: with a plan, write each edge's stitch tag from the model's
    stitch table (:mod:`aipparel.model.stitches`) where it has one; False leaves
    the tags to the decoder.

    ``keep`` (constrained decoding with a plan): an edit's panels that the
    model's edit keeper (:mod:`aipparel.model.keeper`) says the instruction leaves
    alone are written with the source's edge kinds and values.

    ``feed_forced`` (constrained decoding with a plan): the tokens the plan and the
    grammar leave no choice about (a planned name, a planned stitch tag, the
    panel markers) are fed in the same forward pass as the token before them, so
    a planned garment takes about half the steps. Greedy, the result is the same
    as one token a step; sampled, the same distribution (forced tokens draw no
    random numbers, so a seed's draws differ).

    ``design``: where the model has a garment designer (:mod:`aipparel.model.designer`),
    a prompt's answer is its design (sampled at ``temperature`` like the decoder)
    where one builds (within ``PLAN_SLACK`` of the planner's plan where that is
    set; an edit's only where it is the plan exactly); the decoder writes the
    other prompts' plans, and the design is the answer where the decoder's
    pattern does not validate. False: the decoder writes every pattern.

    ``features``: the encoders' (picture features, text features, text mask) of
    these prompts where they are already computed (None: computed here).
    """
    device = next(model.parameters()).device
    tok = model.tokenizer
    text = tok.text
    pad_id = text.pad_token_id if text.pad_token_id is not None else text.eos_token_id
    eos_id = text.eos_token_id
    b = len(prompts)
    lengths = [len(p.input_ids) for p in prompts]
    width = max(lengths)
    ids = torch.full((b, width), pad_id, dtype=torch.long)
    params = torch.zeros((b, width, V.N_CHANNELS), dtype=torch.float32)
    pmask = torch.zeros((b, width, V.N_CHANNELS), dtype=torch.bool)
    attn = torch.zeros((b, width), dtype=torch.long)
    for i, p in enumerate(prompts):  # left padding
        n = lengths[i]
        ids[i, width - n :] = torch.as_tensor(p.input_ids)
        params[i, width - n :] = torch.as_tensor(np.asarray(p.params, dtype=np.float32))
        pmask[i, width - n :] = torch.as_tensor(p.param_mask)
        attn[i, width - n :] = 1
    ids, params, pmask, attn = ids.to(device), params.to(device), pmask.to(device), attn.to(device)
    gen = torch.Generator(device="cpu").manual_seed(seed) if seed is not None else None
    grammar = _grammar(model) if constrained else None
    states = [grammar.start(in_prompt=True) for _ in range(b)] if grammar else None

    if features is not None:
        encoder_features, text_features, text_mask = features
    else:
        text_features = text_mask = None
        if getattr(model, "text_tower", None) is not None and any(
            p.text_positions is not None for p in prompts
        ):
            if texts is None or len(texts) != b:
                raise ValueError("prompts with <text> placeholders need their texts (texts=[...])")
            text_features, text_mask = model.text_tower(list(texts))
        encoder_features = None
        if pixel_values is not None and getattr(model, "vision", None) is not None:
            encoder_features = model.vision(pixel_values.to(device))
    if design and (
        getattr(model, "designer", None) is not None
        or getattr(model, "design_editor", None) is not None
    ):
        from aipparel.model.designer import PLAN_SLACK, designed, plan_distance
        from aipparel.pattern.validate import is_valid, validate

        built, planned = designed(
            model,
            prompts,
            encoder_features,
            text_features,
            text_mask,
            temperature,
            seed or 0,
            plans,
            pixel_values=pixel_values,
            texts=texts,
        )
        if any(p is not None for p in built):
            # a design that builds is the answer (an edit's only where it is the
            # plan); for the others the decoder writes the plan, and its pattern
            # is taken where it is valid
            def answers(i: int, p) -> bool:
                slack = 0 if prompts[i].source_span is not None else PLAN_SLACK
                if p is None:
                    return False
                if slack is None or planned is None or planned[i] is None:
                    return True
                return plan_distance(p, planned[i]) <= slack

            sure = [answers(i, p) for i, p in enumerate(built)]
            results = [
                Generated(p, [], "(designed)") if ok else None
                for p, ok in zip(built, sure, strict=True)
            ]
            rest = [i for i in range(b) if not sure[i]]
            if rest:
                more = generate(
                    model,
                    [prompts[i] for i in rest],
                    max_new_tokens,
                    temperature,
                    top_p,
                    constrained,
                    seed,
                    None if pixel_values is None else pixel_values[rest],
                    use_cache,
                    None if texts is None else [texts[i] for i in rest],
                    stop_on_repeat,
                    None if planned is None else [planned[i] for i in rest],
                    stitch_plans,
                    feed_forced,
                    keep,
                    design=False,
                    features=(
                        None if encoder_features is None else encoder_features[rest],
                        None if text_features is None else text_features[rest],
                        None if text_mask is None else text_mask[rest],
                    ),
                )
                for i, g in zip(rest, more, strict=True):
                    structural = [q for q in g.problems if getattr(q, "structural", True)]
                    ok = g.pattern.panels and not structural and is_valid(validate(g.pattern))
                    fallback = built[i] is not None and not ok
                    results[i] = Generated(built[i], [], "(designed)") if fallback else g
            return results
    if isinstance(plans, str):
        plans = plans_for(model, prompts, encoder_features, text_features, text_mask, texts)
    followers = None
    if grammar is not None and plans is not None:
        table = getattr(model, "stitch_table", None) if stitch_plans else None
        copies = (
            kept_copies(model, prompts, plans, text_features, text_mask) if keep else [None] * b
        )
        followers = [
            None
            if p is None
            else PlanFollower(
                tok,
                p,
                None if table is None else edit_stitches(tok, prompts[i], p, table.stitches(p)),
                copies[i],
            )
            for i, p in enumerate(plans)
        ]
    embeds = model.embed(
        ids,
        params,
        pmask,
        None if encoder_features is not None else pixel_values,
        encoder_features=encoder_features,
        text_features=text_features,
        text_mask=text_mask,
    )
    positions = (attn.cumsum(-1) - 1).clamp(min=0)
    cache = _growing_cache() if use_cache else None
    out = model._backbone(embeds, attn, positions, cache=cache, use_cache=use_cache)
    cache = out.cache if use_cache else None
    hidden = out.hidden_states[-1][:, -1]
    logits = out.logits[:, -1].float()
    done = torch.zeros(b, dtype=torch.bool, device=device)
    new_ids: list[list[int]] = [[] for _ in range(b)]
    new_params: list[list[np.ndarray]] = [[] for _ in range(b)]
    all_embeds = embeds
    move_id, panel_start_id = tok.id(V.MOVE), tok.id(V.PANEL_START)
    command_ids = {tok.id(c) for c in V.COMMANDS}

    def row_mask(i: int) -> np.ndarray:
        st = states[i]
        if max_new_tokens - len(new_ids[i]) <= st.finishing_cost():
            return st.finishing()
        if followers is not None and followers[i] is not None:
            return followers[i].mask(st.state, st.allowed())
        return st.allowed()

    def forced(i: int) -> int | None:
        """The token row ``i`` must write next when there is exactly one and it
        carries no values (a name's token, a planned stitch tag, a panel marker)."""
        f = None if followers is None else followers[i]
        if f is None or states[i].state == PANELS and f.finished:
            return None
        if len(new_ids[i]) >= max_new_tokens:
            return None
        m = row_mask(i)[: logits.shape[-1]]
        only = np.flatnonzero(m)
        if len(only) != 1 or int(only[0]) in command_ids or int(only[0]) == eos_id:
            return None
        return int(only[0])

    zero = np.zeros(V.N_CHANNELS, dtype=np.float32)
    for _step in range(max_new_tokens):
        if followers is not None:
            for i in range(b):
                f = followers[i]
                if not done[i] and f is not None and f.finished and states[i].state == PANELS:
                    new_ids[i], new_params[i] = close_pattern(
                        tok, new_ids[i], new_params[i], eos_id
                    )
                    done[i] = True
            if done.all():
                break
        if states is not None and stop_on_repeat:
            wanted = logits.argmax(-1)
            for i in range(b):
                st = states[i]
                if (
                    not done[i]
                    and (followers is None or followers[i] is None)
                    and st.state == NAME
                    and st.name
                    and tuple(st.name) in st.names
                    and int(wanted[i]) == move_id
                    and panel_start_id in new_ids[i]
                ):
                    new_ids[i], new_params[i] = end_before_last_panel(
                        tok, new_ids[i], new_params[i], eos_id
                    )
                    done[i] = True
            if done.all():
                break
        if states is not None:
            mask = torch.from_numpy(np.stack([row_mask(i) for i in range(b)])).to(device)
            logits = logits.masked_fill(~mask[:, : logits.shape[-1]], float("-inf"))
        nxt = _sample(logits, temperature, top_p, gen).to(device)
        nxt = torch.where(done, torch.full_like(nxt, pad_id), nxt)
        values = _values(model, hidden, nxt)
        if followers is not None:
            for i in range(b):
                f = followers[i]
                if not done[i] and f is not None and f.copies:
                    v = f.copied(int(nxt[i]))
                    if v is not None:
                        values[i] = torch.as_tensor(v, dtype=values.dtype, device=device)
        chans = _channel_mask(model, nxt)
        # per row the tokens to feed: the chosen one, then (feed_forced) the tokens
        # the plan and grammar leave no choice about, all in one forward pass
        feed: list[list[int]] = []
        for i in range(b):
            if done[i]:
                feed.append([pad_id])
                continue
            t = int(nxt[i])
            row = [t]
            while True:
                new_ids[i].append(t)
                new_params[i].append(values[i].cpu().numpy() if len(row) == 1 else zero)
                if states is not None:
                    states[i].advance(t)
                if followers is not None and followers[i] is not None:
                    followers[i].advance(t)
                if t == eos_id:
                    done[i] = True
                    break
                t = forced(i) if feed_forced and states is not None else None
                if t is None:
                    break
                row.append(t)
            feed.append(row)
        if done.all():
            break
        width_k = max(len(r) for r in feed)
        block = torch.full((b, width_k), pad_id, dtype=torch.long, device=device)
        block_values = torch.zeros((b, width_k, V.N_CHANNELS), dtype=values.dtype, device=device)
        block_chans = torch.zeros((b, width_k, V.N_CHANNELS), dtype=torch.bool, device=device)
        block_attn = attn.new_zeros(b, width_k)
        for i, r in enumerate(feed):  # each row's tokens end the block (the last is read)
            at = width_k - len(r)
            block[i, at:] = torch.as_tensor(r, device=device)
            block_values[i, at] = values[i]
            block_chans[i, at] = chans[i]
            block_attn[i, at:] = 1
        step_embed = model.embed(block, block_values, block_chans)
        attn = torch.cat([attn, block_attn], dim=1)
        positions = (attn.cumsum(-1) - 1).clamp(min=0)
        if use_cache:
            out = model._backbone(
                step_embed, attn, positions[:, -width_k:], cache=cache, use_cache=True
            )
            cache = out.cache
        else:
            all_embeds = torch.cat([all_embeds, step_embed], dim=1)
            out = model._backbone(all_embeds, attn, positions)
        hidden = out.hidden_states[-1][:, -1]
        logits = out.logits[:, -1].float()
        if all(len(new_ids[i]) >= max_new_tokens for i in range(b) if not done[i]):
            break

    results = []
    for i in range(b):
        gen_ids = np.asarray(new_ids[i], dtype=np.int64)
        gen_params = np.stack(new_params[i]) if new_params[i] else np.zeros((0, V.N_CHANNELS))
        decoded = tok.decode(gen_ids, gen_params)
        results.append(
            Generated(decoded.pattern, decoded.problems, tok.to_text(gen_ids), gen_ids, gen_params)
        )
    return results
