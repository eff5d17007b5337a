"""The stateless HTTP API (syncpin.wire). Every job, state and event lives in Redis behind the job store
(``service.store``), so any replica serves any job and any stream; CPU work runs in a bounded process pool
(``service.pool``). The routes are in ``service.api``, one router per resource."""
from __future__ import annotations

import asyncio
import ipaddress
import logging
from contextlib import asynccontextmanager

from fastapi import FastAPI
from redis.exceptions import RedisError

from service.api import ROUTERS, handlers, web
from service.api.deps import BODY_MODELS, Runtime
from service.http import RequestGuard, ResponseTimer
from service.pool import EnginePool
from service.settings import Settings, get_settings
from service.embedded import EmbeddedRedis
from service.store import JobStore, connect
from service.streams import EventHub

log = logging.getLogger("syncpin.service")

#: Seconds an API request's Redis command keeps reconnecting before the request is answered 503: a client
#: retries after Retry-After rather than hold a connection open while Redis restarts.
API_RECONNECT = 1.0


# ----------------------------------------------------------------------------------------------- the app

def create_app(settings: Settings | None = None, embedded: EmbeddedRedis | None = None) -> FastAPI:
    """The API. ``embedded``: the supervised embedded Redis that ``settings.redis_url`` points to, when the
    caller (``python -m service``) runs it, for the health checks; without ``redis_url`` the app starts
    (and supervises) one itself."""
    rt = Runtime(settings or get_settings(), embedded=embedded)
    app = FastAPI(
        title="syncpin",
        version="1.0.0",
        summary="Control of synchronous patterns in networks of coupled oscillators (Lin et al.)",
        description="Analysis of cluster-synchronization patterns (symmetry, control network, thresholds of "
                    "eqs. 12, 13, 29), master stability functions, and queued verification simulations "
                    "streamed as server-sent events.",
        lifespan=_lifespan,
        docs_url=None, redoc_url=None,  # served from local files by service.api.web
        generate_unique_id_function=operation_id,
    )
    app.state.runtime = rt
    handlers.install(app)
    for router in ROUTERS:
        app.include_router(router)
    web.install(app)

    def _observe(method: str, route: str, status: int, seconds: float) -> None:
        rt.metrics.latency.labels(method, route, str(status)).observe(seconds)

    # Pure ASGI (not @app.middleware("http")): a BaseHTTPMiddleware passes every chunk of every event
    # stream through an anyio memory stream, about a fifth of the API's CPU with 1000 streams open.
    app.add_middleware(ResponseTimer, observe=_observe)

    app.openapi = lambda: _openapi(app)
    # Outermost of our middleware, so that it also sees what a cut body makes the inner ones raise.
    app.add_middleware(RequestGuard, max_bytes=rt.settings.max_body_bytes)
    return app


def operation_id(route) -> str:
    """The OpenAPI operationId of a route: its function's name in camelCase (``create_analysis`` ->
    ``createAnalysis``), so that generated clients get human method names."""
    head, *rest = route.name.split("_")
    return head + "".join(w.capitalize() for w in rest)


@asynccontextmanager
async def _lifespan(app: FastAPI):
    from service.embedded import resolve_redis_url

    rt: Runtime = app.state.runtime
    s = rt.settings
    warning = open_access_warning(s)
    if warning:
        log.warning(warning)
    url, embedded = resolve_redis_url(s.redis_url, s.data_dir, s.redis_stop_timeout, **s.embedded_tcp())
    if embedded is not None:
        rt.embedded = embedded
        embedded.supervise(s.redis_watch_interval)
    r = connect(url, retry_seconds=API_RECONNECT, timeout=s.redis_timeout, asyncio=True)
    rt.store = JobStore(r, prefix=s.key_prefix, job_ttl=s.job_ttl)
    rt.hub = EventHub(rt.store, url, block_ms=s.sse_block_ms, buffer=s.sse_buffer, pool_reads=s.sse_pool_reads,
                      coalesce=s.sse_coalesce)
    await rt.hub.start()
    rt.pool = EnginePool(s.pool_workers, s.pool_queue, s.model_dump_json(), budget=s.admission_budget,
                         prior=s.admission_prior)
    await rt.pool.start()
    try:
        await rt.store.ensure_group()
    except RedisError as exc:
        log.warning("could not create the consumer group: %s", exc)
    housekeeping = asyncio.create_task(_forget_stale_workers(rt), name="forget-stale-workers")
    try:
        yield
    finally:
        housekeeping.cancel()
        await rt.hub.stop()
        await rt.pool.stop()
        await r.aclose()
        if embedded is not None:
            embedded.close()


async def _forget_stale_workers(rt: Runtime) -> None:
    """Drop, now and then, the heartbeat entries of workers that died without a clean stop (silent for
    WORKER_FORGET_AFTER seconds), so that ``/metrics`` only reads."""
    every = min(60.0, rt.settings.worker_forget_after / 2)
    while True:
        try:
            gone = await rt.store.forget_stale_workers(forget_after=rt.settings.worker_forget_after)
            if gone:
                log.info("forgot %d workers silent for over %.0f s: %s", len(gone), rt.settings.worker_forget_after,
                         ", ".join(gone))
        except RedisError:
            pass  # Redis away: next time
        await asyncio.sleep(every)


def open_access_warning(settings: Settings) -> str | None:
    """The startup warning of an open API (no API_KEYS) that listens beyond this machine, or None."""
    if settings.keys():
        return None
    host = settings.host.strip("[]")
    try:
        loopback = host == "localhost" or ipaddress.ip_address(host).is_loopback
    except ValueError:
        loopback = False  # a host name: it may resolve to anything
    if loopback:
        return None
    return (f"API_KEYS is not set and HOST={settings.host} is not a loopback address: anyone who reaches the "
            "port can read and cancel every job; set API_KEYS to require keys")


def _openapi(app: FastAPI) -> dict:
    """FastAPI's document, plus the request models that the routes parse themselves (``JsonBody``, registered
    by ``json_body``)."""
    if app.openapi_schema is None:
        from fastapi.openapi.utils import get_openapi

        doc = get_openapi(title=app.title, version=app.version, summary=app.summary,
                          description=app.description, routes=app.routes)
        components = doc.setdefault("components", {}).setdefault("schemas", {})
        for model in BODY_MODELS.values():
            js = model.model_json_schema(ref_template="#/components/schemas/{model}")
            for name, sub in js.pop("$defs", {}).items():
                components.setdefault(name, sub)
            components[model.__name__] = js
        doc["components"]["schemas"] = dict(sorted(components.items()))
        # The key is optional (API_KEYS may be unset): an empty requirement says "or none".
        for ops in doc.get("paths", {}).values():
            for op in ops.values():
                if isinstance(op, dict) and op.get("security"):
                    op["security"] = [{}, *op["security"]]
        app.openapi_schema = doc
    return app.openapi_schema


def app_factory() -> FastAPI:
    """For ``uvicorn --factory service.app:app_factory``."""
    return create_app()
