"""Network input: edge lists or adjacency matrices -> a validated weighted network and its Laplacian W.

The paper (Sec. II, eq. 1) couples node ``i`` to node ``j`` with ``w_ij = w_ji > 0`` and sets the diagonal
``w_ii = -sum_j w_ij`` so that ``W`` is a Laplacian (rows sum to zero, eigenvalues <= 0). Everything here
is O(N + E) in memory: a dense N x N array is never built for sparse input.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from engine.errors import InvalidInput

__all__ = ["Network", "network_from_edges", "network_from_adjacency", "read_edge_list"]


@dataclass(frozen=True, eq=False)
class Network:
    """An undirected, weighted, connected network.

    Attributes
    ----------
    num_nodes : int
    sources, targets : int64[E]
        Each undirected link once, ``sources < targets``, sorted by (source, target).
    weights : float64[E]
        Link weights, finite and > 0.
    laplacian : scipy.sparse.csr_matrix
        ``W`` of the paper: ``w_ij`` off the diagonal, ``w_ii = -sum_j w_ij``.
    """

    num_nodes: int
    sources: np.ndarray
    targets: np.ndarray
    weights: np.ndarray
    laplacian: sp.csr_matrix

    @property
    def num_edges(self) -> int:
        return int(self.sources.size)

    @property
    def adjacency(self) -> sp.csr_matrix:
        """The symmetric weighted adjacency (``W`` without its diagonal)."""
        a = self.laplacian.copy()
        a.setdiag(0.0)
        a.eliminate_zeros()
        return a

    @property
    def degrees(self) -> np.ndarray:
        """Weighted degrees ``sum_j w_ij`` (= ``-w_ii``)."""
        return -self.laplacian.diagonal()


def _build(num_nodes: int, sources: np.ndarray, targets: np.ndarray, weights: np.ndarray,
           field: str, require_connected: bool) -> Network:
    order = np.lexsort((targets, sources))
    sources, targets, weights = sources[order], targets[order], weights[order]
    rows = np.concatenate([sources, targets])
    cols = np.concatenate([targets, sources])
    vals = np.concatenate([weights, weights])
    adjacency = sp.csr_matrix((vals, (rows, cols)), shape=(num_nodes, num_nodes))
    degree = np.asarray(adjacency.sum(axis=1)).ravel()
    laplacian = (adjacency - sp.diags(degree, format="csr")).tocsr()
    laplacian.sort_indices()
    if require_connected:
        _require_connected(adjacency, field)
    for a in (sources, targets, weights):
        a.setflags(write=False)
    return Network(num_nodes, sources, targets, weights, laplacian)


def _require_connected(adjacency: sp.csr_matrix, field: str) -> None:
    count, labels = connected_components(adjacency, directed=False)
    if count == 1:
        return
    sizes = np.bincount(labels)
    parts = []
    for c in np.argsort(-sizes, kind="stable")[:5]:
        members = np.flatnonzero(labels == c)
        shown = ", ".join(str(v) for v in members[:5]) + (", ..." if members.size > 5 else "")
        parts.append(f"{{{shown}}} ({members.size} nodes)")
    more = f" and {count - 5} more" if count > 5 else ""
    raise InvalidInput(field, f"the network is disconnected: {count} components, "
                              f"{'; '.join(parts)}{more}; every node needs a path to every other")


def _edge_array(edges: Any, field: str) -> np.ndarray:
    """Rows ``[i, j]`` and ``[i, j, w]`` may be mixed; a missing weight is 1."""
    try:
        return np.asarray(edges, dtype=np.float64)
    except (TypeError, ValueError):
        pass
    rows = []
    try:
        for k, row in enumerate(edges):
            r = [float(x) for x in row]
            if len(r) not in (2, 3):
                raise InvalidInput(f"{field}[{k}]", "an edge is [i, j] or [i, j, weight]")
            rows.append(r if len(r) == 3 else r + [1.0])
    except (TypeError, ValueError):
        raise InvalidInput(field, "must be a list of [i, j] or [i, j, weight] rows of numbers")
    return np.asarray(rows, dtype=np.float64)


def network_from_edges(num_nodes: int, edges: Any, *, field: str = "network",
                       require_connected: bool = True) -> Network:
    """Build a network from an edge list.

    Parameters
    ----------
    num_nodes : int
        Number of nodes; ids are ``0 .. num_nodes - 1``.
    edges : sequence of ``(i, j)`` or ``(i, j, w)``, or an array of shape (E, 2) or (E, 3)
        Each undirected pair once; a missing weight means 1.
    field : str
        Prefix of the field path used in errors.
    require_connected : bool
        Refuse disconnected networks (the default: a pattern of a disconnected network is a pattern of
        each component). ``False`` lets symmetry benchmarks read real networks with isolated nodes.

    Raises
    ------
    InvalidInput
        Out-of-range ids, self-loops, duplicate pairs, non-finite or non-positive weights, no edges,
        or a disconnected network (naming its components).
    """
    if isinstance(num_nodes, bool) or not isinstance(num_nodes, (int, np.integer)):
        raise InvalidInput(f"{field}.num_nodes", "must be an integer")
    num_nodes = int(num_nodes)
    if num_nodes < 2:
        raise InvalidInput(f"{field}.num_nodes", f"a network needs at least 2 nodes, got {num_nodes}")
    arr = _edge_array(edges, f"{field}.edges")
    if arr.size == 0:
        raise InvalidInput(f"{field}.edges", "the network has no edges")
    if arr.ndim != 2 or arr.shape[1] not in (2, 3):
        raise InvalidInput(f"{field}.edges", "must be a list of [i, j] or [i, j, weight] rows")
    ends = arr[:, :2]
    bad = ~np.isfinite(ends) | (ends != np.round(ends))
    if bad.any():
        k = int(np.flatnonzero(bad.any(axis=1))[0])
        raise InvalidInput(f"{field}.edges[{k}]", "node ids must be integers")
    out = (ends < 0) | (ends >= num_nodes)
    if out.any():
        k = int(np.flatnonzero(out.any(axis=1))[0])
        raise InvalidInput(f"{field}.edges[{k}]",
                           f"node id out of range 0..{num_nodes - 1}: {arr[k, 0]:.0f}, {arr[k, 1]:.0f}")
    i = ends[:, 0].astype(np.int64)
    j = ends[:, 1].astype(np.int64)
    loops = np.flatnonzero(i == j)
    if loops.size:
        k = int(loops[0])
        raise InvalidInput(f"{field}.edges[{k}]", f"self-loop at node {i[k]} (w_ii is fixed by the Laplacian)")
    weights = arr[:, 2].copy() if arr.shape[1] == 3 else np.ones(len(arr))
    badw = ~np.isfinite(weights) | (weights <= 0)
    if badw.any():
        k = int(np.flatnonzero(badw)[0])
        raise InvalidInput(f"{field}.edges[{k}]", f"weight must be finite and > 0, got {weights[k]!r}")
    lo, hi = np.minimum(i, j), np.maximum(i, j)
    key = lo * num_nodes + hi
    order = np.argsort(key, kind="stable")
    dup = np.flatnonzero(key[order][1:] == key[order][:-1])
    if dup.size:
        first, second = sorted((int(order[dup[0]]), int(order[dup[0] + 1])))
        raise InvalidInput(f"{field}.edges[{second}]",
                           f"duplicate of edges[{first}]: the pair ({lo[second]}, {hi[second]}) "
                           "must be listed once")
    return _build(num_nodes, lo, hi, weights, field, require_connected)


def network_from_adjacency(adjacency: Any, *, field: str = "network",
                           require_connected: bool = True) -> Network:
    """Build a network from a symmetric adjacency matrix (dense array-like or scipy sparse).

    The diagonal must be zero (no self-loops), entries finite and non-negative, the matrix symmetric
    (exactly: a symmetry of a weighted network must preserve every weight exactly).
    """
    f = f"{field}.adjacency"
    if sp.issparse(adjacency):
        a = sp.coo_matrix(adjacency)
        shape = a.shape
        rows, cols, vals = a.row.astype(np.int64), a.col.astype(np.int64), a.data.astype(np.float64)
    else:
        try:
            dense = np.asarray(adjacency, dtype=np.float64)
        except (TypeError, ValueError):
            raise InvalidInput(f, "must be a square matrix of numbers (rows of equal length)")
        if dense.ndim != 2:
            raise InvalidInput(f, "must be a square matrix (a list of rows)")
        shape = dense.shape
        if shape[0] != shape[1]:
            raise InvalidInput(f, f"must be square, got {shape[0]} x {shape[1]}")
        nonfinite = np.argwhere(~np.isfinite(dense))
        if nonfinite.size:
            r, c = nonfinite[0]
            raise InvalidInput(f"{f}[{r}][{c}]", "entries must be finite")
        rows, cols = np.nonzero(dense)
        vals = dense[rows, cols]
    if shape[0] != shape[1]:
        raise InvalidInput(f, f"must be square, got {shape[0]} x {shape[1]}")
    n = int(shape[0])
    if n < 2:
        raise InvalidInput(f, f"a network needs at least 2 nodes, got {n}")
    keep = vals != 0
    rows, cols, vals = rows[keep], cols[keep], vals[keep]
    bad = ~np.isfinite(vals)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise InvalidInput(f"{f}[{rows[k]}][{cols[k]}]", "entries must be finite")
    neg = vals < 0
    if neg.any():
        k = int(np.flatnonzero(neg)[0])
        raise InvalidInput(f"{f}[{rows[k]}][{cols[k]}]", f"weights must be non-negative, got {vals[k]!r}")
    diag = rows == cols
    if diag.any():
        k = int(np.flatnonzero(diag)[0])
        raise InvalidInput(f"{f}[{rows[k]}][{cols[k]}]",
                           "the diagonal must be zero (self-loops are not allowed; w_ii comes from the Laplacian)")
    # Symmetry: the (i, j) entries must match the (j, i) entries exactly.
    upper = rows < cols
    ukey = rows[upper] * n + cols[upper]
    lkey = cols[~upper] * n + rows[~upper]
    uval, lval = vals[upper], vals[~upper]
    uo, lo_ = np.argsort(ukey), np.argsort(lkey)
    ukey, uval, lkey, lval = ukey[uo], uval[uo], lkey[lo_], lval[lo_]
    if ukey.size != lkey.size or not np.array_equal(ukey, lkey) or not np.array_equal(uval, lval):
        missing = np.setdiff1d(ukey, lkey)
        extra = np.setdiff1d(lkey, ukey)
        if missing.size:
            r, c = divmod(int(missing[0]), n)
            raise InvalidInput(f"{f}[{r}][{c}]", f"asymmetric: entry ({r}, {c}) is nonzero but ({c}, {r}) is 0")
        if extra.size:
            c, r = divmod(int(extra[0]), n)
            raise InvalidInput(f"{f}[{r}][{c}]", f"asymmetric: entry ({r}, {c}) is nonzero but ({c}, {r}) is 0")
        k = int(np.flatnonzero(uval != lval)[0])
        r, c = divmod(int(ukey[k]), n)
        raise InvalidInput(f"{f}[{r}][{c}]",
                           f"asymmetric: w[{r}][{c}] = {uval[k]!r} but w[{c}][{r}] = {lval[k]!r}")
    if ukey.size == 0:
        raise InvalidInput(f, "the network has no edges")
    src, dst = np.divmod(ukey, n)
    return _build(n, src.astype(np.int64), dst.astype(np.int64), uval.astype(np.float64), field,
                  require_connected)


def read_edge_list(path: str | Path, *, require_connected: bool = True) -> Network:
    """Read a plain edge-list file: ``i j`` or ``i j w`` per line, ``#`` comments, 0-based ids.

    A header comment ``# ... n=<num_nodes> ...`` (as in ``shared/networks/``) fixes the node count, so that
    isolated nodes are counted; without it the count is ``max id + 1``.
    """
    path = Path(path)
    num_nodes = None
    with path.open() as fh:
        for line in fh:
            if not line.startswith("#"):
                break
            for token in line[1:].split():
                if token.startswith("n="):
                    num_nodes = int(token[2:])
    data = np.loadtxt(path, comments="#", ndmin=2)
    if num_nodes is None:
        num_nodes = int(data[:, :2].max()) + 1 if data.size else 0
    return network_from_edges(num_nodes, data, field=str(path.name), require_connected=require_connected)
