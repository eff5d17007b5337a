"""Pattern catalogue per geometric factor (engine.catalogue)."""
import math

import numpy as np
import pytest

from bench.bench_patterns import brute_force_partitions
from bench.synthetic import planted_network
from engine.analysis import analyze
from engine.catalogue import bell, decode_cursor, pattern_catalogue
from engine.errors import InvalidInput
from engine.examples import NEPAL_CLUSTERS, SIX_NODE_PATTERNS, nepal_network, six_node_network
from engine.factors import geometric_factors
from engine.network import network_from_edges
from engine.patterns import factors_pattern, given_pattern
from engine.symmetry import automorphisms
from engine.thresholds import Stability

FIELDS = ("eta_induce", "eta_control", "epsilon_window", "structurally_stable", "lambda_min", "lambda_s2")


def _network_pattern(net, factor, p):
    inside = set(factor.support)
    return [list(c) for c in p.clusters] + [[v] for v in range(net.num_nodes) if v not in inside]


def _all_pages(net, stability, epsilon, limit=7, **kw):
    """Every factor's whole ranked list, page by page through the cursor."""
    out, offset = {}, 0
    while True:
        cat = pattern_catalogue(net, stability, epsilon, limit=limit, offset=offset, **kw)
        for page in cat.factors:
            entry = out.setdefault(page.index, (page, []))
            entry[1].extend(page.patterns)
        if cat.next_cursor is None:
            return out
        offset = decode_cursor(cat.next_cursor)


def _same(x, y):
    if x is None or y is None:
        return x is None and y is None
    return np.allclose(np.asarray(x, dtype=float), np.asarray(y, dtype=float), rtol=1e-9, atol=1e-9)


def test_six_node_network_has_exactly_the_papers_patterns():
    # Fig. 3: S1, S2, S3 (subgroups of order 2), the orbits and the trivial pattern; eta_induce from eq. (12)
    # with sigma_c = 8.3, eps = 1: S1 8.3 - 3 = 5.3 (Sec. IV.A), S3 8.3 - 1.8543 (B of eq. 22, docs/paper-notes.md, reference numbers).
    net = six_node_network()
    (page,) = pattern_catalogue(net, Stability.threshold(8.3), 1.0, limit=100).factors
    assert page.complete and page.num_patterns == 5 and page.enumeration == "subgroup_lattice"
    got = {tuple(map(tuple, p.clusters)): p for p in page.patterns}
    want = {name: tuple(map(tuple, c)) for name, c in SIX_NODE_PATTERNS.items()}
    want["orbits"] = ((0, 3), (1, 2, 4, 5))
    want["trivial"] = tuple((v,) for v in range(6))
    assert set(got) == set(want.values())
    expected = {"S1": 5.3, "S2": 6.4457, "S3": 6.4457, "orbits": 6.4457}
    for name, eta in expected.items():
        assert got[want[name]].eta_induce == pytest.approx(eta, abs=5e-5)
    assert got[want["trivial"]].eta_induce is None
    # Ranked by eta_induce, then controllers: S1, the orbits (2 controllers), S2 and S3 (3), trivial last.
    assert [p.clusters for p in page.patterns][:2] == [want["S1"], want["orbits"]]
    assert page.patterns[-1].clusters == want["trivial"]


def test_nepal_factors_list_every_set_partition():
    # Sec. IV.B: V1, V2, V3 are cliques of twins (orders 5!, 3!, 5!): Bell(5) = 52, Bell(3) = 5 patterns.
    net = nepal_network()
    pages = _all_pages(net, Stability.threshold(8.3), 0.3)
    assert [list(pages[i][0].factor.support) for i in range(3)] == NEPAL_CLUSTERS[:3]
    for i, count in zip(range(3), (52, 5, 52)):
        page, patterns = pages[i]
        assert page.complete and page.num_patterns == count and page.enumeration == "set_partitions"
        assert len({p.clusters for p in patterns}) == count == len(patterns)
        for p in patterns:
            assert sorted(v for c in p.clusters for v in c) == list(page.factor.support)
    # eq. (29) per cluster (erratum 9): V2 needs 8.3/0.3 - 14 = 13.67, V3 8.3/0.3 - 9 = 18.67.
    assert [t.eta for t in pages[1][1][0].cluster_thresholds] == pytest.approx([8.3 / 0.3 - 14])
    assert [t.eta for t in pages[2][1][0].cluster_thresholds] == pytest.approx([8.3 / 0.3 - 9])


@pytest.mark.parametrize("stability", [Stability.threshold(8.3), Stability.bounded([(0.2, 4.0)]),
                                       Stability.bounded([(0.2, 4.0), (5.0, 30.0)])])
@pytest.mark.parametrize("which", ["six", "nepal", "planted"])
def test_every_entry_is_the_analysis_of_its_network_pattern(stability, which):
    # The catalogue costs a factor's pattern from the orbit analysis plus the factor's own blocks (the
    # decoupling of the module docstring); analyze() of the network pattern computes everything afresh.
    net = {"six": six_node_network, "nepal": nepal_network,
           "planted": lambda: planted_network(60, seed=3).network}[which]()
    eps = 0.5
    pages = _all_pages(net, stability, eps, limit=50)
    checked = 0
    for page, patterns in pages.values():
        for p in patterns[:12]:
            a = analyze(net, given_pattern(net, _network_pattern(net, page.factor, p)), stability, eps)
            tie = a.lambda_s2 is not None and a.lambda_min is not None and math.isclose(
                a.lambda_s2, a.lambda_min, rel_tol=1e-9)  # a degenerate mode: which side wins is rounding
            for name in FIELDS:
                if tie and name in ("structurally_stable", "epsilon_window"):
                    continue
                assert _same(getattr(p, name), getattr(a, name)), (name, p.clusters)
            # cluster thresholds: eq. (29) over the finest blocks touching each cluster, as analyze() has them
            want = {a.clusters[t.cluster]: t.eta for t in a.cluster_thresholds}
            got = {p.clusters[t.cluster]: t.eta for t in p.cluster_thresholds}
            assert set(got) == set(want)
            for c in got:
                assert _same(got[c], want[c]), c
            checked += 1
    assert checked > 0


@pytest.mark.parametrize("rest", ["orbits", "trivial"])
@pytest.mark.parametrize("stability", [Stability.threshold(8.3), Stability.bounded([(0.2, 4.0)])])
def test_composed_thresholds_follow_from_the_factors(rest, stability):
    # Decoupling (engine.catalogue): B of the composed pattern is the direct sum of the factors' blocks, so
    # its spectrum is the union of theirs and eta_induce is read off the union (for a threshold MSF: the
    # largest of the factors' eta_induce).
    net = nepal_network()
    eps = 0.3
    cat = pattern_catalogue(net, stability, eps, limit=60)
    v1 = next(p for p in cat.factors[0].patterns if len(p.clusters) == 2 and min(map(len, p.clusters)) > 1)
    v3 = cat.factors[2].patterns[0]
    composed = factors_pattern(net, [(0, v1.clusters), {"factor": 2, "clusters": v3.clusters}], rest=rest)
    assert composed.kind == "factors"
    a = analyze(net, composed, stability, eps)
    parts = [analyze(net, given_pattern(net, _network_pattern(net, cat.factors[i].factor, p)), stability, eps)
             for i, p in ((0, v1), (2, v3))]
    if rest == "orbits":  # V2 at its orbit contributes its own block
        parts.append(analyze(net, given_pattern(net, [[5, 6, 7]] + [[v] for v in range(15) if v not in (5, 6, 7)]),
                             stability, eps))
    union = np.sort(np.concatenate([x.modes.transverse_eigenvalues for x in parts]))
    assert np.allclose(np.sort(a.modes.transverse_eigenvalues), union, atol=1e-9)
    if stability.sigma_c is not None:
        assert a.eta_induce == pytest.approx(max(x.eta_induce for x in parts))
    assert a.clusters[:2] == tuple(tuple(c) for c in v1.clusters)


@pytest.mark.parametrize("choice, fld, words", [
    ([(3, [[0]])], "pattern.choice[0].factor", "factor index 0..2"),
    ([(0, [[0, 1, 2, 3]])], "pattern.choice[0].clusters", "cover the factor's support"),
    ([(0, [[0, 1, 2, 3], [4, 5]])], "pattern.choice[0].clusters", "node 5 is not in the factor's support"),
    ([(1, [[5, 6, 7]]), (1, [[5], [6, 7]])], "pattern.choice[1].factor", "chosen twice"),
    ([{"clusters": [[5, 6, 7]]}], "pattern.choice[0]", "{factor, clusters}"),
])
def test_bad_factor_choices_name_the_field(choice, fld, words):
    with pytest.raises(InvalidInput) as err:
        factors_pattern(nepal_network(), choice)
    assert err.value.field == fld and words in err.value.reason


def test_an_inadmissible_choice_is_refused():
    # The 6-node factor's support split as {0,1},{2,3},{4,5}: node 1 gets different inputs from {2,3}.
    with pytest.raises(InvalidInput) as err:
        factors_pattern(six_node_network(), [(0, [[0, 1], [2, 3], [4, 5]])])
    assert err.value.field == "pattern.choice" and "not admissible" in err.value.reason


def _d4_network():
    # A square with a pendant leaf on each corner: Aut = D4 (order 8) on 8 nodes, one factor.
    return network_from_edges(8, [(0, 1), (1, 2), (2, 3), (3, 0), (0, 4), (1, 5), (2, 6), (3, 7)])


def test_subgroup_lattice_matches_brute_force():
    net = _d4_network()
    sym = automorphisms(net)
    (factor,) = geometric_factors(net, sym)
    assert factor.order == 8
    (page,) = pattern_catalogue(net, Stability.threshold(8.3), 1.0, limit=1000, symmetry=sym).factors
    got = {p.clusters for p in page.patterns}
    assert page.complete and got == brute_force_partitions(factor)


def test_ranking_and_pages_on_a_grid_like_network():
    # A planted network (leaves, twins, copied subtrees, parallel paths): a page is the top of each
    # factor's ranked list, and consecutive pages continue it.
    net = planted_network(500, seed=1).network
    st = Stability.threshold(8.16)
    first = pattern_catalogue(net, st, 1.0, limit=10)
    assert len(first.factors) == len(geometric_factors(net, automorphisms(net))) > 20
    second = pattern_catalogue(net, st, 1.0, limit=10, offset=decode_cursor(first.next_cursor))
    for a, b in zip(first.factors, second.factors):
        both = a.patterns + b.patterns
        keys = [(p.eta_induce is None, p.eta_induce or 0.0, p.num_controllers) for p in both]
        assert keys == sorted(keys)
        assert len({p.clusters for p in both}) == len(both)
        if a.num_patterns is not None:
            assert len(both) == min(20, a.num_patterns)


def test_symmetric_factor_pages_follow_the_bell_count():
    # Sym(k) on 9 twins: Bell(9) = 21147 patterns, listed lazily; the page at an offset holds what the
    # enumeration from the start would hold there.
    edges = [(0, 1 + i) for i in range(9)] + [(0, 10), (10, 11)]
    net = network_from_edges(12, edges)
    st = Stability.threshold(8.3)
    cat = pattern_catalogue(net, st, 1.0, limit=20, offset=0)
    assert cat.factors[0].num_patterns == bell(9) == 21147
    far = pattern_catalogue(net, st, 1.0, limit=5, offset=bell(9) - 3).factors[0]
    assert len(far.patterns) == 3 and not far.has_more
    assert far.patterns[-1].clusters == tuple((v,) for v in range(1, 10))  # the trivial pattern is last
    mid = pattern_catalogue(net, st, 1.0, limit=3, offset=17).factors[0].patterns
    assert [p.clusters for p in mid] == [p.clusters for p in cat.factors[0].patterns[17:20]]
    # Leaves of one hub: every non-trivial cluster's transverse eigenvalue is -1 (W(e_a - e_b) = -(e_a - e_b)).
    assert cat.factors[0].patterns[0].eta_induce == pytest.approx(8.3 - 1)


@pytest.mark.parametrize("kwargs, fld", [({"limit": 0}, "limit"), ({"factors": [5]}, "factors[0]"),
                                         ({"epsilon": -1.0}, "epsilon")])
def test_bad_arguments_name_the_field(kwargs, fld):
    args = {"limit": 10, **kwargs}
    eps = args.pop("epsilon", 1.0)
    with pytest.raises(InvalidInput) as err:
        pattern_catalogue(nepal_network(), Stability.threshold(8.3), eps, **args)
    assert err.value.field == fld


@pytest.mark.parametrize("cursor", ["nonsense", "cDE6LTE", ""])
def test_bad_cursor(cursor):
    with pytest.raises(InvalidInput) as err:
        decode_cursor(cursor)
    assert err.value.field == "cursor"


@pytest.mark.parametrize("seed", range(4))
def test_small_factors_of_planted_networks_match_brute_force(seed):
    # Every factor of at most 16 elements: the catalogue's patterns are exactly the orbit partitions of the
    # subgroups generated by all subsets of its elements.
    net = planted_network(150, seed=seed, weighted=seed % 2 == 1).network
    sym = automorphisms(net)
    factors = geometric_factors(net, sym)
    small = [i for i, f in enumerate(factors) if f.order <= 16 and not f.symmetric]
    assert small  # copied subtrees and parallel paths: S_3 and S_2 acting on several nodes each
    cat = pattern_catalogue(net, None, None, limit=1000, symmetry=sym, factors=small)
    for page in cat.factors:
        assert page.complete and {p.clusters for p in page.patterns} == brute_force_partitions(page.factor)


def _stars_of_paths(*arms):
    # Hub h carries arms[h] paths of two nodes (Sym(arms) on 2 x arms points: not Sym of the support, so its
    # lattice is scored partition by partition); hubs on a path, each tagged by a tail of its own length.
    edges, nxt = [(h, h + 1) for h in range(len(arms) - 1)], len(arms)
    for h, a in enumerate(arms):
        for _ in range(a):
            edges += [(h, nxt), (nxt, nxt + 1)]
            nxt += 2
        prev = h
        for _ in range(3 + h):
            edges.append((prev, nxt))
            prev, nxt = nxt, nxt + 1
    return network_from_edges(nxt, edges)


def test_scoring_is_shared_out_within_the_work_limit():
    # Issue 19's all-networks bench: netscience's patterns ran past the 30 s limit (504). The work of one
    # request is bounded: partitions x support size over the non-symmetric factors, by water-filling.
    from engine.catalogue import _work

    net = _stars_of_paths(4, 5)
    stab = Stability.threshold(8.3)
    full = pattern_catalogue(net, stab, 1.0, limit=1000)
    unit = [_work(len(p.factor.support)) for p in full.factors]
    demand = [len(p.patterns) * u for p, u in zip(full.factors, unit)]
    assert all(p.complete and not p.factor.symmetric for p in full.factors) and len(demand) == 2
    small, large = np.argmin(demand), np.argmax(demand)
    # The small factor fits in half the work; the large one gets the rest, less than it needs.
    work = 2 * demand[small] + (demand[large] - demand[small]) // 3
    cut = pattern_catalogue(net, stab, 1.0, limit=1000, work=work)
    got = [len(p.patterns) * u for p, u in zip(cut.factors, unit)]
    assert cut.factors[small].complete and got[small] == demand[small]
    assert not cut.factors[large].complete and cut.factors[large].num_patterns is None
    assert sum(got) <= work and got[large] > work - demand[small] - unit[large]
    # A cut factor keeps entries of its lattice, with the same numbers as the uncut catalogue.
    by_clusters = {p.clusters: p for p in full.factors[large].patterns}
    def numbers(p):
        return (p.eta_induce, p.eta_control, p.epsilon_window, p.lambda_min,
                [(t.cluster, t.eta) for t in p.cluster_thresholds])

    for p in cut.factors[large].patterns:
        assert numbers(p) == numbers(by_clusters[p.clusters])
