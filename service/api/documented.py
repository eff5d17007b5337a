"""The documented error answers shared by the routers (OpenAPI ``responses``)."""
from __future__ import annotations

from syncpin import wire

from service.responses import strict

INVALID = {
    422: {"model": strict(wire.ValidationErrorResponse), "description": "invalid input: each item names the field"},
    413: {"model": strict(wire.ErrorResponse), "description": "body too large"},
}
BUSY = {503: {"model": strict(wire.ErrorResponse), "description": "busy or time limit reached; see Retry-After"}}
NOT_FOUND = {404: {"model": strict(wire.ErrorResponse), "description": "unknown simulation id"}}
