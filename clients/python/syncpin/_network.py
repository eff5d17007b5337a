"""Conversion of the networks researchers have at hand into the wire network (:class:`syncpin.wire.Network`).

Accepted: a wire dict (``{"num_nodes", "edges"}`` or ``{"adjacency"}``), a pydantic wire model, a
networkx graph or multigraph, a numpy array (square: adjacency; ``(E, 2)``/``(E, 3)``: edge list), a scipy
sparse matrix, a pandapower net, or a Python edge list ``[(i, j), (i, j, w), ...]``. numpy, scipy,
networkx and pandapower are never imported at module level: objects are recognised by their module name
and duck-typed, so the SDK runs without them; the file readers import what a format needs when it is read.

Files (:func:`read_network`, by extension): edge lists (``i j [w]``), JSON (a wire network, a request
holding one, or a pandapower net saved by ``pandapower.to_json``), Matrix Market ``.mtx`` (scipy),
GraphML ``.graphml`` and GML ``.gml`` (networkx).

Parallel edges and self-loops: ``parallel_edges="refuse"`` / ``self_loops="refuse"`` (the defaults) are
checked here, before anything is sent; any other choice is passed on as the wire network's option, and the
service applies it (one implementation of "sum", "max" and "drop": the engine's).

Node ids on the wire are 0-based integers. The paper numbers nodes from 1; :func:`from_edges` takes
``one_based=True`` for edges copied from the paper.
"""

from __future__ import annotations

import json
import math
import os
from typing import Any, Iterable, NamedTuple, Sequence

from .errors import InvalidInput

__all__ = ["to_wire_network", "from_edges", "from_adjacency", "from_networkx", "from_pandapower", "GridNetwork",
           "read_network", "parse_edge_list", "READERS"]

PARALLEL_EDGES = ("refuse", "sum", "max")
SELF_LOOPS = ("refuse", "drop")


def _module_of(obj: Any) -> str:
    return type(obj).__module__ or ""


def _is_numpy_array(obj: Any) -> bool:
    return _module_of(obj).startswith("numpy") and hasattr(obj, "shape") and hasattr(obj, "tolist")


def _is_scipy_sparse(obj: Any) -> bool:
    return _module_of(obj).startswith("scipy.sparse") and hasattr(obj, "tocoo")


def _is_networkx_graph(obj: Any) -> bool:
    return _module_of(obj).startswith("networkx") and hasattr(obj, "nodes") and hasattr(obj, "edges")


def _is_pandapower_net(obj: Any) -> bool:
    return _module_of(obj).startswith("pandapower") and hasattr(obj, "bus") and hasattr(obj, "line")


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


def _check_choice(name: str, value: str, allowed: tuple) -> None:
    if value not in allowed:
        raise InvalidInput(f"network.{name}", f"must be one of {', '.join(allowed)}, got {value!r}")


def from_edges(
    edges: Iterable[Sequence[Any]], num_nodes: int | None = None, *, one_based: bool = False,
    parallel_edges: str = "refuse", self_loops: str = "refuse",
) -> dict[str, Any]:
    """Wire network ``{"num_nodes", "edges"}`` from ``(i, j)`` or ``(i, j, w)`` tuples (w defaults to 1).

    ``num_nodes`` defaults to the largest id + 1 (isolated nodes need it given). With ``one_based=True``
    ids are shifted down by one (the paper's numbering). A pair listed twice is refused unless
    ``parallel_edges`` is ``"sum"`` or ``"max"``, a self-loop unless ``self_loops="drop"``; those choices
    are sent as the network's options (the service merges or drops).
    """
    _check_choice("parallel_edges", parallel_edges, PARALLEL_EDGES)
    _check_choice("self_loops", self_loops, SELF_LOOPS)
    out: list[list[float | int]] = []
    seen: dict[tuple[int, int], int] = {}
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
        if i == j and self_loops == "refuse":
            raise InvalidInput(field, f"self-loop on node {i} (W's diagonal is the Laplacian's, not a link); "
                                      "self_loops='drop' leaves self-loops out")
        key = (min(i, j), max(i, j))
        if key in seen and parallel_edges == "refuse":
            raise InvalidInput(field, f"duplicate edge {key[0]}-{key[1]}, parallel to edge {seen[key]}; "
                                      "parallel_edges='sum' (parallel lines) or 'max' merges them")
        seen.setdefault(key, k)
        largest = max(largest, i, j)
        out.append([i, j, w])
    n = largest + 1 if num_nodes is None else int(num_nodes)
    if n <= 0:
        raise InvalidInput("network.num_nodes", "a network needs at least one node")
    if largest >= n:
        raise InvalidInput("network.num_nodes", f"edge endpoint {largest} is out of range for {n} nodes")
    net: dict[str, Any] = {"num_nodes": n, "edges": out}
    if parallel_edges != "refuse":
        net["parallel_edges"] = parallel_edges
    if self_loops != "refuse":
        net["self_loops"] = self_loops
    return net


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


def from_networkx(graph: Any, weight: str = "weight", *, parallel_edges: str = "refuse",
                  self_loops: str = "refuse") -> tuple[dict[str, Any], list[Any]]:
    """Wire network and node labels from a networkx graph or multigraph (undirected).

    Node ``k`` on the wire is ``labels[k]``, the graph's k-th node in iteration order; when the nodes are
    exactly ``0..N-1`` the labels are the identity. Otherwise (GraphML ids such as ``"n17"``, names) the wire
    network carries them as ``labels`` (strings), which outputs print beside the ids. Missing weights
    default to 1. A MultiGraph's parallel
    edges are refused unless ``parallel_edges`` is ``"sum"`` (parallel lines) or ``"max"``; self-loops
    unless ``self_loops="drop"``.
    """
    if graph.is_directed():
        raise InvalidInput("network", "directed graphs are not supported (W is symmetric, paper Sec. II)")
    labels = list(graph.nodes())
    if set(labels) == set(range(len(labels))):
        labels = list(range(len(labels)))
    index = {label: k for k, label in enumerate(labels)}
    edges = []
    for u, v, data in graph.edges(data=True):
        edges.append((index[u], index[v], data.get(weight, 1.0)))
    try:
        net = from_edges(edges, num_nodes=len(labels), parallel_edges=parallel_edges, self_loops=self_loops)
        names = [_label(v) for v in labels]
        if names != [str(k) for k in range(len(names))]:  # ids "0".."N-1" in order add nothing to the ids
            net["labels"] = names
        return net, labels
    except InvalidInput as exc:
        if "duplicate" in exc.reason or "self-loop" in exc.reason:  # name the graph's nodes, not wire ids
            k = int(exc.field.rsplit(".", 1)[1])
            u, v = labels[edges[k][0]], labels[edges[k][1]]
            raise InvalidInput(exc.field, f"edge {u!r}-{v!r}: {exc.reason}") from None
        raise


#: Longest node label on the wire (syncpin.wire.MAX_LABEL): longer names are cut, with an ellipsis.
MAX_LABEL = 200


def _label(value: Any) -> str:
    """A node's label as the wire takes it: its text, at most MAX_LABEL characters."""
    text = str(value)
    return text if len(text) <= MAX_LABEL else text[:MAX_LABEL - 1] + "…"


def _bus_label(index: Any, name: Any) -> str:
    """A pandapower bus's label: its name, or its index when it has none (NaN, None, empty)."""
    if name is None or (isinstance(name, float) and math.isnan(name)) or str(name).strip() == "":
        return _label(index)
    return _label(name)


def _from_numpy(array: Any) -> dict[str, Any]:
    shape = tuple(array.shape)
    if len(shape) == 2 and shape[0] == shape[1]:
        return from_adjacency(array)
    if len(shape) == 2 and shape[1] in (2, 3):
        return from_edges(array.tolist())
    raise InvalidInput("network", f"a numpy network is a square adjacency matrix or an (E, 2|3) edge array, got shape {shape}")


def _from_sparse(matrix: Any, *, self_loops: str = "refuse") -> dict[str, Any]:
    coo = matrix.tocoo()
    n, m = coo.shape
    if n != m:
        raise InvalidInput("network", f"the sparse adjacency matrix must be square, got {n}x{m}")
    entries: dict[tuple[int, int], float] = {}
    for i, j, w in zip(coo.row.tolist(), coo.col.tolist(), coo.data.tolist()):
        if w == 0:
            continue
        if i == j and self_loops == "refuse":
            raise InvalidInput(f"network.adjacency.{i}.{j}", "the diagonal must be zero (self_loops='drop' "
                                                             "ignores it)")
        key = (min(i, j), max(i, j))
        if key in entries and entries[key] != w:
            raise InvalidInput(f"network.adjacency.{i}.{j}", "the matrix is not symmetric")
        entries[key] = w
    return from_edges([(i, j, w) for (i, j), w in sorted(entries.items())], num_nodes=n, self_loops=self_loops)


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
    if _is_pandapower_net(network):
        return from_pandapower(network).network
    if isinstance(network, (str, os.PathLike)):
        return read_network(network)
    if isinstance(network, (list, tuple)):
        # A Python list is read as an edge list: a 3x3 list of lists is ambiguous (3 weighted edges or a
        # matrix), so matrices go through from_adjacency() / {"adjacency": ...} explicitly.
        return from_edges(network)
    raise InvalidInput("network", f"cannot build a network from {type(network).__name__}")


def parse_edge_list(text: str, source: str = "<edges>", **options: str) -> dict[str, Any]:
    """Wire network from edge-list text: ``i j [w]`` per line, ``#`` comments, 0-based ids.

    A header comment with ``n=<count>`` (as in the shared network files) fixes num_nodes, so isolated
    nodes are kept. ``options``: ``parallel_edges`` and ``self_loops``, as in :func:`from_edges`.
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
        return from_edges(edges, num_nodes=num_nodes, **options)
    except InvalidInput as exc:
        # Point at the line: network.edges.k is the k-th edge line, not the k-th text line.
        raise InvalidInput(exc.field, f"{source}: {exc.reason}") from None


def _optional(module: str, purpose: str):
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise InvalidInput("network", f"{purpose} needs the optional package {module.split('.')[0]!r} "
                                      f"(pip install {module.split('.')[0]})") from None


def _read_text(path: str) -> str:
    try:
        with open(path, encoding="utf-8") as fh:
            return fh.read()
    except OSError as exc:
        raise InvalidInput("network", f"cannot read {path}: {exc.strerror or exc}") from None


def _read_json(path: str, grid_weight: str = "unit") -> dict[str, Any]:
    text = _read_text(path)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InvalidInput("network", f"{path}: invalid JSON: {exc}") from None
    if isinstance(data, dict) and str(data.get("_module", "")).startswith("pandapower"):
        pp = _optional("pandapower", "a pandapower net")
        return from_pandapower(pp.from_json(path), weight=grid_weight).network
    if isinstance(data, dict) and "network" in data:
        data = data["network"]
    return to_wire_network(data)


def _read_mtx(path: str, self_loops: str) -> dict[str, Any]:
    sio = _optional("scipy.io", "a Matrix Market file")
    try:
        matrix = sio.mmread(path)
    except (OSError, ValueError) as exc:
        raise InvalidInput("network", f"{path}: not a readable Matrix Market file: {exc}") from None
    if not hasattr(matrix, "tocoo"):  # an array-format file: dense
        matrix = _optional("scipy.sparse", "a Matrix Market file").coo_matrix(matrix)
    return _from_sparse(matrix, self_loops=self_loops)


def _read_graph(path: str, reader: str, weight: str, **options: str) -> dict[str, Any]:
    nx = _optional("networkx", f"a {reader} file")
    try:
        graph = getattr(nx, f"read_{reader.lower()}")(path)
    except (OSError, ValueError, KeyError, nx.NetworkXError) as exc:
        raise InvalidInput("network", f"{path}: not a readable {reader} file: {exc}") from None
    if graph.is_directed():  # GraphML/GML graphs are directed when the file says so; W is symmetric
        raise InvalidInput("network", f"{path}: the graph is directed; W is symmetric (paper Sec. II)")
    return from_networkx(graph, weight=weight, **options)[0]


#: Readers by file extension (lower case); any other file is an edge list, or JSON when it starts like JSON.
READERS = {".json": "JSON (wire network, request, or pandapower net)", ".mtx": "Matrix Market (scipy)",
           ".graphml": "GraphML (networkx)", ".gml": "GML (networkx)"}


def read_network(path: str | os.PathLike[str], *, parallel_edges: str = "refuse", self_loops: str = "refuse",
                 weight: str = "weight", grid_weight: str = "unit") -> dict[str, Any]:
    """Wire network from a file, the reader picked by its extension (:data:`READERS`).

    - edge list (any other extension): ``i j [w]`` per line, ``#`` comments, 0-based ids;
    - ``.json``: a wire network, a request body holding one under ``"network"``, or a pandapower net
      written by ``pandapower.to_json`` (read by :func:`from_pandapower` with ``grid_weight``);
    - ``.mtx``: Matrix Market (symmetric, or general and symmetric), through scipy;
    - ``.graphml``, ``.gml``: through networkx; ``weight`` names the edge attribute.

    ``parallel_edges`` and ``self_loops`` as in :func:`from_edges` (a JSON network carries its own
    options; a symmetric matrix has no parallel edges).
    """
    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower()
    if ext == ".json":
        return _read_json(path, grid_weight)
    if ext == ".mtx":
        return _read_mtx(path, self_loops)
    if ext in (".graphml", ".gml"):
        return _read_graph(path, "GraphML" if ext == ".graphml" else "GML", weight,
                           parallel_edges=parallel_edges, self_loops=self_loops)
    text = _read_text(path)
    if text.lstrip()[:1] in ("{", "["):
        return _read_json(path, grid_weight)
    return parse_edge_list(text, source=path, parallel_edges=parallel_edges, self_loops=self_loops)


# ------------------------------------------------------------------------------------------- power grids

class GridNetwork(NamedTuple):
    """A power grid as a network: ``network`` (the wire dict; its ``labels`` are the buses' names, or their
    indices where a bus has no name), ``labels`` (``labels[k]`` is the pandapower bus index of wire node k), ``isolated`` (bus indices left without any in-service branch: they are
    isolated nodes of the network), ``notes`` (what was left out, in words)."""

    network: dict[str, Any]
    labels: list[Any]
    isolated: list[Any]
    notes: list[str]


def _records(table: Any, columns: Sequence[str]) -> list[tuple]:
    """Rows of a pandas DataFrame as (index, col1, col2, ...) tuples, without importing pandas."""
    if table is None or len(table) == 0:
        return []
    missing = [c for c in columns if c not in table.columns]
    if missing:
        raise InvalidInput("network", f"the pandapower table lacks the columns {missing}")
    return list(zip(table.index.tolist(), *(table[c].tolist() for c in columns)))


def from_pandapower(net: Any, weight: str = "unit") -> GridNetwork:
    """The network of a pandapower grid: buses are nodes, lines and transformers are links.

    Parameters
    ----------
    net : pandapowerNet
    weight : ``"unit"`` or ``"susceptance"``
        ``"unit"``: every branch weighs 1 (a line with ``parallel = k`` counts as k branches).
        ``"susceptance"``: the branch's series susceptance ``1/x`` in per unit on ``net.sn_mva`` (the
        DC power-flow coupling): for a line ``x = x_ohm_per_km * length_km / parallel / Z_base`` with
        ``Z_base = vn_kv**2 / sn_mva`` at its from-bus; for a two-winding transformer
        ``x = sqrt(vk_percent**2 - vkr_percent**2) / 100 * sn_mva / trafo.sn_mva / parallel``, with the
        rated voltage referred to the high-voltage bus (tap positions ignored).

    Parallel branches (several between one pair of buses, or a line and a transformer) are summed, which
    is what Laplacian coupling means for parallel lines. Out-of-service branches, and branches at
    out-of-service buses, are dropped; buses left without a branch are kept as isolated nodes and listed
    in ``isolated``. Three-winding transformers become the triangle of their three buses (unit weight
    only); impedance elements, series capacitors (x <= 0) and switches are not links and are refused or
    noted.
    """
    if weight not in ("unit", "susceptance"):
        raise InvalidInput("weight", f"must be 'unit' or 'susceptance', got {weight!r}")
    buses = _records(net.bus, ["vn_kv", "in_service"])
    labels = [b[0] for b in buses]
    names = [_bus_label(i, n) for i, n in _records(net.bus, ["name"])] if "name" in net.bus.columns else \
        [_label(i) for i in labels]
    index = {b: k for k, b in enumerate(labels)}
    vn = {b[0]: float(b[1]) for b in buses}
    live = {b[0] for b in buses if bool(b[2])}
    sn_mva = float(getattr(net, "sn_mva", 1.0) or 1.0)
    edges: list[tuple[int, int, float]] = []
    notes: list[str] = []
    dropped = 0

    def add(kind: str, idx: Any, a: Any, b: Any, w: float) -> None:
        nonlocal dropped
        if a not in live or b not in live:
            dropped += 1
            return
        if a == b:
            notes.append(f"{kind} {idx} joins bus {a} to itself: left out")
            return
        edges.append((index[a], index[b], w))

    def line_x(a: Any, length: float, x_km: float) -> float:  # per unit on sn_mva, Z_base at the from-bus
        return float(x_km) * float(length) / (vn[a] ** 2 / sn_mva)

    def trafo_x(a: Any, sn: float, vk: float, vkr: float, vn_hv: float) -> float:
        x_own = math.sqrt(max(float(vk) ** 2 - float(vkr) ** 2, 0.0)) / 100.0
        return x_own * sn_mva / float(sn) * (float(vn_hv) / vn[a]) ** 2

    branches = (
        ("line", _records(net.line, ["from_bus", "to_bus", "parallel", "in_service", "length_km", "x_ohm_per_km"]),
         line_x),
        ("trafo", _records(net.trafo, ["hv_bus", "lv_bus", "parallel", "in_service", "sn_mva", "vk_percent",
                                       "vkr_percent", "vn_hv_kv"]), trafo_x),
    )
    for kind, rows, reactance in branches:
        for idx, a, b, parallel, on, *data in rows:
            if not bool(on):
                dropped += 1
                continue
            k = int(parallel or 1)
            if weight == "unit":
                add(kind, idx, a, b, float(k))
                continue
            x = reactance(a, *data)
            if not x > 0:
                raise InvalidInput(f"net.{kind}[{idx}]", f"series reactance {x:g} p.u. <= 0 (a series capacitor or "
                                                         "a zero-impedance branch): its susceptance is no coupling "
                                                         "weight > 0; take it out of service, or use weight='unit'")
            add(kind, idx, a, b, k / x)
    trafo3w = _records(getattr(net, "trafo3w", None), ["hv_bus", "mv_bus", "lv_bus", "in_service"])
    for idx, hv, mv, lv, on in trafo3w:
        if not bool(on):
            dropped += 1
            continue
        if weight == "susceptance":
            raise InvalidInput(f"net.trafo3w[{idx}]", "three-winding transformers have no single series "
                                                      "susceptance here: use weight='unit'")
        for a, b in ((hv, mv), (mv, lv), (hv, lv)):
            add("trafo3w", idx, a, b, 1.0)
    impedance = getattr(net, "impedance", None)
    if impedance is not None and len(impedance):
        notes.append(f"{len(impedance)} impedance element(s) left out")
    if dropped:
        notes.append(f"{dropped} out-of-service branch(es) dropped (or at out-of-service buses)")
    touched = {i for e in edges for i in e[:2]}
    isolated = [labels[k] for k in range(len(labels)) if k not in touched]
    if not edges:
        raise InvalidInput("network", "the grid has no in-service line or transformer")
    wire_net = from_edges(edges, num_nodes=len(labels), parallel_edges="sum")
    wire_net["labels"] = names  # shown beside the ids in every output
    return GridNetwork(wire_net, labels, isolated, notes)
