"""Engine inputs built from wire models, for the modules that need them before any engine work runs (the
limits price a model's kernel, the web page shows the paper's example networks). Kept apart from
service/bridge.py, which imports the limits: this module imports neither.

Everything here imports the engine lazily: the API process loads it only when a route needs it.
"""
from __future__ import annotations

from syncpin import wire


def build_model(model: wire.Model, field: str = "model"):
    """The engine's NodeModel of a wire model; a custom model whose generated code would exceed the size
    limit is an InvalidInput on ``<field>.rhs`` naming the setting MAX_KERNEL_SOURCE."""
    from engine import kernels, models
    from engine.errors import InvalidInput

    if model.name == "custom":
        m = models.custom_model(list(model.state), dict(model.params), dict(model.rhs), model.discrete,
                                periodic=None if model.periodic is None else list(model.periodic))
        try:  # before anything compiles: the size of the code the kernels would be generated from
            kernels.check_source_size(m, field=f"{field}.rhs")
        except InvalidInput as exc:
            raise InvalidInput(exc.field, f"{exc.reason}; the setting MAX_KERNEL_SOURCE raises the limit") from None
        return m
    return models.get_model(model.name, dict(model.params))


def coupling_spec(coupling, field: str = "coupling", model=None):
    """The engine's form of a wire coupling: Gamma as an ndarray (checked square, naming the row), or the
    ``{"h": {...}}`` / ``{"g": {...}}`` dict that ``engine.coupling.parse_coupling`` validates. An omitted
    coupling (None) is ``model``'s ``default_coupling`` (InvalidInput on ``field`` if it has none)."""
    import numpy as np

    from engine.errors import InvalidInput
    from engine.models import coupling_or_default

    if coupling is None:
        if model is None:
            raise InvalidInput(field, "required")
        coupling = coupling_or_default(model, None, field)
    if isinstance(coupling, dict):  # a model's default, already in the engine's form
        return coupling
    if isinstance(coupling, wire.HCoupling):
        return {"h": dict(coupling.h)}
    if isinstance(coupling, wire.GCoupling):
        return {"g": dict(coupling.g)}
    n = len(coupling)
    for i, row in enumerate(coupling):
        if len(row) != n:
            raise InvalidInput(f"{field}[{i}]", f"has {len(row)} entries: Gamma must be square ({n}x{n})")
    return np.asarray(coupling, dtype=float)


def build_coupling(model, coupling, field: str = "coupling"):
    """The engine's :class:`engine.coupling.Coupling` of a wire coupling for ``model`` (a NodeModel):
    InvalidInput naming ``field`` for a name that is not a state, G(0) != 0, a wrong size, or an H / G whose
    generated code (with the model's) would exceed the size limit, naming the setting MAX_KERNEL_SOURCE.
    ``coupling`` None (omitted) is the model's ``default_coupling``."""
    from engine.coupling import parse_coupling
    from engine.errors import InvalidInput
    from engine.kernels.codegen import check_coupling_size

    c = parse_coupling(model, coupling_spec(coupling, field, model), field)
    if c.kind != "matrix":
        try:
            check_coupling_size(model, c, field=field)
        except InvalidInput as exc:
            raise InvalidInput(exc.field, f"{exc.reason}; the setting MAX_KERNEL_SOURCE raises the limit") from None
    return c


def example_network(builder: str) -> dict:
    """The wire network (``{num_nodes, edges}``) of one of the paper's worked networks, by the name of its
    builder in ``engine.examples`` (``six_node_network``, ``nepal_network``)."""
    from engine import examples

    net = getattr(examples, builder)()
    edges = [[int(i), int(j), float(w)] for i, j, w in zip(net.sources, net.targets, net.weights)]
    return {"num_nodes": int(net.num_nodes), "edges": edges}
