"""Trajectory-aware thresholds (engine.trajectory): exponents along the pinned quotient trajectory."""
import numpy as np
import pytest

from engine.errors import InvalidInput
from engine.examples import NEPAL_CLUSTERS, SIX_NODE_PATTERNS, nepal_network, six_node_network
from engine.models import get_model
from engine.msf import lyapunov_curve
from engine.network import network_from_edges
from engine.patterns import given_pattern, orbit_pattern
from engine.trajectory import _exponents, _system, finite_time_rate, trajectory_thresholds, window_factor
from engine import kernels

LORENZ_XY = np.array([[0.0, 0, 0], [1, 0, 0], [0, 0, 0]])


def test_global_synchrony_exponents_are_the_msf():
    # One cluster (a 4-clique, transverse eigenvalue -4 three times): the controller is an isolated Lorenz
    # node, so along it each transverse mode obeys eq. (10) with sigma = eps (4 + eta). The finite-perturbation
    # exponents must match the tangent-space MSF kernel (engine.msf) within their combined standard errors.
    net = network_from_edges(4, [(i, j) for i in range(4) for j in range(i + 1, 4)])
    pattern = orbit_pattern(net)
    model = get_model("lorenz")
    su = _system(net, pattern)
    etas = np.array([0.0, 0.5, 1.0, 2.0])
    eps = 1.0
    mean, se, _ = _exponents(su, kernels.load(model, LORENZ_XY), model, LORENZ_XY, eps, etas, 0.01, 50.0, 400.0,
                          3, None)
    msf, msf_se, _ = lyapunov_curve(model, LORENZ_XY, eps * (4.0 + etas), t_transient=50.0, t_measure=400.0,
                                    seed=3)
    along_s = mean[su.control_groups[:-1]]  # the three one-mode blocks, about the controller
    assert along_s.shape == (3, etas.size)
    for row, row_se in zip(along_s, se[su.control_groups[:-1]]):
        assert np.all(np.abs(row - msf) < 4 * np.hypot(row_se, msf_se) + 0.02), (row, msf)
    # ... and the synchronous mode (C = 0 here) is the MSF at sigma = eps * eta
    sync0, sync0_se, _ = lyapunov_curve(model, LORENZ_XY, eps * etas, t_transient=50.0, t_measure=400.0, seed=3)
    sync = mean[su.control_groups[-1]]
    assert np.all(np.abs(sync - sync0) < 4 * np.hypot(se[su.control_groups[-1]], sync0_se) + 0.02), (sync, sync0)


def test_s1_trajectory_thresholds_short_run():
    # 6-node S1, Lorenz x -> y, eps = 1 (Sec. IV.A). Measured medians over seeds 0-5 (docs/reproduction.md,
    # bench/reproduce_paper.py): eta_induce 4.50, eta_control 8.60; eqs. (12)-(13) with sigma_c = 8.16 give 5.16
    # and 8.16. A short run must land within the issue's +-0.5 of the measured medians.
    net = six_node_network()
    p = given_pattern(net, SIX_NODE_PATTERNS["S1"])
    r = trajectory_thresholds(net, p, get_model("lorenz"), LORENZ_XY, 1.0, eta_max=12.0, t_transient=50.0,
                              t_measure=200.0, grid=13, refine=6, rounds=1)
    assert r.eta_induce == pytest.approx(4.5, abs=0.5)
    assert r.eta_control == pytest.approx(8.6, abs=0.5)
    assert 0 < r.eta_induce_error < 2 and 0 < r.eta_control_error < 2
    assert [c.cluster for c in r.cluster_thresholds] == [1, 2]  # the two non-trivial clusters of S1
    # the grid is sorted, refined around the crossings, and the exponents change sign across them
    assert np.all(np.diff(r.eta_grid) > 0) and r.eta_grid.size > 13
    assert r.induce_exponent[0] > 0 > r.induce_exponent[-1]
    assert r.control_exponent[0] > 0 > r.control_exponent[-1]


def test_bad_input():
    net = six_node_network()
    p = given_pattern(net, SIX_NODE_PATTERNS["S1"])
    with pytest.raises(InvalidInput) as e:
        trajectory_thresholds(net, p, get_model("lorenz"), LORENZ_XY, 0.0, eta_max=10.0)
    assert e.value.field == "epsilon"
    with pytest.raises(InvalidInput) as e:
        trajectory_thresholds(net, p, get_model("lorenz"), LORENZ_XY, 1.0, eta_max=float("inf"))
    assert e.value.field == "eta_max"
    trivial = given_pattern(net, [[k] for k in range(6)])
    with pytest.raises(InvalidInput) as e:
        trajectory_thresholds(net, trivial, get_model("lorenz"), LORENZ_XY, 1.0, eta_max=10.0)
    assert e.value.field == "pattern"


def test_decay_rate_moves_every_threshold_up_on_the_same_exponents():
    # Asking for exponents below -r instead of below 0 (engine.trajectory.finite_time_rate) can only raise a
    # threshold; the exponents themselves are reported unshifted and do not depend on r.
    net = six_node_network()
    p = given_pattern(net, SIX_NODE_PATTERNS["S3"])
    kw = dict(eta_max=12.0, t_transient=30.0, t_measure=100.0, grid=13, rounds=0)
    lorenz = get_model("lorenz")
    zero = trajectory_thresholds(net, p, lorenz, LORENZ_XY, 1.0, **kw)
    assert finite_time_rate(100.0, 0.005) == pytest.approx(np.log(200) / 100)  # no measuring window
    rate = finite_time_rate(100.0, 0.005, 500.0)  # the window-averaged rate finite_time reads at
    # lock_transient 0: the locks after t_transient, as finite_time reads them
    shifted = trajectory_thresholds(net, p, lorenz, LORENZ_XY, 1.0, decay_rate=rate, lock_transient=0.0, **kw)
    np.testing.assert_allclose(zero.induce_exponent, shifted.induce_exponent, rtol=0, atol=1e-12)
    assert shifted.eta_induce >= zero.eta_induce and shifted.eta_control >= zero.eta_control
    assert shifted.eta_control_exponents > zero.eta_control_exponents  # it falls steeply: it moves
    # finite_time is the same reading, from the same exponents (no refinement here: the same grid)
    ft = zero.finite_time
    assert ft.decay_rate == pytest.approx(rate) and (ft.run_transient, ft.run_measure) == (100.0, 500.0)
    assert (ft.eta_induce, ft.eta_control) == (shifted.eta_induce, shifted.eta_control)
    assert [c.eta for c in ft.cluster_thresholds] == [c.eta for c in shifted.cluster_thresholds]
    with pytest.raises(InvalidInput) as e:
        trajectory_thresholds(net, p, lorenz, LORENZ_XY, 1.0, decay_rate=-1.0, **kw)
    assert e.value.field == "decay_rate"


def test_bounded_stable_region_rossler():
    # Issue 11 item 4 (measured by simulation): Rossler (0.2, 0.2, 9), x -> x, S1, eps = 0.1: control holds from
    # eta ~ 2.5, is lost at 38-40, and the run diverges from 41 (the bounded MSF, stable sigma in (0.19, 4.61)).
    net = six_node_network()
    p = given_pattern(net, SIX_NODE_PATTERNS["S1"])
    r = trajectory_thresholds(net, p, get_model("rossler"), [[1, 0, 0], [0, 0, 0], [0, 0, 0]], 0.1, eta_max=60.0,
                              t_transient=50.0, t_measure=200.0, seeds=(0, 1, 2))
    assert r.eta_control == pytest.approx(2.5, abs=1.0)
    assert r.eta_control_upper == pytest.approx(39.5, abs=1.5)
    assert "bounded" in r.reasons["eta_control_upper"]
    assert not np.isfinite(r.control_exponent[-1])  # diverged lanes count as unstable, the others go on


def test_control_asks_that_the_pinned_quotient_reaches_its_controllers():
    # Near the exponents' crossing the controlled state is stable but only weakly attracting: from random
    # starts the quotient (clusters' synchronous solution, eq. 3 on the manifold) reaches its controllers
    # later, which is what a simulation measures (docs/reproduction.md). eta_control is the larger of the two.
    net = six_node_network()
    p = given_pattern(net, SIX_NODE_PATTERNS["S1"])
    r = trajectory_thresholds(net, p, get_model("lorenz"), LORENZ_XY, 1.0, eta_max=12.0, t_transient=100.0,
                              t_measure=200.0, seeds=(0, 1, 2, 3), grid=13, refine=6, rounds=1)
    assert r.seeds == (0, 1, 2, 3) and r.seed == 0 and len(r.quotient_lock_by_seed) == 4
    assert r.eta_quotient_lock == pytest.approx(float(np.median(r.quotient_lock_by_seed)))
    assert r.eta_control == max(r.eta_control_exponents, r.eta_quotient_lock)
    assert r.eta_quotient_lock_error > 0
    assert r.quotient_error[-1] < r.tolerance < r.quotient_error[0]  # no control at eta = 0: not at the controllers
    # the bursts (finite copies of the blocks along the quotient) guard eta_induce the same way
    assert r.eta_induce == max(r.eta_induce_exponents, r.eta_burst_lock) and len(r.burst_lock_by_seed) == 4
    assert r.burst_error[-1] < r.tolerance < r.burst_error[0]
    with pytest.raises(InvalidInput) as e:
        trajectory_thresholds(net, p, get_model("lorenz"), LORENZ_XY, 1.0, eta_max=12.0, seeds=(1, 1))
    assert e.value.field == "seeds"
    with pytest.raises(InvalidInput) as e:
        trajectory_thresholds(net, p, get_model("lorenz"), LORENZ_XY, 1.0, eta_max=12.0, tolerance=1.5)
    assert e.value.field == "tolerance"


def test_the_finite_time_rate_averages_the_error_over_the_measuring_window():
    # A sweep averages each error over its measuring window: an error e^{lambda t} of the attractor's size
    # averages over [t_tr, t_tr + t_me] to e^{lambda t_tr} (1 - e^{lambda t_me}) / (-lambda t_me) (module
    # docstring); the rate is where that is the tolerance. Transient 100, window 500, tolerance 0.005.
    r = finite_time_rate(100.0, 0.005, 500.0)
    assert float(window_factor(-r, 100.0, 500.0)) == pytest.approx(0.005, rel=1e-9)
    t = np.linspace(100.0, 600.0, 200001)  # the same average by quadrature
    assert np.trapezoid(np.exp(-r * t), t) / 500.0 == pytest.approx(0.005, rel=1e-6)
    assert r == pytest.approx(0.02697, abs=1e-4) and r < finite_time_rate(100.0, 0.005) == np.log(200) / 100
    assert finite_time_rate(100.0, 0.005, 1e-6) == pytest.approx(np.log(200) / 100, rel=1e-6)  # no window
    assert float(window_factor(0.01, 100.0, 500.0)) == 0.0  # nothing decays
    for kw, field in ((dict(t_transient=-1.0, tolerance=0.005, t_measure=1.0), "run_transient"),
                      (dict(t_transient=1.0, tolerance=0.005, t_measure=float("nan")), "run_measure"),
                      (dict(t_transient=0.0, tolerance=0.005, t_measure=0.0), "run_transient"),
                      (dict(t_transient=1.0, tolerance=1.0), "tolerance")):
        with pytest.raises(InvalidInput) as e:
            finite_time_rate(**kw)
        assert e.value.field == field


def test_a_cluster_stable_without_control_is_synchronised_at_eta_zero():
    # Issue 19 item 7, Fig. 4(b): uncontrolled, Nepal's V2 locks at eps ~ 0.4 (measured 0.35), so at eps = 0.5 it
    # is synchronised at eta = 0 (sweeps, 2026-12-19: V2 errors ~1e-13 at every eta from 0). Along the pinned
    # quotient (V1, V3 synchronised too) its blocks are unstable at small eta; along the uncontrolled network's
    # own trajectory (V1, V3 not synchronised) they are stable: its threshold is 0. V1 and V3 need control.
    net = nepal_network()
    p = given_pattern(net, NEPAL_CLUSTERS)
    # Four seeds: over two, V3's crossing on this short run ranges 2.4-5.6 with the seed pair (chaotic
    # trajectories; rounding alone moves it), over four 4.4-5.5.
    r = trajectory_thresholds(net, p, get_model("lorenz"), LORENZ_XY, 0.5, eta_max=10.0, t_transient=50.0,
                              t_measure=100.0, seeds=(0, 1, 2, 3), grid=11, rounds=0, lock_transient=0.0)
    by = {c.cluster: c for c in r.cluster_thresholds}
    assert by[1].eta == 0 and by[1].synchronized_without_control
    assert "uncontrolled" in r.reasons["cluster_thresholds[1].synchronized_without_control"]
    assert by[0].eta > 3 and by[2].eta > 3 and not (by[0].synchronized_without_control
                                                    or by[2].synchronized_without_control)
    assert r.finite_time.cluster_thresholds[1].synchronized_without_control
