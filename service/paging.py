"""Page cursors of list endpoints (``POST /v1/patterns``): opaque to clients, an offset to the engine.

A cursor is the url-safe base64 of ``p1:<offset>`` without padding. Clients pass ``next_cursor`` back
unchanged; anything else is a 422 on the cursor field, never a page from somewhere else.
"""
from __future__ import annotations

import base64

from engine.errors import InvalidInput

#: Offsets are decimal strings of at most this many digits (far beyond any catalogue's length).
MAX_OFFSET_DIGITS = 18


def encode_cursor(offset: int | None) -> str | None:
    """The cursor of the page that starts at ``offset`` (None: there is no next page)."""
    if offset is None:
        return None
    return base64.urlsafe_b64encode(f"p1:{offset}".encode()).decode().rstrip("=")


def decode_cursor(cursor: str | None, *, field: str = "cursor") -> int:
    """The offset a cursor from :func:`encode_cursor` stands for (0 for no cursor: the first page)."""
    if cursor is None:
        return 0
    try:
        text = base64.urlsafe_b64decode(cursor + "=" * (-len(cursor) % 4)).decode()
        tag, _, offset = text.partition(":")
        if tag != "p1" or not offset.isdigit() or len(offset) > MAX_OFFSET_DIGITS:
            raise ValueError
        return int(offset)
    except (ValueError, UnicodeDecodeError):
        raise InvalidInput(field, "not a cursor returned by a previous page (pass next_cursor unchanged)") from None
