"""HTTP plumbing shared by :class:`syncpin.Client` and :class:`syncpin.AsyncClient`: the thin sync and
async drivers of the retry flow of :mod:`syncpin._protocol`, which decides what is retried and how long to
wait (429/503 always, honouring ``Retry-After``; connection failures always; read failures only for
idempotent requests; a 504 never).

API keys: ``api_key=`` or ``$SYNCPIN_API_KEY`` is sent as ``Authorization: Bearer <key>`` on every request.
"""

from __future__ import annotations

import asyncio
import os
import time
from typing import Any, Awaitable, Callable, Generator

import httpx

from ._protocol import RetryPolicy, Sleep, decode, request_flow
from ._version import __version__

__all__ = ["DEFAULT_URL", "RetryPolicy", "SyncTransport", "AsyncTransport", "default_url"]

DEFAULT_URL = "http://127.0.0.1:8000"


def default_url() -> str:
    return os.environ.get("SYNCPIN_URL") or DEFAULT_URL


def default_headers(headers: dict[str, str] | None, api_key: str | None) -> dict[str, str]:
    """The headers of every request: user agent, JSON, and the API key (``api_key`` or $SYNCPIN_API_KEY)."""
    out = {"user-agent": _user_agent(), "accept": "application/json"}
    key = api_key if api_key is not None else os.environ.get("SYNCPIN_API_KEY")
    if key:
        out["authorization"] = f"Bearer {key.strip()}"
    out.update(headers or {})
    return out


def _user_agent() -> str:
    return f"syncpin-python/{__version__}"


def _timeout(value: float | httpx.Timeout | None) -> httpx.Timeout:
    if isinstance(value, httpx.Timeout):
        return value
    # A short connect timeout finds a dead service fast; the read timeout covers long analyses.
    return httpx.Timeout(value, connect=min(10.0, value) if value else 10.0)


def _idempotent(method: str, idempotent: bool | None) -> bool:
    return method in ("GET", "HEAD", "DELETE", "PUT") if idempotent is None else idempotent


def drive(flow: Generator[Any, Any, Any], send: Callable[[], Any]) -> Any:
    """Carry out the ``Send`` and ``Sleep`` commands of a flow (a request's retries, a job's
    polling) with blocking I/O: ``send()`` is the request; its ``httpx.HTTPError`` goes to the flow, which
    retries or raises. Returns what the flow returns."""
    try:
        command = next(flow)
        while True:
            if isinstance(command, Sleep):
                time.sleep(command.seconds)
                command = flow.send(None)
                continue
            try:
                response = send()
            except httpx.HTTPError as exc:
                command = flow.throw(exc)  # the flow decides: retry (its next command) or raise
            else:
                command = flow.send(response)
    except StopIteration as stop:
        return stop.value


async def adrive(flow: Generator[Any, Any, Any], send: Callable[[], Awaitable[Any]]) -> Any:
    """:func:`drive` with asyncio."""
    try:
        command = next(flow)
        while True:
            if isinstance(command, Sleep):
                await asyncio.sleep(command.seconds)
                command = flow.send(None)
                continue
            try:
                response = await send()
            except httpx.HTTPError as exc:
                command = flow.throw(exc)
            else:
                command = flow.send(response)
    except StopIteration as stop:
        return stop.value


class SyncTransport:
    def __init__(
        self,
        base_url: str | None,
        timeout: float | httpx.Timeout | None,
        retry: RetryPolicy,
        headers: dict[str, str] | None = None,
        http_client: httpx.Client | None = None,
        api_key: str | None = None,
    ) -> None:
        self.base_url = (base_url or default_url()).rstrip("/")
        self.retry = retry
        self.timeout = _timeout(timeout)
        self._owns = http_client is None
        self.http = http_client or httpx.Client(
            base_url=self.base_url,
            timeout=self.timeout,
            headers=default_headers(headers, api_key),
        )

    def request(self, method: str, path: str, *, json: Any = None, idempotent: bool | None = None,
                timeout: float | None = None) -> Any:
        kwargs: dict[str, Any] = {} if timeout is None else {"timeout": _timeout(timeout)}
        flow = request_flow(self.retry, _idempotent(method, idempotent), self.base_url + path)
        return decode(drive(flow, lambda: self.http.request(method, path, json=json, **kwargs)))

    def close(self) -> None:
        if self._owns:
            self.http.close()


class AsyncTransport:
    def __init__(
        self,
        base_url: str | None,
        timeout: float | httpx.Timeout | None,
        retry: RetryPolicy,
        headers: dict[str, str] | None = None,
        http_client: httpx.AsyncClient | None = None,
        api_key: str | None = None,
    ) -> None:
        self.base_url = (base_url or default_url()).rstrip("/")
        self.retry = retry
        self.timeout = _timeout(timeout)
        self._owns = http_client is None
        self.http = http_client or httpx.AsyncClient(
            base_url=self.base_url,
            timeout=self.timeout,
            headers=default_headers(headers, api_key),
        )

    async def request(self, method: str, path: str, *, json: Any = None, idempotent: bool | None = None,
                      timeout: float | None = None) -> Any:
        kwargs: dict[str, Any] = {} if timeout is None else {"timeout": _timeout(timeout)}
        flow = request_flow(self.retry, _idempotent(method, idempotent), self.base_url + path)
        return decode(await adrive(flow, lambda: self.http.request(method, path, json=json, **kwargs)))

    async def aclose(self) -> None:
        if self._owns:
            await self.http.aclose()
