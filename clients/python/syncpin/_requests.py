"""Request bodies of the v1 API, built from friendly arguments and checked against the wire models.

The shortcuts accepted here only spell the wire fields of :mod:`syncpin.wire` more briefly; the body sent is
always the wire form, validated by the same pydantic models the service uses (:mod:`syncpin.wire`), so a
malformed argument fails here with the field named instead of a round trip.
"""

from __future__ import annotations

import re
from typing import Any, Iterable, Mapping, Sequence

import pydantic

from . import wire
from ._network import to_wire_network
from .errors import InvalidInput

# The usual state names of the built-in models, for coupling strings such as "x->y" when the model
# catalogue (GET /v1/models) has not been consulted.
_DEFAULT_STATE = ("x", "y", "z", "w", "u", "v")


def jsonable(value: Any) -> Any:
    """Plain JSON types from numpy scalars/arrays, tuples and pydantic models (nothing imported)."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        return float(value)
    if isinstance(value, pydantic.BaseModel):
        return value.model_dump(mode="json", exclude_unset=True)
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if hasattr(value, "tolist") and not isinstance(value, (list, tuple)):
        return jsonable(value.tolist())
    if hasattr(value, "item") and not isinstance(value, (list, tuple)):
        return jsonable(value.item())
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    return value


#: The pattern kinds without fields, which a bare string names (``"orbits"``, ``"equitable"``).
BARE_PATTERN_KINDS = tuple(kind for kind, model in wire.PATTERN_MODELS.items() if set(model.model_fields) == {"kind"})


def pattern_body(pattern: Any) -> dict[str, Any] | None:
    """A kind without fields (``"orbits"``, ``"equitable"``: :data:`BARE_PATTERN_KINDS`), a list of clusters,
    ``{"kind": ...}`` or a wire model -> wire pattern."""
    if pattern is None:
        return None
    if isinstance(pattern, str):
        kind = pattern.strip().lower()
        if kind not in BARE_PATTERN_KINDS:
            named = ", ".join(repr(k) for k in BARE_PATTERN_KINDS)
            raise InvalidInput("pattern", f"unknown pattern {pattern!r}: {named}, a list of clusters or a "
                                          "{'kind': ...} dict")
        return {"kind": kind}
    if isinstance(pattern, pydantic.BaseModel):
        return pattern.model_dump(mode="json")
    if isinstance(pattern, Mapping):
        return jsonable(pattern)
    if hasattr(pattern, "tolist"):  # a numpy array of clusters (equal sizes)
        pattern = pattern.tolist()
    if isinstance(pattern, (list, tuple)):
        return {"kind": "clusters", "clusters": jsonable(list(pattern))}
    raise InvalidInput("pattern", f"cannot build a pattern from {type(pattern).__name__}")


def stability_body(stability: Any) -> dict[str, Any] | None:
    """A number (σ_c), ``{"sigma_c"|"intervals"|"model"...}`` or a wire model -> wire stability."""
    if stability is None:
        return None
    if isinstance(stability, bool):
        raise InvalidInput("stability", "expected sigma_c (a number) or a stability dict")
    if isinstance(stability, (int, float)) or (hasattr(stability, "item") and not hasattr(stability, "__len__")):
        return {"sigma_c": float(stability)}
    if isinstance(stability, (pydantic.BaseModel, Mapping)):
        return jsonable(stability)
    raise InvalidInput("stability", f"cannot build a stability from {type(stability).__name__}")


def model_body(model: Any) -> dict[str, Any]:
    """``"lorenz"``, ``{"name": ..., "params": ...}`` or a wire model -> wire model."""
    if isinstance(model, str):
        return {"name": model}
    if isinstance(model, (pydantic.BaseModel, Mapping)):
        return jsonable(model)
    raise InvalidInput("model", f"cannot build a node model from {type(model).__name__}")


_ARROW = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*|\d+)\s*->\s*([A-Za-z_][A-Za-z0-9_]*|\d+)\s*$")


def parse_coupling(spec: str, state: Sequence[str] | None = None, *, field: str = "coupling") -> list[list[float]]:
    """Γ from a coupling string: ``"x->y"`` (the paper's x→y: component x of the sender drives y of the
    receiver, Γ[1][0] = 1), ``"x"`` (x→x), several terms separated by commas, or component indices
    ``"0->1"``. ``state`` names the model's components (default x, y, z).
    """
    names = list(state) if state else list(_DEFAULT_STATE[:3])
    terms = [t for t in re.split(r"[,;]", spec) if t.strip()]
    if not terms:
        raise InvalidInput(field, "empty coupling")
    pairs = []

    def index(token: str) -> int:
        if token.isdigit():
            k = int(token)
        elif token in names:
            k = names.index(token)
        else:
            raise InvalidInput(field, f"unknown state component {token!r}; the model's state is {names}")
        if k >= len(names):
            raise InvalidInput(field, f"component {k} is out of range for a {len(names)}-dimensional state")
        return k

    for term in terms:
        m = _ARROW.match(term)
        if m:
            pairs.append((index(m.group(1)), index(m.group(2))))
        elif term.strip().isidentifier() or term.strip().isdigit():
            k = index(term.strip())
            pairs.append((k, k))
        else:
            raise InvalidInput(field, f"cannot read coupling term {term!r}: write 'x->y' (x drives y)")
    gamma = [[0.0] * len(names) for _ in names]
    for src, dst in pairs:
        gamma[dst][src] = 1.0
    return gamma


def coupling_body(coupling: Any, state: Sequence[str] | None = None) -> list[list[float]]:
    if isinstance(coupling, str):
        return parse_coupling(coupling, state)
    if coupling is None:
        raise InvalidInput("coupling", "a coupling matrix Γ (or a string like 'x->y') is required")
    return jsonable(coupling)


def control_body(control: Any) -> dict[str, Any] | None:
    if control is None:
        return None
    if isinstance(control, bool):
        raise InvalidInput("control", "expected {'eta': value}, a number or None")
    if isinstance(control, (int, float)):
        return {"eta": float(control)}
    if isinstance(control, (list, tuple)) or hasattr(control, "tolist"):  # one eta per cluster
        return {"eta": jsonable(control)}
    return jsonable(control)


def sweep_body(sweep: Any) -> dict[str, Any] | None:
    """``{"parameter", "values"}``, a wire model, or a pair ``("eta", values)``."""
    if sweep is None:
        return None
    if isinstance(sweep, (pydantic.BaseModel, Mapping)):
        return jsonable(sweep)
    if isinstance(sweep, (list, tuple)) and len(sweep) == 2 and isinstance(sweep[0], str):
        return {"parameter": sweep[0], "values": jsonable(list(sweep[1]))}
    raise InvalidInput("sweep", "expected {'parameter': 'eta'|'epsilon', 'values': [...]} or ('eta', values)")


def linspace(start: float, stop: float, num: int) -> list[float]:
    """``num`` evenly spaced values from start to stop inclusive (numpy-free)."""
    if num < 1:
        raise InvalidInput("sweep.values", "need at least one value")
    if num == 1:
        return [float(start)]
    step = (stop - start) / (num - 1)
    return [round(start + k * step, 12) for k in range(num)]


def _field(loc: Iterable[Any]) -> str:
    """The dotted body path of a pydantic error location, as the service's 422 names it (``wire.body_path``)."""
    return ".".join(str(p) for p in wire.body_path(loc)) or "body"


def validated(model: type[pydantic.BaseModel], body: dict[str, Any]) -> dict[str, Any]:
    """``body`` checked against its wire model, returned as given (node ids stay integers on the wire)."""
    try:
        model.model_validate(body)
    except pydantic.ValidationError as exc:
        first = exc.errors()[0]
        msg = first.get("msg", "invalid")
        more = len(exc.errors()) - 1
        raise InvalidInput(_field(first.get("loc", ())), msg + (f" (and {more} more)" if more else "")) from None
    return body


def compact(**fields: Any) -> dict[str, Any]:
    return {k: v for k, v in fields.items() if v is not None}


def analysis_request(network: Any, pattern: Any, stability: Any, epsilon: Any) -> dict[str, Any]:
    body = compact(
        network=to_wire_network(network),
        pattern=pattern_body(pattern),
        stability=stability_body(stability),
        epsilon=jsonable(epsilon),
    )
    return validated(wire.AnalysisRequest, body)


def patterns_request(network: Any, stability: Any, epsilon: Any, limit: Any, cursor: Any,
                     factors: Any, exclude: Any = None, min_cluster_size: Any = None) -> dict[str, Any]:
    body = compact(
        network=to_wire_network(network),
        stability=stability_body(stability),
        epsilon=jsonable(epsilon),
        limit=jsonable(limit),
        cursor=cursor,
        factors=jsonable(factors),
        exclude=None if exclude is None else [exclude] if isinstance(exclude, str) else list(exclude),
        min_cluster_size=jsonable(min_cluster_size),
    )
    return validated(wire.PatternsRequest, body)


def msf_request(model: Any, coupling: Any, state: Sequence[str] | None, **options: Any) -> dict[str, Any]:
    body = compact(model=model_body(model), coupling=coupling_body(coupling, state),
                   **{k: jsonable(v) for k, v in options.items()})
    return validated(wire.MSFRequest, body)


def _dynamics_body(network: Any, model: Any, coupling: Any, epsilon: Any, pattern: Any, stability: Any,
                   state: Sequence[str] | None, options: dict[str, Any]) -> dict[str, Any]:
    """The fields a simulation and a thresholds request share: the network, its pattern and the dynamics."""
    return compact(
        network=to_wire_network(network),
        pattern=pattern_body(pattern),
        model=model_body(model),
        coupling=coupling_body(coupling, state),
        epsilon=jsonable(epsilon),
        stability=stability_body(stability),
        **{k: jsonable(v) for k, v in options.items()},
    )


def simulation_request(network: Any, model: Any, coupling: Any, epsilon: Any, *, pattern: Any, control: Any,
                       sweep: Any, stability: Any, state: Sequence[str] | None, **options: Any) -> dict[str, Any]:
    body = _dynamics_body(network, model, coupling, epsilon, pattern, stability, state, options)
    sweep = sweep_body(sweep)
    if sweep is not None:
        body["sweep"] = sweep
    # control=None on the wire means "uncontrolled", which is also the default: send it only when given.
    ctl = control_body(control)
    if ctl is not None:
        body["control"] = ctl
    return validated(wire.SimulationRequest, body)


def thresholds_request(network: Any, model: Any, coupling: Any, epsilon: Any, *, pattern: Any, stability: Any,
                       state: Sequence[str] | None, **options: Any) -> dict[str, Any]:
    return validated(wire.ThresholdsRequest,
                     _dynamics_body(network, model, coupling, epsilon, pattern, stability, state, options))
