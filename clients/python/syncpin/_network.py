"""Conversion of the networks researchers have at hand into the wire network of DESIGN.md §2.

Accepted: a wire dict (``{"num_nodes", "edges"}`` or ``{"adjacency"}``), a pydantic wire model, a
networkx graph, a numpy array (square: adjacency; ``(E, 2)``/``(E, 3)``: edge list), a scipy sparse
matrix, or a Python edge list ``[(i, j), (i, j, w), ...]``. numpy, scipy and networkx are never imported
here: objects are recognised by their module name and duck-typed, so the SDK runs without them.

Node ids on the wire are 0-based integers. The paper numbers nodes from 1; :func:`from_edges` takes
``one_based=True`` for edges copied from the paper.
"""

from __future__ import annotations

import json
import math
import os
from typing import Any, Iterable, Sequence

from .errors import InvalidInput

__all__ = ["to_wire_network", "from_edges", "from_adjacency", "from_networkx", "read_network", "parse_edge_list"]


def _module_of(obj: Any) -> str:
    return type(obj).__module__ or ""


def _is_numpy_array(obj: Any) -> bool:
    return _module_of(obj).startswith("numpy") and hasattr(obj, "shape") and hasattr(obj, "tolist")


def _is_scipy_sparse(obj: Any) -> bool:
    return _module_of(obj).startswith("scipy.sparse") and hasattr(obj, "tocoo")


def _is_networkx_graph(obj: Any) -> bool:
    return _module_of(obj).startswith("networkx") and hasattr(obj, "nodes") and hasattr(obj, "edges")


def _weight(value: Any, field: str) -> float:
    try:
        w = float(value)
    except (TypeError, ValueError):
        raise InvalidInput(field, f"weight {value!r} is not a number") from None
    if not math.isfinite(w) or w <= 0:
        raise InvalidInput(field, f"weight must be finite and > 0, got {value!r}")
    return w


def _node(value: Any, field: str) -> int:
    if isinstance(value, bool):
        raise InvalidInput(field, f"node id {value!r} is not an integer")
    if isinstance(value, float) and value.is_integer():
        value = int(value)
    try:
        i = int(value)
    except (TypeError, ValueError):
        raise InvalidInput(field, f"node id {value!r} is not an integer") from None
    if i != value and str(i) != str(value).strip():
        raise InvalidInput(field, f"node id {value!r} is not an integer")
    return i


def from_edges(
    edges: Iterable[Sequence[Any]], num_nodes: int | None = None, *, one_based: bool = False
) -> dict[str, Any]:
    """Wire network ``{"num_nodes", "edges"}`` from ``(i, j)`` or ``(i, j, w)`` tuples (w defaults to 1).

    Each undirected pair must appear once; ``num_nodes`` defaults to the largest id + 1 (isolated nodes
    need it given). With ``one_based=True`` ids are shifted down by one (the paper's numbering).
    """
    out: list[list[float | int]] = []
    seen: set[tuple[int, int]] = set()
    shift = 1 if one_based else 0
    largest = -1
    for k, edge in enumerate(edges):
        field = f"network.edges.{k}"
        edge = list(edge.tolist() if hasattr(edge, "tolist") else edge)
        if len(edge) not in (2, 3):
            raise InvalidInput(field, f"an edge is [i, j] or [i, j, w], got {edge!r}")
        i, j = _node(edge[0], field) - shift, _node(edge[1], field) - shift
        w = _weight(edge[2], field) if len(edge) == 3 else 1.0
        if i < 0 or j < 0:
            raise InvalidInput(field, f"node ids must be >= {shift}, got {edge[0]!r}, {edge[1]!r}")
        if i == j:
            raise InvalidInput(field, f"self-loop on node {i} (W's diagonal is the Laplacian's, not a link)")
        key = (min(i, j), max(i, j))
        if key in seen:
            raise InvalidInput(field, f"duplicate edge {key[0]}-{key[1]} (each undirected pair once)")
        seen.add(key)
        largest = max(largest, i, j)
        out.append([i, j, w])
    n = largest + 1 if num_nodes is None else int(num_nodes)
    if n <= 0:
        raise InvalidInput("network.num_nodes", "a network needs at least one node")
    if largest >= n:
        raise InvalidInput("network.num_nodes", f"edge endpoint {largest} is out of range for {n} nodes")
    return {"num_nodes": n, "edges": out}


def from_adjacency(matrix: Any) -> dict[str, Any]:
    """Wire network ``{"adjacency": [[...]]}`` from a square matrix (nested lists or a numpy array).

    The service checks symmetry, the zero diagonal and non-negativity and names the offending entry.
    """
    rows = matrix.tolist() if hasattr(matrix, "tolist") else [list(r) for r in matrix]
    n = len(rows)
    for k, row in enumerate(rows):
        if len(row) != n:
            raise InvalidInput(f"network.adjacency.{k}", f"row has {len(row)} entries, the matrix is {n}x{n}")
    return {"adjacency": [[float(x) for x in row] for row in rows]}


def from_networkx(graph: Any, weight: str = "weight") -> tuple[dict[str, Any], list[Any]]:
    """Wire network and node labels from a networkx graph (undirected, no self-loops).

    Node ``k`` on the wire is ``labels[k]``, the graph's k-th node in iteration order; when the nodes are
    exactly ``0..N-1`` the labels are the identity. Missing weights default to 1.
    """
    if graph.is_directed():
        raise InvalidInput("network", "directed graphs are not supported (W is symmetric, paper Sec. II)")
    if graph.is_multigraph():
        raise InvalidInput("network", "multigraphs are not supported: merge parallel edges by summing weights")
    labels = list(graph.nodes())
    if set(labels) == set(range(len(labels))):
        labels = list(range(len(labels)))
    index = {label: k for k, label in enumerate(labels)}
    edges = []
    for u, v, data in graph.edges(data=True):
        edges.append((index[u], index[v], data.get(weight, 1.0)))
    return from_edges(edges, num_nodes=len(labels)), labels


def _from_numpy(array: Any) -> dict[str, Any]:
    shape = tuple(array.shape)
    if len(shape) == 2 and shape[0] == shape[1]:
        return from_adjacency(array)
    if len(shape) == 2 and shape[1] in (2, 3):
        return from_edges(array.tolist())
    raise InvalidInput("network", f"a numpy network is a square adjacency matrix or an (E, 2|3) edge array, got shape {shape}")


def _from_sparse(matrix: Any) -> dict[str, Any]:
    coo = matrix.tocoo()
    n, m = coo.shape
    if n != m:
        raise InvalidInput("network", f"the sparse adjacency matrix must be square, got {n}x{m}")
    entries: dict[tuple[int, int], float] = {}
    for i, j, w in zip(coo.row.tolist(), coo.col.tolist(), coo.data.tolist()):
        if w == 0:
            continue
        if i == j:
            raise InvalidInput(f"network.adjacency.{i}.{j}", "the diagonal must be zero")
        key = (min(i, j), max(i, j))
        if key in entries and entries[key] != w:
            raise InvalidInput(f"network.adjacency.{i}.{j}", "the matrix is not symmetric")
        entries[key] = w
    return from_edges([(i, j, w) for (i, j), w in sorted(entries.items())], num_nodes=n)


def to_wire_network(network: Any) -> dict[str, Any]:
    """The wire form (a JSON-ready dict) of any accepted network representation."""
    if network is None:
        raise InvalidInput("network", "a network is required")
    if hasattr(network, "model_dump"):
        return network.model_dump(mode="json", exclude_none=True)
    if isinstance(network, dict):
        if "edges" in network or "adjacency" in network:
            return network
        raise InvalidInput("network", 'a network dict has "num_nodes" and "edges", or "adjacency"')
    if _is_networkx_graph(network):
        return from_networkx(network)[0]
    if _is_numpy_array(network):
        return _from_numpy(network)
    if _is_scipy_sparse(network):
        return _from_sparse(network)
    if isinstance(network, (str, os.PathLike)):
        return read_network(network)
    if isinstance(network, (list, tuple)):
        # A Python list is read as an edge list: a 3x3 list of lists is ambiguous (3 weighted edges or a
        # matrix), so matrices go through from_adjacency() / {"adjacency": ...} explicitly.
        return from_edges(network)
    raise InvalidInput("network", f"cannot build a network from {type(network).__name__}")


def parse_edge_list(text: str, source: str = "<edges>") -> dict[str, Any]:
    """Wire network from edge-list text: ``i j [w]`` per line, ``#`` comments, 0-based ids.

    A header comment with ``n=<count>`` (as in the shared network files) fixes num_nodes, so isolated
    nodes are kept.
    """
    num_nodes = None
    edges = []
    for lineno, raw in enumerate(text.splitlines(), 1):
        line, _, comment = raw.partition("#")
        if comment and num_nodes is None:
            for token in comment.split():
                if token.startswith("n="):
                    try:
                        num_nodes = int(token[2:])
                    except ValueError:
                        pass
        parts = line.replace(",", " ").split()
        if not parts:
            continue
        if len(parts) not in (2, 3):
            raise InvalidInput("network", f"{source}:{lineno}: expected 'i j [w]', got {raw.strip()!r}")
        edges.append(parts)
    try:
        return from_edges(edges, num_nodes=num_nodes)
    except InvalidInput as exc:
        # Point at the line: network.edges.k is the k-th edge line, not the k-th text line.
        raise InvalidInput(exc.field, f"{source}: {exc.reason}") from None


def read_network(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Wire network from a file: an edge list (``i j [w]``, ``#`` comments) or JSON.

    JSON may be a wire network, or a request body holding one under ``"network"``.
    """
    path = os.fspath(path)
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except OSError as exc:
        raise InvalidInput("network", f"cannot read {path}: {exc.strerror or exc}") from None
    stripped = text.lstrip()
    if stripped.startswith("{") or stripped.startswith("["):
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InvalidInput("network", f"{path}: invalid JSON: {exc}") from None
        if isinstance(data, dict) and "network" in data:
            data = data["network"]
        return to_wire_network(data)
    return parse_edge_list(text, source=path)
