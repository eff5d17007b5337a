"""The network kernel's calling convention (its ABI) and the model-independent helpers the kernels link.

A generated kernel module (:mod:`engine.kernels.codegen`) holds ``net_run``, which integrates eqs. (3)-(4)
of the enlarged network: N nodes and M controllers, dx_i/dt = F(x_i; p_i) + eps Gamma (sum_j A_ij x_j +
eta (x_pin(i) - x_i)), for L independent lanes (sweep values of eta or epsilon) at once. Call it only
through :func:`run_network`, with three named tuples:

- :class:`System`, what does not change during a run: the node parameters and the coupling as CSR rows;
- :class:`Lanes`, the state and each lane's (eps, eta), the state advanced in place (made by :func:`lanes`);
- :class:`Measurement`, where the cluster, controller and network errors (Sec. IV.B) are added up, or
  :func:`unmeasured` for a run that only integrates.

Every array is C-contiguous, writable, float64 or int64 as documented on each field, and every scalar a
Python or numpy int or float as documented: numba compiles one machine-code version per combination of
argument types, and the warm-up (:func:`engine.kernels.warm`) compiles exactly the types these tuples
document, so that a real call finds it compiled. The kernel allocates its small scratch (neighbour sums)
itself; :func:`lanes` allocates the state-sized working arrays once, for all the calls on those lanes.

numba passes named tuples of arrays into compiled code by value (the tuple is unboxed into its arrays, no
copy of the data), so the kernel reads ``lanes.X`` as cheaply as a positional argument.

The compiled helpers below (``accumulate_errors``, ``finite_lane0``) are imported by every generated
module, so this file's text is part of each kernel's cache key (:func:`engine.kernels.kernel_key`): numba's
own cache of a kernel would not notice a change here.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit


class System(NamedTuple):
    """The enlarged network of eqs. (3)-(4), fixed for a run; n = N nodes + M controllers."""

    params: np.ndarray  # float64 (n, NPAR): each node's parameter values p_i (mismatch: per node)
    indptr: np.ndarray  # int64 (n + 1,): row i's links are indices/weights[indptr[i]:indptr[i + 1]]
    indices: np.ndarray  # int64: the column j of each link (sorted within a row)
    weights: np.ndarray  # float64: A_ij of each link (the Laplacian rows, the control matrix, gains)
    pin: np.ndarray  # int64 (n,): the node x_pin(i) that node i is pulled towards with gain eta (i: none)


class Lanes(NamedTuple):
    """L lanes integrated side by side, each with its own (eps, eta); the state is advanced in place.
    Make them with :func:`lanes`, which also allocates the kernel's working arrays, once for many calls."""

    X: np.ndarray  # float64 (n, DIM, L): X[i, a, l] is component a of node i in lane l
    eps: np.ndarray  # float64 (L,): the coupling strength epsilon of each lane
    eta: np.ndarray  # float64 (L,): the control gain eta of each lane
    # float64, X's shape: the kernel's working arrays (a stage derivative, the weighted sum of the stages, a
    # stage point), their values meaningless between calls. Made once for many calls rather than by each
    # call: reused buffers stay in cache and mapped (at N = 10^4 with 8 lanes each is 2 MB)
    K1: np.ndarray
    K2: np.ndarray
    T: np.ndarray


def lanes(X: np.ndarray, eps: np.ndarray, eta: np.ndarray) -> Lanes:
    """:class:`Lanes` of the state ``X`` and each lane's ``eps`` and ``eta``, with fresh working arrays."""
    return Lanes(X=X, eps=eps, eta=eta, K1=np.empty_like(X), K2=np.empty_like(X), T=np.empty_like(X))


class Measurement(NamedTuple):
    """Where a run adds up its errors (Sec. IV.B), see :func:`accumulate_errors`."""

    every: int  # add the errors after every ``every``-th step; 0: never (``errors``, ``count`` untouched)
    step0: int  # steps already measured before this call: the sampling instants do not depend on the calls
    observable: int  # the state component a the errors are measured on
    cl_ptr: np.ndarray  # int64 (M + 1,): cluster m is cl_idx[cl_ptr[m]:cl_ptr[m + 1]]
    cl_idx: np.ndarray  # int64 (N,): the nodes of the clusters, cluster after cluster
    n_nodes: int  # N: nodes 0..N-1 are the network, N..N+M-1 the controllers
    n_ctrl: int  # M when the controllers are integrated, else 0 (no controller errors)
    errors: np.ndarray  # float64 (2M + 1, L): the sums of the errors, added to in place
    count: np.ndarray  # int64 (1,): how many times the errors were added, incremented in place
    # float: the period of the observed component, 2 pi for an angle (engine.models' ``periodic``), whose
    # differences are then wrapped into (-period/2, period/2]; 0.0: not periodic
    period: float = 0.0


def unmeasured() -> Measurement:
    """A :class:`Measurement` that measures nothing (``every`` = 0), of the types a measured run uses."""
    return Measurement(every=0, step0=0, observable=0, cl_ptr=np.zeros(2, np.int64), cl_idx=np.zeros(1, np.int64),
                       n_nodes=1, n_ctrl=0, errors=np.zeros((1, 1)), count=np.zeros(1, np.int64), period=0.0)


def run_network(kernel, system: System, lanes: Lanes, measurement: Measurement, *, dt: float, n_steps: int,
                noise: float = 0.0) -> int:
    """Advance ``lanes.X`` by ``n_steps`` steps of the kernel module ``kernel``'s scheme (RK4 for a flow,
    one iteration for a map) with step ``dt``, adding the errors to ``measurement`` on its instants.

    ``noise`` > 0 adds Gaussian noise of amplitude ``noise * sqrt(dt)`` (a map: ``noise``) to every
    component after each step (Sec. IV.C), the same draw in every lane (common random numbers; seed it
    with :func:`seed_rng`). Returns 0, or 1 when the state stopped being finite (checked every 64 steps
    and at the end; ``lanes.X`` then holds values of some later step, and the caller restores its copy).
    Lanes are independent: a lane's result does not depend on which other lanes share the call."""
    return kernel.net_run(system, lanes, measurement, float(dt), int(n_steps), float(noise))


@njit(cache=True, nogil=True)
def seed_rng(seed):
    """Seed numba's per-thread generator (used for the additive noise)."""
    np.random.seed(seed)


@njit(cache=True, nogil=True, boundscheck=False)
def finite_lane0(X):
    # every lane sees every value of every node: summing all of X checks NaN/inf everywhere
    s = 0.0
    for v in X.reshape(-1):
        s += v
    return np.isfinite(s)


@njit(cache=True, nogil=True, inline="always")
def wrapped(d, period):
    # d mapped into (-period/2, period/2]; period 0: d (a component that is not periodic)
    if period == 0.0:
        return d
    return d - period * math.ceil((d - 0.5 * period) / period)


@njit(cache=True, nogil=True, boundscheck=False, inline="always")
def group_mean(X, obs, cl_idx, s0, s1, period, SCR):
    # SCR[l] = the mean of component obs over the nodes cl_idx[s0:s1] (s0 = -1: nodes 0..s1-1), in lane l;
    # periodic: about the group's first node, x_r + mean wrap(x_i - x_r) (accumulate_errors)
    nl = X.shape[2]
    lo = 0 if s0 < 0 else s0
    inv = 1.0 / (s1 - lo)
    r = 0 if s0 < 0 else cl_idx[s0]
    for l in range(nl):
        SCR[l] = 0.0
    for q in range(lo, s1):
        i = q if s0 < 0 else cl_idx[q]
        if period == 0.0:  # the plain sum, bit for bit as before periodic components existed
            for l in range(nl):
                SCR[l] += X[i, obs, l]
        else:
            for l in range(nl):
                SCR[l] += wrapped(X[i, obs, l] - X[r, obs, l], period)
    if period == 0.0:
        for l in range(nl):
            SCR[l] *= inv
    else:
        for l in range(nl):
            SCR[l] = X[r, obs, l] + SCR[l] * inv


@njit(cache=True, nogil=True, boundscheck=False)
def accumulate_errors(X, obs, cl_ptr, cl_idx, n_nodes, n_ctrl, ERR, SCR, period=0.0):
    """Add the instantaneous errors (cluster, controller, network; syncpin.wire) to ERR[2M+1, L] (Sec. IV.B's definitions).

    Row m < M: cluster error sum_{i in V_m} |x_i - xbar_m| / n_m (0 for a trivial cluster);
    row M + m: controller error sum_{i in V_m} |x_i - x_m'| / n_m (0 without controllers);
    row 2M: network error sum_i |x_i - xbar| / N. All on state component ``obs``; SCR[L] is scratch.

    ``period`` > 0 (a periodic component, an angle): every difference is wrapped into (-period/2, period/2],
    and the mean xbar of a group is taken about its first node r, xbar = x_r + mean_i wrap(x_i - x_r), so that
    a group synchronised across the wrap (theta = pi - 0.01 and -pi + 0.01) has the errors of the same group
    away from it (0.01 and 0.01 about pi: the pair's distance 0.02). Exact for a group within half a period
    of its first node, which every nearly synchronised group is.
    """
    M = cl_ptr.shape[0] - 1
    nl = X.shape[2]
    for m in range(M):
        s0 = cl_ptr[m]
        s1 = cl_ptr[m + 1]
        nm = s1 - s0
        if nm == 0:
            continue
        inv = 1.0 / nm
        if nm > 1:
            group_mean(X, obs, cl_idx, s0, s1, period, SCR)
            for q in range(s0, s1):
                i = cl_idx[q]
                for l in range(nl):
                    ERR[m, l] += abs(wrapped(X[i, obs, l] - SCR[l], period)) * inv
        if n_ctrl > 0:
            c = n_nodes + m
            for q in range(s0, s1):
                i = cl_idx[q]
                for l in range(nl):
                    ERR[M + m, l] += abs(wrapped(X[i, obs, l] - X[c, obs, l], period)) * inv
    group_mean(X, obs, cl_idx, -1, n_nodes, period, SCR)
    invn = 1.0 / n_nodes
    for i in range(n_nodes):
        for l in range(nl):
            ERR[2 * M, l] += abs(wrapped(X[i, obs, l] - SCR[l], period)) * invn
