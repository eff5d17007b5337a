"""Geometric decomposition of Aut (engine.factors; MacArthur, Sanchez-Garcia & Anderson 2008)."""
import itertools
import math

import numpy as np
import pytest

from bench.synthetic import planted_network
from engine.examples import NEPAL_CLUSTERS, nepal_network, six_node_network
from engine.factors import ORDER_BY_ELEMENTS, geometric_factors
from engine.network import network_from_edges
from engine.patterns import subgroup_pattern
from engine.symmetry import Symmetry, automorphisms, permutation_from_cycles


def _is_automorphism(network, cycles) -> bool:
    try:
        subgroup_pattern(network, [permutation_from_cycles(cycles, network.num_nodes).tolist()])
        return True
    except Exception:
        return False


def test_six_node_network_is_one_factor_of_order_4():
    # Fig. 3(a): S1 moves only 4 nodes, but S2 and S3 move all six and S1 S2 = S3: no split.
    net = six_node_network()
    (f,) = geometric_factors(net, automorphisms(net))
    assert f.support == tuple(range(6)) and f.order == 4 and not f.symmetric


def test_nepal_factors_are_the_three_cliques():
    # Sec. IV.B: |Aut| = 86400 = 5! 3! 5!, the twin classes V1, V2, V3 (erratum 6).
    net = nepal_network()
    fs = geometric_factors(net, automorphisms(net))
    assert [list(f.support) for f in fs] == NEPAL_CLUSTERS[:3]
    assert [f.order for f in fs] == [120, 6, 120] and all(f.symmetric for f in fs)


def _two_hubs():
    # Leaves 0, 1 on hub 4, leaves 2, 3 on hub 5, hubs joined, a tail 5-6-7 so the hubs never swap.
    return network_from_edges(8, [(0, 4), (1, 4), (2, 5), (3, 5), (4, 5), (5, 6), (6, 7)])


def test_a_generator_straddling_two_factors_is_split():
    # (0 1)(2 3) overlaps (0 1): the support-connected components of these generators are one set of
    # order 4; the finest decomposition is two factors of order 2.
    net = _two_hubs()
    sym = Symmetry(4, (((0, 1), (2, 3)), ((0, 1),)), ((0, 1), (2, 3), (4,), (5,), (6,), (7,)), 8)
    fs = geometric_factors(net, sym)
    assert [f.support for f in fs] == [(0, 1), (2, 3)]
    assert [f.order for f in fs] == [2, 2]
    assert [f.generators for f in fs] == [(((0, 1),),), (((2, 3),),)]


def test_a_factor_too_large_to_enumerate_gets_its_order_from_bliss():
    # Eight pendant paths hub-a_i-b_i: S_8 permutes the paths; a_i and b_i are not twins, so the factor is
    # not Sym(support) and has 8! > ORDER_BY_ELEMENTS elements.
    edges = [(0, 1 + i) for i in range(8)] + [(1 + i, 9 + i) for i in range(8)] + [(0, 17), (17, 18), (18, 19)]
    net = network_from_edges(20, edges)
    (f,) = geometric_factors(net, automorphisms(net))
    assert math.factorial(8) > ORDER_BY_ELEMENTS
    assert f.order == math.factorial(8) and not f.symmetric and f.support == tuple(range(1, 17))


@pytest.mark.parametrize("seed", range(6))
def test_planted_networks_decompose_exactly_and_finest(seed):
    net = planted_network(120, seed=seed, weighted=seed % 2 == 1).network
    sym = automorphisms(net)
    fs = geometric_factors(net, sym)
    assert math.prod(f.order for f in fs) == sym.group_order
    supports = [set(f.support) for f in fs]
    assert sum(map(len, supports)) == len(set().union(*supports))  # disjoint
    assert set().union(*supports) == {v for o in sym.orbits if len(o) > 1 for v in o}
    for f in fs:
        for gen in f.generators:  # every restricted generator is an automorphism of the whole network
            assert set(v for c in gen for v in c) <= set(f.support)
            assert _is_automorphism(net, gen)
        # Finest: no proper union Y of the factor's orbits has every generator restrict to an automorphism.
        orbits = f.orbits
        if 1 < len(orbits) <= 8:
            for r in range(1, len(orbits)):
                for part in itertools.combinations(orbits, r):
                    y = set(itertools.chain(*part))
                    restricted = [tuple(c for c in gen if c[0] in y) for gen in f.generators]
                    assert not all(_is_automorphism(net, g) for g in restricted if g), (f.support, part)
        # Exact order: the pointwise stabiliser of everything outside the support, by bliss on the network.
        colours = np.arange(1, net.num_nodes + 1)
        colours[list(f.support)] = 0
        assert automorphisms(net, colours).group_order == f.order


# --- Every branch of geometric_factors, on networks made here (issue 19, item 1) -------------------------
# Branches, in the order geometric_factors tries them: no generators; one factor (its order is |Aut|);
# Sym(support) recognised from the twin reduction's generators; one generator (cyclic); enumeration up to
# ORDER_BY_ELEMENTS; bliss on the factor's induced action; an order equal to k! recognised as Sym; and the
# product check against |Aut|.

def _pendant_paths(anchor: int, arms: int, length: int, first: int) -> tuple[list, int]:
    """``arms`` paths of ``length`` nodes hanging from ``anchor``: Sym(arms) permutes them, and the nodes
    along one path are not twins, so the factor is not Sym(support)."""
    edges = []
    for _ in range(arms):
        prev = anchor
        for _ in range(length):
            edges.append((prev, first))
            prev, first = first, first + 1
    return edges, first


def _tail(anchor: int, length: int, first: int) -> tuple[list, int]:
    """A path that makes its anchor distinguishable (the anchors of different lengths never swap)."""
    return _pendant_paths(anchor, 1, length, first)


def _two_stars_of_paths(arms_a: int, arms_b: int):
    # Hub 0 carries arms_a paths of two nodes, hub 1 carries arms_b; 0 - 1 linked, with tails of lengths 3
    # and 4 so the hubs never swap. Aut = Sym(arms_a) x Sym(arms_b), two factors.
    edges, nxt = [(0, 1)], 2
    for hub, arms, tail in ((0, arms_a, 3), (1, arms_b, 4)):
        e, nxt = _pendant_paths(hub, arms, 2, nxt)
        edges += e
        e, nxt = _tail(hub, tail, nxt)
        edges += e
    return network_from_edges(nxt, edges)


def test_two_factors_too_large_to_enumerate_get_their_orders_from_bliss():
    # The regression of issue 19: the induced action's subgraph was built with an outdated signature
    # (TypeError), a path reached only by a factor too large to enumerate beside at least one other factor.
    net = _two_stars_of_paths(6, 7)
    sym = automorphisms(net)
    fs = geometric_factors(net, sym)
    assert math.factorial(6) > ORDER_BY_ELEMENTS
    assert [f.order for f in fs] == [math.factorial(6), math.factorial(7)]
    assert not any(f.symmetric for f in fs)  # Sym(6) on 12 points, not Sym of the support
    assert sym.group_order == math.factorial(6) * math.factorial(7)


def test_bliss_on_the_induced_action_compares_weights_by_class():
    # With a weight tolerance, the symmetry search treats 1.0 and 1.0005 as one weight: the factors must
    # too (the bad pairs and the induced action work on the snapped weights).
    base = _two_stars_of_paths(6, 7)
    w = np.where(np.arange(base.sources.size) % 2 == 0, 1.0, 1.0005)
    edges = [(int(a), int(b), float(x)) for a, b, x in zip(base.sources, base.targets, w)]
    net = network_from_edges(base.num_nodes, edges, weight_tolerance=1e-3)
    sym = automorphisms(net)
    fs = geometric_factors(net, sym)
    assert sym.group_order == math.factorial(6) * math.factorial(7)
    assert [f.order for f in fs] == [math.factorial(6), math.factorial(7)]


def test_no_generators_no_factors():
    # A path 0..5 with chords 1-4 and 2-4: a smallest asymmetric graph (six nodes).
    net = network_from_edges(6, [(0, 1), (1, 2), (2, 3), (3, 4), (4, 5), (1, 4), (2, 4)])
    sym = automorphisms(net)
    assert sym.group_order == 1 and geometric_factors(net, sym) == ()


def test_twins_give_sym_and_a_single_generator_gives_a_cyclic_factor():
    # Anchor 0 carries three leaves (twins: Sym(3), 3! = 6); anchor 1 two paths of three nodes (one
    # generator, a product of three transpositions: order 2); tails of different lengths fix the anchors.
    edges, nxt = [(0, 1)], 2
    e, nxt = _pendant_paths(0, 3, 1, nxt)
    edges += e
    e, nxt = _pendant_paths(1, 2, 3, nxt)
    edges += e
    for anchor, length in ((0, 4), (1, 5)):
        e, nxt = _tail(anchor, length, nxt)
        edges += e
    net = network_from_edges(nxt, edges)
    fs = geometric_factors(net, automorphisms(net))
    assert [(len(f.support), f.order, f.symmetric) for f in fs] == [(3, 6, True), (6, 2, False)]
    assert len(fs[1].generators) == 1


def test_a_small_non_symmetric_factor_is_enumerated_and_one_equal_to_k_factorial_is_sym():
    # A wheel's rim (5-cycle, every rim node on the hub) hanging from node 0: the dihedral group D5 of order
    # 10, enumerated (several generators, not Sym). Beside it, a triangle hanging from node 1 by all three
    # of its nodes: D3 = Sym(3), whose order 3! from the enumeration marks it symmetric.
    edges = [(0, 1)]
    hub, rim = 2, list(range(3, 8))
    edges += [(0, hub)] + [(hub, r) for r in rim] + [(rim[i], rim[(i + 1) % 5]) for i in range(5)]
    tri = [8, 9, 10]
    edges += [(1, t) for t in tri] + [(tri[0], tri[1]), (tri[1], tri[2]), (tri[0], tri[2])]
    nxt = 11
    for anchor, length in ((0, 2), (1, 3)):
        e, nxt = _tail(anchor, length, nxt)
        edges += e
    net = network_from_edges(nxt, edges)
    fs = geometric_factors(net, automorphisms(net))
    by_support = {f.support: f for f in fs}
    assert by_support[tuple(rim)].order == 10 and not by_support[tuple(rim)].symmetric
    assert by_support[tuple(tri)].order == 6 and by_support[tuple(tri)].symmetric


def test_a_wrong_group_order_is_an_arithmetic_error():
    net = _two_hubs()
    sym = automorphisms(net)
    wrong = Symmetry(sym.group_order * 3, sym.generators, sym.orbits, sym.num_nodes)
    with pytest.raises(ArithmeticError, match="multiply to"):
        geometric_factors(net, wrong)


# --- Property: random graphs with planted symmetric gadgets --------------------------------------------

from hypothesis import HealthCheck, given, settings, strategies as st  # noqa: E402


@st.composite
def _gadget_networks(draw):
    """A random base graph (G(n, p) plus a spanning path, so it is connected) with gadgets planted on
    distinct anchors: pendant paths (Sym(arms) on arms x length points, bliss when large), leaves (twins),
    wheels (dihedral) and triangles (Sym(3)), each anchor then tagged by a tail of its own length."""
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    nb = draw(st.integers(4, 14))
    edges = {(i, i + 1) for i in range(nb - 1)}
    for a in range(nb):
        for b in range(a + 2, nb):
            if rng.random() < 0.25:
                edges.add((a, b))
    edges = [tuple(e) for e in edges]
    nxt = nb
    kinds = draw(st.lists(st.sampled_from(["paths", "leaves", "wheel", "triangle"]), min_size=1, max_size=4))
    anchors = rng.choice(nb, size=len(kinds), replace=False)
    for k, (kind, anchor) in enumerate(zip(kinds, anchors.tolist())):
        if kind == "paths":
            e, nxt = _pendant_paths(anchor, draw(st.integers(2, 7)), draw(st.integers(1, 3)), nxt)
        elif kind == "leaves":
            e, nxt = _pendant_paths(anchor, draw(st.integers(2, 6)), 1, nxt)
        elif kind == "wheel":
            m = draw(st.integers(4, 7))
            hub, rim = nxt, list(range(nxt + 1, nxt + 1 + m))
            e = [(anchor, hub)] + [(hub, r) for r in rim] + [(rim[i], rim[(i + 1) % m]) for i in range(m)]
            nxt += 1 + m
        else:
            tri = [nxt, nxt + 1, nxt + 2]
            e = [(anchor, t) for t in tri] + [(tri[0], tri[1]), (tri[1], tri[2]), (tri[0], tri[2])]
            nxt += 3
        edges += e
        e, nxt = _tail(anchor, 8 + k, nxt)  # tails longer than any gadget: anchors never swap
        edges += e
    return network_from_edges(nxt, edges)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_gadget_networks())
def test_factor_orders_multiply_to_aut_and_supports_are_disjoint(net):
    pynauty = pytest.importorskip("pynauty")
    sym = automorphisms(net)
    fs = geometric_factors(net, sym)
    assert math.prod(f.order for f in fs) == sym.group_order
    supports = [set(f.support) for f in fs]
    assert sum(map(len, supports)) == len(set().union(*supports))
    assert set().union(*supports) == {v for o in sym.orbits if len(o) > 1 for v in o}
    # |Aut| from an independent search (pynauty: mantissa x 10^exponent).
    adjacency = {v: [] for v in range(net.num_nodes)}
    for a, b in zip(net.sources.tolist(), net.targets.tolist()):
        adjacency[a].append(b)
    _, mantissa, exponent, _, _ = pynauty.autgrp(pynauty.Graph(net.num_nodes, adjacency_dict=adjacency))
    assert math.log10(sym.group_order) == pytest.approx(math.log10(mantissa) + exponent, abs=1e-9)
    for f in fs:  # each factor's order is the pointwise stabiliser of the rest, by bliss on the whole network
        colours = np.arange(1, net.num_nodes + 1)
        colours[list(f.support)] = 0
        assert automorphisms(net, colours).group_order == f.order
