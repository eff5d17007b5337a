"""Patterns (syncpin.wire "Pattern"): orbits, subgroup orbits, given clusters, coarsest equitable."""
import networkx as nx
import numpy as np
import pytest

from engine.control import control_matrix
from engine.errors import InvalidInput
from engine.examples import NEPAL_CLUSTERS, SIX_NODE_PATTERNS, nepal_network, six_node_network
from engine.network import network_from_edges
from engine.patterns import (check_admissible, equitable_pattern, given_pattern, orbit_pattern,
                             subgroup_pattern)


def test_subgroup_orbits_of_the_rotation_are_s3():
    # S3 (180-degree rotation, Fig. 3e): clusters {1,4}, {2,5}, {3,6} in paper ids.
    p = subgroup_pattern(six_node_network(), [[3, 4, 5, 0, 1, 2]])
    assert p.as_lists() == SIX_NODE_PATTERNS["S3"]
    assert p.membership.tolist() == [0, 1, 2, 0, 1, 2]


def test_subgroup_generator_that_breaks_a_link_is_named():
    with pytest.raises(InvalidInput) as err:
        subgroup_pattern(six_node_network(), [[3, 4, 5, 0, 1, 2], [0, 2, 1, 3, 4, 5]])
    assert err.value.field == "pattern.generators[1]"
    assert "maps the link (0, 1) onto (0, 2), which is not a link" in err.value.reason


def test_subgroup_generator_that_breaks_a_weight_is_named():
    # (0 1)(2 3)(4 5) maps every link onto a link, but the 0.8 link (0, 3) onto (1, 2) of weight 1.
    with pytest.raises(InvalidInput) as err:
        subgroup_pattern(six_node_network(), [[1, 0, 3, 2, 5, 4]])
    assert "of weight 0.8 onto (1, 2) of weight 1" in err.value.reason


@pytest.mark.parametrize("gens, words", [
    ([[0, 1, 2]], "image of each of the 6 nodes"),
    ([[0, 0, 1, 2, 3, 4]], "not a permutation"),
    ([[0, 1, 2, 3, 4, 6]], "not a permutation"),
    ([], "at least one permutation"),
])
def test_malformed_generators(gens, words):
    with pytest.raises(InvalidInput) as err:
        subgroup_pattern(six_node_network(), gens)
    assert words in err.value.reason


def test_given_clusters_are_checked_for_admissibility():
    net = six_node_network()
    for clusters in SIX_NODE_PATTERNS.values():
        assert given_pattern(net, clusters).num_clusters == len(clusters)
    with pytest.raises(InvalidInput) as err:
        given_pattern(net, [[0, 1], [2, 3], [4, 5]])
    assert err.value.field == "pattern.clusters"
    assert "node 1 receives weight 1 from cluster 1" in err.value.reason


@pytest.mark.parametrize("clusters, words", [
    ([[0, 3], [1, 2, 4]], "missing {5}"),
    ([[0, 3], [1, 2, 4, 5], [3]], "already in cluster 0"),
    ([[0, 3], [1, 2, 4, 9]], "out of range"),
    ([[0, 3], [], [1, 2, 4, 5]], "cannot be empty"),
])
def test_malformed_clusters(clusters, words):
    with pytest.raises(InvalidInput) as err:
        given_pattern(six_node_network(), clusters)
    assert words in err.value.reason


def test_equitable_can_be_coarser_than_orbits():
    # The Frucht graph is 3-regular with a trivial automorphism group: 12 singleton orbits, but the
    # coarsest equitable partition is the single cluster of all nodes.
    g = nx.frucht_graph()
    net = network_from_edges(12, list(g.edges()))
    assert orbit_pattern(net).num_clusters == 12
    assert equitable_pattern(net).num_clusters == 1


def test_equitable_equals_orbits_on_the_paper_networks():
    assert equitable_pattern(nepal_network()).as_lists() == NEPAL_CLUSTERS
    assert equitable_pattern(six_node_network()).as_lists() == orbit_pattern(six_node_network()).as_lists()


def test_control_matrices_of_the_paper():
    net = six_node_network()
    # Eq. (14): the control network of S1.
    np.testing.assert_allclose(control_matrix(net, given_pattern(net, SIX_NODE_PATTERNS["S1"])), [
        [-2.8, 2, 0, 0.8], [1, -2, 1, 0], [0, 1, -2, 1], [0.8, 0, 2, -2.8]], atol=1e-12)
    # Eq. (20): the control network of S3.
    np.testing.assert_allclose(control_matrix(net, given_pattern(net, SIX_NODE_PATTERNS["S3"])), [
        [-2, 1, 1], [1, -3, 2], [1, 2, -3]], atol=1e-12)
    # Eq. (26): the Nepal control network.
    nep = nepal_network()
    np.testing.assert_allclose(control_matrix(nep, orbit_pattern(nep)), [
        [-3, 3, 0, 0, 0], [5, -11, 5, 1, 0], [0, 3, -4, 1, 0], [0, 3, 5, -9, 1], [0, 0, 0, 1, -1]], atol=1e-12)


def test_sparse_control_matrix_is_the_same():
    nep = nepal_network()
    p = orbit_pattern(nep)
    np.testing.assert_array_equal(control_matrix(nep, p, sparse=True).toarray(), control_matrix(nep, p))
