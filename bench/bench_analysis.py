"""Benchmark of the analysis (symmetry + modes + thresholds) against automorphism-search baselines.

    .venv/bin/python bench/bench_analysis.py            # full run (several minutes)
    .venv/bin/python bench/bench_analysis.py --quick    # a small subset, to try it

Part 1, symmetry, on every network of the ``BENCH_NETWORKS`` directory (read with ``require_connected=False``):
``engine.symmetry.automorphisms`` against raw pybliss, pynauty, igraph and networkx on the same input, all
in this run. Every baseline gets the same weight encoding as ours gives bliss (links of the most common
weight stay plain edges, every other link is subdivided by a vertex coloured by its weight class), but on
the whole graph, without our twin reduction; building the tool's graph from the edge arrays is timed.
igraph's time is ``count_automorphisms`` + ``automorphism_group`` (two bliss runs: the order and the
generators, which is what one call of ours returns). networkx enumerates every automorphism with
``GraphMatcher(g, g, edge_match=weight equality)``, so it runs only where |Aut| <= 10^6. Colour refinement
(``engine.patterns.equitable_pattern``) is the lower bound. Baselines run in subprocesses with timeouts.
Every finished tool is checked against ours: the exact group order (pynauty gives mantissa x 10^exp:
log10 compared to 1e-9) and the orbits; a mismatch is printed loudly and the exit status is 1.

Part 2, analysis: ``analyze(net, None, Stability.threshold(8.3), 1.0)`` on the largest connected
component of each network (each in a subprocess with a timeout), the Nepal grid (median of many repeats)
and the US grid end to end (read the file + analyse, first call in a fresh process).

Part 3, synthetic networks from ``bench/synthetic.py`` at N = 10^3, 10^4, 10^5: symmetry (ours, pybliss,
pynauty up to 10^4), full analysis and its peak memory (peak RSS, ``VmHWM``, of a fresh process).

Part 4, any cluster structure, any size (``--parts 4``; ``--big`` sets the large network's size): the whole
analysis of a ring of 10^5 nodes and a 300 x 300 torus (one cluster each), and of a random recursive tree
plus 10 % extra links of 10^6 nodes (``bench/synthetic.py``, seed 0), each in a fresh process with its peak
RSS, against the engine of commit 6fbc474 (``git archive``, imported by the same workers) in the same run:
where the baseline cannot finish (one dense cluster of 10^5 nodes) it runs at a size it can (ring 2000,
torus 50 x 50); the Nepal and US grid rows check the fast paths. Then the search after the reductions on the
large network, bliss against Traces (``dreadnaut`` from passagemath-nauty, when installed). The networks
directory can be moved with ``BENCH_NETWORKS``.

Timing: each measurement repeats while it has used less than ``--budget`` seconds, at most 5 times, and
reports the fastest run (the median for Nepal). Times exclude interpreter start-up and file reading
(except the end-to-end row).
"""
from __future__ import annotations

import time

_T_START = time.perf_counter()  # for the end-to-end row: engine import time from process start

import argparse
import datetime as _dt
import itertools
import json
import math
import os
import platform
import resource
import subprocess
import sys
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

# Exact group orders of 10^4-node graphs have thousands of digits (pybliss converts through a decimal string).
sys.set_int_max_str_digits(0)

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(BENCH))
if os.environ.get("BENCH_ENGINE_ROOT"):  # a worker measuring another commit's engine (part 4's baseline)
    sys.path.insert(0, os.environ["BENCH_ENGINE_ROOT"])

from engine.network import Network, network_from_edges, read_edge_list  # noqa: E402

NETWORKS = Path(os.environ.get("BENCH_NETWORKS", ROOT / ".." / "shared" / "networks")).resolve()
QUICK_NETWORKS = ("karate.edges", "karate_w.edges", "lesmis_w.edges", "dolphins.edges", "uspowergrid.edges")
NX_MAX_ORDER = 10**6
SIGMA_C = 8.3
EPSILON = 1.0


# ----------------------------------------------------------------------------------------------------
# Inputs
# ----------------------------------------------------------------------------------------------------

def largest_component(net: Network) -> Network:
    """The largest connected component, relabelled 0..n-1 in the original order."""
    _, labels = connected_components(net.adjacency, directed=False)
    keep = labels == np.argmax(np.bincount(labels))
    if keep.all():
        return net
    index = np.full(net.num_nodes, -1)
    index[keep] = np.arange(int(keep.sum()))
    e = keep[net.sources] & keep[net.targets]
    edges = np.column_stack([index[net.sources[e]], index[net.targets[e]], net.weights[e]])
    return network_from_edges(int(keep.sum()), edges)


def load(source: str) -> Network:
    """``file:<path>``, ``lcc:<path>``, ``synthetic:<N>:<seed>`` or ``nepal``."""
    kind, _, rest = source.partition(":")
    if kind == "file":
        return read_edge_list(rest, require_connected=False)
    if kind == "lcc":
        return largest_component(read_edge_list(rest, require_connected=False))
    if kind == "synthetic":
        from synthetic import planted_network
        n, seed = rest.split(":")
        return planted_network(int(n), int(seed)).network
    if kind == "nepal":
        from engine.examples import nepal_network
        return nepal_network()
    if kind == "ring":
        n = int(rest)
        return network_from_edges(n, np.column_stack([np.arange(n), (np.arange(n) + 1) % n, np.ones(n)]))
    if kind == "torus":
        a = int(rest)
        idx = np.arange(a * a).reshape(a, a)
        links = np.concatenate([np.column_stack([idx.ravel(), np.roll(idx, 1, 1).ravel()]),
                                np.column_stack([idx.ravel(), np.roll(idx, 1, 0).ravel()])])
        return network_from_edges(a * a, np.column_stack([links, np.ones(len(links))]))
    if kind == "rrt":
        from synthetic import recursive_tree_network
        n, seed = rest.split(":")
        return recursive_tree_network(int(n), int(seed))
    raise ValueError(f"unknown source {source!r}")


def header_of(path: Path) -> dict:
    with path.open() as fh:
        line = fh.readline()
    out = {}
    if line.startswith("#"):
        body = line[1:].strip()
        head, _, source = body.partition("source=")
        out = dict(tok.split("=", 1) for tok in head.split() if "=" in tok)
        out["source"] = source.strip()
    return out


# ----------------------------------------------------------------------------------------------------
# The shared weight encoding and the tools
# ----------------------------------------------------------------------------------------------------

def encode(net: Network):
    """Vertex-coloured simple graph with the automorphisms of the weighted network.

    Links of the most common weight are plain edges; every other link (i, j) becomes i - s - j with a
    subdivision vertex s coloured 1 + (its weight class). Node colour 0. Returns (num_vertices,
    edges int64[k, 2], colours int64[num_vertices], num_colours).
    """
    n = net.num_nodes
    _, wclass = np.unique(net.weights, return_inverse=True)
    wclass = wclass.ravel()
    plain = int(np.bincount(wclass).argmax()) if wclass.size else 0
    sub = np.flatnonzero(wclass != plain)
    keep = wclass == plain
    sv = n + np.arange(sub.size)
    edges = np.concatenate([
        np.column_stack([net.sources[keep], net.targets[keep]]),
        np.column_stack([net.sources[sub], sv]),
        np.column_stack([sv, net.targets[sub]]),
    ]).astype(np.int64)
    others = np.unique(wclass[sub])
    colour_of_class = np.zeros(max(int(wclass.max()) + 1 if wclass.size else 1, 1), dtype=np.int64)
    colour_of_class[others] = 1 + np.arange(others.size)
    colours = np.concatenate([np.zeros(n, dtype=np.int64), colour_of_class[wclass[sub]]])
    return n + sub.size, edges, colours, 1 + others.size


def moved_part(perm, n: int):
    """(moved points, their images) of an image array restricted to 0..n-1: a generator of a large group
    stored whole would cost O(n) memory each (thousands of generators at n = 10^5 are gigabytes)."""
    p = np.asarray(perm[:n], dtype=np.int64)
    moved = np.flatnonzero(p != np.arange(n))
    return moved, p[moved]


def labels_from_perms(perms, n: int) -> np.ndarray:
    """Orbit labels (smallest member of each orbit) of the group generated by ``perms``, given as
    (moved, images) pairs, on 0..n-1."""
    if not perms:
        return np.arange(n)
    src = np.concatenate([np.arange(n)] + [m for m, _ in perms])
    dst = np.concatenate([np.arange(n)] + [im for _, im in perms])
    g = sp.coo_matrix((np.ones(src.size), (src, dst)), shape=(n, n))
    _, comp = connected_components(g, directed=False)
    first = np.full(comp.max() + 1, n)
    np.minimum.at(first, comp, np.arange(n))
    return first[comp]


def canonical(labels) -> np.ndarray:
    """Any orbit labelling -> the smallest member of each orbit."""
    labels = np.asarray(labels)
    _, comp = np.unique(labels, return_inverse=True)
    comp = comp.ravel()
    first = np.full(comp.max() + 1, labels.size)
    np.minimum.at(first, comp, np.arange(labels.size))
    return first[comp]


def tool_ours(net: Network):
    from engine.symmetry import automorphisms
    return automorphisms(net)  # orbits are part of its answer; their labels are made outside the timing


def labels_of_orbits(s) -> dict:
    """The comparison format (order, smallest member of each node's orbit) of a Symmetry."""
    labels = np.empty(s.num_nodes, dtype=np.int64)
    labels[np.fromiter(itertools.chain.from_iterable(s.orbits), dtype=np.int64, count=s.num_nodes)] = \
        np.repeat([orb[0] for orb in s.orbits], [len(orb) for orb in s.orbits])
    return {"order": s.group_order, "labels": labels}


def tool_cr(net: Network):
    from engine.patterns import equitable_pattern
    p = equitable_pattern(net)
    return {"cells": p.num_clusters}


def tool_pybliss(net: Network):
    import pybliss
    nv, edges, colours, _ = encode(net)
    g = pybliss.Graph(nv)
    for v in np.flatnonzero(colours).tolist():
        g.change_color(v, int(colours[v]))
    for a, b in edges.tolist():
        g.add_edge(a, b)
    gens = []
    stats = pybliss.Stats()
    g.find_automorphisms(stats, lambda _n, aut: gens.append(moved_part(aut, net.num_nodes)))
    return {"order": int(stats.group_size), "labels": labels_from_perms(gens, net.num_nodes)}


def tool_pynauty(net: Network):
    import pynauty
    nv, edges, colours, ncol = encode(net)
    adjacency: dict[int, list[int]] = {}
    for a, b in edges.tolist():
        adjacency.setdefault(a, []).append(b)
    cells = [set(np.flatnonzero(colours == c).tolist()) for c in range(ncol)]
    g = pynauty.Graph(nv, directed=False, adjacency_dict=adjacency, vertex_coloring=cells)
    _gens, mantissa, exponent, orbits, _count = pynauty.autgrp(g)
    return {"log10": math.log10(mantissa) + exponent,
            "labels": canonical(np.asarray(orbits[:net.num_nodes]))}


def tool_igraph(net: Network):
    import igraph
    nv, edges, colours, _ = encode(net)
    g = igraph.Graph(n=nv, edges=edges)
    colour = colours.tolist()
    order = g.count_automorphisms(color=colour)
    gens = [moved_part(p, net.num_nodes) for p in g.automorphism_group(color=colour)]
    return {"order": order, "labels": labels_from_perms(gens, net.num_nodes)}


def tool_networkx(net: Network):
    import networkx as nx
    from networkx.algorithms.isomorphism import GraphMatcher
    g = nx.Graph()
    g.add_nodes_from(range(net.num_nodes))
    g.add_weighted_edges_from(zip(net.sources.tolist(), net.targets.tolist(), net.weights.tolist()))
    gm = GraphMatcher(g, g, edge_match=lambda a, b: a["weight"] == b["weight"])
    count = 0
    src, dst = [], []
    for mapping in gm.isomorphisms_iter():
        count += 1
        for k, v in mapping.items():
            if k != v:
                src.append(k)
                dst.append(v)
    n = net.num_nodes
    gph = sp.coo_matrix((np.ones(len(src)), (src, dst)), shape=(n, n))
    _, comp = connected_components(gph, directed=False)
    return {"order": count, "labels": canonical(comp)}


def tool_analysis(net: Network):
    from engine.analysis import analyze
    from engine.thresholds import Stability
    a = analyze(net, None, Stability.threshold(SIGMA_C), EPSILON)
    return {"clusters": len(a.clusters), "eta_induce": a.eta_induce, "eta_control": a.eta_control,
            "log10": a.symmetry.log10_group_order, "order": a.symmetry.group_order, "lambda_min": a.lambda_min,
            "lambda_s2": a.lambda_s2, "complete": all(getattr(b, "complete", True) for b in a.transverse_blocks)}


def tool_core_search(net: Network):
    """Part 4: the search after the reductions, bliss (what automorphisms() runs) against nauty's Traces
    through dreadnaut (passagemath-nauty's binary, when installed), on the same coloured core quotient."""
    from engine.hanging_trees import prune_hanging_trees
    from engine.symmetry import weight_classes
    n = net.num_nodes
    wclass = weight_classes(net)
    t0 = time.perf_counter()
    forest = prune_hanging_trees(n, net.sources, net.targets, wclass, np.zeros(n, dtype=np.int64))
    t_prune = time.perf_counter() - t0
    core = forest.core
    index = np.full(n, -1)
    index[core] = np.arange(core.size)
    keep = (index[net.sources] >= 0) & (index[net.targets] >= 0)
    cs, ct = index[net.sources[keep]], index[net.targets[keep]]
    colours = forest.core_colour
    import pybliss
    t0 = time.perf_counter()
    g = pybliss.Graph(core.size)
    for v in np.flatnonzero(colours).tolist():
        g.change_color(v, int(colours[v]))
    for a, b in zip(cs.tolist(), ct.tolist()):
        g.add_edge(a, b)
    stats = pybliss.Stats()
    g.find_automorphisms(stats, lambda _n, _aut: None)
    t_bliss = time.perf_counter() - t0
    out = {"prune": t_prune, "core": int(core.size), "core_edges": int(cs.size), "bliss": t_bliss,
           "bliss_log10": math.log10(int(str(stats.group_size_as_bignum)))}
    dreadnaut = _dreadnaut()
    if dreadnaut:
        import tempfile
        t0 = time.perf_counter()
        order = np.lexsort((np.arange(core.size), colours))
        cells = np.split(order, np.flatnonzero(np.diff(colours[order])) + 1)
        lines = ["At -a -m", f"n={core.size} g"]  # Traces, no automorphisms or levels printed
        nbrs = [[] for _ in range(core.size)]
        for a, b in zip(cs.tolist(), ct.tolist()):
            nbrs[a].append(b)
        lines += [" ".join(map(str, nb)) + ";" for nb in nbrs]
        lines[-1] = lines[-1][:-1] + " ."  # "0." would be read as a number
        lines.append("f=[" + "|".join(" ".join(map(str, c.tolist())) for c in cells) + "]")
        lines.append("x q")
        with tempfile.NamedTemporaryFile("w", suffix=".dre", delete=False) as fh:
            fh.write("\n".join(lines) + "\n")
        t_write = time.perf_counter() - t0
        t0 = time.perf_counter()
        proc = subprocess.run([dreadnaut], stdin=open(fh.name), capture_output=True, text=True, timeout=600)
        t_traces = time.perf_counter() - t0
        os.unlink(fh.name)
        grp = [ln for ln in proc.stdout.splitlines() if "grpsize" in ln]
        out.update({"traces_write": t_write, "traces": t_traces, "traces_line": grp[-1].strip() if grp else
                    proc.stdout[-200:]})
    return out


def _dreadnaut() -> str | None:
    import shutil
    found = shutil.which("dreadnaut")
    if found:
        return found
    try:
        import sage_wheels  # noqa: F401  (passagemath's binaries live beside it)
    except ImportError:
        pass
    for cand in Path(sys.prefix).glob("lib/python*/site-packages/sage_wheels/bin/dreadnaut"):
        return str(cand)
    return None


TOOLS = {"ours": tool_ours, "cr": tool_cr, "pybliss": tool_pybliss, "pynauty": tool_pynauty,
         "igraph": tool_igraph, "networkx": tool_networkx, "analysis": tool_analysis,
         "core_search": tool_core_search}


def timed(fn, net, budget: float, max_repeats: int):
    """Run fn(net) until ``budget`` seconds are used or ``max_repeats`` runs are done; all run times."""
    times, cpu = [], []
    result = None
    spent = 0.0
    while len(times) < max_repeats and (not times or spent < budget):
        c0 = time.process_time()
        t0 = time.perf_counter()
        result = fn(net)
        dt = time.perf_counter() - t0
        cpu.append(time.process_time() - c0)
        times.append(dt)
        spent += dt
    timed.last_cpu = cpu  # CPU time of the same runs: on a shared machine it shows what waiting added
    return times, result


def peak_rss_kib() -> int:
    """Peak resident memory of this process image, KiB.

    ``VmHWM`` of /proc/self/status rather than ``getrusage(RUSAGE_SELF).ru_maxrss``: on Linux ru_maxrss
    survives fork + exec, so a child of a big benchmark process would report its parent's peak.
    """
    try:
        for line in open("/proc/self/status"):
            if line.startswith("VmHWM:"):
                return int(line.split()[1])
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


def _watchdog(deadline: float) -> None:
    """Just before the parent's timeout, report the peak memory so far and stop (a killed child tells
    nothing)."""
    import threading

    def fire():
        rss = peak_rss_kib()
        sys.stdout.write("\n" + json.dumps({"timeout": float(os.environ["BENCH_TIMEOUT"]),
                                            "rss_peak_kib": rss}) + "\n")
        sys.stdout.flush()
        os._exit(0)

    t = threading.Timer(deadline, fire)
    t.daemon = True
    t.start()


def worker(tool: str, source: str, budget: float, max_repeats: int) -> dict:
    if os.environ.get("BENCH_TIMEOUT"):
        _watchdog(max(1.0, float(os.environ["BENCH_TIMEOUT"]) - 3.0))
    net = load(source)
    rss_before = peak_rss_kib()
    times, result = timed(TOOLS[tool], net, budget, max_repeats)
    if tool == "ours":
        result = labels_of_orbits(result)
    out = {"times": times, "cpu_times": timed.last_cpu, "n": net.num_nodes, "e": net.num_edges,
           "rss_before_kib": rss_before, "rss_peak_kib": peak_rss_kib()}
    for key, value in (result or {}).items():
        if key == "order":
            out["order"] = str(value)  # exact, any size
        elif key == "labels":
            out["labels"] = np.asarray(value).tolist()
        else:
            out[key] = value
    if tool == "analysis" and not source.startswith(("synthetic", "ring", "torus", "rrt")):  # where the time goes: the symmetry search alone on the same input
        stimes, _ = timed(tool_ours, net, budget, max_repeats)
        out["symmetry_times"] = stimes
    return out


def end_to_end(path: str) -> dict:
    """First analysis in a fresh process, file reading included (imports timed separately)."""
    from engine.analysis import analyze
    from engine.thresholds import Stability
    t0 = _T_START
    t1 = time.perf_counter()
    net = read_edge_list(path)
    a = analyze(net, None, Stability.threshold(SIGMA_C), EPSILON)
    t2 = time.perf_counter()
    return {"import": t1 - t0, "e2e": t2 - t1, "clusters": len(a.clusters)}


def run_worker(tool: str, source: str, timeout: float, budget: float, max_repeats: int = 30,
               engine_root: str | None = None) -> dict:
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", tool, "--source", source,
           "--budget", str(budget), "--max-repeats", str(max_repeats)]
    env = {**os.environ, "PYTHONHASHSEED": "0", "BENCH_TIMEOUT": str(timeout)}
    if engine_root:
        env["BENCH_ENGINE_ROOT"] = engine_root
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)
    except subprocess.TimeoutExpired:
        return {"timeout": timeout}
    if proc.returncode != 0:
        tail = (proc.stderr.strip().splitlines() or ["(no output)"])[-1]
        return {"error": f"exit {proc.returncode}: {tail}"}
    return json.loads(proc.stdout.strip().splitlines()[-1])


# ----------------------------------------------------------------------------------------------------
# Reporting
# ----------------------------------------------------------------------------------------------------

def fmt_t(t: float | None) -> str:
    if t is None:
        return "-"
    if t < 1e-3:
        return f"{t * 1e6:.0f} us"
    if t < 1.0:
        return f"{t * 1e3:.1f} ms"
    return f"{t:.2f} s"


def cell(res: dict | None, stat=min) -> str:
    if res is None:
        return "-"
    if "skip" in res:
        return res["skip"]
    if "timeout" in res:
        return f"> {res['timeout']:g} s"
    if "error" in res:
        return "error"
    return fmt_t(stat(res["times"]))


def ratio(base: dict | None, ours: float, stat=min) -> str:
    if base is None or "skip" in base or "error" in base:
        return "-"
    if "timeout" in base:
        return f"> {base['timeout'] / ours:.1f}x"
    return fmt_r(stat(base["times"]) / ours)


def fmt_r(r: float) -> str:
    return f"{r:.1f}x" if r >= 1 else f"{r:.2f}x"


def table(head: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def check_agreement(name: str, tool: str, res: dict, ours: dict, mismatches: list[str]) -> str:
    """'ok', or the mismatch (also appended to ``mismatches``)."""
    if res is None or "times" not in res:
        return ""
    problems = []
    our_order = int(ours["order"])
    if "order" in res:
        if int(res["order"]) != our_order:
            problems.append(f"order {tool} = {res['order'][:40]} (log10 {math.log10(int(res['order'])):.9f}) "
                            f"vs ours {str(our_order)[:40]} (log10 {math.log10(our_order):.9f})")
    elif "log10" in res:
        if abs(res["log10"] - math.log10(our_order)) > 1e-9:
            problems.append(f"log10 order {tool} = {res['log10']:.12f} vs ours {math.log10(our_order):.12f}")
    if "labels" in res:
        theirs = np.asarray(res["labels"])
        mine = np.asarray(ours["labels"])
        if not np.array_equal(theirs, mine):
            bad = np.flatnonzero(theirs != mine)
            v = int(bad[0])
            problems.append(f"orbits differ at {bad.size} nodes, e.g. node {v}: {tool} puts it with "
                            f"{int(theirs[v])}, ours with {int(mine[v])} "
                            f"({np.unique(theirs).size} vs {np.unique(mine).size} orbits)")
    if problems:
        msg = f"MISMATCH {name} / {tool}: " + "; ".join(problems)
        mismatches.append(msg)
        print("!" * 100 + "\n" + msg + "\n" + "!" * 100, file=sys.stderr, flush=True)
        return "MISMATCH"
    return "ok"


def machine() -> str:
    cpu = "?"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import igraph
    import networkx
    import pybliss  # noqa: F401
    import pynauty
    from importlib.metadata import version
    return (f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, numpy {np.__version__}, "
            f"pybliss {version('pybliss')}, pynauty {pynauty.__version__}, igraph {igraph.__version__}, "
            f"networkx {networkx.__version__}")


def load_avg() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


# ----------------------------------------------------------------------------------------------------
# The parts
# ----------------------------------------------------------------------------------------------------

def part_symmetry(files: list[Path], args, mismatches: list[str], verdicts: list[str]):
    from engine.symmetry import automorphisms  # noqa: F401  (import cost outside the timings)
    rows, src_rows = [], []
    slower, slower_cpu = [], []
    for path in files:
        name = path.stem
        info = header_of(path)
        net = read_edge_list(path, require_connected=False)
        source = f"file:{path}"
        # Ours in a fresh process too, like every baseline: a long-lived process that has held big graphs
        # runs the same search measurably slower (allocator and cache state).
        o = run_worker("ours", source, args.timeout_bliss, args.budget)
        if "times" not in o:
            mismatches.append(f"FAILED {name}: our symmetry search did not finish ({cell(o)})")
            continue
        t_ours, c_ours = min(o["times"]), min(o["cpu_times"])
        ours = {"order": int(o["order"]), "labels": np.asarray(o["labels"])}
        cr_res = run_worker("cr", source, args.timeout_bliss, args.budget)
        cr_times, cr = cr_res.get("times", [float("nan")]), {"cells": cr_res.get("cells", "-")}
        res = {"pybliss": run_worker("pybliss", source, args.timeout_bliss, args.budget),
               "pynauty": run_worker("pynauty", source, args.timeout, args.budget),
               "igraph": run_worker("igraph", source, args.timeout, args.budget)}
        if ours["order"] <= NX_MAX_ORDER:
            res["networkx"] = run_worker("networkx", source, args.timeout_nx, args.budget)
        else:
            res["networkx"] = {"skip": "skip"}
        ours_json = {"order": str(ours["order"]), "labels": ours["labels"].tolist()}
        agree = [check_agreement(name, t, r, ours_json, mismatches) for t, r in res.items()]
        agree = [a for a in agree if a]
        verdict = "MISMATCH" if "MISMATCH" in agree else f"ok ({len(agree)})"
        log10 = math.log10(ours["order"])
        orbits = int(np.unique(ours["labels"]).size)
        b = res["pybliss"]
        c_bliss = min(b["cpu_times"]) if "times" in b else None
        if "times" in b and min(b["times"]) < t_ours:
            slower.append(f"{name} (ours {fmt_t(t_ours)}, pybliss {fmt_t(min(b['times']))})")
        elif "times" not in b:
            slower.append(f"{name} (pybliss {cell(b)})")
        if c_bliss is not None and c_bliss < c_ours:
            slower_cpu.append(f"{name} ({fmt_t(c_ours)} vs {fmt_t(c_bliss)})")
        rows.append([name, str(net.num_nodes), str(net.num_edges), info.get("weighted", "?"), f"{log10:.2f}",
                     str(orbits), str(cr["cells"]), fmt_t(min(cr_times)), fmt_t(t_ours), cell(res["pybliss"]),
                     cell(res["pynauty"]), cell(res["igraph"]), cell(res["networkx"]),
                     ratio(res["pybliss"], t_ours), ratio(res["pynauty"], t_ours), ratio(res["igraph"], t_ours),
                     fmt_t(c_ours), fmt_t(c_bliss), fmt_r(c_bliss / c_ours) if c_bliss else "-", verdict])
        src_rows.append([name, info.get("source", "?")])
        print(f"  {name}: ours {fmt_t(t_ours)}, pybliss {cell(res['pybliss'])}, pynauty {cell(res['pynauty'])},"
              f" igraph {cell(res['igraph'])}, networkx {cell(res['networkx'])} [{verdict}]", file=sys.stderr,
              flush=True)
    head = ["network", "N", "E", "w", "log10 \\|Aut\\|", "orbits", "CR cells", "colour refinement", "ours",
            "pybliss", "pynauty", "igraph", "networkx", "pybliss/ours", "pynauty/ours", "igraph/ours",
            "ours CPU", "pybliss CPU", "pybliss/ours CPU", "tools agree"]
    print(f"\n## Part 1: automorphism group (symmetry detection) on the networks in {NETWORKS.name}/\n")
    print(table(head, rows))
    print("\nWall time, fastest of up to 30 runs within 2 s; 'CPU': process CPU time of the same runs (what waiting for a "
          "core on the shared machine does not inflate). networkx 'skip': |Aut| > 10^6 automorphisms to "
          "enumerate one by one. 'tools agree': finished tools whose order and orbits equal ours.")
    print("\nSources:\n")
    print(table(["network", "source"], src_rows))
    cpu_note = (f"; by CPU time (load-independent) slower on {len(slower_cpu)}: " + "; ".join(slower_cpu)
                if slower_cpu else "; by CPU time: at least as fast on every network")
    if slower:
        verdicts.append(f"symmetry at least as fast as pybliss on every network: NOT MET, slower by wall time on "
                        f"{len(slower)} of {len(files)}: " + "; ".join(slower) + cpu_note)
    else:
        verdicts.append(f"symmetry at least as fast as pybliss on every network: met by wall time "
                        f"({len(files)} of {len(files)})" + cpu_note)


def part_analysis(files: list[Path], args, verdicts: list[str]):
    rows = []
    for path in files:
        name = path.stem
        a = run_worker("analysis", f"lcc:{path}", args.timeout_analysis, args.budget)
        b = run_worker("pybliss", f"lcc:{path}", args.timeout_bliss, args.budget)
        if "times" in a:
            t = min(a["times"])
            rows.append([name, str(a["n"]), str(a["e"]), f"{a['log10']:.2f}", str(a["clusters"]),
                         fmt_t(min(a["symmetry_times"])), fmt_t(t), cell(b), ratio(b, t),
                         f"{a['rss_peak_kib'] / 1024:.0f}"])
        else:
            rss = f">= {a['rss_peak_kib'] / 1024:.0f}" if "rss_peak_kib" in a else "-"
            rows.append([name, "-", "-", "-", "-", "-", cell(a), cell(b), "-", rss])
        print(f"  analysis {name}: {rows[-1][6]}", file=sys.stderr, flush=True)

    reps = args.nepal_repeats
    nep = run_worker("analysis", "nepal", 120, budget=1e9, max_repeats=reps)
    nep_b = run_worker("pybliss", "nepal", 120, budget=1e9, max_repeats=reps)
    t_nep = float(np.median(nep["times"]))
    rows.append(["nepal (median of %d)" % reps, str(nep["n"]), str(nep["e"]), f"{nep['log10']:.2f}",
                 str(nep["clusters"]), fmt_t(float(np.median(nep["symmetry_times"]))), fmt_t(t_nep),
                 cell(nep_b, np.median), ratio(nep_b, t_nep, np.median), f"{nep['rss_peak_kib'] / 1024:.0f}"])
    head = ["network (largest component)", "N", "E", "log10 \\|Aut\\|", "clusters M", "ours: symmetry",
            "ours: whole analysis", "pybliss (symmetry only)", "pybliss/analysis", "peak RSS MiB"]
    print("\n## Part 2: whole analysis (symmetry + control network + modes + thresholds)\n")
    print(f"`analyze(net, None, Stability.threshold({SIGMA_C}), {EPSILON})`, fastest of up to 30 runs within 2 s "
          "(Nepal: median); pybliss on the same component in the same run.\n")
    print(table(head, rows))
    nep_min = min(nep["times"])
    nep_cpu = float(np.median(nep["cpu_times"]))
    print(f"\nNepal, {reps} runs in one process: median {fmt_t(t_nep)}, fastest {fmt_t(nep_min)}, median CPU "
          f"time {fmt_t(nep_cpu)}; symmetry alone median {fmt_t(float(np.median(nep['symmetry_times'])))}; "
          f"pybliss alone median {cell(nep_b, np.median)}.")
    verdicts.append(f"whole Nepal analysis under 5 ms: {'met' if t_nep < 5e-3 else 'NOT MET'} "
                    f"(median {fmt_t(t_nep)} over {reps} runs, fastest {fmt_t(nep_min)}, median CPU "
                    f"{fmt_t(nep_cpu)}; pybliss symmetry alone {cell(nep_b, np.median)})")

    grid = NETWORKS / "uspowergrid.edges"
    if grid.exists():
        e2e = []
        for _ in range(3):
            try:
                proc = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--end-to-end", str(grid)],
                                      capture_output=True, text=True, timeout=args.timeout_analysis)
                e2e.append(json.loads(proc.stdout.strip().splitlines()[-1]))
            except (subprocess.TimeoutExpired, IndexError, json.JSONDecodeError):
                pass
        if e2e:
            best = min(r["e2e"] for r in e2e)
            imp = min(r["import"] for r in e2e)
            warm = next((r for r in rows if r[0] == "uspowergrid"), None)
            warm_s = warm[6] if warm else "-"
            bl = next((r for r in rows if r[0] == "uspowergrid"), None)
            print(f"\nUS grid end to end (fresh process: read the file + first analyze(), best of {len(e2e)} "
                  f"processes): {fmt_t(best)} (numpy/scipy/engine imports, {fmt_t(imp)}, not included); warm analyze() "
                  f"{warm_s}; pybliss symmetry alone {bl[7] if bl else '-'}.")
            verdicts.append(f"US grid analysis under 0.5 s end to end: {'met' if best < 0.5 else 'NOT MET'} "
                            f"(read + analyse {fmt_t(best)}, warm analyse {warm_s}, "
                            f"pybliss symmetry alone {bl[7] if bl else '-'})")
        else:
            verdicts.append("US grid analysis under 0.5 s end to end: NOT MET (did not finish)")


def part_synthetic(sizes: list[int], args, mismatches: list[str], verdicts: list[str]):
    from synthetic import planted_network
    rows = []
    for n in sizes:
        seed = 1
        p = planted_network(n, seed)
        net = p.network
        source = f"synthetic:{n}:{seed}"
        o = run_worker("ours", source, args.timeout_bliss, args.budget)
        if "times" not in o:
            rows.append([f"{n:,}", str(net.num_edges), "-", "-", "-", "-", cell(o)] + ["-"] * 11)
            continue
        t = min(o["times"])
        ours = {"order": int(o["order"]), "labels": np.asarray(o["labels"])}
        b = run_worker("pybliss", source, args.timeout_bliss, args.budget)
        nau = run_worker("pynauty", source, args.timeout, args.budget) if n <= 10**4 else {"skip": "not run"}
        ours_json = {"order": str(ours["order"]), "labels": ours["labels"].tolist()}
        agree = [check_agreement(f"synthetic N={n}", tool, r, ours_json, mismatches)
                 for tool, r in (("pybliss", b), ("pynauty", nau))]
        ok = "MISMATCH" if "MISMATCH" in agree else "ok"
        planted_ok = ours["order"] % p.planted_order == 0
        if not planted_ok:
            mismatches.append(f"MISMATCH synthetic N={n}: planted order 10^{math.log10(p.planted_order):.2f} "
                              f"does not divide ours 10^{math.log10(ours['order']):.2f}")
            ok = "MISMATCH"
        an = run_worker("analysis", source, args.timeout_analysis, args.budget, max_repeats=3)
        if "times" in an:
            t_an = min(an["times"])
            an_cells = [fmt_t(t_an), f"{an['rss_peak_kib'] / 1024:.0f}", f"{an['rss_before_kib'] / 1024:.0f}",
                        ratio(b, t_an)]
        else:
            t_an = None
            rss = f">= {an['rss_peak_kib'] / 1024:.0f}" if "rss_peak_kib" in an else "-"
            an_cells = [cell(an), rss, "-", "-"]
        rows.append([f"{n:,}", str(net.num_edges), " ".join(f"{k} {v}" for k, v in p.motifs.items()),
                     f"{math.log10(ours['order']):.1f}", f"{math.log10(p.planted_order):.1f}",
                     str(int(np.unique(ours["labels"]).size)), fmt_t(t), f"{o['rss_peak_kib'] / 1024:.0f}",
                     f"{b['rss_peak_kib'] / 1024:.0f}" if "rss_peak_kib" in b else "-", cell(b), cell(nau),
                     ratio(b, t), ratio(nau, t), ok] + an_cells)
        print(f"  synthetic {n}: ours {fmt_t(t)}, pybliss {cell(b)}, analysis {an_cells[0]}", file=sys.stderr,
              flush=True)
        if n == 10**5:
            rss_gib = an.get("rss_peak_kib", float("nan")) / 2**20
            met = t_an is not None and t_an < 30 and rss_gib < 4
            verdicts.append(f"10^5-node sparse network with symmetries under 30 s and 4 GiB: "
                            f"{'met' if met else 'NOT MET'} (analysis {an_cells[0]}, peak RSS {rss_gib:.2f} GiB; "
                            f"symmetry alone: ours {fmt_t(t)}, pybliss {cell(b)})")
    head = ["N", "E", "motifs", "log10 \\|Aut\\|", "log10 planted", "orbits", "ours: symmetry",
            "ours: symmetry peak RSS MiB", "pybliss peak RSS MiB", "pybliss",
            "pynauty", "pybliss/ours", "pynauty/ours", "agree", "ours: whole analysis", "peak RSS MiB",
            "RSS before analysis MiB", "pybliss/analysis"]
    print("\n## Part 3: synthetic sparse networks with planted symmetries (bench/synthetic.py, seed 1)\n")
    print("Barabasi-Albert backbone (m = 2, 60% of the nodes) with planted leaves, twins, duplicated subtrees "
          "and swapped parallel paths; 'log10 planted' is the order of the planted subgroup (it divides |Aut|). "
          "Peak RSS: `VmHWM` of a fresh process that builds the network and runs the symmetry search / the "
          "analysis (ru_maxrss would include the parent's peak: Linux keeps it across fork + exec).\n")
    print(table(head, rows))


BASELINE_COMMIT = "6fbc474"  # main before issue 9's item 5: dense transverse blocks, bliss on the twin quotient


def baseline_engine() -> str:
    """A copy of the baseline commit's engine/ (``git archive``), for workers with BENCH_ENGINE_ROOT."""
    import atexit
    import shutil
    import tempfile
    root = Path(tempfile.mkdtemp(prefix=f"syncpin-{BASELINE_COMMIT}-"))
    atexit.register(shutil.rmtree, root, True)
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", BASELINE_COMMIT, "engine"], capture_output=True,
                             check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(root)], input=archive, check=True)
    return str(root)


def part_scale(args, mismatches: list[str], verdicts: list[str]):
    """Part 4: one large cluster (ring, torus) and the 10^6-node network, each against the baseline commit's
    engine in the same run; the fast paths (Nepal, US grid) beside them."""
    old = baseline_engine()
    grid = NETWORKS / "uspowergrid.edges"
    n_big = args.big
    cases = [  # (label, source, run the baseline?, timeout of this row, target (s, GiB or None))
        ("Nepal grid (median of 200)", "nepal", True, 120, None),
        ("US power grid (largest component)", f"lcc:{grid}", True, 300, None),
        ("ring 2,000 (one cluster)", "ring:2000", True, 600, None),
        ("ring 10^5 (one cluster)", "ring:100000", False, 600, (3.0, 1.0)),
        ("torus 50x50 (one cluster)", "torus:50", True, 600, None),
        ("torus 300x300 (one cluster)", "torus:300", False, 600, (10.0, None)),
        (f"random recursive tree + 10% links, {n_big:,} nodes", f"rrt:{n_big}:0", True, args.timeout_big,
         (120.0, 8.0)),
    ]
    rows = []
    wanted = tuple(args.rows.split(",")) if args.rows else None
    for label, source, with_old, timeout, target in cases:
        if source.startswith("lcc:") and not grid.exists():
            continue
        if wanted and not source.startswith(wanted):
            continue
        repeats = 200 if source == "nepal" else (1 if source.startswith("rrt") else 3)
        stat = np.median if source == "nepal" else min
        new = run_worker("analysis", source, timeout, budget=1e9 if source == "nepal" else args.budget,
                         max_repeats=repeats)
        base = (run_worker("analysis", source, timeout, budget=1e9 if source == "nepal" else args.budget,
                           max_repeats=repeats, engine_root=old)
                if with_old else {"skip": "not run"})
        agree = "-"
        if "times" in new and "times" in base:
            same = (new["order"] == base["order"] and new["clusters"] == base["clusters"]
                    and math.isclose(new["lambda_min"] or 0, base["lambda_min"] or 0, rel_tol=1e-6, abs_tol=1e-12)
                    and math.isclose(new["lambda_s2"] or 0, base["lambda_s2"] or 0, rel_tol=1e-6, abs_tol=1e-12))
            agree = "ok" if same else "MISMATCH"
            if not same:
                mismatches.append(f"MISMATCH {label}: new vs {BASELINE_COMMIT}: order/clusters/lambda_min/lambda_s2 "
                                  f"{new['clusters']}/{new['lambda_min']}/{new['lambda_s2']} vs "
                                  f"{base['clusters']}/{base['lambda_min']}/{base['lambda_s2']}")
        t_new = stat(new["times"]) if "times" in new else None
        rss_new = new.get("rss_peak_kib", float("nan")) / 2**20
        rss_old = base.get("rss_peak_kib", float("nan")) / 2**20 if "rss_peak_kib" in base else None
        rows.append([label, str(new.get("n", "-")), str(new.get("clusters", "-")),
                     f"{new['log10']:.2f}" if "log10" in new else "-",
                     cell(new, stat), fmt_t(stat(new["cpu_times"])) if "cpu_times" in new else "-",
                     f"{rss_new:.2f}", cell(base, stat),
                     fmt_t(stat(base["cpu_times"])) if "cpu_times" in base else "-",
                     f"{rss_old:.2f}" if rss_old is not None else "-",
                     ratio(base, t_new, stat) if t_new else "-", str(new.get("complete", "-")), agree])
        print(f"  scale {label}: new {rows[-1][4]}, {BASELINE_COMMIT} {rows[-1][7]}", file=sys.stderr, flush=True)
        if target and t_new is not None:
            t_max, gib = target
            cpu = stat(new["cpu_times"])
            met = t_new < t_max and (gib is None or rss_new < gib)
            verdicts.append(f"{label} under {t_max:g} s" + (f" and {gib:g} GiB" if gib else "") +
                            f": {'met' if met else 'NOT MET'} (wall {fmt_t(t_new)}, CPU {fmt_t(cpu)}, peak RSS "
                            f"{rss_new:.2f} GiB; {BASELINE_COMMIT}: {cell(base, stat)})")
        elif target:
            verdicts.append(f"{label}: NOT MET (did not finish: {cell(new)})")
        if source.startswith("rrt") and t_new is not None:
            cpu = stat(new["cpu_times"])
            versus = (f"{BASELINE_COMMIT}: wall {cell(base, stat)}, CPU {fmt_t(stat(base['cpu_times']))}, "
                      f"ratio by wall {ratio(base, t_new, stat)}, by CPU {ratio({'times': base['cpu_times']}, cpu, stat)}"
                      if "times" in base else f"{BASELINE_COMMIT}: {cell(base, stat)}")
            verdicts.append(f"{label} under 15 s on a quiet machine (issue 18): "
                            f"{'met' if t_new <= 15.0 else 'NOT MET'} on this run (wall {fmt_t(t_new)}, CPU "
                            f"{fmt_t(cpu)}, load average now {load_avg()}; {versus})")
    head = ["network", "N", "clusters M", "log10 \\|Aut\\|", "analysis (new)", "CPU (new)", "peak RSS GiB (new)",
            f"analysis ({BASELINE_COMMIT})", f"CPU ({BASELINE_COMMIT})", f"peak RSS GiB ({BASELINE_COMMIT})",
            f"{BASELINE_COMMIT}/new", "blocks complete", "same answer"]
    print(f"\n## Part 4: any cluster structure, any size (against {BASELINE_COMMIT} in the same run)\n")
    print(f"`analyze(net, None, Stability.threshold({SIGMA_C}), {EPSILON})` in a fresh process per row (network "
          f"built inside it; peak RSS is its `VmHWM`); the baseline is `git archive {BASELINE_COMMIT} engine` "
          "run by the same benchmark. Ring and torus rows of 10^5 nodes are not run on the baseline: it "
          "diagonalises the one cluster densely (a 10^5 ring: MemoryError after 74.5 GiB). 'same answer': "
          "group order (exact), clusters, lambda_min and lambda_s2 (relative 1e-6).\n")
    print(table(head, rows))

    core = run_worker("core_search", f"rrt:{n_big}:0", args.timeout_big, budget=0.0, max_repeats=1)
    if "times" in core:
        line = (f"\nThe search after the reductions on the {n_big:,}-node network: hanging trees pruned in "
                f"{fmt_t(core['prune'])}, core {core['core']:,} nodes / {core['core_edges']:,} links; bliss on the "
                f"coloured core {fmt_t(core['bliss'])}")
        if "traces" in core:
            line += (f"; Traces (dreadnaut `At`) {fmt_t(core['traces'])} plus {fmt_t(core['traces_write'])} to "
                     f"write its input ({core['traces_line']})")
        else:
            line += "; Traces: dreadnaut not installed (passagemath-nauty), not measured"
        print(line + ".")


def main() -> int:
    global BASELINE_COMMIT
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="a small subset: 5 networks, N = 10^3 only")
    ap.add_argument("--budget", type=float, default=2.0, help="seconds of repeats per measurement")
    ap.add_argument("--timeout", type=float, default=60.0, help="pynauty / igraph timeout (s)")
    ap.add_argument("--timeout-nx", type=float, default=20.0, help="networkx timeout (s)")
    ap.add_argument("--timeout-bliss", type=float, default=120.0, help="raw pybliss timeout (s)")
    ap.add_argument("--timeout-analysis", type=float, default=300.0, help="analysis timeout (s)")
    ap.add_argument("--nepal-repeats", type=int, default=300)
    ap.add_argument("--sizes", type=str, default=None, help="synthetic sizes, e.g. 1000,10000,100000")
    ap.add_argument("--only", type=str, default=None, help="comma-separated file stems (default: all)")
    ap.add_argument("--parts", type=str, default="1,2,3,4")
    ap.add_argument("--big", type=int, default=1_000_000, help="nodes of part 4's recursive-tree network")
    ap.add_argument("--timeout-big", type=float, default=1500.0, help="part 4's timeout for that network (s)")
    ap.add_argument("--baseline", default=BASELINE_COMMIT,
                    help=f"part 4's baseline commit (default {BASELINE_COMMIT}; issue 18's 10^6 target: 009dc2d)")
    ap.add_argument("--rows", default=None,
                    help="part 4: only the rows whose source starts with one of these (comma-separated: nepal, "
                         "lcc, ring, torus, rrt)")
    ap.add_argument("--blas-threads", type=int, default=None,
                    help="OPENBLAS_NUM_THREADS / OMP_NUM_THREADS for the measuring processes (default: inherit)")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("--source", help=argparse.SUPPRESS)
    ap.add_argument("--max-repeats", type=int, default=5, help=argparse.SUPPRESS)
    ap.add_argument("--end-to-end", help=argparse.SUPPRESS)
    args = ap.parse_args()

    if args.worker:
        print(json.dumps(worker(args.worker, args.source, args.budget, args.max_repeats)))
        return 0
    if args.end_to_end:
        print(json.dumps(end_to_end(args.end_to_end)))
        return 0
    BASELINE_COMMIT = args.baseline

    if args.blas_threads is not None:  # read by OpenBLAS when each measuring process starts
        for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
            os.environ[var] = str(args.blas_threads)
    files = sorted(NETWORKS.glob("*.edges"))
    if args.quick:
        files = [f for f in files if f.name in QUICK_NETWORKS]
        args.nepal_repeats = min(args.nepal_repeats, 50)
        args.timeout, args.timeout_nx = min(args.timeout, 20.0), min(args.timeout_nx, 10.0)
    if args.only:
        wanted = set(args.only.split(","))
        files = [f for f in files if f.stem in wanted]
    sizes = [int(s) for s in args.sizes.split(",")] if args.sizes else ([1000] if args.quick else
                                                                         [1000, 10000, 100000])
    parts = set(args.parts.split(","))
    started = time.time()
    load_start = load_avg()
    print(f"# bench_analysis: {_dt.datetime.now(_dt.timezone.utc):%Y-%m-%d %H:%M} UTC\n")
    print(f"command: `{' '.join([Path(sys.executable).name] + sys.argv)}`  ")
    print(f"machine: {machine()}  ")
    try:
        commit = subprocess.run(["git", "-C", str(ROOT), "log", "-1", "--format=%h %s"], capture_output=True,
                                text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.TimeoutExpired):
        commit = "?"
    print(f"commit: {commit}  ")
    print(f"BLAS threads (OPENBLAS_NUM_THREADS): {os.environ.get('OPENBLAS_NUM_THREADS', 'default (all cores)')}  ")
    print(f"load average at start (1/5/15 min): {load_start}")
    mismatches: list[str] = []
    verdicts: list[str] = []
    if "1" in parts:
        part_symmetry(files, args, mismatches, verdicts)
    if "2" in parts:
        part_analysis(files, args, verdicts)
    if "3" in parts:
        part_synthetic(sizes, args, mismatches, verdicts)
    if "4" in parts:
        part_scale(args, mismatches, verdicts)
    print("\n## Verdicts\n")
    for v in verdicts:
        print(f"- {v}")
    if mismatches:
        print(f"- CORRECTNESS: {len(mismatches)} MISMATCH(ES) between tools:")
        for m in mismatches:
            print(f"  - {m}")
    else:
        print("- correctness: every tool that finished agrees with ours on the group order and the orbits")
    print(f"\nload average at end: {load_avg()}; wall time {time.time() - started:.0f} s")
    return 1 if mismatches else 0


if __name__ == "__main__":
    sys.exit(main())
