"""``POST /v1/control-designs``: the fewest clusters to pin, with their eta, that make a pattern stable
(engine.minimal_pinning), and a ready verification sweep to submit to ``POST /v1/simulations``."""
from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import Response
from syncpin import wire

from service.api.deps import REQUIRE_KEY, JsonBody, PoolDep, SettingsDep, json_body
from service.api.documented import UNAUTHORIZED, BUSY, INVALID, TIMED_OUT
from service.responses import strict

router = APIRouter(tags=["analysis"], dependencies=[REQUIRE_KEY], responses=UNAUTHORIZED)


@router.post("/v1/control-designs", response_model=strict(wire.ControlDesign),
             responses={**INVALID, **BUSY, **TIMED_OUT}, openapi_extra=json_body(wire.ControlDesignRequest))
async def create_control_design(body: JsonBody, pool: PoolDep, settings: SettingsDep):
    """The fewest clusters to pin, each with its η ≤ ``eta_max``, that make the pattern stable at ε by the
    partial-control prediction (eqs. 12, 29 on the finest blocks of B − ηP): exact per group of intertwined
    clusters (blocks of different groups, hence of different factors, decouple), ``exact: false`` with the
    reason where a group is searched greedily. ``verification`` is a ``POST /v1/simulations`` body: an η
    sweep of exactly those pins. Runs in the engine pool under ``settings.design_timeout`` (504 beyond it);
    the search is priced by ``MAX_DESIGN_WORK``. Body: ``ControlDesignRequest``."""
    out = await pool.run("control_design", body, settings.design_timeout, setting="DESIGN_TIMEOUT")
    return Response(out, media_type="application/json")  # validated by the strict ControlDesign in the pool
