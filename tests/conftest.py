"""Shared fixtures: the reference sewing patterns in ../shared/reference.

The reference folder sits beside the repository (``<repo>/../shared/reference``)
and is never copied into the project. Tests that need it skip when it is absent.
"""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import pytest

REFERENCE_DIR = Path(__file__).resolve().parents[2] / "shared" / "reference"
SKIP_MESSAGE = (
    "../shared/reference not found: reference-data tests need the shared reference folder"
)


def _require(path: Path) -> Path:
    if not REFERENCE_DIR.is_dir():
        pytest.skip(SKIP_MESSAGE)
    if not path.exists():
        pytest.skip(f"{path} not found: the shared reference folder is incomplete")
    return path


@pytest.fixture(scope="session")
def reference_dir() -> Path:
    """``../shared/reference`` (skips the test when the folder is absent)."""
    return _require(REFERENCE_DIR)


@pytest.fixture(scope="session")
def reference_records(reference_dir: Path) -> list[dict]:
    """The 1,500 lines of garmentcode/patterns.jsonl.gz, parsed:
    ``{"id": ..., "design": {...}, "specification": {...}}`` each."""
    path = _require(reference_dir / "garmentcode" / "patterns.jsonl.gz")
    with gzip.open(path, "rt", encoding="utf-8") as f:
        return [json.loads(line) for line in f if line.strip()]


@pytest.fixture(scope="session")
def example_specs(reference_dir: Path) -> list[tuple[str, dict]]:
    """(name, specification dict) for GarmentCode's 4 example patterns and the 2
    specifications the original AIpparel model produced, in that order."""
    examples = sorted(_require(reference_dir / "garmentcode" / "examples").glob("*.json"))
    outputs = sorted(_require(reference_dir / "aipparel_outputs").glob("*_specification.json"))
    return [(p.stem, json.loads(p.read_text(encoding="utf-8"))) for p in examples + outputs]


def assert_same_labels(rec_id: str, pred, gt) -> None:
    """Every reference panel's label, edge labels and edge kinds are reproduced
    (used by the builder tests; panels are matched by name)."""
    for name, g in gt.panels.items():
        p = pred.panels[name]
        assert p.label == g.label, (rec_id, name)
        assert [e.label for e in p.edges] == [e.label for e in g.edges], (rec_id, name)
        assert [e.kind for e in p.edges] == [e.kind for e in g.edges], (rec_id, name)


@pytest.fixture(scope="session")
def tiny_model_dir(tmp_path_factory) -> Path:
    """A saved, untrained AIpparel model small enough for tests (32 wide, 1
    layer), with the picture and sentence encoders of the shipped one."""
    import torch

    from aipparel.model import (
        AIpparelConfig,
        AIpparelModel,
        add_image_token,
        add_text_token,
        small_llama,
    )
    from aipparel.tokenizer import PatternTokenizer, build_text_tokenizer

    text = build_text_tokenizer()
    add_image_token(text)
    add_text_token(text)
    tok = PatternTokenizer(text)
    torch.manual_seed(0)
    cfg = AIpparelConfig(hidden_size=32, image_encoder="efficientnet-lite0", image_size=64,
                         text_encoder="all-minilm-l6-v2")  # fmt: skip
    model = AIpparelModel(small_llama(tok, hidden=32, layers=1, heads=2), tok, cfg)
    return model.save_pretrained(tmp_path_factory.mktemp("m") / "tiny")


#: modules `make test-fast` leaves out (the slowest: training, the model and its
#: harness, the web app, exports, dataset builds, drapes, the fuzzer); `make test` runs all
SLOW_MODULES = {
    "test_app", "test_dataset", "test_designer", "test_drape", "test_edits", "test_evaluate_model", "test_export",
    "test_fuzz", "test_gcd", "test_model", "test_planner", "test_tokenize_cli",
    "test_tokenizer_robustness", "test_train", "test_train_data",
}  # fmt: skip


def pytest_collection_modifyitems(config, items) -> None:
    for item in items:
        if item.module is not None and item.module.__name__.rsplit(".", 1)[-1] in SLOW_MODULES:
            item.add_marker(pytest.mark.slow)
