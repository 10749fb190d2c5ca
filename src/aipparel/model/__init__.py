"""The AIpparel model: a Hugging Face backbone with regression heads and
positional embeddings, its prompts, and generation."""

from aipparel.model.generation import Generated
from aipparel.model.model import AIpparelConfig, AIpparelModel, build_model, small_llama
from aipparel.model.prompts import (
    TASKS,
    Example,
    add_image_token,
    add_text_token,
    build_example,
    build_prompt,
    collate,
)

__all__ = [
    "TASKS",
    "AIpparelConfig",
    "AIpparelModel",
    "Example",
    "Generated",
    "add_image_token",
    "add_text_token",
    "build_example",
    "build_model",
    "build_prompt",
    "collate",
    "small_llama",
]
