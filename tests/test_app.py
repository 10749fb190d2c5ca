"""`aipparel serve`: the JSON API, the page in a headless browser, and a load test.

The page and most API tests answer generation with a stand-in runner that
returns a generated garment, so that they test the app rather than a model;
one test runs a tiny real model through the API."""

from __future__ import annotations

import asyncio
import io
import json
import shutil
import socket
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from aipparel.app.server import MAX_IMAGE_PIXELS, MAX_JSON_BYTES, create_app
from aipparel.garments.generate import generate as generate_garments
from aipparel.model.pipeline import Generation
from aipparel.pattern.spec import from_spec, to_spec
from aipparel.pattern.validate import validate

fastapi_testclient = pytest.importorskip("fastapi.testclient")
ARTIFACTS = Path(__file__).resolve().parents[1] / "out" / "test_artifacts"


@pytest.fixture(scope="module")
def garment():
    return next(iter(generate_garments(1, seed=4))).pattern


def stand_in(garment):
    """A runner answering every request with ``garment`` (valid), as the model would."""

    def run(requests):
        return [
            [Generation(garment, "description", True, True, validate(garment), [], "prompt")]
            * r["num_samples"]
            for r in requests
        ]

    return run


@pytest.fixture(scope="module")
def client(garment):
    return fastapi_testclient.TestClient(create_app(runner=stand_in(garment)))


def test_health_and_docs(client) -> None:
    r = client.get("/health")
    assert r.status_code == 200 and r.json()["status"] == "ok"
    assert client.get("/openapi.json").json()["paths"].keys() >= {
        "/v1/generate",
        "/v1/validate",
        "/v1/render",
        "/v1/export",
        "/health",
    }
    page = client.get("/")
    assert page.status_code == 200 and 'id="drop"' in page.text and "Generate" in page.text


def test_generate_answers_with_pattern_svg_and_findings(client, garment) -> None:
    r = client.post("/v1/generate", data={"text": "a loose tee"})
    assert r.status_code == 200, r.text
    (res,) = r.json()["results"]
    assert from_spec(res["pattern"]).same_as(garment)
    assert res["valid"] and res["svg"].startswith("<svg")
    for name in garment.panels:
        assert name in res["svg"]  # the drawing names its pieces


def test_validate_render_export(client, garment) -> None:
    spec = to_spec(garment)
    r = client.post("/v1/validate", json=spec)
    assert r.status_code == 200 and r.json()["valid"]
    r = client.post("/v1/render", json={"pattern": spec, "format": "png", "view": "front"})
    assert r.status_code == 200 and r.headers["content-type"] == "image/png"
    assert Image.open(io.BytesIO(r.content)).size[0] == 1200
    r = client.post("/v1/render", json={"pattern": spec, "markings": True})
    assert r.headers["content-type"].startswith("image/svg+xml") and b"e0" in r.content
    for to, magic in (("dxf", b"SECTION"), ("pdf", b"%PDF"), ("svg", b"<svg"), ("glb", b"glTF")):
        r = client.post("/v1/export", json={"pattern": spec, "to": to})
        assert r.status_code == 200, (to, r.text)
        assert magic in r.content[:400], to


def test_drape_answers_report_and_pictures(client, garment) -> None:
    """/v1/drape runs a real (coarse) Newton drape and returns its report and pictures."""
    pytest.importorskip("newton")
    import base64

    spec = to_spec(garment)
    r = client.post("/v1/drape", json={"pattern": spec, "resolution": 8})
    assert r.status_code == 200, r.text
    body = r.json()
    rep = body["report"]
    assert rep["solver"] == "newton SolverVBD" and rep["resolution"] == 8
    assert rep["sound"] == (not rep["reasons"])
    assert rep["stable"] and rep["steps"] > 0
    for view in ("front_png", "back_png"):
        img = Image.open(io.BytesIO(base64.b64decode(body[view])))
        assert img.size == (384, 384)
    r = client.post("/v1/drape", json={"pattern": spec, "resolution": 0.1})
    assert r.status_code == 422 and r.json()["field"] == "resolution"


def test_bad_input_is_4xx_naming_the_field(client, garment) -> None:
    spec = to_spec(garment)
    broken = json.loads(json.dumps(spec))
    del next(iter(broken["pattern"]["panels"].values()))["vertices"]
    cases = [
        (client.post("/v1/generate", data={}), 422, None),
        (client.post("/v1/generate", data={"instruction": "shorter"}), 422, "instruction"),
        (client.post("/v1/generate", data={"text": "x", "num_samples": "99"}), 422, "num_samples"),
        (client.post("/v1/generate", data={"text": "x", "num_samples": "two"}), 422, "num_samples"),
        (
            client.post("/v1/generate", data={"instruction": "x", "pattern_json": "{"}),
            400,
            "pattern",
        ),
        (
            client.post("/v1/generate", files={"image": ("x.png", b"not a picture", "image/png")}),
            422,
            "image",
        ),
        (client.post("/v1/validate", content=b"{not json"), 400, "body"),
        (client.post("/v1/validate", json=broken), 422, "pattern"),
        (client.post("/v1/render", json={"pattern": spec, "view": "side"}), 422, "view"),
        (client.post("/v1/render", json={"nothing": 1}), 422, "pattern"),
        (client.post("/v1/export", json={"pattern": spec, "to": "doc"}), 422, "to"),
        (
            client.post("/v1/export", json={"pattern": spec, "seam_allowance": -2}),
            422,
            "seam_allowance",
        ),
    ]
    for r, status, field in cases:
        assert r.status_code == status, r.text
        body = r.json()
        assert body["error"] and (field is None or body["field"] == field), body


def test_size_limits_answer_413(client) -> None:
    huge = b'{"pattern": {"panels": {}}, "pad": "' + b"x" * (MAX_JSON_BYTES + 10) + b'"}'
    r = client.post("/v1/validate", content=huge, headers={"content-type": "application/json"})
    assert r.status_code == 413 and "limit" in r.json()["error"]
    side = int(np.sqrt(MAX_IMAGE_PIXELS)) + 400  # about 40 megapixels, a small PNG
    buf = io.BytesIO()
    Image.new("1", (side * 2, side)).save(buf, format="PNG")
    r = client.post("/v1/generate", files={"image": ("big.png", buf.getvalue(), "image/png")})
    assert (
        r.status_code == 413 and r.json()["field"] == "image" and "megapixels" in r.json()["error"]
    )


def test_requests_arriving_together_share_batches(garment) -> None:
    app = create_app(runner=stand_in(garment))
    import httpx

    async def go():
        transport = httpx.ASGITransport(app=app)
        async with httpx.AsyncClient(transport=transport, base_url="http://t") as c:
            rs = await asyncio.gather(
                *[c.post("/v1/generate", data={"text": f"tee {k}"}) for k in range(6)]
            )
        return rs

    rs = asyncio.run(go())
    assert all(r.status_code == 200 for r in rs)
    assert max(app.state.batcher.batches) > 1  # at least one batch held several requests


def test_a_real_tiny_model_through_the_api(tiny_model_dir) -> None:
    folder = tiny_model_dir
    client = fastapi_testclient.TestClient(create_app(model=folder, max_new_tokens=24))
    assert client.get("/health").json()["model_available"]
    buf = io.BytesIO()
    Image.new("RGB", (64, 64), (90, 120, 200)).save(buf, format="PNG")
    r = client.post(
        "/v1/generate",
        data={"text": "a long skirt", "num_samples": "2"},
        files={"image": ("p.png", buf.getvalue(), "image/png")},
    )
    assert r.status_code == 200, r.text
    body = r.json()
    assert len(body["results"]) == 2 and body["results"][0]["task"] == "image_text"
    assert "a long skirt" in body["prompt"]


# --------------------------------------------------------------------------- a live server


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def live_server(garment):
    import uvicorn

    port = _free_port()
    config = uvicorn.Config(create_app(runner=stand_in(garment)), host="127.0.0.1", port=port,
                            log_level="warning")  # fmt: skip
    server = uvicorn.Server(config)
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    for _ in range(200):
        if server.started:
            break
        time.sleep(0.05)
    yield f"http://127.0.0.1:{port}"
    server.should_exit = True
    thread.join(timeout=10)


def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def test_the_page_in_a_browser(live_server, tmp_path) -> None:
    browser_path = _chromium()
    if browser_path is None:
        pytest.skip(
            "no Chromium on this machine (.ci/run installs it with apt-get install -y chromium)"
        )
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=browser_path, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1280, "height": 900}, accept_downloads=True)
        page.goto(live_server + "/")
        page.fill("#text", "a loose short-sleeved tee with a round neck")
        page.click("#go")
        page.wait_for_selector("#drawing svg", timeout=30_000)
        assert "valid" in page.inner_text("#verdict")
        assert page.locator("#drawing svg polygon").count() > 0
        with page.expect_download(timeout=30_000) as info:
            page.click("#downloads button[data-to=dxf]")
        saved = tmp_path / "download.dxf"
        info.value.save_as(saved)
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(ARTIFACTS / "app_page.png"), full_page=True)
        # a bad request is shown as a message, not a broken page
        page.click("#clear")
        page.fill("#instruction", "make it longer")
        page.click("#go")
        assert "needs both" in page.inner_text("#status")
        browser.close()
    import ezdxf

    doc = ezdxf.readfile(saved)
    assert len(doc.modelspace().query("INSERT")) > 0  # the pieces came down as a DXF


def test_load_200_requests_from_8_clients(live_server) -> None:
    """200 generation requests, 8 at a time, over loopback: none fails."""
    import httpx

    latencies: list[float] = []
    errors: list[str] = []

    async def client_loop(k: int, n: int) -> None:
        async with httpx.AsyncClient(base_url=live_server, timeout=60) as c:
            for i in range(n):
                t = time.perf_counter()
                r = await c.post("/v1/generate", data={"text": f"garment {k}-{i}"})
                latencies.append(time.perf_counter() - t)
                if r.status_code != 200:
                    errors.append(f"{r.status_code}: {r.text[:100]}")

    async def go():
        await asyncio.gather(*[client_loop(k, 25) for k in range(8)])

    t0 = time.perf_counter()
    asyncio.run(go())
    wall = time.perf_counter() - t0
    lat = np.array(latencies)
    report = {
        "requests": len(lat),
        "errors": len(errors),
        "wall_s": round(wall, 2),
        "p50_s": round(float(np.percentile(lat, 50)), 3),
        "p95_s": round(float(np.percentile(lat, 95)), 3),
        "p99_s": round(float(np.percentile(lat, 99)), 3),
    }
    print(json.dumps(report))
    assert errors == [] and len(lat) == 200
