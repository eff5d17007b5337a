"""Over several seeds a null median threshold still has its reason (issue 13 item 9), saying how many seeds
missed it; a value the kind of sweep does not give says so. (Through the live service in
tests/sdk/test_null_reasons_live.py for one seed.)"""

import numpy as np

from engine.simulate import SweepResult, measured_thresholds
from engine.verification import _explain_nulls


def _seed(cluster1_at_top):
    values = np.array([0.0, 5.0])
    errors = np.array([[0.0, 1.0], [0.0, cluster1_at_top]])
    return measured_thresholds(SweepResult(
        parameter="eta", values=values, cluster_errors=errors, controller_errors=np.ones((2, 2)),
        network_error=np.ones(2), nontrivial=np.array([1]), epsilon=1.0, eta=None, dt=0.01, scale=np.ones(2)),
        tolerance=1e-3)


def test_a_null_median_over_seeds_says_how_many_seeds_missed_it():
    seeds = [_seed(1.0), _seed(1.0), _seed(1e-6)]  # cluster 1 locks in one seed of three: median null
    measured = {"eta_induce": None, "eta_control": None, "cluster_eta": [None, None], "epsilon_window": None,
                "reasons": {}}
    _explain_nulls(measured, "eta", seeds)
    reasons = measured["reasons"]
    assert reasons["cluster_eta[1]"].startswith("2 of 3 seeds: not synchronized at the largest swept value, 5")
    assert reasons["eta_control"].startswith("3 of 3 seeds: ")
    assert "single node" in reasons["cluster_eta[0]"]
    assert reasons["epsilon_window"] == "not given for an eta sweep"
    assert set(reasons) == {"eta_induce", "eta_control", "cluster_eta[0]", "cluster_eta[1]", "epsilon_window",
                            "cluster_epsilon"}  # absent is null on the wire too
