"""Limits of requests (from settings), checked after parsing and before any engine work is queued.

Each violation is a 422 naming the field and the setting that raises it, with the limit and the size found,
never the input itself. Simulations and MSFs are limited by what they cost, through the engine's own cost
model (``engine.cost``: the step rule the engine will use, steps per run, node-steps per job and an estimated
time), so that every refusal the engine would make later in a job is made here, at submission.
"""
from __future__ import annotations

import math

from syncpin import wire

from service.settings import Settings

#: A single run streams about this many ``sample`` events when the request gives no ``sample_every``.
DEFAULT_SAMPLES = 500


class LimitExceeded(Exception):
    def __init__(self, loc: list, msg: str):
        super().__init__(msg)
        self.loc = loc
        self.msg = msg


def _setting(name: str) -> str:
    return f"(setting {name.upper()} raises it)"


def _network(net: wire.Network, s: Settings, max_nodes: int, loc: list) -> int:
    if net.adjacency is not None:
        n = len(net.adjacency)
        if n > max_nodes:
            raise LimitExceeded(loc + ["adjacency"], f"{n} nodes exceeds the limit of {max_nodes} "
                                                     f"{_setting('max_nodes')}")
        for i, row in enumerate(net.adjacency):
            if len(row) != n:
                raise LimitExceeded(loc + ["adjacency", i], f"row {i} has {len(row)} entries, expected {n} "
                                                           "(the adjacency must be square)")
        return n
    n = net.num_nodes or 0
    if n > max_nodes:
        raise LimitExceeded(loc + ["num_nodes"], f"{n} nodes exceeds the limit of {max_nodes} {_setting('max_nodes')}")
    m = len(net.edges or [])
    if m > s.max_edges:
        raise LimitExceeded(loc + ["edges"], f"{m} edges exceeds the limit of {s.max_edges} {_setting('max_edges')}")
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
    if pattern.kind == "factors":
        total = sum(len(c) for choice in pattern.choice for c in choice.clusters)
        if total > max(n, 1):
            raise LimitExceeded(loc + ["choice"], f"the chosen clusters list {total} node ids for {n} nodes")


def _model(model: wire.Model | None, s: Settings, loc: list) -> None:
    if model is None or model.rhs is None:
        return
    for name, text in model.rhs.items():
        if len(text) > s.max_expression_chars:
            raise LimitExceeded(loc + ["rhs", name], f"{len(text)} characters exceeds the limit of "
                                                     f"{s.max_expression_chars} {_setting('max_expression_chars')}")


def _msf_cost(model: wire.Model, num_points: int, t_transient: float, t_measure: float, s: Settings,
              loc: list) -> None:
    """The MSF of eq. (10) priced by ``engine.cost.msf_cost``: its estimated time within MAX_MSF_SECONDS."""
    from engine import cost
    from engine.errors import InvalidInput

    from service.bridge import build_model

    if num_points > s.max_msf_points:
        raise LimitExceeded(loc + ["num_points"], f"{num_points} exceeds the limit of {s.max_msf_points} "
                                                  f"{_setting('max_msf_points')}")
    node_model = build_model(model)  # a bad model is the request's own 422 (InvalidInput naming it)
    c = cost.msf_cost(node_model, num_points=num_points, t_transient=t_transient, t_measure=t_measure,
                      max_lane_steps=math.inf)
    seconds = c.seconds * s.cost_factor
    if seconds > s.max_msf_seconds:
        raise LimitExceeded(loc + ["t_measure"], f"(num_points + {cost.msf_refine_lanes()} refinement lanes) x "
                                                 f"{c.steps} steps of dt = {c.dt:g} = {c.node_steps:.3g} lane-steps, "
                                                 f"about {seconds:.3g} s, exceeds the limit of {s.max_msf_seconds:g} s "
                                                 f"{_setting('max_msf_seconds')}")
    try:  # the engine's own ceiling, beyond any setting
        cost.msf_cost(node_model, num_points=num_points, t_transient=t_transient, t_measure=t_measure)
    except InvalidInput as exc:
        raise LimitExceeded(loc + [exc.field], exc.reason + " (fixed in engine.cost.MAX_MSF_LANE_STEPS)") from None


def _stability(st: wire.Stability | None, s: Settings, loc: list) -> None:
    if st is None or st.model is None:
        return
    from engine.errors import InvalidInput

    _model(st.model, s, loc + ["model"])
    try:
        # bridge.run_msf_engine's defaults: 81 points, 100 + 1000 time units
        _msf_cost(st.model, 81, 100.0, 1000.0, s, loc + ["model"])
    except InvalidInput:
        return  # a bad stability model is reported under its own field when the stability is built


def check_analysis(req: wire.AnalysisRequest, s: Settings) -> None:
    n = _network(req.network, s, s.max_nodes, ["body", "network"])
    _pattern(req.pattern, n, s, ["body", "pattern"])
    _stability(req.stability, s, ["body", "stability"])


def check_msf(req: wire.MSFRequest, s: Settings) -> None:
    _model(req.model, s, ["body", "model"])
    _msf_cost(req.model, req.num_points, req.t_transient, req.t_measure, s, ["body"])


def sample_every(req: wire.SimulationRequest, discrete: bool) -> float:
    """The sampling interval of a single run: the request's, else about DEFAULT_SAMPLES samples (a map samples
    whole iterations)."""
    every = req.sample_every or (req.t_transient + req.t_measure) / DEFAULT_SAMPLES
    return max(1.0, float(round(every))) if discrete else every


def _seeds(count: int, s: Settings, loc: list) -> None:
    if count > s.max_seeds:
        raise LimitExceeded(loc, f"{count} seeds exceeds the limit of {s.max_seeds} {_setting('max_seeds')}")


def check_thresholds(req: wire.ThresholdsRequest, s: Settings) -> None:
    """Sizes of a thresholds request (before the engine builds its inputs)."""
    loc = ["body"]
    n = _network(req.network, s, s.max_nodes, loc + ["network"])
    _pattern(req.pattern, n, s, loc + ["pattern"])
    _model(req.model, s, loc + ["model"])
    _stability(req.stability, s, loc + ["stability"])


def check_thresholds_cost(req: wire.ThresholdsRequest, s: Settings, network, model) -> None:
    """Trajectory thresholds integrate about 4N nodes (controllers, quotient, every block twice, the bursts)
    over ``engine.trajectory.GRID`` eta lanes in their first pass, once per seed, then about 2N (controllers,
    quotient, bursts) over ``lock_transient + t_measure``: priced like simulations of those sizes at the
    model's step (the time limit, settings.thresholds_timeout, bounds the refinement rounds; the uncontrolled
    run, about 2N nodes in one lane, is within the rounding of the first pass)."""
    from engine.trajectory import GRID, LOCK_TRANSIENT, seed_tuple  # runs in the engine pool (bridge.thresholds)

    nseeds = len(seed_tuple(req.seed_list()))  # the seeds that run: the request's, else the engine's default
    _seeds(nseeds, s, ["body", "seeds"])
    loc = ["body", "t_measure"]
    steps = (req.t_transient + req.t_measure) / (1.0 if model.discrete else model.dt)
    if steps > s.max_steps:
        raise LimitExceeded(loc, f"(t_transient + t_measure) / dt = {steps:.3g} steps of dt = {model.dt:g} "
                                 f"exceeds the limit of {s.max_steps} {_setting('max_steps')}")
    lock_transient = LOCK_TRANSIENT * req.t_transient if req.lock_transient is None else req.lock_transient
    lock_steps = ((lock_transient + req.t_measure) / (1.0 if model.discrete else model.dt)
                  if lock_transient > req.t_transient else 0.0)
    if lock_steps > s.max_steps:
        raise LimitExceeded(["body", "lock_transient"], f"(lock_transient + t_measure) / dt = {lock_steps:.3g} "
                            f"steps of dt = {model.dt:g} exceeds the limit of {s.max_steps} {_setting('max_steps')}")
    work = network.num_nodes * (4 * steps + 2 * lock_steps) * GRID * nseeds
    if work > s.max_sim_node_steps:
        raise LimitExceeded(loc, f"about {network.num_nodes} nodes x (4 x {steps:.3g} + 2 x {lock_steps:.3g} "
                                 f"steps) x {GRID} eta lanes x {nseeds} seeds = "
                                 f"{work:.3g} node-steps exceeds the limit of {s.max_sim_node_steps:.3g} "
                                 f"{_setting('max_sim_node_steps')}")


def check_simulation(req: wire.SimulationRequest, s: Settings) -> None:
    """What can be checked before the engine builds the inputs: sizes of the request itself."""
    loc = ["body"]
    n = _network(req.network, s, s.max_nodes, loc + ["network"])
    _pattern(req.pattern, n, s, loc + ["pattern"])
    _model(req.model, s, loc + ["model"])
    _stability(req.stability, s, loc + ["stability"])
    if req.sweep is not None and len(req.sweep.values) > s.max_sweep_points:
        raise LimitExceeded(loc + ["sweep", "values"], f"{len(req.sweep.values)} values exceeds the limit of "
                                                       f"{s.max_sweep_points} {_setting('max_sweep_points')}")
    if req.seeds is not None:
        _seeds(len(req.seeds), s, loc + ["seeds"])


def _coupling_loc(req: wire.SimulationRequest) -> list:
    """The field whose size set the step: the swept values, or eta, or epsilon."""
    if req.sweep is not None:
        return ["body", "sweep", "values"]
    return ["body", "control", "eta"] if req.control is not None else ["body", "epsilon"]


def check_simulation_cost(req: wire.SimulationRequest, s: Settings, network, pattern, model, coupling) -> dict:
    """Price the job with ``engine.cost`` (the step rule the worker's engine will use, on these very inputs)
    and refuse it beyond MAX_STEPS, MAX_SAMPLES, MAX_SIM_NODE_STEPS or MAX_JOB_SECONDS. Returns the cost."""
    from engine import cost

    eta = req.control.largest() if req.control is not None else None
    parameter = req.sweep.parameter if req.sweep is not None else None
    values = req.sweep.values if req.sweep is not None else None
    dt = req.dt if req.dt is not None else cost.simulation_step(
        network, pattern, model, coupling, epsilon=req.epsilon, eta=eta, parameter=parameter, values=values)
    # a step shrunk below the model's own by the coupling is the swept value's (or eta's) doing
    loc = ["body", "dt"] if req.dt is not None else (
        _coupling_loc(req) if dt < model.dt and not model.discrete else ["body", "t_measure"])
    why = "" if req.dt is not None or loc[-1] == "t_measure" else (
        " (the engine's step rule dt = min(model.dt, 2/(eps (2 d_max + eta) ||Gamma||)) at the largest value)")
    steps = (req.t_transient + req.t_measure) / dt
    if not steps <= s.max_steps:
        shown = f"{steps:.3g}" if math.isfinite(steps) else "too many"
        raise LimitExceeded(loc, f"(t_transient + t_measure) / dt = {shown} RK4 steps of dt = {dt:.3g}{why} "
                                 f"exceeds the limit of {s.max_steps} per run {_setting('max_steps')}")
    if parameter is None:
        if req.sample_every is not None and req.sample_every < dt:
            raise LimitExceeded(["body", "sample_every"], f"must be at least the step dt = {dt:.3g} that this run "
                                                          "takes (a sample is taken between steps)")
        spp = max(1, round(sample_every(req, model.discrete) / dt))
        if steps / spp > s.max_samples:
            raise LimitExceeded(["body", "sample_every"], f"{steps / spp:.3g} samples exceeds the limit of "
                                                          f"{s.max_samples} per run {_setting('max_samples')}")
    c = cost.simulation_cost(network, pattern, model, coupling, epsilon=req.epsilon, eta=eta, parameter=parameter,
                             values=values, seeds=len(req.seed_list()), t_transient=req.t_transient,
                             t_measure=req.t_measure, dt=dt,
                             sample_every=sample_every(req, model.discrete) if parameter is None else None,
                             max_steps=s.max_steps, max_samples=s.max_samples)
    size = (f"{c.units} nodes and controllers x {c.steps} steps of dt = {c.dt:.3g}{why} x {c.runs} runs "
            "(sweep values x seeds)")
    if c.node_steps > s.max_sim_node_steps:
        raise LimitExceeded(loc, f"{size} = {c.node_steps:.3g} node-steps exceeds the limit of "
                                 f"{s.max_sim_node_steps:.3g} {_setting('max_sim_node_steps')}")
    seconds = c.seconds * s.cost_factor
    if seconds > s.max_job_seconds:
        raise LimitExceeded(loc, f"{size}: about {seconds:.3g} s of one core exceeds the limit of "
                                 f"{s.max_job_seconds:g} s {_setting('max_job_seconds')}")
    return {"dt": c.dt, "node_steps": c.node_steps, "seconds": seconds}


def check_patterns(req: wire.PatternsRequest, s: Settings) -> None:
    _network(req.network, s, s.max_nodes, ["body", "network"])
    _stability(req.stability, s, ["body", "stability"])
