"""``/metrics`` by key (issue 20): service-wide counts only to the operator (METRICS_KEY, else the first key of
API_KEYS), each other key its own jobs; and reading it changes nothing (issue 21: it used to delete stale
workers). Real ``python -m service`` processes, no workers (jobs stay queued, so the counts are exact)."""
from __future__ import annotations

import json
import time

import httpx
import redis
from svc_helpers import run_body, wait_for


def bearer(key: str) -> dict:
    return {"Authorization": f"Bearer {key}"}


def submit_as(url: str, key: str) -> str:
    r = httpx.post(url + "/v1/simulations", json=run_body(10.0, samples=5), headers=bearer(key), timeout=60)
    assert r.status_code == 202, r.text
    return r.json()["id"]


def gauges(text: str, name: str) -> dict[str, float]:
    """{labels: value} of one metric in a Prometheus exposition."""
    out = {}
    for line in text.splitlines():
        if line.startswith(name + "{") or line.startswith(name + " "):
            labels, _, value = line.rpartition(" ")
            out[labels[len(name):]] = float(value)
    return out


def metrics(url: str, key: str | None) -> str:
    r = httpx.get(url + "/metrics", headers=bearer(key) if key else {}, timeout=30)
    assert r.status_code == 200, r.text
    return r.text


def test_the_first_key_sees_the_service_and_the_others_their_own_jobs(service_factory):
    svc = service_factory(workers=0, api_keys="ops-key,alpha-key,beta-key")
    for key, n in (("ops-key", 1), ("alpha-key", 2), ("beta-key", 3)):
        for _ in range(n):
            submit_as(svc.url, key)
    ops = metrics(svc.url, "ops-key")
    assert gauges(ops, "syncpin_jobs")['{state="queued"}'] == 6  # every key's jobs
    assert gauges(ops, "syncpin_queue_depth") == {"": 6}
    for key, n in (("alpha-key", 2), ("beta-key", 3)):
        text = metrics(svc.url, key)
        assert gauges(text, "syncpin_key_jobs")['{state="queued"}'] == n
        assert sum(gauges(text, "syncpin_key_jobs").values()) == n
        for service_wide in ("syncpin_jobs", "syncpin_queue_depth", "syncpin_request_seconds_count",
                             "syncpin_worker_heartbeat_age_seconds", "syncpin_pool_busy"):
            assert service_wide not in text, (key, service_wide)
    assert httpx.get(svc.url + "/metrics", headers=bearer("gamma-key")).status_code == 401
    # Cancelling moves the key's count from queued to cancelled.
    job = submit_as(svc.url, "beta-key")
    assert httpx.delete(f"{svc.url}/v1/simulations/{job}", headers=bearer("beta-key")).status_code == 200
    beta = gauges(metrics(svc.url, "beta-key"), "syncpin_key_jobs")
    assert beta['{state="queued"}'] == 3 and beta['{state="cancelled"}'] == 1


def test_metrics_key_is_the_operator_and_only_for_metrics(service_factory):
    svc = service_factory(workers=0, api_keys="alpha-key,beta-key", metrics_key="scrape-key")
    submit_as(svc.url, "alpha-key")
    submit_as(svc.url, "beta-key")
    assert gauges(metrics(svc.url, "scrape-key"), "syncpin_jobs")['{state="queued"}'] == 2
    alpha = metrics(svc.url, "alpha-key")  # the first API key is no operator when METRICS_KEY is set
    assert "syncpin_jobs{" not in alpha and gauges(alpha, "syncpin_key_jobs")['{state="queued"}'] == 1
    assert httpx.get(svc.url + "/v1/simulations", headers=bearer("scrape-key")).status_code == 401
    assert httpx.get(svc.url + "/metrics").status_code == 401


def test_an_open_service_with_metrics_key_keeps_metrics_to_the_operator(service_factory):
    svc = service_factory(workers=0, metrics_key="scrape-key")
    assert httpx.get(svc.url + "/metrics").status_code == 401
    assert httpx.get(svc.url + "/metrics", headers=bearer("other")).status_code == 401
    assert "syncpin_jobs{" in metrics(svc.url, "scrape-key")
    assert httpx.get(svc.url + "/v1/simulations").status_code == 200  # the API itself stays open


def _stale_worker(url: str, name: str, age: float) -> redis.Redis:
    c = redis.Redis.from_url(url, decode_responses=True)
    c.hset("syncpin:workers", name, json.dumps({"heartbeat": time.time() - age, "pid": 1, "host": "gone"}))
    return c


def test_reading_metrics_deletes_nothing(service_factory):
    svc = service_factory(workers=0)
    c = _stale_worker(svc.redis_url, "w-gone", age=3 * 86400)  # silent for 3 days (WORKER_FORGET_AFTER: 1 day)
    for _ in range(3):
        assert 'worker="w-gone"' in metrics(svc.url, None)
    assert c.hexists("syncpin:workers", "w-gone")


def test_stale_workers_are_forgotten_in_the_background(service_factory):
    svc = service_factory(workers=0, worker_forget_after=5)
    c = _stale_worker(svc.redis_url, "w-gone", age=100)
    _stale_worker(svc.redis_url, "w-fresh", age=0)
    wait_for(lambda: not c.hexists("syncpin:workers", "w-gone"), timeout=10, interval=0.2)  # no /metrics read
    assert c.hexists("syncpin:workers", "w-fresh")
