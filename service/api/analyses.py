"""``POST /v1/analyses``: symmetry, clusters, control network and thresholds (paper Secs. II-III)."""
from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import Response
from syncpin import wire

from service.api.deps import REQUIRE_KEY, JsonBody, PoolDep, SettingsDep, json_body
from service.api.documented import UNAUTHORIZED, BUSY, INVALID, TIMED_OUT
from service.responses import strict

router = APIRouter(tags=["analysis"], dependencies=[REQUIRE_KEY], responses=UNAUTHORIZED)


@router.post("/v1/analyses", response_model=strict(wire.Analysis), responses={**INVALID, **BUSY, **TIMED_OUT},
             openapi_extra=json_body(wire.AnalysisRequest))
async def create_analysis(body: JsonBody, pool: PoolDep, settings: SettingsDep):
    """Symmetry, clusters, control network (eq. 2), transverse blocks, and the thresholds of eqs. (12),
    (13) and (29) for the given pattern. Body: ``AnalysisRequest``."""
    out = await pool.run("analysis", body, settings.analysis_timeout, setting="ANALYSIS_TIMEOUT")
    return Response(out, media_type="application/json")  # validated by the strict Analysis in the pool
