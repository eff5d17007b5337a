"""``POST /v1/msf``: the master stability function (eq. 10)."""
from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import Response
from syncpin import wire

from service.api.deps import JsonBody, PoolDep, SettingsDep, json_body
from service.api.documented import BUSY, INVALID
from service.responses import strict

router = APIRouter(tags=["analysis"])


@router.post("/v1/msf", response_model=strict(wire.MSFResult), responses={**INVALID, **BUSY},
             openapi_extra=json_body(wire.MSFRequest))
async def create_msf(body: JsonBody, pool: PoolDep, settings: SettingsDep):
    """The master stability function Λ(σ) of eq. (10), its stable intervals and σ_c. Body: ``MSFRequest``."""
    out = await pool.run("msf", body, settings.msf_timeout)
    return Response(out, media_type="application/json")  # validated by the strict MSFResult in the pool
