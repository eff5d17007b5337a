"""D's eigenvalues nearest 0 on the large synthetic networks: the engine's shift-invert Lanczos against LOBPCG
preconditioned by algebraic multigrid, on the same matrix, in the same run.

The matrix is the one the analysis builds: the synchronous block D (eq. 8) of the orbit pattern of
``bench/synthetic.recursive_tree_network(n, 0)``, turned into the quotient network's Laplacian pencil
``(K, N)`` (``N = diag(cluster sizes)``), whose 5 smallest nonzero eigenvalues are minus D's nearest 0.

* shift-invert: :func:`engine.laplacian.eigenvalues_nearest_zero` (ARPACK on ``N^1/2 K^+ N^1/2``, exact
  Laplacian solves by elimination + Jacobi CG on the core); "iterations" = Laplacian solves.
* LOBPCG + AMG: ``scipy.sparse.linalg.lobpcg(K, X, B=N, M=V-cycle, Y=null vectors)``, block of 8, the
  preconditioner pyamg's smoothed aggregation on K; "iterations" = LOBPCG iterations (8 V-cycles each).

Prints one table per size: method, setup + solve time, iterations, max relative difference of the 5 nonzero
eigenvalues against shift-invert, and the time ratio against shift-invert measured in the same run.

    PYTHONPATH=.:clients/python python bench/bench_eigen.py --sizes 100000,1000000
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import connected_components
from threadpoolctl import threadpool_limits

sys.path.insert(0, str(Path(__file__).resolve().parent))
import engine.laplacian as laplacian  # noqa: E402
from engine.modes import synchronous_matrix  # noqa: E402
from engine.patterns import build_pattern  # noqa: E402
from engine.symmetry import automorphisms  # noqa: E402
from synthetic import recursive_tree_network  # noqa: E402

from _machine import cpu_ticks, load_note  # noqa: E402


def quotient(n: int):
    """(links, sizes): the quotient network's link weights and the cluster sizes, as _synchronous_spectrum
    builds them from D."""
    net = recursive_tree_network(n, 0)
    pattern = build_pattern(net, "orbits", symmetry=automorphisms(net))
    d = synchronous_matrix(net, pattern)
    root = sp.diags(np.sqrt(pattern.sizes.astype(np.float64)))
    links = (root @ d @ root).tocsr()
    links.setdiag(0.0)
    links.eliminate_zeros()
    return links, pattern.sizes.astype(np.float64)


def shift_invert(links, sizes):
    solves = [0]
    original = laplacian.LaplacianSolver.solve

    def counted(self, b):
        solves[0] += 1
        return original(self, b)

    laplacian.LaplacianSolver.solve = counted
    try:
        t = time.perf_counter()
        values = laplacian.eigenvalues_nearest_zero(links, sizes, count=6)
        return time.perf_counter() - t, values[1:], solves[0], True
    finally:
        laplacian.LaplacianSolver.solve = original


def lobpcg_amg(links, sizes, maxiter: int, tol: float):
    import pyamg
    t = time.perf_counter()
    m = links.shape[0]
    k = (sp.diags(np.asarray(links.sum(axis=1)).ravel()) - links).tocsr()
    components, label = connected_components(links, directed=False)
    null = np.zeros((m, components))
    null[np.arange(m), label] = 1.0
    preconditioner = pyamg.smoothed_aggregation_solver(k, symmetry="symmetric", max_coarse=500).aspreconditioner()
    x = np.random.default_rng(0).standard_normal((m, 8))
    values, _, history = spla.lobpcg(k, x, B=sp.diags(sizes).tocsr(), M=preconditioner, Y=null, tol=tol,
                                     maxiter=maxiter, largest=False, retResidualNormsHistory=True)
    elapsed = time.perf_counter() - t
    converged = bool(np.max(history[-1][:5]) <= tol) if history else False
    return elapsed, np.sort(values)[:5], len(history), converged


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="100000,1000000", help="network sizes (nodes), comma-separated")
    ap.add_argument("--lobpcg-maxiter", type=int, default=200)
    ap.add_argument("--lobpcg-tol", type=float, default=1e-7, help="LOBPCG residual norm")
    ap.add_argument("--skip-lobpcg-above", type=int, default=10**9, help="no LOBPCG above this many clusters")
    args = ap.parse_args()
    print("# D's eigenvalues nearest 0: shift-invert vs LOBPCG + AMG\n")
    for n in (int(s) for s in args.sizes.split(",")):
        t = time.perf_counter()
        links, sizes = quotient(n)
        print(f"\n## {n:,} nodes: M = {links.shape[0]:,} clusters (matrix built in {time.perf_counter() - t:.1f} s)\n")
        start = cpu_ticks()
        with threadpool_limits(limits=1, user_api="blas"):  # as the engine runs it (see _synchronous_spectrum)
            base = shift_invert(links, sizes)
            rows = [("shift-invert Lanczos (engine)", *base)]
            if links.shape[0] <= args.skip_lobpcg_above:
                rows.append(("LOBPCG + smoothed-aggregation AMG", *lobpcg_amg(links, sizes, args.lobpcg_maxiter,
                                                                             args.lobpcg_tol)))
        print("| method | time | iterations | converged | max rel. diff vs shift-invert | time / shift-invert |")
        print("| --- | --- | --- | --- | --- | --- |")
        for name, elapsed, values, iterations, converged in rows:
            diff = float(np.max(np.abs(values - base[1]) / np.abs(base[1])))
            print(f"| {name} | {elapsed:.2f} s | {iterations} | {converged} | {diff:.1e} | "
                  f"{elapsed / base[0]:.2f} |")
        print(f"\nshift-invert eigenvalues of -D nearest 0 (nonzero): {np.array2string(base[1], precision=8)}",
              flush=True)
        print(f"{load_note(start)}; load average {' '.join(f'{x:.1f}' for x in os.getloadavg())}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
