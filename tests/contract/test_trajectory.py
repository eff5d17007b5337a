"""Issue 11 item 2 and issue 19 through the live service: POST /v1/thresholds (trajectory-aware thresholds): the
cases that met their targets before (S1, Pecora's 11 nodes, Nepal at eps = 0.3) and issue 19's (Rossler S2,
Nepal at eps = 0.5)."""
import pytest

import syncpin.errors

from .conftest import window_rate

LORENZ_XY = [[0, 0, 0], [1, 0, 0], [0, 0, 0]]
X_TO_X = [[1, 0, 0], [0, 0, 0], [0, 0, 0]]
S1 = [[0], [1, 5], [2, 4], [3]]


def test_s1_thresholds_beside_the_paper(api, six_node):
    """6-node S1, Lorenz x -> y, eps = 1. Measured medians over seeds 0-5 (docs/reproduction.md): eta_induce 4.50,
    eta_control 8.65; the issue's target is +-0.5, and closer than eqs. (12)-(13)."""
    r = api.thresholds(six_node, {"name": "lorenz"}, LORENZ_XY, 1.0, pattern=S1, t_transient=50, t_measure=150,
                       seeds=[0, 1, 2, 3])
    assert r.paper.sigma_c == pytest.approx(8.16, abs=0.25)  # MSF of the same model and coupling (eq. 10)
    assert r.paper.eta_induce == pytest.approx(r.paper.sigma_c - 3, abs=1e-9)  # eq. (12), lambda_min = 3
    assert r.paper.eta_control == pytest.approx(r.paper.sigma_c, abs=1e-9)    # eq. (13)
    for t in (r, r.finite_time):  # the stability boundary, and what a run with transient 100 measures
        assert t.eta_induce == pytest.approx(4.5, abs=0.5)
        assert t.eta_control == pytest.approx(8.65, abs=0.5)
        assert abs(t.eta_induce - 4.5) < abs(r.paper.eta_induce - 4.5)
        assert t.eta_induce_error > 0 and t.eta_control_error > 0
    assert r.seeds == [0, 1, 2, 3] and len(r.quotient_lock_by_seed) == 4
    assert r.eta_control == pytest.approx(max(r.eta_control_exponents, r.eta_quotient_lock))
    assert r.eta_induce == pytest.approx(max(r.eta_induce_exponents, r.eta_burst_lock))
    # the window-averaged criterion for the default run: transient 100, measuring window 500, tolerance 0.005
    assert r.finite_time.run_measure == 500
    assert r.finite_time.decay_rate == pytest.approx(window_rate(100, 500, 0.005), rel=1e-6)
    assert [c.cluster for c in r.cluster_thresholds] == [1, 2]
    assert len(r.eta_grid) == len(r.induce_exponent) == len(r.control_exponent) == len(r.quotient_error)


def test_given_stability_and_bad_input(api, six_node):
    r = api.thresholds(six_node, {"name": "lorenz"}, LORENZ_XY, 1.0, pattern=S1, stability=8.3, eta_max=12.0,
                       t_transient=20, t_measure=60)
    assert r.paper.eta_induce == pytest.approx(5.3) and r.paper.sigma_c == pytest.approx(8.3)
    assert r.eta_grid[-1] == pytest.approx(12.0)
    with pytest.raises(syncpin.errors.ValidationError) as e:  # no transverse modes: nothing to induce
        api.thresholds(six_node, {"name": "lorenz"}, LORENZ_XY, 1.0, pattern=[[k] for k in range(6)],
                       stability=8.3, t_transient=10, t_measure=10)
    assert e.value.status == 422 and e.value.field.startswith("pattern")


# Measured medians over seeds 0-5 (bench/reproduce_paper.py, docs/reproduction.md), eta sweeps with grid 0.25
# (Pecora) and 0.5 (Nepal): (eta_induce, eta_control).
PECORA_MEDIANS = (5.00, 14.62)
NEPAL_MEDIANS = (16.00, 29.75)


@pytest.mark.parametrize("case", ["pecora", "nepal"])
def test_pecora_and_nepal_within_the_targets_and_closer_than_eqs_12_13(api, nepal, case):
    """Issue 11 targets through the live service, default times and seeds (eight): Pecora's 11-node network at
    eps = 0.5 (both within +-0.5) and Nepal at eps = 0.3 (induce +-1.5, control +-1.0), for the prediction of
    what these sweeps measure (``finite_time``: their transient 100 and tolerance 0.005); every threshold, at
    the stability boundary too, closer to the measured median than eqs. (12)-(13)."""
    missing = {(1, 5), (2, 7), (3, 9), (5, 11), (8, 10), (10, 11)}
    pecora = syncpin.from_edges([(i, j) for i in range(1, 12) for j in range(i + 1, 12) if (i, j) not in missing],
                                one_based=True)
    cases = {"pecora": (pecora, 0.5, PECORA_MEDIANS, (0.5, 0.5)), "nepal": (nepal, 0.3, NEPAL_MEDIANS, (1.5, 1.0))}
    for net, eps, (induce, control), (tol_i, tol_c) in [cases[case]]:  # one case a test: each its own time limit
        r = api.thresholds(net, {"name": "lorenz"}, LORENZ_XY, eps)
        assert r.seeds == list(range(8))
        assert r.finite_time.eta_induce == pytest.approx(induce, abs=tol_i)
        assert r.finite_time.eta_control == pytest.approx(control, abs=tol_c)
        for t in (r, r.finite_time):
            assert abs(t.eta_induce - induce) < abs(r.paper.eta_induce - induce)
            assert abs(t.eta_control - control) < abs(r.paper.eta_control - control)


# Issue 19: syncpin's own sweeps, measured with engine.simulate (2026-12-19): Rossler (0.2, 0.2, 9), x -> x, the
# 6-node network, S2 {1,4},{2,3},{5,6} (wire {0,3},{1,2},{4,5}), eps = 0.05, eta grid 0.25, seeds 1-5, relative
# tolerance 0.005. Transient 100, window 500: eta_induce 2.75, eta_control 5.25 (medians; per seed 2.5-3.5,
# 4.25-5.5). Transient 1000, window 500: 2.0 / 4.0; transient 3000, window 1000: 2.25 / 4.25 (the long-run lock).
ROSSLER = {"name": "rossler", "params": {"a": 0.2, "b": 0.2, "c": 9.0}}
S2 = [[0, 3], [1, 2], [4, 5]]


def test_rossler_s2_finite_time_and_boundary(api, six_node):
    """Issue 19 items 2-3: ``finite_time`` (transient 100, window 500: the sweep's protocol) within +-0.75 of the
    sweep's 2.75 / 5.25, where the rate ln(1/tol)/transient gave 4.72 / 6.58; the decay-0 eta_control within
    +-0.5 of the long-run lock 4.0-4.25 (it gave 5.27, the lock after a transient of 100), eta_induce of the
    long-run 2.0-2.25."""
    r = api.thresholds(six_node, ROSSLER, X_TO_X, 0.05, pattern=S2, run_transient=100, run_measure=500)
    assert r.paper.sigma_c is None and r.paper.eta_control is not None  # a bounded MSF (eq. 10): (0.19, 4.61)
    assert r.finite_time.eta_induce == pytest.approx(2.75, abs=0.75), r.finite_time
    assert r.finite_time.eta_control == pytest.approx(5.25, abs=0.75), r.finite_time
    assert 4.0 - 0.5 <= r.eta_control <= 4.25 + 0.5, (r.eta_control, r.eta_control_exponents, r.eta_quotient_lock)
    assert 2.0 - 0.5 <= r.eta_induce <= 2.25 + 0.5, (r.eta_induce, r.eta_induce_exponents, r.eta_burst_lock)
    # the boundary's lock is the asymptotic one: below the lock after the exponents' transient of 100
    assert r.eta_quotient_lock < r.finite_time.eta_quotient_lock


# Issue 19 items 6-7: Nepal, eps = 0.5, Lorenz x -> y. Sweeps (engine.simulate, 2026-12-19, transient 100, window
# 500, grid 0.25, seeds 1-3): the pattern is induced at 7.5, 7.25, 7.75 (V1 last; errors of 1e-3 to 1e-1 up to
# 7.25, bursts below the tolerance above); V2 is synchronised at every eta from 0 (errors ~1e-13), as in the
# uncontrolled network of Fig. 4(b), where V2 locks at eps ~ 0.4.
def test_nepal_bursts_guard_eta_induce_and_v2_is_synchronised_without_control(api, nepal):
    # the grid stops below the control threshold (eq. 13: 16.6; the exponents cross at about 16.9): half the work
    r = api.thresholds(nepal, {"name": "lorenz"}, LORENZ_XY, 0.5, pattern=[[0, 1, 2, 3, 4], [5, 6, 7],
                                                                           [8, 9, 10, 11, 12], [13], [14]],
                       eta_max=12.0)
    assert r.eta_control is None and "eta_control" in r.reasons
    assert r.eta_induce_exponents <= 7.25  # the exponents alone cross at about 6.9-7.05, below the measured lock
    assert r.eta_induce == pytest.approx(7.5, abs=0.5), (r.eta_induce, r.eta_burst_lock)
    assert r.eta_induce == pytest.approx(r.eta_burst_lock)
    v2 = next(c for c in r.cluster_thresholds if c.cluster == 1)
    assert v2.eta == 0 and v2.synchronized_without_control
    v1 = next(c for c in r.cluster_thresholds if c.cluster == 0)
    assert v1.eta > 5 and not v1.synchronized_without_control
