"""Simulation of eqs. (3)-(4) (errata 3-4): the paper's numerical thresholds (docs/paper-notes.md, reference numbers), and the
behaviour the service relies on (samples, points, cancellation, seeds, noise, mismatch, bad input).

Horizons: the 6-node sweeps use the paper-like transient 100 / measure 500 (they are cheap); the Nepal
sweeps use 100 / 200 and a coarser grid. Tolerances are stated per assertion, with the source.
"""

import threading
import time

import numpy as np
import pytest

from engine.errors import InvalidInput
from engine.examples import NEPAL_CLUSTERS, SIX_NODE_PATTERNS, nepal_network, six_node_network
from engine.models import get_model
from engine.patterns import given_pattern
from engine.simulate import Cancelled, measured_thresholds, simulate, step_size, sweep

X_TO_Y = [[0, 0, 0], [1, 0, 0], [0, 0, 0]]
LORENZ = get_model("lorenz")


@pytest.fixture(scope="module")
def six():
    return six_node_network()


@pytest.fixture(scope="module")
def nepal():
    net = nepal_network()
    return net, given_pattern(net, NEPAL_CLUSTERS)


def test_six_node_s1_eta_sweep(six):
    # Fig. 3(d): eps = 1, induced at eta_1 ~ 5.0, controlled at eta_2 ~ 8.6 (eqs. 12-13 with sigma_c = 8.3
    # predict 5.3 and 8.3). Tolerance: +-1.2 on eta_1, -0.6/+0.9 on eta_2 (grid step 0.25).
    pat = given_pattern(six, SIX_NODE_PATTERNS["S1"])
    s = sweep(six, pat, LORENZ, X_TO_Y, parameter="eta", values=np.arange(2.0, 12.01, 0.25), epsilon=1.0,
              t_transient=100, t_measure=500)
    m = measured_thresholds(s)
    assert 3.8 <= m.eta_induce <= 6.2
    assert 8.0 <= m.eta_control <= 9.5
    assert m.eta_induce < m.eta_control
    assert m.cluster_lock[0] is None and m.cluster_lock[3] is None  # trivial clusters {1} and {4}
    np.testing.assert_array_equal(s.cluster_errors[:, [0, 3]], 0.0)


def test_six_node_s3_eta_sweep(six):
    # Fig. 3(f): S3 (structurally unstable) induced at eta_1 ~ 5.7 and controlled at eta_2 ~ 8.6.
    pat = given_pattern(six, SIX_NODE_PATTERNS["S3"])
    s = sweep(six, pat, LORENZ, X_TO_Y, parameter="eta", values=np.arange(2.0, 12.01, 0.25), epsilon=1.0,
              t_transient=100, t_measure=500)
    m = measured_thresholds(s)
    assert 5.0 <= m.eta_induce <= 6.7
    assert 8.0 <= m.eta_control <= 9.5
    # below eta_1 nothing is synchronized (eta = 2: all cluster errors large)
    assert np.all(s.cluster_errors[0] > 1.0)


def test_six_node_epsilon_sweep_window(six):
    # Fig. 3(b): without control the S1 pattern is seen for 2.6 < eps < 4.5, global synchrony beyond.
    pat = given_pattern(six, SIX_NODE_PATTERNS["S1"])
    s = sweep(six, pat, LORENZ, X_TO_Y, parameter="epsilon", values=np.arange(1.0, 6.01, 0.1),
              t_transient=100, t_measure=500)
    lo, hi = measured_thresholds(s).epsilon_window
    assert 2.1 <= lo <= 3.0
    assert 4.2 <= hi <= 4.8
    assert s.controller_errors.shape == (s.values.size, 0)


def test_nepal_eta_sweep(nepal):
    # Fig. 4(d), eps = 0.3: clusters V2, V3, V1 lock at eta ~ 13, 15, 16; controlled at eta ~ 29.
    # Eqs. (12)-(13) predict eta_induce ~ 20, eta_control ~ 28 (docs/paper-notes.md, erratum 9).
    net, pat = nepal
    s = sweep(net, pat, LORENZ, X_TO_Y, parameter="eta", values=np.arange(8.0, 36.01, 1.0), epsilon=0.3,
              t_transient=100, t_measure=200)
    m = measured_thresholds(s)
    v1, v2, v3 = m.cluster_lock[:3]
    assert 10.5 <= v2 <= 16.0
    assert 12.0 <= v3 <= 17.0
    assert 14.0 <= m.eta_induce <= 20.0
    assert v2 <= m.eta_induce and v3 <= m.eta_induce
    assert 27.0 <= m.eta_control <= 32.0


def test_nepal_epsilon_sweep(nepal):
    # Fig. 4(b): without control V2, V3, V1 lock at eps ~ 0.4, 0.8, 1.1; the whole network at ~ 8.9.
    net, pat = nepal
    vals = np.concatenate([np.arange(0.2, 1.61, 0.1), np.arange(7.5, 10.01, 0.25)])
    s = sweep(net, pat, LORENZ, X_TO_Y, parameter="epsilon", values=vals, t_transient=100, t_measure=200)
    m = measured_thresholds(s)
    v1, v2, v3 = m.cluster_lock[:3]
    assert 0.25 <= v2 <= 0.6
    assert 0.6 <= v3 <= 1.1
    assert 0.9 <= v1 <= 1.5
    assert 8.0 <= m.epsilon_window[1] <= 9.75


def test_samples_points_and_seeds(six):
    pat = given_pattern(six, SIX_NODE_PATTERNS["S1"])
    got = []
    r = simulate(six, pat, LORENZ, X_TO_Y, 1.0, 10.0, t_transient=5, t_measure=5, sample_every=0.5,
                 on_sample=lambda t, c, k, n: got.append((t, c.copy(), k.copy(), n)))
    assert [g[0] for g in got] == pytest.approx(np.arange(0, 10.01, 0.5))
    assert np.allclose(r.times, [g[0] for g in got])
    assert all(g[1].shape == (4,) and g[2].shape == (4,) for g in got)
    assert got[0][3] > 1.0  # random initial conditions: far from synchrony at t = 0
    r2 = simulate(six, pat, LORENZ, X_TO_Y, 1.0, 10.0, t_transient=5, t_measure=5)
    np.testing.assert_array_equal(r.final_state, r2.final_state)  # same seed, same run
    r3 = simulate(six, pat, LORENZ, X_TO_Y, 1.0, 10.0, t_transient=5, t_measure=5, seed=1)
    assert not np.array_equal(r.final_state, r3.final_state)
    points = []
    vals = [0.0, 3.0, 6.0, 9.0, 12.0]
    s = sweep(six, pat, LORENZ, X_TO_Y, parameter="eta", values=vals, epsilon=1.0, t_transient=2, t_measure=2,
              workers=2, lanes=2, on_point=lambda p: points.append(p.value))
    assert sorted(points) == vals
    # the lane of a sweep is the same computation as a single run with that eta
    one = simulate(six, pat, LORENZ, X_TO_Y, 1.0, 6.0, t_transient=2, t_measure=2, dt=s.dt)
    np.testing.assert_allclose(s.cluster_errors[2], one.cluster_errors, rtol=1e-9, atol=1e-12)


def test_plain_network_has_no_controllers(six):
    pat = given_pattern(six, SIX_NODE_PATTERNS["S3"])
    r = simulate(six, pat, LORENZ, X_TO_Y, 6.0, None, t_transient=50, t_measure=20)
    assert r.controller_errors.shape == (0,)
    assert r.network_error < 1e-6  # eps = 6 > sigma_c / |lambda_2| ~ 4.5: global synchrony (Fig. 3b)


def test_cancellation_is_prompt(nepal):
    # should_stop is polled at least every 0.2 s of wall time (issue 3): measure from the moment the flag
    # is raised (so a cold kernel compile before it does not count) to the Cancelled exception
    net, pat = nepal
    for run in ("sweep", "simulate"):
        raised = []
        flag = threading.Event()

        def fire():
            raised.append(time.perf_counter())
            flag.set()

        timer = threading.Timer(0.3, fire)
        timer.start()
        with pytest.raises(Cancelled):
            if run == "sweep":
                sweep(net, pat, LORENZ, X_TO_Y, parameter="eta", values=np.linspace(0, 40, 16), epsilon=0.3,
                      t_transient=100, t_measure=100000, should_stop=flag.is_set)
            else:
                simulate(net, pat, LORENZ, X_TO_Y, 0.3, 10.0, t_transient=0, t_measure=100000,
                         should_stop=flag.is_set)
        timer.join()
        assert raised and time.perf_counter() - raised[0] < 0.5, run


def test_noise_and_mismatch_break_exact_synchrony_but_not_control(six):
    # Sec. IV.C: with weak noise or parameter mismatch the controlled pattern stays close to the
    # controllers (errors small but no longer ~0).
    pat = given_pattern(six, SIX_NODE_PATTERNS["S1"])
    opts = dict(t_transient=50, t_measure=50)
    clean = simulate(six, pat, LORENZ, X_TO_Y, 1.0, 12.0, **opts)
    noisy = simulate(six, pat, LORENZ, X_TO_Y, 1.0, 12.0, noise=0.01, **opts)
    mism = simulate(six, pat, LORENZ, X_TO_Y, 1.0, 12.0, mismatch=0.01, **opts)
    assert clean.controller_errors.max() < 1e-6
    for r in (noisy, mism):
        assert 1e-6 < r.controller_errors.max() < 0.5


def test_coupled_logistic_maps_synchronize_inside_the_msf_interval(six):
    # Maps as maps: Lambda < 0 for sigma = eps |lambda| in (0.5, 1.5) (test_msf). The 6-node W has
    # transverse eigenvalues 1.85 ... 5 (eqs. 18-21), so global synchrony needs eps in (0.27, 0.30).
    pat = given_pattern(six, SIX_NODE_PATTERNS["S1"])
    logistic = get_model("logistic")
    inside = simulate(six, pat, logistic, [[1.0]], 0.29, None, t_transient=2000, t_measure=500)
    outside = simulate(six, pat, logistic, [[1.0]], 0.1, None, t_transient=2000, t_measure=500)
    assert inside.network_error < 1e-8
    assert outside.network_error > 1e-2
    assert inside.dt == 1.0


def test_step_rule_shrinks_with_coupling():
    m = LORENZ
    assert step_size(m, 3.0, 1.0, 1.0, 0.0) == m.dt
    assert step_size(m, 13.0, 1.0, 10.0, 0.0) == pytest.approx(2.0 / (10.0 * 26.0))
    assert step_size(get_model("logistic"), 13.0, 1.0, 10.0, 5.0) == 1.0


@pytest.mark.parametrize(
    "kwargs, fieldname",
    [
        (dict(epsilon=-1.0), "epsilon"),
        (dict(eta=float("nan")), "eta"),
        (dict(t_measure=0.0), "t_measure"),
        (dict(mismatch=1.5), "mismatch"),
        (dict(noise=-0.1), "noise"),
        (dict(seed=-3), "seed"),
        (dict(dt=0.5), "dt"),
        (dict(observable=3), "observable"),
        (dict(coupling=[[1.0]]), "coupling"),
        (dict(t_measure=1e9), "t_measure"),
    ],
)
def test_bad_input_names_the_field(six, kwargs, fieldname):
    pat = given_pattern(six, SIX_NODE_PATTERNS["S1"])
    args = dict(epsilon=1.0, eta=1.0, coupling=X_TO_Y, t_transient=1.0, t_measure=1.0)
    args.update(kwargs)
    eps, eta, cpl = args.pop("epsilon"), args.pop("eta"), args.pop("coupling")
    with pytest.raises(InvalidInput) as err:
        simulate(six, pat, LORENZ, cpl, eps, eta, **args)
    assert err.value.field == fieldname


def test_bad_sweep_input(six):
    pat = given_pattern(six, SIX_NODE_PATTERNS["S1"])
    with pytest.raises(InvalidInput) as err:
        sweep(six, pat, LORENZ, X_TO_Y, parameter="rho", values=[1.0])
    assert err.value.field == "sweep.parameter"
    with pytest.raises(InvalidInput) as err:
        sweep(six, pat, LORENZ, X_TO_Y, parameter="eta", values=[1.0])
    assert err.value.field == "epsilon"
    with pytest.raises(InvalidInput) as err:
        sweep(six, pat, LORENZ, X_TO_Y, parameter="eta", values=[1.0, float("inf")], epsilon=1.0)
    assert err.value.field == "sweep.values"
    with pytest.raises(InvalidInput) as err:
        simulate(six, given_pattern(nepal_network(), NEPAL_CLUSTERS), LORENZ, X_TO_Y, 1.0, 1.0)
    assert err.value.field == "pattern"


def test_divergence_is_a_result(six):
    # a map pushed outside [0, 1] escapes to -infinity: a diverged result with NaN errors, not an exception
    pat = given_pattern(six, SIX_NODE_PATTERNS["S1"])
    r = simulate(six, pat, get_model("logistic"), [[1.0]], 2.0, None, t_transient=100, t_measure=100,
                 sample_every=1.0)
    assert r.diverged and "diverged" in r.reason
    assert np.isnan(r.cluster_errors).all() and np.isnan(r.network_error) and np.isnan(r.scale)
    assert np.isfinite(r.final_state).all()  # the last finite state
    assert 0 < len(r.times) < 201  # the time series stops where the run diverged


def test_progress_is_reported_and_ends_at_one(six):
    pat = given_pattern(six, SIX_NODE_PATTERNS["S1"])
    seen = []
    simulate(six, pat, LORENZ, X_TO_Y, 1.0, 5.0, t_transient=20, t_measure=20, on_progress=seen.append)
    assert seen[-1] == 1.0 and all(a <= b for a, b in zip(seen, seen[1:]))
    seen.clear()
    sweep(six, pat, LORENZ, X_TO_Y, parameter="eta", values=np.linspace(0, 10, 6), epsilon=1.0, t_transient=20,
          t_measure=20, workers=2, lanes=2, on_progress=seen.append)
    assert seen and seen[-1] == 1.0 and all(0 <= f <= 1 for f in seen)
    with pytest.raises(InvalidInput) as err:
        sweep(six, pat, LORENZ, X_TO_Y, parameter="eta", values=[1.0], epsilon=1.0, workers="two")
    assert err.value.field == "workers"


def test_too_many_samples_is_refused(six):
    pat = given_pattern(six, SIX_NODE_PATTERNS["S1"])
    with pytest.raises(InvalidInput) as err:
        simulate(six, pat, LORENZ, X_TO_Y, 1.0, 1.0, t_transient=0, t_measure=5000, sample_every=0.01)
    assert err.value.field == "sample_every"


def test_a_sweep_value_does_not_depend_on_its_lane_group(nepal):
    # Bitwise: the service splits sweeps into chunks, and a seed must mean one trajectory. The Nepal
    # network is chaotic enough that any difference in rounding or in the averaging instants shows.
    net, pat = nepal
    vals = np.linspace(5.0, 35.0, 9)
    opts = dict(parameter="eta", values=vals, epsilon=0.3, t_transient=20, t_measure=30)
    ref = sweep(net, pat, LORENZ, X_TO_Y, workers=1, **opts)
    for lanes, workers in ((1, 1), (4, 2), (7, 1)):
        s = sweep(net, pat, LORENZ, X_TO_Y, workers=workers, lanes=lanes, **opts)
        np.testing.assert_array_equal(s.cluster_errors, ref.cluster_errors)
        np.testing.assert_array_equal(s.controller_errors, ref.controller_errors)
    one = simulate(net, pat, LORENZ, X_TO_Y, 0.3, float(vals[3]), t_transient=20, t_measure=30, dt=ref.dt)
    np.testing.assert_array_equal(one.cluster_errors, ref.cluster_errors[3])
