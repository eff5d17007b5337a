"""Solving with the Laplacian of a large sparse network, and its eigenvalues nearest zero.

The synchronous block D of a pattern (eq. 8) is, up to a diagonal scaling, minus the Laplacian K of the
quotient network (``K_lm`` = total weight of the links between clusters l and m), and the synchronous
threshold needs its eigenvalue nearest 0, ``lambda^s_2``. On large networks those eigenvalues are tightly
clustered (every copy of a pendant tree or chain contributes one, all alike), so Lanczos on D needs tens of
thousands of products. Shift-invert at 0 separates them (they become 1/lambda), but it needs exact solves
with K, and both textbook solvers fail at M ~ 10^5 (measured on the 10^5-node synthetic network, M = 73 553
clusters): a sparse LU of K fills catastrophically on the expander-like core (SuperLU with minimum degree:
more than 200 s), and Jacobi-preconditioned CG needs ~140 iterations, because the pendant trees are what
make K ill-conditioned.

So the vertices of low degree are eliminated exactly first, in minimum-degree order (a partial Cholesky:
a vertex of degree d adds at most d(d-1)/2 links among its neighbours, none for leaves, one for a vertex
of degree 2, so trees and chains vanish at no cost). What is left is the Schur complement of K on a core
of better-connected vertices, itself a Laplacian, on which Jacobi-preconditioned CG converges in about 30
iterations (at M = 73 553: core 17 496 vertices, 29 iterations, 13 ms a solve). The elimination and the
two triangular sweeps of a solve are compiled (numba): at M = 883 054 (the 10^6-node network) the
elimination in Python took 3.8 s and SuperLU's solves of the eliminated part 0.10 s per Laplacian solve.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numba import njit
from scipy.sparse.csgraph import connected_components

from engine.hanging_trees import leaf_rounds

__all__ = ["LaplacianSolver", "laplacian_solver", "eigenvalues_nearest_zero", "warm"]


#: Cores up to this many vertices are factorised directly (sparse LU, one vertex per component grounded);
#: larger ones are solved by CG. A small core is what tree-like networks leave (US power grid: 466 of the
#: 4466 clusters), and there CG is slow (planar: ~150 iterations) while the LU costs ~2 ms.
DIRECT_CORE_LIMIT = 1000


@njit(cache=True, nogil=True, boundscheck=False)
def _forward(ptr, rows, coef, x):  # pragma: no cover - compiled
    """``x <- L^-1 x`` for the unit lower factor, in elimination positions: every eliminated vertex passes
    its value on to its neighbours at elimination time (``x_u += w_uv / d_v * x_v``)."""
    for k in range(ptr.size - 1):
        xv = x[k]
        for j in range(ptr[k], ptr[k + 1]):
            x[rows[j]] += coef[j] * xv


@njit(cache=True, nogil=True, boundscheck=False)
def _backward(ptr, rows, coef, pivot, x):  # pragma: no cover - compiled
    """``x <- L'^-1 D^-1 x`` on the eliminated positions, the core part of x being solved already:
    ``x_v = x_v / d_v + sum_u w_uv / d_v * x_u``, last eliminated first."""
    for k in range(ptr.size - 2, -1, -1):
        s = x[k] / pivot[k]
        for j in range(ptr[k], ptr[k + 1]):
            s += coef[j] * x[rows[j]]
        x[k] = s


@dataclass(frozen=True, eq=False)
class LaplacianSolver:
    """Solves ``K x = b`` for the Laplacian K of a network, for right-hand sides summing to 0 on every
    connected component (the range of K); the solution is defined up to a constant per component.

    Built by :func:`laplacian_solver`. ``eliminated`` are the vertices removed by exact elimination, in
    that order; ``core`` the rest, on which the Schur complement ``schur`` (a Laplacian) is solved, directly
    when the core has at most ``DIRECT_CORE_LIMIT`` vertices, else by Jacobi-preconditioned CG.

    The elimination is kept as the factor ``K = L D L'`` restricted to the eliminated vertices: vertex v,
    eliminated with links of weights ``w_uv`` to its then neighbours u, has pivot ``d_v = sum_u w_uv`` (a
    Schur complement of a Laplacian is a Laplacian: its diagonal is the sum of its links) and
    ``L_uv = -w_uv / d_v``. A solve is one forward sweep over the eliminated vertices (which leaves the
    core's right-hand side of the Schur system), the core solve, and one backward sweep: O(nonzeros of L),
    compiled. The factor of ``K_EE`` was SuperLU's before, solved twice per Laplacian solve: at 10^6 nodes
    (quotient of 883 054 clusters, 818 608 eliminated) its two solves took 0.10 s against 0.025 s for the
    two sweeps (docs/benchmarks-analysis.md). The sweeps work on positions (eliminated in order, then the
    core), so they run forward, then backward, through memory.
    """

    eliminated: np.ndarray
    core: np.ndarray
    schur: sp.csr_matrix
    rtol: float
    _ptr: np.ndarray       # factor column k (k-th eliminated vertex): entries ptr[k]:ptr[k + 1]
    _rows: np.ndarray      # their rows, as positions (eliminated in order, then the core)
    _coef: np.ndarray      # w_uv / d_v
    _pivot: np.ndarray     # d_v
    _core_factor: object   # SuperLU of the grounded Schur complement (the direct path)
    _free: np.ndarray      # core positions not grounded (the direct path)
    _jacobi: sp.dia_matrix  # diag(schur)^-1 (1 where it is 0: a component reduced to one vertex)

    def solve(self, b: np.ndarray) -> np.ndarray:
        """One solution x of ``K x = b`` (block elimination: forward sweep, core, backward sweep)."""
        b = np.asarray(b, dtype=np.float64)
        e = self.eliminated.size
        order = np.concatenate([self.eliminated, self.core]) if e else self.core
        y = b[order]
        if e:
            _forward(self._ptr, self._rows, self._coef, y)
        rhs = y[e:]
        x_c = np.zeros_like(rhs)
        if self.core.size <= DIRECT_CORE_LIMIT:
            if self._free.size:
                x_c[self._free] = self._core_factor.solve(rhs[self._free])
        else:
            x_c, info = spla.cg(self.schur, rhs, rtol=self.rtol, atol=0.0, maxiter=20 * self.core.size,
                                M=self._jacobi)
            if info:  # out of iterations: keep the answer if it is still accurate enough for Lanczos
                residual = np.linalg.norm(rhs - self.schur @ x_c) / np.linalg.norm(rhs)
                if residual > 1e-8:
                    raise ArithmeticError(f"CG on the Laplacian core stalled at relative residual {residual:.1e} "
                                          f"after {info} iterations (link weights too disparate?)")
        y[e:] = x_c
        if e:
            _backward(self._ptr, self._rows, self._coef, self._pivot, y)
        x = np.empty_like(b)
        x[order] = y
        return x


@njit(cache=True, nogil=True, boundscheck=False)
def _remove(nbr, wgt, start, length, x, y):  # pragma: no cover - compiled
    """Drop y from x's neighbour list, keeping the order of the others (a dict's deletion)."""
    s, n = start[x], length[x]
    k = 0
    while nbr[s + k] != y:
        k += 1
    for j in range(s + k, s + n - 1):
        nbr[j] = nbr[j + 1]
        wgt[j] = wgt[j + 1]
    length[x] = n - 1


@njit(cache=True, nogil=True, boundscheck=False)
def _eliminate_compiled(ptr, ind, dat, max_degree):  # pragma: no cover - compiled
    """:func:`_eliminate` on CSR arrays. Each vertex's neighbours are a list in a shared pool, in insertion
    order (deletion shifts, fill is appended; a full list moves to the pool's end with twice the room), so
    the elimination visits vertices and neighbours in exactly the order of a dict per vertex."""
    m = ptr.size - 1
    start = np.empty(m, np.int64)
    length = np.empty(m, np.int64)
    cap = np.empty(m, np.int64)
    used = 0
    for v in range(m):
        start[v] = used
        length[v] = ptr[v + 1] - ptr[v]
        cap[v] = length[v] + 2
        used += cap[v]
    nbr = np.empty(used + 16, np.int64)  # grown when a moved list needs room
    wgt = np.empty(used + 16, np.float64)
    for v in range(m):
        for j in range(length[v]):
            nbr[start[v] + j] = ind[ptr[v] + j]
            wgt[start[v] + j] = dat[ptr[v] + j]
    alive = np.ones(m, np.bool_)
    # buckets[d]: a stack of the vertices last seen with degree d
    filed = np.zeros(max_degree + 1, np.int64)
    for v in range(m):
        if 0 < length[v] <= max_degree:
            filed[length[v]] += 1
    buckets = np.empty((max_degree + 1, filed.max() + 16), np.int64)  # widened when full
    bsize = np.zeros(max_degree + 1, np.int64)
    for v in range(m):
        d = length[v]
        if 0 < d <= max_degree:
            buckets[d, bsize[d]] = v
            bsize[d] += 1
    order = np.empty(m, np.int64)
    counts = np.empty(m, np.int64)
    f_rows = np.empty(m * max_degree, np.int64)
    f_weights = np.empty(m * max_degree, np.float64)
    its_u = np.empty(max_degree, np.int64)
    its_w = np.empty(max_degree, np.float64)
    ne = 0
    nf = 0
    degree = 1
    while degree <= max_degree:
        if bsize[degree] == 0:
            degree += 1
            continue
        bsize[degree] -= 1
        v = buckets[degree, bsize[degree]]
        if not alive[v] or length[v] != degree:
            continue  # stale entry: v was eliminated, or its degree changed since it was filed
        alive[v] = False
        order[ne] = v
        counts[ne] = degree
        ne += 1
        total = 0.0
        for j in range(degree):
            its_u[j] = nbr[start[v] + j]
            its_w[j] = wgt[start[v] + j]
            f_rows[nf] = its_u[j]
            f_weights[nf] = its_w[j]
            nf += 1
            total += its_w[j]
        length[v] = 0
        for a in range(degree):  # eliminating v joins its neighbours: w_ab += w_av w_vb / sum
            ua = its_u[a]
            _remove(nbr, wgt, start, length, ua, v)
            for b in range(a + 1, degree):
                ub = its_u[b]
                w = its_w[a] * its_w[b] / total
                for x, y in ((ua, ub), (ub, ua)):
                    s, n = start[x], length[x]
                    k = 0
                    while k < n and nbr[s + k] != y:
                        k += 1
                    if k < n:
                        wgt[s + k] += w
                        continue
                    if n == cap[x]:  # move x's list to the end of the pool, with twice the room
                        if used + 2 * n > nbr.size:
                            grow = max(2 * nbr.size, used + 2 * n)
                            nbr2 = np.empty(grow, np.int64)
                            wgt2 = np.empty(grow, np.float64)
                            nbr2[:used] = nbr[:used]
                            wgt2[:used] = wgt[:used]
                            nbr, wgt = nbr2, wgt2
                        nbr[used:used + n] = nbr[s:s + n]
                        wgt[used:used + n] = wgt[s:s + n]
                        start[x] = used
                        s = used
                        cap[x] = 2 * n
                        used += 2 * n
                    nbr[s + n] = y
                    wgt[s + n] = w
                    length[x] = n + 1
        for a in range(degree):
            u = its_u[a]
            du = length[u]
            if 0 < du <= max_degree:
                if bsize[du] == buckets.shape[1]:
                    wider = np.empty((max_degree + 1, 2 * buckets.shape[1]), np.int64)
                    wider[:, :buckets.shape[1]] = buckets
                    buckets = wider
                buckets[du, bsize[du]] = u
                bsize[du] += 1
                if du < degree:
                    degree = du
    core = np.flatnonzero(alive)
    nnz = 0
    for v in core:
        nnz += length[v]
    rows = np.empty(nnz, np.int64)
    cols = np.empty(nnz, np.int64)
    vals = np.empty(nnz, np.float64)
    k = 0
    for v in core:
        for j in range(length[v]):
            rows[k] = v
            cols[k] = nbr[start[v] + j]
            vals[k] = wgt[start[v] + j]
            k += 1
    return order[:ne], core, rows, cols, vals, counts[:ne], f_rows[:nf], f_weights[:nf]


def _eliminate(adjacency: sp.csr_matrix, max_degree: int):
    """Minimum-degree elimination of the vertices of degree <= max_degree (never the last vertex of a
    component), the vertex of least degree first, the last filed first among equals. Returns (eliminated
    order, core vertices, Schur complement's links as coo triplets, factor columns): the columns are, per
    eliminated vertex in order, its neighbours and link weights at the moment it was eliminated (``counts``
    per vertex, then ``rows``, ``weights`` flat), from which the ``L D L'`` factor of K follows (see
    :class:`LaplacianSolver`). Compiled (:func:`_eliminate_compiled`): a dict per vertex in Python took
    3.8 s of CPU at 10^6 nodes (the 2-core of the quotient: 0.3 M vertices)."""
    order, core, rows, cols, vals, counts, f_rows, f_weights = _eliminate_compiled(
        adjacency.indptr.astype(np.int64), adjacency.indices.astype(np.int64),
        adjacency.data.astype(np.float64), int(max_degree))
    return order, core, (rows, cols, vals), (counts, f_rows, f_weights)


def _peel_then_eliminate(adjacency: sp.csr_matrix, max_degree: int):
    """:func:`_eliminate`, with the hanging trees peeled off first by vectorised rounds
    (:func:`engine.hanging_trees.leaf_rounds`): eliminating a leaf only drops it and its link (the Schur
    complement is the Laplacian of the rest), and on tree-heavy networks most vertices go that way, at
    numpy speed instead of one dict operation at a time. A peeled leaf's factor column is its one link."""
    peeled = leaf_rounds(adjacency.indptr, adjacency.indices)
    if peeled is None or not peeled[0]:
        return _eliminate(adjacency, max_degree)
    rounds, parent, link = peeled
    leaves = np.concatenate(rounds)
    rest = np.flatnonzero(parent < 0)
    order, core, (rows, cols, vals), (counts, f_rows, f_weights) = _eliminate(adjacency[rest][:, rest].tocsr(),
                                                                             max_degree)
    columns = (np.concatenate([np.ones(leaves.size, dtype=np.int64), counts]),
               np.concatenate([parent[leaves], rest[f_rows]]),
               np.concatenate([adjacency.data[link[leaves]], f_weights]))
    return (np.concatenate([leaves, rest[order]]), rest[core],
            (rest[np.asarray(rows, dtype=np.int64)], rest[np.asarray(cols, dtype=np.int64)], vals), columns)


def laplacian_solver(adjacency: sp.spmatrix, *, max_degree: int = 4, rtol: float = 1e-12) -> LaplacianSolver:
    """A solver for the Laplacian ``K = diag(A 1) - A`` of a weighted network (symmetric A >= 0, zero diagonal).

    Parameters
    ----------
    adjacency : sparse matrix
        The link weights.
    max_degree : int
        Vertices are eliminated exactly while their current degree is at most this (fill per elimination
        at most max_degree(max_degree-1)/2 links); 4 was the fastest on the 10^5-node synthetic network.
    rtol : float
        Relative residual of CG on the core.
    """
    a = sp.csr_matrix(adjacency, dtype=np.float64)
    a.sort_indices()
    m = a.shape[0]
    eliminated, core, (rows, cols, vals), (counts, f_rows, f_weights) = _peel_then_eliminate(a, max_degree)
    position = np.empty(m, dtype=np.int64)
    position[eliminated] = np.arange(eliminated.size)
    position[core] = eliminated.size + np.arange(core.size)
    local = position[core[0]] if core.size else 0
    schur_links = sp.csr_matrix((vals, (position[np.asarray(rows, dtype=np.int64)] - local,
                                        position[np.asarray(cols, dtype=np.int64)] - local)),
                                shape=(core.size,) * 2)
    degree = np.asarray(schur_links.sum(axis=1)).ravel()
    schur = (sp.diags(degree) - schur_links).tocsr()
    jacobi = np.where(degree > 0, 1.0 / np.where(degree > 0, degree, 1.0), 1.0)
    core_factor, free = None, np.zeros(0, dtype=np.int64)
    if 0 < core.size <= DIRECT_CORE_LIMIT:
        _, component = connected_components(schur_links, directed=False)
        grounded = np.zeros(core.size, dtype=bool)
        grounded[np.unique(component, return_index=True)[1]] = True
        free = np.flatnonzero(~grounded)
        if free.size:
            core_factor = spla.splu(schur[free][:, free].tocsc(), permc_spec="MMD_AT_PLUS_A")
    ptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    pivot = np.add.reduceat(f_weights, ptr[:-1]) if counts.size else np.zeros(0)
    coef = f_weights / np.repeat(pivot, counts)
    return LaplacianSolver(eliminated, core, schur, rtol, ptr, position[f_rows], coef, pivot, core_factor, free,
                           sp.diags(jacobi))


def eigenvalues_nearest_zero(adjacency: sp.spmatrix, mass: np.ndarray, count: int) -> np.ndarray:
    """The ``count`` eigenvalues nearest 0 of ``N^(-1/2) K N^(-1/2)`` (``N = diag(mass)``, K the Laplacian of
    ``adjacency``), ascending, zeros (one per connected component) included.

    For a pattern's quotient network (mass = cluster sizes) these are minus the eigenvalues of D nearest 0
    (eq. 8). Shift-invert Lanczos at 0 on the complement of the null space ``N^(1/2) 1`` (per component),
    with the exact solves of :func:`laplacian_solver`.
    """
    a = sp.csr_matrix(adjacency, dtype=np.float64)
    m = a.shape[0]
    s = np.sqrt(np.asarray(mass, dtype=np.float64))
    components, label = connected_components(a, directed=False)
    norms = np.sqrt(np.bincount(label, weights=s * s, minlength=components))
    z = s / norms[label]  # null vector of each component, unit norm, stored as one array

    def project(x):
        if components == 1:  # one BLAS dot and axpy instead of two O(m) gathers
            return x - (z @ x) * z
        return x - z * np.bincount(label, weights=z * x, minlength=components)[label]

    solver = laplacian_solver(a)

    def inverse(b):  # (N^-1/2 K N^-1/2)^+ b = N^1/2 K^+ N^1/2 b on the complement of the null space
        return project(s * solver.solve(s * project(b)))

    nonzero = min(count - components, m - components - 1)
    if nonzero <= 0:
        return np.zeros(min(count, components))
    op = spla.LinearOperator((m, m), matvec=inverse, dtype=np.float64)
    v0 = project(np.ones(m) + np.arange(m) / m)
    mu = spla.eigsh(op, k=nonzero, which="LA", tol=1e-10, v0=v0, ncv=min(m - 1, max(2 * nonzero + 1, 20)),
                    return_eigenvectors=False)
    return np.concatenate([np.zeros(components), np.sort(1.0 / mu)])


def warm() -> None:
    """Compile (or load from numba's disk cache) the elimination and the sweeps on a tiny network, so that
    the first large analysis in a process does not pay their compile (10-13 s on a loaded 2-core machine;
    ``service.pool`` calls this at start beside the kernels' warm-up)."""
    src = np.array([0, 1, 2, 3, 4, 5, 0])  # a ring of 6 (eliminated by the compiled code) and a leaf (peeled)
    dst = np.array([1, 2, 3, 4, 5, 0, 6])
    a = sp.coo_matrix((np.ones(14), (np.r_[src, dst], np.r_[dst, src])), shape=(7, 7)).tocsr()
    laplacian_solver(a).solve(np.array([1.0, -1.0, 0.0, 0.0, 1.0, -1.0, 0.0]))
