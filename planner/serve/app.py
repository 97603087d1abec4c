"""The ASGI application of ``omniplan serve`` (Starlette): the page, its static files and the JSON API.

Routes (the API reference is ``docs/serve.md``):

- ``GET /``: the page; ``GET /static/...``: its script and style.
- ``GET /api/files``, ``GET /api/file?path=``: the shipped (and the initial) robot and problem files.
- ``POST /api/parse``: a problem as plain data, and its robot's view.
- ``POST /api/plan`` (``?view=true``): the object of ``omniplan solve --json`` (and what the page draws).
- ``POST /api/yaml``: the edited problem as a YAML file.
- ``POST /api/export?format=csv|json|bag``: the plan's ``trajectory.csv``, ``summary.json``, ROS 2 bag.
- ``WS /api/live``: warm re-plans while the user drags.

Errors are JSON, as ``omniplan ... --json`` prints them: ``{"error": {"type", "message", ...}, "exit_code"}``;
a bad file is a 400 with the CLI's exit-2 message, a body over the limit a 413, a bug a 500. Nothing a
request sends stops the server. The solver work (plans, re-planner builds, live re-plans) runs in one
worker thread, one job at a time (IPOPT's linear solvers are not all thread-safe); the event loop stays
free for the page.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import contextlib
import json
import time
import traceback

from starlette.applications import Starlette
from starlette.middleware import Middleware
from starlette.middleware.trustedhost import TrustedHostMiddleware
from starlette.requests import Request
from starlette.responses import FileResponse, Response
from starlette.routing import Mount, Route, WebSocketRoute
from starlette.staticfiles import StaticFiles
from starlette.websockets import WebSocket, WebSocketDisconnect

from planner import __version__
from planner.errors import InfeasibleProblem, PlannerError, ProblemFileError
from planner.io.jsonable import jsonable
from planner.serve.live import LivePlanner
from planner.serve.report import STATIC
from planner.serve.service import PlanRequest, PlanService, RequestError, problem_yaml

__all__ = ["LOOPBACK_HOSTS", "MAX_BODY_BYTES", "create_app", "error_body"]
#: The largest request body accepted [bytes] (1 MiB: a problem and a robot file are a few kB).
MAX_BODY_BYTES = 1 << 20
#: The host names a loopback server answers to (requests naming another host are refused: DNS rebinding).
LOOPBACK_HOSTS = ("127.0.0.1", "localhost", "::1", "[::1]")


def error_body(exc: BaseException) -> tuple[dict, int]:
    """The JSON error of ``exc`` as ``omniplan ... --json`` prints it, and its HTTP status."""
    if isinstance(exc, ProblemFileError):
        return ({"error": {"type": "ProblemFileError", "message": str(exc), "file": exc.path, "field": exc.field,
                           "reason": exc.reason}, "exit_code": 2}, 400)
    if isinstance(exc, RequestError):
        return {"error": {"type": "usage", "message": str(exc)}, "exit_code": 2}, 400
    if isinstance(exc, InfeasibleProblem):
        return {"error": {"type": "InfeasibleProblem", "message": str(exc), **(exc.details or {})},
                "exit_code": 3}, 422
    if isinstance(exc, PlannerError):
        return {"error": {"type": type(exc).__name__, "message": str(exc)}, "exit_code": exc.exit_code}, 422
    return {"error": {"type": "internal", "message": f"internal error: {type(exc).__name__}: {exc}"},
            "exit_code": 1}, 500


def _json(payload: dict, status: int = 200, headers: dict | None = None) -> Response:
    return Response(json.dumps(jsonable(payload)), status_code=status, media_type="application/json",
                    headers=headers)


class _BodyLimit:
    """ASGI middleware: a request body over ``limit`` bytes is a 413, declared or streamed. The body is read
    here (at most ``limit`` bytes are kept) and handed to the application whole."""

    def __init__(self, app, limit: int):
        self.app, self.limit = app, int(limit)

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        declared = dict(scope.get("headers") or []).get(b"content-length")
        if declared is not None and declared.isdigit() and int(declared) > self.limit:
            return await self._too_large(scope, receive, send)
        chunks, size, more = [], 0, True
        while more:
            message = await receive()
            if message["type"] != "http.request":   # the client went away
                return None
            size += len(message.get("body", b""))
            if size > self.limit:
                return await self._too_large(scope, receive, send)
            chunks.append(message.get("body", b""))
            more = message.get("more_body", False)
        replayed = False

        async def replay():
            nonlocal replayed
            if not replayed:
                replayed = True
                return {"type": "http.request", "body": b"".join(chunks), "more_body": False}
            return await receive()

        await self.app(scope, replay, send)

    async def _too_large(self, scope, receive, send):
        body = {"error": {"type": "usage", "message": f"the request body is over {self.limit} bytes"},
                "exit_code": 2}
        await _json(body, 413)(scope, receive, send)


class _Worker:
    """The one thread the solver work runs in."""

    def __init__(self):
        self.pool = concurrent.futures.ThreadPoolExecutor(max_workers=1, thread_name_prefix="omniplan-solver")
        self.jobs = 0   # queued or running (read and written on the event loop only)

    def submit(self, fn, *args) -> asyncio.Future:
        """Queue ``fn(*args)``; the future is counted in :attr:`jobs` until it is done."""
        self.jobs += 1
        future = asyncio.get_running_loop().run_in_executor(self.pool, fn, *args)
        future.add_done_callback(self._done)
        return future

    def _done(self, future) -> None:
        self.jobs -= 1

    async def run(self, fn, *args):
        return await self.submit(fn, *args)


async def _body_of(request: Request):
    """The request's JSON body; a :class:`RequestError` (a 400) when it is not JSON."""
    try:
        return json.loads(await request.body())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise RequestError(f"the request body is not JSON: {exc}") from None


def _guarded(handler):
    """``handler`` whose exceptions become the CLI's JSON error objects (400/422/500), never the server's."""
    async def endpoint(request: Request):
        try:
            return await handler(request)
        except Exception as exc:  # a bad request, a bad file, an infeasible problem, a bug: never the server
            payload, status = error_body(exc)
            if status == 500:
                traceback.print_exc()
            return _json(payload, status)
    return endpoint


class _Handlers:
    """The endpoints of one application: the plan service, the drags' re-planner and the solver thread."""

    def __init__(self, service: PlanService, live: LivePlanner, worker: _Worker):
        self.service, self.live, self.worker = service, live, worker

    async def index(self, request: Request):
        return FileResponse(STATIC / "index.html", media_type="text/html")

    async def files(self, request: Request):
        return _json(self.service.files())

    async def file(self, request: Request):
        return _json(self.service.file(request.query_params.get("path", "")))

    async def parse(self, request: Request):
        return _json(self.service.parse(PlanRequest.from_json(await _body_of(request))))

    def _plan_and_prepare(self, req: PlanRequest, view: bool):
        t0 = time.perf_counter()
        out, code = self.service.plan(req, view=view)
        out = {**out, "request_s": time.perf_counter() - t0} if view else out
        return out, code

    def _prepare_live(self, req: PlanRequest):
        s = self.service.solved(req)
        try:
            self.live.prepare(req, s.problem, s.report.result)
        except Exception:  # a re-planner that cannot be built: the drags wait for releases
            traceback.print_exc()

    async def plan(self, request: Request):
        req = PlanRequest.from_json(await _body_of(request))
        view = request.query_params.get("view", "").lower() in ("1", "true", "yes")
        out, code = await self.worker.run(self._plan_and_prepare, req, view)
        if view:   # the page's plan: build the drags' re-planner next, in the solver thread
            self.worker.submit(self._prepare_live, req)
        return _json(out, headers={"X-Omniplan-Exit-Code": str(code)})

    async def to_yaml(self, request: Request):
        body = await _body_of(request)
        if not isinstance(body, dict) or not isinstance(body.get("problem_data"), dict):
            raise RequestError("expected {\"problem_data\": {...}} (the problem as plain data)")
        name = body.get("problem_name", "problem.yaml")
        return _json({"yaml": problem_yaml(body["problem_data"], str(name))})

    async def export(self, request: Request):
        req = PlanRequest.from_json(await _body_of(request))
        name, media, content = await self.worker.run(self.service.export, req,
                                                     request.query_params.get("format", ""))
        return Response(content, media_type=media, headers={"Content-Disposition": f'attachment; filename="{name}"'})

    async def health(self, request: Request):
        return _json({"version": __version__, "live_ready": self.live.ready, "jobs": self.worker.jobs})

    async def live_socket(self, ws: WebSocket):
        await ws.accept()
        try:
            while True:
                message = await ws.receive_text()
                await ws.send_text(json.dumps(jsonable(await self.worker.run(_live_reply, self.live, message))))
        except WebSocketDisconnect:
            return

    def routes(self) -> list:
        """The application's routes (module docstring)."""
        post = ["POST"]
        return [Route("/", self.index), Route("/api/health", _guarded(self.health)),
                Route("/api/files", _guarded(self.files)), Route("/api/file", _guarded(self.file)),
                Route("/api/parse", _guarded(self.parse), methods=post),
                Route("/api/plan", _guarded(self.plan), methods=post),
                Route("/api/yaml", _guarded(self.to_yaml), methods=post),
                Route("/api/export", _guarded(self.export), methods=post),
                WebSocketRoute("/api/live", self.live_socket),
                Mount("/static", StaticFiles(directory=STATIC), name="static")]


def create_app(service: PlanService, live: LivePlanner | None = None, loopback_only: bool = True,
               max_body_bytes: int = MAX_BODY_BYTES) -> Starlette:
    """The application.

    Parameters
    ----------
    service : PlanService
        The project folder, the initial files, the plans kept.
    live : LivePlanner, optional
        The drags' re-planner (default ``LivePlanner()``).
    loopback_only : bool
        Answer only requests addressed to a loopback name (``omniplan serve`` without ``--host``).
    max_body_bytes : int
        The request size limit [bytes].
    """
    live = LivePlanner() if live is None else live
    worker = _Worker()
    middleware = [Middleware(TrustedHostMiddleware, allowed_hosts=list(LOOPBACK_HOSTS))] if loopback_only else []

    @contextlib.asynccontextmanager
    async def lifespan(app):
        yield
        worker.pool.shutdown(wait=False, cancel_futures=True)

    app = Starlette(routes=_Handlers(service, live, worker).routes(), middleware=middleware, lifespan=lifespan)
    app.state.service, app.state.live = service, live
    return _BodyLimit(app, max_body_bytes)


def _live_reply(live: LivePlanner, message: str) -> dict:
    """One live message's reply (in the solver thread): never raises."""
    try:
        body = json.loads(message)
    except json.JSONDecodeError as exc:
        return {"id": None, "ok": False, "reason": f"not JSON: {exc}"}
    ident = body.get("id") if isinstance(body, dict) else None
    try:
        return {"id": ident, **live.replan(PlanRequest.from_json(body))}
    except Exception as exc:  # a bad edit mid-drag: say why, keep the socket
        payload, status = error_body(exc)
        if status == 500:
            traceback.print_exc()
        return {"id": ident, "ok": False, "reason": payload["error"]["message"]}
