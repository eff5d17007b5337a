"""How a sweep is cut into tasks (``service.sweeps.sweep_chunks``), and that a live service cuts it by its
live workers: few wide tasks (a task's values are the lanes of one kernel call, whose time grows far slower
than its lane count), at least one per worker."""
from __future__ import annotations

import httpx
import pytest
import redis
from svc_helpers import read_events, wait_for

from service.sweeps import sweep_chunks, sweep_tasks, task_seed


@pytest.mark.parametrize("n, chunk, workers, sizes", [
    (50, 32, 2, [25, 25]),          # the Nepal sweep on two workers: one task each
    (12, 32, 2, [6, 6]),
    (1000, 32, 2, [32] * 8 + [31] * 24),  # never more than chunk values per task
    (3, 32, 8, [1, 1, 1]),          # not more tasks than values
    (12, 4, 0, [4, 4, 4]),          # no live worker known: by chunk alone
    (1, 32, 0, [1]),
])
def test_sweep_chunks(n, chunk, workers, sizes):
    ranges = sweep_chunks(n, chunk, workers)
    assert [hi - lo for lo, hi in ranges] == sizes
    assert ranges[0][0] == 0 and ranges[-1][1] == n and all(a[1] == b[0] for a, b in zip(ranges, ranges[1:]))


@pytest.mark.parametrize("n_values, n_seeds, chunk, workers", [(10, 3, 4, 2), (7, 1, 32, 8), (5, 4, 2, 0)])
def test_the_route_and_the_worker_number_the_points_alike(n_values, n_seeds, chunk, workers):
    """The tasks the route queues (sweep_tasks) cover the values x seeds list once, none straddles two seeds,
    and the worker (task_seed) reads each point back as the same (seed, value) pair."""
    tasks = sweep_tasks(n_values, n_seeds, chunk, workers)
    assert tasks[0][0] == 0 and tasks[-1][1] == n_values * n_seeds
    assert all(a[1] == b[0] for a, b in zip(tasks, tasks[1:]))
    pairs = []
    for lo, hi in tasks:
        seed_pos, base = task_seed(lo, n_values)
        assert (hi - 1) // n_values == seed_pos  # one seed per task
        pairs += [(seed_pos, g - base) for g in range(lo, hi)]
    assert pairs == [(s, v) for s in range(n_seeds) for v in range(n_values)]
    assert sweep_tasks(0, 1, chunk, workers) == [(0, 0)]  # a single run is one task


def test_a_sweep_gets_one_task_per_live_worker(service_factory, worker_factory, redis_url):
    api = service_factory(redis_url=redis_url, workers=0, key_prefix="chunks1")
    r = redis.Redis.from_url(redis_url, decode_responses=True)
    for _ in range(2):
        worker_factory(redis_url, key_prefix="chunks1")
    wait_for(lambda: r.hlen("chunks1:workers") >= 2, timeout=60)
    body = {"network": {"num_nodes": 6, "edges": [[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 0]]},
            "model": {"name": "lorenz"}, "coupling": [[0, 0, 0], [1, 0, 0], [0, 0, 0]], "epsilon": 1,
            "sweep": {"parameter": "eta", "values": [float(v) for v in range(10)]}, "t_transient": 1,
            "t_measure": 5.0}
    job = httpx.post(api.url + "/v1/simulations", json=body, timeout=60).json()["id"]
    events = read_events(api.url, job)
    assert events[-1].data == {"status": "succeeded"}
    assert sorted(e.data["index"] for e in events if e.event == "point") == list(range(10))
    assert r.hget(f"chunks1:job:{job}", "num_tasks") == "2"
