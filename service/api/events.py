"""``GET /v1/simulations/{id}/events``: a job's events as server-sent events, through the process' one
event hub (``service.streams``), so that open streams hold no Redis pool connection."""
from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Header
from sse_starlette.sse import EventSourceResponse
from syncpin import wire

from service import errors
from service.api.deps import REQUIRE_KEY, HubDep, JobNotFound, OwnedJob, SettingsDep, StoreDep
from service.api.documented import NOT_FOUND, UNAUTHORIZED
from service.pool import Unprocessable
from service.responses import strict
from service.streams import parse_event_id

router = APIRouter(tags=["simulations"], dependencies=[REQUIRE_KEY], responses=UNAUTHORIZED)


@router.get("/v1/simulations/{job_id}/events",
            responses={200: {"content": {"text/event-stream": {}},
                             "description": "server-sent events: sample, point, progress, result, error, end; or, "
                                            "for a client too slow to keep up, a last `cut`"},
                       **NOT_FOUND,
                       422: {"model": strict(wire.ValidationErrorResponse),
                             "description": "Last-Event-ID is not a stream id (two parts, each at most 2**64 - 1)"}})
async def stream_simulation_events(job_id: OwnedJob, store: StoreDep, hub: HubDep, settings: SettingsDep,
                            last_event_id: Annotated[str | None, Header(alias="Last-Event-ID")] = None):
    """The job's events as ``text/event-stream``; ids are Redis stream ids. Reconnect with
    ``Last-Event-ID`` to get exactly the events after it. The stream closes after ``end``. A client that
    reads so slowly that it falls more than ``SSE_BUFFER`` events behind the job gets a ``cut`` event
    instead (no id; its data says why and the ``last_event_id`` to resume from) and the stream closes: the
    job goes on, and reconnecting with ``Last-Event-ID`` resumes it. A Last-Event-ID that is not a Redis
    stream id ``<ms>-<seq>`` with both parts at most 2**64 - 1 is a 422."""
    start = (last_event_id or "").strip() or "0-0"
    try:
        parse_event_id(start)
    except ValueError as exc:
        raise Unprocessable([errors.item(["header", "Last-Event-ID"], str(exc))]) from None
    async with hub.pool_reads:  # a burst of new streams must not take the request pool
        found = await store.exists(job_id)
    if not found:
        raise JobNotFound(job_id)

    async def stream():
        async for batch in hub.follow(job_id, start):
            # One chunk per batch: with 1000 streams, a send per event is what the event loop cannot afford.
            yield b"".join(e.sse for e in batch)

    return EventSourceResponse(stream(), ping=int(settings.sse_ping), send_timeout=30)
