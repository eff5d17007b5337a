"""One redis-server per data directory (service/embedded.py), with real ``python -m service`` processes.

Issue 10: after a ``kill -9`` of the service the embedded redis-server (a daemon) kept running; a restart
started a second one on the same DATA_DIR, both wrote the AOF, and the orphan later saved a stale snapshot
over the newer data.
"""
from __future__ import annotations

import os
import signal

import httpx
import pytest
from svc_helpers import read_events, run_body, status, submit, wait_for

from service.embedded import servers_in

def kill9(svc) -> None:
    """kill -9 of the service's process group (API and local workers); the redis-server, a daemon in its
    own session, survives, as it does when an operator kills the service."""
    os.killpg(svc.proc.pid, signal.SIGKILL)
    svc.proc.wait()


def assert_complete_once(events, samples: int) -> None:
    ids = [tuple(map(int, e.id.split("-"))) for e in events]
    assert ids == sorted(set(ids)), "duplicate or out-of-order event ids"
    kinds = [e.event for e in events]
    assert kinds.count("end") == 1 and kinds[-1] == "end" and events[-1].data == {"status": "succeeded"}
    ts = [e.data["t"] for e in events if e.event == "sample"]
    assert len(ts) == samples and ts == sorted(set(ts)), (len(ts), samples)  # no sample twice, none missing


def test_kill9_then_restart_keeps_one_redis_and_every_job_once(service_factory, tmp_path):
    data = tmp_path / "data"
    a = service_factory(workers=1, data_dir=data)
    finished = submit(a.url, run_body(50.0, samples=50))
    wait_for(lambda: status(a.url, finished)["status"] == "succeeded", timeout=120)
    running = submit(a.url, run_body(8000.0, samples=200))
    queued = submit(a.url, run_body(100.0, samples=50))  # one local worker: waits behind `running`
    wait_for(lambda: status(a.url, running)["progress"] > 0, timeout=120)
    assert status(a.url, queued)["status"] == "queued"
    result_before = status(a.url, finished)["result"]
    (orphan,) = servers_in(data)

    kill9(a)
    assert servers_in(data) == [orphan]  # still running: the situation of the issue

    b = service_factory(workers=1, data_dir=data)
    assert servers_in(data) == [orphan]  # adopted, not a second server
    for job, samples in ((running, 201), (queued, 51), (finished, 51)):
        assert_complete_once(read_events(b.url, job, timeout=240), samples)
        assert status(b.url, job)["status"] == "succeeded"
    assert status(b.url, finished)["result"] == result_before

    # A clean stop saves from the (only, newest) server; the next start reads the same jobs back.
    b.stop()
    assert servers_in(data) == []
    c = service_factory(workers=0, data_dir=data)
    assert len(servers_in(data)) == 1
    for job in (finished, running, queued):
        assert status(c.url, job)["status"] == "succeeded"


def test_a_second_service_on_one_data_dir_is_refused(service_factory, tmp_path):
    data = tmp_path / "data"
    a = service_factory(workers=0, data_dir=data)
    with pytest.raises(RuntimeError, match="exited with 1"):
        service_factory(workers=0, data_dir=data)
    log = b"".join(p.read_bytes() for p in data.glob("service-*.log"))
    assert b"in use by another syncpin service" in log
    assert len(servers_in(data)) == 1
    assert httpx.get(a.url + "/readyz").status_code == 200


def test_a_left_over_server_that_does_not_answer_is_stopped_first(service_factory, tmp_path):
    """A redis-server working in DATA_DIR that cannot be adopted (here: stopped with SIGSTOP, so it answers
    nothing) is stopped before a new one starts; there is never a second one."""
    data = tmp_path / "data"
    a = service_factory(workers=0, data_dir=data)
    job = submit(a.url, run_body(50.0, samples=10))
    (orphan,) = servers_in(data)
    kill9(a)
    os.kill(orphan, signal.SIGSTOP)
    try:
        b = service_factory(workers=0, data_dir=data, redis_stop_timeout=2)
    finally:
        try:
            os.kill(orphan, signal.SIGCONT)
        except ProcessLookupError:
            pass
    running = servers_in(data)
    assert len(running) == 1 and running != [orphan]
    assert status(b.url, job)["status"] == "queued"  # the AOF (fsynced every second) had it
