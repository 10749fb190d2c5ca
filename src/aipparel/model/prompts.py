"""Prompting: the chat template, the phrasings of each task, and training examples.

One sample is one turn of a chat::

    <s>you make sewing patterns. user: {question} assistant: {answer}<pattern_start>...<pattern_end></s>

The question is one of several phrasings of the task (:data:`QUESTIONS`); image
tasks put ``n_image_tokens`` ``<image>`` placeholders at the start of the
question (the model writes the image features there), and an editing question
carries the source pattern spliced in as pattern tokens, its values beside them
like any other pattern. The answer is one of several short phrasings
(:data:`ANSWERS`, :data:`EDIT_ANSWERS`) followed by the pattern and the
end-of-sequence token; nothing may follow ``<pattern_end>`` but the eos (the
grammar's rule), so the phrasing leads into the pattern.

Role words are lower case: the built-in text tokenizer spells ``" USER:"`` in 6
tokens and ``" ASSISTANT:"`` in 11, ``" user:"`` and ``" assistant:"`` in 2.

Labels are not shifted (``labels[t]`` is ``input_ids[t]`` or -100, the Hugging
Face convention) and cover the answer only: its phrasing, its pattern and the
eos. ``params`` / ``param_mask`` hold the values of every pattern in the
sequence, the answer's and an edit's source (the model embeds both);
``regress_mask`` marks the answer's only (the regression loss). All three are
aligned with the command token that carries the values: the model reads them at
the position before it.

Phrasings are drawn from a ``numpy.random.Generator`` (question first, then
answer, so a prompt drawn from a generator is a prefix of the example drawn from
an identically seeded one); without one the first phrasing of each is used.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from aipparel.pattern.spec import Pattern
from aipparel.tokenizer import vocab as V
from aipparel.tokenizer.commands import EncodedPattern, PatternTokenizer

TASKS = ("text", "occasion", "image", "image_text", "edit")
IMAGE_TOKEN = "<image>"
TEXT_TOKEN = "<text>"  # a sentence encoder's token state goes here (text_tokens > 0)
#: the text field that a sentence encoder reads in place of the decoder, per task
TEXT_FIELD = {
    "text": "description",
    "image_text": "description",
    "occasion": "occasion",
    "edit": "instruction",
}
IGNORE = -100  # the label of an unsupervised position

SYSTEM = "you make sewing patterns."
USER = " user:"
ASSISTANT = " assistant:"

#: question phrasings per task. ``{image}`` and ``{pattern}`` are spliced in as
#: tokens (image placeholders, the source pattern); the other fields are text.
QUESTIONS: dict[str, tuple[str, ...]] = {
    "text": (
        "Make a sewing pattern for this garment: {description}",
        "{description} Can you create the sewing pattern for it?",
        "I would like to sew the following design. {description} What is its pattern?",
        "Give me the panels and stitches of this garment: {description}",
        "Please draft a pattern for this design: {description}",
        "What sewing pattern makes this garment? {description}",
    ),
    "occasion": (
        "{occasion} Make a sewing pattern for an outfit that suits it.",
        "{occasion} What could I wear? Please give me a sewing pattern.",
        "Design a garment for this occasion and give its sewing pattern: {occasion}",
        "I need something to wear. {occasion} Can you create a pattern?",
        "Suggest a garment for the occasion below, as a sewing pattern. {occasion}",
    ),
    "image": (
        "{image} Make the sewing pattern of the garment in this image.",
        "{image} What sewing pattern would produce this garment?",
        "{image} Please generate a sewing pattern for the outfit in the picture.",
        "{image} Can you recover the panels and stitches of this garment?",
        "{image} I want to sew the garment shown here. Create its pattern.",
    ),
    "image_text": (
        "{image} Make a sewing pattern for the garment in this image. {description}",
        "{image} This picture shows a garment. {description} Generate its sewing pattern.",
        "{image} Using the photo and this description, create the pattern: {description}",
        "{image} {description} Please make a pattern that matches both the image and the text.",
        "{image} {description} What is the sewing pattern of this garment?",
    ),
    "edit": (
        "Here is a sewing pattern: {pattern} {instruction}",
        "{pattern} Change this pattern as follows. {instruction}",
        "Edit the pattern below. {instruction} {pattern}",
        "I have this pattern: {pattern} Please modify it. {instruction}",
        "{instruction} The pattern to change is {pattern}",
    ),
}

#: answer phrasings that lead into the pattern
ANSWERS: tuple[str, ...] = (
    "Here is the sewing pattern:",
    "Sure. This is the pattern:",
    "The sewing pattern is",
    "Here are the panels and stitches:",
    "This pattern should work:",
    "Here is a pattern for it:",
)
EDIT_ANSWERS: tuple[str, ...] = (
    "Here is the edited pattern:",
    "Done. The changed pattern is",
    "This is the pattern after the change:",
    "Here is the new sewing pattern:",
    "Sure, the modified pattern:",
)

#: the inputs each task needs ("image" means n_image_tokens >= 1)
REQUIRED: dict[str, tuple[str, ...]] = {
    "text": ("description",),
    "occasion": ("occasion",),
    "image": ("image",),
    "image_text": ("image", "description"),
    "edit": ("source", "instruction"),
}

_SPLICE = re.compile(r"\{(image|pattern)\}")


def answers_for(task: str) -> tuple[str, ...]:
    return EDIT_ANSWERS if task == "edit" else ANSWERS


def add_image_token(text_tokenizer, token: str = IMAGE_TOKEN) -> int:
    """Add ``<image>`` (or ``token``) as a special token (idempotent); its id.

    Call it before building the model: the embedding table must cover it."""
    if token not in text_tokenizer.get_vocab():
        text_tokenizer.add_special_tokens(
            {"additional_special_tokens": [token]}, replace_extra_special_tokens=False
        )
    return int(text_tokenizer.convert_tokens_to_ids(token))


def add_text_token(text_tokenizer) -> int:
    """Add ``<text>``, the sentence encoder's placeholder (idempotent); its id."""
    return add_image_token(text_tokenizer, TEXT_TOKEN)


def _image_id(text_tokenizer, token: str = IMAGE_TOKEN) -> int:
    i = text_tokenizer.convert_tokens_to_ids(token)
    unk = text_tokenizer.unk_token_id
    if i is None or (i == unk and text_tokenizer.unk_token != token):
        add = "add_image_token" if token == IMAGE_TOKEN else "add_text_token"
        raise ValueError(
            f"{token!r} is not in the text tokenizer: call {add}(tok.text) "
            "before building such examples (and before sizing the model's embeddings)"
        )
    return int(i)


@dataclass
class Example:
    """One tokenized chat turn (or a prompt: the same up to ``assistant:``)."""

    input_ids: np.ndarray  # (L,) int64
    labels: np.ndarray  # (L,) int64, IGNORE outside the answer
    params: np.ndarray  # (L, 8) float32, normalised values of every pattern token
    param_mask: np.ndarray  # (L, 8) bool, the channels each token carries (all patterns)
    regress_mask: np.ndarray  # (L, 8) bool, the answer pattern's channels only
    image_positions: np.ndarray  # (n_image_tokens,) int64, indices of the placeholders
    task: str
    answer_start: int  # index of the first answer token (== L for a prompt)
    answer_span: tuple[int, int] | None = None  # [start, end) of the answer pattern
    source_span: tuple[int, int] | None = None  # [start, end) of an edit's source pattern
    question_index: int = 0  # which phrasing of QUESTIONS[task]
    answer_index: int | None = None  # which phrasing of answers_for(task); None for a prompt
    text_positions: np.ndarray | None = None  # indices of the <text> placeholders (or None)

    def __len__(self) -> int:
        return len(self.input_ids)


class _Sequence:
    """Accumulates token ids with their values; adjacent text is encoded in one go."""

    def __init__(self, tok: PatternTokenizer):
        self.tok = tok
        self.ids: list[np.ndarray] = []
        self.params: list[np.ndarray] = []
        self.mask: list[np.ndarray] = []
        self.regress: list[np.ndarray] = []
        self.length = 0
        self._text = ""

    def text(self, s: str) -> None:
        self._text += s

    def flush(self) -> None:
        s, self._text = self._text, ""
        if s:
            self.tokens(self.tok.text.encode(s, add_special_tokens=False))

    def tokens(self, ids) -> None:
        ids = np.asarray(ids, dtype=np.int64).reshape(-1)
        n = len(ids)
        self._chunk(ids, np.zeros((n, V.N_CHANNELS)), np.zeros((n, V.N_CHANNELS), bool), False)

    def splice(self, ids) -> tuple[int, int]:
        """Special tokens: the text before them ends without trailing whitespace."""
        self._text = self._text.rstrip()
        self.flush()
        start = self.length
        self.tokens(ids)
        return start, self.length

    def pattern(self, enc: EncodedPattern, regress: bool) -> tuple[int, int]:
        self._text = self._text.rstrip()
        self.flush()
        start = self.length
        self._chunk(np.asarray(enc.ids, dtype=np.int64), enc.params, enc.mask, regress)
        return start, self.length

    def _chunk(self, ids, params, mask, regress: bool) -> None:
        mask = np.asarray(mask, dtype=bool)
        self.ids.append(ids)
        self.params.append(np.asarray(params, dtype=np.float32))
        self.mask.append(mask)
        self.regress.append(mask.copy() if regress else np.zeros_like(mask))
        self.length += len(ids)

    def arrays(self):
        self.flush()
        return (
            np.concatenate(self.ids),
            np.concatenate(self.params),
            np.concatenate(self.mask),
            np.concatenate(self.regress),
        )


def _encoded(tok: PatternTokenizer, pattern, seed: int | None, what: str) -> EncodedPattern:
    if isinstance(pattern, EncodedPattern):
        ids = np.asarray(pattern.ids)
        if (
            len(ids) < 2
            or ids[0] != tok.id(V.PATTERN_START)
            or ids[-1] != tok.id(V.PATTERN_END)
            or np.shape(pattern.params) != (len(ids), V.N_CHANNELS)
            or np.shape(pattern.mask) != (len(ids), V.N_CHANNELS)
        ):
            raise ValueError(f"{what}: not an encoded pattern of this tokenizer")
        return pattern
    if isinstance(pattern, Pattern):
        return tok.encode(pattern, seed=seed)
    raise ValueError(
        f"{what}: expected a Pattern or an EncodedPattern, got {type(pattern).__name__}"
    )


def _check_inputs(task: str, fields: dict[str, str | None], source, n_image_tokens) -> None:
    if task not in TASKS:
        raise ValueError(f"unknown task {task!r}; the tasks are {', '.join(TASKS)}")
    if isinstance(n_image_tokens, bool) or not isinstance(n_image_tokens, (int, np.integer)):
        raise ValueError(f"n_image_tokens must be an integer, got {n_image_tokens!r}")
    if n_image_tokens < 0:
        raise ValueError(f"n_image_tokens must be >= 0, got {n_image_tokens}")
    have = {
        "image": n_image_tokens >= 1,
        "source": source is not None,
        **{k: isinstance(v, str) and bool(v.strip()) for k, v in fields.items()},
    }
    missing = [k for k in REQUIRED[task] if not have[k]]
    if missing:
        needs = " and ".join("n_image_tokens >= 1" if k == "image" else k for k in REQUIRED[task])
        got = ", ".join("n_image_tokens >= 1" if k == "image" else k for k in missing)
        raise ValueError(f"task {task!r} needs {needs}; missing: {got}")


def _choose(rng: np.random.Generator | None, n: int) -> int:
    return 0 if rng is None else int(rng.integers(n))


def _prompt(
    tok, task, description, occasion, instruction, source, n_image_tokens, rng, seed, text_tokens=0
):
    fields = {"description": description, "occasion": occasion, "instruction": instruction}
    _check_inputs(task, fields, source, n_image_tokens)
    fields = {
        k: v.replace("\x00", "").strip() if isinstance(v, str) else v for k, v in fields.items()
    }
    encoded_field = TEXT_FIELD.get(task) if text_tokens else None
    if encoded_field is not None:  # the sentence encoder reads it: placeholders here
        fields[encoded_field] = "\x00"
    q = _choose(rng, len(QUESTIONS[task]))
    seq = _Sequence(tok)
    bos = tok.text.bos_token_id
    if bos is not None:
        seq.tokens([bos])
    seq.text(SYSTEM + USER + " ")
    image_positions = np.zeros(0, dtype=np.int64)
    text_positions = None
    source_span = None
    pieces = _SPLICE.split(QUESTIONS[task][q])  # text, marker, text, marker, ...
    for k, piece in enumerate(pieces):
        if k % 2 == 0:
            before, *after = piece.format(**fields).split("\x00")
            seq.text(before)
            for rest in after:
                a, b = seq.splice([_image_id(tok.text, TEXT_TOKEN)] * int(text_tokens))
                text_positions = np.arange(a, b, dtype=np.int64)
                seq.text(rest)
        elif piece == "image":
            a, b = seq.splice([_image_id(tok.text)] * n_image_tokens)
            image_positions = np.arange(a, b, dtype=np.int64)
        else:
            source_span = seq.pattern(_encoded(tok, source, seed, "source"), regress=False)
    seq.text(ASSISTANT)
    seq.flush()
    return seq, q, (image_positions, text_positions), source_span


def _example(seq: _Sequence, task, q, a, positions, source_span, answer_start, answer_span):
    image_positions, text_positions = positions
    ids, params, mask, regress = seq.arrays()
    labels = np.full(len(ids), IGNORE, dtype=np.int64)
    labels[answer_start:] = ids[answer_start:]
    return Example(
        input_ids=ids,
        labels=labels,
        params=params,
        param_mask=mask,
        regress_mask=regress,
        image_positions=image_positions,
        task=task,
        answer_start=answer_start,
        answer_span=answer_span,
        source_span=source_span,
        question_index=q,
        answer_index=a,
        text_positions=text_positions,
    )


def build_prompt(
    tok: PatternTokenizer,
    task: str,
    *,
    description: str | None = None,
    occasion: str | None = None,
    instruction: str | None = None,
    source: Pattern | EncodedPattern | None = None,
    n_image_tokens: int = 0,
    rng: np.random.Generator | None = None,
    stitch_seed: int | None = None,
    text_tokens: int = 0,
) -> Example:
    """The prompt of a task, up to and including ``assistant:`` (what generation
    continues); labels all IGNORE, regress_mask all False. Inputs a task does not
    use are ignored; a missing one raises ValueError. With ``text_tokens`` > 0
    the task's text (:data:`TEXT_FIELD`) is not spelled out but left to a
    sentence encoder: that many ``<text>`` placeholders stand in its place."""
    seq, q, images, source_span = _prompt(
        tok,
        task,
        description,
        occasion,
        instruction,
        source,
        n_image_tokens,
        rng,
        stitch_seed,
        text_tokens,
    )
    return _example(seq, task, q, None, images, source_span, seq.length, None)


def build_example(
    tok: PatternTokenizer,
    task: str,
    answer: Pattern | EncodedPattern,
    *,
    description: str | None = None,
    occasion: str | None = None,
    instruction: str | None = None,
    source: Pattern | EncodedPattern | None = None,
    n_image_tokens: int = 0,
    rng: np.random.Generator | None = None,
    stitch_seed: int | None = None,
    text_tokens: int = 0,
) -> Example:
    """A training example: the prompt, then an answer phrasing, ``answer``'s pattern
    tokens and the eos, which alone are supervised. ``stitch_seed`` picks the
    stitch-tag permutation of the answer and of an edit's source (the tokenizer's
    default when None); already-encoded patterns are used as they are."""
    eos = tok.text.eos_token_id
    if eos is None:
        raise ValueError("the text tokenizer has no eos token: the answer cannot end")
    seq, q, images, source_span = _prompt(
        tok,
        task,
        description,
        occasion,
        instruction,
        source,
        n_image_tokens,
        rng,
        stitch_seed,
        text_tokens,
    )
    enc = _encoded(tok, answer, stitch_seed, "answer")
    answer_start = seq.length
    phrasings = answers_for(task)
    a = _choose(rng, len(phrasings))
    seq.text(" " + phrasings[a])
    answer_span = seq.pattern(enc, regress=True)
    seq.tokens([eos])
    return _example(seq, task, q, a, images, source_span, answer_start, answer_span)


def collate(
    examples: Sequence[Example], pad_id: int, padding_side: str = "right"
) -> dict[str, object]:
    """A padded batch as torch tensors.

    ``padding_side="right"`` for training, ``"left"`` for batched generation (every
    prompt then ends at the last column). Keys: input_ids (B, T), attention_mask
    (B, T), labels (B, T) with IGNORE on padding, params (B, T, 8) float32,
    param_mask / regress_mask (B, T, 8) bool, image_positions (B, N) with -1 where
    a row has fewer placeholders, answer_start (B,); positions are in padded
    coordinates."""
    import torch

    if padding_side not in ("right", "left"):
        raise ValueError(f"padding_side must be 'right' or 'left', got {padding_side!r}")
    if not examples:
        raise ValueError("collate needs at least one example")
    b = len(examples)
    t = max(len(ex) for ex in examples)
    n_img = max(len(ex.image_positions) for ex in examples)
    ids = np.full((b, t), pad_id, dtype=np.int64)
    attn = np.zeros((b, t), dtype=np.int64)
    labels = np.full((b, t), IGNORE, dtype=np.int64)
    params = np.zeros((b, t, V.N_CHANNELS), dtype=np.float32)
    pmask = np.zeros((b, t, V.N_CHANNELS), dtype=bool)
    rmask = np.zeros((b, t, V.N_CHANNELS), dtype=bool)
    images = np.full((b, n_img), -1, dtype=np.int64)
    answer_start = np.zeros(b, dtype=np.int64)
    for i, ex in enumerate(examples):
        n = len(ex)
        off = t - n if padding_side == "left" else 0
        ids[i, off : off + n] = ex.input_ids
        attn[i, off : off + n] = 1
        labels[i, off : off + n] = ex.labels
        params[i, off : off + n] = ex.params
        pmask[i, off : off + n] = ex.param_mask
        rmask[i, off : off + n] = ex.regress_mask
        images[i, : len(ex.image_positions)] = ex.image_positions + off
        answer_start[i] = ex.answer_start + off
    return {
        "input_ids": torch.from_numpy(ids),
        "attention_mask": torch.from_numpy(attn),
        "labels": torch.from_numpy(labels),
        "params": torch.from_numpy(params),
        "param_mask": torch.from_numpy(pmask),
        "regress_mask": torch.from_numpy(rmask),
        "image_positions": torch.from_numpy(images),
        "answer_start": torch.from_numpy(answer_start),
    }
