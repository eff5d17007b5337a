"""Network input: edge lists or adjacency matrices -> a validated weighted network and its Laplacian W.

The paper (Sec. II, eq. 1) couples node ``i`` to node ``j`` with ``w_ij = w_ji > 0`` and sets the diagonal
``w_ii = -sum_j w_ij`` so that ``W`` is a Laplacian (rows sum to zero, eigenvalues <= 0). Everything here
is O(N + E) in memory: a dense N x N array is never built for sparse input.

Real data needs a few choices, all explicit and off by default:

- **Disconnected networks** are accepted (``require_connected=False``, the default): the method applies
  component by component, and a symmetry may swap whole components. ``require_connected=True`` refuses
  them, naming the components.
- **Parallel edges** (two rows for one pair: parallel lines of a grid) are refused unless
  ``parallel_edges="sum"`` (what Laplacian coupling means for parallel lines: their weights add) or
  ``"max"``. **Self-loops** are refused unless ``self_loops="drop"``: a self-loop has no effect on a
  Laplacian (``w_ii`` is fixed by the row sum), so dropping it changes nothing.
- **Weight tolerance** (relative, default 0 = exact): weights that agree within it form one *weight class*
  (:attr:`Network.weight_class`). The symmetry search, the admissibility check of given clusters and the
  verification of subgroup generators then treat a class as one weight; spectra and thresholds keep the
  weights as given, so a pattern found that way is admissible up to the tolerance (``coupling_residual``
  says by how much).
- **Extreme numbers**: weights must lie in ``WEIGHT_RANGE`` and weighted degrees below its upper end. The
  eigen-solvers square matrix entries (norms, Lanczos inner products), so ~1e154 is where double precision
  overflows; the range keeps a margin below that, and the same margin above underflow. The analysis scales
  with the weights (W -> cW scales every eigenvalue by c), so rescaling the weights, and epsilon by 1/c,
  brings any network into range.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from engine import _validate as check
from engine.errors import InvalidInput

__all__ = ["Network", "with_labels", "network_from_edges", "network_from_adjacency", "read_edge_list", "weight_classes_of",
           "WEIGHT_RANGE", "PARALLEL_EDGES", "SELF_LOOPS", "DENSE_NETWORK_LIMIT"]

#: Weights and weighted degrees must lie in this range (see the module docstring: squares of the entries
#: must stay finite and normal in the eigen-solvers, with a margin of 1e4).
WEIGHT_RANGE = (1e-150, 1e150)
PARALLEL_EDGES = ("refuse", "sum", "max")
SELF_LOOPS = ("refuse", "drop")

#: Networks up to this many nodes are handled with dense arrays: a sparse matrix operation costs ~50-100 us
#: of fixed overhead whatever its size, dense products of such sizes cost microseconds (the Nepal analysis
#: spent 3 of its 6 ms in scipy.sparse before this).
DENSE_NETWORK_LIMIT = 256


@dataclass(frozen=True, eq=False)
class Network:
    """An undirected, weighted network (connected or not).

    Attributes
    ----------
    num_nodes : int
    sources, targets : int64[E]
        Each undirected link once, ``sources < targets``, sorted by (source, target).
    weights : float64[E]
        Link weights, finite and > 0.
    laplacian : scipy.sparse.csr_matrix
        ``W`` of the paper: ``w_ij`` off the diagonal, ``w_ii = -sum_j w_ij``.
    weight_tolerance : float
        Relative tolerance under which two weights count as equal (0: exact); see :attr:`weight_class`.
    field : str
        Where the network came from in the caller's request (``"network.edges"``, ``"network.adjacency"``):
        numerical failures found later (an eigen-solver that does not converge) name it.
    """

    num_nodes: int
    sources: np.ndarray
    targets: np.ndarray
    weights: np.ndarray
    laplacian: sp.csr_matrix
    weight_tolerance: float = 0.0
    field: str = "network"
    labels: tuple | None = None  # one name per node, for outputs only (check_labels)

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

    @cached_property
    def components(self) -> tuple[int, np.ndarray]:
        """``(count, labels)``: the connected components (isolated nodes are components of their own)."""
        if self.num_nodes <= 256:  # scipy.csgraph's input checks alone cost ~130 us (Nepal: 40 us in all here)
            root = _min_labels(self.num_nodes, self.sources, self.targets)
            is_root = root == np.arange(self.num_nodes)
            labels = (np.cumsum(is_root) - 1)[root]
            count = int(is_root.sum())
        else:
            count, labels = connected_components(self.laplacian, directed=False)
        labels.setflags(write=False)
        return int(count), labels

    @property
    def num_components(self) -> int:
        return self.components[0]

    @cached_property
    def weight_class(self) -> np.ndarray:
        """Weight class of each link (0, 1, ... in increasing weight), read-only: see
        :func:`weight_classes_of`. With tolerance 0 a class is one exact weight."""
        wclass = weight_classes_of(self.weights, self.weight_tolerance)
        wclass.setflags(write=False)
        return wclass

    @property
    def num_weight_classes(self) -> int:
        return int(self.weight_class.max()) + 1 if self.weight_class.size else 0

    def snapped(self) -> "Network":
        """The network with every weight replaced by the smallest weight of its class: what the symmetry
        search and the admissibility checks compare. ``self`` when every class is one exact weight."""
        wclass = self.weight_class
        if self.weight_tolerance == 0 or np.unique(self.weights).size == self.num_weight_classes:
            return self
        smallest = np.full(self.num_weight_classes, np.inf)
        np.minimum.at(smallest, wclass, self.weights)
        return _build(self.num_nodes, self.sources, self.targets, smallest[wclass], self.field, False, 0.0,
                      presorted=True)


def with_labels(network: Network, labels, field: str = "network.labels") -> Network:
    """``network`` with node labels (one string per node, shown beside ids in outputs; no computation reads
    them); ``InvalidInput`` naming ``field`` when their number is not the number of nodes."""
    if labels is None:
        return network
    labels = tuple(labels)
    if len(labels) != network.num_nodes:
        raise InvalidInput(field, f"has {len(labels)} labels for {network.num_nodes} nodes: give one per node")
    bad = next((k for k, v in enumerate(labels) if not isinstance(v, str)), None)
    if bad is not None:
        raise InvalidInput(f"{field}[{bad}]", f"must be a string, got {labels[bad]!r}")
    return replace(network, labels=labels)


def _min_labels(n: int, src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """Smallest node of each node's component: hook each link's larger label onto the smaller, then jump
    pointers, until every link joins equal labels (vectorised; a few rounds on small networks)."""
    labels = np.arange(n)
    while True:
        ls, ld = labels[src], labels[dst]
        low = np.minimum(ls, ld)
        new = labels.copy()
        np.minimum.at(new, ls, low)
        np.minimum.at(new, ld, low)
        new = new[new[new]]
        if np.array_equal(new, labels):
            return labels
        labels = new


def weight_classes_of(weights: np.ndarray, tolerance: float = 0.0) -> np.ndarray:
    """Class of each weight (0, 1, ... in increasing weight) under a relative tolerance.

    The distinct weights are sorted and split wherever the relative gap between neighbours exceeds the
    tolerance: ``u[k+1] - u[k] > tolerance * u[k+1]``. Classes are therefore the connected runs of the
    relation "within the tolerance", and chains are joined: 1, 1 + 0.6 t and 1 + 1.2 t form one class
    although the ends differ by 1.2 t. With ``tolerance = 0`` every distinct weight is its own class.
    """
    w = np.asarray(weights, dtype=np.float64)
    if not w.size or w.min() == w.max():
        return np.zeros(w.size, dtype=np.int64)
    uniq = np.unique(w)
    exact = np.searchsorted(uniq, w)  # np.unique's own return_inverse is 4x slower on small input
    if tolerance == 0:
        return exact
    split = np.diff(uniq) > tolerance * uniq[1:]
    return np.concatenate([[0], np.cumsum(split)])[exact]


def _build(num_nodes: int, sources: np.ndarray, targets: np.ndarray, weights: np.ndarray,
           field: str, require_connected: bool, weight_tolerance: float, *, presorted: bool = False) -> Network:
    """``field`` is the input's path (``network.edges`` / ``network.adjacency``)."""
    if not presorted:
        order = np.lexsort((targets, sources))
        sources, targets, weights = sources[order], targets[order], weights[order]
    rows = np.concatenate([sources, targets])
    cols = np.concatenate([targets, sources])
    vals = np.concatenate([weights, weights])
    adjacency = sp.csr_matrix((vals, (rows, cols)), shape=(num_nodes, num_nodes))
    with np.errstate(over="ignore"):
        degree = np.asarray(adjacency.sum(axis=1)).ravel()
    top = WEIGHT_RANGE[1]
    if not np.all(degree <= top):  # also catches a sum that overflowed to inf
        v = int(np.flatnonzero(~(degree <= top))[0])
        raise InvalidInput(field, f"the weighted degree of node {v} (the sum of its link weights, "
                                  f"{float(degree[v]):.3g}) exceeds {top:g}: the eigen-solvers square such "
                                  "numbers and would overflow; divide every weight by a common factor "
                                  "(eigenvalues scale with it)")
    laplacian = (adjacency - sp.diags(degree, format="csr")).tocsr()
    laplacian.sort_indices()
    for a in (sources, targets, weights):
        a.setflags(write=False)
    network = Network(num_nodes, sources, targets, weights, laplacian, float(weight_tolerance), field)
    if require_connected and network.num_components > 1:
        _refuse_disconnected(network, field)
    return network


def _refuse_disconnected(network: Network, field: str) -> None:
    count, labels = network.components
    sizes = np.bincount(labels)
    parts = []
    for c in np.argsort(-sizes, kind="stable")[:5]:
        members = np.flatnonzero(labels == c)
        shown = ", ".join(str(v) for v in members[:5]) + (", ..." if members.size > 5 else "")
        parts.append(f"{{{shown}}} ({members.size} nodes)")
    more = f" and {count - 5} more" if count > 5 else ""
    raise InvalidInput(field, f"the network is disconnected: {count} components, "
                              f"{'; '.join(parts)}{more}; require_connected is true (set it to false "
                              "to analyse every component)")


def _check_options(field: str, parallel_edges: str, self_loops: str, weight_tolerance) -> float:
    if parallel_edges not in PARALLEL_EDGES:
        raise InvalidInput(f"{field}.parallel_edges", f"must be one of {', '.join(PARALLEL_EDGES)}, "
                                                      f"got {parallel_edges!r}")
    if self_loops not in SELF_LOOPS:
        raise InvalidInput(f"{field}.self_loops", f"must be one of {', '.join(SELF_LOOPS)}, got {self_loops!r}")
    return check.finite(f"{field}.weight_tolerance", weight_tolerance, lo=0.0, hi=1.0, hi_open=True,
                        subject="a relative tolerance")


def _check_weight_range(weights: np.ndarray, field_of) -> None:
    lo, hi = WEIGHT_RANGE
    bad = ~((weights >= lo) & (weights <= hi))
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise InvalidInput(field_of(k), f"weight {float(weights[k]):.3g} is outside the supported range "
                                        f"[{lo:g}, {hi:g}]: the eigen-solvers square the weights, which "
                                        "overflows or underflows double precision; rescale every weight by "
                                        "a common factor (eigenvalues scale with it)")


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
                       require_connected: bool = False, parallel_edges: str = "refuse",
                       self_loops: str = "refuse", weight_tolerance: float = 0.0) -> Network:
    """Build a network from an edge list.

    Parameters
    ----------
    num_nodes : int
        Number of nodes; ids are ``0 .. num_nodes - 1``.
    edges : sequence of ``(i, j)`` or ``(i, j, w)``, or an array of shape (E, 2) or (E, 3)
        A missing weight means 1.
    field : str
        Prefix of the field path used in errors.
    require_connected : bool
        Refuse disconnected networks, naming their components (default: accept them).
    parallel_edges : ``"refuse"`` (default), ``"sum"`` or ``"max"``
        What to do with several rows for one pair: refuse naming both, add their weights (parallel
        lines), or keep the largest.
    self_loops : ``"refuse"`` (default) or ``"drop"``
        A self-loop has no effect on a Laplacian; ``"drop"`` leaves it out.
    weight_tolerance : float
        Relative tolerance of weight classes (:func:`weight_classes_of`); 0 compares weights exactly.

    Raises
    ------
    InvalidInput
        Out-of-range ids, self-loops, parallel edges, non-finite or non-positive weights, weights or
        weighted degrees outside ``WEIGHT_RANGE``, no edges, or (with ``require_connected``) a
        disconnected network.
    """
    num_nodes = check.integer(f"{field}.num_nodes", num_nodes)
    if num_nodes < 2:
        raise InvalidInput(f"{field}.num_nodes", f"a network needs at least 2 nodes, got {num_nodes}")
    weight_tolerance = _check_options(field, parallel_edges, self_loops, weight_tolerance)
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
    weights = arr[:, 2].copy() if arr.shape[1] == 3 else np.ones(len(arr))
    badw = ~np.isfinite(weights) | (weights <= 0)
    if badw.any():
        k = int(np.flatnonzero(badw)[0])
        raise InvalidInput(f"{field}.edges[{k}]", f"weight must be finite and > 0, got {weights[k]!r}")
    row = np.arange(len(arr))  # the caller's row numbers, for errors after rows are dropped or merged
    loops = i == j
    if loops.any():
        if self_loops == "refuse":
            k = int(np.flatnonzero(loops)[0])
            raise InvalidInput(f"{field}.edges[{k}]", f"self-loop at node {i[k]} (w_ii is fixed by the Laplacian); "
                                                      f"set {field}.self_loops to \"drop\" to leave self-loops out")
        keep = ~loops
        i, j, weights, row = i[keep], j[keep], weights[keep], row[keep]
        if not i.size:
            raise InvalidInput(f"{field}.edges", "the network has no edges once self-loops are dropped")
    _check_weight_range(weights, lambda k: f"{field}.edges[{int(row[k])}]")
    lo, hi = np.minimum(i, j), np.maximum(i, j)
    key = lo * num_nodes + hi
    order = np.argsort(key, kind="stable")
    dup = np.flatnonzero(key[order][1:] == key[order][:-1])
    if dup.size:
        if parallel_edges == "refuse":
            first, second = sorted((int(order[dup[0]]), int(order[dup[0] + 1])))
            raise InvalidInput(f"{field}.edges[{int(row[second])}]",
                               f"parallel to edges[{int(row[first])}]: both join ({lo[second]}, {hi[second]}); "
                               f"set {field}.parallel_edges to \"sum\" (parallel lines: the weights add) or "
                               "\"max\", or list each pair once")
        key, lo, hi, weights, row = key[order], lo[order], hi[order], weights[order], row[order]
        start = np.flatnonzero(np.concatenate([[True], key[1:] != key[:-1]]))
        with np.errstate(over="ignore"):
            merged = (np.add if parallel_edges == "sum" else np.maximum).reduceat(weights, start)
        lo, hi, row = lo[start], hi[start], row[start]
        _check_weight_range(merged, lambda k: f"{field}.edges[{int(row[k])}]")
        return _build(num_nodes, lo, hi, merged, f"{field}.edges", require_connected, weight_tolerance,
                      presorted=True)
    return _build(num_nodes, lo, hi, weights, f"{field}.edges", require_connected, weight_tolerance)


def network_from_adjacency(adjacency: Any, *, field: str = "network", require_connected: bool = False,
                           self_loops: str = "refuse", weight_tolerance: float = 0.0) -> Network:
    """Build a network from a symmetric adjacency matrix (dense array-like or scipy sparse).

    The diagonal must be zero (no self-loops) unless ``self_loops="drop"``, entries finite and
    non-negative, the matrix symmetric (exactly: ``weight_tolerance`` applies to the symmetry search, not
    to the matrix). Other options as in :func:`network_from_edges`.
    """
    f = f"{field}.adjacency"
    weight_tolerance = _check_options(field, "refuse", self_loops, weight_tolerance)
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
        if self_loops == "refuse":
            k = int(np.flatnonzero(diag)[0])
            raise InvalidInput(f"{f}[{rows[k]}][{cols[k]}]",
                               "the diagonal must be zero (self-loops are not allowed; w_ii comes from the "
                               f"Laplacian); set {field}.self_loops to \"drop\" to ignore the diagonal")
        rows, cols, vals = rows[~diag], cols[~diag], vals[~diag]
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
    _check_weight_range(uval, lambda k: f"{f}[{int(src[k])}][{int(dst[k])}]")
    return _build(n, src.astype(np.int64), dst.astype(np.int64), uval.astype(np.float64), f,
                  require_connected, weight_tolerance)


def read_edge_list(path: str | Path, *, require_connected: bool = False) -> Network:
    """Read a plain edge-list file: ``i j`` or ``i j w`` per line, ``#`` comments, 0-based ids.

    A header comment ``# ... n=<num_nodes> ...`` (as in ``examples/*.edges``) fixes the node count, so that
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
