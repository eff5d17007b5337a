"""The control network of a pattern (paper eq. 2 with docs/paper-notes.md erratum 5)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from engine.errors import InvalidInput
from engine.network import Network
from engine.patterns import Pattern

__all__ = ["control_matrix", "cluster_indicator", "DENSE_NETWORK_LIMIT", "Pinning", "pinning", "PinnedBlock",
           "PartialControlPrediction", "predict_partial_control"]

#: Networks up to this many nodes are handled with dense arrays: a sparse matrix operation costs ~50-100 us
#: of fixed overhead whatever its size, dense products of such sizes cost microseconds (the Nepal analysis
#: spent 3 of its 6 ms in scipy.sparse before this).
DENSE_NETWORK_LIMIT = 256


def cluster_indicator(pattern: Pattern, *, dense: bool = False):
    """The N x M 0/1 matrix ``U`` with ``u_il = 1`` iff node ``i`` is in cluster ``l`` (eq. 11): CSR, or a
    dense array with ``dense=True`` (small networks, see ``DENSE_NETWORK_LIMIT``)."""
    n = pattern.membership.size
    if dense:
        u = np.zeros((n, pattern.num_clusters))
        u[np.arange(n), pattern.membership] = 1.0
        return u
    return sp.csr_matrix((np.ones(n), (np.arange(n), pattern.membership)),
                         shape=(n, pattern.num_clusters))


def control_matrix(network: Network, pattern: Pattern, *, sparse: bool = False):
    """Coupling matrix C of the control network, one controller per cluster.

    ``c_lm = sum_{i in V_l} sum_{j in V_m} w_ij / n_l`` for ``l != m`` (eq. 2): the average weight a node of
    cluster ``l`` receives from cluster ``m``; links are directed (``c_lm != c_ml`` in general). The diagonal
    is ``c_ll = -sum_{m != l} c_lm`` (erratum 5), so intra-cluster links drop out and C is a Laplacian.
    Controller ``l`` pins every node of ``V_l`` (eq. 4); C is similar to the synchronous block D of W
    (``D = N^(1/2) C N^(-1/2)``, ``N = diag(n_l)``), so its spectrum is real and equals D's.

    Returns a dense float64[M, M] array, or a CSR matrix with ``sparse=True`` (for M in the thousands).
    """
    if network.num_nodes <= DENSE_NETWORK_LIMIT:
        u = cluster_indicator(pattern, dense=True)
        lap = network.laplacian.toarray()
        between = u.T @ (lap - np.diag(np.diag(lap))) @ u
        np.fill_diagonal(between, 0.0)
        c = between / pattern.sizes[:, None]
        c[np.diag_indices_from(c)] = -c.sum(axis=1)
        return sp.csr_matrix(c) if sparse else c
    u = cluster_indicator(pattern)
    between = (u.T @ network.adjacency @ u).tocsr()
    between.setdiag(0.0)
    between.eliminate_zeros()
    c = sp.diags(1.0 / pattern.sizes) @ between
    c = (c - sp.diags(np.asarray(c.sum(axis=1)).ravel())).tocsr()
    c.sort_indices()
    return c if sparse else c.toarray()


# --- partial control ---------------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class Pinning:
    """Which clusters are pinned and how strongly: ``gains[l]`` is the eta of cluster ``l`` (0: not pinned).

    ``uniform`` is the common eta when every pinned cluster has the same one (``control: {eta, clusters}``),
    else None (``control: {eta: [one per cluster]}``). Each node of cluster ``l`` is pinned to controller
    ``l`` with strength ``gains[l] * eps`` (eq. 4); the controllers stay coupled through C (eq. 3)."""

    gains: np.ndarray
    uniform: float | None

    @property
    def pinned(self) -> np.ndarray:
        return self.gains > 0


def pinning(pattern: Pattern, eta, clusters=None, *, field: str = "control") -> Pinning:
    """The per-cluster gains of ``control: {eta, clusters}`` (only the listed clusters, all at eta; every
    cluster when ``clusters`` is None) or ``control: {eta: [one value per cluster]}``. Errors name
    ``<field>.eta`` / ``<field>.clusters[k]`` (just ``clusters[k]`` with ``field=""``)."""
    m = pattern.num_clusters

    def at(name):
        return f"{field}.{name}" if field else name

    def number(v, f):
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not np.isfinite(v) \
                or v < 0:
            raise InvalidInput(f, f"must be a finite number >= 0, got {v!r}")
        return float(v)

    if isinstance(eta, (list, tuple, np.ndarray)):
        if clusters is not None:
            raise InvalidInput(at("clusters"), "give either one eta per cluster or eta with clusters, not both")
        if len(eta) != m:
            raise InvalidInput(at("eta"), f"one value per cluster: the pattern has {m} clusters, got {len(eta)}")
        gains = np.array([number(v, at(f"eta[{k}]")) for k, v in enumerate(eta)])
        return Pinning(gains, None)
    value = number(eta, at("eta"))
    if clusters is None:
        return Pinning(np.full(m, value), value)
    if not isinstance(clusters, (list, tuple, np.ndarray)):
        raise InvalidInput(at("clusters"), "give a list of cluster indices")
    gains = np.zeros(m)
    seen: set = set()
    for k, l in enumerate(clusters):
        if isinstance(l, bool) or not isinstance(l, (int, np.integer)) or not 0 <= l < m:
            raise InvalidInput(at(f"clusters[{k}]"), f"must be a cluster index 0..{m - 1}, got {l!r}")
        if int(l) in seen:
            raise InvalidInput(at(f"clusters[{k}]"), f"cluster {l} is listed twice")
        seen.add(int(l))
        gains[int(l)] = value
    return Pinning(gains, value)


@dataclass(frozen=True, eq=False)
class PinnedBlock:
    """One finest transverse block under partial control: its eigenvalues ``mu`` of ``B_b - G_b`` (``G`` the
    pinning gains on the block's modes, descending), whether ``eps * |mu|`` is stable for every mode, and the
    smallest common eta on the block's pinned clusters that makes it so (``None`` with a reason)."""

    clusters: tuple
    pinned: tuple
    eigenvalues: np.ndarray
    stable: bool | None
    eta: float | None


@dataclass(frozen=True, eq=False)
class PartialControlPrediction:
    """What partial control does to a pattern (see :func:`predict_partial_control`).

    ``clusters_synchronized[l]``: every finest block touching cluster ``l`` is stable (None for a single
    node). ``controller_eigenvalues``: spectrum of ``D - diag(gains)`` (the errors between the clusters'
    synchronous states and their controllers, coupled through C); ``controlled``: every shifted mode,
    transverse and synchronous, is stable, i.e. the whole network locks onto the controllers.
    ``controller_eta``: the smallest common eta on the pinned clusters from which ``D - eta P`` (``P`` the
    pinned clusters) is stable, the synchronous half of eq. (13) under these pins (None with a reason)."""

    blocks: tuple
    clusters_synchronized: tuple
    controller_eigenvalues: np.ndarray | None
    controlled: bool | None
    reasons: dict
    controller_eta: float | None = None


def _all_stable(mu: np.ndarray, stability, epsilon: float) -> bool:
    s = epsilon * np.abs(mu)
    return bool(all(any(lo < x and (hi is None or x < hi) for lo, hi in stability.intervals) for x in s))


def predict_partial_control(network: Network, pattern: Pattern, pins: Pinning, stability, epsilon: float,
                            *, modes=None) -> PartialControlPrediction:
    """Predict partial control (eqs. 3-4 with per-cluster gains; eq. 29 generalised).

    Linearised about the cluster-synchronous state, pinning adds ``-eps * G (x) Gamma`` with ``G`` the
    diagonal of the nodes' gains. ``G = sum_l g_l E_l`` lies in the algebra generated by W and the cluster
    indicators ``E_l``, so every finest transverse block (:mod:`engine.blocks`) stays invariant and its
    modes obey ``eps (B_b - G_b)``; in the block's basis (each vector on one cluster) ``G_b`` is the diagonal
    of the gains of the vectors' clusters. A block of pinned clusters only has eigenvalues ``lambda - eta``
    (eq. 29: ``eta > sigma_c/eps - |lambda_1|``); a block mixing pinned and unpinned clusters needs the
    eigenvalues of ``B_b - eta P_b``, whose largest decreases with eta towards the largest eigenvalue of
    ``B_b`` compressed to the unpinned modes: if that one is unstable no eta helps, else the threshold is
    found by bisection (to 1e-9 relative). Thresholds are given for a threshold MSF; for a bounded MSF only
    the stability at the requested gains. The synchronous errors ``s_l - x_l'`` obey ``C - diag(g)``
    (similar to ``D - diag(g)``, ``D = N^(1/2) C N^(-1/2)``): with unpinned clusters they lock only when the
    pinned ones drag them through C; ``controller_eta`` is the common eta on the pinned clusters from which
    they do (the same bisection as a mixed block's).
    """
    from engine.blocks import block_operators
    from engine.modes import FULL_SPECTRUM_LIMIT, mode_spectra

    modes = modes or mode_spectra(network, pattern)
    gains = pins.gains
    sigma_c = stability.sigma_c
    reasons: dict[str, str] = {}
    blocks = []
    sync_ok = np.ones(pattern.num_clusters, dtype=bool)
    for k, op in enumerate(block_operators(network, pattern, modes.transverse_blocks)):
        g = gains[op.cluster_of]
        mu = np.sort(np.linalg.eigvalsh(op.coupling - np.diag(g)))[::-1]
        stable = _all_stable(mu, stability, epsilon)
        mask = (gains[list(op.block.clusters)] > 0)
        eta = None
        if sigma_c is None:
            reasons[f"blocks[{k}].eta"] = "block thresholds of partial control are computed for a threshold MSF"
        elif not mask.any():
            reasons[f"blocks[{k}].eta"] = "no pinned cluster touches this block"
        else:
            eta = _block_threshold(op.coupling, gains[op.cluster_of] > 0, sigma_c / epsilon)
            if eta is None:
                reasons[f"blocks[{k}].eta"] = ("the unpinned clusters' own modes in this block stay unstable "
                                               "however strongly the others are pinned")
        blocks.append(PinnedBlock(op.block.clusters, tuple(bool(x) for x in mask), mu, stable, eta))
        if not stable:
            sync_ok[list(op.block.clusters)] = False
    per_cluster = tuple(None if pattern.sizes[l] < 2 else bool(sync_ok[l]) for l in range(pattern.num_clusters))
    controller = controlled = controller_eta = None
    if pattern.num_clusters <= FULL_SPECTRUM_LIMIT:
        d = modes.synchronous_matrix.toarray()
        controller = np.sort(np.linalg.eigvalsh(d - np.diag(gains)))[::-1]
        controlled = bool(_all_stable(controller, stability, epsilon) and all(b.stable for b in blocks))
        if sigma_c is None:
            reasons["controller_eta"] = "thresholds of partial control are computed for a threshold MSF"
        elif not (gains > 0).any():
            reasons["controller_eta"] = "no cluster is pinned"
        else:
            controller_eta = _block_threshold(d, gains > 0, sigma_c / epsilon)
            if controller_eta is None:
                reasons["controller_eta"] = ("the unpinned clusters' synchronous modes stay unstable however "
                                             "strongly the others are pinned: the network never locks onto the "
                                             "controllers")
    else:
        reasons["controlled"] = reasons["controller_eta"] = (
            f"more than {FULL_SPECTRUM_LIMIT} clusters: D - diag(gains) is not diagonalised")
    return PartialControlPrediction(tuple(blocks), per_cluster, controller, controlled, reasons, controller_eta)


def _block_threshold(b: np.ndarray, pinned_modes: np.ndarray, target: float) -> float | None:
    """Smallest eta >= 0 with the largest eigenvalue of ``b - eta diag(pinned_modes)`` below ``-target``."""
    def top(eta):
        return float(np.linalg.eigvalsh(b - eta * np.diag(pinned_modes.astype(float)))[-1])

    if top(0.0) < -target:
        return 0.0
    if pinned_modes.all():
        return target + top(0.0)  # eq. (29): every mode shifts by -eta
    free = ~pinned_modes
    limit = float(np.linalg.eigvalsh(b[np.ix_(free, free)])[-1])
    if limit >= -target:
        return None
    lo, hi = 0.0, max(1.0, target)
    while top(hi) >= -target:
        lo, hi = hi, 2 * hi
    while hi - lo > 1e-9 * max(1.0, hi):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if top(mid) >= -target else (lo, mid)
    return hi
