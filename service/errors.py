"""The 422 body of the API, built in one place for the event loop and the engine processes:
``{"detail": [{"loc": [...field path...], "msg": reason, "type": kind}]}``. Inputs are never echoed back."""
from __future__ import annotations

import re

MAX_MSG = 300
PATTERN_TAGS = ("orbits", "subgroup", "clusters", "equitable", "factors")
UNION_TAG = re.compile(r"[\[\](),]")


def item(loc: list, msg: str, type_: str = "value_error") -> dict:
    msg = str(msg)
    if len(msg) > MAX_MSG:
        msg = msg[:MAX_MSG] + "..."
    return {"loc": [x if isinstance(x, (int, str)) else str(x) for x in loc], "msg": msg, "type": type_}


def from_pydantic(errors: list[dict], root: tuple = ()) -> list[dict]:
    """pydantic's errors (from ``ValidationError.errors()`` or FastAPI), without their ``input``."""
    out = []
    for e in errors[:50]:
        loc = list(root) + list(e.get("loc", ()))
        # The tag of the pattern union (e.g. 'subgroup') adds no information: the kind is in the body; nor do
        # the tags pydantic gives the members of other unions ('list[int]', 'function-after[check(), float]'),
        # which no field or parameter name (an identifier) looks like.
        loc = [x for i, x in enumerate(loc) if not (x in PATTERN_TAGS and i > 0 and loc[i - 1] == "pattern")
               and not (isinstance(x, str) and UNION_TAG.search(x))]
        msg = e.get("msg", "invalid")
        if e.get("type") == "json_invalid":
            msg = "the body is not valid JSON"
        out.append(item(loc, msg, e.get("type", "value_error")))
    return out


def field_loc(field: str, root: str = "body") -> list:
    """``network.edges[3]`` -> ['body', 'network', 'edges', 3]."""
    loc: list = [root]
    for part in re.split(r"\.(?![^\[]*\])", field or ""):
        m = re.match(r"^([^\[]*)((?:\[\d+\])*)$", part)
        if not m:
            loc.append(part)
            continue
        if m.group(1):
            loc.append(m.group(1))
        loc.extend(int(i) for i in re.findall(r"\[(\d+)\]", m.group(2)))
    return loc
