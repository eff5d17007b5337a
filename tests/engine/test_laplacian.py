"""Laplacian solves by partial elimination, and the eigenvalues nearest 0, against dense linear algebra."""
import numpy as np
import pytest
import scipy.sparse as sp

import engine.laplacian as laplacian
from engine.laplacian import eigenvalues_nearest_zero, laplacian_solver


def random_network(n: int, extra: int, seed: int, components: int = 1) -> sp.csr_matrix:
    """A weighted network: ``components`` random trees (pendant paths and leaves aplenty) plus ``extra``
    random links inside each, weights in [0.5, 2]."""
    rng = np.random.default_rng(seed)
    rows, cols = [], []
    for c in range(components):
        base = c * n
        for v in range(1, n):
            rows.append(base + v)
            cols.append(base + int(rng.integers(0, v)))
        for _ in range(extra):
            a, b = rng.integers(0, n, size=2)
            if a != b:
                rows.append(base + int(a))
                cols.append(base + int(b))
    w = rng.uniform(0.5, 2.0, size=len(rows))
    a = sp.coo_matrix((w, (rows, cols)), shape=(n * components,) * 2).tocsr()
    a = (a + a.T).tocsr()
    a.setdiag(0.0)
    a.eliminate_zeros()
    return a


def laplacian_of(a: sp.csr_matrix) -> np.ndarray:
    dense = a.toarray()
    return np.diag(dense.sum(axis=1)) - dense


@pytest.mark.parametrize("extra, components, direct", [
    (0, 1, True),      # a tree: everything but one vertex is eliminated
    (60, 1, True),     # a small core: grounded LU
    (400, 1, False),   # a core beyond the direct limit: CG
    (300, 3, False),   # three components, each with its own constant null vector
    (300, 3, True),
])
def test_solve_satisfies_the_system(extra, components, direct, monkeypatch):
    if not direct:
        monkeypatch.setattr(laplacian, "DIRECT_CORE_LIMIT", 0)
    a = random_network(300, extra, seed=extra + components, components=components)
    k = laplacian_of(a)
    solver = laplacian_solver(a)
    assert solver.eliminated.size + solver.core.size == a.shape[0]
    if extra == 0:
        assert solver.core.size == 1
    b = np.random.default_rng(1).standard_normal(a.shape[0])
    labels = np.repeat(np.arange(components), 300)
    b -= np.bincount(labels, weights=b)[labels] / 300  # in the range of K: zero sum per component
    x = solver.solve(b)
    np.testing.assert_allclose(k @ x, b, atol=1e-9 * np.abs(b).max())


def test_schur_complement_is_exact():
    a = random_network(200, 80, seed=5)
    k = laplacian_of(a)
    solver = laplacian_solver(a)
    e, c = solver.eliminated, solver.core
    expected = k[np.ix_(c, c)] - k[np.ix_(c, e)] @ np.linalg.solve(k[np.ix_(e, e)], k[np.ix_(e, c)])
    np.testing.assert_allclose(solver.schur.toarray(), expected, atol=1e-10)


@pytest.mark.parametrize("components", [1, 2])
def test_eigenvalues_nearest_zero_match_the_dense_spectrum(components, monkeypatch):
    monkeypatch.setattr(laplacian, "DIRECT_CORE_LIMIT", 0)  # the CG path, the one large networks take
    a = random_network(400, 150, seed=11, components=components)
    mass = np.random.default_rng(2).integers(1, 6, size=a.shape[0]).astype(float)
    root = np.diag(1.0 / np.sqrt(mass))
    dense = np.linalg.eigvalsh(root @ laplacian_of(a) @ root)
    near = eigenvalues_nearest_zero(a, mass, count=6)
    np.testing.assert_allclose(near, dense[:6], atol=1e-9)
    assert np.count_nonzero(near == 0.0) == components


def test_repeated_eigenvalues_are_found_at_least_once():
    # Twenty identical pendant paths on one vertex of a cycle: a 19-fold eigenvalue near 0. Lanczos from one
    # start vector finds every distinct eigenvalue in turn but not every copy of a repeated one (4 of the
    # 19 here); what is promised is lambda_2 and each distinct value up to the largest returned.
    rows, cols = [], []
    hub_cycle = list(range(30))
    for v in hub_cycle:
        rows.append(v)
        cols.append((v + 1) % 30)
    nxt = 30
    for _ in range(20):
        prev = 0
        for _ in range(6):
            rows.append(prev)
            cols.append(nxt)
            prev = nxt
            nxt += 1
    a = sp.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(nxt, nxt)).tocsr()
    a = (a + a.T).tocsr()
    dense = np.linalg.eigvalsh(laplacian_of(a))
    assert np.sum(np.isclose(dense[:12], dense[11])) >= 6  # the test is about a multiple eigenvalue
    near = eigenvalues_nearest_zero(a, np.ones(nxt), count=12)
    np.testing.assert_allclose(near[:2], dense[:2], atol=1e-9)
    assert np.all(np.diff(near) >= 0)
    distinct = np.unique(np.round(dense[dense <= near[-1] + 1e-9], 8))
    assert np.array_equal(np.unique(np.round(near, 8)), distinct)


def dict_elimination(adjacency: sp.csr_matrix, max_degree: int):
    """The elimination as engine.laplacian had it in Python (a dict of links per vertex), the reference the
    compiled one must reproduce: the same vertices in the same order, the same fill, the same factor."""
    m = adjacency.shape[0]
    ptr, ind, dat = adjacency.indptr.tolist(), adjacency.indices.tolist(), adjacency.data.tolist()
    links = [dict(zip(ind[ptr[v]:ptr[v + 1]], dat[ptr[v]:ptr[v + 1]])) for v in range(m)]
    buckets = [[] for _ in range(max_degree + 1)]  # buckets[d]: vertices last seen with degree d
    for v, nb in enumerate(links):
        if 0 < len(nb) <= max_degree:
            buckets[len(nb)].append(v)
    order = []
    counts, f_rows, f_weights = [], [], []
    degree = 1
    while degree <= max_degree:
        if not buckets[degree]:
            degree += 1
            continue
        v = buckets[degree].pop()
        nb = links[v]
        if nb is None or len(nb) != degree:
            continue  # stale entry: v was eliminated, or its degree changed since it was filed
        links[v] = None
        order.append(v)
        counts.append(degree)
        f_rows.extend(nb.keys())
        f_weights.extend(nb.values())
        if degree == 1:  # a leaf goes with its link and changes nothing else
            (u,) = nb
            lu = links[u]
            del lu[v]
            if 0 < len(lu) <= max_degree:
                buckets[len(lu)].append(u)
                degree = 1
            continue
        items = list(nb.items())
        total = sum(nb.values())
        for a, (ua, wa) in enumerate(items):  # eliminating v joins its neighbours: w_ab += w_av w_vb / sum
            la = links[ua]
            del la[v]
            for ub, wb in items[a + 1:]:
                w = wa * wb / total
                la[ub] = la.get(ub, 0.0) + w
                lb = links[ub]
                lb[ua] = lb.get(ua, 0.0) + w
        for u, _ in items:
            du = len(links[u])
            if 0 < du <= max_degree:
                buckets[du].append(u)
                degree = min(degree, du)
    core = [v for v in range(m) if links[v] is not None]
    rows, cols, vals = [], [], []
    for v in core:
        nb = links[v]
        rows.extend([v] * len(nb))
        cols.extend(nb.keys())
        vals.extend(nb.values())
    columns = (np.asarray(counts, dtype=np.int64), np.asarray(f_rows, dtype=np.int64),
               np.asarray(f_weights, dtype=np.float64))
    return np.asarray(order, dtype=np.int64), np.asarray(core, dtype=np.int64), (rows, cols, vals), columns


def grid_network(side: int, seed: int) -> sp.csr_matrix:
    """A side x side grid, weights in [0.5, 2]: every vertex of degree <= 4, so all are filed at once and
    the elimination fills as it goes (the lists and the buckets have to grow)."""
    idx = np.arange(side * side).reshape(side, side)
    rows = np.concatenate([idx[:, :-1].ravel(), idx[:-1, :].ravel()])
    cols = np.concatenate([idx[:, 1:].ravel(), idx[1:, :].ravel()])
    w = np.random.default_rng(seed).uniform(0.5, 2.0, size=rows.size)
    a = sp.coo_matrix((w, (rows, cols)), shape=(side * side,) * 2).tocsr()
    return (a + a.T).tocsr()


@pytest.mark.parametrize("n, extra, seed", [(300, 0, 1), (300, 120, 2), (2000, 600, 3), (500, 2000, 4), (30, -1, 5)])
def test_compiled_elimination_reproduces_the_dict_elimination(n, extra, seed):
    a = random_network(n, extra, seed=seed) if extra >= 0 else grid_network(n, seed)
    a.sort_indices()
    order, core, (rows, cols, vals), (counts, f_rows, f_weights) = laplacian._eliminate(a, 4)
    r_order, r_core, (r_rows, r_cols, r_vals), (r_counts, r_f_rows, r_f_weights) = dict_elimination(a, 4)
    assert order.size > 0 and core.size > 0
    np.testing.assert_array_equal(order, r_order)
    np.testing.assert_array_equal(core, r_core)
    np.testing.assert_array_equal(counts, r_counts)
    np.testing.assert_array_equal(f_rows, r_f_rows)
    np.testing.assert_array_equal(f_weights, r_f_weights)  # the same sums in the same order: bit for bit
    schur = sp.csr_matrix((vals, (rows, cols)), shape=a.shape)
    expected = sp.csr_matrix((r_vals, (r_rows, r_cols)), shape=a.shape)
    assert (schur != expected).nnz == 0
