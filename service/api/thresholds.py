"""``POST /v1/thresholds``: trajectory-aware thresholds (Lyapunov exponents along the pinned quotient
trajectory, engine.trajectory) beside eqs. (12), (13) and (29)."""
from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import Response
from syncpin import wire

from service.api.deps import REQUIRE_KEY, JsonBody, PoolDep, SettingsDep, json_body
from service.api.documented import UNAUTHORIZED, BUSY, INVALID, TIMED_OUT
from service.responses import strict

router = APIRouter(tags=["analysis"], dependencies=[REQUIRE_KEY], responses=UNAUTHORIZED)


@router.post("/v1/thresholds", response_model=strict(wire.ThresholdsResult), responses={**INVALID, **BUSY, **TIMED_OUT},
             openapi_extra=json_body(wire.ThresholdsRequest))
async def create_thresholds(body: JsonBody, pool: PoolDep, settings: SettingsDep):
    """η_induce, η_control and per-cluster η where the largest Lyapunov exponents along the controllers' and
    the clusters' pinned trajectories cross 0, each with an error bar, and ``paper``: the same from eqs. (12),
    (13), (29). Runs in the engine pool under ``settings.thresholds_timeout`` (504 beyond it). Body:
    ``ThresholdsRequest``."""
    out = await pool.run("thresholds", body, settings.thresholds_timeout, setting="THRESHOLDS_TIMEOUT")
    return Response(out, media_type="application/json")  # validated by the strict ThresholdsResult in the pool
