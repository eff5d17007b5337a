"""The phase and grid models through the live service (real uvicorn, Redis and workers over HTTP): a swing
sweep on pandapower's IEEE 118-bus case with its own injections, the default coupling of a model, and the
422s of the new fields."""
from __future__ import annotations

import math

import httpx
import pytest
from svc_helpers import read_events
from syncpin import from_pandapower, wire

pn = pytest.importorskip("pandapower.networks")


@pytest.fixture(scope="module")
def client(live_service):
    with httpx.Client(base_url=live_service, timeout=120) as c:
        yield c


def test_swing_sweep_on_case118_runs_end_to_end(client, live_service):
    # Buses with their injections P (p.u. of sn_mva, the slack takes the balance) and the lines' susceptances:
    # eps = 1 is the lossless power flow at unit voltages (engine.models, the swing model). Every bus has its
    # own injection, so the orbit pattern is 118 single buses and the sweep measures how far each bus is
    # from its controller, the quotient's copy of it.
    grid = from_pandapower(pn.case118(), weight="susceptance", injections=True)
    body = {"network": grid.network, "model": {"name": "swing"}, "epsilon": 1.0,  # coupling: the default
            "sweep": {"parameter": "eta", "values": [0.0, 1.0, 4.0, 16.0]}, "t_transient": 10, "t_measure": 10}
    r = client.post("/v1/simulations", json=body)
    assert r.status_code == 202, r.text
    events = read_events(live_service, r.json()["id"], timeout=600)
    assert events[-1].data == {"status": "succeeded"}, [e.data for e in events if e.event == "error"]
    points = sorted((wire.PointEvent.model_validate(e.data) for e in events if e.event == "point"),
                    key=lambda p: p.index)
    assert [p.value for p in points] == [0.0, 1.0, 4.0, 16.0]
    assert len(points[0].controller_errors) == 118 and not any(p.diverged for p in points)
    worst = [max(p.controller_errors) for p in points]
    assert all(math.isfinite(w) for w in worst)
    # pinning pulls every bus onto its controller: the largest controller error falls with eta
    assert worst[-1] < worst[0] / 10, worst
    # angles: the scale is a wrapped mean difference, at most pi/2 for phases spread over the circle
    assert all(0 < p.scale <= math.pi / 2 + 1e-9 for p in points)
    (result,) = [wire.ResultEvent.model_validate(e.data) for e in events if e.event == "result"]
    assert result.measured is not None


def test_a_model_without_a_default_coupling_needs_one(client):
    body = {"network": {"num_nodes": 3, "edges": [[0, 1], [1, 2]]}, "model": {"name": "lorenz"}, "epsilon": 1.0}
    r = client.post("/v1/simulations", json=body)
    assert r.status_code == 422, r.text
    (item,) = r.json()["detail"]
    assert item["loc"][-1] == "coupling" and "no default coupling" in item["msg"]


def test_a_periodic_component_must_be_a_state(client):
    model = {"name": "custom", "state": ["phi"], "params": {"w": 1.0}, "rhs": {"phi": "w"}, "periodic": ["w"]}
    body = {"network": {"num_nodes": 3, "edges": [[0, 1], [1, 2]]}, "model": model,
            "coupling": {"g": {"phi": "sin(phi_d)"}}, "epsilon": 1.0}
    r = client.post("/v1/simulations", json=body)
    assert r.status_code == 422, r.text
    (item,) = r.json()["detail"]
    assert item["loc"][-2:] == ["periodic", 0] or item["loc"][-1] == "periodic[0]", item
    assert "not a state variable" in item["msg"]
    # declared on a built-in (which declares its own): refused by the wire model
    r = client.post("/v1/simulations", json={**body, "model": {"name": "kuramoto", "periodic": ["theta"]}})
    assert r.status_code == 422 and "only for name='custom'" in r.text


def test_a_stability_model_takes_its_default_coupling(client):
    # {model} without coupling: the MSF of the model's default coupling (for swing, G = sin(theta_d): the MSF
    # of DG(0), omega driven by theta), which holds at global synchronisation only
    net = {"num_nodes": 4, "edges": [[0, 1], [1, 2], [2, 3], [3, 0]]}
    r = client.post("/v1/analyses", json={"network": net, "pattern": {"kind": "clusters", "clusters": [[0, 1, 2, 3]]},
                                          "stability": {"model": {"name": "swing"}}, "epsilon": 1.0})
    assert r.status_code == 200, r.text
    a = wire.Analysis.model_validate(r.json())
    assert a.eta_control is not None  # global synchronisation: eq. (13) applies
    r = client.post("/v1/msf", json={"model": {"name": "kuramoto"}, "num_points": 5, "t_transient": 1,
                                     "t_measure": 10})
    assert r.status_code == 200, r.text
    msf = wire.MSFResult.model_validate(r.json())
    # Kuramoto with sin coupling: DG(0) = 1 and DF = 0, so Lambda(sigma) = -sigma (up to its standard error)
    assert msf.exponent[-1] < 0 and msf.exponent[0] == pytest.approx(0.0, abs=1e-6)
