"""Mode decomposition of a pattern: synchronous block D, transverse block B and its real block structure.

With S the N x M matrix of normalised cluster indicators (``S[i, l] = 1/sqrt(n_l)`` for ``i`` in ``V_l``)
and T an orthonormal basis of the complement (built cluster by cluster, so that every transverse mode lives
on one cluster), the coupling matrix becomes ``G = [[B, 0], [0, D]]`` with ``B = T' W T`` and
``D = S' W S`` (eqs. 7-8). The paper asserts (Sec. III, eq. 28) that B splits into one block per cluster;
it need not (docs/paper-notes.md, erratum 8): the transverse modes of clusters ``l`` and ``m`` are coupled exactly when
the link block ``W[V_l, V_m]`` is neither empty nor uniform. (``T_l' W_lm T_m = 0`` iff ``W_lm`` annihilates
every vector orthogonal to the all-ones vector, i.e. iff ``W_lm`` is a multiple of the all-ones matrix.)
Clusters coupled that way are *intertwined* and share one transverse block.

The spectrum of a block is computed from the principal submatrix of W on its nodes: its eigenvalues are the
block's transverse eigenvalues plus those of its small synchronous part ``S_b' W_bb S_b``, which are removed.
The submatrix is split into its connected components first, so the cost follows the size of the blocks,
not N^3.

No dense matrix beyond ``dense_limit`` (``DENSE_BLOCK_LIMIT``, 1000) rows is ever built. A block that cannot be diagonalised in
pieces of at most that size (one large cluster: a ring, a torus) gets only the eigenvalues the thresholds
need, the ones nearest 0 (``lambda_min``, eq. 12 with erratum 7) and the most negative one (bounded MSFs):
then ``TransverseBlock.complete`` is false (see :func:`_extreme_block_eigenvalues`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import connected_components, reverse_cuthill_mckee
from threadpoolctl import threadpool_limits

from engine.laplacian import eigenvalues_nearest_zero
from engine.network import DENSE_NETWORK_LIMIT, Network
from engine.patterns import Pattern
from engine.symmetry import union_labels

__all__ = ["TransverseBlock", "Modes", "synchronous_basis", "transverse_basis", "synchronous_matrix",
           "transverse_matrix", "transverse_blocks", "mode_spectra", "FULL_SPECTRUM_LIMIT", "DENSE_BLOCK_LIMIT",
           "PARTIAL_BLOCK_COUNT"]

#: Above this many clusters only the synchronous eigenvalues closest to 0 (and the most negative one) are
#: computed, by shift-invert Lanczos; below it the whole spectrum of D (dense, O(M^3)).
FULL_SPECTRUM_LIMIT = 1000


@dataclass(frozen=True, eq=False)
class TransverseBlock:
    """One block of B: a set of (intertwined) clusters and the eigenvalues of their transverse modes.

    ``eigenvalues`` are descending (closest to 0 first): ``eigenvalues[0]`` is ``lambda^t_{l,1}`` of eq. (29).
    ``complete`` is False for a block too large to diagonalise (more than ``DENSE_BLOCK_LIMIT`` nodes in one
    piece): then ``eigenvalues`` holds the ``PARTIAL_BLOCK_COUNT`` distinct eigenvalues nearest 0 (Lanczos
    may list a repeated one fewer times than its multiplicity) and the most negative one, which are all that
    eqs. (12), (13) and (29) use: every stable region of an MSF is an interval, so only the extreme shifted
    modes decide whether all of them lie in it.
    """

    clusters: tuple
    eigenvalues: np.ndarray
    complete: bool = True


@dataclass(frozen=True, eq=False)
class Modes:
    """Spectra of the synchronous and transverse spaces of a pattern.

    Attributes
    ----------
    transverse_blocks : tuple of TransverseBlock
        One per connected set of intertwined non-trivial clusters (a single cluster when it decouples).
    synchronous_matrix : scipy.sparse.csr_matrix
        ``D = S' W S`` (M x M, symmetric), eq. (8).
    synchronous_eigenvalues : float64 array
        Eigenvalues of D, descending (0 first). All M of them when ``synchronous_complete``.
    synchronous_complete : bool
        False when M > FULL_SPECTRUM_LIMIT: then the six eigenvalues closest to 0 and the most negative one.
        Those near 0 come from Lanczos, which finds each distinct eigenvalue in turn but may list a repeated
        one fewer times than its multiplicity; ``lambda^s_2`` (the second) is always exact.
    coupling_residual : float
        ``max |W S - S D|``: the size of the B-D coupling, zero (to rounding) for an admissible pattern.
    """

    transverse_blocks: tuple
    synchronous_matrix: sp.csr_matrix
    synchronous_eigenvalues: np.ndarray
    synchronous_complete: bool
    coupling_residual: float

    @property
    def transverse_eigenvalues(self) -> np.ndarray:
        """The eigenvalues of B listed by the blocks, descending: all of them when every block is ``complete``,
        else at least the extreme ones of each block (all that eqs. 12, 13 and 29 use)."""
        if not self.transverse_blocks:
            return np.zeros(0)
        return np.sort(np.concatenate([b.eigenvalues for b in self.transverse_blocks]))[::-1]


def synchronous_basis(pattern: Pattern) -> sp.csr_matrix:
    """S: the N x M matrix of normalised cluster indicators (an orthonormal basis of the synchronous space)."""
    return (pattern.cluster_indicator() @ sp.diags(1.0 / np.sqrt(pattern.sizes))).tocsr()


def transverse_basis(pattern: Pattern) -> sp.csr_matrix:
    """T: an orthonormal basis (N x (N - M)) of the transverse space, built cluster by cluster.

    Within a cluster of size n the columns are Helmert contrasts (k-th: ``(1, .., 1, -k, 0, ..)/sqrt(k(k+1))``),
    so each column lives on one cluster. Dense within clusters: meant for small networks, tests and display.
    """
    n = pattern.membership.size
    rows, cols, vals = [], [], []
    col = 0
    for members in pattern.clusters:
        for k in range(1, members.size):
            norm = np.sqrt(k * (k + 1.0))
            rows.extend(members[: k + 1].tolist())
            cols.extend([col] * (k + 1))
            vals.extend([1.0 / norm] * k + [-k / norm])
            col += 1
    return sp.csr_matrix((vals, (rows, cols)), shape=(n, col))


def _dense_synchronous(network: Network, pattern: Pattern) -> tuple:
    """S, W and D = S' W S (eq. 8) as dense arrays, for networks up to DENSE_NETWORK_LIMIT nodes."""
    s = pattern.cluster_indicator(dense=True) / np.sqrt(pattern.sizes)
    w = network.laplacian.toarray()
    d = s.T @ w @ s
    return s, w, (d + d.T) * 0.5  # exact symmetry against rounding


def synchronous_matrix(network: Network, pattern: Pattern) -> sp.csr_matrix:
    """D = S' W S (eq. 8): the coupling among the clusters' synchronous manifolds."""
    if network.num_nodes <= DENSE_NETWORK_LIMIT:
        return sp.csr_matrix(_dense_synchronous(network, pattern)[2])
    # Summed link by link into the cluster pairs (one COO -> CSR conversion), not as the products S' (W S):
    # at 10^6 nodes those two sparse products took 1.2 s, this 0.3 s (the same sums, in another order).
    lap = network.laplacian
    c = pattern.membership
    rows = c[np.repeat(np.arange(lap.shape[0]), np.diff(lap.indptr))]
    cols = c[lap.indices]
    root = np.sqrt(pattern.sizes.astype(np.float64))
    m = pattern.num_clusters
    d = sp.csr_matrix((lap.data / (root[rows] * root[cols]), (rows, cols)), shape=(m, m))
    d = ((d + d.T) * 0.5).tocsr()  # exact symmetry against rounding
    d.sort_indices()
    return d


def _coupling_residual(network: Network, pattern: Pattern, d: sp.csr_matrix) -> float:
    """``max |W S - S D|`` (sparse networks): ``(W S)_il = sum_{j in V_l} w_ij / sqrt(n_l)`` summed link by
    link, ``(S D)_il = D_{c(i) l} / sqrt(n_c(i))`` read from D's rows, without the products of the
    N x M basis S (at 10^6 nodes those took 1.0 s)."""
    lap = network.laplacian
    c = pattern.membership
    n = lap.shape[0]
    root = np.sqrt(pattern.sizes.astype(np.float64))
    rows = np.repeat(np.arange(n), np.diff(lap.indptr))
    cols = c[lap.indices]
    ws = sp.csr_matrix((lap.data / root[cols], (rows, cols)), shape=(n, pattern.num_clusters))
    sd = d[c]
    sd.data /= np.repeat(root[c], np.diff(sd.indptr))
    residual = ws - sd
    return float(abs(residual).max()) if residual.nnz else 0.0


def transverse_matrix(network: Network, pattern: Pattern) -> np.ndarray:
    """B = T' W T (eq. 8) in the Helmert basis of ``transverse_basis``; dense, for small networks."""
    t = transverse_basis(pattern)
    return (t.T @ network.laplacian @ t).toarray()


def _intertwined(network: Network, pattern: Pattern) -> np.ndarray:
    """Labels grouping the non-trivial clusters whose transverse modes are coupled (erratum 8)."""
    m = pattern.num_clusters
    sizes = pattern.sizes
    cs, ct = pattern.membership[network.sources], pattern.membership[network.targets]
    between = (cs != ct) & (sizes[cs] > 1) & (sizes[ct] > 1)
    lo, hi = np.minimum(cs, ct)[between], np.maximum(cs, ct)[between]
    w = network.weights[between]
    key = lo * m + hi
    uniq = np.unique(key)
    inv = np.searchsorted(uniq, key)  # np.unique's return_inverse is several times slower on small input
    count = np.bincount(inv, minlength=uniq.size)
    wmin = np.full(uniq.size, np.inf)
    wmax = np.full(uniq.size, -np.inf)
    np.minimum.at(wmin, inv, w)
    np.maximum.at(wmax, inv, w)
    pl, pm = np.divmod(uniq, m)
    coupled = (count != sizes[pl] * sizes[pm]) | (wmin != wmax)
    return np.asarray(union_labels(m, [(pl[coupled], pm[coupled])]), dtype=np.int64)


def _principal_spectrum(w: sp.csr_matrix) -> np.ndarray:
    """Eigenvalues of a symmetric sparse matrix, component by component of its off-diagonal pattern."""
    n = w.shape[0]
    off = w.copy()
    off.setdiag(0.0)
    off.eliminate_zeros()
    count, labels = connected_components(off, directed=False)
    diag = w.diagonal()
    sizes = np.bincount(labels, minlength=count)
    out = [diag[sizes[labels] == 1]]
    order = np.argsort(labels, kind="stable")
    starts = np.concatenate([[0], np.cumsum(sizes)])
    by_size: dict[int, list[np.ndarray]] = {}
    for c in np.flatnonzero(sizes > 1):
        by_size.setdefault(int(sizes[c]), []).append(order[starts[c]:starts[c + 1]])
    for size, comps in by_size.items():
        idx = np.stack(comps)  # (k, size): batched dense eigvalsh of equal-size components
        if size <= 64:
            dense = w[idx.ravel()][:, idx.ravel()].toarray()
            blocks = np.stack([dense[i * size:(i + 1) * size, i * size:(i + 1) * size]
                               for i in range(len(comps))])
            out.append(np.linalg.eigvalsh(blocks).ravel())
        else:
            for comp in comps:
                out.append(la.eigvalsh(w[comp][:, comp].toarray()))
    return np.concatenate(out) if out else np.zeros(n)


def _remove_multiset(values: np.ndarray, remove: np.ndarray, tol: float) -> np.ndarray:
    """``values`` with one nearest copy of each of ``remove`` taken out (both real)."""
    values = np.sort(values)
    keep = np.ones(values.size, dtype=bool)
    for r in np.sort(remove):
        pos = np.searchsorted(values, r)
        best, gap = -1, np.inf
        lo = pos - 1
        while lo >= 0 and not keep[lo]:
            lo -= 1
        hi = pos
        while hi < values.size and not keep[hi]:
            hi += 1
        for k in (lo, hi):
            if 0 <= k < values.size and keep[k] and abs(values[k] - r) < gap:
                best, gap = k, abs(values[k] - r)
        if best < 0 or gap > tol:
            raise ArithmeticError(f"synchronous eigenvalue {r} not found in the block spectrum (gap {gap})")
        keep[best] = False
    return values[keep]


#: Blocks up to this many nodes are projected densely onto their Helmert transverse basis; larger ones go
#: through :func:`_large_block_spectrum`. It is also the largest dense matrix ever built for B: at 2000 a
#: block cost 4 s (the projection and eigvalsh are O(n^3)), at 1000 about 8 times less.
DENSE_BLOCK_LIMIT = 1000


def _helmert(sizes: tuple) -> np.ndarray:
    """Dense transverse basis of consecutive clusters of the given sizes (columns: Helmert contrasts)."""
    total = sum(sizes)
    cols = []
    start = 0
    for n in sizes:
        for k in range(1, n):
            v = np.zeros(total)
            v[start:start + k] = 1.0
            v[start + k] = -k
            cols.append(v / np.sqrt(k * (k + 1.0)))
        start += n
    return np.stack(cols, axis=1)


def transverse_blocks(network: Network, pattern: Pattern, *, dense_limit: int | None = None) -> tuple:
    """The blocks of B and their spectra (eqs. 9-10, 28, with erratum 8's intertwined clusters).

    Blocks with the same cluster sizes are stacked and diagonalised in one batched call, so hundreds of
    small blocks (real networks) cost little more than one. Blocks of more than ``dense_limit`` nodes go
    through :func:`_large_block_spectrum`, which never builds a dense matrix of more than ``dense_limit``
    rows (default ``DENSE_BLOCK_LIMIT``).
    """
    dense_limit = DENSE_BLOCK_LIMIT if dense_limit is None else int(dense_limit)
    labels = _intertwined(network, pattern)
    nontrivial = pattern.nontrivial
    if nontrivial.size == 0:
        return ()
    n = network.num_nodes
    block_of_cluster = np.full(pattern.num_clusters, -1)
    uniq, compact = np.unique(labels[nontrivial], return_inverse=True)
    block_of_cluster[nontrivial] = compact.ravel()
    node_block = block_of_cluster[pattern.membership]
    # Nodes of each block laid out contiguously, cluster by cluster.
    inside = np.flatnonzero(node_block >= 0)
    order = inside[np.lexsort((inside, pattern.membership[inside], node_block[inside]))]
    counts = np.bincount(node_block[order], minlength=uniq.size)
    offsets = np.concatenate([[0], np.cumsum(counts)])
    local = np.full(n, -1)
    local[order] = np.arange(order.size) - offsets[node_block[order]]
    clusters_of_block = [[] for _ in range(uniq.size)]
    for l in nontrivial.tolist():
        clusters_of_block[block_of_cluster[l]].append(l)

    src, dst, w = network.sources, network.targets, network.weights
    same = (node_block[src] >= 0) & (node_block[src] == node_block[dst])
    eb, ei, ej, ew = node_block[src[same]], local[src[same]], local[dst[same]], w[same]
    diag = network.laplacian.diagonal()

    spectra: dict[int, np.ndarray] = {}
    complete = np.ones(uniq.size, dtype=bool)
    by_shape: dict[tuple, list[int]] = {}
    for b in range(uniq.size):
        shape = tuple(int(pattern.clusters[l].size) for l in clusters_of_block[b])
        if counts[b] <= dense_limit:
            by_shape.setdefault(shape, []).append(b)
        else:
            spectra[b], complete[b] = _large_block_spectrum(network, pattern, clusters_of_block[b], dense_limit)
    edge_order = np.argsort(eb, kind="stable")
    eb, ei, ej, ew = eb[edge_order], ei[edge_order], ej[edge_order], ew[edge_order]
    estart = np.searchsorted(eb, np.arange(uniq.size + 1))
    for shape, members in by_shape.items():
        size = sum(shape)
        t = _helmert(shape)
        stack = np.zeros((len(members), size, size))
        # every member's links and diagonal in one assignment each (at 10^6 nodes: 85 000 blocks, and three
        # assignments per block cost ~1 s)
        which = np.asarray(members, dtype=np.int64)
        lo, links = estart[which], estart[which + 1] - estart[which]
        sel = np.repeat(lo - np.cumsum(links) + links, links) + np.arange(int(links.sum()))
        k = np.repeat(np.arange(which.size), links)
        stack[k, ei[sel], ej[sel]] = ew[sel]
        stack[k, ej[sel], ei[sel]] = ew[sel]
        stack[:, np.arange(size), np.arange(size)] = diag[order[offsets[which][:, None] + np.arange(size)]]
        projected = t.T @ stack @ t  # one batched product per shape
        eig = np.linalg.eigvalsh(projected)
        for k, b in enumerate(members):
            spectra[b] = eig[k]
    blocks = [TransverseBlock(tuple(clusters_of_block[b]), np.sort(spectra[b])[::-1], bool(complete[b]))
              for b in range(uniq.size)]
    blocks.sort(key=lambda b: b.clusters[0])
    return tuple(blocks)


#: How many eigenvalues nearest 0 a block too large to diagonalise lists (besides its most negative one).
PARTIAL_BLOCK_COUNT = 6

#: A component of a sparse projected block larger than ``dense_limit`` is still diagonalised exactly when its
#: bandwidth (after reverse Cuthill-McKee) is at most this and it has at most BANDED_SIZE_FACTOR * dense_limit
#: rows: LAPACK's banded solver is O(n w^2) to tridiagonal form, then O(n^2) for the eigenvalues.
BANDED_WIDTH_LIMIT = 64
BANDED_SIZE_FACTOR = 10

#: A large block is projected onto its sparse Helmert basis only when no cluster has more nodes than this
#: (a cluster of n nodes makes a dense n x n piece of B).
SMALL_CLUSTER = 64


def _large_block_spectrum(network: Network, pattern: Pattern, members: list, dense_limit: int) -> tuple:
    """Transverse eigenvalues of a block of more than ``dense_limit`` nodes, and whether they are all of them.

    Exact when the block falls apart into small pieces. With small clusters (at most ``SMALL_CLUSTER``
    nodes; the usual case: many intertwined pairs) the block is projected onto a sparse Helmert basis and split into connected
    components, each diagonalised densely, or as a banded matrix after a reverse Cuthill-McKee ordering when
    its bandwidth is small. With large clusters the Helmert basis would be dense: then the component-wise
    spectrum of the principal submatrix, minus the eigenvalues of its synchronous part, is used, when every
    component has at most ``dense_limit`` nodes. Otherwise (one large cluster, or a large connected piece)
    only the extreme eigenvalues are computed, by :func:`_extreme_block_eigenvalues`."""
    nodes = np.concatenate([pattern.clusters[l] for l in members])
    sub = network.laplacian[nodes][:, nodes].tocsr()
    sizes = [int(pattern.clusters[l].size) for l in members]
    cluster = np.repeat(np.arange(len(members)), sizes)
    if max(sizes) <= SMALL_CLUSTER and sum(n * (n + 1) // 2 for n in sizes) <= 5_000_000:
        local = Pattern(tuple(np.arange(k, k + s) for k, s in zip(np.cumsum([0] + sizes)[:-1], sizes)),
                        cluster, "block")
        t = transverse_basis(local)
        b = (t.T @ sub @ t).tocsr()
        exact = _sparse_symmetric_spectrum(((b + b.T) * 0.5).tocsr(), dense_limit)
        if exact is not None:
            return exact, True
    else:
        off = sub.copy()
        off.setdiag(0.0)
        off.eliminate_zeros()
        _, comp = connected_components(off, directed=False)
        if np.bincount(comp).max() <= dense_limit:
            local = Pattern(tuple(np.arange(k, k + s) for k, s in zip(np.cumsum([0] + sizes)[:-1], sizes)),
                            cluster, "block")
            s = synchronous_basis(local)
            q = (s.T @ sub @ s).toarray()
            sync = np.linalg.eigvalsh((q + q.T) / 2)
            scale = max(1.0, float(network.degrees.max()))
            return _remove_multiset(_principal_spectrum(sub), sync, tol=1e-7 * scale), True
    external = np.diff(network.laplacian.indptr)[nodes] != np.diff(sub.indptr)
    return _extreme_block_eigenvalues(sub, cluster, external, PARTIAL_BLOCK_COUNT), False


def _sparse_symmetric_spectrum(b: sp.csr_matrix, dense_limit: int) -> np.ndarray | None:
    """All eigenvalues of a sparse symmetric matrix, per connected component, banded when narrow; None when
    some component is too large for either (more than ``dense_limit`` rows and not narrow)."""
    count, labels = connected_components(b, directed=False)
    order = np.argsort(labels, kind="stable")
    starts = np.concatenate([[0], np.cumsum(np.bincount(labels, minlength=count))])
    comps = [order[starts[c]:starts[c + 1]] for c in range(count)]
    plans = []
    for comp in comps:  # decide for every component before diagonalising any
        block = b[comp][:, comp].tocsr()
        if comp.size <= min(200, dense_limit):
            plans.append(("dense", block))
            continue
        perm = reverse_cuthill_mckee(block, symmetric_mode=True)
        block = block[perm][:, perm].tocoo()
        width = int(np.max(np.abs(block.row - block.col))) if block.nnz else 0
        if width <= BANDED_WIDTH_LIMIT and comp.size <= BANDED_SIZE_FACTOR * dense_limit:
            plans.append(("banded", block, width))
        elif comp.size <= dense_limit:
            plans.append(("dense", block))
        else:
            return None
    out = []
    for plan in plans:
        if plan[0] == "dense":
            out.append(np.linalg.eigvalsh(plan[1].toarray()))
        else:
            _, block, width = plan
            bands = np.zeros((width + 1, block.shape[0]))  # lower form: bands[i - j, j] = A[i, j]
            low = block.row >= block.col
            bands[block.row[low] - block.col[low], block.col[low]] = block.data[low]
            out.append(la.eig_banded(bands, lower=True, eigvals_only=True))
    return np.concatenate(out)


def _extreme_block_eigenvalues(sub: sp.csr_matrix, cluster: np.ndarray, external: np.ndarray, count: int,
                               *, seed: int = 0) -> np.ndarray:
    """The ``count`` distinct transverse eigenvalues nearest 0 and the most negative one of a block,
    matrix-free.

    The block's transverse space is the set of vectors on its nodes summing to 0 on every cluster; B of the
    block (``T' W T`` in any orthonormal basis T of that space) is W compressed to it. T is never formed:
    the operator is ``P W_bb P`` with P the projection that subtracts each cluster's mean (O(n) per
    product), whose eigenvalues on the range of P are B's. Since the pattern is admissible, ``W_bb`` (the
    principal submatrix ``sub``) maps that space into itself, and so does its inverse.

    ``L = -W_bb`` is the Laplacian of the block's subgraph plus, on the diagonal, each node's weight to
    nodes outside the block: positive semi-definite, singular exactly on the components of the subgraph
    with no outside link (``external`` false on all their nodes), with the components' indicator vectors
    as null space N. For a connected network that is at most the whole network, whose null vector sums to
    n_l on every cluster and so is not transverse: B is then negative definite and shift-invert at 0 is
    well posed. On a disconnected network N may meet the transverse space (a cluster spread over
    identical components): those are exact zero eigenvalues of B, counted from N, and the rest of the
    spectrum is sought on the complement of N. The solves ground one node per null component and factorise
    the rest of L (sparse LU, minimum degree on L + L'); their answers are defined up to N, which the
    projection removes.

    Near 0 the eigenvalues are tightly clustered (a ring of n nodes: ``4 sin^2(pi k/n)``, 4e-9 apart at
    n = 10^5), which stalls Lanczos on B itself; shift-invert Lanczos (ARPACK, relative tolerance 1e-10)
    separates them. The most negative one is the largest Ritz value of plain Lanczos on ``P L P``, stopped
    when it changes by less than 1e-8 relatively over 10 steps, or after 300 steps: a Ritz value never
    exceeds the true |lambda|, and at the top the spectrum is clustered too, so a residual-based stop
    (ARPACK's) would not come; on a ring of 10^5 nodes it is 3.99993 for 4 after 300 steps (a
    relative 2e-5 short, against MSF interval ends known to ~1e-3).
    """
    n = sub.shape[0]
    lap = (-sub).tocsc()
    sizes = np.bincount(cluster)
    rng = np.random.default_rng(seed)

    off = lap.copy()
    off.setdiag(0.0)
    off.eliminate_zeros()
    ncomp, comp = connected_components(off, directed=False)
    isolated = np.ones(ncomp, dtype=bool)
    isolated[comp[external]] = False
    null_comps = np.flatnonzero(isolated)
    grounded = np.zeros(n, dtype=bool)
    if null_comps.size:
        first = np.full(ncomp, -1)
        first[comp[::-1]] = np.arange(n)[::-1]
        grounded[first[null_comps]] = True
    free = np.flatnonzero(~grounded)

    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])

    def center(x):  # P: subtract each cluster's mean (the block's nodes are laid out cluster by cluster)
        if sizes.size == 1:
            return x - x.mean()
        return x - np.repeat(np.add.reduceat(x, starts) / sizes, sizes)

    # N projected onto the transverse space: the transverse null vectors of L (dim = rank of their Gram).
    zeros = 0
    v = None
    if null_comps.size:
        cols = np.flatnonzero(isolated[comp])
        which = np.searchsorted(null_comps, comp[cols])
        ind = sp.csc_matrix((np.ones(cols.size), (cols, which)), shape=(n, null_comps.size)).toarray() \
            if null_comps.size * n <= 10**8 else None
        if ind is None:
            raise ArithmeticError("too many isolated components in one transverse block")
        v = np.apply_along_axis(center, 0, ind)
        gram = v.T @ v
        ev, evec = np.linalg.eigh(gram)
        keep = ev > 1e-10 * max(1.0, float(ev.max(initial=0.0)))
        zeros = int(keep.sum())
        v = v @ (evec[:, keep] / np.sqrt(ev[keep]))  # orthonormal basis of N's transverse part
        if not zeros:
            v = None

    def project(x):  # onto the transverse space minus its null part
        x = center(x)
        return x if v is None else x - v @ (v.T @ x)

    dim = n - sizes.size - zeros
    if dim <= 0:
        return np.zeros(zeros)
    with threadpool_limits(limits=1, user_api="blas"):  # vector-sized BLAS calls (see _synchronous_spectrum)
        factor = spla.splu(lap[free][:, free].tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                           options={"SymmetricMode": True})

        def inverse(x):
            y = np.zeros(n)
            y[free] = factor.solve(project(x)[free])
            return project(y)

        start = project(rng.standard_normal(n))
        k = min(count - min(count, zeros), dim - 1)
        near = np.zeros(0)
        if k > 0:
            op = spla.LinearOperator((n, n), matvec=inverse, dtype=np.float64)
            mu = spla.eigsh(op, k=k, which="LA", tol=1e-10, v0=start, ncv=min(n - 1, max(2 * k + 1, 20)),
                            return_eigenvectors=False)
            near = 1.0 / mu
        top = _largest_ritz_value(lambda x: project(lap @ x), start)
    return -np.concatenate([np.zeros(min(count, zeros)), near, [top]])


def _largest_ritz_value(matvec, start: np.ndarray, *, rtol: float = 1e-8, max_steps: int = 300) -> float:
    """Largest eigenvalue of a symmetric operator from below: the top Ritz value of plain Lanczos (no
    reorthogonalisation: lost orthogonality makes copies of converged Ritz values, never wrong extreme
    ones), stopped when it moves by less than ``rtol`` relatively over 10 steps."""
    q = start / np.linalg.norm(start)
    previous = np.zeros_like(q)
    beta = 0.0
    alphas: list[float] = []
    betas: list[float] = []
    last = None
    for step in range(1, max_steps + 1):
        w = matvec(q) - beta * previous
        alpha = float(q @ w)
        w -= alpha * q
        alphas.append(alpha)
        beta = float(np.linalg.norm(w))
        if step % 10 == 0 or beta <= 1e-14 * abs(alpha) or step == max_steps:
            top = float(la.eigvalsh_tridiagonal(np.array(alphas), np.array(betas), select="i",
                                                select_range=(step - 1, step - 1))[0]) if betas else alpha
            if beta <= 1e-14 * abs(alpha) or (last is not None and abs(top - last) <= rtol * abs(top)):
                return top
            last = top
        betas.append(beta)
        previous, q = q, w / beta
    return last


def _synchronous_spectrum(d: sp.csr_matrix, sizes: np.ndarray) -> tuple[np.ndarray, bool]:
    """Spectrum of D: all of it for small M; else the eigenvalues nearest 0 and the most negative one.

    Near 0, D's eigenvalues are minus those of ``N^(-1/2) K N^(-1/2)`` with K the Laplacian of the quotient
    network (``N^(1/2) D N^(1/2)`` off the diagonal), found by shift-invert at 0 with exact Laplacian solves
    (:func:`engine.laplacian.eigenvalues_nearest_zero`, which says why other methods fail here).
    """
    m = d.shape[0]
    if m <= FULL_SPECTRUM_LIMIT:
        return np.sort(np.linalg.eigvalsh(d.toarray()))[::-1], True
    root = sp.diags(np.sqrt(sizes.astype(np.float64)))
    links = (root @ d @ root).tocsr()
    links.setdiag(0.0)
    links.eliminate_zeros()
    # ARPACK makes vector-sized BLAS calls, which threaded OpenBLAS makes slower, not faster (a dot of two
    # 15k vectors: 8 ms on 2 threads, 4 us on one, measured on ca_astroph's D).
    with threadpool_limits(limits=1, user_api="blas"):
        near = -eigenvalues_nearest_zero(links, sizes, count=6)
        # ARPACK needs thousands of products here on 10^5 clusters (the bottom of D is clustered as well):
        # the top Ritz value of -D from plain Lanczos, as for the large transverse blocks.
        low = -_largest_ritz_value(lambda x: -(d @ x), np.random.default_rng(0).standard_normal(m),
                                   rtol=1e-11)
    return np.sort(np.concatenate([near, [low]]))[::-1], False


def mode_spectra(network: Network, pattern: Pattern, *, dense_limit: int | None = None) -> Modes:
    """Everything Sec. III needs about a pattern: B's blocks and spectra, D and its spectrum, the residual.

    ``dense_limit`` bounds the dense blocks of B (see :func:`transverse_blocks`)."""
    if network.num_nodes <= DENSE_NETWORK_LIMIT:
        s, w, dense_d = _dense_synchronous(network, pattern)
        d = sp.csr_matrix(dense_d)
        coupling_residual = float(np.abs(w @ s - s @ dense_d).max())
    else:
        d = synchronous_matrix(network, pattern)
        coupling_residual = _coupling_residual(network, pattern, d)
    eig, complete = _synchronous_spectrum(d, pattern.sizes)
    scale = float(network.degrees.max())  # relative: eigenvalues scale with the weights, which may be tiny
    eig = np.where(np.abs(eig) < 1e-12 * scale, 0.0, eig)
    return Modes(transverse_blocks(network, pattern, dense_limit=dense_limit), d, eig, complete, coupling_residual)
