"""Robust decoding of whatever a model emits: the best pattern plus a list of problems.

The decoder reads a token stream leniently and never raises. Each deviation from
the grammar is recorded as a :class:`Problem` (code, message, token position) and
repaired in a stated way:

========================  =====================================================
``missing_pattern_start``  decoding starts at the first token
``missing_pattern_end``    the stream ends the pattern
``text_outside_panel``     ignored
``text_after_move``        ignored (text inside a panel after its MOVE)
``unclosed_panel``         a new ``<panel_start>`` or the end closes it
``empty_name``             the panel is named ``panel_<k>``
``duplicate_name``         the later panel gets a ``_<k>`` suffix
``panel_without_move``     no rotation, translation from the origin
``too_few_edges``          the panel (under 3 edges, the grammar's minimum) is dropped
``empty_pattern``          no usable panel: the pattern is empty
``panel_not_closed``       a straight closing edge back to vertex 0 is added
``edges_after_closing``    edges after the closing command are dropped
``missing_tag``            the edge is unstitched
``stray_tag``              a tag not after an edge command is ignored
``unpaired_tag``           a tag used by one edge is dropped
``tag_overused``           a tag used by 3+ edges stitches its first two
``missing_parameters``     absent or non-finite values get a neutral default
``degenerate_curve``       a curve whose control makes no sense becomes nearly straight
``bad_rotation``           a zero or non-finite quaternion becomes no rotation
``value_clamped``          a coordinate beyond 1e6 cm is clamped there
``bad_token``              an id outside the vocabulary is ignored
``bad_input``              ids that are not integers: an empty pattern
========================  =====================================================
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from aipparel.pattern.geometry import abs_to_rel, arc_from_apex
from aipparel.pattern.names import panel_label, restore_seams
from aipparel.pattern.placement import (
    garmentcode_panel_order,
    quaternion_to_euler,
    translation_from_universal,
)
from aipparel.pattern.spec import Circle, Cubic, Edge, Panel, Pattern, Quadratic, Stitch, StitchSide
from aipparel.tokenizer import vocab as V

#: problems with the regressed values, not with the token structure
VALUE_PROBLEMS = frozenset(
    {"missing_parameters", "degenerate_curve", "bad_rotation", "value_clamped"}
)


@dataclass(frozen=True)
class Problem:
    code: str
    message: str
    position: int | None = None  # token index

    @property
    def structural(self) -> bool:
        """True for a fault of the token sequence; False for one of the values."""
        return self.code not in VALUE_PROBLEMS

    def __str__(self) -> str:
        at = f" at token {self.position}" if self.position is not None else ""
        return f"{self.code}{at}: {self.message}"


@dataclass
class Decoded:
    pattern: Pattern
    problems: list[Problem] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems

    @property
    def structure_ok(self) -> bool:
        """No fault of the token sequence (value problems allowed)."""
        return not any(p.structural for p in self.problems)


@dataclass
class _RawEdge:
    command: str
    position: int
    tag: str | None = None


@dataclass
class _RawPanel:
    start: int
    name_ids: list[int] = field(default_factory=list)
    move: int | None = None
    edges: list[_RawEdge] = field(default_factory=list)
    closed_at: int | None = None  # index in edges of the closing command


def decode(tok, ids, params=None, restore: bool = True) -> Decoded:
    """The pattern and problems of a token stream; never raises.

    ``restore`` (default): give the pattern what the tokens do not carry but its
    panels determine -- where GarmentCode starts each loop, for a tokenizer
    that writes loops from their lowest vertex
    (:class:`~aipparel.tokenizer.starts.LoopStarts`), GarmentCode's
    ``panel_order`` by placement
    (:func:`~aipparel.pattern.placement.garmentcode_panel_order`), and the seam
    edge labels and ``right_wrong`` flags its panel names and stitches imply
    (:func:`~aipparel.pattern.names.restore_seams`). Without it, panels are in
    token order, loops as the tokens write them, and carry no edge labels or flags.
    """
    try:
        decoded = _decode(tok, ids, params)
    except Exception as err:  # the contract is "never raises": report, do not crash
        return Decoded(Pattern({}), [Problem("internal_error", f"{type(err).__name__}: {err}")])
    if not restore:
        return decoded
    try:
        pattern = decoded.pattern
        if tok.starts is not None:  # loops written from their lowest vertex
            pattern = tok.starts.restore(pattern)
        pattern = restore_seams(pattern)
        pattern = pattern.replace(panel_order=tuple(garmentcode_panel_order(pattern.panels)))
        return Decoded(pattern, decoded.problems)
    except Exception as err:  # keep the decoded pattern, say what was not restored
        problem = Problem("internal_error", f"restoring seams: {type(err).__name__}: {err}")
        return Decoded(decoded.pattern, [*decoded.problems, problem])


def _finite_rows(params, n: int) -> np.ndarray:
    out = np.full((n, V.N_CHANNELS), np.nan)
    if params is None:
        return out
    try:
        arr = np.asarray(params, dtype=float)
    except (TypeError, ValueError):
        return out
    if arr.ndim != 2:
        return out
    rows, cols = min(arr.shape[0], n), min(arr.shape[1], V.N_CHANNELS)
    out[:rows, :cols] = arr[:rows, :cols]
    return out


def _parse(tok, ids: list[int], problems: list[Problem]) -> list[_RawPanel]:
    tokens = tok.id_tokens
    start = next((k for k, i in enumerate(ids) if tokens.get(i) == V.PATTERN_START), None)
    if start is None:
        problems.append(
            Problem("missing_pattern_start", "no <pattern_start>; reading from the first token", 0)
        )
        start = -1
    panels: list[_RawPanel] = []
    cur: _RawPanel | None = None
    ended = False
    outside_reported = False
    k = start + 1
    vocab = len(tok.text)
    while k < len(ids):
        if not 0 <= ids[k] < vocab:
            problems.append(Problem("bad_token", f"token id {ids[k]} is outside the vocabulary", k))
            k += 1
            continue
        t = tokens.get(ids[k])
        if t == V.PATTERN_END:
            ended = True
            break
        if t == V.PATTERN_START:
            pass  # a repeated start marker carries nothing
        elif t == V.PANEL_START:
            if cur is not None:
                problems.append(
                    Problem("unclosed_panel", "a panel starts before the previous one ended", k)
                )
                panels.append(cur)
            cur = _RawPanel(k)
        elif t == V.PANEL_END:
            if cur is None:
                problems.append(Problem("text_outside_panel", "<panel_end> with no open panel", k))
            else:
                panels.append(cur)
                cur = None
        elif t == V.MOVE:
            if cur is None:
                problems.append(Problem("text_outside_panel", "MOVE outside a panel", k))
            elif cur.move is None and not cur.edges:
                cur.move = k
            else:
                problems.append(
                    Problem("text_after_move", "a second MOVE in a panel is ignored", k)
                )
        elif t in V.COMMAND_KIND:
            if cur is None:
                problems.append(Problem("text_outside_panel", f"{t} outside a panel", k))
            elif cur.closed_at is not None:
                problems.append(
                    Problem("edges_after_closing", f"{t} after the panel's closing command", k)
                )
            else:
                cur.edges.append(_RawEdge(t, k))
                if V.COMMAND_KIND[t][1]:
                    cur.closed_at = len(cur.edges) - 1
                j = k + 1
                while (
                    j < len(ids)
                    and 0 <= ids[j] < vocab
                    and ids[j] not in tokens
                    and tok.is_blank(ids[j])
                ):
                    j += 1
                nxt = tokens.get(ids[j]) if j < len(ids) else None
                if nxt is not None and (nxt == V.STITCH_NULL or nxt in _TAG_SET):
                    cur.edges[-1].tag = None if nxt == V.STITCH_NULL else nxt
                    k = j
                else:
                    problems.append(
                        Problem("missing_tag", f"{t} is not followed by a stitch tag", k)
                    )
        elif t == V.STITCH_NULL or t in _TAG_SET:
            problems.append(Problem("stray_tag", f"{t} does not follow an edge command", k))
        elif tok.is_blank(ids[k]):
            pass  # whitespace between tokens carries nothing
        else:  # ordinary text
            if cur is not None and cur.move is None and not cur.edges:
                cur.name_ids.append(ids[k])
            elif cur is not None:
                problems.append(Problem("text_after_move", "text inside a panel after its MOVE", k))
            elif not outside_reported:
                problems.append(Problem("text_outside_panel", "text between panels is ignored", k))
                outside_reported = True
        k += 1
    if cur is not None:
        problems.append(Problem("unclosed_panel", "the stream ends inside a panel", len(ids)))
        panels.append(cur)
    if not ended:
        problems.append(Problem("missing_pattern_end", "no <pattern_end>", len(ids)))
    return panels


_TAG_SET = frozenset(V.STITCH_TAGS)


LIMIT_CM = 1e6  # no garment is 10 km wide; the loader refuses 1e9


def _clamped(values: np.ndarray, name: str, pos: int, problems: list[Problem]) -> np.ndarray:
    if np.abs(values).max(initial=0.0) > LIMIT_CM:
        problems.append(
            Problem("value_clamped", f"{name}: a coordinate beyond {LIMIT_CM:g} cm is clamped", pos)
        )
        return np.clip(values, -LIMIT_CM, LIMIT_CM)
    return values


def _fallback_vertex(k: int, n: int) -> np.ndarray:
    """Vertex k of a regular n-gon through the origin (radius 15 cm): a neutral shape."""
    a = 2 * math.pi * k / max(n, 3)
    return np.array([15.0 - 15.0 * math.cos(a), 15.0 * math.sin(a)])


def _build_panel(tok, raw: _RawPanel, rows: np.ndarray, name: str, problems: list[Problem]):
    edges_raw = raw.edges
    if raw.closed_at is None:
        if edges_raw:
            problems.append(
                Problem(
                    "panel_not_closed",
                    f"{name}: no closing command; a straight edge closes it",
                    edges_raw[-1].position,
                )
            )
        edges_raw = edges_raw + [_RawEdge(V.EDGE_COMMANDS["line"][1], -1, None)]
    n = len(edges_raw)
    vertices = [np.zeros(2)]
    for k, e in enumerate(edges_raw[:-1]):
        z = rows[e.position, 0:2] if e.position >= 0 else np.full(2, np.nan)
        if not np.all(np.isfinite(z)):
            problems.append(
                Problem("missing_parameters", f"{name}: edge {k} has no end point", e.position)
            )
            vertices.append(_fallback_vertex(k + 1, n))
        else:
            vertices.append(
                _clamped(
                    tok.denormalise_edge(np.concatenate([z, np.zeros(6)]))[0:2],
                    name,
                    e.position,
                    problems,
                )
            )
    edges = []
    for k, e in enumerate(edges_raw):
        kind, _ = V.COMMAND_KIND[e.command]
        s, t = vertices[k], vertices[(k + 1) % n]
        row = rows[e.position] if e.position >= 0 else np.full(V.N_CHANNELS, np.nan)
        pts = _clamped(
            tok.denormalise_edge(np.nan_to_num(row, nan=0.0, posinf=0.0, neginf=0.0)),
            name,
            e.position,
            problems,
        )
        ch = list(V.EDGE_CHANNELS[e.command])
        curv_ch = [c for c in ch if c >= 2]
        if curv_ch and not np.all(np.isfinite(row[curv_ch])):
            problems.append(
                Problem(
                    "missing_parameters", f"{name}: edge {k} has no curvature values", e.position
                )
            )
        edges.append(
            Edge(
                k,
                (k + 1) % n,
                _curvature(
                    kind,
                    s,
                    t,
                    pts,
                    np.all(np.isfinite(row[curv_ch])),
                    name,
                    k,
                    e.position,
                    problems,
                ),
            )
        )
    return vertices, edges


def _curvature(kind: str, s, t, pts, have: bool, name: str, k: int, pos: int, problems):
    if kind == "line":
        return None
    chord = float(np.hypot(*(t - s)))
    used = {"quadratic": [pts[2:4]], "cubic": [pts[2:4], pts[4:6]], "circle": [pts[6:8]]}[kind]
    reach = max(float(np.hypot(*(p - s))) for p in used) if have else 0.0
    if chord <= 1e-9 or chord < 1e-6 * reach:  # controls would sit ~1e6 chords away
        problems.append(Problem("degenerate_curve", f"{name}: edge {k} has zero length", pos))
        return {"quadratic": Quadratic((0.5, 0.0)), "cubic": Cubic((1 / 3, 0.0), (2 / 3, 0.0))}.get(
            kind, Circle(1.0, False, True)
        )
    if kind == "quadratic":
        u, v = abs_to_rel(s, t, pts[2:4]) if have else (0.5, 0.0)
        return Quadratic((float(u), float(v)))
    if kind == "cubic":
        if not have:
            return Cubic((1 / 3, 0.0), (2 / 3, 0.0))
        c1 = abs_to_rel(s, t, pts[2:4])
        c2 = abs_to_rel(s, t, pts[4:6])
        return Cubic((float(c1[0]), float(c1[1])), (float(c2[0]), float(c2[1])))
    if have:
        try:
            circle = arc_from_apex(s, t, pts[6:8])
            if math.isfinite(circle.radius) and circle.radius < 1e8:
                return circle
        except ValueError:
            pass
        problems.append(
            Problem("degenerate_curve", f"{name}: edge {k} arc apex is on its chord", pos)
        )
    return Circle(min(chord * 50.0, 1e7), False, True)  # nearly straight


def _placement(tok, raw: _RawPanel, rows, vertices, name: str, problems):
    if raw.move is None:
        problems.append(
            Problem("panel_without_move", f"{name}: no MOVE; placed at the origin", raw.start)
        )
        return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    z = rows[raw.move, 0:7]
    finite = np.isfinite(z)
    if not finite.all():
        problems.append(Problem("missing_parameters", f"{name}: MOVE has no values", raw.move))
    move = tok.denormalise_move(np.where(finite, z, 0.0))
    if not finite[3:7].all():
        move[3:7] = (0.0, 0.0, 0.0, 1.0)  # no rotation
    quat = move[3:7]
    try:
        rotation = quaternion_to_euler(quat)
    except ValueError:
        problems.append(
            Problem(
                "bad_rotation", f"{name}: quaternion {quat.tolist()} is not a rotation", raw.move
            )
        )
        rotation = np.zeros(3)
    translation = _clamped(
        translation_from_universal(
            np.asarray(vertices), rotation, _clamped(move[0:3], name, raw.move, problems)
        ),
        name,
        raw.move,
        problems,
    )
    return tuple(float(x) for x in translation), tuple(float(x) for x in rotation)


def _decode(tok, ids, params) -> Decoded:
    problems: list[Problem] = []
    try:
        ids = [int(i) for i in ids]
    except (TypeError, ValueError):
        return Decoded(Pattern({}), [Problem("bad_input", "token ids are not integers")])
    rows = _finite_rows(params, len(ids))
    if params is None:
        problems.append(
            Problem("missing_parameters", "no parameters given: geometry is a placeholder")
        )
    raws = _parse(tok, ids, problems)
    panels: dict[str, Panel] = {}
    tags: dict[str, list[tuple[str, int]]] = {}  # tag -> [(panel, edge)], first use first
    for k, raw in enumerate(raws):
        name = (
            tok.text.decode(raw.name_ids, skip_special_tokens=True).strip() if raw.name_ids else ""
        )
        if not name:
            problems.append(Problem("empty_name", f"panel {k} has no name", raw.start))
            name = f"panel_{k}"
        if name in panels:
            base, j = name, 1
            while f"{base}_{j}" in panels:
                j += 1
            name = f"{base}_{j}"
            problems.append(
                Problem("duplicate_name", f"a second panel {base!r} is renamed {name!r}", raw.start)
            )
        if len(raw.edges) < 3:  # the grammar's minimum: two edges and the closing one
            problems.append(
                Problem(
                    "too_few_edges",
                    f"{name}: {len(raw.edges)} edges (3 at least); the panel is dropped",
                    raw.start,
                )
            )
            continue
        vertices, edges = _build_panel(tok, raw, rows, name, problems)
        translation, rotation = _placement(tok, raw, rows, vertices, name, problems)
        panels[name] = Panel(
            name,
            tuple((float(x), float(y)) for x, y in vertices),
            tuple(edges),
            translation,
            rotation,
            panel_label(name),
        )
        for i, e in enumerate(raw.edges[: len(edges)]):
            if e.tag is not None:
                tags.setdefault(e.tag, []).append((name, i))
    stitches = []
    for tag, sides in tags.items():
        if len(sides) == 1:
            problems.append(
                Problem(
                    "unpaired_tag",
                    f"{tag} is used by one edge only ({sides[0][0]} edge {sides[0][1]})",
                )
            )
            continue
        if len(sides) > 2:
            problems.append(
                Problem(
                    "tag_overused",
                    f"{tag} is used by {len(sides)} edges; the first two are stitched",
                )
            )
        (pa, ea), (pb, eb) = sides[0], sides[1]
        stitches.append(Stitch(StitchSide(pa, ea), StitchSide(pb, eb)))
    if params is None:  # one problem says it all; not one per token
        problems = [p for p in problems if p.code != "missing_parameters" or p.position is None]
    if not panels:
        problems.append(Problem("empty_pattern", "the stream holds no usable panel"))
    order = tuple(panels)
    return Decoded(Pattern(panels, tuple(stitches), order), problems)
