"""The pattern tokenizer's decoder and grammar under hostile input.

Three groups of checks:

- **Fuzzing the decoder**: 10,000 random and mutated token streams (pure random
  ids, random pattern tokens only, mutations of real encodings, broken parameter
  arrays) must decode without raising, to a :class:`~aipparel.tokenizer.Decoded`
  whose pattern survives ``to_spec()`` + ``load_pattern(check=True)``, and never
  with the decoder's catch-all ``internal_error`` (that would be a real bug).
- **Documented repairs**: each problem code of the table in
  :mod:`aipparel.tokenizer.decode` on a stream built to trigger it, with the
  stated repair checked on the decoded pattern.
- **The grammar**: it accepts every real encoding, rejects a bad stream at its
  first bad token, and constrained sampling driven by ``allowed()`` alone gives
  streams the decoder reads with paired stitches and no repairs.

Bases are the demo skirt and two hand-built patterns (always), plus 200
reference patterns when ``../shared/reference`` is present. Known bugs are
``xfail(strict=True)`` with a minimal reproduction (none are left: the regressions they found are fixed).
"""

from __future__ import annotations

import re
import time
import warnings
from collections import Counter
from dataclasses import replace

import numpy as np
import pytest

import aipparel
from aipparel.demo import flared_skirt
from aipparel.pattern import Pattern
from aipparel.pattern.spec import Circle, Cubic, Edge, Panel, Quadratic, Stitch, StitchSide
from aipparel.tokenizer import Decoded, PatternTokenizer, Problem, build_text_tokenizer
from aipparel.tokenizer import decode as decode_module
from aipparel.tokenizer import vocab as V
from aipparel.tokenizer.grammar import PatternGrammar

N_REFERENCE = 200
#: the problem codes of the table in decode.py's docstring (``bad_input`` is raised
#: for ids that are not integers but is not in the table)
DOCUMENTED = frozenset(re.findall(r"^``(\w+)``", decode_module.__doc__, re.M)) | {"bad_input"}

# --------------------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def tok() -> PatternTokenizer:
    return PatternTokenizer(build_text_tokenizer())


@pytest.fixture(scope="module")
def grammar(tok) -> PatternGrammar:
    return PatternGrammar(tok)


def _pocket_pattern() -> Pattern:
    """Two pockets (every edge kind, a name outside the GarmentCodeData classes) stitched
    to each other, plus a triangle with a cubic closing edge."""

    def pocket(name: str, tx: float) -> Panel:
        return Panel(
            name,
            ((0.0, 0.0), (16.0, 0.0), (16.0, 14.0), (8.0, 18.0), (0.0, 14.0)),
            (
                Edge(0, 1, Circle(20.0, False, True)),
                Edge(1, 2, Cubic((0.3, 0.1), (0.7, -0.1))),
                Edge(2, 3, Quadratic((0.5, 0.2))),
                Edge(3, 4),
                Edge(4, 0, Cubic((0.2, -0.05), (0.8, 0.05))),
            ),
            (tx, 90.0, 20.0),
            (10.0, 20.0, 5.0),
        )

    tri = Panel(
        "gusset",
        ((0.0, 0.0), (10.0, 0.0), (5.0, 8.0)),
        (
            Edge(0, 1),
            Edge(1, 2, Circle(12.0, True, False)),
            Edge(2, 0, Cubic((0.3, 0.2), (0.6, 0.1))),
        ),
        (0.0, 60.0, -10.0),
        (0.0, 90.0, 0.0),
    )
    panels = {
        "pocket_left": pocket("pocket_left", -20.0),
        "pocket_right": pocket("pocket_right", 5.0),
    }
    panels["gusset"] = tri
    stitches = tuple(
        Stitch(StitchSide("pocket_left", i), StitchSide("pocket_right", j))
        for i, j in ((1, 4), (3, 3))
    ) + (Stitch(StitchSide("gusset", 0), StitchSide("pocket_left", 0)),)
    return Pattern(panels, stitches)


@pytest.fixture(scope="module")
def hand_built(tok) -> list:
    """Encodings that need no reference data."""
    patterns = [
        flared_skirt(),
        flared_skirt(waist=90, length=35, flare=30, band=6),
        _pocket_pattern(),
    ]
    return [tok.encode(p) for p in patterns]


@pytest.fixture(scope="module")
def skirt(tok):
    return tok.encode(flared_skirt())


@pytest.fixture(scope="module")
def reference_encodings(tok, reference_records) -> list:
    step = max(1, len(reference_records) // N_REFERENCE)
    records = reference_records[::step][:N_REFERENCE]
    return [tok.encode(aipparel.load_pattern(r["specification"])) for r in records]


@pytest.fixture(scope="module")
def bases(request, hand_built) -> list:
    """Hand-built encodings, plus the reference ones when the reference data is present."""
    try:
        ref = request.getfixturevalue("reference_encodings")
    except pytest.skip.Exception:
        ref = []
    return hand_built + ref


# --------------------------------------------------------------------------- stream helpers
#
# A stream is a list of (token id, 8-value row) pairs so that edits keep ids and
# parameters aligned.


def _split(enc) -> list[tuple[int, np.ndarray]]:
    return [(int(i), enc.params[k].copy()) for k, i in enumerate(enc.ids)]


def _join(toks) -> tuple[np.ndarray, np.ndarray]:
    ids = np.asarray([i for i, _ in toks], dtype=np.int64)
    params = np.vstack([r for _, r in toks]) if toks else np.zeros((0, V.N_CHANNELS))
    return ids, params


def _zero() -> np.ndarray:
    return np.zeros(V.N_CHANNELS)


def _where(tok, toks, token: str) -> list[int]:
    i = tok.id(token)
    return [k for k, (t, _) in enumerate(toks) if t == i]


def _panel_spans(tok, toks) -> list[tuple[int, int]]:
    """(index of <panel_start>, index of its <panel_end>) for each panel."""
    starts, ends = _where(tok, toks, V.PANEL_START), _where(tok, toks, V.PANEL_END)
    return list(zip(starts, ends, strict=True))


def _loose_spans(tok, toks) -> list[tuple[int, int]]:
    """Panel spans of a possibly broken stream: each <panel_start> with the next
    <panel_end> before another <panel_start>."""
    spans, start = [], None
    for k, (i, _) in enumerate(toks):
        if i == tok.id(V.PANEL_START):
            start = k
        elif i == tok.id(V.PANEL_END) and start is not None:
            spans.append((start, k))
            start = None
    return spans


def _edges_of(tok, toks, span) -> list[int]:
    """Indices of the edge commands in a panel span."""
    return [k for k in range(*span) if tok.id_tokens.get(toks[k][0]) in V.COMMAND_KIND]


def _tag_positions(tok, toks) -> dict[str, list[int]]:
    out: dict[str, list[int]] = {}
    for k, (i, _) in enumerate(toks):
        t = tok.id_tokens.get(i)
        if t in V.STITCH_TAGS:
            out.setdefault(t, []).append(k)
    return out


def _panel_name(tok, toks, span) -> str:
    move = next(k for k in range(*span) if toks[k][0] == tok.id(V.MOVE))
    return tok.text.decode([toks[k][0] for k in range(span[0] + 1, move)]).strip()


def _edge_at(tok, toks, pos: int) -> tuple[str, int]:
    """(panel name, edge index) of the edge whose command or tag sits at ``pos``."""
    for span in _panel_spans(tok, toks):
        if span[0] < pos < span[1]:
            edges = _edges_of(tok, toks, span)
            return _panel_name(tok, toks, span), max(j for j, k in enumerate(edges) if k <= pos)
    raise AssertionError(f"token {pos} is not inside a panel")


def _codes(decoded: Decoded) -> list[str]:
    return [p.code for p in decoded.problems]


def _stitch_keys(pattern: Pattern) -> set:
    return {s.key() for s in pattern.stitches}


def _key(a: tuple[str, int], b: tuple[str, int]) -> tuple:
    return Stitch(StitchSide(*a), StitchSide(*b)).key()


def _roundtrip(pattern: Pattern) -> Pattern:
    return aipparel.load_pattern(pattern.to_spec(), check=True)


# --------------------------------------------------------------------------- the contract


def _violation(tok, ids, params, seen: Counter | None = None) -> str | None:
    """What is wrong with decoding (ids, params), or None when the contract holds."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # numpy overflow warnings on extreme values
            d = tok.decode(ids, params)
    except Exception as err:  # the decoder must never raise
        return f"decode raised {type(err).__name__}: {err}"
    if not isinstance(d, Decoded) or not isinstance(d.pattern, Pattern):
        return f"decode returned {type(d).__name__} / {type(getattr(d, 'pattern', None)).__name__}"
    for p in d.problems:
        if not isinstance(p, Problem):
            return f"a problem is a {type(p).__name__}"
        if p.code == "internal_error":
            return f"internal_error: {p.message}"
        if p.code not in DOCUMENTED:
            return f"undocumented problem code {p.code!r}"
    if seen is not None:
        seen.update({p.code for p in d.problems})
    try:
        _roundtrip(d.pattern)
    except Exception as err:
        return f"to_spec + load_pattern raised {type(err).__name__}: {err}"
    return None


def _assert_all_hold(tok, cases, family: str) -> Counter:
    """Check every case; the problem codes seen (number of cases reporting each)."""
    failures = []
    seen: Counter = Counter()
    for label, ids, params in cases:
        bad = _violation(tok, ids, params, seen)
        if bad is not None:
            failures.append(f"{label}: {bad}")
    summary = Counter(f.split(":")[0] for f in failures)
    assert not failures, (
        f"{family}: {len(failures)} failures {dict(summary)}; first: {failures[:3]}"
    )
    print(f"\n{family}: {len(cases)} streams, problem codes {dict(seen)}")
    return seen


def _random_params(rng, n: int):
    r = rng.random()
    if r < 0.3:
        return None
    if r < 0.8:
        return rng.normal(size=(n, V.N_CHANNELS)) * 2
    p = rng.normal(size=(n, V.N_CHANNELS))
    p[rng.random(p.shape) < 0.3] = np.nan
    return p


def _length(rng) -> int:
    return int(rng.integers(0, 20)) if rng.random() < 0.2 else int(rng.integers(0, 601))


# --------------------------------------------------------------------------- fuzzing: random


def test_random_ids_over_the_whole_vocabulary(tok):
    rng = np.random.default_rng(101)
    n_vocab = len(tok.text)
    cases = []
    for k in range(2500):
        n = _length(rng)
        ids = rng.integers(0, n_vocab, n)
        if rng.random() < 0.3 and n:  # give the parser a start marker to work from
            ids[0] = tok.id(V.PATTERN_START)
        cases.append((f"random#{k}", ids, _random_params(rng, n)))
    _assert_all_hold(tok, cases, "random ids")


def test_random_pattern_tokens_only(tok):
    rng = np.random.default_rng(202)
    pattern_ids = np.asarray(sorted(tok.token_ids.values()))
    assert len(pattern_ids) == 122
    # weights that make panels with edges likely (commands and tags more than markers)
    w = np.ones(len(pattern_ids))
    for j, i in enumerate(pattern_ids):
        t = tok.id_tokens[int(i)]
        w[j] = 12.0 if t in V.COMMAND_KIND or t == V.MOVE else 3.0 if t in V.STRUCTURE else 0.3
    cases = []
    for k in range(2500):
        n = _length(rng)
        p = w / w.sum() if k % 2 else None
        ids = rng.choice(pattern_ids, size=n, p=p)
        cases.append((f"pattern-tokens#{k}", ids, _random_params(rng, n)))
    _assert_all_hold(tok, cases, "random pattern tokens")


# --------------------------------------------------------------------------- fuzzing: mutations


def _text_ids(tok, rng, n: int) -> list[int]:
    special = set(tok.token_ids.values())
    pool = [i for i in range(len(tok.text)) if i not in special]
    return [int(x) for x in rng.choice(pool, size=n)]


def _mutate(tok, rng, toks: list) -> tuple[str, list]:
    """One structural mutation of a stream; (its name, the new stream)."""
    toks = list(toks)
    n = len(toks)
    n_vocab = len(tok.text)
    pattern_ids = sorted(tok.token_ids.values())
    spans = _loose_spans(tok, toks)
    kind = rng.choice(
        [
            "delete", "insert", "duplicate", "swap", "replace", "truncate", "drop_start",
            "drop_end", "drop_panel_end", "text_between_panels", "no_move", "few_edges",
            "tag_once", "tag_thrice", "garbage_name", "shuffle_panel",
        ]
    )  # fmt: skip
    if kind == "delete" and n:
        for _ in range(int(rng.integers(1, 6))):
            if toks:
                del toks[int(rng.integers(len(toks)))]
    elif kind == "insert":
        for _ in range(int(rng.integers(1, 6))):
            row = rng.normal(size=V.N_CHANNELS) if rng.random() < 0.5 else np.full(8, np.nan)
            toks.insert(int(rng.integers(len(toks) + 1)), (int(rng.integers(n_vocab)), row))
    elif kind == "duplicate" and n:
        a = int(rng.integers(n))
        b = min(n, a + int(rng.integers(1, 31)))
        at = int(rng.integers(len(toks) + 1))
        toks[at:at] = [(i, r.copy()) for i, r in toks[a:b]]
    elif kind == "swap" and n > 1:
        for _ in range(int(rng.integers(1, 4))):
            a, b = rng.integers(n, size=2)
            toks[a], toks[b] = toks[b], toks[a]
    elif kind == "replace" and n:
        for _ in range(int(rng.integers(1, 6))):
            k = int(rng.integers(n))
            toks[k] = (int(rng.choice(pattern_ids)), toks[k][1])
    elif kind == "truncate":
        toks = toks[: int(rng.integers(n + 1))]
    elif kind == "drop_start":
        toks = [t for t in toks if t[0] != tok.id(V.PATTERN_START)]
    elif kind == "drop_end":
        toks = [t for t in toks if t[0] != tok.id(V.PATTERN_END)]
    elif kind == "drop_panel_end" and spans:
        ends = _where(tok, toks, V.PANEL_END)
        drop = set(ends) if rng.random() < 0.3 else {int(rng.choice(ends))}
        toks = [t for k, t in enumerate(toks) if k not in drop]
    elif kind == "text_between_panels" and spans:
        at = spans[int(rng.integers(len(spans)))][1] + 1
        toks[at:at] = [(i, _zero()) for i in _text_ids(tok, rng, int(rng.integers(1, 8)))]
    elif kind == "no_move" and spans:
        moves = _where(tok, toks, V.MOVE) or [0]
        drop = set(moves) if rng.random() < 0.2 else {int(rng.choice(moves))}
        toks = [t for k, t in enumerate(toks) if k not in drop]
    elif kind == "few_edges" and spans:
        span = spans[int(rng.integers(len(spans)))]
        edges = _edges_of(tok, toks, span)
        keep = set(
            rng.choice(edges, size=min(len(edges), int(rng.integers(0, 2))), replace=False).tolist()
        )
        drop = {k + d for k in edges if k not in keep for d in (0, 1)}
        toks = [t for k, t in enumerate(toks) if k not in drop]
    elif kind in ("tag_once", "tag_thrice") and spans:
        tags = {t: ks for t, ks in _tag_positions(tok, toks).items() if len(ks) == 2}
        if tags:
            tag = sorted(tags)[int(rng.integers(len(tags)))]
            if kind == "tag_once":
                k = int(rng.choice(tags[tag]))
                toks[k] = (tok.id(V.STITCH_NULL), toks[k][1])
            else:
                slots = _where(tok, toks, V.STITCH_NULL) + [
                    k for ks in _tag_positions(tok, toks).values() for k in ks
                ]
                slots = [k for k in slots if k not in tags[tag]]
                for k in rng.choice(
                    slots, size=min(len(slots), int(rng.integers(1, 3))), replace=False
                ):
                    toks[int(k)] = (tok.id(tag), toks[int(k)][1])
    elif kind == "garbage_name" and spans:
        span = spans[int(rng.integers(len(spans)))]
        move = next((k for k in range(*span) if toks[k][0] == tok.id(V.MOVE)), span[0] + 1)
        name = [(i, _zero()) for i in _text_ids(tok, rng, int(rng.integers(0, 20)))]
        toks[span[0] + 1 : move] = name
    elif kind == "shuffle_panel" and spans:
        a, b = spans[int(rng.integers(len(spans)))]
        inner = toks[a + 1 : b]
        order = rng.permutation(len(inner))
        toks[a + 1 : b] = [inner[j] for j in order]
    return str(kind), toks


def _pick_base(rng, bases) -> list:
    return _split(bases[int(rng.integers(len(bases)))])


def test_mutated_encodings(tok, bases):
    """Structural mutations (1-3 at once) of real encodings, parameters kept aligned."""
    rng = np.random.default_rng(303)
    cases = []
    for k in range(3000):
        toks = _pick_base(rng, bases)
        names = []
        for _ in range(int(rng.integers(1, 4))):
            name, toks = _mutate(tok, rng, toks)
            names.append(name)
        ids, params = _join(toks)
        if rng.random() < 0.1:
            params = None
        cases.append((f"{'+'.join(names)}#{k}", ids, params))
    seen = _assert_all_hold(tok, cases, "mutated encodings")
    # the mutations reach the repairs they aim at
    assert set(seen) >= {
        "missing_pattern_start", "missing_pattern_end", "text_outside_panel", "text_after_move",
        "unclosed_panel", "empty_name", "panel_without_move", "too_few_edges",
        "panel_not_closed", "edges_after_closing", "missing_tag", "stray_tag", "unpaired_tag",
        "tag_overused", "missing_parameters",
    }, dict(seen)  # fmt: skip


def _broken_params(rng, params: np.ndarray):
    """(name, params) with the parameter array damaged in one way."""
    n = len(params)
    p = params.copy()
    kind = str(
        rng.choice(
            ["nan", "inf", "large", "noise", "none", "short", "long", "transposed", "flat",
             "3d", "few_columns", "many_columns", "list", "strings", "ragged", "object", "empty"]
        )
    )  # fmt: skip
    if kind == "nan":
        p[rng.random(p.shape) < rng.uniform(0.01, 1.0)] = np.nan
    elif kind == "inf":
        p[rng.random(p.shape) < 0.1] = np.inf * rng.choice([-1.0, 1.0])
    elif kind == "large":  # up to 1e5 normalised units: about 25 km, still loadable
        mask = rng.random(p.shape) < 0.1
        p[mask] = rng.choice([-1.0, 1.0], size=mask.sum()) * 10.0 ** rng.uniform(1, 5, mask.sum())
    elif kind == "noise":
        p = p + rng.normal(size=p.shape) * 10.0 ** rng.uniform(-3, 1)
    elif kind == "none":
        p = None
    elif kind == "short":
        p = p[: int(rng.integers(n + 1))]
    elif kind == "long":
        p = np.vstack([p, rng.normal(size=(int(rng.integers(1, 50)), V.N_CHANNELS))])
    elif kind == "transposed":
        p = p.T
    elif kind == "flat":
        p = p.ravel()
    elif kind == "3d":
        p = p[None]
    elif kind == "few_columns":
        p = p[:, : int(rng.integers(0, V.N_CHANNELS))]
    elif kind == "many_columns":
        p = np.hstack([p, rng.normal(size=(n, int(rng.integers(1, 10))))])
    elif kind == "list":
        p = p.tolist()
    elif kind == "strings":
        p = [["x"] * V.N_CHANNELS] * n
    elif kind == "ragged":
        p = [[1.0] * int(rng.integers(1, 9)) for _ in range(n)]
    elif kind == "object":
        p = [None] * n
    elif kind == "empty":
        p = np.zeros((0, 0))
    return kind, p


def test_damaged_parameters(tok, bases):
    rng = np.random.default_rng(404)
    cases = []
    for k in range(1000):
        enc = bases[int(rng.integers(len(bases)))]
        kind, params = _broken_params(rng, enc.params)
        cases.append((f"{kind}#{k}", enc.ids, params))
    _assert_all_hold(tok, cases, "damaged parameters")


def test_extreme_parameters_never_crash(tok, bases):
    """Values from 1e6 to 1e300 normalised units: no crash, no internal_error (the round
    trip is a known bug, see test_extreme_values_round_trip)."""
    rng = np.random.default_rng(505)
    failures = []
    for k in range(1000):
        enc = bases[int(rng.integers(len(bases)))]
        p = enc.params.copy()
        mask = rng.random(p.shape) < rng.uniform(0.01, 0.5)
        p[mask] = rng.choice([-1.0, 1.0], size=mask.sum()) * 10.0 ** rng.uniform(6, 300, mask.sum())
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            d = tok.decode(enc.ids, p)
        if not isinstance(d, Decoded) or not isinstance(d.pattern, Pattern):
            failures.append(f"#{k}: returned {type(d).__name__}")
        elif "internal_error" in _codes(d):
            failures.append(f"#{k}: {d.problems}")
    assert not failures, failures[:3]


# --------------------------------------------------------------------------- known decoder bugs


def test_clean_encodings_decode_without_problems(tok, bases):
    for enc in bases:
        d = tok.decode(enc.ids, enc.params)
        assert d.ok, d.problems
        _roundtrip(d.pattern)


# Regression, fixed: a token id outside the text tokenizer's range (e.g. -100, the usual
# "ignore" label, or -1 padding) reaches tok.is_blank -> text.decode([-1]), which
# raises OverflowError; the catch-all turns the whole stream into an empty pattern
# with internal_error. Fix: in _parse treat ids outside [0, len(tok.text)) as
# unknown tokens (report e.g. bad_input / text_outside_panel and skip them), or
# make PatternTokenizer.is_blank return False for them.
@pytest.mark.parametrize("bad_id", [-1, -100, 2**64])
def test_out_of_range_token_id(tok, skirt, bad_id):
    assert _codes(tok.decode([bad_id])) != ["internal_error"]
    ids = [int(i) for i in skirt.ids]
    d = tok.decode(ids[:-1] + [bad_id] + ids[-1:], np.vstack([skirt.params, _zero()]))
    assert "internal_error" not in _codes(d)
    assert len(d.pattern.panels) == 4


# Regression, fixed: the decoder does not bound what it writes, so large (but finite) regressed
# values give a pattern that to_spec() writes and load_pattern() refuses
# ("value ... is out of range (|x| > 1e9 cm)"): vertices and translations are not
# clamped; the arc fallback Circle(chord * 50) exceeds 1e9 for a chord over 2e7 cm;
# and a curve whose chord is just over the 1e-9 cm degeneracy threshold gets
# relative control coordinates of ~1e10 (not reported as degenerate_curve). Fix:
# clamp decoded coordinates (e.g. to +-1e6 cm) with a problem code, cap the arc
# radius, and make the degeneracy test relative (chord < 1e-6 * control distance).
def _skirt_edit(tok, skirt, edit) -> tuple[np.ndarray, np.ndarray]:
    toks = _split(skirt)
    move = _where(tok, toks, V.MOVE)[0]
    arc, line, curve = move + 1, move + 3, move + 5  # skirt_front: ARC, LINE, CURVE, CLINE
    edit(toks, arc, line, curve)
    return _join(toks)


def _huge_line_end(toks, arc, line, curve):
    toks[line][1][0] = 1e8  # 2.4e9 cm


def _huge_move(toks, arc, line, curve):
    toks[arc - 1][1][0] = 1e8


def _long_straight_arc(toks, arc, line, curve):
    toks[arc][1][0] = 1e6  # a 2.4e7 cm chord...
    toks[arc][1][6:8] = np.nan  # ...and no apex: the fallback radius is chord * 50


def _tiny_chord_curve(toks, arc, line, curve):
    toks[curve][1][0:2] = toks[line][1][0:2]  # the curve ends where it starts...
    toks[curve][1][0] += 3e-10  # ...plus 7e-9 cm


@pytest.mark.parametrize(
    "edit", [_huge_line_end, _huge_move, _long_straight_arc, _tiny_chord_curve]
)
def test_extreme_values_round_trip(tok, skirt, edit):
    ids, params = _skirt_edit(tok, skirt, edit)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        d = tok.decode(ids, params)
    _roundtrip(d.pattern)


def test_moderate_values_round_trip(tok, skirt):
    """The limits of the value clamp: 1e7 normalised units on an end point or MOVE still load."""

    def edit(toks, arc, line, curve):
        toks[line][1][0] = 1e7
        toks[arc - 1][1][0:3] = 1e7

    ids, params = _skirt_edit(tok, skirt, edit)
    _roundtrip(tok.decode(ids, params).pattern)


# Regression, fixed: PatternTokenizer.encode writes a panel name with text.encode(name), so a
# name that spells a special token ("<pattern_end>", "<stitch_tag_3>", "</s>")
# becomes that token: encode() succeeds but the stream ends early / loses the
# panel. Fix: encode names with split_special_tokens=True (fast tokenizers) or
# raise EncodeError when name_ids() contains a special id.
@pytest.mark.parametrize("name", ["<pattern_end>", "<stitch_tag_3>", "</s>"])
def test_panel_name_that_spells_a_special_token(tok, grammar, name):
    from aipparel.tokenizer import EncodeError

    sk = flared_skirt()
    panels = {(name if k == "wb_front" else k): p for k, p in sk.panels.items()}
    panels[name] = replace(panels[name], name=name)

    def side(s):
        return StitchSide(name if s.panel == "wb_front" else s.panel, s.edge)

    pattern = Pattern(panels, tuple(Stitch(side(s.a), side(s.b)) for s in sk.stitches))
    try:
        enc = tok.encode(pattern)
    except EncodeError:
        return  # refusing is a fine answer
    assert grammar.first_error([*enc.ids.tolist(), grammar.eos_id]) is None
    d = tok.decode(enc.ids, enc.params)
    assert d.ok and name in d.pattern.panels, d.problems


# --------------------------------------------------------------------------- documented repairs


@pytest.fixture(scope="module")
def clean(tok, skirt) -> Decoded:
    d = tok.decode(skirt.ids, skirt.params)
    assert d.ok
    return d


def _decode(tok, toks, **kw) -> Decoded:
    ids, params = _join(toks)
    d = tok.decode(ids, kw.get("params", params))
    assert "internal_error" not in _codes(d), d.problems
    _roundtrip(d.pattern)
    return d


def _first_stitch_tag(tok, toks) -> tuple[str, int, int]:
    tag, (p1, p2) = next((t, ks) for t, ks in _tag_positions(tok, toks).items() if len(ks) == 2)
    return tag, p1, p2


def test_missing_pattern_end(tok, skirt, clean):
    toks = _split(skirt)[:-1]
    d = _decode(tok, toks)
    assert _codes(d) == ["missing_pattern_end"]
    assert d.pattern.same_as(clean.pattern)


def test_missing_pattern_start(tok, skirt, clean):
    d = _decode(tok, _split(skirt)[1:])
    assert _codes(d) == ["missing_pattern_start"]
    assert d.pattern.same_as(clean.pattern)


def test_tag_used_once_is_dropped(tok, skirt, clean):
    toks = _split(skirt)
    tag, p1, p2 = _first_stitch_tag(tok, toks)
    lost = _key(_edge_at(tok, toks, p1), _edge_at(tok, toks, p2))
    assert lost in _stitch_keys(clean.pattern)
    toks[p2] = (tok.id(V.STITCH_NULL), toks[p2][1])
    d = _decode(tok, toks)
    assert _codes(d) == ["unpaired_tag"]
    assert tag in d.problems[0].message
    assert _stitch_keys(d.pattern) == _stitch_keys(clean.pattern) - {lost}


def test_tag_used_three_times_stitches_its_first_two(tok, skirt, clean):
    toks = _split(skirt)
    tag, p1, p2 = _first_stitch_tag(tok, toks)
    nulls = _where(tok, toks, V.STITCH_NULL)
    after = next(k for k in nulls if k > p2)
    before = next(k for k in nulls if k < p1)
    # a third use after the pair: the pair stays, nothing else changes
    t3 = list(toks)
    t3[after] = (tok.id(tag), t3[after][1])
    d = _decode(tok, t3)
    assert _codes(d) == ["tag_overused"]
    assert _stitch_keys(d.pattern) == _stitch_keys(clean.pattern)
    # a third use before the pair: that edge and the pair's first edge are stitched
    t3 = list(toks)
    t3[before] = (tok.id(tag), t3[before][1])
    d = _decode(tok, t3)
    assert _codes(d) == ["tag_overused"]
    old = _key(_edge_at(tok, toks, p1), _edge_at(tok, toks, p2))
    new = _key(_edge_at(tok, toks, before), _edge_at(tok, toks, p1))
    assert _stitch_keys(d.pattern) == (_stitch_keys(clean.pattern) - {old}) | {new}
    assert len(d.pattern.stitches) == len(clean.pattern.stitches)


def test_panel_without_move(tok, skirt, clean):
    toks = _split(skirt)
    move = _where(tok, toks, V.MOVE)[-1]
    name, _ = _edge_at(tok, toks, move + 1)
    del toks[move]
    d = _decode(tok, toks)
    assert _codes(d) == ["panel_without_move"]
    panel = d.pattern.panels[name]
    assert panel.rotation == (0.0, 0.0, 0.0)
    assert all(np.isfinite(panel.translation))
    assert panel.vertices == clean.pattern.panels[name].vertices
    assert _stitch_keys(d.pattern) == _stitch_keys(clean.pattern)


@pytest.mark.parametrize(
    "edges",
    [
        [],
        ["<pattern_cmd_CLINE>"],
        ["<pattern_cmd_LINE>"],
        ["<pattern_cmd_LINE>", "<pattern_cmd_CLINE>"],
    ],
)
def test_panel_with_fewer_than_three_edges_is_dropped(tok, skirt, clean, edges):
    """The grammar's minimum is two edges and the closing one; a decoded panel with
    fewer (a 2-vertex panel) would not be drawable or valid."""
    toks = _split(skirt)
    extra = [(tok.id(V.PANEL_START), _zero())]
    extra += [(i, _zero()) for i in tok.name_ids("pocket")]
    extra += [(tok.id(V.MOVE), _zero())]
    for cmd in edges:
        extra += [(tok.id(cmd), _zero()), (tok.id(V.STITCH_NULL), _zero())]
    extra += [(tok.id(V.PANEL_END), _zero())]
    toks[-1:-1] = extra
    d = _decode(tok, toks)
    assert _codes(d) == ["too_few_edges"]
    assert "pocket" not in d.pattern.panels
    assert d.pattern.same_as(clean.pattern)


def test_stitched_panel_with_one_edge_drops_its_stitches(tok, skirt):
    toks = _split(skirt)
    span = _panel_spans(tok, toks)[0]
    name = _panel_name(tok, toks, span)
    edges = _edges_of(tok, toks, span)
    drop = {k + d for k in edges[:-1] for d in (0, 1)}  # keep the closing edge only
    d = _decode(tok, [t for k, t in enumerate(toks) if k not in drop])
    assert "too_few_edges" in _codes(d) and "unpaired_tag" in _codes(d)
    assert name not in d.pattern.panels
    assert all(name not in (s.a.panel, s.b.panel) for s in d.pattern.stitches)


def test_panel_not_closed_gets_a_straight_closing_edge(tok, skirt, clean):
    toks = _split(skirt)
    span = _panel_spans(tok, toks)[0]
    close = _edges_of(tok, toks, span)[-1]
    name, last = _edge_at(tok, toks, close)
    assert tok.id_tokens[toks[close][0]] == "<pattern_cmd_CLINE>"
    prev = clean.pattern.panels[name].vertices[last]
    end = tok.normalise_edge(np.concatenate([np.asarray(prev) / 2, np.zeros(6)]))
    row = _zero()
    row[0:2] = end[0:2]  # a LINE to half way back to vertex 0
    tag = toks[close + 1]
    toks[close] = (tok.id("<pattern_cmd_LINE>"), row)
    d = _decode(tok, toks)
    assert _codes(d) == ["panel_not_closed"]
    panel = d.pattern.panels[name]
    before = clean.pattern.panels[name]
    assert len(panel.edges) == len(before.edges) + 1
    assert panel.edges[-1].kind == "line" and panel.edges[-1].end == 0
    assert panel.edges[-1].start == len(panel.edges) - 1
    assert np.allclose(panel.vertices[-1], np.asarray(prev) / 2)
    assert tag[0] != tok.id(V.STITCH_NULL)  # the former closing edge keeps its stitch
    assert len(d.pattern.stitches) == len(clean.pattern.stitches)
    assert any(
        (name, last) in ((s.a.panel, s.a.edge), (s.b.panel, s.b.edge)) for s in d.pattern.stitches
    )


def test_duplicate_name_is_renamed(tok, skirt, clean):
    toks = _split(skirt)
    spans = _panel_spans(tok, toks)
    names = [_panel_name(tok, toks, span) for span in spans]
    first, last = names[0], names[-1]
    a, _ = spans[-1]
    move = next(k for k in range(a, len(toks)) if toks[k][0] == tok.id(V.MOVE))
    toks[a + 1 : move] = [(i, _zero()) for i in tok.name_ids(first)]
    d = _decode(tok, toks)
    assert _codes(d) == ["duplicate_name"]
    renamed = f"{first}_1"
    assert set(d.pattern.panels) == (set(names) - {last}) | {renamed}
    assert d.pattern.panels[renamed].vertices == clean.pattern.panels[last].vertices
    assert len(d.pattern.stitches) == len(clean.pattern.stitches)
    assert any(renamed in (s.a.panel, s.b.panel) for s in d.pattern.stitches)


def test_nan_parameters_are_missing_parameters(tok, skirt, clean):
    toks = _split(skirt)
    line = _where(tok, toks, V.MOVE)[0] + 3
    toks[line] = (toks[line][0], np.full(V.N_CHANNELS, np.nan))
    d = _decode(tok, toks)
    assert _codes(d) == ["missing_parameters"] and d.problems[0].position == line
    # every value NaN: a problem per value, finite placeholder geometry
    d = _decode(tok, toks, params=np.full(skirt.params.shape, np.nan))
    assert set(_codes(d)) == {"missing_parameters"}
    for panel in d.pattern:
        assert np.all(np.isfinite(panel.vertices)) and np.all(np.isfinite(panel.translation))
    # no parameters at all: one problem, not one per token
    d = tok.decode(skirt.ids)
    assert _codes(d) == ["missing_parameters"] and d.problems[0].position is None
    assert set(d.pattern.panels) == set(clean.pattern.panels)
    assert _stitch_keys(d.pattern) == _stitch_keys(clean.pattern)


def _stray_text(tok):
    return [(i, _zero()) for i in tok.name_ids("hello world")]


def test_text_between_panels_is_ignored(tok, skirt, clean):
    toks = _split(skirt)
    end = _where(tok, toks, V.PANEL_END)[0]
    toks[end + 1 : end + 1] = _stray_text(tok)
    toks[1:1] = _stray_text(tok)
    d = _decode(tok, toks)
    assert _codes(d) == ["text_outside_panel"]  # reported once
    assert d.pattern.same_as(clean.pattern)


def test_other_documented_repairs(tok, skirt, clean):
    """The remaining codes of the table, each on one small edit."""
    base = _split(skirt)
    move = _where(tok, base, V.MOVE)[0]
    span = _panel_spans(tok, base)[0]
    close = _edges_of(tok, base, span)[-1]
    line_cmd = tok.id("<pattern_cmd_LINE>")

    def edit(f):
        toks = [(i, r.copy()) for i, r in base]
        f(toks)
        return _decode(tok, toks)

    # text after MOVE: ignored
    d = edit(lambda t: t.__setitem__(slice(move + 1, move + 1), _stray_text(tok)))
    assert set(_codes(d)) == {"text_after_move"} and d.pattern.same_as(clean.pattern)
    # a second MOVE: ignored
    d = edit(lambda t: t.insert(move + 3, (tok.id(V.MOVE), _zero())))
    assert _codes(d) == ["text_after_move"] and d.pattern.same_as(clean.pattern)
    # <panel_end> dropped: the next <panel_start> closes the panel
    d = edit(lambda t: t.__delitem__(span[1]))
    assert _codes(d) == ["unclosed_panel"] and d.pattern.same_as(clean.pattern)
    # no name: panel_<k>
    d = edit(lambda t: t.__delitem__(slice(span[0] + 1, move)))
    assert _codes(d) == ["empty_name"] and "panel_0" in d.pattern.panels
    # an edge after the closing command: dropped
    d = edit(
        lambda t: t.__setitem__(
            slice(close + 2, close + 2), [(line_cmd, _zero()), (tok.id(V.STITCH_NULL), _zero())]
        )
    )
    assert _codes(d) == ["edges_after_closing", "stray_tag"] and d.pattern.same_as(clean.pattern)
    # a stitch tag not after an edge command: ignored
    d = edit(lambda t: t.insert(move + 1, (tok.id(V.STITCH_TAGS[0]), _zero())))
    assert _codes(d) == ["stray_tag"] and d.pattern.same_as(clean.pattern)
    # an edge without its tag: unstitched (its partner's tag is then unpaired)
    tag, p1, p2 = _first_stitch_tag(tok, base)
    d = edit(lambda t: t.__delitem__(p1))
    assert _codes(d) == ["missing_tag", "unpaired_tag"]
    assert len(d.pattern.stitches) == len(clean.pattern.stitches) - 1
    # a zero quaternion: no rotation
    d = edit(lambda t: t[move][1].__setitem__(slice(3, 7), 0.0))
    assert _codes(d) == ["bad_rotation"]
    name = _edge_at(tok, base, move + 1)[0]
    assert d.pattern.panels[name].rotation == (0.0, 0.0, 0.0)

    # a curve of zero length: nearly straight
    def zero_curve(t):
        t[move + 5][1][0:2] = t[move + 3][1][0:2]  # CURVE ends where the LINE ended

    d = edit(zero_curve)
    assert "degenerate_curve" in _codes(d)

    # an arc whose apex lies on its chord (at its mid-point): nearly straight
    def flat_arc(t):
        end = tok.denormalise_edge(t[move + 1][1])[0:2]  # the arc runs from (0, 0) to here
        t[move + 1][1][6:8] = tok.normalise_edge(np.tile(end / 2, 4))[6:8]

    d = edit(flat_arc)
    assert _codes(d) == ["degenerate_curve"]
    arc = d.pattern.panels[name].edges[0].curvature
    assert (
        isinstance(arc, Circle)
        and arc.radius > 10 * clean.pattern.panels[name].edges[0].curvature.radius
    )


def test_non_integer_ids_are_bad_input(tok):
    for ids in (None, ["a"], [1.5, float("nan")], [[1, 2]]):
        d = tok.decode(ids)
        assert isinstance(d, Decoded) and isinstance(d.pattern, Pattern)
        assert "bad_input" in _codes(d) and not d.pattern.panels


# --------------------------------------------------------------------------- the grammar


def _with_eos(grammar, ids) -> list[int]:
    return [int(i) for i in ids] + [grammar.eos_id]


def test_grammar_accepts_every_encoding(tok, grammar, hand_built):
    for enc in hand_built:
        assert grammar.first_error(_with_eos(grammar, enc.ids)) is None


def test_grammar_accepts_every_reference_encoding(tok, grammar, reference_encodings):
    assert len(reference_encodings) == N_REFERENCE
    bad = [
        k
        for k, enc in enumerate(reference_encodings)
        if grammar.first_error(_with_eos(grammar, enc.ids)) is not None
    ]
    assert not bad, f"rejected reference encodings: {bad[:10]}"
    # and the reference encodings decode cleanly and round-trip
    for enc in reference_encodings[:50]:
        d = tok.decode(enc.ids, enc.params)
        assert d.ok, d.problems
        _roundtrip(d.pattern)


def _first_bad_cases(tok, grammar, toks):
    """(case name, ids, index of the first token the grammar must reject)."""
    ids = [i for i, _ in toks]
    t = tok.id
    move = ids.index(t(V.MOVE))
    spans = _panel_spans(tok, toks)
    edges = _edges_of(tok, toks, spans[0])
    tags = _tag_positions(tok, toks)
    tag, (p1, p2) = min(((k, v) for k, v in tags.items() if len(v) == 2), key=lambda kv: kv[1][1])
    slots = [
        k
        for k in range(p2 + 1, len(ids))
        if tok.id_tokens.get(ids[k]) in (V.STITCH_NULL, *V.STITCH_TAGS)
    ]
    # the first <panel_end> after which a tag is still open
    state = grammar.start()
    open_end = None
    for k, i in enumerate(ids):
        assert state.advance(i)
        if i == t(V.PANEL_END) and state.open_tags > 0:
            open_end = k
            break
    text = tok.name_ids("hello")[0]
    yield (
        "closing command as the first edge",
        ids[: move + 1] + [t("<pattern_cmd_CLINE>")] + ids[move + 2 :],
        move + 1,
    )
    yield (
        "closing command as the second edge",
        ids[: move + 3] + [t("<pattern_cmd_CARC>")] + ids[move + 4 :],
        move + 3,
    )
    if slots:
        after = slots[0]
        yield "third use of a tag", ids[:after] + [t(tag)] + ids[after + 1 :], after
    if open_end is not None:
        yield (
            "<pattern_end> while a tag is open",
            ids[: open_end + 1] + [t(V.PATTERN_END)],
            open_end + 1,
        )
    yield (
        "command after a command (missing tag)",
        ids[: edges[1] + 1] + ids[edges[1] + 2 :],
        edges[1] + 1,
    )
    yield (
        "<panel_end> after a non-closing edge",
        ids[: edges[1] + 2] + [t(V.PANEL_END)],
        edges[1] + 2,
    )
    yield "name token after MOVE", ids[: move + 1] + [text] + ids[move + 1 :], move + 1
    yield (
        "tag directly after MOVE",
        ids[: move + 1] + [t(V.STITCH_NULL)] + ids[move + 1 :],
        move + 1,
    )
    yield "MOVE with no name", ids[:2] + ids[move:], 2
    yield "text before <pattern_start>", [text] + ids, 0
    yield "no <pattern_start>", ids[1:], 0
    yield "<pattern_end> right after <pattern_start>", ids[:1] + [t(V.PATTERN_END)], 1
    yield (
        "an edge after the closing tag",
        ids[: edges[-1] + 2] + [t("<pattern_cmd_LINE>")] + ids[edges[-1] + 2 :],
        edges[-1] + 2,
    )
    yield "a second <pattern_start>", ids[:1] + ids[:1] + ids[1:], 1
    yield "token id -1", ids[:5] + [-1] + ids[5:], 5
    yield "token id = vocab size", ids[:5] + [grammar.vocab_size] + ids[5:], 5
    yield "bos token in a name", ids[:2] + [tok.text.bos_token_id] + ids[2:], 2
    name_len = grammar.max_name_tokens
    yield (
        "name longer than max_name_tokens",
        ids[:2] + [text] * (name_len + 1) + ids[move:],
        2 + name_len,
    )
    for extra in (t(V.PANEL_START), text, t(V.STITCH_NULL), t(V.PATTERN_END)):
        yield f"token {extra} after <pattern_end>", ids + [extra], len(ids)
    yield "token after eos", ids + [grammar.eos_id, text], len(ids) + 1


def test_grammar_rejects_at_the_first_bad_token(tok, grammar, hand_built):
    seen = 0
    for enc in hand_built:
        for name, ids, index in _first_bad_cases(tok, grammar, _split(enc)):
            assert grammar.first_error(ids) == index, name
            seen += 1
    assert seen >= 3 * 20


def test_grammar_rejects_reference_mutations_at_the_first_bad_token(
    tok, grammar, reference_encodings
):
    for enc in reference_encodings[:40]:
        for name, ids, index in _first_bad_cases(tok, grammar, _split(enc)):
            assert grammar.first_error(ids) == index, name


def test_grammar_prompt_and_eos(tok, grammar, skirt):
    ids = [int(i) for i in skirt.ids]
    text = tok.name_ids("make a skirt")
    assert grammar.first_error(text + ids + [grammar.eos_id], in_prompt=True) is None
    assert grammar.first_error(text + ids, in_prompt=False) == 0
    assert grammar.first_error(ids + [grammar.eos_id] * 3) is None  # eos padding


def test_grammar_max_edges(tok, grammar):
    """After max_edges - 1 edges only a closing command may follow."""
    t = tok.id
    ids = [t(V.PATTERN_START), t(V.PANEL_START), *tok.name_ids("p"), t(V.MOVE)]
    for _ in range(grammar.max_edges - 1):
        ids += [t("<pattern_cmd_LINE>"), t(V.STITCH_NULL)]
    assert grammar.first_error(ids + [t("<pattern_cmd_LINE>")]) == len(ids)
    ok = ids + [t("<pattern_cmd_CLINE>"), t(V.STITCH_NULL), t(V.PANEL_END), t(V.PATTERN_END)]
    assert grammar.first_error(ok) is None


def test_allowed_is_a_boolean_vocabulary_mask(tok, grammar, skirt):
    state = grammar.start()
    for i in [*skirt.ids.tolist(), grammar.eos_id]:
        allowed = state.allowed()
        assert isinstance(allowed, np.ndarray) and allowed.dtype == np.bool_
        assert allowed.shape == (len(tok.text),) == (grammar.vocab_size,)
        assert allowed[i]
        assert state.allowed_ids() == np.flatnonzero(allowed).tolist()
        # a forbidden token is refused and leaves the state as it was
        forbidden = int(np.flatnonzero(~allowed)[0])
        before = (
            state.state,
            len(state.name),
            state.edges,
            state.open_tags,
            state.allowed().copy(),
        )
        assert not state.advance(forbidden)
        after = (state.state, len(state.name), state.edges, state.open_tags, state.allowed())
        assert before[:4] == after[:4] and np.array_equal(before[4], after[4])
        assert state.advance(i)
    assert state.done


def _sample_stream(grammar, rng, weights, cap: int = 3000) -> tuple[list[int], bool]:
    """Sample among the allowed ids only, with fixed per-token weights."""
    state = grammar.start()
    out: list[int] = []
    for _ in range(cap):
        w = np.where(state.allowed(), weights, 0.0)
        c = np.cumsum(w)
        i = int(np.searchsorted(c, rng.random() * c[-1], side="right"))
        assert state.advance(i)
        out.append(i)
        if state.done and i == grammar.eos_id:
            return out, True
    return out, False


#: grammar gaps (fixed): the grammar does not keep panel names unique or non-blank
NAME_GAPS = {"duplicate_name", "empty_name"}


def test_grammar_constrained_sampling_decodes_cleanly(tok, grammar):
    """Streams sampled among allowed() ids (biased towards structure tokens so they end)
    decode with every panel kept, every tag paired, and no repair but missing values."""
    rng = np.random.default_rng(606)
    weights = np.ones(grammar.vocab_size)
    for i in tok.token_ids.values():
        weights[i] = 20.0
    weights[tok.id(V.MOVE)] = 300.0
    weights[tok.id(V.PATTERN_END)] = 200.0
    weights[tok.id(V.STITCH_NULL)] = 40.0
    panel_start, null = tok.id(V.PANEL_START), tok.id(V.STITCH_NULL)
    seen = Counter()
    for k in range(60):
        ids, done = _sample_stream(grammar, rng, weights)
        assert done, f"stream {k} did not end within 3000 tokens"
        assert ids[-1] == grammar.eos_id and grammar.first_error(ids) is None
        d = tok.decode(ids)
        codes = set(_codes(d))
        seen.update(codes)
        assert codes <= {"missing_parameters"} | NAME_GAPS, d.problems
        assert len(d.pattern.panels) == ids.count(panel_start)
        tag_uses = Counter(i for i in ids if tok.id_tokens.get(i) in V.STITCH_TAGS)
        assert all(n == 2 for n in tag_uses.values())
        assert len(d.pattern.stitches) == len(tag_uses)
        n_edges = sum(tok.id_tokens.get(i) in V.COMMAND_KIND for i in ids)
        assert sum(len(p.edges) for p in d.pattern) == n_edges
        assert ids.count(null) + 2 * len(tag_uses) == n_edges
        _roundtrip(d.pattern)
    print(f"\nconstrained sampling: problem codes seen {dict(seen)}")


# Regression, fixed: NAME accepts any ordinary text, so constrained decoding can
# emit two panels with the same name (decoded as duplicate_name, renamed) or a name
# of whitespace tokens only (empty_name, renamed panel_<k>). Fix: track the names
# of finished panels in GrammarState (e.g. a trie over their token ids) to forbid
# MOVE after a complete duplicate, and exclude blank tokens from "name_first".
def _named_panel(tok, name_ids: list[int]) -> list[int]:
    t = tok.id
    ids = [t(V.PANEL_START), *name_ids, t(V.MOVE)]
    for cmd in ("<pattern_cmd_LINE>", "<pattern_cmd_LINE>", "<pattern_cmd_CLINE>"):
        ids += [t(cmd), t(V.STITCH_NULL)]
    return ids + [t(V.PANEL_END)]


@pytest.mark.parametrize("second", ["same", "blank"])
def test_grammar_accepted_names_decode_without_repair(tok, grammar, second):
    first = tok.name_ids("pocket")
    other = first if second == "same" else tok.name_ids(" ")
    assert other and all(tok.is_blank(i) for i in other) == (second == "blank")
    ids = [tok.id(V.PATTERN_START), *_named_panel(tok, first), *_named_panel(tok, other)]
    ids += [tok.id(V.PATTERN_END), grammar.eos_id]
    if grammar.first_error(ids) is not None:
        return  # refusing the stream is the fix
    d = tok.decode(ids)
    assert set(_codes(d)) <= {"missing_parameters"}, d.problems


def test_grammar_step_speed(tok, grammar, bases):
    """Microseconds per allowed() + advance() step, printed (not asserted)."""
    streams = [_with_eos(grammar, enc.ids) for enc in bases[:60]]
    steps = sum(len(s) for s in streams)
    t0 = time.perf_counter()
    for ids in streams:
        state = grammar.start()
        for i in ids:
            state.allowed()
            state.advance(i)
        assert state.done
    us = (time.perf_counter() - t0) / steps * 1e6
    print(f"\ngrammar: {us:.2f} us per allowed()+advance() step over {steps} steps")


def test_an_empty_pattern_is_a_problem(tok):
    d = _decode(tok, [(tok.id(V.PATTERN_START), _zero()), (tok.id(V.PATTERN_END), _zero())])
    assert _codes(d) == ["empty_pattern"] and not d.pattern.panels
