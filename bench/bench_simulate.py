"""Benchmark of engine.simulate (eqs. 3-4): the Nepal eta sweep and the growth of the cost with N.

    .venv/bin/python bench/bench_simulate.py            # full run (~1-2 min)
    .venv/bin/python bench/bench_simulate.py --quick    # shorter baseline horizon, fewer sizes

1. Nepal eta sweep (Fig. 4d): 50 values of eta in [0, 40], eps = 0.3, transient 100, measure 500,
   Lorenz x -> y. Ours with 1 and with all worker threads, against scipy ``solve_ivp`` (RK45) integrating
   all 50 copies of the enlarged network as one vectorised system, run over a shorter horizon in this
   script and scaled linearly to 600 time units.
2. Scaling: planted-symmetry networks (each of M base vertices blown up into a ring of n nodes; a base
   edge joins node t of one ring to node t of the other, so the rings are an admissible pattern) from
   N = 15 (Nepal) to N = 10^4 with M = N / 20 controllers, 8 eta lanes, one thread; cost per
   node x eta x 1000 time units.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from engine.control import control_matrix  # noqa: E402
from engine.examples import NEPAL_CLUSTERS, nepal_network  # noqa: E402
from engine.models import get_model  # noqa: E402
from engine.network import network_from_edges  # noqa: E402
from engine.patterns import given_pattern  # noqa: E402
from engine.simulate import sweep  # noqa: E402
from _machine import cpu_ticks, load_note  # noqa: E402  (bench/ is on sys.path)

X_TO_Y = np.array([[0, 0, 0], [1, 0, 0], [0, 0, 0]], dtype=float)
LORENZ = get_model("lorenz")


def scipy_nepal_sweep(net, pat, etas, eps, t_total, seed=0):
    """Baseline: solve_ivp on all eta copies at once (state [copy, unit, 3]), vectorised numpy RHS."""
    from scipy.integrate import solve_ivp

    n, M = net.num_nodes, pat.num_clusters
    W = net.laplacian.toarray()
    C = control_matrix(net, pat)
    A = np.zeros((n + M, n + M))
    A[:n, :n] = W
    A[n:, n:] = C
    pin = np.concatenate([n + pat.membership, np.arange(n, n + M)])
    L = etas.size
    rng = np.random.default_rng(seed)
    x0 = np.repeat(rng.uniform([-10, -10, 10], [10, 10, 40], size=(n + M, 3))[None], L, axis=0)
    s, r, b = LORENZ.param_values

    def f(t, y):
        X = y.reshape(L, n + M, 3)
        x, yy, z = X[..., 0], X[..., 1], X[..., 2]
        out = np.empty_like(X)
        out[..., 0] = s * (yy - x)
        cx = eps * (x @ A.T + etas[:, None] * (x[:, pin] - x))
        out[..., 1] = x * (r - z) - yy + cx
        out[..., 2] = x * yy - b * z
        return out.ravel()

    t0 = time.perf_counter()
    sol = solve_ivp(f, (0, t_total), x0.ravel(), method="RK45", rtol=1e-6, atol=1e-9)
    assert sol.success
    return time.perf_counter() - t0


def planted(num_nodes: int, ring: int = 20, seed: int = 1):
    """A connected network with an admissible pattern of num_nodes / ring clusters (see module doc)."""
    M = num_nodes // ring
    rng = np.random.default_rng(seed)
    base = {(i, (i + 1) % M) for i in range(M)} if M > 2 else {(0, 1)}
    while len(base) < int(1.5 * M):
        u, v = rng.integers(0, M, 2)
        if u != v:
            base.add((min(u, v), max(u, v)))
    edges = []
    for u in range(M):
        for t in range(ring):
            edges.append((u * ring + t, u * ring + (t + 1) % ring))
    for u, v in base:
        for t in range(ring):
            edges.append((u * ring + t, v * ring + t))
    edges = sorted({(min(a, b), max(a, b)) for a, b in edges})
    net = network_from_edges(M * ring, edges)
    pat = given_pattern(net, [list(range(u * ring, (u + 1) * ring)) for u in range(M)])
    return net, pat


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    ticks = cpu_ticks()
    net, pat = nepal_network(), given_pattern(nepal_network(), NEPAL_CLUSTERS)
    etas = np.linspace(0, 40, 50)
    opts = dict(parameter="eta", values=etas, epsilon=0.3, t_transient=100, t_measure=500)
    sweep(net, pat, LORENZ, X_TO_Y, **{**opts, "t_transient": 1, "t_measure": 1})  # load the kernels
    rows = []
    cores = os.cpu_count() or 1
    for workers in sorted({1, cores}):
        best = min(_timed(lambda: sweep(net, pat, LORENZ, X_TO_Y, workers=workers, **opts)) for _ in range(3))
        rows.append((f"engine.simulate.sweep, {workers} thread(s)", best))
    t_base = 20.0 if args.quick else 60.0
    base = scipy_nepal_sweep(net, pat, etas, 0.3, t_base) * (600.0 / t_base)
    rows.append((f"scipy solve_ivp RK45 batched (run {t_base:g} t.u., scaled to 600)", base))
    print("\nNepal eta sweep: 50 eta in [0, 40], eps = 0.3, transient 100 + measure 500, Lorenz x->y")
    print(f"{'method':62s} {'seconds':>9s} {'vs scipy':>9s}")
    for name, t in rows:
        print(f"{name:62s} {t:9.3f} {base / t:8.1f}x")

    print("\nScaling (one thread, 8 eta lanes, eps = 0.3, eta in [0, 40]; M = N/20 controllers)")
    print(f"{'N':>6s} {'M':>5s} {'links':>7s} {'t.u.':>6s} {'seconds':>8s} {'ms / (node x eta x 1000 t.u.)':>30s}")
    sizes = [15, 100, 1000, 10000] if not args.quick else [15, 1000, 10000]
    lanes = np.linspace(0, 40, 8)
    for n in sizes:
        if n == 15:
            g, p = net, pat
        else:
            g, p = planted(n)
        horizon = max(10.0, min(200.0, 2e5 / n / 8))
        sw = dict(parameter="eta", values=lanes, epsilon=0.3, t_transient=0.0, t_measure=horizon, workers=1, lanes=8)
        sweep(g, p, LORENZ, X_TO_Y, **{**sw, "t_measure": 0.05})
        t = min(_timed(lambda: sweep(g, p, LORENZ, X_TO_Y, **sw)) for _ in range(2))
        per = t / (g.num_nodes * lanes.size * horizon / 1000.0) * 1e3
        print(f"{g.num_nodes:6d} {p.num_clusters:5d} {g.num_edges:7d} {horizon:6.1f} {t:8.3f} {per:30.3f}")
    print(load_note(ticks))

def _timed(fn):
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


if __name__ == "__main__":
    main()
