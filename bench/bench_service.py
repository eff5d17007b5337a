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
5. 1000 open event streams on one job emitting about 10 events/s: latency of /readyz, GET of the job and
   an analysis on one kept-alive connection, and requests left without a response, against the same API
   with no stream open in the same run (target: p99 < 1 s, none without a response); API memory and file
   descriptors per stream; time for ``end`` to reach every stream.
6. 300 slow clients against uvicorn's stock h11 protocol and against ``service.http``'s (same trivial app,
   same run): how many are closed and when, file descriptors, latency of a normal client meanwhile.

Usage: ``.venv/bin/python bench/bench_service.py [--requests 640] [--job-seconds 10] [--skip-analyses]
[--skip-burst] [--skip-sweep] [--skip-sim] [--streams 1000] [--stream-events 10] [--sse-coalesce S]
[--slow-clients 300]`` (``--streams 0`` / ``--slow-clients 0`` skip those).
Starts its own ``python -m service`` (embedded Redis in a temp dir) on a free port.
"""
from __future__ import annotations

import argparse
import asyncio
import json
import multiprocessing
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


def nepal_sweep_body(values, predict_trajectory: bool = True) -> dict:
    body = nepal_body()
    return {"network": body["network"], "pattern": body["pattern"], "model": {"name": "lorenz"}, "coupling": XY,
            "epsilon": 0.3, "sweep": {"parameter": "eta", "values": [float(v) for v in values]},
            "t_transient": 100, "t_measure": 500, "seed": 0, "predict_trajectory": predict_trajectory}


def direct_sweep(values, workers: int, predict_trajectory: bool = False) -> float:
    """engine.simulate.sweep in this process; with ``predict_trajectory`` also what the job computes after
    the points (engine.trajectory on the swept range, as engine.verification calls it), so that both paths do the
    same work."""
    import numpy as np
    from engine.examples import NEPAL_CLUSTERS, nepal_network
    from engine.models import get_model
    from engine.patterns import given_pattern
    from engine.simulate import RELATIVE_TOLERANCE, sweep
    from engine.trajectory import finite_time_rate, trajectory_thresholds
    from engine.verification import TRAJECTORY_MEASURE

    net = nepal_network()
    pat = given_pattern(net, NEPAL_CLUSTERS)
    t0 = time.perf_counter()
    sweep(net, pat, get_model("lorenz"), np.asarray(XY, float), parameter="eta", values=np.asarray(values),
          epsilon=0.3, t_transient=100, t_measure=500, seed=0, workers=workers)
    if predict_trajectory:
        trajectory_thresholds(net, pat, get_model("lorenz"), np.asarray(XY, float), 0.3, eta_max=float(max(values)),
                              t_transient=100, t_measure=min(500, TRAJECTORY_MEASURE), seeds=[0],
                              decay_rate=finite_time_rate(100, RELATIVE_TOLERANCE), run_transient=None)
    return time.perf_counter() - t0


def queued_sweep(svc: "Service", values, predict_trajectory: bool = True) -> tuple[float, list[dict]]:
    """POST -> tasks -> workers -> points in Redis -> SSE ``end``; and the workers' own timings per task."""
    import redis

    t0 = time.perf_counter()
    job = httpx.post(svc.url + "/v1/simulations", json=nepal_sweep_body(values, predict_trajectory),
                     timeout=60).json()["id"]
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
    # (name, service settings, predict_trajectory): the queue's own overhead with the points only, then the
    # default request (the points, then the trajectory prediction) against the same work in this process
    layouts = [("tasks per worker (this version), points only", {}, False),
               ("SWEEP_CHUNK=4 (13 tasks, the previous layout), points only", {"SWEEP_CHUNK": 4}, False),
               ("tasks per worker (this version), with predicted.trajectory (the default)", {}, True)]
    results = {}
    for name, env, predict in layouts:
        svc = Service(cores, os.path.join(tmp, "sweep" + str(len(results))), POOL_WORKERS=1, **env)
        try:
            wait_workers(svc, cores)
            for _ in range(2):  # every worker loads the kernel
                queued_sweep(svc, values[:2 * cores], predict)
            direct, queued, tasks = [], [], []
            for _ in range(rounds):  # interleaved, so that a change of machine load hits both paths alike
                direct.append(direct_sweep(values, cores, predict))
                e2e, timing = queued_sweep(svc, values, predict)
                queued.append(e2e)
                tasks.append(timing)
            results[name] = (direct, queued, tasks, predict)
        finally:
            svc.stop()
    runs = lambda xs: ", ".join(f"{x:.2f}" for x in xs)  # noqa: E731
    for name, (direct, queued, tasks, predict) in results.items():
        ratios = [q / d for q, d in zip(queued, direct)]
        t = tasks[-1]
        what = "engine.simulate.sweep" + (" + engine.trajectory (the job's prediction)" if predict else "")
        rows.append((f"{what}, {cores} threads (paired with the row below)", runs(direct),
                     f"{min(direct):.2f}", "-", "-"))
        rows.append((f"queued, {name}: {len(t)} tasks of {'/'.join(str(x['lanes']) for x in t)} values",
                     runs(queued), f"{min(queued):.2f}", f"{statistics.median(ratios):.2f}x (median of pairs)",
                     f"inputs {max(x['inputs'] for x in t) * 1e3:.0f} ms, run {sum(x['run'] for x in t):.2f} s "
                     f"summed over tasks"))
    return rows


# --------------------------------------------------------------------------- event streams and slow clients

SIX_EDGES = [[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 0], [0, 3, 0.8], [1, 5], [2, 4]]
SIX_S1 = [[0], [1, 5], [2, 4], [3]]


def _raise_nofile(n: int) -> None:
    import resource

    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    if soft < n:
        resource.setrlimit(resource.RLIMIT_NOFILE, (min(n, hard), hard))


async def _sse_client(port: int, path: str, opened: list) -> tuple[bool, float]:
    """One event stream over HTTP/1.0 (no chunking); returns (got 'end', monotonic time it closed)."""
    reader, writer = await asyncio.open_connection("127.0.0.1", port)
    writer.write(f"GET {path} HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n".encode())
    await writer.drain()
    first = await reader.readline()
    opened.append(first.startswith(b"HTTP/1.1 200") or first.startswith(b"HTTP/1.0 200"))
    tail = b""
    while True:
        chunk = await reader.read(65536)
        if not chunk:
            break
        tail = (tail + chunk)[-4096:]
    writer.close()
    return b"event: end" in tail, time.monotonic()


def _stream_clients(conn, port: int, path: str, n: int) -> None:
    """In a child process: open n streams, report which answered 200, then (got 'end', closed at)."""
    _raise_nofile(n + 512)

    async def run():
        opened: list = []
        tasks = [asyncio.create_task(_sse_client(port, path, opened)) for _ in range(n)]
        while len(opened) < n:
            await asyncio.sleep(0.1)
        conn.send(opened)
        return await asyncio.gather(*tasks)

    conn.send(asyncio.run(run()))


PROBED = ("GET /readyz", "GET /v1/simulations/{id}", "POST /v1/analyses")


async def _probe(url: str, job: str, seconds: float) -> dict[str, dict]:
    """GET /readyz, GET /v1/simulations/{job} and POST /v1/analyses, one after the other on one kept-alive
    connection, for ``seconds``: per request, the latencies of the answered ones, their statuses, and how
    many got no response at all (the connection broke, or nothing came within 30 s)."""
    body = {"network": {"num_nodes": 6, "edges": SIX_EDGES}, "pattern": {"kind": "clusters", "clusters": SIX_S1},
            "stability": {"sigma_c": 8.3}, "epsilon": 1}
    calls = dict(zip(PROBED, (("GET", "/readyz", {}), ("GET", f"/v1/simulations/{job}", {}),
                              ("POST", "/v1/analyses", {"json": body}))))
    out = {name: {"lat": [], "codes": {}, "lost": 0} for name in PROBED}
    async with httpx.AsyncClient(base_url=url, timeout=30) as c:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            for name, (method, path, kw) in calls.items():
                t0 = time.perf_counter()
                try:
                    r = await c.request(method, path, **kw)
                except httpx.HTTPError:
                    out[name]["lost"] += 1
                    continue
                out[name]["lat"].append(time.perf_counter() - t0)
                out[name]["codes"][r.status_code] = out[name]["codes"].get(r.status_code, 0) + 1
            await asyncio.sleep(0.02)
    return out


def _simulation_rate() -> float:
    """Time units per second of the streamed job's simulation (Nepal, Lorenz), measured in this process."""
    direct_simulation(200.0, 1.0)  # compile / load the cached kernel
    return 2000.0 / min(direct_simulation(2000.0, 4.0) for _ in range(2))


def bench_streams(n: int, tmp: str, events_per_s: float, coalesce: float | None = None,
                  worker_nice: int | None = None) -> tuple[list[tuple], list[tuple]]:
    """n open event streams on one running job that emits about ``events_per_s`` sample events per second:
    the latency of /readyz, GET of the job and an analysis, and requests left without a response, against
    the same API with no stream open, in the same run; the API's memory and fds per stream, and how fast
    'end' reaches every stream."""
    import psutil
    import redis

    _raise_nofile(n + 512)
    extra_env = {} if coalesce is None else {"SSE_COALESCE": coalesce}
    if worker_nice is not None:
        extra_env["WORKER_NICE"] = worker_nice
    rate = _simulation_rate()
    svc = Service(1, os.path.join(tmp, f"streams-{events_per_s}-{coalesce}-{worker_nice}"), POOL_WORKERS=1,
                  **extra_env)
    port = svc.url.rsplit(":", 1)[1]
    api = psutil.Process(svc.proc.pid)
    body = nepal_body()
    # Minutes of work (still running when DELETEd below), a sample every 1/events_per_s s of the engine's pace
    # as measured here (the worker runs niced on a shared machine: the rate is measured below, not assumed).
    sample_every = rate / events_per_s
    sim = {"network": body["network"], "pattern": body["pattern"], "model": {"name": "lorenz"}, "coupling": XY,
           "epsilon": 0.3, "control": {"eta": 30.0}, "t_transient": 0, "t_measure": 2e5,
           "sample_every": sample_every, "seed": 1}
    r = redis.Redis.from_url(Path(svc.data_dir, "redis.url").read_text().strip())
    try:
        created = httpx.post(svc.url + "/v1/simulations", json=sim, timeout=60)
        if created.status_code != 202:
            raise RuntimeError(f"the streamed job was refused: {created.status_code} {created.text}")
        job = created.json()["id"]
        print(f"  job of {2e5 / rate:.0f} s (engine pace here), a sample every {sample_every:.3g} time units",
              file=sys.stderr)
        events = f"syncpin:job:{job}:events"
        deadline = time.monotonic() + 120
        while r.xlen(events) < 3 and time.monotonic() < deadline:  # the worker has compiled its kernel
            time.sleep(0.2)
        base = asyncio.run(_probe(svc.url, job, 10))
        rss0, fds0 = api.memory_info().rss, api.num_fds()

        # The n stream clients run in a process of their own, so that the latency probe here measures the
        # API, not a client event loop busy with n sockets.
        ctx = multiprocessing.get_context("spawn")
        parent, child = ctx.Pipe()
        clients = ctx.Process(target=_stream_clients, args=(child, int(port), f"/v1/simulations/{job}/events", n))
        clients.start()
        t0 = time.monotonic()
        connecting = asyncio.run(_probe(svc.url, job, 10))
        if not parent.poll(120):
            raise RuntimeError("the stream clients did not connect")
        opened = parent.recv()
        open_s = time.monotonic() - t0
        print(f"  {sum(opened)} streams open after {open_s:.1f} s", file=sys.stderr)
        time.sleep(5)
        rss1, fds1 = api.memory_info().rss, api.num_fds()
        x0, e0, cpu0 = time.monotonic(), r.xlen(events), sum(api.cpu_times()[:2])
        steady = asyncio.run(_probe(svc.url, job, 20))
        wall = time.monotonic() - x0
        measured = (r.xlen(events) - e0) / wall
        api_cpu = (sum(api.cpu_times()[:2]) - cpu0) / wall
        t_cancel = time.monotonic()
        httpx.delete(f"{svc.url}/v1/simulations/{job}", timeout=30)
        done = parent.recv()
        clients.join(30)
    finally:
        svc.stop()
    ends = sum(1 for got, _ in done if got)
    last = max(t for _, t in done) - t_cancel  # negative: the job had ended by itself before the DELETE
    rows = []
    for name in PROBED:
        b99 = pct(base[name]["lat"], 99)
        for state, got in (("no stream open", base), (f"while {n} streams connect", connecting),
                           (f"{n} streams open", steady)):
            g = got[name]
            rows.append((name, state, f"{pct(g['lat'], 50) * 1e3:.1f}", f"{pct(g['lat'], 99) * 1e3:.1f}",
                         json.dumps(g["codes"]), str(g["lost"]),
                         "-" if got is base else f"{pct(g['lat'], 99) / b99:.2f}"))
    extra = [("job's events per second (measured, XLEN, while the streams were open)", f"{measured:.1f}",
              f"asked for {events_per_s:g}"),
             ("API process CPU while the streams were open", f"{api_cpu * 100:.0f} % of a core",
              "the event loop and its threads"),
             ("streams answered 200", f"{sum(opened)}/{n}", f"opened in {open_s:.1f} s"),
             ("streams that got `end`", f"{ends}/{n}", f"last closed {last * 1e3:.0f} ms after the DELETE"),
             ("API RSS per stream", f"{(rss1 - rss0) / n / 1024:.1f} KiB", f"{rss0 / 2**20:.0f} -> {rss1 / 2**20:.0f} MiB"),
             ("API file descriptors per stream", f"{(fds1 - fds0) / n:.2f}", f"{fds0} -> {fds1}")]
    return rows, extra


_MINI_SERVER = r"""
import sys, uvicorn
from service.http import guarded_protocol
from service.settings import Settings

async def app(scope, receive, send):
    if scope["type"] != "http":
        return
    await send({"type": "http.response.start", "status": 200, "headers": [(b"content-type", b"text/plain")]})
    await send({"type": "http.response.body", "body": b"ok"})

which, port = sys.argv[1], int(sys.argv[2])
http = guarded_protocol(Settings()) if which == "guarded" else "h11"
uvicorn.run(app, host="127.0.0.1", port=port, http=http, log_level="warning", lifespan="off")
"""


def bench_slow_clients(n: int) -> list[tuple]:
    """n slow clients (a third silent, a third dribbling header bytes, a third with a body that never
    completes) against uvicorn's stock h11 protocol and against service.http's, serving the same trivial
    app in a subprocess; plus the cost of the deadlines on a plain keep-alive request."""
    import psutil

    from service.settings import Settings

    _raise_nofile(n + 512)
    header_timeout = Settings().header_timeout
    servers = {}
    for which in ("h11", "guarded"):
        port = free_port()
        servers[which] = (port, subprocess.Popen([sys.executable, "-c", _MINI_SERVER, which, str(port)], cwd=ROOT))
    for which, (port, _) in servers.items():
        deadline = time.monotonic() + 30
        while True:
            try:
                httpx.get(f"http://127.0.0.1:{port}/", timeout=1)
                break
            except httpx.HTTPError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.1)
    # The cost of the deadlines on a plain keep-alive request: rounds alternate between the two servers, so
    # that a change of machine load hits both; best round of each.
    rates = {which: [] for which in servers}
    for _ in range(5):
        for which, (port, _) in servers.items():
            with httpx.Client(base_url=f"http://127.0.0.1:{port}") as c:
                for _ in range(100):
                    c.get("/")
                t0 = time.perf_counter()
                for _ in range(1000):
                    c.get("/")
                rates[which].append(1000 / (time.perf_counter() - t0))
    rows = []
    for which, (port, proc) in servers.items():
        rate = max(rates[which])
        try:
            server = psutil.Process(proc.pid)
            fds0 = server.num_fds()

            async def slow(kind: str):
                t0 = time.monotonic()
                reader, writer = await asyncio.open_connection("127.0.0.1", port)
                if kind == "trickle":
                    writer.write(b"GET / HTTP/1.1\r\nHost: x\r\nX-Slow: ")
                elif kind == "body":
                    writer.write(b"POST / HTTP/1.1\r\nHost: x\r\ncontent-length: 1000\r\n\r\n{")
                closed = None

                async def drip():
                    while kind == "trickle":
                        await asyncio.sleep(1.0)
                        writer.write(b"a")
                dripping = asyncio.create_task(drip())
                try:
                    await asyncio.wait_for(reader.read(), header_timeout + 10)
                    closed = time.monotonic() - t0
                except (asyncio.TimeoutError, ConnectionError):
                    pass
                dripping.cancel()
                writer.close()
                return closed

            async def run():
                t0 = time.monotonic()
                tasks = [asyncio.create_task(slow(("silent", "trickle", "body")[i % 3])) for i in range(n)]
                await asyncio.sleep(1.0)
                peak = server.num_fds()
                lat, after = [], None
                async with httpx.AsyncClient(base_url=f"http://127.0.0.1:{port}", timeout=10) as c:
                    while not all(t.done() for t in tasks):
                        t1 = time.perf_counter()
                        await c.get("/")
                        lat.append(time.perf_counter() - t1)
                        if after is None and time.monotonic() - t0 > header_timeout + 3:
                            after = server.num_fds()  # the deadline has passed for every slow client
                        await asyncio.sleep(0.05)
                return await asyncio.gather(*tasks), peak, lat, after

            closed, peak, lat, fds1 = asyncio.run(run())
            if fds1 is None:  # every slow client was closed before the mark
                fds1 = server.num_fds()
        finally:
            proc.terminate()
            proc.wait(10)
        shut = [c for c in closed if c is not None]
        name = "uvicorn h11 (stock)" if which == "h11" else f"service.http (HEADER_TIMEOUT = {header_timeout:g} s)"
        rows.append((name, f"{len(shut)}/{n}", f"{max(shut):.1f}" if shut else f"> {header_timeout + 10:g}",
                     f"{fds0} / {peak} / {fds1}", f"{pct(lat, 50) * 1e3:.1f} / {pct(lat, 99) * 1e3:.1f}",
                     f"{rate:.0f}"))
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
    ap.add_argument("--streams", type=int, default=1000, help="open event streams (0: skip)")
    ap.add_argument("--stream-events", default="10", help="sample events per second of the streamed job, one "
                                                           "run each (e.g. 1,10)")
    ap.add_argument("--sse-coalesce", type=float, default=None, help="SSE_COALESCE of the API (default: its own)")
    ap.add_argument("--worker-nice", default="", help="WORKER_NICE values of the streams runs, e.g. 0,5 (default: "
                                                       "the service's own)")
    ap.add_argument("--slow-clients", type=int, default=300, help="slow-header clients (0: skip)")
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
        if args.streams:
            from _machine import cpu_ticks, load_note

            nices = [int(v) for v in args.worker_nice.split(",") if v] or [None]
            for rate, nice in [(float(v), k) for v in args.stream_events.split(",") if v for k in nices]:
                ticks = cpu_ticks()
                rows, extra = bench_streams(args.streams, tmp, rate, args.sse_coalesce, nice)
                coalesce = "" if args.sse_coalesce is None else f", SSE_COALESCE = {args.sse_coalesce:g}"
                coalesce += "" if nice is None else f", WORKER_NICE = {nice}"
                print(f"{args.streams} open event streams on one running job (Nepal, Lorenz, about {rate:g} sample "
                      f"events/s{coalesce}); GET /readyz, GET /v1/simulations/{{id}}, POST /v1/analyses one after "
                      "the other on one kept-alive connection, 10 s without streams, 10 s while they connect, 20 s "
                      "with them open")
                table(["request", "API state", "p50 ms", "p99 ms", "statuses", "no response",
                       "p99 ratio vs no stream"], rows)
                table(["", "value", "note"], extra)
                print(load_note(ticks), "\n")
        if args.slow_clients:
            from _machine import cpu_ticks, load_note

            ticks = cpu_ticks()
            rows = bench_slow_clients(args.slow_clients)
            print(f"{args.slow_clients} slow clients (1/3 silent, 1/3 one header byte per second, 1/3 body never "
                  "completed) against a trivial app; GET / on one keep-alive connection meanwhile")
            table(["protocol", "closed", "last closed (s)", "fds before / peak / after deadline",
                   "GET p50 / p99 ms", "keep-alive req/s (best of 5, no slow clients)"], rows)
            print(load_note(ticks))


if __name__ == "__main__":
    main()
