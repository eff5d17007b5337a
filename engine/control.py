"""The control network of a pattern (paper eq. 2 with DESIGN.md erratum 5)."""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from engine.network import Network
from engine.patterns import Pattern

__all__ = ["control_matrix", "cluster_indicator", "DENSE_NETWORK_LIMIT"]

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
