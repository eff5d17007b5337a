"""The documented error answers shared by the routers (OpenAPI ``responses``)."""
from __future__ import annotations

from syncpin import wire

from service.responses import strict

INVALID = {
    422: {"model": strict(wire.ValidationErrorResponse), "description": "invalid input: each item names the field"},
    413: {"model": strict(wire.ErrorResponse), "description": "body too large"},
}
BUSY = {503: {"model": strict(wire.ErrorResponse),
              "description": "saturated: the expected wait is over the admission budget; retry after Retry-After"}}
TIMED_OUT = {504: {"model": strict(wire.ErrorResponse),
                   "description": "the computation ran out of its time limit; a retry will not help"}}
UNAUTHORIZED = {401: {"model": strict(wire.ErrorResponse),
                      "description": "API keys are set (API_KEYS) and none or an unknown one was sent"}}
NOT_FOUND = {404: {"model": strict(wire.ErrorResponse), "description": "unknown simulation id"}}
STORAGE = {507: {"model": strict(wire.ErrorResponse),
                  "description": "the job store refuses writes for want of disk space or memory (Redis MISCONF / "
                                 "OOM); the message names the cause"}}
