"""Text tokenizers: any Hugging Face tokenizer, or a small built-in one.

The pattern tokenizer works with any ``transformers`` tokenizer (a LLaMA
tokenizer for the paper's model, a local folder via :func:`load_text_tokenizer`).
For the small default model and for tests, :func:`build_text_tokenizer` trains a
byte-level BPE offline in well under a second on a built-in corpus (GarmentCode
panel names and garment vocabulary), so nothing is downloaded. Byte-level means
any text still encodes.
"""

from __future__ import annotations

import functools
import json
import os
from pathlib import Path

from aipparel.tokenizer.vocab import ALL_TOKENS

SPECIAL = {"bos_token": "<s>", "eos_token": "</s>", "pad_token": "<pad>", "unk_token": "<unk>"}

#: GarmentCodeData panel classes (the names the original tokenizer orders panels by)
_PANEL_WORDS = """left_btorso left_ftorso right_ftorso right_btorso skirt_front skirt_back wb_back
wb_front left_sleeve_b left_sleeve_f right_sleeve_f right_sleeve_b sl_left_cuff_skirt_f
sl_left_cuff_skirt_b sl_right_cuff_skirt_b sl_right_cuff_skirt_f sl_left_cuff_b sl_left_cuff_f
sl_right_cuff_f sl_right_cuff_b pant_f_l pant_b_l pant_f_r pant_b_r left_collar_front
left_collar_back right_collar_front right_collar_back left_hood right_hood pant_l_cuff_skirt_f
pant_l_cuff_skirt_b pant_r_cuff_skirt_b pant_r_cuff_skirt_f pant_l_cuff_f pant_l_cuff_b
pant_r_cuff_f pant_r_cuff_b""".split()
_INDEXED = [
    f"{stem}_{i}" for stem in ("skirt_panel", "skirt_front", "skirt_back") for i in range(15)
] + [f"ins_skirt_{side}_{i}" for side in ("front", "back") for i in range(8)]
_TEXT = """a the of and with without to in on for is are this that it its what which how
sewing pattern garment dress shirt top blouse skirt pants trousers jumpsuit hoodie hood jacket
sleeve sleeves sleeveless long short length knee ankle floor mini midi maxi wide narrow fitted
loose flared straight pencil circle pleated godet tiered levels asymmetric symmetric waistband
waist hip bust collar lapel turtle neckline neck v square round boat scoop sweetheart curvy
front back left right cuff cuffs strapless armhole shoulder hem edit change make add remove
longer shorter wider tighter occasion wear party wedding garden office beach dinner casual formal
summer winter evening day outfit design panel panels stitch stitches image picture photo describe
user assistant answer question please can you i want would like generate create here"""


def _corpus() -> list[str]:
    names = _PANEL_WORDS + _INDEXED
    words = _TEXT.split()
    lines = [" ".join(names[i : i + 8]) for i in range(0, len(names), 8)]
    lines += [" ".join(words[i : i + 12]) for i in range(0, len(words), 12)]
    return lines * 4


@functools.lru_cache(maxsize=4)
def _trained(vocab_size: int):
    from tokenizers import Tokenizer, decoders, models, pre_tokenizers, trainers

    tok = Tokenizer(models.BPE(unk_token=None))
    tok.pre_tokenizer = pre_tokenizers.ByteLevel(add_prefix_space=False)
    tok.decoder = decoders.ByteLevel()
    trainer = trainers.BpeTrainer(
        vocab_size=vocab_size,
        special_tokens=list(SPECIAL.values()),
        initial_alphabet=pre_tokenizers.ByteLevel.alphabet(),
        show_progress=False,
    )
    tok.train_from_iterator(_corpus(), trainer=trainer)
    return tok.to_str()


def build_text_tokenizer(vocab_size: int = 1000):
    """A small byte-level BPE text tokenizer (``PreTrainedTokenizerFast``), trained
    offline on the built-in corpus; deterministic for a given vocabulary size."""
    from tokenizers import Tokenizer
    from transformers import PreTrainedTokenizerFast

    tok = PreTrainedTokenizerFast(
        tokenizer_object=Tokenizer.from_str(_trained(vocab_size)), **SPECIAL
    )
    return tok


def load_text_tokenizer(path: str | os.PathLike):
    """A Hugging Face tokenizer from a local folder (never from a hub)."""
    from transformers import AutoTokenizer

    path = Path(path)
    if not path.is_dir():
        raise FileNotFoundError(f"{path}: not a tokenizer folder")
    return AutoTokenizer.from_pretrained(str(path), local_files_only=True)


#: the tokenizer classes that are a ``tokenizer.json`` and nothing else
_PLAIN_CLASSES = ("TokenizersBackend", "PreTrainedTokenizerFast")


def read_text_tokenizer(path: str | os.PathLike):
    """A saved model's text tokenizer: a :class:`TokenizerFile` where the folder
    holds a plain ``tokenizers`` tokenizer (the shipped model's), else
    :func:`load_text_tokenizer`'s Hugging Face tokenizer (a LLaMA one, say)."""
    path = Path(path)
    try:
        config = json.loads((path / "tokenizer_config.json").read_text())
    except (OSError, ValueError):
        config = {}
    if config.get("tokenizer_class") in _PLAIN_CLASSES and (path / "tokenizer.json").exists():
        return TokenizerFile(path)
    return load_text_tokenizer(path)


class TokenizerFile:
    """A saved ``tokenizer.json`` read with the ``tokenizers`` library alone.

    It answers the part of a Hugging Face fast tokenizer that the pattern
    tokenizer, the prompts and the decoder use (``encode``, ``decode``,
    ``convert_tokens_to_ids``, the special tokens and their ids, ``len``,
    ``get_vocab``, adding special tokens, ``save_pretrained``) with the same
    results (``tests/test_tokenizer.py`` compares them), and spares
    ``aipparel generate`` the second transformers takes to import.
    """

    def __init__(self, path: str | os.PathLike):
        from tokenizers import Tokenizer

        path = Path(path)
        self._config = json.loads((path / "tokenizer_config.json").read_text())
        self._tok = Tokenizer.from_file(str(path / "tokenizer.json"))
        if self._tok.truncation is not None or self._tok.padding is not None:
            raise ValueError(f"{path}: a tokenizer that truncates or pads is not a plain one")
        if self._config.get("clean_up_tokenization_spaces"):
            raise ValueError(f"{path}: clean_up_tokenization_spaces is not supported here")
        self._extra = list(self._config.get("extra_special_tokens") or [])

    # the named special tokens, as tokenizer_config.json gives them
    def _named(self, key: str) -> str | None:
        value = self._config.get(key)
        return value.get("content") if isinstance(value, dict) else value

    bos_token = property(lambda self: self._named("bos_token"))
    eos_token = property(lambda self: self._named("eos_token"))
    pad_token = property(lambda self: self._named("pad_token"))
    unk_token = property(lambda self: self._named("unk_token"))
    bos_token_id = property(lambda self: self._id_or_none(self.bos_token))
    eos_token_id = property(lambda self: self._id_or_none(self.eos_token))
    pad_token_id = property(lambda self: self._id_or_none(self.pad_token))
    unk_token_id = property(lambda self: self._id_or_none(self.unk_token))

    def _id_or_none(self, token):
        return None if token is None else self._tok.token_to_id(token)

    @property
    def all_special_tokens(self) -> list[str]:
        named = [self.bos_token, self.eos_token, self.unk_token, self.pad_token]
        out = []
        for t in [*named, *self._extra]:
            if t is not None and t not in out:
                out.append(t)
        return out

    @property
    def all_special_ids(self) -> list[int]:
        return [self._tok.token_to_id(t) for t in self.all_special_tokens]

    def __len__(self) -> int:
        return self._tok.get_vocab_size(with_added_tokens=True)

    def get_vocab(self) -> dict[str, int]:
        return self._tok.get_vocab(with_added_tokens=True)

    def convert_tokens_to_ids(self, tokens):
        if isinstance(tokens, str):
            i = self._tok.token_to_id(tokens)
            return self.unk_token_id if i is None else i
        return [self.convert_tokens_to_ids(t) for t in tokens]

    def encode(self, text: str, add_special_tokens: bool = True) -> list[int]:
        return self._tok.encode(text, add_special_tokens=add_special_tokens).ids

    def decode(self, ids, skip_special_tokens: bool = False) -> str:
        if hasattr(ids, "tolist"):
            ids = ids.tolist()
        if isinstance(ids, int):
            ids = [ids]
        return self._tok.decode([int(i) for i in ids], skip_special_tokens=skip_special_tokens)

    def add_special_tokens(self, special: dict, replace_extra_special_tokens: bool = True) -> int:
        """Only ``{"additional_special_tokens": [...]}``, as :func:`add_pattern_tokens`
        and :func:`aipparel.model.prompts.add_text_token` call it."""
        from tokenizers import AddedToken

        if set(special) != {"additional_special_tokens"}:
            raise ValueError(
                f"only additional special tokens can be added here, not {set(special)}"
            )
        new = [t for t in special["additional_special_tokens"] if t not in self.get_vocab()]
        added = self._tok.add_special_tokens([AddedToken(t, special=True) for t in new])
        if replace_extra_special_tokens:
            self._extra = list(special["additional_special_tokens"])
        else:
            self._extra += [t for t in special["additional_special_tokens"] if t not in self._extra]
        return added

    def save_pretrained(self, path: str | os.PathLike) -> tuple[str, str]:
        path = Path(path)
        path.mkdir(parents=True, exist_ok=True)
        self._tok.save(str(path / "tokenizer.json"))
        config = dict(self._config, extra_special_tokens=list(self._extra))
        (path / "tokenizer_config.json").write_text(json.dumps(config, indent=2) + "\n")
        return str(path / "tokenizer_config.json"), str(path / "tokenizer.json")


def add_pattern_tokens(text_tokenizer) -> dict[str, int]:
    """Add the 122 pattern tokens as special tokens (idempotent); token -> id."""
    missing = [t for t in ALL_TOKENS if t not in text_tokenizer.get_vocab()]
    if missing:
        text_tokenizer.add_special_tokens(
            {"additional_special_tokens": missing}, replace_extra_special_tokens=False
        )
    ids = {t: text_tokenizer.convert_tokens_to_ids(t) for t in ALL_TOKENS}
    if len(set(ids.values())) != len(ALL_TOKENS):
        raise ValueError("the text tokenizer does not give the 122 pattern tokens distinct ids")
    return ids
