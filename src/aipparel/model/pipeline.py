"""Sewing patterns from a sentence, a picture, both, an occasion, or a pattern and
an instruction: ``aipparel.generate(...)`` and ``aipparel generate``.

The task follows from what is given:

| given | task |
|---|---|
| ``text`` | description |
| ``occasion`` | occasion |
| ``image`` | image |
| ``image`` and ``text`` | image + text |
| ``pattern`` and ``instruction`` | edit |

``num_samples`` patterns are drawn at once (greedy for one sample unless a
temperature is given; temperature 0.7 by default for several), and returned
valid first: an output that fails validation is never the only answer when a
valid one was drawn. The model is the shipped one (``models/aipparel-small``
in the repository, or ``$AIPPAREL_MODEL``) unless another is given.
"""

from __future__ import annotations

import io
import json
import os
from dataclasses import dataclass, field
from pathlib import Path

from aipparel.pattern.spec import Pattern

__all__ = [
    "DEFAULT_MODEL",
    "GenerateError",
    "Generation",
    "Request",
    "generate",
    "load_model",
    "prepare",
    "run",
    "write_outputs",
]

DEFAULT_MODEL = Path(__file__).resolve().parents[3] / "models" / "aipparel-small"


class GenerateError(ValueError):
    """Inputs that cannot be generated from; ``str()`` is one line."""


@dataclass
class Generation:
    """One generated pattern and what is known about it."""

    pattern: Pattern
    task: str
    valid: bool
    decodable: bool  # the token stream decoded without structural problems
    findings: list = field(default_factory=list)  # aipparel.validate's findings
    problems: list = field(default_factory=list)  # decoding problems
    prompt: str = ""
    seed: int | None = None


_MODELS: dict[str, object] = {}


def model_path(path: str | os.PathLike | None = None) -> Path:
    """The model folder: ``path``, else ``$AIPPAREL_MODEL``, else the shipped one."""
    return Path(path or os.environ.get("AIPPAREL_MODEL") or DEFAULT_MODEL)


def load_model(path: str | os.PathLike | None = None):
    """The AIpparel model in ``path`` (kept loaded for later calls)."""
    from aipparel.model.model import AIpparelModel

    p = model_path(path)
    key = str(p.resolve())
    if key not in _MODELS:
        if not (p / "aipparel_config.json").exists():
            raise GenerateError(f"{p}: not a saved AIpparel model (no aipparel_config.json)")
        # the decoder is read when a prompt needs it: the designer answers most
        _MODELS[key] = AIpparelModel.from_pretrained(p, defer_backbone=True)
    return _MODELS[key]


def _png(image) -> bytes:
    """PNG bytes of an image given as a path, bytes or a PIL image."""
    from PIL import Image, UnidentifiedImageError

    if isinstance(image, Image.Image):
        img = image
    else:
        try:
            data = image if isinstance(image, (bytes, bytearray)) else Path(image).read_bytes()
        except FileNotFoundError:
            raise GenerateError(f"{image}: no such image file") from None
        except OSError as err:
            raise GenerateError(f"{image}: cannot read: {err.strerror or err}") from None
        try:
            img = Image.open(io.BytesIO(data))
            img.load()
        except (UnidentifiedImageError, OSError, ValueError):
            where = image if not isinstance(image, (bytes, bytearray)) else "image"
            raise GenerateError(f"{where}: not a readable picture (PNG, JPEG, ...)") from None
    buf = io.BytesIO()
    img.convert("RGB").save(buf, format="PNG")
    return buf.getvalue()


def _task(text, image, occasion, pattern, instruction) -> str:
    for name, value in (("text", text), ("occasion", occasion), ("instruction", instruction)):
        if value is not None and (not isinstance(value, str) or not value.strip()):
            raise GenerateError(f"{name}: empty; give some words")
    if instruction is not None and pattern is None:
        raise GenerateError("instruction: an edit needs the pattern to edit (pattern=...)")
    if pattern is not None:
        if instruction is None:
            raise GenerateError("pattern: say how to change it (instruction=...)")
        if text is not None or image is not None or occasion is not None:
            raise GenerateError("an edit takes a pattern and an instruction only")
        return "edit"
    if occasion is not None:
        if text is not None or image is not None:
            raise GenerateError("occasion: give it alone (not with text or an image)")
        return "occasion"
    if image is not None:
        return "image_text" if text is not None else "image"
    if text is not None:
        return "description"
    raise GenerateError(
        "nothing to generate from: give text, an image, an occasion, or a pattern and an instruction"
    )


@dataclass
class Request:
    """One generation request, checked and turned into a prompt
    (:func:`prepare`); :func:`run` generates a list of them in shared batches."""

    task: str
    prompt: object
    words: str | None
    png: bytes | None
    num_samples: int
    temperature: float
    top_p: float
    seed: int
    max_new_tokens: int
    shown: str
    design: bool = True  # the model's garment designer where it has one (else the decoder)

    def batch_key(self) -> tuple:
        """Requests with equal keys are generated in one batch."""
        return (
            self.png is not None,
            self.words is not None,
            self.temperature,
            self.top_p,
            self.seed,
            self.max_new_tokens,
            self.design,
        )


def prepare(
    text: str | None = None,
    *,
    image=None,
    occasion: str | None = None,
    pattern: Pattern | str | os.PathLike | dict | None = None,
    instruction: str | None = None,
    model=None,
    num_samples: int = 1,
    temperature: float | None = None,
    top_p: float = 1.0,
    seed: int = 0,
    max_new_tokens: int = 1500,
    design: bool = True,
) -> Request:
    """Check the inputs (:class:`GenerateError` names the bad one) and build the
    prompt for ``model`` (a loaded model, or a folder)."""
    from aipparel.model.prompts import build_prompt
    from aipparel.model.tasks import IMAGE_TASKS, PROMPT_TASK
    from aipparel.pattern.errors import SpecError
    from aipparel.pattern.spec import load_pattern

    task = _task(text, image, occasion, pattern, instruction)
    if not isinstance(num_samples, int) or num_samples < 1:
        raise GenerateError(f"num_samples: must be a whole number >= 1, got {num_samples!r}")
    if temperature is not None and temperature < 0:
        raise GenerateError(f"temperature: must be >= 0, got {temperature}")
    if temperature is None:
        temperature = 0.0 if num_samples == 1 else 0.7
    source = None
    if pattern is not None:
        try:
            source = pattern if isinstance(pattern, Pattern) else load_pattern(pattern)
        except SpecError as err:
            raise GenerateError(str(err)) from None
    png = _png(image) if image is not None else None
    m = _model(model)
    if task in IMAGE_TASKS and m.config.n_image_tokens <= 0:
        raise GenerateError("image: this model takes no pictures")
    words = {
        "description": text,
        "image_text": text,
        "occasion": occasion,
        "edit": instruction,
    }.get(task)
    fields = {
        "description": {"description": text},
        "image_text": {"description": text},
        "occasion": {"occasion": occasion},
        "edit": {"source": source, "instruction": instruction},
    }.get(task, {})
    n_img = m.config.n_image_tokens if task in IMAGE_TASKS else 0
    try:
        prompt = build_prompt(
            m.tokenizer,
            PROMPT_TASK[task],
            n_image_tokens=n_img,
            text_tokens=m.text_token_count(words) if words else 0,
            **fields,
        )
    except ValueError as err:  # an edit's source the tokenizer cannot encode
        raise GenerateError(f"pattern: {err}") from None
    shown = m.tokenizer.text.decode(prompt.input_ids, skip_special_tokens=False)
    if words:
        shown = (
            shown.replace(m.config.text_token or "<text>", "")
            + f"\n[text read by the sentence encoder] {words}"
        )
    if m.text_tower is None:
        words = None
    return Request(
        task,
        prompt,
        words,
        png if n_img else None,
        num_samples,
        float(temperature),
        float(top_p),
        int(seed),
        int(max_new_tokens),
        shown,
        bool(design),
    )


def _model(model):
    if model is not None and not isinstance(model, (str, os.PathLike)):
        return model
    return load_model(model)


def run(requests: list[Request], model=None) -> list[list[Generation]]:
    """Generate every request, those with the same :meth:`Request.batch_key` in
    one batch; per request its patterns, valid ones first."""
    from aipparel.model.tasks import pixels
    from aipparel.pattern.validate import is_valid, validate

    m = _model(model)
    results: list[list[Generation] | None] = [None] * len(requests)
    groups: dict[tuple, list[int]] = {}
    for i, r in enumerate(requests):
        groups.setdefault(r.batch_key(), []).append(i)
    for members in groups.values():
        rows = [(i, k) for i in members for k in range(requests[i].num_samples)]
        first = requests[members[0]]
        px = None
        if first.png is not None:
            px = pixels([requests[i].png for i, _ in rows], m.config.image_size)
        got = m.generate(
            [requests[i].prompt for i, _ in rows],
            max_new_tokens=first.max_new_tokens,
            temperature=first.temperature,
            top_p=first.top_p,
            seed=first.seed,
            pixel_values=px,
            texts=[requests[i].words for i, _ in rows] if first.words is not None else None,
            design=first.design,
        )
        per: dict[int, list[Generation]] = {i: [] for i in members}
        for (i, _), g in zip(rows, got, strict=True):
            r = requests[i]
            findings = validate(g.pattern) if g.pattern.panels else []
            valid = bool(g.pattern.panels) and is_valid(findings)
            structural = [p for p in g.problems if getattr(p, "structural", True)]
            per[i].append(
                Generation(
                    g.pattern,
                    r.task,
                    valid,
                    not structural,
                    findings,
                    list(g.problems),
                    r.shown,
                    r.seed,
                )
            )
        for i in members:  # stable: valid first, draw order kept
            results[i] = sorted(per[i], key=lambda r: not r.valid)
    return results  # type: ignore[return-value]


def generate(
    text: str | None = None,
    *,
    image=None,
    occasion: str | None = None,
    pattern: Pattern | str | os.PathLike | dict | None = None,
    instruction: str | None = None,
    model=None,
    num_samples: int = 1,
    temperature: float | None = None,
    top_p: float = 1.0,
    seed: int = 0,
    max_new_tokens: int = 1500,
    design: bool = True,
) -> list[Generation]:
    """Patterns for the inputs (see the module docstring), valid ones first.
    ``design=False``: the decoder writes every pattern, also where the model has a
    garment designer (:mod:`aipparel.model.designer`)."""
    m = _model(model)
    request = prepare(
        text,
        image=image,
        occasion=occasion,
        pattern=pattern,
        instruction=instruction,
        model=m,
        num_samples=num_samples,
        temperature=temperature,
        top_p=top_p,
        seed=seed,
        max_new_tokens=max_new_tokens,
        design=design,
    )
    return run([request], m)[0]


def write_outputs(
    result: Generation, out: str | os.PathLike, name: str = "garment"
) -> dict[str, Path]:
    """``<name>_specification.json``, flat SVG and PNG, front and back PNG on the
    body, the validation findings and the prompt, in ``out``; their paths."""
    from aipparel.data.images import garment_images
    from aipparel.pattern.render import render_file

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"specification": result.pattern.save(out / f"{name}_specification.json")}
    if result.pattern.panels:
        paths["flat_svg"] = render_file(result.pattern, out / f"{name}_flat.svg", names=True)
        paths["flat_png"] = render_file(result.pattern, out / f"{name}_flat.png", names=True)
        try:
            pics = garment_images(result.pattern, size=512)
        except Exception:  # noqa: BLE001 - a pattern the 3D renderer cannot place: flat only
            pics = None
        if pics is not None:
            for view in ("front", "back"):
                p = out / f"{name}_{view}.png"
                p.write_bytes(getattr(pics, view))
                paths[view] = p
    findings = [
        {
            "severity": f.severity,
            "code": f.code,
            "panel": f.panel,
            "edge": f.edge,
            "message": f.message,
        }
        for f in result.findings
    ]
    report = {"task": result.task, "valid": result.valid, "decodable": result.decodable,
              "findings": findings, "decoding_problems": [str(p) for p in result.problems]}  # fmt: skip
    paths["findings"] = out / f"{name}_findings.json"
    paths["findings"].write_text(json.dumps(report, indent=1) + "\n", encoding="utf-8")
    paths["prompt"] = out / f"{name}_prompt.txt"
    paths["prompt"].write_text(result.prompt + "\n", encoding="utf-8")
    return paths
