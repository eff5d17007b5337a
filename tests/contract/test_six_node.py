"""The 6-node network of Fig. 3 through the SDK: Sec. IV.A, eqs. (14)-(23) and the thresholds (12), (13).

Tolerances: the paper prints eigenvalues to 2-3 significant digits, so eigenvalues are compared to 0.01
(0.05 where the paper prints one decimal, "-4.7"); thresholds computed from eqs. (12)-(13) to 0.01.
"""

from __future__ import annotations

import pytest

from .conftest import S1_PAPER, S3_PAPER, paper_ids, wire_clusters

LORENZ_SIGMA_C = 8.3  # Sec. IV.A, quoted from the MSF literature (docs/paper-notes.md, erratum 10)


def _transverse(a):
    return sorted((v for b in a.transverse_blocks for v in b.eigenvalues), reverse=True)


def test_symmetry_group_of_fig3a(api, six_node):
    """Fig. 3(a): two reflections S1, S2 and the rotation S3 -> |Aut| = 4, orbits {1,4}, {2,3,5,6}."""
    a = api.analyze(network=six_node)
    assert a.num_nodes == 6 and a.num_edges == 9
    assert a.symmetry.group_order == "4"
    assert sorted(paper_ids(a.symmetry.orbits)) == [[1, 4], [2, 3, 5, 6]]


def test_s1_control_matrix_eq14(api, six_node):
    """Eq. (14): the control network of Fig. 3(c) for S1."""
    a = api.analyze(network=six_node, pattern=wire_clusters(S1_PAPER), stability=LORENZ_SIGMA_C, epsilon=1.0)
    assert paper_ids(a.clusters) == S1_PAPER
    expected = [[-2.8, 2, 0, 0.8], [1, -2, 1, 0], [0, 1, -2, 1], [0.8, 0, 2, -2.8]]  # eq. (14)
    for row, want in zip(a.control_matrix, expected):
        assert row == pytest.approx(want, abs=1e-9)


def test_s1_as_subgroup_orbits_gives_the_same_clusters(api, six_node):
    """S1 maps 2<->6, 3<->5 (paper ids); as an image list on wire ids: [0, 5, 4, 3, 2, 1]."""
    a = api.analyze(network=six_node, pattern={"kind": "subgroup", "generators": [[0, 5, 4, 3, 2, 1]]})
    assert paper_ids(a.clusters) == S1_PAPER


def test_s1_spectra_and_thresholds(api, six_node):
    """Eqs. (18)-(19) and (12)-(13) for S1 at eps = 1, sigma_c = 8.3 (Sec. IV.A)."""
    a = api.analyze(network=six_node, pattern=wire_clusters(S1_PAPER), stability=LORENZ_SIGMA_C, epsilon=1.0)
    assert _transverse(a) == pytest.approx([-3, -5], abs=0.01)                        # B, eq. (18)
    assert a.synchronous_eigenvalues == pytest.approx([0, -1.85, -3, -4.75], abs=0.01)  # D, eq. (19)
    # C is similar to D (Sec. III): same spectrum.
    assert a.control_eigenvalues == pytest.approx(a.synchronous_eigenvalues, abs=1e-6)
    assert a.lambda_min == pytest.approx(3, abs=0.01)
    assert a.structurally_stable is True
    assert a.eta_induce == pytest.approx(5.3, abs=0.01)   # eq. (12): 8.3 - 3
    assert a.eta_control == pytest.approx(8.3, abs=0.01)  # eq. (13): 8.3 / 1
    # Uncontrolled window (Sec. III): (sigma_c / lambda_min, sigma_c / |lambda_s2|) = (2.77, 4.48);
    # Fig. 3(b) measures (2.6, 4.5), within 0.2.
    lo, hi = a.epsilon_window
    assert lo == pytest.approx(LORENZ_SIGMA_C / a.lambda_min, rel=1e-6)
    assert hi == pytest.approx(LORENZ_SIGMA_C / a.lambda_s2, rel=1e-6)
    assert lo == pytest.approx(2.6, abs=0.2) and hi == pytest.approx(4.5, abs=0.2)


def test_s3_control_matrix_eq20(api, six_node):
    """Eq. (20): the control network of Fig. 3(e) for S3."""
    a = api.analyze(network=six_node, pattern=wire_clusters(S3_PAPER), stability=LORENZ_SIGMA_C, epsilon=1.0)
    assert paper_ids(a.clusters) == S3_PAPER
    expected = [[-2, 1, 1], [1, -3, 2], [1, 2, -3]]  # eq. (20)
    for row, want in zip(a.control_matrix, expected):
        assert row == pytest.approx(want, abs=1e-9)


def test_s3_spectra_intertwined_block_and_thresholds(api, six_node):
    """Eqs. (22)-(23) and (12)-(13) for S3 at eps = 1, sigma_c = 8.3 (Sec. IV.A), S3 as a subgroup."""
    a = api.analyze(network=six_node, pattern={"kind": "subgroup", "generators": [[3, 4, 5, 0, 1, 2]]},
                    stability=LORENZ_SIGMA_C, epsilon=1.0)
    assert paper_ids(a.clusters) == S3_PAPER
    t = _transverse(a)
    assert t[:2] == pytest.approx([-1.85, -3], abs=0.01) and t[2] == pytest.approx(-4.7, abs=0.05)  # eq. (22)
    # Errata 8: B of eq. (22) couples all three clusters -- one transverse block, not three.
    assert len(a.transverse_blocks) == 1 and sorted(a.transverse_blocks[0].clusters) == [0, 1, 2]
    assert a.synchronous_eigenvalues == pytest.approx([0, -3, -5], abs=0.01)  # D, eq. (23)
    assert a.structurally_stable is False  # lambda_min = 1.85 < |lambda_s2| = 3 (Sec. IV.A)
    assert a.epsilon_window is None
    assert a.eta_induce == pytest.approx(6.4, abs=0.06)   # eq. (12): 8.3 - 1.85 = 6.45, printed 6.4
    assert a.eta_control == pytest.approx(8.3, abs=0.01)  # eq. (13)


def test_hr_experiment_thresholds(api, six_node):
    """Sec. IV.C: HR circuits on Fig. 3(a), pattern S3, eps = 1.53, sigma_c = 9.5 (errata 11) ->
    eta_1 = 9.5/1.53 - 1.85 = 4.4 and eta_2 = 9.5/1.53 = 6.2 (eqs. 12, 13), printed to one decimal."""
    a = api.analyze(network=six_node, pattern=wire_clusters(S3_PAPER), stability={"sigma_c": 9.5}, epsilon=1.53)
    assert a.eta_induce == pytest.approx(4.4, abs=0.05)
    assert a.eta_control == pytest.approx(6.2, abs=0.05)
