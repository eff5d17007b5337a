"""Job event streams for SSE: one blocking Redis read per API process, whatever the number of open streams,
and no stream can hold up another.

A blocking ``XREAD`` occupies its Redis connection until it returns, so a stream that blocks on the
request pool holds one pool connection for its whole life: at about 100 open streams (redis-py's default
pool) every other endpoint got a 503 (issue 10, measured on 6fbc474). Here one task, the ``EventHub``,
does a single blocking read over every followed job's stream on a connection of its own (through
``JobStore.new_events``, which owns the keys and the decoding), and appends what it reads to that job's
``Feed``: one shared, bounded list of entries per job, each encoded for SSE once. A stream is a cursor
into its job's feed, not a copy: the hub never waits for a stream, it only moves the feed's end and wakes
the streams, so 1000 streams cost one read and one encoding per event.

A stream whose client reads slower than the job writes falls behind the feed's end; once it is more than
``SSE_BUFFER`` entries behind, the hub cuts it: the stream sends a ``cut`` event (no id, its data says why
and after which id to resume), ends cleanly, and leaves the feed, which then drops the entries only it
still needed. The feed thus holds at most ``SSE_BUFFER`` entries behind its end, and a slow client costs
the others nothing. (On the previous design, a stream that fell behind read on from Redis by itself: with
1000 streams on a busy job, those private re-reads and re-encodings held the event loop for seconds,
issue 20.) ``cut`` is not ``end``: the job goes on, and a client that reconnects with ``Last-Event-ID``
(the SDK does so by itself) resumes exactly after the last event it received.

The history before a stream joins its feed (a new stream, or a ``Last-Event-ID`` further back) is read
from Redis in batches through the request pool, briefly (at most ``SSE_POOL_READS`` reads at once); the
streams that ask for the same position at the same time share one read, and full batches are kept a
while (1000 streams opened together all read the same history). Exactly-once delivery does not depend on
the hub's timing: a stream reads the history until a short batch, joins the feed at its end, then reads
once more from its position; an entry is in one of these reads or arrives through the feed afterwards,
and entries at or before the stream's last id are dropped (ids are Redis stream ids, totally ordered).
"""
from __future__ import annotations

import asyncio
import collections
import json
import logging
import re
from dataclasses import dataclass, field

import redis.asyncio as aioredis
from redis.exceptions import RedisError
from sse_starlette import ServerSentEvent

from service.store import JobStore

log = logging.getLogger("syncpin.service.streams")

MAX_U64 = 2**64 - 1
WAKE_SLICE = 50  # streams woken per turn of the event loop (see EventHub._run)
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
    id: str  # '' for the ``cut`` event, which is no entry of the job's stream
    event: str
    data: str
    sse: bytes  # the text/event-stream encoding, made once: the feed's entries are shared by all streams


def entry(entry_id: str, event: str, data: str) -> Entry:
    ms, _, seq = entry_id.partition("-")
    return Entry((int(ms), int(seq or 0)), entry_id, event, data,
                 ServerSentEvent(id=entry_id, event=event, data=data).encode())


def cut_event(last: tuple[int, int], behind: int, limit: int) -> Entry:
    """The last event of a stream the hub cut: why, and where to resume. It has no SSE id, so that a
    client's ``Last-Event-ID`` stays the id of the last entry it received."""
    resume = e_id(last)
    data = json.dumps({"reason": f"this stream fell {behind} events behind the job, more than the "
                                 f"{limit} a stream may lag (setting SSE_BUFFER); the job goes on: reconnect "
                                 f"with Last-Event-ID {resume} to resume after the last event received",
                       "last_event_id": resume})
    return Entry(last, "", "cut", data, ServerSentEvent(event="cut", data=data).encode())


@dataclass(eq=False)
class Follower:
    """One stream's place in its job's feed: the absolute index of the next entry it has not taken."""

    feed: Feed
    position: int
    ready: asyncio.Event = field(default_factory=asyncio.Event)
    waiting: bool = False  # for the feed's next entries; else busy sending (or reading the history)
    cut: int | None = None  # set by the hub to how far behind the stream was when it was cut


@dataclass(eq=False)
class Feed:
    """The entries of one job's stream that the hub has read and a follower still needs: ``entries[0]``
    has the absolute index ``base``. ``cursor`` is the id of the last entry the hub has read (None while
    the first follower asks Redis for it); ``gone`` is set when the job no longer exists."""

    job: str
    cursor: str | None = None
    entries: list = field(default_factory=list)
    base: int = 0
    followers: set = field(default_factory=set)
    started: asyncio.Event = field(default_factory=asyncio.Event)
    gone: bool = False

    @property
    def end(self) -> int:
        return self.base + len(self.entries)

    def join(self) -> Follower:
        f = Follower(self, self.end)
        self.followers.add(f)
        return f

    def take(self, f: Follower) -> list[Entry]:
        got = self.entries[f.position - self.base:]
        f.position = self.end
        return got  # the feed is trimmed at the hub's next append: once per batch, not once per stream

    def append(self, batch: list[Entry], limit: int) -> tuple[list[Follower], int]:
        """Add the hub's batch and cut the followers more than ``limit`` entries behind; returns the
        followers to wake (the cut ones too) and how many were cut. A follower that waits for entries is not slow, however far behind: it takes
        them all when it next runs (the event loop was busy); one busy sending is slow only when its
        client is (the send waits for the socket to drain)."""
        self.entries.extend(batch)
        end, cut = self.end, 0
        woken = list(self.followers)
        for f in woken:
            behind = end - f.position
            if behind > limit and not f.waiting:
                f.cut = behind
                self.followers.discard(f)
                cut += 1
        self._trim()
        return woken, cut

    def end_all(self) -> None:
        self.gone = True
        for f in self.followers:
            f.ready.set()

    def _trim(self) -> None:
        low = min((f.position for f in self.followers), default=self.end)
        if low > self.base:
            del self.entries[:low - self.base]
            self.base = low


class EventHub:
    """One per API process: a single blocking read over every followed job's stream, fanned out through
    the jobs' feeds (see the module doc).

    ``store``: the job store (the hub reads through it, on connections of its own to ``url``);
    ``block_ms``: the read's block time (``SSE_BLOCK_MS``), which also bounds how late a new job is picked
    up if an unblock is lost; ``buffer``: how many entries a stream may lag behind its feed before it is
    cut (``SSE_BUFFER``); ``check_every``: seconds between checks that followed jobs still exist;
    ``count``: entries per read (at most ``buffer``); ``pool_reads``: request-pool connections the streams' history reads may
    use at once (``SSE_POOL_READS``); ``history``: full history batches kept for streams that read the
    same history; ``coalesce``: seconds the hub waits after a fan-out before it reads again
    (``SSE_COALESCE``), so that a busy job reaches its streams in fewer, larger sends.
    """

    def __init__(self, store: JobStore, url: str, *, block_ms: int = 1000, buffer: int = 10_000,
                 count: int = 500, check_every: float = 5.0, pool_reads: int = 8, history: int = 32,
                 coalesce: float = 0.0):
        self.store = store
        self.url = url
        # The streams' short reads share at most this many request-pool connections: 1000 streams that
        # open at once would otherwise take the whole pool (redis-py: 100, then MaxConnectionsError).
        self.pool_reads = asyncio.Semaphore(pool_reads)
        self.block_ms = block_ms
        self.buffer = buffer
        # One read appends at most `count` entries to a feed: a stream that had taken all before is not
        # cut by the size of one batch.
        self.count = min(count, buffer)
        self.check_every = check_every
        self.history = history
        self.coalesce = coalesce
        self._feeds: dict[str, Feed] = {}
        self._changed = asyncio.Event()
        self._reader: JobStore | None = None  # the hub's blocking read
        self._control: JobStore | None = None  # unblocking it, and the hub's own short reads
        self._reader_id: int | None = None
        self._blocked = False
        self._unblocking: asyncio.Task | None = None
        self._task: asyncio.Task | None = None
        self._checker: asyncio.Task | None = None
        self._history: collections.OrderedDict[tuple[str, str], list[Entry]] = collections.OrderedDict()
        self._inflight: dict[tuple[str, str], tuple[asyncio.Future, int]] = {}
        self._joins = 0  # streams that have joined a feed: a read issued before a join may miss entries
        self.reads = 0  # blocking reads made (for tests and metrics)
        self.cuts = 0  # streams cut for falling more than ``buffer`` entries behind

    @property
    def followers(self) -> int:
        return sum(len(f.followers) for f in self._feeds.values())

    async def start(self) -> None:
        def connection():
            return aioredis.Redis.from_url(self.url, single_connection_client=True, decode_responses=False)

        self._reader = self.store.using(connection())
        self._control = self.store.using(connection())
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
        for feed in self._feeds.values():
            feed.end_all()
        self._feeds.clear()
        for s in (self._reader, self._control):
            if s is not None:
                await s.r.aclose()

    # -------------------------------------------------------------------------------------- feeds
    async def _join(self, job: str) -> Follower:
        """A follower at the end of the job's feed: entries the hub reads from now on reach it."""
        self._joins += 1
        feed = self._feeds.get(job)
        if feed is not None:
            f = feed.join()
            try:
                # A stream that arrives while the first one is still asking for the start must not read
                # the history before that start is fixed (entries in between would be in neither read).
                await feed.started.wait()
            except BaseException:
                self._leave(f)
                raise
            return f
        feed = self._feeds[job] = Feed(job)
        f = feed.join()
        try:
            # Entries after this id are the hub's to read; the ones up to it, the streams' history.
            feed.cursor = await self._control.last_event_id(job)
        except BaseException:
            feed.cursor = "0-0"  # for the streams waiting on it: the hub reads from the start, never a gap
            self._leave(f)
            raise
        finally:
            feed.started.set()
            self._changed.set()
            if self._blocked and (self._unblocking is None or self._unblocking.done()):
                self._unblocking = asyncio.create_task(self._unblock())
        return f

    def _leave(self, f: Follower) -> None:
        feed = f.feed
        feed.followers.discard(f)
        if not feed.followers and self._feeds.get(feed.job) is feed:
            del self._feeds[feed.job]  # the next read leaves it out

    async def _unblock(self) -> None:
        try:
            for _ in range(3):  # the read may not have reached Redis yet: then nothing is unblocked
                if not self._blocked or self._reader_id is None:
                    return
                if await self._control.r.client_unblock(self._reader_id):
                    return
                await asyncio.sleep(0.005)
        except RedisError as exc:  # the read then ends by its own block time
            log.debug("CLIENT UNBLOCK failed: %s", exc)

    # ------------------------------------------------------------------------------------ the read
    async def _run(self) -> None:
        backoff = 0.1
        while True:
            self._changed.clear()
            after = {job: feed.cursor for job, feed in self._feeds.items() if feed.cursor is not None}
            if not after:
                await self._changed.wait()
                continue
            try:
                # Asked each time: a reconnection inside redis-py gives the connection a new id.
                self._reader_id = int(await self._reader.r.client_id())
                if self._changed.is_set():
                    continue  # a job was added since the dict was built
                self._blocked = True
                try:
                    got = await self._reader.new_events(after, count=self.count, block_ms=self.block_ms)
                finally:
                    self._blocked = False
                self.reads += 1
                backoff = 0.1
            except asyncio.CancelledError:
                raise
            except Exception as exc:  # noqa: BLE001 - Redis away: streams wait, the hub retries
                log.warning("event hub read failed (%s: %s); retrying in %.1f s", type(exc).__name__, exc, backoff)
                await asyncio.sleep(backoff)
                backoff = min(5.0, backoff * 2)
                continue
            full = False
            for job, raw in got.items():
                full = full or len(raw) >= self.count
                feed = self._feeds.get(job)
                if feed is None:
                    continue
                batch = [entry(*e) for e in raw]
                feed.cursor = batch[-1].id
                woken, cut = feed.append(batch, self.buffer)
                self.cuts += cut
                # Woken all at once, 1000 streams would send in one turn of the event loop (a few hundred
                # ms on a busy machine), and every request's every Redis reply would wait for that turn.
                # In slices, the loop reads its sockets between them.
                for i in range(0, len(woken), WAKE_SLICE):
                    for f in woken[i:i + WAKE_SLICE]:
                        f.ready.set()
                    await asyncio.sleep(0)
            if got and self.coalesce > 0 and not full:
                # While events flow, every fan-out wakes every stream: waiting a little gathers the next
                # ones into one wake-up and one send per stream. A quiet job's next event (its 'end') is
                # not delayed: the read is then blocked and returns at once. After a full batch there is
                # more to read at once.
                await asyncio.sleep(self.coalesce)

    async def _check_jobs(self) -> None:
        """A job that expires (JOB_TTL) while followed ends its streams."""
        while True:
            await asyncio.sleep(self.check_every)
            feeds = list(self._feeds.values())
            if not feeds:
                continue
            try:
                found = await self._control.existing([feed.job for feed in feeds])
            except RedisError:
                continue
            for feed, exists in zip(feeds, found):
                if not exists:
                    feed.end_all()

    # --------------------------------------------------------------------------------- following
    async def follow(self, job: str, after: str = "0-0"):
        """Yield the job's events after the id ``after`` in batches (lists of :class:`Entry`, in id order)
        until and including ``end``; or, for a stream that fell more than ``buffer`` entries behind, until a
        last batch of one ``cut`` entry. A batch is whatever is at hand: one send per batch rather than per
        event is what lets 1000 streams keep up. Ends early when the job is gone (expired)."""
        last = start = parse_event_id(after)
        # The history, from Redis, until a short read: the stream is at the job's present.
        async for batch in self._history_after(job, e_id(last)):
            batch, finished = _upto_end(batch, last)
            if batch:
                yield batch
                last = batch[-1].key
            if finished:
                return
        # An ended job appends nothing more, so a stream that resumes at or after its ``end`` would wait on
        # the feed for ever: read once more (``end`` may have been appended since the read above) and close.
        # Only a stream the history gave nothing asks (one short read, within the pool's share of streams).
        if last == start and await self._ended(job):
            async for batch in self._history_after(job, e_id(last)):
                batch, finished = _upto_end(batch, last)
                if batch:
                    yield batch
                if finished:
                    break
            return
        f = await self._join(job)
        joined = self._joins
        try:
            # What was written between the last read and the join (once more from Redis), then the feed.
            # Entries after the feed's cursor come through the feed: when the stream already has the cursor's
            # entry (the usual case when streams open together), there is nothing between to read.
            reads = (self._history_after(job, e_id(last), since=joined)
                     if parse_event_id(f.feed.cursor) > last else None)
            while True:
                if reads is not None:
                    batches = reads
                    reads = None
                elif f.cut is not None:
                    yield [cut_event(last, f.cut, self.buffer)]
                    return
                elif f.position < f.feed.end:
                    batches = _one(f.feed.take(f))
                elif f.feed.gone:
                    return
                else:
                    f.ready.clear()
                    f.waiting = True
                    try:
                        await f.ready.wait()
                    finally:
                        f.waiting = False
                    continue
                async for batch in batches:
                    batch, finished = _upto_end(batch, last)
                    if batch:
                        yield batch
                        last = batch[-1].key
                    if finished:
                        return
        finally:
            self._leave(f)

    async def _ended(self, job: str) -> bool:
        """Whether the job has ended or is gone (nothing more will be appended to its stream)."""
        async with self.pool_reads:
            return await self.store.ended(job) is not False

    async def _history_after(self, job: str, after: str, since: int = 0):
        """Batches of the job's stream after ``after`` from Redis, until a batch shorter than ``count``; read
        after the ``since``-th join of a feed (see ``_read_shared``)."""
        while True:
            batch = await self._read_shared(job, after, since)
            if batch:
                yield batch
                after = batch[-1].id
            if len(batch) < self.count:
                return

    async def _read_shared(self, job: str, after: str, since: int = 0) -> list[Entry]:
        """The entries after ``after``, shared by the streams that ask for the same position at the same
        time. A full batch is a slice of an append-only stream that can no longer change, so it is also
        kept (``history`` batches, LRU). A stream that has joined its feed reads what was written before
        the join: it shares only a read issued after the ``since``-th join (an earlier one may lack entries
        that the feed handed out before the stream joined it)."""
        key = (job, after)
        got = self._history.get(key)
        if got is not None:
            self._history.move_to_end(key)
            return got
        pending, issued = self._inflight.get(key, (None, 0))
        if pending is not None and issued >= since:
            got = await asyncio.shield(pending)
            if got is not None:
                return got  # else the read failed for its owner: read ourselves
        fut = asyncio.get_running_loop().create_future()
        self._inflight[key] = (fut, self._joins)
        got = None
        try:
            async with self.pool_reads:
                raw = await self.store.events_after(job, after, count=self.count)
            got = [entry(*e) for e in raw]
        finally:
            if self._inflight.get(key, (None,))[0] is fut:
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
    """The entries after ``last`` (dropping what the stream already has), up to and including ``end``;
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
