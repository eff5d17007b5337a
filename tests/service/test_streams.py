"""Event streams through the one-XREAD hub (service/streams.py), on real Redis and a real uvicorn.

- The hub alone, in this process, on the embedded Redis: followers that start anywhere in a stream that
  is being written get exactly the entries after their start, in order, whether they keep up or overflow
  their buffer; the number of Redis connections does not grow with the followers.
- 1000 open event streams on one job of a real ``python -m service``: every stream gets every event and its
  ``end``, while /v1/analyses and GET /v1/simulations/{id} answer 200 (issue 10: at about 100 streams the
  request pool ran out and they answered 503).
"""
from __future__ import annotations

import asyncio
import json
import random
import resource
import socket
import time
import uuid

import httpx
import pytest
import redis
import redis.asyncio as aioredis
from svc_helpers import S1, SIX_EDGES, read_events, run_body, status, submit, wait_for

from service.store import JobStore
from service.streams import EventHub, parse_event_id

@pytest.mark.parametrize("value, ok", [
    ("0-0", True), ("1700000000000-5", True), (f"{2**64 - 1}-{2**64 - 1}", True),
    (f"{2**64}-0", False), (f"0-{2**64}", False), ("99999999999999999999-0", False),
    ("1-2-3", False), ("-1-0", False), ("abc", False), ("", False), ("1" * 21 + "-0", False),
])
def test_parse_event_id_keeps_to_redis_range(value, ok):
    if ok:
        ms, seq = parse_event_id(value)
        assert f"{ms}-{seq}" == value
    else:
        with pytest.raises(ValueError):
            parse_event_id(value)


def test_hub_followers_get_exactly_the_entries_after_their_start(redis_url):
    """60 followers on 3 jobs start at random positions while writers append; a tenth of them, there from
    the start, stop reading for 2 s at their second batch, and fall more than their buffer of 50
    entries behind: the hub cuts them with a ``cut`` event naming the last id they got, and they resume
    from it (as a client reconnects with Last-Event-ID). Each must get exactly the entries after its
    start, each once, in order, up to ``end``."""
    prefix = "hub" + uuid.uuid4().hex[:8]
    jobs = [str(k) for k in range(3)]
    total = 400

    async def run():
        r = aioredis.Redis.from_url(redis_url)
        store = JobStore(r, prefix=prefix, job_ttl=3600)
        for j in jobs:
            await r.hset(store.keys.job(j), mapping={"status": "running"})
        hub = EventHub(store, redis_url, block_ms=200, buffer=50, count=50)
        await hub.start()
        written: dict[str, list[str]] = {j: [] for j in jobs}

        async def writer(j: str):
            for i in range(total):
                last = i == total - 1
                async with r.pipeline(transaction=True) as p:  # as the FINISH script: 'end' and ended=1 at once
                    p.xadd(store.keys.events(j), {"event": "end" if last else "sample", "data": str(i)})
                    if last:
                        p.hset(store.keys.job(j), "ended", "1")
                    eid, *_ = await p.execute()
                written[j].append(eid.decode())
                await asyncio.sleep(random.uniform(0, 0.01))  # about 100 entries/s (on a busy 2-core machine)

        async def follower(j: str, delay: float, slow: bool):
            await asyncio.sleep(delay)
            start = random.choice(["0-0"] + written[j][-5:]) if written[j] else "0-0"
            got, cuts, after = [], [], start
            while True:
                cut = None
                async for batch in hub.follow(j, after):
                    if batch[-1].event == "cut":  # the stream's last batch
                        assert len(batch) == 1 and batch[0].id == ""
                        cut = json.loads(batch[0].data)
                        continue
                    if slow and got and not cuts:  # the first batch is read before it follows the feed
                        await asyncio.sleep(2.0)  # stops reading: falls more than 50 entries behind
                    got += [e.id for e in batch]
                if cut is None:
                    break  # it ended with 'end'
                cuts.append(cut)
                assert cut["last_event_id"] == (got[-1] if got else start)
                after = cut["last_event_id"]  # what a client's Last-Event-ID would be
            return j, start, got, cuts

        tasks = [asyncio.create_task(follower(jobs[i % 3], 0 if i % 10 == 0 else random.uniform(0, 0.5), i % 10 == 0))
                 for i in range(60)]
        writers = [asyncio.create_task(writer(j)) for j in jobs]
        await asyncio.gather(*writers)
        results = await asyncio.wait_for(asyncio.gather(*tasks), 60)
        clients = len(await r.client_list())
        followers_left, cuts = hub.followers, hub.cuts
        await hub.stop()
        await r.aclose()
        return written, results, clients, followers_left, cuts

    written, results, clients, followers_left, cuts = asyncio.run(run())
    assert cuts > 0  # the slow followers were cut (else that path is untested)
    for j, start, got, cut in results:
        ids = written[j]
        expected = ids if start == "0-0" else ids[ids.index(start) + 1:]
        assert got == expected, (j, start, len(got), len(expected))
        assert all("SSE_BUFFER" in c["reason"] for c in cut)
    assert [len(c) for _j, _s, _g, c in results] == [1 if i % 10 == 0 else 0 for i in range(60)]
    assert cuts == 6
    assert followers_left == 0
    # This process' connections: the followers' short reads (at most pool_reads = 8 at once), the three
    # writers', the hub's reader and control connections, the fixture's. Not one per follower (60).
    assert clients <= 8 + 3 + 2 + 3, clients


# --------------------------------------------------------------------------------- 1000 streams, live

async def _open_stream(port: int, path: str) -> bytes:
    """One SSE stream over HTTP/1.0 (no chunked encoding; the server closes after ``end``)."""
    reader, writer = await asyncio.open_connection("127.0.0.1", port)
    writer.write(f"GET {path} HTTP/1.0\r\nHost: 127.0.0.1\r\nAccept: text/event-stream\r\n\r\n".encode())
    await writer.drain()
    data = await reader.read()
    writer.close()
    return data


def _ids_and_kinds(raw: bytes) -> tuple[int, list[str], list[str]]:
    head, _, body = raw.partition(b"\r\n\r\n")
    code = int(head.split(b" ", 2)[1]) if head.startswith(b"HTTP/") else 0
    ids, kinds = [], []
    for line in body.decode(errors="replace").splitlines():
        if line.startswith("id: "):
            ids.append(line[4:].strip())
        elif line.startswith("event: "):
            kinds.append(line[7:].strip())
    return code, ids, kinds


def test_1000_streams_on_one_job_while_the_api_keeps_answering(service_factory):
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    if soft < 2500:  # 1000 client sockets in this process (the service raises its own limit)
        resource.setrlimit(resource.RLIMIT_NOFILE, (min(4096, hard), hard))
    svc = service_factory(workers=1)
    port = int(svc.url.rsplit(":", 1)[1])
    job = submit(svc.url, run_body(4000.0, samples=100))
    wait_for(lambda: status(svc.url, job)["status"] == "running", timeout=60)
    n = 1000
    analysis = {"network": {"num_nodes": 6, "edges": SIX_EDGES}, "pattern": {"kind": "clusters", "clusters": S1},
                "stability": {"sigma_c": 8.3}, "epsilon": 1}

    async def run():
        streams = []
        for i in range(n):
            streams.append(asyncio.create_task(_open_stream(port, f"/v1/simulations/{job}/events")))
            if i % 100 == 99:
                await asyncio.sleep(0.05)
        codes = []
        async with httpx.AsyncClient(base_url=svc.url, timeout=30) as c:
            while not all(t.done() for t in streams):
                r1 = await c.post("/v1/analyses", json=analysis)
                r2 = await c.get(f"/v1/simulations/{job}")
                codes += [r1.status_code, r2.status_code]
                await asyncio.sleep(0.05)
        return await asyncio.gather(*streams), codes

    raws, codes = asyncio.run(asyncio.wait_for(run(), 240))
    reference = read_events(svc.url, job)
    ref_ids = [e.id for e in reference]
    assert reference[-1].event == "end" and reference[-1].data == {"status": "succeeded"}
    assert codes and set(codes) == {200}, sorted(set(codes))
    bad = []
    for raw in raws:
        code, ids, kinds = _ids_and_kinds(raw)
        if code != 200 or ids != ref_ids or kinds[-1:] != ["end"]:
            bad.append((code, len(ids), kinds[-1:]))
    assert not bad, (len(bad), bad[:5])
    # The API's Redis connections: its pool (short reads only) and the hub's two; not one per stream.
    r = redis.Redis.from_url(svc.redis_url)
    assert len(r.client_list()) < 40


def test_a_client_that_stops_reading_is_cut_with_a_cut_event_while_the_others_keep_receiving(service_factory):
    """A real slow client: a raw socket (small receive buffer) that reads the response head, then stops
    reading for 15 s once the job's samples flow (about 1000 events/s; SSE_BUFFER = 100).
    Five other streams on the same job keep receiving meanwhile; the slow one, once it reads again, finds the events it was sent (a gap-free start
    of the job's stream), then a ``cut`` event without id whose data names SSE_BUFFER and the last id it
    got, and the end of the response; resuming with that Last-Event-ID gives exactly the rest. (On the
    previous hub a stream that fell behind read on from Redis by itself: never cut, it kept the API
    serving a backlog it could not take.)"""
    svc = service_factory(workers=1, sse_buffer=100)
    port = int(svc.url.rsplit(":", 1)[1])
    job = submit(svc.url, run_body(6000.0, samples=60000))  # about 60 s, 1000 sample events/s
    wait_for(lambda: status(svc.url, job)["status"] == "running", timeout=60)
    path = f"/v1/simulations/{job}/events"

    async def open_raw(rcvbuf: int | None = None):
        sock = socket.socket()
        if rcvbuf:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
        sock.setblocking(False)
        await asyncio.get_running_loop().sock_connect(sock, ("127.0.0.1", port))
        reader, writer = await asyncio.open_connection(sock=sock)
        writer.write(f"GET {path} HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n".encode())
        await writer.drain()
        return reader, writer

    async def normal(received: list):
        reader, writer = await open_raw()
        data = b""
        while chunk := await reader.read(65536):
            data += chunk
            received.append((time.monotonic(), len(data)))
        writer.close()
        return data

    async def run():
        counts = [[] for _ in range(5)]
        others = [asyncio.create_task(normal(c)) for c in counts]
        # The slow client comes before the samples flow (the job's kernel is compiled first), so that it
        # follows the job's feed rather than reading the history from Redis.
        reader, writer = await open_raw(rcvbuf=4096)
        head = await reader.readuntil(b"\r\n\r\n")
        # Stop reading on our side too: asyncio would otherwise keep draining the socket into its buffer.
        writer.transport.pause_reading()
        for _ in range(1200):
            if counts[0] and counts[0][-1][1] > 50_000:
                break
            await asyncio.sleep(0.1)
        # 15 s: about 4 MB of events, more than the kernel's buffers of the socket hold (3 MB here); then the
        # server's send waits, and the stream falls behind the feed. (Not much longer: a send stuck for
        # 30 s closes the connection without a word.)
        paused = time.monotonic()
        await asyncio.sleep(15.0)
        during = [sum(1 for t, _ in c if paused < t < paused + 15.0) for c in counts]
        writer.transport.resume_reading()
        slow = await asyncio.wait_for(reader.read(), 60)
        writer.close()
        r = httpx.delete(f"{svc.url}/v1/simulations/{job}", timeout=30)
        assert r.status_code in (200, 202), r.text
        return head, slow, during, await asyncio.wait_for(asyncio.gather(*others), 60)

    head, slow, during, others = asyncio.run(run())
    assert head.startswith(b"HTTP/1.1 200")
    # The others received data all through (more than one read per second).
    assert all(n >= 15 for n in during), during
    reference = [e.id for e in read_events(svc.url, job)]
    for raw in others:
        code, ids, kinds = _ids_and_kinds(b"HTTP/1.1 200 OK\r\n\r\n" + raw)
        assert ids == reference and kinds[-1] == "end" and "cut" not in kinds, (len(ids), kinds[-1:])
    events = [dict(line.split(": ", 1) for line in block.splitlines() if not line.startswith(":"))
              for block in slow.decode().replace("\r\n", "\n").split("\n\n")]
    last = [e for e in events if e][-1]  # (keep-alive comments aside)
    assert last.get("event") == "cut" and "id" not in last, last
    cut = json.loads(last["data"])
    assert "SSE_BUFFER" in cut["reason"]
    _code, ids, kinds = _ids_and_kinds(b"HTTP/1.1 200 OK\r\n\r\n" + slow)
    assert ids == reference[:len(ids)] and 0 < len(ids) < len(reference) - 100  # no gap, and cut well before
    assert cut["last_event_id"] == ids[-1]
    rest = [e.id for e in read_events(svc.url, job, last_event_id=cut["last_event_id"])]
    assert ids + rest == reference
