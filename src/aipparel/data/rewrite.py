"""Optional LLM pass over a rule-based caption (off by default).

GCD-MM had GPT-4o turn its rule-based keywords into prose. This module does the
same through any OpenAI-compatible chat endpoint: one ``POST {url}/chat/completions``
whose answer must be a JSON object ``{"description": ..., "occasion": ...}``.
It uses only the standard library. Every failure (disabled, network error,
timeout, HTTP error, an answer that is not that JSON object) keeps the
rule-based caption and says why in ``Rewrite.reason``; nothing is raised.

With ``cache_dir`` every answer is kept in a file named by the SHA-256 of the
request (model, prompts, picture), so an interrupted build asks again only for
what it did not get, and a rebuild asks nothing. With ``images`` the garment's
front picture goes with the request as an image part (for endpoints that take
images). ``aipparel data build --rewrite URL`` uses this module and keeps a
rewrite only where :mod:`aipparel.data.check` finds no claim in it that the
pattern contradicts.

Configuration: ``LLMConfig(url, model, api_key=None, timeout=30, enabled=False,
images=False, cache_dir=None)``,
``LLMConfig.from_mapping({...})`` or ``LLMConfig.from_env()`` (``AIPPAREL_LLM_URL``,
``AIPPAREL_LLM_MODEL``, ``AIPPAREL_LLM_KEY``; enabled when both URL and model are
set). The prompts are this project's own, written after the paper's.
"""

from __future__ import annotations

import base64
import hashlib
import json
import os
import urllib.error
import urllib.request
from collections.abc import Mapping
from dataclasses import dataclass, replace

from aipparel.data.captions import Caption

SYSTEM_PROMPT = (
    "You are a garment technologist who writes short, neutral product descriptions "
    "for sewing patterns. You receive a garment's title, a list of construction "
    "keywords and a draft description written by rules. Rewrite the draft as fluent, "
    "natural English. Keep every fact from the keywords and the draft: garment type, "
    "lengths, neckline, collar, sleeves, cuffs, waistband, skirt or trouser shape, "
    "panel and insert counts. Do not add any feature that is not listed, do not "
    "mention colours, fabrics, images or prices, and give no opinions. Then name one "
    "occasion the garment suits, judged from its shape and length only. Answer with a "
    'JSON object and nothing else: {"description": "...", "occasion": "..."}.'
)

USER_TEMPLATE = (
    "Title: {title}\n"
    "Keywords: {keywords}\n"
    "Draft description: {description}\n"
    "Draft occasion: {occasion}\n\n"
    "Write the description in two to four concise sentences that say where the parts "
    "of the garment join and what each part looks like. Write the occasion as one "
    'sentence that could answer "What should I wear to ...?" for a single, specific '
    "event."
)


@dataclass(frozen=True)
class LLMConfig:
    """Where and how to reach the chat endpoint; ``enabled`` is off by default."""

    url: str = ""
    model: str = ""
    api_key: str | None = None
    timeout: float = 30.0
    enabled: bool = False
    images: bool = False
    cache_dir: str | None = None

    def identity(self) -> dict:
        """What decides the answers (for a build's recipe): no key, no cache path."""
        return {"url": self.url, "model": self.model, "images": self.images}

    @classmethod
    def from_mapping(cls, data: Mapping[str, object]) -> LLMConfig:
        """From a dict with the field names (unknown keys are an error)."""
        known = {"url", "model", "api_key", "timeout", "enabled", "images", "cache_dir"}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"LLMConfig: unknown keys {unknown}")
        key = data.get("api_key")
        return cls(
            url=str(data.get("url", "")),
            model=str(data.get("model", "")),
            api_key=None if key is None else str(key),
            timeout=float(data.get("timeout", 30.0)),  # type: ignore[arg-type]
            enabled=bool(data.get("enabled", False)),
            images=bool(data.get("images", False)),
            cache_dir=None if data.get("cache_dir") is None else str(data["cache_dir"]),
        )

    @classmethod
    def from_env(cls, environ: Mapping[str, str] | None = None) -> LLMConfig:
        """From ``AIPPAREL_LLM_URL``, ``AIPPAREL_LLM_MODEL`` and ``AIPPAREL_LLM_KEY``;
        enabled when the URL and the model are both given."""
        env = os.environ if environ is None else environ
        url = env.get("AIPPAREL_LLM_URL", "")
        model = env.get("AIPPAREL_LLM_MODEL", "")
        return cls(
            url=url,
            model=model,
            api_key=env.get("AIPPAREL_LLM_KEY") or None,
            enabled=bool(url and model),
        )


@dataclass(frozen=True)
class Rewrite:
    """The caption to use, whether the LLM wrote it, and why not when it did not."""

    caption: Caption
    rewritten: bool
    reason: str | None = None


def build_request(caption: Caption, config: LLMConfig, image_png: bytes | None = None) -> dict:
    """The JSON body of the chat completion request (with the picture as an image
    part when ``config.images`` and a picture are given)."""
    user = USER_TEMPLATE.format(
        title=caption.title,
        keywords=", ".join(caption.keywords),
        description=caption.description,
        occasion=caption.occasion,
    )
    return {
        "model": config.model,
        "messages": [
            {"role": "system", "content": SYSTEM_PROMPT},
            {"role": "user", "content": _user_content(user, config, image_png)},
        ],
        "temperature": 0.7,
    }


def _user_content(text: str, config: LLMConfig, image_png: bytes | None):
    if not (config.images and image_png):
        return text
    url = "data:image/png;base64," + base64.b64encode(image_png).decode("ascii")
    return [{"type": "text", "text": text}, {"type": "image_url", "image_url": {"url": url}}]


def _parse(body: bytes) -> tuple[str, str]:
    """(description, occasion) from a chat completion answer; ValueError if absent."""
    try:
        content = json.loads(body)["choices"][0]["message"]["content"]
    except (ValueError, KeyError, IndexError, TypeError) as err:
        raise ValueError(f"not a chat completion ({type(err).__name__})") from None
    if not isinstance(content, str):
        raise ValueError("message content is not text")
    text = content.strip()
    if text.startswith("```"):  # a fenced block: drop the fence lines
        text = text.strip("`").removeprefix("json").strip()
    try:
        answer = json.loads(text)
    except ValueError:
        raise ValueError("message content is not JSON") from None
    if not isinstance(answer, dict):
        raise ValueError("message content is not a JSON object")
    fields = []
    for key in ("description", "occasion"):
        value = answer.get(key)
        if not isinstance(value, str) or not value.strip():
            raise ValueError(f"answer has no {key!r} text")
        fields.append(" ".join(value.split()))
    return fields[0], fields[1]


def rewrite(caption: Caption, config: LLMConfig, image_png: bytes | None = None) -> Rewrite:
    """Rewrite the description and occasion with the LLM, or keep them and say why."""
    if not config.enabled:
        return Rewrite(caption, False, "disabled")
    if not config.url or not config.model:
        return Rewrite(caption, False, "no url or model configured")
    payload = json.dumps(build_request(caption, config, image_png), sort_keys=True).encode()
    cached = None
    if config.cache_dir:
        cached = os.path.join(config.cache_dir, hashlib.sha256(payload).hexdigest() + ".json")
        if os.path.exists(cached):
            with open(cached, "rb") as f:
                body = f.read()
            return _answer(caption, body)
    headers = {"Content-Type": "application/json"}
    if config.api_key:
        headers["Authorization"] = f"Bearer {config.api_key}"
    request = urllib.request.Request(
        config.url.rstrip("/") + "/chat/completions",
        data=payload,
        headers=headers,
        method="POST",
    )
    try:
        with urllib.request.urlopen(request, timeout=config.timeout) as response:
            body = response.read()
    except urllib.error.HTTPError as err:
        return Rewrite(caption, False, f"HTTP error {err.code}")
    except TimeoutError:
        return Rewrite(caption, False, f"timeout after {config.timeout:g} s")
    except urllib.error.URLError as err:
        if isinstance(err.reason, TimeoutError):
            return Rewrite(caption, False, f"timeout after {config.timeout:g} s")
        return Rewrite(caption, False, f"unreachable: {err.reason}")
    except OSError as err:
        return Rewrite(caption, False, f"connection failed: {err}")
    found = _answer(caption, body)
    if cached and found.rewritten:  # only good answers are kept; a bad one is asked again
        os.makedirs(config.cache_dir, exist_ok=True)
        tmp = f"{cached}.tmp-{os.getpid()}"
        with open(tmp, "wb") as f:
            f.write(body)
        os.replace(tmp, cached)
    return found


def _answer(caption: Caption, body: bytes) -> Rewrite:
    try:
        description, occasion = _parse(body)
    except ValueError as err:
        return Rewrite(caption, False, f"bad answer: {err}")
    return Rewrite(replace(caption, description=description, occasion=occasion), True)
