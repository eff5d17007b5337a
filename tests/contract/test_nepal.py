"""The Nepal power grid through the SDK: Sec. IV.B, eqs. (24)-(29), Fig. 4 (network: docs/paper-notes.md erratum 6)."""

from __future__ import annotations

import pytest

from .conftest import NEPAL_PAPER, paper_ids

LORENZ_SIGMA_C = 8.3
EPS = 0.3  # the reference state of Fig. 4(d)


@pytest.fixture(scope="module")
def analysis(api, nepal):
    return api.analyze(network=nepal, stability=LORENZ_SIGMA_C, epsilon=EPS)


def test_network_size_and_group_order(analysis):
    """Sec. IV.B: 15 nodes, 62 links, 86400 permutation symmetries (exact, as a string on the wire)."""
    assert analysis.num_nodes == 15 and analysis.num_edges == 62
    assert analysis.symmetry.group_order == "86400"
    assert analysis.symmetry.log10_group_order == pytest.approx(4.936514, abs=1e-5)


def test_orbits_are_v1_to_v5(analysis):
    """Sec. IV.B / Fig. 4(a): the orbits are V1 = {1..5}, V2 = {6,7,8}, V3 = {9..13}, V4 = {14}, V5 = {15}."""
    assert paper_ids(analysis.clusters) == NEPAL_PAPER


def test_control_matrix_eq26(analysis):
    """Eq. (26): the control network of Fig. 4(c), c_lm of eq. (2) with the Laplacian diagonal (errata 5)."""
    expected = [[-3, 3, 0, 0, 0], [5, -11, 5, 1, 0], [0, 3, -4, 1, 0], [0, 3, 5, -9, 1], [0, 0, 0, 1, -1]]
    for row, want in zip(analysis.control_matrix, expected):
        assert row == pytest.approx(want, abs=1e-9)


def test_transverse_eigenvalues_eq27(analysis):
    """B of eq. (27) is diagonal: -8 (x4, V1), -14 (x2, V2), -9 (x4, V3); no block couples two clusters (the
    finest blocks are one mode each)."""
    by_cluster = {}
    for b in analysis.transverse_blocks:
        assert len(b.clusters) == 1 and len(b.eigenvalues) == 1
        by_cluster.setdefault(tuple(b.clusters), []).extend(b.eigenvalues)
    by_cluster = {k: sorted(v) for k, v in by_cluster.items()}
    assert by_cluster[(0,)] == pytest.approx([-8] * 4, abs=1e-6)
    assert by_cluster[(1,)] == pytest.approx([-14] * 2, abs=1e-6)
    assert by_cluster[(2,)] == pytest.approx([-9] * 4, abs=1e-6)
    assert analysis.lambda_min == pytest.approx(8, abs=1e-6)


def test_thresholds_at_eps_0_3(analysis):
    """Eq. (12): 8.3/0.3 - 8 = 19.7 ("eta_3 ~ 20"); eq. (13): 8.3/0.3 = 27.7 ("eta_4 ~ 28"). The paper
    rounds to integers, so the tolerance is 0.5."""
    assert analysis.eta_induce == pytest.approx(20, abs=0.5)
    assert analysis.eta_control == pytest.approx(28, abs=0.5)
    assert analysis.eta_induce == pytest.approx(LORENZ_SIGMA_C / EPS - 8, abs=1e-6)


def test_per_cluster_thresholds_eq29(analysis):
    """Eq. (29) per cluster (errata 9): V2 (lambda -14) -> 14, V3 (lambda -9) -> 19, to 0.5."""
    eta = {c.cluster: c.eta for c in analysis.cluster_thresholds}
    assert eta[1] == pytest.approx(14, abs=0.5)
    assert eta[2] == pytest.approx(19, abs=0.5)
    assert eta[0] == pytest.approx(analysis.eta_induce, abs=1e-6)  # V1 (-8) is the last to lock
    assert sorted(eta) == [0, 1, 2]  # V4, V5 are single nodes: no transverse modes, no threshold
