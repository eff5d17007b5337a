"""Issue 11 item 1 through the live service: finest transverse blocks and per-cluster thresholds (eq. 29)."""
import math

import pytest

import syncpin


def test_ab_network_cluster_thresholds(api):
    """Issue 11: A = {0,1}, B = {2,3,4,5}; blocks {-10,-13} (A and B), {-1} and {-11} (B only); at sigma_c 8.16
    and eps 1, A needs eta 0 and B 7.16."""
    net = syncpin.from_edges([(0, 2, 1), (0, 3, 1), (1, 4, 1), (1, 5, 1), (0, 1, 5), (2, 4, 5), (3, 5, 5)])
    a = api.analyze(network=net, pattern=[[0, 1], [2, 3, 4, 5]], stability=8.16, epsilon=1.0)
    blocks = sorted((tuple(b.clusters), tuple(round(v, 9) for v in b.eigenvalues)) for b in a.transverse_blocks)
    assert blocks == [((0, 1), (-10.0, -13.0)), ((1,), (-11.0,)), ((1,), (-1.0,))]
    eta = {c.cluster: c.eta for c in a.cluster_thresholds}
    assert eta == pytest.approx({0: 0.0, 1: 7.16}, abs=1e-9)


def test_pecora_network_blocks(api):
    """Pecora et al. (2014) Fig. 1 (edge list as in Zhang & Motter 2020): blocks 2, 1, 1, 1, 1, the 2-block
    with eigenvalues (-19 +- sqrt 5)/2."""
    missing = {(1, 5), (2, 7), (3, 9), (5, 11), (8, 10), (10, 11)}
    edges = [(i, j) for i in range(1, 12) for j in range(i + 1, 12) if (i, j) not in missing]
    a = api.analyze(network=syncpin.from_edges(edges, one_based=True))
    assert sorted(len(b.eigenvalues) for b in a.transverse_blocks) == [1, 1, 1, 1, 2]
    (two,) = [b for b in a.transverse_blocks if len(b.eigenvalues) == 2]
    assert two.eigenvalues == pytest.approx([(-19 + math.sqrt(5)) / 2, (-19 - math.sqrt(5)) / 2], abs=1e-9)


def test_schaub_partition_accepted(api):
    """Schaub et al. (2016): {3, 6} against the rest (1-based) is admissible for Laplacian coupling although no
    symmetry produces it; the service accepts it as given clusters."""
    net = syncpin.from_edges([(1, 2), (1, 3), (2, 3), (3, 4), (4, 5), (5, 6), (6, 7), (6, 8)], one_based=True)
    a = api.analyze(network=net, pattern=[[2, 5], [0, 1, 3, 4, 6, 7]])
    assert sorted(map(sorted, a.clusters)) == [[0, 1, 3, 4, 6, 7], [2, 5]]
    assert a.coupling_residual < 1e-12
