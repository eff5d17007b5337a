"""Submission limits by cost (issue 10, "one cost model"; issue 11 items 4-6), through the live service.

Every request goes over HTTP to ``live_service`` (real uvicorn, Redis and worker processes). A refusal is a
422 at submission naming the field and the setting that raises it; what passes runs as a job that never
fails on a limit later.
"""
from __future__ import annotations

import httpx
import pytest
from svc_helpers import read_events

SIX_EDGES = [[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 0], [0, 3, 0.8], [1, 5], [2, 4]]  # Fig. 3(a)
S1 = [[0], [1, 5], [2, 4], [3]]
LORENZ = {"name": "lorenz"}
X_TO_Y = [[0, 0, 0], [1, 0, 0], [0, 0, 0]]
X_TO_X = [[1, 0, 0], [0, 0, 0], [0, 0, 0]]


@pytest.fixture(scope="module")
def client(live_service):
    with httpx.Client(base_url=live_service, timeout=120) as c:
        yield c


def _refused(r, loc, setting):
    assert r.status_code == 422, r.text
    d = r.json()["detail"][0]
    assert d["loc"] == loc, d
    assert setting in d["msg"], d
    return d["msg"]


def _sim(**kw):
    return {"network": {"num_nodes": 6, "edges": SIX_EDGES}, "pattern": {"kind": "clusters", "clusters": S1},
            "model": LORENZ, "coupling": X_TO_Y, "epsilon": 0.3, **kw}


def _rings(num_rings: int, ring: int):
    """num_rings rings of ``ring`` nodes; ring u's node t links to ring u+1's node t (a ladder of rings)."""
    edges = []
    for u in range(num_rings):
        for t in range(ring):
            edges.append([u * ring + t, u * ring + (t + 1) % ring])
            if u + 1 < num_rings:
                edges.append([u * ring + t, (u + 1) * ring + t])
    return {"num_nodes": num_rings * ring, "edges": edges}


def test_a_1000_value_sweep_to_4e4_is_refused_at_submission(client):
    # Issue 10: accepted before (7.2e10 node-steps on Nepal against a 2e9 limit, about 31 min on two workers)
    # because the limit assumed dt = 0.01. The engine's step rule at eta = 4e4, eps = 0.3 gives
    # dt = 2/(0.3 (2*3 + 4e4)) = 1.7e-4 here.
    values = [40.0 * k for k in range(1, 1001)]
    r = client.post("/v1/simulations", json=_sim(sweep={"parameter": "eta", "values": values}))
    msg = _refused(r, ["body", "sweep", "values"], "MAX_SIM_NODE_STEPS")
    assert "1.67e-04" in msg or "0.000167" in msg, msg


def test_what_the_engine_would_refuse_later_is_refused_now(client):
    # Issue 10: eta = 1e300 got a 202, then a failed job "needs 9000...(300 digits) steps". It is now out of
    # eta's range (issue 20); the top of the range still costs too many steps of the step rule.
    r = client.post("/v1/simulations", json=_sim(control={"eta": 1e300}))
    _refused(r, ["body", "control", "eta"], "[0, 1e+12]")
    r = client.post("/v1/simulations", json=_sim(control={"eta": 1e12}))
    _refused(r, ["body", "control", "eta"], "MAX_STEPS")
    r = client.post("/v1/simulations", json=_sim(epsilon=1e12, control={"eta": 1.0}))
    _refused(r, ["body", "control", "eta"], "MAX_STEPS")
    # weights: the same rule through d_max (1e140 is inside engine.network.WEIGHT_RANGE, so the step decides)
    heavy = {"num_nodes": 6, "edges": [[a, b, 1e140] for a, b, *_ in SIX_EDGES]}
    r = client.post("/v1/simulations", json=_sim(network=heavy, control={"eta": 1.0}))
    _refused(r, ["body", "control", "eta"], "MAX_STEPS")
    # beyond the weight range the network itself is refused, naming the first edge
    heavier = {"num_nodes": 6, "edges": [[a, b, 1e290] for a, b, *_ in SIX_EDGES]}
    r = client.post("/v1/simulations", json=_sim(network=heavier, control={"eta": 1.0}))
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "network", "edges", 0], r.text
    # samples are counted with the step the engine will take
    r = client.post("/v1/simulations", json=_sim(t_transient=0, t_measure=5000, sample_every=0.01))
    _refused(r, ["body", "sample_every"], "MAX_SAMPLES")


def test_size_is_limited_by_cost_not_by_node_count(client):
    # 5000 nodes (beyond the former MAX_SIM_NODES = 2000): a short run is cheap and runs as a job ...
    net = _rings(250, 20)
    pattern = {"kind": "clusters", "clusters": [list(range(u * 20, (u + 1) * 20)) for u in range(250)]}
    r = client.post("/v1/simulations", json={"network": net, "pattern": pattern, "model": LORENZ, "coupling": X_TO_Y,
                                             "epsilon": 0.3, "control": {"eta": 5.0}, "t_transient": 0.0,
                                             "t_measure": 1.0})
    assert r.status_code == 202, r.text
    events = read_events(str(client.base_url), r.json()["id"], timeout=120)
    assert events[-1].data["status"] == "succeeded", events[-5:]
    # ... and a long sweep on it is refused by its estimated time: 5250 units x 5.1e5 steps x 6 values
    # = 1.6e10 node-steps (within MAX_SIM_NODE_STEPS), about 720 s of one core (beyond MAX_JOB_SECONDS)
    r = client.post("/v1/simulations", json={"network": net, "pattern": pattern, "model": LORENZ, "coupling": X_TO_Y,
                                             "epsilon": 0.3, "t_transient": 100.0, "t_measure": 5000.0,
                                             "sweep": {"parameter": "eta", "values": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]}})
    msg = _refused(r, ["body", "t_measure"], "MAX_JOB_SECONDS")
    assert "5250 nodes and controllers" in msg, msg


def test_the_rossler_msf_of_61_points_over_2200_time_units_is_accepted(client):
    # Issue 11 item 6: refused before by MAX_MSF_TIME (61 x 2200 > 1e5), about 0.05 s of kernel time.
    r = client.post("/v1/msf", json={"model": {"name": "rossler"}, "coupling": X_TO_X, "num_points": 61,
                                     "sigma_range": [0, 6], "t_transient": 200, "t_measure": 2000})
    assert r.status_code == 200, r.text
    lo, hi = r.json()["stable_intervals"][0]
    assert lo == pytest.approx(0.19, abs=0.05) and hi == pytest.approx(4.61, abs=0.1)  # Barahona-Pecora's
    r = client.post("/v1/msf", json={"model": {"name": "rossler"}, "coupling": X_TO_X, "num_points": 2000,
                                     "t_transient": 0, "t_measure": 100000})
    _refused(r, ["body", "t_measure"], "MAX_MSF_SECONDS")


def test_seeds_stream_per_seed_and_thresholds_come_as_median_and_spread(client):
    r = client.post("/v1/simulations", json=_sim(epsilon=1.0, sweep={"parameter": "eta", "values": [0.0, 4.0, 12.0]},
                                                 seeds=[4, 5, 6], t_transient=20, t_measure=20))
    assert r.status_code == 202, r.text
    events = read_events(str(client.base_url), r.json()["id"], timeout=120)
    assert events[-1].data["status"] == "succeeded", events[-5:]
    points = [e.data for e in events if e.event == "point"]
    assert sorted((p["seed"], p["index"]) for p in points) == [(s, i) for s in (4, 5, 6) for i in range(3)]
    m = next(e.data for e in events if e.event == "result")["measured"]
    assert m["seeds"] == [4, 5, 6] and [b["seed"] for b in m["by_seed"]] == [4, 5, 6]
    controls = sorted(b["eta_control"] for b in m["by_seed"])
    assert m["eta_control"] == controls[1] and m["spread"]["eta_control"] == [controls[0], controls[2]]
    assert m["relative_tolerance"] == 0.005 and m["tolerance"] > 0
    # points carry the attractor scale the tolerance is a fraction of
    assert all(p["scale"] > 1 for p in points)  # Lorenz x spans +-20


def test_seeds_are_checked_at_submission(client):
    sweep = {"parameter": "eta", "values": [1.0]}
    r = client.post("/v1/simulations", json=_sim(sweep=sweep, seed=1, seeds=[1, 2]))
    assert r.status_code == 422 and "not both" in r.text
    r = client.post("/v1/simulations", json=_sim(sweep=sweep, seeds=list(range(17))))
    _refused(r, ["body", "seeds"], "MAX_SEEDS")


def test_a_diverged_value_is_a_point_and_the_job_succeeds(client):
    """Issue 11 item 4: Rossler (0.2, 0.2, 9), x->x, S1, eps = 0.1: controlled for eta = 10, 20, 30, diverged
    at 45 and 50; before, the job failed after its first points and the bounded interval went unseen."""
    r = client.post("/v1/simulations", json=_sim(model={"name": "rossler"}, coupling=X_TO_X, epsilon=0.1,
                                                 sweep={"parameter": "eta", "values": [10.0, 20.0, 30.0, 45.0, 50.0]},
                                                 tolerance=0.05))
    assert r.status_code == 202, r.text
    events = read_events(str(client.base_url), r.json()["id"], timeout=120)
    assert events[-1].data["status"] == "succeeded", events[-5:]
    points = {p["value"]: p for p in (e.data for e in events if e.event == "point")}
    for v in (10.0, 20.0, 30.0):
        assert not points[v]["diverged"] and max(points[v]["controller_errors"]) < 0.05, points[v]
    for v in (45.0, 50.0):
        p = points[v]
        assert p["diverged"] and p["cluster_errors"] is None and p["controller_errors"] is None and p["reason"]
    m = next(e.data for e in events if e.event == "result")["measured"]
    assert m["diverged"] == [45.0, 50.0] and m["tolerance"] == 0.05 and m["relative_tolerance"] is None
    assert m["by_seed"][0]["control_intervals"] == [[10.0, 30.0]]


def _design(net, **kw):
    return {"network": net, "model": LORENZ, "coupling": X_TO_Y, "epsilon": 1.0, "eta_max": 50.0,
            "stability": {"sigma_c": 8.3}, **kw}


def test_the_fewest_controllers_search_is_priced(client):
    # A ladder of 2K rings: ring u and ring 2K-1-u form one orbit, and neighbouring orbits are linked by a
    # matching (neither empty nor uniform): all K clusters are intertwined, one group of K clusters with
    # K (2r - 1) transverse modes (engine.cost.design_work). K = 13, r = 10: 169 greedy trials x 80 solves x
    # 247^3 = 2e11 units, over MAX_DESIGN_WORK (1e11). K = 4, r = 5: 15 subsets x 80 x 36^3 = 6e7, searched.
    big = client.post("/v1/control-designs", json=_design(_rings(26, 10)))
    msg = _refused(big, ["body", "pattern"], "MAX_DESIGN_WORK")
    assert "the largest of 13 clusters" in msg
    small = client.post("/v1/control-designs", json=_design(_rings(8, 5)))
    assert small.status_code == 200, small.text
    d = small.json()
    assert d["num_groups"] == 1 and d["groups"][0]["clusters"] == [0, 1, 2, 3] and d["exact"] is True
    assert "verification" not in d["reasons"]
    # the design is given; its verification sweep, which POST /v1/simulations would refuse, says so now
    long = client.post("/v1/control-designs", json=_design(_rings(8, 5), t_measure=1e8)).json()
    assert long["pinned"] == d["pinned"] and "MAX_STEPS" in long["reasons"]["verification"]
    refused = client.post("/v1/simulations", json=long["verification"])
    assert refused.status_code == 422 and "MAX_STEPS" in refused.text
    ok = client.post("/v1/simulations", json=d["verification"])  # as the answer gives it, nulls included
    assert ok.status_code == 202, ok.text
    client.delete(f"/v1/simulations/{ok.json()['id']}")
