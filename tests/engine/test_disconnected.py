"""Disconnected networks (issue 9 item 1), in the engine: W's zero eigenvalue (one per component) splits
between D (one per component of the quotient network, eq. 8) and B (components the pattern maps onto each
other), so for any disconnected network lambda_s2 = 0 or lambda_min = 0, and never structurally stable."""
import numpy as np
import pytest

from engine.analysis import analyze
from engine.network import network_from_edges
from engine.thresholds import Stability, epsilon_intervals


def random_components(sizes, seed):
    """Connected random graphs (a random tree plus extra links) of the given sizes, side by side."""
    rng = np.random.default_rng(seed)
    edges, start = [], 0
    for n in sizes:
        for v in range(1, n):
            edges.append((start + v, start + int(rng.integers(0, v)), float(rng.integers(1, 4))))
        for _ in range(n):
            a, b = rng.choice(n, size=2, replace=False)
            edges.append((start + int(a), start + int(b), float(rng.integers(1, 4))))
        start += n
    return network_from_edges(start, edges, parallel_edges="max")


@pytest.mark.parametrize("sizes", [(700, 650), (150, 160, 170, 180, 190, 200, 210, 220)])
def test_quotient_components_give_zero_lambda_s2_on_the_sparse_path(sizes):
    # More than 1000 clusters: D's spectrum comes from shift-invert Lanczos (engine.laplacian), which must
    # count one zero per component of the quotient.
    net = random_components(sizes, seed=len(sizes))
    a = analyze(net, stability=Stability.threshold(8.3), epsilon=1.0)
    assert a.num_components == len(sizes) and len(a.clusters) > 1000
    assert not a.synchronous_eigenvalues_complete
    zeros = int(np.sum(a.synchronous_eigenvalues == 0))
    assert zeros == min(len(sizes), 6)  # Lanczos lists the 6 nearest 0 (+ the most negative)
    assert a.lambda_s2 == 0.0 and a.structurally_stable is False
    assert "quotient network" in a.reasons["structurally_stable"]
    assert a.eta_control == pytest.approx(8.3)  # eq. 13: sigma_c / eps
    assert a.eta_induce == pytest.approx(8.3 - a.lambda_min)  # eq. 12


def test_a_zero_mode_is_never_stable_without_control():
    # sigma = 0 lies outside every open stable interval, so no epsilon stabilises a zero mode.
    assert epsilon_intervals(np.array([0.0, 2.0]), Stability.threshold(8.3)) == []
    assert epsilon_intervals(np.array([2.0]), Stability.threshold(8.3)) == [(4.15, None)]
