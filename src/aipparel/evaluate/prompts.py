"""Hand-written prompts with structural expectations instead of a ground truth.

A prompt file is JSON Lines, one prompt a line::

    {"id": "tee", "task": "text", "text": "Loose short-sleeved tee with a round neck",
     "expect": {"parts": ["torso", "sleeve"], "no_parts": ["skirt", "pants"],
                "sleeve_length": [0.05, 0.5]}}

``task`` is ``text``, ``occasion`` (``text`` holds the occasion), ``image``
(``image``: a PNG path relative to the file), ``image_text`` (both) or ``edit``
(``source``: a specification path relative to the file, and ``instruction``).
Every expectation is read from the generated pattern alone
(:func:`aipparel.data.measure.measure`), one check each:

| key | the check |
|---|---|
| ``parts`` | each listed panel role is present (one check per role) |
| ``no_parts`` | each listed role is absent (one check per role) |
| ``sleeves`` | ``true``: some sleeve panel; ``false``: none |
| ``bottom`` | the bottom is ``"skirt"``, ``"pants"`` or ``null`` (none) |
| ``bottom_length`` | [lo, hi]: the bottom's length below the hip line, as a share of the leg |
| ``top_length`` | [lo, hi]: the top's length, in waist lines from the shirt top |
| ``sleeve_length`` | [lo, hi]: every sleeve's length as a share of the arm |

Roles: ``torso``, ``sleeve``, ``sleeve_cuff``, ``collar``, ``hood``,
``waistband``, ``skirt``, ``godet``, ``pants``, ``pants_cuff``.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

from aipparel.data.measure import measure
from aipparel.model.tasks import PROMPT_TASK
from aipparel.pattern.errors import SpecError
from aipparel.pattern.spec import Pattern, load_pattern

ROLES = (
    "torso", "sleeve", "sleeve_cuff", "collar", "hood", "waistband", "skirt", "godet", "pants",
    "pants_cuff",
)  # fmt: skip
KEYS = ("parts", "no_parts", "sleeves", "bottom", "bottom_length", "top_length", "sleeve_length")
TASKS = ("text", "occasion", "image", "image_text", "edit")


@dataclass
class Prompt:
    id: str
    task: str
    expect: dict
    text: str | None = None
    image: bytes | None = None
    source: Pattern | None = None
    instruction: str | None = None


def _bad(path, line: int, what: str) -> SpecError:
    return SpecError(f"line {line}", what, str(path))


def read_prompts(path: str | os.PathLike) -> list[Prompt]:
    """The prompts of a file; a fault is one :class:`SpecError` naming the line."""
    path = Path(path)
    out: list[Prompt] = []
    seen: set[str] = set()
    for n, raw in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        if not raw.strip():
            continue
        try:
            d = json.loads(raw)
        except json.JSONDecodeError as err:
            raise _bad(path, n, f"not JSON ({err.msg})") from None
        if not isinstance(d, dict):
            raise _bad(path, n, "expected a JSON object")
        pid, task, expect = d.get("id"), d.get("task"), d.get("expect")
        if not isinstance(pid, str) or not pid or pid in seen:
            raise _bad(path, n, f"id: missing or repeated ({pid!r})")
        seen.add(pid)
        if task not in TASKS:
            raise _bad(path, n, f"task: expected one of {', '.join(TASKS)}, got {task!r}")
        if not isinstance(expect, dict) or not expect:
            raise _bad(path, n, "expect: give at least one expectation")
        unknown = sorted(set(expect) - set(KEYS))
        if unknown:
            raise _bad(path, n, f"expect.{unknown[0]}: unknown (known: {', '.join(KEYS)})")
        for key in ("parts", "no_parts"):
            bad = [r for r in expect.get(key, []) if r not in ROLES]
            if bad:
                raise _bad(path, n, f"expect.{key}: unknown role {bad[0]!r}")
        p = Prompt(pid, task, expect, text=d.get("text"), instruction=d.get("instruction"))
        if task in ("text", "occasion", "image_text") and not (
            isinstance(p.text, str) and p.text.strip()
        ):
            raise _bad(path, n, "text: missing")
        if task in ("image", "image_text"):
            img = path.parent / str(d.get("image", ""))
            if not d.get("image") or not img.is_file():
                raise _bad(path, n, f"image: {img} not found")
            p.image = img.read_bytes()
        if task == "edit":
            src = path.parent / str(d.get("source", ""))
            if not d.get("source") or not src.is_file():
                raise _bad(path, n, f"source: {src} not found")
            try:
                p.source = load_pattern(json.loads(src.read_text(encoding="utf-8")))
            except (json.JSONDecodeError, SpecError) as err:
                raise _bad(path, n, f"source: {src}: {err}") from None
            if not (isinstance(p.instruction, str) and p.instruction.strip()):
                raise _bad(path, n, "instruction: missing")
        out.append(p)
    if not out:
        raise SpecError("", "no prompts", str(path))
    return out


def _within(value, band) -> bool:
    return value is not None and band[0] <= value <= band[1]


def check(pattern: Pattern, expect: dict) -> list[tuple[str, bool]]:
    """(the check, whether it is met) for each expectation on ``pattern``."""
    try:
        m = measure(pattern) if pattern.panels else None
    except Exception:  # noqa: BLE001 - a pattern the measure cannot read meets nothing
        m = None
    parts = set(m.parts) if m is not None else set()
    out = []
    for role in expect.get("parts", []):
        out.append((f"has {role}", role in parts))
    for role in expect.get("no_parts", []):
        out.append((f"no {role}", m is not None and role not in parts))
    if "sleeves" in expect:
        has = bool(parts & {"sleeve", "sleeve_cuff"})
        out.append(
            (f"sleeves {expect['sleeves']}", m is not None and has == bool(expect["sleeves"]))
        )
    if "bottom" in expect:
        out.append((f"bottom {expect['bottom']}", m is not None and m.bottom == expect["bottom"]))
    if "bottom_length" in expect:
        v = None if m is None else m.bottom_length
        out.append(
            (f"bottom length in {expect['bottom_length']}", _within(v, expect["bottom_length"]))
        )
    if "top_length" in expect:
        v = None if m is None else m.top_length
        out.append((f"top length in {expect['top_length']}", _within(v, expect["top_length"])))
    if "sleeve_length" in expect:
        sleeves = [s for s in (m.sleeves.values() if m is not None else []) if s is not None]
        ok = bool(sleeves) and all(_within(s.fraction, expect["sleeve_length"]) for s in sleeves)
        out.append((f"sleeve length in {expect['sleeve_length']}", ok))
    return out


def score_prompts(
    model, path, out: str | os.PathLike, seed: int = 0, max_new_tokens: int = 1500
) -> dict:
    """Generate (greedy, constrained) for every prompt of ``path``, write
    ``OUT/<id>_specification.json``, and report the share of expectations met
    per prompt and overall."""
    from aipparel.model.prompts import build_prompt
    from aipparel.model.tasks import pixels

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows, met, total = [], 0, 0
    for p in read_prompts(path):
        task = {"text": "description"}.get(p.task, p.task)
        field = {"description": "description", "occasion": "occasion", "image_text": "description"}
        kw = {}
        if task in field:
            kw[field[task]] = p.text
        if task == "edit":
            kw.update(source=p.source, instruction=p.instruction)
        text = p.instruction if task == "edit" else p.text
        n_img = model.config.n_image_tokens if task in ("image", "image_text") else 0
        prompt = build_prompt(
            model.tokenizer,
            PROMPT_TASK[task],
            n_image_tokens=n_img,
            text_tokens=model.text_token_count(text) if text and task != "image" else 0,
            **kw,
        )
        (g,) = model.generate(
            [prompt],
            max_new_tokens=max_new_tokens,
            seed=seed,
            pixel_values=pixels([p.image], model.config.image_size) if n_img else None,
            texts=[text] if model.text_tower is not None and task != "image" else None,
        )
        (out / f"{p.id}_specification.json").write_text(json.dumps(g.pattern.to_spec(), indent=1))
        checks = check(g.pattern, p.expect)
        k = sum(ok for _, ok in checks)
        met, total = met + k, total + len(checks)
        rows.append({"id": p.id, "task": p.task, "met": k, "checks": len(checks),
                     "results": [{"check": c, "met": ok} for c, ok in checks]})  # fmt: skip
    return {"file": str(path), "prompts": len(rows), "checks": total, "met": met,
            "share": met / total if total else 0.0, "per_prompt": rows}  # fmt: skip
