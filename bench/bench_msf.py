"""Benchmark of engine.msf (eq. 10): the 81-point Lorenz x -> y curve over 1100 time units.

    .venv/bin/python bench/bench_msf.py            # full
    .venv/bin/python bench/bench_msf.py --quick    # shorter baseline horizon
    .venv/bin/python bench/bench_msf.py --service  # first /v1/msf of a built-in model, warm-up on and off

Ours: one pass of the generated numba kernel (all 81 sigma share one base trajectory; RK4, dt = 0.01),
timed after compilation, best of 5; then the whole ``master_stability`` call (grid + the refinement pass
that brackets sigma_c), with the cache bypassed. Baselines run in this script: a hand-written numba
kernel for exactly this case (issue 11 item 8: one base trajectory shared by all sigma, tangent vectors as
structure-of-arrays over sigma, fixed-step RK4, renormalised every 10 steps, ``fastmath=True``; same dt,
81 sigma, same span, best of 5, interleaved with ours); our generator with the MSF kernel compiled
without fast-math (what bitwise lane independence would cost); scipy ``solve_ivp`` (RK45) on the base
trajectory and the 81 tangent systems as one vectorised system, and a numpy RK4 loop vectorised over
sigma, both over a shorter horizon, scaled linearly to 1100 time units. Also printed: how far a sigma's
exponent moves between a run alone and a run inside the 81-lane grid.
Compilation: cold (empty kernel directory) and warm (a new process loading numba's on-disk cache).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import math
from pathlib import Path

import numpy as np
from numba import njit

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path.insert(0, ROOT)

from engine.kernels import cache, codegen  # noqa: E402
from engine.models import get_model  # noqa: E402
from engine.msf import lyapunov_curve, master_stability  # noqa: E402
from _machine import cpu_ticks, load_note  # noqa: E402  (bench/ is on sys.path)

X_TO_Y = np.array([[0, 0, 0], [1, 0, 0], [0, 0, 0]], dtype=float)
SIGMA = np.linspace(0.0, 20.0, 81)


@njit(fastmath=True, nogil=True)
def hand_kernel(s, sig, V, logacc, dt, n_steps, sg_, r_, b_):
    """Lorenz x -> y written by hand: base trajectory once per step, 81 tangent vectors V[3, L]."""
    nl = sig.shape[0]
    h2 = 0.5 * dt
    h6 = dt / 6.0
    x, y, z = s[0], s[1], s[2]
    for step in range(n_steps):
        k1x = sg_ * (y - x); k1y = x * (r_ - z) - y; k1z = x * y - b_ * z  # noqa: E702
        x2 = x + h2 * k1x; y2 = y + h2 * k1y; z2 = z + h2 * k1z  # noqa: E702
        k2x = sg_ * (y2 - x2); k2y = x2 * (r_ - z2) - y2; k2z = x2 * y2 - b_ * z2  # noqa: E702
        x3 = x + h2 * k2x; y3 = y + h2 * k2y; z3 = z + h2 * k2z  # noqa: E702
        k3x = sg_ * (y3 - x3); k3y = x3 * (r_ - z3) - y3; k3z = x3 * y3 - b_ * z3  # noqa: E702
        x4 = x + dt * k3x; y4 = y + dt * k3y; z4 = z + dt * k3z  # noqa: E702
        k4x = sg_ * (y4 - x4); k4y = x4 * (r_ - z4) - y4; k4z = x4 * y4 - b_ * z4  # noqa: E702
        for k in range(nl):
            c = sig[k]
            v0 = V[0, k]; v1 = V[1, k]; v2 = V[2, k]  # noqa: E702
            a0 = sg_ * (v1 - v0); a1 = (r_ - z) * v0 - v1 - x * v2 - c * v0; a2 = y * v0 + x * v1 - b_ * v2  # noqa: E702
            w0 = v0 + h2 * a0; w1 = v1 + h2 * a1; w2 = v2 + h2 * a2  # noqa: E702
            b0 = sg_ * (w1 - w0); b1 = (r_ - z2) * w0 - w1 - x2 * w2 - c * w0; b2 = y2 * w0 + x2 * w1 - b_ * w2  # noqa: E702
            w0 = v0 + h2 * b0; w1 = v1 + h2 * b1; w2 = v2 + h2 * b2  # noqa: E702
            c0 = sg_ * (w1 - w0); c1 = (r_ - z3) * w0 - w1 - x3 * w2 - c * w0; c2 = y3 * w0 + x3 * w1 - b_ * w2  # noqa: E702
            w0 = v0 + dt * c0; w1 = v1 + dt * c1; w2 = v2 + dt * c2  # noqa: E702
            d0 = sg_ * (w1 - w0); d1 = (r_ - z4) * w0 - w1 - x4 * w2 - c * w0; d2 = y4 * w0 + x4 * w1 - b_ * w2  # noqa: E702
            V[0, k] = v0 + h6 * (a0 + 2 * b0 + 2 * c0 + d0)
            V[1, k] = v1 + h6 * (a1 + 2 * b1 + 2 * c1 + d1)
            V[2, k] = v2 + h6 * (a2 + 2 * b2 + 2 * c2 + d2)
        x = x + h6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        y = y + h6 * (k1y + 2 * k2y + 2 * k3y + k4y)
        z = z + h6 * (k1z + 2 * k2z + 2 * k3z + k4z)
        if (step + 1) % 10 == 0:
            for k in range(nl):
                n = math.sqrt(V[0, k] ** 2 + V[1, k] ** 2 + V[2, k] ** 2)
                logacc[k] += math.log(n)
                V[0, k] /= n; V[1, k] /= n; V[2, k] /= n  # noqa: E702
    s[0] = x; s[1] = y; s[2] = z  # noqa: E702
    return 0


def hand_run(n_tr: int, n_me: int, dt: float = 0.01) -> tuple[float, np.ndarray]:
    s = np.array([1.0, 1.0, 20.0])
    V = np.full((3, SIGMA.size), 1 / np.sqrt(3))
    la = np.zeros(SIGMA.size)
    t0 = time.perf_counter()
    hand_kernel(s, SIGMA, V, la, dt, n_tr, 10.0, 35.0, 8.0 / 3.0)
    la[:] = 0.0
    hand_kernel(s, SIGMA, V, la, dt, n_me, 10.0, 35.0, 8.0 / 3.0)
    return time.perf_counter() - t0, la / (n_me * dt)


def strict_kernel(m):
    """Our generator's kernel with the MSF driver compiled without fast-math (bitwise lane independence)."""
    saved = codegen.MSF_FASTMATH
    codegen.MSF_FASTMATH = False
    try:
        src = codegen.generate_source(m, X_TO_Y)
    finally:
        codegen.MSF_FASTMATH = saved
    path = Path(tempfile.mkdtemp()) / "syncpin_k_strict_bench.py"
    path.write_text(src)
    return cache._import("strict_bench", path)


def kernel_run(mod, m, n_tr: int, n_me: int, dt: float = 0.01) -> float:
    s = np.array([1.0, 1.0, 20.0])
    V = np.full((3, SIGMA.size), 1 / np.sqrt(3))
    la = np.zeros(SIGMA.size)
    P = np.array(m.param_values)
    t0 = time.perf_counter()
    mod.msf_run(s, P, SIGMA, V, la, dt, n_tr, 10)
    mod.msf_run(s, P, SIGMA, V, la, dt, n_me, 10)
    return time.perf_counter() - t0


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


def first_call_through_service() -> None:
    """The first and second POST /v1/msf (Rossler x -> x) of a fresh service, with KERNEL_WARM=diagonal and
    none, alternated; the kernel directory is filled first (by a service with warm-up), so that both
    measure loading, not compiling."""
    import glob
    import socket

    import httpx

    work = tempfile.mkdtemp()
    kdir = os.path.join(work, "kernels")

    def start(warm: str):
        with socket.socket() as sk:
            sk.bind(("127.0.0.1", 0))
            port = sk.getsockname()[1]
        env = dict(os.environ, HOST="127.0.0.1", PORT=str(port), DATA_DIR=os.path.join(work, f"data{port}"),
                   WORKERS="1", POOL_WORKERS="1", KERNEL_WARM=warm, SYNCPIN_KERNEL_DIR=kdir, LOG_LEVEL="WARNING",
                   PYTHONPATH=ROOT)
        proc = subprocess.Popen([sys.executable, "-m", "service"], cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        url = f"http://127.0.0.1:{port}"
        for _ in range(600):
            try:
                if httpx.get(url + "/readyz", timeout=2).status_code == 200:
                    break
            except httpx.HTTPError:
                pass
            time.sleep(0.5)
        return proc, url

    body = {"model": {"name": "rossler"}, "coupling": [[1, 0, 0], [0, 0, 0], [0, 0, 0]], "num_points": 5,
            "t_transient": 1, "t_measure": 5}
    proc, _ = start("diagonal")
    while len(glob.glob(kdir + "/*.msf.ready")) < 13 or len(glob.glob(kdir + "/*.net.ready")) < 13:
        time.sleep(2)
    proc.terminate()
    proc.wait()
    print("\nfirst POST /v1/msf of a new service (1 pool process), kernels on disk; Rossler x -> x, 5 sigma")
    for warm in ("none", "diagonal", "none", "diagonal"):
        proc, url = start(warm)
        time.sleep(15)  # the pool's background loading of the built-in kernels
        times = []
        for seed in (0, 1):
            t0 = time.perf_counter()
            r = httpx.post(url + "/v1/msf", json=dict(body, seed=seed), timeout=120)
            times.append(time.perf_counter() - t0)
            assert r.status_code == 200, r.text
        print(f"KERNEL_WARM={warm:9s} first {times[0]:.3f} s, second {times[1]:.3f} s")
        proc.terminate()
        proc.wait()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--service", action="store_true", help="only the first-call measurement through the service")
    args = ap.parse_args()
    if args.service:
        ticks = cpu_ticks()
        first_call_through_service()
        print(load_note(ticks))
        return
    ticks = cpu_ticks()
    m = get_model("lorenz")
    lyapunov_curve(m, X_TO_Y, SIGMA, t_transient=1, t_measure=10)
    hand_run(10, 100)
    strict = strict_kernel(m)
    kernel_run(strict, m, 10, 100)
    grid, hand, strict_t = [], [], []
    for _ in range(5):  # interleaved, so that a change in the machine's load hits all three alike
        t0 = time.perf_counter()
        mean, se, _ = lyapunov_curve(m, X_TO_Y, SIGMA, t_transient=100, t_measure=1000)
        grid.append(time.perf_counter() - t0)
        t_hand, lam_hand = hand_run(10000, 100000)
        hand.append(t_hand)
        strict_t.append(kernel_run(strict, m, 10000, 100000))
    # lane independence under MSF_FASTMATH: a sigma alone against the same sigma inside the grid
    drift = 0.0
    for k in (0, 20, 33, 60, 80):
        one, _, _ = lyapunov_curve(m, X_TO_Y, SIGMA[k:k + 1], t_transient=100, t_measure=1000)
        drift = max(drift, abs(one[0] - mean[k]) / max(abs(mean[k]), 1e-300))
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
        ("hand-written numba kernel, fastmath=True (best of 5)", min(hand)),
        ("engine generator, MSF kernel without fast-math (best of 5)", min(strict_t)),
        ("engine.msf.master_stability: grid + refinement pass (best of 3)", min(full)),
        (f"numpy RK4 vectorised over sigma (run {t_np:g} t.u., scaled)", base_numpy),
        (f"scipy solve_ivp RK45 batched (run {t_sc:g} t.u., scaled)", base_scipy),
    ]
    for name, t in rows:
        print(f"{name:66s} {t:9.4f} {base_scipy / t:8.0f}x")
    print(f"\nengine kernel vs hand-written: {min(hand) / best:.2f}x the hand-written kernel's speed "
          f"(>1: ours faster); without fast-math: {min(hand) / min(strict_t):.2f}x")
    print(f"largest relative change of Lambda(sigma) between a sigma alone and inside the 81-lane grid: {drift:.1e}")
    sc_hand = SIGMA[np.argmax(lam_hand < 0)]
    print(f"first sigma with Lambda < 0 on the grid: engine {SIGMA[np.argmax(mean < 0)]:.2f}, hand-written {sc_hand:.2f}")
    print(f"\nsigma_c = {r.sigma_c:.3f} +- {r.sigma_c_uncertainty:.3f} (seed 3); paper 8.3, docs/paper-notes.md erratum 10: 8.1-8.2")
    flops = 81 * 110000 * (4 * (2 * 8 + 2 + 3 + 3 * 2) + 3 * 5)  # tangent RK4 per sigma per step, approx.
    print(f"tangent-space arithmetic ~{flops / best / 1e9:.1f} GFlop/s")
    print(f"compilation: cold {cold:.2f} s (empty cache, new process); warm {warm:.2f} s (new process, on-disk cache, "
          "including imports)")
    print(load_note(ticks))


if __name__ == "__main__":
    main()
