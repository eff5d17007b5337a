"""The analytical half of the method in one call: clusters, control network, modes and thresholds.

``analyze`` runs steps 1-4 of the paper's recipe (Secs. II-III): the symmetry clusters of W (or a given
pattern), the control network C (eq. 2), the transverse blocks of B and the synchronous block D (eq. 8),
and, given the MSF's stable region and the coupling strength, the pinning strength that induces the pattern
(eq. 12), the one that locks it to the controllers (eq. 13) and the per-block strengths (eq. 29).

>>> from engine import analyze, Stability
>>> from engine.examples import nepal_network
>>> a = analyze(nepal_network(), stability=Stability.threshold(8.3), epsilon=0.3)
>>> a.symmetry.group_order, round(a.eta_induce, 2), round(a.eta_control, 2)
(86400, 19.67, 27.67)
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import connected_components

from engine.blocks import finest_blocks
from engine.control import control_matrix as _control_matrix
from engine.errors import InvalidInput
from engine.modes import Modes, TransverseBlock, mode_spectra
from engine.network import Network
from engine.patterns import Pattern, equitable_pattern, orbit_pattern
from engine.symmetry import Symmetry, automorphisms
from engine.thresholds import NEEDS_STABILITY, Stability, epsilon_intervals, eta_intervals, first_point, subtract

__all__ = ["Analysis", "BlockThreshold", "ClusterThreshold", "analyze"]


@dataclass(frozen=True, eq=False)
class BlockThreshold:
    """Pinning strength that synchronises one transverse block (eq. 29), or None with the reason in
    ``Analysis.reasons``."""

    clusters: tuple
    eta: float | None


@dataclass(frozen=True, eq=False)
class ClusterThreshold:
    """Pinning strength that synchronises one cluster: eq. (29) for every finest transverse block touching
    it at once (for a threshold MSF, the worst of those blocks). None with the reason in ``Analysis.reasons``."""

    cluster: int
    eta: float | None


def _first_etas(magnitudes: list, stability: Stability, epsilon: float) -> list:
    """``first_point(eta_intervals(m, stability, epsilon))`` for each array of ``magnitudes``.

    A threshold MSF needs only the smallest ``|lambda|`` (eq. 29: ``sigma_c/eps - min |lambda|``, clipped at
    0); other shapes go through :func:`eta_intervals`, once per distinct set of modes (finest blocks repeat).
    """
    if stability.sigma_c is not None:
        low = stability.sigma_c / epsilon
        return [max(low - float(np.min(np.abs(m))), 0.0) for m in magnitudes]
    cache: dict = {}
    out = []
    for m in magnitudes:
        key = np.unique(np.round(np.abs(m), 12)).tobytes()
        if key not in cache:
            cache[key] = first_point(eta_intervals(m, stability, epsilon))
        out.append(cache[key])
    return out


@dataclass(frozen=True, eq=False)
class Analysis:
    """Result of :func:`analyze`. Attribute names are the wire fields of ``POST /v1/analyses``."""

    num_nodes: int
    num_edges: int
    num_components: int
    num_weight_classes: int
    symmetry: Symmetry
    pattern: Pattern
    clusters: tuple
    control_matrix: sp.csr_matrix
    modes: Modes
    transverse_blocks: tuple
    synchronous_eigenvalues: np.ndarray
    synchronous_eigenvalues_complete: bool
    control_eigenvalues: np.ndarray
    lambda_min: float | None
    lambda_s2: float | None
    structurally_stable: bool | None
    epsilon_window: tuple | None
    eta_induce: float | None
    eta_control: float | None
    eta_induce_intervals: tuple | None
    eta_control_intervals: tuple | None
    block_thresholds: tuple
    cluster_thresholds: tuple
    coupling_residual: float
    stability: Stability | None
    epsilon: float | None
    reasons: dict = field(default_factory=dict)


def _resolve_pattern(network: Network, pattern, symmetry: Symmetry) -> Pattern:
    if pattern is None or pattern == "orbits":
        return orbit_pattern(network, symmetry)
    if pattern == "equitable":
        return equitable_pattern(network)
    if isinstance(pattern, Pattern):
        if pattern.membership.size != network.num_nodes:
            raise InvalidInput("pattern", f"the pattern covers {pattern.membership.size} nodes, "
                                          f"the network has {network.num_nodes}")
        return pattern
    raise InvalidInput("pattern", f"unknown pattern {pattern!r}: use 'orbits', 'equitable' or a Pattern")


def _as_tuple(intervals: list) -> tuple:
    return tuple((float(lo), None if hi is None else float(hi)) for lo, hi in intervals)


def _quotient_components(network: Network, pattern: Pattern) -> int:
    """Connected components of the quotient network (one vertex per cluster, linked when some link joins
    the clusters): the multiplicity of D's zero eigenvalue (D is a scaled quotient Laplacian, eq. 8)."""
    m = pattern.num_clusters
    cs, ct = pattern.membership[network.sources], pattern.membership[network.targets]
    links = sp.csr_matrix((np.ones(cs.size), (cs, ct)), shape=(m, m))
    return int(connected_components(links, directed=False)[0])


def _mode_spectra(network: Network, pattern: Pattern):
    """mode_spectra, with a solver failure reported against the network input, never as a crash: it
    happens only for numbers the solvers cannot handle (weights within WEIGHT_RANGE but wildly spread)."""
    try:
        modes = mode_spectra(network, pattern)
    except (np.linalg.LinAlgError, ArithmeticError, spla.ArpackError) as exc:
        raise InvalidInput(network.field, f"the eigen-solvers failed on this network's weights ({exc}); "
                                          "weights spread over many orders of magnitude are the usual cause: "
                                          "rescale them or merge the extreme links") from None
    finite = math.isfinite(modes.coupling_residual) and bool(np.isfinite(modes.synchronous_eigenvalues).all()) \
        and all(np.isfinite(b.eigenvalues).all() for b in modes.transverse_blocks)
    if not finite:
        raise InvalidInput(network.field, "the spectra overflowed double precision on this network's weights; "
                                          "rescale them by a common factor")
    return modes


def _cleaned(values: np.ndarray, zero: float) -> np.ndarray:
    """Eigenvalues with rounding noise around 0 set to exactly 0 (|lambda| <= zero)."""
    return np.where(np.abs(values) <= zero, 0.0, values)


def analyze(network: Network, pattern: Pattern | str | None = None, stability: Stability | None = None,
            epsilon: float | None = None, *, symmetry: Symmetry | None = None) -> Analysis:
    """Analyse a synchronization pattern of ``network`` and the control that stabilises it.

    Parameters
    ----------
    network : Network
    pattern : Pattern, ``"orbits"`` (default), or ``"equitable"``
        The clusters to stabilise; see :mod:`engine.patterns` for subgroup orbits and given clusters.
    stability : Stability, optional
        Where the MSF of the node model is negative (``Stability.threshold(8.3)`` for Lorenz x -> y).
    epsilon : float, optional
        The coupling strength ``eps`` of eq. (1). Thresholds on eta need both ``stability`` and
        ``epsilon``; the uncontrolled epsilon window needs ``stability`` only.
    symmetry : Symmetry, optional
        A precomputed automorphism group (saves the search when analysing several patterns).

    Returns
    -------
    Analysis
        ``lambda_min`` is the smallest ``|lambda|`` over all transverse eigenvalues (erratum 7);
        ``eta_induce = sigma_c/eps - lambda_min`` (eq. 12) and ``eta_control = sigma_c/eps`` (eq. 13) for a
        threshold MSF, clipped at 0 (0 means the pattern is already stable without control). For a bounded
        MSF they are the smallest strengths of ``eta_induce_intervals`` / ``eta_control_intervals``.
        ``transverse_blocks`` are the finest blocks (:mod:`engine.blocks`; ``modes.transverse_blocks`` keeps
        the cluster-level groups), ``block_thresholds`` eq. (29) for each, ``cluster_thresholds`` eq. (29)
        per non-trivial cluster over the blocks touching it. Every None comes with an entry in ``reasons``.
    """
    if epsilon is not None:
        if isinstance(epsilon, bool) or not isinstance(epsilon, (int, float)) or not np.isfinite(epsilon) \
                or epsilon <= 0:
            raise InvalidInput("epsilon", f"must be a finite number > 0, got {epsilon!r}")
        epsilon = float(epsilon)
    symmetry = symmetry or automorphisms(network)
    pattern = _resolve_pattern(network, pattern, symmetry)
    c = _control_matrix(network, pattern, sparse=True)
    modes = _mode_spectra(network, pattern)
    # Rounding noise around 0, relative to the largest weighted degree (no absolute floor: weights may be
    # tiny, and every eigenvalue scales with them).
    zero = 1e-12 * float(network.degrees.max())
    sync = _cleaned(modes.synchronous_eigenvalues, zero)
    blocks_b = tuple(TransverseBlock(b.clusters, _cleaned(b.eigenvalues, zero), b.complete)
                     for b in modes.transverse_blocks)
    # The refinement re-diagonalises each finest block: clean its eigenvalues the same way.
    finest = tuple(TransverseBlock(b.clusters, _cleaned(b.eigenvalues, zero), b.complete)
                   for b in finest_blocks(network, pattern, blocks_b))
    transverse = (np.sort(np.concatenate([b.eigenvalues for b in finest]))[::-1] if finest else np.zeros(0))
    reasons: dict[str, str] = {}
    components = network.num_components
    quotient = _quotient_components(network, pattern) if components > 1 else 1

    if transverse.size:
        lambda_min = float(np.min(np.abs(transverse)))
    else:
        lambda_min = None
        reasons["lambda_min"] = "no transverse modes: every cluster has a single node"
    if quotient > 1:
        lambda_s2 = 0.0  # D's zero eigenvalue has multiplicity `quotient`, whatever the rounding says
        # (a partial spectrum ends with the most negative eigenvalue, which stays)
        sync[:quotient if modes.synchronous_complete else min(quotient, sync.size - 1)] = 0.0
    elif pattern.num_clusters > 1:
        lambda_s2 = float(abs(sync[1]))
    else:
        lambda_s2 = None
        reasons["lambda_s2"] = "one cluster (global synchronization): D has only the zero eigenvalue"
    if components > 1:
        # Disconnected: the zero eigenvalue of W (one per component) is shared between D (one per component
        # of the quotient) and B (the rest), so either lambda_s2 = 0 or lambda_min = 0.
        structurally_stable = False
        parts = []
        if quotient > 1:
            parts.append(f"D's zero eigenvalue has multiplicity {quotient} (one per component of the quotient "
                         "network), so lambda_s2 = 0")
        if components > quotient:
            parts.append(f"B has {components - quotient} zero eigenvalue(s) (components the pattern maps onto "
                         "each other), so lambda_min = 0")
        reasons["structurally_stable"] = (f"the network has {components} components: " + "; ".join(parts)
                                          + "; separate components never synchronise with each other without "
                                            "control")
    elif lambda_min is not None and lambda_s2 is not None:
        structurally_stable = lambda_s2 < lambda_min
    else:
        structurally_stable = None
        reasons["structurally_stable"] = reasons.get("lambda_min") or reasons["lambda_s2"]

    epsilon_window = None
    eta_induce = eta_control = None
    induce_iv = control_iv = None
    blocks = []
    per_cluster = []
    if stability is None:
        for key in ("epsilon_window", "eta_induce", "eta_control"):
            reasons[key] = NEEDS_STABILITY
    else:
        # Uncontrolled window (Sec. III): all transverse modes stable, some synchronous mode not.
        if lambda_min is None:
            reasons["epsilon_window"] = reasons["lambda_min"]
        else:
            try:
                stable_t = epsilon_intervals(transverse, stability)
                window = stable_t if lambda_s2 is None else subtract(stable_t,
                                                                     epsilon_intervals(sync[1:], stability))
            except OverflowError as exc:
                raise InvalidInput("stability", f"{exc}: the stable region's ends are too large for this "
                                                "network's eigenvalues") from None
            if window:
                epsilon_window = _as_tuple(window[:1])[0]
            elif lambda_min == 0:
                reasons["epsilon_window"] = ("a transverse eigenvalue is 0 (components mapped onto each other): "
                                             "no coupling strength stabilises that mode without control")
            elif structurally_stable is False:
                reasons["epsilon_window"] = (
                    f"structurally unstable: |lambda^s_2| = {lambda_s2:.6g} >= lambda_min = {lambda_min:.6g}, "
                    "so the transverse modes stabilise only after the synchronous ones (global sync)")
            else:
                reasons["epsilon_window"] = "no coupling strength stabilises every transverse mode alone"
        if epsilon is None:
            reasons["eta_induce"] = reasons["eta_control"] = "needs the coupling strength epsilon"
        else:
            stability.check_epsilon(epsilon)
            all_modes = np.concatenate([transverse, sync, [0.0]])
            control_iv = _as_tuple(eta_intervals(all_modes, stability, epsilon))
            eta_control = first_point(list(control_iv))
            if eta_control is None:
                reasons["eta_control"] = (
                    f"not controllable at epsilon = {epsilon:g}: the shifted modes span "
                    f"{epsilon * float(np.max(np.abs(all_modes))):.6g} in sigma, wider than any stable interval")
            if transverse.size:
                induce_iv = _as_tuple(eta_intervals(transverse, stability, epsilon))
                eta_induce = first_point(list(induce_iv))
                if eta_induce is None:
                    reasons["eta_induce"] = (
                        f"not inducible at epsilon = {epsilon:g}: the transverse modes span more than any "
                        "stable interval of the MSF")
            else:
                reasons["eta_induce"] = reasons["lambda_min"]
            etas = _first_etas([b.eigenvalues for b in finest], stability, epsilon)
            for k, (b, eta) in enumerate(zip(finest, etas)):
                blocks.append(BlockThreshold(b.clusters, eta))
                if eta is None:
                    reasons[f"block_thresholds[{k}]"] = "this block's modes span more than any stable interval"
            touching: dict[int, list] = {}
            for b in finest:
                for l in b.clusters:
                    touching.setdefault(l, []).append(b.eigenvalues)
            order = sorted(touching)
            etas = _first_etas([np.concatenate(touching[l]) for l in order], stability, epsilon)
            for k, (l, eta) in enumerate(zip(order, etas)):
                per_cluster.append(ClusterThreshold(l, eta))
                if eta is None:
                    reasons[f"cluster_thresholds[{k}]"] = (
                        "the modes of the blocks touching this cluster span more than any stable interval")
    if stability is None or epsilon is None:
        reasons["block_thresholds"] = reasons["cluster_thresholds"] = "needs stability and epsilon"

    return Analysis(
        num_nodes=network.num_nodes,
        num_edges=network.num_edges,
        num_components=components,
        num_weight_classes=network.num_weight_classes,
        symmetry=symmetry,
        pattern=pattern,
        clusters=tuple(tuple(cl.tolist()) for cl in pattern.clusters),
        control_matrix=c,
        modes=modes,
        transverse_blocks=finest,
        synchronous_eigenvalues=sync,
        synchronous_eigenvalues_complete=modes.synchronous_complete,
        control_eigenvalues=sync.copy(),  # C = N^(-1/2) D N^(1/2): the same (real) spectrum
        lambda_min=lambda_min,
        lambda_s2=lambda_s2,
        structurally_stable=structurally_stable,
        epsilon_window=epsilon_window,
        eta_induce=eta_induce,
        eta_control=eta_control,
        eta_induce_intervals=induce_iv,
        eta_control_intervals=control_iv,
        block_thresholds=tuple(blocks),
        cluster_thresholds=tuple(per_cluster),
        coupling_residual=modes.coupling_residual,
        stability=stability,
        epsilon=epsilon,
        reasons=reasons,
    )
