"""``aipparel serve``: the web page and the JSON API.

| route | what |
|---|---|
| ``GET /`` | the page: a prompt box, a picture drop zone, a pattern upload with an instruction, the result drawn with its findings and downloads |
| ``GET /health`` | ``{"status": "ok", "model": ...}`` |
| ``POST /v1/generate`` | form fields ``text``, ``occasion``, ``instruction``, files ``image`` and ``pattern`` (or ``pattern_json``), ``num_samples``, ``temperature``, ``seed`` |
| ``POST /v1/validate`` | a specification JSON body: its findings |
| ``POST /v1/render`` | ``{"pattern": spec, "view": "flat", "markings": true, "format": "svg"}`` |
| ``POST /v1/export`` | ``{"pattern": spec, "to": "dxf", "seam_allowance": 1.0, "paper": "a4"}``: the file |
| ``GET /docs`` | the OpenAPI documentation |

The model loads once, on the first request that needs it. Generation requests
that arrive together are answered in shared batches: a worker collects what is
waiting for up to :data:`BATCH_WINDOW_S` (at most :data:`MAX_BATCH` requests)
and runs it on one thread. Uploads are bounded (:data:`MAX_JSON_BYTES`,
:data:`MAX_IMAGE_BYTES`, :data:`MAX_IMAGE_PIXELS`): larger ones get 413 with a
message. Bad input gets a 4xx whose JSON names the field
(``{"error": ..., "field": ...}``); never a 500 for what a client sent.
"""

from __future__ import annotations

import asyncio
import io
import json
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fastapi import File, Form, Request, UploadFile

from aipparel.pattern.errors import SpecError

MAX_JSON_BYTES = 5 * 1024 * 1024
MAX_IMAGE_BYTES = 15 * 1024 * 1024
MAX_IMAGE_PIXELS = 20_000_000
MAX_TEXT_CHARS = 2000
MAX_SAMPLES = 8
BATCH_WINDOW_S = 0.02
MAX_BATCH = 8
STATIC = Path(__file__).resolve().parent / "static"


class ApiError(Exception):
    def __init__(self, status: int, message: str, field: str | None = None):
        super().__init__(message)
        self.status, self.message, self.field = status, message, field


@dataclass
class _Job:
    request: Any
    future: asyncio.Future


class Batcher:
    """Collects generation requests and runs them in shared batches on one thread."""

    def __init__(self, get_model, runner=None):
        self._get_model = get_model
        self._runner = runner
        self._queue: asyncio.Queue | None = None
        self._task: asyncio.Task | None = None
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="aipparel-model")
        self.batches: list[int] = []  # sizes of the batches run, for tests and /health

    async def submit(self, request) -> list:
        if self._queue is None:
            self._queue = asyncio.Queue()
            self._task = asyncio.create_task(self._work())
        fut = asyncio.get_running_loop().create_future()
        await self._queue.put(_Job(request, fut))
        return await fut

    async def _work(self) -> None:
        assert self._queue is not None
        loop = asyncio.get_running_loop()
        while True:
            jobs = [await self._queue.get()]
            deadline = loop.time() + BATCH_WINDOW_S
            while len(jobs) < MAX_BATCH:
                timeout = deadline - loop.time()
                if timeout <= 0:
                    break
                try:
                    jobs.append(await asyncio.wait_for(self._queue.get(), timeout))
                except TimeoutError:
                    break
            self.batches.append(len(jobs))
            try:
                results = await loop.run_in_executor(
                    self._pool, self._run, [j.request for j in jobs]
                )
            except Exception as err:  # noqa: BLE001 - every waiting request gets the error
                for j in jobs:
                    if not j.future.done():
                        j.future.set_exception(err)
                continue
            for j, r in zip(jobs, results, strict=True):
                if not j.future.done():
                    j.future.set_result(r)

    def _run(self, requests: list) -> list:
        if self._runner is not None:
            return self._runner(requests)
        from aipparel.model.pipeline import run

        return run(requests, self._get_model())


def _pattern_from(raw: Any, field: str):
    from aipparel.pattern.spec import from_spec

    try:
        return from_spec(raw)
    except SpecError as err:
        raise ApiError(422, f"{field}: {err}", field) from None


def _cm(body: dict, key: str, default: float, lo: float, hi: float) -> float:
    """The number of cm ``body[key]`` (``default`` when absent), from ``lo`` to ``hi``."""
    try:
        value = float(body.get(key, default))
    except (TypeError, ValueError):
        raise ApiError(422, f"{key}: a number of cm", key) from None
    if not lo <= value <= hi:
        raise ApiError(422, f"{key}: between {lo:g} and {hi:g} cm, got {value:g}", key)
    return value


def _require_valid(pattern, verb: str) -> None:
    """422 naming the first validation error of ``pattern``, if it has one."""
    from aipparel.pattern.validate import validate

    errors = [f for f in validate(pattern) if f.severity == "error"]
    if errors:
        raise ApiError(422, f"pattern: invalid, cannot be {verb}: {errors[0]}", "pattern")


def _findings(pattern) -> list[dict]:
    from aipparel.pattern.validate import validate

    return [f.to_dict() for f in validate(pattern)]


def _svg_text(pattern, findings) -> str | None:
    """The flat drawing with panel names as SVG text; the errors among
    ``findings`` (the pattern's validation) drawn in red."""
    from aipparel.pattern.render import build_scene, write_svg

    faults = [f for f in findings if f.severity == "error"]
    try:
        scene = build_scene(pattern, "flat", names=True, faults=faults or None)
        with tempfile.TemporaryDirectory() as d:
            path = write_svg(scene, Path(d) / "p.svg", width=900)
            return path.read_text(encoding="utf-8")
    except Exception:  # noqa: BLE001 - a pattern too broken to draw is answered without a drawing
        return None


def create_app(model=None, runner=None, max_new_tokens: int = 1500):
    """The FastAPI app. ``model``: a folder or a loaded model (default: the
    shipped one); ``runner``: replaces the model run (``requests -> results``,
    for tests of the page and the API); ``max_new_tokens``: the generation
    budget per garment."""
    from fastapi import FastAPI
    from fastapi.responses import FileResponse, HTMLResponse, JSONResponse, Response

    from aipparel.model.pipeline import GenerateError, load_model, model_path, prepare

    state: dict[str, Any] = {"model": None if isinstance(model, (str, Path, type(None))) else model}

    def get_model():
        if state["model"] is None:
            state["model"] = load_model(model)
        return state["model"]

    batcher = Batcher(get_model, runner)
    drape_lock = asyncio.Lock()
    app = FastAPI(
        title="aipparel",
        description="Sewing patterns from words, pictures, occasions and edit instructions.",
        version=_version(),
    )
    app.state.batcher = batcher

    @app.exception_handler(ApiError)
    async def _api_error(_req, err: ApiError):
        return JSONResponse({"error": err.message, "field": err.field}, status_code=err.status)

    from fastapi.exceptions import RequestValidationError

    @app.exception_handler(RequestValidationError)
    async def _validation_error(_req, err: RequestValidationError):
        first = err.errors()[0] if err.errors() else {}
        loc = ".".join(str(x) for x in first.get("loc", ()) if x not in ("body", "query", "form"))
        return JSONResponse(
            {"error": f"{loc or 'request'}: {first.get('msg', 'invalid')}", "field": loc or None},
            status_code=422,
        )

    @app.middleware("http")
    async def _limit(request: Request, call_next):
        size = request.headers.get("content-length")
        limit = (
            MAX_IMAGE_BYTES + MAX_JSON_BYTES
            if request.url.path == "/v1/generate"
            else MAX_JSON_BYTES
        )
        if size is not None and size.isdigit() and int(size) > limit:
            return JSONResponse(
                {
                    "error": f"request body of {int(size) / 1e6:.1f} MB is over the {limit / 1e6:.0f} MB limit",
                    "field": None,
                },
                status_code=413,
            )
        return await call_next(request)

    @app.get("/", response_class=HTMLResponse, include_in_schema=False)
    async def page():
        return HTMLResponse((STATIC / "index.html").read_text(encoding="utf-8"))

    @app.get("/health")
    async def health():
        p = model_path(model) if isinstance(model, (str, Path, type(None))) else None
        available = (
            runner is not None
            or state["model"] is not None
            or (p is not None and (p / "aipparel_config.json").exists())
        )
        return {
            "status": "ok",
            "version": _version(),
            "model": str(p) if p else "given",
            "model_available": bool(available),
            "batches": len(batcher.batches),
        }

    async def _json_body(request: Request, field: str = "body") -> Any:
        raw = await request.body()
        if len(raw) > MAX_JSON_BYTES:
            raise ApiError(
                413,
                f"{field}: {len(raw) / 1e6:.1f} MB is over the {MAX_JSON_BYTES / 1e6:.0f} MB limit",
                field,
            )
        try:
            return json.loads(raw)
        except (json.JSONDecodeError, UnicodeDecodeError, RecursionError, ValueError) as err:
            raise ApiError(400, f"{field}: not JSON: {str(err)[:120]}", field) from None

    async def _pattern_body(request: Request):
        """The JSON body ``{"pattern": <specification>, ...}`` and its pattern."""
        body = await _json_body(request)
        if not isinstance(body, dict) or "pattern" not in body:
            raise ApiError(
                422, 'pattern: missing (send {"pattern": <specification>, ...})', "pattern"
            )
        return body, _pattern_from(body["pattern"], "pattern")

    @app.post("/v1/validate")
    async def validate_route(request: Request):
        """Findings of ``aipparel validate`` for the specification in the body."""
        body = await _json_body(request)
        inner = body.get("pattern") if isinstance(body, dict) else None
        # the specification itself, or {"pattern": <specification>} as /v1/render takes it
        spec = inner if isinstance(inner, dict) and "pattern" in inner else body
        pattern = _pattern_from(spec, "pattern")
        findings = await asyncio.get_running_loop().run_in_executor(None, _findings, pattern)
        return {
            "valid": not any(f["severity"] == "error" for f in findings),
            "findings": findings,
            "panels": len(pattern.panels),
            "stitches": len(pattern.stitches),
        }

    @app.post("/v1/render")
    async def render_route(request: Request):
        """The pattern drawn: SVG (default) or PNG; ``view`` flat, front or back."""
        from aipparel.pattern.render import VIEWS, build_scene, scene_image, write_svg

        body, pattern = await _pattern_body(request)
        view, fmt = body.get("view", "flat"), body.get("format", "svg")
        if view not in VIEWS:
            raise ApiError(422, f"view: one of {', '.join(VIEWS)}, got {view!r}", "view")
        if fmt not in ("svg", "png"):
            raise ApiError(422, f"format: svg or png, got {fmt!r}", "format")
        from aipparel.pattern.validate import validate

        markings = bool(body.get("markings", False)) and view == "flat"

        def draw() -> bytes:
            faults = [f for f in validate(pattern) if f.severity == "error"] or None
            scene = build_scene(pattern, view, names=True, markings=markings, faults=faults)
            if fmt == "png":
                buf = io.BytesIO()
                scene_image(scene, 1200).save(buf, format="PNG")
                return buf.getvalue()
            with tempfile.TemporaryDirectory() as d:
                return write_svg(scene, Path(d) / "p.svg", 1200).read_bytes()

        try:
            data = await asyncio.get_running_loop().run_in_executor(None, draw)
        except (ValueError, IndexError, ZeroDivisionError) as err:
            raise ApiError(422, f"pattern: cannot be drawn: {err}", "pattern") from None
        return Response(data, media_type="image/png" if fmt == "png" else "image/svg+xml")

    @app.post("/v1/export")
    async def export_route(request: Request):
        """The pattern as DXF, PDF, SVG, GLB or OBJ (a file download)."""
        from aipparel.pattern.export import FORMATS, export_pattern

        body, pattern = await _pattern_body(request)
        to = body.get("to", "dxf")
        if to not in FORMATS:
            raise ApiError(422, f"to: one of {', '.join(FORMATS)}, got {to!r}", "to")
        allowance = _cm(body, "seam_allowance", 1.0, 0.0, 10.0)
        paper = body.get("paper", "a4")
        if paper not in ("a4", "letter", "a0", "plotter"):
            raise ApiError(422, f"paper: a4, letter, a0 or plotter, got {paper!r}", "paper")
        _require_valid(pattern, "exported")
        body_mesh = None
        if to in ("glb", "obj") and body.get("body", True):
            from aipparel.garments.body import body_mesh as load_body

            body_mesh = load_body()
        name = str(body.get("name") or "pattern")
        safe = "".join(ch for ch in name if ch.isalnum() or ch in "-_")[:60] or "pattern"
        tmp = tempfile.mkdtemp(prefix="aipparel-export-")
        loop = asyncio.get_running_loop()
        path = await loop.run_in_executor(
            None,
            lambda: export_pattern(
                pattern,
                Path(tmp) / f"{safe}.{to}",
                to=to,
                seam_allowance=allowance,
                paper=paper,
                body=body_mesh,
                title=safe,
            ),
        )
        media = {
            "dxf": "image/vnd.dxf",
            "pdf": "application/pdf",
            "svg": "image/svg+xml",
            "glb": "model/gltf-binary",
            "obj": "model/obj",
        }[to]
        return FileResponse(path, media_type=media, filename=path.name)

    @app.post("/v1/drape")
    async def drape_route(request: Request):
        """The pattern simulated on the body (``aipparel drape``): the report, and the
        front and back pictures as base64 PNG. ``resolution``: mesh edge length, cm."""
        import base64

        from aipparel.data.images import draped_images
        from aipparel.drape import DrapeError, DrapeSettings, drape

        body, pattern = await _pattern_body(request)
        resolution = _cm(body, "resolution", 3.0, 1.0, 20.0)
        _require_valid(pattern, "draped")

        def run() -> dict:
            started = time.perf_counter()
            result = drape(pattern, settings=DrapeSettings(resolution=resolution, time_limit=120))
            pics = draped_images(result, size=384)
            return {
                "report": result.report.to_json(),
                "front_png": base64.b64encode(pics.front).decode(),
                "back_png": base64.b64encode(pics.back).decode(),
                "seconds": time.perf_counter() - started,
            }

        async with drape_lock:  # one simulation at a time: each takes the CPU
            try:
                return await asyncio.get_running_loop().run_in_executor(None, run)
            except DrapeError as err:
                raise ApiError(422, f"pattern: cannot be draped: {err}", "pattern") from None

    @app.post("/v1/generate")
    async def generate_route(
        text: str | None = Form(None),
        occasion: str | None = Form(None),
        instruction: str | None = Form(None),
        pattern_json: str | None = Form(None),
        num_samples: int = Form(1),
        temperature: float | None = Form(None),
        seed: int = Form(0),
        image: UploadFile | None = File(None),
        pattern: UploadFile | None = File(None),
    ):
        """A pattern from ``text``, an ``image``, both, an ``occasion``, or a
        ``pattern`` (file or ``pattern_json``) with an ``instruction``."""
        for field, value in (("text", text), ("occasion", occasion), ("instruction", instruction)):
            if value is not None and len(value) > MAX_TEXT_CHARS:
                raise ApiError(
                    413,
                    f"{field}: {len(value)} characters is over the {MAX_TEXT_CHARS} limit",
                    field,
                )
        text, occasion, instruction = (
            v if v is None or v.strip() else None for v in (text, occasion, instruction)
        )
        if not 1 <= num_samples <= MAX_SAMPLES:
            raise ApiError(
                422, f"num_samples: between 1 and {MAX_SAMPLES}, got {num_samples}", "num_samples"
            )
        png = None
        if image is not None and image.filename:
            png = await _read_image(image)
        source = None
        if pattern is not None and pattern.filename:
            raw = await pattern.read(MAX_JSON_BYTES + 1)
            if len(raw) > MAX_JSON_BYTES:
                raise ApiError(
                    413, f"pattern: over the {MAX_JSON_BYTES / 1e6:.0f} MB limit", "pattern"
                )
            pattern_json = raw.decode("utf-8", "replace")
        if pattern_json is not None and pattern_json.strip():
            try:
                spec = json.loads(pattern_json)
            except (json.JSONDecodeError, RecursionError, ValueError) as err:
                raise ApiError(400, f"pattern: not JSON: {str(err)[:120]}", "pattern") from None
            source = _pattern_from(spec, "pattern")
        try:
            m = get_model() if runner is None else None
        except GenerateError as err:
            raise ApiError(503, f"model: {err}", "model") from None
        t0 = time.perf_counter()
        try:
            if runner is None:
                request = prepare(
                    text,
                    image=png,
                    occasion=occasion,
                    pattern=source,
                    instruction=instruction,
                    model=m,
                    num_samples=num_samples,
                    temperature=temperature,
                    seed=seed,
                    max_new_tokens=max_new_tokens,
                )
            else:
                request = {
                    "text": text,
                    "image": png,
                    "occasion": occasion,
                    "pattern": source,
                    "instruction": instruction,
                    "num_samples": num_samples,
                }
                from aipparel.model.pipeline import _task

                _task(text, png, occasion, source, instruction)  # the same checks as the model's
        except GenerateError as err:
            field = str(err).split(":", 1)[0].strip()
            raise ApiError(422, str(err), field if field.isidentifier() else None) from None
        results = await batcher.submit(request)
        out = await asyncio.get_running_loop().run_in_executor(None, _answers, results)
        return {
            "results": out,
            "seconds": round(time.perf_counter() - t0, 3),
            "prompt": getattr(results[0], "prompt", "") if results else "",
        }

    return app


def _answers(results: list) -> list[dict]:
    """The JSON of each generated pattern: specification, findings, drawing."""
    from aipparel.pattern.spec import to_spec

    return [
        {
            "pattern": to_spec(g.pattern),
            "task": g.task,
            "valid": g.valid,
            "decodable": g.decodable,
            "findings": [f.to_dict() for f in g.findings],
            "svg": _svg_text(g.pattern, g.findings) if g.pattern.panels else None,
        }
        for g in results
    ]


async def _read_image(upload) -> bytes:
    from PIL import Image, UnidentifiedImageError

    raw = await upload.read(MAX_IMAGE_BYTES + 1)
    if len(raw) > MAX_IMAGE_BYTES:
        raise ApiError(413, f"image: over the {MAX_IMAGE_BYTES / 1e6:.0f} MB limit", "image")
    try:
        with Image.open(io.BytesIO(raw)) as img:
            w, h = img.size
            if w * h > MAX_IMAGE_PIXELS:
                raise ApiError(
                    413,
                    f"image: {w} x {h} is {w * h / 1e6:.0f} megapixels, over the "
                    f"{MAX_IMAGE_PIXELS / 1e6:.0f} limit",
                    "image",
                )
            img.load()
    except ApiError:
        raise
    except (UnidentifiedImageError, OSError, ValueError, Image.DecompressionBombError):
        raise ApiError(422, "image: not a readable picture (PNG, JPEG, ...)", "image") from None
    return raw


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("aipparel")
    except PackageNotFoundError:
        return "0"


def serve(host: str = "127.0.0.1", port: int = 8000, model=None) -> None:
    import uvicorn

    uvicorn.run(create_app(model), host=host, port=port, log_level="info")  # pragma: no cover
