"""Through the live service: every null threshold of a sweep's result has its reason (issue 13 item 9, "a
null cluster_eta comes with empty reasons"; the wire's rule is that ``reasons[field]`` says why)."""

from __future__ import annotations

import syncpin

SIX = {"num_nodes": 6, "edges": [[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [0, 5], [0, 3, 0.8], [1, 5], [2, 4]]}
S1 = [[0], [1, 5], [2, 4], [3]]  # two single-node clusters: nothing to lock


def unexplained(thresholds: syncpin.wire.Thresholds, clusters=S1) -> list[str]:
    """The nulls without a reason; a single-node cluster's per-cluster null is explained by the one
    ``single_node_clusters`` entry (issue 18: reasons bounded by the non-trivial clusters)."""
    missing = []
    single = {k for k, c in enumerate(clusters) if len(c) == 1}
    for name in ("eta_induce", "eta_control", "epsilon_window", "cluster_eta", "cluster_epsilon"):
        value = getattr(thresholds, name)
        keys = [name] if value is None else (
            [f"{name}[{k}]" for k, v in enumerate(value) if v is None and not (
                k in single and thresholds.reasons.get("single_node_clusters"))] if isinstance(value, list) else [])
        missing += [k for k in keys if not thresholds.reasons.get(k)]
    return missing


def test_every_null_of_an_eta_and_an_epsilon_sweep_has_a_reason(client):
    eta = client.simulate(network=SIX, pattern=S1, model="lorenz", coupling="x->y", epsilon=1.0, control=0.0,
                          stability=8.3, sweep=("eta", [0.0, 2.0]), t_transient=1.0, t_measure=1.0, seed=3)
    eps = client.simulate(network=SIX, pattern=S1, model="lorenz", coupling="x->y", epsilon=1.0,
                          sweep=("epsilon", [0.5, 1.0]), t_transient=1.0, t_measure=1.0, seed=3)
    r = eta.result(timeout=300)
    # eta <= 2 is far below eq. (13)'s 8.3: nothing locks, and clusters 0 and 3 are single nodes
    assert r.measured.cluster_eta[0] is None and r.measured.eta_control is None
    assert "2 single-node clusters (0, 3)" in r.measured.reasons["single_node_clusters"]
    assert unexplained(r.measured) == [] and unexplained(r.predicted) == []
    assert "2 single-node clusters (0, 3)" in r.predicted.reasons["single_node_clusters"]
    e = eps.result(timeout=300)
    assert e.measured.cluster_epsilon[3] is None
    assert unexplained(e.measured) == []
    assert e.predicted is None  # no stability: nothing predicted



def test_over_several_seeds_a_null_median_says_how_many_seeds_missed_it(client):
    job = client.simulate(network=SIX, pattern=S1, model="lorenz", coupling="x->y", epsilon=1.0, control=0.0,
                          sweep=("eta", [0.0, 2.0]), t_transient=1.0, t_measure=1.0, seeds=[1, 2])
    r = job.result(timeout=300)
    assert r.measured.eta_control is None
    assert unexplained(r.measured) == []
    assert r.measured.reasons["eta_control"].startswith("2 of 2 seeds: ")
    assert "single-node clusters (0, 3)" in r.measured.reasons["single_node_clusters"]
