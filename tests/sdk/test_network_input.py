"""Conversion of user-side networks to the wire network of syncpin.wire (no service needed)."""

from __future__ import annotations

import json

import pytest

import syncpin
from syncpin import InvalidInput, from_edges, read_network, to_wire_network


# The 6-node network of Fig. 3(a), paper numbering: ring 1..6, shortcut 1-4 weighted 0.8, 2-6, 3-5.
PAPER_EDGES = [(1, 2), (2, 3), (3, 4), (4, 5), (5, 6), (6, 1), (1, 4, 0.8), (2, 6), (3, 5)]


def test_one_based_edges_shift_to_wire_ids():
    net = from_edges(PAPER_EDGES, one_based=True)
    assert net["num_nodes"] == 6
    assert [0, 3, 0.8] in net["edges"] and [1, 5, 1.0] in net["edges"]
    assert all(min(e[0], e[1]) >= 0 for e in net["edges"])


@pytest.mark.parametrize("edges, field, words", [
    ([(0, 0)], "network.edges.0", "self-loop"),
    ([(0, 1), (1, 0)], "network.edges.1", "duplicate"),
    ([(0, 1, -2.0)], "network.edges.0", "> 0"),
    ([(0, 1, float("nan"))], "network.edges.0", "finite"),
    ([(0, 1.5)], "network.edges.0", "integer"),
    ([(0, 1, 2, 3)], "network.edges.0", "[i, j, w]"),
])
def test_bad_edges_name_the_edge(edges, field, words):
    with pytest.raises(InvalidInput) as exc:
        from_edges(edges)
    assert exc.value.field == field and words in exc.value.reason
    assert isinstance(exc.value, ValueError) and isinstance(exc.value, syncpin.FieldError)


def test_num_nodes_keeps_isolated_nodes_and_rejects_out_of_range():
    assert from_edges([(0, 1)], num_nodes=4)["num_nodes"] == 4
    with pytest.raises(InvalidInput, match="out of range") as exc:
        from_edges([(0, 5)], num_nodes=3)
    assert exc.value.field == "network.num_nodes"


def test_numpy_adjacency_and_edge_array():
    np = pytest.importorskip("numpy")
    a = np.zeros((4, 4))
    for i, j in [(0, 1), (1, 2), (2, 3)]:
        a[i, j] = a[j, i] = 1
    net = to_wire_network(a)
    assert net == {"adjacency": a.tolist()}
    assert all(type(x) is float for row in net["adjacency"] for x in row)
    edges = to_wire_network(np.array([[0, 1, 2.5], [1, 2, 1.0]]))
    assert edges == {"num_nodes": 3, "edges": [[0, 1, 2.5], [1, 2, 1.0]]}
    with pytest.raises(InvalidInput, match="shape"):
        to_wire_network(np.zeros((2, 5)))


def test_scipy_sparse_adjacency():
    sp = pytest.importorskip("scipy.sparse")
    m = sp.csr_matrix(([0.8, 0.8, 1.0, 1.0], ([0, 3, 1, 2], [3, 0, 2, 1])), shape=(5, 5))
    assert to_wire_network(m) == {"num_nodes": 5, "edges": [[0, 3, 0.8], [1, 2, 1.0]]}
    bad = sp.csr_matrix(([1.0, 2.0], ([0, 1], [1, 0])), shape=(2, 2))
    with pytest.raises(InvalidInput, match="symmetric"):
        to_wire_network(bad)


def test_networkx_graph_with_labels_and_weights():
    nx = pytest.importorskip("networkx")
    g = nx.Graph()
    g.add_edge("a", "b", weight=0.5)
    g.add_edge("b", "c")
    net, labels = syncpin.from_networkx(g)
    assert labels == ["a", "b", "c"]
    assert net == {"num_nodes": 3, "edges": [[0, 1, 0.5], [1, 2, 1.0]], "labels": ["a", "b", "c"]}
    assert to_wire_network(nx.path_graph(3)) == {"num_nodes": 3, "edges": [[0, 1, 1.0], [1, 2, 1.0]]}
    with pytest.raises(InvalidInput, match="directed"):
        to_wire_network(nx.DiGraph([(0, 1)]))


def test_edge_list_file_with_header_comments_and_weights(tmp_path):
    p = tmp_path / "net.edges"
    p.write_text("# name=demo n=5 m=2 weighted=1\n0 1 0.8\n\n1 2   # trailing comment\n")
    assert read_network(p) == {"num_nodes": 5, "edges": [[0, 1, 0.8], [1, 2, 1.0]]}
    bad = tmp_path / "bad.edges"
    bad.write_text("0 1\n0 1 2 3\n")
    with pytest.raises(InvalidInput, match=r"bad.edges:2"):
        read_network(bad)


def test_json_network_file(tmp_path):
    p = tmp_path / "net.json"
    p.write_text(json.dumps({"network": {"num_nodes": 2, "edges": [[0, 1]]}, "epsilon": 1}))
    assert read_network(p) == {"num_nodes": 2, "edges": [[0, 1]]}
    q = tmp_path / "broken.json"
    q.write_text("{nope")
    with pytest.raises(InvalidInput, match="invalid JSON"):
        read_network(q)


def test_header_node_count_keeps_isolated_nodes(tmp_path):
    # Edge-list files may declare n= in a header line; nodes without links (here 3 and 4) must be kept.
    p = tmp_path / "with_isolated.edges"
    p.write_text("# name=demo n=5 m=2 weighted=0\n0 1\n1 2\n")
    net = read_network(p)
    assert net["num_nodes"] == 5 and len(net["edges"]) == 2


def test_requests_are_checked_against_the_wire_models_before_sending():
    from syncpin._requests import analysis_request, simulation_request

    with pytest.raises(InvalidInput) as exc:
        analysis_request([(0, 1)], [[0, "a"]], None, None)
    assert exc.value.field.startswith("pattern.clusters")
    with pytest.raises(InvalidInput) as exc:
        analysis_request([(0, 1)], None, -1.0, None)
    assert exc.value.field == "stability.sigma_c"
    body = simulation_request([(0, 1)], "lorenz", "x->y", 1.0, pattern="orbits", control=5.0,
                              sweep=("eta", [1, 2]), stability=8.3, state=None)
    # The paper's x->y coupling: component x of the sender drives y of the receiver, Γ[1][0] = 1.
    assert body["coupling"] == [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    assert body["control"] == {"eta": 5.0} and body["stability"] == {"sigma_c": 8.3}
    assert body["network"]["edges"] == [[0, 1, 1.0]]


def test_coupling_strings():
    assert syncpin.parse_coupling("x") == [[1.0, 0, 0], [0, 0, 0], [0, 0, 0]]
    assert syncpin.parse_coupling("0->2, y->y") == [[0, 0, 0], [0, 1.0, 0], [1.0, 0, 0]]
    with pytest.raises(InvalidInput, match="unknown state component"):
        syncpin.parse_coupling("q->y")


def test_linspace_is_inclusive():
    assert syncpin.linspace(0, 1, 5) == [0.0, 0.25, 0.5, 0.75, 1.0]
