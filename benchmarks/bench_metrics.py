"""Throughput of the evaluation metrics on the 1,500 reference patterns, one core.

The predictions are a perturbed copy of the reference patterns: every vertex
moved by Gaussian noise (0.5 cm per axis), every panel's translation by 1 cm per
axis and its y rotation by 2 degrees, and the panel order shuffled (names kept,
so ``name`` does its full work while ``position`` is misled). For each matching
policy, and for the paper protocol (``paper``: the authors' evaluator, panels by
position for the L2 figures), it times :func:`aipparel.evaluate.compare` over the 1,500 pairs (panel
features, matching, all metrics; the predictions' validity, which no policy
changes, is computed once and timed on its own, as is loading both sets from
JSON). Prints pairs per second and the scores; the last line is one JSON object
with the figures.

    python benchmarks/bench_metrics.py [--reference ../shared/reference] [--repeat 2]
"""

from __future__ import annotations

import json
import random
import time
from dataclasses import replace

from _reference import one_core, parser, specification_texts
from aipparel.evaluate import POLICIES, compare, report
from aipparel.pattern import Pattern, load_pattern
from aipparel.pattern.validate import pattern_is_valid


def perturbed(pattern: Pattern, rng: random.Random) -> Pattern:
    panels = {}
    for name, p in pattern.panels.items():
        vertices = tuple((x + rng.gauss(0, 0.5), y + rng.gauss(0, 0.5)) for x, y in p.vertices)
        translation = tuple(t + rng.gauss(0, 1.0) for t in p.translation)
        rx, ry, rz = p.rotation
        panels[name] = replace(
            p, vertices=vertices, translation=translation, rotation=(rx, ry + 2.0, rz)
        )
    order = list(pattern.ordered_panel_names())
    rng.shuffle(order)
    return pattern.replace(panels=panels, panel_order=tuple(order))


def best(fn, repeat: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out


def main() -> None:
    args = parser(__doc__, repeat=2).parse_args()
    gt_texts = specification_texts(args.reference)
    one_core()
    rng = random.Random(0)
    pred_texts = [json.dumps(perturbed(load_pattern(t), rng).to_spec()) for t in gt_texts]
    n = len(gt_texts)

    def load():
        return [load_pattern(json.loads(t)) for t in pred_texts], [
            load_pattern(json.loads(t)) for t in gt_texts
        ]

    load_s, (preds, gts) = best(load, args.repeat)
    validate_s, valid = best(lambda: [pattern_is_valid(p) for p in preds], args.repeat)

    per_policy: dict[str, dict] = {}
    for match in (*POLICIES, "paper"):
        protocol = "paper" if match == "paper" else "project"

        def run(match=match, protocol=protocol):
            return [
                compare(p, g, match, protocol=protocol, valid=v)
                for p, g, v in zip(preds, gts, valid, strict=True)
            ]

        secs, samples = best(run, args.repeat)
        m = report(samples, match, protocol=protocol, per_sample=False)["metrics"]
        per_policy[match] = {
            "metrics_s": round(secs, 3),
            "pairs_per_s": round(n / secs, 1),
            "end_to_end_s": round(load_s + validate_s + secs, 3),
            "accuracy": round(m["accuracy"], 4),
            "panel_l2": round(m["panel_l2"], 3),
            "rot_l2": round(m["rot_l2"], 4),
            "transl_l2": round(m["transl_l2"], 3),
            "stitch_acc": round(m["stitch_acc"], 4),
        }

    print(f"{n} pairs (reference vs perturbed copy), best of {args.repeat}, one core")
    print(f"load both sets from JSON: {load_s:.2f} s; validate predictions: {validate_s:.2f} s")
    for match, r in per_policy.items():
        print(
            f"{match:<10} metrics {r['pairs_per_s']:8.1f} pairs/s ({r['metrics_s']:.2f} s), "
            f"with load + validity {r['end_to_end_s']:.2f} s | accuracy {r['accuracy']:.3f} "
            f"panel L2 {r['panel_l2']:.2f} cm rot {r['rot_l2']:.4f} transl {r['transl_l2']:.2f} cm "
            f"stitch {r['stitch_acc']:.3f}"
        )
    print(
        json.dumps(
            {
                "pairs": n,
                "load_s": round(load_s, 3),
                "validate_s": round(validate_s, 3),
                "policies": per_policy,
            }
        )
    )


if __name__ == "__main__":
    main()
