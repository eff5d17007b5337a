"""What a route may reach, as FastAPI dependencies: the settings, the job store, the engine pool, the
metrics, the raw JSON body, the caller (its API key's owner id), a job id the caller may see.

The objects live in one :class:`Runtime` on ``app.state``, built by ``service.app.create_app`` and filled
in by its lifespan (Redis and the pool exist only while it runs)."""
from __future__ import annotations

import hashlib
import hmac
import re
from dataclasses import dataclass, field
from typing import Annotated, Any

from fastapi import Depends, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer

from service import errors
from service.embedded import EmbeddedRedis
from service.metrics import Metrics
from service.pool import EnginePool, Unprocessable
from service.settings import Settings
from service.store import JobStore
from service.streams import EventHub


@dataclass
class Runtime:
    settings: Settings
    metrics: Metrics = field(default_factory=Metrics)
    store: JobStore | None = None
    pool: EnginePool | None = None
    hub: EventHub | None = None  # the event streams' one XREAD (service.streams)
    embedded: EmbeddedRedis | None = None  # the supervised embedded Redis, when this process runs it
    cache: dict[str, Any] = field(default_factory=dict)


def runtime(request: Request) -> Runtime:
    return request.app.state.runtime


def _settings(request: Request) -> Settings:
    return runtime(request).settings


def _store(request: Request) -> JobStore:
    return runtime(request).store


def _pool(request: Request) -> EnginePool:
    return runtime(request).pool


def _hub(request: Request) -> EventHub:
    return runtime(request).hub


def _metrics(request: Request) -> Metrics:
    return runtime(request).metrics


async def _json_body(request: Request) -> bytes:
    """The raw body of a JSON request. It is parsed by the wire models in the engine pool, not on the event
    loop (a 500k-edge network takes ~0.5 s to validate)."""
    ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if ctype != "application/json" and not ctype.endswith("+json"):
        raise Unprocessable([errors.item(["body"], "expected a JSON body (content-type: application/json)",
                                         "model_attributes_type")])
    return await request.body()


SettingsDep = Annotated[Settings, Depends(_settings)]
StoreDep = Annotated[JobStore, Depends(_store)]
PoolDep = Annotated[EnginePool, Depends(_pool)]
HubDep = Annotated[EventHub, Depends(_hub)]
MetricsDep = Annotated[Metrics, Depends(_metrics)]
RuntimeDep = Annotated[Runtime, Depends(runtime)]
JsonBody = Annotated[bytes, Depends(_json_body)]


#: The request models of ``JsonBody`` routes, whose schemas ``service.app`` adds to the OpenAPI document.
BODY_MODELS: dict[str, type] = {}


def json_body(model) -> dict:
    """``openapi_extra`` documenting a ``JsonBody`` route's body with its wire model."""
    BODY_MODELS[model.__name__] = model
    return {"requestBody": {"required": True, "content": {"application/json": {
        "schema": {"$ref": f"#/components/schemas/{model.__name__}"}}}}}


# ------------------------------------------------------------------------------------------------ jobs

JOB_ID = re.compile(r"^[0-9a-f]{32}$")


class JobNotFound(Exception):
    """No job with this id (or none the caller may see): a 404."""

    def __init__(self, job_id: str):
        super().__init__(job_id)
        self.job_id = job_id


def _job_id(job_id: str) -> str:
    if not JOB_ID.match(job_id):
        raise JobNotFound(job_id)
    return job_id


JobId = Annotated[str, Depends(_job_id)]


# ------------------------------------------------------------------------------------------------ keys

_bearer = HTTPBearer(auto_error=False, description="an API key of API_KEYS, when the service sets them")


class Unauthorized(Exception):
    """No API key, or not one of API_KEYS: a 401."""


def owner_of(key: str) -> str:
    """The owner id stored with a job: a digest of its API key, so the store never holds a key."""
    return hashlib.sha256(key.encode()).hexdigest()[:32]


def _caller(request: Request, credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(_bearer)]
            ) -> str | None:
    """The caller's owner id when API_KEYS is set (None when the API is open); 401 without a valid key."""
    keys = runtime(request).settings.keys()
    if not keys:
        return None
    given = _given(credentials)
    if not _one_of(given, keys):
        raise Unauthorized()
    return owner_of(given)


def _given(credentials: HTTPAuthorizationCredentials | None) -> str:
    return credentials.credentials.strip() if credentials is not None else ""


def _one_of(given: str, keys) -> bool:
    # compare_digest against every key: the time taken says nothing about which key came close
    return bool(given) and bool(sum(hmac.compare_digest(given.encode(), k.encode()) for k in keys))


Caller = Annotated[str | None, Depends(_caller)]
"""The caller's owner id (None when the API is open). Routers that need a key depend on it."""

REQUIRE_KEY = Depends(_caller)


def _metrics_viewer(request: Request,
                    credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(_bearer)]) -> str | None:
    """Whose counts ``/metrics`` shows: None for the operator (``METRICS_KEY``, else the first of ``API_KEYS``;
    everyone when neither is set), else the caller's owner id. 401 without a key of either."""
    settings = runtime(request).settings
    operator = settings.operator_key()
    if operator is None:
        return None
    given = _given(credentials)
    if _one_of(given, (operator,)):
        return None
    if not _one_of(given, settings.keys()):  # no API_KEYS (only METRICS_KEY): /metrics is the operator's
        raise Unauthorized()
    return owner_of(given)


MetricsViewer = Annotated[str | None, Depends(_metrics_viewer)]
"""None: the operator, who sees service-wide metrics; else the owner id whose own job counts are shown."""
"""For ``APIRouter(dependencies=[REQUIRE_KEY])``: every route of the router needs a key (when keys are set)."""


async def _owned_job(job_id: JobId, caller: Caller, store: StoreDep) -> str:
    """A job id the caller may see: with API keys, only its own jobs (any other is a 404, as if absent)."""
    if caller is not None:
        exists, owner = await store.owner(job_id)
        if not exists or owner != caller:
            raise JobNotFound(job_id)
    return job_id


OwnedJob = Annotated[str, Depends(_owned_job)]
