"""The engine pool: CPU work off the event loop, bounded, with a time limit (real uvicorn, real processes)."""
from __future__ import annotations

import threading
import time

import httpx
from svc_helpers import BIG, LONG_MSF

SMALL = {"network": {"num_nodes": 3, "edges": [[0, 1], [1, 2]]}}


def test_saturated_pool_answers_503_with_retry_after_and_loop_stays_responsive(service_factory, redis_url):
    svc = service_factory(redis_url=redis_url, pool_workers=1, pool_queue=0, msf_timeout=120, key_prefix="pool1",
                          **BIG)
    box = {}

    def long_call():
        box["r"] = httpx.post(svc.url + "/v1/msf", json=LONG_MSF, timeout=120)

    t = threading.Thread(target=long_call)
    t.start()
    deadline = time.monotonic() + 30
    while "syncpin_pool_busy 1.0" not in httpx.get(svc.url + "/metrics").text:  # the MSF holds the only process
        assert time.monotonic() < deadline, "the MSF never started"
        time.sleep(0.05)
    t0 = time.monotonic()
    r = httpx.post(svc.url + "/v1/analyses", json=SMALL, timeout=30)
    assert r.status_code == 503 and int(r.headers["Retry-After"]) >= 1
    assert time.monotonic() - t0 < 1.0, "a saturated pool must refuse at once"
    t0 = time.monotonic()
    assert httpx.get(svc.url + "/healthz").status_code == 200
    assert time.monotonic() - t0 < 0.5, "the event loop is blocked by CPU work"
    t.join(120)
    assert box["r"].status_code == 200, box["r"].text
    assert httpx.post(svc.url + "/v1/analyses", json=SMALL, timeout=30).status_code == 200


def test_time_limit_kills_the_computation_and_the_pool_recovers(service_factory, redis_url):
    svc = service_factory(redis_url=redis_url, pool_workers=1, msf_timeout=1, key_prefix="pool2", **BIG)
    t0 = time.monotonic()
    r = httpx.post(svc.url + "/v1/msf", json=LONG_MSF, timeout=60)
    # a 504, not a 503: the same request would run out of time again (tests/service/test_admission.py)
    assert r.status_code == 504 and "time limit" in r.json()["detail"] and "Retry-After" not in r.headers
    assert time.monotonic() - t0 < 5
    r = httpx.post(svc.url + "/v1/analyses", json=SMALL, timeout=60)  # a fresh engine process answers
    assert r.status_code == 200, r.text
    assert httpx.get(svc.url + "/readyz").status_code == 200


def test_without_redis_the_api_is_alive_not_ready_and_answers_503(tmp_path):
    """Redis unreachable (a closed port): /healthz 200, /readyz 503, job routes 503 + Retry-After, never 500;
    analyses, which need no Redis, still work."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from conftest import ServiceProcess, free_port

    dead = f"redis://127.0.0.1:{free_port()}/0"
    svc = ServiceProcess(tmp_path / "svc", redis_url=dead, workers=0, pool_workers=1)
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                if httpx.get(svc.url + "/healthz", timeout=2).status_code == 200:
                    break
            except httpx.HTTPError:
                pass
            assert time.monotonic() < deadline and svc.proc.poll() is None
            time.sleep(0.2)
        r = httpx.get(svc.url + "/readyz")
        assert r.status_code == 503 and r.json()["checks"]["redis"].startswith("unavailable")
        body = {"network": SMALL["network"], "model": {"name": "lorenz"}, "coupling": [[0, 0, 0], [1, 0, 0], [0, 0, 0]],
                "epsilon": 1}
        for method, path, kw in [("POST", "/v1/simulations", {"json": body}),
                                 ("GET", "/v1/simulations/" + "0" * 32, {}),
                                 ("DELETE", "/v1/simulations/" + "0" * 32, {}),
                                 ("GET", "/v1/simulations/" + "0" * 32 + "/events", {})]:
            r = httpx.request(method, svc.url + path, timeout=60, **kw)
            assert r.status_code == 503 and "Retry-After" in r.headers, (path, r.status_code, r.text)
        assert httpx.post(svc.url + "/v1/analyses", json=SMALL, timeout=60).status_code == 200
        assert httpx.get(svc.url + "/metrics").status_code == 200
    finally:
        svc.stop()
