"""Simulation jobs: :class:`Job` (sync) and :class:`AsyncJob`.

A job is a verification run of the enlarged network (paper eqs. 3-4) queued on the service. Its events
arrive over Server-Sent Events: ``sample`` (single run), ``point`` (one sweep value), ``progress``,
``result`` (measured vs predicted thresholds, eqs. 12-13), ``error`` and finally ``end``.

:meth:`Job.events` survives dropped connections: it remembers the id of the last event it yielded and
reconnects with ``Last-Event-ID``, so the service resumes right after it; an id already yielded is never
yielded again, and the iterator stops after ``end``.
"""

from __future__ import annotations

import asyncio
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, AsyncIterator, Iterator, Union

import httpx
import httpx_sse
import pydantic

from . import errors, wire
from ._transport import RETRY_STATUSES, raise_for_status, translate

if TYPE_CHECKING:  # pragma: no cover
    from .client import AsyncClient, Client

EventData = Union[wire.SampleEvent, wire.PointEvent, wire.ProgressEvent, wire.ResultEvent, wire.ErrorEvent,
                  wire.EndEvent]


@dataclass(frozen=True)
class Event:
    """One server-sent event: ``type`` is the SSE event name, ``data`` its typed payload."""

    type: str
    data: EventData
    id: str | None = None

    @property
    def is_end(self) -> bool:
        return self.type == "end"


@dataclass
class StreamStats:
    """What happened on the wire while streaming (for diagnostics and tests)."""

    connections: int = 0
    reconnects: int = 0
    duplicates_dropped: int = 0
    last_event_id: str | None = None
    resumed_from: list[str | None] = field(default_factory=list)


def _stream_key(event_id: str) -> tuple[int, int] | None:
    """``"1700000000000-3"`` -> (1700000000000, 3); None for ids of another form."""
    ms, sep, seq = event_id.partition("-")
    if sep and ms.isdigit() and seq.isdigit():
        return int(ms), int(seq)
    return None


def _to_event(sse: httpx_sse.ServerSentEvent, job_id: str) -> Event | None:
    name = sse.event or "message"
    if name not in wire.EVENT_MODELS:
        return None  # unknown event types are skipped so an older SDK survives a newer service
    try:
        data = wire.parse_event(name, sse.data)
    except (pydantic.ValidationError, ValueError) as exc:
        raise errors.SyncpinError(f"simulation {job_id}: malformed {name!r} event {sse.id}: {exc}") from exc
    return Event(type=name, data=data, id=sse.id or None)


def _status_error(status: wire.SimulationStatus) -> errors.JobError:
    message = status.error.message if status.error else None
    if status.status == "cancelled":
        return errors.JobCancelled(status.id, status.status, message or "cancelled")
    return errors.JobFailed(status.id, status.status, message)


class _JobBase:
    #: consecutive failed (re)connections before events() gives up
    max_reconnects: int = 8
    #: read timeout of the event stream: the service sends keep-alives well within it
    stream_read_timeout: float = 60.0

    def __init__(self, id: str, links: wire.Links | None = None) -> None:
        self.id = id
        self.links = links
        self.stream_stats = StreamStats()
        self._seen: set[str] = set()
        self._last_key: tuple[int, int] | None = None
        self._last_id: str | None = None
        self._ended = False

    @property
    def _path(self) -> str:
        return f"/v1/simulations/{self.id}"

    @property
    def _events_path(self) -> str:
        if self.links is not None and self.links.events.startswith("/"):
            return self.links.events
        return f"{self._path}/events"

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.id}>"

    def _accept(self, event: Event) -> bool:
        """Whether to yield ``event``; records its id so a replay after reconnecting is dropped.

        The service's ids are Redis stream ids (``<ms>-<seq>``), increasing along the stream: an id not
        after the last one yielded is a replay, with O(1) memory however long the stream. Ids of any
        other form are remembered in a set.
        """
        if event.id is None:
            return True
        key = _stream_key(event.id)
        if key is not None and self._last_key is not None and key <= self._last_key:
            duplicate = True
        else:
            duplicate = key is None and event.id in self._seen
        if duplicate:
            self.stream_stats.duplicates_dropped += 1
            return False
        if key is None:
            self._seen.add(event.id)
        else:
            self._last_key = key
        self._last_id = event.id
        self.stream_stats.last_event_id = event.id
        return True

    def _next_attempt(self, failures: int, got_any: bool, connected: bool, lasted: float,
                      exc: Exception | None, retry_after: float | None, url: str) -> tuple[int, float]:
        """After a stream ended without ``end``: the new failure count and the delay before reconnecting.

        A connection that delivered events, or stayed open a while (keep-alives only: a quiet job), is no
        failure; a refused, failed or instantly closed one is, and too many in a row raise.
        """
        if got_any or (connected and lasted >= 1.0):
            failures = 0
        else:
            failures += 1
        if failures > self.max_reconnects:
            if exc is not None and not isinstance(exc, _Retry):
                raise translate(exc, url) from exc
            raise errors.ServiceUnavailable(503, f"events of simulation {self.id}: gave up after {failures} "
                                                 "attempts to (re)connect")
        self.stream_stats.reconnects += 1
        policy = self._client._transport.retry
        delay = 0.0 if failures == 0 else policy.delay(failures - 1, retry_after)
        return failures, delay

    def _headers(self) -> dict[str, str]:
        headers = {"accept": "text/event-stream", "cache-control": "no-cache"}
        if self._last_id is not None:
            headers["last-event-id"] = self._last_id
        return headers


class Job(_JobBase):
    """A simulation on the service (sync). Get one from :meth:`Client.simulate` or :meth:`Client.job`."""

    def __init__(self, client: "Client", id: str, links: wire.Links | None = None) -> None:
        super().__init__(id, links)
        self._client = client

    def status(self) -> wire.SimulationStatus:
        """``GET /v1/simulations/{id}``: status, progress, and the result or error once terminal."""
        return wire.SimulationStatus.model_validate(self._client._transport.request("GET", self._path))

    def cancel(self) -> wire.SimulationStatus:
        """``DELETE /v1/simulations/{id}`` (idempotent): stop the simulation."""
        body = self._client._transport.request("DELETE", self._path)
        if isinstance(body, dict) and "status" in body and "id" in body:
            return wire.SimulationStatus.model_validate(body)
        return self.status()

    def wait(self, timeout: float | None = None, poll_interval: float = 0.05, max_interval: float = 1.0
             ) -> wire.SimulationStatus:
        """Poll until the job is succeeded, failed or cancelled; returns the final status.

        Raises :class:`syncpin.Timeout` after ``timeout`` seconds (the job keeps running).
        """
        deadline = None if timeout is None else time.monotonic() + timeout
        interval = poll_interval
        while True:
            st = self.status()
            if st.status in wire.TERMINAL_STATUSES:
                return st
            if deadline is not None and time.monotonic() >= deadline:
                raise errors.Timeout(f"simulation {self.id} still {st.status} after {timeout} s")
            sleep = interval if deadline is None else min(interval, max(0.0, deadline - time.monotonic()))
            time.sleep(sleep)
            interval = min(interval * 1.5, max_interval)

    def result(self, timeout: float | None = None) -> wire.SimulationResult:
        """Wait, then the typed result; :class:`JobFailed` / :class:`JobCancelled` if there is none."""
        st = self.wait(timeout)
        if st.status == "succeeded" and st.result is not None:
            return st.result
        if st.status == "succeeded":
            raise errors.JobFailed(self.id, st.status, "succeeded without a result")
        raise _status_error(st)

    def events(self, timeout: float | None = None) -> Iterator[Event]:
        """Iterate the job's events until ``end``, reconnecting with ``Last-Event-ID`` when dropped.

        Calling it again after a partial iteration continues after the last event yielded. ``timeout``
        bounds the whole iteration (:class:`syncpin.Timeout`).
        """
        transport = self._client._transport
        url = transport.base_url + self._events_path
        deadline = None if timeout is None else time.monotonic() + timeout
        failures = 0
        while not self._ended:
            if deadline is not None and time.monotonic() >= deadline:
                raise errors.Timeout(f"events of simulation {self.id}: no end after {timeout} s")
            read_timeout = self.stream_read_timeout
            if deadline is not None:
                read_timeout = max(0.1, min(read_timeout, deadline - time.monotonic()))
            retry_after: float | None = None
            self.stream_stats.connections += 1
            self.stream_stats.resumed_from.append(self._last_id)
            got_any = connected = False
            opened = time.monotonic()
            last_exc: Exception | None = None
            try:
                with httpx_sse.connect_sse(
                    transport.http, "GET", self._events_path, headers=self._headers(),
                    timeout=httpx.Timeout(read_timeout, connect=transport.timeout.connect),
                ) as source:
                    response = source.response
                    if response.status_code in RETRY_STATUSES:
                        retry_after = errors.parse_retry_after(response.headers.get("retry-after"))
                        raise _Retry()
                    if response.status_code >= 400:
                        response.read()
                        raise_for_status(response)
                    connected = True
                    for sse in source.iter_sse():
                        if sse.retry is not None:
                            retry_after = sse.retry / 1000.0
                        event = _to_event(sse, self.id)
                        if event is None or not self._accept(event):
                            continue
                        got_any = True
                        if event.is_end:
                            self._ended = True
                        yield event
                        if self._ended:
                            return
            except (_Retry, httpx.TransportError, httpx_sse.SSEError) as exc:
                if isinstance(exc, httpx.TransportError) and not isinstance(
                        exc, (httpx.NetworkError, httpx.TimeoutException, httpx.RemoteProtocolError)):
                    raise translate(exc, url) from exc
                last_exc = exc
            # The stream broke, or closed cleanly, before ``end``: resume after the last event yielded.
            failures, delay = self._next_attempt(failures, got_any, connected, time.monotonic() - opened,
                                                 last_exc, retry_after, url)
            if delay:
                time.sleep(delay)


class AsyncJob(_JobBase):
    """A simulation on the service (async); same methods as :class:`Job`, awaitable."""

    def __init__(self, client: "AsyncClient", id: str, links: wire.Links | None = None) -> None:
        super().__init__(id, links)
        self._client = client

    async def status(self) -> wire.SimulationStatus:
        return wire.SimulationStatus.model_validate(await self._client._transport.request("GET", self._path))

    async def cancel(self) -> wire.SimulationStatus:
        body = await self._client._transport.request("DELETE", self._path)
        if isinstance(body, dict) and "status" in body and "id" in body:
            return wire.SimulationStatus.model_validate(body)
        return await self.status()

    async def wait(self, timeout: float | None = None, poll_interval: float = 0.05, max_interval: float = 1.0
                   ) -> wire.SimulationStatus:
        deadline = None if timeout is None else time.monotonic() + timeout
        interval = poll_interval
        while True:
            st = await self.status()
            if st.status in wire.TERMINAL_STATUSES:
                return st
            if deadline is not None and time.monotonic() >= deadline:
                raise errors.Timeout(f"simulation {self.id} still {st.status} after {timeout} s")
            sleep = interval if deadline is None else min(interval, max(0.0, deadline - time.monotonic()))
            await asyncio.sleep(sleep)
            interval = min(interval * 1.5, max_interval)

    async def result(self, timeout: float | None = None) -> wire.SimulationResult:
        st = await self.wait(timeout)
        if st.status == "succeeded" and st.result is not None:
            return st.result
        if st.status == "succeeded":
            raise errors.JobFailed(self.id, st.status, "succeeded without a result")
        raise _status_error(st)

    async def events(self, timeout: float | None = None) -> AsyncIterator[Event]:
        """Like :meth:`Job.events`: typed events until ``end``, resuming with ``Last-Event-ID``."""
        transport = self._client._transport
        url = transport.base_url + self._events_path
        deadline = None if timeout is None else time.monotonic() + timeout
        failures = 0
        while not self._ended:
            if deadline is not None and time.monotonic() >= deadline:
                raise errors.Timeout(f"events of simulation {self.id}: no end after {timeout} s")
            read_timeout = self.stream_read_timeout
            if deadline is not None:
                read_timeout = max(0.1, min(read_timeout, deadline - time.monotonic()))
            retry_after: float | None = None
            self.stream_stats.connections += 1
            self.stream_stats.resumed_from.append(self._last_id)
            got_any = connected = False
            opened = time.monotonic()
            last_exc: Exception | None = None
            try:
                async with httpx_sse.aconnect_sse(
                    transport.http, "GET", self._events_path, headers=self._headers(),
                    timeout=httpx.Timeout(read_timeout, connect=transport.timeout.connect),
                ) as source:
                    response = source.response
                    if response.status_code in RETRY_STATUSES:
                        retry_after = errors.parse_retry_after(response.headers.get("retry-after"))
                        raise _Retry()
                    if response.status_code >= 400:
                        await response.aread()
                        raise_for_status(response)
                    connected = True
                    async for sse in source.aiter_sse():
                        if sse.retry is not None:
                            retry_after = sse.retry / 1000.0
                        event = _to_event(sse, self.id)
                        if event is None or not self._accept(event):
                            continue
                        got_any = True
                        if event.is_end:
                            self._ended = True
                        yield event
                        if self._ended:
                            return
            except (_Retry, httpx.TransportError, httpx_sse.SSEError) as exc:
                if isinstance(exc, httpx.TransportError) and not isinstance(
                        exc, (httpx.NetworkError, httpx.TimeoutException, httpx.RemoteProtocolError)):
                    raise translate(exc, url) from exc
                last_exc = exc
            # The stream broke, or closed cleanly, before ``end``: resume after the last event yielded.
            failures, delay = self._next_attempt(failures, got_any, connected, time.monotonic() - opened,
                                                 last_exc, retry_after, url)
            if delay:
                await asyncio.sleep(delay)


class _Retry(Exception):
    """Internal: the stream answered 429/503; reconnect after the advised delay."""
