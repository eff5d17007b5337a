"""What a simulation (eqs. 3-4) or a master stability function (eq. 10) costs, from the engine's own step rule.

One cost model for the engine and the service: ``engine.simulate`` takes its RK4 step, its step count and
its refusals from here, and the service's submission limits call the same functions on the same inputs, so
a job that was accepted is never refused later by the engine, and no number is kept in sync by hand.

Step rule (RK4 of the enlarged network): dt = min(model.dt, 2 / (eps (2 d_max + eta) ||Gamma||_2)), with d_max
the largest |diagonal| of the network's Laplacian W and, when controlled, of the control matrix C (eq. 2).
By Gershgorin the coupling part eps (W - eta I) (x) Gamma has its spectrum within radius
eps (2 d_max + eta) ||Gamma||_2, and 2 is inside RK4's stability interval on the negative real axis (2.78)
with a margin; model.dt bounds the node's own dynamics. A map advances one iteration per step (dt = 1).
For a coupling function H or a difference coupling G (``engine.coupling``) ||DH||_2 stands for ||Gamma||_2:
exact for a linear one, else its largest value over a sample of the model's initial box
(``engine.coupling.coupling_norm``).
A sweep takes one step for all its values: the rule at the largest swept value.

Cost of a job: units (network nodes, plus one controller per cluster when controlled) x steps of one run x
runs (sweep values x seeds) = node-steps (a difference coupling G adds its per-link evaluations as units:
``link_units``); the estimated single-core time is node-steps x state dimension x
SECONDS_PER_COMPONENT_STEP. The constant is calibrated by ``bench/bench_simulate.py``: 4.6 ms per node x eta
x 1000 time units for Lorenz (dimension 3, dt = 0.01, so 10^5 steps) at N = 10^4, i.e. 46 ns per node-step,
15 ns per state component and step (AVX2 machine, docs/benchmarks-dynamics.md). The MSF's tangent-space
integration (eq. 10) costs about 10 ns per sigma lane and step for dimension 3 (``bench/bench_msf.py``: 81
lanes x 1.1e5 steps in 0.088 s), SECONDS_PER_TANGENT_STEP per lane, step and state component.

The trajectory thresholds of ``engine.trajectory`` (``POST /v1/thresholds``, and an eta sweep's
``predicted.trajectory``) are priced run by run by :func:`trajectory_cost` (through
``engine.trajectory.trajectory_price``, which passes that module's constants; docs/cost-model.md).

The engine's own limits (refused as InvalidInput naming the field): MAX_STEPS RK4 steps of one run and
MAX_SAMPLES recorded samples of one run (defaults: ``simulate``/``sweep`` take ``max_steps``/``max_samples``,
which the service sets from its settings for its jobs and checks with the same functions at submission),
MAX_MSF_LANE_STEPS sigma lanes x steps of one MSF.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from engine.errors import InvalidInput

__all__ = ["Cost", "MAX_STEPS", "MAX_SAMPLES", "MAX_MSF_LANE_STEPS", "SECONDS_PER_COMPONENT_STEP",
           "SECONDS_PER_TANGENT_STEP", "max_degree", "step_size", "sweep_extremes", "run_steps", "sample_steps",
           "simulation_step", "link_units", "simulation_cost", "msf_cost", "msf_refine_lanes", "thresholds_step",
           "design_work", "MAX_DESIGN_WORK", "EXACT_GROUP_CLUSTERS", "BISECTION_SOLVES", "SOLVE_FLOOR",
           "TrajectoryCost", "trajectory_cost"]

MAX_STEPS = 20_000_000
MAX_SAMPLES = 200_000
MAX_MSF_LANE_STEPS = 4e9
SECONDS_PER_COMPONENT_STEP = 1.5e-8
SECONDS_PER_TANGENT_STEP = 3.3e-9
# The MSF (engine.msf) refines each sign change of Lambda with MSF_REFINE_POINTS more sigma lanes; the cost
# assumes at most MSF_SIGN_CHANGES sign changes, so that an MSF is priced before its sign changes are known.
MSF_REFINE_POINTS = 16
MSF_SIGN_CHANGES = 4
# The fewest controllers (engine.minimal_pinning): groups of intertwined clusters with at most
# EXACT_GROUP_CLUSTERS clusters are searched over all their subsets (2^K - 1), larger ones greedily (K^2
# subsets); a subset costs one bisection of at most BISECTION_SOLVES dense eigen-solves per block, a solve of
# k modes about max(k, SOLVE_FLOOR)^3 units (below SOLVE_FLOOR modes the call's overhead dominates).
# The units bound the work from above (the finest blocks are smaller than their group, bisections stop
# early): bench/bench_minimal_pinning.py measured 0.006-0.13 s per 1e9 units on one core for groups of 4 to
# 13 clusters (docs/benchmarks.md), so MAX_DESIGN_WORK is at most about 13 s, within DESIGN_TIMEOUT (60 s).
EXACT_GROUP_CLUSTERS = 12
BISECTION_SOLVES = 80
SOLVE_FLOOR = 10
MAX_DESIGN_WORK = 1e11


@dataclass(frozen=True)
class Cost:
    """The price of a job: its RK4 step, steps of one run, runs, node-steps and estimated single-core seconds."""

    dt: float
    steps: int  # transient + measuring steps of one run
    units: int  # integrated units per run: network nodes (+ controllers) or, for an MSF, sigma lanes
    dim: int
    runs: int  # sweep values x seeds (1 for a single run or an MSF)
    node_steps: float  # units x steps x runs
    seconds: float  # estimated single-core wall time


def max_degree(network, pattern=None) -> float:
    """d_max of the step rule: the largest |diagonal| of W, and of C (eq. 2) when ``pattern`` is controlled."""
    d = float(np.max(np.abs(network.laplacian.diagonal()))) if network.num_nodes else 0.0
    if pattern is not None and pattern.num_clusters:
        from engine.control import control_matrix

        c = control_matrix(network, pattern, sparse=True)
        d = max(d, float(np.max(np.abs(c.diagonal()))))
    return d


def step_size(model, d_max: float, gamma_norm: float, epsilon: float, eta: float) -> float:
    """The RK4 step rule of the module docstring (1 for a map). Never 0: a rule that underflows gives a tiny
    step, which ``run_steps`` then refuses by its count."""
    if model.discrete:
        return 1.0
    stiff = abs(epsilon) * (2.0 * d_max + abs(eta)) * gamma_norm
    if not stiff > 0:
        return float(model.dt)
    if not math.isfinite(stiff):
        return 5e-324
    return float(min(model.dt, max(2.0 / stiff, 5e-324)))


def sweep_extremes(parameter: str | None, values, epsilon: float | None, eta: float | None):
    """(largest epsilon, largest eta, controlled) of a run or a sweep: the point where the step rule is taken.

    ``parameter`` None: a single run at (epsilon, eta); eta None means no controllers (eq. 1)."""
    if parameter is None:
        return float(epsilon or 0.0), float(eta or 0.0), eta is not None
    vals = np.asarray(values, dtype=np.float64)
    top = float(np.max(vals)) if vals.size else 0.0
    if parameter == "eta":
        return float(epsilon or 0.0), top, True
    return top, float(eta or 0.0), eta is not None


def run_steps(t_transient: float, t_measure: float, dt: float, max_steps: int = MAX_STEPS) -> tuple[int, int]:
    """(transient steps, measuring steps) of one run; InvalidInput("t_measure") beyond ``max_steps``."""
    total = (t_transient + t_measure) / dt
    if not total <= max_steps + 0.5:  # also inf and nan (a step rule that underflowed)
        shown = f"{total:.3g}" if math.isfinite(total) else "too many"
        raise InvalidInput("t_measure", f"(t_transient + t_measure) / dt = {shown} steps of dt = {dt:.3g}; the "
                                        f"limit is {max_steps} steps per run (a smaller epsilon, eta or "
                                        "coupling weight gives a larger step)")
    n_tr = int(round(t_transient / dt))
    n_me = max(1, int(round(t_measure / dt)))
    if n_tr + n_me > max_steps:
        raise InvalidInput("t_measure", f"{n_tr + n_me} steps of dt = {dt:.3g}; the limit is {max_steps} per run")
    return n_tr, n_me


def sample_steps(steps: int, dt: float, sample_every: float | None, max_samples: int = MAX_SAMPLES) -> int | None:
    """Steps between recorded samples (None: no samples); InvalidInput("sample_every") beyond ``max_samples``."""
    if sample_every is None:
        return None
    spp = max(1, int(round(sample_every / dt))) if math.isfinite(sample_every / dt) else steps
    if steps / spp > max_samples:
        raise InvalidInput("sample_every", f"would record {steps // spp} samples, more than the limit of "
                                           f"{max_samples} per run; sample less often")
    return spp


def simulation_step(network, pattern, model, coupling, *, epsilon: float | None, eta: float | None = None,
                    parameter: str | None = None, values=None) -> float:
    """The step rule's dt for a run (``parameter`` None) or for a whole sweep (taken at its largest value)."""
    eps_max, eta_max, controlled = sweep_extremes(parameter, values, epsilon, eta)
    return step_size(model, max_degree(network, pattern if controlled else None),
                     _coupling_norm(model, coupling), eps_max, eta_max if controlled else 0.0)


def _coupling_norm(model, coupling) -> float:
    """||Gamma||_2, or the bound of DH / DG that ``engine.coupling.coupling_norm`` takes for an H or G."""
    from engine.coupling import coupling_norm, parse_coupling

    return coupling_norm(parse_coupling(model, coupling), model)


def link_units(network, pattern, model, coupling) -> int:
    """The extra units a difference coupling G costs: it is evaluated once per link and lane (G reads
    x_j - x_i, nothing is shared between a node's links), where Gamma and H cost one pass over the links
    per node. Priced as one unit (a node's step of all its components) per link and receiving component
    over the dimension: the off-diagonal links of W, and of the control matrix C (eq. 2) when ``pattern``
    is given (controlled). 0 for Gamma and H."""
    from engine.coupling import parse_coupling

    c = parse_coupling(model, coupling)
    if c.kind != "g":
        return 0
    links = network.laplacian.nnz  # W's off-diagonal links, and its diagonal standing for each node's pin
    if pattern is not None and pattern.num_clusters:
        from engine.control import control_matrix

        links += control_matrix(network, pattern, sparse=True).nnz
    return int(math.ceil(links * len(c.receiving) / model.dim))


def simulation_cost(network, pattern, model, coupling, *, epsilon: float | None, eta: float | None = None,
                    parameter: str | None = None, values=None, seeds: int = 1, t_transient: float,
                    t_measure: float, dt: float | None = None, sample_every: float | None = None,
                    max_steps: int = MAX_STEPS, max_samples: int = MAX_SAMPLES) -> Cost:
    """The cost of ``engine.simulate.simulate`` (``parameter`` None) or of ``sweep`` over ``values``, once per
    seed. Raises the InvalidInput the engine would raise for the same run with the same limits (steps,
    samples)."""
    _, _, controlled = sweep_extremes(parameter, values, epsilon, eta)
    if dt is None:
        dt = simulation_step(network, pattern, model, coupling, epsilon=epsilon, eta=eta, parameter=parameter,
                             values=values)
    n_tr, n_me = run_steps(t_transient, t_measure, dt, max_steps)
    sample_steps(n_tr + n_me, dt, sample_every, max_samples)
    units = network.num_nodes + (pattern.num_clusters if controlled else 0) + \
        link_units(network, pattern if controlled else None, model, coupling)
    runs = (len(values) if parameter is not None else 1) * max(1, int(seeds))
    node_steps = float(units) * (n_tr + n_me) * runs
    return Cost(dt=float(dt), steps=n_tr + n_me, units=int(units), dim=model.dim, runs=int(runs),
                node_steps=node_steps, seconds=node_steps * model.dim * SECONDS_PER_COMPONENT_STEP)


def msf_refine_lanes() -> int:
    """The sigma lanes an MSF may add to refine its sign changes (priced in advance)."""
    return MSF_SIGN_CHANGES * MSF_REFINE_POINTS


def msf_cost(model, *, num_points: int, t_transient: float, t_measure: float, dt: float | None = None,
             max_lane_steps: float = MAX_MSF_LANE_STEPS) -> Cost:
    """The cost of ``engine.msf.master_stability`` (grid pass plus the refinement lanes it may add);
    InvalidInput("t_measure") beyond ``max_lane_steps`` (the engine's MAX_MSF_LANE_STEPS)."""
    step = 1.0 if model.discrete else float(dt or model.dt)
    steps = (t_transient + t_measure) / step
    lanes = int(num_points) + msf_refine_lanes()
    lane_steps = steps * lanes
    if not (lane_steps <= max_lane_steps and math.isfinite(lane_steps)):  # also inf, whatever the limit
        raise InvalidInput("t_measure", f"(num_points + {msf_refine_lanes()} refinement lanes) x (t_transient + "
                                        f"t_measure) / dt = {lane_steps:.3g} lane-steps exceeds the engine's limit "
                                        f"of {max_lane_steps:.3g}")
    return Cost(dt=step, steps=int(round(steps)), units=lanes, dim=model.dim, runs=1, node_steps=lane_steps,
                seconds=lane_steps * model.dim * SECONDS_PER_TANGENT_STEP)


def thresholds_step(network, model, gamma, *, epsilon: float, eta_max: float) -> float:
    """A step no larger than the one ``engine.trajectory.trajectory_thresholds`` takes: the step rule at the
    top of its eta grid, with d_max bounded by 2 max|W_ii| (its blocks' eigenvalues are eigenvalues of W,
    within Gershgorin's [-2 d, 0]; the control matrix's diagonal is at most W's), so that the price is never
    below the work. No block decomposition is needed."""
    d = 2.0 * max_degree(network)
    return step_size(model, d, _coupling_norm(model, gamma), epsilon, eta_max)




def design_work(groups) -> float:
    """The eigen-solve work of ``engine.minimal_pinning.minimal_pinning`` over the cluster-level ``groups``
    (``engine.modes.transverse_blocks``), in units of ``max(k, SOLVE_FLOOR)^3`` per solve of ``k`` modes: per
    group its subsets (``2^K - 1`` up to EXACT_GROUP_CLUSTERS clusters, ``K^2`` greedy trials above) x
    BISECTION_SOLVES x the solve of its modes (the finest blocks partition them, so one solve of all of them
    bounds theirs). A group of one cluster is eq. (29) on its eigenvalues: one unit. An upper bound: groups
    stable without control cost nothing."""
    total = 0.0
    for g in groups:
        k = len(g.clusters)
        if k == 1:
            total += 1.0
            continue
        subsets = (2.0 ** k - 1) if k <= EXACT_GROUP_CLUSTERS else float(k * k)
        total += subsets * BISECTION_SOLVES * float(max(np.asarray(g.eigenvalues).size, SOLVE_FLOOR)) ** 3
    return total
@dataclass(frozen=True)
class TrajectoryCost:
    """The price of ``engine.trajectory.trajectory_thresholds``, run by run: ``parts`` maps each run's name
    (``grid``, ``refinement``, ``locks``, ``uncontrolled``, ``simulation``) to its :class:`Cost` (rows as
    ``units``, eta lanes x seeds as ``runs``); ``total`` adds them up (its ``steps``: the longest run's)."""

    parts: tuple  # ((name, Cost), ...) in the order the engine runs them
    total: Cost

    def part(self, name: str) -> Cost | None:
        return dict(self.parts).get(name)


def _uncontrolled_rows(network, pattern) -> int:
    """Rows of engine.trajectory's uncontrolled system: the network, and per non-trivial cluster a copy of
    the nodes of the clusters of every transverse block touching it (single-node clusters have no block)."""
    from engine.modes import transverse_blocks

    blocks = [tuple(b.clusters) for b in transverse_blocks(network, pattern)]
    rows = network.num_nodes
    for l in pattern.nontrivial.tolist():
        involved = {c for cl in blocks if l in cl for c in cl} | {l}
        rows += sum(len(pattern.clusters[c]) for c in involved)
    return int(rows)


def trajectory_cost(network, pattern, model, gamma, *, epsilon: float, eta_max: float, t_transient: float,
                    t_measure: float, seeds: int, lock_transient: float, grid: int, refine_lanes: int, rounds: int,
                    renorm_time: float, batches: int, typical_refine: int, dt: float | None = None,
                    max_steps: int = MAX_STEPS) -> TrajectoryCost:
    """The price of ``engine.trajectory.trajectory_thresholds`` with these arguments (called with its
    constants by ``engine.trajectory.trajectory_price``), never below its work: every run it makes, at the
    step ``thresholds_step`` (never above its own) unless ``dt`` is given,

    - ``grid``: the first pass, 3N rows (the controllers and the quotient, M each, a perturbed copy of every
      transverse block along each of them, N - M rows each, of the quotient along the controllers, M, and the
      bursts' finite copies of the blocks, N - M) x ``grid`` eta lanes;
    - ``refinement``: the same rows x ``rounds`` x ``refine_lanes`` lanes, the most refinement rounds add;
    - ``locks``: when ``lock_transient`` > ``t_transient``, the controllers, the quotient and the bursts
      (N + M rows) x every lane above, over ``lock_transient + t_measure``;
    - ``uncontrolled``: the uncontrolled network with its per-cluster copies (:func:`_uncontrolled_rows`), one
      lane;
    - ``simulation``: the uncontrolled network (engine.simulate, N rows), one lane;

    each once per seed. ``node_steps`` count every lane the engine may run (a bound on its work);
    ``seconds`` estimate the time from the lanes it typically runs, the grid and ``typical_refine`` etas a
    round (one bracket), the long run on the grid's lanes: the lanes of one kernel call cost far less than
    linearly (case118's 354 rows: 17, 40 and 56 lanes in the same time, docs/cost-model.md), and
    THRESHOLDS_TIMEOUT bounds the time of ``POST /v1/thresholds`` at run time. InvalidInput("t_measure")
    beyond ``max_steps`` steps of one run (``lock_transient`` for the long run), as ``run_steps``.
    ``t_measure`` is raised to what the engine measures at least (``batches`` renormalisation intervals of
    ``renorm_time``)."""
    lock_transient = float(lock_transient)
    if dt is None:
        dt = thresholds_step(network, model, gamma, epsilon=epsilon, eta_max=eta_max)
    renorm = 5 if model.discrete else max(1, int(round(renorm_time / dt)))
    t_measure = max(float(t_measure), renorm * batches * dt)
    n, m, seeds = network.num_nodes, pattern.num_clusters, max(1, int(seeds))
    n_tr, n_me = run_steps(t_transient, t_measure, dt, max_steps)
    lanes = int(grid) + max(0, int(rounds)) * int(refine_lanes)

    typical = max(0, int(rounds)) * min(int(refine_lanes), int(typical_refine))

    def part(rows, lane_count, steps, typical_lanes=None):
        node_steps = float(rows) * steps * lane_count * seeds
        timed = float(rows) * steps * (lane_count if typical_lanes is None else typical_lanes) * seeds
        return Cost(dt=float(dt), steps=int(steps), units=int(rows), dim=model.dim, runs=int(lane_count * seeds),
                    node_steps=node_steps, seconds=timed * model.dim * SECONDS_PER_COMPONENT_STEP)

    # a difference coupling G costs per link on top (link_units); its node copies stay within 3N rows
    g_links = link_units(network, None, model, gamma)
    rows = 3 * n + 3 * g_links
    parts = [("grid", part(rows, int(grid), n_tr + n_me))]
    if lanes > grid:
        parts.append(("refinement", part(rows, lanes - int(grid), n_tr + n_me, typical)))
    if lock_transient > t_transient:
        try:
            l_tr, l_me = run_steps(lock_transient, t_measure, dt, max_steps)
        except InvalidInput as exc:
            raise InvalidInput("lock_transient", exc.reason.replace("(t_transient", "(lock_transient")) from None
        parts.append(("locks", part(n + m + g_links, lanes, l_tr + l_me, int(grid))))
    parts.append(("uncontrolled", part(_uncontrolled_rows(network, pattern) + g_links, 1, n_tr + n_me)))
    parts.append(("simulation", part(n + g_links, 1, n_tr + n_me)))
    node_steps = sum(c.node_steps for _, c in parts)
    total = Cost(dt=float(dt), steps=max(c.steps for _, c in parts), units=rows, dim=model.dim,
                 runs=lanes * seeds, node_steps=node_steps, seconds=sum(c.seconds for _, c in parts))
    return TrajectoryCost(parts=tuple(parts), total=total)
