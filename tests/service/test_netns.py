"""Scale-out across hosts: Redis, the API and two workers each on a host of their own (a Linux network
namespace on a shared bridge, ``netns_lab``), talking over TCP with the embedded Redis' password.

A sweep runs on one worker host, then the same sweep on two; mid-task one host's link is cut, the other
host reclaims its task after ``CLAIM_TIMEOUT`` of silence, the link comes back, and the cut host joins
again. Every point arrives exactly once, bit for bit the one-host run's.

Skipped with the reason where namespaces cannot be made (no ``ip``, not root, no veth).
"""
from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest
import redis
from netns_lab import Lab, unavailable
from svc_helpers import S1, SIX_EDGES, XY, read_events, status, submit, wait_for

ROOT = Path(__file__).resolve().parents[2]
PYTHON = sys.executable
REASON = unavailable()
pytestmark = pytest.mark.skipif(REASON is not None, reason=f"no network namespaces: {REASON}")

# Four values, one per task (SWEEP_CHUNK=1): both runs have the same tasks whatever the number of live
# workers. Each task integrates 20 000 time units of the six-node network (about 3 s of one core), long
# enough for the cut to land inside one.
VALUES = [4.0, 7.0, 10.0, 13.0]
SWEEP = {"network": {"num_nodes": 6, "edges": SIX_EDGES}, "pattern": {"kind": "clusters", "clusters": S1},
         "model": {"name": "lorenz"}, "coupling": XY, "epsilon": 1,
         "sweep": {"parameter": "eta", "values": VALUES}, "t_transient": 20, "t_measure": 20000.0,
         "stability": {"sigma_c": 8.3}}


@pytest.fixture
def lab():
    lab = Lab()
    try:
        yield lab
    finally:
        lab.close()


def _bits(point: dict) -> dict:
    """A point with every float as its exact bit pattern (float.hex), so that == compares bits."""
    def conv(v):
        if isinstance(v, float):
            return v.hex()
        if isinstance(v, list):
            return [conv(x) for x in v]
        return v
    return {k: conv(v) for k, v in point.items()}


def test_a_sweep_across_two_worker_hosts_survives_a_cut_link(lab, tmp_path, process_env):
    _env = process_env
    redis_host, api_host, w1_host, w2_host, client = (lab.host(n) for n in ("redis", "api", "w1", "w2", "client"))
    data = tmp_path / "redis-data"
    env = _env(DATA_DIR=data, REDIS_BIND=redis_host.address, REDIS_PORT=6379)
    lab.run(redis_host, [PYTHON, "-m", "service.redis_host"], env=env, log=tmp_path / "redis.log", cwd=ROOT)
    wait_for(lambda: (data / "redis.password").exists() and (data / "redis.url").exists(), timeout=60)
    url = subprocess.check_output([PYTHON, "-m", "service.redis_host", "--url"], env=env,
                                cwd=ROOT, text=True).strip()
    assert url.startswith("redis://:") and url.endswith(f"@{redis_host.address}:6379/0"), url
    r = redis.Redis.from_url(url, decode_responses=True, socket_timeout=10)
    assert lab.call(client, r.ping)
    # Without the password the Redis host refuses.
    with pytest.raises(redis.AuthenticationError):
        lab.call(client, redis.Redis(host=redis_host.address, port=6379, socket_timeout=10).ping)

    def start_worker(host, tag):
        p = lab.run(host, [PYTHON, "-m", "service.worker"], cwd=ROOT, log=tmp_path / f"{tag}.log",
                    env=_env(REDIS_URL=url))
        return p, f"-{p.pid}-"  # `ip netns exec` execs the worker: its pid is in the worker's name

    base = f"http://{api_host.address}:8000"
    lab.run(api_host, [PYTHON, "-m", "service"], cwd=ROOT, log=tmp_path / "api.log",
            env=_env(HOST=api_host.address, PORT=8000, REDIS_URL=url, WORKERS=0, DATA_DIR=tmp_path / "api",
                     SWEEP_CHUNK=1))
    w2, w2_name = start_worker(w2_host, "w2")
    lab.call(client, wait_for, lambda: _ready(base), timeout=120, interval=0.5)

    # The one-host run: worker host 2 alone.
    first = lab.call(client, submit, base, SWEEP)
    one_host = lab.call(client, read_events, base, first, timeout=600)
    assert one_host[-1].data == {"status": "succeeded"}
    reference = {e.data["index"]: _bits(e.data) for e in one_host if e.event == "point"}
    assert sorted(reference) == list(range(len(VALUES)))

    def beats(name: str) -> bool:
        """The worker's heartbeat is in Redis and fresh."""
        mine = [json.loads(v) for k, v in lab.call(client, r.hgetall, "syncpin:workers").items() if name in k]
        return bool(mine) and time.time() - mine[0]["heartbeat"] < 5

    # The same sweep on two hosts (host 1 up before it is submitted); host 1 is cut off while it runs a task.
    w1, w1_name = start_worker(w1_host, "w1")
    wait_for(lambda: beats(w1_name), timeout=120, interval=0.5)
    job = lab.call(client, submit, base, SWEEP)
    key = f"syncpin:job:{job}"

    def holders() -> dict:
        h = lab.call(client, r.hgetall, key)
        return {int(k.split(":")[1]): v for k, v in h.items() if k.startswith("task_worker:")}

    def both_hold() -> dict | None:
        t = holders()
        return t if any(w1_name in v for v in t.values()) and any(w2_name in v for v in t.values()) else None

    held = wait_for(both_hold, timeout=300)
    cut_task = next(k for k, v in held.items() if w1_name in v)
    lab.cut(w1_host)
    cut_at = time.monotonic()
    # The other host takes the task over once it has been silent for CLAIM_TIMEOUT (3 s in the tests).
    wait_for(lambda: w2_name in holders().get(cut_task, ""), timeout=300, interval=0.2)
    reclaimed_after = time.monotonic() - cut_at
    lab.restore(w1_host)
    events = lab.call(client, read_events, base, job, timeout=600)

    kinds = [e.event for e in events]
    assert kinds[-1] == "end" and events[-1].data == {"status": "succeeded"} and kinds.count("result") == 1
    assert len({e.id for e in events}) == len(events), "an event arrived twice"
    points = [e.data for e in events if e.event == "point"]
    assert sorted(p["index"] for p in points) == list(range(len(VALUES))), "a point is missing or duplicated"
    assert {p["index"]: _bits(p) for p in points} == reference, "two hosts computed other bits than one"
    progress = [e.data["fraction"] for e in events  # the points' (the prediction's follow, stage "prediction")
                if e.event == "progress" and e.data.get("stage", "points") == "points"]
    assert progress == sorted(progress) and len(progress) == len(VALUES) and progress[-1] == 1.0
    h = lab.call(client, r.hgetall, key)
    assert h[f"attempts:{cut_task}"] == "2", h  # started on host 1, reclaimed by host 2
    # The thresholds measured from the points are the one-host run's too.
    assert lab.call(client, status, base, job)["result"]["measured"] == \
        lab.call(client, status, base, first)["result"]["measured"]

    # Host 1 rejoins: once its connections recover, its heartbeat is fresh again.
    wait_for(lambda: beats(w1_name), timeout=300, interval=0.5)
    assert w1.poll() is None and w2.poll() is None
    print(f"reclaimed {reclaimed_after:.1f} s after the cut")


def _ready(base: str) -> bool:
    try:
        return httpx.get(base + "/readyz", timeout=5).status_code == 200
    except httpx.HTTPError:
        return False
