"""Operations: liveness, readiness, Prometheus metrics."""
from __future__ import annotations

import asyncio

from fastapi import APIRouter
from fastapi.responses import JSONResponse, PlainTextResponse, Response
from prometheus_client import CONTENT_TYPE_LATEST, generate_latest
from redis.exceptions import RedisError
from syncpin import wire

from service.api.deps import MetricsDep, MetricsViewer, RuntimeDep, SettingsDep
from service.api.documented import UNAUTHORIZED
from service.metrics import key_exposition
from service.responses import strict
from service.store import storage_fault

router = APIRouter(tags=["ops"])
Health = strict(wire.Health)


async def _checks(rt) -> dict[str, str]:
    """What the service depends on, each 'ok' or what is wrong: Redis (it answers and can write; a
    supervised embedded server lives) and the engine pool."""
    checks = {}
    if rt.embedded is not None:
        checks["redis_server"] = rt.embedded.health()
    if checks.get("redis_server", "ok") != "ok":  # known down: say so now, not after the client's reconnecting
        checks["redis"] = "unavailable: the embedded redis-server is down"
    else:
        try:
            await asyncio.wait_for(rt.store.ping(), 2)
            checks["redis"] = "ok"
        except Exception as exc:  # noqa: BLE001
            # PING is refused while Redis cannot write (MISCONF): the named fault, not a bare ResponseError
            checks["redis"] = f"unavailable: {storage_fault(exc) or type(exc).__name__}"
    checks["pool"] = "ok" if rt.pool is not None and rt.pool.alive() else "down"
    return checks


@router.head("/healthz", response_model=Health, operation_id="headHealth")
@router.get("/healthz", response_model=Health)
async def get_health(rt: RuntimeDep):
    """Liveness: the process answers (HEAD too, for load balancers that probe with it). Always 200: a
    restart of this process would not help while Redis is down (it heals itself when embedded); the body says
    ``degraded`` and, in ``checks``, what is."""
    checks = await _checks(rt)
    ok = all(v == "ok" for v in checks.values())
    return {"status": "ok" if ok else "degraded", "checks": checks}


@router.get("/readyz", response_model=Health, responses={503: {"model": Health, "description": "not ready"}})
async def get_readiness(rt: RuntimeDep):
    """Readiness: Redis answers and can write, the embedded redis-server (when this process runs one)
    lives, and the engine pool is up; 503 naming what is not."""
    checks = await _checks(rt)
    ok = all(v == "ok" for v in checks.values())
    body = Health.model_validate({"status": "ok" if ok else "unavailable", "checks": checks}).model_dump()
    return JSONResponse(status_code=200 if ok else 503, content=body)


@router.get("/metrics", response_class=PlainTextResponse,
            responses={200: {"content": {"text/plain": {}}, "description": "Prometheus exposition"},
                       401: {**UNAUTHORIZED[401], "model": None, "content": {"application/json": {
                           "schema": {"$ref": "#/components/schemas/ErrorResponse"}}}}})
async def get_metrics(rt: RuntimeDep, m: MetricsDep, settings: SettingsDep, viewer: MetricsViewer):
    """Prometheus metrics. To the operator (``METRICS_KEY``, else the first key of ``API_KEYS``; anyone
    when neither is set): request latency, queue depth, jobs by state, worker heartbeats, pool load. To any
    other key: its own jobs by state (``syncpin_key_jobs``), nothing service-wide. Reading them changes
    nothing (stale workers are dropped by a background task of the app)."""
    if viewer is not None:
        try:
            counts = await rt.store.owner_counts(viewer)
        except RedisError:
            counts = {}
        return Response(key_exposition(counts), media_type=CONTENT_TYPE_LATEST)
    try:
        m.observe_store(await rt.store.snapshot(), settings.claim_timeout)
    except RedisError:
        pass
    m.pool_busy.set(rt.pool.busy if rt.pool else 0)
    m.pool_wait.set(rt.pool.expected_wait() if rt.pool else 0)
    m.redis_restarts.set(rt.embedded.restarts if rt.embedded else 0)
    return Response(generate_latest(m.registry), media_type=CONTENT_TYPE_LATEST)
