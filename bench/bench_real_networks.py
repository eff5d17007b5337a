"""Every network of the benchmark directory through the live service: ``POST /v1/analyses`` and
``POST /v1/patterns`` (issue 19: two real networks answered 500 and no test reached the path).

    .venv/bin/python bench/bench_real_networks.py [--networks DIR] [--only a.edges,b.edges]

``DIR`` is a directory of edge-list files (``i j`` or ``i j w`` per line, ``# ... n=<nodes>`` header);
by default ``$BENCH_NETWORKS``, else ``networks/`` of a ``shared/`` folder beside the checkout.

It starts its own ``python -m service`` with the embedded defaults (a temp ``DATA_DIR``, no workers: neither
route simulates) on a free port, and for each network:

- ``POST /v1/analyses`` with the whole network (``require_connected`` false, as the service's default), no
  pattern (the orbits), ``stability {sigma_c: 8.3}``, ``epsilon 1``: status, wall time, |Aut| (as 10^k),
  factors;
- ``POST /v1/patterns`` with the same stability and epsilon: status, wall time, factors and patterns on the
  first page;
- the baseline, in the same run: ``engine.analysis.analyze`` of the same network called in this process
  (what the route computes, without HTTP, validation, serialisation or the engine pool). The ratio
  ``service / engine`` is the route's overhead.

A 4xx is the service refusing input it names (printed); a 5xx is a failure, and the script exits 1 if it
saw any. Nothing is asserted on times: these machines are shared, and the load line says how busy they were.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import httpx

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(BENCH))

from _machine import cpu_ticks, load_note  # noqa: E402
from bench_service import Service, table  # noqa: E402
from engine.analysis import analyze  # noqa: E402
from engine.network import read_edge_list  # noqa: E402
from engine.thresholds import Stability  # noqa: E402

NETWORKS = Path(os.environ.get("BENCH_NETWORKS", ROOT / ".." / "shared" / "networks")).resolve()
SIGMA_C, EPSILON = 8.3, 1.0
TIMEOUT = 600.0  # the client waits longer than any service time-out, so a 504 is the service's, not ours


def body_of(net) -> dict:
    weighted = bool((net.weights != 1.0).any())
    edges = [[int(a), int(b), float(w)] if weighted else [int(a), int(b)]
             for a, b, w in zip(net.sources, net.targets, net.weights)]
    return {"network": {"num_nodes": net.num_nodes, "edges": edges},
            "stability": {"sigma_c": SIGMA_C}, "epsilon": EPSILON}


def post(client: httpx.Client, path: str, body: dict) -> tuple[int, float, dict]:
    t = time.perf_counter()
    r = client.post(path, json=body, timeout=TIMEOUT)
    dt = time.perf_counter() - t
    try:
        data = r.json()
    except ValueError:
        data = {"detail": r.text[:200]}
    return r.status_code, dt, data


def why(data: dict) -> str:
    detail = data.get("detail", data.get("error", ""))
    if isinstance(detail, list) and detail:
        detail = detail[0]
    if isinstance(detail, dict):
        detail = f"{'.'.join(map(str, detail.get('loc', [])))}: {detail.get('msg', '')}"
    return str(detail)[:90]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--networks", type=Path, default=NETWORKS)
    ap.add_argument("--only", default=None, help="comma-separated file names")
    args = ap.parse_args(argv)
    files = sorted(args.networks.glob("*.edges"))
    if args.only:
        wanted = {s.strip() for s in args.only.split(",")}
        files = [f for f in files if f.name in wanted]
    if not files:
        print(f"no *.edges files in {args.networks} (set BENCH_NETWORKS or pass --networks DIR)")
        return 2
    start = cpu_ticks()
    rows, failures = [], []
    with tempfile.TemporaryDirectory() as tmp:
        svc = Service(0, tmp, KERNEL_WARM="none")
        try:
            with httpx.Client(base_url=svc.url) as client:
                for path in files:
                    net = read_edge_list(path)
                    body = body_of(net)
                    a_status, a_time, a = post(client, "/v1/analyses", body)
                    p_status, p_time, p = post(client, "/v1/patterns", body)
                    t = time.perf_counter()
                    analyze(net, None, Stability.threshold(SIGMA_C), EPSILON)
                    engine_time = time.perf_counter() - t
                    sym = a.get("symmetry", {}) if a_status == 200 else {}
                    aut = f"10^{sym['log10_group_order']:.1f}" if sym else why(a)
                    pats = (f"{len(p['factors'])} / {sum(len(f['patterns']) for f in p['factors'])}"
                            if p_status == 200 else why(p))
                    rows.append((path.name, net.num_nodes, net.num_edges, a_status, f"{a_time:.2f}", aut,
                                 len(sym.get("factors", [])) if sym else "-", p_status, f"{p_time:.2f}", pats,
                                 f"{engine_time:.2f}", f"{a_time / max(engine_time, 1e-9):.2f}x"))
                    for route, status, data in (("analyses", a_status, a), ("patterns", p_status, p)):
                        if status >= 500:
                            failures.append(f"{path.name} {route}: {status} {why(data)}")
                    print(f"  {path.name}: analyses {a_status} in {a_time:.2f} s, patterns {p_status} in "
                          f"{p_time:.2f} s", flush=True)
        finally:
            svc.stop()
    print()
    table(("network", "nodes", "links", "analyses", "time s", "|Aut|", "factors", "patterns", "time s",
           "factors / patterns", "engine s", "service / engine"), rows)
    print(load_note(start))
    print(f"5xx answers: {len(failures)}")
    for f in failures:
        print("  " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
