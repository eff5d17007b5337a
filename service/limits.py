"""Size limits of requests (from settings), checked after parsing and before any engine work.

Each violation is a 422 naming the field, with the limit and the size found, never the input itself.
"""
from __future__ import annotations

from syncpin import wire

from service.settings import Settings


class LimitExceeded(Exception):
    def __init__(self, loc: list, msg: str):
        super().__init__(msg)
        self.loc = loc
        self.msg = msg


def _network(net: wire.Network, s: Settings, max_nodes: int, loc: list) -> int:
    if net.adjacency is not None:
        n = len(net.adjacency)
        if n > max_nodes:
            raise LimitExceeded(loc + ["adjacency"], f"{n} nodes exceeds the limit of {max_nodes}")
        for i, row in enumerate(net.adjacency):
            if len(row) != n:
                raise LimitExceeded(loc + ["adjacency", i], f"row {i} has {len(row)} entries, expected {n} "
                                                           "(the adjacency must be square)")
        return n
    n = net.num_nodes or 0
    if n > max_nodes:
        raise LimitExceeded(loc + ["num_nodes"], f"{n} nodes exceeds the limit of {max_nodes}")
    m = len(net.edges or [])
    if m > s.max_edges:
        raise LimitExceeded(loc + ["edges"], f"{m} edges exceeds the limit of {s.max_edges}")
    return n


def _pattern(pattern, n: int, s: Settings, loc: list) -> None:
    if pattern is None:
        return
    if pattern.kind == "subgroup":
        total = sum(len(g) for g in pattern.generators)
        if total > 64 * max(n, 1):
            raise LimitExceeded(loc + ["generators"], f"{len(pattern.generators)} generators is more than "
                                                      "64 of the network's size")
    if pattern.kind == "clusters":
        total = sum(len(c) for c in pattern.clusters)
        if total > max(n, 1):
            raise LimitExceeded(loc + ["clusters"], f"the clusters list {total} node ids for {n} nodes")


def _model(model: wire.Model | None, s: Settings, loc: list) -> None:
    if model is None or model.rhs is None:
        return
    for name, text in model.rhs.items():
        if len(text) > s.max_expression_chars:
            raise LimitExceeded(loc + ["rhs", name], f"{len(text)} characters exceeds the limit of "
                                                     f"{s.max_expression_chars}")


def _msf_budget(num_points: int, t_transient: float, t_measure: float, s: Settings, loc: list) -> None:
    if num_points > s.max_msf_points:
        raise LimitExceeded(loc + ["num_points"], f"{num_points} exceeds the limit of {s.max_msf_points}")
    budget = num_points * (t_transient + t_measure)
    if budget > s.max_msf_time:
        raise LimitExceeded(loc + ["t_measure"], f"num_points x (t_transient + t_measure) = {budget:g} exceeds "
                                                 f"the limit of {s.max_msf_time:g}")


def _stability(st: wire.Stability | None, s: Settings, loc: list) -> None:
    if st is None or st.model is None:
        return
    _model(st.model, s, loc + ["model"])
    _msf_budget(81, 100.0, 1000.0, s, loc)


def check_analysis(req: wire.AnalysisRequest, s: Settings) -> None:
    n = _network(req.network, s, s.max_nodes, ["body", "network"])
    _pattern(req.pattern, n, s, ["body", "pattern"])
    _stability(req.stability, s, ["body", "stability"])


def check_msf(req: wire.MSFRequest, s: Settings) -> None:
    _model(req.model, s, ["body", "model"])
    _msf_budget(req.num_points, req.t_transient, req.t_measure, s, ["body"])


def effective_dt(req: wire.SimulationRequest, s: Settings) -> float:
    if req.dt is not None:
        return req.dt
    return 1.0 if (req.model.discrete or req.model.name == "logistic") else s.default_dt


def check_thresholds(req: wire.ThresholdsRequest, s: Settings) -> None:
    """Trajectory thresholds integrate about 2N + M nodes over a few dozen eta lanes: the simulation limits
    on nodes and steps apply; the time limit (settings.thresholds_timeout) bounds the rest."""
    loc = ["body"]
    n = _network(req.network, s, s.max_sim_nodes, loc + ["network"])
    _pattern(req.pattern, n, s, loc + ["pattern"])
    _model(req.model, s, loc + ["model"])
    _stability(req.stability, s, loc + ["stability"])
    dt = 1.0 if (req.model.discrete or req.model.name == "logistic") else s.default_dt
    steps = (req.t_transient + req.t_measure) / dt
    if steps > s.max_steps:
        raise LimitExceeded(loc + ["t_measure"], f"(t_transient + t_measure) / dt = {steps:.3g} steps exceeds "
                                                 f"the limit of {s.max_steps} (settings.max_steps)")


def check_simulation(req: wire.SimulationRequest, s: Settings) -> None:
    loc = ["body"]
    n = _network(req.network, s, s.max_sim_nodes, loc + ["network"])
    _pattern(req.pattern, n, s, loc + ["pattern"])
    _model(req.model, s, loc + ["model"])
    _stability(req.stability, s, loc + ["stability"])
    dt = effective_dt(req, s)
    steps = (req.t_transient + req.t_measure) / dt
    if steps > s.max_steps:
        raise LimitExceeded(loc + ["t_measure"], f"(t_transient + t_measure) / dt = {steps:.3g} steps exceeds "
                                                 f"the limit of {s.max_steps}")
    if req.sample_every is not None:
        if req.sample_every < dt:
            raise LimitExceeded(loc + ["sample_every"], f"must be at least dt = {dt:g}")
        samples = req.t_measure / req.sample_every
        if samples > s.max_samples:
            raise LimitExceeded(loc + ["sample_every"], f"t_measure / sample_every = {samples:.3g} samples "
                                                        f"exceeds the limit of {s.max_samples}")
    points = 1
    if req.sweep is not None:
        points = len(req.sweep.values)
        if points > s.max_sweep_points:
            raise LimitExceeded(loc + ["sweep", "values"], f"{points} values exceeds the limit of "
                                                           f"{s.max_sweep_points}")
    work = n * steps * points
    if work > s.max_sim_node_steps:
        raise LimitExceeded(loc + ["t_measure"], f"nodes x steps x sweep points = {work:.3g} exceeds the "
                                                 f"limit of {s.max_sim_node_steps:.3g}")
