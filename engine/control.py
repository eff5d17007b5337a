"""The control network of a pattern (paper eq. 2 with docs/paper-notes.md erratum 5); partial control, which
pins only some clusters, is ``engine.partial_control``."""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from engine.network import DENSE_NETWORK_LIMIT, Network
from engine.patterns import Pattern

__all__ = ["control_matrix"]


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
        u = pattern.cluster_indicator(dense=True)
        lap = network.laplacian.toarray()
        between = u.T @ (lap - np.diag(np.diag(lap))) @ u
        np.fill_diagonal(between, 0.0)
        c = between / pattern.sizes[:, None]
        c[np.diag_indices_from(c)] = -c.sum(axis=1)
        return sp.csr_matrix(c) if sparse else c
    # Summed link by link into the cluster pairs (one COO -> CSR conversion) rather than as U' A U: at 10^6
    # nodes the two sparse products and the adjacency copy took 1.2 s.
    member = pattern.membership
    cs = member[np.concatenate([network.sources, network.targets])]
    ct = member[np.concatenate([network.targets, network.sources])]
    w = np.concatenate([network.weights, network.weights])
    off = cs != ct
    m = pattern.num_clusters
    c = sp.csr_matrix((w[off] / pattern.sizes[cs[off]], (cs[off], ct[off])), shape=(m, m))
    c = (c - sp.diags(np.asarray(c.sum(axis=1)).ravel())).tocsr()
    c.sort_indices()
    return c if sparse else c.toarray()
