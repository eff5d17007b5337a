"""The stateless HTTP API (DESIGN.md §2). Every job, state and event lives in Redis behind the job store
(``service.store``), so any replica serves any job and any stream; CPU work runs in a bounded process pool
(``service.pool``). The routes are in ``service.api``, one router per resource."""
from __future__ import annotations

import logging
from contextlib import asynccontextmanager

import redis.asyncio as aioredis
from fastapi import FastAPI
from redis.exceptions import RedisError
from syncpin import wire

from service.api import ROUTERS, handlers
from service.api.deps import Runtime
from service.http import RequestGuard, ResponseTimer
from service.pool import EnginePool
from service.settings import Settings, get_settings
from service.store import JobStore
from service.streams import EventHub

log = logging.getLogger("syncpin.service")


# ----------------------------------------------------------------------------------------------- the app

def create_app(settings: Settings | None = None) -> FastAPI:
    rt = Runtime(settings or get_settings())
    app = FastAPI(
        title="syncpin",
        version="1.0.0",
        summary="Control of synchronous patterns in networks of coupled oscillators (Lin et al.)",
        description="Analysis of cluster-synchronization patterns (symmetry, control network, thresholds of "
                    "eqs. 12, 13, 29), master stability functions, and queued verification simulations "
                    "streamed as server-sent events.",
        lifespan=_lifespan,
    )
    app.state.runtime = rt
    handlers.install(app)
    for router in ROUTERS:
        app.include_router(router)

    def _observe(method: str, route: str, status: int, seconds: float) -> None:
        rt.metrics.latency.labels(method, route, str(status)).observe(seconds)

    # Pure ASGI (not @app.middleware("http")): a BaseHTTPMiddleware passes every chunk of every event
    # stream through an anyio memory stream, about a fifth of the API's CPU with 1000 streams open.
    app.add_middleware(ResponseTimer, observe=_observe)

    app.openapi = lambda: _openapi(app)
    # Outermost of our middleware, so that it also sees what a cut body makes the inner ones raise.
    app.add_middleware(RequestGuard, max_bytes=rt.settings.max_body_bytes)
    return app


@asynccontextmanager
async def _lifespan(app: FastAPI):
    from service.embedded import resolve_redis_url

    rt: Runtime = app.state.runtime
    s = rt.settings
    url, embedded = resolve_redis_url(s.redis_url, s.data_dir, s.redis_stop_timeout)
    r = aioredis.Redis.from_url(url, decode_responses=False, health_check_interval=30)
    rt.store = JobStore(r, prefix=s.key_prefix, job_ttl=s.job_ttl)
    rt.hub = EventHub(url, block_ms=s.sse_block_ms, buffer=s.sse_buffer, pool_reads=s.sse_pool_reads,
                      coalesce=s.sse_coalesce)
    await rt.hub.start()
    rt.pool = EnginePool(s.pool_workers, s.pool_queue, s.model_dump_json())
    await rt.pool.start()
    try:
        await rt.store.ensure_group()
    except RedisError as exc:
        log.warning("could not create the consumer group: %s", exc)
    try:
        yield
    finally:
        await rt.hub.stop()
        await rt.pool.stop()
        await r.aclose()
        if embedded is not None:
            embedded.close()


def _openapi(app: FastAPI) -> dict:
    """FastAPI's document, plus the request models that the routes parse themselves (``JsonBody``)."""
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


def app_factory() -> FastAPI:
    """For ``uvicorn --factory service.app:app_factory``."""
    return create_app()
