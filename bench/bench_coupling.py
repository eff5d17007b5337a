"""Benchmark of the coupling forms of eq. (1) (engine.coupling): the Nepal 50-eta sweep with Gamma, with the
same Gamma written as an expression H, with a nonlinear H, and with a difference coupling G.

    .venv/bin/python bench/bench_coupling.py            # best of 3 per form (~1 min)
    .venv/bin/python bench/bench_coupling.py --quick    # shorter horizon

The sweep of bench/bench_simulate.py (Fig. 4d): 50 values of eta in [0, 40], eps = 0.3, transient 100 +
measure 500, Lorenz, one thread. Forms, all x -> y: Gamma (the baseline), {"h": {"y": "x"}} (the same
dynamics through the H kernel: H(x_j) once per node and stage, then the neighbour sums of H-values),
{"h": {"y": "4*tanh(x/4)"}}, and {"g": {"y": "x_d"}} (one evaluation of G per link and lane). Every form
takes the same RK4 step here (||DH|| = 1). The target (issue 17): an expression coupling costs at most 1.2x
the matrix form, measured in the same run; the forms are timed interleaved, best of the repeats.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from engine.examples import NEPAL_CLUSTERS, nepal_network  # noqa: E402
from engine.models import get_model  # noqa: E402
from engine.patterns import given_pattern  # noqa: E402
from engine.simulate import sweep  # noqa: E402
from _machine import cpu_ticks, load_note  # noqa: E402  (bench/ is on sys.path)

LORENZ = get_model("lorenz")
FORMS = [
    ("Gamma x -> y (matrix)", np.array([[0, 0, 0], [1, 0, 0], [0, 0, 0]], dtype=float)),
    ('{"h": {"y": "x"}}', {"h": {"y": "x"}}),
    ('{"h": {"y": "4*tanh(x/4)"}}', {"h": {"y": "4*tanh(x/4)"}}),
    ('{"g": {"y": "x_d"}}', {"g": {"y": "x_d"}}),
]


def _timed(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    ticks = cpu_ticks()
    net = nepal_network()
    pat = given_pattern(net, NEPAL_CLUSTERS)
    etas = np.linspace(0, 40, 50)
    horizon = (20.0, 100.0) if args.quick else (100.0, 500.0)
    opts = dict(parameter="eta", values=etas, epsilon=0.3, t_transient=horizon[0], t_measure=horizon[1], workers=1)
    for _, c in FORMS:  # compile / load every kernel first
        sweep(net, pat, LORENZ, c, **{**opts, "t_transient": 1, "t_measure": 1})
    best = {name: float("inf") for name, _ in FORMS}
    for _ in range(args.repeats):
        for name, c in FORMS:
            best[name] = min(best[name], _timed(lambda: sweep(net, pat, LORENZ, c, **opts)))
    base = best[FORMS[0][0]]
    print(f"\nNepal eta sweep: 50 eta in [0, 40], eps = 0.3, transient {horizon[0]:g} + measure {horizon[1]:g}, "
          f"Lorenz, one thread, best of {args.repeats}")
    print(f"{'coupling':34s} {'seconds':>9s} {'vs matrix':>10s}")
    for name, _ in FORMS:
        print(f"{name:34s} {best[name]:9.3f} {best[name] / base:9.2f}x")
    print(load_note(ticks))


if __name__ == "__main__":
    main()
