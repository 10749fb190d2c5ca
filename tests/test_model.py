"""The AIpparel model on tiny random backbones (no download): initialisation, the
loss for every task, overfitting, constrained and batched generation, save/load."""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import numpy as np
import pytest
import torch

from aipparel.demo import flared_skirt
from aipparel.evaluate import compare
from aipparel.model import (
    AIpparelConfig,
    AIpparelModel,
    add_image_token,
    build_example,
    build_model,
    build_prompt,
    collate,
)
from aipparel.pattern import load_pattern
from aipparel.tokenizer import PatternTokenizer, build_text_tokenizer

REFERENCE = (
    Path(__file__).resolve().parents[2]
    / "shared"
    / "reference"
    / "garmentcode"
    / "patterns.jsonl.gz"
)


def _tok(image: bool = False) -> PatternTokenizer:
    text = build_text_tokenizer()
    if image:
        add_image_token(text)
    return PatternTokenizer(text)


_DESCRIPTIONS = ["a flared skirt", "a short top", "wide pants", "a long dress", "a shirt with sleeves",
                 "a pencil skirt", "a hoodie", "a jumpsuit", "a tiered skirt", "a fitted top"]  # fmt: skip
_OCCASIONS = ["a garden party", "the office", "a wedding", "a beach day", "a winter evening", "a dinner",
              "a concert", "a hike", "a picnic", "a meeting"]  # fmt: skip


def _inputs(task: str, pattern, other, k: int = 0):
    """Task inputs; ``k`` makes them differ between samples (same prompt, same answer)."""
    return {
        "text": dict(description=_DESCRIPTIONS[k % len(_DESCRIPTIONS)]),
        "occasion": dict(occasion=_OCCASIONS[k % len(_OCCASIONS)]),
        "image": dict(),
        "image_text": dict(description=_DESCRIPTIONS[k % len(_DESCRIPTIONS)]),
        "edit": dict(instruction="make the skirt longer", source=other),
    }[task]


def _batch(tok, tasks, patterns, n_image_tokens=0, seed=0):
    examples = [
        build_example(
            tok,
            t,
            p,
            n_image_tokens=n_image_tokens,
            rng=np.random.default_rng(seed + i),
            **_inputs(t, p, patterns[(i + 1) % len(patterns)], i),
        )  # fmt: skip
        for i, (t, p) in enumerate(zip(tasks, patterns, strict=True))
    ]
    return examples, collate(examples, tok.text.pad_token_id)


def _tiny_llava(tok, n_side=4):
    from transformers import (
        CLIPVisionConfig,
        LlamaConfig,
        LlavaConfig,
        LlavaForConditionalGeneration,
    )

    torch.manual_seed(0)
    image_id = tok.text.convert_tokens_to_ids("<image>")
    cfg = LlavaConfig(
        vision_config=CLIPVisionConfig(
            hidden_size=32, intermediate_size=64, num_hidden_layers=2, num_attention_heads=2, image_size=8 * n_side, patch_size=8
        ),
        text_config=LlamaConfig(
            vocab_size=len(tok.text), hidden_size=64, intermediate_size=128, num_hidden_layers=2, num_attention_heads=4,
            num_key_value_heads=4, pad_token_id=tok.text.pad_token_id,
        ),
        image_token_index=image_id,
        vision_feature_layer=-2,
        vision_feature_select_strategy="default",
    )  # fmt: skip
    llava = LlavaForConditionalGeneration(cfg)
    config = AIpparelConfig(
        hidden_size=64,
        backbone_class="LlavaForConditionalGeneration",
        image_token="<image>",
        n_image_tokens=n_side**2,
    )
    return AIpparelModel(llava, tok, config)


def _variants() -> list:
    return [
        flared_skirt(),
        flared_skirt(waist=64, length=45, flare=6),
        flared_skirt(waist=80, length=75, flare=22),
    ]


# --------------------------------------------------------------------------- initialisation


def test_zero_initialised_last_layers_and_mean_initialised_tokens():
    tok = _tok()
    model = build_model(tok, hidden=32, layers=1, heads=2)
    for mlp in (model.edge_head, model.move_head, model.edge_embed, model.move_embed):
        assert torch.count_nonzero(mlp[2].weight) == 0 and torch.count_nonzero(mlp[2].bias) == 0
        assert torch.count_nonzero(mlp[0].weight) > 0
    from aipparel.model.model import init_new_embeddings, small_llama

    fresh = small_llama(tok, hidden=32, layers=1, heads=2)
    n_old = fresh.get_input_embeddings().weight.shape[0] - 10
    init_new_embeddings(fresh, n_old)
    w = fresh.get_input_embeddings().weight
    assert torch.allclose(w[n_old:], w[:n_old].mean(0, keepdim=True).expand(10, -1))


def test_vision_is_frozen_and_the_rest_trains():
    model = _tiny_llava(_tok(image=True))
    inner = model.backbone.model
    assert not any(p.requires_grad for p in inner.vision_tower.parameters())
    assert not any(p.requires_grad for p in inner.multi_modal_projector.parameters())
    assert all(p.requires_grad for p in model.backbone.lm_head.parameters())
    assert all(p.requires_grad for p in model.edge_head.parameters())


# --------------------------------------------------------------------------- forward and backward


@pytest.mark.parametrize("task", ["text", "occasion", "edit"])
def test_forward_backward_on_tiny_llama(task):
    tok = _tok()
    model = build_model(tok, hidden=32, layers=2, heads=2)
    patterns = _variants()
    _, batch = _batch(tok, [task] * 3, patterns)
    out = model(**batch)
    out["loss"].backward()
    parts = out["parts"]
    assert parts["ce"] > 0 and parts["regression"] > 0
    assert {"l2_MOVE", "l2_LINE", "l2_ARC", "l2_CURVE"} <= set(parts)
    assert parts["loss"] == pytest.approx(parts["ce"] + 0.1 * parts["regression"], rel=1e-5)
    assert (
        model.edge_head[2].weight.grad is not None
        and model.edge_head[2].weight.grad.abs().sum() > 0
    )


@pytest.mark.parametrize("task", ["image", "image_text", "text", "occasion", "edit"])
def test_forward_backward_on_tiny_llava(task):
    tok = _tok(image=True)
    model = _tiny_llava(tok)
    patterns = _variants()[:2]
    n_img = model.config.n_image_tokens
    _, batch = _batch(tok, [task] * 2, patterns, n_image_tokens=n_img)
    pixels = torch.randn(2, 3, 32, 32) if task.startswith("image") else None
    out = model(**batch, pixel_values=pixels)
    out["loss"].backward()
    assert torch.isfinite(out["loss"])
    assert model.backbone.lm_head.weight.grad is not None


def test_regression_loss_only_on_the_answer_of_an_edit():
    tok = _tok()
    model = build_model(tok, hidden=32, layers=1, heads=2)
    examples, batch = _batch(tok, ["edit"], [flared_skirt()])
    ex = examples[0]
    assert ex.param_mask.sum() > ex.regress_mask.sum() > 0  # the source is embedded, not supervised
    before = model(**batch)["parts"]["regression"]
    batch["params"][0, : ex.answer_start] += 5.0  # disturb only the source's values
    after = model(**batch)["parts"]["regression"]
    assert after == pytest.approx(before, rel=1e-6)


# --------------------------------------------------------------------------- overfitting


def _eight_patterns() -> list:
    """Eight real GarmentCode patterns of different garments (the shortest of
    their kinds), or demo variants when the reference data is absent."""
    if not REFERENCE.exists():
        return [
            flared_skirt(waist=60 + 4 * k, length=40 + 5 * k, flare=5 + 2 * k) for k in range(8)
        ]
    chosen: dict[str, object] = {}
    with gzip.open(REFERENCE, "rt") as fh:
        for line in fh:
            rec = json.loads(line)
            meta = rec["design"]["meta"]
            kind = f"{meta['upper']['v']}+{meta['bottom']['v']}"
            pattern = load_pattern(rec["specification"])
            size = sum(len(p.edges) for p in pattern)
            if kind not in chosen or size < chosen[kind][0]:
                chosen[kind] = (size, pattern)
    small = sorted(chosen.values(), key=lambda sp: sp[0])[:8]
    return [p for _, p in small]


def test_overfitting_eight_samples_regenerates_them():
    torch.manual_seed(0)
    tok = _tok()
    model = build_model(tok, hidden=128, layers=2, heads=4)
    patterns = _eight_patterns()
    tasks = ["text", "occasion", "edit", "text", "occasion", "edit", "text", "occasion"]
    examples, batch = _batch(tok, tasks, patterns, seed=7)
    opt = torch.optim.AdamW(model.parameters(), lr=3e-3, betas=(0.9, 0.95), weight_decay=0.0)
    steps = 300
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=3e-3, total_steps=steps, pct_start=0.1)
    model.train()
    for _ in range(steps):
        out = model(**batch)
        opt.zero_grad()
        out["loss"].backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        opt.step()
        sched.step()
    print("final loss parts:", out["parts"])
    model.eval()
    prompts = [  # the same question phrasings: the same seed per example
        build_prompt(
            tok,
            t,
            rng=np.random.default_rng(7 + i),
            **_inputs(t, p, patterns[(i + 1) % len(patterns)], i),
        )
        for i, (t, p) in enumerate(zip(tasks, patterns, strict=True))
    ]
    results = model.generate(prompts, max_new_tokens=700)
    l2 = [compare(r.pattern, gt, "name").panel_l2 for r, gt in zip(results, patterns, strict=True)]
    print("regenerated panel L2 (cm):", [round(x, 3) for x in l2])
    for ex, res, gt in zip(examples, results, patterns, strict=True):
        want = ex.input_ids[ex.answer_start :]
        assert res.ids.tolist() == want.tolist()
        m = compare(res.pattern, gt, "name")
        assert m.panel_count_correct and m.edge_acc == 1.0 and m.stitch_acc == 1.0
        assert m.panel_l2 < 0.5, m


# --------------------------------------------------------------------------- generation


def _prompts(tok, n, seed=0):
    rng = np.random.default_rng(seed)
    tasks = ["text", "occasion", "edit"]
    skirt = flared_skirt()
    return [
        build_prompt(tok, tasks[k % 3], rng=rng, **_inputs(tasks[k % 3], skirt, skirt, k))
        for k in range(n)
    ]


def test_constrained_sampling_from_an_untrained_model_always_decodes():
    tok = _tok()
    model = build_model(tok, hidden=64, layers=2, heads=4).eval()
    results = model.generate(
        _prompts(tok, 50), max_new_tokens=300, temperature=1.0, top_p=0.95, seed=0
    )
    assert len(results) == 50
    for r in results:
        structural = [p for p in r.problems if p.structural]
        assert structural == [], structural
        assert len(r.pattern.panels) >= 1
        assert r.ids[-1] == tok.text.eos_token_id
        d = tok.decode(r.ids, r.params)
        assert {(s.a.panel, s.a.edge, s.b.panel, s.b.edge) for s in d.pattern.stitches} == {
            (s.a.panel, s.a.edge, s.b.panel, s.b.edge) for s in r.pattern.stitches
        }


def test_batch_sixteen_equals_batch_one():
    torch.manual_seed(1)
    tok = _tok()
    model = build_model(tok, hidden=64, layers=2, heads=4).eval()
    prompts = _prompts(tok, 16, seed=3)
    assert len({len(p.input_ids) for p in prompts}) > 1  # really padded
    batched = model.generate(prompts, max_new_tokens=120)
    for p, b in zip(prompts, batched, strict=True):
        (one,) = model.generate([p], max_new_tokens=120)
        assert one.ids.tolist() == b.ids.tolist()
        np.testing.assert_allclose(one.params, b.params, atol=1e-4)


def test_kv_cache_gives_the_same_tokens():
    tok = _tok()
    model = build_model(tok, hidden=64, layers=2, heads=4).eval()
    prompts = _prompts(tok, 2)
    a = model.generate(prompts, max_new_tokens=60, use_cache=True)
    b = model.generate(prompts, max_new_tokens=60, use_cache=False)
    for x, y in zip(a, b, strict=True):
        assert x.ids.tolist() == y.ids.tolist()


# --------------------------------------------------------------------------- save and load


def _same_generations(a, b, prompts) -> None:
    """Two models write the same tokens and values for ``prompts``."""
    for x, y in zip(
        a.generate(prompts, max_new_tokens=40), b.generate(prompts, max_new_tokens=40), strict=True
    ):
        assert x.ids.tolist() == y.ids.tolist()
        np.testing.assert_array_equal(x.params, y.params)


def test_save_and_reload_is_bit_identical(tmp_path):
    tok = _tok()
    model = build_model(tok, hidden=32, layers=2, heads=2)
    with torch.no_grad():  # make the heads non-trivial
        for p in model.parameters():
            p.add_(torch.randn_like(p) * 0.01)
    model.eval()
    path = model.save_pretrained(tmp_path / "m")
    assert (path / "aipparel_heads.safetensors").exists() and (
        path / "backbone" / "model.safetensors"
    ).exists()
    loaded = AIpparelModel.from_pretrained(path)
    a, b = model.state_dict(), loaded.state_dict()
    assert set(a) == set(b)
    for k in a:
        assert torch.equal(a[k], b[k]), k
    assert loaded.tokenizer.token_ids == tok.token_ids and loaded.tokenizer.stats == tok.stats
    _same_generations(model, loaded, _prompts(tok, 2))


def test_a_deferred_backbone_is_read_when_first_used_and_decodes_the_same(tmp_path):
    from aipparel.model.model import DeferredBackbone

    tok = _tok()
    model = build_model(tok, hidden=32, layers=2, heads=2)
    with torch.no_grad():
        for p in model.parameters():
            p.add_(torch.randn_like(p) * 0.01)
    model.eval()
    path = model.save_pretrained(tmp_path / "m")
    eager = AIpparelModel.from_pretrained(path)
    lazy = AIpparelModel.from_pretrained(path, defer_backbone=True)
    assert isinstance(lazy.backbone, DeferredBackbone) and not lazy.backbone.loaded
    assert not any(k.startswith("backbone.") for k in lazy.state_dict())  # nothing read yet
    lazy.to(torch.float64)  # where the model goes, the backbone follows when read
    lazy.to(torch.float32)
    _same_generations(eager, lazy, _prompts(tok, 2))
    assert lazy.backbone.loaded and not lazy.backbone.training
    assert lazy.backbone.config.hidden_size == 32  # the language model's own attributes
    a = eager.state_dict()
    b = {k.replace("backbone.model.", "backbone."): v for k, v in lazy.state_dict().items()}
    assert set(a) == set(b) and all(torch.equal(a[k], b[k]) for k in a)
    # saving a deferred model writes the same folder back
    again = AIpparelModel.from_pretrained(
        AIpparelModel.from_pretrained(path, defer_backbone=True).save_pretrained(tmp_path / "n")
    )
    assert all(torch.equal(v, again.state_dict()[k]) for k, v in a.items())


def test_loading_a_plain_causal_lm_folder_as_backbone(tmp_path):
    from transformers import AutoModelForCausalLM

    from aipparel.model.model import small_llama

    tok = _tok()
    small_llama(tok, hidden=32, layers=1, heads=2).save_pretrained(tmp_path / "lm")
    backbone = AutoModelForCausalLM.from_pretrained(str(tmp_path / "lm"), local_files_only=True)
    model = build_model(tok, backbone=backbone)
    _, batch = _batch(tok, ["text"], [flared_skirt()])
    assert torch.isfinite(model(**batch)["loss"])


def test_from_pretrained_refuses_a_folder_that_is_not_a_model(tmp_path):
    with pytest.raises(FileNotFoundError, match="not a saved AIpparel model"):
        AIpparelModel.from_pretrained(tmp_path)


def test_generation_with_images_on_tiny_llava():
    tok = _tok(image=True)
    model = _tiny_llava(tok).eval()
    n_img = model.config.n_image_tokens
    rng = np.random.default_rng(0)
    prompts = [build_prompt(tok, "image", n_image_tokens=n_img, rng=rng) for _ in range(2)]
    prompts.append(
        build_prompt(tok, "image_text", description="a short skirt", n_image_tokens=n_img, rng=rng)
    )
    results = model.generate(
        prompts, max_new_tokens=120, temperature=1.0, seed=0, pixel_values=torch.randn(3, 3, 32, 32)
    )
    for r in results:
        assert [p for p in r.problems if p.structural] == []
        assert r.ids[-1] == tok.text.eos_token_id


def test_llava_model_saves_and_reloads(tmp_path):
    tok = _tok(image=True)
    model = _tiny_llava(tok).eval()
    path = model.save_pretrained(tmp_path / "llava")
    loaded = AIpparelModel.from_pretrained(path)
    assert type(loaded.backbone).__name__ == "LlavaForConditionalGeneration"
    assert loaded.config.n_image_tokens == model.config.n_image_tokens
    a, b = model.state_dict(), loaded.state_dict()
    assert set(a) == set(b) and all(torch.equal(a[k], b[k]) for k in a)
    assert not any(p.requires_grad for p in loaded.backbone.model.vision_tower.parameters())


def _llama_with_efficientnet(tok, image_size=64, pool=1):
    from aipparel.model.model import small_llama

    config = AIpparelConfig(
        hidden_size=32,
        image_token="<image>",
        image_encoder="efficientnet-lite0",
        image_size=image_size,
        image_pool=pool,
    )
    return AIpparelModel(small_llama(tok, hidden=32, layers=2, heads=2), tok, config)


@pytest.mark.parametrize("task", ["image", "image_text"])
def test_frozen_pypi_image_encoder_on_a_llama(task):
    tok = _tok(image=True)
    model = _llama_with_efficientnet(tok)
    assert model.config.n_image_tokens == 4  # (64 / 32)^2
    assert not any(p.requires_grad for p in model.vision.net.parameters())
    _, batch = _batch(tok, [task] * 2, _variants()[:2], n_image_tokens=model.config.n_image_tokens)
    pixels = torch.rand(2, 3, 64, 64) * 2 - 1
    out = model(**batch, pixel_values=pixels)
    out["loss"].backward()
    assert (
        model.projector[0].weight.grad is not None
        and model.projector[0].weight.grad.abs().sum() > 0
    )
    # the image matters: other pixels, other loss
    other = model(**batch, pixel_values=-pixels)["parts"]["ce"]
    assert other != pytest.approx(out["parts"]["ce"], rel=1e-7)


def test_frozen_pypi_image_encoder_saves_generates_and_reloads(tmp_path):
    tok = _tok(image=True)
    model = _llama_with_efficientnet(tok).eval()
    prompt = build_prompt(tok, "image", n_image_tokens=model.config.n_image_tokens)
    pixels = torch.rand(1, 3, 64, 64) * 2 - 1
    (a,) = model.generate([prompt], max_new_tokens=80, pixel_values=pixels)
    assert [p for p in a.problems if p.structural] == []
    loaded = AIpparelModel.from_pretrained(model.save_pretrained(tmp_path / "m"))
    sa, sb = model.state_dict(), loaded.state_dict()
    assert set(sa) == set(sb) and all(torch.equal(sa[k], sb[k]) for k in sa)
    (b,) = loaded.generate([prompt], max_new_tokens=80, pixel_values=pixels)
    assert a.ids.tolist() == b.ids.tolist()
