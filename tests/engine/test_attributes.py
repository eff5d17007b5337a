"""Node attributes (issue 17, item 3): node classes and per-node parameters are vertex colours of the symmetry
search, no pattern mixes them, and a model parameter of the same name takes each node's value.

Independent references: pynauty with a vertex-colour partition (weights encoded here, independently of
engine.symmetry, by subdividing every link with a vertex coloured by its weight), and the orbit-stabiliser
theorem for the 6-node network of Fig. 3(a) (|Aut| = 4, orbits {1,4}, {2,3,5,6} in paper ids, Sec. IV.A).
"""
from __future__ import annotations

import math
from itertools import permutations

import numpy as np
import pytest

from engine.analysis import analyze
from engine.attributes import parameter_rows
from engine.catalogue import pattern_catalogue
from engine.errors import InvalidInput
from engine.examples import SIX_NODE_PATTERNS, nepal_network, six_node_network
from engine.factors import geometric_factors
from engine.models import get_model
from engine.network import network_from_edges, with_attributes
from engine.patterns import build_pattern, equitable_pattern, given_pattern, orbit_pattern
from engine.simulate import simulate
from engine.symmetry import automorphisms
from engine.thresholds import Stability

pynauty = pytest.importorskip("pynauty")

LORENZ_XY = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]


class NautyOrder(float):
    """A group order nauty gives only to double precision (log10 of it): equal to an int within 1e-13."""

    def __eq__(self, other):
        return isinstance(other, int) and abs(math.log10(other) - float(self)) < 1e-13 * max(1.0, float(self))

    __hash__ = float.__hash__


def coloured_nauty(net, colours):
    """(|Aut|, orbits) of the weighted network with node colours, by pynauty: every link is subdivided by a
    vertex whose colour cell is its exact weight; node cells are the distinct colours."""
    n, m = net.num_nodes, net.num_edges
    adjacency = {v: [] for v in range(n + m)}
    for k, (s, t) in enumerate(zip(net.sources.tolist(), net.targets.tolist())):
        adjacency[s].append(n + k)
        adjacency[t].append(n + k)
    cells = [set(np.flatnonzero(colours == c).tolist()) for c in np.unique(colours)]
    weights = net.weights
    cells += [set((n + np.flatnonzero(weights == w)).tolist()) for w in np.unique(weights)]
    g = pynauty.Graph(n + m, adjacency_dict=adjacency, vertex_coloring=cells)
    _, mantissa, exponent, orbit, _ = pynauty.autgrp(g)
    # nauty gives the order as a double mantissa x 10^exponent: exact below 10^15, else to double precision
    order = round(mantissa * 10 ** exponent) if exponent < 15 else NautyOrder(math.log10(mantissa) + exponent)
    groups: dict = {}
    for v in range(n):
        groups.setdefault(int(orbit[v]), []).append(v)
    return order, tuple(sorted(tuple(g) for g in groups.values()))


def _grid_with_twins_and_trees(seed: int):
    """A ring of 12 with chords, leaves and pendant paths hanging off it, and twin leaves: exercises the twin
    reduction and the hanging-tree pruning with colours."""
    edges = [(k, (k + 1) % 12) for k in range(12)] + [(0, 6), (3, 9)]
    nxt = 12
    for hub in (0, 3, 6, 9):
        for _ in range(3):  # three leaves per hub: twins
            edges.append((hub, nxt))
            nxt += 1
        edges += [(hub, nxt), (nxt, nxt + 1)]  # a pendant path: a hanging tree of depth 2
        nxt += 2
    rng = np.random.default_rng(seed)
    return network_from_edges(nxt, edges), rng, nxt


def _networks():
    six = six_node_network()
    classes = ["own"] + ["rest"] * 5
    yield "six-node, node 0 apart", with_attributes(six, node_classes=classes)
    nepal = nepal_network()
    rng = np.random.default_rng(5)
    yield "nepal, two classes and P", with_attributes(
        nepal, node_classes=rng.choice(["gen", "load"], nepal.num_nodes).tolist(),
        node_params={"P": rng.choice([0.5, -0.5], nepal.num_nodes).tolist()})
    ring = network_from_edges(12, [(k, (k + 1) % 12) for k in range(12)])  # the cycle path of the search
    yield "ring, every third node apart", with_attributes(ring, node_classes=[int(k % 3 == 0) for k in range(12)])
    for seed in (1, 2):
        net, rng, n = _grid_with_twins_and_trees(seed)
        yield f"ring with twins and trees, seed {seed}", with_attributes(
            net, node_classes=rng.integers(0, 2, n).tolist(), node_params={"D": rng.choice([1.0, 2.0], n).tolist()})


@pytest.mark.parametrize("name,net", list(_networks()), ids=lambda x: x if isinstance(x, str) else "")
@pytest.mark.parametrize("prune", [False, True])
def test_group_and_orbits_equal_an_independent_coloured_search(name, net, prune):
    order, orbits = coloured_nauty(net, net.colours)
    sym = automorphisms(net, prune=prune)
    assert sym.group_order == order
    assert sym.orbits == orbits
    # ... and the attributes cut the group: the uncoloured search finds more
    plain = automorphisms(network_from_edges(net.num_nodes, np.column_stack([net.sources, net.targets, net.weights])))
    assert plain.group_order > sym.group_order


def test_six_node_network_with_node_0_in_its_own_class_has_the_stabiliser_of_node_0():
    # Fig. 3(a): |Aut| = 4 and node 0 (paper's 1) has the orbit {0, 3}; fixing its class keeps the stabiliser of
    # node 0, of order 4 / 2 = 2 (orbit-stabiliser): the reflection S1, whose orbits are the pattern S1.
    net = with_attributes(six_node_network(), node_classes=[1, 0, 0, 0, 0, 0])
    sym = automorphisms(net)
    assert sym.group_order == 4 // 2
    assert [list(o) for o in sym.orbits] == SIX_NODE_PATTERNS["S1"]
    edges = set(zip(net.sources.tolist(), net.targets.tolist(), net.weights.tolist()))
    brute = 0
    for p in permutations(range(6)):
        p = np.array(p)
        if p[0] != 0:
            continue
        ps, pt = p[net.sources], p[net.targets]
        brute += set(zip(np.minimum(ps, pt).tolist(), np.maximum(ps, pt).tolist(), net.weights.tolist())) == edges
    assert brute == sym.group_order
    assert math.prod(f.order for f in geometric_factors(net, sym)) == 2


def test_a_class_label_1_and_a_label_one_string_differ():
    # Node 1 alone labelled "1": fixed, and its orbit {1, 2, 4, 5} has 4 nodes, so its stabiliser in the group
    # of order 4 is trivial; labelled 1 like the rest it is the whole group.
    assert automorphisms(with_attributes(six_node_network(), node_classes=[1, "1", 1, 1, 1, 1])).group_order == 1
    assert automorphisms(with_attributes(six_node_network(), node_classes=[1] * 6)).group_order == 4


def test_no_pattern_mixes_node_attributes():
    rng = np.random.default_rng(3)
    nepal = nepal_network()
    net = with_attributes(nepal, node_params={"P": rng.choice([1.0, 2.0], nepal.num_nodes).tolist()})
    colours = net.colours
    sym = automorphisms(net)
    patterns = [orbit_pattern(net, sym), equitable_pattern(net)]
    cat = pattern_catalogue(net, Stability.threshold(8.3), 1.0, limit=50, symmetry=sym)
    for page in cat.factors:
        for p in page.patterns:
            clusters = [list(c) for c in p.clusters] + [[v] for v in range(net.num_nodes)
                                                        if v not in page.factor.support]
            patterns.append(given_pattern(net, clusters))  # admissible, and checked not to mix
    assert len(patterns) > 2
    for p in patterns:
        for c in p.clusters:
            assert np.unique(colours[c]).size == 1, (p.kind, c)


def test_given_subgroup_and_factor_patterns_that_mix_attributes_are_refused():
    net = with_attributes(six_node_network(), node_classes=["a", "b", "b", "a", "b", "b"],
                          node_params={"rho": [28, 28, 28, 28, 30, 30]})
    with pytest.raises(InvalidInput) as err:  # S2 = {0,3}, {1,2}, {4,5}: fine; S3 pairs 1 (rho 28) with 4 (30)
        given_pattern(net, SIX_NODE_PATTERNS["S3"])
    assert err.value.field == "pattern.clusters[1]" and "rho=28" in err.value.reason and "rho=30" in err.value.reason
    assert given_pattern(net, SIX_NODE_PATTERNS["S2"]).num_clusters == 3
    with pytest.raises(InvalidInput) as err:  # S3 as a permutation (rotation by 3)
        build_pattern(net, {"kind": "subgroup", "generators": [[[0, 3], [1, 4], [2, 5]]]})
    assert err.value.field == "pattern.generators[0]" and "node 1" in err.value.reason
    plain = six_node_network()
    with pytest.raises(InvalidInput) as err:
        build_pattern(with_attributes(plain, node_classes=["a"] * 5 + ["b"]),
                      {"kind": "clusters", "clusters": [[0, 3], [1, 2, 4, 5]]})
    assert err.value.field == "pattern.clusters[1]" and "class 'b'" in err.value.reason


@pytest.mark.parametrize("kwargs,field", [
    ({"node_classes": ["a"] * 5}, "network.node_classes"),
    ({"node_classes": ["a"] * 5 + [True]}, "network.node_classes[5]"),
    ({"node_classes": ["a"] * 5 + [""]}, "network.node_classes[5]"),
    ({"node_params": {"P": [1.0] * 7}}, "network.node_params.P"),
    ({"node_params": {"P": [1.0] * 5 + [float("nan")]}}, "network.node_params.P[5]"),
    ({"node_params": {"P": [1.0] * 5 + [float("inf")]}}, "network.node_params.P[5]"),
    ({"node_params": {"P": ["x"] * 6}}, "network.node_params.P"),
    ({"node_params": {"1P": [1.0] * 6}}, "network.node_params"),
    ({"node_params": {f"p{k}": [1.0] * 6 for k in range(3)}, "max_params": 2}, "network.node_params"),
])
def test_bad_attributes_name_the_field(kwargs, field):
    with pytest.raises(InvalidInput) as err:
        with_attributes(six_node_network(), **kwargs)
    assert err.value.field == field


def test_node_params_set_the_rows_of_nodes_and_controllers():
    net = with_attributes(six_node_network(), node_params={"rho": [28, 35, 35, 28, 35, 35]})
    model = get_model("lorenz")
    pattern = orbit_pattern(net)  # {0, 3} (rho 28), {1, 2, 4, 5} (rho 35)
    rows = parameter_rows(net, pattern, model, controllers=True)
    rho = model.param_names.index("rho")
    assert rows[:, rho].tolist() == [28, 35, 35, 28, 35, 35, 28, 35]
    assert (rows[:, model.param_names.index("sigma")] == model.params["sigma"]).all()
    with pytest.raises(InvalidInput) as err:
        simulate(with_attributes(six_node_network(), node_params={"r": [1.0] * 6}), pattern, model, LORENZ_XY,
                 1.0, 5.0, t_transient=0.1, t_measure=0.1)
    assert err.value.field == "network.node_params.r" and "sigma, rho, beta" in err.value.reason


def test_uniform_node_params_simulate_exactly_as_the_model_parameter():
    # Every node and every controller with rho = 45 through node_params, against the model with rho = 45: the
    # same equations, so the same numbers bit for bit (a controller left at the default would differ).
    six = six_node_network()
    pattern = orbit_pattern(six)
    model = get_model("lorenz")
    run = dict(t_transient=2.0, t_measure=2.0, seed=4)
    by_node = simulate(with_attributes(six, node_params={"rho": [45.0] * 6}), pattern, model, LORENZ_XY, 1.0, 3.0,
                       **run)
    by_model = simulate(six, pattern, model.with_params({"rho": 45.0}), LORENZ_XY, 1.0, 3.0, **run)
    default = simulate(six, pattern, model, LORENZ_XY, 1.0, 3.0, **run)
    assert np.array_equal(by_node.controller_errors, by_model.controller_errors)
    assert np.array_equal(by_node.cluster_errors, by_model.cluster_errors)
    assert not np.array_equal(by_node.controller_errors, default.controller_errors)


def test_controllers_take_their_clusters_parameters():
    # Clusters {0, 3} at rho 28 and {1, 2, 4, 5} at rho 60, strongly pinned: each node locks to its controller
    # only if the controller runs the cluster's own F (a controller at rho 28 would leave cluster 1 apart).
    net = with_attributes(six_node_network(), node_params={"rho": [28, 60, 60, 28, 60, 60]})
    pattern = orbit_pattern(net)
    run = simulate(net, pattern, get_model("lorenz"), LORENZ_XY, 1.0, 60.0, t_transient=20.0, t_measure=10.0, seed=1)
    assert run.controller_errors.max() < 1e-6


def test_msf_predictions_are_null_where_nodes_differ():
    six = six_node_network()
    st = Stability.threshold(8.3)
    plain = analyze(six, "orbits", st, 1.0)
    classes_only = analyze(with_attributes(six, node_classes=["g"] + ["l"] * 5), "orbits", st, 1.0)
    assert classes_only.eta_control == pytest.approx(8.3)  # labels alone leave the nodes identical (eq. 13)
    differing = analyze(with_attributes(six, node_params={"rho": [28, 30, 30, 28, 30, 30]}), "orbits", st, 1.0)
    assert plain.eta_induce is not None and differing.eta_induce is None and differing.eta_control is None
    assert "identical nodes" in differing.reasons["eta_induce"]
    assert all(c.eta is None for c in differing.cluster_thresholds)
    assert differing.lambda_min == plain.lambda_min  # the spectra are the network's
    cat = pattern_catalogue(with_attributes(six, node_params={"rho": [28, 30, 30, 28, 30, 30]}), st, 1.0)
    entries = [p for page in cat.factors for p in page.patterns]
    assert entries and all(p.eta_induce is None and "identical nodes" in p.reasons["eta_induce"] for p in entries)


def test_trajectory_rows_take_their_clusters_parameters():
    # engine.trajectory integrates controllers, the quotient, the blocks' perturbed copies and the uncontrolled
    # network: with rho = 45 on every node through node_params they must all run the model at rho = 45, so the
    # exponents equal those of the model with rho = 45 bit for bit.
    from engine.trajectory import trajectory_thresholds

    six = six_node_network()
    pattern = given_pattern(six, SIX_NODE_PATTERNS["S1"])
    model = get_model("lorenz")
    kw = dict(eta_max=12.0, t_transient=5.0, t_measure=20.0, grid=4, rounds=0, seeds=(0,), lock_transient=0.0)
    by_node = trajectory_thresholds(with_attributes(six, node_params={"rho": [45.0] * 6}), pattern, model,
                                    LORENZ_XY, 1.0, **kw)
    by_model = trajectory_thresholds(six, pattern, model.with_params({"rho": 45.0}), LORENZ_XY, 1.0, **kw)
    default = trajectory_thresholds(six, pattern, model, LORENZ_XY, 1.0, **kw)
    for name in ("induce_exponent", "control_exponent", "quotient_error", "burst_error"):
        assert np.array_equal(getattr(by_node, name), getattr(by_model, name)), name
    assert not np.array_equal(by_node.control_exponent, default.control_exponent)
    assert (by_node.eta_induce, by_node.eta_control) == (by_model.eta_induce, by_model.eta_control)


def test_trajectory_rows_of_the_uncontrolled_network_take_their_nodes_parameters():
    # The uncontrolled run (cluster thresholds at eta = 0): network rows and their perturbed copies, each with
    # the parameters of the node it is (a copy of).
    from engine.attributes import cluster_parameter_rows, node_parameter_rows
    from engine.trajectory import _system, _uncontrolled_system, _with_params

    net = with_attributes(six_node_network(), node_params={"rho": [28, 40, 50, 28, 50, 40]})
    pattern = given_pattern(net, SIX_NODE_PATTERNS["S1"])
    model = get_model("lorenz")
    su = _with_params(_system(net, pattern), cluster_parameter_rows(net, pattern, model))
    m = pattern.num_clusters
    rho = model.param_names.index("rho")
    assert su.params[:m, rho].tolist() == su.params[m:2 * m, rho].tolist() == [28, 40, 50, 28]
    usu, _ = _uncontrolled_system(net, pattern, su.block_clusters)
    usu = _with_params(usu, node_parameter_rows(net, model))
    assert usu.params[:6, rho].tolist() == [28, 40, 50, 28, 50, 40]
    assert np.array_equal(usu.params[usu.pert, rho], usu.params[usu.base, rho])


# ---------------------------------------------------------------------- real grids with their attributes
# On pandapower's case118 and case2869pegase with from_pandapower(..., injections=True) no cluster of the
# orbit, equitable or factor patterns mixes node classes or injections P, and |Aut| and the orbits equal
# pynauty's coloured search. Without the attributes, case2869pegase's orbits mix generator and load buses and
# buses of different P (issue 17): checked, so that a search ignoring the attributes fails here.


def _grid(case: str, injections: bool):
    import pandapower.networks as pn
    import syncpin

    g = syncpin.from_pandapower(getattr(pn, case)(), injections=injections).network
    return network_from_edges(g["num_nodes"], g["edges"], parallel_edges="sum",
                              node_classes=g.get("node_classes"), node_params=g.get("node_params"))


def _mixed(clusters, net) -> int:
    classes = np.array([str(c) for c in net.node_classes])
    power = net.node_params["P"]
    return sum(np.unique(classes[list(c)]).size > 1 or np.unique(power[list(c)]).size > 1 for c in clusters)


@pytest.fixture(scope="module", params=["case118", "case2869pegase"])
def grid(request):
    pytest.importorskip("pandapower")
    return request.param, _grid(request.param, True)


def test_the_uncoloured_search_mixes_the_attributes(grid):
    case, net = grid
    plain = automorphisms(_grid(case, False))
    assert _mixed([o for o in plain.orbits if len(o) > 1], net) > 0


def test_no_cluster_mixes_node_classes_or_injections(grid):
    case, net = grid
    sym = automorphisms(net)
    clusters = list(orbit_pattern(net, sym).clusters) + list(equitable_pattern(net).clusters)
    factors = geometric_factors(net, sym)
    clusters += [o for f in factors for o in f.orbits]
    assert _mixed(clusters, net) == 0
    if case == "case118":  # every catalogue pattern too (few factors: all pages of 20)
        cat = pattern_catalogue(net, Stability.threshold(8.3), 1.0, limit=20, symmetry=sym, decomposition=factors)
        for page in cat.factors:
            for p in page.patterns:
                assert _mixed(p.clusters, net) == 0
                given_pattern(net, [list(c) for c in p.clusters]
                              + [[v] for v in range(net.num_nodes) if v not in page.factor.support])


def test_group_and_orbits_equal_pynauty_with_colours(grid):
    _, net = grid
    order, orbits = coloured_nauty(net, net.colours)
    sym = automorphisms(net)
    assert order == sym.group_order and sym.orbits == orbits
    assert order == automorphisms(net, prune=True).group_order  # the hanging-tree path, colours included


def test_the_factors_local_search_keeps_the_node_colours():
    # The 6-cube (|Aut| = 2^6 6! = 46080) with one antipodal pair {0, 63} in a class of its own, beside a
    # triangle: Aut = (the pair's set stabiliser, 2 x 6! = 1440) x Sym(3). The cube's factor has more elements
    # than are enumerated (engine.factors.ORDER_BY_ELEMENTS), so its order comes from bliss on the factor's
    # induced action, which must keep the colours (uncoloured it would be 46080 and the product check fails).
    cube = [(v, v ^ (1 << b)) for v in range(64) for b in range(6) if v < v ^ (1 << b)]
    net = with_attributes(network_from_edges(67, cube + [(64, 65), (65, 66), (64, 66)]),
                          node_classes=["pair" if v in (0, 63) else "rest" for v in range(67)])
    sym = automorphisms(net)
    assert sym.group_order == 2 * math.factorial(6) * math.factorial(3)
    assert sorted(f.order for f in geometric_factors(net, sym)) == [6, 1440]
