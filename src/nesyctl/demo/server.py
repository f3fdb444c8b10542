"""The demo's web app (Starlette): the page, its small JSON API, and each episode as server-sent events.

Routes:

* ``GET /`` and ``/static/...``: the page (plain HTML, CSS and JavaScript shipped in the package; it fetches
  nothing from anywhere else, and its Content-Security-Policy forbids it to);
* ``GET /api/config``: the models and methods the pickers offer, T and delta_max;
* ``GET /api/start[?seed=N][&world=W]``: the start state ``env.reset(seed=N)`` draws (a random N without one)
  in world W (``relation``, ``scene`` or ``arm``), drawn by the env, with the canonical instruction of the goal
  it was drawn for;
* ``POST /api/episodes`` (JSON, see :mod:`nesyctl.demo.protocol`): the episode as a ``text/event-stream`` of
  ``start``, then ``step`` per step, then ``end`` (or ``failure`` with one line: a server down, a model that
  would not load). A closed page stops its episode. 503 "busy, try again" when every episode slot is taken;
* ``GET /api/health``: episodes running, admitted, refused, finished, cancelled, failed, steps.

Every error is ``{"error": "<one line>"}`` with a 4xx status (5xx only for a fault of nesyctl's own); a
client that closes its connection before its body arrives is let go without a word in the log. Every response,
the static files and the errors included, carries the Content-Security-Policy (no framing, nothing from
elsewhere) and ``X-Content-Type-Options: nosniff``.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import logging
import re
import secrets
from collections.abc import AsyncIterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sse_starlette.sse import EventSourceResponse, ServerSentEvent
from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.datastructures import MutableHeaders
from starlette.exceptions import HTTPException
from starlette.middleware import Middleware
from starlette.middleware.trustedhost import TrustedHostMiddleware
from starlette.requests import ClientDisconnect, Request
from starlette.responses import FileResponse, JSONResponse, Response
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles

from nesyctl.arm.program import ArmProgram
from nesyctl.demo.arm_episode import MODEL_JOB, ArmEnvPool, LiveArmEpisode, arm_start_preview
from nesyctl.demo.episode import EpisodeSettings, LiveEpisode, start_preview
from nesyctl.demo.protocol import (
    MAX_BODY_BYTES,
    MAX_INSTRUCTION_CHARS,
    MAX_SEED,
    METHOD_LABELS,
    WORLD_CHOICES,
    WORLDS,
    EpisodeRequest,
    RequestError,
)
from nesyctl.demo.scene_episode import LiveSceneEpisode, scene_start_preview
from nesyctl.demo.worker import ARM_LANE, CONTROL_LANE, Busy, EpisodeWorker, Ticket, model_lane
from nesyctl.env import DEFAULT_DELTA_MAX, DEFAULT_HORIZON
from nesyctl.errors import ConfigError, NesyctlError, RenderingUnavailableError
from nesyctl.llm import DEFAULT_MODEL, get_backend, get_task_backend, list_models
from nesyctl.relations import CANONICAL_INSTRUCTIONS
from nesyctl.scenes.program import Program
from nesyctl.scenes.reasoner import ProgramReasoner
from nesyctl.symbolic import RelationReasoner

STATIC = Path(__file__).parent / "static"
LOOPBACK_HOSTS = ("127.0.0.1", "localhost", "::1", "[::1]")  # [::1] is how a Host header names ::1
DEFAULT_MAX_EPISODES = 8  # episodes admitted at once; those on one model take turns on its thread
SECURITY_HEADERS = {  # on every response (SecurityHeaders)
    "Content-Security-Policy": "default-src 'self'; img-src 'self' data:; connect-src 'self'; "
                               "base-uri 'none'; form-action 'none'; frame-ancestors 'none'",
    "X-Content-Type-Options": "nosniff"}
PAGE_HEADERS = {**SECURITY_HEADERS, "Cache-Control": "no-cache"}
SEED_PATTERN = re.compile(rf"[0-9]{{1,{len(str(MAX_SEED))}}}")  # ASCII digits: str.isdigit takes "²" too
PING_S = 15  # a comment line this often keeps proxies from closing a quiet stream
SEND_TIMEOUT_S = 30.0  # a page that stops reading for this long is treated as gone
logger = logging.getLogger("nesyctl.demo")


@dataclass(frozen=True)
class DemoConfig:
    """What ``nesyctl demo`` serves: the default model, the admission bound, and the env's delta_max and T."""

    model: str = DEFAULT_MODEL
    max_episodes: int = DEFAULT_MAX_EPISODES
    delta_max: float = DEFAULT_DELTA_MAX
    horizon: int = DEFAULT_HORIZON
    host: str = "127.0.0.1"

    def __post_init__(self) -> None:
        if not self.model.strip():
            raise ConfigError("--model is empty; name a model from `nesyctl models`, e.g. --model smollm2")
        if self.max_episodes < 1:
            raise ConfigError(f"--max-episodes must be at least 1, got {self.max_episodes}")
        if not 0 < self.delta_max < float("inf"):
            raise ConfigError(f"--delta-max must be a positive number of px, got {self.delta_max}")
        if self.horizon < 1:
            raise ConfigError(f"--horizon must be at least 1 step, got {self.horizon}")


def served_models(default: str) -> list[str]:
    """The default first, then every in-process model that is installed here (``list_models``)."""
    installed = [info.spec for info in list_models() if info.kind == "embedded" and info.available]
    return [default, *(spec for spec in installed if spec != default)]


class DemoService:
    """The models, the worker and the episodes behind the routes."""

    def __init__(self, config: DemoConfig) -> None:
        self.config = config
        self.models = served_models(config.model)
        self.worker = EpisodeWorker(config.max_episodes)
        self.arm_envs = ArmEnvPool(config.max_episodes + 1)  # made on the arm lane on first use, kept there
        self._readers: dict[tuple[str, str], Any] = {}  # (world, model) -> reasoner; used on the model's lane

    def warm(self) -> None:
        """Load the default model and the controller, and answer once: the first page's run is then warm."""
        def first_decision() -> None:
            episode = self._open(EpisodeRequest(instruction=CANONICAL_INSTRUCTIONS["below"]))
            episode.begin()
            episode.close()
        self.worker.call_now(model_lane(self.config.model), first_decision)

    def _open(self, request: EpisodeRequest) -> LiveEpisode | LiveSceneEpisode | LiveArmEpisode:
        model = request.model or self.config.model
        key = (request.world, model)
        if key not in self._readers:
            self._readers[key] = (
                RelationReasoner(get_backend(model)) if request.world == "relation" else
                ProgramReasoner(get_task_backend(model, "program"),
                                program_type=ArmProgram if request.world == "arm" else Program))
        settings = EpisodeSettings(request.instruction, request.method, model, request.seed,
                                   self.config.delta_max, self.config.horizon)
        if request.world == "scene":
            return LiveSceneEpisode(settings, self._readers[key])
        if request.world == "arm":
            return LiveArmEpisode(settings, self._readers[key], self.arm_envs)
        return LiveEpisode(settings, self._readers[key])

    def close(self) -> None:
        """Close the kept arm envs on their lane, then stop the lanes (the app's shutdown)."""
        try:
            self.worker.call_now(ARM_LANE, self.arm_envs.close)
        finally:
            self.worker.shutdown()

    async def stream(self, request: EpisodeRequest, ticket: Ticket) -> AsyncIterator[ServerSentEvent]:
        episode: LiveEpisode | LiveSceneEpisode | LiveArmEpisode | None = None
        lane = model_lane(request.model or self.config.model)  # loading the model and reading the goal
        arm = request.world == "arm"  # an arm env lives on the arm lane: every job that touches it runs there
        try:
            episode = await self.worker.call(lane, self._open, request)
            if isinstance(episode, LiveArmEpisode):
                for kind, job in episode.opening():
                    message = await self.worker.call(lane if kind == MODEL_JOB else ARM_LANE, job)
            else:
                message = await self.worker.call(lane, episode.begin)
            yield _event("start", message)
            lane = lane if episode.steps_call_model else ARM_LANE if arm else CONTROL_LANE
            interval = episode.step_interval_s if isinstance(episode, LiveArmEpisode) else 0.0
            clock = asyncio.get_running_loop()
            shown = clock.time()
            while not episode.done:
                message = await self.worker.call(lane, episode.advance)
                ticket.steps += 1
                if interval:  # the arm plays at its simulated speed: 40 ms a step, 25 frames/s at most
                    await asyncio.sleep(max(0.0, shown + interval - clock.time()))
                    shown = clock.time()
                yield _event("step", message)
            ticket.outcome = "finished"
            yield _event("end", {"status": episode.status, "success": bool(episode.info.get("success")),
                                 "steps": episode.steps, "optimal_steps": episode.info.get("optimal_steps")})
        except NesyctlError as error:
            ticket.outcome = "failed"
            yield _event("failure", {"status": _one_line(str(error))})
        except Exception as error:  # a fault of our own: the log gets the traceback, the page one line
            logger.exception("episode failed")
            ticket.outcome = "failed"
            yield _event("failure", {"status": _one_line(f"internal error ({type(error).__name__}: {error}); "
                                                         "the server log has the traceback")})
        finally:
            if episode is not None:
                self.worker.call_later(ARM_LANE if arm else lane, episode.close)


class _EpisodeStream(EventSourceResponse):
    """The event stream that gives its episode slot back however it ends (finished, failed, page closed)."""

    def __init__(self, events: AsyncIterator[ServerSentEvent], ticket: Ticket) -> None:
        super().__init__(events, ping=PING_S, sep="\n", send_timeout=SEND_TIMEOUT_S,
                         headers={"Cache-Control": "no-store", "X-Accel-Buffering": "no"})
        self.ticket = ticket

    async def __call__(self, scope, receive, send) -> None:
        try:
            await super().__call__(scope, receive, send)
        finally:
            self.ticket.release()


def create_app(service: DemoService) -> Starlette:
    """The Starlette app over a :class:`DemoService` (``nesyctl demo`` serves it with uvicorn)."""

    async def index(request: Request) -> Response:
        return FileResponse(STATIC / "index.html", headers=PAGE_HEADERS)

    async def config(request: Request) -> Response:
        methods = [{"id": method, "label": text} for method, text in METHOD_LABELS.items()]
        return JSONResponse({"models": service.models, "default_model": service.config.model, "methods": methods,
                             "horizon": service.config.horizon, "delta_max": service.config.delta_max,
                             "max_instruction_chars": MAX_INSTRUCTION_CHARS})

    async def start(request: Request) -> Response:
        seed = _seed(request.query_params.get("seed"))
        world = request.query_params.get("world", "relation")
        if world not in WORLDS:
            raise RequestError(422, f"unknown world {world[:40]!r}; choose {WORLD_CHOICES}")
        if world == "arm":  # MuJoCo's env and frames belong to the arm lane's thread
            try:
                message = await service.worker.call(ARM_LANE, arm_start_preview, service.arm_envs, seed)
            except RenderingUnavailableError as error:  # the machine, not the request: 503 and the fix
                return JSONResponse({"error": _one_line(str(error))}, status_code=503)
        elif world == "scene":
            message = await run_in_threadpool(scene_start_preview, seed, service.config.delta_max)
        else:
            message = await run_in_threadpool(start_preview, seed, service.config.delta_max,
                                              service.config.horizon)
        return JSONResponse(message)

    async def episodes(request: Request) -> Response:
        if request.headers.get("content-type", "").split(";")[0].strip() != "application/json":
            raise RequestError(415, "send the episode as JSON with Content-Type: application/json")
        episode = EpisodeRequest.from_body(await _read_body(request))
        if episode.model is not None and episode.model not in service.models:
            raise RequestError(422, f"model {episode.model!r} is not served here; choose one of "
                                    f"{', '.join(service.models)}")
        try:
            ticket = service.worker.admit()
        except Busy as busy:
            return JSONResponse({"error": str(busy)}, status_code=503, headers={"Retry-After": "2"})
        return _EpisodeStream(service.stream(episode, ticket), ticket)

    async def health(request: Request) -> Response:
        return JSONResponse({"model": service.config.model, **service.worker.snapshot()})

    routes = [Route("/", index), Route("/api/config", config), Route("/api/start", start),
              Route("/api/episodes", episodes, methods=["POST"]), Route("/api/health", health),
              Mount("/static", StaticFiles(directory=STATIC), name="static")]
    middleware = [Middleware(SecurityHeaders)]  # first: outside the host check, so its 400 has them too
    if service.config.host in LOOPBACK_HOSTS:  # a page elsewhere cannot reach a loopback demo by a renamed host
        middleware.append(Middleware(TrustedHostMiddleware, allowed_hosts=list(LOOPBACK_HOSTS)))
    handlers = {RequestError: _request_error, HTTPException: _http_error, Exception: _server_error}

    @contextlib.asynccontextmanager
    async def lifespan(app: Starlette) -> AsyncIterator[None]:
        yield
        service.close()

    return Starlette(routes=routes, middleware=middleware, exception_handlers=handlers, lifespan=lifespan)


def _event(name: str, data: dict[str, Any]) -> ServerSentEvent:
    return ServerSentEvent(data=json.dumps(data), event=name)


def _one_line(text: str) -> str:
    return " ".join(text.split())


class SecurityHeaders:
    """ASGI middleware: :data:`SECURITY_HEADERS` on every HTTP response that does not set them itself."""

    def __init__(self, app: Any) -> None:
        self.app = app

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return

        async def send_with_headers(message) -> None:
            if message["type"] == "http.response.start":
                headers = MutableHeaders(scope=message)
                for name, value in SECURITY_HEADERS.items():
                    headers.setdefault(name, value)
            await send(message)

        await self.app(scope, receive, send_with_headers)


def _seed(text: str | None) -> int:
    if text is None:
        return secrets.randbelow(MAX_SEED + 1)
    if not SEED_PATTERN.fullmatch(text) or int(text) > MAX_SEED:
        shown = repr(text[:20]) + (f" ({len(text):,} characters)" if len(text) > 20 else "")
        raise RequestError(422, f"seed must be a whole number from 0 to {MAX_SEED}, got {shown}")
    return int(text)


async def _read_body(request: Request) -> bytes:
    """The body, read to its end (so the answer reaches the client), keeping at most MAX_BODY_BYTES."""
    kept, size = bytearray(), 0
    try:
        async for chunk in request.stream():
            size += len(chunk)
            if size <= MAX_BODY_BYTES:
                kept += chunk
    except ClientDisconnect:  # the page went away; the answer goes nowhere, and the log needs no traceback
        raise RequestError(400, "the connection closed before the request body arrived; send it whole") from None
    if size > MAX_BODY_BYTES:
        raise RequestError(413, f"the request body is {size:,} bytes; at most {MAX_BODY_BYTES:,} are read "
                                f"(an instruction has at most {MAX_INSTRUCTION_CHARS} characters)")
    return bytes(kept)


async def _request_error(request: Request, error: Exception) -> Response:
    assert isinstance(error, RequestError)
    return JSONResponse({"error": error.message}, status_code=error.status)


async def _http_error(request: Request, error: Exception) -> Response:
    assert isinstance(error, HTTPException)
    path = request.url.path
    messages = {404: f"nothing at {path}; the page is at /",
                405: f"{request.method} is not allowed on {path}; see docs/demo.md for the API"}
    return JSONResponse({"error": messages.get(error.status_code, _one_line(str(error.detail)))},
                        status_code=error.status_code, headers=getattr(error, "headers", None))


async def _server_error(request: Request, error: Exception) -> Response:
    logger.exception("request failed", exc_info=error)
    return JSONResponse({"error": f"internal error ({type(error).__name__}); the server log has the traceback"},
                        status_code=500, headers=SECURITY_HEADERS)  # outside the middleware: headers by hand
