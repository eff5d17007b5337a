"""Operations: liveness, readiness, Prometheus metrics."""
from __future__ import annotations

import asyncio

from fastapi import APIRouter
from fastapi.responses import JSONResponse, PlainTextResponse, Response
from prometheus_client import CONTENT_TYPE_LATEST, generate_latest
from redis.exceptions import RedisError
from syncpin import wire

from service.api.deps import REQUIRE_KEY, MetricsDep, RuntimeDep, SettingsDep
from service.api.documented import UNAUTHORIZED
from service.responses import strict

router = APIRouter(tags=["ops"])
Health = strict(wire.Health)


@router.get("/healthz", response_model=Health)
async def get_health():
    """Liveness: the process answers."""
    return {"status": "ok", "checks": {}}


@router.get("/readyz", response_model=Health, responses={503: {"model": Health, "description": "not ready"}})
async def get_readiness(rt: RuntimeDep):
    """Readiness: Redis answers and the engine pool is up."""
    checks = {}
    ok = True
    try:
        await asyncio.wait_for(rt.store.ping(), 2)
        checks["redis"] = "ok"
    except Exception as exc:  # noqa: BLE001
        checks["redis"] = f"unavailable: {type(exc).__name__}"
        ok = False
    checks["pool"] = "ok" if rt.pool is not None and rt.pool.alive() else "down"
    ok = ok and checks["pool"] == "ok"
    body = Health.model_validate({"status": "ok" if ok else "unavailable", "checks": checks}).model_dump()
    return JSONResponse(status_code=200 if ok else 503, content=body)


@router.get("/metrics", response_class=PlainTextResponse, dependencies=[REQUIRE_KEY],
            responses={200: {"content": {"text/plain": {}}, "description": "Prometheus exposition"},
                       401: {**UNAUTHORIZED[401], "model": None, "content": {"application/json": {
                           "schema": {"$ref": "#/components/schemas/ErrorResponse"}}}}})
async def get_metrics(rt: RuntimeDep, m: MetricsDep, settings: SettingsDep):
    """Prometheus metrics: request latency, queue depth, jobs by state, worker heartbeats, pool load.

    Needs a key when API_KEYS is set, since it names workers and their hosts (a Prometheus scrape config
    sends one with ``authorization: {credentials: <key>}``)."""
    try:
        m.observe_store(await rt.store.snapshot(), settings.claim_timeout)
    except RedisError:
        pass
    m.pool_busy.set(rt.pool.busy if rt.pool else 0)
    m.pool_wait.set(rt.pool.expected_wait() if rt.pool else 0)
    return Response(generate_latest(m.registry), media_type=CONTENT_TYPE_LATEST)
