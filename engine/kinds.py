"""Symmetry by kind: which clusters and factors are twins, which hang in trees, and the rest.

Real grids are mostly trivially symmetric: on pandapower's case2869pegase most non-trivial orbits are classes
of *twins* (nodes with identical weighted neighbourhoods, which any permutation among them preserves) and most
of their members are *leaves* or sit in trees hanging from the network's 2-core. These symmetries are exact,
and the method (Secs. II-III) treats them like any other, but a user looking for the structure of a network
wants them counted apart and, often, left out. Kinds:

- ``"twins"``: a cluster whose members are pairwise twins (one class of :func:`engine.symmetry.twin_classes`:
  identical weighted neighbourhoods, adjacent twins with one internal weight); a factor that is the full
  symmetric group on its support (:attr:`engine.factors.Factor.symmetric`: a transposition of two support
  nodes is then an automorphism fixing everything else, so they are twins);
- ``"leaves"``: a cluster or factor whose nodes all lie outside the network's 2-core, i.e. in trees hanging
  from it (a leaf is the smallest such tree), or in components that are trees;
- ``"other"``: the rest.

The kinds are properties, and a twin class of leaves (the leaves of one hub) has both. Counts
(:class:`SymmetrySummary`) give each cluster or factor its first kind in the order twins, leaves, other, so
they add up; the filters (:func:`excluded`) drop a cluster or factor that has *any* excluded property.
"""
from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from engine import _validate as check
from engine.errors import InvalidInput
from engine.network import Network
from engine.symmetry import twin_classes

__all__ = ["KINDS", "KindCounts", "SymmetrySummary", "check_filter", "cluster_properties", "excluded",
           "factor_properties", "filter_factors", "hanging", "symmetry_summary"]

#: The kinds a filter may exclude (``exclude: ["twins", "leaves"]``), in the order the counts use.
KINDS = ("twins", "leaves", "other")


@dataclass(frozen=True)
class KindCounts:
    """How many clusters (or factors) have each kind, each counted once under its first kind of
    ``KINDS`` (twins before leaves): ``twins + leaves + other`` is the total. ``hanging_twins`` counts those
    under ``twins`` whose nodes also all hang in trees."""

    twins: int
    leaves: int
    other: int
    hanging_twins: int


@dataclass(frozen=True)
class SymmetrySummary:
    """The clusters of a pattern and the factors of Aut by kind (module docstring).

    ``num_clusters`` counts every cluster, ``num_single_node_clusters`` those of one node (nodes the pattern
    leaves alone: no transverse block, no threshold, nothing to control), ``clusters`` the non-trivial ones
    by kind. ``factors`` is None when the factors were not computed."""

    num_clusters: int
    num_single_node_clusters: int
    num_nontrivial_clusters: int
    clusters: KindCounts
    num_factors: int | None
    factors: KindCounts | None
    num_hanging_nodes: int


def hanging(network: Network) -> np.ndarray:
    """Boolean mask of the nodes outside the 2-core (in hanging trees, or in tree components): peel every
    node of degree <= 1, round by round, until none is left (vectorised per round; a round costs O(links of
    the peeled nodes))."""
    n = network.num_nodes
    adj = network.adjacency
    ptr, ind = adj.indptr, adj.indices
    deg = np.diff(ptr).astype(np.int64)
    alive = np.ones(n, dtype=bool)
    frontier = np.flatnonzero(deg <= 1)
    while frontier.size:
        alive[frontier] = False
        k = ptr[frontier + 1] - ptr[frontier]  # whole rows: the dead neighbours are filtered below
        pos = np.repeat(ptr[frontier], k) + (np.arange(int(k.sum())) - np.repeat(np.cumsum(k) - k, k))
        nb = ind[pos]
        nb = nb[alive[nb]]
        if not nb.size:
            break
        np.subtract.at(deg, nb, 1)
        cand = np.unique(nb)
        frontier = cand[deg[cand] <= 1]
    return ~alive


def _twin_labels(network: Network) -> np.ndarray:
    labels, _ = twin_classes(network)  # compares weights by class, as the symmetry search does
    return np.asarray(labels)


def cluster_properties(network: Network, clusters: Sequence[Sequence[int]], *, twins: np.ndarray | None = None,
                       in_trees: np.ndarray | None = None) -> list[frozenset]:
    """For each cluster, the set of its properties among ``"twins"`` and ``"leaves"`` (module docstring;
    ``{"other"}`` when it has neither). Single-node clusters get the empty set: they are neither."""
    twins = _twin_labels(network) if twins is None else twins
    in_trees = hanging(network) if in_trees is None else in_trees
    out = []
    for cl in clusters:
        if len(cl) < 2:
            out.append(frozenset())
            continue
        members = np.asarray(cl, dtype=np.int64)
        props = set()
        if (twins[members] == twins[members[0]]).all():
            props.add("twins")
        if in_trees[members].all():
            props.add("leaves")
        out.append(frozenset(props or {"other"}))
    return out


def factor_properties(network: Network, factors: Iterable, *, in_trees: np.ndarray | None = None) -> list[frozenset]:
    """For each :class:`engine.factors.Factor`, its properties: ``"twins"`` when it is the symmetric group on
    its support, ``"leaves"`` when its support hangs in trees, else ``{"other"}``."""
    in_trees = hanging(network) if in_trees is None else in_trees
    out = []
    for f in factors:
        props = set()
        if f.symmetric:
            props.add("twins")
        if in_trees[np.asarray(f.support, dtype=np.int64)].all():
            props.add("leaves")
        out.append(frozenset(props or {"other"}))
    return out


def _counts(props: Iterable[frozenset]) -> KindCounts:
    tally = dict.fromkeys(KINDS, 0)
    both = 0
    for p in props:
        if not p:
            continue
        first = next(k for k in KINDS if k in p)
        tally[first] += 1
        both += "twins" in p and "leaves" in p
    return KindCounts(tally["twins"], tally["leaves"], tally["other"], both)


def symmetry_summary(network: Network, clusters: Sequence[Sequence[int]], factors=None) -> SymmetrySummary:
    """Count the clusters of a pattern (the orbits, for the default pattern) and the factors of Aut
    (:func:`engine.factors.geometric_factors`, when given) by kind. O(N + E) plus the peeling rounds."""
    in_trees = hanging(network)
    cprops = cluster_properties(network, clusters, in_trees=in_trees)
    single = sum(1 for cl in clusters if len(cl) < 2)
    fcounts = None
    if factors is not None:
        factors = tuple(factors)
        fcounts = _counts(factor_properties(network, factors, in_trees=in_trees))
    return SymmetrySummary(
        num_clusters=len(clusters), num_single_node_clusters=single, num_nontrivial_clusters=len(clusters) - single,
        clusters=_counts(cprops), num_factors=None if factors is None else len(factors), factors=fcounts,
        num_hanging_nodes=int(in_trees.sum()))


def check_filter(exclude, min_cluster_size, field: str = "") -> tuple[frozenset, int]:
    """A request's filter as ``(kinds to exclude, smallest cluster size kept)``; ``InvalidInput`` naming
    ``<field>exclude`` or ``<field>min_cluster_size`` for an unknown kind or a size below 1."""
    kinds = frozenset()
    if exclude is not None:
        if isinstance(exclude, str) or not isinstance(exclude, Iterable):
            raise InvalidInput(f"{field}exclude", f"must be a list of kinds among {list(KINDS)}")
        exclude = list(exclude)
        bad = [k for k in exclude if k not in KINDS]
        if bad:
            raise InvalidInput(f"{field}exclude", f"unknown kind {bad[0]!r}: use any of {list(KINDS)}")
        kinds = frozenset(exclude)
    size = 1 if min_cluster_size is None else min_cluster_size
    if isinstance(size, bool) or not isinstance(size, (int, np.integer)) or size < 1:
        raise InvalidInput(f"{field}min_cluster_size", f"must be an integer >= 1, got {min_cluster_size!r}")
    return kinds, int(size)


def excluded(props: frozenset, kinds: frozenset) -> bool:
    """True when a cluster or factor with properties ``props`` has one of the excluded ``kinds``."""
    return bool(props & kinds)


def filter_factors(network: Network, decomposition: tuple, chosen: list | None = None, exclude=None,
                   min_cluster_size: int | None = None) -> list:
    """The indices of ``chosen`` (default: every factor of ``decomposition``, the geometric factors) that a
    filter keeps: none with a property in ``exclude`` (:func:`factor_properties`), none whose orbits all
    have fewer than ``min_cluster_size`` nodes (every cluster of a factor's patterns lies in one of its
    orbits). ``InvalidInput`` naming ``exclude``, ``min_cluster_size`` or ``factors[k]`` for a bad value."""
    kinds, min_size = check_filter(exclude, min_cluster_size)
    if chosen is None:
        chosen = list(range(len(decomposition)))
    else:
        chosen = [check.index(f"factors[{k}]", f, len(decomposition), "factor") for k, f in enumerate(chosen)]
    if kinds:
        props = factor_properties(network, [decomposition[i] for i in chosen])
        chosen = [i for i, p in zip(chosen, props) if not excluded(p, kinds)]
    if min_size > 1:
        chosen = [i for i in chosen if max(len(o) for o in decomposition[i].orbits) >= min_size]
    return chosen
