"""Benchmark of engine.msf (eq. 10): the 81-point Lorenz x -> y curve over 1100 time units.

    .venv/bin/python bench/bench_msf.py            # full
    .venv/bin/python bench/bench_msf.py --quick    # shorter baseline horizon

Ours: one pass of the generated numba kernel (all 81 sigma share one base trajectory; RK4, dt = 0.01),
timed after compilation, best of 5; then the whole ``master_stability`` call (grid + the refinement pass
that brackets sigma_c), with the cache bypassed. Baselines run in this script: scipy ``solve_ivp`` (RK45)
on the base trajectory and the 81 tangent systems as one vectorised system, and a numpy RK4 loop
vectorised over sigma; both over a shorter horizon, scaled linearly to 1100 time units.
Compilation: cold (empty kernel directory) and warm (a new process loading numba's on-disk cache).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path.insert(0, ROOT)

from engine.models import get_model  # noqa: E402
from engine.msf import lyapunov_curve, master_stability  # noqa: E402
from _machine import cpu_ticks, load_note  # noqa: E402  (bench/ is on sys.path)

X_TO_Y = np.array([[0, 0, 0], [1, 0, 0], [0, 0, 0]], dtype=float)
SIGMA = np.linspace(0.0, 20.0, 81)


def scipy_batched(t_total: float) -> float:
    from scipy.integrate import solve_ivp

    s_, r_, b_ = 10.0, 35.0, 8.0 / 3.0
    L = SIGMA.size

    def f(t, y):
        x, yy, z = y[0], y[1], y[2]
        V = y[3:].reshape(3, L)
        out = np.empty_like(y)
        out[0] = s_ * (yy - x)
        out[1] = x * (r_ - z) - yy
        out[2] = x * yy - b_ * z
        dv = out[3:].reshape(3, L)
        dv[0] = s_ * (V[1] - V[0])
        dv[1] = (r_ - z) * V[0] - V[1] - x * V[2] - SIGMA * V[0]
        dv[2] = yy * V[0] + x * V[1] - b_ * V[2]
        return out

    y0 = np.concatenate([[1.0, 1.0, 20.0], np.full(3 * L, 1 / np.sqrt(3))])
    t0 = time.perf_counter()
    # renormalise every time unit (as a Lyapunov computation must) by restarting the solver
    y = y0
    for k in range(int(t_total)):
        sol = solve_ivp(f, (k, k + 1), y, method="RK45", rtol=1e-6, atol=1e-9)
        y = sol.y[:, -1].copy()
        V = y[3:].reshape(3, L)
        V /= np.linalg.norm(V, axis=0)
    return time.perf_counter() - t0


def numpy_rk4(t_total: float, dt: float = 0.01) -> float:
    s_, r_, b_ = 10.0, 35.0, 8.0 / 3.0
    s = np.array([1.0, 1.0, 20.0])
    V = np.full((3, SIGMA.size), 1 / np.sqrt(3))

    def F(x):
        return np.array([s_ * (x[1] - x[0]), x[0] * (r_ - x[2]) - x[1], x[0] * x[1] - b_ * x[2]])

    def T(x, v):
        return np.stack([s_ * (v[1] - v[0]), (r_ - x[2]) * v[0] - v[1] - x[0] * v[2] - SIGMA * v[0],
                         x[1] * v[0] + x[0] * v[1] - b_ * v[2]])

    t0 = time.perf_counter()
    for k in range(int(t_total / dt)):
        k1 = F(s); l1 = T(s, V)
        s2 = s + 0.5 * dt * k1; k2 = F(s2); l2 = T(s2, V + 0.5 * dt * l1)
        s3 = s + 0.5 * dt * k2; k3 = F(s3); l3 = T(s3, V + 0.5 * dt * l2)
        s4 = s + dt * k3; k4 = F(s4); l4 = T(s4, V + dt * l3)
        s = s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        V = V + dt / 6 * (l1 + 2 * l2 + 2 * l3 + l4)
        if k % 10 == 9:
            V /= np.linalg.norm(V, axis=0)
    return time.perf_counter() - t0


def compile_times() -> tuple[float, float]:
    code = ("import time, numpy as np; t=time.perf_counter(); from engine.models import get_model; "
            "from engine.msf import lyapunov_curve; m=get_model('lorenz'); G=np.zeros((3,3)); G[1,0]=1; "
            "lyapunov_curve(m, G, np.linspace(0,20,81), t_transient=1, t_measure=10); "
            "print(time.perf_counter()-t)")
    with tempfile.TemporaryDirectory() as d:
        env = dict(os.environ, SYNCPIN_KERNEL_DIR=d)
        cold = float(subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True,
                                    text=True, check=True).stdout.strip())
        warm = float(subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True,
                                    text=True, check=True).stdout.strip())
    return cold, warm


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    ticks = cpu_ticks()
    m = get_model("lorenz")
    lyapunov_curve(m, X_TO_Y, SIGMA, t_transient=1, t_measure=10)
    grid = []
    for _ in range(5):
        t0 = time.perf_counter()
        mean, se, _ = lyapunov_curve(m, X_TO_Y, SIGMA, t_transient=100, t_measure=1000)
        grid.append(time.perf_counter() - t0)
    full = []
    for seed in range(1, 4):
        t0 = time.perf_counter()
        r = master_stability(m, X_TO_Y, seed=seed)
        full.append(time.perf_counter() - t0)
    t_sc = 5.0 if args.quick else 20.0
    t_np = 5.0 if args.quick else 20.0
    base_scipy = scipy_batched(t_sc) * 1100 / t_sc
    base_numpy = numpy_rk4(t_np) * 1100 / t_np
    cold, warm = compile_times()
    best = min(grid)
    print("\nMSF, Lorenz (10, 35, 8/3) x->y, 81 sigma in [0, 20], transient 100 + measure 1000, one core")
    print(f"{'method':66s} {'seconds':>9s} {'vs scipy':>9s}")
    rows = [
        ("engine kernel, one pass over the shared base trajectory (best of 5)", best),
        ("engine.msf.master_stability: grid + refinement pass (best of 3)", min(full)),
        (f"numpy RK4 vectorised over sigma (run {t_np:g} t.u., scaled)", base_numpy),
        (f"scipy solve_ivp RK45 batched (run {t_sc:g} t.u., scaled)", base_scipy),
    ]
    for name, t in rows:
        print(f"{name:66s} {t:9.4f} {base_scipy / t:8.0f}x")
    print(f"\nsigma_c = {r.sigma_c:.3f} +- {r.sigma_c_uncertainty:.3f} (seed 3); paper 8.3, DESIGN.md erratum 10: 8.1-8.2")
    flops = 81 * 110000 * (4 * (2 * 8 + 2 + 3 + 3 * 2) + 3 * 5)  # tangent RK4 per sigma per step, approx.
    print(f"tangent-space arithmetic ~{flops / best / 1e9:.1f} GFlop/s")
    print(f"compilation: cold {cold:.2f} s (empty cache, new process); warm {warm:.2f} s (new process, on-disk cache, "
          "including imports)")
    print(load_note(ticks))


if __name__ == "__main__":
    main()
