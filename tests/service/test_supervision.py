"""Redis supervised (issue 20): real ``python -m service`` processes, real redis-servers killed with SIGKILL.

- Embedded: the service's watcher restarts a dead redis-server on the same data (AOF) and socket; the API
  and the local workers (the same processes) reconnect; the interrupted sweep finishes exactly once; no
  finished job is lost; ``/readyz`` said not-ready (and ``/healthz`` degraded) while Redis was down.
- External ``REDIS_URL``: the service reports the outage truthfully and reconnects when Redis returns.
"""
from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import threading
import time

import httpx
import psutil
import pytest
from svc_helpers import S1, SIX_EDGES, XY, read_events, run_body, status, submit, wait_for

from service.embedded import servers_in


def sweep_body(values, t_measure: float) -> dict:
    return {"network": {"num_nodes": 6, "edges": SIX_EDGES}, "pattern": {"kind": "clusters", "clusters": S1},
            "model": {"name": "lorenz"}, "coupling": XY, "epsilon": 1,
            "sweep": {"parameter": "eta", "values": values}, "t_transient": 20, "t_measure": t_measure}


class Prober:
    """Polls /readyz and /healthz every 50 ms from a thread, keeping (time sent, readyz status, readyz body,
    healthz body)."""

    def __init__(self, base_url: str):
        self.url = base_url
        self.seen: list[tuple[float, int, dict, dict]] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        with httpx.Client(base_url=self.url, timeout=5) as c:
            while not self._stop.wait(0.05):
                try:
                    t = time.monotonic()
                    ready = c.get("/readyz")
                    health = c.get("/healthz")
                    self.seen.append((t, ready.status_code, ready.json(), health.json()))
                except httpx.HTTPError:
                    continue

    def stop(self) -> list[tuple[float, int, dict, dict]]:
        self._stop.set()
        self._thread.join(10)
        return self.seen


def local_workers(svc) -> set[int]:
    api = psutil.Process(svc.proc.pid)
    return {p.pid for p in api.children(recursive=True) if "service.worker" in " ".join(p.cmdline())}


def assert_sweep_once(events, n: int) -> dict:
    kinds = [e.event for e in events]
    assert kinds.count("end") == 1 and kinds[-1] == "end" and events[-1].data == {"status": "succeeded"}
    assert kinds.count("result") == 1
    ids = [tuple(map(int, e.id.split("-"))) for e in events]
    assert ids == sorted(set(ids)), "duplicate or out-of-order event ids"
    points = sorted(e.data["index"] for e in events if e.event == "point")
    assert points == list(range(n)), "a point is missing or duplicated"
    return events[-2].data


def test_kill9_of_the_embedded_redis_mid_sweep_heals(service_factory, tmp_path):
    data = tmp_path / "data"
    # The watcher looks every 2 s (0.5 s by default), so that the outage lasts long enough to be observed.
    svc = service_factory(workers=2, data_dir=data, sweep_chunk=2, redis_watch_interval=2)
    finished = [submit(svc.url, run_body(20.0, samples=10)) for _ in range(3)]
    for job in finished:
        wait_for(lambda: status(svc.url, job)["status"] == "succeeded", timeout=120)
    before = {job: status(svc.url, job) for job in finished}
    workers = wait_for(lambda: (lambda w: w if len(w) == 2 else None)(local_workers(svc)), timeout=30)

    values = [float(v) for v in range(2, 18, 2)]  # 8 values -> 4 tasks of 2: each worker runs two in turn
    job = submit(svc.url, sweep_body(values, t_measure=6000.0))
    wait_for(lambda: 0 < status(svc.url, job)["progress"] < 1, timeout=180, interval=0.2)  # mid-sweep
    (old,) = servers_in(data)
    prober = Prober(svc.url)
    time.sleep(0.3)
    os.kill(old, signal.SIGKILL)
    killed = time.monotonic()

    def serving() -> bool:
        try:
            return (httpx.get(f"{svc.url}/v1/simulations/{job}", timeout=5).status_code == 200
                    and httpx.get(svc.url + "/readyz", timeout=5).status_code == 200)
        except httpx.HTTPError:
            return False

    wait_for(serving, timeout=30, interval=0.05)
    healed = time.monotonic() - killed
    seen = prober.stop()
    assert healed < 10, f"serving again after {healed:.1f} s"
    (new,) = servers_in(data)
    assert new != old

    down = [(ready, body, health) for t, ready, body, health in seen if t > killed and ready != 200]
    assert down, f"readyz never said not-ready while Redis was down ({healed:.2f} s): " \
                 f"{[(round(t - killed, 2), r) for t, r, _, _ in seen[-60:]]}"
    assert all(body["status"] == "unavailable" for _, body, _ in down)
    assert any(body["checks"].get("redis_server", "ok") != "ok" for _, body, _ in down)
    assert any(h["status"] == "degraded" and h["checks"]["redis_server"] != "ok" for _, _, h in down)
    after = [body for t, ready, body, _ in seen if ready == 200]
    assert after and after[-1]["checks"] == {"redis_server": "ok", "redis": "ok", "pool": "ok"}

    result = assert_sweep_once(read_events(svc.url, job, timeout=300), len(values))
    assert result["kind"] == "sweep" and result["num_points"] == len(values)
    assert status(svc.url, job)["status"] == "succeeded"
    for j, st in before.items():  # no finished job lost, nor changed
        assert status(svc.url, j) == st
    assert local_workers(svc) == workers, "the local workers were restarted instead of reconnecting"
    metrics = httpx.get(svc.url + "/metrics").text
    assert "syncpin_redis_restarts 1.0" in metrics


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_redis(port: int, data, binary: str) -> subprocess.Popen:
    import redis

    proc = subprocess.Popen([binary, "--port", str(port), "--bind", "127.0.0.1", "--appendonly", "yes",
                             "--appendfsync", "everysec", "--save", "", "--dir", str(data)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    client = redis.Redis(port=port)
    wait_for(lambda: _pings(client), timeout=15)
    return proc


def _pings(client) -> bool:
    import redis

    try:
        return client.ping()
    except redis.RedisError:
        return False


def test_an_external_redis_that_dies_and_returns_is_reported_and_reconnected(service_factory, worker_factory,
                                                                           tmp_path):
    binary = shutil.which("redis-server")
    if binary is None:
        pytest.skip("redis-server is not installed")
    port = free_port()
    data = tmp_path / "redis"
    data.mkdir()
    proc = start_redis(port, data, binary)
    url = f"redis://127.0.0.1:{port}/0"
    try:
        svc = service_factory(redis_url=url, workers=0)
        worker_factory(url)
        done = submit(svc.url, run_body(20.0, samples=10))
        wait_for(lambda: status(svc.url, done)["status"] == "succeeded", timeout=120)
        job = submit(svc.url, run_body(4000.0, samples=100))
        wait_for(lambda: status(svc.url, job)["progress"] > 0, timeout=120, interval=0.2)

        proc.kill()
        proc.wait()
        ready = httpx.get(svc.url + "/readyz", timeout=10)
        assert ready.status_code == 503
        assert ready.json()["checks"]["redis"].startswith("unavailable: ")
        health = httpx.get(svc.url + "/healthz", timeout=10)
        assert health.status_code == 200 and health.json()["status"] == "degraded"
        assert "redis_server" not in health.json()["checks"]  # not ours to restart
        t0 = time.monotonic()
        r = httpx.get(f"{svc.url}/v1/simulations/{job}", timeout=10)
        assert r.status_code == 503 and r.headers["retry-after"] == "2"
        assert time.monotonic() - t0 < 3, "a request waited for Redis instead of a prompt 503"

        time.sleep(3)  # longer than the API's reconnection window: it must reconnect later, on its own
        proc = start_redis(port, data, binary)
        wait_for(lambda: httpx.get(svc.url + "/readyz", timeout=10).status_code == 200, timeout=15)
        events = read_events(svc.url, job, timeout=240)
        kinds = [e.event for e in events]
        assert kinds.count("end") == 1 and events[-1].data == {"status": "succeeded"}
        ts = [e.data["t"] for e in events if e.event == "sample"]
        assert len(ts) == 101 and ts == sorted(set(ts))
        assert status(svc.url, done)["status"] == "succeeded"
    finally:
        proc.kill()
        proc.wait()
