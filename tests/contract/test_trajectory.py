"""Issue 11 item 2 through the live service: POST /v1/thresholds (trajectory-aware thresholds, short runs)."""
import math

import pytest

import syncpin.errors

LORENZ_XY = [[0, 0, 0], [1, 0, 0], [0, 0, 0]]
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
    assert r.finite_time.decay_rate == pytest.approx(math.log(1 / 0.005) / 100)  # ln(1/tolerance)/run_transient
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


def test_pecora_and_nepal_within_the_targets_and_closer_than_eqs_12_13(api, nepal):
    """Issue 11 targets through the live service, default times and seeds (eight): Pecora's 11-node network at
    eps = 0.5 (both within +-0.5) and Nepal at eps = 0.3 (induce +-1.5, control +-1.0), for the prediction of
    what these sweeps measure (``finite_time``: their transient 100 and tolerance 0.005); every threshold, at
    the stability boundary too, closer to the measured median than eqs. (12)-(13)."""
    missing = {(1, 5), (2, 7), (3, 9), (5, 11), (8, 10), (10, 11)}
    pecora = syncpin.from_edges([(i, j) for i in range(1, 12) for j in range(i + 1, 12) if (i, j) not in missing],
                                one_based=True)
    for net, eps, (induce, control), (tol_i, tol_c) in ((pecora, 0.5, PECORA_MEDIANS, (0.5, 0.5)),
                                                        (nepal, 0.3, NEPAL_MEDIANS, (1.5, 1.0))):
        r = api.thresholds(net, {"name": "lorenz"}, LORENZ_XY, eps)
        assert r.seeds == list(range(8))
        assert r.finite_time.eta_induce == pytest.approx(induce, abs=tol_i)
        assert r.finite_time.eta_control == pytest.approx(control, abs=tol_c)
        for t in (r, r.finite_time):
            assert abs(t.eta_induce - induce) < abs(r.paper.eta_induce - induce)
            assert abs(t.eta_control - control) < abs(r.paper.eta_control - control)
