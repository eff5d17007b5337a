"""Admission to the engine pool by expected wait (ADMISSION_BUDGET), and time-outs as 504 (real uvicorn,
real engine processes).

- A burst of small requests is queued, not shed: 64 concurrent Nepal analyses all get a 200 (issue 10
  measured 39 x 200 and 25 x 503 when the pool refused by count).
- A request whose expected wait, from measured service times, is over the budget gets a 503 at once with
  a Retry-After from that estimate.
- A computation that runs out of its time limit is a 504 that says a retry will not help, and the SDK does
  not retry it (issue 9 item 6), for /v1/analyses as for /v1/msf.
"""
from __future__ import annotations

import asyncio
import threading
import time

import httpx
import pytest
import syncpin
from svc_helpers import BIG, LONG_MSF

# Lorenz with a literal unique to this run: no kernel cache anywhere holds it.
FRESH_MODEL = {"name": "custom", "state": ["x", "y", "z"], "params": {},
               "rhs": {"x": "10*(y - x)", "y": f"x*(35 - z) - y + {time.time_ns() % 10**9}e-18*x",
                       "z": "x*y - 2.6667*z"}}


def nepal() -> dict:
    """The Nepal grid of Sec. IV.B (15 nodes, 62 links), with a threshold to compute."""
    from engine.examples import nepal_network

    net = nepal_network()
    edges = [[int(a), int(b)] for a, b in zip(net.sources, net.targets)]
    return {"network": {"num_nodes": net.num_nodes, "edges": edges}, "stability": {"sigma_c": 8.3}, "epsilon": 0.3}


def test_a_burst_of_64_small_analyses_is_queued_not_shed(service_factory, redis_url):
    svc = service_factory(redis_url=redis_url, pool_workers=2, key_prefix="adm1")

    async def burst():
        async with httpx.AsyncClient(base_url=svc.url, timeout=60,
                                     limits=httpx.Limits(max_connections=64)) as c:
            return await asyncio.gather(*[c.post("/v1/analyses", json=nepal()) for _ in range(64)])

    statuses = [r.status_code for r in asyncio.run(burst())]
    assert statuses == [200] * 64, {s: statuses.count(s) for s in set(statuses)}


def test_a_wait_over_the_budget_is_503_with_retry_after_from_the_estimate(service_factory, redis_url):
    svc = service_factory(redis_url=redis_url, pool_workers=1, key_prefix="adm2", admission_budget=1.0,
                          msf_timeout=120, **BIG)
    box = {}
    t = threading.Thread(target=lambda: box.setdefault("r", httpx.post(svc.url + "/v1/msf", json=LONG_MSF,
                                                                       timeout=120)))
    t.start()
    deadline = time.monotonic() + 30
    while "syncpin_pool_busy 1.0" not in httpx.get(svc.url + "/metrics").text:
        assert time.monotonic() < deadline, "the MSF never started"
        time.sleep(0.05)
    time.sleep(1.6)  # it has now run for longer than the budget: the estimate of what is left is as long
    t0 = time.monotonic()
    r = httpx.post(svc.url + "/v1/analyses", json=nepal(), timeout=30)
    assert time.monotonic() - t0 < 1.0, "an over-budget request must be refused at once"
    assert r.status_code == 503, r.text
    assert "ADMISSION_BUDGET" in r.json()["detail"]
    assert int(r.headers["Retry-After"]) >= 2  # at least the time it has already run
    t.join(120)
    assert box["r"].status_code == 200, box["r"].text
    # The measured MSF time (seconds) now stands for the endpoint; an idle process admits at once.
    assert httpx.post(svc.url + "/v1/analyses", json=nepal(), timeout=30).status_code == 200


@pytest.mark.parametrize("path, body, timeout_setting", [
    ("/v1/msf", LONG_MSF, {"msf_timeout": 1}),
    # the analysis computes the MSF of its stability model first; a model never seen before (a fresh literal
    # in its right-hand side) also needs its kernels compiled: seconds, far beyond 0.3 s on any machine
    ("/v1/analyses", {"network": nepal()["network"], "stability": {"model": FRESH_MODEL,
                      "coupling": [[0, 0, 0], [1, 0, 0], [0, 0, 0]]}, "epsilon": 1}, {"analysis_timeout": 0.3}),
])
def test_a_time_out_is_504_and_the_sdk_does_not_retry_it(service_factory, redis_url, path, body, timeout_setting):
    svc = service_factory(redis_url=redis_url, pool_workers=1, key_prefix="adm3", **timeout_setting, **BIG)
    setting = next(iter(timeout_setting)).upper()
    r = httpx.post(svc.url + path, json=body, timeout=60)
    assert r.status_code == 504, r.text
    assert "Retry-After" not in r.headers
    detail = r.json()["detail"]
    assert "retry will not help" in detail and setting in detail
    with syncpin.Client(svc.url) as c:
        t0 = time.monotonic()
        with pytest.raises(syncpin.TimeLimitExceeded):
            if path == "/v1/msf":
                c.msf("lorenz", LONG_MSF["coupling"], num_points=LONG_MSF["num_points"],
                      t_transient=LONG_MSF["t_transient"], t_measure=LONG_MSF["t_measure"], seed=11)
            else:
                c.analyze(body["network"], stability=body["stability"], epsilon=1)
        assert time.monotonic() - t0 < 10
    metrics = httpx.get(svc.url + "/metrics").text
    count = [l for l in metrics.splitlines()
             if l.startswith("syncpin_request_seconds_count") and f'route="{path}"' in l and 'status="504"' in l]
    assert count and float(count[0].split()[-1]) == 2.0  # one from httpx, one from the SDK: no retries
    small = {"network": {"num_nodes": 3, "edges": [[0, 1], [1, 2]]}}
    assert httpx.post(svc.url + "/v1/analyses", json=small, timeout=60).status_code == 200  # a fresh process
