"""HTTP hygiene that sits below the routes: the body limit, read deadlines and the connection cap.

- ``RequestGuard`` (ASGI middleware): a body over ``MAX_BODY_BYTES`` is a 413, whether it announces its
  length or arrives chunked; a client that disconnects (or is cut by a read deadline) while the app reads
  its body ends the request quietly instead of as an "Exception in ASGI application". (FastAPI's own
  ``max_body_size`` answers a bare "Content Too Large" that names no setting, and does not cover the
  disconnect.)
- ``guarded_protocol(settings)``: uvicorn's h11 protocol plus what uvicorn lacks. uvicorn arms no timer
  until a first response has been sent, so a client that connects and never finishes its headers holds a
  socket forever (measured on 6fbc474: 300 slow-header clients, fds 118 -> 418, none closed), and a body
  that never completes holds its connection just as long. This protocol gives
    * ``HEADER_TIMEOUT``: from the connection (or the first byte of a keep-alive request) to the end of the
      request headers;
    * ``BODY_TIMEOUT``: from the end of the headers to the end of the body;
    * ``MAX_CONNECTIONS``: open connections (event streams included) beyond which a new one gets a 503
      with ``Retry-After`` and is closed at once. (uvicorn's ``limit_concurrency`` answers its 503 only
      once a request's headers have arrived, which a slow client never sends.)
  A deadline answers 408 (when no response has started) and closes the socket. Idle keep-alive
  connections are closed by uvicorn's own ``timeout_keep_alive`` (``KEEP_ALIVE_TIMEOUT``).
- ``raise_open_file_limit(n)``: each connection is a file descriptor; the soft limit (often 1024) is
  raised towards the hard one so that ``MAX_CONNECTIONS`` can actually be reached.
"""
from __future__ import annotations

import asyncio
import json
import logging
import resource
import time

import h11
from uvicorn.protocols.http.h11_impl import H11Protocol

log = logging.getLogger("syncpin.service.http")


# --------------------------------------------------------------------------------------- the body limit

class RequestGuard:
    """Count body bytes (announced or chunked) and refuse more than ``max_bytes`` with a 413."""

    def __init__(self, app, max_bytes: int):
        self.app = app
        self.max_bytes = max_bytes

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        for k, v in scope.get("headers", []):
            if k == b"content-length":
                try:
                    too_big = int(v) > self.max_bytes
                except ValueError:
                    too_big = False
                if too_big:
                    return await self._reject(send)
        seen = 0
        cut = False  # the body went over the limit: the app was told the client left
        gone = False  # the client left (or a read deadline closed it) before the body was read
        started = False

        async def limited():
            nonlocal seen, cut, gone
            if cut:
                return {"type": "http.disconnect"}
            message = await receive()
            if message["type"] == "http.request":
                seen += len(message.get("body", b""))
                if seen > self.max_bytes:
                    cut = True
                    return {"type": "http.disconnect"}
            elif message["type"] == "http.disconnect":
                gone = True
            return message

        async def guarded_send(message):
            nonlocal started
            if cut:  # the 413 is (being) sent: whatever the app answers to the cut body is dropped
                return
            started = True
            await send(message)

        try:
            await self.app(scope, limited, guarded_send)
        except Exception:
            # Reading a body that was cut (or abandoned) raises in the app (starlette's ClientDisconnect,
            # possibly wrapped by a middleware's task group); that is the expected end of this request.
            if not (cut or gone):
                raise
        if cut and not started:
            await self._reject(send)

    async def _reject(self, send):
        body = json.dumps({"detail": f"request body exceeds the limit of {self.max_bytes} bytes "
                                     f"(setting MAX_BODY_BYTES)"}).encode()
        await send({"type": "http.response.start", "status": 413,
                    "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode()),
                                (b"connection", b"close")]})
        await send({"type": "http.response.body", "body": body})


# ----------------------------------------------------------------------------------- request timing

class ResponseTimer:
    """Call ``observe(method, route, status, seconds)`` when a response starts (the time to its first
    byte; for an event stream, the time until it opened). The route is the matched path template."""

    def __init__(self, app, observe):
        self.app = app
        self.observe = observe

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        t0 = time.perf_counter()

        async def timed_send(message):
            if message["type"] == "http.response.start":
                route = getattr(scope.get("route"), "path", "unmatched")
                self.observe(scope["method"], route, message["status"], time.perf_counter() - t0)
            await send(message)

        await self.app(scope, receive, timed_send)


# ------------------------------------------------------------------------------- deadlines and the cap

def _raw_response(status: int, reason: str, detail: str, extra: str = "") -> bytes:
    body = json.dumps({"detail": detail}).encode()
    head = (f"HTTP/1.1 {status} {reason}\r\ncontent-type: application/json\r\ncontent-length: {len(body)}\r\n"
            f"{extra}connection: close\r\n\r\n")
    return head.encode() + body


class GuardedH11Protocol(H11Protocol):
    """uvicorn's h11 protocol with header and body read deadlines and a connection cap (see the module
    docstring). The limits are class attributes, set by ``guarded_protocol``."""

    header_timeout: float = 10.0
    body_timeout: float = 30.0
    max_connections: int | None = None
    retry_after: int = 2

    _timer: asyncio.TimerHandle | None = None
    _phase: str | None = None  # "headers", "body" or None (the app's turn, or idle keep-alive)

    def connection_made(self, transport) -> None:  # type: ignore[override]
        super().connection_made(transport)
        if self.max_connections is not None and len(self.connections) > self.max_connections:
            log.warning("connection refused: %d open connections (MAX_CONNECTIONS=%d)",
                        len(self.connections) - 1, self.max_connections)
            transport.write(_raw_response(
                503, "Service Unavailable",
                f"too many open connections (setting MAX_CONNECTIONS = {self.max_connections}); retry later",
                f"retry-after: {self.retry_after}\r\n"))
            transport.close()
            return
        self._enter("headers")

    def data_received(self, data: bytes) -> None:
        if self.transport.is_closing():  # refused or timed out: what it still sends is not a request
            return
        super().data_received(data)
        if self.transport.is_closing():
            return
        state = self.conn.their_state
        if state is h11.SEND_BODY:
            self._enter("body")
        elif state is h11.IDLE:
            # Part of a request's headers is buffered; the deadline runs from its first byte (an idle
            # keep-alive connection without buffered bytes is uvicorn's timeout_keep_alive's business).
            if self._phase != "headers":
                self._enter("headers")
        else:
            self._enter(None)

    def on_response_complete(self) -> None:
        super().on_response_complete()
        # An answer sent before the body was read (a 404, a 413) leaves the body deadline running; otherwise
        # the connection is idle in keep-alive, which uvicorn's own timer bounds.
        if self.conn.their_state is not h11.SEND_BODY:
            self._enter(None)

    def connection_lost(self, exc) -> None:
        self._enter(None)
        super().connection_lost(exc)

    def _enter(self, phase: str | None) -> None:
        if phase == self._phase:
            return
        if self._timer is not None:
            self._timer.cancel()
            self._timer = None
        self._phase = phase
        if phase == "headers":
            self._timer = self.loop.call_later(self.header_timeout, self._expire, phase)
        elif phase == "body":
            self._timer = self.loop.call_later(self.body_timeout, self._expire, phase)

    def _expire(self, phase: str) -> None:
        self._timer = None
        if self.transport.is_closing():
            return
        setting, limit = (("HEADER_TIMEOUT", self.header_timeout) if phase == "headers"
                          else ("BODY_TIMEOUT", self.body_timeout))
        # An unfinished body whose request was already answered (a 404 before the upload ended) is only cut.
        if phase == "headers" or not self.cycle.response_started:
            self.transport.write(_raw_response(
                408, "Request Timeout", f"the request {phase} did not arrive within {limit:g} s "
                                        f"(setting {setting})"))
        self.transport.close()


def guarded_protocol(settings) -> type[GuardedH11Protocol]:
    """The protocol class for ``uvicorn.Config(http=...)`` with the limits of ``settings``."""
    return type("GuardedH11Protocol", (GuardedH11Protocol,), {
        "header_timeout": float(settings.header_timeout),
        "body_timeout": float(settings.body_timeout),
        "max_connections": settings.max_connections,
        "retry_after": int(settings.retry_after),
    })


def raise_open_file_limit(wanted: int) -> int:
    """Raise the soft RLIMIT_NOFILE to ``wanted`` (capped by the hard limit); return the new soft limit."""
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    target = wanted if hard == resource.RLIM_INFINITY else min(wanted, hard)
    if soft != resource.RLIM_INFINITY and soft < target:
        try:
            resource.setrlimit(resource.RLIMIT_NOFILE, (target, hard))
            soft = target
        except (ValueError, OSError) as exc:  # a container may forbid it: say so, keep going
            log.warning("could not raise the open-file limit to %d: %s", target, exc)
    if soft != resource.RLIM_INFINITY and soft < wanted:
        log.warning("open-file limit %d is below the %d that MAX_CONNECTIONS needs", soft, wanted)
    return soft
