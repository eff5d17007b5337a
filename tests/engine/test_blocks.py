"""Finest transverse blocks (engine.blocks) and per-cluster thresholds (eq. 29 per cluster); admissible
partitions that neither symmetry nor colour refinement produce (Schaub et al. 2016)."""
import numpy as np
import pytest

from engine.analysis import analyze
from engine.blocks import finest_blocks, simultaneous_blocks
from engine.examples import (NEPAL_CLUSTERS, PECORA_CLUSTERS, SCHAUB_CLUSTERS, SIX_NODE_PATTERNS, nepal_network,
                             pecora_network, schaub_network, six_node_network)
from engine.modes import mode_spectra, transverse_matrix
from engine.network import network_from_edges
from engine.patterns import equitable_pattern, given_pattern, orbit_pattern
from engine.thresholds import Stability


def ab_network():
    # Issue 11, item 1: links 0-2, 0-3, 1-4, 1-5 of weight 1; 0-1, 2-4, 3-5 of weight 5.
    net = network_from_edges(6, [(0, 2, 1), (0, 3, 1), (1, 4, 1), (1, 5, 1), (0, 1, 5), (2, 4, 5), (3, 5, 5)])
    return net, given_pattern(net, [[0, 1], [2, 3, 4, 5]])


def spectra(blocks):
    return sorted((b.clusters, tuple(np.round(b.eigenvalues, 9))) for b in blocks)


def test_ab_network_finest_blocks_and_cluster_thresholds():
    net, p = ab_network()
    # The cluster-level grouping merges everything (A and B are intertwined) ...
    assert [b.clusters for b in mode_spectra(net, p).transverse_blocks] == [(0, 1)]
    # ... but the finest decomposition is {-10, -13} on A and B, {-1} and {-11} on B only (issue 11).
    a = analyze(net, p, Stability.threshold(8.16), 1.0)
    assert spectra(a.transverse_blocks) == [((0, 1), (-10.0, -13.0)), ((1,), (-11.0,)), ((1,), (-1.0,))]
    # Eq. (29) per cluster: A touches only the {-10, -13} block (8.16 - 10 < 0: no pinning needed); B also
    # touches {-1}: 8.16 - 1 = 7.16.
    eta = {c.cluster: c.eta for c in a.cluster_thresholds}
    assert eta == pytest.approx({0: 0.0, 1: 7.16}, abs=1e-9)
    assert a.eta_induce == pytest.approx(7.16, abs=1e-9)  # eq. (12) is unchanged: lambda_min = 1


def test_pecora_network_blocks_2_1_1_1_1():
    # Pecora et al. (2014) Fig. 1, Laplacian coupling: Zhang & Motter (2020) split its 6 transverse modes into
    # blocks of 2, 1, 1, 1, 1; the 2-block couples the intertwined orbits {1,8} and {5,10} (1-based) and has
    # the eigenvalues (-19 +- sqrt 5)/2.
    net = pecora_network()
    a = analyze(net)
    assert [list(c) for c in a.clusters] == PECORA_CLUSTERS
    assert sorted(b.eigenvalues.size for b in a.transverse_blocks) == [1, 1, 1, 1, 2]
    (two,) = [b for b in a.transverse_blocks if b.eigenvalues.size == 2]
    assert two.clusters == (0, 3)
    np.testing.assert_allclose(two.eigenvalues, [(-19 + 5 ** 0.5) / 2, (-19 - 5 ** 0.5) / 2], atol=1e-12)
    # Together the blocks carry exactly the spectrum of B = T'WT.
    explicit = np.sort(np.linalg.eigvalsh(transverse_matrix(net, a.pattern)))
    together = np.sort(np.concatenate([b.eigenvalues for b in a.transverse_blocks]))
    np.testing.assert_allclose(together, explicit, atol=1e-12)


@pytest.mark.parametrize("name", ["S1", "S3", "nepal"])
def test_paper_patterns_keep_their_spectra_and_thresholds(name):
    # S1 and Nepal decouple cluster by cluster already; S3's single intertwined block of three two-node
    # clusters is irreducible. The finest blocks change neither the spectra nor eqs. (12), (13), (29).
    if name == "nepal":
        net, p, eps = nepal_network(), None, 0.3
    else:
        net = six_node_network()
        p, eps = given_pattern(net, SIX_NODE_PATTERNS[name]), 1.0
    a = analyze(net, p, Stability.threshold(8.3), eps)
    groups = a.modes.transverse_blocks
    assert spectra(finest_blocks(net, a.pattern, groups)) == spectra(a.transverse_blocks)
    for g in groups:
        inside = [b for b in a.transverse_blocks if set(b.clusters) <= set(g.clusters)]
        np.testing.assert_allclose(np.sort(np.concatenate([b.eigenvalues for b in inside])),
                                   np.sort(g.eigenvalues), atol=1e-12)
    if name == "S3":
        assert [b.clusters for b in a.transverse_blocks] == [(0, 1, 2)]
    by_cluster = {c.cluster: c.eta for c in a.cluster_thresholds}
    for k, g in enumerate(groups):  # every group here touches its clusters through all of its modes
        for l in g.clusters:
            assert by_cluster[l] == pytest.approx(max(8.3 / eps - float(np.min(np.abs(g.eigenvalues))), 0.0))
    if name == "nepal":
        assert [list(c) for c in a.clusters] == NEPAL_CLUSTERS
        assert by_cluster == pytest.approx({0: 8.3 / 0.3 - 8, 1: 8.3 / 0.3 - 14, 2: 8.3 / 0.3 - 9})  # eq. (29)


def test_simultaneous_blocks_recover_a_hidden_structure():
    # Two inequivalent 2-dimensional irreducible blocks, one of them twice (multiplicity 2), spread over two
    # "clusters" and hidden by an orthogonal change of basis inside each cluster: the decomposition must
    # find blocks of 2, 2, 2 (not one of 4 from the repeated copy), each coupling both clusters.
    rng = np.random.default_rng(7)
    # Basis order: cluster 0 has modes a1, a2, a3; cluster 1 has b1, b2, b3. Block k couples a_k with b_k.
    b = np.zeros((6, 6))
    for k, (x, y, z) in enumerate([(1.0, 2.0, -3.0), (1.0, 2.0, -3.0), (-2.0, 0.5, 4.0)]):
        b[k, k], b[3 + k, 3 + k], b[k, 3 + k] = x, z, y
        b[3 + k, k] = y
    q0 = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    q1 = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    q = np.zeros((6, 6))
    q[:3, :3], q[3:, 3:] = q0, q1
    hidden = q.T @ b @ q
    cluster_of = np.array([0, 0, 0, 1, 1, 1])
    blocks = simultaneous_blocks(hidden, cluster_of)
    assert sorted(blk.shape[1] for blk in blocks) == [2, 2, 2]
    for blk in blocks:
        assert set(cluster_of[np.abs(blk).max(axis=1) > 1e-9]) == {0, 1}
    eig = sorted(tuple(np.round(np.linalg.eigvalsh(blk.T @ hidden @ blk), 9)) for blk in blocks)
    want = sorted(tuple(np.round(np.linalg.eigvalsh(b[np.ix_([k, 3 + k], [k, 3 + k])]), 9)) for k in range(3))
    assert eig == want


def test_schaub_external_equitable_partition_is_accepted():
    # Schaub et al., Chaos 26, 094821 (2016): {3, 6} against the rest (1-based) is external equitable -- each
    # of 3 and 6 has 3 neighbours in the rest, every other node 1 neighbour in {3, 6} -- but not equitable
    # (inside the rest, node 1 has 1 neighbour and node 7 none) and no automorphism maps 3 to 6.
    net = schaub_network()
    p = given_pattern(net, SCHAUB_CLUSTERS)
    assert [c.tolist() for c in p.clusters] == [[0, 1, 3, 4, 6, 7], [2, 5]]
    orbits = {tuple(c.tolist()) for c in orbit_pattern(net).clusters}
    assert (2, 5) not in orbits
    assert {tuple(c.tolist()) for c in equitable_pattern(net).clusters} == orbits  # colour refinement: finer
    a = analyze(net, p)
    assert a.coupling_residual < 1e-12  # the cluster-synchronous manifold is invariant (eq. 8: B and D decouple)
    np.testing.assert_allclose(a.control_matrix.toarray(), [[-1, 1], [3, -3]], atol=1e-12)  # eq. (2)


def test_repeated_groups_are_decomposed_once_with_the_same_answer(monkeypatch):
    # Issue 18: finest_blocks decomposes each distinct group (the same W on its nodes, cluster by cluster)
    # once. Every group refined alone (no sharing possible) must give the same blocks, and on a network of
    # repeated motifs the shared computation must be used (fewer decompositions than groups).
    import sys
    from pathlib import Path

    import engine.blocks as blocks
    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))
    from synthetic import recursive_tree_network
    net = recursive_tree_network(6000, 2, extra_fraction=0.05)
    p = orbit_pattern(net)
    groups = mode_spectra(net, p).transverse_blocks
    calls = []
    original = blocks.simultaneous_blocks
    monkeypatch.setattr(blocks, "simultaneous_blocks", lambda b, c, **k: calls.append(1) or original(b, c, **k))
    together = finest_blocks(net, p, groups)
    shared = len(calls)
    alone = [blk for g in groups for blk in finest_blocks(net, p, (g,))]
    refined = len(calls) - shared
    assert 0 < shared < refined
    key = (lambda b: (b.clusters, tuple(b.eigenvalues.tolist())))
    assert sorted(map(key, together)) == sorted(map(key, alone))  # bit for bit
    ops = blocks.block_operators(net, p, groups)
    assert [key(o.block) for o in ops] == [key(b) for b in together]
    for o in ops:
        assert o.cluster_of.size == o.coupling.shape[0] and set(o.cluster_of.tolist()) == set(o.block.clusters)
