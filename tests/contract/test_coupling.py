"""Issue 17 items 1-2 through the live service: every request that takes a ``coupling`` takes a coupling
function H ({"h": {...}}) and a difference coupling G ({"g": {...}}) as well as Gamma."""
from __future__ import annotations

import pytest

LORENZ_XY = [[0, 0, 0], [1, 0, 0], [0, 0, 0]]
S1 = [[0], [1, 5], [2, 4], [3]]


def test_msf_of_gamma_as_expression_equals_the_matrix_and_tanh_is_weaker(api):
    a = api.msf({"name": "lorenz"}, LORENZ_XY, sigma_range=(0, 20), num_points=11, t_transient=50, t_measure=200)
    b = api.msf({"name": "lorenz"}, {"h": {"y": "x"}}, sigma_range=(0, 20), num_points=11, t_transient=50,
                t_measure=200)
    assert b.exponent == pytest.approx(a.exponent, rel=1e-9, abs=1e-12)
    t = api.msf({"name": "lorenz"}, {"h": {"y": "4*tanh(x/4)"}}, sigma_range=(0, 20), num_points=11,
                t_transient=50, t_measure=200)
    assert t.sigma_c > a.sigma_c + 3  # sech^2 <= 1 (tests/engine/test_coupling.py checks the curve itself)


def test_h_sweep_runs_as_a_job_like_the_matrix(api, six_node):
    kw = dict(network=six_node, pattern=S1, model={"name": "lorenz"}, epsilon=1.0, control=0.0,
              sweep=("eta", [0.0, 4.0, 8.0]), t_transient=10.0, t_measure=20.0, seed=3)

    def points(coupling):
        job = api.simulate(coupling=coupling, **kw)
        events = list(job.events(timeout=600))
        assert events[-1].type == "end" and events[-1].data.status == "succeeded", events[-3:]
        return sorted((ev.data for ev in events if ev.type == "point"), key=lambda p: p.value)

    pa, pb = points(LORENZ_XY), points({"h": {"y": "x"}})
    assert len(pa) == len(pb) == 3
    for x, y in zip(pa, pb):
        assert y.cluster_errors == pytest.approx(x.cluster_errors, rel=1e-9, abs=1e-12)


def test_g_sweep_predictions_are_null_with_the_reason_and_the_trajectory_is_given(api, six_node):
    job = api.simulate(network=six_node, pattern=S1, model={"name": "lorenz"}, coupling={"g": {"y": "sin(x_d)"}},
                       epsilon=1.0, control=0.0, sweep=("eta", [0.0, 6.0, 12.0]), t_transient=10.0,
                       t_measure=20.0, seed=1, stability={"sigma_c": 8.2})
    r = job.result(timeout=600)
    p = r.predicted
    assert p.eta_induce is None and p.eta_control is None
    assert "DG" in p.reasons["eta_induce"]
    assert p.trajectory is not None


def test_thresholds_with_g_give_the_trajectory_and_null_paper_with_the_reason(api, six_node):
    r = api.thresholds(six_node, {"name": "lorenz"}, {"g": {"y": "sin(x_d)"}}, 1.0, pattern=S1, eta_max=12.0,
                       t_transient=20, t_measure=60, seeds=[0, 1])
    assert r.paper.sigma_c is not None  # the MSF of global synchronisation, Gamma = DG(0)
    assert r.paper.eta_induce is None and r.paper.eta_control is None
    assert "DG" in r.paper.reasons["eta_control"]
    assert r.eta_control is not None and 0 < r.eta_control < 12.0
