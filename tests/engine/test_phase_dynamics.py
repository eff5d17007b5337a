"""The phase and grid models in the network of eqs. (3)-(4) with a difference coupling G, against an
independent integration, and the periodic errors in real runs.

The networks (the issue's "non-trivial cluster pattern"): the Nepal grid of the paper (Sec. IV.B, 15 nodes,
erratum 6 of docs/paper-notes.md) with each orbit of its automorphism group given its own parameter, so that
the node attributes keep the orbits as the pattern (V1 = 0..4, V2 = 5..7, V3 = 8..12, {13}, {14}) and the
clusters differ in their dynamics:

- Kuramoto, natural frequencies omega per orbit (1.0, -0.5, 0.3, 0.8, -1.2);
- swing equation, injections P per orbit, balanced (sum P = 0): the five V1 buses generate 1 p.u. each,
  V2 and V3 draw 0.5 and 0.6, bus 13 is a junction (0), bus 14 draws 0.5. Inertia M = 1, damping D = 0.5.

The reference integrates the equations as written in the module docstrings (engine.simulate, engine.coupling)
with scipy's solve_ivp (DOP853, rtol 1e-10, atol 1e-12), the controllers' coupling C built from its
definition (eq. 2), from the state engine.simulate starts from (``default_rng(seed).uniform`` over the
model's initial box, nodes then controllers).
"""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from engine.examples import nepal_network
from engine.models import get_model, wrap
from engine.network import with_attributes
from engine.patterns import orbit_pattern
from engine.simulate import simulate

ORBITS = [list(range(0, 5)), list(range(5, 8)), list(range(8, 13)), [13], [14]]


def per_orbit(values):
    out = np.zeros(15)
    for orbit, v in zip(ORBITS, values):
        out[orbit] = v
    return out


def nepal_with(name, values):
    return with_attributes(nepal_network(), node_params={name: per_orbit(values).tolist()})


KURAMOTO_OMEGA = (1.0, -0.5, 0.3, 0.8, -1.2)
SWING_P = (1.0, -0.5, -0.6, 0.0, -0.5)


def reference_rhs(model, adjacency, clusters, params, coupling_g):
    """d/dt of the enlarged state (N nodes, then one controller per cluster), eqs. (3)-(4) with G."""
    n, m = adjacency.shape[0], len(clusters)
    member = np.empty(n, dtype=int)
    for l, c in enumerate(clusters):
        member[c] = l
    C = np.zeros((m, m))  # eq. 2: the average weight a node of cluster l receives from cluster m
    for l, cl in enumerate(clusters):
        for k, ck in enumerate(clusters):
            if k != l:
                C[l, k] = adjacency[np.ix_(cl, ck)].sum() / len(cl)

    def rhs(t, y, eps, eta):
        X = y.reshape(n + m, -1)
        out = np.array([model.evaluate(X[i], params[i]) for i in range(n + m)])
        for i in range(n):
            for j in np.flatnonzero(adjacency[i]):
                out[i] += eps * adjacency[i, j] * coupling_g(X[j] - X[i])
            out[i] += eta * eps * coupling_g(X[n + member[i]] - X[i])
        for l in range(m):
            for k in np.flatnonzero(C[l]):
                out[n + l] += eps * C[l, k] * coupling_g(X[n + k] - X[n + l])
        return out.ravel()

    return rhs


def g_kuramoto(d):
    return np.array([math.sin(d[0])])


def g_swing(d):
    return np.array([0.0, math.sin(d[0])])


@pytest.mark.parametrize("name, values, g, epsilon, eta", [
    ("kuramoto", KURAMOTO_OMEGA, g_kuramoto, 0.4, 1.5),
    ("swing", SWING_P, g_swing, 0.6, 2.0),
], ids=["kuramoto", "swing"])
def test_network_matches_an_independent_integration(name, values, g, epsilon, eta):
    model = get_model(name, {"D": 0.5} if name == "swing" else None)
    net = nepal_with("omega" if name == "kuramoto" else "P", values)
    pattern = orbit_pattern(net)
    assert sorted(map(sorted, pattern.clusters)) == sorted(ORBITS)  # the attributes keep the orbits apart
    seed, t_end, dt = 4, 5.0, 0.002
    result = simulate(net, pattern, model, model.default_coupling, epsilon, eta, t_transient=0.0, t_measure=t_end,
                      dt=dt, seed=seed)
    n, m = net.num_nodes, pattern.num_clusters
    box = np.array(model.initial)
    x0 = np.random.default_rng(seed).uniform(box[:, 0], box[:, 1], size=(n + m, model.dim))
    pname = "omega" if name == "kuramoto" else "P"
    node_values = per_orbit(values)
    params = []
    for i in range(n + m):
        p = dict(model.params)
        p[pname] = node_values[i] if i < n else node_values[pattern.clusters[i - n][0]]
        params.append(p)
    adjacency = net.adjacency.toarray()
    rhs = reference_rhs(model, adjacency, [list(c) for c in pattern.clusters], params, g)
    ref = solve_ivp(rhs, (0.0, t_end), x0.ravel(), method="DOP853", rtol=1e-10, atol=1e-12,
                    args=(epsilon, eta)).y[:, -1].reshape(n + m, model.dim)
    rel = np.linalg.norm(result.final_state - ref) / np.linalg.norm(ref)
    assert rel < 1e-6, rel
    # the run moved: the state is not its start (a test of a frozen kernel would pass the bound above)
    assert np.linalg.norm(ref - x0) > 0.5


def test_errors_of_a_run_do_not_count_whole_turns():
    # Identical Kuramoto oscillators with sin coupling on Nepal synchronise from random phases, and some
    # settle whole turns (2 pi k) apart in their unwrapped phase: the wrapped errors see them synchronised.
    model = get_model("kuramoto")
    net = nepal_network()
    pattern = orbit_pattern(net)
    turned = 0
    for seed in range(4):
        r = simulate(net, pattern, model, model.default_coupling, 1.0, None, t_transient=30.0, t_measure=10.0,
                     seed=seed)
        theta = r.final_state[:15, 0]
        assert np.max(np.abs(wrap(theta - theta[0]))) < 1e-6  # synchronised on the circle
        turned += np.max(np.abs(theta - theta[0])) > math.pi  # ... but not as plain numbers
        assert r.network_error < 1e-6 and np.all(r.cluster_errors < 1e-6), (seed, r.cluster_errors)
        assert r.scale == pytest.approx(math.pi / 2, rel=0.2)  # one common rotation at omega = 1: the circle
    assert turned >= 1  # the wrap was exercised (computed from the runs above, not assumed)


@pytest.mark.timeout(1200)
@pytest.mark.parametrize("name, t_run", [("kuramoto", 50.0), ("swing", 100.0)])
def test_trajectory_prediction_of_the_pinned_pattern_is_the_measured_lock(name, t_run):
    # The criterion: the trajectory thresholds (engine.trajectory, read at the finite-time rate of a
    # run with this transient and window, which is what a sweep measures) within +-0.5 or 10 % of the lock
    # measured by eta sweeps (median over three seeds, the relative lock tolerance of engine.simulate).
    # Eqs. (12)-(13) do not apply here (the orbits differ in their parameters): this is the only prediction.
    from engine.simulate import measured_thresholds, sweep
    from engine.trajectory import trajectory_thresholds

    model = get_model(name, {"D": 0.5} if name == "swing" else None)
    net = nepal_with("omega" if name == "kuramoto" else "P", KURAMOTO_OMEGA if name == "kuramoto" else SWING_P)
    pattern = orbit_pattern(net)
    eps, eta_max, seeds = 0.3, 3.0, (0, 1, 2)
    induce, control = [], []
    for seed in seeds:
        m = measured_thresholds(sweep(net, pattern, model, model.default_coupling, parameter="eta",
                                      values=np.linspace(0, eta_max, 13), epsilon=eps, t_transient=t_run,
                                      t_measure=t_run, seed=seed))
        induce.append(math.inf if m.eta_induce is None else m.eta_induce)
        control.append(math.inf if m.eta_control is None else m.eta_control)
    measured = {"eta_induce": float(np.median(induce)), "eta_control": float(np.median(control))}
    th = trajectory_thresholds(net, pattern, model, model.default_coupling, eps, eta_max=eta_max,
                               t_transient=t_run, t_measure=t_run, seeds=seeds, run_transient=t_run,
                               run_measure=t_run, lock_transient=t_run, grid=13, refine=4, rounds=1)
    predicted = {"eta_induce": th.finite_time.eta_induce, "eta_control": th.finite_time.eta_control}
    for key in measured:
        assert predicted[key] is not None and math.isfinite(measured[key]), (key, measured, predicted)
        assert abs(predicted[key] - measured[key]) <= max(0.5, 0.1 * measured[key]), (key, measured, predicted)
