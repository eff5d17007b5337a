"""Strict server-side variants of the wire response models, derived from ``syncpin.wire`` (the one copy).

The SDK's response models ignore unknown keys, so that an old client keeps working against a newer
service. The service must not rely on that: a response it builds with a mistyped key would lose the field
silently. ``strict(wire.X)`` is ``wire.X`` with ``extra="forbid"``, applied to every nested response model
as well, built from the wire model's own fields (validators and defaults are inherited), so there is
nothing to keep in sync by hand. The class keeps its wire name, so the OpenAPI document names it alike.
"""
from __future__ import annotations

import types
import typing
from functools import lru_cache
from typing import Annotated, Any, Union

from pydantic import BaseModel, ConfigDict
from syncpin import wire

_RESPONSE = wire._Response


@lru_cache(maxsize=None)
def strict(model: type[BaseModel]) -> type[BaseModel]:
    """``model`` with ``extra="forbid"`` on itself and on every response model nested in its fields."""
    if not (isinstance(model, type) and issubclass(model, BaseModel)):
        raise TypeError(f"{model!r} is not a pydantic model")
    if not issubclass(model, _RESPONSE):
        return model  # request models are strict already
    annotations: dict[str, Any] = {}
    namespace: dict[str, Any] = {
        "model_config": ConfigDict(**{**model.model_config, "extra": "forbid"}),
        "__module__": __name__, "__qualname__": model.__qualname__, "__doc__": model.__doc__,
    }
    for name, info in model.model_fields.items():
        ann = _substitute(info.annotation)
        if ann is not info.annotation:
            annotations[name] = ann
            namespace[name] = info  # the same default, description and constraints
    namespace["__annotations__"] = annotations
    return type(model.__name__, (model,), namespace)


def _substitute(tp: Any) -> Any:
    """``tp`` with every response model in it replaced by its strict variant (``tp`` itself if none)."""
    if isinstance(tp, type) and issubclass(tp, _RESPONSE):
        return strict(tp)
    origin = typing.get_origin(tp)
    if origin is None:
        return tp
    args = typing.get_args(tp)
    if origin is Annotated:
        inner = _substitute(args[0])
        return tp if inner is args[0] else Annotated[(inner, *args[1:])]
    new = tuple(_substitute(a) for a in args)
    if all(n is a for n, a in zip(new, args)):
        return tp
    if origin in (Union, types.UnionType):
        return Union[new]
    if origin is typing.Literal:
        return tp
    return origin[new if len(new) > 1 else new[0]]


def validated(model: type[BaseModel], data: Any) -> dict:
    """``data`` checked against the strict variant of ``model``, as JSON-ready types."""
    return strict(model).model_validate(data).model_dump(mode="json")
