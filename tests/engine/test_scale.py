"""Any cluster structure, any size: large transverse blocks (extreme eigenvalues only, with a completeness
flag), hanging-tree pruning and the cycle search, each against an independent dense or brute-force answer
on small networks (the bounds are lowered by parameters instead of building huge networks)."""
import math
import sys
from itertools import permutations
from pathlib import Path

import networkx as nx
import numpy as np
import pytest

import engine.modes as modes
from engine.analysis import analyze
from engine.modes import mode_spectra, transverse_matrix
from engine.network import DENSE_NETWORK_LIMIT, network_from_edges
from engine.patterns import Pattern, given_pattern, orbit_pattern
from engine.symmetry import _bliss_automorphisms, automorphisms, permutation_from_cycles, weight_classes
from engine.thresholds import Stability

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))
from synthetic import planted_network, recursive_tree_network  # noqa: E402

sys.set_int_max_str_digits(0)


def ring(n, weights=None):
    w = np.ones(n) if weights is None else np.asarray(weights, dtype=float)
    return network_from_edges(n, np.column_stack([np.arange(n), (np.arange(n) + 1) % n, w]))


def torus(a, b, horizontal=1.0, vertical=1.0):
    idx = np.arange(a * b).reshape(a, b)
    h = np.column_stack([idx.ravel(), np.roll(idx, 1, 1).ravel(), np.full(a * b, horizontal)])
    v = np.column_stack([idx.ravel(), np.roll(idx, 1, 0).ravel(), np.full(a * b, vertical)])
    return network_from_edges(a * b, np.concatenate([h, v]))


def dense_blocks(net, pattern):
    """Every transverse eigenvalue, from the dense B = T'WT (eq. 8), descending."""
    return np.sort(np.linalg.eigvalsh(transverse_matrix(net, pattern)))[::-1]


def distinct(values, tol=1e-7):
    values = np.sort(values)[::-1]
    keep = np.concatenate([[True], np.abs(np.diff(values)) > tol * max(1.0, np.abs(values).max())])
    return values[keep]


def assert_extremes(listed, dense, count=modes.PARTIAL_BLOCK_COUNT):
    """A partial list: the distinct eigenvalues nearest 0, in order, then the most negative one."""
    near, low = listed[:-1], listed[-1]
    assert near.size == min(count, dense.size - 1)
    found = distinct(near)
    np.testing.assert_allclose(found, distinct(dense)[:found.size], atol=1e-9)
    assert found.size >= min(count // 2, distinct(dense).size - 1)  # at most two copies of each here
    np.testing.assert_allclose(low, dense[-1], rtol=1e-7)


# ---------------------------------------------------------------------------------- large transverse blocks

@pytest.mark.parametrize("net", [ring(60), ring(61, 1.0 + (np.arange(61) % 2 == 0) * 0.0), torus(7, 9),
                                 torus(6, 8, horizontal=1.0, vertical=2.5)],
                         ids=["ring60", "ring61", "torus7x9", "torus6x8-weighted"])
def test_one_large_cluster_gets_its_extreme_eigenvalues(net):
    # One cluster of N nodes (the orbit pattern of a vertex-transitive network): above the bound only the
    # eigenvalues nearest 0 and the most negative one, and they are those of the dense B.
    pattern = orbit_pattern(net)
    assert pattern.num_clusters == 1
    dense = dense_blocks(net, pattern)
    full = mode_spectra(net, pattern)
    assert full.transverse_blocks[0].complete
    np.testing.assert_allclose(full.transverse_eigenvalues, dense, atol=1e-9)
    part = mode_spectra(net, pattern, dense_limit=3)
    (block,) = part.transverse_blocks
    assert not block.complete
    assert_extremes(block.eigenvalues, dense)


def test_weighted_circulant_with_chords():
    # A ring with chords to the 3rd neighbour of another weight: still one cluster, eigenvalues not in pairs
    # only; checks the projection with a denser operator.
    n = 40
    edges = [[k, (k + 1) % n, 1.0] for k in range(n)] + [[k, (k + 3) % n, 0.7] for k in range(n)]
    net = network_from_edges(n, edges)
    pattern = orbit_pattern(net)
    assert pattern.num_clusters == 1
    part = mode_spectra(net, pattern, dense_limit=3)
    assert_extremes(part.transverse_blocks[0].eigenvalues, dense_blocks(net, pattern))


def test_intertwined_large_clusters_two_rings_joined_by_spokes():
    # Two rings of 30 joined node by node with weight 0.5 (a prism graph): orbits are two clusters of 30
    # when the rings' weights differ; their transverse modes are coupled (the spokes' block is not uniform),
    # one block of 60 nodes over two clusters.
    n = 30
    edges = ([[k, (k + 1) % n, 1.0] for k in range(n)] + [[n + k, n + (k + 1) % n, 2.0] for k in range(n)]
             + [[k, n + k, 0.5] for k in range(n)])
    net = network_from_edges(2 * n, edges)
    pattern = orbit_pattern(net)
    assert pattern.num_clusters == 2
    part = mode_spectra(net, pattern, dense_limit=5)
    (block,) = part.transverse_blocks
    assert block.clusters == (0, 1) and not block.complete
    assert_extremes(block.eigenvalues, dense_blocks(net, pattern))


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_random_planted_networks_every_block_agrees(seed):
    # Weighted networks with planted motifs and a bound of 3: blocks above it take the sparse routes
    # (banded or extreme) and every one agrees with the dense spectrum of its own nodes.
    net = planted_network(400, seed=seed, weighted=True).network
    pattern = orbit_pattern(net)
    full = mode_spectra(net, pattern)
    part = mode_spectra(net, pattern, dense_limit=3)
    assert [b.clusters for b in full.transverse_blocks] == [b.clusters for b in part.transverse_blocks]
    partial = 0
    for fb, pb in zip(full.transverse_blocks, part.transverse_blocks):
        assert fb.complete
        if pb.complete:
            np.testing.assert_allclose(pb.eigenvalues, fb.eigenvalues, atol=1e-9)
        else:
            partial += 1
            assert_extremes(pb.eigenvalues, fb.eigenvalues)
    assert sum(b.eigenvalues.size for b in full.transverse_blocks) == net.num_nodes - pattern.num_clusters
    assert partial or all(len(b.eigenvalues) <= 30 for b in full.transverse_blocks)


def test_disconnected_identical_components_give_exact_zero_transverse_modes():
    # Two identical rings, not linked, in one cluster: 1 on one ring and -1 on the other is transverse and
    # in the null space of W, so B has the eigenvalue 0 exactly once (N > 1 components: shift-invert at 0
    # would be singular without the deflation).
    n = 25
    edges = [[k, (k + 1) % n] for k in range(n)] + [[n + k, n + (k + 1) % n] for k in range(n)]
    net = network_from_edges(2 * n, edges, require_connected=False)
    pattern = Pattern((np.arange(2 * n),), np.zeros(2 * n, dtype=np.int64), "given")
    dense = dense_blocks(net, pattern)
    assert abs(dense[0]) < 1e-12 and abs(dense[1]) > 1e-3
    (block,) = mode_spectra(net, pattern, dense_limit=3).transverse_blocks
    assert block.eigenvalues[0] == 0.0 and not block.complete
    assert_extremes(block.eigenvalues, dense)


def test_analysis_thresholds_from_a_partial_block_equal_the_dense_ones(monkeypatch):
    # eqs. (12), (13), (29) and the bounded-MSF intervals use only the extreme modes: a partial listing gives
    # the same thresholds as the full spectrum.
    net = torus(6, 7, horizontal=1.0, vertical=1.5)
    for stability in (Stability.threshold(8.3), Stability.bounded([(0.5, 12.0)])):
        full = analyze(net, None, stability, 0.7)
        monkeypatch.setattr(modes, "DENSE_BLOCK_LIMIT", 3)
        part = analyze(net, None, stability, 0.7)
        monkeypatch.undo()
        assert not part.transverse_blocks[0].complete and full.transverse_blocks[0].complete
        assert part.lambda_min == pytest.approx(full.lambda_min, rel=1e-9)
        for name in ("eta_induce", "eta_control"):
            a, b = getattr(part, name), getattr(full, name)
            assert (a is None) == (b is None) and (a is None or a == pytest.approx(b, rel=1e-7))
        for a, b in zip(part.block_thresholds, full.block_thresholds):
            assert (a.eta is None) == (b.eta is None) and (a.eta is None or a.eta == pytest.approx(b.eta, rel=1e-7))
        for name in ("eta_induce_intervals", "eta_control_intervals"):
            a, b = getattr(part, name), getattr(full, name)
            assert len(a) == len(b)
            for (lo_a, hi_a), (lo_b, hi_b) in zip(a, b):
                assert lo_a == pytest.approx(lo_b, rel=1e-7) and (hi_a is None) == (hi_b is None)
                assert hi_a is None or hi_a == pytest.approx(hi_b, rel=1e-7)


def test_completeness_flag_on_the_wire(monkeypatch):
    from service.bridge import analysis_json

    monkeypatch.setattr(modes, "DENSE_BLOCK_LIMIT", 2)
    out = analysis_json(analyze(ring(30), None, Stability.threshold(8.3), 1.0))
    assert out["transverse_blocks"][0]["complete"] is False
    assert len(out["transverse_blocks"][0]["eigenvalues"]) == modes.PARTIAL_BLOCK_COUNT + 1
    monkeypatch.undo()
    out = analysis_json(analyze(ring(30), None, Stability.threshold(8.3), 1.0))
    # complete: the finest blocks (engine.blocks) split the one cluster's 29 modes into one block per mode
    assert all(b["complete"] for b in out["transverse_blocks"])
    assert sum(len(b["eigenvalues"]) for b in out["transverse_blocks"]) == 29


# ---------------------------------------------------------------------------------------- the symmetry search

def _assert_same_group(net, sym, ref):
    assert sym.group_order == ref.group_order
    assert sym.orbits == ref.orbits
    w = net.laplacian
    for g in sym.generators:
        p = permutation_from_cycles(g, net.num_nodes)
        assert abs(w[p][:, p] - w).max() == 0  # R_g W = W R_g: a weight-preserving automorphism


def _brute_force(net, colours=None):
    colours = np.zeros(net.num_nodes, dtype=int) if colours is None else np.asarray(colours)
    edges = set(zip(net.sources.tolist(), net.targets.tolist(), net.weights.tolist()))
    count = 0
    for p in permutations(range(net.num_nodes)):
        p = np.array(p)
        if (colours[p] != colours).any():
            continue
        ps, pt = p[net.sources], p[net.targets]
        count += set(zip(np.minimum(ps, pt).tolist(), np.maximum(ps, pt).tolist(), net.weights.tolist())) == edges
    return count


def _random_tree_with_cycles(n, extra, seed, weighted):
    rng = np.random.default_rng(seed)
    edges = {}
    for v in range(1, n):
        edges[(int(rng.integers(0, v)), v)] = 1.0
    while len(edges) < n - 1 + extra:
        a, b = sorted(rng.integers(0, n, size=2).tolist())
        if a != b:
            edges.setdefault((a, b), 1.0)
    out = [[a, b, float(rng.choice([1.0, 2.0])) if weighted else 1.0] for (a, b) in edges]
    return network_from_edges(n, out)


@pytest.mark.parametrize("seed", range(8))
def test_pruning_matches_brute_force_on_tiny_networks(seed):
    net = _random_tree_with_cycles(8, 1 + seed % 2, seed, weighted=seed % 3 == 0)
    sym = automorphisms(net, prune=True)
    assert sym.group_order == _brute_force(net)
    _assert_same_group(net, sym, automorphisms(net, prune=False))


@pytest.mark.parametrize("seed", range(6))
def test_pruning_matches_the_unpruned_search_on_trees_with_cycles(seed):
    # Random recursive trees plus a few links, weighted or not, some with node colours: the pruned search
    # (AHU labels + the core) and bliss on the whole network agree on order, orbits and valid generators.
    weighted = seed % 2 == 1
    net = recursive_tree_network(400, seed, extra_fraction=0.03, weighted=weighted)
    colours = None if seed < 4 else np.random.default_rng(seed).integers(0, 2, size=400) * (np.arange(400) % 7 == 0)
    sym = automorphisms(net, colours, prune=True)
    ref = automorphisms(net, colours, prune=False)
    assert sym.group_order > 10**5
    _assert_same_group(net, sym, ref)


def test_pruned_order_matches_pynauty():
    pynauty = pytest.importorskip("pynauty")
    net = recursive_tree_network(600, 11, extra_fraction=0.05)
    adjacency = {v: [] for v in range(net.num_nodes)}
    for a, b in zip(net.sources.tolist(), net.targets.tolist()):
        adjacency[a].append(b)
    _, mantissa, exponent, _, _ = pynauty.autgrp(pynauty.Graph(net.num_nodes, adjacency_dict=adjacency))
    assert automorphisms(net, prune=True).log10_group_order == pytest.approx(math.log10(mantissa) + exponent,
                                                                            abs=1e-9)


def test_pruning_matches_networkx_enumeration_with_weights():
    # A 5-cycle with two identical weighted binary trees on one node and a different one on another.
    edges = [[k, (k + 1) % 5, 1.0] for k in range(5)]
    nxt = 5
    for root, w in ((0, 1.0), (0, 1.0), (2, 2.0)):
        a, b, c = nxt, nxt + 1, nxt + 2
        edges += [[root, a, w], [a, b, 1.0], [a, c, 1.0]]
        nxt += 3
    net = network_from_edges(nxt, edges)
    g = nx.Graph()
    g.add_weighted_edges_from([(int(a), int(b), w) for a, b, w in zip(net.sources, net.targets, net.weights)])
    matcher = nx.algorithms.isomorphism.GraphMatcher(g, g, edge_match=lambda x, y: x["weight"] == y["weight"])
    expected = sum(1 for _ in matcher.isomorphisms_iter())
    sym = automorphisms(net, prune=True)
    assert sym.group_order == expected > 8
    _assert_same_group(net, sym, automorphisms(net, prune=False))


def test_a_tree_is_searched_whole():
    net = _random_tree_with_cycles(200, 0, 5, weighted=False)
    _assert_same_group(net, automorphisms(net, prune=True), automorphisms(net, prune=False))


@pytest.mark.parametrize("weights", [[1] * 12, [1, 2] * 6, [1, 1, 2] * 4, [1, 2, 3, 1, 3, 2] * 2,
                                     [1, 2, 2, 1, 1, 1, 3, 1, 1, 1, 2, 1]])
def test_cycles_by_string_matching_match_bliss(weights):
    net = ring(12, weights)
    sym = automorphisms(net)
    n = net.num_nodes
    gens, order = _bliss_automorphisms(n, net.sources, net.targets, weight_classes(net), np.zeros(n, dtype=np.int64))
    assert sym.group_order == order
    labels = np.arange(n)
    for moved, image in gens:  # orbits of bliss's generators, by closure
        for _ in range(n):
            labels[image] = np.minimum(labels[image], labels[moved])
            labels[moved] = np.minimum(labels[image], labels[moved])
    expected = tuple(sorted(tuple(np.flatnonzero(labels == r).tolist()) for r in np.unique(labels)))
    _assert_same_group(net, sym, type(sym)(order, (), expected, n))


def test_cycle_with_coloured_nodes_matches_brute_force():
    net = ring(7)
    colours = np.array([0, 1, 0, 0, 1, 0, 0])
    assert automorphisms(net, colours).group_order == _brute_force(net, colours) == 2


def test_a_ring_with_hanging_trees_uses_both_reductions():
    n = 40
    edges = [[k, (k + 1) % n] for k in range(n)] + [[k, n + k // 4] for k in range(0, n, 4)]
    net = network_from_edges(n + n // 4, edges)
    sym = automorphisms(net, prune=True)
    assert sym.group_order == 2 * (n // 4)
    _assert_same_group(net, sym, automorphisms(net, prune=False))


@pytest.mark.parametrize("weighted", [False, True])
def test_link_sums_match_the_products_with_the_cluster_basis(weighted):
    # D, C and the coupling residual of sparse networks are summed link by link into cluster pairs
    # (issue 18); they must equal S' W S, diag(1/n) U' A U (off the diagonal, Laplacian) and |W S - S D|.
    from engine.control import control_matrix
    from engine.modes import _coupling_residual, synchronous_basis, synchronous_matrix
    net = recursive_tree_network(3000, 4, extra_fraction=0.05, weighted=weighted)
    assert net.num_nodes > DENSE_NETWORK_LIMIT
    pattern = orbit_pattern(net)
    assert pattern.nontrivial.size > 10
    s = synchronous_basis(pattern)
    d = synchronous_matrix(net, pattern)
    expected = (s.T @ net.laplacian @ s).toarray()
    np.testing.assert_allclose(d.toarray(), (expected + expected.T) / 2, rtol=0, atol=1e-13)
    assert (d != d.T).nnz == 0
    u = pattern.cluster_indicator()
    between = (u.T @ net.adjacency @ u).toarray()
    np.fill_diagonal(between, 0.0)
    c_expected = between / pattern.sizes[:, None]
    np.fill_diagonal(c_expected, -c_expected.sum(axis=1))
    np.testing.assert_allclose(control_matrix(net, pattern, sparse=True).toarray(), c_expected, rtol=0, atol=1e-13)
    assert _coupling_residual(net, pattern, d) == pytest.approx(abs(net.laplacian @ s - s @ d).max(), abs=1e-14)
    # a pattern that is not admissible has a residual of order one, found the same way
    from engine.patterns import _pattern  # given_pattern refuses a pattern that is not admissible
    rough = _pattern([list(range(0, 10))] + [[v] for v in range(10, net.num_nodes)], net.num_nodes, "test")
    d_rough = synchronous_matrix(net, rough)
    s_rough = synchronous_basis(rough)
    assert _coupling_residual(net, rough, d_rough) == pytest.approx(
        abs(net.laplacian @ s_rough - s_rough @ d_rough).max(), rel=1e-12)
    assert _coupling_residual(net, rough, d_rough) > 0.1
