"""Simulation of the enlarged network, eqs. (3)-(4) with errata 3-4 of docs/paper-notes.md, and sweeps over
eta or epsilon.

State: N network nodes followed by M controllers (one per cluster). For a flow,

    controller l:  x_l' = F(x_l) + eps * sum_m c_lm Gamma x_m                         (eq. 3, erratum 4)
    node i in V_l: x_i' = F(x_i) + eps * sum_j w_ij Gamma x_j + eta*eps*Gamma (x_l' - x_i)   (eq. 4, erratum 3)

with W the Laplacian of the network and C the control matrix (eq. 2, Laplacian diagonal). ``eta=None``
drops the controllers (the plain network of eq. 1). For a map the same coupling acts on the mapped
states: x_i <- F(x_i) + eps*Gamma*(sum_j w_ij F(x_j) + eta (F(x_l') - F(x_i))) (see ``engine.models``).

Integration: fixed-step RK4. Step rule: dt = min(model.dt, 2 / (eps_max * (2 d_max + eta_max) * ||Gamma||_2)),
where d_max is the largest |diagonal| of W and C. By Gershgorin the coupling part eps (W - eta I) (x) Gamma
has its spectrum within radius eps (2 d_max + eta) ||Gamma||, and 2 is inside RK4's stability interval on
the negative real axis (2.78) with a margin; model.dt bounds the node's own dynamics. Additive noise
(Euler-Maruyama, amplitude ``noise`` per sqrt(time unit), on every component of every node and
controller, one draw shared by all lanes of a sweep) and per-node parameter mismatch
(p_i = p (1 + mismatch * u_i), u_i uniform in [-1, 1], network nodes only) model Sec. IV.C. Parameters given
per node (``network.node_params``) set p_i before the mismatch; controller l takes its cluster's
(``engine.attributes.parameter_rows``).

Observables (the wire's, Sec. IV.B; on a periodic component, an angle of ``engine.models``, every
difference below is the wrapped one in (-pi, pi], see ``engine.kernels.runtime.accumulate_errors``): cluster errors d^x_l = sum_{i in V_l} <|x_i - xbar_l|> / n_l (0 for
trivial clusters), controller errors d~x_l = sum_{i in V_l} <|x_i - x_l'|> / n_l, network error
d^x_net = sum_i <|x_i - xbar|> / N, on state component ``observable`` (default 0: x), time-averaged over
``t_measure`` after ``t_transient``. Beside them each run measures the attractor's scale: the mean absolute
difference of the observed component between two independent points of the attractor (pooled over up to 64
network nodes and 64 instants of the measuring window, Gini's mean difference), so that "locked" can be
judged relative to the model's own amplitude (see ``measured_thresholds``).

Divergence is a result: a lane whose state becomes non-finite, or leaves 10^6 times the model's initial box
(``model.initial``), is dropped from the kernel call (the others
are integrated on from the last finite state, exactly as without it when there is no noise; with noise the
call that detected it draws its noise again) and reported with ``diverged`` set, its errors NaN.

Step, step count and the engine's refusals come from ``engine.cost``, which the service uses at submission.

Sweeps batch several sweep values as SIMD lanes of one kernel call (one shared set of initial conditions
and noise draws per lane group), and run lane groups in parallel threads (the kernels release the GIL).
"""

from __future__ import annotations

import math
import os
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from engine import _validate as check
from engine import cost, kernels
from engine.attributes import parameter_rows
from engine.control import control_matrix
from engine.cost import step_size
from engine.errors import Cancelled, InvalidInput
from engine.coupling import coupling_norm, parse_coupling
from engine.models import NodeModel
from engine.network import Network
from engine.partial_control import pinning
from engine.patterns import Pattern

__all__ = ["simulate", "sweep", "SimulationResult", "SweepResult", "SweepPoint", "MeasuredThresholds",
           "measured_thresholds", "Cancelled", "step_size",
           "RELATIVE_TOLERANCE"]

_POLL_WALL = 0.05  # target wall time of one kernel call; should_stop is polled between calls
_SCALE_NODES = 64  # network nodes sampled for the attractor's scale
_SCALE_TIMES = 64  # instants of the measuring window sampled for it
_ESCAPE = 1e6  # a state beyond this multiple of the model's initial box has diverged
# Errors below RELATIVE_TOLERANCE x the attractor's scale (measured in the same run, module docstring) count
# as locked. Scales measured in controlled sweeps (2026-12-15): Lorenz (10, 35, 8/3) x 9.6-10.8, so the
# tolerance is about 0.05 (the former absolute 0.1 and 0.05 give the same thresholds on the six-node S1/S3
# and Nepal sweeps, seeds 1-6: Lorenz's errors drop from 1-5 to below 0.01 within one grid step);
# Hindmarsh-Rose 0.73-0.93 (its unsynchronised cluster errors are only 0.05-0.2, so an absolute 0.1 read
# induced/controlled at 4.75/6.5 instead of where its traces lock); Chua (y->y) 1.64; the logistic map
# 0.26-0.28. On HR, S3, x->x, eps = 0.1 (t = 1000 + 500, seeds 0-4, grid 0.25) the fraction gives induced
# 5.75-6.25 and controlled 7.25-7.75, where the error traces lock (6.0 and 7.5, issue 11).
RELATIVE_TOLERANCE = 0.005


@dataclass(frozen=True)
class SimulationResult:
    """One run of eqs. (3)-(4): time-averaged errors and (optionally) sampled time series."""

    cluster_errors: np.ndarray  # float64[M]
    controller_errors: np.ndarray  # float64[M], or empty without controllers
    network_error: float
    times: np.ndarray  # float64[S] sample times (from t = 0, transient included)
    cluster_errors_t: np.ndarray  # float64[S, M]
    controller_errors_t: np.ndarray  # float64[S, M] or [S, 0]
    network_error_t: np.ndarray  # float64[S]
    dt: float
    epsilon: float
    eta: float | None
    final_state: np.ndarray  # float64[N + M, dim] (the last finite state when diverged)
    scale: float = math.nan  # the attractor's scale of the observed component (module docstring)
    diverged: bool = False  # the state became non-finite: errors are NaN (time series up to divergence)
    reason: str | None = None


@dataclass(frozen=True)
class SweepPoint:
    """One finished sweep value, as ``sweep`` hands it to ``on_point``."""

    value: float
    index: int  # position in ``values``
    cluster_errors: np.ndarray  # float64[M] (NaN when diverged)
    controller_errors: np.ndarray  # float64[M] or empty
    network_error: float
    scale: float  # the attractor's scale in this run (NaN when diverged)
    diverged: bool = False
    reason: str | None = None


@dataclass(frozen=True)
class SweepResult:
    """Time-averaged errors for each sweep value (rows in the order of ``values``)."""

    parameter: str  # "eta" or "epsilon"
    values: np.ndarray  # float64[P]
    cluster_errors: np.ndarray  # float64[P, M]
    controller_errors: np.ndarray  # float64[P, M] or [P, 0]
    network_error: np.ndarray  # float64[P]
    nontrivial: np.ndarray  # int64 indices of clusters with more than one node
    epsilon: float | None  # fixed epsilon of an eta sweep
    eta: float | None  # fixed eta of an epsilon sweep (None: no controllers)
    dt: float
    scale: np.ndarray | None = None  # float64[P], the attractor's scale of each run (NaN when diverged)
    diverged: np.ndarray | None = None  # bool[P]
    reasons: tuple = ()  # (value, why) of each diverged value


@dataclass(frozen=True)
class MeasuredThresholds:
    """Thresholds read off a sweep (compare eqs. 12, 13, 29 and the epsilon window of Sec. III).

    eta sweep: eta_induce = smallest value from which every non-trivial cluster error stays below the
    tolerance; eta_control = same for every controller error. epsilon sweep: epsilon_window = (smallest
    value from which all non-trivial cluster errors stay below, smallest from which the network error
    does). cluster_lock[l]: smallest value from which cluster l's error stays below (None: never; 0 for a
    trivial cluster is reported as None). A diverged value is never below. ``eta_induce_intervals`` /
    ``eta_control_intervals`` (``epsilon_intervals`` for an epsilon sweep): the maximal runs of consecutive
    swept values where the pattern is induced / controlled, as [first, last] value, which is what a bounded
    MSF (eq. 10 stable on an interval) gives; ``diverged``: the diverged values. ``reasons``: why each None
    is None, keyed by the wire's name of the value (``eta_induce``, ``eta_control``, ``epsilon_window[i]``,
    ``cluster_eta[k]`` / ``cluster_epsilon[k]`` for ``cluster_lock[k]``), plus ``diverged`` / ``tolerance``.
    """

    parameter: str
    tolerance: float | None  # absolute, in units of the observed component (None: every value diverged)
    relative: float | None = None  # the fraction of the attractor's scale, when the tolerance is relative
    eta_induce: float | None = None
    eta_control: float | None = None
    epsilon_window: tuple | None = None
    cluster_lock: tuple = ()
    induce_intervals: tuple = ()
    control_intervals: tuple = ()
    diverged: tuple = ()
    reasons: dict = field(default_factory=dict)


# --- set-up -----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Setup:
    mod: object
    model: NodeModel
    n_nodes: int
    n_ctrl: int
    indptr: np.ndarray
    indices: np.ndarray
    data: np.ndarray
    pin: np.ndarray
    cl_ptr: np.ndarray
    cl_idx: np.ndarray
    d_max: float
    gamma_norm: float
    num_clusters: int
    nontrivial: np.ndarray
    params: np.ndarray | None = None  # float64[N + M, params]: per-node rows (engine.attributes); None: the model's


def _partial(pattern, eta, clusters):
    """Partial control (:func:`engine.partial_control.pinning`): the lanes' eta, the mask of pinned clusters (all
    at that eta) or None, and per-cluster gains to fold into the coupling (the lanes' eta then 0) or None."""
    if clusters is None and not isinstance(eta, (list, tuple, np.ndarray)):
        return eta, None, None
    pins = pinning(pattern, eta, clusters)
    if pins.uniform is not None:
        return pins.uniform, pins.pinned, None
    return 0.0, None, pins.gains


def _setup(network, pattern, model, coupling, controlled: bool, pinned=None, gains=None) -> _Setup:
    if not isinstance(network, Network):
        raise InvalidInput("network", "must be an engine.network.Network")
    if not isinstance(pattern, Pattern):
        raise InvalidInput("pattern", "must be an engine.patterns.Pattern")
    if pattern.membership.size != network.num_nodes:
        raise InvalidInput("pattern", f"covers {pattern.membership.size} nodes, the network has {network.num_nodes}")
    if not isinstance(model, NodeModel):
        raise InvalidInput("model", "must be a NodeModel (engine.models.get_model / custom_model)")
    coup = parse_coupling(model, coupling)
    n = network.num_nodes
    W = network.laplacian.tocsr()
    M = pattern.num_clusters
    if controlled:
        C = sp.csr_matrix(control_matrix(network, pattern, sparse=True))
        A = sp.block_diag([W, C], format="csr")
        pin = np.concatenate([n + pattern.membership, np.arange(n, n + M)]).astype(np.int64)
        n_ctrl = M
        if pinned is not None:  # nodes of unpinned clusters pin to themselves: their eta term vanishes
            free = np.flatnonzero(~pinned[pattern.membership])
            pin[free] = free
        if gains is not None:  # one gain per cluster, folded into the coupling: eta g_l (x_l' - x_i)
            g = gains[pattern.membership]
            A = (A + sp.csr_matrix((g, (np.arange(n), n + pattern.membership)), shape=A.shape)
                 - sp.diags(np.concatenate([g, np.zeros(M)]))).tocsr()
    else:
        A = W
        pin = np.arange(n, dtype=np.int64)
        n_ctrl = 0
    A.sort_indices()
    sizes = pattern.sizes
    cl_ptr = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    cl_idx = np.concatenate(pattern.clusters).astype(np.int64)
    return _Setup(
        mod=kernels.load(model, coup), model=model, n_nodes=n, n_ctrl=n_ctrl,
        indptr=A.indptr.astype(np.int64), indices=A.indices.astype(np.int64), data=A.data.astype(np.float64),
        pin=pin, cl_ptr=cl_ptr, cl_idx=cl_idx, d_max=cost.max_degree(network, pattern if controlled else None),
        gamma_norm=coupling_norm(coup, model), num_clusters=M, nontrivial=np.flatnonzero(sizes > 1),
        params=parameter_rows(network, pattern, model, controllers=controlled) if network.node_params else None,
    )


def check_run_settings(model: NodeModel, *, t_transient: float, t_measure: float, dt: float | None = None,
                       sample_every: float | None = None, seed: int = 0, noise: float = 0.0,
                       mismatch: float = 0.0, observable: int = 0) -> None:
    """Raise InvalidInput (naming the field) for run settings that ``simulate``/``sweep`` would refuse, without
    compiling or integrating anything: lets a caller refuse a bad request before queueing it (the step count
    and the samples are ``engine.cost.simulation_cost``'s)."""
    _common(t_transient, t_measure, dt, sample_every, seed, noise, mismatch, observable, model)


def _lanes(parameter: str, vals: np.ndarray, epsilon, eta):
    """The (epsilon, eta) of every lane of a sweep, and whether the controllers are integrated: an eta sweep
    needs a fixed epsilon; an epsilon sweep takes eta=None (plain network, eq. 1) or a fixed eta."""
    if parameter == "eta":
        if epsilon is None:
            raise InvalidInput("epsilon", "an eta sweep needs a fixed epsilon")
        epsilon = check.nonnegative("epsilon", epsilon)
        return np.full(vals.size, epsilon), vals, True
    eta = None if eta is None else check.nonnegative("eta", eta)
    return vals, np.full(vals.size, eta or 0.0), eta is not None


def sweep_step(network: Network, pattern: Pattern, model: NodeModel, coupling, *, parameter: str, values,
               epsilon: float | None = None, eta: float | None = None) -> float:
    """The RK4 step ``sweep`` takes for the whole sweep (the step rule at the largest swept value), so that a
    sweep cut into chunks (e.g. by the service, one task per chunk) integrates exactly like the whole."""
    return cost.simulation_step(network, pattern, model, coupling, epsilon=epsilon, eta=eta, parameter=parameter,
                                values=values)


def _common(t_transient, t_measure, dt, sample_every, seed, noise, mismatch, observable, model):
    t_transient = check.nonnegative("t_transient", t_transient)
    t_measure = check.positive("t_measure", t_measure)
    dt = None if dt is None else check.positive("dt", dt)
    if dt is not None:
        if model.discrete and dt != 1.0:
            raise InvalidInput("dt", "a map advances one iteration per step: dt must be 1 or omitted")
        if not model.discrete and dt > 0.1:
            raise InvalidInput("dt", "must be at most 0.1 for RK4 on a chaotic flow")
    sample_every = None if sample_every is None else check.positive("sample_every", sample_every)
    seed = check.integer("seed", seed, lo=0)
    noise = check.nonnegative("noise", noise)
    mismatch = check.nonnegative("mismatch", mismatch)
    if mismatch >= 1.0:
        raise InvalidInput("mismatch", "must be below 1 (relative spread of the parameters)")
    observable = check.index("observable", observable, model.dim, "state")
    return t_transient, t_measure, dt, sample_every, seed, noise, mismatch, observable


def _check_stop(should_stop, cancel_event):
    if cancel_event is not None and cancel_event.is_set():
        raise Cancelled()
    if should_stop is not None and should_stop():
        if cancel_event is not None:
            cancel_event.set()
        raise Cancelled()


def mean_difference(samples: np.ndarray, period: float = 0.0) -> float:
    """Gini's mean difference E|X - Y| of a sample (X, Y two independent draws), in O(n log n).

    ``period`` > 0 (a periodic component): the distance is the wrapped one, |wrap(X - Y)| in [0, period/2]
    (on the circle: min(|X - Y|, period - |X - Y|) of the values reduced modulo ``period``); uniform phases
    give period/4 (pi/2 for an angle)."""
    z = np.sort(np.asarray(samples, dtype=np.float64).ravel())
    n = z.size
    if n < 2:
        return 0.0
    if period:
        return _circular_mean_difference(np.sort(np.mod(z, period)), period)
    w = 2.0 * np.arange(1, n + 1) - n - 1
    return float(2.0 * np.dot(w, z) / (n * (n - 1.0)))


def _circular_mean_difference(z: np.ndarray, period: float) -> float:
    """Mean of min(|z_a - z_b|, period - |z_a - z_b|) over the pairs a < b of sorted values in [0, period)."""
    n = z.size
    csum = np.concatenate([[0.0], np.cumsum(z)])
    # for each a, the later points b within half a period (z_b - z_a <= period/2) are at z_b - z_a, the
    # rest at period - (z_b - z_a)
    k = np.arange(n)
    hi = np.searchsorted(z, z + 0.5 * period, side="right")  # b in (a, hi): near
    near = hi - k - 1
    near_sum = (csum[hi] - csum[k + 1]) - near * z
    far = n - hi
    far_sum = far * (period + z) - (csum[n] - csum[hi])
    return float((near_sum.sum() + far_sum.sum()) / (n * (n - 1.0) / 2.0))


# --- the lane runner --------------------------------------------------------------------------------


@dataclass
class _Lanes:
    """The per-lane arrays of one kernel call, cut down together when lanes diverge."""

    X: np.ndarray
    eps: np.ndarray
    eta: np.ndarray
    ERR: np.ndarray
    alive: np.ndarray  # original lane index of each column

    def kept(self, keep: np.ndarray, X: np.ndarray, ERR: np.ndarray) -> "_Lanes":
        """The lanes ``keep`` of state X and accumulated errors ERR (taken before or after a call)."""
        return _Lanes(X=np.ascontiguousarray(X[:, :, keep]), eps=np.ascontiguousarray(self.eps[keep]),
                      eta=np.ascontiguousarray(self.eta[keep]), ERR=np.ascontiguousarray(ERR[:, keep]),
                      alive=self.alive[keep])

    def __post_init__(self):
        # these lanes as the network kernel takes them, with its working arrays (engine.kernels.runtime)
        self.kernel = kernels.lanes(self.X, self.eps, self.eta)


def _run(su: _Setup, eps: np.ndarray, eta: np.ndarray, *, t_transient, t_measure, dt, sample_every, seed,
         noise, mismatch, observable, on_sample=None, should_stop=None, cancel_event=None, on_progress=None,
         max_steps=cost.MAX_STEPS, max_samples=cost.MAX_SAMPLES):
    """Integrate L lanes. Returns (time-averaged ERR[2M+1, L] (NaN columns for diverged lanes), samples,
    dt, final X[N+M, d, L] (a diverged lane: its last finite state), scale[L], diverged_at[L] (NaN: finite))."""
    model = su.model
    d = model.dim
    nl0 = eps.size
    n = su.n_nodes + su.n_ctrl
    if dt is None:
        dt = step_size(model, su.d_max, su.gamma_norm, float(np.max(np.abs(eps))),
                       float(np.max(np.abs(eta))) if su.n_ctrl else 0.0)
    n_tr, n_me = cost.run_steps(t_transient, t_measure, dt, max_steps)
    total = n_tr + n_me
    spp = cost.sample_steps(total, dt, sample_every, max_samples)
    rng = np.random.default_rng(seed)
    box = np.array(model.initial, dtype=np.float64)
    x0 = rng.uniform(box[:, 0], box[:, 1], size=(n, d))
    P = np.repeat(np.array(model.param_values, dtype=np.float64)[None, :], n, axis=0) if su.params is None \
        else su.params.copy()  # network.node_params: each node's own, each controller its cluster's
    if mismatch > 0 and P.shape[1]:
        u = rng.uniform(-1.0, 1.0, size=(su.n_nodes, P.shape[1]))
        P[: su.n_nodes] *= 1.0 + mismatch * u
    P = np.ascontiguousarray(P)
    system = kernels.System(params=P, indptr=su.indptr, indices=su.indices, weights=su.data, pin=su.pin)
    kernels.seed_rng(seed + 7919)
    M = su.num_clusters
    ln = _Lanes(X=np.ascontiguousarray(np.repeat(x0[:, :, None], nl0, axis=2)), eps=np.ascontiguousarray(eps),
                eta=np.ascontiguousarray(eta), ERR=np.zeros((2 * M + 1, nl0)), alive=np.arange(nl0))
    SCR = np.empty(nl0)  # accumulate_errors' scratch, for any number of lanes up to nl0
    ERR_now = np.zeros((2 * M + 1, nl0))
    count = np.zeros(1, dtype=np.int64)
    obs = observable
    period = float(model.period(obs))  # an angle's differences wrap (engine.models, periodic components)
    measure_every = 1 if model.discrete else max(1, int(round(0.05 / dt)))
    samples_t, samples = [], []
    final = np.full((n, d, nl0), np.nan)
    escape = _ESCAPE * max(1.0, float(np.max(np.abs(box))))
    diverged_at = np.full(nl0, np.nan)
    # the attractor's scale: observed component of a fixed node subset at evenly spaced measuring instants
    scale_nodes = np.unique(np.linspace(0, su.n_nodes - 1, min(_SCALE_NODES, su.n_nodes)).astype(np.int64))
    scale_at = np.unique(n_tr + np.ceil(np.arange(1, _SCALE_TIMES + 1) * n_me / _SCALE_TIMES).astype(np.int64))
    scale_buf = np.full((scale_at.size, scale_nodes.size, nl0), np.nan)
    next_scale = 0

    def sample(step):
        if ln.alive[:1].tolist() != [0]:
            return  # lane 0 diverged: its time series ends there
        ERR_now[:] = 0.0
        kernels.accumulate_errors(ln.X, obs, su.cl_ptr, su.cl_idx, su.n_nodes, su.n_ctrl, ERR_now, SCR, period)
        e = ERR_now[:, 0].copy()
        samples_t.append(step * dt)
        samples.append(e)
        if on_sample is not None:
            ce = e[:M]
            ke = e[M:2 * M] if su.n_ctrl else np.zeros(0)
            on_sample(step * dt, ce, ke, float(e[2 * M]))

    step = 0
    chunk = 8
    if spp is not None:
        sample(0)
    while step < total and ln.alive.size:
        _check_stop(should_stop, cancel_event)
        limit = n_tr if step < n_tr else total
        k = min(chunk, limit - step)
        if spp is not None:
            k = min(k, spp - step % spp)
        if next_scale < scale_at.size:
            k = min(k, int(scale_at[next_scale]) - step)
        measuring = step >= n_tr
        X_before, ERR_before, count_before = ln.X.copy(), ln.ERR.copy(), count.copy()
        t0 = time.perf_counter()
        measurement = kernels.Measurement(
            every=measure_every, step0=step - n_tr, observable=obs, cl_ptr=su.cl_ptr, cl_idx=su.cl_idx,
            n_nodes=su.n_nodes, n_ctrl=su.n_ctrl, errors=ln.ERR, count=count,
            period=period) if measuring else kernels.unmeasured()
        status = kernels.run_network(su.mod, system, ln.kernel, measurement, dt=dt, n_steps=k, noise=noise)
        wall = time.perf_counter() - t0
        if status != 0:
            # a lane whose values no longer sum to a finite number diverged; the others did not see it (lanes
            # are independent), so they are integrated on from the state before this call, without it
            bad = ~np.isfinite(ln.X.sum(axis=(0, 1)))
            if not bad.any():
                with np.errstate(over="ignore"):
                    bad = ~np.isfinite(np.abs(ln.X).max(axis=(0, 1)) ** 2)  # overflowing but not yet inf
            if not bad.any():
                bad[:] = True  # cannot tell which: drop them all rather than loop
            diverged_at[ln.alive[bad]] = (step + k) * dt
            final[:, :, ln.alive[bad]] = X_before[:, :, bad]
            ln = ln.kept(~bad, X_before, ERR_before)
            count[:] = count_before
            ERR_now = np.zeros((2 * M + 1, ln.alive.size))
            continue
        step += k
        # a finite state far outside the model's initial box has left the attractor for good (Chua's
        # piecewise-linear outer region grows without bound but stays finite for hundreds of time units)
        if max(ln.X.max(), -ln.X.min()) > escape:  # two contiguous passes; per lane only when needed
            escaped = np.abs(ln.X).max(axis=(0, 1)) > escape
            diverged_at[ln.alive[escaped]] = step * dt
            final[:, :, ln.alive[escaped]] = ln.X[:, :, escaped]
            ln = ln.kept(~escaped, ln.X, ln.ERR)
            ERR_now = np.zeros((2 * M + 1, ln.alive.size))
            if not ln.alive.size:
                break
        if on_progress is not None:
            on_progress(step / total)
        if next_scale < scale_at.size and step == scale_at[next_scale]:
            scale_buf[next_scale][:, ln.alive] = ln.X[scale_nodes, obs, :]
            next_scale += 1
        if spp is not None and step % spp == 0:
            sample(step)
        # grow/shrink the chunk so that one kernel call takes about _POLL_WALL seconds
        if wall < _POLL_WALL / 4:
            chunk = min(chunk * 2, 1 << 22)
        elif wall > _POLL_WALL:
            chunk = max(1, chunk // 2)
    if ln.alive.size and count[0] == 0:  # measuring shorter than one measuring interval: use the final state
        kernels.accumulate_errors(ln.X, obs, su.cl_ptr, su.cl_idx, su.n_nodes, su.n_ctrl, ln.ERR, SCR, period)
        count[0] = 1
    avg = np.full((2 * M + 1, nl0), np.nan)
    if ln.alive.size:
        avg[:, ln.alive] = ln.ERR / count[0]
        final[:, :, ln.alive] = ln.X
    scale = np.full(nl0, np.nan)
    for j in ln.alive:
        scale[j] = mean_difference(scale_buf[:, :, j], period)
    return avg, (np.array(samples_t), np.array(samples).reshape(-1, 2 * M + 1)), dt, final, scale, diverged_at


def _why(diverged_at: float, dt: float) -> str:
    return (f"the state diverged (non-finite, or 10^6 times the model's initial box) near t = "
            f"{diverged_at:.4g} (dt = {dt:.4g}): the dynamics diverge "
            "at this coupling (a bounded stable region of the MSF, eq. 10, ends below it) or the node model "
            "escapes its attractor")


# --- public API -------------------------------------------------------------------------------------


def simulate(network: Network, pattern: Pattern, model: NodeModel, coupling, epsilon: float,
             eta: float | None, *, t_transient: float = 100.0, t_measure: float = 500.0, dt: float | None = None,
             sample_every: float | None = None, seed: int = 0, noise: float = 0.0, mismatch: float = 0.0,
             observable: int = 0, on_sample=None, should_stop=None, on_progress=None,
             max_steps: int = cost.MAX_STEPS, max_samples: int = cost.MAX_SAMPLES,
             clusters=None) -> SimulationResult:
    """Integrate the enlarged network of eqs. (3)-(4) (errata 3-4) once; ``eta=None``: plain eq. (1).

    Partial control: ``clusters`` (indices) pins only those clusters at ``eta``; ``eta`` as a list pins
    each cluster with its own strength (0: not pinned). The controllers stay coupled through C.

    ``on_sample(t, cluster_errors, controller_errors, network_error)`` receives instantaneous errors every
    ``sample_every`` time units (from t = 0). ``should_stop()`` is polled at least every ~0.1 s of wall
    time; when it returns True, :class:`Cancelled` is raised. ``on_progress(fraction)`` follows each
    kernel call (about every 0.05 s). A run whose state becomes non-finite returns ``diverged=True`` with
    NaN errors, its samples up to the divergence and a ``reason``. ``max_steps`` / ``max_samples`` bound
    one run (``engine.cost``; InvalidInput on "t_measure" / "sample_every" beyond them).
    """
    t_transient, t_measure, dt, sample_every, seed, noise, mismatch, observable = _common(
        t_transient, t_measure, dt, sample_every, seed, noise, mismatch, observable, model)
    epsilon = check.nonnegative("epsilon", epsilon)
    eta, pinned, gains = _partial(pattern, eta, clusters)
    eta = None if eta is None else check.nonnegative("eta", eta)
    su = _setup(network, pattern, model, coupling, controlled=eta is not None, pinned=pinned, gains=gains)
    if dt is None and gains is not None:  # folded gains: the step rule at the largest (engine.cost's eta)
        dt = step_size(model, su.d_max, su.gamma_norm, epsilon, float(gains.max()))
    avg, (st, sv), dt_used, X, scale, diverged_at = _run(
        su, np.array([epsilon]), np.array([eta or 0.0]), t_transient=t_transient, t_measure=t_measure, dt=dt,
        sample_every=sample_every, seed=seed, noise=noise, mismatch=mismatch, observable=observable,
        on_sample=on_sample, should_stop=should_stop, on_progress=on_progress, max_steps=max_steps,
        max_samples=max_samples)
    M = su.num_clusters
    e = avg[:, 0]
    ctrl = e[M:2 * M].copy() if su.n_ctrl else np.zeros(0)
    diverged = bool(np.isfinite(diverged_at[0]))
    return SimulationResult(
        cluster_errors=e[:M].copy(), controller_errors=ctrl, network_error=float(e[2 * M]),
        times=st, cluster_errors_t=sv[:, :M], controller_errors_t=sv[:, M:2 * M] if su.n_ctrl else np.zeros((len(st), 0)),
        network_error_t=sv[:, 2 * M], dt=dt_used, epsilon=epsilon,
        eta=eta if gains is None else float(gains.max()), final_state=X[:, :, 0].copy(),
        scale=float(scale[0]), diverged=diverged, reason=_why(diverged_at[0], dt_used) if diverged else None,
    )


def sweep(network: Network, pattern: Pattern, model: NodeModel, coupling, *, parameter: str, values,
          epsilon: float | None = None, eta: float | None = None, t_transient: float = 100.0,
          t_measure: float = 500.0, dt: float | None = None, seed: int = 0, noise: float = 0.0,
          mismatch: float = 0.0, observable: int = 0, on_point=None, should_stop=None,
          workers: int | None = None, lanes: int | None = None, on_progress=None,
          max_steps: int = cost.MAX_STEPS, clusters=None) -> SweepResult:
    """Time-averaged errors of eqs. (3)-(4) for each value of ``parameter`` ("eta" or "epsilon").

    Partial control as in :func:`simulate`: ``clusters`` pins only those (an eta sweep sweeps their common
    eta); an epsilon sweep also takes one ``eta`` per cluster.

    An eta sweep needs ``epsilon``; an epsilon sweep takes ``eta=None`` (plain network, eq. 1) or a fixed
    eta. Values are grouped into lanes of one kernel call (same initial conditions for every value) and the
    groups run on ``workers`` threads (default: all cores). ``on_point(point: SweepPoint)`` is called from
    the calling thread as each value finishes (a diverged value too, with ``diverged`` set and NaN
    errors); ``should_stop()`` is polled at least every ~0.1 s; on True, :class:`Cancelled` is raised.
    ``on_progress(fraction)`` is called from the calling thread, at most every 0.05 s. ``lanes`` (values per
    kernel call) defaults to one group per worker, or to groups of 8 when the sweep is long enough that
    points should stream in before the end. ``max_steps`` bounds one run, as in :func:`simulate`.
    """
    if parameter not in ("eta", "epsilon"):
        raise InvalidInput("sweep.parameter", "must be 'eta' or 'epsilon'")
    try:
        vals = np.asarray(values, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        raise InvalidInput("sweep.values", "must be a list of numbers") from None
    if vals.size == 0 or vals.size > 10000:
        raise InvalidInput("sweep.values", "must hold between 1 and 10000 values")
    if not np.all(np.isfinite(vals)) or np.any(vals < 0):
        raise InvalidInput("sweep.values", "must be finite and >= 0")
    t_transient, t_measure, dt, _, seed, noise, mismatch, observable = _common(
        t_transient, t_measure, dt, None, seed, noise, mismatch, observable, model)
    pinned = gains = None
    if parameter == "eta" and isinstance(eta, (list, tuple, np.ndarray)):
        raise InvalidInput("control.eta", "an eta sweep sweeps one common eta: pin some clusters with "
                                          "control.clusters instead of one eta per cluster")
    if parameter == "eta" and clusters is not None:
        pinned = pinning(pattern, 1.0, clusters).pinned  # the listed clusters (validated), at the swept eta
    elif parameter == "epsilon":
        eta, pinned, gains = _partial(pattern, eta, clusters)
    eps_all, eta_all, controlled = _lanes(parameter, vals, epsilon, eta)
    if parameter == "eta":
        epsilon = float(eps_all[0])
    else:
        eta = None if not controlled else float(eta_all[0])
    su = _setup(network, pattern, model, coupling, controlled=controlled, pinned=pinned, gains=gains)
    if dt is None:  # one step for the whole sweep, so that the values differ by the parameter alone
        dt = step_size(model, su.d_max, su.gamma_norm, float(np.max(eps_all)),
                       (float(np.max(eta_all)) if gains is None else float(gains.max())) if controlled else 0.0)
    workers = (os.cpu_count() or 1) if workers is None else workers
    workers = check.integer("workers", workers, lo=1)
    P = vals.size
    if lanes is None:
        # fewer, wider groups vectorise better (8 doubles per AVX-512 register); more groups stream
        # results sooner. One group per worker, at most 32 lanes wide, is the measured compromise.
        lanes = min(32, max(1, math.ceil(P / workers)))
        # estimated wall time (engine.cost): stream in groups of 8 when it is long
        steps = (t_transient + t_measure) / dt
        if (su.n_nodes + su.n_ctrl) * model.dim * P * steps * cost.SECONDS_PER_COMPONENT_STEP / workers > 5.0:
            lanes = min(lanes, 8)
    lanes = check.integer("lanes", lanes, lo=1)
    groups = [np.arange(s, min(P, s + lanes)) for s in range(0, P, lanes)]
    M = su.num_clusters
    out = np.zeros((P, 2 * M + 1))
    scale_out = np.full(P, np.nan)
    div_out = np.full(P, np.nan)
    cancel = threading.Event()
    opts = dict(t_transient=t_transient, t_measure=t_measure, dt=dt, sample_every=None, seed=seed, noise=noise,
                mismatch=mismatch, observable=observable, should_stop=None, cancel_event=cancel, max_steps=max_steps)

    frac = [0.0] * len(groups)
    last = [0.0, -1.0]  # time and value of the last on_progress call

    def job(gi, idx):
        def prog(f):
            frac[gi] = f
        avg, _, _, _, scale, diverged_at = _run(su, np.ascontiguousarray(eps_all[idx]),
                                                np.ascontiguousarray(eta_all[idx]), on_progress=prog, **opts)
        frac[gi] = 1.0
        return idx, avg, scale, diverged_at

    def progress(force=False):
        if on_progress is None:
            return
        now = time.perf_counter()
        f = sum(frac) / len(frac)
        if f != last[1] and (force or now - last[0] >= 0.05):
            last[0], last[1] = now, f
            on_progress(f)

    def deliver(idx, avg, scale, diverged_at):
        out[idx] = avg.T
        scale_out[idx] = scale
        div_out[idx] = diverged_at
        if on_point is not None:
            for q, p in enumerate(idx):
                e = avg[:, q]
                gone = bool(np.isfinite(diverged_at[q]))
                on_point(SweepPoint(
                    value=float(vals[p]), index=int(p), cluster_errors=e[:M].copy(),
                    controller_errors=e[M:2 * M].copy() if su.n_ctrl else np.zeros(0), network_error=float(e[2 * M]),
                    scale=float(scale[q]), diverged=gone, reason=_why(diverged_at[q], dt) if gone else None))

    if workers == 1 or len(groups) == 1:
        opts["should_stop"] = should_stop
        for gi, idx in enumerate(groups):
            deliver(*job(gi, idx))
            progress(force=True)
    else:
        with ThreadPoolExecutor(max_workers=min(workers, len(groups))) as pool:
            pending = {pool.submit(job, gi, idx) for gi, idx in enumerate(groups)}
            try:
                while pending:
                    done, pending = wait(pending, timeout=0.05, return_when=FIRST_COMPLETED)
                    for f in done:
                        deliver(*f.result())
                    progress(force=not pending)
                    if should_stop is not None and should_stop():
                        cancel.set()
                        raise Cancelled()
            except BaseException:
                cancel.set()
                for f in pending:
                    f.cancel()
                raise
    diverged = np.isfinite(div_out)
    return SweepResult(
        parameter=parameter, values=vals, cluster_errors=out[:, :M], controller_errors=out[:, M:2 * M] if su.n_ctrl
        else np.zeros((P, 0)), network_error=out[:, 2 * M], nontrivial=su.nontrivial,
        epsilon=epsilon if parameter == "eta" else None, eta=eta if parameter == "epsilon" else None, dt=dt,
        scale=scale_out, diverged=diverged,
        reasons=tuple((float(vals[p]), _why(div_out[p], dt)) for p in np.flatnonzero(diverged)),
    )


# --- thresholds read off a sweep ---------------------------------------------------------------------


def _stays_below(values: np.ndarray, err: np.ndarray, tol: float):
    """Smallest sweep value from which err stays below tol for every larger value (None: never). NaN (a
    diverged value) is never below."""
    order = np.argsort(values, kind="stable")
    v, e = values[order], err[order]
    ok = e < tol
    if not ok[-1]:
        return None
    k = len(ok) - 1
    while k > 0 and ok[k - 1]:
        k -= 1
    return float(v[k])


def _runs_below(values: np.ndarray, err: np.ndarray, tol: float) -> tuple:
    """Maximal runs of consecutive (sorted) sweep values where err < tol, as ((first, last), ...)."""
    order = np.argsort(values, kind="stable")
    v, ok = values[order], err[order] < tol
    runs, k = [], 0
    while k < len(ok):
        if not ok[k]:
            k += 1
            continue
        start = k
        while k < len(ok) and ok[k]:
            k += 1
        runs.append((float(v[start]), float(v[k - 1])))
    return tuple(runs)


def lock_tolerance(result, tolerance: float | None = None) -> tuple[float | None, float | None]:
    """(absolute tolerance, relative fraction or None) for a SweepResult or SimulationResult: ``tolerance``
    when given (units of the observed component), else RELATIVE_TOLERANCE x the attractor's scale measured in
    the same run (the median over the sweep's finite values). None when every value diverged."""
    if tolerance is not None:
        return check.positive("tolerance", tolerance), None
    scale = np.atleast_1d(np.asarray(result.scale, dtype=np.float64))
    scale = scale[np.isfinite(scale)]
    if scale.size == 0:
        return None, RELATIVE_TOLERANCE
    return RELATIVE_TOLERANCE * float(np.median(scale)), RELATIVE_TOLERANCE


def measured_thresholds(result: SweepResult, tolerance: float | None = None) -> MeasuredThresholds:
    """Thresholds read off a sweep (see :class:`MeasuredThresholds`). ``tolerance`` (units of the observed
    state component; errors below it count as synchronized) defaults to the relative one of
    ``lock_tolerance``."""
    tol, rel = lock_tolerance(result, tolerance)
    vals = result.values
    diverged = result.diverged if result.diverged is not None else np.zeros(vals.size, dtype=bool)
    gone = tuple(float(v) for v in vals[diverged])
    reasons = {}
    if gone:
        reasons["diverged"] = (f"{len(gone)} of {vals.size} values diverged (from {min(gone):g}); they count as "
                               "neither induced nor controlled")
    if tol is None:
        reasons["tolerance"] = "every value diverged: no attractor scale to measure the tolerance from"
        locks = [None] * result.cluster_errors.shape[1]
        names = ("eta_induce", "eta_control") if result.parameter == "eta" else ("epsilon_window[0]", "epsilon_window[1]")
        reasons.update(_null_reasons(result, None, locks, **{n: (None, ()) for n in names}))
        return MeasuredThresholds(result.parameter, None, rel, diverged=gone, reasons=reasons,
                                  cluster_lock=tuple(locks))
    nt = result.nontrivial
    with np.errstate(invalid="ignore"):
        locks = []
        for l in range(result.cluster_errors.shape[1]):
            locks.append(_stays_below(vals, result.cluster_errors[:, l], tol) if l in set(nt.tolist()) else None)
        all_clusters = (result.cluster_errors[:, nt].max(axis=1) if nt.size else np.where(diverged, np.nan, 0.0))
        induce = _stays_below(vals, all_clusters, tol)
        induced = _runs_below(vals, all_clusters, tol)
        if result.parameter == "eta":
            ctrl = (result.controller_errors.max(axis=1) if result.controller_errors.shape[1]
                    else np.full(vals.size, np.nan))
            control = _stays_below(vals, ctrl, tol) if result.controller_errors.shape[1] else None
            reasons.update(_null_reasons(result, tol, locks, eta_induce=(induce, all_clusters),
                                         eta_control=(control, ctrl if result.controller_errors.shape[1] else None)))
            return MeasuredThresholds("eta", tol, rel, eta_induce=induce, eta_control=control,
                                      cluster_lock=tuple(locks), induce_intervals=induced,
                                      control_intervals=_runs_below(vals, ctrl, tol), diverged=gone, reasons=reasons)
        glob = _stays_below(vals, result.network_error, tol)
    reasons.update(_null_reasons(result, tol, locks, **{"epsilon_window[0]": (induce, all_clusters),
                                                        "epsilon_window[1]": (glob, result.network_error)}))
    return MeasuredThresholds("epsilon", tol, rel, epsilon_window=(induce, glob), cluster_lock=tuple(locks),
                              induce_intervals=induced, diverged=gone, reasons=reasons)


def _null_reasons(result: SweepResult, tol: float | None, locks, **thresholds) -> dict:
    """Why each None threshold is None, keyed by its name on the wire (``cluster_eta[k]`` /
    ``cluster_epsilon[k]`` for ``cluster_lock[k]``; ``thresholds`` maps a name to (value, errors))."""
    top = float(np.max(result.values))
    nontrivial = set(result.nontrivial.tolist())

    def unlocked(err) -> str:
        if tol is None:
            return "every value diverged: no attractor scale to measure the tolerance from"
        if err is None:
            return "no controllers in this sweep"
        last = float(np.asarray(err)[np.argmax(result.values)])
        if not math.isfinite(last):
            return f"diverged at the largest swept value, {top:g}"
        return (f"not synchronized at the largest swept value, {top:g} (error {last:.3g}, tolerance {tol:.3g}): "
                "beyond the swept range")

    out = {}
    for k, lock in enumerate(locks):
        if lock is None:
            out[f"cluster_{result.parameter}[{k}]"] = (
                unlocked(result.cluster_errors[:, k]) if k in nontrivial
                else f"cluster {k} has a single node: nothing to synchronize")
    for name, (value, err) in thresholds.items():
        if value is None:
            out[name] = unlocked(err)
    return out
