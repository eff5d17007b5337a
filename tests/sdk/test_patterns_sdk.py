"""``api.patterns`` (sync and async) and ``syncpin patterns`` against the live service.

Nepal (Sec. IV.B, erratum 6): factors V1, V2, V3 of orders 5!, 3!, 5!; with sigma_c = 8.16 and eps = 1
(eq. 12) V2's cheapest pattern needs 8.16 - 14 < 0, i.e. eta_induce 0 (stable without control), V1's
8.16 - 8 = 0.16.
"""
from __future__ import annotations

import asyncio
from itertools import combinations

import networkx as nx
import pytest

import syncpin
from syncpin import wire

from tests.sdk.test_cli import run


def nepal_graph() -> nx.Graph:
    v1, v2, v3 = range(0, 5), range(5, 8), range(8, 13)
    g = nx.Graph()
    g.add_nodes_from(range(15))
    for grp in (v1, v2, v3):
        g.add_edges_from(combinations(grp, 2))
    g.add_edges_from((a, b) for a in v2 for b in list(v1) + list(v3))
    g.add_edges_from((a, 13) for a in list(v2) + list(v3))
    g.add_edge(13, 14)
    return g


def test_client_patterns_pages_with_the_cursor(client):
    first = client.patterns(nepal_graph(), stability=8.16, epsilon=1.0, limit=50)
    assert isinstance(first, wire.PatternsResponse)
    assert [f.num_patterns for f in first.factors] == ["52", "5", "52"]
    assert first.factors[0].patterns[0].eta_induce == pytest.approx(8.16 - 8)
    assert first.factors[1].patterns[0].eta_induce == 0.0
    rest = client.patterns(nepal_graph(), stability=8.16, epsilon=1.0, limit=50, cursor=first.next_cursor)
    assert [len(f.patterns) for f in rest.factors] == [2, 0, 2] and rest.next_cursor is None
    only = client.patterns(nepal_graph(), stability=8.16, epsilon=1.0, factors=[1])
    assert [f.index for f in only.factors] == [1] and only.num_factors == 3


def test_async_client_patterns(live_service):
    async def go():
        async with syncpin.AsyncClient(live_service, timeout=120) as api:
            return await api.patterns(nepal_graph(), stability=8.16, epsilon=1.0, limit=3)
    page = asyncio.run(go())
    assert [len(f.patterns) for f in page.factors] == [3, 3, 3]


def test_cli_patterns_prints_a_table(live_service, tmp_path):
    path = tmp_path / "nepal.edges"
    path.write_text("\n".join(f"{a} {b}" for a, b in nepal_graph().edges) + "\n")
    out = run("patterns", str(path), "--top", "10", "--sigma-c", "8.16", "--epsilon", "1", url=live_service)
    assert out.returncode == 0, out.stderr
    text = out.stdout
    assert "|Aut| = 86400: 3 factors" in text
    assert "factor 1: order 6 on {5, 6, 7}; 5 patterns (set_partitions)" in text
    rows = [line for line in text.splitlines() if line.strip()[:1].isdigit()]
    assert len(rows) == 10 + 5 + 10  # --top 10 per factor, V2 has only 5
    assert "next page: --cursor" in text


def test_the_filter_through_the_sdk_and_the_cli(client, live_service, tmp_path):
    # Nepal's factors are classes of twins of 5, 3 and 5 nodes: min_cluster_size 4 leaves out V2
    page = client.patterns(nepal_graph(), limit=1, min_cluster_size=4)
    assert [f.index for f in page.factors] == [0, 2] and page.num_filtered == 1
    assert client.patterns(nepal_graph(), limit=1, exclude="twins").factors == []
    path = tmp_path / "nepal.edges"
    path.write_text("\n".join(f"{a} {b}" for a, b in nepal_graph().edges) + "\n")
    out = run("patterns", str(path), "--top", "1", "--exclude", "twins,leaves", url=live_service)
    assert out.returncode == 0, out.stderr
    assert "factor 0" not in out.stdout and "3 factors left out by the filter" in out.stdout
    out = run("patterns", str(path), "--exclude", "twin", url=live_service)
    assert out.returncode == 2 and "exclude" in out.stderr


def test_partial_control_through_the_service(client):
    # Issue 12: Nepal at eps = 0.3, pin only V2 at eta = 18 > 13.67 (eq. 29): V2 locks, V1 and V3 do not.
    # Then one eta per cluster, same effect; a bad cluster index is a 422 naming the field.
    nepal = nepal_graph()
    for control in ({"eta": 18.0, "clusters": [1]}, [0.0, 18.0, 0.0, 0.0, 0.0]):
        job = client.simulate(network=nepal, model="lorenz", coupling="x->y", epsilon=0.3, control=control,
                              seed=1, t_transient=100.0, t_measure=100.0, stability=8.3)
        assert job.wait(timeout=300).status == "succeeded"
        res = job.result()
        err = res.final_cluster_errors  # time averages of the measured window
        assert err[1] < 1e-6 and err[0] > 0.1 and err[2] > 0.1, err
        partial = res.predicted.partial  # the prediction says the same (eq. 29 per finest block)
        assert partial.clusters_synchronized == [False, True, False, None, None]
        assert [b.eta for b in partial.blocks if b.clusters == [1]] == pytest.approx([8.3 / 0.3 - 14] * 2)
        assert partial.controlled is False
    with pytest.raises(syncpin.errors.ValidationError) as exc:
        client.simulate(network=nepal, model="lorenz", coupling="x->y", epsilon=0.3,
                        control={"eta": 18.0, "clusters": [9]})
    assert exc.value.field == "control.clusters.0" and "cluster index 0..4" in exc.value.message


def test_partial_control_eta_sweep_through_the_service(client):
    # An eta sweep of V2 alone: V2 locks at 18 and not at 1 (eq. 29: 13.67); the trajectory prediction pins
    # V2 alone too (V2 has a threshold, V1 and V3 none), and predicted.partial is at the largest value.
    job = client.simulate(network=nepal_graph(), model="lorenz", coupling="x->y", epsilon=0.3,
                          control={"eta": 0.0, "clusters": [1]}, sweep=("eta", [1.0, 18.0]), stability=8.3,
                          seed=1, t_transient=100.0, t_measure=100.0)
    points = sorted((e.data for e in job.events(timeout=300) if e.type == "point"), key=lambda p: p.value)
    assert [p.value for p in points] == [1.0, 18.0]
    low, high = (p.cluster_errors for p in points)
    assert high[1] < 1e-6 < low[1] and high[0] > 0.1 and high[2] > 0.1
    res = job.result(timeout=60)
    by_cluster = {c.cluster: c.eta for c in res.predicted.trajectory.cluster_thresholds}
    assert by_cluster[0] is None and by_cluster[2] is None and 1.0 < by_cluster[1] < 18.0
    assert res.predicted.trajectory.eta_induce is None  # V1 and V3 are never pinned
    assert res.predicted.partial.clusters_synchronized == [False, True, False, None, None]


def test_thresholds_route_with_partial_control(client):
    res = client.thresholds(nepal_graph(), "lorenz", "x->y", 0.3, stability=8.3, clusters=[1], eta_max=30.0,
                            t_transient=50.0, t_measure=200.0)
    by_cluster = {c.cluster: c.eta for c in res.cluster_thresholds}
    assert by_cluster[0] is None and by_cluster[2] is None and by_cluster[1] is not None
    with pytest.raises(syncpin.errors.ValidationError) as exc:
        client.thresholds(nepal_graph(), "lorenz", "x->y", 0.3, stability=8.3, clusters=[7], eta_max=30.0)
    assert exc.value.field == "clusters.0"


#: Issue 19 item 4: root 0 -(2)- mids 1, 2, 3, each mid -(1)- two leaves; orbits {0}, {1, 2, 3}, {4..9}.
TREE = {"num_nodes": 10, "edges": [[0, 1, 2], [0, 2, 2], [0, 3, 2], [1, 4, 1], [1, 5, 1], [2, 6, 1], [2, 7, 1],
                                   [3, 8, 1], [3, 9, 1]]}


def test_paper_and_predicted_follow_the_pins(client):
    # Pinning only the leaves (cluster 2) at eps = 2.5, sigma_c = 8.16: every cluster pinned, eqs. (12)-(13)
    # give 2.83 / 3.26; these pins need 4.98 (issue 19 item 4; engine/test_verification.py checks the number
    # against W - eta G directly), and with root and mids unpinned nothing locks onto the controllers.
    res = client.thresholds(TREE, "lorenz", "x->y", 2.5, stability=8.16, clusters=[2], eta_max=6.0, seeds=[0],
                            t_transient=20.0, t_measure=50.0)
    assert res.paper.eta_induce == pytest.approx(4.98, abs=0.005)
    assert {c.cluster: c.eta for c in res.paper.cluster_thresholds} == pytest.approx({1: 4.98, 2: 4.98}, abs=0.005)
    assert res.paper.eta_control is None and "never locks onto the controllers" in res.paper.reasons["eta_control"]
    job = client.simulate(network=TREE, model="lorenz", coupling="x->y", epsilon=2.5, stability=8.16,
                          control={"eta": 0.0, "clusters": [2]}, sweep=("eta", [0.0, 6.0]), seed=0,
                          t_transient=20.0, t_measure=20.0)
    predicted = job.result(timeout=300).predicted
    assert predicted.eta_induce == pytest.approx(4.98, abs=0.005)
    assert predicted.cluster_eta[1:] == pytest.approx([4.98, 4.98], abs=0.005)
    assert predicted.eta_control is None and predicted.reasons["eta_control"] == res.paper.reasons["eta_control"]
