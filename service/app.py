"""The stateless HTTP API (DESIGN.md §2). Every job, state and event lives in Redis, so any replica
serves any job and any stream; CPU work runs in a bounded process pool (``service.pool``)."""
from __future__ import annotations

import asyncio
import json
import logging
import re
import time
import uuid
from contextlib import asynccontextmanager
from typing import Annotated, Any

import redis.asyncio as aioredis
from fastapi import FastAPI, Header, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, PlainTextResponse, Response
from prometheus_client import CONTENT_TYPE_LATEST, CollectorRegistry, Gauge, Histogram, generate_latest
from redis.exceptions import RedisError
from sse_starlette.sse import EventSourceResponse
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.routing import Match
from syncpin import wire

from service import errors, limits, queue
from service.pool import Crashed, EngineError, EnginePool, Saturated, TimedOut, Unprocessable
from service.settings import Settings, get_settings

log = logging.getLogger("syncpin.service")

JOB_ID = re.compile(r"^[0-9a-f]{32}$")
EVENT_ID = re.compile(r"^\d{1,20}-\d{1,20}$")
MAX_MSG = 300


# ----------------------------------------------------------------------------------------------- errors

_err = errors.item


def _422(items: list[dict]) -> JSONResponse:
    return JSONResponse(status_code=422, content={"detail": items})


_field_loc = errors.field_loc


def _busy(detail: str, retry_after: int) -> JSONResponse:
    return JSONResponse(status_code=503, content={"detail": detail}, headers={"Retry-After": str(retry_after)})


def _404(job_id: str) -> JSONResponse:
    shown = job_id if len(job_id) <= 40 else job_id[:40] + "..."
    return JSONResponse(status_code=404, content={"detail": f"no simulation with id {shown!r}"})


# ------------------------------------------------------------------------------------------- middleware

class BodyLimit:
    """Refuse bodies over the limit (413) before they are parsed, by header and by counting bytes."""

    def __init__(self, app, max_bytes: int):
        self.app = app
        self.max_bytes = max_bytes

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        for k, v in scope.get("headers", []):
            if k == b"content-length":
                try:
                    too_big = int(v) > self.max_bytes
                except ValueError:
                    too_big = False
                if too_big:
                    return await self._reject(send)
        seen = 0
        rejected = False

        async def limited():
            nonlocal seen, rejected
            message = await receive()
            if message["type"] == "http.request":
                seen += len(message.get("body", b""))
                if seen > self.max_bytes:
                    rejected = True
                    raise _TooLarge()
            return message

        try:
            return await self.app(scope, limited, send)
        except _TooLarge:
            return await self._reject(send)

    async def _reject(self, send):
        body = json.dumps({"detail": f"request body exceeds the limit of {self.max_bytes} bytes"}).encode()
        await send({"type": "http.response.start", "status": 413,
                    "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())]})
        await send({"type": "http.response.body", "body": body})


class _TooLarge(Exception):
    pass


# ---------------------------------------------------------------------------------------------- metrics

class Metrics:
    def __init__(self):
        self.registry = CollectorRegistry()
        self.latency = Histogram("syncpin_request_seconds", "HTTP request latency", ["method", "route", "status"],
                                 registry=self.registry,
                                 buckets=(.001, .0025, .005, .01, .025, .05, .1, .25, .5, 1, 2.5, 5, 10, 30, 60))
        self.queue_depth = Gauge("syncpin_queue_depth", "tasks waiting for a worker", registry=self.registry)
        self.tasks_pending = Gauge("syncpin_tasks_pending", "tasks claimed by a worker and not yet acked",
                                   registry=self.registry)
        self.jobs = Gauge("syncpin_jobs", "jobs by state (queued/running: now; terminal: total since the "
                                          "Redis was created)", ["state"], registry=self.registry)
        self.heartbeat = Gauge("syncpin_worker_heartbeat_age_seconds", "seconds since each worker's last "
                                                                        "heartbeat", ["worker"], registry=self.registry)
        self.workers_alive = Gauge("syncpin_workers_alive", "workers with a heartbeat in the last 3 claim "
                                                             "timeouts", registry=self.registry)
        self.pool_busy = Gauge("syncpin_pool_busy", "engine pool processes computing", registry=self.registry)


# ----------------------------------------------------------------------------------------------- the app

def create_app(settings: Settings | None = None) -> FastAPI:
    settings = settings or get_settings()
    keys = queue.Keys(settings.key_prefix)
    metrics = Metrics()
    state: dict[str, Any] = {}

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        from service.embedded import resolve_redis_url

        url, embedded = resolve_redis_url(settings.redis_url, settings.data_dir)
        r = aioredis.Redis.from_url(url, decode_responses=False, health_check_interval=30)
        state["redis"] = r
        state["emit"] = r.register_script(queue.EMIT)
        state["finish"] = r.register_script(queue.FINISH)
        pool = EnginePool(settings.pool_workers, settings.pool_queue, settings.model_dump_json())
        await pool.start()
        state["pool"] = pool
        try:
            await r.xgroup_create(keys.tasks, queue.GROUP, id="0", mkstream=True)
        except RedisError as exc:
            if "BUSYGROUP" not in str(exc):
                log.warning("could not create the consumer group: %s", exc)
        try:
            yield
        finally:
            await pool.stop()
            await r.aclose()
            if embedded is not None:
                embedded.close()

    app = FastAPI(
        title="syncpin",
        version="1.0.0",
        summary="Control of synchronous patterns in networks of coupled oscillators (Lin et al.)",
        description="Analysis of cluster-synchronization patterns (symmetry, control network, thresholds of "
                    "eqs. 12, 13, 29), master stability functions, and queued verification simulations "
                    "streamed as server-sent events.",
        lifespan=lifespan,
    )
    app.state.settings = settings
    app.state.metrics = metrics
    app.state.shared = state

    # ------------------------------------------------------------------------------ error handlers
    @app.exception_handler(RequestValidationError)
    async def _validation(request: Request, exc: RequestValidationError):
        return _422(errors.from_pydantic(list(exc.errors())))

    @app.exception_handler(Unprocessable)
    async def _unprocessable(request: Request, exc: Unprocessable):
        return _422(exc.items)

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException):
        if exc.status_code == 400:  # a body FastAPI could not even decode: same shape as any bad input
            return _422([_err(["body"], "the body is not valid JSON (UTF-8)", "json_invalid")])
        headers = dict(exc.headers or {})
        if exc.status_code == 405:  # Allow must list the methods of every route on this path
            methods = set()
            for route in app.router.routes:
                match, _ = route.matches({**request.scope, "method": "GET"})
                if match != Match.NONE and getattr(route, "methods", None):
                    methods |= set(route.methods)
            if methods:
                headers["Allow"] = ", ".join(sorted(methods))
        return JSONResponse(status_code=exc.status_code, content={"detail": exc.detail}, headers=headers)

    @app.exception_handler(limits.LimitExceeded)
    async def _limit(request: Request, exc: limits.LimitExceeded):
        return _422([_err(exc.loc, exc.msg, "limit_exceeded")])

    @app.exception_handler(EngineError)
    async def _engine(request: Request, exc: EngineError):
        return _422([_err(_field_loc(exc.field), exc.reason, "invalid_input")])

    @app.exception_handler(Saturated)
    async def _saturated(request: Request, exc: Saturated):
        return _busy("every engine process is busy; retry later", settings.retry_after)

    @app.exception_handler(TimedOut)
    async def _timedout(request: Request, exc: TimedOut):
        return _busy(str(exc) + "; retry later or make the request smaller", settings.retry_after)

    @app.exception_handler(RedisError)
    async def _redis_down(request: Request, exc: RedisError):
        return _busy(f"the job store is unavailable ({type(exc).__name__})", settings.retry_after)

    @app.exception_handler(Crashed)
    async def _crashed(request: Request, exc: Crashed):
        log.error("engine failure on %s: %s", request.url.path, exc)
        return JSONResponse(status_code=500, content={"detail": f"internal engine error: {str(exc)[:MAX_MSG]}"})

    # ------------------------------------------------------------------------------ latency metric
    @app.middleware("http")
    async def _timing(request: Request, call_next):
        t0 = time.perf_counter()
        response = await call_next(request)
        route = request.scope.get("route")
        path = getattr(route, "path", "unmatched")
        metrics.latency.labels(request.method, path, str(response.status_code)).observe(time.perf_counter() - t0)
        return response

    responses_common = {
        422: {"model": wire.ValidationErrorResponse, "description": "invalid input: each item names the field"},
        413: {"model": wire.ErrorResponse, "description": "body too large"},
    }
    busy = {503: {"model": wire.ErrorResponse, "description": "busy or time limit reached; see Retry-After"}}
    not_found = {404: {"model": wire.ErrorResponse, "description": "unknown simulation id"}}

    def redis() -> aioredis.Redis:
        return state["redis"]

    # --------------------------------------------------------------------------------------- routes
    @app.get("/healthz", response_model=wire.Health, tags=["ops"])
    async def healthz():
        """Liveness: the process answers."""
        return {"status": "ok", "checks": {}}

    @app.get("/readyz", response_model=wire.Health, tags=["ops"],
             responses={503: {"model": wire.Health, "description": "not ready"}})
    async def readyz():
        """Readiness: Redis answers and the engine pool is up."""
        checks = {}
        ok = True
        try:
            await asyncio.wait_for(redis().ping(), 2)
            checks["redis"] = "ok"
        except Exception as exc:  # noqa: BLE001
            checks["redis"] = f"unavailable: {type(exc).__name__}"
            ok = False
        pool = state.get("pool")
        checks["pool"] = "ok" if pool is not None and pool.alive() else "down"
        ok = ok and checks["pool"] == "ok"
        return JSONResponse(status_code=200 if ok else 503, content={"status": "ok" if ok else "unavailable",
                                                                      "checks": checks})

    @app.get("/metrics", tags=["ops"], response_class=PlainTextResponse,
             responses={200: {"content": {"text/plain": {}}, "description": "Prometheus exposition"}})
    async def metrics_route():
        """Prometheus metrics: request latency, queue depth, jobs by state, worker heartbeats."""
        r = redis()
        try:
            length = await r.xlen(keys.tasks)
            pending = await r.xpending(keys.tasks, queue.GROUP)
            npending = int(pending.get("pending", 0)) if isinstance(pending, dict) else 0
            metrics.queue_depth.set(max(0, length - npending))
            metrics.tasks_pending.set(npending)
            stats = queue.decode_hash(await r.hgetall(keys.stats))
            for st in ("queued", "running", "succeeded", "failed", "cancelled"):
                metrics.jobs.labels(st).set(max(0, int(stats.get(st, 0) or 0)))
            workers = queue.decode_hash(await r.hgetall(keys.workers))
            now = time.time()
            alive = 0
            metrics.heartbeat.clear()
            for name, raw in workers.items():
                try:
                    age = now - float(json.loads(raw)["heartbeat"])
                except Exception:  # noqa: BLE001
                    continue
                if age > 86400:  # a worker killed a day ago: forget it (a clean stop removes itself)
                    await r.hdel(keys.workers, name)
                    continue
                metrics.heartbeat.labels(name).set(age)
                alive += age < 3 * settings.claim_timeout
            metrics.workers_alive.set(alive)
        except RedisError:
            pass
        pool = state.get("pool")
        metrics.pool_busy.set(pool.busy if pool else 0)
        return Response(generate_latest(metrics.registry), media_type=CONTENT_TYPE_LATEST)

    @app.get("/v1/models", response_model=wire.ModelsResponse, tags=["models"], responses=busy)
    async def list_models():
        """The built-in node models with their state variables, parameters and defaults."""
        if "models" not in state:
            state["models"] = await state["pool"].run("models", None, settings.analysis_timeout)
        return state["models"]

    def json_body(model) -> dict:
        """The request body is documented with its wire model but parsed in the engine pool, not on the
        event loop (a 500k-edge network takes ~0.5 s to validate)."""
        return {"requestBody": {"required": True, "content": {"application/json": {
            "schema": {"$ref": f"#/components/schemas/{model.__name__}"}}}}}

    async def raw_json(request: Request) -> bytes:
        ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
        if ctype != "application/json" and not ctype.endswith("+json"):
            raise Unprocessable([errors.item(["body"], "expected a JSON body (content-type: application/json)",
                                             "model_attributes_type")])
        return await request.body()

    @app.post("/v1/analyses", response_model=wire.Analysis, tags=["analysis"],
              responses={**responses_common, **busy}, openapi_extra=json_body(wire.AnalysisRequest))
    async def create_analysis(request: Request):
        """Symmetry, clusters, control network (eq. 2), transverse blocks, and the thresholds of eqs. (12),
        (13) and (29) for the given pattern. Body: ``AnalysisRequest``."""
        body = await raw_json(request)
        out = await state["pool"].run("analysis", body, settings.analysis_timeout)
        return Response(out, media_type="application/json")  # validated against wire.Analysis in the pool

    @app.post("/v1/msf", response_model=wire.MSFResult, tags=["analysis"], responses={**responses_common, **busy},
              openapi_extra=json_body(wire.MSFRequest))
    async def create_msf(request: Request):
        """The master stability function Λ(σ) of eq. (10), its stable intervals and σ_c. Body: ``MSFRequest``."""
        body = await raw_json(request)
        out = await state["pool"].run("msf", body, settings.msf_timeout)
        return Response(out, media_type="application/json")

    @app.post("/v1/simulations", status_code=202, response_model=wire.SimulationCreated, tags=["simulations"],
              responses={**responses_common, **busy}, openapi_extra=json_body(wire.SimulationRequest))
    async def create_simulation(request: Request):
        """Queue a verification simulation of the enlarged network (eqs. 3-4); a sweep is split into tasks
        that several workers share. Follow it at ``links.events``. Body: ``SimulationRequest``."""
        body = await raw_json(request)
        plan = await state["pool"].run("plan", body, settings.analysis_timeout)
        job_id = uuid.uuid4().hex
        r = redis()
        now = repr(time.time())
        n_values = int(plan["num_values"])
        chunks = queue.sweep_chunks(n_values, settings.sweep_chunk) if n_values else [(0, 0)]
        fields = {
            "status": "queued", "kind": "sweep" if n_values else "simulation",
            "request": plan["request"], "created_at": now, "updated_at": now,
            "num_tasks": len(chunks), "total_units": max(1, n_values) if n_values else 20, "done_units": 0,
            "progress": "0",
        }
        async with r.pipeline(transaction=True) as p:
            p.hset(keys.job(job_id), mapping=fields)
            p.expire(keys.job(job_id), settings.job_ttl)
            p.hincrby(keys.stats, "queued", 1)
            for k, (lo, hi) in enumerate(chunks):
                p.xadd(keys.tasks, {"job": job_id, "task": k, "lo": lo, "hi": hi})
            await p.execute()
        return JSONResponse(status_code=202, content={"id": job_id, "status": "queued", "links": _links(job_id)})

    def _links(job_id: str) -> dict:
        return {"self": f"/v1/simulations/{job_id}", "events": f"/v1/simulations/{job_id}/events"}

    async def _status(job_id: str) -> dict | None:
        raw = await redis().hgetall(keys.job(job_id))
        if not raw:
            return None
        h = queue.decode_hash(raw)
        out = {
            "id": job_id, "status": h.get("status", "queued"),
            "progress": min(1.0, max(0.0, float(h.get("progress") or 0))),
            "result": json.loads(h["result"]) if h.get("result") else None,
            "error": json.loads(h["error"]) if h.get("error") else None,
            "created_at": float(h["created_at"]) if h.get("created_at") else None,
            "updated_at": float(h["updated_at"]) if h.get("updated_at") else None,
            "links": _links(job_id),
        }
        return out

    @app.get("/v1/simulations/{job_id}", response_model=wire.SimulationStatus, tags=["simulations"],
             responses=not_found)
    async def get_simulation(job_id: str):
        """The job's status, progress, and (when done) result or error."""
        if not JOB_ID.match(job_id):
            return _404(job_id)
        out = await _status(job_id)
        return out if out is not None else _404(job_id)

    @app.delete("/v1/simulations/{job_id}", response_model=wire.SimulationStatus, tags=["simulations"],
                responses=not_found)
    async def cancel_simulation(job_id: str):
        """Cancel the job (idempotent). The stream ends with ``end {status: cancelled}`` at once and the
        running tasks stop within a second; a job that already ended keeps its status."""
        if not JOB_ID.match(job_id):
            return _404(job_id)
        res = await state["finish"](keys=[keys.job(job_id), keys.events(job_id), keys.stats],
                                    args=["cancelled", repr(time.time()), settings.job_ttl, "", "", "1"])
        if int(res) == -2:
            return _404(job_id)
        return await _status(job_id) or _404(job_id)

    @app.get("/v1/simulations/{job_id}/events", tags=["simulations"],
             responses={200: {"content": {"text/event-stream": {}},
                              "description": "server-sent events: sample, point, progress, result, error, end"},
                        **not_found,
                        422: {"model": wire.ValidationErrorResponse, "description": "malformed Last-Event-ID"}})
    async def simulation_events(job_id: str, request: Request,
                                last_event_id: Annotated[str | None, Header(alias="Last-Event-ID")] = None):
        """The job's events as ``text/event-stream``; ids are Redis stream ids. Reconnect with
        ``Last-Event-ID`` to get exactly the events after it. The stream closes after ``end``."""
        if not JOB_ID.match(job_id):
            return _404(job_id)
        if last_event_id is not None and last_event_id != "" and not EVENT_ID.match(last_event_id.strip()):
            return _422([_err(["header", "Last-Event-ID"], "must be an event id of this stream, like '1700000000000-0'")])
        r = redis()
        if not await r.exists(keys.job(job_id)):
            return _404(job_id)
        start = (last_event_id or "").strip() or "0-0"

        async def stream():
            last = start
            while True:
                if await request.is_disconnected():
                    return
                got = await r.xread({keys.events(job_id): last}, count=500, block=settings.sse_block_ms)
                if not got:
                    ended, = await r.hmget(keys.job(job_id), ["ended"])
                    if ended is None and not await r.exists(keys.job(job_id)):
                        return  # expired
                    if ended == b"1":
                        # 'end' and ended=1 are written in one step: read once more, in case it landed
                        # between the blocking read and the check; if nothing is left, the client has it all.
                        got = await r.xread({keys.events(job_id): last}, count=500)
                        if not got:
                            return
                    else:
                        continue
                for _key, entries in got:
                    for entry_id, fields in entries:
                        last = queue.decode(entry_id)
                        f = queue.decode_hash(fields)
                        yield {"id": last, "event": f.get("event", "message"), "data": f.get("data", "{}")}
                        if f.get("event") == "end":
                            return

        return EventSourceResponse(stream(), ping=int(settings.sse_ping), send_timeout=30)

    def openapi() -> dict:
        if app.openapi_schema is None:
            from fastapi.openapi.utils import get_openapi

            doc = get_openapi(title=app.title, version=app.version, summary=app.summary,
                              description=app.description, routes=app.routes)
            components = doc.setdefault("components", {}).setdefault("schemas", {})
            for model in (wire.AnalysisRequest, wire.MSFRequest, wire.SimulationRequest):
                js = model.model_json_schema(ref_template="#/components/schemas/{model}")
                for name, sub in js.pop("$defs", {}).items():
                    components.setdefault(name, sub)
                components[model.__name__] = js
            doc["components"]["schemas"] = dict(sorted(components.items()))
            app.openapi_schema = doc
        return app.openapi_schema

    app.openapi = openapi
    app.add_middleware(BodyLimit, max_bytes=settings.max_body_bytes)
    return app


def app_factory() -> FastAPI:
    """For ``uvicorn --factory service.app:app_factory``."""
    return create_app()
