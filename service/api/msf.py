"""``POST /v1/msf``: the master stability function (eq. 10)."""
from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import Response
from syncpin import wire

from service.api.deps import REQUIRE_KEY, JsonBody, PoolDep, SettingsDep, json_body
from service.api.documented import UNAUTHORIZED, BUSY, INVALID, TIMED_OUT
from service.responses import strict

router = APIRouter(tags=["analysis"], dependencies=[REQUIRE_KEY], responses=UNAUTHORIZED)


@router.post("/v1/msf", response_model=strict(wire.MSFResult), responses={**INVALID, **BUSY, **TIMED_OUT},
             openapi_extra=json_body(wire.MSFRequest))
async def create_msf(body: JsonBody, pool: PoolDep, settings: SettingsDep):
    """The master stability function Λ(σ) of eq. (10), its stable intervals and σ_c. Body: ``MSFRequest``."""
    out = await pool.run("msf", body, settings.msf_timeout, setting="MSF_TIMEOUT")
    return Response(out, media_type="application/json")  # validated by the strict MSFResult in the pool
