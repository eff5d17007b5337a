"""The fewest controllers (engine.minimal_pinning), checked against the partial-control prediction of every
subset and against simulation.

Nepal (Sec. IV.B; B of eq. 27 is diagonal: -8 on V1, -14 on V2, -9 on V3, tests/contract/test_nepal.py) with
sigma_c = 8.3 (the paper's Lorenz x -> y threshold): eq. (29) says cluster l needs pinning at eps iff
eps |lambda_l| <= 8.3, at eta = 8.3/eps - |lambda_l|. At eps = 0.62 that is V1 (8.3/0.62 - 8 = 5.39) and V3
(4.39), not V2 (0.62 x 14 = 8.68 > 8.3); at eps = 0.3 all three (19.67, 13.67, 18.67); at eps = 1 only V1
(0.3); at eps = 2 none.

Simulation: a pinned set "locks" when every non-trivial cluster's error, over the attractor's scale
measured in the same run, is below engine.simulate.RELATIVE_TOLERANCE (0.005, the sweeps' default lock
tolerance); each set is simulated at eta_max, the strongest pinning the design may use, so that a smaller
set that fails there fails at every allowed eta.
"""
from __future__ import annotations

from itertools import combinations

import numpy as np
import pytest

from engine.errors import InvalidInput
from engine.examples import SIX_NODE_PATTERNS, nepal_network, six_node_network
from engine.minimal_pinning import minimal_pinning
from engine.models import get_model
from engine.patterns import given_pattern, orbit_pattern
from engine.simulate import RELATIVE_TOLERANCE, simulate
from engine.thresholds import Stability
from engine.verification import linear_prediction
from engine.analysis import analyze

X_TO_Y = [[0, 0, 0], [1, 0, 0], [0, 0, 0]]
SHORT = dict(t_transient=100.0, t_measure=200.0, seed=1)


def locks(net, pattern, eps, eta, pinned) -> bool:
    kw = {"clusters": list(pinned)} if pinned else {}
    r = simulate(net, pattern, get_model("lorenz"), X_TO_Y, eps, eta if pinned else None, **SHORT, **kw)
    rel = r.cluster_errors / r.scale
    big = [l for l in range(pattern.num_clusters) if pattern.sizes[l] > 1]
    return bool(np.all(rel[big] < RELATIVE_TOLERANCE))


def predicted_ok(net, pattern, stability, eps, eta_max, pinned) -> bool:
    """The partial-control prediction of one pinned set (engine.verification.linear_prediction), the route
    a verification job's ``predicted`` takes, independent of the search."""
    a = analyze(net, pattern, stability, eps)
    if not pinned:
        return a.eta_induce == 0.0
    lp = linear_prediction(net, a, list(pinned))
    return lp.eta_induce is not None and lp.eta_induce <= eta_max


@pytest.mark.parametrize("eps, expected, etas", [
    (0.62, (0, 2), (8.3 / 0.62 - 8, 8.3 / 0.62 - 9)),
    (0.3, (0, 1, 2), (8.3 / 0.3 - 8, 8.3 / 0.3 - 14, 8.3 / 0.3 - 9)),
    (1.0, (0,), (8.3 - 8,)),
    (2.0, (), ()),
])
def test_nepal_design_is_eq_29_per_cluster(eps, expected, etas):
    net = nepal_network()
    d = minimal_pinning(net, orbit_pattern(net), Stability.threshold(8.3), eps, 30.0)
    assert d.pinned == expected and d.exact and d.lower_bound is None
    assert d.etas == pytest.approx(etas, rel=1e-9)
    assert d.eta == pytest.approx(max(etas, default=0.0))
    assert d.pinned_nodes == sum(len(orbit_pattern(net).clusters[c]) for c in expected)  # V1, V3: 5 nodes, V2: 3


@pytest.mark.parametrize("eps, eta_max", [(0.62, 10.0), (0.3, 25.0)])
def test_nepal_design_locks_and_no_smaller_set_does(eps, eta_max):
    # Every subset of the 5 clusters smaller than the answer, simulated at eta_max: none locks.
    net = nepal_network()
    p = orbit_pattern(net)
    d = minimal_pinning(net, p, Stability.threshold(8.3), eps, eta_max)
    assert locks(net, p, eps, eta_max, d.pinned)
    smaller = [s for k in range(len(d.pinned)) for s in combinations(range(p.num_clusters), k)]
    assert len(smaller) == {2: 6, 3: 16}[len(d.pinned)]
    locked = [s for s in smaller if locks(net, p, eps, eta_max, s)]
    assert locked == []


def test_intertwined_group_matches_every_subset_of_the_prediction():
    # S3 of the 6-node network is one group of three intertwined clusters (erratum 8): the search must find
    # the smallest subset whose partial-control prediction (computed by linear_prediction for each of the 7
    # subsets) stays within eta_max, at several sigma_c where the answer differs.
    net = six_node_network()
    p = given_pattern(net, SIX_NODE_PATTERNS["S3"])
    sizes = set()
    for sigma_c in (2.5, 3.5, 8.3):
        st = Stability.threshold(sigma_c)
        d = minimal_pinning(net, p, st, 1.0, 30.0)
        ok = [s for k in range(1, 4) for s in combinations(range(3), k) if predicted_ok(net, p, st, 1.0, 30.0, s)]
        assert d.exact and len(d.pinned) == min(len(s) for s in ok) and d.pinned in ok
        lp = linear_prediction(net, analyze(net, p, st, 1.0), list(d.pinned))
        assert d.eta == pytest.approx(lp.eta_induce, rel=1e-6)
        sizes.add(len(d.pinned))
    assert sizes == {1, 2, 3}


def test_greedy_is_a_bound_and_says_so():
    net = six_node_network()
    p = given_pattern(net, SIX_NODE_PATTERNS["S3"])
    st = Stability.threshold(3.5)
    d = minimal_pinning(net, p, st, 1.0, 30.0, exact_limit=1)
    assert not d.exact and "greedily" in d.reasons["exact"] and d.groups[0].method == "greedy"
    assert d.lower_bound == 1 and len(d.pinned) >= d.lower_bound
    assert predicted_ok(net, p, st, 1.0, 30.0, d.pinned)


def test_no_set_within_eta_max_is_null_with_the_reason():
    net = nepal_network()
    d = minimal_pinning(net, orbit_pattern(net), Stability.threshold(8.3), 0.3, 15.0)
    assert d.pinned is None and d.etas is None and d.eta is None
    assert "above eta_max = 15" in d.reasons["pinned"] and d.every_cluster_eta is None


def test_bounded_msf_only_when_stable_without_control():
    net = nepal_network()
    p = orbit_pattern(net)
    stable = minimal_pinning(net, p, Stability.bounded([(1.0, 100.0)]), 1.0, 30.0)
    assert stable.pinned == () and stable.exact
    unstable = minimal_pinning(net, p, Stability.bounded([(8.3, 10.0)]), 1.0, 30.0)
    assert unstable.pinned is None and "threshold MSF" in unstable.reasons["pinned"]


def test_bad_input_names_the_field():
    net = nepal_network()
    p = orbit_pattern(net)
    for kwargs, field in [(dict(epsilon=0.0, eta_max=1.0), "epsilon"), (dict(epsilon=1.0, eta_max=-1.0), "eta_max")]:
        with pytest.raises(InvalidInput) as err:
            minimal_pinning(net, p, Stability.threshold(8.3), **kwargs)
        assert err.value.field == field
    with pytest.raises(InvalidInput) as err:
        minimal_pinning(net, p, Stability.threshold(8.3), 1.0, 30.0, max_work=0.5)
    assert err.value.field == "pattern"


@pytest.fixture(scope="module")
def case118():
    pn = pytest.importorskip("pandapower.networks")
    import syncpin
    from syncpin import wire

    from engine.msf import master_stability
    from service.bridge import build_network, stability_from_msf

    grid = syncpin.from_pandapower(pn.case118())  # unit weights
    net = build_network(wire.Network.model_validate(grid.network))
    stability = stability_from_msf(master_stability(get_model("lorenz"), np.array(X_TO_Y, dtype=float)))
    return net, stability


def test_case118_design_locks_and_dropping_any_cluster_breaks_it(case118):
    # Lorenz x -> y with its computed MSF (sigma_c ~ 8.17), eps = 1, eta_max = 12: the design pins a few of the
    # 116 clusters; pinned at eta_max it locks, and without any one of its clusters it does not (simulated).
    net, stability = case118
    p = orbit_pattern(net)
    d = minimal_pinning(net, p, stability, 1.0, 12.0)
    assert d.exact and d.pinned and len(d.pinned) < p.num_clusters
    assert d.every_cluster_eta == pytest.approx(d.eta)  # each group here is one cluster: eq. (29) = eq. (12)
    assert locks(net, p, 1.0, 12.0, d.pinned)
    for c in d.pinned:
        assert not locks(net, p, 1.0, 12.0, tuple(x for x in d.pinned if x != c)), c
