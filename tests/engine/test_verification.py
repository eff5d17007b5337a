"""engine.verification: a sweep's measured thresholds beside the predicted ones, without the service.

Predictions are checked against an independent computation on the whole operator (W - eta G over the
transverse space, or over all modes), never against numbers the engine printed. The tree of issue 19 item
4 (root 0 -(2)- mids 1, 2, 3, each mid -(1)- two leaves; orbits {0}, {1, 2, 3}, {4..9}) at eps = 2.5 with
sigma_c = 8.16 (Lorenz x -> y, docs/paper-notes.md): eqs. (12)-(13) with every cluster pinned give 2.83 /
3.26; pinning only the leaves needs 4.98 (the issue's same-pins linear prediction).
"""
import numpy as np
import pytest
from scipy.optimize import brentq

from engine.analysis import analyze
from engine.errors import InvalidInput
from engine.examples import SIX_NODE_PATTERNS, six_node_network
from engine.models import get_model
from engine.modes import transverse_basis
from engine.network import network_from_edges
from engine.patterns import given_pattern, orbit_pattern
from engine.simulate import SweepPoint, measured_thresholds, sweep
from engine.thresholds import Stability
from engine.verification import Experiment, linear_prediction, predict, verify_sweep

LORENZ = get_model("lorenz")
X_TO_Y = [[0, 0, 0], [1, 0, 0], [0, 0, 0]]
TREE_EDGES = [(0, 1, 2), (0, 2, 2), (0, 3, 2), (1, 4, 1), (1, 5, 1), (2, 6, 1), (2, 7, 1), (3, 8, 1), (3, 9, 1)]
SIGMA_C, EPS = 8.16, 2.5


@pytest.fixture(scope="module")
def tree():
    net = network_from_edges(10, TREE_EDGES)
    return net, orbit_pattern(net)


def crossing(operator, pins: np.ndarray, target: float) -> float:
    """The smallest eta with every eigenvalue of ``operator - eta * pins`` below ``-target`` (brentq)."""
    def top(eta):
        return np.linalg.eigvalsh(operator - eta * pins)[-1] + target
    return brentq(top, 0.0, 1e3, xtol=1e-12)


def test_every_cluster_pinned_is_eqs_12_13(tree):
    net, p = tree
    a = analyze(net, p, Stability.threshold(SIGMA_C), EPS)
    lin = linear_prediction(net, a)
    assert (lin.eta_induce, lin.eta_control) == (a.eta_induce, a.eta_control)
    assert lin.eta_induce == pytest.approx(2.83, abs=0.005) and lin.eta_control == pytest.approx(3.26, abs=0.005)
    # listing every cluster is full control too
    assert linear_prediction(net, a, [0, 1, 2]).eta_induce == a.eta_induce


def test_pinning_only_the_leaves_follows_the_pins(tree):
    # Issue 19 item 4: the leaves' cluster alone needs 4.98. Independently: the transverse part of W - eta G
    # (G = 1 on the leaves) must fall below -sigma_c/eps, and the mids' block mixes pinned and unpinned modes.
    net, p = tree
    a = analyze(net, p, Stability.threshold(SIGMA_C), EPS)
    lin = linear_prediction(net, a, [2])
    t = transverse_basis(p).toarray()
    leaves = np.diag((p.membership == 2).astype(float))
    expected = crossing(t.T @ net.laplacian.toarray() @ t, t.T @ leaves @ t, SIGMA_C / EPS)
    assert lin.eta_induce == pytest.approx(expected, rel=1e-6)
    assert lin.eta_induce == pytest.approx(4.98, abs=0.005)
    assert {c.cluster: c.eta for c in lin.cluster_thresholds} == pytest.approx({1: expected, 2: expected}, rel=1e-6)
    # root and mids unpinned: however strong the leaves' pins, W - eta G keeps a mode above -sigma_c/eps, so
    # the network never locks onto its controllers
    assert np.linalg.eigvalsh(net.laplacian.toarray() - 1e6 * leaves)[-1] > -SIGMA_C / EPS
    assert lin.eta_control is None and "never locks onto the controllers" in lin.reasons["eta_control"]


def test_pinning_mids_and_leaves_locks_where_the_whole_operator_does(tree):
    net, p = tree
    a = analyze(net, p, Stability.threshold(SIGMA_C), EPS)
    lin = linear_prediction(net, a, [1, 2])
    pins = np.diag((p.membership > 0).astype(float))
    assert lin.eta_control == pytest.approx(crossing(net.laplacian.toarray(), pins, SIGMA_C / EPS), rel=1e-6)
    assert lin.eta_induce <= lin.eta_control


def test_a_bounded_msf_under_partial_pins_says_why_there_is_no_threshold(tree):
    net, p = tree
    a = analyze(net, p, Stability.bounded([(0.2, 20.0)]), EPS)
    lin = linear_prediction(net, a, [2])
    assert lin.eta_induce is None and "threshold MSF" in lin.reasons["eta_induce"]
    assert all(c.eta is None for c in lin.cluster_thresholds)
    assert set(lin.reasons) >= {f"cluster_thresholds[{k}]" for k in range(len(lin.cluster_thresholds))}


@pytest.mark.parametrize("control", [dict(eta=0.0, clusters=(2,), parameter="eta", values=(0.0, 6.0)),
                                     dict(eta=(0.0, 0.0, 6.0))])
def test_the_prediction_of_a_partial_run_follows_the_pins(tree, control):
    # the top-level predicted of a partial sweep (issue 19 item 4), and of a single run with one eta per cluster
    net, p = tree
    exp = Experiment(net, p, LORENZ, X_TO_Y, EPS, stability=Stability.threshold(SIGMA_C), predict_trajectory=False,
                     **control)
    pred = predict(exp)
    same = linear_prediction(net, analyze(net, p, Stability.threshold(SIGMA_C), EPS), [2])
    assert pred.eta_induce == same.eta_induce and pred.eta_induce == pytest.approx(4.98, abs=0.005)
    assert pred.cluster_eta == (None, same.eta_induce, same.eta_induce)
    assert pred.eta_control is None and pred.reasons["eta_control"] == same.reasons["eta_control"]
    # the single-node cluster 0's null shares the one single-node entry (issue 18: reasons stay bounded)
    assert "cluster_eta[0]" not in pred.reasons and "1 single-node cluster (0)" in pred.reasons["single_node_clusters"]
    assert pred.partial.clusters_synchronized == (None, True, True)  # at eta = 6 > 4.98


def test_the_trajectory_prediction_is_on_by_default_and_can_be_skipped():
    net = six_node_network()
    pattern = given_pattern(net, SIX_NODE_PATTERNS["S1"])
    exp = dict(network=net, pattern=pattern, model=LORENZ, coupling=X_TO_Y, epsilon=1.0, eta=0.0, parameter="eta",
               values=(0.0, 12.0), t_transient=20.0, t_measure=60.0)
    on = predict(Experiment(**exp), relative_tolerance=0.005)
    assert on.trajectory.seeds == (0,) and on.trajectory.eta_control is not None
    off = predict(Experiment(**exp, predict_trajectory=False), relative_tolerance=0.005)
    assert off.trajectory is None and off.reasons["trajectory"] == "not asked for (predict_trajectory: false)"


def test_a_sweep_report_puts_measured_beside_predicted():
    six = six_node_network()
    pat = given_pattern(six, SIX_NODE_PATTERNS["S1"])
    points = []
    values = tuple(np.arange(3.0, 10.01, 1.0))
    s = sweep(six, pat, LORENZ, X_TO_Y, parameter="eta", values=values, epsilon=1.0, t_transient=50, t_measure=50,
              on_point=points.append)
    exp = Experiment(six, pat, LORENZ, X_TO_Y, 1.0, eta=0.0, parameter="eta", values=values,
                     stability=Stability.threshold(8.3), predict_trajectory=False)
    rep = verify_sweep(exp, {0: points})
    # eqs. (12)-(13) with sigma_c = 8.3, eps = 1, lambda_min = 3 (eq. 18): 5.3 and 8.3
    assert rep.predicted.eta_induce == pytest.approx(5.3) and rep.predicted.eta_control == pytest.approx(8.3)
    m = measured_thresholds(s)
    assert (rep.measured.eta_induce, rep.measured.eta_control) == (m.eta_induce, m.eta_control)
    assert rep.measured.cluster_eta == m.cluster_lock and rep.measured.by_seed[0].cluster_eta == m.cluster_lock
    assert rep.measured.cluster_eta[0] is None and rep.measured.cluster_eta[3] is None
    assert "2 single-node clusters (0, 3)" in rep.measured.reasons["single_node_clusters"]
    assert not any(k.startswith("cluster_eta[") for k in rep.measured.reasons)  # clusters 1, 2 lock
    assert rep.measured.by_seed[0].reasons["single_node_clusters"] == rep.measured.reasons["single_node_clusters"]
    assert rep.measured.reasons["epsilon_window"] == "not given for an eta sweep"
    assert rep.num_points == len(values) and rep.measured.tolerance == m.tolerance


def synthetic(pattern, values, induce_at, control_at) -> list:
    """Points whose cluster 1 locks from ``induce_at`` and whose controllers lock from ``control_at``
    (None: never), at unit scale."""
    m = pattern.num_clusters
    return [SweepPoint(value=v, index=k,
                       cluster_errors=np.array([0.0, 0.0 if induce_at is not None and v >= induce_at else 1.0]
                                               + [0.0] * (m - 2)),  # the other clusters locked throughout
                       controller_errors=np.full(m, 0.0 if control_at is not None and v >= control_at else 1.0),
                       network_error=1.0, scale=1.0) for k, v in enumerate(values)]


def test_the_median_over_seeds_counts_a_missed_threshold_as_beyond_the_sweep():
    six = six_node_network()
    pat = given_pattern(six, SIX_NODE_PATTERNS["S1"])  # clusters 1 and 2 are non-trivial
    values = tuple(float(v) for v in range(11))
    per_seed = {1: (5.0, 8.0), 2: (6.0, None), 3: (4.0, 9.0)}
    exp = Experiment(six, pat, LORENZ, X_TO_Y, 1.0, eta=0.0, parameter="eta", values=values, seeds=(1, 2, 3),
                     tolerance=0.5, predict_trajectory=False)
    rep = verify_sweep(exp, {s: synthetic(pat, values, *c) for s, c in per_seed.items()})
    m = rep.measured
    assert m.eta_induce == 5.0 and m.spread.eta_induce == (4.0, 6.0)
    # a threshold never reached counts as beyond the sweep: the median of (8, 9, never) is 9
    assert m.eta_control == 9.0 and m.spread.eta_control == (8.0, None)
    assert m.cluster_eta == (None, 5.0, 0.0, None) and m.spread.cluster_eta[0] == (None, None)
    assert [s.eta_control for s in m.by_seed] == [8.0, None, 9.0] and m.seeds == (1, 2, 3)
    with pytest.raises(InvalidInput) as err:  # a seed with a value missing
        verify_sweep(exp, {1: synthetic(pat, values, 5.0, 8.0)[:-1]})
    assert err.value.field == "points"


def test_the_reasons_of_many_single_node_clusters_are_one_entry():
    # a star of 30 leaves on a path: 30 twins in one cluster, every other node alone; the reasons of the
    # prediction name the non-trivial cluster's entries only, and count the single nodes in one entry
    edges = [(0, 1), (1, 2), (2, 3)] + [(0, 4 + k) for k in range(30)] + [(3, 34), (34, 35), (35, 36)]
    net = network_from_edges(37, edges)
    pat = given_pattern(net, [list(range(4, 34))] + [[v] for v in (0, 1, 2, 3, 34, 35, 36)])
    exp = Experiment(net, pat, LORENZ, X_TO_Y, 1.0, eta=0.0, parameter="eta", values=(0.0, 1.0),
                     stability=Stability.threshold(8.3), predict_trajectory=False)
    pred = predict(exp)
    single = [k for k, c in enumerate(pat.clusters) if len(c) == 1]
    assert len(single) == 7 and all(pred.cluster_eta[k] is None for k in single)
    assert not any(k.startswith("cluster_eta[") for k in pred.reasons)
    assert pred.reasons["single_node_clusters"].startswith(f"7 single-node clusters ({', '.join(map(str, single))})")
