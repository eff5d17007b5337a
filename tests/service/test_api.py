"""The HTTP API over a real uvicorn (``live_service``: real ``python -m service``, embedded Redis, 2 workers).

Expected numbers cite the paper: the 6-node network of Fig. 3(a) with S1 = {1},{2,6},{3,5},{4} has B
eigenvalues (-3, -5), eta_induce = 5.3 and eta_control = 8.3 at eps = 1, sigma_c = 8.3 (docs/paper-notes.md, reference numbers, eqs.
12-13, 29); the Nepal grid has |Aut| = 86400 (Sec. IV.B, docs/paper-notes.md erratum 6).
"""
from __future__ import annotations

import json
from itertools import combinations

import httpx
import pytest
from syncpin import wire

SIX_EDGES = [[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 0], [0, 3, 0.8], [1, 5], [2, 4]]
S1 = [[0], [1, 5], [2, 4], [3]]


def nepal_edges() -> list[list[int]]:
    v1, v2, v3 = range(0, 5), range(5, 8), range(8, 13)
    edges = set()
    for g in (v1, v2, v3):
        edges.update(combinations(g, 2))
    edges.update((a, b) for a in v2 for b in list(v1) + list(v3))
    edges.update((a, 13) for a in list(v2) + list(v3))
    edges.add((13, 14))
    return [list(e) for e in sorted(edges)]


@pytest.fixture(scope="module")
def client(live_service):
    with httpx.Client(base_url=live_service, timeout=60) as c:
        yield c


def test_health_and_ready(client):
    assert client.get("/healthz").json()["status"] == "ok"
    r = client.get("/readyz")
    assert r.status_code == 200
    # live_service runs the embedded Redis: its supervised redis-server is a check of its own
    assert r.json()["checks"] == {"redis_server": "ok", "redis": "ok", "pool": "ok"}


def test_models_lists_builtins_with_defaults(client):
    r = client.get("/v1/models")
    assert r.status_code == 200
    models = {m["name"]: m for m in wire.ModelsResponse.model_validate(r.json()).model_dump()["models"]}
    assert {"lorenz", "rossler", "hindmarsh_rose", "chua", "logistic"} <= set(models)
    lorenz = {p["name"]: p["default"] for p in models["lorenz"]["params"]}
    assert lorenz == pytest.approx({"sigma": 10, "rho": 35, "beta": 8 / 3})  # syncpin.wire defaults
    assert models["logistic"]["discrete"] is True
    # the phase and grid models: their angle is periodic and they couple through sin of its difference
    assert models["swing"]["state"] == ["theta", "omega"] and models["swing"]["periodic"] == ["theta"]
    assert {p["name"]: p["default"] for p in models["swing"]["params"]} == {"M": 1.0, "D": 1.0, "P": 0.0}
    assert models["swing"]["default_coupling"] == {"g": {"omega": "sin(theta_d)"}}
    assert models["kuramoto"]["default_coupling"] == {"g": {"theta": "sin(theta_d)"}}
    assert models["lorenz"]["periodic"] == [] and models["lorenz"]["default_coupling"] is None


def test_analysis_six_node_s1(client):
    body = {"network": {"num_nodes": 6, "edges": SIX_EDGES}, "pattern": {"kind": "clusters", "clusters": S1},
            "stability": {"sigma_c": 8.3}, "epsilon": 1}
    r = client.post("/v1/analyses", json=body)
    assert r.status_code == 200, r.text
    a = wire.Analysis.model_validate(r.json())
    assert a.clusters == S1
    eig = sorted(e for b in a.transverse_blocks for e in b.eigenvalues)
    assert eig == pytest.approx([-5, -3], abs=1e-9)  # docs/paper-notes.md, reference numbers, S1: B eigenvalues (-3, -5)
    assert a.eta_induce == pytest.approx(5.3, abs=0.01)  # eq. (12): sigma_c/(eps*3) - ... = 5.3
    assert a.eta_control == pytest.approx(8.3, abs=0.01)  # eq. (13)
    assert a.synchronous_eigenvalues == sorted(a.synchronous_eigenvalues, reverse=True)


def test_analysis_without_thresholds_is_null_with_reason(client):
    r = client.post("/v1/analyses", json={"network": {"num_nodes": 6, "edges": SIX_EDGES}})
    assert r.status_code == 200
    a = r.json()
    assert a["eta_induce"] is None and a["eta_control"] is None
    assert a["pattern_kind"] == "orbits"


def test_analysis_nepal_group_order_exact_string(client):
    r = client.post("/v1/analyses", json={"network": {"num_nodes": 15, "edges": nepal_edges()}})
    assert r.status_code == 200
    assert r.json()["symmetry"]["group_order"] == "86400"  # Sec. IV.B


def test_adjacency_form_equals_edge_form(client):
    n = 6
    adj = [[0.0] * n for _ in range(n)]
    for e in SIX_EDGES:
        w = e[2] if len(e) == 3 else 1.0
        adj[e[0]][e[1]] = adj[e[1]][e[0]] = w
    a1 = client.post("/v1/analyses", json={"network": {"adjacency": adj}}).json()
    a2 = client.post("/v1/analyses", json={"network": {"num_nodes": 6, "edges": SIX_EDGES}}).json()
    assert a1["clusters"] == a2["clusters"]
    assert sum(a1["control_matrix"], []) == pytest.approx(sum(a2["control_matrix"], []))


def test_msf_small(client):
    body = {"model": {"name": "lorenz"}, "coupling": [[0, 0, 0], [1, 0, 0], [0, 0, 0]],
            "sigma_range": [0, 20], "num_points": 9, "t_transient": 20, "t_measure": 100}
    r = client.post("/v1/msf", json=body)
    assert r.status_code == 200, r.text
    m = wire.MSFResult.model_validate(r.json())
    assert len(m.sigma) == len(m.exponent) == len(m.stderr) >= 9
    assert m.exponent[0] > 0  # sigma = 0: the chaotic Lorenz node itself (largest Lyapunov exponent > 0)


# ------------------------------------------------------------------------------------------- errors

def _detail(r) -> list[dict]:
    assert r.status_code == 422, r.text
    return r.json()["detail"]


def test_422_names_the_field_for_engine_errors(client):
    # Not admissible: {0, 1} receive different weight from the rest (syncpin.wire "clusters").
    body = {"network": {"num_nodes": 6, "edges": SIX_EDGES}, "pattern": {"kind": "clusters",
                                                                        "clusters": [[0, 1], [2, 3, 4, 5]]}}
    d = _detail(client.post("/v1/analyses", json=body))
    assert d[0]["loc"][:3] == ["body", "pattern", "clusters"]
    assert d[0]["msg"]


def test_422_for_non_automorphism_generator(client):
    body = {"network": {"num_nodes": 6, "edges": SIX_EDGES},
            "pattern": {"kind": "subgroup", "generators": [[1, 0, 2, 3, 4, 5]]}}
    d = _detail(client.post("/v1/analyses", json=body))
    assert d[0]["loc"][:3] == ["body", "pattern", "generators"]


@pytest.mark.parametrize("bad, where", [
    ({"network": {"num_nodes": 2, "edges": [[0, 1, float("inf")]]}}, None),
    ({"network": {"num_nodes": 2, "edges": [[0, 1, "1"]]}}, ["body", "network", "edges", 0, 2]),
    ({"network": {"num_nodes": True, "edges": [[0, 1]]}}, ["body", "network", "num_nodes"]),
    ({"network": {"num_nodes": 2, "edges": [[0, 1]]}, "epsilon": -1}, ["body", "epsilon"]),
    ({"network": {"num_nodes": 2, "edges": [[0, 1]]}, "surprise": 1}, ["body", "surprise"]),
    ({"network": {"num_nodes": 2, "edges": [[0, 1]]}, "pattern": {"kind": "nope"}}, ["body", "pattern"]),
])
def test_422_strict_parsing(client, bad, where):
    raw = json.dumps(bad).replace("Infinity", "1e999")
    d = _detail(client.post("/v1/analyses", content=raw, headers={"content-type": "application/json"}))
    if where is not None:
        assert d[0]["loc"] == where
    assert all("input" not in item for item in d)


def test_422_does_not_echo_large_inputs(client):
    edges = [[i, i + 1] for i in range(5000)] + [[0, "x" * 10_000]]
    r = client.post("/v1/analyses", json={"network": {"num_nodes": 5001, "edges": edges}})
    d = _detail(r)
    assert len(r.content) < 5000
    assert d[0]["loc"][:4] == ["body", "network", "edges", 5000]


def test_limits_from_settings(client):
    body = {"network": {"num_nodes": 6, "edges": SIX_EDGES}, "model": {"name": "lorenz"},
            "coupling": [[0, 0, 0], [1, 0, 0], [0, 0, 0]], "epsilon": 1,
            "sweep": {"parameter": "eta", "values": [float(i) for i in range(5000)]}}
    d = _detail(client.post("/v1/simulations", json=body))
    assert d[0]["loc"] == ["body", "sweep", "values"] and "limit" in d[0]["msg"]
    body.pop("sweep")
    body["t_measure"] = 1e9
    d = _detail(client.post("/v1/simulations", json=body))
    assert d[0]["loc"] == ["body", "t_measure"] and "limit" in d[0]["msg"]


def test_body_size_limit_413(client):
    r = client.post("/v1/analyses", content=b"{" + b" " * (17 * 1024 * 1024) + b"}",
                    headers={"content-type": "application/json"})
    assert r.status_code == 413


def test_invalid_json_is_422(client):
    r = client.post("/v1/analyses", content=b"{not json", headers={"content-type": "application/json"})
    assert _detail(r)


@pytest.mark.parametrize("job_id", ["0" * 32, "nope", "x" * 200])
def test_unknown_job_is_404(client, job_id):
    assert client.get(f"/v1/simulations/{job_id}").status_code == 404
    assert client.delete(f"/v1/simulations/{job_id}").status_code == 404
    assert client.get(f"/v1/simulations/{job_id}/events").status_code == 404


def test_metrics_exposes_queue_jobs_workers_latency(client):
    client.get("/healthz")
    text = client.get("/metrics").text
    for name in ("syncpin_request_seconds_bucket", "syncpin_queue_depth", 'syncpin_jobs{state="queued"}',
                 "syncpin_worker_heartbeat_age_seconds", "syncpin_workers_alive"):
        assert name in text, name
    alive = [l for l in text.splitlines() if l.startswith("syncpin_workers_alive ")]
    assert float(alive[0].split()[1]) >= 2  # the two local workers of live_service


def test_openapi_yaml_is_committed_and_current():
    from pathlib import Path

    from service.openapi import render

    committed = (Path(__file__).resolve().parents[2] / "openapi.yaml").read_text()
    assert committed == render(), "openapi.yaml drifted from the app: run `make openapi` and commit it"


def test_large_analysis_sends_the_control_network_as_links(client):
    # A path of 2101 nodes: 1051 reflection clusters, beyond the dense control-matrix limit (1000).
    n = 2101
    r = client.post("/v1/analyses", json={"network": {"num_nodes": n, "edges": [[k, k + 1] for k in range(n - 1)]}})
    assert r.status_code == 200, r.text
    a = r.json()
    assert len(a["clusters"]) == 1051 and a["control_matrix"] is None
    # Eq. (2): cluster {k, n-1-k} gets weight 1 from each neighbouring pair; the middle node gets 2 from
    # its pair: 2 * 1050 directed links.
    links = {(l, m): c for l, m, c in a["control_links"]}
    assert len(links) == 2100 and links[(1050, 1049)] == 2.0 and links[(1049, 1050)] == 1.0


def test_exact_group_order_beyond_the_int_to_str_limit(client):
    # A star with 2000 leaves: |Aut| = 2000!, 5736 decimal digits (Python's str(int) stops at 4300).
    import math
    import sys

    n = 2001
    r = client.post("/v1/analyses", json={"network": {"num_nodes": n, "edges": [[0, k] for k in range(1, n)]}})
    assert r.status_code == 200, r.text
    order = r.json()["symmetry"]["group_order"]
    assert len(order) == 5736
    old = sys.get_int_max_str_digits()
    sys.set_int_max_str_digits(0)
    try:
        assert int(order) == math.factorial(2000)
    finally:
        sys.set_int_max_str_digits(old)


def test_a_run_longer_than_the_engine_allows_is_refused_at_submission(client):
    # (20 + 200000) / 0.01 = 20 002 000 RK4 steps, over the engine's limit of 2e7: a 422 naming the field
    # now, not a job that fails on the worker later.
    body = {"network": {"num_nodes": 6, "edges": SIX_EDGES}, "pattern": {"kind": "clusters", "clusters": S1},
            "model": {"name": "lorenz"}, "coupling": [[0, 0, 0], [1, 0, 0], [0, 0, 0]], "epsilon": 1,
            "sweep": {"parameter": "eta", "values": [0.0, 1.0]}, "t_transient": 20, "t_measure": 200000.0}
    r = client.post("/v1/simulations", json=body)
    assert r.status_code == 422, r.text
    assert "t_measure" in json.dumps(r.json()["detail"])
