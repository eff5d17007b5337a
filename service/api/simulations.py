"""Simulation jobs: create (queue), read, cancel. Their event streams are in :mod:`service.api.events`."""
from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import JSONResponse
from syncpin import wire

from service.api.deps import JobId, JobNotFound, JsonBody, PoolDep, SettingsDep, StoreDep, json_body
from service.api.documented import BUSY, INVALID, NOT_FOUND
from service.responses import strict, validated
from service.store import links, sweep_chunks

router = APIRouter(tags=["simulations"])
Status = strict(wire.SimulationStatus)

#: Progress units of a single run (its progress events are 5 % steps).
SINGLE_RUN_UNITS = 20


@router.post("/v1/simulations", status_code=202, response_model=strict(wire.SimulationCreated),
             responses={**INVALID, **BUSY}, openapi_extra=json_body(wire.SimulationRequest))
async def create_simulation(body: JsonBody, pool: PoolDep, store: StoreDep, settings: SettingsDep):
    """Queue a verification simulation of the enlarged network (eqs. 3-4); a sweep is split into tasks
    that several workers share. Follow it at ``links.events``. Body: ``SimulationRequest``."""
    plan = await pool.run("plan", body, settings.analysis_timeout)
    n_values = int(plan["num_values"])
    job_id = await store.enqueue(
        request=plan["request"], kind="sweep" if n_values else "simulation",
        chunks=sweep_chunks(n_values, settings.sweep_chunk) if n_values else [(0, 0)],
        total_units=n_values if n_values else SINGLE_RUN_UNITS)
    return JSONResponse(status_code=202, content=validated(wire.SimulationCreated, {
        "id": job_id, "status": "queued", "links": links(job_id)}))


@router.get("/v1/simulations/{job_id}", response_model=Status, responses=NOT_FOUND)
async def get_simulation(job_id: JobId, store: StoreDep):
    """The job's status, progress, and (when done) result or error."""
    out = await store.status(job_id)
    if out is None:
        raise JobNotFound(job_id)
    return out


@router.delete("/v1/simulations/{job_id}", response_model=Status, responses=NOT_FOUND)
async def cancel_simulation(job_id: JobId, store: StoreDep):
    """Cancel the job (idempotent). The stream ends with ``end {status: cancelled}`` at once and the
    running tasks stop within a second; a job that already ended keeps its status."""
    if not await store.cancel(job_id):
        raise JobNotFound(job_id)
    out = await store.status(job_id)
    if out is None:
        raise JobNotFound(job_id)
    return out
