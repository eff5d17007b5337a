"""The catalogue of built-in node models."""
from __future__ import annotations

from fastapi import APIRouter
from syncpin import wire

from service.api.deps import REQUIRE_KEY, PoolDep, RuntimeDep, SettingsDep
from service.api.documented import UNAUTHORIZED, BUSY
from service.responses import strict

router = APIRouter(tags=["models"], dependencies=[REQUIRE_KEY], responses=UNAUTHORIZED)


@router.get("/v1/models", response_model=strict(wire.ModelsResponse), responses=BUSY)
async def list_models(rt: RuntimeDep, pool: PoolDep, settings: SettingsDep):
    """The built-in node models with their state variables, parameters and defaults, periodic components
    (angles, whose distances wrap) and default coupling (used when a request omits `coupling`)."""
    if "models" not in rt.cache:  # the engine's catalogue does not change while the service runs
        rt.cache["models"] = await pool.run("models", None, settings.analysis_timeout, setting="ANALYSIS_TIMEOUT")
    return rt.cache["models"]
