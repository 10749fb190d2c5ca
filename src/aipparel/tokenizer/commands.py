"""The AIpparel drawing-command tokenizer: pattern <-> (token ids, regressed values).

Grammar of a pattern (``NAME`` is the panel name as ordinary text tokens)::

    <pattern_start> { <panel_start> NAME <pattern_cmd_MOVE> { EDGE TAG } <panel_end> } <pattern_end>

Every edge command is followed by exactly one stitch tag (``<stitch_tag_k>`` or
``<stitch_tag_null>``); the last edge of a panel uses the closing variant
(``CLINE``, ``CCURVE``, ``CCUBIC``, ``CARC``), which returns to vertex 0. Vertex 0
is the panel's origin and is never emitted: decoded panels have vertex 0 at
(0, 0), their translation adjusted so that the panel sits exactly where it did in
3D (the scheme does not carry the position of the local origin).

Continuous values travel beside the tokens, one row of 8 channels per token
(:data:`~aipparel.tokenizer.vocab.EDGE_CHANNELS` says which channels each command
uses; ``mask`` marks them): MOVE carries the universal translation and the
rotation quaternion (x, y, z, w); edges carry their end point, Bezier controls
(absolute, relative to vertex 0) and arc apex. All are normalised with
:class:`~aipparel.tokenizer.stats.NormStats`.

With a :class:`~aipparel.tokenizer.starts.LoopStarts` table (``starts``), the
panels GarmentCode starts at different corners are written counter-clockwise
from their lowest vertex, and decoding turns them back to GarmentCode's start.

Panels come in a canonical order: the GarmentCodeData panel classes
(:data:`PANEL_CLASSES`), then unknown names sorted. Stitches are numbered in token
order of their first edge and stitch ``k`` gets tag ``perm[k]`` of a seeded random
permutation of the 108 tags.

Not carried: edge labels (18,725 of the reference set's 107,114 edges) and the
``right_wrong`` stitch flag (520 of 43,684 stitches). Panel labels are restored
from names (:func:`aipparel.pattern.names.panel_label`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aipparel.pattern.geometry import arc_apex, bezier_controls
from aipparel.pattern.placement import euler_to_quaternion, panel_universal_translation
from aipparel.pattern.spec import Circle, Cubic, Pattern, Quadratic
from aipparel.tokenizer import vocab as V
from aipparel.tokenizer.starts import LoopStarts
from aipparel.tokenizer.stats import GCD_STATS, NormStats

#: the 75 GarmentCodeData panel classes, in the original tokenizer's order
PANEL_CLASSES: tuple[str, ...] = (
    "left_btorso", "left_ftorso", "right_ftorso", "right_btorso", "skirt_front", "skirt_back",
    "wb_back", "wb_front", "left_sleeve_b", "left_sleeve_f", "right_sleeve_f", "right_sleeve_b",
    "sl_left_cuff_skirt_f", "sl_left_cuff_skirt_b", "sl_right_cuff_skirt_b", "sl_right_cuff_skirt_f",
    "sl_left_cuff_b", "sl_left_cuff_f", "sl_right_cuff_f", "sl_right_cuff_b",
    "pant_f_l", "pant_b_l", "pant_f_r", "pant_b_r",
    "left_collar_front", "left_collar_back", "right_collar_front", "right_collar_back",
    "ins_skirt_front_0", "ins_skirt_back_0", "ins_skirt_back_1", "ins_skirt_front_1",
    "skirt_panel_2", "skirt_panel_0", "skirt_panel_1", "skirt_panel_3", "skirt_panel_4",
    "skirt_panel_5", "ins_skirt_back_2", "ins_skirt_front_2", "skirt_panel_6",
    "skirt_front_0", "skirt_back_0", "left_hood", "right_hood", "skirt_panel_7", "skirt_panel_8",
    "pant_l_cuff_skirt_f", "pant_l_cuff_skirt_b", "pant_r_cuff_skirt_b", "pant_r_cuff_skirt_f",
    "ins_skirt_front_3", "ins_skirt_back_3", "pant_l_cuff_f", "pant_l_cuff_b", "pant_r_cuff_f",
    "pant_r_cuff_b", "skirt_back_1", "skirt_front_1", "skirt_panel_9", "skirt_panel_10",
    "ins_skirt_back_4", "ins_skirt_front_4", "skirt_front_2", "skirt_back_2", "skirt_panel_11",
    "skirt_panel_12", "skirt_back_3", "skirt_front_3", "skirt_panel_13", "ins_skirt_front_5",
    "ins_skirt_back_5", "skirt_back_4", "skirt_front_4", "skirt_panel_14",
)  # fmt: skip
_CLASS_RANK = {n: i for i, n in enumerate(PANEL_CLASSES)}


class EncodeError(ValueError):
    """A pattern the scheme cannot express (e.g. more stitches than tags)."""


def canonical_order(names) -> list[str]:
    """Known panel classes in class order, then unknown names alphabetically."""
    return sorted(names, key=lambda n: (0, _CLASS_RANK[n], "") if n in _CLASS_RANK else (1, 0, n))


@dataclass
class EncodedPattern:
    ids: np.ndarray  # (L,) int64 token ids
    params: np.ndarray  # (L, 8) float64, normalised; 0 where unused
    mask: np.ndarray  # (L, 8) bool, the channels each token carries

    def __len__(self) -> int:
        return len(self.ids)


class PatternTokenizer:
    """Pattern <-> tokens for one text tokenizer and one set of statistics.

    ``text_tokenizer`` is any Hugging Face tokenizer; the 122 pattern tokens are
    added to it as special tokens (so a model's embedding table must be resized to
    ``len(text_tokenizer)``).
    """

    def __init__(
        self,
        text_tokenizer,
        stats: NormStats = GCD_STATS,
        stitch_seed: int = 0,
        starts: LoopStarts | None = None,
    ):
        from aipparel.tokenizer.text import add_pattern_tokens

        self.text = text_tokenizer
        self.stats = stats
        self.stitch_seed = stitch_seed
        #: with a table, loops are written from their lowest vertex and turned
        #: back to GarmentCode's start on decoding (:mod:`aipparel.tokenizer.starts`)
        self.starts = starts
        self.token_ids = add_pattern_tokens(text_tokenizer)
        self.id_tokens = {i: t for t, i in self.token_ids.items()}
        self._edge_shift, self._edge_scale = stats.edge_shift(), stats.edge_scale()
        self._move_shift, self._move_scale = stats.move_shift(), stats.move_scale()
        self._name_cache: dict[str, list[int]] = {}
        self._blank_cache: dict[int, bool] = {}

    # ------------------------------------------------------------------ helpers
    def id(self, token: str) -> int:
        return self.token_ids[token]

    def name_ids(self, name: str) -> list[int]:
        ids = self._name_cache.get(name)
        if ids is None:
            try:
                name.encode("utf-8")
            except UnicodeEncodeError:
                raise EncodeError(f"panel name {name!r} is not valid Unicode") from None
            ids = list(self.text.encode(name, add_special_tokens=False))
            special = set(self.id_tokens) | set(self.text.all_special_ids)
            if not ids or any(i in special for i in ids):
                raise EncodeError(f"panel name {name!r} is empty or spells a special token")
            self._name_cache[name] = ids
        return ids

    def is_blank(self, token_id: int) -> bool:
        """True for an ordinary token that decodes to whitespace only."""
        blank = self._blank_cache.get(token_id)
        if blank is None:
            special = token_id in self.id_tokens or token_id in set(self.text.all_special_ids)
            blank = (
                not special and not self.text.decode([token_id], skip_special_tokens=True).strip()
            )
            self._blank_cache[token_id] = blank
        return blank

    def permutation(self, seed: int | None = None) -> np.ndarray:
        rng = np.random.default_rng(self.stitch_seed if seed is None else seed)
        return rng.permutation(V.N_STITCH_TAGS)

    def normalise_edge(self, values: np.ndarray) -> np.ndarray:
        return (values - self._edge_shift) / self._edge_scale

    def denormalise_edge(self, z: np.ndarray) -> np.ndarray:
        return np.asarray(z, dtype=float) * self._edge_scale + self._edge_shift

    def normalise_move(self, values: np.ndarray) -> np.ndarray:
        return (values - self._move_shift[:7]) / self._move_scale[:7]

    def denormalise_move(self, z: np.ndarray) -> np.ndarray:
        return np.asarray(z, dtype=float) * self._move_scale[:7] + self._move_shift[:7]

    # ------------------------------------------------------------------ encode
    def encode(self, pattern: Pattern, seed: int | None = None) -> EncodedPattern:
        """Token ids and normalised parameters of ``pattern`` (edge loops normalised).
        A pattern whose indices point nowhere (loaded with ``check=False``) raises
        :class:`EncodeError` naming the first fault."""
        from aipparel.pattern.validate import structural_errors

        faults = structural_errors(pattern)
        if faults:
            raise EncodeError(f"{faults[0].path}: {faults[0].message}")
        if self.starts is not None:
            pattern = self.starts.canonical(pattern)
        order = canonical_order(pattern.panels)
        rank: dict[tuple[str, int], int] = {}
        for name in order:
            for i in range(len(pattern.panels[name].edges)):
                rank[(name, i)] = len(rank)
        stitches = sorted(
            (st for st in pattern.stitches),
            key=lambda st: min(rank.get((s.panel, s.edge), 1 << 30) for s in (st.a, st.b)),
        )
        if len(stitches) > V.N_STITCH_TAGS:
            raise EncodeError(
                f"{len(stitches)} stitches: the scheme has only {V.N_STITCH_TAGS} stitch tags"
            )
        perm = self.permutation(seed)
        tag_of: dict[tuple[str, int], int] = {}
        for k, st in enumerate(stitches):
            for side in (st.a, st.b):
                tag_of[(side.panel, side.edge)] = self.id(V.STITCH_TAGS[perm[k]])

        ids: list[int] = [self.id(V.PATTERN_START)]
        rows: list[tuple[int, np.ndarray, tuple[int, ...]]] = []  # (position, values, channels)
        null = self.id(V.STITCH_NULL)
        for name in order:
            panel = pattern.panels[name]
            n = len(panel.edges)
            for i, e in enumerate(panel.edges):
                if e.start != i or e.end != (i + 1) % n:
                    raise EncodeError(f"panels.{name}.edges[{i}]: the edge loop is not normalised")
            verts = np.asarray(panel.vertices, dtype=float)
            origin = verts[0].copy()
            ids.append(self.id(V.PANEL_START))
            ids.extend(self.name_ids(name))
            move = np.concatenate(
                [panel_universal_translation(panel), euler_to_quaternion(panel.rotation)]
            )
            rows.append((len(ids), self.normalise_move(move), V.MOVE_CHANNELS))
            ids.append(self.id(V.MOVE))
            for i, e in enumerate(panel.edges):
                closing = i == n - 1
                cmd = V.EDGE_COMMANDS[e.kind][1 if closing else 0]
                values = np.zeros(8)
                s, t = verts[e.start], verts[e.end]
                values[0:2] = t - origin
                c = e.curvature
                if isinstance(c, (Quadratic, Cubic)):
                    cp = bezier_controls(s, t, c)
                    values[2:4] = cp[1] - origin
                    if isinstance(c, Cubic):
                        values[4:6] = cp[2] - origin
                elif isinstance(c, Circle):
                    values[6:8] = arc_apex(s, t, c.radius, c.large_arc, c.right) - origin
                rows.append((len(ids), self.normalise_edge(values), V.EDGE_CHANNELS[cmd]))
                ids.append(self.id(cmd))
                ids.append(tag_of.get((name, i), null))
            ids.append(self.id(V.PANEL_END))
        ids.append(self.id(V.PATTERN_END))

        params = np.zeros((len(ids), V.N_CHANNELS))
        mask = np.zeros((len(ids), V.N_CHANNELS), dtype=bool)
        for pos, values, channels in rows:
            ch = list(channels)
            params[pos, ch] = values[ch]
            mask[pos, ch] = True
        return EncodedPattern(np.asarray(ids, dtype=np.int64), params, mask)

    def to_text(self, ids) -> str:
        """The token text, pattern tokens written as themselves (as in the original's outputs)."""
        return self.text.decode([int(i) for i in ids], skip_special_tokens=False)

    # ------------------------------------------------------------------ decode
    def decode(self, ids, params=None, restore: bool = True):
        """(pattern, problems) from ids and per-token parameters; never raises.
        ``restore``: GarmentCode's panel order, seam labels and ``right_wrong``
        flags where the panels determine them (:func:`aipparel.tokenizer.decode.decode`)."""
        from aipparel.tokenizer.decode import decode

        return decode(self, ids, params, restore)

    def decode_text(self, text: str, params=None, restore: bool = True):
        """Decode token text such as the original model's ``Output Text``
        (:class:`EncodeError` for a text that is not valid Unicode)."""
        if not isinstance(text, str):
            raise EncodeError(f"token text must be a string, got {type(text).__name__}")
        try:
            text.encode("utf-8")
        except UnicodeEncodeError as err:
            raise EncodeError(
                f"token text is not valid Unicode (a lone surrogate at character {err.start})"
            ) from None
        ids = self.text.encode(text, add_special_tokens=False)
        return self.decode(ids, params, restore)
