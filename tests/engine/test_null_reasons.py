"""Every null threshold read off a sweep comes with its reason (issue 13 item 9: "a null cluster_eta comes
with empty reasons"); the wire convention is that ``reasons[field]`` says why a value is null."""

import numpy as np

from engine.simulate import SweepResult, measured_thresholds


def _sweep(parameter, cluster_errors, controller_errors, network_error, diverged=None):
    values = np.array([0.0, 5.0, 10.0])
    return SweepResult(parameter=parameter, values=values, cluster_errors=np.asarray(cluster_errors, float),
                       controller_errors=np.asarray(controller_errors, float).reshape(3, -1),
                       network_error=np.asarray(network_error, float), nontrivial=np.array([1, 2]),
                       epsilon=1.0 if parameter == "eta" else None, eta=None, dt=0.01,
                       scale=np.ones(3) if diverged is None else np.where(diverged, np.nan, 1.0),
                       diverged=None if diverged is None else np.asarray(diverged))


def _nulls(m, parameter):
    """The wire names of m's null values: eta_induce, cluster_eta[k], epsilon_window[i], ..."""
    out = [f"cluster_{parameter}[{k}]" for k, v in enumerate(m.cluster_lock) if v is None]
    if parameter == "eta":
        out += [name for name in ("eta_induce", "eta_control") if getattr(m, name) is None]
    else:
        out += [f"epsilon_window[{i}]" for i, v in enumerate(m.epsilon_window or (None, None)) if v is None]
    return out


def test_a_single_node_cluster_and_an_unlocked_one_have_reasons():
    # cluster 0 is a single node; cluster 1 locks from eta = 5; cluster 2 never does; controllers never do
    errors = [[0.0, 1.0, 1.0], [0.0, 1e-6, 1.0], [0.0, 1e-6, 1.0]]
    m = measured_thresholds(_sweep("eta", errors, [[1.0]] * 3, [1.0] * 3), tolerance=1e-3)
    assert m.cluster_lock == (None, 5.0, None) and m.eta_induce is None and m.eta_control is None
    nulls = _nulls(m, "eta")
    assert sorted(nulls) == ["cluster_eta[0]", "cluster_eta[2]", "eta_control", "eta_induce"]
    for key in nulls:
        assert m.reasons.get(key), (key, m.reasons)
    assert "single node" in m.reasons["cluster_eta[0]"]
    assert "10" in m.reasons["cluster_eta[2]"]  # names the largest swept value, where it is still unlocked


def test_an_epsilon_sweep_and_an_all_diverged_one_have_reasons():
    errors = [[0.0, 1.0, 1.0], [0.0, 1e-6, 1e-6], [0.0, 1e-6, 1e-6]]
    m = measured_thresholds(_sweep("epsilon", errors, np.zeros((3, 0)), [1.0] * 3), tolerance=1e-3)
    assert m.epsilon_window == (5.0, None)
    for key in _nulls(m, "epsilon"):
        assert m.reasons.get(key), (key, m.reasons)
    nan = np.full((3, 3), np.nan)
    gone = measured_thresholds(_sweep("eta", nan, nan, [np.nan] * 3, diverged=[True] * 3))
    nulls = _nulls(gone, "eta")
    assert len(nulls) == 5
    for key in nulls:
        assert gone.reasons.get(key), (key, gone.reasons)
