"""engine.cost: the one cost model of the engine and the service (issue 10, "one cost model")."""

import math

import numpy as np
import pytest

from engine import cost
from engine.errors import InvalidInput
from engine.examples import NEPAL_CLUSTERS, nepal_network, six_node_network
from engine.models import get_model
from engine.msf import master_stability
from engine.patterns import given_pattern
from engine.simulate import simulate, sweep

X_TO_Y = [[0, 0, 0], [1, 0, 0], [0, 0, 0]]
LORENZ = get_model("lorenz")


@pytest.fixture(scope="module")
def nepal():
    net = nepal_network()
    return net, given_pattern(net, NEPAL_CLUSTERS)


def test_the_cost_uses_the_step_the_engine_takes(nepal):
    net, pat = nepal
    vals = [0.0, 1000.0]  # eta = 1000 at eps = 0.3: the coupling, not the node, sets the step
    c = cost.simulation_cost(net, pat, LORENZ, X_TO_Y, epsilon=0.3, parameter="eta", values=vals,
                             t_transient=1.0, t_measure=1.0)
    s = sweep(net, pat, LORENZ, X_TO_Y, parameter="eta", values=vals, epsilon=0.3, t_transient=1.0, t_measure=1.0)
    assert c.dt == s.dt == pytest.approx(2 / (0.3 * (2 * 13 + 1000)))  # Nepal: d_max = 13, a V2 node's degree
    assert c.steps == round(2.0 / s.dt) and c.units == 15 + 5 and c.runs == 2
    assert c.node_steps == 20 * c.steps * 2
    assert c.seconds == pytest.approx(c.node_steps * 3 * cost.SECONDS_PER_COMPONENT_STEP)
    # a single run: eta None means no controllers
    c1 = cost.simulation_cost(net, pat, LORENZ, X_TO_Y, epsilon=0.3, eta=None, t_transient=1.0, t_measure=1.0)
    assert c1.units == 15 and c1.dt == LORENZ.dt


def test_the_engine_refuses_what_the_cost_refuses_with_the_same_limit():
    six = six_node_network()
    pat = given_pattern(six, [[0], [1, 5], [2, 4], [3]])
    for kw in (dict(eta=1e300), dict(eta=1.0, epsilon=1e300)):
        eps = kw.pop("epsilon", 1.0)
        with pytest.raises(InvalidInput) as a:  # a 300-digit step count, refused by its size, no overflow
            cost.simulation_cost(six, pat, LORENZ, X_TO_Y, epsilon=eps, t_transient=1.0, t_measure=1.0, **kw)
        with pytest.raises(InvalidInput) as b:
            simulate(six, pat, LORENZ, X_TO_Y, eps, kw["eta"], t_transient=1.0, t_measure=1.0)
        assert a.value.field == b.value.field == "t_measure"
    # the limit is a parameter: what passes the cost with max_steps passes the engine with it
    c = cost.simulation_cost(six, pat, LORENZ, X_TO_Y, epsilon=1.0, eta=1.0, t_transient=0.0, t_measure=1.0,
                             max_steps=100)
    assert c.steps == 100
    simulate(six, pat, LORENZ, X_TO_Y, 1.0, 1.0, t_transient=0.0, t_measure=1.0, max_steps=100)
    with pytest.raises(InvalidInput):
        simulate(six, pat, LORENZ, X_TO_Y, 1.0, 1.0, t_transient=0.0, t_measure=1.01, max_steps=100)


def test_step_rule_never_returns_zero():
    assert 0 < cost.step_size(LORENZ, 3.0, 1.0, 1e308, 1e308) < 1e-300
    assert cost.step_size(LORENZ, 3.0, 1.0, 0.0, 5.0) == LORENZ.dt
    assert cost.step_size(get_model("logistic"), 3.0, 1.0, 1e308, 1e308) == 1.0


def test_msf_cost_and_the_msf_limit_are_one():
    ros = get_model("rossler")
    # issue 11 item 6: 61 points over 2200 time units, about 0.05 s of kernel time
    c = cost.msf_cost(ros, num_points=61, t_transient=200.0, t_measure=2000.0)
    assert c.units == 61 + cost.msf_refine_lanes() and c.steps == round(2200 / ros.dt)
    assert c.seconds < 1.0
    too_long = dict(num_points=2000, t_transient=0.0, t_measure=1e5)
    with pytest.raises(InvalidInput) as a:
        cost.msf_cost(LORENZ, **too_long)
    with pytest.raises(InvalidInput) as b:
        master_stability(LORENZ, X_TO_Y, **too_long)
    assert a.value.field == b.value.field == "t_measure"
    # the service prices it without the ceiling first, to name its own setting
    assert cost.msf_cost(LORENZ, **too_long, max_lane_steps=math.inf).node_steps > cost.MAX_MSF_LANE_STEPS


def test_the_estimate_is_the_benchmarks_calibration():
    # bench/bench_simulate.py: 4.6 ms per node x eta x 1000 time units (Lorenz, dt = 0.01)
    n = nepal_network()
    c = cost.simulation_cost(n, given_pattern(n, NEPAL_CLUSTERS), LORENZ, X_TO_Y, epsilon=0.0, eta=None,
                             t_transient=0.0, t_measure=1000.0)
    assert c.seconds / c.units == pytest.approx(4.6e-3, rel=0.03)
    assert np.isfinite(c.seconds)


def test_thresholds_are_priced_at_their_eta_max_never_below_the_work(nepal):
    """engine.trajectory.trajectory_price (issue 18: /v1/thresholds priced by eta_max, seeds and blocks): its rows
    are exactly the system engine.trajectory integrates, and its step never exceeds the one it takes."""
    from engine.trajectory import _system, trajectory_thresholds

    net, pat = nepal
    gamma = np.array(X_TO_Y, dtype=float)
    assert _system(net, pat).num_nodes == 3 * net.num_nodes  # controllers, quotient, blocks twice, bursts
    for eta_max in (5.0, 1000.0):
        r = trajectory_thresholds(net, pat, LORENZ, gamma, 0.3, eta_max=eta_max, t_transient=0.5, t_measure=2.5,
                                  seeds=(0,), rounds=0, run_transient=None)
        step = cost.thresholds_step(net, LORENZ, gamma, epsilon=0.3, eta_max=eta_max)
        assert step <= r.dt
    from engine.trajectory import GRID, trajectory_price

    c = trajectory_price(net, pat, LORENZ, gamma, epsilon=0.3, eta_max=1000.0, t_transient=0.5, t_measure=2.5,
                         seeds=8).part("grid")
    assert c.units == 3 * 15 and c.runs == GRID * 8 and c.steps == pytest.approx(3.0 / c.dt, abs=2)
    # the step shrinks as eta_max grows: eta_max = 1e6 costs about 1000 times the steps of eta_max = 1e3
    big = trajectory_price(net, pat, LORENZ, gamma, epsilon=0.3, eta_max=1e6, t_transient=0.5, t_measure=2.5,
                           seeds=8, max_steps=10 ** 9).part("grid")
    assert big.steps > 500 * c.steps


def test_the_trajectory_price_bounds_the_lanes_it_runs_and_weights_its_progress(nepal):
    """Issue 18 item 1: engine.trajectory.trajectory_price (engine.cost.trajectory_cost with the module's
    constants) is one price for /v1/thresholds and a sweep's prediction; the engine keeps within its lanes
    (refine_lanes per round), and on_progress reports the share of it done, rising to 1."""
    from engine.trajectory import GRID, _refinement, refine_budget, trajectory_price, trajectory_thresholds

    net, pat = nepal
    gamma = np.array(X_TO_Y, dtype=float)
    got = []
    kw = dict(eta_max=40.0, t_transient=2.0, t_measure=8.0, seeds=(0, 1), run_transient=None)
    r = trajectory_thresholds(net, pat, LORENZ, gamma, 0.3, refine_lanes=10, on_progress=got.append, **kw)
    assert GRID < r.eta_grid.size <= GRID + 2 * 10
    assert got == sorted(got) and got[-1] == 1.0 and len(got) >= 3
    price = trajectory_price(net, pat, LORENZ, gamma, epsilon=0.3, refine_lanes=10, lock_transient=None,
                             **{k: v for k, v in kw.items() if k != "run_transient"})
    assert price.part("grid").runs == GRID * 2 and price.part("refinement").runs == 2 * 10 * 2
    assert price.part("locks").steps > price.part("grid").steps  # read after 10 x t_transient
    assert price.total.node_steps == pytest.approx(sum(c.node_steps for _, c in price.parts))
    # below the budget the refinement is the unbounded rule's: REFINE etas in every bracket
    brackets = {(0.0, 1.0): 1, (2.0, 3.0): 2}
    assert np.allclose(_refinement(brackets, 8, 96), np.concatenate([np.linspace(0, 1, 10)[1:-1],
                                                                     np.linspace(2, 3, 10)[1:-1]]))
    # above it fewer per bracket; with more brackets than etas, the midpoints of the most crossed
    many = {(float(k), k + 1.0): 1 + (k == 7) for k in range(20)}
    assert _refinement(many, 8, 40).size == 40
    assert list(_refinement(many, 8, 3)) == [0.5, 1.5, 7.5]
    # a large system refines fewer etas per round (rows x etas bounded), never fewer than one bracket's
    assert refine_budget(45) == 96 and refine_budget(8607) == 11 and refine_budget(10 ** 7) == 8
