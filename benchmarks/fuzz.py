"""Fuzz every public entry point with broken specifications and token streams.

Specifications are GarmentCode's four example patterns mutated as an attacker
would: keys deleted, values of the wrong type, NaN / inf / huge numbers, huge
integer literals, empty lists, duplicated JSON keys, panel names that are not
UTF-8 or hold a lone surrogate, stitches naming missing panels or edges,
degenerate and self-intersecting panels, odd rotations, deep nesting, truncated
JSON, and now and then a very large file. Token streams are random sequences of
pattern and text tokens, and real encodings with tokens dropped, repeated or
swapped, with values that are sometimes NaN or huge.

Each case runs in a worker process, every entry point under a time limit
(``--timeout``, a hang) and a memory watch (``--memory-mb`` of growth, a
blow-up); a worker that dies or stops answering is replaced. A *clean error* is
a documented one (``SpecError``, ``EncodeError``); any other exception is a
*crash*.

    python benchmarks/fuzz.py --specs 10000 --streams 10000      # the full run
    python benchmarks/fuzz.py --specs 200 --streams 200 --seed 1 # what CI runs

The examples come from ``../shared/reference/garmentcode/examples`` (or
``--examples DIR``). The last line printed is one JSON object: per entry point
the counts of ``ok``, ``clean_error``, ``crash``, ``hang`` and ``memory``, and
the first crashes with their case.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import multiprocessing as mp
import os
import random
import resource
import signal
import sys
import tempfile
import time
import traceback
from pathlib import Path

HERE = Path(__file__).resolve().parent
DEFAULT_EXAMPLES = HERE.parents[1] / "shared" / "reference" / "garmentcode" / "examples"

# --------------------------------------------------------------------------- mutations


def _paths(obj, prefix=()):
    """Every (path, value) in a JSON value."""
    yield prefix, obj
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _paths(v, (*prefix, i))


def _get(obj, path):
    for p in path:
        obj = obj[p]
    return obj


def _odd_value(rng: random.Random):
    return rng.choice(
        [None, "x", "", [], {}, True, -1, 0, 1e308, -1e308, float("nan"), float("inf"),
         [1, 2], [[0, 0]], {"a": 1}, 10**30, "1e999", [float("nan")] * 2]
    )  # fmt: skip


def _panels(spec):
    body = spec.get("pattern") if isinstance(spec, dict) else None
    panels = body.get("panels") if isinstance(body, dict) else None
    return panels if isinstance(panels, dict) else {}


def mutate(spec: dict, rng: random.Random) -> bytes:
    """One broken file (bytes) made from ``spec``."""
    spec = copy.deepcopy(spec)
    raw_tail = None  # a mutation that needs to edit the text itself
    for _ in range(rng.randint(1, 3)):
        kind = rng.choice(
            ["delete", "retype", "nonfinite", "huge", "empty", "stitch", "degenerate",
             "selfcross", "rotation", "dupkey", "badname", "surrogate", "truncate",
             "huge_int", "nesting", "many_vertices", "many_panels", "curvature"]
        )  # fmt: skip
        everything = list(_paths(spec))
        panels = _panels(spec)
        names = list(panels) if isinstance(panels, dict) else []
        if kind == "delete" and len(everything) > 1:
            path, _ = rng.choice(everything[1:])
            parent = _get(spec, path[:-1])
            try:
                del parent[path[-1]]
            except (KeyError, IndexError, TypeError):
                pass
        elif kind == "retype" and len(everything) > 1:
            path, _ = rng.choice(everything[1:])
            _get(spec, path[:-1])[path[-1]] = _odd_value(rng)
        elif kind in ("nonfinite", "huge"):
            nums = [(p, v) for p, v in everything if isinstance(v, (int, float)) and p]
            if nums:
                path, _ = rng.choice(nums)
                value = rng.choice([float("nan"), float("inf"), -float("inf")])
                if kind == "huge":
                    value = rng.choice([1e300, -1e300, 1e15, 2**63, 1e-300])
                _get(spec, path[:-1])[path[-1]] = value
        elif kind == "empty":
            lists = [(p, v) for p, v in everything if isinstance(v, (list, dict)) and p]
            if lists:
                path, v = rng.choice(lists)
                _get(spec, path[:-1])[path[-1]] = [] if isinstance(v, list) else {}
        elif kind == "stitch":
            body = spec.get("pattern") if isinstance(spec, dict) else None
            st = body.get("stitches") if isinstance(body, dict) else None
            if isinstance(st, list) and st and isinstance(st[0], list):
                s = rng.choice(st)
                side = rng.choice(s) if s else None
                if isinstance(side, dict):
                    if rng.random() < 0.5:
                        side["panel"] = rng.choice(["nowhere", "", names[0] if names else "x"])
                    else:
                        side["edge"] = rng.choice([-1, 999, 1.5, "0", None])
        elif kind in ("degenerate", "selfcross", "rotation", "curvature") and names:
            p = panels[rng.choice(names)]
            if not isinstance(p, dict):
                continue
            vs = p.get("vertices")
            if kind == "degenerate" and isinstance(vs, list) and vs:
                k = rng.choice([len(vs), 2, 1])
                p["vertices"] = [copy.deepcopy(vs[0])] * max(k, 1)
            elif kind == "selfcross" and isinstance(vs, list) and len(vs) >= 4:
                vs[1], vs[2] = vs[2], vs[1]
            elif kind == "rotation":
                p["rotation"] = rng.choice([[90, 90, 90], [1e9, 0, 0], [float("nan")] * 3, [0, 0]])
            elif kind == "curvature":
                es = p.get("edges")
                if isinstance(es, list) and es and isinstance(es[0], dict):
                    e = rng.choice(es)
                    e["curvature"] = rng.choice(
                        [{"type": "circle", "params": [1e-9, 0, 0]},
                         {"type": "circle", "params": [1e9, 1, 1]},
                         {"type": "quadratic", "params": [[1e200, 1e200]]},
                         {"type": "cubic", "params": [[0, 0]]},
                         {"type": "spline", "params": []}, [0.5, 0.5]]
                    )  # fmt: skip
        elif kind == "dupkey" and names:
            raw_tail = ("dupkey", rng.choice(names))
        elif kind == "badname" and names:
            raw_tail = ("badname", rng.choice(names))
        elif kind == "surrogate" and names:
            old = rng.choice(names)
            panels["\ud800" + old] = panels.pop(old)
        elif kind == "truncate":
            raw_tail = ("truncate", rng.random())
        elif kind == "huge_int":
            raw_tail = ("huge_int", rng.choice([400, 5000, 100_000]))
        elif kind == "nesting":
            raw_tail = ("nesting", rng.choice([200, 5000, 100_000]))
        elif kind == "many_vertices" and names and rng.random() < 0.05:
            p = panels[rng.choice(names)]
            if isinstance(p, dict):
                n = rng.choice([4_000, 20_000, 300_000])
                p["vertices"] = [[math.cos(i / n * 6.283) * 30, math.sin(i / n * 6.283) * 30]
                                 for i in range(n)]  # fmt: skip
                p["edges"] = [{"endpoints": [i, (i + 1) % n]} for i in range(n)]
        elif kind == "many_panels" and names and rng.random() < 0.05:
            base = panels[names[0]]
            for i in range(rng.choice([2_000, 20_000])):
                panels[f"copy_{i}"] = copy.deepcopy(base)
    try:
        text = json.dumps(spec, allow_nan=True)
    except (TypeError, ValueError):
        text = "{}"
    data = text.encode("utf-8", "surrogatepass")
    if raw_tail is None:
        return data
    kind, arg = raw_tail
    if kind == "dupkey":
        key = json.dumps(arg).encode()
        i = data.find(key + b":")
        if i >= 0:
            data = data[:i] + key + b': {"vertices": [], "edges": []}, ' + data[i:]
    elif kind == "badname":
        key = json.dumps(arg).encode()
        data = data.replace(key, b'"\xff\xfe' + key[1:], 1)
    elif kind == "truncate":
        data = data[: int(len(data) * arg)]
    elif kind == "huge_int":
        data = data.replace(b"0.0", b"1" * arg, 1) if b"0.0" in data else b"1" * arg
    elif kind == "nesting":
        data = b'{"pattern": ' + b"[" * arg + b"]" * arg + b"}"
    return data


def token_stream(tok, real: list, rng: random.Random):
    """(ids, params): random, or a real encoding mutated."""
    import numpy as np

    vocab = len(tok.text)
    pattern_ids = [tok.id(t) for t in tok.token_ids]
    if real and rng.random() < 0.6:
        ids, params = real[rng.randrange(len(real))]
        ids, params = list(ids), [np.array(p) for p in params]
        for _ in range(rng.randint(1, 8)):
            if not ids:
                break
            k = rng.randrange(len(ids))
            op = rng.choice(["drop", "dup", "swap", "replace", "cut", "value"])
            if op == "drop":
                del ids[k], params[k]
            elif op == "dup":
                ids.insert(k, ids[k])
                params.insert(k, params[k].copy())
            elif op == "swap" and len(ids) > 1:
                j = rng.randrange(len(ids))
                ids[k], ids[j] = ids[j], ids[k]
                params[k], params[j] = params[j], params[k]
            elif op == "replace":
                ids[k] = rng.choice(pattern_ids) if rng.random() < 0.8 else rng.randrange(vocab)
            elif op == "cut":
                ids, params = ids[:k], params[:k]
            else:
                params[k] = np.full(8, rng.choice([np.nan, np.inf, 1e30, -1e30, 0.0]))
        return ids, params
    n = rng.randint(0, 400)
    ids = [
        rng.choice(pattern_ids) if rng.random() < 0.7 else rng.randrange(vocab) for _ in range(n)
    ]
    params = [np.array([rng.gauss(0, 3) for _ in range(8)]) for _ in range(n)]
    return ids, params


# --------------------------------------------------------------------------- the worker

OUTCOMES = ("ok", "clean_error", "crash", "hang", "memory")


class _Hang(Exception):
    pass


def _alarm(signum, frame):
    raise _Hang()


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _worker(conn, timeout: float, hard_mb: int) -> None:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    try:
        resource.setrlimit(resource.RLIMIT_AS, (hard_mb * 2**20, hard_mb * 2**20))
    except (ValueError, OSError):
        pass
    import numpy as np

    from aipparel.pattern.errors import SpecError
    from aipparel.pattern.render import build_scene, render_file
    from aipparel.pattern.spec import load_pattern
    from aipparel.pattern.validate import validate
    from aipparel.tokenizer import PatternTokenizer, build_text_tokenizer
    from aipparel.tokenizer.commands import EncodeError

    clean = (SpecError, EncodeError)
    tok = PatternTokenizer(build_text_tokenizer())
    signal.signal(signal.SIGALRM, _alarm)
    tmp = Path(tempfile.mkdtemp(prefix="fuzz-"))

    def call(results, name, fn):
        start = _rss_mb()
        signal.setitimer(signal.ITIMER_REAL, timeout)
        try:
            value = fn()
            outcome = "ok"
        except _Hang:
            value, outcome = None, "hang"
        except MemoryError:
            value, outcome = None, "memory"
        except clean:
            value, outcome = None, "clean_error"
        except Exception as err:  # noqa: BLE001 - a crash is what we count
            value, outcome = None, "crash"
            frame = traceback.extract_tb(err.__traceback__)[-1]
            results.setdefault("crashes", []).append(
                f"{name}: {type(err).__name__}: {str(err)[:160]} "
                f"({Path(frame.filename).name}:{frame.lineno})"
            )
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
        if outcome == "ok" and _rss_mb() - start > results["limit_mb"]:
            outcome = "memory"
        results[name] = outcome
        return value

    def pattern_points(results, p, tag, png: bool):
        call(results, f"{tag}validate", lambda: validate(p))
        for view in ("flat", "front", "back"):
            call(
                results,
                f"{tag}render_{view}",
                lambda v=view: build_scene(p, v, names=True, stitches=True),
            )
        call(results, f"{tag}render_svg", lambda: render_file(p, tmp / "x.svg", names=True))
        if png:
            call(results, f"{tag}render_png", lambda: render_file(p, tmp / "x.png", width=300))
        call(results, f"{tag}encode", lambda: tok.encode(p))

    while True:
        try:
            msg = conn.recv()
        except EOFError:
            return
        kind, payload, limit_mb, extra = msg
        results: dict = {"limit_mb": limit_mb}
        if kind == "spec":
            f = tmp / "case.json"
            f.write_bytes(payload)
            p = call(results, "load", lambda f=f: load_pattern(f))
            q = call(results, "load_unchecked", lambda f=f: load_pattern(f, check=False))
            if q is not None:
                pattern_points(results, q, "unchecked_", png=False)
            if p is not None:
                pattern_points(results, p, "", png=extra)
                if extra:
                    from aipparel.pattern.export import export_pattern

                    for fmt in ("dxf", "svg", "glb"):
                        call(
                            results,
                            f"export_{fmt}",
                            lambda x=fmt, p=p: export_pattern(p, tmp / f"x.{x}"),
                        )
        else:
            ids, params = payload
            d = call(
                results,
                "decode",
                lambda ids=ids, params=params: tok.decode(
                    np.asarray(ids, dtype=np.int64),
                    np.asarray(params, dtype=np.float32).reshape(-1, 8),
                ),
            )
            call(
                results,
                "decode_text",
                lambda ids=ids: tok.decode_text(tok.to_text(np.asarray(ids, dtype=np.int64))),
            )
            if d is not None and d.pattern.panels:
                pattern_points(results, d.pattern, "decoded_", png=extra)
        results.pop("limit_mb")
        conn.send(results)


class Pool:
    """One worker process, replaced when it dies or hangs."""

    def __init__(self, timeout: float, hard_mb: int):
        self.timeout, self.hard_mb = timeout, hard_mb
        self.ctx = mp.get_context("fork")
        self._start()

    def _start(self):
        self.conn, child = self.ctx.Pipe()
        self.proc = self.ctx.Process(
            target=_worker, args=(child, self.timeout, self.hard_mb), daemon=True
        )
        self.proc.start()

    def run(self, msg, budget: float) -> dict | None:
        """The worker's results, or None when it died or did not answer in ``budget`` s."""
        self.conn.send(msg)
        if self.conn.poll(budget):
            try:
                return self.conn.recv()
            except EOFError:
                pass
        self.proc.kill()
        self.proc.join()
        self._start()
        return None


def _keep(folder: Path, kind: str, i: int, payload) -> None:
    """Write a bad case where it can be replayed."""
    folder.mkdir(parents=True, exist_ok=True)
    if kind == "spec":
        (folder / f"spec-{i}.json").write_bytes(payload)
    else:
        ids, params = payload
        case = {"ids": [int(t) for t in ids], "params": [list(map(float, r)) for r in params]}
        (folder / f"stream-{i}.json").write_text(json.dumps(case))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--specs", type=int, default=200)
    ap.add_argument("--streams", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=10.0, help="seconds per entry point")
    ap.add_argument(
        "--memory-mb", type=int, default=1024, help="growth per case that counts as a blow-up"
    )
    ap.add_argument("--examples", type=Path, default=DEFAULT_EXAMPLES)
    ap.add_argument(
        "--every", type=int, default=20, help="PNG render and exports on every k-th case"
    )
    ap.add_argument(
        "--save-crashes",
        type=Path,
        default=None,
        help="keep each case that crashed, hung or blew up here",
    )
    args = ap.parse_args()
    files = sorted(args.examples.glob("*.json")) if args.examples.is_dir() else []
    if not files:
        print(json.dumps({"skipped": f"no example patterns in {args.examples}"}))
        return
    examples = [json.loads(f.read_text()) for f in files]
    rng = random.Random(args.seed)
    from aipparel.pattern.spec import load_pattern
    from aipparel.tokenizer import PatternTokenizer, build_text_tokenizer

    tok = PatternTokenizer(build_text_tokenizer())
    real = []
    for f in files:
        enc = tok.encode(load_pattern(f))
        real.append((list(enc.ids), [list(map(float, r)) for r in enc.params]))
    pool = Pool(args.timeout, hard_mb=args.memory_mb + 3072)
    counts: dict[str, dict[str, int]] = {}
    crashes: list[str] = []
    lost = {"spec": 0, "stream": 0}
    t0 = time.time()
    cases = [("spec", i) for i in range(args.specs)] + [("stream", i) for i in range(args.streams)]
    for n, (kind, i) in enumerate(cases):
        extra = i % args.every == 0
        if kind == "spec":
            payload = mutate(examples[rng.randrange(len(examples))], rng)
        else:
            payload = token_stream(tok, real, rng)
        got = pool.run((kind, payload, args.memory_mb, extra), budget=args.timeout * 20 + 30)
        bad = got is None or any(
            v in ("hang", "memory") for v in got.values() if isinstance(v, str)
        )
        if (bad or (got and got.get("crashes"))) and args.save_crashes is not None:
            _keep(args.save_crashes, kind, i, payload)
        if got is None:
            lost[kind] += 1
            name = f"{kind}_worker"
            counts.setdefault(name, dict.fromkeys(OUTCOMES, 0))["hang"] += 1
            continue
        found = got.pop("crashes", [])
        for c in found:
            if len(crashes) < 40:
                crashes.append(f"{kind} {i}: {c}")
        for name, outcome in got.items():
            counts.setdefault(name, dict.fromkeys(OUTCOMES, 0))[outcome] += 1
        if (n + 1) % 100 == 0:
            bad = sum(v["crash"] + v["hang"] + v["memory"] for v in counts.values())
            print(f"{n + 1}/{len(cases)} cases, {bad} bad outcomes, {time.time() - t0:.0f} s",
                  file=sys.stderr, flush=True)  # fmt: skip
    totals = dict.fromkeys(OUTCOMES, 0)
    for v in counts.values():
        for k in OUTCOMES:
            totals[k] += v[k]
    print(json.dumps({
        "specs": args.specs, "streams": args.streams, "seed": args.seed,
        "timeout_s": args.timeout, "memory_mb": args.memory_mb,
        "seconds": round(time.time() - t0, 1), "totals": totals,
        "workers_lost": lost, "per_entry": counts, "crashes": crashes,
    }))  # fmt: skip


if __name__ == "__main__":
    main()
