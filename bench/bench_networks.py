"""Benchmark of real-network input (issue 9): subgroup patterns from cycle generators, disconnected networks.

    .venv/bin/python bench/bench_networks.py [--networks DIR]   # DIR: a directory of edge-list networks (default: networks/ of a shared/ folder beside the checkout)

Part 1: ``engine.patterns.subgroup_pattern`` on the generators an analysis returns (cycles of moved points),
against the same generators as image lists (one entry per node, the only form accepted before), in this
run, on every network of DIR. Both give the orbits of the full group (checked).
Part 2: ``analyze(net, None, Stability.threshold(8.3), 1.0)`` of the whole network, components and all,
against the analysis of its largest component alone (what had to be done while disconnected networks were
refused), in this run.

Each time is the fastest of up to 5 runs within a 10 s budget. The machines these run on are shared: the
load line at the end says how busy the cores were.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(BENCH))

import numpy as np  # noqa: E402

from _machine import cpu_ticks, load_note  # noqa: E402
from engine.analysis import analyze  # noqa: E402
from engine.network import Network, network_from_edges, read_edge_list  # noqa: E402
from engine.patterns import subgroup_pattern  # noqa: E402
from engine.symmetry import automorphisms, permutation_from_cycles  # noqa: E402
from engine.thresholds import Stability  # noqa: E402

NETWORKS = (ROOT / ".." / "shared" / "networks").resolve()


def fastest(fn, budget: float = 10.0, repeats: int = 5) -> float:
    best, spent = float("inf"), 0.0
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        dt = time.perf_counter() - t
        best, spent = min(best, dt), spent + dt
        if spent > budget:
            break
    return best


def largest_component(net: Network) -> Network:
    _, labels = net.components
    keep = np.flatnonzero(labels == np.bincount(labels).argmax())
    index = np.full(net.num_nodes, -1)
    index[keep] = np.arange(keep.size)
    inside = (index[net.sources] >= 0) & (index[net.targets] >= 0)
    edges = np.stack([index[net.sources[inside]], index[net.targets[inside]], net.weights[inside]], axis=1)
    return network_from_edges(int(keep.size), edges)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--networks", type=Path, default=NETWORKS, help="folder of .edges files")
    folder = parser.parse_args().networks
    if not folder.is_dir():
        print(f"no networks at {folder}: nothing to measure")
        return 0
    start = cpu_ticks()
    files = sorted(folder.glob("*.edges"))
    print("## Part 1: subgroup pattern from the analysis's generators\n")
    print("| network | N | generators | cycles (s) | image lists (s) | image lists / cycles |")
    print("|---|---|---|---|---|---|")
    nets = {}
    for path in files:
        net = nets[path.stem] = read_edge_list(path)
        sym = automorphisms(net)
        if not sym.generators:
            continue
        cycles = [[list(c) for c in g] for g in sym.generators]
        images = [permutation_from_cycles(g, net.num_nodes).tolist() for g in sym.generators]
        expected = [list(o) for o in sym.orbits]
        assert subgroup_pattern(net, cycles).as_lists() == expected == subgroup_pattern(net, images).as_lists()
        t_cyc = fastest(lambda: subgroup_pattern(net, cycles))
        t_img = fastest(lambda: subgroup_pattern(net, images))
        print(f"| {path.stem} | {net.num_nodes} | {len(cycles)} | {t_cyc:.4f} | {t_img:.4f} | {t_img / t_cyc:.1f} |")

    print("\n## Part 2: analysis of disconnected networks, whole against the largest component\n")
    print("| network | N | components | whole (s) | largest component: N | its analysis (s) | whole / largest |")
    print("|---|---|---|---|---|---|---|")
    stability = Stability.threshold(8.3)
    for name, net in nets.items():
        if net.num_components == 1:
            continue
        part = largest_component(net)
        t_all = fastest(lambda: analyze(net, None, stability, 1.0))
        t_part = fastest(lambda: analyze(part, None, stability, 1.0))
        print(f"| {name} | {net.num_nodes} | {net.num_components} | {t_all:.3f} | {part.num_nodes} | "
              f"{t_part:.3f} | {t_all / t_part:.2f} |")
    print("\n" + load_note(start))
    return 0


if __name__ == "__main__":
    sys.exit(main())
