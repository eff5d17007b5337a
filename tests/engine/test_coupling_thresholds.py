"""Issue 17 items 1-2: trajectory thresholds (engine.trajectory) with a coupling function H and a difference
coupling G, on the 6-node network of Fig. 3(a), pattern S1, Lorenz, eps = 1.

- Gamma written as the expression {"h": {"y": "x"}} gives the matrix form's thresholds to 1e-9 relative
  (the H kernel forms the same rows' coupling from H-values);
- G = Gamma d ({"g": {"y": "x_d"}}: the same dynamics as Gamma x -> y) through the node-copy construction of a
  difference coupling agrees with the matrix rows' thresholds within +-0.5 (two constructions, each within
  its statistical error of the measured medians eta_induce 4.50, eta_control 8.65 of docs/reproduction.md);
- with the nonlinear H = [0, 4 tanh(x/4), 0], the prediction of what a sweep measures (``finite_time``) lies
  within +-0.5 of the median over three seeds of the locks an eta sweep measures (engine.simulate, its
  default transient 100, window 500, tolerance 0.005 of the scale).
"""
from __future__ import annotations

import numpy as np
import pytest

from engine import examples, models
from engine.patterns import given_pattern
from engine.simulate import measured_thresholds, sweep
from engine.trajectory import trajectory_thresholds

XY = [[0.0, 0, 0], [1, 0, 0], [0, 0, 0]]
LORENZ = models.get_model("lorenz")


@pytest.fixture(scope="module")
def s1():
    net = examples.six_node_network()
    return net, given_pattern(net, examples.SIX_NODE_PATTERNS["S1"])


def test_gamma_as_expression_gives_the_matrix_thresholds(s1):
    net, pat = s1
    kw = dict(eta_max=12.0, t_transient=30, t_measure=80, seeds=(0, 1), grid=13)
    a = trajectory_thresholds(net, pat, LORENZ, XY, 1.0, **kw)
    b = trajectory_thresholds(net, pat, LORENZ, {"h": {"y": "x"}}, 1.0, **kw)
    for name in ("eta_induce", "eta_control"):
        assert getattr(b, name) == pytest.approx(getattr(a, name), rel=1e-9)
        assert getattr(b.finite_time, name) == pytest.approx(getattr(a.finite_time, name), rel=1e-9)
    np.testing.assert_allclose(b.induce_exponent, a.induce_exponent, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(b.control_exponent, a.control_exponent, rtol=1e-9, atol=1e-12)


def test_linear_g_through_node_copies_agrees_with_the_matrix_rows(s1):
    net, pat = s1
    kw = dict(eta_max=12.0, t_transient=50, t_measure=150, seeds=(0, 1, 2, 3), run_transient=None)
    a = trajectory_thresholds(net, pat, LORENZ, XY, 1.0, **kw)
    g = trajectory_thresholds(net, pat, LORENZ, {"g": {"y": "x_d"}}, 1.0, **kw)
    assert g.eta_induce == pytest.approx(a.eta_induce, abs=0.5)
    assert g.eta_control == pytest.approx(a.eta_control, abs=0.5)
    assert [c.cluster for c in g.cluster_thresholds] == [c.cluster for c in a.cluster_thresholds]


def test_nonlinear_h_thresholds_predict_the_measured_locks(s1):
    net, pat = s1
    h = {"h": {"y": "4*tanh(x/4)"}}
    values = np.arange(0.0, 24.01, 0.25)
    measured = [measured_thresholds(sweep(net, pat, LORENZ, h, parameter="eta", values=values, epsilon=1.0, seed=sd))
                for sd in (0, 1, 2)]
    induce = float(np.median([m.eta_induce for m in measured]))
    control = float(np.median([m.eta_control for m in measured]))
    t = trajectory_thresholds(net, pat, LORENZ, h, 1.0, eta_max=24.0, seeds=(0, 1, 2))
    assert t.finite_time.eta_induce == pytest.approx(induce, abs=0.5)
    assert t.finite_time.eta_control == pytest.approx(control, abs=0.5)
    # the nonlinear H is a weaker coupling than Gamma x -> y (sech^2 <= 1): later than Gamma's 4.5 / 8.65
    assert control > 8.65 + 2


@pytest.mark.timeout(1500)  # a G's node copies: ~13 min of both cores on the shared machine, ~4 min quiet
def test_nonlinear_g_thresholds_predict_the_measured_locks(s1):
    """A nonlinear difference coupling G = [0, 4 tanh(x_d/4), 0] through the node-copy construction: the
    ``finite_time`` prediction within +-0.5 of the median over three seeds of the locks a sweep measures
    (measured 2026-12-19 on the full range 0-16: 9.0 / 9.0; predicted 8.86 / 8.88). The slowest test here
    (about 4 min of one core on a quiet machine)."""
    net, pat = s1
    g = {"g": {"y": "4*tanh(x_d/4)"}}
    values = np.arange(6.0, 12.01, 0.25)
    measured = [measured_thresholds(sweep(net, pat, LORENZ, g, parameter="eta", values=values, epsilon=1.0, seed=sd))
                for sd in (0, 1, 2)]
    induce = float(np.median([m.eta_induce for m in measured]))
    control = float(np.median([m.eta_control for m in measured]))
    t = trajectory_thresholds(net, pat, LORENZ, g, 1.0, eta_max=12.0, seeds=(0, 1, 2))
    assert t.finite_time.eta_induce == pytest.approx(induce, abs=0.5)
    assert t.finite_time.eta_control == pytest.approx(control, abs=0.5)
