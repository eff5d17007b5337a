"""Real networks in, through the live service (issue 9 items 1-4 and 7): disconnected networks, parallel
edges and self-loops, weight tolerance, generators sent back as cycles, extreme numbers.

Expected numbers cite the paper: the 6-node network of Fig. 3(a) has |Aut| = 4 (Sec. IV.A, Fig. 3) and,
with S1 = {1},{2,6},{3,5},{4}, eta_control = sigma_c/eps = 8.3 at eps = 1, sigma_c = 8.3 (eq. 13).
"""
from __future__ import annotations

import math

import httpx
import pytest
from svc_helpers import read_events, submit
from syncpin import wire

SIX_EDGES = [[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 0], [0, 3, 0.8], [1, 5], [2, 4]]


@pytest.fixture(scope="module")
def client(live_service):
    with httpx.Client(base_url=live_service, timeout=120) as c:
        yield c


def analyse(client, network: dict, **body) -> wire.Analysis:
    r = client.post("/v1/analyses", json={"network": network, **body})
    assert r.status_code == 200, r.text
    return wire.Analysis.model_validate(r.json())


def refused(client, network: dict, **body) -> list[dict]:
    r = client.post("/v1/analyses", json={"network": network, **body})
    assert r.status_code == 422, r.text
    return r.json()["detail"]


def two_six_node_copies(second_weight: float = 1.0) -> dict:
    """Fig. 3(a) twice: the second copy on nodes 6..11, its ring links (weight 1) multiplied by second_weight."""
    second = [[e[0] + 6, e[1] + 6, e[2] if len(e) == 3 else second_weight] for e in SIX_EDGES]
    return {"num_nodes": 12, "edges": SIX_EDGES + second}


# ------------------------------------------------------------------------------- 1. disconnected networks

def test_disconnected_network_is_analysed_with_components_swapped(client):
    # Two identical copies: Aut = (Aut of one)^2 x swap = 4 * 4 * 2 = 32; the orbits pair the copies, so the
    # quotient is connected and B carries the zero mode of the copies' relative motion (lambda_min = 0).
    a = analyse(client, two_six_node_copies(), stability={"sigma_c": 8.3}, epsilon=1)
    assert a.num_components == 2
    assert a.symmetry.group_order == "32"
    assert sorted(len(c) for c in a.clusters) == [4, 8]
    assert a.lambda_min == 0.0 and a.structurally_stable is False
    assert "2 components" in a.reasons["structurally_stable"] and "B has 1 zero eigenvalue" in a.reasons["structurally_stable"]
    assert a.synchronous_eigenvalues[0] == 0 and a.synchronous_eigenvalues[1] < 0  # quotient connected
    assert a.eta_induce == pytest.approx(8.3) and a.eta_control == pytest.approx(8.3)  # eq. 12 with lambda_min 0
    assert a.epsilon_window is None and "transverse eigenvalue is 0" in a.reasons["epsilon_window"]


def test_disconnected_quotient_has_lambda_s2_zero(client):
    # Copies with different ring weights cannot be swapped: the quotient has two components, so D's zero
    # eigenvalue is double and lambda_s2 = 0; thresholds are computed as usual (eq. 13: sigma_c / eps).
    a = analyse(client, two_six_node_copies(second_weight=2.0), stability={"sigma_c": 8.3}, epsilon=1)
    assert a.num_components == 2 and a.symmetry.group_order == "16"
    assert a.synchronous_eigenvalues[:2] == [0.0, 0.0] and a.synchronous_eigenvalues[2] < 0
    assert a.lambda_s2 == 0.0 and a.structurally_stable is False
    assert "D's zero eigenvalue has multiplicity 2" in a.reasons["structurally_stable"]
    assert a.eta_control == pytest.approx(8.3)
    assert a.eta_induce == pytest.approx(8.3 - a.lambda_min)
    assert len(a.block_thresholds) == len(a.transverse_blocks) > 0
    assert all(b.eta is not None for b in a.block_thresholds)


def test_isolated_nodes_are_components(client):
    a = analyse(client, {"num_nodes": 5, "edges": [[0, 1], [1, 2]]})
    assert a.num_components == 3
    assert [3, 4] in a.symmetry.orbits and a.symmetry.group_order == "4"


def test_require_connected_names_the_components(client):
    (item,) = refused(client, {**two_six_node_copies(), "require_connected": True})
    assert item["loc"][:2] == ["body", "network"]
    assert "2 components" in item["msg"] and "(6 nodes)" in item["msg"] and "{6, 7, 8, 9, 10, ...}" in item["msg"]


def test_disconnected_network_simulates(live_service):
    # Global synchronisation of two separate copies, each driven to its controller: the controlled
    # enlarged network (eqs. 3-4) runs, and pinning above eta_control locks both copies.
    body = {"network": two_six_node_copies(), "model": {"name": "lorenz"}, "coupling": [[0, 0, 0], [1, 0, 0],
            [0, 0, 0]], "epsilon": 1.0, "control": {"eta": 12.0}, "t_transient": 5, "t_measure": 5}
    events = read_events(live_service, submit(live_service, body))
    assert events[-1].data["status"] == "succeeded", [e.data for e in events[-3:]]
    result = next(e.data for e in events if e.event == "result")
    assert len(result["final_cluster_errors"]) == 2
    assert max(result["final_controller_errors"]) < 0.1  # engine.simulate's lock level (docs/architecture.md)


# -------------------------------------------------------------------------- 2. parallel edges, self-loops

def test_parallel_edges_are_refused_naming_both_and_the_option(client):
    (item,) = refused(client, {"num_nodes": 3, "edges": [[0, 1, 1.0], [1, 2], [1, 0, 2.0]]})
    assert item["loc"] == ["body", "network", "edges", 2]
    assert "edges[0]" in item["msg"] and "network.parallel_edges" in item["msg"]


@pytest.mark.parametrize("rule, weight", [("sum", 3.0), ("max", 2.0)])
def test_parallel_edges_sum_or_max(client, rule, weight):
    # A path 0-1-2 whose first link is doubled (weights 1 and 2): summed it is 3, at max 2; the control
    # matrix of the one-node clusters is W itself (eq. 2), so c_01 shows the merged weight.
    net = {"num_nodes": 3, "edges": [[0, 1, 1.0], [1, 2], [1, 0, 2.0]], "parallel_edges": rule}
    a = analyse(client, net, pattern={"kind": "clusters", "clusters": [[0], [1], [2]]})
    assert a.num_edges == 2
    assert a.control_matrix[0][1] == weight and a.control_matrix[0][0] == -weight


def test_self_loops_refused_or_dropped(client):
    net = {"num_nodes": 3, "edges": [[0, 1], [1, 1, 5.0], [1, 2]]}
    (item,) = refused(client, net)
    assert item["loc"] == ["body", "network", "edges", 1] and "self_loops" in item["msg"]
    a = analyse(client, {**net, "self_loops": "drop"})
    assert a.num_edges == 2 and a.symmetry.group_order == "2"
    (item,) = refused(client, {"adjacency": [[0, 1], [1, 3]]})
    assert item["loc"] == ["body", "network", "adjacency", 1, 1]
    assert analyse(client, {"adjacency": [[0, 1], [1, 3]], "self_loops": "drop"}).num_edges == 1


# ---------------------------------------------------------------------------------- 3. weight tolerance

def perturbed_six_node() -> list[list[float]]:
    """Fig. 3(a) with each weight multiplied by a distinct 1 + k * 1e-9."""
    return [[e[0], e[1], (e[2] if len(e) == 3 else 1.0) * (1 + (k + 1) * 1e-9)] for k, e in enumerate(SIX_EDGES)]


def test_weight_tolerance_restores_the_symmetry_of_perturbed_weights(client):
    exact = analyse(client, {"num_nodes": 6, "edges": perturbed_six_node()})
    assert exact.symmetry.group_order == "1" and exact.num_weight_classes == 9
    tolerant = analyse(client, {"num_nodes": 6, "edges": perturbed_six_node(), "weight_tolerance": 1e-6})
    assert tolerant.symmetry.group_order == "4"  # Fig. 3(a)'s group, as unperturbed
    assert tolerant.num_weight_classes == 2  # 0.8 and 1
    assert tolerant.clusters == [[0, 3], [1, 2, 4, 5]]
    # Spectra use the weights as given: the orbits are admissible only up to the perturbation.
    assert 0 < tolerant.coupling_residual < 1e-7


def test_weight_tolerance_applies_to_given_clusters_and_generators(client):
    net = {"num_nodes": 6, "edges": perturbed_six_node()}
    s1 = {"kind": "clusters", "clusters": [[0], [1, 5], [2, 4], [3]]}
    (item,) = refused(client, net, pattern=s1)
    assert "not admissible" in item["msg"]
    assert analyse(client, {**net, "weight_tolerance": 1e-6}, pattern=s1).clusters == s1["clusters"]
    reflection = {"kind": "subgroup", "generators": [[0, 5, 4, 3, 2, 1]]}
    (item,) = refused(client, net, pattern=reflection)
    assert "not an automorphism" in item["msg"]
    a = analyse(client, {**net, "weight_tolerance": 1e-6}, pattern=reflection)
    assert a.clusters == s1["clusters"]
    # Beyond the tolerance the generator is still refused, and the message says so.
    (item,) = refused(client, {**net, "weight_tolerance": 1e-12}, pattern=reflection)
    assert "weight_tolerance" in item["msg"]


# ------------------------------------------------------------------------------- 4. generators as cycles

@pytest.mark.parametrize("edges, n", [(SIX_EDGES, 6), ([[i, (i + 1) % 10] for i in range(10)]
                                                     + [[i, i + 10] for i in range(10)], 20)])
def test_generators_round_trip_as_cycles(client, edges, n):
    a = analyse(client, {"num_nodes": n, "edges": edges})
    assert a.symmetry.generators and all(isinstance(c, list) for g in a.symmetry.generators for c in g)
    b = analyse(client, {"num_nodes": n, "edges": edges},
                pattern={"kind": "subgroup", "generators": a.symmetry.generators})
    assert b.pattern_kind == "subgroup" and b.clusters == a.clusters


def test_bad_cycles_are_refused_with_the_field(client):
    net = {"num_nodes": 6, "edges": SIX_EDGES}
    (item,) = refused(client, net, pattern={"kind": "subgroup", "generators": [[[0, 3], [3, 1]]]})
    assert item["loc"] == ["body", "pattern", "generators", 0, 1] and "appears twice" in item["msg"]
    (item,) = refused(client, net, pattern={"kind": "subgroup", "generators": [[[0, 1]]]})
    assert "not an automorphism" in item["msg"]


# ------------------------------------------------------------------------------------ 7. extreme numbers

@pytest.mark.parametrize("weights", [[1e308] * 9, [1.7e308] * 9, [1e-300, 1e300] * 4 + [1e300]])
def test_extreme_weights_are_a_422_naming_the_input(client, weights):
    edges = [[e[0], e[1], w] for e, w in zip(SIX_EDGES, weights)]
    (item,) = refused(client, {"num_nodes": 6, "edges": edges})
    assert item["loc"][:3] == ["body", "network", "edges"]
    assert "range" in item["msg"]
    (item,) = refused(client, {"adjacency": _dense(edges, 6)})
    assert item["loc"][:3] == ["body", "network", "adjacency"]


def test_a_degree_that_overflows_is_a_422(client):
    # Each weight is in range, but the hub's summed weight (its weighted degree) passes the bound.
    edges = [[0, k, 9e149] for k in range(1, 4)]
    (item,) = refused(client, {"num_nodes": 4, "edges": edges})
    assert item["loc"] == ["body", "network", "edges"] and "weighted degree of node 0" in item["msg"]
    # Parallel edges summed past the bound: the merged weight is named.
    (item,) = refused(client, {"num_nodes": 2, "edges": [[0, 1, 9e149], [0, 1, 9e149]], "parallel_edges": "sum"})
    assert item["loc"][:3] == ["body", "network", "edges"]


def test_thresholds_that_overflow_name_the_stability_or_epsilon(client):
    net = {"num_nodes": 6, "edges": SIX_EDGES}
    # sigma_c at the top of its range over an epsilon near the bottom of its own: sigma_c / eps = inf
    (item,) = refused(client, net, stability={"sigma_c": 1e12}, epsilon=1e-300)
    assert item["loc"] == ["body", "epsilon"] and "overflows" in item["msg"]
    # sigma_c = 1e308 (whose window, sigma_c / 0.3 for S1 with weights scaled by 0.1, overflowed) is now
    # outside sigma_c's own range: a 422 naming it and the range (issue 20).
    tenth = {"num_nodes": 6, "edges": [[e[0], e[1], (e[2] if len(e) == 3 else 1.0) / 10] for e in SIX_EDGES]}
    s1 = {"kind": "clusters", "clusters": [[0], [1, 5], [2, 4], [3]]}
    assert analyse(client, tenth, pattern=s1, stability={"sigma_c": 8.3}).epsilon_window is not None
    (item,) = refused(client, tenth, pattern=s1, stability={"sigma_c": 1e308})
    assert item["loc"] == ["body", "stability", "sigma_c"] and "(0, 1e+12]" in item["msg"]


@pytest.mark.parametrize("scale", [1e-100, 1e100])
def test_the_analysis_scales_with_the_weights(client, scale):
    # W -> cW scales every eigenvalue by c; with eps -> eps / c every eta scales by c (eqs. 12, 13): no
    # absolute floor may zero small eigenvalues, nor overflow large ones.
    s1 = {"kind": "clusters", "clusters": [[0], [1, 5], [2, 4], [3]]}
    base = analyse(client, {"num_nodes": 6, "edges": SIX_EDGES}, pattern=s1, stability={"sigma_c": 8.3}, epsilon=1)
    scaled_edges = [[e[0], e[1], (e[2] if len(e) == 3 else 1.0) * scale] for e in SIX_EDGES]
    a = analyse(client, {"num_nodes": 6, "edges": scaled_edges}, pattern=s1, stability={"sigma_c": 8.3},
                epsilon=1 / scale)
    assert a.clusters == base.clusters
    for x, y in zip(a.synchronous_eigenvalues, base.synchronous_eigenvalues):
        assert x == pytest.approx(y * scale, rel=1e-9, abs=1e-12 * scale)
    assert a.transverse_blocks[0].eigenvalues == pytest.approx([v * scale for v in base.transverse_blocks[0].eigenvalues],
                                                               rel=1e-9)
    assert a.lambda_s2 == pytest.approx(base.lambda_s2 * scale, rel=1e-9)
    assert a.eta_induce == pytest.approx(base.eta_induce * scale, rel=1e-9)
    assert a.eta_control == pytest.approx(8.3 * scale, rel=1e-9)
    assert math.isfinite(a.coupling_residual)


def _dense(edges, n):
    m = [[0.0] * n for _ in range(n)]
    for i, j, w in edges:
        m[i][j] = m[j][i] = w
    return m
