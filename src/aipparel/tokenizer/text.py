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
