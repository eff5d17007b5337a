"""Automorphisms of weighted networks (Sec. II): exact orders, weights respected, generators valid."""
import math
import sys
from itertools import permutations

import networkx as nx
import numpy as np
import pytest

from engine.examples import nepal_network, six_node_network
from engine.network import network_from_edges
from engine.symmetry import automorphisms, decimal_string, permutation_from_cycles, twin_classes


def _is_automorphism(net, perm):
    edges = set(zip(net.sources.tolist(), net.targets.tolist(), net.weights.tolist()))
    ps, pt = perm[net.sources], perm[net.targets]
    return set(zip(np.minimum(ps, pt).tolist(), np.maximum(ps, pt).tolist(), net.weights.tolist())) == edges


def _brute_force_order(net):
    """Count weight-preserving automorphisms by checking every permutation (n <= 8)."""
    return sum(_is_automorphism(net, np.array(p)) for p in permutations(range(net.num_nodes)))


def test_weight_of_the_one_four_link_breaks_the_symmetry():
    # Fig. 3(a): with w_14 = 0.8 the group is {e, S1, S2, S3} (order 4) with orbits {1,4}, {2,3,5,6};
    # ignoring the weight the graph (a triangular prism) has 12 automorphisms.
    sym = automorphisms(six_node_network())
    assert sym.group_order == 4
    assert sym.orbits == ((0, 3), (1, 2, 4, 5))
    unweighted = network_from_edges(6, [[k, (k + 1) % 6] for k in range(6)] + [[0, 3], [1, 5], [2, 4]])
    assert automorphisms(unweighted).group_order == 12


def test_weighted_degree_colouring_is_not_enough():
    # Alternating weights on a 4-cycle: 4 automorphisms, not the 8 of the plain 4-cycle.
    net = network_from_edges(4, [[0, 1, 1.0], [1, 2, 2.0], [2, 3, 1.0], [0, 3, 2.0]])
    assert automorphisms(net).group_order == 4 == _brute_force_order(net)


def test_nepal_group_order():
    # Sec. IV.B: "totally 86400" symmetries; orbits V1..V5.
    sym = automorphisms(nepal_network())
    assert sym.group_order == 86400
    assert sym.orbits == (tuple(range(5)), (5, 6, 7), tuple(range(8, 13)), (13,), (14,))
    assert abs(sym.log10_group_order - math.log10(86400)) < 1e-12


def test_generators_are_sparse_cycles_and_automorphisms():
    net = nepal_network()
    sym = automorphisms(net)
    for gen in sym.generators:
        moved = [v for cyc in gen for v in cyc]
        assert len(moved) == len(set(moved)) and all(len(c) >= 2 for c in gen)
        assert _is_automorphism(net, permutation_from_cycles(gen, net.num_nodes))


def test_huge_exact_group_order():
    # A star with 3000 leaves: |Aut| = 3000!, an integer of 9131 digits, exact.
    n = 3001
    net = network_from_edges(n, [[0, k] for k in range(1, n)])
    sym = automorphisms(net)
    assert sym.group_order == math.factorial(3000)
    text = sym.group_order_decimal  # without touching the interpreter's int-to-str limit
    assert len(text) == 9131 and sys.get_int_max_str_digits() in (0, 4300)
    assert int(text[:50]) == math.factorial(3000) // 10 ** (9131 - 50)
    assert decimal_string(10**5000) == "1" + "0" * 5000
    assert sym.orbits == ((0,), tuple(range(1, n)))


def test_true_twins_in_a_weighted_clique():
    # K4 with one heavier link (0,1): 0 and 1 are adjacent twins, 2 and 3 too -> 2! * 2! * 2 (swap pairs)?
    # Swapping the pairs would map the 2.0 link onto (2,3) of weight 1: not allowed -> order 4.
    net = network_from_edges(4, [[0, 1, 2.0], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]])
    assert automorphisms(net).group_order == 4 == _brute_force_order(net)
    labels, kind = twin_classes(net)
    assert labels.tolist() == [0, 0, 2, 2] and kind == {0: "true", 2: "true"}


@pytest.mark.parametrize("seed", range(12))
def test_order_matches_brute_force_on_small_random_weighted_graphs(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(4, 8))
    g = nx.gnp_random_graph(n, 0.6, seed=seed)
    if not nx.is_connected(g):
        g = nx.complete_graph(n)
    edges = [[u, v, float(rng.choice([1.0, 2.0]))] for u, v in g.edges()]
    net = network_from_edges(n, edges)
    assert automorphisms(net).group_order == _brute_force_order(net)


def test_order_matches_networkx_on_a_real_network():
    # Zachary's karate club (networkx's copy): |Aut| = 480 counted by networkx's VF2 matcher.
    g = nx.karate_club_graph()
    net = network_from_edges(g.number_of_nodes(), list(g.edges()))
    count = sum(1 for _ in nx.algorithms.isomorphism.GraphMatcher(g, g).isomorphisms_iter())
    assert automorphisms(net).group_order == count


def test_reduced_group_beyond_the_int_to_str_limit():
    # A hub with 2000 hanging two-node paths: no twins to reduce (the path nodes differ), so bliss itself
    # returns |Aut| = 2000! (5736 digits), beyond Python's default int-from-str limit of 4300 digits.
    k = 2000
    edges = [[0, 1 + 2 * i] for i in range(k)] + [[1 + 2 * i, 2 + 2 * i] for i in range(k)]
    sym = automorphisms(network_from_edges(1 + 2 * k, edges))
    assert sym.group_order == math.factorial(k)
    assert len(sym.orbits) == 3


def test_isolated_nodes_and_colours():
    # A link 0-1 and four isolated nodes (allowed with require_connected=False): the isolated nodes are
    # false twins of each other (no row entries at all), so |Aut| = 2 * 4! = 48 = brute force.
    net = network_from_edges(6, [[0, 1]], require_connected=False)
    s = automorphisms(net)
    assert s.group_order == 48 == _brute_force_order(net)
    assert s.orbits == ((0, 1), (2, 3, 4, 5))
    # Colours split classes: nodes 2 and 3 coloured apart from 4 and 5 -> 2 * 2! * 2! = 8.
    s = automorphisms(net, colours=np.array([0, 0, 7, 7, 3, 3]))
    assert s.group_order == 8 and s.orbits == ((0, 1), (2, 3), (4, 5))


@pytest.mark.parametrize("seed", range(6))
def test_twin_classes_match_their_definition(seed):
    # Random weighted graphs with planted false twins (copies of a node's row) and true twins (copies
    # joined to the original): every pair of nodes is in one class iff it satisfies the definition.
    rng = np.random.default_rng(seed)
    n = 40
    a = np.triu((rng.random((n, n)) < 0.12) * rng.choice([1.0, 2.0], size=(n, n)), 1)
    a = a + a.T
    for copy, original, adjacent in [(30, 3, False), (31, 3, False), (32, 5, True), (33, 5, True), (34, 6, True)]:
        a[copy, :] = a[original, :]
        a[:, copy] = a[:, original]
        a[copy, copy] = 0.0
        if adjacent:
            a[copy, original] = a[original, copy] = 1.5
    a[32, 33] = a[33, 32] = 1.5
    a[0, 1:] = np.where(a[0, 1:] == 0, 1.0, a[0, 1:])  # connected through node 0
    a[1:, 0] = a[0, 1:]
    i, j = np.nonzero(np.triu(a, 1))
    net = network_from_edges(n, np.column_stack([i, j, a[i, j]]).tolist())
    labels, kind = twin_classes(net)
    for u in range(n):
        for v in range(u + 1, n):
            false = a[u, v] == 0 and np.array_equal(a[u], a[v])
            ru, rv = np.delete(a[u], [u, v]), np.delete(a[v], [u, v])
            true = a[u, v] > 0 and np.array_equal(ru, rv)
            assert (labels[u] == labels[v]) == (false or true), (u, v)
            if labels[u] == labels[v]:
                assert kind[labels[u]] == ("false" if false else "true")
