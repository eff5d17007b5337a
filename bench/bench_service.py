"""Service benchmarks (prints tables; nothing is asserted).

1. ``POST /v1/analyses`` for the Nepal network (Sec. IV.B, 15 nodes, 62 links) under 64 concurrent clients:
   p50/p99 latency and throughput, against the baseline of ``engine.analysis.analyze`` called directly in
   this process (one core, serial), measured in the same run.
2. A burst of 64 concurrent Nepal analyses on a fresh service: admission by expected wait against the
   previous refusal by count (POOL_QUEUE=8), and the engine doing them serially, in the same run.
3. The Nepal 50-value eta sweep through the queue against ``engine.simulate.sweep`` with as many threads as
   the service has workers, interleaved pairs; and the previous task layout (SWEEP_CHUNK=4) in the same run
   (target: <= 1.3x).
4. End-to-end overhead of a queued simulation (POST -> worker -> events in Redis -> SSE -> ``end``) against
   calling ``engine.simulate.simulate`` directly with the same arguments, for a job of about 10 s
   (target: under 5 %).

Usage: ``.venv/bin/python bench/bench_service.py [--requests 640] [--job-seconds 10] [--skip-analyses]
[--skip-burst] [--skip-sweep] [--skip-sim]``.
Starts its own ``python -m service`` (embedded Redis in a temp dir) on a free port.
"""
from __future__ import annotations

import argparse
import asyncio
import json
import os
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

XY = [[0, 0, 0], [1, 0, 0], [0, 0, 0]]


def nepal_body() -> dict:
    from engine.examples import NEPAL_CLUSTERS, nepal_network

    net = nepal_network()
    edges = [[int(a), int(b)] for a, b in zip(net.sources, net.targets)]
    return {"network": {"num_nodes": net.num_nodes, "edges": edges},
            "pattern": {"kind": "clusters", "clusters": NEPAL_CLUSTERS},
            "stability": {"sigma_c": 8.3}, "epsilon": 0.3}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Service:
    def __init__(self, workers: int, data_dir: str, **env):
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.data_dir = data_dir
        e = {k: v for k, v in os.environ.items() if k != "REDIS_URL"}
        e.update({"PORT": str(self.port), "HOST": "127.0.0.1", "DATA_DIR": data_dir, "WORKERS": str(workers),
                  "LOG_LEVEL": "WARNING"}, **{k: str(v) for k, v in env.items()})
        self.proc = subprocess.Popen([sys.executable, "-m", "service"], cwd=ROOT, env=e, start_new_session=True)
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            try:
                if httpx.get(self.url + "/readyz", timeout=2).status_code == 200:
                    return
            except httpx.HTTPError:
                pass
            time.sleep(0.2)
        raise RuntimeError("service did not start")

    def stop(self):
        self.proc.send_signal(signal.SIGTERM)
        try:
            self.proc.wait(20)
        except subprocess.TimeoutExpired:
            os.killpg(self.proc.pid, signal.SIGKILL)


def pct(xs, q):
    xs = sorted(xs)
    k = min(len(xs) - 1, max(0, int(round(q / 100 * (len(xs) - 1)))))
    return xs[k]


async def load(url: str, body: dict, total: int, concurrency: int):
    lat, statuses = [], {}
    queue: asyncio.Queue = asyncio.Queue()
    for _ in range(total):
        queue.put_nowait(None)

    async def client():
        async with httpx.AsyncClient(base_url=url, timeout=120) as c:
            while True:
                try:
                    queue.get_nowait()
                except asyncio.QueueEmpty:
                    return
                t0 = time.perf_counter()
                r = await c.post("/v1/analyses", json=body)
                lat.append(time.perf_counter() - t0)
                statuses[r.status_code] = statuses.get(r.status_code, 0) + 1

    t0 = time.perf_counter()
    await asyncio.gather(*[client() for _ in range(concurrency)])
    return lat, statuses, time.perf_counter() - t0


def bench_analyses(total: int, concurrency: int, tmp: str) -> list[tuple]:
    from engine.analysis import analyze

    from service import bridge
    from syncpin import wire

    body = nepal_body()
    req = wire.AnalysisRequest.model_validate(body)
    direct = []
    for _ in range(30):
        t0 = time.perf_counter()
        net = bridge.build_network(req.network)
        analyze(net, pattern=bridge.build_pattern(net, req.pattern), stability=bridge.build_stability(req.stability),
                epsilon=req.epsilon)
        direct.append(time.perf_counter() - t0)
    direct_ms = statistics.median(direct[5:]) * 1e3
    rows = []
    cores = os.cpu_count() or 1
    svc = Service(0, os.path.join(tmp, "analyses"), POOL_WORKERS=cores, POOL_QUEUE=256)
    try:
        asyncio.run(load(svc.url, body, 64, 8))  # warm-up
        lat, statuses, wall = asyncio.run(load(svc.url, body, total, concurrency))
    finally:
        svc.stop()
    ok = statuses.get(200, 0)
    rows.append(("engine analyze() direct, serial", f"{direct_ms:.2f}", "-", "-", f"{1e3 / direct_ms:.0f}", "-"))
    rows.append((f"POST /v1/analyses, {concurrency} clients, pool={cores}", f"{pct(lat, 50) * 1e3:.1f}",
                 f"{pct(lat, 99) * 1e3:.1f}", f"{ok}/{total}", f"{ok / wall:.0f}",
                 f"{(ok / wall) / (1e3 / direct_ms):.2f}"))
    return rows, statuses


def bench_burst(tmp: str, size: int = 64, rounds: int = 3) -> list[tuple]:
    """A burst of ``size`` concurrent Nepal analyses on a fresh service: how many get a 200, and how long the
    last one takes; admission by expected wait (this version) against refusal by count (POOL_QUEUE=8, the
    previous default), and the engine doing the same analyses serially in this process, in the same run."""
    from engine.analysis import analyze

    from service import bridge
    from syncpin import wire

    body = nepal_body()
    req = wire.AnalysisRequest.model_validate(body)
    t0 = time.perf_counter()
    for _ in range(size):
        net = bridge.build_network(req.network)
        analyze(net, pattern=bridge.build_pattern(net, req.pattern), stability=bridge.build_stability(req.stability),
                epsilon=req.epsilon)
    direct = time.perf_counter() - t0

    async def burst(url):
        async with httpx.AsyncClient(base_url=url, timeout=60, limits=httpx.Limits(max_connections=size)) as c:
            t0 = time.perf_counter()
            rs = await asyncio.gather(*[c.post("/v1/analyses", json=body) for _ in range(size)])
            return time.perf_counter() - t0, [r.status_code for r in rs]

    cores = os.cpu_count() or 1
    rows = [(f"engine analyze() x {size}, serial, this process", f"{direct:.3f}", "-", "-")]
    for name, env in (("admission by expected wait (ADMISSION_BUDGET=2)", {}),
                      ("refusal by count (POOL_QUEUE=8, the previous default)", {"POOL_QUEUE": 8})):
        walls, oks = [], []
        for k in range(rounds):  # a fresh service each round: the burst meets an unmeasured endpoint
            svc = Service(0, os.path.join(tmp, f"burst-{len(rows)}-{k}"), POOL_WORKERS=cores, **env)
            try:
                wall, statuses = asyncio.run(burst(svc.url))
            finally:
                svc.stop()
            walls.append(wall)
            oks.append(statuses.count(200))
        rows.append((f"POST /v1/analyses x {size} at once, pool = {cores}, {name}",
                     ", ".join(f"{w:.2f}" for w in walls), ", ".join(f"{o}/{size}" for o in oks),
                     f"{min(walls):.2f}"))
    return rows


def direct_simulation(t_measure: float, sample_every: float) -> float:
    import numpy as np
    from engine.examples import NEPAL_CLUSTERS, nepal_network
    from engine.models import get_model
    from engine.patterns import given_pattern
    from engine.simulate import simulate

    t0 = time.perf_counter()
    net = nepal_network()
    simulate(net, given_pattern(net, NEPAL_CLUSTERS), get_model("lorenz"), np.asarray(XY, float), 0.3, 30.0,
             t_transient=0, t_measure=t_measure, sample_every=sample_every, seed=1)
    return time.perf_counter() - t0


def bench_simulation(job_seconds: float, tmp: str, rounds: int = 3) -> list[tuple]:
    # Calibrate t_measure so that the direct call takes about job_seconds.
    probe = 2000.0
    direct_simulation(200.0, 200.0 / 500)  # compile / load the cached kernel
    rate = probe / min(direct_simulation(probe, probe / 500) for _ in range(2))
    t_measure = float(round(rate * job_seconds, -1))
    sample_every = t_measure / 500
    body = nepal_body()
    sim = {"network": body["network"], "pattern": body["pattern"], "model": {"name": "lorenz"}, "coupling": XY,
           "epsilon": 0.3, "control": {"eta": 30.0}, "t_transient": 0, "t_measure": t_measure,
           "sample_every": sample_every, "seed": 1}
    svc = Service(1, os.path.join(tmp, "sim"), POOL_WORKERS=1)
    direct, queued, inside = [], [], []
    try:
        for _ in range(rounds):  # interleaved, so that a change of machine load hits both paths alike
            direct.append(direct_simulation(t_measure, sample_every))
            t0 = time.perf_counter()
            r = httpx.post(svc.url + "/v1/simulations", json=sim, timeout=60)
            job = r.json()["id"]
            n = 0
            with httpx.stream("GET", f"{svc.url}/v1/simulations/{job}/events", timeout=120) as s:
                for line in s.iter_lines():
                    if line.startswith("event: "):
                        n += 1
                        if line == "event: end":
                            break
            e2e = time.perf_counter() - t0
            queued.append(e2e)
            import redis

            h = redis.Redis.from_url(Path(svc.data_dir, "redis.url").read_text().strip(), decode_responses=True)
            timing = json.loads(h.hget(f"syncpin:job:{job}", "timing:0"))
            inside.append((e2e, timing["run"], timing["emit"]))
    finally:
        svc.stop()
    d, q = min(direct), min(queued)
    runs = lambda xs: ", ".join(f"{x:.2f}" for x in xs)  # noqa: E731
    rows = [("engine simulate() direct, this process", runs(direct), f"{d:.2f}", "-"),
            (f"queued: POST -> worker -> SSE end ({n} events)", runs(queued), f"{q:.2f}",
             f"{(q - d) / d * 100:+.1f} % (best vs best)")]
    # The same comparison without the noise of two processes on a shared machine: inside each queued run,
    # the engine's own time (simulate() minus the streaming callbacks) against the client's end-to-end time.
    fracs = [(e2e - (run - emit)) / (run - emit) for e2e, run, emit in inside]
    rows.append(("queued, overhead vs the engine time of the same run",
                 ", ".join(f"{(e2e - (run - emit)):.3f}" for e2e, run, emit in inside),
                 f"{min(fracs) * 100:+.2f} %", f"median {statistics.median(fracs) * 100:+.2f} %"))
    return rows, t_measure


def nepal_sweep_body(values) -> dict:
    body = nepal_body()
    return {"network": body["network"], "pattern": body["pattern"], "model": {"name": "lorenz"}, "coupling": XY,
            "epsilon": 0.3, "sweep": {"parameter": "eta", "values": [float(v) for v in values]},
            "t_transient": 100, "t_measure": 500, "seed": 0}


def direct_sweep(values, workers: int) -> float:
    import numpy as np
    from engine.examples import NEPAL_CLUSTERS, nepal_network
    from engine.models import get_model
    from engine.patterns import given_pattern
    from engine.simulate import sweep

    net = nepal_network()
    pat = given_pattern(net, NEPAL_CLUSTERS)
    t0 = time.perf_counter()
    sweep(net, pat, get_model("lorenz"), np.asarray(XY, float), parameter="eta", values=np.asarray(values),
          epsilon=0.3, t_transient=100, t_measure=500, seed=0, workers=workers)
    return time.perf_counter() - t0


def queued_sweep(svc: "Service", values) -> tuple[float, list[dict]]:
    """POST -> tasks -> workers -> points in Redis -> SSE ``end``; and the workers' own timings per task."""
    import redis

    t0 = time.perf_counter()
    job = httpx.post(svc.url + "/v1/simulations", json=nepal_sweep_body(values), timeout=60).json()["id"]
    with httpx.stream("GET", f"{svc.url}/v1/simulations/{job}/events", timeout=300) as s:
        for line in s.iter_lines():
            if line == "event: end":
                break
    e2e = time.perf_counter() - t0
    h = redis.Redis.from_url(Path(svc.data_dir, "redis.url").read_text().strip(), decode_responses=True)
    timings = [json.loads(v) for k, v in sorted(h.hgetall(f"syncpin:job:{job}").items()) if k.startswith("timing:")]
    return e2e, timings


def wait_workers(svc: "Service", n: int) -> None:
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        for line in httpx.get(svc.url + "/metrics").text.splitlines():
            if line.startswith("syncpin_workers_alive ") and float(line.split()[1]) >= n:
                return
        time.sleep(0.2)
    raise RuntimeError(f"{n} workers did not report")


def bench_sweep(tmp: str, rounds: int = 3) -> list[tuple]:
    """The Nepal 50-value eta sweep (Fig. 4d) through the queue against engine.simulate.sweep in this
    process, with as many workers as cores; and the previous task size (SWEEP_CHUNK=4) in the same run."""
    import numpy as np

    cores = os.cpu_count() or 1
    values = np.linspace(0, 40, 50)
    direct_sweep(values[:2], 1)  # load the kernel in this process
    rows = []
    layouts = [("tasks per worker (this version)", {}), ("SWEEP_CHUNK=4 (13 tasks, the previous layout)",
                                                         {"SWEEP_CHUNK": 4})]
    results = {}
    for name, env in layouts:
        svc = Service(cores, os.path.join(tmp, "sweep" + str(len(results))), POOL_WORKERS=1, **env)
        try:
            wait_workers(svc, cores)
            for _ in range(2):  # every worker loads the kernel
                queued_sweep(svc, values[:2 * cores])
            direct, queued, tasks = [], [], []
            for _ in range(rounds):  # interleaved, so that a change of machine load hits both paths alike
                direct.append(direct_sweep(values, cores))
                e2e, timing = queued_sweep(svc, values)
                queued.append(e2e)
                tasks.append(timing)
            results[name] = (direct, queued, tasks)
        finally:
            svc.stop()
    runs = lambda xs: ", ".join(f"{x:.2f}" for x in xs)  # noqa: E731
    for name, (direct, queued, tasks) in results.items():
        ratios = [q / d for q, d in zip(queued, direct)]
        t = tasks[-1]
        rows.append((f"engine.simulate.sweep, {cores} threads (paired with the row below)", runs(direct),
                     f"{min(direct):.2f}", "-", "-"))
        rows.append((f"queued, {name}: {len(t)} tasks of {'/'.join(str(x['lanes']) for x in t)} values",
                     runs(queued), f"{min(queued):.2f}", f"{statistics.median(ratios):.2f}x (median of pairs)",
                     f"inputs {max(x['inputs'] for x in t) * 1e3:.0f} ms, run {sum(x['run'] for x in t):.2f} s "
                     f"summed over tasks"))
    return rows


def table(header, rows):
    widths = [max(len(str(x)) for x in col) for col in zip(header, *rows)]
    line = "  ".join(h.ljust(w) for h, w in zip(header, widths))
    print(line)
    print("-" * len(line))
    for r in rows:
        print("  ".join(str(x).ljust(w) for x, w in zip(r, widths)))
    print()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--requests", type=int, default=640)
    ap.add_argument("--concurrency", type=int, default=64)
    ap.add_argument("--job-seconds", type=float, default=10.0)
    ap.add_argument("--skip-sim", action="store_true")
    ap.add_argument("--skip-analyses", action="store_true")
    ap.add_argument("--skip-sweep", action="store_true")
    ap.add_argument("--skip-burst", action="store_true")
    args = ap.parse_args()
    print(f"machine: {os.cpu_count()} cores, python {sys.version.split()[0]}\n")
    with tempfile.TemporaryDirectory(prefix="syncpin-bench-") as tmp:
        if not args.skip_analyses:
            rows, statuses = bench_analyses(args.requests, args.concurrency, tmp)
            print("POST /v1/analyses, Nepal network (15 nodes, 62 links), S = V1..V5, sigma_c = 8.3, eps = 0.3")
            table(["path", "p50 ms", "p99 ms", "ok", "req/s", "ratio vs direct"], rows)
            print("statuses:", json.dumps(statuses), "\n")
        if not args.skip_burst:
            rows = bench_burst(tmp)
            print("A burst of 64 concurrent Nepal analyses on a fresh service (three fresh services per row)")
            table(["path", "wall of the burst (s)", "200s", "best (s)"], rows)
        if not args.skip_sweep:
            rows = bench_sweep(tmp)
            print("Nepal eta sweep through the queue vs engine.simulate.sweep (50 eta in [0, 40], eps = 0.3, "
                  "transient 100 + measure 500, Lorenz x->y)")
            table(["path", "runs (s)", "best", "queued / engine", "worker timings (last run)"], rows)
        if not args.skip_sim:
            rows, t_measure = bench_simulation(args.job_seconds, tmp)
            print(f"Queued simulation vs direct engine call (Nepal, Lorenz, eta = 30, t_measure = {t_measure:g}, "
                  f"500 samples, ~{args.job_seconds:g} s job)")
            table(["path", "runs (s)", "best", "overhead"], rows)


if __name__ == "__main__":
    main()
