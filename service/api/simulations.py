"""Simulation jobs: create (queue), read, cancel. Their event streams are in :mod:`service.api.events`."""
from __future__ import annotations

import math
from typing import Annotated

from fastapi import APIRouter, Query
from fastapi.responses import JSONResponse
from syncpin import wire

from service import errors
from service.api.deps import REQUIRE_KEY, Caller, JobNotFound, JsonBody, OwnedJob, PoolDep, SettingsDep, StoreDep, json_body
from service.api.documented import UNAUTHORIZED, BUSY, INVALID, TIMED_OUT, NOT_FOUND, STORAGE
from service.pool import Unprocessable
from service.responses import strict, validated
from service.store import links
from service.sweeps import sweep_tasks

router = APIRouter(tags=["simulations"], dependencies=[REQUIRE_KEY], responses=UNAUTHORIZED)
Status = strict(wire.SimulationStatus)

#: Progress units of a single run (its progress events are 5 % steps).
SINGLE_RUN_UNITS = 20


@router.post("/v1/simulations", status_code=202, response_model=strict(wire.SimulationCreated),
             responses={**INVALID, **BUSY, **TIMED_OUT, **STORAGE}, openapi_extra=json_body(wire.SimulationRequest))
async def create_simulation(body: JsonBody, pool: PoolDep, store: StoreDep, settings: SettingsDep, caller: Caller):
    """Queue a verification simulation of the enlarged network (eqs. 3-4); a sweep is split into tasks
    that several workers share. Follow it at ``links.events``. Body: ``SimulationRequest``."""
    plan = await pool.run("plan", body, settings.analysis_timeout, setting="ANALYSIS_TIMEOUT")
    n_values = int(plan["num_values"])
    n_seeds = int(plan.get("num_seeds") or 1)
    workers = await store.live_workers(max_age=3 * settings.heartbeat_interval) if n_values else 0
    chunks = sweep_tasks(n_values, n_seeds, settings.sweep_chunk, workers)
    job_id = await store.enqueue(
        request=plan["request"], kind="sweep" if n_values else "simulation",
        chunks=chunks, total_units=n_values * n_seeds if n_values else SINGLE_RUN_UNITS, owner=caller,
        clusters=plan.get("clusters"))
    return JSONResponse(status_code=202, content=validated(wire.SimulationCreated, {
        "id": job_id, "status": "queued", "links": links(job_id)}))


@router.get("/v1/simulations/{job_id}", response_model=Status, responses=NOT_FOUND)
async def get_simulation(job_id: OwnedJob, store: StoreDep):
    """The job's status, progress, and (when done) result or error."""
    out = await store.status(job_id)
    if out is None:
        raise JobNotFound(job_id)
    return out


@router.delete("/v1/simulations/{job_id}", response_model=Status, responses={**NOT_FOUND, **STORAGE})
async def cancel_simulation(job_id: OwnedJob, store: StoreDep):
    """Cancel the job (idempotent). The stream ends with ``end {status: cancelled}`` at once and the
    running tasks stop within a second; a job that already ended keeps its status."""
    if not await store.cancel(job_id):
        raise JobNotFound(job_id)
    out = await store.status(job_id)
    if out is None:
        raise JobNotFound(job_id)
    return out


@router.get("/v1/simulations", response_model=strict(wire.SimulationList), responses={422: INVALID[422]})
async def list_simulations(store: StoreDep, caller: Caller,
                           status: Annotated[wire.JobStatus | None, Query(description="only jobs in this state")] = None,
                           limit: Annotated[int, Query(ge=1, le=100, description="jobs per page")] = 20,
                           cursor: Annotated[str | None, Query(max_length=32, description="next_cursor of the "
                                                               "previous page")] = None):
    """Jobs newest first, ``limit`` per page, optionally only those in one ``status``; with API keys, only
    the caller's. Jobs are listed until they expire (JOB_TTL)."""
    before = None
    if cursor is not None:
        try:
            before = float(cursor)
        except ValueError:
            before = math.nan
        if not math.isfinite(before):
            raise Unprocessable([errors.item(["query", "cursor"], "must be the next_cursor of a previous page")])
    items, nxt = await store.list(owner=caller, status=status, limit=limit, before=before)
    return {"items": items, "next_cursor": None if nxt is None else repr(nxt)}
