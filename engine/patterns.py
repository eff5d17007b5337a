"""Synchronization patterns: partitions of the nodes into clusters (paper Sec. II).

A pattern is *admissible* when the cluster-synchronous state is a solution of eq. (1): every node of
cluster ``l`` receives the same total weight from each other cluster ``m`` (an external equitable
partition; links inside a cluster cancel in the Laplacian coupling). Orbits of any group of automorphisms
are admissible; so is every equitable partition, and ``given_pattern`` accepts any admissible one.

What ``equitable_pattern`` computes, precisely: the coarsest *equitable* partition, in which every node of
cluster ``l`` also receives the same weight from ``l`` itself (links inside clusters are balanced too). It
is found by colour refinement and can be strictly coarser than the orbits (the Frucht graph: trivial
automorphism group, 3-regular, one colour). It is *not* the coarsest admissible partition for Laplacian
coupling: that one is always the trivial partition (one cluster, global synchronization), since a single
cluster has no external input to balance. Between the two lie the external equitable partitions that are
not equitable, for which no canonical coarsest choice exists (Schaub et al., Chaos 26, 094821 (2016)); they
can only be given explicitly, as ``given_pattern`` clusters (``engine.examples.SCHAUB_CLUSTERS`` is one
that no symmetry produces either).
"""
from __future__ import annotations

import functools
import inspect
import itertools
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import scipy.sparse as sp

from engine import _validate as check
from engine.errors import InvalidInput
from engine.network import Network
from engine.symmetry import Symmetry, _groups, automorphisms, union_labels

__all__ = ["Pattern", "orbit_pattern", "subgroup_pattern", "given_pattern", "equitable_pattern",
           "factors_pattern", "check_admissible", "PATTERN_BUILDERS", "build_pattern"]


@dataclass(frozen=True, eq=False)
class Pattern:
    """A partition of the nodes into clusters ``V_1 .. V_M``.

    Attributes
    ----------
    clusters : tuple of int64 arrays
        Sorted node ids of each cluster; clusters are ordered by their smallest node id.
    membership : int64[N]
        ``membership[i] = l`` for ``i`` in ``V_l``.
    kind : str
        How the pattern was obtained: the key of its function in :data:`PATTERN_BUILDERS` (``"orbits"``,
        ``"subgroup"``, ``"clusters"``, ``"equitable"``, ``"factors"``), which is the ``kind`` of the request
        pattern it was built from.
    """

    clusters: tuple
    membership: np.ndarray
    kind: str

    @property
    def num_clusters(self) -> int:
        return len(self.clusters)

    @cached_property
    def sizes(self) -> np.ndarray:
        """``n_l``, the number of nodes of each cluster (read-only)."""
        sizes = np.fromiter((c.size for c in self.clusters), dtype=np.int64, count=len(self.clusters))
        sizes.setflags(write=False)
        return sizes

    @property
    def nontrivial(self) -> np.ndarray:
        """Indices of the clusters with more than one node."""
        return np.flatnonzero(self.sizes > 1)

    def as_lists(self) -> list[list[int]]:
        return [c.tolist() for c in self.clusters]

    def cluster_indicator(self, *, dense: bool = False):
        """The N x M 0/1 matrix ``U`` with ``u_il = 1`` iff node ``i`` is in cluster ``l`` (eq. 11): CSR, or a
        dense array with ``dense=True`` (small networks, see ``engine.network.DENSE_NETWORK_LIMIT``)."""
        n = self.membership.size
        if dense:
            u = np.zeros((n, self.num_clusters))
            u[np.arange(n), self.membership] = 1.0
            return u
        return sp.csr_matrix((np.ones(n), (np.arange(n), self.membership)), shape=(n, self.num_clusters))


def _pattern(groups: Sequence[Sequence[int]], num_nodes: int, kind: str) -> Pattern:
    """Pattern of a partition given as groups of node ids (any order): clusters sorted, ordered by their
    smallest node; one vectorised pass (real patterns have tens of thousands of clusters)."""
    sizes = np.fromiter(map(len, groups), dtype=np.int64, count=len(groups))
    flat = np.fromiter(itertools.chain.from_iterable(groups), dtype=np.int64, count=int(sizes.sum()))
    group = np.repeat(np.arange(sizes.size), sizes)
    inside = np.lexsort((flat, group))  # sorted within each group
    flat, group = flat[inside], group[inside]
    starts = np.cumsum(sizes) - sizes
    rank = np.empty(sizes.size, dtype=np.int64)
    rank[np.argsort(flat[starts], kind="stable")] = np.arange(sizes.size)  # groups by smallest member
    by_rank = np.lexsort((flat, rank[group]))
    flat = flat[by_rank]
    flat.setflags(write=False)  # the clusters below are views of it: read-only too
    membership = np.empty(num_nodes, dtype=np.int64)
    membership[flat] = rank[group[by_rank]]
    membership.setflags(write=False)
    ends = np.cumsum(sizes[np.argsort(rank)]).tolist()
    # slices rather than np.split, whose per-piece overhead cost ~1 s for the 883 054 clusters at 10^6 nodes
    clusters = tuple(flat[a:b] for a, b in zip([0] + ends[:-1], ends)) if ends else (flat,)
    return Pattern(clusters, membership, kind)


def _from_labels(labels: np.ndarray, kind: str) -> Pattern:
    return _pattern(_groups(labels), labels.size, kind)


def orbit_pattern(network: Network, symmetry: Symmetry | None = None) -> Pattern:
    """Clusters = orbits of the full automorphism group of the weighted network (Sec. II)."""
    symmetry = symmetry or automorphisms(network)
    return _pattern(symmetry.orbits, network.num_nodes, "orbits")


def _edge_keys(network: Network) -> np.ndarray:
    return network.sources * network.num_nodes + network.targets


def _image_list(gen: list, n: int, f: str) -> tuple[np.ndarray, np.ndarray]:
    """``(moved, images)`` of a generator given as an image list (``gen[i]`` = image of node i)."""
    try:
        p = np.asarray(gen, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInput(f, "must be a list of node ids (the image of each node) or a list of cycles")
    if p.ndim != 1 or p.size != n:
        raise InvalidInput(f, f"an image list gives the image of each of the {n} nodes, got {p.size} entries "
                              "(or give cycles: [[a, b, ...], ...])")
    if not np.all(np.isfinite(p)) or np.any(p != np.round(p)):
        raise InvalidInput(f, "images must be integer node ids")
    p = p.astype(np.int64)
    if p.min() < 0 or p.max() >= n or np.unique(p).size != n:
        raise InvalidInput(f, f"is not a permutation of 0..{n - 1} (every node must appear once)")
    moved = np.flatnonzero(p != np.arange(n))
    return moved, p[moved]


def _cycle_lists(cycles: list, where: list, n: int, field: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(generator, moved, images)`` of many generators given as cycles, all at once (real networks have
    thousands of generators of a few moved points each: per-generator numpy calls would dominate).
    ``where[c] = (k, j)``: cycle c is cycle j of generator k."""
    lengths = np.fromiter(map(len, cycles), dtype=np.int64, count=len(cycles))
    try:
        flat = np.asarray(list(itertools.chain.from_iterable(cycles)), dtype=np.float64)
    except (TypeError, ValueError):
        flat = None
    owner = np.repeat(np.arange(len(cycles)), lengths)
    if flat is None or flat.ndim != 1:
        for c, cyc in enumerate(cycles):  # name the first cycle that is not a list of numbers
            try:
                if np.asarray(cyc, dtype=np.float64).ndim != 1:
                    raise ValueError
            except (TypeError, ValueError):
                k, j = where[c]
                raise InvalidInput(f"{field}[{k}][{j}]", "a cycle is a list of node ids") from None
    bad = ~np.isfinite(flat) | (flat != np.round(flat)) | (flat < 0) | (flat >= n)
    if bad.any():
        k, j = where[int(owner[np.flatnonzero(bad)[0]])]
        raise InvalidInput(f"{field}[{k}][{j}]", f"node ids must be integers in 0..{n - 1}")
    ids = flat.astype(np.int64)
    starts = np.cumsum(lengths) - lengths
    following = np.arange(ids.size) + 1
    nonempty = lengths > 0
    following[(starts + lengths - 1)[nonempty]] = starts[nonempty]  # each cycle closes on its first point
    images = ids[following] if ids.size else ids
    gen = np.asarray([where[c][0] for c in range(len(cycles))], dtype=np.int64)[owner]
    order = np.lexsort((ids, gen))
    twice = np.flatnonzero((gen[order][1:] == gen[order][:-1]) & (ids[order][1:] == ids[order][:-1]))
    if twice.size:
        second = int(order[twice[0] + 1])
        k, j = where[int(owner[second])]
        raise InvalidInput(f"{field}[{k}][{j}]", f"node {int(ids[second])} appears twice: the cycles of a "
                                                 "permutation are disjoint")
    keep = ids != images  # cycles of length 1 move nothing
    return gen[keep], ids[keep], images[keep]


def subgroup_pattern(network: Network, generators: Any, *, field: str = "pattern.generators") -> Pattern:
    """Clusters = orbits of the group generated by the given permutations.

    Parameters
    ----------
    generators : sequence of permutations
        Each an image list (``generators[k][i]`` is the image of node ``i``) or a list of disjoint cycles
        (``[[0, 5], [1, 4]]``: the form in which ``Symmetry.generators`` and the API return them).

    Raises
    ------
    InvalidInput
        A generator is not a permutation of ``0..N-1``, or is not an automorphism: the error names the
        first link it maps onto a non-link or onto a link of another weight class (with a
        ``weight_tolerance`` on the network, weights within it count as equal, as in the symmetry search),
        or the first node it maps onto a node of other attributes (``Network.colours``).
        Only the links at moved points are checked: O(their degrees), not O(E) per generator.
    """
    n = network.num_nodes
    if not isinstance(generators, (list, tuple, np.ndarray)) or len(generators) == 0:
        raise InvalidInput(field, "give at least one permutation (an image list or a list of cycles)")
    parts: list[tuple] = []
    cycles, where = [], []
    for k, gen in enumerate(generators):
        f = f"{field}[{k}]"
        if isinstance(gen, np.ndarray):
            gen = gen.tolist()
        if not isinstance(gen, (list, tuple)):
            raise InvalidInput(f, "must be a list of node ids (the image of each node) or a list of cycles")
        nested = [isinstance(c, (list, tuple, np.ndarray)) for c in gen]
        if gen and all(nested):
            cycles.extend(c.tolist() if isinstance(c, np.ndarray) else c for c in gen)
            where.extend((k, j) for j in range(len(gen)))
        elif any(nested):
            raise InvalidInput(f, "mixes node ids and lists: give an image list or a list of cycles")
        else:
            moved, image = _image_list(gen, n, f)
            parts.append((np.full(moved.size, k, dtype=np.int64), moved, image))
    if cycles:
        parts.append(_cycle_lists(cycles, where, n, field))
    gen = np.concatenate([p[0] for p in parts])
    moved = np.concatenate([p[1] for p in parts])
    image = np.concatenate([p[2] for p in parts])
    order = np.lexsort((moved, gen))
    gen, moved, image = gen[order], moved[order], image[order]
    point_key = gen * n + moved

    keys = _edge_keys(network)
    num_edges = keys.size
    wclass = network.weight_class
    ends = np.concatenate([network.sources, network.targets])
    by_end = np.argsort(ends, kind="stable")
    start = np.searchsorted(ends[by_end], np.arange(n + 1))
    counts = start[moved + 1] - start[moved]
    offsets = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    pair = np.unique(np.repeat(gen, counts) * num_edges + by_end[np.repeat(start[moved], counts) + offsets] % num_edges)
    pgen, edge = np.divmod(pair, num_edges)  # (generator, link at one of its moved points), in that order

    def mapped(nodes: np.ndarray) -> np.ndarray:
        key = pgen * n + nodes
        pos = np.minimum(np.searchsorted(point_key, key), max(point_key.size - 1, 0))
        return np.where(point_key[pos] == key, image[pos], nodes) if point_key.size else nodes

    ps, pt = mapped(network.sources[edge]), mapped(network.targets[edge])
    lo, hi = np.minimum(ps, pt), np.maximum(ps, pt)
    pos = np.minimum(np.searchsorted(keys, lo * n + hi), num_edges - 1)
    missing = keys[pos] != lo * n + hi
    bad = np.flatnonzero(missing | (~missing & (wclass[pos] != wclass[edge])))
    if bad.size:
        b = int(bad[0])
        e = int(edge[b])
        s, t, w = int(network.sources[e]), int(network.targets[e]), float(network.weights[e])
        if missing[b]:
            why = f"not an automorphism: it maps the link ({s}, {t}) onto ({lo[b]}, {hi[b]}), which is not a link"
        else:
            within = (f" (not within the relative weight_tolerance {network.weight_tolerance:g})"
                      if network.weight_tolerance else "")
            why = (f"not an automorphism: it maps the link ({s}, {t}) of weight {w!r} onto "
                   f"({lo[b]}, {hi[b]}) of weight {float(network.weights[pos[b]])!r}{within}")
        raise InvalidInput(f"{field}[{int(pgen[b])}]", why)
    colours = network.colours
    if colours is not None:  # node attributes: an automorphism of eq. (1) maps a node onto one of its kind
        wrong = np.flatnonzero(colours[moved] != colours[image])
        if wrong.size:
            b = int(wrong[0])
            raise InvalidInput(f"{field}[{int(gen[b])}]", (
                f"not an automorphism: it maps {network.describe_node(int(moved[b]))} onto "
                f"{network.describe_node(int(image[b]))}, whose node class or parameters differ"))
    return _pattern(_groups(np.asarray(union_labels(n, [(moved, image)]))), n, "subgroup")


def check_admissible(network: Network, pattern: Pattern, *, field: str = "pattern.clusters") -> None:
    """Raise InvalidInput unless every node of each cluster receives the same weight from each other cluster.

    The error names the first node whose input from some cluster differs from its cluster-mates'; a cluster
    whose nodes differ in their attributes (node class or parameters: ``Network.colours``) is refused first,
    as ``{field}[l]``, since such nodes have different dynamics and cannot stay synchronized. With a
    ``weight_tolerance`` on the network the inputs are summed over the weights snapped to their classes
    (``Network.snapped``): the same notion of "equal weight" as the symmetry search's.
    """
    _check_uniform_clusters(network, pattern, field)
    network = network.snapped()
    u = pattern.cluster_indicator()
    received = (network.adjacency @ u).tocsr()  # received[i, m] = sum_{j in V_m} w_ij
    scale = float(network.weights.max())
    tol = 1e-9 * scale * max(1.0, float(network.degrees.max()) / scale)
    dense_ok = pattern.num_clusters * network.num_nodes <= 5_000_000
    for l, members in enumerate(pattern.clusters):
        if members.size < 2:
            continue
        block = received[members]
        block = block.toarray() if dense_ok else block
        if sp.issparse(block):
            block = block.toarray()
        block[:, l] = 0.0  # links inside the cluster cancel (erratum 5)
        spread = block.max(axis=0) - block.min(axis=0)
        bad = np.flatnonzero(spread > tol)
        if bad.size:
            m = int(bad[0])
            col = block[:, m]
            k = int(np.argmax(np.abs(col - col[0]) > tol))
            raise InvalidInput(field, (
                f"not admissible: node {int(members[k])} receives weight {col[k]:g} from cluster {m} "
                f"({_describe(pattern.clusters[m])}) but node {int(members[0])} of the same cluster {l} "
                f"({_describe(members)}) receives {col[0]:g}; a cluster-synchronous state needs equal inputs"))


def _check_uniform_clusters(network: Network, pattern: Pattern, field: str) -> None:
    """Raise InvalidInput ``{field}[l]`` for the first cluster ``l`` that mixes node colours (attributes)."""
    colours = network.colours
    if colours is None:
        return
    m = pattern.membership
    low = np.full(pattern.num_clusters, np.iinfo(np.int64).max)
    high = np.full(pattern.num_clusters, -1)
    np.minimum.at(low, m, colours)
    np.maximum.at(high, m, colours)
    mixed = np.flatnonzero(low != high)
    if mixed.size:
        l = int(mixed[0])
        members = pattern.clusters[l]
        first = int(members[0])
        other = int(members[np.flatnonzero(colours[members] != colours[first])[0]])
        raise InvalidInput(f"{field}[{l}]", (
            f"cluster {l} ({_describe(members)}) mixes {network.describe_node(first)} with "
            f"{network.describe_node(other)}: nodes of different classes or parameters have different "
            "dynamics and cannot be synchronized (split the cluster by node class and parameters)"))


def _describe(members: np.ndarray) -> str:
    shown = ", ".join(str(int(v)) for v in members[:6])
    return "{" + shown + (", ..." if members.size > 6 else "") + "}"


def given_pattern(network: Network, clusters: Any, *, field: str = "pattern.clusters",
                  check: bool = True) -> Pattern:
    """A partition given by the caller, verified to cover every node once and to be admissible."""
    n = network.num_nodes
    if not isinstance(clusters, (list, tuple)) or len(clusters) == 0:
        raise InvalidInput(field, "give the clusters as a non-empty list of lists of node ids")
    seen = np.full(n, -1, dtype=np.int64)
    groups = []
    for l, c in enumerate(clusters):
        try:
            arr = np.asarray(c, dtype=np.float64).ravel()
        except (TypeError, ValueError):
            raise InvalidInput(f"{field}[{l}]", "must be a list of node ids")
        if arr.size == 0:
            raise InvalidInput(f"{field}[{l}]", "a cluster cannot be empty")
        if not np.all(np.isfinite(arr)) or np.any(arr != np.round(arr)):
            raise InvalidInput(f"{field}[{l}]", "node ids must be integers")
        ids = arr.astype(np.int64)
        out = (ids < 0) | (ids >= n)
        if out.any():
            raise InvalidInput(f"{field}[{l}]", f"node id {ids[out][0]} is out of range 0..{n - 1}")
        for v in ids.tolist():
            if seen[v] >= 0:
                raise InvalidInput(f"{field}[{l}]", f"node {v} is already in cluster {seen[v]}")
            seen[v] = l
        groups.append(ids)
    missing = np.flatnonzero(seen < 0)
    if missing.size:
        raise InvalidInput(field, f"the clusters must cover every node; missing {_describe(missing)}")
    pattern = _pattern(groups, n, "clusters")
    if check:
        check_admissible(network, pattern, field=field)
    return pattern


def equitable_pattern(network: Network, *, decimals: int = 9) -> Pattern:
    """The coarsest equitable partition, by weighted colour refinement.

    Starting from one colour (or from the node attributes' colours, ``Network.colours``), nodes are split by the total weight they receive from each colour class,
    their own class included, until nothing splits: so links inside a cluster are balanced as well as links
    between clusters. The result is admissible and at least as coarse as the orbits (it can be strictly
    coarser), but finer than necessary for Laplacian coupling, which needs only the external balance (module
    docstring: the coarsest externally balanced partition is the trivial one). Sums are compared after
    rounding to ``decimals`` digits relative to the largest weight, so that ``0.1 + 0.2`` and ``0.3`` count
    as equal. With a ``weight_tolerance`` the refinement runs on the weights snapped to their classes
    (``Network.snapped``).
    """
    network = network.snapped()
    n = network.num_nodes
    a = network.adjacency
    scale = float(network.weights.max())
    rng = np.random.default_rng(2024)
    # Start from the node attributes' colours: nodes of different kinds are never in one cluster.
    colours = np.zeros(n, dtype=np.int64) if network.colours is None else network.colours.copy()
    count = int(colours.max()) + 1
    while True:
        u = sp.csr_matrix((np.ones(n), (np.arange(n), colours)), shape=(n, count))
        received = (a @ u).tocsr()
        received.sort_indices()
        rows = np.repeat(np.arange(n), np.diff(received.indptr))
        vals = np.round(received.data / scale, decimals)
        # Exact grouping of (own colour, sorted (colour, sum) pairs) via lexsort of the sparse rows.
        rc = rng.integers(1, 2**62, size=count, dtype=np.int64)
        with np.errstate(over="ignore"):
            hv = (rc[received.indices].astype(np.uint64) * (np.abs(vals) * 1e9).astype(np.uint64)
                  + rc[received.indices].astype(np.uint64))
        h = np.zeros(n, dtype=np.uint64)
        np.add.at(h, rows, hv)
        key = np.stack([colours, h.view(np.int64)], axis=1)
        _, new = np.unique(key, axis=0, return_inverse=True)
        new = new.ravel()
        new_count = int(new.max()) + 1
        if new_count == count:
            break
        colours, count = new, new_count
    pattern = _from_labels(colours, "equitable")
    check_admissible(network, pattern, field="pattern")  # guards against a hash collision
    return pattern


def factors_pattern(network: Network, choice: Any, *, rest: str = "orbits", symmetry: Symmetry | None = None,
                    field: str = "pattern", exclude=None, min_cluster_size: int | None = None) -> Pattern:
    """A network pattern composed factor by factor (:mod:`engine.factors`, :mod:`engine.catalogue`).

    ``choice`` is a list of ``(factor index, clusters)``: each chosen factor's support is split into the
    given clusters (which must partition it); every other factor keeps its orbits (``rest="orbits"``) or
    splits into single nodes (``rest="trivial"``); nodes fixed by Aut are single nodes. The composed
    partition is checked for admissibility, so any admissible partition of a support is accepted, not only
    the symmetry-induced ones the catalogue lists.

    ``exclude`` (kinds: ``"twins"``, ``"leaves"``, ``"other"``, :mod:`engine.kinds`) and ``min_cluster_size``
    split the factors the catalogue's filter leaves out (:func:`engine.kinds.filter_factors`) into single
    nodes, unless chosen: ``{"kind": "factors", "choice": [], "exclude": ["twins", "leaves"]}`` is the orbit
    pattern without the twins and the leaves, whose controllers a grid then does without.

    Thresholds follow from the factors' (proof in :mod:`engine.catalogue`): the link block between clusters
    of different factors is constant, so their transverse modes decouple and B is the direct sum of the
    factors' blocks; ``eta_induce`` is the largest of the parts' for a threshold MSF, the intersection of
    their stable eta ranges in general.
    """
    from engine.factors import geometric_factors
    from engine.kinds import filter_factors

    if rest not in ("orbits", "trivial"):
        raise InvalidInput(f"{field}.rest", f"must be 'orbits' or 'trivial', got {rest!r}")
    if not isinstance(choice, (list, tuple)):
        raise InvalidInput(f"{field}.choice", "give a list of {factor, clusters}")
    n = network.num_nodes
    symmetry = symmetry or automorphisms(network)
    factors = geometric_factors(network, symmetry)
    chosen: dict[int, list] = {}
    for k, item in enumerate(choice):
        f = f"{field}.choice[{k}]"
        try:
            index, clusters = (item["factor"], item["clusters"]) if isinstance(item, dict) else item
            clusters = [list(c) for c in clusters]
        except (KeyError, TypeError, ValueError):
            raise InvalidInput(f, "each choice is {factor, clusters} or a (factor, clusters) pair")
        index = check.index(f"{f}.factor", index, len(factors), "factor")
        if int(index) in chosen:
            raise InvalidInput(f"{f}.factor", f"factor {index} is chosen twice")
        support = factors[int(index)].support
        flat = [int(v) for c in clusters for v in c]
        if sorted(flat) != list(support):
            extra = sorted(set(flat) - set(support))
            why = (f"node {extra[0]} is not in the factor's support" if extra else
                   "the clusters must cover the factor's support once each")
            raise InvalidInput(f"{f}.clusters", f"{why} ({_describe(np.asarray(support))})")
        colours = network.colours
        if colours is not None:
            for j, c in enumerate(clusters):
                kinds = colours[np.asarray(c, dtype=np.int64)]
                if c and (kinds != kinds[0]).any():
                    other = int(c[int(np.flatnonzero(kinds != kinds[0])[0])])
                    raise InvalidInput(f"{f}.clusters[{j}]", (
                        f"mixes {network.describe_node(int(c[0]))} with {network.describe_node(other)}: nodes "
                        "of different classes or parameters cannot be synchronized"))
        chosen[int(index)] = [list(map(int, c)) for c in clusters]
    try:
        kept = set(filter_factors(network, factors, None, exclude, min_cluster_size))
    except InvalidInput as exc:
        raise InvalidInput(f"{field}.{exc.field}", exc.reason) from None
    groups: list = []
    covered = np.zeros(n, dtype=bool)
    for i, factor in enumerate(factors):
        if i in chosen:
            parts = chosen[i]
        elif rest == "orbits" and i in kept:
            parts = [list(o) for o in factor.orbits]
        else:
            parts = [[v] for v in factor.support]
        groups.extend(parts)
        covered[list(factor.support)] = True
    groups.extend([v] for v in np.flatnonzero(~covered).tolist())
    pattern = _pattern(groups, n, "factors")
    check_admissible(network, pattern, field=f"{field}.choice")
    return pattern


#: The engine function of every pattern kind: the kinds of the request's pattern union (``syncpin.wire``'s
#: ``PATTERN_MODELS``; a test keeps the two equal). Each is called with the network and the kind's fields as
#: keywords; a function that takes ``symmetry`` is also given the automorphism group when the caller has it.
PATTERN_BUILDERS: dict[str, Callable[..., Pattern]] = {
    "orbits": orbit_pattern,
    "subgroup": subgroup_pattern,
    "clusters": given_pattern,
    "equitable": equitable_pattern,
    "factors": factors_pattern,
}


_signature = functools.cache(inspect.signature)  # ~10 us a call, on every request otherwise


def build_pattern(network: Network, spec: str | Mapping, *, symmetry: Symmetry | None = None,
                  field: str = "pattern") -> Pattern:
    """The pattern a kind and its fields describe: ``"orbits"``, or a mapping ``{"kind": ..., **fields}``
    (a request's pattern as plain data, e.g. ``{"kind": "subgroup", "generators": [...]}``), through
    :data:`PATTERN_BUILDERS`. The functions name their fields under ``pattern`` (``pattern.generators[0]``),
    the request's paths."""
    fields = {"kind": spec} if isinstance(spec, str) else dict(spec)
    kind = fields.pop("kind", None)
    build = PATTERN_BUILDERS.get(kind) if isinstance(kind, str) else None
    if build is None:
        raise InvalidInput(field, f"unknown pattern kind {kind!r}: one of {', '.join(map(repr, PATTERN_BUILDERS))}")
    signature = _signature(build)
    if symmetry is not None and "symmetry" in signature.parameters:
        fields["symmetry"] = symmetry
    try:
        signature.bind(network, **fields)
    except TypeError as exc:  # a missing or unknown field, before any work
        raise InvalidInput(field, f"a {kind!r} pattern: {exc}") from None
    return build(network, **fields)
