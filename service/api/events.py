"""``GET /v1/simulations/{id}/events``: a job's events as server-sent events."""
from __future__ import annotations

import re
from typing import Annotated

from fastapi import APIRouter, Header, Request
from sse_starlette.sse import EventSourceResponse
from syncpin import wire

from service import errors
from service.api.deps import REQUIRE_KEY, JobNotFound, OwnedJob, SettingsDep, StoreDep
from service.api.documented import NOT_FOUND, UNAUTHORIZED
from service.pool import Unprocessable
from service.responses import strict

router = APIRouter(tags=["simulations"], dependencies=[REQUIRE_KEY], responses=UNAUTHORIZED)
EVENT_ID = re.compile(r"^\d{1,20}-\d{1,20}$")


@router.get("/v1/simulations/{job_id}/events",
            responses={200: {"content": {"text/event-stream": {}},
                             "description": "server-sent events: sample, point, progress, result, error, end"},
                       **NOT_FOUND,
                       422: {"model": strict(wire.ValidationErrorResponse), "description": "malformed Last-Event-ID"}})
async def stream_simulation_events(job_id: OwnedJob, request: Request, store: StoreDep, settings: SettingsDep,
                            last_event_id: Annotated[str | None, Header(alias="Last-Event-ID")] = None):
    """The job's events as ``text/event-stream``; ids are Redis stream ids. Reconnect with
    ``Last-Event-ID`` to get exactly the events after it. The stream closes after ``end``."""
    if last_event_id is not None and last_event_id != "" and not EVENT_ID.match(last_event_id.strip()):
        raise Unprocessable([errors.item(["header", "Last-Event-ID"],
                                         "must be an event id of this stream, like '1700000000000-0'")])
    if not await store.exists(job_id):
        raise JobNotFound(job_id)
    start = (last_event_id or "").strip() or "0-0"

    async def stream():
        last = start
        while True:
            if await request.is_disconnected():
                return
            got = await store.events_after(job_id, last, block_ms=settings.sse_block_ms)
            if not got:
                ended = await store.ended(job_id)
                if ended is None:
                    return  # expired
                if not ended:
                    continue
                # 'end' and ended=1 are written in one step: read once more, in case it landed between the
                # blocking read and the check; if nothing is left, the client has it all.
                got = await store.events_after(job_id, last)
                if not got:
                    return
            for entry_id, event, data in got:
                last = entry_id
                yield {"id": entry_id, "event": event, "data": data}
                if event == "end":
                    return

    return EventSourceResponse(stream(), ping=int(settings.sse_ping), send_timeout=30)
