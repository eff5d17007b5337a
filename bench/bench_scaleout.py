"""Scale-out across hosts: one worker host against two, on a CPU-bound sweep (prints a table; nothing asserted).

The hosts are Linux network namespaces on one bridge (``tests/service/netns_lab.py``): Redis
(``python -m service.redis_host``, TCP with its password), the API, and worker hosts 1 and 2, each worker
pinned to one core of its own with ``taskset`` (host 1 on CPU 0, host 2 on CPU 1), so that a "host" is one
core. The sweep is the Nepal network of Sec. IV.B (15 nodes, Lorenz, x -> y coupling) over 64 values of
eta, ``SWEEP_CHUNK=16`` (four tasks, the same layout on one host and on two), without the trajectory
prediction (which one worker computes after the points). Runs alternate one host, two hosts, two, one, ...
(``--pairs``), each timed from the POST to the ``end`` event; the ratio is the median one-host time over
the median two-host time. Target: >= 1.6x on a 2-core machine. "Worker cores used" (the workers' CPU
seconds per wall second) and the machine's load are printed too: on a shared machine a pinned worker gets
only its share of its core, and the ratio says as much about the other users as about the service.

The fixed part of a job (request, planning, task start, the thresholds after the points, the stream) does
not shrink with more hosts: it is measured once at the end, as the same sweep with ``t_measure`` 10 on two
hosts, and printed beside the ratio (Amdahl: the longer the sweep, the closer the ratio gets to 2).

Usage: ``.venv/bin/python bench/bench_scaleout.py [--pairs 2] [--t-measure 6000] [--quick]``. Needs root
and ``ip`` (iproute2); exits 0 with a message otherwise.
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "service"))

from _machine import cpu_ticks, load_note  # noqa: E402

XY = [[0, 0, 0], [1, 0, 0], [0, 0, 0]]


def sweep_body(t_measure: float, num_values: int = 64) -> dict:
    from engine.examples import NEPAL_CLUSTERS, nepal_network

    net = nepal_network()
    edges = [[int(a), int(b)] for a, b in zip(net.sources, net.targets)]
    values = [round(1.0 + 39.0 * k / (num_values - 1), 6) for k in range(num_values)]
    return {"network": {"num_nodes": net.num_nodes, "edges": edges},
            "pattern": {"kind": "clusters", "clusters": NEPAL_CLUSTERS}, "model": {"name": "lorenz"},
            "coupling": XY, "epsilon": 0.3, "sweep": {"parameter": "eta", "values": values},
            "t_transient": 20, "t_measure": t_measure, "stability": {"sigma_c": 8.3},
            "predict_trajectory": False}


def env(**extra) -> dict:
    e = {k: v for k, v in os.environ.items() if k not in ("REDIS_URL", "WORKERS", "DATA_DIR", "PORT", "HOST")}
    e.update({"LOG_LEVEL": "WARNING", "KERNEL_WARM": "none", "PYTHONPATH": str(ROOT)})
    e.update({k: str(v) for k, v in extra.items()})
    return e


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=2, help="one-host/two-host pairs, alternating")
    ap.add_argument("--t-measure", type=float, default=6000.0, help="time units per sweep value")
    ap.add_argument("--quick", action="store_true", help="one pair of a short sweep")
    args = ap.parse_args(argv)
    if args.quick:
        args.pairs, args.t_measure = 1, 300.0

    import httpx
    import psutil
    from netns_lab import Lab, unavailable
    from svc_helpers import read_events, submit

    reason = unavailable()
    if reason:
        print(f"bench_scaleout: skipped: {reason}")
        return 0
    if (os.cpu_count() or 1) < 2:
        print("bench_scaleout: skipped: needs 2 cores (one per worker host)")
        return 0
    py = sys.executable
    tmp = Path(tempfile.mkdtemp(prefix="bench-scaleout-"))
    lab = Lab()
    try:
        redis_host, api_host, h1, h2, client = (lab.host(n) for n in ("redis", "api", "w1", "w2", "client"))
        data = tmp / "redis"
        redis_env = env(DATA_DIR=data, REDIS_BIND=redis_host.address, REDIS_PORT=6379)
        lab.run(redis_host, [py, "-m", "service.redis_host"], env=redis_env, log=tmp / "redis.log", cwd=ROOT)
        deadline = time.monotonic() + 60
        while not (data / "redis.url").exists():
            if time.monotonic() > deadline:
                raise RuntimeError(f"the Redis host did not start: {(tmp / 'redis.log').read_text()}")
            time.sleep(0.2)
        url = subprocess.check_output([py, "-m", "service.redis_host", "--url"], env=redis_env, cwd=ROOT,
                                      text=True).strip()
        base = f"http://{api_host.address}:8000"
        lab.run(api_host, [py, "-m", "service"], cwd=ROOT, log=tmp / "api.log",
                env=env(HOST=api_host.address, PORT=8000, REDIS_URL=url, WORKERS=0, DATA_DIR=tmp / "api",
                        SWEEP_CHUNK=16, POOL_WORKERS=1))

        def ready() -> bool:
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline:
                try:
                    if httpx.get(base + "/readyz", timeout=5).status_code == 200:
                        return True
                except httpx.HTTPError:
                    pass
                time.sleep(0.5)
            raise RuntimeError(f"the API did not start: {(tmp / 'api.log').read_text()[-2000:]}")

        lab.call(client, ready)
        w1 = lab.run(h1, [py, "-m", "service.worker"], cwd=ROOT, log=tmp / "w1.log", env=env(REDIS_URL=url), cpu=0)
        w2 = None

        def start_w2():
            p = lab.run(h2, [py, "-m", "service.worker"], cwd=ROOT, log=tmp / "w2.log", env=env(REDIS_URL=url),
                        cpu=1)
            # Warm: the worker imports the engine and loads the kernel before it is timed.
            lab.call(client, lambda: read_events(base, submit(base, sweep_body(20.0, 2)), timeout=600))
            return p

        def timed(t_measure: float) -> tuple[float, dict]:
            procs = [psutil.Process(p.pid) for p in (w1, w2) if p is not None]
            cpu0 = [sum(p.cpu_times()[:2]) for p in procs]
            t0 = time.perf_counter()
            events = lab.call(client, lambda: read_events(base, submit(base, sweep_body(t_measure)), timeout=3600))
            wall = time.perf_counter() - t0
            assert events[-1].data == {"status": "succeeded"}, events[-1].data
            assert sum(e.event == "point" for e in events) == 64
            return wall, {f"host {i + 1}": sum(p.cpu_times()[:2]) - c for i, (p, c) in enumerate(zip(procs, cpu0))}

        lab.call(client, lambda: read_events(base, submit(base, sweep_body(20.0, 2)), timeout=600))  # warm host 1
        rows = []
        ticks = cpu_ticks()
        load0 = os.getloadavg()[0]
        order = []
        for k in range(args.pairs):
            order += [1, 2] if k % 2 == 0 else [2, 1]
        for hosts in order:
            if hosts == 2 and w2 is None:
                w2 = start_w2()
            if hosts == 1 and w2 is not None:
                lab.stop(w2)
                w2 = None
            wall, cpu = timed(args.t_measure)
            rows.append((hosts, wall, cpu, os.getloadavg()[0]))
            print(f"  {hosts} host(s): {wall:7.1f} s  worker CPU s: "
                  + ", ".join(f"{k} {v:.1f}" for k, v in cpu.items()) + f"  (1-min load {rows[-1][3]:.1f})",
                  flush=True)
        if w2 is None:
            w2 = start_w2()
        fixed, _ = timed(10.0)
        note = load_note(ticks)
        one = statistics.median(w for h, w, _, _ in rows if h == 1)
        two = statistics.median(w for h, w, _, _ in rows if h == 2)
        print()
        print(f"Nepal 64-value eta sweep, t_measure {args.t_measure:g}, SWEEP_CHUNK=16 (4 tasks); worker hosts "
              "pinned to one core each (taskset)")
        def cores(n):  # worker CPU seconds per wall second: how much of its core(s) the sweep got
            return statistics.median(sum(c.values()) / w for h, w, c, _ in rows if h == n)

        print("| worker hosts | runs | median wall (s) | worker cores used | speed-up |")
        print("|---|---|---|---|---|")
        print(f"| 1 (CPU 0) | {sum(h == 1 for h, *_ in rows)} | {one:.1f} | {cores(1):.2f} | 1.00x (baseline) |")
        print(f"| 2 (CPU 0, CPU 1) | {sum(h == 2 for h, *_ in rows)} | {two:.1f} | {cores(2):.2f} | {one / two:.2f}x |")
        print(f"fixed part of a job (the same sweep, t_measure 10, two hosts): {fixed:.1f} s")
        print(f"target >= 1.6x: {'met' if one / two >= 1.6 else 'NOT met'}; 1-min load average {load0:.1f} at "
              f"the start; {note}")
        return 0
    finally:
        lab.close()


if __name__ == "__main__":
    sys.exit(main())
