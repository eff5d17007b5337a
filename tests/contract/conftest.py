"""Contract suite: the reference numbers of docs/paper-notes.md, reference numbers, through the SDK against a live service.

Nothing here imports the engine: every number comes over HTTP from ``live_service`` (tests/conftest.py).
The paper numbers nodes from 1; the wire from 0, so paper node k is wire node k - 1.
"""

from __future__ import annotations

import math

import pytest

import syncpin


def paper_ids(clusters):
    """Wire clusters -> the paper's 1-based node sets."""
    return [sorted(i + 1 for i in c) for c in clusters]


def wire_clusters(paper_clusters):
    return [sorted(i - 1 for i in c) for c in paper_clusters]


@pytest.fixture(scope="module")
def api(live_service):
    with syncpin.Client(live_service, timeout=300) as c:
        yield c


@pytest.fixture(scope="session")
def six_node():
    """Fig. 3(a): ring 1..6 (weight 1), shortcuts 1-4 (weight 0.8), 2-6 and 3-5 (weight 1)."""
    ring = [(k, k % 6 + 1) for k in range(1, 7)]
    return syncpin.from_edges(ring + [(1, 4, 0.8), (2, 6), (3, 5)], one_based=True)


@pytest.fixture(scope="session")
def nepal():
    """The Nepal power grid as reconstructed in docs/paper-notes.md erratum 6 (15 nodes, 62 unweighted links)."""
    v1, v2, v3 = range(1, 6), range(6, 9), range(9, 14)
    edges = set()

    def link(a, b):
        edges.add((min(a, b), max(a, b)))

    for group in (v1, v2, v3):  # V1, V2, V3 are complete graphs
        for a in group:
            for b in group:
                if a < b:
                    link(a, b)
    for a in v2:  # every V2 node links to every V1 and every V3 node
        for b in list(v1) + list(v3):
            link(a, b)
    for b in list(v2) + list(v3):  # node 14 links to all of V2 and V3
        link(14, b)
    link(14, 15)  # node 15 hangs on 14
    return syncpin.from_edges(sorted(edges), one_based=True)


S1_PAPER = [[1], [2, 6], [3, 5], [4]]        # reflection symmetry S1, Sec. IV.A
S3_PAPER = [[1, 4], [2, 5], [3, 6]]          # 180-degree rotation S3, Sec. IV.A
NEPAL_PAPER = [[1, 2, 3, 4, 5], [6, 7, 8], [9, 10, 11, 12, 13], [14], [15]]


def window_rate(t_transient, t_measure, tolerance):
    """The decay rate r at which an error of the attractor's size, averaged over the measuring window after the
    transient, is tolerance: e^{-r t_tr} (1 - e^{-r t_me}) / (r t_me) = tolerance (bisection, independent of
    the engine's root finder)."""
    def avg(r):
        return math.exp(-r * t_transient) * -math.expm1(-r * t_measure) / (r * t_measure)
    lo, hi = 1e-9, 10.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if avg(mid) > tolerance else (lo, mid)
    return 0.5 * (lo + hi)
