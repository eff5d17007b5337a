"""The fewest controllers (engine.minimal_pinning) on pandapower grids, against the analysis of the same
pattern and the partial-control prediction with every cluster pinned, measured in the same run.

Per grid (unit weights, orbit pattern, Lorenz x -> y with sigma_c 8.17, the API's default MSF; eps = 1,
eta_max = 20):

* ``analysis``: ``engine.analysis.analyze`` (symmetry, pattern, spectra, eqs. 12, 13, 29): the baseline a
  user runs first;
* ``every cluster``: ``engine.partial_control.predict_partial_control`` with every cluster pinned at eta_max
  (one prediction of one pinned set, on the spectra already computed);
* ``design``: ``minimal_pinning`` on the same spectra (the search itself), and ``design + spectra``: with
  ``engine.modes.mode_spectra`` included (what the service's ``POST /v1/control-designs`` computes after
  building the pattern, the MSF aside).

Each time is the best of ``--repeat`` runs. The ratio column is against ``analysis``. Then the cost model's
calibration (engine.cost.MAX_DESIGN_WORK): ladders of rings whose clusters are all intertwined (one group of
K clusters, ``tests/service/test_cost_limits.py``), their ``design_work`` units against the measured search
time, i.e. the seconds a unit takes on this machine.

    PYTHONPATH=.:clients/python python bench/bench_minimal_pinning.py [--quick]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import cpu_ticks, load_note  # noqa: E402

from engine.analysis import analyze  # noqa: E402
from engine.cost import design_work  # noqa: E402
from engine.minimal_pinning import minimal_pinning  # noqa: E402
from engine.modes import mode_spectra  # noqa: E402
from engine.network import network_from_edges  # noqa: E402
from engine.partial_control import pinning, predict_partial_control  # noqa: E402
from engine.patterns import orbit_pattern  # noqa: E402
from engine.symmetry import automorphisms  # noqa: E402
from engine.thresholds import Stability  # noqa: E402

SIGMA_C = 8.17  # the MSF of Lorenz x -> y at the API's default resolution (issue 18: 8.173)
EPS, ETA_MAX = 1.0, 20.0


def grid(name: str):
    import pandapower.networks as pn
    import syncpin

    from service.bridge import build_network
    from syncpin import wire

    g = syncpin.from_pandapower(getattr(pn, name)())
    return build_network(wire.Network.model_validate(g.network))


def best(fn, repeat: int):
    out, times = None, []
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return out, min(times)


def ladder(num_rings: int, ring: int):
    edges = []
    for u in range(num_rings):
        for t in range(ring):
            edges.append([u * ring + t, u * ring + (t + 1) % ring])
            if u + 1 < num_rings:
                edges.append([u * ring + t, (u + 1) * ring + t])
    return network_from_edges(num_rings * ring, edges)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="case118 and case2869pegase only, 3 repeats")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    names = ["case118", "case2869pegase"] if args.quick else ["case118", "case300", "case2869pegase", "case9241pegase"]
    repeat = 3 if args.quick else args.repeat
    st = Stability.threshold(SIGMA_C)
    start = cpu_ticks()
    print(f"fewest controllers, eps = {EPS:g}, eta_max = {ETA_MAX:g}, sigma_c = {SIGMA_C} (one core, best of {repeat})")
    print(f"{'grid':16s} {'nodes':>6s} {'clusters':>8s} {'groups':>6s} {'pinned':>6s} {'exact':>5s} "
          f"{'analysis s':>10s} {'every cl. s':>11s} {'design s':>9s} {'+spectra s':>10s} {'ratio':>6s}")
    with threadpool_limits(1):
        for name in names:
            net = grid(name)
            sym = automorphisms(net)
            p = orbit_pattern(net, symmetry=sym) if "symmetry" in orbit_pattern.__code__.co_varnames else orbit_pattern(net)
            a, t_analysis = best(lambda: analyze(net, p, st, EPS, symmetry=sym), repeat)
            modes = a.modes
            _, t_every = best(lambda: predict_partial_control(net, p, pinning(p, ETA_MAX), st, EPS, modes=modes),
                              repeat)
            d, t_design = best(lambda: minimal_pinning(net, p, st, EPS, ETA_MAX, modes=modes), repeat)
            _, t_full = best(lambda: minimal_pinning(net, p, st, EPS, ETA_MAX, modes=mode_spectra(net, p)), repeat)
            pinned = "-" if d.pinned is None else str(len(d.pinned))
            print(f"{name:16s} {net.num_nodes:6d} {p.num_clusters:8d} {len(modes.transverse_blocks):6d} "
                  f"{pinned:>6s} {str(d.exact):>5s} {t_analysis:10.3f} {t_every:11.3f} {t_design:9.4f} "
                  f"{t_full:10.3f} {t_full / t_analysis:6.2f}")
        print("\ncost model (engine.cost.design_work) against the search time, one group of K intertwined clusters")
        print(f"{'ladder':12s} {'K':>3s} {'modes':>6s} {'units':>10s} {'search s':>9s} {'s per 1e9 units':>16s}")
        for rings, size in ([(8, 5), (12, 8)] if args.quick else [(8, 5), (12, 8), (16, 10), (20, 3), (24, 4), (26, 4)]):
            net = ladder(rings, size)
            p = orbit_pattern(net)
            modes = mode_spectra(net, p)
            units = design_work(modes.transverse_blocks)
            _, t = best(lambda: minimal_pinning(net, p, Stability.threshold(8.3), 1.0, 50.0, modes=modes), 1)
            k = max(len(g.clusters) for g in modes.transverse_blocks)
            nmodes = int(sum(np.asarray(g.eigenvalues).size for g in modes.transverse_blocks))
            print(f"{rings}x{size:<9d} {k:3d} {nmodes:6d} {units:10.3g} {t:9.3f} {1e9 * t / units:16.3f}")
    print(load_note(start))
    return 0


if __name__ == "__main__":
    sys.exit(main())
