"""Lock tolerance relative to the attractor, divergence as a result, thresholds over seeds (issue 11 items 3-5).

Every sweep here runs through ``engine.simulate.sweep``; the numbers expected come from issue 11 (the
Hindmarsh-Rose windows, the Rossler divergence, both measured there from error traces) or from the
logistic map's invariant density (the arcsine law), as cited per test.
"""

import math

import numpy as np
import pytest

from engine.examples import six_node_network
from engine.models import get_model
from engine.patterns import given_pattern
from engine.simulate import RELATIVE_TOLERANCE, mean_difference, measured_thresholds, simulate, sweep
from engine.verification import Experiment, verify_sweep

S1 = [[0], [1, 5], [2, 4], [3]]
S3 = [[0, 3], [1, 4], [2, 5]]
X_TO_X = [[1, 0, 0], [0, 0, 0], [0, 0, 0]]


@pytest.fixture(scope="module")
def six():
    return six_node_network()


def test_mean_difference_is_ginis():
    rng = np.random.default_rng(0)
    u = rng.uniform(0, 1, 20000)
    assert mean_difference(u) == pytest.approx(1 / 3, rel=0.02)  # E|U - V| = 1/3 for U, V ~ U(0, 1)
    z = rng.standard_normal(20000)
    assert mean_difference(z) == pytest.approx(2 / math.sqrt(math.pi), rel=0.02)  # 2 sigma / sqrt(pi)
    assert mean_difference([3.0]) == 0.0


def test_the_attractor_scale_is_measured_in_the_run(six):
    # Nearly uncoupled logistic maps (r = 4) sample the invariant arcsine density 1/(pi sqrt(x(1-x))), whose
    # mean difference E|X - Y| is 4/pi^2 = 0.405. Tolerance 10 %: 64 nodes x 64 instants, correlated.
    r = simulate(six, given_pattern(six, S3), get_model("logistic"), [[1.0]], 1e-6, None, t_transient=100,
                 t_measure=4000, seed=3)
    assert r.scale == pytest.approx(4 / math.pi ** 2, rel=0.1)


def test_hindmarsh_rose_locks_where_its_error_traces_do(six):
    """Issue 11 item 3: HR (eq. 30), S3, x->x, eps = 0.1; its error traces lock at eta 6.0 (induced) and 7.5
    (controlled), while an absolute tolerance of 0.1 read 3.0 and 6.0. Expected: induced in [5.5, 6.5] and
    controlled in [7.0, 8.0] (the issue's windows), as the median over seeds 0-2. HR's slow variable
    (r = 0.006) converges over a few hundred time units, hence the transient of 1000."""
    hr = get_model("hindmarsh_rose")
    pat = given_pattern(six, S3)
    values = tuple(np.arange(4.0, 10.01, 0.25))
    points = {}
    for seed in range(3):
        points[seed] = []
        r = sweep(six, pat, hr, X_TO_X, parameter="eta", values=values, epsilon=0.1, t_transient=1000,
                  t_measure=500, seed=seed, on_point=points[seed].append)
        m = measured_thresholds(r)
        assert m.relative == RELATIVE_TOLERANCE
        assert m.tolerance == pytest.approx(RELATIVE_TOLERANCE * np.median(r.scale))
    summary = verify_sweep(Experiment(six, pat, hr, X_TO_X, 0.1, eta=0.0, parameter="eta", values=values,
                                      seeds=(0, 1, 2), predict_trajectory=False), points).measured
    assert 5.5 <= summary.eta_induce <= 6.5, summary
    assert 7.0 <= summary.eta_control <= 8.0, summary
    lo, hi = summary.spread.eta_control
    assert lo <= summary.eta_control <= hi


@pytest.mark.parametrize("name, coupling, epsilon, top", [
    ("logistic", [[1.0]], 0.05, 20.0),
    ("chua", [[0, 0, 0], [0, 1, 0], [0, 0, 0]], 0.3, 10.0),  # x->x makes Chua escape; y->y synchronizes
])
def test_a_value_counted_as_locked_is_locked(six, name, coupling, epsilon, top):
    """Chua and the logistic map: every value at or above the measured eta_induce / eta_control has errors
    below 1e-3 of the attractor's scale (their transitions drop by four orders of magnitude within one grid
    step), where the former absolute 0.1 is 40 % of the logistic map's scale and counted partly synchronized
    maps (errors 0.05-0.1) as locked."""
    r = sweep(six, given_pattern(six, S3), get_model(name), coupling, parameter="eta",
              values=np.linspace(0.0, top, 41), epsilon=epsilon, t_transient=200, t_measure=200, seed=0)
    m = measured_thresholds(r)
    assert m.eta_induce is not None and m.eta_control is not None and not m.diverged
    scale = float(np.median(r.scale))
    above = r.values >= m.eta_induce
    assert r.cluster_errors[above][:, r.nontrivial].max() < 1e-3 * scale
    above = r.values >= m.eta_control
    assert r.controller_errors[above].max() < 1e-3 * scale
    below = r.values < m.eta_induce
    assert r.cluster_errors[below][:, r.nontrivial].max(axis=1)[-1] >= m.tolerance


def test_a_diverging_value_is_a_point_and_the_others_are_untouched(six):
    """Issue 11 item 4: Rossler (0.2, 0.2, 9), x->x, S1, eps = 0.1: controlled for eta = 10, 20, 30 and
    diverged at 45 and 50 (the bounded MSF, stable for sigma in (0.19, 4.61), says it must)."""
    ros = get_model("rossler")
    pat = given_pattern(six, S1)
    vals = [10.0, 20.0, 30.0, 45.0, 50.0]
    points = []
    r = sweep(six, pat, ros, X_TO_X, parameter="eta", values=vals, epsilon=0.1, t_transient=100, t_measure=500,
              seed=0, on_point=points.append, workers=1)
    assert r.diverged.tolist() == [False, False, False, True, True]
    m = measured_thresholds(r)
    assert m.diverged == (45.0, 50.0) and "diverged" in m.reasons
    assert (r.controller_errors[:3] < m.tolerance).all()
    assert np.isnan(r.controller_errors[3:]).all() and np.isnan(r.scale[3:]).all()
    assert m.control_intervals == ((10.0, 30.0),) and m.eta_control is None  # lost again before the top
    by_value = {p.value: p for p in points}
    assert by_value[45.0].diverged and "diverged" in by_value[45.0].reason and not by_value[30.0].diverged
    # the lanes that stayed finite are exactly what they are without the diverging ones (no noise)
    alone = sweep(six, pat, ros, X_TO_X, parameter="eta", values=vals[:3], epsilon=0.1, t_transient=100,
                  t_measure=500, seed=0, dt=r.dt, workers=1)
    np.testing.assert_array_equal(alone.controller_errors, r.controller_errors[:3])
    np.testing.assert_array_equal(alone.scale, r.scale[:3])


def test_an_absolute_tolerance_overrides_the_relative_one(six):
    r = sweep(six, given_pattern(six, S1), get_model("lorenz"), [[0, 0, 0], [1, 0, 0], [0, 0, 0]],
              parameter="eta", values=[0.0, 12.0], epsilon=1.0, t_transient=20, t_measure=20)
    m = measured_thresholds(r, tolerance=1e3)
    assert m.tolerance == 1e3 and m.relative is None and m.eta_control == 0.0
