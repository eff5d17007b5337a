"""Trajectory-aware thresholds (beyond the paper): Lyapunov exponents along the pinned quotient trajectory.

Eqs. (12), (13) and (29) linearise about an isolated node's chaotic trajectory (the MSF, eq. 10). In the
network, a pinned cluster moves on another trajectory, driven by the other clusters and by its controller.
This module linearises about the trajectories the network actually follows:

- the controllers ``s_l`` (eq. 4): ``ds_l/dt = F(s_l) + eps sum_m c_lm Gamma s_m`` (C of eq. 2);
- the clusters' synchronous solution ``y_l`` (the quotient dynamics with pinning, eq. 3 on the
  cluster-synchronous manifold): ``dy_l/dt = F(y_l) + eps sum_m c_lm Gamma y_m + eta eps Gamma (s_l - y_l)``.

Along them, the variational equation of each finest transverse block (:mod:`engine.blocks`; basis vectors
``a`` on cluster ``l(a)``, coupling ``B_b = Q_b' W Q_b``)::

    d xi_a/dt = DF(y_l(a)) xi_a + eps Gamma sum_a' (B_b)_aa' xi_a' - eta eps Gamma xi_a

and of the synchronous modes about the controllers, ``de_l/dt = DF(s_l) e_l + eps Gamma sum_m c_lm e_m -
eta eps Gamma e_l``. Their largest Lyapunov exponents decide:

- ``eta_induce``: every transverse block stable along ``y`` (the clusters synchronise internally);
- ``eta_control``: every transverse block and the synchronous modes stable along ``s`` (the network locks
  to the controllers; there ``y = s``), and the pinned quotient, integrated from random starts, within
  ``tolerance`` of its controllers (``eta_quotient_lock``, below);
- ``cluster_thresholds``: for each non-trivial cluster, every block touching it stable along ``y``.

Each threshold is the smallest eta from which the exponent stays below ``-decay_rate`` on the eta grid
(``decay_rate = 0``, the default: the linear stability boundary). A simulation that starts at the
attractor's scale and reads "locked" at ``tolerance x scale`` after ``t_transient`` sees a pattern only where
perturbations decay at least at ``ln(1/tolerance) / t_transient`` (:func:`finite_time_rate`); read at that
rate (``run_transient``; the result's ``finite_time``, from the same exponents) the thresholds predict what
such a run measures (docs/reproduction.md compares both). The grid is bracketed and refined around every
crossing, and the crossing interpolated linearly, with an error bar of half the final bracket or the
exponent's statistical uncertainty (batch means) over the slope, whichever is larger.

Seeds and the quotient's lock. The exponents are averaged over several random starts (``seeds``): one start's
exponent is noisy where its curve is flat. Near the crossing of the control exponents the controlled state is
stable but only weakly attracting (bubbling: the average exponent is negative before every orbit of the
attractor is), so from a random start the pinned quotient reaches its controllers only at a larger eta. The
same integration measures it: the time average over the measuring window of ``max_l |y_l - s_l|`` on one
component, over the controllers' attractor scale (Gini's mean difference, as engine.simulate measures a
run), locked below ``tolerance``. ``eta_quotient_lock`` is the median over the seeds of the eta from which it
stays locked, and ``eta_control`` the larger of it and the exponents' crossing.

How. The variational equations are integrated as small finite perturbations (``DELTA`` times the size of
the initial box) renormalised every ``RENORM_TIME`` (Benettin's method), so one run of the generated network
kernel (:mod:`engine.kernels`, eqs. 3-4 with per-lane eta) integrates the controllers, the quotient, every
block and every eta lane together: a block's perturbed copy ``z_a = y_l(a) + xi_a`` obeys
``dz_a/dt = F(z_a) + eps Gamma (sum_m c_lm y_m + sum_a' (B_b)_aa' (z_a' - y_l(a')) + eta (s_l - z_a))``,
which is linear in the states, i.e. one more row of the kernel's coupling matrix. The discretisation error
of the linearisation is O(DELTA), far below the exponents' statistical error.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from engine import kernels
from engine.blocks import block_operators
from engine.control import control_matrix, pinning
from engine.errors import InvalidInput
from engine.modes import transverse_blocks
from engine.models import NodeModel
from engine.msf import coupling_matrix
from engine.network import Network
from engine.patterns import Pattern
from engine.simulate import RELATIVE_TOLERANCE, Cancelled, mean_difference, step_size

__all__ = ["TrajectoryThresholds", "ClusterCrossing", "trajectory_thresholds", "default_eta_max",
           "finite_time_rate", "DELTA", "RENORM_TIME", "GRID", "REFINE", "DEFAULT_SEEDS", "OBSERVABLE", "FiniteTime",
           "seed_tuple"]

#: Size of the finite perturbations, relative to the largest side of the model's initial box.
DELTA = 1e-8
#: Renormalisation interval of the perturbations (time units; every 5 iterations for a map).
RENORM_TIME = 0.25
#: Etas of the first pass (evenly spaced on [0, eta_max]); each refinement adds REFINE per bracket.
GRID = 17
REFINE = 8
#: Number of batches for the exponents' standard error (batch means).
BATCHES = 10
#: Seeds (random initial conditions and perturbation directions) of a call that names none: the exponents
#: are averaged over them and the quotient's lock is their median, as a sweep's measured thresholds are.
DEFAULT_SEEDS = tuple(range(8))
#: State component on which the quotient's distance to its controllers is read (engine.simulate's default).
OBSERVABLE = 0


@dataclass(frozen=True)
class ClusterCrossing:
    """Trajectory-aware threshold of one non-trivial cluster: every finest block touching it stable."""

    cluster: int
    eta: float | None
    error: float | None


@dataclass(frozen=True)
class FiniteTime:
    """The thresholds read at ``decay_rate = ln(1/tolerance) / run_transient`` from the same exponents: what
    a simulation that reads "locked" at ``tolerance`` x the attractor's scale after ``run_transient``
    measures (a perturbation of the attractor's size must shrink by ``1/tolerance`` within the transient)."""

    decay_rate: float
    run_transient: float
    eta_induce: float | None
    eta_induce_error: float | None
    eta_control: float | None
    eta_control_error: float | None
    cluster_thresholds: tuple


@dataclass(frozen=True, eq=False)
class TrajectoryThresholds:
    """Result of :func:`trajectory_thresholds` (module docstring). ``eta_grid`` holds every eta integrated
    (sorted); ``induce_exponent`` the largest transverse exponent along the quotient trajectory there,
    ``control_exponent`` the largest exponent of all modes along the controllers' trajectory, with
    ``*_stderr`` their standard errors. None values have their reason in ``reasons``."""

    eta_induce: float | None
    eta_induce_error: float | None
    eta_control: float | None
    eta_control_error: float | None
    eta_control_exponents: float | None  # where the exponents along the controllers cross alone
    eta_quotient_lock: float | None      # from which the pinned quotient reaches its controllers (median)
    eta_quotient_lock_error: float | None
    quotient_lock_by_seed: tuple         # each seed's (None: never locked on the grid)
    cluster_thresholds: tuple
    eta_induce_upper: float | None  # end of a bounded stable region (None: stable up to eta_max)
    eta_control_upper: float | None
    eta_grid: np.ndarray
    induce_exponent: np.ndarray
    induce_stderr: np.ndarray
    control_exponent: np.ndarray
    control_stderr: np.ndarray
    quotient_error: np.ndarray  # the quotient's distance to its controllers over their scale (median over seeds)
    finite_time: "FiniteTime | None"
    epsilon: float
    t_transient: float
    t_measure: float
    dt: float
    seed: int  # the first of ``seeds``
    seeds: tuple
    decay_rate: float = 0.0
    tolerance: float = RELATIVE_TOLERANCE
    reasons: dict = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class _System:
    """The enlarged system integrated by the network kernel: rows of A, pins, and the perturbation groups."""

    indptr: np.ndarray
    indices: np.ndarray
    data: np.ndarray
    pin: np.ndarray
    num_nodes: int
    pert: np.ndarray        # perturbed copies, grouped contiguously
    base: np.ndarray        # the node each copy is a perturbation of
    starts: np.ndarray      # start of each group in ``pert`` (np.add.reduceat offsets)
    induce_groups: np.ndarray   # group ids: blocks along y
    control_groups: np.ndarray  # group ids: blocks along s, and the synchronous modes along s
    block_clusters: tuple       # clusters touched by each block (same order as induce_groups)
    d_max: float
    num_clusters: int           # rows [0, m) are the controllers s, rows [m, 2m) the quotient y


def _system(network: Network, pattern: Pattern, pinned: np.ndarray | None = None) -> _System:
    m = pattern.num_clusters
    c = np.asarray(control_matrix(network, pattern, sparse=True).toarray())
    ops = block_operators(network, pattern, transverse_blocks(network, pattern))
    rows, cols, vals = [], [], []
    cl, cm = np.nonzero(c)

    def quotient_rows(row0, col0):  # row0 + l: sum_m c_lm x_(col0 + m)
        rows.append(row0 + cl)
        cols.append(col0 + cm)
        vals.append(c[cl, cm])

    s0, y0 = 0, m
    quotient_rows(s0, s0)  # controllers
    quotient_rows(y0, y0)  # clusters' synchronous solution
    pin = [np.arange(m), np.arange(m)]
    pert, base, starts = [], [], []
    induce, control = [], []
    nxt = 2 * m

    def add_blocks(around, group_list):
        nonlocal nxt
        for op in ops:
            k = op.cluster_of.size
            z = nxt + np.arange(k)
            home = around + op.cluster_of
            # sum_m c_lm x_m of the base cluster, plus B_b (z - base)
            for a in range(k):
                l = int(op.cluster_of[a])
                nz = np.flatnonzero(c[l])
                rows.append(np.full(nz.size, z[a]))
                cols.append(around + nz)
                vals.append(c[l, nz])
            rr, cc = np.meshgrid(np.arange(k), np.arange(k), indexing="ij")
            rows.append(z[rr.ravel()])
            cols.append(z[cc.ravel()])
            vals.append(op.coupling.ravel())
            rows.append(z[rr.ravel()])
            cols.append(home[cc.ravel()])
            vals.append(-op.coupling.ravel())
            pin.append(op.cluster_of.astype(np.int64))  # pinned to the controller of its cluster
            group_list.append(len(starts))
            starts.append(sum(p.size for p in pert))
            pert.append(z)
            base.append(home)
            nxt += k

    add_blocks(y0, induce)
    add_blocks(s0, control)
    # the synchronous modes about the controllers: a perturbed copy of the quotient, pinned to s
    ys = nxt + np.arange(m)
    quotient_rows(ys[0] if m else nxt, ys[0] if m else nxt)
    pin.append(np.arange(m))
    control.append(len(starts))
    starts.append(sum(p.size for p in pert))
    pert.append(ys)
    base.append(np.arange(m))
    nxt += m

    pin = np.concatenate(pin).astype(np.int64)
    if pinned is not None:  # partial control: rows of unpinned clusters pin to themselves (no eta term)
        row_cluster = np.concatenate([np.arange(m), np.arange(m)] + [op.cluster_of for op in ops] * 2
                                     + [np.arange(m)]).astype(np.int64)
        free = np.flatnonzero(~pinned[row_cluster])
        free = free[free >= m]  # the controllers are never pinned
        pin[free] = free
    a = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(nxt, nxt))
    a.sum_duplicates()
    a.sort_indices()
    lam = max((float(np.max(np.abs(op.block.eigenvalues))) for op in ops), default=0.0)
    d_max = max(float(np.max(np.abs(network.laplacian.diagonal()))), float(np.max(np.abs(np.diag(c)))), lam)
    return _System(
        indptr=a.indptr.astype(np.int64), indices=a.indices.astype(np.int64), data=a.data.astype(np.float64),
        pin=pin, num_nodes=nxt,
        pert=np.concatenate(pert).astype(np.int64), base=np.concatenate(base).astype(np.int64),
        starts=np.asarray(starts, dtype=np.int64), induce_groups=np.asarray(induce, dtype=np.int64),
        control_groups=np.asarray(control, dtype=np.int64),
        block_clusters=tuple(op.block.clusters for op in ops), d_max=d_max, num_clusters=m)


def _exponents(su: _System, mod, model: NodeModel, gamma: np.ndarray, epsilon: float, etas: np.ndarray,
               dt: float, t_transient: float, t_measure: float, seed: int, should_stop) -> tuple:
    """Largest Lyapunov exponent of every perturbation group in every eta lane: (mean, stderr), (G, L); and
    the quotient's distance to its controllers relative to their attractor's scale, (L,): the time average
    over the measuring window of max_l |y_l - s_l| on component OBSERVABLE, over the Gini mean difference
    of that component of the controllers (as engine.simulate measures a run's controller errors)."""
    d, nl, n = model.dim, etas.size, su.num_nodes
    rng = np.random.default_rng(seed)
    box = np.array(model.initial, dtype=np.float64)
    delta = DELTA * max(1.0, float(np.max(box[:, 1] - box[:, 0])))
    x0 = rng.uniform(box[:, 0], box[:, 1], size=(n, d))
    X = np.ascontiguousarray(np.repeat(x0[:, :, None], nl, axis=2))
    groups = su.starts.size
    sizes = np.diff(np.append(su.starts, su.pert.size))
    direction = rng.normal(size=(su.pert.size, d))
    norms = np.sqrt(np.add.reduceat((direction ** 2).sum(axis=1), su.starts))
    direction *= (delta / np.repeat(norms, sizes))[:, None]
    X[su.pert] = X[su.base] + direction[:, :, None]
    P = np.ascontiguousarray(np.repeat(np.array(model.param_values, dtype=np.float64)[None, :], n, axis=0))
    eps = np.full(nl, float(epsilon))
    eta = np.ascontiguousarray(etas, dtype=np.float64)
    system = kernels.System(params=P, indptr=su.indptr, indices=su.indices, weights=su.data, pin=su.pin)
    lanes, unmeasured = kernels.lanes(X, eps, eta), kernels.unmeasured()
    renorm = 5 if model.discrete else max(1, int(round(RENORM_TIME / dt)))
    n_tr = int(round(t_transient / dt))
    n_me = max(renorm * BATCHES, int(round(t_measure / dt)))
    total_intervals = (n_tr + n_me) // renorm
    first_measured = n_tr // renorm
    logs = np.zeros((BATCHES, groups, nl))
    per_batch = max(1, (total_intervals - first_measured) // BATCHES)
    diverged = np.zeros(nl, dtype=bool)
    m, obs = su.num_clusters, OBSERVABLE
    q_sum = np.zeros((m, nl))
    scale_every = max(1, (total_intervals - first_measured) // 64)
    scale_buf = []
    for interval in range(total_intervals):
        if should_stop is not None and interval % 64 == 0 and should_stop():
            raise Cancelled()
        before = X.copy()
        status = kernels.run_network(mod, system, lanes, unmeasured, dt=dt, n_steps=renorm)
        if status != 0:
            # some lane blew up (the kernel checks the sum over all lanes and stops every lane there): that
            # lane is unstable, its exponent counts as +inf; the others are redone from the saved state with
            # the diverged lanes replaced by a copy of a finite one (lanes are independent)
            with np.errstate(over="ignore", invalid="ignore"):
                bad = ~np.isfinite(X).all(axis=(0, 1)) | (np.abs(np.nan_to_num(X, nan=np.inf)).max(axis=(0, 1))
                                                          > 1e150)
            diverged |= bad
            ok = np.flatnonzero(~diverged)
            if ok.size == 0 or not bad.any():
                diverged[:] = True  # not attributable to a lane: every lane is unstable here
                break
            X[:] = before
            X[:, :, diverged] = before[:, :, ok[:1]]
            status = kernels.run_network(mod, system, lanes, unmeasured, dt=dt, n_steps=renorm)
            if status != 0:  # another lane went in the same interval: it is found on the next interval's check
                X[:] = before
                X[:, :, diverged] = before[:, :, ok[:1]]
        diff = X[su.pert] - X[su.base]
        norm = np.sqrt(np.add.reduceat((diff ** 2).sum(axis=1), su.starts, axis=0))  # (G, L)
        norm = np.where(norm > 1e-300 * delta, norm, 1e-300 * delta)  # a collapsed perturbation (maps)
        if interval >= first_measured:
            b = min(BATCHES - 1, (interval - first_measured) // per_batch)
            logs[b] += np.log(norm / delta)
            q_sum += np.abs(X[m:2 * m, obs, :] - X[:m, obs, :])
            if (interval - first_measured) % scale_every == 0:
                scale_buf.append(X[:m, obs, :].copy())
        X[su.pert] = X[su.base] + diff * np.repeat(delta / norm, sizes, axis=0)[:, None, :]
    counts = np.array([min(per_batch, max(0, (total_intervals - first_measured) - b * per_batch))
                       if b < BATCHES - 1 else (total_intervals - first_measured) - (BATCHES - 1) * per_batch
                       for b in range(BATCHES)], dtype=np.float64)
    tau = renorm * dt
    rate = logs / np.maximum(counts, 1)[:, None, None] / tau  # (BATCHES, G, L)
    mean = logs.sum(axis=0) / (counts.sum() * tau)
    stderr = rate.std(axis=0, ddof=1) / math.sqrt(BATCHES)
    mean[:, diverged] = np.inf
    stderr[:, diverged] = 0.0
    samples = np.asarray(scale_buf)  # (instants, m, L)
    scale = np.array([mean_difference(samples[:, :, j]) for j in range(nl)])
    with np.errstate(divide="ignore", invalid="ignore"):
        quotient = (q_sum / max(1, total_intervals - first_measured)).max(axis=0) / scale
    quotient[diverged | ~np.isfinite(quotient)] = np.inf
    return mean, stderr, quotient


def default_eta_max(analysis) -> float | None:
    """Top of the eta grid when the caller gives none: 1.5 x eq. (13)'s eta_control + 1 (the trajectory
    thresholds measured so far lie within 20 % of eqs. 12-13), or None when eq. (13) has no finite value."""
    if analysis.eta_control is None:
        return None
    return 1.5 * float(analysis.eta_control) + 1.0


def finite_time_rate(t_transient: float, tolerance: float) -> float:
    """The decay rate a perturbation of the attractor's size needs to fall below ``tolerance`` (relative to
    that size) within ``t_transient``: ``ln(1/tolerance) / t_transient`` (module docstring)."""
    if not (0 < tolerance < 1) or not t_transient > 0:
        raise InvalidInput("tolerance", "needs 0 < tolerance < 1 and t_transient > 0")
    return math.log(1.0 / tolerance) / t_transient


def _stable_run(stable: np.ndarray) -> tuple[int, int] | None:
    """(first, last) grid index of the stable run that counts: the one that reaches the top of the grid, or
    else the longest (a bounded stable region; the lowest of equally long ones). None if nothing is stable."""
    if not stable.any():
        return None
    edges = np.flatnonzero(np.diff(np.concatenate([[0], stable.astype(np.int8), [0]])))
    runs = list(zip(edges[::2], edges[1::2] - 1))
    return runs[-1] if stable[-1] else max(runs, key=lambda r: (r[1] - r[0], -r[0]))


def _crossing(etas: np.ndarray, lam: np.ndarray, se: np.ndarray, window: float) -> tuple:
    """(eta, error, bracket, upper) of the stable run of ``lam < 0`` on the grid: the run that reaches the top
    of the grid (a threshold MSF: the smallest eta from which ``lam`` stays negative), or else the longest
    run (a bounded stable region, or divergence above it), whose upper end is ``upper`` (None when the run
    reaches the top). All None if ``lam`` is never negative. ``bracket`` is the grid interval that holds the
    lower crossing (None at eta = 0).

    The crossing is interpolated linearly inside the bracket. Near a threshold the exponent is noisy (its
    standard error ``se`` is a few hundredths), so the error bar is the largest of: half the bracket; the
    standard error over the slope of a straight-line fit to the exponents within ``window`` of the crossing;
    and the distance to that fit's root.
    """
    run = _stable_run(lam < 0)
    if run is None:
        return None, None, None, None
    first, last = run
    upper = None
    if last < lam.size - 1:
        a, b = float(lam[last]), float(lam[last + 1])
        f = a / (a - b) if math.isfinite(b) and b - a > 0 else 0.5
        upper = float(etas[last] + f * (etas[last + 1] - etas[last]))
    if first == 0:
        return 0.0, 0.0, None, upper
    i = int(first - 1)
    lo, hi = float(etas[i]), float(etas[i + 1])
    l0, l1 = float(lam[i]), float(lam[i + 1])
    frac = l0 / (l0 - l1) if math.isfinite(l0) and l0 - l1 > 0 else 1.0
    eta = lo + frac * (hi - lo)
    error = 0.5 * (hi - lo)
    near = (np.abs(etas - eta) <= window) & np.isfinite(lam) & (etas <= etas[last])
    if near.sum() >= 3:
        slope, icpt = np.polyfit(etas[near], lam[near], 1)
        if slope < 0:
            error = float(max(error, float(np.max(se[near])) / -slope, abs(eta + icpt / slope)))
    return eta, error, (lo, hi), upper


def seed_tuple(seeds=None) -> tuple:
    """The seeds a call runs: ``None`` gives :data:`DEFAULT_SEEDS`, one integer a single seed; InvalidInput
    on ``seeds`` unless one or more distinct integers >= 0. (The service prices a request with it.)"""
    if seeds is None:
        return DEFAULT_SEEDS
    seeds = (seeds,) if isinstance(seeds, (int, np.integer)) and not isinstance(seeds, bool) else tuple(seeds)
    if not seeds or any(isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0 for v in seeds) \
            or len(set(seeds)) != len(seeds):
        raise InvalidInput("seeds", "must be one or more distinct integers >= 0")
    return seeds


def _locked_from(etas: np.ndarray, locked: np.ndarray) -> float:
    """Where the quotient's locked run (:func:`_stable_run`, as the exponents are read) starts on the grid;
    inf: never locked."""
    run = _stable_run(locked)
    return math.inf if run is None else float(etas[run[0]])


def _combine(means, ses) -> tuple:
    """Exponents averaged over seeds, with the standard error of that average (independent seeds)."""
    mean = np.mean(means, axis=0)
    se = np.sqrt(np.sum(np.square(ses), axis=0)) / len(ses)
    return mean, se


def trajectory_thresholds(network: Network, pattern: Pattern, model: NodeModel, coupling, epsilon: float, *,
                          eta_max: float, t_transient: float = 100.0, t_measure: float = 400.0,
                          seeds=DEFAULT_SEEDS, grid: int = GRID, refine: int = REFINE, rounds: int = 2,
                          dt: float | None = None, decay_rate: float = 0.0, tolerance: float = RELATIVE_TOLERANCE,
                          run_transient: float | None = 100.0, should_stop=None,
                          clusters=None) -> TrajectoryThresholds:
    """eta_induce, eta_control and per-cluster thresholds from Lyapunov exponents along the pinned quotient
    trajectory (module docstring).

    Parameters
    ----------
    eta_max : float
        Upper end of the eta grid (e.g. 1.5 x eq. 13's ``sigma_c / eps``); a threshold above it is None.
    t_transient, t_measure : float
        Time discarded, then time averaged, for each exponent (time units; iterations for a map).
    seeds : int or sequence of int
        Random starts (initial conditions of every row, perturbation directions); the exponents are averaged
        over them, the quotient's lock is their median (default :data:`DEFAULT_SEEDS`, eight).
    grid, refine, rounds : int
        ``grid`` evenly spaced etas on [0, eta_max], then ``rounds`` refinements with ``refine`` etas inside
        every bracket that holds a crossing. Each round is one kernel run per seed over all its etas as lanes.
    decay_rate : float
        The exponent thresholds ask for exponents below ``-decay_rate`` (0: the stability boundary; see
        :func:`finite_time_rate`). The exponents reported are the raw ones.
    tolerance : float
        The quotient counts as locked to its controllers where its time-averaged distance to them is below
        ``tolerance`` x their attractor's scale (engine.simulate's relative lock tolerance, 0.005).
    run_transient : float or None
        Also read the thresholds at the finite-time rate ``ln(1/tolerance) / run_transient``
        (:func:`finite_time_rate`): what a simulation with that transient and lock tolerance measures
        (``finite_time`` of the result, from the same exponents). None: not read.
    clusters : list of int, optional
        Partial control (:func:`engine.control.pinning`): only these clusters are pinned, at the eta of the
        grid; the others follow the network alone (their blocks' exponents then need no eta to be read).
    """
    if isinstance(epsilon, bool) or not isinstance(epsilon, (int, float)) or not math.isfinite(epsilon) \
            or epsilon <= 0:
        raise InvalidInput("epsilon", f"must be a finite number > 0, got {epsilon!r}")
    if isinstance(eta_max, bool) or not isinstance(eta_max, (int, float)) or not math.isfinite(eta_max) \
            or eta_max <= 0:
        raise InvalidInput("eta_max", f"must be a finite number > 0, got {eta_max!r}")
    for name, v in (("t_transient", t_transient), ("t_measure", t_measure)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0 \
                or (name == "t_measure" and v <= 0):
            raise InvalidInput(name, f"must be a finite number {'> 0' if name == 't_measure' else '>= 0'}")
    if isinstance(decay_rate, bool) or not isinstance(decay_rate, (int, float)) or not math.isfinite(decay_rate) \
            or decay_rate < 0:
        raise InvalidInput("decay_rate", f"must be a finite number >= 0, got {decay_rate!r}")
    if isinstance(tolerance, bool) or not isinstance(tolerance, (int, float)) or not 0 < tolerance < 1:
        raise InvalidInput("tolerance", f"must be a number in (0, 1), got {tolerance!r}")
    seeds = seed_tuple(seeds)
    if pattern.nontrivial.size == 0:
        raise InvalidInput("pattern", "every cluster has a single node: there are no transverse modes")
    gamma = coupling_matrix(coupling, model.dim)
    su = _system(network, pattern, None if clusters is None else pinning(pattern, 1.0, clusters,
                                                                        field="").pinned)
    mod = kernels.load(model, gamma)
    if dt is None:
        dt = step_size(model, su.d_max, float(np.linalg.norm(gamma, 2)), float(epsilon), float(eta_max))

    def run(etas):  # every seed over the lanes ``etas``: exponents averaged, quotient distance per seed
        got = [_exponents(su, mod, model, gamma, epsilon, etas, dt, t_transient, t_measure, int(sd), should_stop)
               for sd in seeds]
        mean, se = _combine([g[0] for g in got], [g[1] for g in got])
        return mean, se, np.array([g[2] for g in got])  # quotient: (S, L)

    etas = np.linspace(0.0, float(eta_max), int(grid))
    window = float(etas[1] - etas[0]) if etas.size > 1 else float(eta_max)
    mean, se, quot = run(etas)

    rates = [float(decay_rate)] if run_transient is None else [float(decay_rate),
                                                                finite_time_rate(run_transient, tolerance)]

    def curves(mean, se, rate):
        mean = mean + rate
        ind = mean[su.induce_groups].max(axis=0)
        ind_se = se[su.induce_groups].max(axis=0)
        ctl = mean[su.control_groups].max(axis=0)
        ctl_se = se[su.control_groups].max(axis=0)
        per = {}
        for g, clusters in zip(su.induce_groups.tolist(), su.block_clusters):
            for l in clusters:
                per.setdefault(l, []).append(g)
        cl = {l: (mean[gs].max(axis=0), se[gs].max(axis=0)) for l, gs in sorted(per.items())}
        return (ind, ind_se), (ctl, ctl_se), cl

    def quotient_locks(etas, quot):  # per seed, and the median (inf: never locked on the grid)
        per_seed = np.array([_locked_from(etas, q < tolerance) for q in quot])
        return per_seed, float(np.median(per_seed))

    for _ in range(int(rounds)):
        brackets = set()
        for rate in rates:
            (ind, ind_se), (ctl, ctl_se), cl = curves(mean, se, rate)
            for lam, sd in [(ind, ind_se), (ctl, ctl_se)] + list(cl.values()):
                _, _, br, _ = _crossing(etas, lam, sd, window)
                if br is not None and br[1] - br[0] > 1e-9 * eta_max:
                    brackets.add(br)
        per_seed, _ = quotient_locks(etas, quot)
        if np.isfinite(per_seed).any():  # the grid steps below the seeds' middle locks (the median's neighbourhood)
            k, ordered = len(seeds), np.sort(per_seed)
            for v in {float(ordered[(k - 1) // 2]), float(ordered[k // 2])}:
                i = int(np.searchsorted(etas, v))
                if math.isfinite(v) and 0 < i < etas.size and etas[i] - etas[i - 1] > 1e-9 * eta_max:
                    brackets.add((float(etas[i - 1]), float(etas[i])))
        if not brackets:
            break
        new = np.unique(np.concatenate([np.linspace(lo, hi, int(refine) + 2)[1:-1] for lo, hi in sorted(brackets)]))
        new = new[~np.isin(new, etas)]
        if new.size == 0:
            break
        m2, s2, q2 = run(new)
        order = np.argsort(np.concatenate([etas, new]), kind="stable")
        etas = np.concatenate([etas, new])[order]
        mean = np.concatenate([mean, m2], axis=1)[:, order]
        se = np.concatenate([se, s2], axis=1)[:, order]
        quot = np.concatenate([quot, q2], axis=1)[:, order]

    reasons = {}
    per_seed, lock = quotient_locks(etas, quot)
    finite = per_seed[np.isfinite(per_seed)]
    if math.isfinite(lock):
        # the standard error of a median (1.2533 sigma / sqrt(n)), at least half the grid step there
        i = int(np.searchsorted(etas, lock))
        step = float(etas[i] - etas[i - 1]) if 0 < i < etas.size else window
        lock_err = max(0.5 * step, 1.2533 * float(np.std(finite)) / math.sqrt(len(seeds)))
    else:
        lock, lock_err = None, None
        reasons["eta_quotient_lock"] = (f"in {len(seeds) - finite.size} of {len(seeds)} seeds the pinned quotient is "
                                        f"not within {tolerance:g} x its controllers' scale at eta = {etas[-1]:g}")

    def read(rate, prefix=""):
        """The thresholds where the exponents (shifted by ``rate``) cross 0, with their reasons."""
        (ind, ind_se), (ctl, ctl_se), cl = curves(mean, se, rate)

        def bounded(key, upper):
            if upper is not None:
                reasons[prefix + key] = (f"stable (exponents below -{rate:g}) only up to eta ~ {upper:.4g}: above it "
                                         "the exponents are positive again or the integration diverges (a bounded "
                                         "stable region)")

        eta_i, err_i, _, up_i = _crossing(etas, ind, ind_se, window)
        bounded("eta_induce_upper", up_i)
        if eta_i is None:
            reasons[prefix + "eta_induce"] = f"no eta in [0, {eta_max:g}] brings every transverse exponent below -{rate:g}"
        eta_lin, err_lin, _, up_c = _crossing(etas, ctl, ctl_se, window)
        bounded("eta_control_upper", up_c)
        if eta_lin is None:
            reasons[prefix + "eta_control"] = (f"no eta in [0, {eta_max:g}] brings every exponent along the "
                                               f"controllers' trajectory below -{rate:g}")
            eta_c, err_c = None, None
        elif lock is None:
            eta_c, err_c = None, None
            reasons[prefix + "eta_control"] = ("the exponents along the controllers cross at eta ~ "
                                               f"{eta_lin:.4g}, but {reasons['eta_quotient_lock']}")
        else:
            eta_c, err_c = (eta_lin, err_lin) if eta_lin >= lock else (lock, lock_err)
        per_cluster = []
        for k, (l, (lam, sd)) in enumerate(cl.items()):
            eta, err, _, up = _crossing(etas, lam, sd, window)
            per_cluster.append(ClusterCrossing(int(l), eta, err))
            bounded(f"cluster_thresholds[{k}].upper", up)
            if eta is None:
                reasons[prefix + f"cluster_thresholds[{k}]"] = (f"no eta in [0, {eta_max:g}] stabilises every block "
                                                                f"touching cluster {l}")
        return dict(eta_induce=eta_i, eta_induce_error=err_i, eta_control=eta_c, eta_control_error=err_c,
                    eta_control_exponents=eta_lin, cluster_thresholds=tuple(per_cluster), eta_induce_upper=up_i,
                    eta_control_upper=up_c), (ind - rate, ind_se, ctl - rate, ctl_se)

    main, (ind, ind_se, ctl, ctl_se) = read(float(decay_rate))
    finite_time = None
    if run_transient is not None:
        ft, _ = read(rates[1], "finite_time.")
        finite_time = FiniteTime(decay_rate=rates[1], run_transient=float(run_transient), **{
            k: ft[k] for k in ("eta_induce", "eta_induce_error", "eta_control", "eta_control_error",
                               "cluster_thresholds")})
    with np.errstate(invalid="ignore"):
        quotient_error = np.median(quot, axis=0)
    return TrajectoryThresholds(
        **main, eta_quotient_lock=lock, eta_quotient_lock_error=lock_err,
        quotient_lock_by_seed=tuple(None if not math.isfinite(v) else float(v) for v in per_seed), eta_grid=etas,
        induce_exponent=ind, induce_stderr=ind_se, control_exponent=ctl, control_stderr=ctl_se,
        quotient_error=quotient_error, finite_time=finite_time, decay_rate=float(decay_rate),
        tolerance=float(tolerance), epsilon=float(epsilon), t_transient=float(t_transient),
        t_measure=float(t_measure), dt=float(dt), seed=int(seeds[0]), seeds=tuple(int(v) for v in seeds),
        reasons=reasons)
