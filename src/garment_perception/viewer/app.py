"""The viewer's web application: a JSON API per capability, the page, and a live stream.

``create_app()`` builds a FastAPI application; ``garment serve`` runs it with uvicorn on
127.0.0.1. Every answer is JSON (the page's files and images aside); an error is
``{"error": message}`` with a 4xx status (5xx only for a bug, and never with a stack
trace). Uploads are read by content, never by name: no path from a request is opened.
"""

from __future__ import annotations

import asyncio
import base64
import json
import logging
import threading
import time
from dataclasses import dataclass
from importlib import resources

import cv2
import numpy as np

from garment_perception.errors import GarmentPerceptionError, MissingDependencyError

try:
    from fastapi import FastAPI, File, Form, HTTPException, Request, UploadFile
    from fastapi.exceptions import RequestValidationError
    from fastapi.responses import HTMLResponse, JSONResponse, Response, StreamingResponse
    from fastapi.staticfiles import StaticFiles
    from starlette.exceptions import HTTPException as StarletteHTTPException
except ImportError as exc:  # pragma: no cover - depends on the install
    raise MissingDependencyError(
        "the viewer needs FastAPI: pip install 'garment-perception[viewer]'") from exc

__all__ = ["ViewerSettings", "create_app", "encode_png"]

log = logging.getLogger("garment_perception.viewer")


@dataclass(frozen=True)
class ViewerSettings:
    """Limits and options of the viewer.

    Attributes
    ----------
    max_upload_bytes : int, default 20 MiB
        Largest request body (all uploads together).
    max_pixels : int, default 25 megapixels
        Largest image accepted (width x height), checked from the header before decoding.
    max_side : int, default 8192
        Largest width or height.
    max_jobs : int, default 2
        Tasks run at once (one per core); others wait.
    max_waiting : int, default 32
        Requests allowed to wait for a job slot; beyond that the answer is 503.
    source : str or None
        The live source (``garment serve --source``): a video file, an image folder, a
        camera index or ``"realsense"``. Chosen at launch: a request cannot name one.
    prototypes : str, default "flat"
        The shipped prototype set for the live classification.
    live_task : str, default "classify"
        What the live stream runs: ``"classify"``, or ``"towel"`` for depth sources.
    """

    max_upload_bytes: int = 20 * 2 ** 20
    max_pixels: int = 25_000_000
    max_side: int = 8192
    max_jobs: int = 2
    max_waiting: int = 32
    source: str | None = None
    prototypes: str = "flat"
    live_task: str = "classify"


def encode_png(image: np.ndarray) -> bytes:
    """Encode an RGB (or grey) uint8 image as PNG bytes."""
    img = np.asarray(image)
    if img.ndim == 3:
        img = cv2.cvtColor(img, cv2.COLOR_RGB2BGR)
    ok, buf = cv2.imencode(".png", img)
    if not ok:  # pragma: no cover - OpenCV encodes any uint8 image
        raise RuntimeError("PNG encoding failed")
    return buf.tobytes()


def _error(status: int, message: str) -> JSONResponse:
    return JSONResponse({"error": message}, status_code=status)


class _Jobs:
    """At most ``slots`` tasks at once, at most ``waiting`` requests queued for a slot."""

    def __init__(self, slots: int, waiting: int):
        self.semaphore = asyncio.Semaphore(slots)
        self.waiting = 0
        self.limit = waiting

    async def run(self, func, *args, **kwargs):
        from starlette.concurrency import run_in_threadpool

        if self.waiting >= self.limit:
            raise HTTPException(503, "the server is busy: too many requests waiting, "
                                "try again shortly")
        self.waiting += 1
        try:
            await self.semaphore.acquire()
        finally:
            self.waiting -= 1
        try:
            return await run_in_threadpool(func, *args, **kwargs)
        finally:
            self.semaphore.release()


async def _read_upload(upload: UploadFile | None, name: str, settings: ViewerSettings):
    """Decode one uploaded image, checking its type and size before decoding it."""
    from garment_perception.imaging.io import decode_image, image_size

    if upload is None:
        return None
    data = await upload.read(settings.max_upload_bytes + 1)
    if len(data) > settings.max_upload_bytes:
        raise HTTPException(413, f"{name}: the upload is larger than "
                            f"{settings.max_upload_bytes // 2 ** 20} MiB")
    if not data:
        raise HTTPException(400, f"{name}: the upload is empty")
    try:
        _, width, height = image_size(data)
    except GarmentPerceptionError as exc:
        raise HTTPException(415, f"{name}: {exc}") from None
    if width * height > settings.max_pixels or max(width, height) > settings.max_side:
        raise HTTPException(413, f"{name}: {width} x {height} pixels is too large "
                            f"(at most {settings.max_pixels / 1e6:.0f} megapixels and "
                            f"{settings.max_side} per side)")
    try:
        return decode_image(data)
    except GarmentPerceptionError as exc:
        raise HTTPException(415, f"{name}: {exc}") from None


async def _read_intrinsics(upload: UploadFile | None, text: str | None):
    from garment_perception.imaging.depth import intrinsics_from_dict

    raw = None
    if upload is not None:
        raw = (await upload.read(65537))
        if len(raw) > 65536:
            raise HTTPException(413, "intrinsics: more than 64 KiB of JSON")
        raw = raw.decode("utf-8", errors="replace")
    elif text:
        raw = text
    if raw is None:
        return None
    try:
        data = json.loads(raw)
    except ValueError as exc:
        raise HTTPException(400, f"intrinsics: not JSON ({exc.msg})") from None
    try:
        return intrinsics_from_dict(data, where="intrinsics")
    except GarmentPerceptionError as exc:
        raise HTTPException(400, str(exc)) from None


def _read_numbers(text: str | None, field: str, what: str):
    """Read a form field of comma-separated numbers (``what``: "X,Y" or "X,Y,Z")."""
    if not text:
        return None
    try:
        values = np.array([float(v) for v in text.split(",")])
    except ValueError:
        values = np.array([])
    if len(values) != what.count(",") + 1:
        raise HTTPException(400, f"{field}: {what} expected, got {text[:40]!r}")
    if not np.isfinite(values).all():
        raise HTTPException(400, f"{field}: {what} must be finite")
    return values


def _samples() -> dict:
    """Generate the page's sample inputs: name -> (kind, task, PNG bytes)."""
    from garment_perception.datasets.synthetic import hanging_towel_depth, synthetic_shape

    out = {}
    for kind, seed in (("tshirt", 2), ("trousers", 1), ("longsleeve", 4), ("skirt", 3)):
        mask = synthetic_shape(kind, seed=seed, size=320)
        photo = np.where(mask[:, :, None], np.array([70, 110, 190], np.uint8),
                         np.array([235, 232, 226], np.uint8))
        out[f"{kind}.png"] = ("image", "classify", encode_png(photo))
    depth, _, _ = hanging_towel_depth()
    ok, buf = cv2.imencode(".png", depth)
    out["towel-depth.png"] = ("depth", "towel", buf.tobytes())
    return out


def _prototype_outlines(kind: str, points: int = 64) -> dict:
    """Return the shipped prototypes as small closed outlines per type, in unit boxes."""
    from garment_perception.recognition import default_prototypes

    protos = default_prototypes(kind)
    out: dict = {}
    for contour, label in zip(protos.contours, protos.labels, strict=True):
        pts = np.asarray(contour.points, dtype=np.float64)
        pts = pts[np.linspace(0, len(pts), points, endpoint=False).astype(int)]
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        pts = (pts - lo) / max(float((hi - lo).max()), 1e-9)
        out.setdefault(label, []).append(np.round(pts, 3).tolist())
    return out


def create_app(settings: ViewerSettings | None = None) -> FastAPI:
    """Build the viewer's application.

    Parameters
    ----------
    settings : ViewerSettings, optional

    Returns
    -------
    fastapi.FastAPI
        Routes: ``GET /`` (the page), ``/static/...``, ``GET /api/health``,
        ``GET /api/samples``, ``GET /api/samples/{name}``, ``GET /api/prototypes``,
        ``POST /api/classify``, ``/api/fold``, ``/api/parse``, ``/api/towel``,
        ``/api/auto``, ``GET /api/live.mjpg``, ``GET /api/live/stats``; the OpenAPI
        schema at ``/openapi.json``.
    """
    from garment_perception import __version__
    from garment_perception.viewer.tasks import TASKS, run_task

    settings = settings or ViewerSettings()
    app = FastAPI(title="garment-perception viewer", version=__version__,
                  description="What garment-perception sees: recognition, folds, parts "
                  "and hanging towels, one JSON API per capability.")
    static = resources.files("garment_perception.viewer") / "static"
    app.mount("/static", StaticFiles(directory=str(static)), name="static")
    jobs = _Jobs(settings.max_jobs, settings.max_waiting)
    samples = _samples()
    live = _LiveState(settings)

    @app.middleware("http")
    async def limit_body(request: Request, call_next):
        size = request.headers.get("content-length")
        if size is not None:
            try:
                too_big = int(size) > settings.max_upload_bytes + 65536
            except ValueError:
                return _error(400, "a malformed Content-Length header")
            if too_big:
                return _error(413, f"the request is larger than "
                              f"{settings.max_upload_bytes // 2 ** 20} MiB")
        return await call_next(request)

    @app.exception_handler(StarletteHTTPException)
    async def http_error(request, exc: StarletteHTTPException):
        return _error(exc.status_code, str(exc.detail))

    @app.exception_handler(RequestValidationError)
    async def validation_error(request, exc: RequestValidationError):
        parts = []
        for e in exc.errors()[:3]:
            where = ".".join(str(x) for x in e.get("loc", ()) if x != "body")
            parts.append(f"{where}: {e.get('msg', 'invalid')}" if where else e.get("msg"))
        return _error(422, "; ".join(parts) or "invalid request")

    @app.exception_handler(GarmentPerceptionError)
    async def library_error(request, exc: GarmentPerceptionError):
        return _error(422, str(exc))

    @app.exception_handler(Exception)
    async def unexpected(request, exc: Exception):  # pragma: no cover - a bug
        log.exception("unexpected error on %s", request.url.path)
        return _error(500, f"internal error ({exc.__class__.__name__}); see the server log")

    @app.get("/", response_class=HTMLResponse, include_in_schema=False)
    async def page():
        return (static / "index.html").read_text(encoding="utf-8")

    @app.get("/api/health")
    async def health() -> dict:
        """Return the server's version, tasks and limits."""
        return {"status": "ok", "version": __version__, "tasks": [*TASKS, "auto"],
                "max_upload_bytes": settings.max_upload_bytes,
                "max_pixels": settings.max_pixels, "live": settings.source is not None}

    @app.get("/api/samples")
    async def sample_list() -> list:
        """List the sample inputs the project generates (name, kind, suggested task)."""
        return [{"name": k, "kind": kind, "task": task}
                for k, (kind, task, _) in samples.items()]

    @app.get("/api/samples/{name}")
    async def sample(name: str):
        """One sample as PNG (names from ``/api/samples`` only)."""
        if name not in samples:
            raise HTTPException(404, f"no sample named {name[:60]!r}")
        return Response(samples[name][2], media_type="image/png")

    @app.get("/api/prototypes")
    async def prototypes(kind: str = "flat") -> dict:
        """Return the shipped prototypes as outlines per type (points in a unit box)."""
        if kind not in ("flat", "hanging", "folding"):
            raise HTTPException(404, f"no shipped prototype set {kind[:40]!r} (flat, "
                                "hanging or folding)")
        return _prototype_outlines(kind)

    async def run(task: str, image, depth, mask, intrinsics, intrinsics_json, grasp, up):
        arrays = {"image": await _read_upload(image, "image", settings),
                  "depth": await _read_upload(depth, "depth", settings),
                  "mask": await _read_upload(mask, "mask", settings)}
        if all(v is None for v in arrays.values()):
            raise HTTPException(400, "no input: upload an image, a mask or a depth image")
        K = await _read_intrinsics(intrinsics, intrinsics_json)
        out = await jobs.run(run_task, task, intrinsics=K,
                             grasp=_read_numbers(grasp, "grasp", "X,Y in pixels"),
                             up=_read_numbers(up, "up", "X,Y,Z in the camera frame"),
                             **arrays)
        body = {"task": out.task, "result": out.result, "ms": out.ms,
                "overlay_png": base64.b64encode(encode_png(out.overlay)).decode("ascii")}
        if arrays["depth"] is not None:
            from garment_perception.live.loop import colourise_depth

            body["depth_png"] = base64.b64encode(
                encode_png(colourise_depth(arrays["depth"]))).decode("ascii")
        return body

    def endpoint(task: str):
        async def handler(image: UploadFile | None = File(None),
                          depth: UploadFile | None = File(None),
                          mask: UploadFile | None = File(None),
                          intrinsics: UploadFile | None = File(None),
                          intrinsics_json: str | None = Form(None),
                          grasp: str | None = Form(None),
                          up: str | None = Form(None)) -> dict:
            return await run(task, image, depth, mask, intrinsics, intrinsics_json, grasp,
                             up)
        handler.__name__ = f"{task}_endpoint"
        handler.__doc__ = (f"Run the {task} task. Multipart fields: image, depth (16-bit "
                           "PNG, mm), mask, intrinsics (JSON file) or intrinsics_json, "
                           "grasp (X,Y), up (X,Y,Z: the world's up in the camera "
                           "frame, for the towel). Answer: task, result (as the CLI's "
                           "--json), ms, "
                           "overlay_png (base64), depth_png (with depth).")
        return handler

    for task in (*TASKS, "auto"):
        app.post(f"/api/{task}", name=task)(endpoint(task))

    @app.get("/api/live.mjpg")
    async def live_stream():
        """Stream the live source, processed frame by frame, as MJPEG."""
        if settings.source is None:
            raise HTTPException(404, "no live source: start the server with "
                                "`garment serve --source ...`")
        if not live.claim():
            raise HTTPException(409, "the live stream is already being watched")
        return StreamingResponse(live.frames(),
                                 media_type="multipart/x-mixed-replace; boundary=frame")

    @app.get("/api/live/stats")
    async def live_stats() -> dict:
        """Return the live stream's frames processed and frames per second."""
        return live.stats()

    return app


class _LiveState:
    """One live stream at a time, processed server-side at the source's rate."""

    def __init__(self, settings: ViewerSettings):
        self.settings = settings
        self.lock = threading.Lock()
        self.busy = False
        self.frames_done = 0
        self.fps = 0.0
        self.label = None

    def claim(self) -> bool:
        with self.lock:
            if self.busy:
                return False
            self.busy = True
            return True

    def stats(self) -> dict:
        return {"source": self.settings.source is not None, "streaming": self.busy,
                "frames": self.frames_done, "fps": round(self.fps, 2), "label": self.label}

    def frames(self):
        from garment_perception.live import LiveLoop, TowelLoop, open_source
        from garment_perception.recognition import default_prototypes

        try:
            loop = (TowelLoop() if self.settings.live_task == "towel"
                    else LiveLoop(default_prototypes(self.settings.prototypes)))
            last = time.perf_counter()
            for frame in open_source(self.settings.source):
                result = loop.process(frame)
                now = time.perf_counter()
                rate = 1.0 / max(now - last, 1e-9)
                self.fps = rate if self.frames_done == 0 else 0.9 * self.fps + 0.1 * rate
                last = now
                self.frames_done += 1
                self.label = result.label
                picture = loop.draw(frame, result, self.fps)
                ok, buf = cv2.imencode(".jpg", cv2.cvtColor(picture, cv2.COLOR_RGB2BGR))
                if ok:
                    yield (b"--frame\r\nContent-Type: image/jpeg\r\n\r\n" + buf.tobytes()
                           + b"\r\n")
        except GarmentPerceptionError as exc:
            log.warning("live source stopped: %s", exc)
        finally:
            with self.lock:
                self.busy = False
