"""Simulation jobs: :class:`Job` (sync) and :class:`AsyncJob`.

A job is a verification run of the enlarged network (paper eqs. 3-4) queued on the service. Its events
arrive over Server-Sent Events: ``sample`` (single run), ``point`` (one sweep value), ``progress``,
``result`` (measured vs predicted thresholds, eqs. 12-13), ``error`` and finally ``end``.

Sweep points arrive in the order the workers finish them, which is not the sweep's order when several
workers share a sweep: ``PointEvent.index`` is each value's place in the sweep, and :func:`sorted_points`
puts a list of points back in that order.

:meth:`Job.events` survives dropped connections: it remembers the id of the last event it yielded and
reconnects with ``Last-Event-ID``, so the service resumes right after it; an id already yielded is never
yielded again, and the iterator stops after ``end``. Those decisions are made once, without I/O, by
:func:`syncpin._protocol.event_flow`; :meth:`Job.events` and :meth:`AsyncJob.events` only carry out its
commands.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from typing import Any, AsyncIterator, Generator, Iterable, Iterator

import httpx
import httpx_sse

from . import errors, wire
from ._protocol import (Connect, Deliver, Event, EventData, EventLog, ReadBody, ReadEvent, Sleep,  # noqa: F401
                        StreamStats, event_flow, wait_flow)
from ._transport import AsyncTransport, SyncTransport, adrive, drive

#: what the drivers hand to the flow instead of raising: it decides between resuming and raising
STREAM_ERRORS = (httpx.TransportError, httpx_sse.SSEError)


def sorted_points(points: Iterable[wire.PointEvent]) -> list[wire.PointEvent]:
    """Sweep points in the sweep's order (by ``index``; by value for points of a service that sends no
    index), whatever order they arrived in."""
    return sorted(points, key=lambda p: (p.index is None, p.index if p.index is not None else 0, p.value))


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

    def __init__(self, transport: SyncTransport | AsyncTransport, id: str, links: wire.Links | None = None) -> None:
        self._transport = transport  # the client's: its connection pool, base URL, retry policy and timeouts
        self.id = id
        self.links = links
        self._log = EventLog(id)

    @property
    def stream_stats(self) -> StreamStats:
        """What happened on the wire while streaming (connections, reconnects, replays dropped)."""
        return self._log.stats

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

    def _flow(self, timeout: float | None) -> Generator[Any, Any, None]:
        return event_flow(self._log, self._transport.retry, self._transport.base_url + self._events_path,
                          timeout=timeout, read_timeout=self.stream_read_timeout, max_reconnects=self.max_reconnects)

    def _stream_timeout(self, command: Connect) -> httpx.Timeout:
        return httpx.Timeout(command.read_timeout, connect=self._transport.timeout.connect)


class Job(_JobBase):
    """A simulation on the service (sync). Get one from :meth:`Client.simulate` or :meth:`Client.job`."""

    _transport: SyncTransport

    def status(self) -> wire.SimulationStatus:
        """``GET /v1/simulations/{id}``: status, progress, and the result or error once terminal."""
        return wire.SimulationStatus.model_validate(self._transport.request("GET", self._path))

    def cancel(self) -> wire.SimulationStatus:
        """``DELETE /v1/simulations/{id}`` (idempotent): stop the simulation."""
        body = self._transport.request("DELETE", self._path)
        if isinstance(body, dict) and "status" in body and "id" in body:
            return wire.SimulationStatus.model_validate(body)
        return self.status()

    def wait(self, timeout: float | None = None, poll_interval: float = 0.05, max_interval: float = 1.0
             ) -> wire.SimulationStatus:
        """Poll until the job is succeeded, failed or cancelled; returns the final status.

        Raises :class:`syncpin.Timeout` after ``timeout`` seconds (the job keeps running).
        """
        return drive(wait_flow(self.id, timeout, poll_interval, max_interval), self.status)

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
        bounds the whole iteration (:class:`syncpin.Timeout`). Sweep points come in the order they
        finish; ``PointEvent.index`` (or :func:`sorted_points`) gives the sweep's order.
        """
        http = self._transport.http
        flow = self._flow(timeout)
        with contextlib.ExitStack() as stream:
            response: httpx.Response | None = None
            sse: Iterator[httpx_sse.ServerSentEvent] = iter(())
            try:
                command = next(flow)
                while True:
                    if isinstance(command, Deliver):
                        yield command.event
                        command = flow.send(None)
                        continue
                    if isinstance(command, Sleep):
                        stream.close()
                        time.sleep(command.seconds)
                        command = flow.send(None)
                        continue
                    try:
                        reply: Any = None
                        if isinstance(command, Connect):
                            stream.close()
                            source = stream.enter_context(httpx_sse.connect_sse(
                                http, "GET", self._events_path, headers=command.headers,
                                timeout=self._stream_timeout(command)))
                            response, sse = source.response, source.iter_sse()
                            reply = response
                        elif isinstance(command, ReadEvent):
                            reply = next(sse, None)
                        elif isinstance(command, ReadBody) and response is not None:
                            response.read()
                    except STREAM_ERRORS as exc:
                        command = flow.throw(exc)
                    else:
                        command = flow.send(reply)
            except StopIteration:
                return
            finally:
                flow.close()


class AsyncJob(_JobBase):
    """A simulation on the service (async); same methods as :class:`Job`, awaitable."""

    _transport: AsyncTransport

    async def status(self) -> wire.SimulationStatus:
        return wire.SimulationStatus.model_validate(await self._transport.request("GET", self._path))

    async def cancel(self) -> wire.SimulationStatus:
        body = await self._transport.request("DELETE", self._path)
        if isinstance(body, dict) and "status" in body and "id" in body:
            return wire.SimulationStatus.model_validate(body)
        return await self.status()

    async def wait(self, timeout: float | None = None, poll_interval: float = 0.05, max_interval: float = 1.0
                   ) -> wire.SimulationStatus:
        return await adrive(wait_flow(self.id, timeout, poll_interval, max_interval), self.status)

    async def result(self, timeout: float | None = None) -> wire.SimulationResult:
        st = await self.wait(timeout)
        if st.status == "succeeded" and st.result is not None:
            return st.result
        if st.status == "succeeded":
            raise errors.JobFailed(self.id, st.status, "succeeded without a result")
        raise _status_error(st)

    async def events(self, timeout: float | None = None) -> AsyncIterator[Event]:
        """Like :meth:`Job.events`: typed events until ``end``, resuming with ``Last-Event-ID``."""
        http = self._transport.http
        flow = self._flow(timeout)
        async with contextlib.AsyncExitStack() as stream:
            response: httpx.Response | None = None
            sse: Any = None
            try:
                command = next(flow)
                while True:
                    if isinstance(command, Deliver):
                        yield command.event
                        command = flow.send(None)
                        continue
                    if isinstance(command, Sleep):
                        await stream.aclose()
                        await asyncio.sleep(command.seconds)
                        command = flow.send(None)
                        continue
                    try:
                        reply: Any = None
                        if isinstance(command, Connect):
                            await stream.aclose()
                            source = await stream.enter_async_context(httpx_sse.aconnect_sse(
                                http, "GET", self._events_path, headers=command.headers,
                                timeout=self._stream_timeout(command)))
                            response, sse = source.response, source.aiter_sse()
                            stream.push_async_callback(sse.aclose)
                            reply = response
                        elif isinstance(command, ReadEvent):
                            reply = await anext(sse, None)
                        elif isinstance(command, ReadBody) and response is not None:
                            await response.aread()
                    except STREAM_ERRORS as exc:
                        command = flow.throw(exc)
                    else:
                        command = flow.send(reply)
            except StopIteration:
                return
            finally:
                flow.close()
