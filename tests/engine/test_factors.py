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
