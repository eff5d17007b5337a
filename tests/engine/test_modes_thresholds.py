"""Mode spectra (eqs. 8, 18-19, 22-23, 27-28) and thresholds (eqs. 12, 13, 29): the reference numbers of docs/paper-notes.md."""
import numpy as np
import pytest

from engine.analysis import analyze
from engine.errors import InvalidInput
from engine.examples import SIX_NODE_PATTERNS, nepal_network, six_node_network
from engine.modes import mode_spectra, synchronous_matrix, transverse_matrix
from engine.patterns import given_pattern, orbit_pattern
from engine.thresholds import Stability, eta_intervals

LORENZ = Stability.threshold(8.3)  # sigma_c of the Lorenz x -> y coupling quoted in Sec. IV.A


def six(name):
    net = six_node_network()
    return net, given_pattern(net, SIX_NODE_PATTERNS[name])


def test_s1_spectra_eqs_18_19():
    net, p = six("S1")
    m = mode_spectra(net, p)
    np.testing.assert_allclose(m.transverse_eigenvalues, [-3, -5], atol=1e-12)        # eq. (18)
    np.testing.assert_allclose(m.synchronous_eigenvalues, [0, -1.85, -3, -4.75], atol=0.01)  # eq. (19)
    # D in the paper's basis order (1, 4, (2,6), (3,5)) is eq. (19) to the printed 4 decimals.
    d = synchronous_matrix(net, p).toarray()[np.ix_([0, 3, 1, 2], [0, 3, 1, 2])]
    np.testing.assert_allclose(d, [[-2.8, 0.8, 1.4142, 0], [0.8, -2.8, 0, 1.4142],
                                   [1.4142, 0, -2, 1], [0, 1.4142, 1, -2]], atol=1e-4)
    assert m.coupling_residual < 1e-12


def test_s3_spectra_eqs_22_23_and_intertwined_clusters():
    net, p = six("S3")
    m = mode_spectra(net, p)
    np.testing.assert_allclose(m.transverse_eigenvalues, [-1.85, -3, -4.7], atol=0.05)  # eq. (22), printed 2-3 digits
    np.testing.assert_allclose(m.synchronous_eigenvalues, [0, -3, -5], atol=1e-12)     # eq. (23)
    # Erratum 8: B of S3 couples all three clusters: one transverse block, not three.
    assert [b.clusters for b in m.transverse_blocks] == [(0, 1, 2)]
    d = synchronous_matrix(net, p).toarray()[np.ix_([1, 2, 0], [1, 2, 0])]
    np.testing.assert_allclose(d, [[-3, 2, 1], [2, -3, 1], [1, 1, -2]], atol=1e-12)  # eq. (23)


def test_nepal_spectra_eqs_27_28():
    net = nepal_network()
    m = mode_spectra(net, orbit_pattern(net))
    # Eq. (27): B is diagonal, -8 (x4, V1), -14 (x2, V2), -9 (x4, V3): one block per cluster.
    assert [b.clusters for b in m.transverse_blocks] == [(0,), (1,), (2,)]
    np.testing.assert_allclose(m.transverse_blocks[0].eigenvalues, [-8] * 4, atol=1e-10)
    np.testing.assert_allclose(m.transverse_blocks[1].eigenvalues, [-14] * 2, atol=1e-10)
    np.testing.assert_allclose(m.transverse_blocks[2].eigenvalues, [-9] * 4, atol=1e-10)
    # Eq. (27)'s D in the paper's basis order (14, 15, V2, V1, V3), printed to 2 decimals.
    order = [3, 4, 1, 0, 2]
    d = synchronous_matrix(net, orbit_pattern(net)).toarray()[np.ix_(order, order)]
    np.testing.assert_allclose(d, [[-9, 1, 1.73, 0, 2.24], [1, -1, 0, 0, 0], [1.73, 0, -11, 3.87, 3.87],
                                   [0, 0, 3.87, -3, 0], [2.24, 0, 3.87, 0, -4]], atol=0.006)


@pytest.mark.parametrize("name", ["S1", "S2", "S3"])
def test_blockwise_spectrum_equals_the_explicit_b(name):
    net, p = six(name)
    explicit = np.sort(np.linalg.eigvalsh(transverse_matrix(net, p)))[::-1]
    np.testing.assert_allclose(mode_spectra(net, p).transverse_eigenvalues, explicit, atol=1e-12)


def test_s1_thresholds_sec_iv_a():
    net, p = six("S1")
    a = analyze(net, p, LORENZ, 1.0)
    assert a.structurally_stable is True
    assert a.eta_induce == pytest.approx(5.3, abs=1e-9)   # eq. (12): 8.3 - 3
    assert a.eta_control == pytest.approx(8.3, abs=1e-9)  # eq. (13)
    # Fig. 3(b): S1 appears for 2.6 < eps < 4.5 in simulation; the prediction sigma_c/lambda_min,
    # sigma_c/|lambda^s_2| = (2.77, 4.48) must agree within the figure's reading precision (0.2).
    lo, hi = a.epsilon_window
    assert lo == pytest.approx(8.3 / 3) and abs(lo - 2.6) < 0.2 and abs(hi - 4.5) < 0.2


def test_s3_thresholds_structurally_unstable():
    net, p = six("S3")
    a = analyze(net, p, LORENZ, 1.0)
    assert a.structurally_stable is False and a.epsilon_window is None
    assert "structurally unstable" in a.reasons["epsilon_window"]
    assert a.eta_induce == pytest.approx(6.4, abs=0.05)   # Sec. IV.A: 8.3 - 1.85
    assert a.eta_control == pytest.approx(8.3, abs=1e-9)


def test_nepal_thresholds_sec_iv_b():
    net = nepal_network()
    a = analyze(net, None, LORENZ, 0.3)
    assert a.lambda_min == pytest.approx(8.0)
    assert a.eta_induce == pytest.approx(20, abs=0.5)    # "eta_3 ~ 20" (erratum 9)
    assert a.eta_control == pytest.approx(28, abs=0.5)   # "eta_4 ~ 28"
    per_block = {b.clusters: b.eta for b in a.block_thresholds}
    assert per_block[(1,)] == pytest.approx(14, abs=0.5)  # V2, eq. (29): 27.67 - 14
    assert per_block[(2,)] == pytest.approx(19, abs=0.5)  # V3, eq. (29): 27.67 - 9
    # Fig. 4(b): the first clusters lock near eps ~ 0.4-1.1 and the whole network at eps ~ 8.9; the
    # prediction is (sigma_c/8, sigma_c/|lambda^s_2|) = (1.04, 8.84).
    lo, hi = a.epsilon_window
    assert abs(lo - 1.1) < 0.1 and abs(hi - 8.9) < 0.1


def test_hr_experiment_sec_iv_c():
    # Erratum 11: sigma_c = 9.5 is given; eps = 1.53, pattern S3: eta_1 ~ 4.4, eta_2 ~ 6.2.
    net, p = six("S3")
    a = analyze(net, p, Stability.threshold(9.5), 1.53)
    assert a.eta_induce == pytest.approx(4.4, abs=0.06)
    assert a.eta_control == pytest.approx(6.2, abs=0.02)


def test_no_thresholds_without_stability_and_epsilon():
    net, p = six("S1")
    a = analyze(net, p)
    assert a.eta_induce is None and a.eta_control is None and a.epsilon_window is None
    assert set(a.reasons) >= {"eta_induce", "eta_control", "epsilon_window"}
    b = analyze(net, p, LORENZ)
    assert b.epsilon_window is not None and "epsilon" in b.reasons["eta_induce"]


def test_already_stable_pattern_needs_no_pinning_to_induce():
    net, p = six("S1")
    a = analyze(net, p, LORENZ, 3.5)  # inside the window (2.77, 4.48)
    assert a.eta_induce == 0.0 and a.eta_control == pytest.approx(8.3 / 3.5)


def test_bounded_msf_intervals():
    # Stable for sigma in (1, 3): at eps = 1 a mode |lambda| needs eta in (1 - |lambda|, 3 - |lambda|).
    iv = eta_intervals(np.array([0.5, 1.0]), Stability.bounded([(1, 3)]), 1.0)
    assert iv == [(0.5, 2.0)]
    net, p = six("S1")
    a = analyze(net, p, Stability.bounded([(1.0, 4.0)]), 1.0)
    # Transverse |lambda| = 3, 5 and synchronous up to 4.75: the 5-wide spread exceeds the 3-wide interval.
    assert a.eta_induce is None and "not inducible" in a.reasons["eta_induce"]
    wide = analyze(net, p, Stability.bounded([(1.0, 20.0)]), 1.0)
    assert wide.eta_induce_intervals == ((0.0, 15.0),)
    assert wide.eta_control_intervals == ((1.0, 15.0),)


@pytest.mark.parametrize("bad", [[(2, 1)], [(-1, 2)], [(1, 3), (2, 4)], [(1, None), (5, 6)], []])
def test_bad_stability_intervals(bad):
    with pytest.raises(InvalidInput):
        Stability.bounded(bad)


@pytest.mark.parametrize("bad", [float("nan"), -1.0, float("inf"), True])
def test_bad_sigma_c_and_epsilon(bad):
    with pytest.raises(InvalidInput):
        Stability.threshold(bad)
    with pytest.raises(InvalidInput):
        analyze(six_node_network(), None, LORENZ, bad)


def test_large_intertwined_block_matches_the_full_spectrum(monkeypatch):
    # A path of 2101 nodes: its reflection pairs {k, 2100 - k} are all intertwined (one transverse block of
    # 2100 nodes, beyond the dense projection), so the sparse Helmert + banded route is taken.
    import engine.modes as modes
    from engine.network import network_from_edges

    n = 2101
    net = network_from_edges(n, [[k, k + 1] for k in range(n - 1)])
    monkeypatch.setattr(modes, "FULL_SPECTRUM_LIMIT", 5000)
    m = mode_spectra(net, orbit_pattern(net))
    assert len(m.transverse_blocks) == 1 and m.transverse_blocks[0].eigenvalues.size == 1050
    together = np.sort(np.concatenate([m.transverse_eigenvalues, m.synchronous_eigenvalues]))
    np.testing.assert_allclose(together, np.sort(np.linalg.eigvalsh(net.laplacian.toarray())), atol=1e-10)


def test_huge_cluster_uses_the_principal_submatrix():
    # A star with 3500 leaves: one cluster of 3500 nodes (its Helmert basis would be dense), transverse
    # eigenvalue -1 with multiplicity 3499; D = [[-3500, sqrt(3500)], [sqrt(3500), -1]] has 0 and -3501.
    from engine.network import network_from_edges

    n = 3501
    net = network_from_edges(n, [[0, k] for k in range(1, n)])
    m = mode_spectra(net, orbit_pattern(net))
    np.testing.assert_allclose(m.transverse_eigenvalues, -1.0, atol=1e-9)
    assert m.transverse_eigenvalues.size == 3499
    np.testing.assert_allclose(m.synchronous_eigenvalues, [0, -3501], atol=1e-9)


def test_sparse_synchronous_spectrum_matches_the_dense_one(monkeypatch):
    # Above FULL_SPECTRUM_LIMIT clusters only the eigenvalues of D nearest 0 and the most negative one are
    # computed (engine.laplacian); on a weighted network with planted symmetric motifs they must agree
    # with the dense spectrum of the same D.
    import sys
    from pathlib import Path

    import engine.modes as modes

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))
    from synthetic import planted_network

    net = planted_network(1500, seed=3, weighted=True).network
    pattern = orbit_pattern(net)
    dense = np.sort(np.linalg.eigvalsh(modes.synchronous_matrix(net, pattern).toarray()))[::-1]
    monkeypatch.setattr(modes, "FULL_SPECTRUM_LIMIT", 100)
    m = mode_spectra(net, pattern)
    assert not m.synchronous_complete and pattern.num_clusters > 100
    sync = m.synchronous_eigenvalues
    np.testing.assert_allclose(sync[:-1], dense[:sync.size - 1], atol=1e-9)
    np.testing.assert_allclose(sync[-1], dense[-1], rtol=1e-10)


@pytest.mark.parametrize("name", ["six", "nepal"])
def test_dense_small_network_path_equals_the_sparse_one(name, monkeypatch):
    # Networks up to DENSE_NETWORK_LIMIT nodes take dense arrays (for speed); both routes compute the same
    # C (eq. 2), D (eq. 8) and coupling residual.
    import engine.control as control
    import engine.modes as modes

    net = six_node_network() if name == "six" else nepal_network()
    p = given_pattern(net, SIX_NODE_PATTERNS["S3"]) if name == "six" else orbit_pattern(net)
    dense_c = control.control_matrix(net, p)
    dense = mode_spectra(net, p)
    monkeypatch.setattr(control, "DENSE_NETWORK_LIMIT", 0)
    monkeypatch.setattr(modes, "DENSE_NETWORK_LIMIT", 0)
    np.testing.assert_allclose(control.control_matrix(net, p), dense_c, atol=1e-13)
    sparse = mode_spectra(net, p)
    np.testing.assert_allclose(sparse.synchronous_matrix.toarray(), dense.synchronous_matrix.toarray(), atol=1e-13)
    assert abs(sparse.coupling_residual - dense.coupling_residual) < 1e-12
    np.testing.assert_allclose(sparse.synchronous_eigenvalues, dense.synchronous_eigenvalues, atol=1e-12)
