"""Exceptions raised by the syncpin SDK.

Every error the SDK raises derives from :class:`SyncpinError`. Errors that come from the service carry the
HTTP status, the service's own message and, for 422 responses, the dotted path of the offending request
field (``"network.edges.3"``, ``"pattern.clusters"``...), so that a researcher sees *which* input is wrong.

Hierarchy::

    SyncpinError
    ├── FieldError             (also a ValueError): a request field is invalid; .field, .message
    │   ├── InvalidInput       rejected by the SDK before any request was sent
    │   └── ValidationError    (see below)
    ├── APIError(status, message, field)
    │   ├── BadRequest          400
    │   ├── Unauthorized        401  (no API key, or an unknown one: set SYNCPIN_API_KEY)
    │   ├── NotFound            404
    │   ├── Conflict            409
    │   ├── ValidationError     422  (also a FieldError: field names the request field)
    │   ├── RateLimited         429
    │   ├── ServerError         5xx
    │   │   ├── ServiceUnavailable 503  (retried first)
    │   │   └── TimeLimitExceeded  504  (never retried: the same request would run out of time again)
    ├── TransportError
    │   ├── ConnectionFailed   (also a builtin ConnectionError)
    │   └── Timeout            (also a builtin TimeoutError)
    └── JobError(job_id, status, message)
        ├── JobFailed
        └── JobCancelled
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "SyncpinError",
    "FieldError",
    "APIError",
    "BadRequest",
    "Unauthorized",
    "NotFound",
    "Conflict",
    "ValidationError",
    "RateLimited",
    "ServerError",
    "ServiceUnavailable",
    "TimeLimitExceeded",
    "TransportError",
    "ConnectionFailed",
    "Timeout",
    "InvalidInput",
    "JobError",
    "JobFailed",
    "JobCancelled",
    "error_from_response",
]


class SyncpinError(Exception):
    """Base class of every exception raised by the SDK."""


class FieldError(SyncpinError, ValueError):
    """A request field is invalid, whether the SDK or the service found out. ``field`` is its dotted path
    (``"pattern.clusters.1"``), ``message`` the reason."""

    field: str | None
    message: str


class APIError(SyncpinError):
    """The service answered with an error status.

    ``status`` is the HTTP status, ``message`` the service's reason, ``field`` the dotted request-field path
    when the service named one (422), ``detail`` the decoded error body as sent.
    """

    def __init__(
        self,
        status: int,
        message: str,
        field: str | None = None,
        detail: Any = None,
        retry_after: float | None = None,
    ) -> None:
        self.status = status
        self.message = message
        self.field = field
        self.detail = detail
        self.retry_after = retry_after
        super().__init__(str(self))

    def __str__(self) -> str:
        where = f" [{self.field}]" if self.field else ""
        return f"HTTP {self.status}{where}: {self.message}"


class BadRequest(APIError):
    """400: the request could not be understood."""


class Unauthorized(APIError):
    """401: the service requires an API key (``Authorization: Bearer``) and none or an unknown one was sent.
    Pass ``api_key=`` to the client or set ``$SYNCPIN_API_KEY``."""


class NotFound(APIError):
    """404: no such resource (e.g. an unknown simulation id)."""


class Conflict(APIError):
    """409: the request conflicts with the resource's state."""


class ValidationError(APIError, FieldError):
    """422: the request is well-formed JSON but a field is invalid; ``field`` names it."""


class RateLimited(APIError):
    """429: too many requests; the SDK already retried with backoff before raising this."""


class ServerError(APIError):
    """5xx: the service failed."""


class ServiceUnavailable(ServerError):
    """503: the service is not ready (no queue/worker); the SDK already retried before raising this."""


class TimeLimitExceeded(ServerError):
    """504: the computation ran out of the service's time limit. The SDK does not retry it: the same
    request would run out of time again. Make it smaller, or ask the operator to raise the limit."""


class TransportError(SyncpinError):
    """The request did not complete at the HTTP level (network problem, timeout)."""


class ConnectionFailed(TransportError, ConnectionError):
    """The service could not be reached."""


class Timeout(TransportError, TimeoutError):
    """A request, a stream or a wait ran out of time."""


class InvalidInput(FieldError):
    """The SDK rejected an argument before sending it; ``field`` names the request field."""

    def __init__(self, field: str, reason: str) -> None:
        self.field = field
        self.reason = reason
        self.message = reason
        super().__init__(f"{field}: {reason}")


class JobError(SyncpinError):
    """A simulation ended without a result."""

    def __init__(self, job_id: str, status: str, message: str | None = None) -> None:
        self.job_id = job_id
        self.status = status
        self.message = message or status
        super().__init__(f"simulation {job_id} {status}: {self.message}")


class JobFailed(JobError):
    """The simulation failed; ``message`` is the service's reason."""


class JobCancelled(JobError):
    """The simulation was cancelled."""


_BY_STATUS: dict[int, type[APIError]] = {
    400: BadRequest,
    401: Unauthorized,
    404: NotFound,
    409: Conflict,
    422: ValidationError,
    429: RateLimited,
    503: ServiceUnavailable,
    504: TimeLimitExceeded,
}


def _field_path(loc: Any) -> str | None:
    """FastAPI's ``loc`` (``["body", "network", "edges", 3]``) as a dotted path without ``body``."""
    if not isinstance(loc, (list, tuple)) or not loc:
        return None
    parts = [str(p) for p in loc]
    if parts and parts[0] in ("body", "query", "path") and len(parts) > 1:
        parts = parts[1:]
    return ".".join(parts) or None


def _parse_detail(body: Any) -> tuple[str, str | None]:
    """Message and field from the error bodies the service produces.

    Shapes handled: ``{"detail": [{"loc": [...], "msg": "..."}, ...]}`` (422),
    ``{"detail": "message"}``, ``{"detail": {"message": ..., "field": ...}}``, ``{"message": ..., "field": ...}``,
    ``{"error": ...}``.
    """
    if isinstance(body, dict):
        detail = body.get("detail", body)
        if isinstance(detail, list) and detail:
            first = detail[0]
            if isinstance(first, dict):
                msg = str(first.get("msg") or first.get("message") or first)
                field = _field_path(first.get("loc")) or first.get("field")
                if len(detail) > 1:
                    msg += f" (and {len(detail) - 1} more)"
                return msg, field
            return str(first), None
        if isinstance(detail, str):
            return detail, body.get("field") if isinstance(body.get("field"), str) else None
        if isinstance(detail, dict):
            msg = detail.get("message") or detail.get("msg") or detail.get("error") or str(detail)
            field = detail.get("field")
            if field is None:
                field = _field_path(detail.get("loc"))
            return str(msg), field
        if "error" in body:
            return str(body["error"]), None
        return str(body), None
    if body is None:
        return "", None
    return str(body), None


def parse_retry_after(value: str | None) -> float | None:
    """Seconds to wait from a ``Retry-After`` header (delta-seconds or HTTP-date), or None."""
    if not value:
        return None
    value = value.strip()
    try:
        return max(0.0, float(value))
    except ValueError:
        pass
    from email.utils import parsedate_to_datetime
    import datetime as _dt

    try:
        when = parsedate_to_datetime(value)
    except (TypeError, ValueError):
        return None
    if when.tzinfo is None:
        when = when.replace(tzinfo=_dt.timezone.utc)
    return max(0.0, (when - _dt.datetime.now(_dt.timezone.utc)).total_seconds())


def error_from_response(status: int, body: Any, text: str = "", retry_after: str | None = None) -> APIError:
    """The :class:`APIError` subclass for an HTTP error status and its decoded body."""
    message, field = _parse_detail(body)
    if not message:
        message = text.strip() or f"HTTP {status}"
    cls = _BY_STATUS.get(status)
    if cls is None:
        cls = ServerError if status >= 500 else APIError
    return cls(status, message, field, body, parse_retry_after(retry_after))
