"""How a sweep is numbered and cut into tasks, for the route that queues it (service/api/simulations.py) and
the worker that runs a task (service/jobs.py).

A sweep over ``V`` values and ``S`` seeds is one list of ``V x S`` points, seed after seed: point ``g`` is
value ``g % V`` of seed position ``g // V``. A task is a range ``[lo, hi)`` of that list, and no task straddles
two seeds, so that each task is one kernel call of one seed. A single run is one task, ``(0, 0)``.
"""
from __future__ import annotations


def sweep_chunks(num_values: int, chunk: int, workers: int = 1) -> list[tuple[int, int]]:
    """Value index ranges [lo, hi) of the tasks of a sweep: at most ``chunk`` values per task, and at least
    one task per worker (when there are values enough), in tasks of near-equal size.

    A task's values are the lanes of one kernel call, whose time grows far slower than its lane count (at
    Nepal size, 25 lanes take about as long as 4), so few wide tasks beat many narrow ones; one per worker
    keeps every worker busy."""
    if num_values <= 0:
        return []
    tasks = max(-(-num_values // max(1, chunk)), min(num_values, max(1, workers)))
    base, extra = divmod(num_values, tasks)
    out, lo = [], 0
    for k in range(tasks):
        hi = lo + base + (k < extra)
        out.append((lo, hi))
        lo = hi
    return out


def sweep_tasks(num_values: int, num_seeds: int, chunk: int, workers: int = 1) -> list[tuple[int, int]]:
    """The tasks ``[lo, hi)`` of a sweep of ``num_values`` values over ``num_seeds`` seeds: each seed's values cut
    by :func:`sweep_chunks`, as positions in the values x seeds list; ``[(0, 0)]`` for a single run (no values)."""
    if num_values <= 0:
        return [(0, 0)]
    return [(k * num_values + lo, k * num_values + hi) for k in range(max(1, num_seeds))
            for lo, hi in sweep_chunks(num_values, chunk, workers)]


def task_seed(lo: int, num_values: int) -> tuple[int, int]:
    """(seed position, position of that seed's first point) of the task starting at point ``lo``: point ``g``
    of the task is value ``g - base`` of the seed."""
    seed_position = lo // num_values
    return seed_position, seed_position * num_values
