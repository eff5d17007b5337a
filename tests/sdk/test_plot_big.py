"""``syncpin.plot`` on a grid-sized sweep (issue 18): only the non-trivial clusters are drawn, the legend is
outside the axes and capped, and no two labels of the predicted-threshold lines overlap.

The sweep is synthetic (a figure's input is plain data): 300 clusters of which every third has two nodes,
per-cluster eq. (29) thresholds spread over a few close values, as on a grid where hundreds of twin
clusters share one eta."""
from __future__ import annotations

import random

import pytest

pytest.importorskip("matplotlib", reason="syncpin[plot] needs matplotlib")
from syncpin import plot  # noqa: E402

M = 300
CLUSTERS = [[2 * k, 2 * k + 1] if k % 3 == 0 else [2 * k] for k in range(M)]
NONTRIVIAL = [k for k, c in enumerate(CLUSTERS) if len(c) > 1]
LABELS = [f"bus {i}" for i in range(2 * M)]


def _sweep():
    rng = random.Random(1)
    values = [0.0, 2.0, 4.0, 6.0, 8.0, 10.0]
    points = [{"value": v, "index": i, "cluster_errors": [rng.random() if len(c) > 1 else 0.0 for c in CLUSTERS],
               "controller_errors": [rng.random() for _ in CLUSTERS], "network_error": 1.0}
              for i, v in enumerate(values)]
    eta = [rng.choice([4.98, 4.99, 5.0, 7.5, 9.1]) if len(c) > 1 else None for c in CLUSTERS]
    result = {"kind": "sweep", "parameter": "eta",
              "predicted": {"eta_induce": 5.0, "eta_control": 8.3, "cluster_eta": eta}}
    return points, result


def _boxes_overlap(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def test_a_big_sweep_draws_the_nontrivial_clusters_with_a_capped_legend_outside_and_no_overlapping_labels():
    points, result = _sweep()
    fig = plot.sweep(points, result, clusters=CLUSTERS, labels=LABELS)
    ax = fig.axes[0]
    named = [l.get_label() for l in ax.get_lines() if l.get_label().startswith("cluster")]
    assert len(named) == len(NONTRIVIAL)  # one curve per non-trivial cluster, none for the single nodes
    assert named[0] == 'cluster 0 {0 "bus 0", 1 "bus 1"}'  # labels beside the ids
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    (legend,) = fig.legends
    texts = [t.get_text() for t in legend.get_texts()]
    assert len([t for t in texts if t.startswith("cluster")]) == plot.LEGEND_ENTRIES
    assert f"+{len(NONTRIVIAL) - plot.LEGEND_ENTRIES} more clusters drawn" in texts
    assert f"{M - len(NONTRIVIAL)} single-node clusters not drawn" in texts
    assert not _boxes_overlap(legend.get_window_extent(renderer), ax.get_window_extent(renderer))
    assert ax.get_position().width > 0.5  # the legend beside the data does not squeeze it away
    notes = [t for t in ax.texts]
    assert 1 <= len(notes) <= plot.LINE_LABELS
    boxes = [t.get_window_extent(renderer) for t in notes]
    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            assert not _boxes_overlap(boxes[i], boxes[j]), (notes[i].get_text(), notes[j].get_text())
    assert any(t.get_text().startswith("eta_induce") for t in notes)


def test_all_clusters_draws_every_cluster():
    points, result = _sweep()
    ax = plot.sweep(points, result, clusters=CLUSTERS, all_clusters=True).axes[0]
    assert len([l for l in ax.get_lines() if l.get_label().startswith("cluster")]) == M
