"""The SDK's protocol logic, written once and free of I/O: request retries, event-stream resumption and
job polling.

Following httpx's auth flows (``httpx/_auth.py``), each piece of protocol is a generator that *yields
commands* (send the request, open the stream, read the next event, hand an event to the caller, sleep)
and *receives what the I/O gave back* (an ``httpx.Response``, a ``ServerSentEvent``, or an exception
thrown in with ``generator.throw``). The flows decide everything -- what to retry, how long to wait,
which ``Last-Event-ID`` to send, which event is a replay, when to give up -- and never touch a socket or
a clock they were not given. The sync and async drivers in :mod:`syncpin._transport` and
:mod:`syncpin.jobs` only carry the commands out, so :class:`syncpin.Client` and
:class:`syncpin.AsyncClient` behave identically by construction, and the flows can be tested by
scripting the replies (tests/sdk/test_protocol.py).

Retries (:func:`request_flow`): 429 and 503 mean the service did not act on the request, so they are
retried for every method, waiting ``Retry-After`` when the service sends it and exponential backoff with
jitter otherwise. Failures to connect are retried for every method too (nothing was sent). Failures after
the request was sent (read errors, read timeouts) are retried only for idempotent requests -- never for
``POST /v1/simulations``, which would start a second job. A 504 (the computation ran out of the service's
time limit) is never retried: the same request would run out of time again.

Event streams (:func:`event_flow` over an :class:`EventLog`): the log remembers the id of the last event
handed out and the flow reconnects with ``Last-Event-ID``, so the service resumes right after it; an id
already handed out is never handed out again, and the flow stops after ``end``.

Polling (:func:`wait_flow`): a job's status until it is terminal, the interval growing by 1.5x.

Calls (:class:`Call`): one request of the API as data -- method, path, body, how to read the answer --
built once per public method by the shared builders of :class:`syncpin.client.BaseClient` and carried
out by the sync or async client's one ``_call``.
"""

from __future__ import annotations

import random
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Generator, Generic, Sequence, TypeVar, Union

import httpx
import httpx_sse
import pydantic

from . import errors, wire

RETRY_STATUSES = frozenset({429, 503})

EventData = Union[wire.SampleEvent, wire.PointEvent, wire.ProgressEvent, wire.ResultEvent, wire.ErrorEvent,
                  wire.EndEvent]


# ----------------------------------------------------------------------------------------------- policy

@dataclass(frozen=True)
class RetryPolicy:
    """How often and how long to retry.

    ``max_retries`` retries after the first attempt; the k-th wait is ``backoff * 2**k`` (capped at
    ``max_backoff``) with +-25 % jitter, or the server's ``Retry-After`` (capped at ``max_retry_after``).
    """

    max_retries: int = 4
    backoff: float = 0.25
    max_backoff: float = 8.0
    max_retry_after: float = 60.0

    def delay(self, attempt: int, retry_after: float | None = None) -> float:
        if retry_after is not None:
            return min(retry_after, self.max_retry_after)
        base = min(self.backoff * (2**attempt), self.max_backoff)
        return base * random.uniform(0.75, 1.25)


# --------------------------------------------------------------------------------------------- commands

@dataclass(frozen=True)
class Send:
    """Send the request (again); reply with the ``httpx.Response`` or throw the ``httpx.HTTPError``."""


@dataclass(frozen=True)
class Sleep:
    """Wait ``seconds``; reply with None."""

    seconds: float


@dataclass(frozen=True)
class Connect:
    """Open the event stream (closing any open one) with these headers and read timeout; reply with the
    streaming ``httpx.Response`` (body not read) or throw the transport error."""

    headers: dict[str, str]
    read_timeout: float


@dataclass(frozen=True)
class ReadBody:
    """Read the body of the response just given (an error status); reply with None."""


@dataclass(frozen=True)
class ReadEvent:
    """Read the next server-sent event of the open stream; reply with it, with None at the end of the
    stream, or throw the transport / SSE error."""


@dataclass(frozen=True)
class Deliver:
    """Hand ``event`` to the caller; reply with None."""

    event: "Event"


Command = Union[Send, Sleep, Connect, ReadBody, ReadEvent, Deliver]
SEND, READ_BODY, READ_EVENT = Send(), ReadBody(), ReadEvent()


# ------------------------------------------------------------------------------------------------ calls

T = TypeVar("T")


@dataclass(frozen=True)
class Call(Generic[T]):
    """One call of the API, without its I/O: send ``method`` ``path`` with the JSON body ``build(state)``
    (None: no body), then ``read`` the decoded answer into what the public method returns.

    ``state`` is the node model's state names, for coupling strings such as ``"x->y"``: when ``coupling``
    is such a string and ``model`` does not name its state, the client first asks for its model catalogue
    (:meth:`needs_catalogue`). ``timeout`` (seconds) replaces the client's read timeout for this call;
    ``idempotent`` overrides the method's default for retrying read failures (:func:`request_flow`)."""

    method: str
    path: str
    read: Callable[[Any], T]
    build: Callable[[Sequence[str] | None], Any] | None = None
    model: Any = None
    coupling: Any = None
    idempotent: bool | None = None
    timeout: float | None = None

    def needs_catalogue(self, catalogue: dict[str, list[str]] | None) -> bool:
        """Whether the body needs state names that only ``GET /v1/models`` can give."""
        return (catalogue is None and isinstance(self.coupling, str)
                and not (isinstance(self.model, dict) and self.model.get("state")))

    def request(self, catalogue: dict[str, list[str]] | None) -> dict[str, Any]:
        """The keyword arguments of the transport's ``request`` (the body built now, checked against its
        wire model: a bad argument raises :class:`syncpin.InvalidInput` before anything is sent)."""
        body = None if self.build is None else self.build(state_of(self.model, catalogue))
        return {"method": self.method, "path": self.path, "json": body, "idempotent": self.idempotent,
                "timeout": self.timeout}


def state_of(model: Any, catalogue: dict[str, list[str]] | None) -> list[str] | None:
    """The model's state names, for reading coupling strings such as "x->y": its own, else the
    catalogue's for its name, else None (the default x, y, z)."""
    if isinstance(model, dict):
        if model.get("state"):
            return list(model["state"])
        name = model.get("name")
    elif isinstance(model, str):
        name = model
    else:
        name = getattr(model, "name", None)
        if getattr(model, "state", None):
            return list(model.state)
    if catalogue and name in catalogue:
        return catalogue[name]
    return None


# ---------------------------------------------------------------------------------------------- retries

def retryable_exception(exc: Exception, idempotent: bool) -> bool:
    """Whether a failed attempt may be repeated: always when nothing reached the service (connect, pool),
    after sending only when repeating the request cannot do the work twice."""
    if isinstance(exc, (httpx.ConnectError, httpx.ConnectTimeout, httpx.PoolTimeout)):
        return True
    return idempotent and isinstance(
        exc, (httpx.ReadError, httpx.ReadTimeout, httpx.RemoteProtocolError, httpx.WriteError))


def translate(exc: Exception, url: str) -> errors.SyncpinError:
    if isinstance(exc, httpx.TimeoutException):
        return errors.Timeout(f"request to {url} timed out ({type(exc).__name__})")
    if isinstance(exc, httpx.ConnectError):
        return errors.ConnectionFailed(f"cannot connect to {url}: {exc}")
    return errors.TransportError(f"request to {url} failed: {type(exc).__name__}: {exc}")


def decode(response: httpx.Response) -> Any:
    if not response.content:
        return None
    try:
        return response.json()
    except ValueError:
        return None


def raise_for_status(response: httpx.Response) -> None:
    if response.status_code < 400:
        return
    raise errors.error_from_response(
        response.status_code, decode(response), response.text, response.headers.get("retry-after"))


def request_flow(policy: RetryPolicy, idempotent: bool, url: str
                 ) -> Generator[Command, Any, httpx.Response]:
    """One request with its retries. Yields :class:`Send` and :class:`Sleep`; returns the final
    successful response, or raises the SDK's error for it (``url`` names the request in messages)."""
    attempt = 0
    while True:
        try:
            response = yield SEND
        except httpx.HTTPError as exc:
            if attempt < policy.max_retries and retryable_exception(exc, idempotent):
                yield Sleep(policy.delay(attempt))
                attempt += 1
                continue
            raise translate(exc, url) from exc
        if response.status_code in RETRY_STATUSES and attempt < policy.max_retries:
            wait = errors.parse_retry_after(response.headers.get("retry-after"))
            yield Sleep(policy.delay(attempt, wait))
            attempt += 1
            continue
        raise_for_status(response)
        return response


# ------------------------------------------------------------------------------------------ event stream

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


def stream_key(event_id: str) -> tuple[int, int] | None:
    """``"1700000000000-3"`` -> (1700000000000, 3); None for ids of another form."""
    ms, sep, seq = event_id.partition("-")
    if sep and ms.isdigit() and seq.isdigit():
        return int(ms), int(seq)
    return None


def to_event(sse: httpx_sse.ServerSentEvent, job_id: str) -> Event | None:
    """The typed event of an SSE message; None for an event type this SDK does not know (skipped, so that
    an older SDK survives a newer service)."""
    name = sse.event or "message"
    if name not in wire.EVENT_MODELS:
        return None
    try:
        data = wire.parse_event(name, sse.data)
    except (pydantic.ValidationError, ValueError) as exc:
        raise errors.SyncpinError(f"simulation {job_id}: malformed {name!r} event {sse.id}: {exc}") from exc
    return Event(type=name, data=data, id=sse.id or None)


class EventLog:
    """What a job's event streams have handed out so far: it outlives one ``events()`` call, so that a
    second call continues after the last event of the first."""

    def __init__(self, job_id: str) -> None:
        self.job_id = job_id
        self.stats = StreamStats()
        self.ended = False
        self.last_id: str | None = None
        self._last_key: tuple[int, int] | None = None
        self._seen: set[str] = set()

    def accept(self, event: Event) -> bool:
        """Whether to hand out ``event``; records its id so a replay after reconnecting is dropped.

        The service's ids are Redis stream ids (``<ms>-<seq>``), increasing along the stream: an id not
        after the last one handed out is a replay, with O(1) memory however long the stream. Ids of any
        other form are remembered in a set.
        """
        if event.id is None:
            return True
        key = stream_key(event.id)
        if key is not None and self._last_key is not None and key <= self._last_key:
            duplicate = True
        else:
            duplicate = key is None and event.id in self._seen
        if duplicate:
            self.stats.duplicates_dropped += 1
            return False
        if key is None:
            self._seen.add(event.id)
        else:
            self._last_key = key
        self.last_id = event.id
        self.stats.last_event_id = event.id
        return True

    def headers(self) -> dict[str, str]:
        headers = {"accept": "text/event-stream", "cache-control": "no-cache"}
        if self.last_id is not None:
            headers["last-event-id"] = self.last_id
        return headers


#: transport errors after which the stream is resumed; any other (e.g. a malformed URL) is raised
RESUMABLE = (httpx.NetworkError, httpx.TimeoutException, httpx.RemoteProtocolError)
#: a connection that stayed open this long without events (keep-alives only: a quiet job) is no failure
QUIET_STREAM = 1.0


def event_flow(log: EventLog, policy: RetryPolicy, url: str, *, timeout: float | None = None,
               read_timeout: float = 60.0, max_reconnects: int = 8,
               clock: Callable[[], float] = time.monotonic) -> Generator[Command, Any, None]:
    """A job's events until ``end``: yields :class:`Connect`, :class:`ReadBody`, :class:`ReadEvent`,
    :class:`Deliver` and :class:`Sleep`.

    ``timeout`` bounds the whole flow (:class:`syncpin.Timeout`); ``read_timeout`` bounds each read of
    the stream (the service sends keep-alives well within it). A stream that breaks or closes before
    ``end`` is reopened with ``Last-Event-ID``; a 429/503 is retried after its ``Retry-After`` (or the
    stream's ``retry:`` field), any other error status is raised. A connection that delivered events, or
    stayed open :data:`QUIET_STREAM` seconds, is no failure; after ``max_reconnects`` failed ones in a row
    the flow raises.
    """
    deadline = None if timeout is None else clock() + timeout
    failures = 0
    while not log.ended:
        if deadline is not None and clock() >= deadline:
            raise errors.Timeout(f"events of simulation {log.job_id}: no end after {timeout} s")
        this_read = read_timeout if deadline is None else max(0.1, min(read_timeout, deadline - clock()))
        log.stats.connections += 1
        log.stats.resumed_from.append(log.last_id)
        retry_after: float | None = None
        got_any = connected = False
        opened = clock()
        failure: Exception | None = None
        try:
            response = yield Connect(log.headers(), this_read)
            if response.status_code in RETRY_STATUSES:
                retry_after = errors.parse_retry_after(response.headers.get("retry-after"))
            elif response.status_code >= 400:
                yield READ_BODY
                raise_for_status(response)
            else:
                connected = True
                while (sse := (yield READ_EVENT)) is not None:
                    if sse.retry is not None:
                        retry_after = sse.retry / 1000.0
                    event = to_event(sse, log.job_id)
                    if event is None or not log.accept(event):
                        continue
                    got_any = True
                    log.ended = event.is_end
                    yield Deliver(event)
                    if log.ended:
                        return
        except (httpx.TransportError, httpx_sse.SSEError) as exc:
            if isinstance(exc, httpx.TransportError) and not isinstance(exc, RESUMABLE):
                raise translate(exc, url) from exc
            failure = exc
        # The stream broke, was refused, or closed cleanly before ``end``: resume after the last event.
        if got_any or (connected and clock() - opened >= QUIET_STREAM):
            failures = 0
        else:
            failures += 1
        if failures > max_reconnects:
            if failure is not None:
                raise translate(failure, url) from failure
            raise errors.ServiceUnavailable(503, f"events of simulation {log.job_id}: gave up after "
                                                 f"{failures} attempts to (re)connect")
        log.stats.reconnects += 1
        if failures:
            yield Sleep(policy.delay(failures - 1, retry_after))


# ---------------------------------------------------------------------------------------------- polling

def wait_flow(job_id: str, timeout: float | None = None, poll_interval: float = 0.05, max_interval: float = 1.0,
              clock: Callable[[], float] = time.monotonic
              ) -> Generator[Command, Any, wire.SimulationStatus]:
    """Poll a job until it is terminal: yields :class:`Send` (reply: the ``wire.SimulationStatus``) and
    :class:`Sleep` (growing by 1.5x up to ``max_interval``); returns the terminal status, or raises
    :class:`syncpin.Timeout` after ``timeout`` seconds (the job keeps running)."""
    deadline = None if timeout is None else clock() + timeout
    interval = poll_interval
    while True:
        status = yield SEND
        if status.status in wire.TERMINAL_STATUSES:
            return status
        if deadline is not None and clock() >= deadline:
            raise errors.Timeout(f"simulation {job_id} still {status.status} after {timeout} s")
        yield Sleep(interval if deadline is None else min(interval, max(0.0, deadline - clock())))
        interval = min(interval * 1.5, max_interval)
