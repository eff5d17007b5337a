"""Property tests on random weighted networks with planted symmetries (hypothesis)."""
import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from engine.analysis import analyze
from engine.control import control_matrix
from engine.network import network_from_edges
from engine.patterns import check_admissible, equitable_pattern, orbit_pattern
from engine.symmetry import automorphisms, permutation_from_cycles
from engine.modes import mode_spectra


@st.composite
def planted(draw):
    """A connected weighted network invariant under a random permutation p (so p is an automorphism)."""
    n = draw(st.integers(4, 14))
    perm = np.array(draw(st.permutations(range(n))))
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    weights = [1.0, 2.0, 0.5]
    edges = {}
    ring = rng.permutation(n)
    candidates = [(int(ring[k]), int(ring[(k + 1) % n])) for k in range(n)]
    candidates += [tuple(int(x) for x in rng.choice(n, 2, replace=False)) for _ in range(draw(st.integers(0, 2 * n)))]
    for u, v in candidates:
        w = weights[int(rng.integers(len(weights)))]
        # Close the link under p: its whole orbit gets the same weight.
        a, b = u, v
        while True:  # an edge orbit can be longer than n (lcm of the cycle lengths)
            key = (min(a, b), max(a, b))
            if key in edges:
                break
            edges[key] = w
            a, b = int(perm[a]), int(perm[b])
    edges = {k: w for k, w in edges.items() if k[0] != k[1]}
    net = network_from_edges(n, [[u, v, w] for (u, v), w in sorted(edges.items())])
    return net, perm


def _is_automorphism(net, p):
    key = set(zip(net.sources.tolist(), net.targets.tolist(), net.weights.tolist()))
    ps, pt = p[net.sources], p[net.targets]
    return set(zip(np.minimum(ps, pt).tolist(), np.maximum(ps, pt).tolist(), net.weights.tolist())) == key


SETTINGS = settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(planted())
def test_group_contains_the_planted_symmetry_and_orbits_are_invariant(case):
    net, perm = case
    assert _is_automorphism(net, perm)
    sym = automorphisms(net)
    membership = orbit_pattern(net, sym).membership
    # The planted permutation maps every orbit onto itself.
    assert np.array_equal(membership[perm], membership)
    for gen in sym.generators:
        p = permutation_from_cycles(gen, net.num_nodes)
        assert _is_automorphism(net, p)
        assert np.array_equal(membership[p], membership)
    # The order of <perm> divides |Aut|.
    order, q = 1, perm.copy()
    while not np.array_equal(q, np.arange(net.num_nodes)):
        q, order = perm[q], order + 1
    assert sym.group_order % order == 0


@SETTINGS
@given(planted())
def test_control_rows_sum_to_zero_and_spectra_partition_w(case):
    net, _ = case
    for pattern in (orbit_pattern(net), equitable_pattern(net)):
        check_admissible(net, pattern)
        c = control_matrix(net, pattern)
        np.testing.assert_allclose(c.sum(axis=1), 0, atol=1e-12)
        m = mode_spectra(net, pattern)
        assert m.coupling_residual < 1e-10
        together = np.sort(np.concatenate([m.transverse_eigenvalues, m.synchronous_eigenvalues]))
        np.testing.assert_allclose(together, np.sort(np.linalg.eigvalsh(net.laplacian.toarray())), atol=1e-9)
        # C is similar to D: same spectrum.
        np.testing.assert_allclose(np.sort(np.linalg.eigvals(c).real), np.sort(m.synchronous_eigenvalues), atol=1e-8)


@SETTINGS
@given(planted())
def test_equitable_is_coarser_than_orbits_and_thresholds_are_finite(case):
    net, _ = case
    orbits, equitable = orbit_pattern(net), equitable_pattern(net)
    # Every orbit lies inside one equitable cluster.
    for cl in orbits.clusters:
        assert np.unique(equitable.membership[cl]).size == 1
    a = analyze(net, orbits, stability=None, epsilon=None)
    from engine.thresholds import Stability
    a = analyze(net, orbits, Stability.threshold(8.3), 0.7)
    for value in (a.eta_induce, a.eta_control, a.lambda_min, a.lambda_s2):
        assert value is None or np.isfinite(value)
    if a.eta_induce is not None:
        assert 0 <= a.eta_induce <= a.eta_control
