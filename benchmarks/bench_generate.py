"""Generation speed of a 256-hidden, 4-layer AIpparel model on these CPUs.

Constrained sampling from an untrained model (the speed does not depend on the
weights), 300 new tokens at most per garment, which is about the length of a
GarmentCode pattern; or, with ``--model DIR``, greedy decoding with a trained
model (its sentence encoder included) on 16 descriptions until each pattern
ends (``--tokens`` is then the budget, 1500 by default). Prints seconds per garment at batch 1 with and without the
KV cache and garments per second at batch 1 and 16; the last line is one JSON
object. A trained model with a garment designer answers with its designs where
they keep to the plan (the share is printed); ``--decoder-only`` leaves every
pattern to the decoder.

    python benchmarks/bench_generate.py [--tokens 300] [--threads 2] [--model DIR [--decoder-only]]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch

from aipparel.model import build_model, build_prompt
from aipparel.tokenizer import PatternTokenizer, build_text_tokenizer


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tokens", type=int, default=300)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--hidden", type=int, default=256)
    ap.add_argument("--layers", type=int, default=4)
    ap.add_argument("--model", help="a trained model folder (default: an untrained model)")
    ap.add_argument("--decoder-only", action="store_true", help="no garment designer")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    if args.model:
        from aipparel.model import AIpparelModel

        model = AIpparelModel.from_pretrained(args.model)
        tok = model.tokenizer
        args.tokens = args.tokens if args.tokens != 300 else 1500
        kinds = ["flared skirt", "fitted top with short sleeves", "sleeveless dress", "trousers"]
        texts = [f"a {kinds[k % 4]}, variant {k}" for k in range(16)]
        prompts = [
            build_prompt(tok, "text", description=t, rng=rng, text_tokens=model.text_token_count(t))
            for t in texts
        ]
        temperature = 0.0
        args.hidden = model.config.hidden_size
        args.layers = model.backbone.config.num_hidden_layers
    else:
        tok = PatternTokenizer(build_text_tokenizer())
        model = build_model(tok, hidden=args.hidden, layers=args.layers, heads=4)
        texts = [f"a flared skirt number {k}" for k in range(16)]
        prompts = [build_prompt(tok, "text", description=t, rng=rng) for t in texts]
        temperature = 1.0
    model.eval()
    index = {id(p): t for p, t in zip(prompts, texts, strict=True)}

    def run(batch, use_cache=True):
        t = time.perf_counter()
        out = model.generate(
            batch,
            max_new_tokens=args.tokens,
            temperature=temperature,
            seed=1,
            use_cache=use_cache,
            texts=[index[id(p)] for p in batch] if model.text_tower is not None else None,
            design=not args.decoder_only,
        )
        dt = time.perf_counter() - t
        n_tokens = sum(len(r.ids) for r in out if r.ids is not None)
        designed.append(sum(r.text == "(designed)" for r in out) / len(out))
        return dt, n_tokens

    designed: list[float] = []

    run(prompts[:1])  # warm-up
    b1, n1 = run(prompts[:1])
    b1_again, _ = run(prompts[1:2])
    b1 = min(b1, b1_again)
    nocache, n_nc = run(prompts[:1], use_cache=False)
    b16, n16 = run(prompts)
    figures = {
        "model": f"{args.hidden} hidden / {args.layers} layers",
        "threads": args.threads,
        "max_new_tokens": args.tokens,
        "s_per_garment_batch1_kv_cache": round(b1, 3),
        "s_per_garment_batch1_no_cache": round(nocache, 3),
        "garments_per_s_batch1": round(1 / b1, 2),
        "garments_per_s_batch16": round(16 / b16, 2),
        "tokens_per_s_batch1": round(n1 / b1, 1),
        "tokens_per_s_batch16": round(n16 / b16, 1),
        "tokens_per_garment": round(n16 / 16, 1),
        "designed_share_batch16": round(designed[-1], 3),
        "decoder_only": bool(args.decoder_only),
    }
    print(f"{figures['model']}, {args.threads} threads, up to {args.tokens} new tokens per garment")
    print(f"batch 1:  {b1:.2f} s per garment with the KV cache, {nocache:.2f} s without")
    print(f"batch 1:  {1 / b1:.2f} garments/s ({n1 / b1:.0f} tokens/s)")
    print(f"batch 16: {16 / b16:.2f} garments/s ({n16 / b16:.0f} tokens/s)")
    print(f"designed (not decoded): {100 * designed[-1]:.0f}% of the batch of 16")
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
