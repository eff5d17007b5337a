"""Node attributes through the live service (issue 17, items 3 and 5): ``network.node_classes`` and
``network.node_params`` colour the symmetry, and every bad attribute is a 422 naming the field.

Expected numbers: the 6-node network of Fig. 3(a) has |Aut| = 4 with node 0 (paper's 1) in the orbit {0, 3}
(paper, Sec. IV.A), so with node 0 in a class of its own the group is its stabiliser, of order 4 / 2 = 2,
whose orbits are the pattern S1 (orbit-stabiliser theorem)."""
from __future__ import annotations

import time

import httpx
import pytest

SIX = {"num_nodes": 6, "edges": [[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 0], [0, 3, 0.8], [1, 5], [2, 4]]}
S1 = [[0], [1, 5], [2, 4], [3]]
S3 = [[0, 3], [1, 4], [2, 5]]
LORENZ = {"name": "lorenz"}
GAMMA = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]


@pytest.fixture(scope="module")
def client(live_service):
    with httpx.Client(base_url=live_service, timeout=120) as c:
        yield c


def refused(client, path: str, body: dict) -> list:
    r = client.post(path, json=body)
    assert r.status_code == 422, r.text[:500]
    return r.json()["detail"]


def test_node_0_in_its_own_class_leaves_its_stabiliser(client):
    plain = client.post("/v1/analyses", json={"network": SIX})
    assert plain.status_code == 200 and plain.json()["symmetry"]["group_order"] == "4"
    r = client.post("/v1/analyses", json={"network": {**SIX, "node_classes": ["slack"] + ["bus"] * 5}})
    assert r.status_code == 200, r.text
    assert r.json()["symmetry"]["group_order"] == "2"
    assert r.json()["clusters"] == S1


def test_per_node_parameters_null_the_msf_predictions_with_a_reason(client):
    body = {"network": {**SIX, "node_params": {"rho": [28, 30, 30, 28, 30, 30]}}, "stability": {"sigma_c": 8.3},
            "epsilon": 1.0}
    a = client.post("/v1/analyses", json=body).json()
    assert a["eta_induce"] is None and a["eta_control"] is None
    assert "identical nodes" in a["reasons"]["eta_control"]
    same = client.post("/v1/analyses", json={**body, "network": {**SIX, "node_classes": [0] * 6}}).json()
    assert same["eta_control"] == pytest.approx(8.3)  # one class: identical nodes, eq. (13)


@pytest.mark.parametrize("network,loc", [
    ({"node_params": {"P": [1.0] * 5}}, ["body", "network", "node_params", "P"]),
    ({"node_classes": ["a"] * 7}, ["body", "network", "node_classes"]),
    ({"node_classes": ["a"] * 5 + [True]}, ["body", "network", "node_classes", 5]),
    ({"node_classes": ["a"] * 5 + [1.5]}, ["body", "network", "node_classes", 5]),
    ({"node_params": {"P": [1.0] * 5 + [1e300]}}, ["body", "network", "node_params", "P", 5]),
    ({"node_params": {"P": [1.0] * 5 + ["x"]}}, ["body", "network", "node_params", "P", 5]),
    ({"node_params": {f"p{k}": [1.0] * 6 for k in range(17)}}, ["body", "network", "node_params"]),
])
def test_bad_attributes_are_422s_naming_the_field(client, network, loc):
    detail = refused(client, "/v1/analyses", {"network": {**SIX, **network}})
    assert any(d["loc"][:len(loc)] == loc for d in detail), detail


def test_the_node_params_limit_names_its_setting(client):
    detail = refused(client, "/v1/analyses", {"network": {**SIX, "node_params": {f"p{k}": [1.0] * 6
                                                                                 for k in range(17)}}})
    assert any("MAX_NODE_PARAMS" in d["msg"] for d in detail), detail


def test_non_finite_values_are_refused_on_the_wire(client):
    raw = ('{"network": {"num_nodes": 6, "edges": [[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 0]], '
           '"node_params": {"P": [1, 1, 1, 1, 1, NaN]}}}')
    r = client.post("/v1/analyses", content=raw, headers={"content-type": "application/json"})
    assert r.status_code == 422
    assert any(d["loc"][:4] == ["body", "network", "node_params", "P"] for d in r.json()["detail"])


def test_a_given_pattern_that_mixes_classes_is_a_422_naming_the_cluster(client):
    network = {**SIX, "node_params": {"rho": [28, 28, 28, 28, 30, 30]}}
    detail = refused(client, "/v1/analyses", {"network": network, "pattern": {"kind": "clusters", "clusters": S3}})
    assert detail[0]["loc"] == ["body", "pattern", "clusters", 1], detail
    assert "rho" in detail[0]["msg"]
    detail = refused(client, "/v1/analyses", {"network": network, "pattern": {"kind": "subgroup",
                                                                              "generators": [S3]}})
    assert detail[0]["loc"] == ["body", "pattern", "generators", 0], detail


@pytest.mark.parametrize("path,extra", [
    ("/v1/simulations", {"epsilon": 1.0, "control": {"eta": 5.0}, "t_transient": 1.0, "t_measure": 1.0}),
    ("/v1/thresholds", {"epsilon": 1.0, "stability": {"sigma_c": 8.3}, "eta_max": 10.0, "t_transient": 1.0,
                        "t_measure": 2.0}),
])
def test_a_node_param_that_is_not_a_model_parameter_is_a_422(client, path, extra):
    body = {"network": {**SIX, "node_params": {"P": [1.0] * 6}}, "model": LORENZ, "coupling": GAMMA, **extra}
    detail = refused(client, path, body)
    assert detail[0]["loc"] == ["body", "network", "node_params", "P"], detail
    assert "not a parameter of the model 'lorenz'" in detail[0]["msg"]


def test_a_simulation_with_per_node_parameters_runs(client):
    body = {"network": {**SIX, "node_params": {"rho": [28, 40, 40, 28, 40, 40]}}, "model": LORENZ,
            "coupling": GAMMA, "epsilon": 1.0, "control": {"eta": 40.0}, "t_transient": 10.0, "t_measure": 5.0}
    r = client.post("/v1/simulations", json=body)
    assert r.status_code == 202, r.text
    job = r.json()["id"]
    for _ in range(600):
        s = client.get(f"/v1/simulations/{job}").json()
        if s["status"] in ("succeeded", "failed", "cancelled"):
            break
        time.sleep(0.2)
    assert s["status"] == "succeeded", s
    assert max(s["result"]["final_controller_errors"]) < 1e-3  # controllers run their cluster's rho


def test_thresholds_with_per_node_parameters_predict_by_trajectory_only(client):
    body = {"network": {**SIX, "node_params": {"rho": [28, 30, 30, 28, 30, 30]}}, "model": LORENZ,
            "coupling": GAMMA, "epsilon": 1.0, "stability": {"sigma_c": 8.3}, "t_transient": 5.0,
            "t_measure": 20.0, "seeds": [0]}
    detail = refused(client, "/v1/thresholds", body)  # the default eta_max reads eq. (13), which is null here
    assert detail[0]["loc"] == ["body", "eta_max"] and "identical nodes" in detail[0]["msg"], detail
    r = client.post("/v1/thresholds", json={**body, "eta_max": 12.0})
    assert r.status_code == 200, r.text[:500]
    out = r.json()
    assert out["paper"]["eta_control"] is None and "identical nodes" in out["paper"]["reasons"]["eta_control"]
    assert len(out["eta_grid"]) > 0 and out["control_exponent"]  # the trajectory exponents are the prediction
