"""Limits of requests (from settings), checked after parsing and before any engine work is queued.

Each violation is a 422 naming the field and the setting that raises it, with the limit and the size found,
never the input itself. Simulations and MSFs are limited by what they cost, through the engine's own cost
model (``engine.cost``: the step rule the engine will use, steps per run, node-steps per job and an estimated
time), so that every refusal the engine would make later in a job is made here, at submission.
"""
from __future__ import annotations

import dataclasses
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

    from service.inputs import build_model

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
    """Sizes of a thresholds request (before the engine builds its inputs), and the price of the MSF that
    stands in for a stability the request does not give."""
    loc = ["body"]
    n = _network(req.network, s, s.max_nodes, loc + ["network"])
    _pattern(req.pattern, n, s, loc + ["pattern"])
    _model(req.model, s, loc + ["model"])
    _stability(req.stability, s, loc + ["stability"])
    if req.stability is None:  # bridge.thresholds runs the MSF of model and coupling (bridge.run_msf_engine)
        _msf_cost(req.model, 81, 100.0, 1000.0, s, loc + ["model"])


def check_thresholds_cost(req: wire.ThresholdsRequest, s: Settings, network, pattern, model, gamma,
                          eta_max: float, default: str = "") -> None:
    """Price ``engine.trajectory.trajectory_thresholds`` with ``engine.cost.thresholds_cost`` at this eta_max
    (the request's, or ``default`` says how it was derived) and refuse it beyond MAX_STEPS,
    MAX_SIM_NODE_STEPS or THRESHOLDS_TIMEOUT, naming the field that set the price: eta_max or epsilon when
    they shrank the step, else t_measure. The first pass (GRID etas) and one refined bracket per round
    (REFINE etas) are priced, once per seed; further brackets are bounded by THRESHOLDS_TIMEOUT."""
    from engine import cost
    from engine.trajectory import GRID, LOCK_TRANSIENT, REFINE, seed_tuple  # runs in the engine pool (bridge.thresholds)

    nseeds = len(seed_tuple(req.seed_list()))  # the seeds that run: the request's, else the engine's default
    _seeds(nseeds, s, ["body", "seeds"])
    dt = cost.thresholds_step(network, model, gamma, epsilon=req.epsilon, eta_max=eta_max)
    d = 2.0 * cost.max_degree(network)
    if model.discrete or dt >= model.dt:
        loc, why = ["body", "t_measure"], ""
    else:
        loc = ["body", "eta_max" if eta_max >= d else "epsilon"]
        why = (f" (the step rule dt = min(model.dt, 2/(eps (2 d_max + eta_max) ||Gamma||)) at epsilon = "
               f"{req.epsilon:g}, eta_max = {eta_max:g}{default})")
    steps = (req.t_transient + req.t_measure) / dt
    if not steps <= s.max_steps:
        shown = f"{steps:.3g}" if math.isfinite(steps) else "too many"
        raise LimitExceeded(loc, f"(t_transient + t_measure) / dt = {shown} steps of dt = {dt:.3g}{why} exceeds "
                                 f"the limit of {s.max_steps} {_setting('max_steps')}")
    lanes = GRID + 2 * REFINE  # trajectory_thresholds' default two rounds
    c = cost.thresholds_cost(network, pattern, model, gamma, epsilon=req.epsilon, eta_max=eta_max,
                             t_transient=req.t_transient, t_measure=req.t_measure, seeds=nseeds, lanes=lanes,
                             max_steps=s.max_steps)
    size = (f"3 x {network.num_nodes} nodes x {c.steps} steps of dt = "
            f"{c.dt:.3g}{why} x {lanes} eta lanes x {nseeds} seeds")
    # The stability boundary's locks are read in a second run of the controllers, the quotient and the
    # bursts after lock_transient (engine.trajectory), over the first pass' lanes: priced at the same rows.
    lock_transient = LOCK_TRANSIENT * req.t_transient if req.lock_transient is None else req.lock_transient
    if lock_transient > req.t_transient:
        lock_steps = (lock_transient + req.t_measure) / c.dt
        if not lock_steps <= s.max_steps:
            shown = f"{lock_steps:.3g}" if math.isfinite(lock_steps) else "too many"
            raise LimitExceeded(["body", "lock_transient"], f"(lock_transient + t_measure) / dt = {shown} steps of "
                                f"dt = {c.dt:.3g}{why} exceeds the limit of {s.max_steps} {_setting('max_steps')}")
        lock = cost.thresholds_cost(network, pattern, model, gamma, epsilon=req.epsilon, eta_max=eta_max,
                                    t_transient=lock_transient, t_measure=req.t_measure, seeds=nseeds,
                                    lanes=GRID, max_steps=s.max_steps)
        c = dataclasses.replace(c, node_steps=c.node_steps + lock.node_steps, seconds=c.seconds + lock.seconds)
        size += f", then {lock.steps} steps x {GRID} lanes x {nseeds} seeds to lock_transient {lock_transient:g}"
    _within(c, size, loc, s, s.thresholds_timeout, "thresholds_timeout")


def _within(c, size: str, loc: list, s: Settings, max_seconds: float, setting: str) -> float:
    """Refuse a job priced by ``engine.cost`` (``c``, described by ``size``) beyond MAX_SIM_NODE_STEPS, or
    beyond ``max_seconds`` (the setting ``setting``) of estimated time on this machine; returns that time."""
    if c.node_steps > s.max_sim_node_steps:
        raise LimitExceeded(loc, f"{size} = {c.node_steps:.3g} node-steps exceeds the limit of "
                                 f"{s.max_sim_node_steps:.3g} {_setting('max_sim_node_steps')}")
    seconds = c.seconds * s.cost_factor
    if seconds > max_seconds:
        raise LimitExceeded(loc, f"{size}: about {seconds:.3g} s of one core exceeds the limit of "
                                 f"{max_seconds:g} s {_setting(setting)}")
    return seconds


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
        spp = max(1, round(min(sample_every(req, model.discrete) / dt, steps)))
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
    seconds = _within(c, size, loc, s, s.max_job_seconds, "max_job_seconds")
    return {"dt": c.dt, "node_steps": c.node_steps, "seconds": seconds}


def check_patterns(req: wire.PatternsRequest, s: Settings) -> None:
    _network(req.network, s, s.max_nodes, ["body", "network"])
    _stability(req.stability, s, ["body", "stability"])


def check_pattern_page(req: wire.PatternsRequest, s: Settings, num_factors: int, listed: int | None = None) -> None:
    """A page of ``limit`` patterns for each listed factor (``listed``: those the filter keeps, else
    ``factors``, else all ``num_factors``) holds at most MAX_PATTERN_ENTRIES patterns."""
    if listed is None:
        listed = len(req.factors) if req.factors is not None else num_factors
    entries = req.limit * listed
    if entries > s.max_pattern_entries:
        raise LimitExceeded(["body", "limit"], f"{req.limit} patterns x {listed} factors = {entries} exceeds the "
                                               f"limit of {s.max_pattern_entries} per page: lower limit or list "
                                               f"fewer factors {_setting('max_pattern_entries')}")
