"""Training throughput of ``aipparel train`` against a bare Hugging Face Llama.

Both run in this process, one after the other, on the same threads:

- **ours**: :func:`aipparel.train.loop.train` on a freshly built dataset (the
  text and edit tasks; ``--images`` adds the image tasks), the configuration
  ``configs/default_cpu.yaml`` (its frozen sentence encoder included, its
  cache of encoder outputs filled first, as every pass after the first finds it)
  with ``--hidden/--layers/--heads`` and ``--batch``: data pipeline, regression
  heads, positional embeddings, accelerate, logging and all;
- **bare**: a ``LlamaForCausalLM`` of the same size and vocabulary trained by a
  plain PyTorch loop (AdamW, clipping, the same schedule) on random token ids
  of our batches' padded shapes, step by step: what the same backbone costs
  alone on the same sequence lengths.

Tokens per second are our real (non-padding) tokens per second of training,
measured from the end of the first ``--skip`` steps to the last (kernel
warm-up excluded) against the bare model's tokens per second on the same
window. The ratio is the share of the bare speed that reaches useful tokens;
the padding waste is the share of padded positions that carry no token. The
last line is one JSON object.

    python benchmarks/bench_train.py [--steps 40] [--garments 80] [--batch 16]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
import warnings
from pathlib import Path

import torch

ROOT = Path(__file__).resolve().parents[1]


def ours(args, data: Path, out: Path) -> dict:
    from aipparel.train.config import load_config
    from aipparel.train.loop import train

    mix = "{description: 1, occasion: 1, edit: 1}"
    if args.images:
        mix = "{image: 3, description: 1, occasion: 1, image_text: 4, edit: 1}"
    cfg = load_config(
        ROOT / "configs" / "default_cpu.yaml",
        [
            f"data.shards=[{data}]",
            f"data.task_mix={mix}",
            f"log.out_dir={out}",
            f"model.small.hidden={args.hidden}",
            f"model.small.layers={args.layers}",
            f"model.small.heads={args.heads}",
            f"model.image_encoder={'efficientnet-lite0' if args.images else 'null'}",
            f"optim.batch_size={args.batch}",
            f"data.bucket={args.bucket}",
            f"optim.max_steps={args.steps}",
            "optim.warmup_steps=5",
            "log.log_every=1",
            f"log.save_every={args.steps}",
            "log.val_batches=0",
        ],
    )
    # fill the frozen encoders' caches first (pictures and texts): every pass over
    # the data after the first reads them, so the steady state is what is timed
    from aipparel.train.loop import _data, build_for

    model, tok = build_for(cfg)
    d = _data(cfg, model, tok, "train", quiet=True)
    for k in range(args.steps):
        d.batch(k, args.batch)
    del model, d
    train(cfg)
    rows = [json.loads(x) for x in (out / "metrics.jsonl").read_text().splitlines()]
    rows = [r for r in rows if r["kind"] == "train"]
    a, b = rows[args.skip - 1], rows[-1]
    padded = tokens = 0
    lengths = []  # each step's padded row length, for the bare model to replay
    for k, r in enumerate(rows):
        tokens_r = r["tokens"] - (rows[k - 1]["tokens"] if k else 0)
        padded_r = tokens_r / (1.0 - r["padding_waste"]) if r["padding_waste"] < 1 else 0
        lengths.append(max(1, round(padded_r / args.batch)))
        if k >= args.skip:
            tokens += tokens_r
            padded += padded_r
    seconds = b["elapsed_s"] - a["elapsed_s"]
    return {
        "tokens_per_s": (b["tokens"] - a["tokens"]) / seconds,
        "padded_per_s": padded / seconds,
        "padding_waste": 1.0 - tokens / padded,
        "mean_padded_length": padded / (len(rows) - args.skip) / args.batch,
        "steps_timed": len(rows) - args.skip,
        "seconds": seconds,
        "lengths": lengths,
    }


def bare(args, vocab: int, lengths: list[int]) -> dict:
    from transformers import LlamaConfig, LlamaForCausalLM, get_cosine_schedule_with_warmup

    torch.manual_seed(0)
    config = LlamaConfig(
        vocab_size=vocab,
        hidden_size=args.hidden,
        intermediate_size=args.hidden * 4 * 2 // 3 // 8 * 8,
        num_hidden_layers=args.layers,
        num_attention_heads=args.heads,
        num_key_value_heads=args.heads,
        max_position_embeddings=max(2048, *lengths),
        tie_word_embeddings=False,
    )
    model = LlamaForCausalLM(config).train()
    opt = torch.optim.AdamW(model.parameters(), lr=6e-4, betas=(0.9, 0.95))
    sched = get_cosine_schedule_with_warmup(opt, 5, args.steps)
    gen = torch.Generator().manual_seed(0)
    times = []
    for length in lengths:  # the same shapes, step by step, as our run
        ids = torch.randint(0, vocab, (args.batch, length), generator=gen)
        t = time.perf_counter()
        loss = model(input_ids=ids, labels=ids).loss
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        opt.step()
        sched.step()
        opt.zero_grad()
        times.append(time.perf_counter() - t)
    seconds = sum(times[args.skip :])
    return {
        "tokens_per_s": args.batch * sum(lengths[args.skip :]) / seconds,
        "seconds": seconds,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--skip", type=int, default=5, help="first steps left out of the timing")
    ap.add_argument("--garments", type=int, default=80)
    ap.add_argument("--batch", type=int, default=16)
    ap.add_argument("--bucket", type=int, default=8, help="data.bucket: candidates per batch slot")
    ap.add_argument("--hidden", type=int, default=256)
    ap.add_argument("--layers", type=int, default=4)
    ap.add_argument("--heads", type=int, default=4)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--images", action="store_true", help="mix in the image tasks")
    ap.add_argument("--data", type=Path, help="a built dataset (default: build one)")
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    torch.set_num_threads(args.threads)
    from aipparel.data.dataset import build_dataset
    from aipparel.tokenizer import build_text_tokenizer

    with tempfile.TemporaryDirectory() as tmp:
        data = args.data
        if data is None:
            data = Path(tmp) / "ds"
            print(f"building {args.garments} garments ...", file=sys.stderr)
            build_dataset(data, num=args.garments, seed=0, edits_per_garment=1)
        print("training with aipparel train ...", file=sys.stderr)
        ours_r = ours(args, data, Path(tmp) / "run")
        vocab = len(build_text_tokenizer()) + 2  # <image> and <text>
        print(
            f"training a bare Llama on our {len(ours_r['lengths'])} batch shapes ...",
            file=sys.stderr,
        )
        bare_r = bare(args, vocab, ours_r["lengths"])
    result = {
        "model": f"{args.hidden}/{args.layers}/{args.heads}",
        "batch": args.batch,
        "bucket": args.bucket,
        "threads": args.threads,
        "images": args.images,
        "ours_tokens_per_s": round(ours_r["tokens_per_s"], 1),
        "ours_padded_positions_per_s": round(ours_r["padded_per_s"], 1),
        "bare_tokens_per_s": round(bare_r["tokens_per_s"], 1),
        "ratio": round(ours_r["tokens_per_s"] / bare_r["tokens_per_s"], 3),
        "padding_waste": round(ours_r["padding_waste"], 4),
        "mean_padded_length": round(ours_r["mean_padded_length"], 1),
        "steps_timed": ours_r["steps_timed"],
    }
    print(f"ours {result['ours_tokens_per_s']:.0f} tok/s, bare Llama "
          f"{result['bare_tokens_per_s']:.0f} tok/s, ratio {result['ratio']:.3f}, "
          f"padding waste {result['padding_waste']:.1%}", file=sys.stderr)  # fmt: skip
    print(json.dumps(result))


if __name__ == "__main__":
    main()
