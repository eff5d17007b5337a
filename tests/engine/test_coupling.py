"""Issue 17 items 1-2: coupling functions H(x_j) and difference couplings G(x_j - x_i) of eq. (1).

- validation (engine.coupling.parse_coupling): the field named for every bad form;
- the network kernels against an independent scipy ``solve_ivp`` integration of the same equations from the
  same state (over 5 time units, agreement to 1e-6 relative; scipy at rtol 1e-11, see ``_scipy_run``): Lorenz with the nonlinear
  H = [0, 4 tanh(x/4), 0] on the 6-node network (pattern S1, controlled, eq. 3-4), a Kuramoto network and a
  second-order (swing-type) network with G = sin of the phase difference;
- the MSF with a nonlinear H against an independent Benettin computation in numpy (within the standard
  errors); the expression form of Gamma reproducing the matrix form (MSF, analysis, sweep) to 1e-9.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from engine import examples, kernels, models
from engine.analysis import analyze
from engine.control import control_matrix
from engine.coupling import coupling_norm, global_only_reason, parse_coupling
from engine.errors import InvalidInput
from engine.msf import master_stability
from engine.patterns import given_pattern
from engine.simulate import _setup, sweep
from engine.thresholds import Stability

XY = np.array([[0.0, 0, 0], [1, 0, 0], [0, 0, 0]])  # Lorenz x -> y
TANH = {"h": {"y": "4*tanh(x/4)"}}
LORENZ = models.get_model("lorenz")


def six_node_s1():
    net = examples.six_node_network()
    return net, given_pattern(net, examples.SIX_NODE_PATTERNS["S1"])


# --- validation ----------------------------------------------------------------------------------------

@pytest.mark.parametrize("spec, field", [
    ({"h": {"y": "w"}}, "coupling.h.y"),            # not a state
    ({"h": {"q": "x"}}, "coupling.h.q"),            # receiving component not a state
    ({"g": {"y": "x"}}, "coupling.g.y"),            # G reads differences <state>_d only
    ({"g": {"y": "cos(x_d)"}}, "coupling.g.y"),     # G(0) = 1
    ({"g": {"y": "log(x_d)"}}, "coupling.g.y"),     # G(0) not finite
    ({"h": {"y": "3"}}, "coupling.h"),              # constant: couples nothing
    ({"h": {}}, "coupling.h"),
    ({"h": {"y": "x"}, "g": {"y": "x_d"}}, "coupling"),
    ([[1.0, 0], [0, 1]], "coupling"),               # wrong size
])
def test_bad_couplings_name_the_field(spec, field):
    with pytest.raises(InvalidInput) as e:
        parse_coupling(LORENZ, spec)
    assert e.value.field == field and e.value.reason


def test_parsed_forms():
    c = parse_coupling(LORENZ, TANH)
    assert c.kind == "h" and c.receiving == (1,)
    x = np.array([2.0, -1.0, 3.0])
    assert c.evaluate(x) == pytest.approx([0.0, 4 * math.tanh(0.5), 0.0], rel=1e-15)
    jac = c.jacobian_at(x)
    assert jac[1, 0] == pytest.approx(1 - math.tanh(0.5) ** 2, rel=1e-14) and np.count_nonzero(jac) == 1
    assert c.linear_matrix() is None
    lin = parse_coupling(LORENZ, {"h": {"y": "x"}})
    assert np.array_equal(lin.linear_matrix(), XY)
    g = parse_coupling(LORENZ, {"g": {"y": "sin(x_d)"}})
    assert np.array_equal(g.msf_matrix(), XY) and global_only_reason(g) is not None
    assert global_only_reason(parse_coupling(LORENZ, {"g": {"y": "2*x_d"}})) is None  # DG constant
    # the kernel cache key tells the forms apart, and not the spelling of one expression
    k = kernels.kernel_key
    assert k(LORENZ, TANH) == k(LORENZ, {"h": {"y": "4 * tanh(x / 4)"}})
    assert len({k(LORENZ, XY), k(LORENZ, {"h": {"y": "x"}}), k(LORENZ, {"g": {"y": "x_d"}}), k(LORENZ, TANH)}) == 4
    assert coupling_norm(c, LORENZ) == pytest.approx(1.0, abs=1e-3)  # max |DH| = 1 at x = 0


# --- the network kernels against scipy --------------------------------------------------------------------

def _kernel_run(net, pattern, model, coupling, eps, eta, x0, t, dt, controlled=True):
    su = _setup(net, pattern, model, coupling, controlled=controlled)
    n = su.n_nodes + su.n_ctrl
    X = np.ascontiguousarray(x0.reshape(n, model.dim, 1).copy())
    P = np.ascontiguousarray(np.repeat(np.array(model.param_values)[None, :], n, axis=0))
    system = kernels.System(params=P, indptr=su.indptr, indices=su.indices, weights=su.data, pin=su.pin)
    status = kernels.run_network(su.mod, system, kernels.lanes(X, np.array([eps]), np.array([eta])),
                                 kernels.unmeasured(), dt=dt, n_steps=int(round(t / dt)))
    assert status == 0
    return X[:, :, 0]


def _scipy_run(rhs, x0, t):
    # rtol 1e-11, tighter than the 1e-9: on the chaotic Lorenz network DOP853 at rtol 1e-9 is itself
    # 1.03e-6 away from its rtol 1e-12 solution after 5 time units (measured), above the 1e-6 being checked
    sol = solve_ivp(rhs, (0.0, t), x0.ravel(), method="DOP853", rtol=1e-11, atol=1e-12)
    assert sol.success
    return sol.y[:, -1].reshape(x0.shape)


def _relative(a, b):
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def test_lorenz_nonlinear_h_matches_scipy():
    """Eqs. (3)-(4) with H: controller l, s_l' = F(s_l) + eps sum_m c_lm H(s_m); node i in V_l,
    x_i' = F(x_i) + eps sum_j w_ij H(x_j) + eta eps (H(s_l) - H(x_i)), W the Laplacian (row sums 0)."""
    net, pat = six_node_s1()
    eps, eta, t = 1.5, 2.0, 5.0
    W = net.laplacian.toarray()
    C = np.asarray(control_matrix(net, pat, sparse=True).toarray())
    memb = pat.membership
    n, m = net.num_nodes, pat.num_clusters
    sg, rho, beta = 10.0, 35.0, 8.0 / 3.0

    def F(x):
        return np.stack([sg * (x[:, 1] - x[:, 0]), x[:, 0] * (rho - x[:, 2]) - x[:, 1], x[:, 0] * x[:, 1] - beta * x[:, 2]], 1)

    def H(x):
        out = np.zeros_like(x)
        out[:, 1] = 4 * np.tanh(x[:, 0] / 4)
        return out

    def rhs(_, z):
        z = z.reshape(n + m, 3)
        x, s = z[:n], z[n:]
        hx, hs = H(x), H(s)
        dx = F(x) + eps * (W @ hx) + eta * eps * (hs[memb] - hx)
        ds = F(s) + eps * (C @ hs)
        return np.concatenate([dx, ds]).ravel()

    rng = np.random.default_rng(3)
    x0 = np.concatenate([rng.uniform([-10, -10, 10], [10, 10, 40], size=(n + m, 3))])
    ref = _scipy_run(rhs, x0, t)
    got = _kernel_run(net, pat, LORENZ, TANH, eps, eta, x0, t, dt=5e-4)
    assert _relative(got, ref) < 1e-6
    # and the coupling matters: without it the states differ at O(1)
    free = _scipy_run(lambda _, z: F(z.reshape(-1, 3)).ravel(), x0, t)
    assert _relative(free, ref) > 1e-2


def _phase_network():
    net = examples.nepal_network()
    return net, given_pattern(net, examples.NEPAL_CLUSTERS)


def test_kuramoto_difference_coupling_matches_scipy():
    """theta_i' = w + eps sum_j w_ij sin(theta_j - theta_i) + eta eps sin(s_l - theta_i) (the Nepal grid, its
    five clusters, controllers s_l' = w + eps sum_m c_lm sin(s_m - s_l))."""
    net, pat = _phase_network()
    model = models.custom_model(["theta"], {"w": 0.7}, {"theta": "w"}, name="kuramoto_test")
    eps, eta, t = 0.2, 1.5, 5.0
    A = net.laplacian.toarray() * (1 - np.eye(net.num_nodes))  # the weights w_ij (off the diagonal)
    C = np.asarray(control_matrix(net, pat, sparse=True).toarray())
    Coff = C * (1 - np.eye(C.shape[0]))
    memb, n, m = pat.membership, net.num_nodes, pat.num_clusters

    def rhs(_, z):
        x, s = z[:n], z[n:]
        dx = 0.7 + eps * (A * np.sin(x[None, :] - x[:, None])).sum(1) + eta * eps * np.sin(s[memb] - x)
        ds = 0.7 + eps * (Coff * np.sin(s[None, :] - s[:, None])).sum(1)
        return np.concatenate([dx, ds])

    x0 = np.random.default_rng(5).uniform(-np.pi, np.pi, size=(n + m, 1))
    ref = _scipy_run(rhs, x0, t)
    got = _kernel_run(net, pat, model, {"g": {"theta": "sin(theta_d)"}}, eps, eta, x0, t, dt=1e-3)
    assert _relative(got, ref) < 1e-6
    assert _relative(x0 + 0.7 * t, ref) > 1e-3  # the coupling moved the phases


def test_second_order_difference_coupling_matches_scipy():
    """A swing-type network: theta' = omega, omega' = (P - D omega) + eps sum_j w_ij sin(theta_j - theta_i),
    uncontrolled (eq. 1) on the 6-node network."""
    net, pat = six_node_s1()
    model = models.custom_model(["theta", "omega"], {"P": 0.3, "D": 0.5}, {"theta": "omega", "omega": "P - D*omega"},
                                name="swing_test")
    eps, t = 0.8, 5.0
    W = net.laplacian.toarray()
    A = W * (1 - np.eye(6))
    n = net.num_nodes

    def rhs(_, z):
        z = z.reshape(n, 2)
        th, om = z[:, 0], z[:, 1]
        dom = 0.3 - 0.5 * om + eps * (A * np.sin(th[None, :] - th[:, None])).sum(1)
        return np.stack([om, dom], 1).ravel()

    x0 = np.random.default_rng(9).uniform(-2, 2, size=(n, 2))
    ref = _scipy_run(rhs, x0, t)
    got = _kernel_run(net, pat, model, {"g": {"omega": "sin(theta_d)"}}, eps, 0.0, x0, t, dt=1e-3, controlled=False)
    assert _relative(got, ref) < 1e-6


def test_map_with_h_follows_the_coupled_map_convention():
    """A map: x_i <- F(x_i) + eps sum_j A_ij H(F(x_j)) (engine.models), checked step by step in numpy."""
    net, pat = six_node_s1()
    model = models.get_model("logistic", {"r": 3.9})
    W = net.laplacian.toarray()
    eps = 0.05
    x0 = np.random.default_rng(1).uniform(0.1, 0.9, size=(6, 1))
    got = _kernel_run(net, pat, model, {"h": {"x": "x**2"}}, eps, 0.0, x0, 20, dt=1.0, controlled=False)
    x = x0[:, 0].copy()
    for _ in range(20):
        fx = 3.9 * x * (1 - x)
        x = fx + eps * (W @ fx ** 2)
    assert _relative(got[:, 0], x) < 1e-9


# --- the MSF ---------------------------------------------------------------------------------------------

def _benettin(sigmas, t_transient, t_measure, dt, seed, batches=10):
    """Independent Benettin computation of eq. (10) with DH(s) = [[0,0,0],[sech^2(x/4),0,0],[0,0,0]]: RK4 in
    numpy for s and one tangent vector per sigma, renormalised every 10 steps; (mean, stderr) of batch means."""
    sg, rho, beta = 10.0, 35.0, 8.0 / 3.0
    sig = np.asarray(sigmas, dtype=float)

    def f(s):
        x, y, z = s
        return np.array([sg * (y - x), x * (rho - z) - y, x * y - beta * z])

    def tangent(s, v):  # v: (3, L)
        x, y, z = s
        dh = 1.0 / np.cosh(x / 4) ** 2
        return np.stack([sg * (v[1] - v[0]), (rho - z) * v[0] - v[1] - x * v[2] - sig * dh * v[0],
                         y * v[0] + x * v[1] - beta * v[2]])

    rng = np.random.default_rng(seed)
    s = rng.uniform([-10, -10, 10], [10, 10, 40])
    v = np.repeat(rng.standard_normal(3)[:, None], sig.size, axis=1)
    v /= np.linalg.norm(v, axis=0)
    n_tr, n_me = int(t_transient / dt), int(t_measure / dt)
    per = n_me // batches
    logs = np.zeros((batches, sig.size))
    for step in range(n_tr + n_me):
        k1 = f(s); l1 = tangent(s, v)
        s2 = s + 0.5 * dt * k1; k2 = f(s2); l2 = tangent(s2, v + 0.5 * dt * l1)
        s3 = s + 0.5 * dt * k2; k3 = f(s3); l3 = tangent(s3, v + 0.5 * dt * l2)
        s4 = s + dt * k3; k4 = f(s4); l4 = tangent(s4, v + dt * l3)
        s = s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        v = v + dt / 6 * (l1 + 2 * l2 + 2 * l3 + l4)
        if (step + 1) % 10 == 0:
            nrm = np.linalg.norm(v, axis=0)
            v /= nrm
            b = (step - n_tr) // per
            if step >= n_tr and b < batches:
                logs[b] += np.log(nrm)
    means = logs / (per * dt)
    return means.mean(0), means.std(0, ddof=1) / math.sqrt(batches)


def test_msf_with_nonlinear_h_matches_an_independent_benettin():
    sigmas = [0.0, 6.0, 12.0, 18.0]
    r = master_stability(LORENZ, TANH, sigma_range=(0.0, 18.0), num_points=4, t_transient=50, t_measure=400,
                         refine=False)
    mean, se = _benettin(sigmas, 50, 400, 0.01, seed=11)
    assert np.allclose(r.sigma, sigmas)
    for k in range(4):
        assert abs(r.exponent[k] - mean[k]) < 3 * math.hypot(r.stderr[k], se[k]) + 1e-3, (k, r.exponent[k], mean[k])
    # sech^2 <= 1 weakens the coupling against Gamma = x -> y: the MSF at sigma = 12 is higher than Gamma's
    lin = master_stability(LORENZ, XY, sigma_range=(0.0, 18.0), num_points=4, t_transient=50, t_measure=400,
                           refine=False)
    assert r.exponent[2] > lin.exponent[2]


# --- the expression form of Gamma reproduces the matrix form ---------------------------------------------

def test_gamma_as_expression_reproduces_the_matrix_form():
    """{"h": {"y": "x"}} for Lorenz x -> y: MSF, the analysis built on it and an eta sweep, to 1e-9 relative."""
    expr = {"h": {"y": "x"}}
    kw = dict(sigma_range=(0.0, 20.0), num_points=21, t_transient=50, t_measure=300)
    a, b = master_stability(LORENZ, XY, **kw), master_stability(LORENZ, expr, **kw)
    np.testing.assert_allclose(b.exponent, a.exponent, rtol=1e-9, atol=1e-12)
    assert b.sigma_c == pytest.approx(a.sigma_c, rel=1e-9)
    net, pat = six_node_s1()
    an_a = analyze(net, pat, Stability.threshold(a.sigma_c), 1.0)
    an_b = analyze(net, pat, Stability.threshold(b.sigma_c), 1.0)
    assert an_b.eta_induce == pytest.approx(an_a.eta_induce, rel=1e-9)
    assert an_b.eta_control == pytest.approx(an_a.eta_control, rel=1e-9)
    sw = dict(parameter="eta", values=[0.0, 3.0, 6.0, 9.0], epsilon=1.0, t_transient=20, t_measure=40, seed=2)
    sa, sb = sweep(net, pat, LORENZ, XY, **sw), sweep(net, pat, LORENZ, expr, **sw)
    np.testing.assert_allclose(sb.cluster_errors, sa.cluster_errors, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(sb.network_error, sa.network_error, rtol=1e-9, atol=1e-12)


def test_difference_coupling_analysis_is_null_beyond_global_sync():
    """Eqs. (12)-(13) with a nonlinear G: null with the reason for a cluster pattern, given for global sync."""
    net, pat = six_node_s1()
    c = parse_coupling(LORENZ, {"g": {"y": "sin(x_d)"}})
    st = Stability.threshold(8.0).scoped(global_only_reason(c))
    a = analyze(net, pat, st, 1.0)
    assert a.eta_induce is None and a.eta_control is None
    assert "DG" in a.reasons["eta_induce"] and "DG" in a.reasons["eta_control"]
    whole = analyze(net, given_pattern(net, [list(range(6))]), st, 1.0)
    assert whole.eta_control is not None


def test_cost_and_code_size_cover_the_coupling():
    """A G is priced per link (engine.cost.link_units), an H like Gamma; an H's expressions and derivatives
    count towards the kernel size limit, refused on the field ``coupling``."""
    from engine import cost
    from engine.kernels.codegen import check_coupling_size

    net, pat = six_node_s1()
    kw = dict(epsilon=1.0, eta=2.0, t_transient=10.0, t_measure=10.0)
    base = cost.simulation_cost(net, pat, LORENZ, XY, **kw)
    assert cost.simulation_cost(net, pat, LORENZ, {"h": {"y": "x"}}, **kw).node_steps == base.node_steps
    g = cost.simulation_cost(net, pat, LORENZ, {"g": {"y": "x_d"}}, **kw)
    assert g.node_steps > base.node_steps and g.dt == base.dt
    # the trajectory prediction's price (one function for /v1/thresholds and a sweep's prediction) too
    from engine.trajectory import trajectory_price

    tkw = dict(epsilon=1.0, eta_max=10.0, t_transient=10.0, t_measure=10.0, seeds=2)
    t_base = trajectory_price(net, pat, LORENZ, XY, **tkw).total
    assert trajectory_price(net, pat, LORENZ, {"h": {"y": "x"}}, **tkw).total.node_steps == t_base.node_steps
    assert trajectory_price(net, pat, LORENZ, {"g": {"y": "x_d"}}, **tkw).total.node_steps > t_base.node_steps
    c = parse_coupling(LORENZ, {"h": {"y": " + ".join(f"tanh(x/{k})" for k in range(1, 60))}})
    size = check_coupling_size(LORENZ, c)
    with pytest.raises(InvalidInput) as e:
        check_coupling_size(LORENZ, c, limit=size - 1)
    assert e.value.field == "coupling"
    assert kernels.check_source_size(LORENZ, limit=size - 1) < size  # the model alone fits: the sum is refused


def test_map_msf_with_h_uses_dh_at_the_mapped_state():
    """A map's eq. (10) with H: dy <- (I - sigma DH(F(s))) DF(s) dy. H = x is Gamma = 1 (to 1e-9); H = x**2
    against the same recursion in numpy, from the kernel's own start (seeded like engine.msf)."""
    lm = models.get_model("logistic")
    kw = dict(sigma_range=(0.0, 1.5), num_points=7, t_transient=100, t_measure=4000, refine=False)
    a, b = master_stability(lm, [[1.0]], **kw), master_stability(lm, {"h": {"x": "x"}}, **kw)
    np.testing.assert_allclose(b.exponent, a.exponent, rtol=1e-9, atol=1e-12)
    q = master_stability(lm, {"h": {"x": "x**2"}}, **kw)
    rng = np.random.default_rng(0)
    s = rng.uniform(0.05, 0.95)
    sig = q.sigma
    logs = np.zeros(sig.size)
    for n in range(4100):
        fs = 4.0 * s * (1 - s)
        growth = np.abs((1 - sig * 2 * fs) * 4.0 * (1 - 2 * s))
        if n >= 100:
            logs += np.log(np.maximum(growth, 1e-300))
        s = fs
    ref = logs / 4000
    assert np.all(np.abs(q.exponent - ref) < 4 * q.stderr + 0.02), (q.exponent, ref)


def test_global_only_stability_nulls_the_catalogue_and_partial_control():
    from engine.catalogue import pattern_catalogue
    from engine.verification import linear_prediction

    net, pat = six_node_s1()
    why = global_only_reason(parse_coupling(LORENZ, {"g": {"y": "sin(x_d)"}}))
    st = Stability.threshold(8.0)
    cat = pattern_catalogue(net, st.scoped(why), 1.0)
    plain = pattern_catalogue(net, st, 1.0)
    assert any(p.eta_control is not None for f in plain.factors for p in f.patterns)
    pats = [p for f in cat.factors for p in f.patterns]
    assert pats and all(p.eta_induce is None and p.eta_control is None and p.reasons["eta_control"] == why
                        for p in pats)
    lp = linear_prediction(net, analyze(net, pat, st.scoped(why), 1.0), [1, 2])
    assert lp.eta_induce is None and lp.eta_control is None and lp.reasons["eta_induce"] == why
    assert linear_prediction(net, analyze(net, pat, st, 1.0), [1, 2]).eta_induce is not None
