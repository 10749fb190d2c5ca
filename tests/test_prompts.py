"""Prompting: the chat template, the phrasings, which tokens are supervised, the
spliced source pattern of an edit, image placeholders, and batching."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from aipparel.demo import flared_skirt
from aipparel.model.prompts import (
    ANSWERS,
    ASSISTANT,
    EDIT_ANSWERS,
    IGNORE,
    IMAGE_TOKEN,
    QUESTIONS,
    SYSTEM,
    TASKS,
    USER,
    add_image_token,
    answers_for,
    build_example,
    build_prompt,
    collate,
)
from aipparel.pattern import Pattern
from aipparel.tokenizer import PatternTokenizer, build_text_tokenizer
from aipparel.tokenizer import vocab as V

DESCRIPTION = "A flared knee-length skirt with a curved waistband."
OCCASION = "I am going to a summer garden party."
INSTRUCTION = "Remove the waistband."
N_IMAGE = 4


def skirt_without_waistband() -> Pattern:
    """A second, hand-made pattern: the demo skirt, shorter, without its waistband."""
    base = flared_skirt(length=45.0, flare=8.0)
    panels = {k: v for k, v in base.panels.items() if not k.startswith("wb_")}
    stitches = tuple(s for s in base.stitches if s.a.panel in panels and s.b.panel in panels)
    return Pattern(panels, stitches, ("skirt_front", "skirt_back"))


@pytest.fixture(scope="module")
def tok() -> PatternTokenizer:
    t = PatternTokenizer(build_text_tokenizer())
    add_image_token(t.text)
    return t


@pytest.fixture(scope="module")
def inputs() -> dict:
    return {
        "description": DESCRIPTION,
        "occasion": OCCASION,
        "instruction": INSTRUCTION,
        "source": flared_skirt(),
    }


def _answer(task: str) -> Pattern:
    return skirt_without_waistband() if task == "edit" else flared_skirt()


def _structure(pattern: Pattern):
    """Panel names, edge kinds per panel and stitches: what the tokens must carry."""
    kinds = {name: [e.kind for e in p.edges] for name, p in pattern.panels.items()}
    return kinds, {s.key() for s in pattern.stitches}


def _text(tok, ids) -> str:
    return tok.text.decode([int(i) for i in ids], skip_special_tokens=False)


def _question_texts(task: str, index: int, inputs: dict) -> list[str]:
    """The text pieces of a question phrasing, its fields filled in."""
    template = QUESTIONS[task][index].replace("{image}", "|").replace("{pattern}", "|")
    fields = {k: inputs[k] for k in ("description", "occasion", "instruction")}
    return [p.strip() for p in template.format(**fields).split("|") if p.strip()]


# --------------------------------------------------------------------------- phrasings


def test_every_task_has_five_distinct_phrasings_with_its_fields():
    assert set(QUESTIONS) == set(TASKS)
    needs = {
        "text": ["{description}"],
        "occasion": ["{occasion}"],
        "image": ["{image}"],
        "image_text": ["{image}", "{description}"],
        "edit": ["{pattern}", "{instruction}"],
    }
    for task, phrasings in QUESTIONS.items():
        assert len(set(phrasings)) == len(phrasings) >= 5, task
        for q in phrasings:
            for field in needs[task]:
                assert q.count(field) == 1, (task, q)
            for field in {"{image}", "{pattern}", "{description}", "{occasion}", "{instruction}"}:
                if field not in needs[task]:
                    assert field not in q, (task, q)
    for answers in (ANSWERS, EDIT_ANSWERS):
        assert len(set(answers)) == len(answers) >= 5
        assert not any("<" in a or "{" in a for a in answers)


def test_chat_template_layout_and_size(tok, inputs):
    ex = build_example(tok, "text", flared_skirt(), **inputs)
    assert ex.input_ids[0] == tok.text.bos_token_id and ex.input_ids[-1] == tok.text.eos_token_id
    prompt = _text(tok, ex.input_ids[1 : ex.answer_start])
    assert prompt.startswith(SYSTEM + USER + " ") and prompt.endswith(ASSISTANT)
    assert (
        prompt
        == SYSTEM + USER + " " + QUESTIONS["text"][0].format(description=DESCRIPTION) + ASSISTANT
    )
    # the fixed part of the template (bos, system, roles, eos) stays small
    fixed = 2 + sum(
        len(tok.text.encode(s, add_special_tokens=False)) for s in (SYSTEM, USER, ASSISTANT)
    )
    assert fixed <= 16
    # every phrasing costs at most 30 tokens beyond its inputs
    for task in TASKS:
        for q in range(len(QUESTIONS[task])):
            ex = _with_question(tok, task, q, inputs)
            n_inputs = N_IMAGE * ("image" in task) + (
                len(tok.encode(inputs["source"])) if task == "edit" else 0
            )
            n_inputs += sum(
                len(tok.text.encode(" " + inputs[f], add_special_tokens=False))
                for f in ("description", "occasion", "instruction")
                if "{" + f + "}" in QUESTIONS[task][q]
            )
            assert ex.answer_start - n_inputs - fixed + 1 <= 30, (task, q)


def _with_question(tok, task, q, inputs):
    for seed in range(200):
        ex = build_prompt(
            tok, task, n_image_tokens=N_IMAGE, rng=np.random.default_rng(seed), **inputs
        )
        if ex.question_index == q:
            return ex
    raise AssertionError(f"phrasing {q} of {task} never drawn")


def test_phrasings_vary_with_the_seed_and_repeat_for_a_seed(tok, inputs):
    for task in TASKS:
        seen_q, seen_a = set(), set()
        for seed in range(60):
            kw = dict(n_image_tokens=N_IMAGE, stitch_seed=3, **inputs)
            a = build_example(tok, task, _answer(task), rng=np.random.default_rng(seed), **kw)
            b = build_example(tok, task, _answer(task), rng=np.random.default_rng(seed), **kw)
            np.testing.assert_array_equal(a.input_ids, b.input_ids)
            np.testing.assert_array_equal(a.params, b.params)
            seen_q.add(a.question_index)
            seen_a.add(a.answer_index)
        assert seen_q == set(range(len(QUESTIONS[task]))), task
        assert seen_a == set(range(len(answers_for(task)))), task
    # no generator: the first phrasings, always
    ex = build_example(tok, "occasion", flared_skirt(), **inputs)
    assert (ex.question_index, ex.answer_index) == (0, 0)
    assert _text(tok, ex.input_ids[ex.answer_start :]).startswith(
        " " + ANSWERS[0] + V.PATTERN_START
    )


def test_different_phrasings_give_different_tokens(tok, inputs):
    ids = {
        tuple(_with_question(tok, "image_text", q, inputs).input_ids)
        for q in range(len(QUESTIONS["image_text"]))
    }
    assert len(ids) == len(QUESTIONS["image_text"])


# --------------------------------------------------------------------------- supervision


@pytest.mark.parametrize("task", TASKS)
def test_labels_cover_exactly_the_answer(tok, inputs, task):
    answer = _answer(task)
    ex = build_example(
        tok,
        task,
        answer,
        n_image_tokens=N_IMAGE,
        rng=np.random.default_rng(7),
        stitch_seed=11,
        **inputs,
    )
    n = len(ex)
    assert ex.input_ids.shape == ex.labels.shape == (n,) and ex.input_ids.dtype == np.int64
    assert ex.params.shape == ex.param_mask.shape == ex.regress_mask.shape == (n, 8)
    assert ex.task == task
    supervised = np.flatnonzero(ex.labels != IGNORE)
    np.testing.assert_array_equal(supervised, np.arange(ex.answer_start, n))
    np.testing.assert_array_equal(ex.labels[supervised], ex.input_ids[supervised])
    assert ex.labels[-1] == tok.text.eos_token_id

    enc = tok.encode(answer, seed=11)
    text = _text(tok, ex.labels[supervised])
    phrase = answers_for(task)[ex.answer_index]
    assert text == " " + phrase + tok.to_text(enc.ids) + tok.text.eos_token
    for piece in _question_texts(task, ex.question_index, inputs):
        assert piece not in text
    for word in (SYSTEM, USER.strip(), ASSISTANT.strip(), IMAGE_TOKEN):
        assert word not in text
    prompt = _text(tok, ex.input_ids[: ex.answer_start])
    for piece in _question_texts(task, ex.question_index, inputs):
        assert piece in prompt

    # the answer pattern: its ids verbatim, its values regressed, and it decodes back
    a, b = ex.answer_span
    assert ex.answer_start < a and b == n - 1
    np.testing.assert_array_equal(ex.input_ids[a:b], enc.ids)
    np.testing.assert_allclose(ex.params[a:b], enc.params, atol=1e-6)
    np.testing.assert_array_equal(ex.param_mask[a:b], enc.mask)
    np.testing.assert_array_equal(ex.regress_mask[a:b], enc.mask)
    decoded = tok.decode(ex.input_ids[a:b], ex.params[a:b])
    assert decoded.problems == []
    assert _structure(decoded.pattern) == _structure(answer)
    # the whole supervised part decodes too (the phrasing before it and the eos are skipped)
    whole = tok.decode(ex.input_ids[ex.answer_start :], ex.params[ex.answer_start :])
    assert _structure(whole.pattern) == _structure(answer)
    # nothing outside the answer pattern is regressed
    outside = np.ones(n, dtype=bool)
    outside[a:b] = False
    assert not ex.regress_mask[outside].any()


def test_edit_source_is_context_with_its_values(tok, inputs):
    source, answer = inputs["source"], skirt_without_waistband()
    ex = build_example(tok, "edit", answer, rng=np.random.default_rng(2), stitch_seed=5, **inputs)
    s0, s1 = ex.source_span
    a0, a1 = ex.answer_span
    assert s1 <= ex.answer_start < a0
    enc = tok.encode(source, seed=5)
    np.testing.assert_array_equal(ex.input_ids[s0:s1], enc.ids)
    np.testing.assert_allclose(ex.params[s0:s1], enc.params, atol=1e-6)
    np.testing.assert_array_equal(ex.param_mask[s0:s1], enc.mask)
    assert enc.mask.any() and not ex.regress_mask[s0:s1].any()
    assert (ex.labels[s0:s1] == IGNORE).all()
    # values only on the two patterns' tokens
    elsewhere = np.ones(len(ex), dtype=bool)
    elsewhere[s0:s1] = elsewhere[a0:a1] = False
    assert not ex.param_mask[elsewhere].any() and (ex.params[elsewhere] == 0).all()
    np.testing.assert_array_equal(ex.regress_mask | ex.param_mask, ex.param_mask)
    decoded = tok.decode(ex.input_ids[s0:s1], ex.params[s0:s1])
    assert decoded.problems == [] and _structure(decoded.pattern) == _structure(source)
    assert INSTRUCTION in _text(tok, ex.input_ids[: ex.answer_start])
    # pre-encoded patterns are used as they are
    pre = build_example(
        tok, "edit", tok.encode(answer, seed=5), rng=np.random.default_rng(2),
        **{**inputs, "source": enc},
    )  # fmt: skip
    np.testing.assert_array_equal(pre.input_ids, ex.input_ids)


@pytest.mark.parametrize("task", ["image", "image_text"])
@pytest.mark.parametrize("n", [1, N_IMAGE])
def test_image_placeholders(tok, inputs, task, n):
    image_id = tok.text.convert_tokens_to_ids(IMAGE_TOKEN)
    ex = build_example(
        tok, task, flared_skirt(), n_image_tokens=n, rng=np.random.default_rng(n), **inputs
    )
    positions = np.flatnonzero(ex.input_ids == image_id)
    assert len(positions) == n
    np.testing.assert_array_equal(ex.image_positions, positions)
    assert ex.image_positions.dtype == np.int64
    np.testing.assert_array_equal(np.diff(positions), np.ones(n - 1))  # one block
    assert (ex.labels[positions] == IGNORE).all() and positions.max() < ex.answer_start
    assert not ex.param_mask[positions].any()


def test_tasks_without_images_ignore_n_image_tokens(tok, inputs):
    image_id = tok.text.convert_tokens_to_ids(IMAGE_TOKEN)
    for task in ("text", "occasion", "edit"):
        ex = build_example(tok, task, _answer(task), n_image_tokens=N_IMAGE, **inputs)
        assert len(ex.image_positions) == 0 and image_id not in ex.input_ids


def test_add_image_token_is_idempotent():
    text = build_text_tokenizer()
    tok = PatternTokenizer(text)
    n = len(text)
    i = add_image_token(text)
    assert add_image_token(text) == i and len(text) == n + 1
    assert text.encode("a <image> b", add_special_tokens=False).count(i) == 1
    assert PatternTokenizer(text).token_ids == tok.token_ids  # pattern ids unchanged


def test_image_tasks_need_the_image_token_added():
    tok = PatternTokenizer(build_text_tokenizer())
    with pytest.raises(ValueError, match="add_image_token"):
        build_prompt(tok, "image", n_image_tokens=2)
    build_prompt(tok, "text", description=DESCRIPTION)  # text tasks do not


# --------------------------------------------------------------------------- prompts


@pytest.mark.parametrize("task", TASKS)
def test_prompt_is_the_prefix_of_the_example(tok, inputs, task):
    for seed in range(6):
        kw = dict(n_image_tokens=N_IMAGE, stitch_seed=seed, **inputs)
        prompt = build_prompt(tok, task, rng=np.random.default_rng(seed), **kw)
        ex = build_example(tok, task, _answer(task), rng=np.random.default_rng(seed), **kw)
        k = ex.answer_start
        assert len(prompt) == prompt.answer_start == k
        np.testing.assert_array_equal(prompt.input_ids, ex.input_ids[:k])
        np.testing.assert_array_equal(prompt.params, ex.params[:k])
        np.testing.assert_array_equal(prompt.param_mask, ex.param_mask[:k])
        np.testing.assert_array_equal(prompt.image_positions, ex.image_positions)
        assert prompt.source_span == ex.source_span and prompt.question_index == ex.question_index
        assert (prompt.labels == IGNORE).all() and not prompt.regress_mask.any()
        assert prompt.answer_span is None and prompt.answer_index is None
        assert _text(tok, prompt.input_ids).endswith(ASSISTANT)


def test_text_inputs_are_taken_literally(tok):
    odd = "  A {curly} skirt, 100% cotton {0}.\n"
    ex = build_prompt(tok, "text", description=odd)
    assert odd.strip() in _text(tok, ex.input_ids)


# --------------------------------------------------------------------------- errors


@pytest.mark.parametrize(
    "task, kwargs, message",
    [
        ("text", {}, "description"),
        ("text", {"description": "   "}, "description"),
        ("text", {"occasion": OCCASION}, "description"),
        ("occasion", {"description": DESCRIPTION}, "occasion"),
        ("image", {}, "n_image_tokens >= 1"),
        ("image", {"n_image_tokens": -1}, "n_image_tokens"),
        ("image", {"n_image_tokens": 1.5}, "integer"),
        ("image_text", {"n_image_tokens": 2}, "description"),
        ("image_text", {"description": DESCRIPTION}, "n_image_tokens >= 1"),
        ("edit", {"instruction": INSTRUCTION}, "source"),
        ("edit", {"source": "skirt", "instruction": INSTRUCTION}, "Pattern or an EncodedPattern"),
        ("edit", {"source": flared_skirt()}, "instruction"),
        ("sketch", {"description": DESCRIPTION}, "unknown task"),
    ],
)
def test_missing_inputs_are_refused(tok, task, kwargs, message):
    with pytest.raises(ValueError, match=message):
        build_prompt(tok, task, **kwargs)
    with pytest.raises(ValueError, match=message):
        build_example(tok, task, flared_skirt(), **kwargs)


def test_bad_answers_are_refused(tok):
    enc = tok.encode(flared_skirt())
    with pytest.raises(ValueError, match="answer"):
        build_example(tok, "text", enc.ids, description=DESCRIPTION)
    cut = type(enc)(enc.ids[:-1], enc.params[:-1], enc.mask[:-1])
    with pytest.raises(ValueError, match="answer"):
        build_example(tok, "text", cut, description=DESCRIPTION)


# --------------------------------------------------------------------------- batching


@pytest.fixture(scope="module")
def batch_examples(tok, inputs):
    kw = dict(n_image_tokens=N_IMAGE, **inputs)
    return [
        build_example(tok, "text", flared_skirt(), **kw),
        build_example(tok, "edit", skirt_without_waistband(), **kw),
        build_example(tok, "image", skirt_without_waistband(), **kw),
    ]


@pytest.mark.parametrize("side", ["right", "left"])
def test_collate_pads(tok, batch_examples, side):
    pad = tok.text.pad_token_id
    image_id = tok.text.convert_tokens_to_ids(IMAGE_TOKEN)
    batch = collate(batch_examples, pad, padding_side=side)
    t = max(len(e) for e in batch_examples)
    assert (
        batch["input_ids"].shape == batch["labels"].shape == batch["attention_mask"].shape == (3, t)
    )
    assert batch["params"].shape == (3, t, 8) and batch["params"].dtype == torch.float32
    assert batch["input_ids"].dtype == batch["labels"].dtype == torch.long
    assert batch["param_mask"].dtype == batch["regress_mask"].dtype == torch.bool
    assert batch["image_positions"].shape == (3, N_IMAGE)
    for i, ex in enumerate(batch_examples):
        n = len(ex)
        real = slice(t - n, t) if side == "left" else slice(0, n)
        pads = slice(0, t - n) if side == "left" else slice(n, t)
        np.testing.assert_array_equal(batch["input_ids"][i, real].numpy(), ex.input_ids)
        np.testing.assert_array_equal(batch["labels"][i, real].numpy(), ex.labels)
        np.testing.assert_array_equal(batch["regress_mask"][i, real].numpy(), ex.regress_mask)
        np.testing.assert_array_equal(batch["param_mask"][i, real].numpy(), ex.param_mask)
        np.testing.assert_allclose(batch["params"][i, real].numpy(), ex.params)
        assert (batch["attention_mask"][i, real] == 1).all()
        assert (batch["input_ids"][i, pads] == pad).all()
        assert (batch["attention_mask"][i, pads] == 0).all()
        assert (batch["labels"][i, pads] == IGNORE).all()
        assert not batch["param_mask"][i, pads].any() and not batch["regress_mask"][i, pads].any()
        start = int(batch["answer_start"][i])
        assert (batch["labels"][i, :start] == IGNORE).all() and batch["labels"][i, start] != IGNORE
        images = batch["image_positions"][i]
        images = images[images >= 0]
        assert len(images) == len(ex.image_positions)
        assert (batch["input_ids"][i, images] == image_id).all()
    if side == "left":  # every prompt row ends at the last column: generation continues there
        assert (batch["attention_mask"][:, -1] == 1).all()
        assert (batch["image_positions"][0] == -1).all()


def test_collate_left_pads_prompts_for_generation(tok, inputs):
    prompts = [
        build_prompt(tok, task, n_image_tokens=N_IMAGE, rng=np.random.default_rng(1), **inputs)
        for task in TASKS
    ]
    batch = collate(prompts, tok.text.pad_token_id, padding_side="left")
    t = batch["input_ids"].shape[1]
    assert (batch["answer_start"] == t).all()
    suffix = tok.text.encode(ASSISTANT, add_special_tokens=False)
    assert (batch["input_ids"][:, t - len(suffix) :] == torch.tensor(suffix)).all()
    assert (batch["labels"] == IGNORE).all()


def test_collate_refuses_bad_arguments(batch_examples):
    with pytest.raises(ValueError, match="padding_side"):
        collate(batch_examples, 0, padding_side="middle")
    with pytest.raises(ValueError, match="at least one"):
        collate([], 0)
