"""Network input and validation (syncpin.wire "Network"): every refusal names the field and the reason."""
import numpy as np
import pytest
import scipy.sparse as sp

from engine.errors import InvalidInput
from engine.examples import six_node_network
from engine.network import network_from_adjacency, network_from_edges, read_edge_list


def test_laplacian_of_the_six_node_network_is_eq_17_with_erratum_1():
    # Eq. (17) with entry (2,3) = +1 (erratum 1): the diagonal -3 of node 2 requires it.
    expected = np.array([
        [-2.8, 1, 0, 0.8, 0, 1],
        [1, -3, 1, 0, 0, 1],
        [0, 1, -3, 1, 1, 0],
        [0.8, 0, 1, -2.8, 1, 0],
        [0, 0, 1, 1, -3, 1],
        [1, 1, 0, 0, 1, -3],
    ])
    w = six_node_network().laplacian.toarray()
    np.testing.assert_allclose(w, expected, atol=1e-15)
    np.testing.assert_allclose(w.sum(axis=1), 0, atol=1e-15)


def test_adjacency_and_edges_give_the_same_network():
    net = six_node_network()
    again = network_from_adjacency(net.adjacency.toarray())
    assert again.num_edges == net.num_edges == 9
    np.testing.assert_array_equal(again.laplacian.toarray(), net.laplacian.toarray())
    sparse_again = network_from_adjacency(sp.csr_matrix(net.adjacency))
    np.testing.assert_array_equal(sparse_again.laplacian.toarray(), net.laplacian.toarray())


def test_mixed_rows_default_weight_is_one():
    net = network_from_edges(3, [[0, 1], [1, 2, 2.5]])
    assert net.laplacian[0, 1] == 1.0 and net.laplacian[1, 2] == 2.5 and net.laplacian[1, 1] == -3.5


@pytest.mark.parametrize("num_nodes, edges, field, words", [
    (3, [[0, 3]], "network.edges[0]", "out of range"),
    (3, [[0, -1]], "network.edges[0]", "out of range"),
    (3, [[0, 1], [1, 1]], "network.edges[1]", "self-loop at node 1"),
    (3, [[0, 1], [1, 2], [1, 0]], "network.edges[2]", "parallel to edges[0]: both join (0, 1); set network.parallel_edges"),
    (3, [[0, 1, 0.0], [1, 2]], "network.edges[0]", "weight must be finite and > 0"),
    (3, [[0, 1, -2.0], [1, 2]], "network.edges[0]", "weight"),
    (3, [[0, 1, float("nan")], [1, 2]], "network.edges[0]", "weight"),
    (3, [[0, 1, float("inf")], [1, 2]], "network.edges[0]", "weight"),
    (3, [[0, 1.5]], "network.edges[0]", "integers"),
    (3, [], "network.edges", "no edges"),
    (1, [[0, 0]], "network.num_nodes", "at least 2"),
])
def test_bad_edge_lists_are_refused_with_the_field(num_nodes, edges, field, words):
    with pytest.raises(InvalidInput) as err:
        network_from_edges(num_nodes, edges)
    assert err.value.field == field
    assert words in err.value.reason


def test_disconnected_networks_are_accepted_unless_require_connected():
    net = network_from_edges(5, [[0, 1], [1, 2], [3, 4]])
    assert net.num_components == 2
    with pytest.raises(InvalidInput) as err:
        network_from_edges(5, [[0, 1], [1, 2], [3, 4]], require_connected=True)
    assert err.value.field == "network.edges"
    assert "{0, 1, 2} (3 nodes)" in err.value.reason and "{3, 4} (2 nodes)" in err.value.reason
    assert "require_connected" in err.value.reason


@pytest.mark.parametrize("matrix, field, words", [
    ([[0, 1, 0], [1, 0, 1]], "network.adjacency", "square"),
    ([[0, 1], [2, 0]], "network.adjacency[0][1]", "asymmetric"),
    ([[0, 1, 0], [1, 0, 1], [0, 0, 0]], "network.adjacency[1][2]", "asymmetric"),
    ([[1, 1], [1, 0]], "network.adjacency[0][0]", "diagonal must be zero"),
    ([[0, -1], [-1, 0]], "network.adjacency[0][1]", "non-negative"),
    ([[0, float("nan")], [1, 0]], "network.adjacency[0][1]", "finite"),
    ([[0, 0], [0, 0]], "network.adjacency", "no edges"),
])
def test_bad_adjacency_is_refused_with_the_entry(matrix, field, words):
    with pytest.raises(InvalidInput) as err:
        network_from_adjacency(matrix)
    assert err.value.field == field
    assert words in err.value.reason


def test_large_sparse_input_stays_sparse():
    # 200 000 nodes on a ring: a dense W would need 320 GB; the Laplacian must stay sparse.
    n = 200_000
    edges = np.stack([np.arange(n), (np.arange(n) + 1) % n], axis=1)
    net = network_from_edges(n, edges)
    assert sp.issparse(net.laplacian) and net.laplacian.nnz == 3 * n


def test_read_edge_list_uses_the_header_node_count(tmp_path):
    f = tmp_path / "g.edges"
    f.write_text("# name=t n=4 m=3 weighted=1\n0 1 2.0\n1 2 1\n2 3 1\n")
    net = read_edge_list(f)
    assert net.num_nodes == 4 and net.laplacian[0, 0] == -2.0
    f.write_text("# name=t n=5 m=3\n0 1\n1 2\n2 3\n")
    with pytest.raises(InvalidInput, match="disconnected"):
        read_edge_list(f, require_connected=True)
    assert read_edge_list(f).num_nodes == 5


# ---------------------------------------------------------------- real-data options (issue 9 items 1-3, 7)

def test_parallel_edges_sum_or_max():
    rows = [[0, 1, 1.0], [1, 2, 4.0], [1, 0, 2.5], [0, 1, 0.5]]
    summed = network_from_edges(3, rows, parallel_edges="sum")
    assert summed.num_edges == 2 and summed.laplacian[0, 1] == 4.0 and summed.laplacian[0, 0] == -4.0
    assert network_from_edges(3, rows, parallel_edges="max").laplacian[0, 1] == 2.5
    with pytest.raises(InvalidInput) as err:  # the merged weight passes the range: named by its first row
        network_from_edges(2, [[0, 1, 1e150], [1, 0, 1e150]], parallel_edges="sum")
    assert err.value.field == "network.edges[0]" and "outside the supported range" in err.value.reason


def test_self_loops_dropped_change_nothing():
    plain = network_from_edges(3, [[0, 1], [1, 2]])
    dropped = network_from_edges(3, [[0, 1], [2, 2, 7.0], [1, 2]], self_loops="drop")
    np.testing.assert_array_equal(dropped.laplacian.toarray(), plain.laplacian.toarray())
    adj = network_from_adjacency([[0, 1, 0], [1, 9, 1], [0, 1, 0]], self_loops="drop")
    np.testing.assert_array_equal(adj.laplacian.toarray(), plain.laplacian.toarray())
    with pytest.raises(InvalidInput, match="no edges once self-loops are dropped"):
        network_from_edges(2, [[1, 1]], self_loops="drop")


@pytest.mark.parametrize("kwargs, field", [
    ({"parallel_edges": "mean"}, "network.parallel_edges"),
    ({"self_loops": "keep"}, "network.self_loops"),
    ({"weight_tolerance": -1e-9}, "network.weight_tolerance"),
    ({"weight_tolerance": 1.0}, "network.weight_tolerance"),
    ({"weight_tolerance": float("nan")}, "network.weight_tolerance"),
])
def test_bad_options_name_the_option(kwargs, field):
    with pytest.raises(InvalidInput) as err:
        network_from_edges(3, [[0, 1], [1, 2]], **kwargs)
    assert err.value.field == field


def test_weight_classes_split_at_relative_gaps_and_join_chains():
    from engine.network import weight_classes_of

    w = np.array([1.0, 1 + 0.6e-6, 1 + 1.2e-6, 2.0, 2.0 * (1 + 2e-6), 0.5])
    np.testing.assert_array_equal(weight_classes_of(w, 0.0), [1, 2, 3, 4, 5, 0])
    # 1, 1+0.6t, 1+1.2t: a chain of gaps <= t is one class although its ends differ by 1.2t.
    np.testing.assert_array_equal(weight_classes_of(w, 1e-6), [1, 1, 1, 2, 3, 0])
    np.testing.assert_array_equal(weight_classes_of(w, 1e-5), [1, 1, 1, 2, 2, 0])
    net = network_from_edges(4, [[0, 1, 1.0], [1, 2, 1 + 1e-9], [2, 3, 3.0]], weight_tolerance=1e-6)
    assert net.num_weight_classes == 2
    np.testing.assert_array_equal(net.snapped().weights, [1.0, 1.0, 3.0])
    np.testing.assert_array_equal(net.weights, [1.0, 1 + 1e-9, 3.0])  # the network keeps its weights


@pytest.mark.parametrize("weight", [1e308, 1.7e308, 1e-300, 1e151, 1e-151])
def test_weights_outside_the_range_are_refused_naming_the_edge(weight):
    with pytest.raises(InvalidInput) as err:
        network_from_edges(3, [[0, 1], [1, 2, weight]])
    assert err.value.field == "network.edges[1]" and "supported range" in err.value.reason
    with pytest.raises(InvalidInput) as err:
        network_from_adjacency([[0, 1, 0], [1, 0, weight], [0, weight, 0]])
    assert err.value.field == "network.adjacency[1][2]"


def test_a_weighted_degree_beyond_the_range_is_refused():
    with pytest.raises(InvalidInput) as err:
        network_from_edges(3, [[0, 1, 8e149], [0, 2, 8e149]])
    assert err.value.field == "network.edges" and "weighted degree of node 0" in err.value.reason


@pytest.mark.parametrize("seed", range(5))
def test_components_agree_with_scipy(seed):
    # Small networks use a vectorised min-label search instead of scipy.csgraph (cheaper there): same
    # partition on random graphs of 2..250 nodes, sparse enough to be disconnected.
    from scipy.sparse.csgraph import connected_components

    rng = np.random.default_rng(seed)
    for _ in range(40):
        n = int(rng.integers(2, 250))
        e = rng.integers(0, n, size=(int(rng.integers(1, 2 * n)), 2))
        e = e[e[:, 0] != e[:, 1]]
        if not len(e):
            continue
        net = network_from_edges(n, e.tolist(), parallel_edges="max")
        count, labels = net.components
        ref_count, ref = connected_components(net.laplacian, directed=False)
        assert count == ref_count and len(set(zip(labels.tolist(), ref.tolist()))) == count
        assert labels.max() == count - 1


def test_epsilon_reaches_the_reciprocal_of_the_smallest_weight():
    # W -> cW with eps -> eps / c leaves eps W unchanged: the wire's range of epsilon must cover every
    # admissible weight scale (tests/service/test_real_networks.py scales the weights by 1e-100).
    from engine.network import WEIGHT_RANGE
    from syncpin import wire

    assert wire.MAX_EPSILON * WEIGHT_RANGE[0] == 1.0
