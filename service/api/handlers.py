"""Exceptions to HTTP answers, in one place: 422 names the field, 404 never says whether a job exists for
someone else, 503 + Retry-After is saturation (the expected wait for an engine process is over the
admission budget) or an unavailable job store, 507 is a job store that refuses writes for want of disk
space or memory (Redis MISCONF / OOM), 504 is a computation that ran out of its time limit (a retry
would too), 500 is an engine crash."""
from __future__ import annotations

import logging
import math

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from redis.exceptions import RedisError
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.routing import Match

from service import errors, limits
from service.api.deps import JobNotFound, Unauthorized
from service.pool import Crashed, EngineError, Saturated, TimedOut, Unprocessable
from service.store import storage_fault

log = logging.getLogger("syncpin.service")
MAX_MSG = 300


def _422(items: list[dict]) -> JSONResponse:
    return JSONResponse(status_code=422, content={"detail": items})


def _busy(detail: str, retry_after: int) -> JSONResponse:
    return JSONResponse(status_code=503, content={"detail": detail}, headers={"Retry-After": str(retry_after)})


def _routes(router):
    """Every route, also those of included routers (FastAPI >= 0.16x keeps them wrapped; no prefixes here)."""
    for route in router.routes:
        inner = getattr(route, "original_router", None)
        if inner is not None:
            yield from _routes(inner)
        else:
            yield route


def install(app: FastAPI) -> None:
    settings = app.state.runtime.settings

    @app.exception_handler(RequestValidationError)
    async def _validation(request: Request, exc: RequestValidationError):
        return _422(errors.from_pydantic(list(exc.errors())))

    @app.exception_handler(Unprocessable)
    async def _unprocessable(request: Request, exc: Unprocessable):
        return _422(exc.items)

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException):
        if exc.status_code == 400:  # a body FastAPI could not even decode: same shape as any bad input
            return _422([errors.item(["body"], "the body is not valid JSON (UTF-8)", "json_invalid")])
        headers = dict(exc.headers or {})
        if exc.status_code == 405:  # Allow must list the methods of every route on this path
            methods = set()
            for route in _routes(app.router):
                match, _ = route.matches({**request.scope, "method": "GET"})
                if match != Match.NONE and getattr(route, "methods", None):
                    methods |= set(route.methods)
            if methods:
                headers["Allow"] = ", ".join(sorted(methods))
        return JSONResponse(status_code=exc.status_code, content={"detail": exc.detail}, headers=headers)

    @app.exception_handler(Unauthorized)
    async def _unauthorized(request: Request, exc: Unauthorized):
        return JSONResponse(status_code=401, headers={"WWW-Authenticate": "Bearer"}, content={
            "detail": "this service needs an API key: send 'Authorization: Bearer <key>' with one of its API_KEYS"})

    @app.exception_handler(JobNotFound)
    async def _not_found(request: Request, exc: JobNotFound):
        shown = exc.job_id if len(exc.job_id) <= 40 else exc.job_id[:40] + "..."
        return JSONResponse(status_code=404, content={"detail": f"no simulation with id {shown!r}"})

    @app.exception_handler(limits.LimitExceeded)
    async def _limit(request: Request, exc: limits.LimitExceeded):
        return _422([errors.item(exc.loc, exc.msg, "limit_exceeded")])

    @app.exception_handler(EngineError)
    async def _engine(request: Request, exc: EngineError):
        return _422([errors.item(errors.field_loc(exc.field), exc.reason, "invalid_input")])

    @app.exception_handler(Saturated)
    async def _saturated(request: Request, exc: Saturated):
        wait = max(1, math.ceil(exc.retry_after))
        return _busy(f"{exc.reason}; retry in {wait} s", wait)

    @app.exception_handler(TimedOut)
    async def _timedout(request: Request, exc: TimedOut):
        # Not a 503: the same request would run out of time again, so clients must not retry it.
        setting = exc.setting or "the time limit"
        return JSONResponse(status_code=504, content={
            "detail": f"{exc}; a retry will not help: the same request would exceed it again. Make the request "
                      f"smaller, or ask the operator to raise {setting}"})

    @app.exception_handler(RedisError)
    async def _redis_down(request: Request, exc: RedisError):
        fault = storage_fault(exc)
        if fault is not None:  # a retry soon will not help: the operator must make room
            log.error("job store write refused on %s: %s", request.url.path, fault)
            return JSONResponse(status_code=507, content={
                "detail": f"the job store cannot keep this write: {fault}. Nothing was changed; the operator "
                          f"must free space in DATA_DIR (or Redis memory), then retry"})
        return _busy(f"the job store is unavailable ({type(exc).__name__}); retry in {settings.retry_after} s",
                     settings.retry_after)

    @app.exception_handler(Crashed)
    async def _crashed(request: Request, exc: Crashed):
        log.error("engine failure on %s: %s", request.url.path, exc)
        return JSONResponse(status_code=500, content={"detail": f"internal engine error: {str(exc)[:MAX_MSG]}"})
