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
from collections.abc import Mapping
import dataclasses
from dataclasses import dataclass, fields

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import connected_components

from engine import _validate as check
from engine.blocks import finest_blocks
from engine.control import control_matrix as _control_matrix
from engine.errors import InvalidInput
from engine.modes import Modes, TransverseBlock, mode_spectra
from engine.network import Network
from engine.patterns import Pattern, build_pattern
from engine.attributes import uniform_reason, without_msf_predictions
from engine.symmetry import Symmetry, automorphisms
from engine.thresholds import out_of_scope
from engine.thresholds import (BlockThreshold, ClusterThreshold, PatternThresholds, Stability,
                               pattern_thresholds)

__all__ = ["Analysis", "BlockThreshold", "ClusterThreshold", "analyze"]


@dataclass(frozen=True, eq=False, kw_only=True)
class Analysis(PatternThresholds):
    """Result of :func:`analyze`: the pattern's thresholds (:class:`engine.thresholds.PatternThresholds`)
    and what they come from. Attribute names are the wire fields of ``POST /v1/analyses``."""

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
    coupling_residual: float
    stability: Stability | None
    epsilon: float | None


def _resolve_pattern(network: Network, pattern, symmetry: Symmetry) -> Pattern:
    if isinstance(pattern, Pattern):
        if pattern.membership.size != network.num_nodes:
            raise InvalidInput("pattern", f"the pattern covers {pattern.membership.size} nodes, "
                                          f"the network has {network.num_nodes}")
        return pattern
    if pattern is None:
        pattern = "orbits"
    if not isinstance(pattern, (str, Mapping)):
        raise InvalidInput("pattern", f"unknown pattern {pattern!r}: use a kind ('orbits', 'equitable'), "
                                      "{'kind': ..., **fields} or a Pattern")
    return build_pattern(network, pattern, symmetry=symmetry)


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


def _cleaned_blocks(blocks, zero: float) -> tuple:
    """``blocks`` with their eigenvalues cleaned by :func:`_cleaned`; a block with nothing to clean is kept
    as it is (one vectorised test over all blocks: at 10^6 nodes there are 10^5 blocks, and a numpy call
    per block cost ~1 s)."""
    blocks = tuple(blocks)
    if not blocks:
        return blocks
    values = np.concatenate([b.eigenvalues for b in blocks])
    small = np.flatnonzero(np.abs(values) <= zero)
    if not small.size:
        return blocks
    ends = np.cumsum([b.eigenvalues.size for b in blocks])
    out = list(blocks)
    for i in np.unique(np.searchsorted(ends, small, side="right")).tolist():
        b = blocks[i]
        out[i] = TransverseBlock(b.clusters, _cleaned(b.eigenvalues, zero), b.complete)
    return tuple(out)


def analyze(network: Network, pattern: Pattern | str | Mapping | None = None, stability: Stability | None = None,
            epsilon: float | None = None, *, symmetry: Symmetry | None = None) -> Analysis:
    """Analyse a synchronization pattern of ``network`` and the control that stabilises it.

    Parameters
    ----------
    network : Network
    pattern : Pattern, a kind (``"orbits"``, the default, or ``"equitable"``) or ``{"kind": ..., **fields}``
        The clusters to stabilise (:func:`engine.patterns.build_pattern`: a request's pattern as plain data).
        Built here, the orbits and factor patterns share the automorphism group with the analysis.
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
        epsilon = check.positive("epsilon", epsilon)
    symmetry = symmetry or automorphisms(network)
    pattern = _resolve_pattern(network, pattern, symmetry)
    c = _control_matrix(network, pattern, sparse=True)
    modes = _mode_spectra(network, pattern)
    # Rounding noise around 0, relative to the largest weighted degree (no absolute floor: weights may be
    # tiny, and every eigenvalue scales with them).
    zero = 1e-12 * float(network.degrees.max())
    sync = _cleaned(modes.synchronous_eigenvalues, zero)
    blocks_b = _cleaned_blocks(modes.transverse_blocks, zero)
    # The refinement re-diagonalises each finest block: clean its eigenvalues the same way.
    finest = _cleaned_blocks(finest_blocks(network, pattern, blocks_b), zero)
    transverse = (np.sort(np.concatenate([b.eigenvalues for b in finest]))[::-1] if finest else np.zeros(0))
    components = network.num_components
    quotient = _quotient_components(network, pattern) if components > 1 else 1
    if quotient > 1:
        # D's zero eigenvalue has multiplicity `quotient`, whatever the rounding says (a partial spectrum
        # ends with the most negative eigenvalue, which stays)
        sync[:quotient if modes.synchronous_complete else min(quotient, sync.size - 1)] = 0.0
    disconnected = None
    if components > 1:
        # Disconnected: the zero eigenvalue of W (one per component) is shared between D (one per component
        # of the quotient) and B (the rest), so either lambda_s2 = 0 or lambda_min = 0.
        parts = []
        if quotient > 1:
            parts.append(f"D's zero eigenvalue has multiplicity {quotient} (one per component of the quotient "
                         "network), so lambda_s2 = 0")
        if components > quotient:
            parts.append(f"B has {components - quotient} zero eigenvalue(s) (components the pattern maps onto "
                         "each other), so lambda_min = 0")
        disconnected = (f"the network has {components} components: " + "; ".join(parts)
                        + "; separate components never synchronise with each other without control")
    touching: dict[int, list] = {}
    for b in finest:
        for l in b.clusters:
            touching.setdefault(l, []).append(b.eigenvalues)
    scoped = stability is not None and stability.global_only is not None and pattern.num_clusters > 1
    th = pattern_thresholds(transverse, sync[1:], None if scoped else stability, epsilon, blocks=finest,
                            clusters={l: np.concatenate(v) for l, v in touching.items()},
                            disconnected=disconnected)
    if scoped:  # the MSF of global synchronisation says nothing about these clusters (engine.coupling)
        th = dataclasses.replace(th, reasons=out_of_scope(th.reasons, stability.global_only))
    if stability is not None:  # per-node parameters: the MSF (identical nodes) predicts nothing
        th = without_msf_predictions(th, uniform_reason(network))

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
        coupling_residual=modes.coupling_residual,
        stability=stability,
        epsilon=epsilon,
        **{f.name: getattr(th, f.name) for f in fields(PatternThresholds)},
    )
