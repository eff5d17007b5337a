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

- ``eta_induce``: every transverse block stable along ``y`` (the clusters synchronise internally), and the
  bursts died out (``eta_burst_lock``, below);
- ``eta_control``: every transverse block and the synchronous modes stable along ``s`` (the network locks
  to the controllers; there ``y = s``), and the pinned quotient, integrated from random starts, within
  ``tolerance`` of its controllers (``eta_quotient_lock``, below);
- ``cluster_thresholds``: for each non-trivial cluster, every block touching it stable along ``y``; a
  cluster whose blocks are stable at eta = 0 along the uncontrolled network's own trajectory is synchronised
  without control (eta 0, ``synchronized_without_control``), as the uncontrolled network shows it (Fig.
  4(b)). That trajectory is not the quotient's: without control the other clusters need not be synchronised
  (Nepal at eps = 0.5: V2 is, V1 and V3 are not, and along the quotient, where they are, V2's blocks are
  unstable). So the network of eq. (1) is integrated from random starts with, per cluster, a perturbed copy
  of the nodes of the clusters of the blocks touching it, its perturbation projected at every
  renormalisation on their zero-sum vectors (a space the dynamics keeps where those clusters are
  synchronised; the projection keeps round-off out of the unstable directions of the others). As the locks
  guard the other thresholds, the cluster's own error in that network (engine.simulate from the same seeds,
  read after ``t_transient``) must be below ``tolerance`` too: bursts with a negative average exponent (Pecora's
  11 nodes at eps = 0.5, cluster {3, 5}: errors 0.004-0.02 x the scale) are not synchronisation.

Each threshold is the smallest eta from which the exponent stays below ``-decay_rate`` on the eta grid
(``decay_rate = 0``, the default: the linear stability boundary). The grid is bracketed and refined around
every crossing, and the crossing interpolated linearly, with an error bar of half the final bracket or the
exponent's statistical uncertainty (batch means) over the slope, whichever is larger.

The finite-time criterion (``finite_time``: what a simulation measures). A sweep starts at random, i.e. with
errors of the attractor's scale, integrates ``run_transient``, then averages each error over a measuring
window ``run_measure`` and reads "locked" where that average is below ``tolerance`` x the scale. An error
that decays at the exponent ``lambda < 0``, ``e^{lambda t}`` relative to the scale, averages over the window
``[t_tr, t_tr + t_me]`` to::

    (1/t_me) int_{t_tr}^{t_tr + t_me} e^{lambda t} dt = e^{lambda t_tr} (1 - e^{lambda t_me}) / (-lambda t_me)

(:func:`window_factor`), which increases with ``lambda``; so the run reads "locked" where ``lambda`` is below
``-r``, the root of ``e^{-r t_tr} (1 - e^{-r t_me}) / (r t_me) = tolerance`` (:func:`finite_time_rate`, solved
with Brent's method; ``t_me = 0`` gives ``ln(1/tolerance) / t_tr``). Reading the error at the end of the
transient alone asks for too fast a decay when the window is long (Rossler, t_tr 100, t_me 500: r = 0.027
against ln(200)/100 = 0.053), which overshoots the measured thresholds of slowly contracting nodes most.
``finite_time`` holds the thresholds read at ``r`` from the same exponents, each guarded by its lock read
after the integration's own ``t_transient`` (docs/reproduction.md compares both readings with sweeps).

Seeds, locks and bursts. The exponents are averaged over several random starts (``seeds``): one start's
exponent is noisy where its curve is flat. Near a crossing of the exponents the synchronous state is stable
but only weakly attracting (bubbling: the average exponent is negative before every orbit of the attractor
is), so from a random start the finite errors die out only at a larger eta. The same integration measures
them, each as the time average over the measuring window on one component over an attractor's scale (Gini's
mean difference, as engine.simulate measures a run), locked below ``tolerance``:

- the quotient lock (control): ``max_l |y_l - s_l|`` over the controllers' scale;
- the bursts (induce): finite copies of every block along ``y``, started at random (a transverse error of
  the attractor's size) and never renormalised, so they follow the nonlinear transverse dynamics with its
  intermittent bursts; ``max_a |z_a - y_l(a)|`` over the quotient's scale.

Each lock is the median over the seeds of the eta from which it stays locked, and the threshold the larger of
it and the exponents' crossing. For the stability boundary the locks are read asymptotically: a weakly
contracting quotient (Rossler's phase) locks on the time scale of its own contraction, far beyond the
exponents' transient, so a second run of the controllers, the quotient and the bursts alone (about a third
of the rows) in the lanes where some exponent is negative reads them after ``lock_transient`` (default
:data:`LOCK_TRANSIENT` = 10 x ``t_transient``); a lane counts as locked after either transient. The
finite-time reading keeps the locks after ``t_transient``.

Per-node parameters (``network.node_params``, :mod:`engine.attributes`): every row takes the parameters of
its cluster (controllers, quotient, the blocks' copies: :func:`_with_params`) or, in the uncontrolled run, of
its node; the clusters never mix parameter values, so each cluster has one F. Eqs. (12)-(13) do not apply
then (the MSF assumes identical nodes), and these thresholds are the prediction.

How. The variational equations are integrated as small finite perturbations (``DELTA`` times the size of
the initial box) renormalised every ``RENORM_TIME`` (Benettin's method), so one run of the generated network
kernel (:mod:`engine.kernels`, eqs. 3-4 with per-lane eta) integrates the controllers, the quotient, every
block and every eta lane together: a block's perturbed copy ``z_a = y_l(a) + xi_a`` obeys
``dz_a/dt = F(z_a) + eps Gamma (sum_m c_lm y_m + sum_a' (B_b)_aa' (z_a' - y_l(a')) + eta (s_l - z_a))``,
which is linear in the states, i.e. one more row of the kernel's coupling matrix. The discretisation error
of the linearisation is O(DELTA), far below the exponents' statistical error.

A coupling function H (``engine.coupling``): the same rows hold. The kernel of an H forms
``sum_j A_ij H(x_j) + eta (H(x_pin) - H(x_i))`` from any row of A, so the row of ``z_a`` receives
``sum_m c_lm H(y_m) + sum_a' (B_b)_aa' (H(z_a') - H(y_l(a'))) + eta (H(s_l) - H(z_a))``, whose linearisation in
``xi = z - y`` is ``sum_a' (B_b)_aa' DH(y_l(a')) xi_a' - eta DH(y_l(a)) xi_a``: the variational equation of the
network's block (each basis vector lives on one cluster, so DH is evaluated on that cluster's trajectory).

Difference coupling G. The controllers' and the quotient's rows stay (a G kernel reads
``sum_m c_lm G(y_m - y_l)``, the quotient of ``sum_j w_ij G(x_j - x_i)`` on an equitable partition), but a
block row is no longer a linear combination of values of rows: G reads differences of two perturbed states.
So each transverse group (cluster level, ``engine.modes.transverse_blocks``: the finest blocks of a group are
not separated, its exponent is the largest of theirs) is a perturbed copy of the network nodes of its
clusters, with W's links among the copies and to the base rows (y, or s for eta_control) of the clusters not
copied, each node pinned to its cluster's controller; the perturbation is projected at every
renormalisation on the zero-sum vectors of each copied cluster (``_System.project``, as for the uncontrolled
run), the invariant transverse space, where the linearisation is ``sum_j w_ij DG(y_m(j) - y_l)(xi_j - xi_i)``.
The bursts are such copies too, started at their base rows plus a random zero-sum error of the attractor's
size and never renormalised; their error is each copied node's distance to its cluster's mean in the copy,
the cluster error a simulation measures. Checked against the matrix rows with G = Gamma d (the same
dynamics): tests/engine/test_coupling_thresholds.py.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.optimize import brentq

from engine import _validate as check
from engine import kernels
from engine.attributes import cluster_parameter_rows, node_parameter_rows
from engine.blocks import block_operators
from engine.control import control_matrix
from engine.partial_control import pinning
from engine.errors import InvalidInput
from engine.modes import transverse_blocks
from engine.models import NodeModel, wrap
from engine.coupling import coupling_norm, parse_coupling
from engine.network import Network
from engine.patterns import Pattern
from engine.simulate import RELATIVE_TOLERANCE, Cancelled, mean_difference, simulate, step_size

__all__ = ["TrajectoryThresholds", "ClusterCrossing", "trajectory_thresholds", "default_eta_max",
           "finite_time_rate", "window_factor", "LOCK_TRANSIENT", "DELTA", "RENORM_TIME", "GRID", "REFINE",
           "DEFAULT_SEEDS", "OBSERVABLE", "FiniteTime", "seed_tuple", "REFINE_LANES", "BATCHES",
           "trajectory_price", "refine_budget", "REFINE_ROW_LANES"]

#: Size of the finite perturbations, relative to the largest side of the model's initial box.
DELTA = 1e-8
#: Renormalisation interval of the perturbations (time units; every 5 iterations for a map).
RENORM_TIME = 0.25
#: Etas of the first pass (evenly spaced on [0, eta_max]); each refinement adds REFINE per bracket.
GRID = 17
REFINE = 8
#: The most etas one refinement round adds (engine.cost prices a round at this many lanes): REFINE in each of
#: up to 12 brackets; with more brackets (a grid's hundreds of clusters each crossing somewhere) each gets
#: fewer, at least its midpoint, the brackets most curves cross in first (:func:`_refinement`).
REFINE_LANES = 12 * REFINE
#: ... and at most this many rows x etas (about 7 MB of Lorenz state): beyond, a lane costs more than the last
#: as the state leaves the caches (case2869pegase, 8607 rows: 88 lanes took 8.3 x the 17-lane first pass), so a
#: large network refines fewer etas per round (:func:`refine_budget`), with the error bars of its brackets.
REFINE_ROW_LANES = 96_000
#: Number of batches for the exponents' standard error (batch means).
BATCHES = 10
#: Seeds (random initial conditions and perturbation directions) of a call that names none: the exponents
#: are averaged over them and the quotient's lock is their median, as a sweep's measured thresholds are.
DEFAULT_SEEDS = tuple(range(8))
#: The locks of the stability boundary are read after this many times the exponents' transient (module
#: docstring): long enough for the slow phase locking of a weakly contracting quotient (Rossler: 100 -> 1000).
LOCK_TRANSIENT = 10.0
#: State component on which the quotient's distance to its controllers is read (engine.simulate's default).
OBSERVABLE = 0


@dataclass(frozen=True)
class ClusterCrossing:
    """Trajectory-aware threshold of one non-trivial cluster: every finest block touching it stable."""

    cluster: int
    eta: float | None
    error: float | None
    #: its blocks are stable at eta = 0, along the uncontrolled trajectory (eta is then 0; Fig. 4(b))
    synchronized_without_control: bool = False


@dataclass(frozen=True)
class FiniteTime:
    """The thresholds a simulation measures that reads "locked" where its errors, averaged over a measuring
    window ``run_measure`` after a transient ``run_transient``, are below ``tolerance`` x the attractor's
    scale: the exponents read at ``decay_rate`` = :func:`finite_time_rate`, guarded by the locks read after
    the integration's own transient (``eta_quotient_lock``, ``eta_burst_lock``: not asymptotically)."""

    decay_rate: float
    run_transient: float
    run_measure: float
    eta_quotient_lock: float | None
    eta_burst_lock: float | None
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
    eta_induce_exponents: float | None   # where the transverse exponents along the quotient cross alone
    eta_control: float | None
    eta_control_error: float | None
    eta_control_exponents: float | None  # where the exponents along the controllers cross alone
    eta_quotient_lock: float | None      # from which the pinned quotient converges to its controllers (median)
    eta_quotient_lock_error: float | None
    quotient_lock_by_seed: tuple         # each seed's (None: never locked on the grid)
    eta_burst_lock: float | None         # from which the blocks' finite copies converge to the quotient (median)
    eta_burst_lock_error: float | None
    burst_lock_by_seed: tuple
    cluster_thresholds: tuple
    eta_induce_upper: float | None  # end of a bounded stable region (None: stable up to eta_max)
    eta_control_upper: float | None
    eta_grid: np.ndarray
    induce_exponent: np.ndarray
    induce_stderr: np.ndarray
    control_exponent: np.ndarray
    control_stderr: np.ndarray
    quotient_error: np.ndarray  # the quotient's distance to its controllers over their scale (median over seeds)
    burst_error: np.ndarray     # the bursts' distance to the quotient over its scale (median over seeds)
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
    burst: np.ndarray           # finite copies of the blocks along y (never renormalised: the bursts)
    burst_base: np.ndarray      # the quotient row each burst row is a copy of
    d_max: float
    num_clusters: int           # rows [0, m) are the controllers s, rows [m, 2m) the quotient y
    #: (indicator E (K x perturbed rows), row-set sizes (K, 1), keep mask): perturbations projected on zero-sum
    #: vectors per row set
    #: (the uncontrolled run's cluster-transverse subspaces); None: not projected
    project: tuple | None = None
    #: the cluster (``_system``) or node (``_uncontrolled_system``) whose parameters each row takes
    row_owner: np.ndarray | None = None
    #: float64[rows, params]: each row's parameters (network.node_params, :func:`_with_params`); None: the model's
    params: np.ndarray | None = None
    #: (indicator E (K x burst rows), row-set sizes (K, 1)): the bursts of a difference coupling start on their
    #: base rows plus a random error of zero sum per copied cluster (transverse only); None: they start at random
    burst_project: tuple | None = None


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

    burst, burst_base = [], []

    def add_blocks(around, group_list):
        """One copy of every block about the rows ``around`` (s or y); ``group_list`` None: the finite,
        never renormalised copies along y that measure the bursts (module docstring)."""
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
            if group_list is None:
                burst.append(z)
                burst_base.append(home)
            else:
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
    add_blocks(y0, None)

    pin = np.concatenate(pin).astype(np.int64)
    row_owner = pin.copy()  # every row pins to its cluster's controller before partial control frees some
    if pinned is not None:  # partial control: rows of unpinned clusters pin to themselves (no eta term)
        row_cluster = np.concatenate([np.arange(m), np.arange(m)] + [op.cluster_of for op in ops] * 2
                                     + [np.arange(m)] + [op.cluster_of for op in ops]).astype(np.int64)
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
        block_clusters=tuple(op.block.clusters for op in ops),
        burst=np.concatenate(burst).astype(np.int64), burst_base=np.concatenate(burst_base).astype(np.int64),
        d_max=d_max, num_clusters=m, row_owner=row_owner)


def _system_g(network: Network, pattern: Pattern, pinned: np.ndarray | None = None) -> _System:
    """The system of :func:`_system` for a difference coupling G (module docstring, "Difference coupling"):
    the controllers, the quotient and the synchronous modes as there (their rows already are the quotient of
    G: sum_m c_lm G(y_m - y_l)), but each transverse group (cluster level, :func:`engine.modes.transverse_blocks`)
    as a perturbed copy of the network nodes of its clusters, coupled through W's links to the other copies
    and to the base rows (y or s) of the clusters not copied, its perturbation projected at every
    renormalisation on the zero-sum vectors of each copied cluster."""
    m = pattern.num_clusters
    c = np.asarray(control_matrix(network, pattern, sparse=True).toarray())
    groups = [g for g in transverse_blocks(network, pattern) if pattern.sizes[list(g.clusters)].sum() > len(g.clusters)]
    w = network.laplacian.tocoo()
    memb = pattern.membership.astype(np.int64)
    rows, cols, vals = [], [], []
    cl, cm = np.nonzero(c)

    def quotient_rows(row0, col0):
        rows.append(row0 + cl)
        cols.append(col0 + cm)
        vals.append(c[cl, cm])

    s0, y0 = 0, m
    quotient_rows(s0, s0)
    quotient_rows(y0, y0)
    pin = [np.arange(m), np.arange(m)]
    row_cluster = [np.arange(m), np.arange(m)]
    pert, base, starts, sets = [], [], [], []
    induce, control = [], []
    burst, burst_base, burst_sets = [], [], []
    nxt = 2 * m

    def add_copies(around, group_list):
        nonlocal nxt
        for g in groups:
            nodes = np.concatenate([np.asarray(pattern.clusters[l], dtype=np.int64) for l in g.clusters])
            copy_of = np.full(network.num_nodes, -1, dtype=np.int64)
            copy_of[nodes] = nxt + np.arange(nodes.size)
            here = copy_of[w.row] >= 0
            rows.append(copy_of[w.row[here]])
            # a neighbour outside the copied clusters is synchronous: its state is its cluster's base row
            cols.append(np.where(copy_of[w.col[here]] >= 0, copy_of[w.col[here]], around + memb[w.col[here]]))
            vals.append(w.data[here])
            pin.append(memb[nodes])
            row_cluster.append(memb[nodes])
            if group_list is None:
                offset = sum(b.size for b in burst)
                for l in g.clusters:
                    k = len(pattern.clusters[l])
                    burst_sets.append(offset + np.arange(k))
                    offset += k
                burst.append(nxt + np.arange(nodes.size))
                burst_base.append(around + memb[nodes])
            else:
                group_list.append(len(starts))
                offset = sum(p.size for p in pert)
                starts.append(offset)
                for l in g.clusters:
                    k = len(pattern.clusters[l])
                    sets.append(offset + np.arange(k))
                    offset += k
                pert.append(nxt + np.arange(nodes.size))
                base.append(around + memb[nodes])
            nxt += nodes.size

    add_copies(y0, induce)
    add_copies(s0, control)
    ys = nxt + np.arange(m)
    quotient_rows(nxt, nxt)
    pin.append(np.arange(m))
    row_cluster.append(np.arange(m))
    control.append(len(starts))
    starts.append(sum(p.size for p in pert))
    pert.append(ys)
    base.append(np.arange(m))
    nxt += m
    add_copies(y0, None)

    pin = np.concatenate(pin).astype(np.int64)
    row_owner = np.concatenate(row_cluster).astype(np.int64)  # the cluster whose parameters each row takes
    if pinned is not None:  # partial control: rows of unpinned clusters pin to themselves (no eta term)
        free = np.flatnonzero(~pinned[np.concatenate(row_cluster)])
        free = free[free >= m]
        pin[free] = free
    a = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(nxt, nxt))
    a.sum_duplicates()
    a.sort_indices()
    npert = sum(p.size for p in pert)
    ind = sp.csr_matrix((np.ones(sum(v.size for v in sets)),
                         (np.concatenate([np.full(v.size, k) for k, v in enumerate(sets)]), np.concatenate(sets))),
                        shape=(len(sets), npert))
    lam = max((float(np.max(np.abs(g.eigenvalues))) for g in groups), default=0.0)
    d_max = max(float(np.max(np.abs(network.laplacian.diagonal()))), float(np.max(np.abs(np.diag(c)))), lam)
    return _System(
        indptr=a.indptr.astype(np.int64), indices=a.indices.astype(np.int64), data=a.data.astype(np.float64),
        pin=pin, num_nodes=nxt,
        pert=np.concatenate(pert).astype(np.int64), base=np.concatenate(base).astype(np.int64),
        starts=np.asarray(starts, dtype=np.int64), induce_groups=np.asarray(induce, dtype=np.int64),
        control_groups=np.asarray(control, dtype=np.int64),
        block_clusters=tuple(tuple(int(l) for l in g.clusters) for g in groups),
        burst=np.concatenate(burst).astype(np.int64), burst_base=np.concatenate(burst_base).astype(np.int64),
        d_max=d_max, num_clusters=m, row_owner=row_owner,
        burst_project=_indicator(burst_sets, sum(b.size for b in burst)),
        # the synchronous modes' rows (the quotient copy) are in no set: kept as they are
        project=(ind.toarray() if npert <= 4096 else ind, np.maximum(np.asarray(ind.sum(axis=1), dtype=np.float64),
                                                                     1.0).reshape(-1, 1), np.ones(npert)))


def _indicator(sets: list, size: int) -> tuple:
    """(indicator of the row sets (K x size), their sizes (K, 1)), as :func:`_projected` takes them."""
    ind = sp.csr_matrix((np.ones(sum(v.size for v in sets)),
                         (np.concatenate([np.full(v.size, k) for k, v in enumerate(sets)] or [np.zeros(0)]),
                          np.concatenate(sets or [np.zeros(0)]))), shape=(len(sets), size))
    return ind, np.maximum(np.asarray(ind.sum(axis=1), dtype=np.float64), 1.0).reshape(-1, 1)


def _transverse_start(su: _System, r: np.ndarray) -> np.ndarray:
    """``r`` (burst rows, DIM) with its mean over each of ``su.burst_project``'s row sets removed."""
    ind, sizes = su.burst_project
    return r - ind.T @ ((ind @ r) / sizes)


def _burst_error(su: _System, X: np.ndarray, obs: int, period: float = 0.0) -> np.ndarray:
    """The bursts' errors on component ``obs`` (burst rows, L): ``z_a - y_l(a)``; for the node copies of a
    difference coupling, each copied node's distance to its copied cluster's mean (the cluster error a
    simulation measures; the copy's synchronous part is the quotient's own, slower, lock). ``period``: an
    angle's differences wrapped into (-pi, pi] (engine.models), before the mean is taken, as
    engine.kernels.runtime.accumulate_errors takes a group's mean about a member."""
    e = wrap(X[su.burst, obs, :] - X[su.burst_base, obs, :], period)
    if su.burst_project is None:
        return e
    ind, sizes = su.burst_project
    return wrap(e - ind.T @ ((ind @ e) / sizes), period)


def _coupled_system(network: Network, pattern: Pattern, coupling, pinned) -> _System:
    """:func:`_system` for Gamma and H (its block rows' coupling is a linear combination of the rows' H-values,
    which the H kernel forms), :func:`_system_g` for a difference coupling G."""
    return (_system_g if coupling.kind == "g" else _system)(network, pattern, pinned)


def _lock_system(su: _System) -> _System:
    """The controllers, the quotient and the bursts of ``su`` alone (no perturbation groups): the long run
    that reads the locks asymptotically (module docstring)."""
    m = su.num_clusters
    keep = np.concatenate([np.arange(2 * m), su.burst])
    new = np.full(su.num_nodes, -1, dtype=np.int64)
    new[keep] = np.arange(keep.size)
    a = sp.csr_matrix((su.data, su.indices, su.indptr), shape=(su.num_nodes, su.num_nodes))[keep][:, keep]
    a.sort_indices()
    empty = np.zeros(0, dtype=np.int64)
    return _System(indptr=a.indptr.astype(np.int64), indices=a.indices.astype(np.int64),
                   data=a.data.astype(np.float64), pin=new[su.pin[keep]], num_nodes=keep.size, pert=empty,
                   base=empty, starts=empty, induce_groups=empty, control_groups=empty, block_clusters=(),
                   burst=new[su.burst], burst_base=su.burst_base, d_max=su.d_max, num_clusters=m,
                   params=None if su.params is None else su.params[keep], burst_project=su.burst_project)


@dataclass(frozen=True, eq=False)
class _Distances:
    """What one seed's integration measures of the finite errors over the measuring window, relative to the
    attractor's scale, per eta lane (L,): ``quotient``, the largest over clusters of the time-averaged
    ``|y_l - s_l|``; ``burst``, the largest over the burst rows of the time-averaged ``|z_a - y_l(a)|`` (both
    on component OBSERVABLE; inf: diverged)."""

    quotient: np.ndarray
    burst: np.ndarray


def _projected(su: _System, v: np.ndarray) -> np.ndarray:
    """``v`` (perturbed rows, ...) on the system's projection subspace (``su.project``), or as it is: zero
    outside the kept rows, and zero sum over each row set (their means removed). Applied at every
    renormalisation, it keeps round-off from leaking into unstable directions outside the subspace."""
    if su.project is None:
        return v
    ind, sizes, keep = su.project
    flat = v.reshape(v.shape[0], -1)
    means = (ind @ flat) / sizes
    return ((flat - ind.T @ means) * keep[:, None]).reshape(v.shape)


def _uncontrolled_system(network: Network, pattern: Pattern, block_clusters: tuple) -> tuple:
    """The uncontrolled network (eq. 1) and, per non-trivial cluster ``l``, a perturbed copy of the nodes of
    the clusters of every block touching ``l``, coupled to the network's other nodes: its perturbations live
    on the transverse vectors (zero sum per cluster) of those clusters, a space the dynamics keeps along a
    trajectory on which they are synchronised (there the other nodes see no perturbation), and its exponent
    says whether ``l`` stays synchronised without control. Returns (system, the cluster of each group)."""
    n = network.num_nodes
    w = network.laplacian.tocoo()
    owners = [l for l in range(pattern.num_clusters) if len(pattern.clusters[l]) > 1]
    rows, cols, vals = [w.row.astype(np.int64)], [w.col.astype(np.int64)], [w.data]
    base, starts, sets = [], [], []
    nxt = n
    for l in owners:
        involved = sorted({c for cl in block_clusters if l in cl for c in cl} | {l})
        nodes = np.concatenate([np.asarray(pattern.clusters[c], dtype=np.int64) for c in involved])
        copy_of = np.full(n, -1, dtype=np.int64)
        copy_of[nodes] = nxt + np.arange(nodes.size)
        here = copy_of[w.row] >= 0  # the copied nodes' links: to a copy where the neighbour is copied too
        rows.append(copy_of[w.row[here]])
        cols.append(np.where(copy_of[w.col[here]] >= 0, copy_of[w.col[here]], w.col[here]))
        vals.append(w.data[here])
        starts.append(nxt - n)
        offset = nxt - n
        for c in involved:
            k = len(pattern.clusters[c])
            sets.append(offset + np.arange(k))
            offset += k
        base.append(nodes)
        nxt += nodes.size
    a = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(nxt, nxt))
    a.sum_duplicates()
    a.sort_indices()
    ind = sp.csr_matrix((np.ones(sum(v.size for v in sets)),
                         (np.concatenate([np.full(v.size, k) for k, v in enumerate(sets)]), np.concatenate(sets))),
                        shape=(len(sets), nxt - n))
    empty = np.zeros(0, dtype=np.int64)
    su = _System(indptr=a.indptr.astype(np.int64), indices=a.indices.astype(np.int64),
                 data=a.data.astype(np.float64), pin=np.arange(nxt, dtype=np.int64), num_nodes=nxt,
                 pert=np.arange(n, nxt, dtype=np.int64), base=np.concatenate(base),
                 starts=np.asarray(starts, dtype=np.int64), induce_groups=np.arange(len(owners)),
                 control_groups=empty, block_clusters=(), burst=empty, burst_base=empty,
                 d_max=float(np.max(np.abs(network.laplacian.diagonal()))), num_clusters=0,
                 # dense while small: the projection runs at every renormalisation, sparse overhead dominates
                 project=(ind.toarray() if ind.shape[1] <= 4096 else ind,
                          np.asarray(ind.sum(axis=1), dtype=np.float64).reshape(-1, 1), np.ones(nxt - n)),
                 row_owner=np.concatenate([np.arange(n)] + base).astype(np.int64))
    return su, owners


def _with_params(su: _System, owner_rows: np.ndarray | None) -> _System:
    """``su`` with each row's parameters, those of its owner (``owner_rows[su.row_owner]``: per cluster or
    per node, :mod:`engine.attributes`); ``su`` itself when the nodes use the model's (None)."""
    if owner_rows is None:
        return su
    return dataclasses.replace(su, params=np.ascontiguousarray(owner_rows[su.row_owner]))


def _exponents(su: _System, mod, model: NodeModel, gamma: np.ndarray, epsilon: float, etas: np.ndarray,
               dt: float, t_transient: float, t_measure: float, seed: int, should_stop) -> tuple:
    """Largest Lyapunov exponent of every perturbation group in every eta lane: (mean, stderr), (G, L); and
    the finite errors (:class:`_Distances`): the quotient's distance to its controllers over the Gini mean
    difference of the controllers' component OBSERVABLE (as engine.simulate measures a run's controller
    errors), and the bursts' distance to the quotient over the quotient's."""
    d, nl, n = model.dim, etas.size, su.num_nodes
    rng = np.random.default_rng(seed)
    box = np.array(model.initial, dtype=np.float64)
    delta = DELTA * max(1.0, float(np.max(box[:, 1] - box[:, 0])))
    x0 = rng.uniform(box[:, 0], box[:, 1], size=(n, d))
    X = np.ascontiguousarray(np.repeat(x0[:, :, None], nl, axis=2))
    groups = su.starts.size
    sizes = np.diff(np.append(su.starts, su.pert.size))
    if groups:
        direction = _projected(su, rng.normal(size=(su.pert.size, d)))
        norms = np.sqrt(np.add.reduceat((direction ** 2).sum(axis=1), su.starts))
        direction *= (delta / np.repeat(norms, sizes))[:, None]
        X[su.pert] = X[su.base] + direction[:, :, None]
    if su.burst_project is not None and su.burst.size:
        r = rng.uniform(box[:, 0], box[:, 1], size=(su.burst.size, d))
        X[su.burst] = X[su.burst_base] + _transverse_start(su, r)[:, :, None]
    P = np.ascontiguousarray(np.repeat(np.array(model.param_values, dtype=np.float64)[None, :], n, axis=0)) \
        if su.params is None else su.params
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
    period = model.period(obs)  # an angle's distances wrap into (-pi, pi] (engine.models, periodic)
    q_sum = np.zeros((m, nl))
    b_sum = np.zeros((su.burst.size, nl))
    scale_every = max(1, (total_intervals - first_measured) // 64)
    scale_buf, y_buf = [], []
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
        if groups:
            diff = _projected(su, X[su.pert] - X[su.base])
            norm = np.sqrt(np.add.reduceat((diff ** 2).sum(axis=1), su.starts, axis=0))  # (G, L)
            norm = np.where(norm > 1e-300 * delta, norm, 1e-300 * delta)  # a collapsed perturbation (maps)
        if interval >= first_measured:
            if groups:
                b = min(BATCHES - 1, (interval - first_measured) // per_batch)
                logs[b] += np.log(norm / delta)
            q_sum += np.abs(wrap(X[m:2 * m, obs, :] - X[:m, obs, :], period))
            b_sum += np.abs(_burst_error(su, X, obs, period))
            if (interval - first_measured) % scale_every == 0:
                scale_buf.append(X[:m, obs, :].copy())
                y_buf.append(X[m:2 * m, obs, :].copy())
        if groups:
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

    def relative(sums, buf):  # (L,): the largest row's time average over the scale of the rows in ``buf``
        samples = np.asarray(buf)  # (instants, m, L)
        scale = np.array([mean_difference(samples[:, :, j], period) for j in range(nl)])
        with np.errstate(divide="ignore", invalid="ignore"):
            out = (sums / max(1, total_intervals - first_measured)).max(axis=0, initial=0.0) / scale
        out[diverged | ~np.isfinite(out)] = np.inf
        return out

    return mean, stderr, _Distances(relative(q_sum, scale_buf), relative(b_sum, y_buf))


def default_eta_max(analysis) -> float | None:
    """Top of the eta grid when the caller gives none: 1.5 x eq. (13)'s eta_control + 1 (the trajectory
    thresholds measured so far lie within 20 % of eqs. 12-13), or None when eq. (13) has no finite value."""
    if analysis.eta_control is None:
        return None
    return 1.5 * float(analysis.eta_control) + 1.0


def window_factor(exponent, t_transient: float, t_measure: float):
    """What is left of an error that decays at ``exponent`` < 0 from 1, averaged over the measuring window
    ``[t_transient, t_transient + t_measure]`` as a sweep averages it (module docstring)::

        e^{lambda t_transient} (1 - e^{lambda t_measure}) / (-lambda t_measure)

    (``e^{lambda t_transient}`` for ``t_measure = 0``); 0 where ``exponent`` is not negative (no decay to
    allow for). Elementwise on arrays."""
    lam = np.minimum(np.asarray(exponent, dtype=np.float64), 0.0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        x = -lam * t_measure
        average = np.where(x > 0, -np.expm1(-x) / np.where(x > 0, x, 1.0), 1.0)
        out = np.exp(lam * t_transient) * average
    return np.where(lam < 0, out, 0.0)


def finite_time_rate(t_transient: float, tolerance: float, t_measure: float = 0.0, *,
                     fields: tuple = ("run_transient", "run_measure")) -> float:
    """The decay rate ``r`` a perturbation of the attractor's size needs for a run to read "locked": its
    relative size ``e^{-r t}``, averaged over the measuring window ``[t_transient, t_transient + t_measure]``
    as a sweep averages its errors, is ``tolerance`` (module docstring)::

        e^{-r t_transient} (1 - e^{-r t_measure}) / (r t_measure) = tolerance

    ``t_measure = 0`` reads the error at the end of the transient: ``r = ln(1/tolerance) / t_transient``.
    ``fields`` name the transient and the window in the caller's request (a sweep's t_transient and
    t_measure); InvalidInput on them when the rate leaves double precision."""
    f_tr, f_me = fields
    if isinstance(tolerance, bool) or not isinstance(tolerance, (int, float)) or not 0 < tolerance < 1:
        raise InvalidInput("tolerance", f"must be a number in (0, 1), got {tolerance!r}")
    for name, v in ((f_tr, t_transient), (f_me, t_measure)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
            raise InvalidInput(name, f"must be a finite number >= 0, got {v!r}")
    if not t_transient + t_measure > 0:
        raise InvalidInput(f_tr, f"the run's transient and measuring window ({f_me}) cannot both be 0")
    log_tol = math.log(tolerance)
    # the window average is below e^{-r t_transient} and below 1 / (r t_measure): either bound brackets the
    # root (a product that underflows to 0 bounds nothing)
    bounds = [-log_tol / t_transient if t_transient > 0 else math.inf,
              1.0 / (tolerance * t_measure) if tolerance * t_measure > 0 else math.inf]
    hi = 2.0 * min(bounds)
    if not math.isfinite(hi):
        field = f_tr if t_transient > 0 else f_me
        raise InvalidInput(field, f"the decay rate that leaves an error at tolerance {tolerance:g} after {f_tr} = "
                                  f"{t_transient:g} and {f_me} = {t_measure:g} overflows double precision: "
                                  f"{field} is too small")
    if t_measure == 0:
        return hi / 2.0

    def excess(r):  # ln(window-averaged relative error) - ln(tolerance): decreasing in r, positive at r = 0
        x = r * t_measure  # ln((1 - e^{-x}) / x), written so that neither a tiny nor a huge x leaves doubles
        average = math.log(-math.expm1(-x) / x) if x > 1e-8 else -0.5 * x
        return -r * t_transient + average - log_tol

    return float(brentq(excess, 1e-12 * hi, hi, xtol=1e-12 * hi, rtol=1e-10))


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


def _refinement(brackets: dict, refine: int, budget: int) -> np.ndarray:
    """The etas one refinement round adds: ``refine`` evenly inside every bracket ``(lo, hi)`` of ``brackets``
    (bracket -> how many curves cross in it), as long as that is at most ``budget`` etas; else
    ``budget // len(brackets)`` in each, or, with more brackets than ``budget``, the midpoints of the
    ``budget`` brackets most curves cross in (lowest first among equals). A bracket refined less keeps its
    honest error bar (half the bracket, :func:`_crossing`)."""
    order = sorted(brackets, key=lambda b: (-brackets[b], b))
    per = refine if len(order) * refine <= budget else max(1, budget // max(1, len(order)))
    keep = sorted(order[:budget]) if per * len(order) > budget else sorted(order)
    if not keep or per < 1:
        return np.zeros(0)
    return np.unique(np.concatenate([np.linspace(lo, hi, per + 2)[1:-1] for lo, hi in keep]))


def refine_budget(rows: int, refine_lanes: int = REFINE_LANES) -> int:
    """The most etas one refinement round of a system of ``rows`` integrated rows adds: ``refine_lanes``, and
    at most :data:`REFINE_ROW_LANES` rows x etas, but never fewer than REFINE (one bracket's worth)."""
    return int(min(int(refine_lanes), max(REFINE, REFINE_ROW_LANES // max(1, int(rows)))))


def trajectory_price(network: Network, pattern: Pattern, model: NodeModel, gamma, *, epsilon: float,
                     eta_max: float, t_transient: float = 100.0, t_measure: float = 400.0, seeds=DEFAULT_SEEDS,
                     lock_transient: float | None = None, grid: int = GRID, refine_lanes: int = REFINE_LANES,
                     rounds: int = 2, dt: float | None = None, max_steps: int | None = None):
    """The price of :func:`trajectory_thresholds` with these arguments (its defaults, and this module's
    constants): ``engine.cost.trajectory_cost`` (a ``TrajectoryCost``), the one the service refuses
    ``POST /v1/thresholds`` and an eta sweep's prediction with, and :func:`trajectory_thresholds` reports its
    progress by. ``seeds``: a count, or the seeds themselves; InvalidInput as ``engine.cost.run_steps``."""
    from engine import cost

    count = seeds if isinstance(seeds, int) and not isinstance(seeds, bool) else len(seed_tuple(seeds))
    lock = LOCK_TRANSIENT * float(t_transient) if lock_transient is None else float(lock_transient)
    return cost.trajectory_cost(network, pattern, model, gamma, epsilon=epsilon, eta_max=eta_max,
                                t_transient=t_transient, t_measure=t_measure, seeds=count, lock_transient=lock,
                                grid=grid, refine_lanes=refine_budget(3 * network.num_nodes, refine_lanes),
                                rounds=rounds, renorm_time=RENORM_TIME, typical_refine=REFINE,
                                batches=BATCHES, dt=dt,
                                max_steps=cost.MAX_STEPS if max_steps is None else max_steps)


class _Progress:
    """The share of the priced work done (engine.cost.trajectory_cost's parts, by node-steps), handed to
    ``on_progress`` through the runs' own polls of ``should_stop`` (every 64 renormalisation intervals of
    :func:`_exponents`) and engine.simulate's ``on_progress``; at most every 0.05 s, and 1.0 at the end. A
    run smaller than its price (a refinement round with fewer lanes, no long run) skips the rest of its share."""

    def __init__(self, on_progress, should_stop, price=None, rounds: int = 0, discrete: bool = False):
        import time

        self._clock, self.discrete = time.monotonic, discrete
        self.on_progress, self.should_stop = on_progress, should_stop
        shares = {} if price is None else {name: c.node_steps for name, c in price.parts}
        refinement = shares.pop("refinement", 0.0)
        shares.update({("refinement", r): refinement / max(1, rounds) for r in range(rounds)})
        self.price = {} if price is None else {name: c for name, c in price.parts}
        self.total = sum(shares.values()) or 1.0
        self.start, at = {}, 0.0
        for name in ("grid", *[("refinement", r) for r in range(rounds)], "locks", "uncontrolled", "simulation"):
            self.start[name] = at
            at += shares.get(name, 0.0)
        self.share = shares
        self.reported, self.last = -1.0, -math.inf

    @classmethod
    def of(cls, on_progress, should_stop, network, pattern, model, gamma, *, rounds, **kw) -> "_Progress":
        if on_progress is None:
            return cls(None, should_stop)
        return cls(on_progress, should_stop, trajectory_price(network, pattern, model, gamma, rounds=rounds,
                                                              max_steps=2 ** 62, **kw), int(rounds), model.discrete)

    def _report(self, at: float, force: bool = False) -> None:
        frac = min(1.0, max(self.reported, at / self.total))
        now = self._clock()
        if frac > self.reported and (force or now - self.last >= 0.05):
            self.reported, self.last = frac, now
            self.on_progress(frac)

    def poll(self, part, lanes: int, k: int, seeds: int, rows: int, t_transient: float, t_measure: float):
        """The ``should_stop`` of seed ``k``'s :func:`_exponents` run in ``part`` (``rows`` x ``lanes``)."""
        if self.on_progress is None or part not in self.start or part not in self.share:
            return self.should_stop
        c = self.price[part if isinstance(part, str) else "refinement"]
        # this run's share: its node-steps (rows x lanes x steps as priced), at most its seed's of the part
        width = min(self.share[part] / seeds, float(rows) * lanes * c.steps)
        start = self.start[part] + k * width
        renorm = 5 if self.discrete else max(1, int(round(RENORM_TIME / c.dt)))
        calls = [0]

        def should_stop():
            self._report(start + width * min(1.0, calls[0] * 64 * renorm / max(1, c.steps)))
            calls[0] += 1
            return self.should_stop is not None and self.should_stop()

        return should_stop

    def follow(self, part: str, k: int, seeds: int):
        """engine.simulate's ``on_progress`` of seed ``k``'s run in ``part``."""
        if self.on_progress is None or part not in self.share:
            return None
        width = self.share[part] / seeds
        start = self.start[part] + k * width
        return lambda f: self._report(start + width * float(f))

    def done(self, part) -> None:
        """``part`` has ended (or did not run): its whole share is done."""
        if self.on_progress is None or part not in self.start:
            return
        self._report(self.start[part] + self.share.get(part, 0.0),
                     force=part == "simulation")


def trajectory_thresholds(network: Network, pattern: Pattern, model: NodeModel, coupling, epsilon: float, *,
                          eta_max: float, t_transient: float = 100.0, t_measure: float = 400.0,
                          seeds=DEFAULT_SEEDS, grid: int = GRID, refine: int = REFINE, rounds: int = 2,
                          dt: float | None = None, decay_rate: float = 0.0, tolerance: float = RELATIVE_TOLERANCE,
                          run_transient: float | None = 100.0, run_measure: float = 500.0,
                          lock_transient: float | None = None, should_stop=None,
                          clusters=None, refine_lanes: int = REFINE_LANES,
                          on_progress=None) -> TrajectoryThresholds:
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
    run_transient, run_measure : float or None, float
        Also read the thresholds at the finite-time rate :func:`finite_time_rate` of a run with this
        transient and measuring window (engine.simulate's defaults, 100 and 500): what such a simulation
        measures at lock tolerance ``tolerance`` (``finite_time`` of the result, from the same exponents; its
        locks are read after ``t_transient``, so give ``t_transient = run_transient`` to predict a run).
        None: not read.
    lock_transient : float, optional
        The transient after which the locks are read for the stability boundary (module docstring; default
        :data:`LOCK_TRANSIENT` x ``t_transient``); not above ``t_transient``: no second run, the locks of
        the boundary are those after ``t_transient``.
    clusters : list of int, optional
        Partial control (:func:`engine.partial_control.pinning`): only these clusters are pinned, at the eta of the
        grid; the others follow the network alone (their blocks' exponents then need no eta to be read).
    refine_lanes : int
        The most etas one refinement round adds (default :data:`REFINE_LANES`, and at most
        :data:`REFINE_ROW_LANES` rows x etas: :func:`refine_budget`, :func:`_refinement`), so that
        :func:`trajectory_price` bounds the work.
    on_progress : callable, optional
        ``on_progress(fraction)``: the share of the priced work (``engine.cost.trajectory_cost``, by
        node-steps) done, at most every 0.05 s of wall time and at the end (1.0), from the calling thread.
    """
    check.positive("epsilon", epsilon)
    check.positive("eta_max", eta_max)
    check.nonnegative("t_transient", t_transient)
    check.positive("t_measure", t_measure)
    check.nonnegative("decay_rate", decay_rate)
    check.finite("tolerance", tolerance, lo=0.0, hi=1.0, lo_open=True, hi_open=True)
    seeds = seed_tuple(seeds)
    lock_transient = LOCK_TRANSIENT * float(t_transient) if lock_transient is None else lock_transient
    if isinstance(lock_transient, bool) or not isinstance(lock_transient, (int, float)) \
            or not math.isfinite(lock_transient) or lock_transient < 0:
        raise InvalidInput("lock_transient", f"must be a finite number >= 0, got {lock_transient!r}")
    if pattern.nontrivial.size == 0:
        raise InvalidInput("pattern", "every cluster has a single node: there are no transverse modes")
    gamma = parse_coupling(model, coupling)
    su = _coupled_system(network, pattern, gamma, None if clusters is None else pinning(pattern, 1.0, clusters,
                                                                                       field="").pinned)
    su = _with_params(su, cluster_parameter_rows(network, pattern, model) if network.node_params else None)
    mod = kernels.load(model, gamma)
    if dt is None:
        dt = step_size(model, su.d_max, coupling_norm(gamma, model), float(epsilon), float(eta_max))
    progress = _Progress.of(on_progress, should_stop, network, pattern, model, gamma, epsilon=epsilon,
                            eta_max=eta_max, t_transient=t_transient, t_measure=t_measure, seeds=len(seeds),
                            lock_transient=lock_transient, grid=grid, refine_lanes=refine_lanes, rounds=rounds,
                            dt=dt)

    def run(etas, part="grid"):  # every seed over the lanes ``etas``: exponents averaged, finite errors per seed
        got = [_exponents(su, mod, model, gamma, epsilon, etas, dt, t_transient, t_measure, int(sd),
                          progress.poll(part, etas.size, k, len(seeds), su.num_nodes, t_transient, t_measure))
               for k, sd in enumerate(seeds)]
        mean, se = _combine([g[0] for g in got], [g[1] for g in got])
        return mean, se, {k: np.array([getattr(g[2], k) for g in got]) for k in _Distances.__dataclass_fields__}

    # before the first pass: a bad run_transient or run_measure is refused before any work
    finite_rate = None if run_transient is None else finite_time_rate(run_transient, tolerance, run_measure)
    rates = [float(decay_rate)] + ([] if finite_rate is None else [finite_rate])
    # the locks read: (distance, asymptotic) -- asymptotic for the boundary, after t_transient for finite_time
    kinds = [(what, True) for what in ("quotient", "burst")]
    if finite_rate is not None:
        kinds += [(what, False) for what in ("quotient", "burst")]
    etas = np.linspace(0.0, float(eta_max), int(grid))
    window = float(etas[1] - etas[0]) if etas.size > 1 else float(eta_max)
    mean, se, dist = run(etas)
    progress.done("grid")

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

    def locks(etas, dist, what, long=None):  # per seed, and the median (inf: never locked on the grid)
        locked = dist[what] < tolerance
        if long is not None:  # asymptotically: locked after the integration's transient, or after the long one
            locked |= long[what] < tolerance
        per_seed = np.array([_locked_from(etas, row) for row in locked])
        return per_seed, float(np.median(per_seed))

    for round_ in range(int(rounds)):
        brackets: dict = {}  # (lo, hi) -> how many curves cross (or locks start) in it
        for rate in rates:
            (ind, ind_se), (ctl, ctl_se), cl = curves(mean, se, rate)
            for lam, sd in [(ind, ind_se), (ctl, ctl_se)] + list(cl.values()):
                _, _, br, _ = _crossing(etas, lam, sd, window)
                if br is not None and br[1] - br[0] > 1e-9 * eta_max:
                    brackets[br] = brackets.get(br, 0) + 1
        for what in ("quotient", "burst"):  # around the locks after t_transient (the long run comes after)
            per_seed, _ = locks(etas, dist, what)
            if np.isfinite(per_seed).any():  # the grid steps below the seeds' middle locks (the median's neighbourhood)
                k, ordered = len(seeds), np.sort(per_seed)
                for v in {float(ordered[(k - 1) // 2]), float(ordered[k // 2])}:
                    i = int(np.searchsorted(etas, v))
                    if math.isfinite(v) and 0 < i < etas.size and etas[i] - etas[i - 1] > 1e-9 * eta_max:
                        br = (float(etas[i - 1]), float(etas[i]))
                        brackets[br] = brackets.get(br, 0) + 1
        if not brackets:
            break
        new = _refinement(brackets, int(refine), refine_budget(su.num_nodes, refine_lanes))
        new = new[~np.isin(new, etas)]
        if new.size == 0:
            break
        m2, s2, d2 = run(new, ("refinement", round_))
        progress.done(("refinement", round_))
        order = np.argsort(np.concatenate([etas, new]), kind="stable")
        etas = np.concatenate([etas, new])[order]
        mean = np.concatenate([mean, m2], axis=1)[:, order]
        se = np.concatenate([se, s2], axis=1)[:, order]
        dist = {k: np.concatenate([dist[k], d2[k]], axis=-1)[..., order] for k in dist}

    # the locks read asymptotically: a second run of the controllers, the quotient and the bursts alone, read
    # after ``lock_transient``, in the lanes where a lock is still open: its exponents negative (elsewhere
    # the threshold is above the lane anyway) and some seed not locked after t_transient already
    long = {k: np.full_like(v, np.inf) for k, v in dist.items()}
    (ind0, _), (ctl0, _), _ = curves(mean, se, 0.0)
    lanes = np.flatnonzero(((ctl0 < 0) & ~np.all(dist["quotient"] < tolerance, axis=0))
                           | ((ind0 < 0) & ~np.all(dist["burst"] < tolerance, axis=0)))
    if lanes.size and lock_transient > t_transient:
        lsu = _lock_system(su)
        got = [_exponents(lsu, mod, model, gamma, epsilon, etas[lanes], dt, lock_transient, t_measure, int(sd),
                          progress.poll("locks", lanes.size, k, len(seeds), lsu.num_nodes, lock_transient,
                                        t_measure))[2] for k, sd in enumerate(seeds)]
        for k in long:
            long[k][:, lanes] = np.array([getattr(g, k) for g in got])
    # each cluster's blocks along the uncontrolled network's own trajectory (eta = 0, one lane)
    usu, owners = _uncontrolled_system(network, pattern, su.block_clusters)
    usu = _with_params(usu, node_parameter_rows(network, model) if network.node_params else None)
    progress.done("locks")
    got = [_exponents(usu, mod, model, gamma, epsilon, np.zeros(1), dt, t_transient, t_measure, int(sd),
                      progress.poll("uncontrolled", 1, k, len(seeds), usu.num_nodes, t_transient, t_measure))
           for k, sd in enumerate(seeds)]
    free_mean, _ = _combine([g[0] for g in got], [g[1] for g in got])
    uncontrolled = {l: float(free_mean[g, 0]) for g, l in enumerate(owners)}
    # ... guarded, as the other thresholds are, by the cluster's own error in the uncontrolled network from
    # random starts (engine.simulate, eq. 1): a negative average exponent with bursts is not synchronised
    runs = [simulate(network, pattern, model, coupling, epsilon, None, t_transient=t_transient, t_measure=t_measure,
                     dt=dt, seed=int(sd), should_stop=should_stop,
                     on_progress=progress.follow("simulation", k, len(seeds)))
            for k, sd in enumerate(seeds)]
    progress.done("simulation")
    with np.errstate(invalid="ignore", divide="ignore"):
        free_error = np.median([run.cluster_errors / run.scale for run in runs], axis=0)  # NaN: diverged
    reasons = {}
    read_locks = {}
    for what, asymptotic in kinds:
        per_seed, lock = locks(etas, dist, what, long if asymptotic else None)
        finite = per_seed[np.isfinite(per_seed)]
        key = ("" if asymptotic else "finite_time.") + f"eta_{what}_lock"
        if math.isfinite(lock):
            # the standard error of a median (1.2533 sigma / sqrt(n)), at least half the grid step there
            i = int(np.searchsorted(etas, lock))
            step = float(etas[i] - etas[i - 1]) if 0 < i < etas.size else window
            lock_err = max(0.5 * step, 1.2533 * float(np.std(finite)) / math.sqrt(len(seeds)))
        else:
            lock, lock_err = None, None
            subject = ("the pinned quotient is" if what == "quotient" else
                       "the blocks' finite copies along the pinned quotient (bursts) are")
            target = "its controllers'" if what == "quotient" else "the quotient's"
            after = lock_transient if asymptotic and lock_transient > t_transient else t_transient
            reasons[key] = (f"in {len(seeds) - finite.size} of {len(seeds)} seeds {subject} not within {tolerance:g} x "
                            f"{target} scale after {after:g} time units at eta = {etas[-1]:g}")
        read_locks[(what, asymptotic)] = (lock, lock_err, per_seed, key)

    def read(rate, asymptotic, prefix=""):
        """The thresholds where the exponents (shifted by ``rate``) cross 0, guarded by the locks, with their
        reasons."""
        (ind, ind_se), (ctl, ctl_se), cl = curves(mean, se, rate)

        def bounded(key, upper):
            if upper is not None:
                reasons[prefix + key] = (f"stable (exponents below -{rate:g}) only up to eta ~ {upper:.4g}: above it "
                                         "the exponents are positive again or the integration diverges (a bounded "
                                         "stable region)")

        def guarded(name, crossing, what, no_crossing):
            """The larger of the exponents' crossing and the lock of ``what``, or None with its reason."""
            eta, err = crossing
            lock, lock_err, _, lock_key = read_locks[(what, asymptotic)]
            if eta is None:
                reasons[prefix + name] = no_crossing
                return None, None
            if lock is None:
                reasons[prefix + name] = f"the exponents cross at eta ~ {eta:.4g}, but {reasons[lock_key]}"
                return None, None
            return (eta, err) if eta >= lock else (lock, lock_err)

        eta_x, err_x, _, up_i = _crossing(etas, ind, ind_se, window)
        bounded("eta_induce_upper", up_i)
        eta_i, err_i = guarded("eta_induce", (eta_x, err_x), "burst",
                               f"no eta in [0, {eta_max:g}] brings every transverse exponent below -{rate:g}")
        eta_lin, err_lin, _, up_c = _crossing(etas, ctl, ctl_se, window)
        bounded("eta_control_upper", up_c)
        eta_c, err_c = guarded("eta_control", (eta_lin, err_lin), "quotient",
                               f"no eta in [0, {eta_max:g}] brings every exponent along the controllers' "
                               f"trajectory below -{rate:g}")
        per_cluster = []
        for k, (l, (lam, sd)) in enumerate(cl.items()):
            eta, err, _, up = _crossing(etas, lam, sd, window)
            if uncontrolled.get(l, math.inf) < -rate and free_error[l] < tolerance:
                # its own blocks are stable along the uncontrolled network's trajectory: synchronised without
                # control, as the uncontrolled network shows it (Fig. 4(b)), whatever the quotient says
                reasons[prefix + f"cluster_thresholds[{k}].synchronized_without_control"] = (
                    f"cluster {l} is synchronised at eta = 0: the blocks touching it have exponent "
                    f"{uncontrolled[l]:.3g} along the uncontrolled network's trajectory, and its error there is "
                    f"{free_error[l]:.2g} x the attractor's scale (median over the seeds)"
                    + ("" if eta is None or eta == 0 else f" (along the pinned quotient they are stable from eta "
                                                         f"~ {eta:.4g})"))
                per_cluster.append(ClusterCrossing(int(l), 0.0, 0.0, synchronized_without_control=True))
                continue
            per_cluster.append(ClusterCrossing(int(l), eta, err))
            bounded(f"cluster_thresholds[{k}].upper", up)
            if eta is None:
                reasons[prefix + f"cluster_thresholds[{k}]"] = (f"no eta in [0, {eta_max:g}] stabilises every block "
                                                                f"touching cluster {l}")
        return dict(eta_induce=eta_i, eta_induce_error=err_i, eta_induce_exponents=eta_x, eta_control=eta_c,
                    eta_control_error=err_c, eta_control_exponents=eta_lin, cluster_thresholds=tuple(per_cluster),
                    eta_induce_upper=up_i, eta_control_upper=up_c), (ind - rate, ind_se, ctl - rate, ctl_se)

    main, (ind, ind_se, ctl, ctl_se) = read(float(decay_rate), True)
    finite_time = None
    if finite_rate is not None:
        ft, _ = read(finite_rate, False, "finite_time.")
        finite_time = FiniteTime(
            decay_rate=finite_rate, run_transient=float(run_transient), run_measure=float(run_measure),
            eta_quotient_lock=read_locks[("quotient", False)][0], eta_burst_lock=read_locks[("burst", False)][0],
            **{k: ft[k] for k in ("eta_induce", "eta_induce_error", "eta_control", "eta_control_error",
                                  "cluster_thresholds")})
    with np.errstate(invalid="ignore"):
        quotient_error, burst_error = np.median(dist["quotient"], axis=0), np.median(dist["burst"], axis=0)
    q_lock, q_err, q_seeds, _ = read_locks[("quotient", True)]
    b_lock, b_err, b_seeds, _ = read_locks[("burst", True)]

    def by_seed(per_seed):
        return tuple(None if not math.isfinite(v) else float(v) for v in per_seed)

    return TrajectoryThresholds(
        **main, eta_quotient_lock=q_lock, eta_quotient_lock_error=q_err, quotient_lock_by_seed=by_seed(q_seeds),
        eta_burst_lock=b_lock, eta_burst_lock_error=b_err, burst_lock_by_seed=by_seed(b_seeds), eta_grid=etas,
        induce_exponent=ind, induce_stderr=ind_se, control_exponent=ctl, control_stderr=ctl_se,
        quotient_error=quotient_error, burst_error=burst_error, finite_time=finite_time, decay_rate=float(decay_rate),
        tolerance=float(tolerance), epsilon=float(epsilon), t_transient=float(t_transient),
        t_measure=float(t_measure), dt=float(dt), seed=int(seeds[0]), seeds=tuple(int(v) for v in seeds),
        reasons=reasons)
