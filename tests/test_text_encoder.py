"""The frozen sentence encoder (all-MiniLM-L6-v2 from PyPI): prompts leave the text
to it, the model reads its states, learns from them alone, saves and reloads."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from aipparel.demo import flared_skirt
from aipparel.evaluate import compare
from aipparel.model import (
    AIpparelConfig,
    AIpparelModel,
    add_text_token,
    build_example,
    build_prompt,
    collate,
    small_llama,
)
from aipparel.model.prompts import TEXT_TOKEN
from aipparel.tokenizer import PatternTokenizer, build_text_tokenizer


@pytest.fixture(scope="module")
def tok() -> PatternTokenizer:
    text = build_text_tokenizer()
    add_text_token(text)
    return PatternTokenizer(text)


def _model(tok, hidden=64, layers=2) -> AIpparelModel:
    torch.manual_seed(0)
    config = AIpparelConfig(hidden_size=hidden, text_encoder="all-minilm-l6-v2")
    return AIpparelModel(small_llama(tok, hidden=hidden, layers=layers, heads=2), tok, config)


def test_the_prompt_leaves_the_text_to_the_encoder(tok) -> None:
    text = "A loose tee for a beach walk"
    plain = build_prompt(tok, "text", description=text)
    held = build_prompt(tok, "text", description=text, text_tokens=9)
    text_id = tok.text.convert_tokens_to_ids(TEXT_TOKEN)
    assert (held.input_ids == text_id).sum() == 9 and (plain.input_ids == text_id).sum() == 0
    assert held.input_ids[held.text_positions].tolist() == [text_id] * 9
    assert "beach" in tok.text.decode(plain.input_ids) and "beach" not in tok.text.decode(
        held.input_ids
    )
    # the other tasks' texts, and image prompts that have none
    edit = build_prompt(tok, "edit", instruction="shorten it", source=flared_skirt(),
                        text_tokens=4)  # fmt: skip
    assert len(edit.text_positions) == 4 and "shorten" not in tok.text.decode(edit.input_ids)
    occ = build_prompt(tok, "occasion", occasion="a garden party", text_tokens=5)
    assert len(occ.text_positions) == 5


def test_towers_are_frozen_and_left_out_of_checkpoints(tok) -> None:
    model = _model(tok)
    assert not any(p.requires_grad for p in model.text_tower.net.parameters())
    assert sum(p.numel() for p in model.text_tower.parameters()) > 22_000_000  # read now
    assert all(p.requires_grad for p in model.text_projector.parameters())
    assert not any(k.startswith("text_tower.") for k in model.state_dict())
    # a checkpoint without the towers loads back (the towers come with their package)
    model.load_state_dict(model.state_dict())
    assert model.text_token_count("a short skirt") == 5  # [CLS] a short skirt [SEP]


def test_the_model_learns_from_the_sentence_states_alone(tok) -> None:
    """Two skirts whose descriptions the decoder never sees: only the encoder's
    states tell them apart, and after training each comes back."""
    model = _model(tok)
    texts = ["a very short mini skirt", "an ankle-length maxi skirt"]
    skirts = [flared_skirt(length=30), flared_skirt(length=95)]
    counts = [model.text_token_count(t) for t in texts]
    examples = [
        build_example(tok, "text", s, description=t, text_tokens=n)
        for s, t, n in zip(skirts, texts, counts, strict=True)
    ]
    batch = collate(examples, tok.text.pad_token_id)
    feats, mask = model.text_tower(texts)
    opt = torch.optim.AdamW([p for p in model.parameters() if p.requires_grad], lr=3e-3)
    model.train()
    for _ in range(150):
        out = model(**batch, text_features=feats, text_mask=mask)
        opt.zero_grad()
        out["loss"].backward()
        opt.step()
    assert model.text_projector[0].weight.grad.abs().sum() > 0
    model.eval()
    prompts = [
        build_prompt(tok, "text", description=t, text_tokens=n)
        for t, n in zip(texts, counts, strict=True)
    ]
    got = model.generate(prompts, max_new_tokens=200, texts=texts)
    for g, truth, ex in zip(got, skirts, examples, strict=True):
        assert g.ids.tolist() == ex.input_ids[ex.answer_start :].tolist()
        assert compare(g.pattern, truth, "name").panel_l2 < 1.0
    with pytest.raises(ValueError, match="need their texts"):
        model.generate(prompts[:1], max_new_tokens=5)


def test_save_and_reload_with_the_text_encoder(tok, tmp_path) -> None:
    model = _model(tok, hidden=32, layers=1).eval()
    text = "a sleeveless summer dress"
    prompt = build_prompt(tok, "text", description=text, text_tokens=model.text_token_count(text))
    (a,) = model.generate([prompt], max_new_tokens=60, texts=[text], seed=0, temperature=1.0)
    loaded = AIpparelModel.from_pretrained(model.save_pretrained(tmp_path / "m"))
    assert loaded.config.text_encoder == "all-minilm-l6-v2" and loaded.text_tower is not None
    sa, sb = model.state_dict(), loaded.state_dict()
    assert set(sa) == set(sb) and all(torch.equal(sa[k], sb[k]) for k in sa)
    (b,) = loaded.generate([prompt], max_new_tokens=60, texts=[text], seed=0, temperature=1.0)
    assert a.ids.tolist() == b.ids.tolist()
    assert np.allclose(a.params, b.params)


def test_the_encoder_gives_transformers_bert_states() -> None:
    """PyTorch's layers with the package's weights give transformers' BertModel
    states and word pieces: the same encoder, read without transformers' model
    classes (seconds at every start)."""
    from transformers import AutoModel, AutoTokenizer

    from aipparel.model.text_encoder import FrozenMiniLM, _model_dir

    texts = [
        "Loose short-sleeved tee with a round neck",
        "something for a beach walk",
        "",
        "Café crème, naïve façade: a ½-length skirt 👗 " * 12,  # truncated at 32
    ]
    ours = FrozenMiniLM(max_tokens=32)
    path = str(_model_dir())
    reference_tok = AutoTokenizer.from_pretrained(path, local_files_only=True)
    reference = AutoModel.from_pretrained(path, local_files_only=True).eval()
    enc = reference_tok(texts, padding=True, truncation=True, max_length=32, return_tensors="pt")
    with torch.no_grad():
        want = reference(**enc).last_hidden_state
    states, mask = ours(texts)
    assert torch.equal(mask, enc["attention_mask"].bool())
    assert [ours.count(t) for t in texts] == enc["attention_mask"].sum(1).tolist()
    assert mask.sum(1).tolist()[2:] == [2, 32]  # [CLS] [SEP] alone; truncated
    err = (states - want).abs()[mask].max().item()
    assert err < 1e-4, err
    # a text's states do not depend on what it is batched with
    alone, _ = ours(texts[:1])
    assert torch.allclose(alone[0], states[0][: alone.shape[1]], atol=1e-5)
