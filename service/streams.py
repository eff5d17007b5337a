"""Job event streams for SSE: one blocking XREAD per API process, whatever the number of open streams.

A blocking ``XREAD`` occupies its Redis connection until it returns, so a stream that blocks on the
request pool holds one pool connection for its whole life: at about 100 open streams (redis-py's default
pool) every other endpoint got a 503 (issue 10, measured on 6fbc474). Here one task, the ``EventHub``,
does a single blocking ``XREAD`` over every watched job stream on a connection of its own and fans the
entries out to per-stream buffers; a second connection of its own interrupts that read (``CLIENT
UNBLOCK``) when a new job stream is to be watched, and checks now and then that watched jobs still exist.
The request pool is touched only for short, non-blocking reads: a stream's catch-up from its
``Last-Event-ID`` and its "has the job ended" check.

Exactly-once delivery does not depend on the hub's timing: a follower subscribes *before* it reads the
stream from its position, so an entry is either in that read or arrives from the hub afterwards; entries
at or before the follower's last id are dropped (ids are Redis stream ids, totally ordered). A follower
that falls more than ``SSE_BUFFER`` entries behind is not buffered further; it reads on from Redis itself.
"""
from __future__ import annotations

import asyncio
import collections
import logging
import re
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field

import redis.asyncio as aioredis
from redis.exceptions import RedisError
from sse_starlette import ServerSentEvent

log = logging.getLogger("syncpin.service.streams")

MAX_U64 = 2**64 - 1
_EVENT_ID = re.compile(r"(\d{1,20})-(\d{1,20})")


def parse_event_id(text: str) -> tuple[int, int]:
    """A Redis stream id ``<ms>-<seq>``, both parts at most 2**64 - 1 (Redis' own range); ValueError else."""
    m = _EVENT_ID.fullmatch(text.strip())
    if m is None:
        raise ValueError("must be an event id of this stream, like '1700000000000-0'")
    ms, seq = int(m.group(1)), int(m.group(2))
    if ms > MAX_U64 or seq > MAX_U64:
        raise ValueError(f"both parts of an event id are at most 2**64 - 1 = {MAX_U64}")
    return ms, seq


@dataclass(frozen=True, slots=True)
class Entry:
    key: tuple[int, int]  # the id, parsed, for ordering
    id: str
    event: str
    data: str
    sse: bytes  # the text/event-stream encoding, made once: the hub's entries are shared by all followers


def entry(entry_id: str, event: str, data: str) -> Entry:
    ms, _, seq = entry_id.partition("-")
    return Entry((int(ms), int(seq or 0)), entry_id, event, data,
                 ServerSentEvent(id=entry_id, event=event, data=data).encode())


def _entries(raw) -> list[Entry]:
    out = []
    for entry_id, fields in raw:
        sid = entry_id.decode() if isinstance(entry_id, bytes) else str(entry_id)
        f = {(k.decode() if isinstance(k, bytes) else k): (v.decode() if isinstance(v, bytes) else v)
             for k, v in fields.items()}
        out.append(entry(sid, f.get("event", "message"), f.get("data", "{}")))
    return out


@dataclass(eq=False)
class Subscription:
    stream: bytes
    job: bytes
    limit: int
    pending: collections.deque = field(default_factory=collections.deque)
    ready: asyncio.Event = field(default_factory=asyncio.Event)
    overflow: bool = False
    overflows: int = 0
    gone: bool = False  # the job no longer exists (expired)

    def take(self) -> collections.deque:
        pending, self.pending = self.pending, collections.deque()
        return pending

    def offer(self, batch: list[Entry]) -> None:
        if self.overflow:
            return
        if len(self.pending) + len(batch) > self.limit:
            self.overflows += 1
            self.overflow = True  # the follower reads on from Redis; buffering more would be unbounded
            self.pending.clear()
        else:
            self.pending.extend(batch)
        self.ready.set()


@dataclass(eq=False)
class _Watched:
    cursor: str | None  # the last id the hub has read; None while it is being fixed
    subs: set = field(default_factory=set)
    ready: asyncio.Event = field(default_factory=asyncio.Event)


class EventHub:
    """One per API process: a single blocking XREAD over every followed job stream (see the module doc).

    ``url``: the Redis the jobs live in; ``block_ms``: the XREAD block time (``SSE_BLOCK_MS``), which also
    bounds how late a new stream is picked up if an unblock is lost; ``buffer``: entries buffered per
    follower (``SSE_BUFFER``); ``check_every``: seconds between checks that followed jobs still exist;
    ``count``: entries per read, which ``read_after`` of ``follow`` must use too; ``pool_reads``: request-pool
    connections the followers' reads may use at once (``SSE_POOL_READS``); ``history``: full catch-up
    batches kept for followers that read the same history (each ``count`` entries); ``coalesce``: seconds
    the hub waits after a fan-out before it reads again (``SSE_COALESCE``), so that a busy stream reaches
    its followers in fewer, larger sends.
    """

    def __init__(self, url: str, *, block_ms: int = 1000, buffer: int = 10_000, count: int = 500,
                 check_every: float = 5.0, pool_reads: int = 8, history: int = 32, coalesce: float = 0.0):
        self.url = url
        # The followers' short reads share at most this many request-pool connections: 1000 streams that
        # open at once would otherwise take the whole pool (redis-py: 100, then MaxConnectionsError).
        self.pool_reads = asyncio.Semaphore(pool_reads)
        self.block_ms = block_ms
        self.buffer = buffer
        self.count = count
        self.check_every = check_every
        self._watch: dict[bytes, _Watched] = {}
        self._changed = asyncio.Event()
        self._reader: aioredis.Redis | None = None
        self._control: aioredis.Redis | None = None
        self._reader_id: int | None = None
        self._blocked = False
        self._unblocking: asyncio.Task | None = None
        self._task: asyncio.Task | None = None
        self._checker: asyncio.Task | None = None
        self.history = history
        self.coalesce = coalesce
        self._history: collections.OrderedDict[tuple[str, str], list[Entry]] = collections.OrderedDict()
        self._inflight: dict[tuple[str, str], asyncio.Future] = {}
        self.reads = 0  # XREAD calls made (for tests and metrics)
        self.overflows = 0  # followers that fell more than ``buffer`` behind and read on from Redis

    @property
    def followers(self) -> int:
        return sum(len(w.subs) for w in self._watch.values())

    async def start(self) -> None:
        self._reader = aioredis.Redis.from_url(self.url, single_connection_client=True, decode_responses=False)
        self._control = aioredis.Redis.from_url(self.url, single_connection_client=True, decode_responses=False)
        self._task = asyncio.create_task(self._run(), name="sse-hub")
        self._checker = asyncio.create_task(self._check_jobs(), name="sse-hub-check")

    async def stop(self) -> None:
        for t in (self._task, self._checker, self._unblocking):
            if t is not None:
                t.cancel()
        for t in (self._task, self._checker, self._unblocking):
            if t is not None:
                try:
                    await t
                except (asyncio.CancelledError, Exception):  # noqa: BLE001 - shutting down
                    pass
        for w in self._watch.values():
            for sub in w.subs:
                sub.gone = True
                sub.ready.set()
        self._watch.clear()
        for c in (self._reader, self._control):
            if c is not None:
                await c.aclose()

    # ------------------------------------------------------------------------------- subscriptions
    async def subscribe(self, stream: str | bytes, job: str | bytes) -> Subscription:
        """Entries appended to ``stream`` from now on reach the subscription; the caller then reads what is
        already there itself. A newly watched stream starts at its current last entry (not at the
        caller's position: the hub would otherwise re-read, and fan out, a long history)."""
        stream = stream.encode() if isinstance(stream, str) else stream
        job = job.encode() if isinstance(job, str) else job
        sub = Subscription(stream, job, self.buffer)
        w = self._watch.get(stream)
        if w is not None:
            w.subs.add(sub)
            try:
                # A follower that arrives while the first one is still asking for the start must not read
                # the stream before that start is fixed (entries in between would be in neither read).
                await w.ready.wait()
            except BaseException:
                self.unsubscribe(sub)
                raise
            return sub
        w = self._watch[stream] = _Watched(None)
        w.subs.add(sub)
        try:
            # Entries after this id are the hub's to read; the ones up to it, the caller's catch-up.
            last = await self._control.xrevrange(stream, count=1)
            w.cursor = last[0][0].decode() if last else "0-0"
        except BaseException:
            w.cursor = "0-0"  # for the followers waiting on it: the hub reads from the start, never a gap
            self.unsubscribe(sub)
            raise
        finally:
            w.ready.set()
            self._changed.set()
            if self._blocked and (self._unblocking is None or self._unblocking.done()):
                self._unblocking = asyncio.create_task(self._unblock())
        return sub

    def unsubscribe(self, sub: Subscription) -> None:
        w = self._watch.get(sub.stream)
        if w is None:
            return
        w.subs.discard(sub)
        if not w.subs:
            del self._watch[sub.stream]  # the next XREAD leaves it out

    async def _unblock(self) -> None:
        try:
            for _ in range(3):  # the XREAD may not have reached Redis yet: then nothing is unblocked
                if not self._blocked or self._reader_id is None:
                    return
                if await self._control.client_unblock(self._reader_id):
                    return
                await asyncio.sleep(0.005)
        except RedisError as exc:  # the read then ends by its own block time
            log.debug("CLIENT UNBLOCK failed: %s", exc)

    # ------------------------------------------------------------------------------------ the read
    async def _run(self) -> None:
        backoff = 0.1
        while True:
            if not self._watch:
                self._changed.clear()
                await self._changed.wait()
                continue
            self._changed.clear()
            streams = {k: w.cursor for k, w in self._watch.items() if w.cursor is not None}
            if not streams:
                await self._changed.wait()
                continue
            try:
                # Asked each time: a reconnection inside redis-py gives the connection a new id.
                self._reader_id = int(await self._reader.client_id())
                if self._changed.is_set():
                    continue  # a stream was added since the dict was built
                self._blocked = True
                try:
                    got = await self._reader.xread(streams, count=self.count, block=self.block_ms)
                finally:
                    self._blocked = False
                self.reads += 1
                backoff = 0.1
            except asyncio.CancelledError:
                raise
            except Exception as exc:  # noqa: BLE001 - Redis away: followers wait, the hub retries
                log.warning("event hub read failed (%s: %s); retrying in %.1f s", type(exc).__name__, exc, backoff)
                await asyncio.sleep(backoff)
                backoff = min(5.0, backoff * 2)
                continue
            for key, raw in got or []:
                key = key if isinstance(key, bytes) else str(key).encode()
                w = self._watch.get(key)
                if w is None or not raw:
                    continue
                batch = _entries(raw)
                w.cursor = batch[-1].id
                for sub in list(w.subs):
                    sub.offer(batch)
            if got and self.coalesce > 0:
                # While events flow, every fan-out wakes every follower: waiting a little gathers the next
                # ones into one wake-up and one send per stream. A quiet stream's next event (its 'end')
                # is not delayed: the XREAD is then blocked and returns at once.
                await asyncio.sleep(self.coalesce)

    async def _check_jobs(self) -> None:
        """A job that expires (JOB_TTL) while followed ends its followers' streams."""
        while True:
            await asyncio.sleep(self.check_every)
            watched = list(self._watch.items())
            if not watched:
                continue
            try:
                async with self._control.pipeline(transaction=False) as p:
                    jobs = []
                    for _stream, w in watched:
                        job = next(iter(w.subs)).job if w.subs else None
                        jobs.append(job)
                        if job is not None:
                            p.exists(job)
                    found = iter(await p.execute())
            except RedisError:
                continue
            for (stream, w), job in zip(watched, jobs):
                if job is None or next(found):
                    continue
                for sub in list(w.subs):
                    sub.gone = True
                    sub.ready.set()

    # --------------------------------------------------------------------------------- following
    async def follow(self, stream: str, job: str, after: str = "0-0", *,
                     read_after: Callable[[str], Awaitable[list[tuple[str, str, str]]]],
                     ended: Callable[[], Awaitable[bool | None]]):
        """Yield the entries of the stream ``stream`` (of the job hash ``job``) after ``after``, in batches
        (lists, in id order), until and including ``end``. A batch is whatever is at hand: one send per
        batch rather than per event is what lets 1000 streams keep up. ``read_after(id)``: a non-blocking
        read of the entries after ``id`` as (id, event, data) tuples (through the request pool, briefly);
        ``ended()``: True once the job has ended, None when it is gone. Ends early when the job is gone."""
        last = parse_event_id(after)
        sub = await self.subscribe(stream, job)
        try:
            async with self.pool_reads:
                done = await ended()  # asked before the first catch-up read: see below
            if done is None:
                return
            first = True
            while True:
                if first or sub.overflow:  # read from Redis what is there after `last`
                    sub.overflow = False
                    batches = self._catch_up(read_after, stream, e_id(last))
                elif sub.pending:  # what the hub has fanned out meanwhile
                    batches = _one(sub.take())
                elif sub.gone:
                    return
                else:
                    sub.ready.clear()
                    await sub.ready.wait()
                    continue
                async for batch in batches:
                    batch, finished = _upto_end(batch, last)
                    if batch:
                        yield batch
                        last = batch[-1].key
                    if finished:
                        return
                if first and done:
                    return  # 'end' and ended=1 are written in one step: the client has had everything
                first = False
        finally:
            self.overflows += sub.overflows
            self.unsubscribe(sub)

    async def _catch_up(self, read_after, stream: str, after: str):
        while True:
            batch = await self._read_shared(read_after, stream, after)
            if not batch:
                return
            yield batch
            after = batch[-1].id

    async def _read_shared(self, read_after, stream: str, after: str) -> list[Entry]:
        """``read_after(after)``, shared by the followers that ask for the same position at the same time
        (1000 streams opened together all read the same history). A full batch is a slice of an
        append-only stream that can no longer change, so it is also kept (``history`` batches, LRU)."""
        key = (stream, after)
        got = self._history.get(key)
        if got is not None:
            self._history.move_to_end(key)
            return got
        pending = self._inflight.get(key)
        if pending is not None:
            got = await asyncio.shield(pending)
            if got is not None:
                return got  # else the read failed for its owner: read ourselves
        fut = asyncio.get_running_loop().create_future()
        self._inflight.setdefault(key, fut)
        got = None
        try:
            async with self.pool_reads:
                raw = await read_after(after)
            got = [entry(entry_id, event, data) for entry_id, event, data in raw]
        finally:
            if self._inflight.get(key) is fut:
                del self._inflight[key]
            if not fut.done():
                fut.set_result(got)  # None if the read failed: the waiters read for themselves
        if len(got) >= self.count:
            self._history[key] = got
            while len(self._history) > self.history:
                self._history.popitem(last=False)
        return got


async def _one(batch):
    yield batch


def _upto_end(entries, last: tuple[int, int]) -> tuple[list[Entry], bool]:
    """The entries after ``last`` (dropping what the follower already has), up to and including ``end``;
    and whether ``end`` was among them."""
    out = []
    for e in entries:
        if e.key <= last:
            continue
        out.append(e)
        last = e.key
        if e.event == "end":
            return out, True
    return out, False


def e_id(key: tuple[int, int]) -> str:
    return f"{key[0]}-{key[1]}"
