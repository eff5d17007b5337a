"""Issue 18, "Done when": on pandapower's case2869pegase (through ``syncpin.from_pandapower``, unit weights)
the sweep's CSV, plot, CLI table and ``reasons`` are bounded by the non-trivial clusters.

A short eta sweep (3 values, transients of one time unit: the numbers do not matter here, their count does)
through the real service (``live_service``: uvicorn, embedded Redis, two worker processes). The number of
non-trivial clusters is counted from ``POST /v1/analyses``'s clusters, a different endpoint from the outputs
under test; the trajectory prediction is left out (``predict_trajectory: false``: at grid size it is item 1
of the issue, not this one)."""
from __future__ import annotations

import csv
import io
import re

import httpx
import pytest

import syncpin
from syncpin import plot, wire
from syncpin.cli import format_points

pytest.importorskip("pandapower")
pytest.importorskip("matplotlib")


@pytest.fixture(scope="module")
def grid():
    import pandapower.networks as pn

    return syncpin.from_pandapower(pn.case2869pegase())


def test_case2869pegase_outputs_are_bounded_by_the_nontrivial_clusters(live_service, grid):
    with syncpin.Client(live_service) as client:
        analysis = client.analyze(network=grid.network)
    clusters = analysis.clusters
    nontrivial = [k for k, c in enumerate(clusters) if len(c) > 1]
    single = len(clusters) - len(nontrivial)
    assert len(clusters) > 2000 and 100 < len(nontrivial) < 500  # the grid of the issue: mostly single nodes
    summary = analysis.symmetry.summary
    assert summary.num_nontrivial_clusters == len(nontrivial) and summary.num_single_node_clusters == single

    body = syncpin._requests.simulation_request(
        grid.network, "lorenz", "x->y", 1.0, pattern=None, control={"eta": 0.0},
        sweep={"parameter": "eta", "values": [0.0, 5.0, 10.0]}, stability={"sigma_c": 8.3}, state=None,
        t_transient=1.0, t_measure=1.0)
    body["predict_trajectory"] = False
    with httpx.Client(base_url=live_service, timeout=120) as http:
        r = http.post("/v1/simulations", json=body)
        assert r.status_code == 202, r.text
        job = r.json()["id"]
        points, result = _wait(http, job, live_service)

        # CSV: one column per non-trivial cluster (and its controller); a header counts the rest
        r = http.get(f"/v1/simulations/{job}/points.csv")
        head = next(csv.reader(io.StringIO(r.text)))
        assert len([h for h in head if h.startswith("cluster_error_")]) == len(nontrivial)
        assert len([h for h in head if h.startswith("controller_error_")]) == len(nontrivial)
        assert [int(re.match(r"cluster_error_(\d+)", h).group(1)) for h in head if h.startswith("cluster_")] == nontrivial
        assert r.headers["x-syncpin-left-out"].startswith(f"not shown: {single} single-node clusters")
        assert '"' in head[2]  # bus names beside the ids
        everything = http.get(f"/v1/simulations/{job}/points.csv", params={"all": "true"})
        assert len([h for h in next(csv.reader(io.StringIO(everything.text))) if h.startswith("cluster_error_")]) \
            == len(clusters)

        # the service's plot: the legend counts the single nodes and names at most LEGEND_ENTRIES clusters
        svg = http.get(f"/v1/simulations/{job}/plot.svg").text
        assert f"{single} single-node clusters not drawn" in svg
        assert f"+{len(nontrivial) - plot.LEGEND_ENTRIES} more clusters drawn" in svg

    # reasons: per-cluster entries for non-trivial clusters only, the single nodes in one entry
    for thresholds in (result.measured, result.predicted):
        per_cluster = [k for k in thresholds.reasons if k.startswith("cluster_eta[")]
        assert len(per_cluster) <= len(nontrivial)
        assert {int(k[12:-1]) for k in per_cluster} <= set(nontrivial)
        assert thresholds.reasons["single_node_clusters"].startswith(f"{single} single-node clusters")
    assert len(result.measured.reasons) <= len(nontrivial) + 10

    # the CLI's table and the SDK's figure
    table = format_points(points, "eta", clusters).split("\n")
    assert len(table[0].split()) == 1 + 2 * len(nontrivial) + 1  # eta, dx^, dx~ per non-trivial cluster, dx^net
    assert table[-1].startswith(f"not shown: {single} single-node clusters")
    fig = plot.sweep(points, result, clusters=clusters, labels=grid.network["labels"])
    curves = [l for l in fig.axes[0].get_lines() if l.get_label().startswith("cluster")]
    assert len(curves) == len(nontrivial)
    assert len([t for t in fig.legends[0].get_texts() if t.get_text().startswith("cluster")]) == plot.LEGEND_ENTRIES
    assert len(fig.axes[0].texts) <= plot.LINE_LABELS


def _wait(http, job, live_service, timeout=900.0):
    """The job's points (in the sweep's order) and result, read with the SDK's job handle (SSE)."""
    with syncpin.Client(live_service) as client:
        handle = client.job(job)
        points = [e.data for e in handle.events(timeout=timeout) if e.type == "point"]
        result = handle.result()
    assert len(points) == 3
    return syncpin.sorted_points(points), result
