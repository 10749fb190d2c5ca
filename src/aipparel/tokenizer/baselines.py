"""The paper's ablation tokenizers, over the same patterns as the AIpparel scheme.

``NoRegressionTokenizer`` ("w/o regression"): the AIpparel command sequence, but
every continuous value is quantised to 256 bins and written as a bin token
``<bin_k>`` right after its command (MOVE: 7 bins; LINE: 2; CURVE: 4; CUBIC: 6;
ARC: 4; closing commands their curvature channels only). Bins span [-4, 4] in
normalised units for positions and [-1, 1] for quaternion components. It adds
the 122 pattern tokens and 256 bin tokens to its text tokenizer (give it its own
instance).

``DressCodeTokenizer`` (the DressCode / SewingGPT layout): a fixed-size grid of
value tokens. Each of ``max_panels`` panel slots holds a class token
(``<dc_class_k>`` for the k-th GarmentCodeData panel class, ``<dc_class_none>``
for an empty slot; a name outside the classes cannot be expressed), 7 placement
bins (universal translation, quaternion) and ``max_edges`` edge slots. SewingGPT
writes straight and quadratic edges only; to carry every GarmentCode edge the
edge slot is extended to 10 tokens: an edge type (``<dc_none>``, ``<dc_line>``,
``<dc_quad>``, ``<dc_cubic>``, ``<dc_arc>``), 8 bins in the AIpparel 8-channel
layout (end point, two controls, arc apex; unused channels hold the zero bin) and
a stitch tag (``<dc_tag_k>`` / ``<dc_tag_null>``). Every pattern takes the same
``2 + max_panels * (8 + 10 * max_edges)`` tokens.
"""

from __future__ import annotations

import numpy as np

from aipparel.pattern.spec import Pattern
from aipparel.tokenizer import vocab as V
from aipparel.tokenizer.commands import (
    PANEL_CLASSES,
    EncodedPattern,
    EncodeError,
    PatternTokenizer,
    canonical_order,
)
from aipparel.tokenizer.decode import Decoded
from aipparel.tokenizer.stats import (
    EDGE_RANGE,
    GCD_STATS,
    QUANT_LEVELS,
    QUAT_RANGE,
    NormStats,
    dequantize,
    quantize,
)

BIN_TOKENS = [f"<bin_{k}>" for k in range(QUANT_LEVELS)]


def _ranges(is_move: bool, channels) -> list[tuple[float, float]]:
    return [QUAT_RANGE if is_move and c >= 3 else EDGE_RANGE for c in channels]


class NoRegressionTokenizer:
    def __init__(self, text_tokenizer, stats: NormStats = GCD_STATS, stitch_seed: int = 0):
        self.inner = PatternTokenizer(text_tokenizer, stats, stitch_seed)
        missing = [t for t in BIN_TOKENS if t not in text_tokenizer.get_vocab()]
        if missing:
            text_tokenizer.add_special_tokens(
                {"additional_special_tokens": missing}, replace_extra_special_tokens=False
            )
        self.bin_ids = [text_tokenizer.convert_tokens_to_ids(t) for t in BIN_TOKENS]
        self.bin_of = {i: k for k, i in enumerate(self.bin_ids)}
        self.move_id = self.inner.id(V.MOVE)
        self.channels_of = {self.inner.id(c): V.EDGE_CHANNELS[c] for c in V.EDGE_CHANNELS}
        self.channels_of[self.move_id] = V.MOVE_CHANNELS

    def encode(self, pattern: Pattern, seed: int | None = None) -> list[int]:
        enc = self.inner.encode(pattern, seed)
        out: list[int] = []
        for pos, i in enumerate(enc.ids.tolist()):
            out.append(i)
            channels = self.channels_of.get(i)
            if channels:
                for c, (lo, hi) in zip(channels, _ranges(i == self.move_id, channels), strict=True):
                    k, _ = quantize(enc.params[pos, c], lo, hi)
                    out.append(self.bin_ids[int(k)])
        return out

    def decode(self, ids) -> Decoded:
        """Bins back to values beside their command, then the AIpparel decoder."""
        ids = [int(i) for i in ids]
        kept: list[int] = []
        rows: list[np.ndarray] = []
        k = 0
        while k < len(ids):
            i = ids[k]
            if i in self.bin_of:  # a bin with no command before it
                k += 1
                continue
            row = np.full(V.N_CHANNELS, np.nan)
            channels = self.channels_of.get(i, ())
            ranges = _ranges(i == self.move_id, channels)
            k += 1
            for c, (lo, hi) in zip(channels, ranges, strict=True):
                if k < len(ids) and ids[k] in self.bin_of:
                    row[c] = dequantize(self.bin_of[ids[k]], lo, hi)
                    k += 1
            kept.append(i)
            rows.append(row)
        return self.inner.decode(kept, np.vstack(rows) if rows else None)


class DressCodeTokenizer:
    EDGE_TYPES = {
        "line": "<dc_line>",
        "quadratic": "<dc_quad>",
        "cubic": "<dc_cubic>",
        "circle": "<dc_arc>",
    }

    def __init__(
        self,
        text_tokenizer,
        max_panels: int = 32,
        max_edges: int = 40,
        stats: NormStats = GCD_STATS,
    ):
        self.inner = PatternTokenizer(text_tokenizer, stats)
        self.max_panels = max_panels
        self.max_edges = max_edges
        self.vocab = (
            [
                "<dc_start>",
                "<dc_end>",
                "<dc_class_none>",
                "<dc_none>",
                *self.EDGE_TYPES.values(),
                "<dc_tag_null>",
            ]
            + [f"<dc_class_{k}>" for k in range(len(PANEL_CLASSES))]
            + [f"<dc_tag_{k}>" for k in range(V.N_STITCH_TAGS)]
            + BIN_TOKENS
        )
        self.index = {t: k for k, t in enumerate(self.vocab)}
        self.zero_bin = BIN_TOKENS[int(quantize(0.0, *EDGE_RANGE)[0])]

    @property
    def length(self) -> int:
        return 2 + self.max_panels * (8 + 10 * self.max_edges)

    def encode(self, pattern: Pattern, seed: int | None = None) -> list[str]:
        enc: EncodedPattern = self.inner.encode(pattern, seed)
        tokens = self.inner.id_tokens
        order = canonical_order(pattern.panels)
        if len(order) > self.max_panels:
            raise EncodeError(f"{len(order)} panels do not fit {self.max_panels} panel slots")
        out = ["<dc_start>"]
        ids = enc.ids.tolist()
        pos = 0
        for name in order:
            if name not in PANEL_CLASSES:
                raise EncodeError(f"panel {name!r} is not a GarmentCodeData panel class")
            n = len(pattern.panels[name].edges)
            if n > self.max_edges:
                raise EncodeError(
                    f"panel {name!r} has {n} edges; the layout has {self.max_edges} edge slots"
                )
            pos = ids.index(self.inner.id(V.MOVE), pos)
            out.append(f"<dc_class_{PANEL_CLASSES.index(name)}>")
            for c in V.MOVE_CHANNELS:
                out.append(
                    BIN_TOKENS[
                        int(
                            quantize(enc.params[pos, c], *(QUAT_RANGE if c >= 3 else EDGE_RANGE))[0]
                        )
                    ]
                )
            for e in pattern.panels[name].edges:
                pos += 1
                while tokens.get(ids[pos]) not in V.COMMAND_KIND:
                    pos += 1
                out.append(self.EDGE_TYPES[e.kind])
                for c in range(V.N_CHANNELS):
                    out.append(
                        BIN_TOKENS[int(quantize(enc.params[pos, c], *EDGE_RANGE)[0])]
                        if enc.mask[pos, c]
                        else self.zero_bin
                    )
                tag = tokens[ids[pos + 1]]
                out.append(
                    "<dc_tag_null>"
                    if tag == V.STITCH_NULL
                    else f"<dc_tag_{V.STITCH_TAGS.index(tag)}>"
                )
            for _ in range(self.max_edges - n):
                out.extend(["<dc_none>"] + [self.zero_bin] * 8 + ["<dc_tag_null>"])
        for _ in range(self.max_panels - len(order)):
            out.append("<dc_class_none>")
            out.extend([self.zero_bin] * 7)
            for _ in range(self.max_edges):
                out.extend(["<dc_none>"] + [self.zero_bin] * 8 + ["<dc_tag_null>"])
        out.append("<dc_end>")
        return out

    def decode(self, tokens: list[str]) -> Decoded:
        """Back through the AIpparel token stream (so the same robust decoder applies)."""
        inner = self.inner
        ids: list[int] = [inner.id(V.PATTERN_START)]
        rows: list[np.ndarray] = [np.full(V.N_CHANNELS, np.nan)]
        slot = 8 + 10 * self.max_edges
        body = tokens[1:-1] if tokens[:1] == ["<dc_start>"] else tokens
        kinds = {v: k for k, v in self.EDGE_TYPES.items()}

        def value(tok: str, lo: float, hi: float) -> float:
            return float(dequantize(int(tok[5:-1]), lo, hi)) if tok.startswith("<bin_") else np.nan

        def push(i: int, row=None) -> None:
            ids.append(i)
            rows.append(np.full(V.N_CHANNELS, np.nan) if row is None else row)

        for p in range(len(body) // slot):
            s = body[p * slot : (p + 1) * slot]
            if not s[0].startswith("<dc_class_") or s[0] == "<dc_class_none>":
                continue
            name = PANEL_CLASSES[int(s[0][10:-1])]
            push(inner.id(V.PANEL_START))
            for t in inner.name_ids(name):
                push(t)
            move = np.full(V.N_CHANNELS, np.nan)
            for c in range(7):
                move[c] = value(s[1 + c], *(QUAT_RANGE if c >= 3 else EDGE_RANGE))
            push(inner.id(V.MOVE), move)
            edges = [s[8 + 10 * k : 18 + 10 * k] for k in range(self.max_edges)]
            edges = [e for e in edges if e[0] in kinds]
            for k, e in enumerate(edges):
                cmd = V.EDGE_COMMANDS[kinds[e[0]]][1 if k == len(edges) - 1 else 0]
                row = np.array([value(t, *EDGE_RANGE) for t in e[1:9]])
                push(inner.id(cmd), row)
                tag = e[9]
                push(
                    inner.id(
                        V.STITCH_NULL if tag == "<dc_tag_null>" else V.STITCH_TAGS[int(tag[8:-1])]
                    )
                )
            push(inner.id(V.PANEL_END))
        push(inner.id(V.PATTERN_END))
        return inner.decode(ids, np.vstack(rows))
