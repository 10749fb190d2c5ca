"""Captions from design parameters (aipparel.data.captions) and the optional LLM
rewrite (aipparel.data.rewrite), the latter against a local fake endpoint."""

from __future__ import annotations

import copy
import json
import random
import threading
import time
from collections import Counter, defaultdict
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import numpy as np
import pytest

from aipparel.data import Caption, LLMConfig, caption, rewrite, traits
from aipparel.data.captions import SKIRT_LENGTHS, SLEEVE_LENGTHS, band
from aipparel.garments import DesignError, DesignSpace

SPACE = DesignSpace.default()


def design(changes: dict[str, object]) -> dict:
    """The default design (values form) with a few dotted-path values changed."""
    values = copy.deepcopy(SPACE.defaults())
    for path, value in changes.items():
        *groups, leaf = path.split(".")
        node = values
        for g in groups:
            node = node[g]
        node[leaf] = value
    return values


def text(c: Caption) -> str:
    return " ".join([c.title, *c.keywords, c.description]).lower()


# --- the reference designs ---------------------------------------------------


def test_all_reference_designs_caption(reference_records: list[dict]) -> None:
    captions = [caption(r["design"], i) for i, r in enumerate(reference_records)]
    assert len(captions) == 1500
    for c in captions:
        assert c.title and c.keywords and c.description and c.occasion
        assert c.title.lower() in c.description.lower()
        assert len(set(c.keywords)) == len(c.keywords)


@pytest.mark.parametrize("seeding", ["per-design", "one-seed"])
def test_different_keyword_sets_never_share_a_description(
    reference_records: list[dict], seeding: str
) -> None:
    by_text: dict[str, set[frozenset[str]]] = defaultdict(set)
    keyword_sets, titles, occasions = set(), set(), set()
    for i, r in enumerate(reference_records):
        c = caption(r["design"], i if seeding == "per-design" else 0)
        by_text[c.description].add(frozenset(c.keywords))
        keyword_sets.add(frozenset(c.keywords))
        titles.add(c.title)
        occasions.add(c.occasion)
    shared = [d for d, sets in by_text.items() if len(sets) > 1]
    print(
        f"\n[{seeding}] 1500 designs: {len(by_text)} distinct descriptions, "
        f"{len(keyword_sets)} distinct keyword sets, {len(titles)} titles, "
        f"{len(occasions)} distinct occasions; shared across keyword sets: {len(shared)}"
    )
    assert not shared
    assert len(by_text) >= len(keyword_sets)


def test_no_phrase_says_two_keywords(reference_records: list[dict]) -> None:
    """Why descriptions tell keyword sets apart: each phrase names one keyword."""
    owner: dict[str, str] = {}
    for r in reference_records:
        _, items, _ = traits(r["design"])
        for t in items:
            for p in t.phrases:
                assert owner.setdefault(p, t.keyword) == t.keyword, p


def test_reference_occasions_are_varied(reference_records: list[dict]) -> None:
    occ = [caption(r["design"], i).occasion for i, r in enumerate(reference_records)]
    assert len(set(occ)) > 200
    assert Counter(occ).most_common(1)[0][1] < 30
    events = {o for o in occ if "gala" in o or "beach" in o or "office" in o}
    assert events


# --- rules on hand-made designs ---------------------------------------------


def test_strapless_fitted_top_has_no_sleeve_or_collar_words() -> None:
    c = caption(
        design(
            {
                "meta.upper": "FittedShirt",
                "shirt.strapless": True,
                "sleeve.sleeveless": False,
                "sleeve.length": 1.0,
                "collar.component.style": "Hood2Panels",
            }
        )
    )
    assert "strapless" in c.keywords
    t = text(c)
    for word in ("sleeve", "neckline", "hood", "collar", "armhole", "cuff"):
        assert word not in t.replace("strapless neckline", ""), word


def test_strapless_only_applies_to_fitted_tops() -> None:
    c = caption(design({"meta.upper": "Shirt", "shirt.strapless": True}))
    assert "strapless" not in c.keywords
    assert "sleeveless" in c.keywords


def test_sleeveless_has_armholes_not_sleeve_lengths() -> None:
    c = caption(
        design({"meta.upper": "Shirt", "sleeve.length": 1.1, "sleeve.cuff.type": "CuffBand"})
    )
    assert "sleeveless" in c.keywords
    assert "curved armholes" in c.keywords
    assert not any("long" in k or "cuff" in k for k in c.keywords)


@pytest.mark.parametrize(
    ("length", "word"),
    [(0.1, "cap"), (0.3, "short"), (0.5, "elbow-length"), (0.7, "three-quarter"), (1.0, "long")],
)
def test_sleeve_length_words(length: float, word: str) -> None:
    c = caption(
        design({"meta.upper": "Shirt", "sleeve.sleeveless": False, "sleeve.length": length})
    )
    assert band(length, SLEEVE_LENGTHS) == word
    assert any(k.startswith(word) and "sleeve" in k for k in c.keywords)
    assert "armhole" not in text(c)


def test_godet_insert_count_only_for_godet_skirts() -> None:
    godet = caption(design({"meta.bottom": "GodetSkirt", "godet-skirt.num_inserts": 8}))
    assert "8 godets" in godet.keywords
    other = caption(design({"meta.bottom": "PencilSkirt", "godet-skirt.num_inserts": 8}))
    assert not any("godet" in k for k in other.keywords)
    assert "godet" not in other.description


def test_levels_only_for_tiered_skirts() -> None:
    tiers = caption(design({"meta.bottom": "SkirtLevels", "levels-skirt.num_levels": 3}))
    assert "4 tiers" in tiers.keywords
    circle = caption(design({"meta.bottom": "SkirtCircle", "levels-skirt.num_levels": 3}))
    assert not any("tier" in k for k in circle.keywords)


@pytest.mark.parametrize(
    ("bottom", "param"),
    [
        ("Skirt2", "skirt.length"),
        ("SkirtCircle", "flare-skirt.length"),
        ("SkirtManyPanels", "flare-skirt.length"),
        ("PencilSkirt", "pencil-skirt.length"),
        ("SkirtLevels", "levels-skirt.length"),
    ],
)
def test_each_skirt_reads_its_own_length(bottom: str, param: str) -> None:
    flat = {"meta.bottom": bottom, param: 0.92}
    c = caption(flat)
    assert "floor-length" in c.keywords
    assert c.title.startswith("floor-length")
    assert band(0.92, SKIRT_LENGTHS) == "floor-length"


def test_godet_length_follows_its_base() -> None:
    flat = {"meta.bottom": "GodetSkirt", "godet-skirt.base": "Skirt2", "skirt.length": 0.6}
    assert "midi" in caption(flat).keywords
    flat["godet-skirt.base"] = "PencilSkirt"
    flat["pencil-skirt.length"] = 0.25
    assert "mini" in caption(flat).keywords


def test_no_skirt_words_without_a_skirt() -> None:
    top = caption(design({"meta.upper": "FittedShirt", "skirt.flare": 15}))
    assert "skirt" not in text(top)
    pants = caption(design({"meta.bottom": "Pants", "pants.length": 0.9, "pants.width": 1.4}))
    assert "skirt" not in text(pants)
    assert "full-length trousers" in pants.keywords and "wide legs" in pants.keywords


def test_fitted_top_ignores_shirt_length_width_flare() -> None:
    changes = {"shirt.length": 0.6, "shirt.width": 1.3, "shirt.flare": 1.5}
    fitted = caption(design({"meta.upper": "FittedShirt", **changes}))
    assert fitted.keywords[0] == "fitted bodice"
    assert not {"cropped shirt", "loose fit", "flared top hem"} & set(fitted.keywords)
    loose = caption(design({"meta.upper": "Shirt", **changes}))
    assert {"cropped shirt", "loose fit", "flared top hem"} <= set(loose.keywords)


def test_low_rise_only_without_a_fitted_top() -> None:
    skirt = {"meta.bottom": "Skirt2", "skirt.rise": 0.6}
    assert "low rise" in caption(design(skirt)).keywords
    assert "low rise" not in caption(design({**skirt, "meta.upper": "FittedShirt"})).keywords
    assert "low rise" in caption(design({**skirt, "meta.upper": "Shirt"})).keywords


def test_titles_name_the_garment() -> None:
    dress = caption(design({"meta.upper": "FittedShirt", "meta.bottom": "SkirtCircle"}))
    assert dress.title == "sleeveless fitted dress with a mini circle skirt"
    jumpsuit = caption(design({"meta.upper": "Shirt", "meta.bottom": "Pants"}))
    assert "jumpsuit" in jumpsuit.title
    crop = caption(design({"meta.upper": "Shirt", "shirt.length": 0.6}))
    assert crop.title == "sleeveless crop top"
    tunic = caption(design({"meta.upper": "Shirt", "shirt.length": 2.0}))
    assert "tunic" in tunic.title


def test_hood_and_collar_styles() -> None:
    hood = caption(design({"meta.upper": "Shirt", "collar.component.style": "Hood2Panels"}))
    assert "hood" in hood.keywords and "hooded" in hood.title
    assert "cold" in hood.occasion or "chilly" in hood.occasion or "windy" in hood.occasion
    turtle = caption(design({"meta.upper": "Shirt", "collar.component.style": "Turtle"}))
    assert "turtleneck" in turtle.keywords
    # an asymmetric top drops the collar component, as GarmentCode does
    asym = caption(
        design(
            {"meta.upper": "Shirt", "collar.component.style": "Turtle", "left.enable_asym": True}
        )
    )
    assert "turtleneck" not in asym.keywords


def test_one_shoulder_top() -> None:
    c = caption(
        design(
            {"meta.upper": "FittedShirt", "left.enable_asym": True, "left.shirt.strapless": True}
        )
    )
    assert "one-shoulder" in c.keywords
    assert c.title.startswith("one-shoulder")


def test_occasions_follow_the_attributes() -> None:
    gala = caption(
        {
            "meta.upper": "FittedShirt",
            "meta.bottom": "SkirtCircle",
            "flare-skirt.length": 0.95,
            "flare-skirt.suns": 1.5,
        },
        3,
    )
    assert any(w in gala.occasion for w in ("gala", "black-tie", "evening wedding"))
    beach = caption(
        {"meta.upper": "Shirt", "meta.bottom": "SkirtCircle", "flare-skirt.length": 0.1}, 3
    )
    assert any(w in beach.occasion for w in ("beach", "festival", "seaside"))
    office = caption({"meta.bottom": "Pants", "pants.length": 0.9, "meta.wb": "StraightWB"}, 3)
    assert any(w in office.occasion for w in ("office", "flight", "business trip"))


def test_empty_design_is_a_design_error() -> None:
    with pytest.raises(DesignError, match="meta: empty garment"):
        caption(SPACE.defaults())
    with pytest.raises(DesignError, match="sleeve.length"):
        caption({"meta.upper": "Shirt", "sleeve.length": 3.0})


# --- determinism and variety -------------------------------------------------


def test_same_seed_same_text_any_design_form(reference_records: list[dict]) -> None:
    full = reference_records[0]["design"]
    values = SPACE.to_values(full)
    a, b = caption(full, 7), caption(values, 7)
    assert a == b
    assert caption(values, random.Random(7)) == a
    g1, g2 = np.random.default_rng(3), np.random.default_rng(3)
    assert caption(values, g1) == caption(values, g2)


def test_full_form_reads_like_values() -> None:
    values = design(
        {"meta.upper": "Shirt", "meta.bottom": "SkirtLevels", "sleeve.sleeveless": False}
    )
    assert caption(SPACE.to_full(values), 5) == caption(values, 5)


def test_seeds_vary_the_text_not_the_keywords(reference_records: list[dict]) -> None:
    for r in reference_records[:20]:
        caps = [caption(r["design"], s) for s in range(12)]
        assert len({c.keywords for c in caps}) == 1
        assert len({c.title for c in caps}) == 1
        assert len({c.description for c in caps}) >= 8
        assert len({c.occasion for c in caps}) >= 3


# --- the optional LLM rewrite ------------------------------------------------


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
            content = json.dumps({"description": "Rewritten   text.", "occasion": "A gala."})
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


def _config(server: ThreadingHTTPServer, **kw: object) -> LLMConfig:
    url = f"http://127.0.0.1:{server.server_address[1]}/v1/"
    return LLMConfig.from_mapping(
        {"url": url, "model": "fake-4o", "api_key": "k123", "enabled": True, **kw}
    )


CAP = caption({"meta.upper": "Shirt", "meta.bottom": "GodetSkirt"}, 0)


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
