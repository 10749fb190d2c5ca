"""Captions of the garment as worn (aipparel.data.captions): lengths and parts
measured on the pattern, necklines only where the pattern has one, asymmetric
halves described side by side, the phrasing engine's styles and names, checked
with the independent checker (aipparel.data.check) on the 1,500 reference
patterns; and the optional LLM rewrite (aipparel.data.rewrite) and its wiring
into ``build_dataset(rewrite=...)``, against a local fake endpoint."""

from __future__ import annotations

import base64
import json
import random
import re
import threading
import time
from collections import Counter
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import numpy as np
import pytest

from aipparel.data import Caption, LLMConfig, caption, rewrite
from aipparel.data.check import check_text, claims, garment_facts
from aipparel.data.measure import measure
from aipparel.data.phrasing import STYLES
from aipparel.data.rules import (
    MEASURED_SLEEVE_LENGTHS,
    PANTS_LENGTHS,
    SKIRT_LENGTHS,
    band,
)
from aipparel.garments import DesignError, DesignSpace, build
from aipparel.pattern import Pattern, from_spec

SPACE = DesignSpace.default()


def design(changes: dict[str, object]) -> dict:
    """The default design (values form) with a few dotted-path values changed."""
    return SPACE.to_values(changes)


def built(changes: dict[str, object]) -> tuple[dict, Pattern]:
    values = design(changes)
    return values, build(values)


def fields(c: Caption) -> dict[str, str]:
    return {
        "title": c.title,
        "keywords": ", ".join(c.keywords),
        "description": c.description,
        "occasion": c.occasion,
    }


def findings(c: Caption, pattern: Pattern) -> list:
    g = garment_facts(pattern)
    return [f for where, text in fields(c).items() for f in check_text(text, g, where)]


def some_captions(values: dict, pattern: Pattern, n: int = 12) -> list[Caption]:
    """``n`` captions of one garment, every description style among them."""
    return [caption(values, s, pattern=pattern, style=STYLES[s % len(STYLES)]) for s in range(n)]


def neck_claims(c: Caption) -> list:
    text = " | ".join([c.title, *c.keywords, c.description])
    return [x for x in claims(text) if x.kind in ("neck", "back")]


# --- the 1,500 reference patterns ---------------------------------------------


@pytest.fixture(scope="module")
def reference_captions(reference_records: list[dict]) -> list[tuple[dict, Caption, object]]:
    """(record, caption with the record's own pattern, the checker's facts), seed = index."""
    out = []
    for i, r in enumerate(reference_records):
        pattern = from_spec(r["specification"])
        out.append((r, caption(r["design"], i, pattern=pattern), garment_facts(pattern)))
    return out


def test_reference_patterns_caption_and_pass_the_checker(
    reference_captions: list[tuple[dict, Caption, object]],
) -> None:
    assert len(reference_captions) == 1500
    bad = []
    for r, c, g in reference_captions:
        assert c.title and c.keywords and c.description and c.occasion
        assert len(set(c.keywords)) == len(c.keywords)
        assert c.attributes["keywords"] == list(c.keywords)
        assert c.attributes["title"] == c.title
        found = [f for where, text in fields(c).items() for f in check_text(text, g, where)]
        if found:
            bad.append((r["id"], c.title, found))
    share = len(bad) / len(reference_captions)
    print(f"\n1500 reference patterns: {len(bad)} captions with a contradiction ({share:.2%})")
    assert share <= 0.01, bad[:5]


def test_reference_lengths_are_the_measured_bands(
    reference_captions: list[tuple[dict, Caption, object]],
) -> None:
    """Every length keyword is the band of the length measured on the pattern."""
    n_skirts = n_pants = n_sleeves = 0
    for _, c, g in reference_captions:
        m = g.measures
        kw = set(c.keywords)
        if m.bottom == "skirt" and m.bottom_length is not None:
            word = band(m.bottom_length, SKIRT_LENGTHS)
            assert word in kw, (c.title, word)
            assert word in c.title
            n_skirts += 1
        if m.bottom == "pants" and m.bottom_length is not None:
            word = band(m.bottom_length, PANTS_LENGTHS)
            # short -> "shorts", knee-length -> "knee-length shorts", else "<word> trousers"
            assert any(k.startswith(word) and k.endswith(("shorts", "trousers")) for k in kw), (
                c.keywords,
                word,
            )
            n_pants += 1
        sleeves = {side: s for side, s in m.sleeves.items() if s is not None}
        if "strapless" in kw or not sleeves:
            continue
        said = [
            k for k in kw if re.match(r"(cap|short|elbow-length|three-quarter|long) sleeves", k)
        ]
        assert said, c.keywords
        for side, s in sleeves.items():
            word = band(s.fraction, MEASURED_SLEEVE_LENGTHS)
            assert any(k.startswith(f"{word} sleeves") for k in said), (side, word, said)
            n_sleeves += 1
    assert n_skirts > 300 and n_pants > 50 and n_sleeves > 200


def test_reference_hoods_and_turtlenecks_name_no_neckline(
    reference_captions: list[tuple[dict, Caption, object]],
) -> None:
    seen = Counter()
    for _, c, _ in reference_captions:
        kw = set(c.keywords)
        if kw & {"hood", "turtleneck"}:
            seen["hood/turtleneck"] += 1
            assert not neck_claims(c), (c.title, c.keywords, c.description)
        if kw & {"lapel collar", "standing lapel collar"}:
            seen["lapel"] += 1
            assert not [x for x in neck_claims(c) if x.kind == "back"], c.keywords
    assert seen["hood/turtleneck"] > 20 and seen["lapel"] > 10, seen


def test_reference_loose_only_with_the_loose_fit_keyword(
    reference_captions: list[tuple[dict, Caption, object]],
) -> None:
    loose = 0
    for _, c, _ in reference_captions:
        in_title = bool(re.search(r"\bloose\b", c.title))
        assert in_title == ("loose fit" in c.keywords), (c.title, c.keywords)
        loose += in_title
    assert loose > 50


def test_reference_styles_names_and_spellings(
    reference_captions: list[tuple[dict, Caption, object]],
) -> None:
    caps = [c for _, c, _ in reference_captions[:400]]
    styles = Counter(c.attributes["description"]["style"] for c in caps)
    assert set(styles) == set(STYLES), styles
    assert min(styles.values()) >= 10, styles
    spellings = Counter(c.attributes["description"]["spelling"] for c in caps)
    assert set(spellings) == {"british", "american"} and min(spellings.values()) > 100
    british = r"\b(colour|favourite|centre|theatre|neighbour|travelling|jewellery|organise)\b"
    american = r"\b(color|favorite|center|theater|neighbor|traveling|jewelry|organize)\b"
    for c in caps:
        spelling = c.attributes["description"]["spelling"]
        wrong = american if spelling == "british" else british
        assert not re.search(wrong, c.description.lower()), (spelling, c.description)


def test_reference_everyday_names(
    reference_captions: list[tuple[dict, Caption, object]],
) -> None:
    """Tees are short- or cap-sleeved loose tops; slacks are full-length trousers."""
    tees = Counter()
    trousers = Counter()
    for _, c, _ in reference_captions:
        kw = set(c.keywords)
        text = f"{c.description} {c.occasion}".lower()
        for word in re.findall(r"\b(?:tee|t-shirt)\b", text):
            tees[word] += 1
            assert any(re.match(r"(short|cap) sleeves", k) for k in kw), (c.keywords, text)
            assert "fitted bodice" not in kw and "hood" not in kw, c.keywords
        for word in re.findall(r"\b(?:trousers|pants|slacks)\b", text):
            if "full-length trousers" in kw:
                trousers[word] += 1
        if re.search(r"\bslacks\b", text):
            assert "full-length trousers" in kw, c.keywords
    assert set(tees) == {"tee", "t-shirt"}, tees
    assert set(trousers) == {"trousers", "pants", "slacks"}, trousers


# --- lengths as worn ----------------------------------------------------------


@pytest.mark.parametrize("style", ["complete", "listing"])
def test_complete_descriptions_say_every_keyword_the_title_does_not(style: str) -> None:
    """The waistband, and the heads an everyday name leaves out ("a dress" says
    neither the skirt nor its length), are said in so many words."""
    values, pattern = built(
        {
            "meta.upper": "FittedShirt",
            "meta.wb": "FittedWB",
            "meta.bottom": "PencilSkirt",
            "pencil-skirt.length": 0.6,
        }
    )
    for seed in range(30):
        c = caption(values, seed, pattern=pattern, style=style)
        text = c.description.lower()
        assert "waistband" in " ".join(c.keywords)
        assert "waist band" in text or "waistband" in text, c.description
        assert set(c.attributes["description"]["mentioned"]) == set(c.keywords)
        assert "pencil" in text, c.description
        assert not findings(c, pattern), c.description


@pytest.mark.parametrize("shirt_length", [1.5, 2.0, 2.5])
def test_skirt_under_a_long_shirt_gets_the_length_where_its_hem_ends(
    shirt_length: float,
) -> None:
    values, pattern = built(
        {
            "meta.upper": "Shirt",
            "meta.bottom": "Skirt2",
            "shirt.length": shirt_length,
            "skirt.length": 0.2,  # a mini skirt on its own
        }
    )
    measured = band(measure(pattern).bottom_length, SKIRT_LENGTHS)
    assert band(0.2, SKIRT_LENGTHS) == "mini" != measured
    for c in some_captions(values, pattern, 6):
        assert measured in c.keywords and "mini" not in c.keywords
        assert f"{measured} two-panel skirt" in c.title
        assert not findings(c, pattern), c.description


@pytest.mark.parametrize(
    ("cuff", "length"),
    [("CuffBand", 0.9), ("CuffSkirt", 0.7), ("CuffBandSkirt", 0.4)],
)
def test_sleeve_length_words_include_the_cuff(cuff: str, length: float) -> None:
    values, pattern = built(
        {
            "meta.upper": "Shirt",
            "sleeve.sleeveless": False,
            "sleeve.length": length,
            "sleeve.cuff.type": cuff,
            "sleeve.cuff.cuff_len": 0.3,
        }
    )
    s = measure(pattern).sleeves["right"]
    assert s.cuff and s.cuff_cm > 5
    with_cuff = band(s.fraction, MEASURED_SLEEVE_LENGTHS)
    arm = s.length_cm / s.fraction
    without = band((s.length_cm - s.cuff_cm) / arm, MEASURED_SLEEVE_LENGTHS)
    assert with_cuff != without
    c = caption(values, 0, pattern=pattern)
    assert f"{with_cuff} sleeves" in c.keywords
    assert not any(k.startswith(without) for k in c.keywords)
    assert any("cuffs" in k for k in c.keywords)


# --- necklines and components -----------------------------------------------


@pytest.mark.parametrize("neck", ["VNeckHalf", "SquareNeckHalf", "TrapezoidNeckHalf"])
@pytest.mark.parametrize("style", ["Hood2Panels", "Turtle"])
def test_hood_and_turtleneck_name_no_neckline(neck: str, style: str) -> None:
    values, pattern = built(
        {
            "meta.upper": "Shirt",
            "sleeve.sleeveless": False,
            "sleeve.length": 0.9,
            "collar.f_collar": neck,
            "collar.b_collar": neck,
            "collar.component.style": style,
        }
    )
    word = "hood" if style == "Hood2Panels" else "turtleneck"
    for c in some_captions(values, pattern):
        assert word in c.keywords
        assert not neck_claims(c), (c.keywords, c.description)
        assert not findings(c, pattern), c.description
    if word == "hood":
        assert "hooded" in c.title


def test_lapel_collar_names_no_back_neckline() -> None:
    plain = {"meta.upper": "FittedShirt", "collar.b_collar": "VNeckHalf", "collar.bc_depth": 0.5}
    values, pattern = built(plain)
    assert "V-back" in caption(values, 0, pattern=pattern).keywords
    values, pattern = built({**plain, "collar.component.style": "SimpleLapel"})
    for c in some_captions(values, pattern):
        assert "lapel collar" in c.keywords
        assert not any("back" in k for k in c.keywords)
        assert not [x for x in neck_claims(c) if x.kind == "back"], c.description
        assert not findings(c, pattern), c.description


def test_strapless_fitted_top_has_no_sleeve_or_collar_words() -> None:
    values, pattern = built(
        {
            "meta.upper": "FittedShirt",
            "shirt.strapless": True,
            "sleeve.sleeveless": False,
            "sleeve.length": 1.0,
            "collar.component.style": "Hood2Panels",
        }
    )
    for c in some_captions(values, pattern, 5):
        assert "strapless" in c.keywords and c.title.startswith("strapless")
        kinds = {x.kind for x in claims(" ".join([c.title, *c.keywords]))}
        assert not kinds & {"sleeve_len", "neck", "back", "part"}, c.keywords
        assert not findings(c, pattern), c.description


def test_godet_and_tier_counts_come_from_the_pattern() -> None:
    values, pattern = built({"meta.bottom": "GodetSkirt", "godet-skirt.num_inserts": 8})
    assert measure(pattern).n_godets == 8
    assert "8 godets" in caption(values, 0, pattern=pattern).keywords
    values, pattern = built({"meta.bottom": "PencilSkirt", "godet-skirt.num_inserts": 8})
    c = caption(values, 0, pattern=pattern)
    assert not any("godet" in k for k in c.keywords) and "godet" not in c.description
    values, pattern = built({"meta.bottom": "SkirtLevels", "levels-skirt.num_levels": 3})
    assert measure(pattern).n_tiers == 4
    assert "4 tiers" in caption(values, 0, pattern=pattern).keywords


def test_no_skirt_words_without_a_skirt() -> None:
    values, pattern = built({"meta.bottom": "Pants", "pants.length": 0.9, "pants.width": 1.4})
    for c in some_captions(values, pattern, 6):
        assert "skirt" not in " ".join([c.title, *c.keywords, c.description]).lower()
        assert "full-length trousers" in c.keywords and "wide legs" in c.keywords
        assert not findings(c, pattern)


# --- asymmetric tops ------------------------------------------------------------


def test_asymmetric_top_says_on_the_left_for_its_left_half() -> None:
    values, pattern = built(
        {
            "meta.upper": "Shirt",
            "left.enable_asym": True,
            "left.collar.f_collar": "VNeckHalf",
            "sleeve.sleeveless": False,
            "sleeve.length": 0.3,
            "left.sleeve.sleeveless": False,
            "left.sleeve.length": 1.0,
        }
    )
    m = measure(pattern)
    assert m.necklines["left front"] == "v" and m.necklines["right front"] == "arc"
    right = band(m.sleeves["right"].fraction, MEASURED_SLEEVE_LENGTHS)
    left = band(m.sleeves["left"].fraction, MEASURED_SLEEVE_LENGTHS)
    assert (right, left) == ("cap", "long")
    for c in some_captions(values, pattern, 20):
        kw = set(c.keywords)
        assert {
            "V-neckline on the left",
            "long sleeves on the left",
            "cap sleeves on the right",
        } <= kw
        assert c.title.startswith("asymmetric-sleeve")
        said = claims(" | ".join([c.title, *c.keywords, c.description]))
        for x in said:
            if x.kind == "neck" and x.value == "v":
                assert x.side == "left", x
            if x.kind == "sleeve_len" and x.value == "long":
                assert x.side == "left", x
        assert not findings(c, pattern), c.description


@pytest.mark.parametrize("length", [0.5, 0.95])
def test_one_sleeve_top_states_that_sleeves_length(length: float) -> None:
    values, pattern = built(
        {
            "meta.upper": "Shirt",
            "left.enable_asym": True,
            "sleeve.sleeveless": False,
            "sleeve.length": length,
        }
    )
    m = measure(pattern)
    assert m.sleeves["left"] is None and m.sleeves["right"] is not None
    word = band(m.sleeves["right"].fraction, MEASURED_SLEEVE_LENGTHS)
    for c in some_captions(values, pattern, 10):
        assert c.title.startswith("one-sleeve")
        assert {"single sleeve", f"{word} sleeves on the right"} <= set(c.keywords)
        assert not findings(c, pattern), c.description


def test_asymmetric_top_drops_the_collar_component() -> None:
    values, pattern = built(
        {"meta.upper": "Shirt", "collar.component.style": "Turtle", "left.enable_asym": True}
    )
    assert "collar" not in measure(pattern).parts
    assert "turtleneck" not in caption(values, 0, pattern=pattern).keywords


def test_one_shoulder_top() -> None:
    values, pattern = built(
        {"meta.upper": "FittedShirt", "left.enable_asym": True, "left.shirt.strapless": True}
    )
    c = caption(values, 0, pattern=pattern)
    assert "one-shoulder" in c.keywords and c.title.startswith("one-shoulder")


# --- fit ------------------------------------------------------------------------


@pytest.mark.parametrize(("width", "loose"), [(1.0, False), (1.3, True)])
def test_loose_comes_from_the_measured_chest(width: float, loose: bool) -> None:
    values, pattern = built({"meta.upper": "Shirt", "shirt.width": width})
    for c in some_captions(values, pattern, 5):
        assert ("loose fit" in c.keywords) is loose
        assert ("loose" in c.title.split()) is loose
    fitted = caption(design({"meta.upper": "FittedShirt", "shirt.width": 1.3}), 0)
    assert "loose fit" not in fitted.keywords and "loose" not in fitted.title


# --- the phrasing engine --------------------------------------------------------


def test_a_style_can_be_forced() -> None:
    values, pattern = built({"meta.upper": "Shirt", "meta.bottom": "GodetSkirt"})
    for style in STYLES:
        for seed in range(3):
            c = caption(values, seed, pattern=pattern, style=style)
            assert c.attributes["description"]["style"] == style
            assert not findings(c, pattern), (style, c.description)


def test_occasion_attributes_name_the_event() -> None:
    values, pattern = built({"meta.upper": "Shirt", "collar.component.style": "Hood2Panels"})
    tags = Counter()
    for s in range(30):
        c = caption(values, s, pattern=pattern)
        occ = c.attributes["occasion"]
        assert occ["event"].split()[-1] in c.occasion.lower()
        tags[occ["tag"]] += 1
    assert tags["cold"] >= 10, tags  # a hood earns cold-weather events, most specific first


def test_empty_design_is_a_design_error() -> None:
    with pytest.raises(DesignError, match="meta: .*no upper garment and no bottom"):
        caption(SPACE.defaults())
    with pytest.raises(DesignError, match="meta: empty garment"):
        caption(SPACE.defaults(), pattern=build(design({"meta.bottom": "PencilSkirt"})))
    with pytest.raises(DesignError, match="sleeve.length"):
        caption({"meta.upper": "Shirt", "sleeve.length": 3.0})


# --- determinism -----------------------------------------------------------------


def test_same_seed_same_text_any_design_form(reference_records: list[dict]) -> None:
    r = reference_records[0]
    full = r["design"]
    values = SPACE.to_values(full)
    pattern = from_spec(r["specification"])
    a, b = caption(full, 7, pattern=pattern), caption(values, 7, pattern=pattern)
    assert a == b
    assert caption(values, random.Random(7), pattern=pattern) == a
    g1, g2 = np.random.default_rng(3), np.random.default_rng(3)
    assert caption(values, g1, pattern=pattern) == caption(values, g2, pattern=pattern)


def test_full_form_reads_like_values_and_builds_the_same_pattern() -> None:
    values = design(
        {"meta.upper": "Shirt", "meta.bottom": "SkirtLevels", "sleeve.sleeveless": False}
    )
    c = caption(values, 5)
    assert caption(SPACE.to_full(values), 5) == c
    assert caption(values, 5, pattern=build(values)) == c


def test_seeds_vary_the_text_not_the_keywords(reference_records: list[dict]) -> None:
    for r in reference_records[:20]:
        pattern = from_spec(r["specification"])
        caps = [caption(r["design"], s, pattern=pattern) for s in range(12)]
        assert len({c.keywords for c in caps}) == 1
        assert len({c.title for c in caps}) == 1
        assert len({c.description for c in caps}) >= 8
        assert len({c.occasion for c in caps}) >= 6


# --- the optional LLM rewrite ------------------------------------------------


def _draft(body: dict) -> tuple[str, str]:
    """The draft description and occasion a request carries."""
    user = body["messages"][1]["content"]
    if isinstance(user, list):
        user = next(p["text"] for p in user if p["type"] == "text")
    description = re.search(r"^Draft description: (.*)$", user, re.M).group(1)
    occasion = re.search(r"^Draft occasion: (.*)$", user, re.M).group(1)
    return description, occasion


class _Fake(BaseHTTPRequestHandler):
    """Answers POST /v1/chat/completions according to ``server.mode``."""

    def log_message(self, *args: object) -> None:  # keep test output clean
        pass

    def do_POST(self) -> None:
        server = self.server
        body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
        server.requests.append((self.path, dict(self.headers), body))  # type: ignore[attr-defined]
        mode = server.mode  # type: ignore[attr-defined]
        if mode == "slow":
            time.sleep(1.0)
        if mode == "error":
            self.send_response(500)
            self.end_headers()
            self.wfile.write(b"boom")
            return
        if mode == "garbage":
            payload = b"{not json"
        elif mode == "prose":
            payload = json.dumps(
                {"choices": [{"message": {"content": "A lovely dress."}}]}
            ).encode()
        else:
            answer = {"description": "Rewritten   text.", "occasion": "A gala."}
            if mode == "echo":  # the draft, reworded harmlessly: the checker passes it
                description, occasion = _draft(body)
                answer = {"description": f"In short: {description}", "occasion": occasion}
            elif mode == "liar":  # the same contradicting text for every garment
                answer = {
                    "description": "A hooded floor-length gown with long sleeves.",
                    "occasion": "Wear it to a winter ball.",
                }
            content = json.dumps(answer)
            if mode == "fenced":
                content = f"```json\n{content}\n```"
            payload = json.dumps(
                {"choices": [{"message": {"role": "assistant", "content": content}}]}
            ).encode()
        self.send_response(200)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(payload)))
        self.end_headers()
        try:
            self.wfile.write(payload)
        except OSError:
            pass


@pytest.fixture()
def fake_llm() -> Iterator[ThreadingHTTPServer]:
    server = ThreadingHTTPServer(("127.0.0.1", 0), _Fake)
    server.requests = []  # type: ignore[attr-defined]
    server.mode = "ok"  # type: ignore[attr-defined]
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield server
    server.shutdown()
    server.server_close()
    thread.join(5)


def _url(server: ThreadingHTTPServer) -> str:
    return f"http://127.0.0.1:{server.server_address[1]}/v1/"


def _config(server: ThreadingHTTPServer, **kw: object) -> LLMConfig:
    return LLMConfig.from_mapping(
        {"url": _url(server), "model": "fake-4o", "api_key": "k123", "enabled": True, **kw}
    )


CAP = caption({"meta.upper": "Shirt", "meta.bottom": "GodetSkirt"}, 0)
PNG = b"\x89PNG\r\n\x1a\n" + b"\x00" * 16


@pytest.mark.parametrize("mode", ["ok", "fenced"])
def test_rewrite_sends_a_chat_request(fake_llm: ThreadingHTTPServer, mode: str) -> None:
    fake_llm.mode = mode  # type: ignore[attr-defined]
    out = rewrite(CAP, _config(fake_llm))
    assert out.rewritten and out.reason is None
    assert out.caption.description == "Rewritten text."
    assert out.caption.occasion == "A gala."
    assert out.caption.title == CAP.title and out.caption.keywords == CAP.keywords
    ((path, headers, body),) = fake_llm.requests  # type: ignore[attr-defined]
    assert path == "/v1/chat/completions"
    assert headers["Authorization"] == "Bearer k123"
    assert headers["Content-Type"] == "application/json"
    assert body["model"] == "fake-4o"
    roles = [m["role"] for m in body["messages"]]
    assert roles == ["system", "user"]
    user = body["messages"][1]["content"]
    assert CAP.title in user and CAP.description in user
    assert all(k in user for k in CAP.keywords)


@pytest.mark.parametrize(
    ("mode", "reason"),
    [
        ("error", "HTTP error 500"),
        ("garbage", "bad answer"),
        ("prose", "not JSON"),
        ("slow", "timeout"),
    ],
)
def test_rewrite_falls_back(fake_llm: ThreadingHTTPServer, mode: str, reason: str) -> None:
    fake_llm.mode = mode  # type: ignore[attr-defined]
    out = rewrite(CAP, _config(fake_llm, timeout=0.2))
    assert not out.rewritten
    assert reason in out.reason
    assert out.caption == CAP


def test_rewrite_unreachable_falls_back() -> None:
    config = LLMConfig(url="http://127.0.0.1:9", model="m", enabled=True, timeout=2)
    out = rewrite(CAP, config)
    assert not out.rewritten and out.caption == CAP
    assert out.reason


def test_disabled_sends_nothing(fake_llm: ThreadingHTTPServer) -> None:
    out = rewrite(CAP, _config(fake_llm, enabled=False))
    assert out == type(out)(CAP, False, "disabled")
    assert fake_llm.requests == []  # type: ignore[attr-defined]
    assert not LLMConfig().enabled


def test_config_from_env_and_mapping() -> None:
    env = {"AIPPAREL_LLM_URL": "http://x/v1", "AIPPAREL_LLM_MODEL": "m", "AIPPAREL_LLM_KEY": "s"}
    c = LLMConfig.from_env(env)
    assert (c.url, c.model, c.api_key, c.enabled) == ("http://x/v1", "m", "s", True)
    assert not LLMConfig.from_env({}).enabled
    with pytest.raises(ValueError, match="unknown keys"):
        LLMConfig.from_mapping({"url": "u", "modle": "m"})


def test_rewrite_caches_good_answers_only(fake_llm: ThreadingHTTPServer, tmp_path: Path) -> None:
    cache = tmp_path / "cache"
    fake_llm.mode = "garbage"  # type: ignore[attr-defined]
    assert not rewrite(CAP, _config(fake_llm, cache_dir=str(cache))).rewritten
    assert not cache.exists() or not list(cache.iterdir())
    fake_llm.mode = "ok"  # type: ignore[attr-defined]
    first = rewrite(CAP, _config(fake_llm, cache_dir=str(cache)))
    assert first.rewritten and len(list(cache.glob("*.json"))) == 1
    n = len(fake_llm.requests)  # type: ignore[attr-defined]
    fake_llm.mode = "error"  # type: ignore[attr-defined]
    again = rewrite(CAP, _config(fake_llm, cache_dir=str(cache)))
    assert again == first and len(fake_llm.requests) == n  # type: ignore[attr-defined]


def test_rewrite_sends_the_picture_only_with_images(fake_llm: ThreadingHTTPServer) -> None:
    rewrite(CAP, _config(fake_llm), image_png=PNG)
    rewrite(CAP, _config(fake_llm, images=True), image_png=PNG)
    (_, _, plain), (_, _, pictured) = fake_llm.requests  # type: ignore[attr-defined]
    assert isinstance(plain["messages"][1]["content"], str)
    parts = pictured["messages"][1]["content"]
    assert [p["type"] for p in parts] == ["text", "image_url"]
    url = parts[1]["image_url"]["url"]
    assert url.startswith("data:image/png;base64,")
    assert base64.b64decode(url.split(",", 1)[1]) == PNG


# --- --rewrite wired into the dataset build --------------------------------------


def _build(out: Path, config: LLMConfig, **kw: object):
    from aipparel.data.dataset import build_dataset, read_dataset

    build_dataset(out, num=6, seed=1, edits_per_garment=0, rewrite=config, **kw)
    return list(read_dataset(out))


def test_build_keeps_rewrites_the_checker_passes_and_caches_them(
    fake_llm: ThreadingHTTPServer, tmp_path: Path
) -> None:
    fake_llm.mode = "echo"  # type: ignore[attr-defined]
    config = LLMConfig(_url(fake_llm), "fake-4o", enabled=True)
    rows = _build(tmp_path / "a", config)
    sent = fake_llm.requests  # type: ignore[attr-defined]
    assert len(rows) == 6 and len(sent) == 6
    drafts = {_draft(body)[0] for _, _, body in sent}
    for row in rows:
        rw = row.attributes["rewrite"]
        assert rw["used"] is True, rw
        assert rw["rule_description"] in drafts
        assert row.description == f"In short: {rw['rule_description']}"
    cache = tmp_path / "a" / ".rewrite-cache"
    assert len(list(cache.glob("*.json"))) == 6
    # a rebuild in place, and a fresh folder reading the same cache, ask nothing
    fake_llm.mode = "error"  # type: ignore[attr-defined]
    again = _build(tmp_path / "a", config, overwrite=True)
    other = _build(
        tmp_path / "b", LLMConfig(_url(fake_llm), "fake-4o", enabled=True, cache_dir=str(cache))
    )
    assert len(fake_llm.requests) == 6  # type: ignore[attr-defined]
    assert [r.description for r in again] == [r.description for r in rows]
    assert [r.description for r in other] == [r.description for r in rows]


def test_build_falls_back_where_the_rewrite_contradicts_the_garment(
    fake_llm: ThreadingHTTPServer, tmp_path: Path
) -> None:
    fake_llm.mode = "liar"  # type: ignore[attr-defined]
    rows = _build(tmp_path / "a", LLMConfig(_url(fake_llm), "fake-4o", enabled=True, images=True))
    sent = {_draft(body)[0]: body for _, _, body in fake_llm.requests}  # type: ignore[attr-defined]
    assert len(sent) == 6
    for row in rows:
        rw = row.attributes["rewrite"]
        assert rw["used"] is False and rw["reason"].startswith("contradicted: "), rw
        assert "hood" not in row.description.lower() or "hood" in row.keywords
        # the rule text is kept, and it is what was sent, with the garment's picture
        body = sent[row.description]
        parts = body["messages"][1]["content"]
        url = next(p["image_url"]["url"] for p in parts if p["type"] == "image_url")
        assert base64.b64decode(url.split(",", 1)[1]) == row.front_png


def test_build_records_why_an_endpoint_failed(
    fake_llm: ThreadingHTTPServer, tmp_path: Path
) -> None:
    fake_llm.mode = "error"  # type: ignore[attr-defined]
    rows = _build(tmp_path / "a", LLMConfig(_url(fake_llm), "fake-4o", enabled=True))
    assert all(r.attributes["rewrite"] == {"used": False, "reason": "HTTP error 500"} for r in rows)
    assert not list((tmp_path / "a" / ".rewrite-cache").glob("*.json"))


def test_cli_build_rewrite_options(fake_llm: ThreadingHTTPServer, tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from aipparel.cli import app

    fake_llm.mode = "echo"  # type: ignore[attr-defined]
    args = ["data", "build", "--num", "2", "--seed", "1", "--image-size", "32"]
    args += ["--edits-per-garment", "0", "--out", str(tmp_path / "a")]
    result = CliRunner().invoke(
        app, [*args, "--rewrite", _url(fake_llm), "--rewrite-model", "m1", "--rewrite-images"]
    )
    assert result.exit_code == 0, result.output
    sent = [body for _, _, body in fake_llm.requests]  # type: ignore[attr-defined]
    assert len(sent) == 2 and {b["model"] for b in sent} == {"m1"}
    assert all(isinstance(b["messages"][1]["content"], list) for b in sent)
    assert len(list((tmp_path / "a" / ".rewrite-cache").glob("*.json"))) == 2
    bad = CliRunner().invoke(app, [*args, "--rewrite", "ftp://x", "--rewrite-model", "m1"])
    assert bad.exit_code != 0 and "--rewrite: expected an http(s) URL" in bad.stderr
