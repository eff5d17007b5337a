"""``POST /v1/patterns``: the symmetry-induced patterns of every factor of Aut, ranked by cost."""
from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import Response
from syncpin import wire

from service.api.deps import REQUIRE_KEY, JsonBody, PoolDep, SettingsDep, json_body
from service.api.documented import UNAUTHORIZED, BUSY, INVALID, TIMED_OUT
from service.responses import strict

router = APIRouter(tags=["analysis"], dependencies=[REQUIRE_KEY], responses=UNAUTHORIZED)


@router.post("/v1/patterns", response_model=strict(wire.PatternsResponse), responses={**INVALID, **BUSY, **TIMED_OUT},
             openapi_extra=json_body(wire.PatternsRequest))
async def list_patterns(body: JsonBody, pool: PoolDep, settings: SettingsDep):
    """For each factor of the geometric decomposition of Aut, its distinct symmetry-induced patterns (the
    orbit partitions of its subgroups) with eta_induce (eq. 12), eta_control (eq. 13), the epsilon window and
    per-cluster eta (eq. 29), ranked by eta_induce then controllers; ``limit`` per factor, ``cursor`` for
    the next page. Body: ``PatternsRequest``."""
    out = await pool.run("patterns", body, settings.analysis_timeout, setting="ANALYSIS_TIMEOUT")
    return Response(out, media_type="application/json")  # validated by the strict model in the pool
