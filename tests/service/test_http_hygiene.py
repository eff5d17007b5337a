"""HTTP hygiene of a real ``python -m service`` (service/http.py, the events route): body limits on chunked
bodies, Last-Event-ID range, header and body read deadlines, the connection cap, HEAD /healthz.

Issue 10, measured on 6fbc474: a chunked body over MAX_BODY_BYTES got a 500; a Last-Event-ID above uint64 an
empty 200; 300 slow-header clients were never closed (fds 118 -> 418) and a body that never completed held
its connection for more than 75 s.
"""
from __future__ import annotations

import asyncio
import time

import httpx
import psutil
from svc_helpers import S1, SIX_EDGES, read_events, run_body, submit

ANALYSIS = {"network": {"num_nodes": 6, "edges": SIX_EDGES}, "pattern": {"kind": "clusters", "clusters": S1},
            "stability": {"sigma_c": 8.3}, "epsilon": 1}
JSON = {"content-type": "application/json"}


def _log(svc) -> str:
    svc.log.flush()
    return b"".join(p.read_bytes() for p in svc.data_dir.glob("service-*.log")).decode(errors="replace")


def test_body_limit_holds_for_chunked_and_announced_bodies(service_factory):
    svc = service_factory(workers=0, max_body_bytes=100_000)

    def chunks(total: int, size: int = 10_000):
        for _ in range(total // size):
            yield b" " * size

    r = httpx.post(svc.url + "/v1/analyses", content=chunks(300_000), headers=JSON, timeout=30)
    assert r.status_code == 413, r.text
    assert "MAX_BODY_BYTES" in r.json()["detail"]
    r = httpx.post(svc.url + "/v1/analyses", content=b" " * 200_000, headers=JSON, timeout=30)
    assert r.status_code == 413 and "MAX_BODY_BYTES" in r.json()["detail"]
    # Under the limit, chunked: parsed as usual.
    import json

    body = json.dumps(ANALYSIS).encode()
    r = httpx.post(svc.url + "/v1/analyses", content=iter([body[:50], body[50:]]), headers=JSON, timeout=60)
    assert r.status_code == 200, r.text
    assert "Exception in ASGI application" not in _log(svc)


def test_last_event_id_beyond_the_range_of_stream_ids_is_422(service_factory):
    """Redis stream ids are two unsigned 64-bit parts; anything else is a 422 naming the header, and the
    top of the range is a valid position (nothing after it)."""
    svc = service_factory(workers=0)
    job = _ended_job(svc)
    for value in (f"{2**64}-0", f"0-{2**64}", "99999999999999999999-99999999999999999999", "1-2-3", "garbage",
                  "1" * 200):
        r = httpx.get(f"{svc.url}/v1/simulations/{job}/events", headers={"Last-Event-ID": value}, timeout=30)
        assert r.status_code == 422, (value, r.status_code, r.text)
        assert r.json()["detail"][0]["loc"] == ["header", "Last-Event-ID"]
    top = f"{2**64 - 1}-{2**64 - 1}"
    assert read_events(svc.url, job, last_event_id=top, timeout=30) == []  # nothing after it; closed at once
    assert [e.event for e in read_events(svc.url, job, timeout=30)] == ["end"]
    assert "Exception in ASGI application" not in _log(svc)


def _ended_job(svc) -> str:
    job = submit(svc.url, run_body(10.0, samples=10))  # no workers: cancel it, so its stream holds just 'end'
    assert httpx.delete(f"{svc.url}/v1/simulations/{job}", timeout=30).json()["status"] == "cancelled"
    return job


def test_slow_clients_are_closed_by_the_deadlines_while_others_are_served(service_factory):
    timeout = 2.0
    svc = service_factory(workers=0, header_timeout=timeout, body_timeout=timeout)
    port = int(svc.url.rsplit(":", 1)[1])
    api = psutil.Process(svc.proc.pid)
    fds_before = api.num_fds()

    async def slow(kind: str):
        t0 = time.monotonic()
        reader, writer = await asyncio.open_connection("127.0.0.1", port)
        if kind == "trickle":  # headers one byte at a time, never finished
            writer.write(b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ")
        elif kind == "body":  # headers complete, body never finished
            writer.write(b"POST /v1/analyses HTTP/1.1\r\nHost: 127.0.0.1\r\ncontent-type: application/json\r\n"
                         b"content-length: 1000\r\n\r\n{\"network\"")
        got = b""
        try:
            async def drip():
                while kind == "trickle":
                    await asyncio.sleep(0.3)
                    writer.write(b"a")
            dripping = asyncio.create_task(drip())
            got = await asyncio.wait_for(reader.read(), timeout + 15)
        except asyncio.TimeoutError:
            pass
        except ConnectionResetError:  # a byte dripped after the server's close: the 408 may be lost to the RST
            got = b"reset"
        dripping.cancel()
        closed_after = time.monotonic() - t0
        writer.close()
        return kind, closed_after, got

    async def run():
        clients = [asyncio.create_task(slow(("silent", "trickle", "body")[i % 3])) for i in range(300)]
        await asyncio.sleep(1.0)
        peak = api.num_fds()
        served = []
        async with httpx.AsyncClient(base_url=svc.url, timeout=10) as c:
            while not all(t.done() for t in clients):
                t0 = time.monotonic()
                r = await c.get("/healthz")
                served.append((r.status_code, time.monotonic() - t0))
                await asyncio.sleep(0.05)
        return await asyncio.gather(*clients), peak, served

    results, peak, served = asyncio.run(run())
    assert peak >= fds_before + 250  # they were all connected at once
    assert served and all(code == 200 for code, _ in served)
    slack = 5.0  # a loaded 2-core machine
    for kind, closed_after, got in results:
        assert closed_after < timeout + slack, (kind, closed_after)
        assert closed_after > timeout - 0.5, (kind, closed_after)  # by the deadline, not refused
        assert got.startswith(b"HTTP/1.1 408") or (kind == "trickle" and got == b"reset"), (kind, got[:80])
    wait_after = time.monotonic() + 10
    while api.num_fds() > fds_before + 20 and time.monotonic() < wait_after:
        time.sleep(0.2)
    assert api.num_fds() <= fds_before + 20, (fds_before, api.num_fds())
    assert "Exception in ASGI application" not in _log(svc)


def test_connections_beyond_the_cap_get_503_with_retry_after(service_factory):
    cap = 20
    svc = service_factory(workers=0, max_connections=cap, header_timeout=60)
    port = int(svc.url.rsplit(":", 1)[1])

    async def run():
        idle = [await asyncio.open_connection("127.0.0.1", port) for _ in range(cap)]
        await asyncio.sleep(0.5)
        async with httpx.AsyncClient(base_url=svc.url, timeout=10) as c:
            over = await c.get("/healthz")
        for _, w in idle:
            w.close()
        await asyncio.sleep(0.5)
        async with httpx.AsyncClient(base_url=svc.url, timeout=10) as c:
            after = await c.get("/healthz")
        return over, after

    over, after = asyncio.run(run())
    assert over.status_code == 503 and over.headers["retry-after"].isdigit()
    assert "MAX_CONNECTIONS" in over.json()["detail"]
    assert after.status_code == 200


def test_head_healthz(service_factory):
    svc = service_factory(workers=0)
    r = httpx.head(svc.url + "/healthz", timeout=10)
    assert r.status_code == 200 and r.content == b""
    assert httpx.get(svc.url + "/healthz", timeout=10).json()["status"] == "ok"
