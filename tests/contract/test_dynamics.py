"""Verification runs that the old limits and the old absolute lock tolerance got wrong (issues 10, 11).

- A network of the US power grid's size (4941 nodes, the grid itself is not shipped) was refused by a node
  count; it is limited by cost now, and a few eta values with short times run as a job that streams its
  points.
- Hindmarsh-Rose (eq. 30): an absolute tolerance of 0.1 read locks that its error traces do not show; the
  tolerance relative to the attractor's scale reads them where the traces lock (issue 11 item 3).
"""
from __future__ import annotations

import random

import pytest

import syncpin

from .conftest import wire_clusters

LORENZ = {"name": "lorenz", "params": {"sigma": 10, "rho": 35, "beta": 8 / 3}}
X_TO_Y = [[0, 0, 0], [1, 0, 0], [0, 0, 0]]
X_TO_X = [[1, 0, 0], [0, 0, 0], [0, 0, 0]]


def grid_like(num_nodes: int = 4941, num_edges: int = 6594, seed: int = 7):
    """A connected sparse network of the US grid's size (4941 nodes, 6594 links, mean degree 2.67): a random
    tree plus random chords. Its leaves hanging on one node are twins, so its orbits are non-trivial."""
    rng = random.Random(seed)
    edges = {(rng.randrange(v), v) for v in range(1, num_nodes)}
    while len(edges) < num_edges:
        a, b = rng.randrange(num_nodes), rng.randrange(num_nodes)
        if a != b:
            edges.add((min(a, b), max(a, b)))
    return syncpin.from_edges(sorted(edges))


def test_a_us_grid_sized_verification_runs_as_a_job_and_streams_its_points(api):
    net = grid_like()
    analysis = api.analyze(network=net)
    assert analysis.num_nodes == 4941 and any(len(c) > 1 for c in analysis.clusters)
    etas = [0.0, 10.0, 20.0]
    job = api.simulate(network=net, model=LORENZ, coupling=X_TO_Y, epsilon=0.1, control=0.0,
                       sweep=("eta", etas), t_transient=0.0, t_measure=2.0, seed=1)
    events = list(job.events(timeout=300))
    assert events[-1].type == "end" and events[-1].data.status == "succeeded", events[-3:]
    points = [ev.data for ev in events if ev.type == "point"]
    assert sorted(p.value for p in points) == etas
    assert all(len(p.cluster_errors) == len(analysis.clusters) for p in points)
    result = job.result()
    assert result.num_points == 3 and result.measured.tolerance > 0


def test_hindmarsh_rose_locks_where_its_error_traces_do(api, six_node):
    """Issue 11 item 3: HR, S3 ({0,3},{1,4},{2,5} 0-based), x->x, eps = 0.1: the error traces lock at
    eta 6.0 (induced) and 7.5 (controlled); expected induced in [5.5, 6.5] and controlled in [7.0, 8.0]
    (the issue's windows), as the median over seeds 0-2, each seed's points streamed with its seed.
    HR's slow variable (r = 0.006) converges over hundreds of time units: transient 1000, measure 500."""
    values = syncpin.linspace(4.0, 10.0, 25)
    job = api.simulate(network=six_node, pattern=wire_clusters([[1, 4], [2, 5], [3, 6]]),
                       model="hindmarsh_rose", coupling=X_TO_X, epsilon=0.1, control=0.0,
                       sweep=("eta", values), t_transient=1000.0, t_measure=500.0, seeds=[0, 1, 2])
    points = [ev.data for ev in job.events(timeout=600) if ev.type == "point"]
    assert sorted((p.seed, p.index) for p in points) == [(s, i) for s in (0, 1, 2) for i in range(25)]
    m = job.result(timeout=60).measured
    assert m.seeds == [0, 1, 2] and m.relative_tolerance == pytest.approx(0.005)
    assert 5.5 <= m.eta_induce <= 6.5, m
    assert 7.0 <= m.eta_control <= 8.0, m
    assert m.spread.eta_control[0] <= m.eta_control <= m.spread.eta_control[1]
