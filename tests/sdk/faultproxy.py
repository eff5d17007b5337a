"""A real TCP proxy in front of the live service that injects the faults the SDK must survive.

It forwards each HTTP request to the service over its own upstream connection (one request per
connection: it forces ``Connection: close``) and can

- answer the first ``busy`` requests itself with ``503`` or ``429`` and a ``Retry-After`` header, as a
  saturated service or a load balancer would;
- cut event streams (``/events``) abruptly after ``cut_after`` response bytes, for the first ``cuts``
  streams, as a dropped network connection would (mid-event, mid-chunk).

Every request is recorded (method, path, headers, arrival time) for the tests to assert on.
"""

from __future__ import annotations

import asyncio
import threading
import time
from dataclasses import dataclass, field
from urllib.parse import urlsplit


@dataclass
class Seen:
    method: str
    path: str
    headers: dict[str, str]
    at: float
    answered: str = "forwarded"


@dataclass
class Faults:
    busy: int = 0
    busy_status: int = 503
    retry_after: str | None = "1"
    busy_paths: tuple[str, ...] = ("/",)
    cuts: int = 0
    cut_after: int = 600
    log: list[Seen] = field(default_factory=list)


class FaultProxy:
    def __init__(self, upstream: str, faults: Faults | None = None) -> None:
        u = urlsplit(upstream)
        self.up_host, self.up_port = u.hostname or "127.0.0.1", u.port or 80
        self.faults = faults or Faults()
        self._loop = asyncio.new_event_loop()
        self._server: asyncio.AbstractServer | None = None
        self._thread = threading.Thread(target=self._loop.run_forever, daemon=True)
        self.port = 0

    # -------------------------------------------------------------------------------------- lifecycle
    def __enter__(self) -> "FaultProxy":
        self._thread.start()
        fut = asyncio.run_coroutine_threadsafe(self._start(), self._loop)
        fut.result(10)
        return self

    def __exit__(self, *exc) -> None:
        async def stop():
            if self._server is not None:
                self._server.close()
                await self._server.wait_closed()
        asyncio.run_coroutine_threadsafe(stop(), self._loop).result(10)
        self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join(10)

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    async def _start(self) -> None:
        self._server = await asyncio.start_server(self._handle, "127.0.0.1", 0)
        self.port = self._server.sockets[0].getsockname()[1]

    # ---------------------------------------------------------------------------------------- serving
    async def _handle(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        try:
            head = await reader.readuntil(b"\r\n\r\n")
        except (asyncio.IncompleteReadError, asyncio.LimitOverrunError, ConnectionError):
            writer.close()
            return
        lines = head.decode("latin-1").split("\r\n")
        method, target, _version = lines[0].split(" ", 2)
        headers: dict[str, str] = {}
        for line in lines[1:]:
            if ":" in line:
                k, v = line.split(":", 1)
                headers[k.strip().lower()] = v.strip()
        body = b""
        if "content-length" in headers:
            body = await reader.readexactly(int(headers["content-length"]))
        seen = Seen(method, target, headers, time.monotonic())
        self.faults.log.append(seen)
        f = self.faults
        if f.busy > 0 and any(target.startswith(p) for p in f.busy_paths):
            f.busy -= 1
            seen.answered = str(f.busy_status)
            payload = b'{"detail": "busy (injected by the test proxy)"}'
            extra = f"Retry-After: {f.retry_after}\r\n" if f.retry_after is not None else ""
            writer.write((f"HTTP/1.1 {f.busy_status} Busy\r\nContent-Type: application/json\r\n{extra}"
                          f"Content-Length: {len(payload)}\r\nConnection: close\r\n\r\n").encode() + payload)
            await writer.drain()
            writer.close()
            return
        cut = None
        if "/events" in target and f.cuts > 0:
            f.cuts -= 1
            cut = f.cut_after
            seen.answered = f"cut after {cut} bytes"
        try:
            up_r, up_w = await asyncio.open_connection(self.up_host, self.up_port)
        except OSError:
            writer.close()
            return
        out = [lines[0]] + [l for l in lines[1:] if l and not l.lower().startswith(("connection:", "keep-alive:"))]
        out.append("Connection: close")
        up_w.write(("\r\n".join(out) + "\r\n\r\n").encode("latin-1") + body)
        await up_w.drain()
        sent = 0
        try:
            while True:
                chunk = await up_r.read(256)
                if not chunk:
                    break
                if cut is not None and sent + len(chunk) >= cut:
                    writer.write(chunk[: cut - sent])
                    await writer.drain()
                    # An abrupt close: RST instead of FIN, as a dead link looks to the client.
                    sock = writer.get_extra_info("socket")
                    if sock is not None:
                        import socket as _s, struct
                        sock.setsockopt(_s.SOL_SOCKET, _s.SO_LINGER, struct.pack("ii", 1, 0))
                    break
                writer.write(chunk)
                await writer.drain()
                sent += len(chunk)
        except ConnectionError:
            pass
        finally:
            up_w.close()
            writer.close()
