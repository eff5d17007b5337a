"""bench/synthetic.py: seeded, connected, and its planted symmetries are found by engine.symmetry."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pybliss
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))

from synthetic import MOTIF_KINDS, planted_network  # noqa: E402

from engine.patterns import subgroup_pattern  # noqa: E402
from engine.symmetry import automorphisms, orbits_of, permutation_from_cycles  # noqa: E402


def _edges(p):
    net = p.network
    return net.sources, net.targets, net.weights


@pytest.mark.parametrize("weighted", [False, True])
def test_same_seed_same_network_other_seed_other_network(weighted):
    a, b = planted_network(400, 7, weighted=weighted), planted_network(400, 7, weighted=weighted)
    for x, y in zip(_edges(a), _edges(b)):
        assert np.array_equal(x, y)
    assert a.generators == b.generators and a.planted_order == b.planted_order and a.motifs == b.motifs
    c = planted_network(400, 8, weighted=weighted)
    assert c.network.num_edges != a.network.num_edges or not np.array_equal(c.network.targets, a.network.targets)


@pytest.mark.parametrize("n", [10, 11, 97, 500])
def test_exact_size_connected_and_every_motif_kind(n):
    p = planted_network(n, 3)  # network_from_edges refuses disconnected input, so building it checks that
    assert p.network.num_nodes == n
    if n >= 500:
        assert all(p.motifs[k] > 0 for k in MOTIF_KINDS)
    assert p.planted_order >= 2 and all(len(c) >= 2 for g in p.generators for c in g)
    # Planted nodes are the moved points: they are the motif share of the nodes (40% by default).
    moved = sum(len(o) for o in orbits_of(p.generators, n) if len(o) > 1)
    assert moved <= n - round(0.6 * n)


@pytest.mark.parametrize("weighted", [False, True])
def test_planted_generators_are_automorphisms_and_found(weighted):
    p = planted_network(600, 11, weighted=weighted)
    net, n = p.network, p.network.num_nodes
    images = [permutation_from_cycles(g, n) for g in p.generators]
    # subgroup_pattern raises InvalidInput if any planted permutation maps a link onto a non-link or onto a
    # link of another weight.
    planted = subgroup_pattern(net, images)
    sym = automorphisms(net)
    assert p.planted_order > 1 and sym.group_order % p.planted_order == 0
    found = np.empty(n, dtype=np.int64)
    for k, orb in enumerate(sym.orbits):
        found[list(orb)] = k
    for cluster in planted.clusters:  # every planted orbit lies inside one orbit of Aut(G)
        assert np.unique(found[cluster]).size == 1


def test_group_order_matches_raw_bliss_on_the_whole_weighted_graph():
    """Cross-check without the twin reduction: bliss on the full graph, non-unit weights subdivided."""
    p = planted_network(300, 5, weighted=True)
    net = p.network
    _, wclass = np.unique(net.weights, return_inverse=True)
    wclass = wclass.ravel()
    plain = np.bincount(wclass).argmax()
    g = pybliss.Graph(net.num_nodes)
    for s, t, c in zip(net.sources.tolist(), net.targets.tolist(), wclass.tolist()):
        if c == plain:
            g.add_edge(s, t)
        else:
            v = g.add_vertex(1 + c)
            g.add_edge(s, v)
            g.add_edge(v, t)
    stats = pybliss.Stats()
    g.find_automorphisms(stats)
    assert automorphisms(net).group_order == int(stats.group_size)
    assert int(stats.group_size) % p.planted_order == 0


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="num_nodes"):
        planted_network(5)
    with pytest.raises(ValueError, match="backbone_fraction"):
        planted_network(100, backbone_fraction=1.5)


@pytest.mark.parametrize("weighted", [False, True])
def test_recursive_tree_network_is_seeded_connected_and_has_its_extra_links(weighted):
    from scipy.sparse.csgraph import connected_components

    from synthetic import recursive_tree_network

    a, b = recursive_tree_network(3000, 4, weighted=weighted), recursive_tree_network(3000, 4, weighted=weighted)
    assert np.array_equal(a.sources, b.sources) and np.array_equal(a.weights, b.weights)
    assert not np.array_equal(recursive_tree_network(3000, 5).sources, recursive_tree_network(3000, 4).sources)
    assert a.num_edges == 2999 + 300  # the tree, plus 10 % distinct extra links
    assert connected_components(a.adjacency, directed=False)[0] == 1
    assert set(np.unique(a.weights).tolist()) <= ({1.0, 2.0, 0.5} if weighted else {1.0})
