"""HTTP plumbing shared by :class:`syncpin.Client` and :class:`syncpin.AsyncClient`.

Retries: 429 and 503 mean the service did not act on the request, so they are retried for every method,
waiting ``Retry-After`` when the service sends it and exponential backoff with jitter otherwise. Failures to
connect are retried for every method too (nothing was sent). Failures after the request was sent (read
errors, read timeouts) are retried only for idempotent requests: GET, DELETE and the pure computations
``POST /v1/analyses`` and ``POST /v1/msf`` -- never for ``POST /v1/simulations``, which would start a
second job. A 504 (the computation ran out of the service's time limit) is never retried: the same request
would run out of time again.

API keys: ``api_key=`` or ``$SYNCPIN_API_KEY`` is sent as ``Authorization: Bearer <key>`` on every request.
"""

from __future__ import annotations

import asyncio
import os
import random
import time
from dataclasses import dataclass
from typing import Any

import httpx

from . import errors
from .errors import error_from_response

DEFAULT_URL = "http://127.0.0.1:8000"
RETRY_STATUSES = frozenset({429, 503})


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
    from . import __version__

    return f"syncpin-python/{__version__}"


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


def _timeout(value: float | httpx.Timeout | None) -> httpx.Timeout:
    if isinstance(value, httpx.Timeout):
        return value
    # A short connect timeout finds a dead service fast; the read timeout covers long analyses.
    return httpx.Timeout(value, connect=min(10.0, value) if value else 10.0)


def _decode(response: httpx.Response) -> Any:
    if not response.content:
        return None
    try:
        return response.json()
    except ValueError:
        return None


def raise_for_status(response: httpx.Response) -> None:
    if response.status_code < 400:
        return
    raise error_from_response(
        response.status_code, _decode(response), response.text, response.headers.get("retry-after")
    )


def _retryable_exception(exc: Exception, idempotent: bool) -> bool:
    if isinstance(exc, (httpx.ConnectError, httpx.ConnectTimeout, httpx.PoolTimeout)):
        return True
    return idempotent and isinstance(exc, (httpx.ReadError, httpx.ReadTimeout, httpx.RemoteProtocolError, httpx.WriteError))


def translate(exc: Exception, url: str) -> errors.SyncpinError:
    if isinstance(exc, httpx.TimeoutException):
        return errors.Timeout(f"request to {url} timed out ({type(exc).__name__})")
    if isinstance(exc, httpx.ConnectError):
        return errors.ConnectionFailed(f"cannot connect to {url}: {exc}")
    return errors.TransportError(f"request to {url} failed: {type(exc).__name__}: {exc}")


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
        if idempotent is None:
            idempotent = method in ("GET", "HEAD", "DELETE", "PUT")
        attempt = 0
        kwargs: dict[str, Any] = {}
        if timeout is not None:
            kwargs["timeout"] = _timeout(timeout)
        while True:
            try:
                response = self.http.request(method, path, json=json, **kwargs)
            except httpx.HTTPError as exc:
                if attempt < self.retry.max_retries and _retryable_exception(exc, idempotent):
                    time.sleep(self.retry.delay(attempt))
                    attempt += 1
                    continue
                raise translate(exc, self.base_url + path) from exc
            if response.status_code in RETRY_STATUSES and attempt < self.retry.max_retries:
                wait = errors.parse_retry_after(response.headers.get("retry-after"))
                response.close()
                time.sleep(self.retry.delay(attempt, wait))
                attempt += 1
                continue
            raise_for_status(response)
            return _decode(response)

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
        if idempotent is None:
            idempotent = method in ("GET", "HEAD", "DELETE", "PUT")
        attempt = 0
        kwargs: dict[str, Any] = {}
        if timeout is not None:
            kwargs["timeout"] = _timeout(timeout)
        while True:
            try:
                response = await self.http.request(method, path, json=json, **kwargs)
            except httpx.HTTPError as exc:
                if attempt < self.retry.max_retries and _retryable_exception(exc, idempotent):
                    await asyncio.sleep(self.retry.delay(attempt))
                    attempt += 1
                    continue
                raise translate(exc, self.base_url + path) from exc
            if response.status_code in RETRY_STATUSES and attempt < self.retry.max_retries:
                wait = errors.parse_retry_after(response.headers.get("retry-after"))
                await response.aclose()
                await asyncio.sleep(self.retry.delay(attempt, wait))
                attempt += 1
                continue
            raise_for_status(response)
            return _decode(response)

    async def aclose(self) -> None:
        if self._owns:
            await self.http.aclose()
