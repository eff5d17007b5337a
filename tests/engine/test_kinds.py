"""engine.kinds: twins, hanging trees and the rest, against brute-force definitions.

- hanging(): the nodes outside networkx's 2-core (``k_core(G, 2)``), on random graphs with trees attached;
- twins: a cluster is twins when every two members have the same weighted neighbourhood (each other left
  out), checked pair by pair on the adjacency dict;
- the summary's counts add up and match those brute-force kinds, cluster by cluster and factor by factor;
- the filter checks name the field.
"""
from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from engine import analyze, automorphisms, geometric_factors, network_from_edges
from engine.errors import InvalidInput
from engine.examples import nepal_network
from engine.kinds import (KINDS, check_filter, cluster_properties, excluded, factor_properties, hanging,
                          symmetry_summary)


def _graph(net):
    g = nx.Graph()
    g.add_nodes_from(range(net.num_nodes))
    g.add_weighted_edges_from(zip(net.sources.tolist(), net.targets.tolist(), net.weights.tolist()))
    return g


def _outside_core(net):
    g = _graph(net)
    core = set(nx.k_core(g, 2).nodes)
    return {v for v in g if v not in core}


def _brute_twins(g, members):
    def hood(v, other):
        return {u: d["weight"] for u, d in g[v].items() if u != other}
    for a in members:
        for b in members:
            if a < b:
                if hood(a, b) != hood(b, a):
                    return False
                if g.has_edge(a, b) and any(g.has_edge(a, c) and g[a][b]["weight"] != g[a][c]["weight"]
                                            for c in members if c not in (a, b)):
                    return False
    return True


@st.composite
def graphs_with_trees(draw):
    core = draw(st.integers(3, 9))
    edges = {tuple(sorted((i, (i + 1) % core))) for i in range(core)}  # a cycle: a non-empty 2-core
    for _ in range(draw(st.integers(0, 6))):
        i, j = draw(st.integers(0, core - 1)), draw(st.integers(0, core - 1))
        if i != j:
            edges.add((min(i, j), max(i, j)))
    n = core
    for _ in range(draw(st.integers(0, 12))):  # trees: each new node hangs from an existing one
        edges.add((draw(st.integers(0, n - 1)), n))
        n += 1
    for _ in range(draw(st.integers(0, 2))):  # tree components: a path of 1-3 nodes
        size = draw(st.integers(1, 3))
        edges.update((n + k, n + k + 1) for k in range(size - 1))
        n += size
    weights = draw(st.sampled_from([None, (1.0, 2.0)]))
    rows = sorted(edges)
    if weights:
        rows = [(i, j, weights[draw(st.integers(0, 1))]) for i, j in rows]
    return network_from_edges(n, rows)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(graphs_with_trees())
def test_kinds_match_their_definitions(net):
    assert set(np.flatnonzero(hanging(net)).tolist()) == _outside_core(net)
    sym = automorphisms(net)
    clusters = [list(o) for o in sym.orbits]
    g = _graph(net)
    outside = _outside_core(net)
    for cl, props in zip(clusters, cluster_properties(net, clusters)):
        if len(cl) < 2:
            assert props == frozenset()
            continue
        assert ("twins" in props) == _brute_twins(g, cl), cl
        assert ("leaves" in props) == (set(cl) <= outside), cl
        assert ("other" in props) == (not props - {"other"})
    factors = geometric_factors(net, sym)
    for f, props in zip(factors, factor_properties(net, factors)):
        # a symmetric factor is one orbit of pairwise twins
        assert ("twins" in props) == (len(f.orbits) == 1 and _brute_twins(g, f.support)), f.support
        assert ("leaves" in props) == (set(f.support) <= outside)
    s = symmetry_summary(net, clusters, factors)
    nontrivial = [c for c in clusters if len(c) > 1]
    assert s.num_clusters == len(clusters) and s.num_nontrivial_clusters == len(nontrivial)
    assert s.num_single_node_clusters == len(clusters) - len(nontrivial)
    c = s.clusters
    assert c.twins + c.leaves + c.other == len(nontrivial)
    assert c.twins == sum(_brute_twins(g, cl) for cl in nontrivial)
    assert c.hanging_twins == sum(_brute_twins(g, cl) and set(cl) <= outside for cl in nontrivial)
    assert s.num_factors == len(factors) and s.factors.twins + s.factors.leaves + s.factors.other == len(factors)
    assert s.num_hanging_nodes == len(outside)


def test_star_on_a_cycle():
    # hub 0 on a 5-cycle, with 4 leaves: the leaves are twins and hang; the cycle's nodes 1..4 swap in pairs
    edges = [(i, (i + 1) % 5) for i in range(5)] + [(0, 5 + k) for k in range(4)]
    net = network_from_edges(9, [tuple(sorted(e)) for e in edges])
    a = analyze(net)
    s = symmetry_summary(net, a.clusters, geometric_factors(net, a.symmetry))
    assert {tuple(c) for c in a.clusters if len(c) > 1} == {(5, 6, 7, 8), (1, 4), (2, 3)}
    assert (s.clusters.twins, s.clusters.leaves, s.clusters.other, s.clusters.hanging_twins) == (1, 0, 2, 1)
    assert s.num_hanging_nodes == 4


def test_nepal_is_three_classes_of_twins():
    # Nepal (Sec. IV.B): |Aut| = 5! 3! 5!, the cliques V1, V2, V3 (erratum 6): three symmetric factors
    net = nepal_network()
    a = analyze(net)
    s = symmetry_summary(net, a.clusters, geometric_factors(net, a.symmetry))
    assert s.num_nontrivial_clusters == 3 and s.clusters.twins == 3 and s.factors.twins == 3


def test_filter_checks_name_the_field():
    assert check_filter(None, None) == (frozenset(), 1)
    assert check_filter(["twins", "leaves"], 3) == (frozenset({"twins", "leaves"}), 3)
    with pytest.raises(InvalidInput) as e:
        check_filter(["twin"], None, "body.")
    assert e.value.field == "body.exclude" and "twin" in e.value.reason
    with pytest.raises(InvalidInput) as e:
        check_filter(None, 0)
    assert e.value.field == "min_cluster_size"
    assert excluded(frozenset({"twins", "leaves"}), frozenset({"leaves"}))
    assert not excluded(frozenset({"other"}), frozenset({"twins"}))
    assert set(KINDS) == {"twins", "leaves", "other"}


def test_a_factors_pattern_without_the_twins_and_the_leaves():
    # hub 0 on a 5-cycle with 4 leaves: the leaves' factor is Sym(4) (twins, hanging), the reflection's
    # {1,4}, {2,3} the other factor; without the twins the leaves are single nodes and the pairs stay
    from engine.patterns import build_pattern

    edges = [(i, (i + 1) % 5) for i in range(5)] + [(0, 5 + k) for k in range(4)]
    net = network_from_edges(9, [tuple(sorted(e)) for e in edges])
    for exclude in (["twins"], ["leaves"], ["twins", "leaves"]):
        p = build_pattern(net, {"kind": "factors", "choice": [], "exclude": exclude})
        assert sorted(tuple(c.tolist()) for c in p.clusters if len(c) > 1) == [(1, 4), (2, 3)], exclude
    p = build_pattern(net, {"kind": "factors", "choice": [], "min_cluster_size": 3})
    assert [c.tolist() for c in p.clusters if len(c) > 1] == [[5, 6, 7, 8]]
    p = build_pattern(net, {"kind": "factors", "choice": [], "exclude": ["other"]})
    assert [c.tolist() for c in p.clusters if len(c) > 1] == [[5, 6, 7, 8]]
    assert build_pattern(net, {"kind": "factors", "choice": []}).num_clusters == analyze(net).pattern.num_clusters
    with pytest.raises(InvalidInput) as e:
        build_pattern(net, {"kind": "factors", "choice": [], "exclude": ["twin"]})
    assert e.value.field == "pattern.exclude"
