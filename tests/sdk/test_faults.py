"""Retries, backoff and stream resumption against the live service behind a fault-injecting proxy."""

from __future__ import annotations

import time

import pytest

import syncpin

from .faultproxy import Faults, FaultProxy

SIX = {"num_nodes": 6, "edges": [[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [0, 5], [0, 3, 0.8], [1, 5], [2, 4]]}
S1 = [[0], [1, 5], [2, 4], [3]]


def test_503_with_retry_after_is_retried_after_the_advised_delay(live_service):
    with FaultProxy(live_service, Faults(busy=2, busy_status=503, retry_after="1")) as proxy:
        with syncpin.Client(proxy.url) as c:
            t0 = time.monotonic()
            a = c.analyze(network=SIX, pattern=S1)
            elapsed = time.monotonic() - t0
    assert a.clusters == S1
    answered = [s.answered for s in proxy.faults.log]
    assert answered == ["503", "503", "forwarded"]
    gaps = [b.at - a.at for a, b in zip(proxy.faults.log, proxy.faults.log[1:])]
    assert all(g >= 0.95 for g in gaps), gaps  # Retry-After: 1 honoured, not the 0.25 s backoff
    assert elapsed < 10


def test_429_without_retry_after_backs_off_exponentially(live_service):
    policy = syncpin.RetryPolicy(max_retries=3, backoff=0.2)
    with FaultProxy(live_service, Faults(busy=3, busy_status=429, retry_after=None)) as proxy:
        with syncpin.Client(proxy.url, retry=policy) as c:
            assert c.models()
    gaps = [b.at - a.at for a, b in zip(proxy.faults.log, proxy.faults.log[1:])]
    assert len(gaps) == 3
    # 0.2, 0.4, 0.8 s with +-25 % jitter: each wait longer than the previous one's lower bound.
    assert gaps[0] >= 0.14 and gaps[1] >= 0.29 and gaps[2] >= 0.59, gaps


def test_persistent_503_surfaces_as_service_unavailable(live_service):
    policy = syncpin.RetryPolicy(max_retries=2, backoff=0.05)
    with FaultProxy(live_service, Faults(busy=10, retry_after="0")) as proxy:
        with syncpin.Client(proxy.url, retry=policy) as c:
            with pytest.raises(syncpin.ServiceUnavailable) as exc:
                c.models()
    assert exc.value.status == 503 and "busy" in exc.value.message
    assert len(proxy.faults.log) == 3


def test_simulation_submit_is_retried_on_503_but_created_once(live_service):
    with FaultProxy(live_service, Faults(busy=1, retry_after="0", busy_paths=("/v1/simulations",))) as proxy:
        with syncpin.Client(proxy.url) as c:
            job = c.simulate(network=SIX, pattern=S1, model="lorenz", coupling="x->y", epsilon=1.0,
                             control=10.0, t_transient=0.0, t_measure=1.0)
            job.cancel()
    posts = [s for s in proxy.faults.log if s.method == "POST"]
    assert [s.answered for s in posts] == ["503", "forwarded"]


def test_events_resume_with_last_event_id_after_dropped_connections(live_service, client):
    """Cut the event stream three times mid-transfer: the SDK reconnects with Last-Event-ID and yields
    exactly the events of an undisturbed stream, each once, in order."""
    job = client.simulate(network=SIX, pattern=S1, model="lorenz", coupling="x->y", epsilon=1.0,
                          sweep={"parameter": "eta", "values": [0.0, 4.0, 8.0, 12.0]}, control=0.0,
                          t_transient=1.0, t_measure=2.0, seed=5)
    reference = [(e.id, e.type) for e in job.events(timeout=180)]
    assert reference[-1][1] == "end"
    with FaultProxy(live_service, Faults(cuts=3, cut_after=700)) as proxy:
        with syncpin.Client(proxy.url) as c:
            resumed = c.job(job.id)
            got = [(e.id, e.type) for e in resumed.events(timeout=60)]
    assert got == reference
    stream_requests = [s for s in proxy.faults.log if "/events" in s.path]
    assert len(stream_requests) >= 4
    assert resumed.stream_stats.reconnects >= 3
    # After each cut the client asked to resume after the last event it had yielded.
    sent = [s.headers.get("last-event-id") for s in stream_requests]
    assert sent[0] is None
    ids = [i for i, _ in reference]
    for value in sent[1:]:
        assert value is None or value in ids
    assert any(v is not None for v in sent[1:])


def test_async_job_resumes_too_and_async_client_retries(live_service, client):
    import asyncio

    job = client.simulate(network=SIX, pattern=S1, model="lorenz", coupling="x->y", epsilon=1.0,
                          sweep={"parameter": "eta", "values": [0.0, 3.0, 6.0, 9.0, 12.0]}, control=0.0,
                          t_transient=1.0, t_measure=2.0, seed=6)
    reference = [(e.id, e.type) for e in job.events(timeout=180)]

    async def consume(url):
        async with syncpin.AsyncClient(url) as api:
            models = await api.models()  # first answered 503 by the proxy, then retried
            j = api.job(job.id)
            got = [(e.id, e.type) async for e in j.events(timeout=60)]
            return models, got, j.stream_stats

    faults = Faults(busy=1, retry_after="0", busy_paths=("/v1/models",), cuts=2, cut_after=700)
    with FaultProxy(live_service, faults) as proxy:
        models, got, stats = asyncio.run(consume(proxy.url))
    assert any(m.name == "lorenz" for m in models)
    assert got == reference
    assert stats.reconnects >= 2 and stats.duplicates_dropped == 0


def test_the_stream_of_a_quiet_job_is_not_given_up(live_service, client):
    """A stream that stays open without events (keep-alives only) and then times out on the client's
    read timeout is resumed, not counted as a failed connection."""
    job = client.simulate(network=SIX, pattern=S1, model="lorenz", coupling="x->y", epsilon=1.0,
                          control=10.0, t_transient=0.0, t_measure=100000.0, sample_every=50000.0)
    job.stream_read_timeout = 1.2
    job.max_reconnects = 1
    t0 = time.monotonic()
    try:
        with pytest.raises(syncpin.Timeout):
            for _ in job.events(timeout=4.0):
                pass
    finally:
        job.cancel()
    assert time.monotonic() - t0 >= 3.5  # ran to the overall timeout, not an early give-up
