"""The job store: the one owner of the Redis layout of jobs, tasks and event streams, and of the atomic
transitions on it (Lua scripts). Routes, workers and task code call keyword methods here; no other module
names a Redis key or builds a script's arguments.

Two faces over one layout: :class:`JobStore` (``redis.asyncio``, for the API's event loop) and
:class:`WorkerStore` (blocking ``redis``, for the worker and its threads). Arguments of each script are
built by one method (``_finish_call``, ``_emit_call``), so the two faces cannot drift.

Layout (``P`` is the key prefix, ``{id}`` a job id):

- ``P:tasks``: the tasks stream, read by the consumer group ``workers``; one entry per task
  (``job``, ``task``, ``lo``, ``hi``). A single run is one task; a sweep is one task per chunk of values, so
  that several workers share one job. Entries are acked (and deleted) only when the task is done.
- ``P:job:{id}``: the job hash (status, request, owner, progress, result, error, attempts, cancel flag and
  the per-task high-water marks of emitted events), with a TTL.
- ``P:job:{id}:events``: the job's event stream; its entry ids are the SSE ids.
- ``P:job:{id}:points``: sweep points by index (the input of the final thresholds).
- ``P:job:{id}:done``: the set of finished task indices.
- ``P:jobs`` and ``P:jobs:owner:{owner}``: sorted sets of job ids by creation time (the job list); members
  older than the job TTL are pruned when a job is created.
- ``P:stats``: job counts by state; ``P:stats:owner:{owner}``: the same for the jobs of one API key (what
  ``/metrics`` shows to that key); ``P:workers``: worker heartbeats; ``P:deadletter``: given-up jobs.

Exactly-once events for the client: every event a task emits carries a (channel, seq) key, where the
channel names the task and the kind of event and seq grows monotonically within it. The ``EMIT`` script
appends an event only when seq is above the channel's high-water mark, in one atomic step with the
mark's update. A task that is reclaimed after its worker died re-runs deterministically (same seed) and
its already-written events are skipped, so the stream has neither duplicates nor holes. A sweep task
also resumes: it skips the points below its mark instead of recomputing them. Nothing is appended after
the ``end`` event.
"""
from __future__ import annotations

import json
import re
import time
import uuid
from dataclasses import dataclass
from typing import Any, Iterable

from redis.exceptions import BusyLoadingError, OutOfMemoryError, RedisError, ResponseError
from redis.exceptions import ConnectionError as RedisConnectionError, TimeoutError as RedisTimeoutError

GROUP = "workers"
ACTIVE = ("queued", "running")
TERMINAL = ("succeeded", "failed", "cancelled")
STATES = ACTIVE + TERMINAL

# KEYS: job, events, points.  ARGV: ttl, now, then groups of 6:
# channel, seq, event, data, point_index|'', progress|''.
# Returns the number of events appended, -1 when the job has ended, -2 when it is gone.
EMIT = """
if redis.call('EXISTS', KEYS[1]) == 0 then return -2 end
if redis.call('HGET', KEYS[1], 'ended') == '1' then return -1 end
local ttl = tonumber(ARGV[1])
local n = 0
for i = 3, #ARGV, 6 do
  local ch = ARGV[i]
  local seq = tonumber(ARGV[i + 1])
  local hwm = tonumber(redis.call('HGET', KEYS[1], ch) or '-1')
  if seq > hwm then
    redis.call('HSET', KEYS[1], ch, seq)
    redis.call('XADD', KEYS[2], '*', 'event', ARGV[i + 2], 'data', ARGV[i + 3])
    n = n + 1
    if ARGV[i + 4] ~= '' then
      redis.call('HSET', KEYS[3], ARGV[i + 4], ARGV[i + 3])
      local done = redis.call('HINCRBY', KEYS[1], 'done_units', 1)
      local total = tonumber(redis.call('HGET', KEYS[1], 'total_units') or '1')
      local frac = done / total
      if frac > 1 then frac = 1 end
      redis.call('HSET', KEYS[1], 'progress', tostring(frac))
      redis.call('XADD', KEYS[2], '*', 'event', 'progress', 'data', '{"fraction": ' .. tostring(frac) .. '}')
      n = n + 1
    end
    if ARGV[i + 5] ~= '' then
      redis.call('HSET', KEYS[1], 'progress', ARGV[i + 5])
    end
  end
end
if n > 0 then
  redis.call('HSET', KEYS[1], 'updated_at', ARGV[2])
  redis.call('EXPIRE', KEYS[2], ttl)
  redis.call('EXPIRE', KEYS[3], ttl)
end
return n
"""

# KEYS: job, stats[, the owner's stats].  ARGV: now, worker.  Returns the status after the call, or 'missing'.
START = """
if redis.call('EXISTS', KEYS[1]) == 0 then return 'missing' end
local status = redis.call('HGET', KEYS[1], 'status')
if redis.call('HGET', KEYS[1], 'ended') == '1' then return status end
if status == 'queued' then
  redis.call('HSET', KEYS[1], 'status', 'running', 'started_at', ARGV[1], 'updated_at', ARGV[1])
  for k = 2, #KEYS do
    redis.call('HINCRBY', KEYS[k], 'queued', -1)
    redis.call('HINCRBY', KEYS[k], 'running', 1)
  end
  status = 'running'
end
redis.call('HSET', KEYS[1], 'worker', ARGV[2])
return status
"""

# KEYS: job, events, stats[, the owner's stats].  ARGV: status, now, ttl, result_json|'', error_json|'', cancel('1'|'').
# Ends the job once: the 'result' or 'error' event, then 'end'. Returns 1, or 0 when it had already ended,
# or -2 when it is gone.
FINISH = """
if redis.call('EXISTS', KEYS[1]) == 0 then return -2 end
if redis.call('HGET', KEYS[1], 'ended') == '1' then return 0 end
local old = redis.call('HGET', KEYS[1], 'status')
local new = ARGV[1]
if ARGV[4] ~= '' then
  redis.call('XADD', KEYS[2], '*', 'event', 'result', 'data', ARGV[4])
  redis.call('HSET', KEYS[1], 'result', ARGV[4])
end
if ARGV[5] ~= '' then
  local err = cjson.decode(ARGV[5])
  redis.call('XADD', KEYS[2], '*', 'event', 'error', 'data', cjson.encode({message = err['message']}))
  redis.call('HSET', KEYS[1], 'error', ARGV[5])
end
redis.call('XADD', KEYS[2], '*', 'event', 'end', 'data', '{"status": "' .. new .. '"}')
redis.call('HSET', KEYS[1], 'status', new, 'ended', '1', 'updated_at', ARGV[2], 'finished_at', ARGV[2])
if new == 'succeeded' then redis.call('HSET', KEYS[1], 'progress', '1') end
if ARGV[6] == '1' then redis.call('HSET', KEYS[1], 'cancel', '1') end
for k = 3, #KEYS do
  if old == 'queued' or old == 'running' then redis.call('HINCRBY', KEYS[k], old, -1) end
  redis.call('HINCRBY', KEYS[k], new, 1)
end
local ttl = tonumber(ARGV[3])
redis.call('EXPIRE', KEYS[1], ttl)
redis.call('EXPIRE', KEYS[2], ttl)
return 1
"""


# ------------------------------------------------------------------------------------ the connection

#: Backoff between reconnection attempts of a command whose connection failed: 0.1 s, doubling, at most 1 s.
RETRY_BASE, RETRY_CAP = 0.05, 1.0


def retry_policy(seconds: float, *, asyncio: bool = False):
    """redis-py's ``Retry`` that reconnects with exponential backoff (0.1 s doubling up to 1 s) for about
    ``seconds`` before the command's ``ConnectionError`` / ``TimeoutError`` is raised."""
    from redis.backoff import ExponentialBackoff

    if asyncio:
        from redis.asyncio.retry import Retry
    else:
        from redis.retry import Retry
    retries, waited = 0, 0.0
    while waited < seconds:
        retries += 1
        waited += min(RETRY_CAP, RETRY_BASE * 2 ** retries)
    return Retry(ExponentialBackoff(cap=RETRY_CAP, base=RETRY_BASE), retries)


def connect(url: str, *, retry_seconds: float, timeout: float, asyncio: bool = False):
    """A client of the Redis at ``url`` (``redis.asyncio`` with ``asyncio``): a command whose connection
    fails (a Redis restarting, a link cut) reconnects with backoff for ``retry_seconds`` (``retry_policy``);
    connecting, and waiting for an answer, time out after ``timeout`` seconds, so that a Redis that went
    silent counts as lost instead of hanging the caller."""
    if asyncio:
        import redis.asyncio as aioredis

        return aioredis.Redis.from_url(url, decode_responses=False, health_check_interval=30,
                                       retry=retry_policy(retry_seconds, asyncio=True),
                                       socket_connect_timeout=timeout, socket_timeout=timeout)
    import redis

    return redis.Redis.from_url(url, decode_responses=False, health_check_interval=30,
                                retry=retry_policy(retry_seconds), socket_connect_timeout=timeout,
                                socket_timeout=timeout)


def storage_fault(exc: BaseException) -> str | None:
    """Why Redis refused a write because it cannot keep it, or None for any other error: ``MISCONF`` (it
    could not write its AOF or RDB file: a full disk, a directory it may not write) or ``OOM`` (over
    ``maxmemory``). Only Redis' own words, never the command (a pipeline's error quotes its arguments).
    Inside a script, Redis 6 reports the error as ``Error running script (...): ...: -MISCONF ...``."""
    if not isinstance(exc, ResponseError):
        return None
    text = str(exc.args[0]) if exc.args else ""
    text = text.split("caused error: ", 1)[-1]  # a pipeline's annotation names the command: not ours to show
    code = getattr(exc, "status_code", None)
    found = _FAULT.search(text)
    if isinstance(exc, OutOfMemoryError) or code == "OOM":
        kind, words = "OOM", found.group(2) if found else text
    elif code == "MISCONF":
        kind, words = "MISCONF", found.group(2) if found else text
    elif found:
        kind, words = found.groups()
    else:
        return None
    words = words.split(". ")[0].rstrip(".")
    if kind == "OOM":
        return f"Redis is out of memory (maxmemory): {words}"
    return f"Redis cannot write to its disk: {words}"


_FAULT = re.compile(r"(?:^|[\s-])(MISCONF|OOM) (.*)", re.S)


def outage(exc: BaseException) -> str | None:
    """What went wrong when ``exc`` is the job store failing (not the caller's request): its storage fault,
    or a lost connection; None for any other error."""
    fault = storage_fault(exc)
    if fault is not None:
        return fault
    if isinstance(exc, (RedisConnectionError, RedisTimeoutError, BusyLoadingError)):
        return f"the job store is unreachable ({type(exc).__name__})"
    return None


@dataclass(frozen=True)
class Keys:
    """Key names under one prefix."""

    prefix: str = "syncpin"

    @property
    def tasks(self) -> str:
        return f"{self.prefix}:tasks"

    @property
    def stats(self) -> str:
        return f"{self.prefix}:stats"

    @property
    def workers(self) -> str:
        return f"{self.prefix}:workers"

    @property
    def deadletter(self) -> str:
        return f"{self.prefix}:deadletter"

    @property
    def index(self) -> str:
        return f"{self.prefix}:jobs"

    def owner_index(self, owner: str) -> str:
        return f"{self.prefix}:jobs:owner:{owner}"

    def owner_stats(self, owner: str) -> str:
        return f"{self.prefix}:stats:owner:{owner}"

    def job(self, job_id: str) -> str:
        return f"{self.prefix}:job:{job_id}"

    def events(self, job_id: str) -> str:
        return f"{self.prefix}:job:{job_id}:events"

    def points(self, job_id: str) -> str:
        return f"{self.prefix}:job:{job_id}:points"

    def done(self, job_id: str) -> str:
        return f"{self.prefix}:job:{job_id}:done"


def decode(value) -> str | None:
    if value is None:
        return None
    return value.decode() if isinstance(value, (bytes, bytearray)) else str(value)


def decode_hash(raw: dict) -> dict[str, str]:
    return {decode(k): decode(v) for k, v in raw.items()}


def event_entries(raw) -> list[tuple[str, str, str]]:
    """The (id, event, data) of each entry of a job's event stream, from redis-py's reply to XRANGE or to
    one stream of an XREAD (a list of (id, fields)). An entry without an ``event`` field is a
    ``message`` (the SSE default), one without ``data`` an empty object."""
    out = []
    for entry_id, fields in raw:
        f = decode_hash(fields)
        out.append((decode(entry_id), f.get("event", "message"), f.get("data", "{}")))
    return out


def links(job_id: str) -> dict:
    return {"self": f"/v1/simulations/{job_id}", "events": f"/v1/simulations/{job_id}/events"}


def status_view(job_id: str, h: dict[str, str], *, full: bool = True) -> dict:
    """The wire ``SimulationStatus`` of a decoded job hash (``full=False``: without the result)."""
    return {
        "id": job_id, "status": h.get("status", "queued"),
        "progress": min(1.0, max(0.0, float(h.get("progress") or 0))),
        "result": json.loads(h["result"]) if full and h.get("result") else None,
        "error": json.loads(h["error"]) if h.get("error") else None,
        "created_at": float(h["created_at"]) if h.get("created_at") else None,
        "updated_at": float(h["updated_at"]) if h.get("updated_at") else None,
        "links": links(job_id),
    }


class _Layout:
    """Key names and script arguments shared by both faces of the store."""

    def __init__(self, prefix: str, job_ttl: int):
        self.keys = Keys(prefix)
        self.job_ttl = int(job_ttl)

    def _finish_call(self, job_id: str, *, status: str, owner: str | None, result: dict | None = None,
                     error: dict | None = None, cancel: bool = False) -> dict:
        """KEYS and ARGV of FINISH (built here only)."""
        k = self.keys
        return {"keys": [k.job(job_id), k.events(job_id), k.stats, *self._owner_stats(owner)],
                "args": [status, repr(time.time()), self.job_ttl,
                         json.dumps(result) if result is not None else "",
                         json.dumps(error) if error is not None else "", "1" if cancel else ""]}

    def _owner_stats(self, owner) -> list[str]:
        """The owner's job counts, as the optional last key of START and FINISH (none for an open API's jobs)."""
        owner = decode(owner)
        return [self.keys.owner_stats(owner)] if owner else []

    def _emit_call(self, job_id: str, events: Iterable[tuple]) -> dict:
        """KEYS and ARGV of EMIT for (channel, seq, event, data, point_index, progress) tuples."""
        k = self.keys
        args: list = [self.job_ttl, repr(time.time())]
        for ev in events:
            args.extend(ev)
        return {"keys": [k.job(job_id), k.events(job_id), k.points(job_id)], "args": args}

    def _job_fields(self, *, request: str, kind: str, num_tasks: int, total_units: int, owner: str | None,
                    now: str) -> dict:
        fields = {"status": "queued", "kind": kind, "request": request, "created_at": now, "updated_at": now,
                  "num_tasks": num_tasks, "total_units": total_units, "done_units": 0, "progress": "0"}
        if owner:
            fields["owner"] = owner
        return fields


# ----------------------------------------------------------------------------------------- API side

class JobStore(_Layout):
    """The API's face of the store (``redis.asyncio``)."""

    def __init__(self, redis, *, prefix: str, job_ttl: int):
        super().__init__(prefix, job_ttl)
        self.r = redis
        self._finish = redis.register_script(FINISH)

    async def ensure_group(self) -> None:
        try:
            await self.r.xgroup_create(self.keys.tasks, GROUP, id="0", mkstream=True)
        except RedisError as exc:
            if "BUSYGROUP" not in str(exc):
                raise

    async def ping(self) -> None:
        await self.r.ping()

    async def enqueue(self, *, request: str, kind: str, chunks: list[tuple[int, int]], total_units: int,
                      owner: str | None = None, clusters: str | None = None) -> str:
        """Create a queued job and one task per chunk, in one transaction. Returns the job id. ``clusters``:
        the cluster digest its exports read (service.bridge.cluster_digest)."""
        job_id = uuid.uuid4().hex
        k = self.keys
        now = time.time()
        fields = self._job_fields(request=request, kind=kind, num_tasks=len(chunks), total_units=total_units,
                                  owner=owner, now=repr(now))
        if clusters:
            fields["clusters"] = clusters
        async with self.r.pipeline(transaction=True) as p:
            p.hset(k.job(job_id), mapping=fields)
            p.expire(k.job(job_id), self.job_ttl)
            p.hincrby(k.stats, "queued", 1)
            if owner:
                p.hincrby(k.owner_stats(owner), "queued", 1)
            for idx in (k.index, *([k.owner_index(owner)] if owner else [])):
                p.zadd(idx, {job_id: now})
                p.zremrangebyscore(idx, "-inf", now - self.job_ttl)
            for task, (lo, hi) in enumerate(chunks):
                p.xadd(k.tasks, {"job": job_id, "task": task, "lo": lo, "hi": hi})
            await p.execute()
        return job_id

    async def job(self, job_id: str) -> dict[str, str] | None:
        raw = await self.r.hgetall(self.keys.job(job_id))
        return decode_hash(raw) if raw else None

    async def owner(self, job_id: str) -> tuple[bool, str | None]:
        """(exists, owner) of a job."""
        exists, owner = await self._pipe(lambda p: (p.exists(self.keys.job(job_id)),
                                                    p.hget(self.keys.job(job_id), "owner")))
        return bool(exists), decode(owner)

    async def _pipe(self, build):
        async with self.r.pipeline(transaction=False) as p:
            build(p)
            return await p.execute()

    async def status(self, job_id: str) -> dict | None:
        h = await self.job(job_id)
        return status_view(job_id, h) if h is not None else None

    async def cancel(self, job_id: str) -> bool:
        """End the job as cancelled (idempotent). False when the job does not exist."""
        owner = await self.r.hget(self.keys.job(job_id), "owner")
        res = await self._finish(**self._finish_call(job_id, status="cancelled", owner=owner, cancel=True))
        return int(res) != -2

    async def list(self, *, owner: str | None = None, status: str | None = None, limit: int = 50,
                   before: float | None = None) -> tuple[list[dict], float | None]:
        """Jobs newest first, created strictly before ``before``; returns (jobs, cursor of the next page).

        With ``status`` the index is scanned in pages until ``limit`` jobs match or the index ends."""
        k = self.keys
        idx = k.owner_index(owner) if owner else k.index
        out: list[dict] = []
        hi = "+inf" if before is None else f"({before!r}"
        floor = time.time() - self.job_ttl
        page = max(limit, 50) if status else limit + 1
        while True:
            got = await self.r.zrevrangebyscore(idx, hi, floor, start=0, num=page, withscores=True)
            if not got:
                return out, None
            ids = [decode(m) for m, _ in got]
            async with self.r.pipeline(transaction=False) as p:
                for job_id in ids:
                    p.hmget(k.job(job_id), ["status", "progress", "error", "created_at", "updated_at"])
                rows = await p.execute()
            for (member, score), job_id, row in zip(got, ids, rows):
                if row[0] is None:
                    continue  # expired before the index was pruned
                h = {name: decode(v) for name, v in zip(("status", "progress", "error", "created_at",
                                                         "updated_at"), row) if v is not None}
                if status is not None and h.get("status") != status:
                    continue
                if len(out) == limit:
                    return out, out[-1]["created_at"]
                out.append(status_view(job_id, h, full=False))
            if len(got) < page:
                return out, None
            hi = f"({got[-1][1]!r}"

    def using(self, redis) -> JobStore:
        """The same store over another connection (the event hub's own, for its blocking read)."""
        return JobStore(redis, prefix=self.keys.prefix, job_ttl=self.job_ttl)

    async def events_after(self, job_id: str, after: str, *, count: int = 500, block_ms: int | None = None):
        """Events after the id ``after``, as (id, event, data) tuples; blocks up to ``block_ms`` for one."""
        got = await self.r.xread({self.keys.events(job_id): after}, count=count, block=block_ms)
        return event_entries(got[0][1]) if got else []

    async def new_events(self, after: dict[str, str], *, count: int, block_ms: int
                         ) -> dict[str, list[tuple[str, str, str]]]:
        """One blocking read over several jobs' event streams: for each job id of ``after`` with entries
        after its id, up to ``count`` of them as (id, event, data). Waits up to ``block_ms`` for the first."""
        by_stream = {self.keys.events(job_id): job_id for job_id in after}
        got = await self.r.xread({self.keys.events(j): a for j, a in after.items()}, count=count, block=block_ms)
        return {by_stream[decode(key)]: event_entries(raw) for key, raw in got or () if raw}

    async def last_event_id(self, job_id: str) -> str:
        """The id of the job's last event, ``0-0`` before the first."""
        last = await self.r.xrevrange(self.keys.events(job_id), count=1)
        return decode(last[0][0]) if last else "0-0"

    async def existing(self, job_ids: list[str]) -> list[bool]:
        """Whether each job still exists (has not expired), in one round trip."""
        return [bool(x) for x in await self._pipe(lambda p: [p.exists(self.keys.job(j)) for j in job_ids])]

    async def exists(self, job_id: str) -> bool:
        return bool(await self.r.exists(self.keys.job(job_id)))

    async def ended(self, job_id: str) -> bool | None:
        """True when the job has ended (its ``end`` event is in its stream: the FINISH script appends it and
        sets the flag at once), False while active, None when it is gone (expired)."""
        ended, = await self.r.hmget(self.keys.job(job_id), ["ended"])
        if ended in (b"1", "1"):
            return True
        if ended is None and not await self.r.exists(self.keys.job(job_id)):
            return None
        return False

    async def live_workers(self, *, max_age: float) -> int:
        """Workers whose last heartbeat is at most ``max_age`` seconds old."""
        now = time.time()
        n = 0
        for raw in (await self.r.hgetall(self.keys.workers)).values():
            try:
                n += now - float(json.loads(raw)["heartbeat"]) <= max_age
            except Exception:  # noqa: BLE001 - a foreign entry
                continue
        return n

    async def snapshot(self) -> dict:
        """For /metrics (service-wide): queue depth, claimed tasks, job counts by state, heartbeat age of each
        worker. Only reads: stale workers are removed by :meth:`forget_stale_workers`."""
        k = self.keys
        length = await self.r.xlen(k.tasks)
        try:
            pending = await self.r.xpending(k.tasks, GROUP)
        except ResponseError as exc:  # no consumer group yet (a Redis that came back empty): nothing claimed
            if "NOGROUP" not in str(exc):
                raise
            pending = {}
        npending = int(pending.get("pending", 0)) if isinstance(pending, dict) else 0
        stats = decode_hash(await self.r.hgetall(k.stats))
        return {"queue_depth": max(0, length - npending), "pending": npending, "jobs": _counts(stats),
                "worker_ages": _ages(decode_hash(await self.r.hgetall(k.workers)))}

    async def owner_counts(self, owner: str) -> dict[str, int]:
        """Job counts by state of one API key's jobs (what ``/metrics`` shows to a key that is not the
        operator's)."""
        return _counts(decode_hash(await self.r.hgetall(self.keys.owner_stats(owner))))

    async def forget_stale_workers(self, *, forget_after: float) -> list[str]:
        """Remove the heartbeat entries of workers silent for ``forget_after`` seconds (a worker that stops
        cleanly removes its own; one that was killed leaves it). Returns the names removed."""
        ages = _ages(decode_hash(await self.r.hgetall(self.keys.workers)))
        stale = [name for name, age in ages.items() if age > forget_after]
        if stale:
            await self.r.hdel(self.keys.workers, *stale)
        return stale


def _counts(stats: dict[str, str]) -> dict[str, int]:
    return {st: max(0, int(stats.get(st, 0) or 0)) for st in STATES}


def _ages(workers: dict[str, str]) -> dict[str, float]:
    """Seconds since each worker's last heartbeat (entries that are not our workers' are skipped)."""
    now = time.time()
    ages = {}
    for name, raw in workers.items():
        try:
            ages[name] = now - float(json.loads(raw)["heartbeat"])
        except Exception:  # noqa: BLE001 - a foreign entry: not a worker of ours
            continue
    return ages


# -------------------------------------------------------------------------------------- worker side

class WorkerStore(_Layout):
    """The worker's face of the store (blocking ``redis``; safe to share between the worker's threads)."""

    def __init__(self, redis, *, prefix: str, job_ttl: int):
        super().__init__(prefix, job_ttl)
        self.r = redis
        self._emit = redis.register_script(EMIT)
        self._start = redis.register_script(START)
        self._finish = redis.register_script(FINISH)

    def ensure_group(self) -> None:
        try:
            self.r.xgroup_create(self.keys.tasks, GROUP, id="0", mkstream=True)
        except RedisError as exc:
            if "BUSYGROUP" not in str(exc):
                raise

    # ----------------------------------------------------------------------------- reading tasks
    def next_task(self, consumer: str, *, block_ms: int = 1000) -> tuple[str, dict] | None:
        got = self.r.xreadgroup(GROUP, consumer, {self.keys.tasks: ">"}, count=1, block=block_ms)
        if got and got[0][1]:
            entry_id, fields = got[0][1][0]
            return decode(entry_id), decode_hash(fields)
        return None

    def reclaim_task(self, consumer: str, *, min_idle_ms: int) -> tuple[str, dict] | None:
        """Take over one task whose worker stopped refreshing its claim (XAUTOCLAIM)."""
        res = self.r.xautoclaim(self.keys.tasks, GROUP, consumer, min_idle_time=min_idle_ms, start_id="0-0",
                                count=1)
        for entry in res[1] if len(res) > 1 else []:
            if entry is None or entry[1] is None:  # deleted meanwhile (Redis 6.2 returns nil fields)
                try:
                    self.r.xack(self.keys.tasks, GROUP, entry[0])
                except Exception:  # noqa: BLE001
                    pass
                continue
            return decode(entry[0]), decode_hash(entry[1])
        return None

    def claim(self, consumer: str, entry_id: str) -> None:
        """Reset the task's idle time (XCLAIM ... JUSTID), so that it is not reclaimed while it runs."""
        self.r.xclaim(self.keys.tasks, GROUP, consumer, min_idle_time=0, message_ids=[entry_id], justid=True)

    def claim_owner(self, entry_id: str) -> str | None:
        """The consumer that holds the task now, or None when it is no longer pending."""
        pend = self.r.xpending_range(self.keys.tasks, GROUP, min=entry_id, max=entry_id, count=1)
        return decode(pend[0].get("consumer")) if pend else None

    def ack(self, entry_id: str) -> None:
        p = self.r.pipeline(transaction=True)
        p.xack(self.keys.tasks, GROUP, entry_id)
        p.xdel(self.keys.tasks, entry_id)
        p.execute()

    def requeue(self, entry_id: str, fields: dict, *, job_id: str | None = None, refund_attempt: bool = False):
        """Put the task back at the end of the queue (a retry, or a hand-back at shutdown with
        ``refund_attempt``, which does not count as an attempt)."""
        p = self.r.pipeline(transaction=True)
        if refund_attempt and job_id is not None:
            p.hincrby(self.keys.job(job_id), f"attempts:{fields.get('task')}", -1)
        p.xadd(self.keys.tasks, fields)
        p.xack(self.keys.tasks, GROUP, entry_id)
        p.xdel(self.keys.tasks, entry_id)
        p.execute()

    # ----------------------------------------------------------------------------------- jobs
    def job(self, job_id: str) -> dict[str, str]:
        return decode_hash(self.r.hgetall(self.keys.job(job_id)))

    def count_attempt(self, job_id: str, task: int) -> int:
        return int(self.r.hincrby(self.keys.job(job_id), f"attempts:{task}", 1))

    def start(self, job_id: str, worker: str) -> str:
        """Mark the job running (once); returns its status after the call, or 'missing'."""
        owner = self.r.hget(self.keys.job(job_id), "owner")
        return decode(self._start(keys=[self.keys.job(job_id), self.keys.stats, *self._owner_stats(owner)],
                                  args=[repr(time.time()), worker]))

    def record(self, job_id: str, **fields) -> None:
        """Write bookkeeping fields into the job hash (task owners, stop times, timings, last error)."""
        self.r.hset(self.keys.job(job_id), mapping=fields)

    def mark(self, job_id: str, name: str) -> str | None:
        """One field of the job hash (e.g. the high-water mark of a channel)."""
        return decode(self.r.hget(self.keys.job(job_id), name))

    def flags(self, job_id: str) -> str:
        """'active', 'ended' (finished or cancelled) or 'gone' (expired)."""
        cancel, ended = self.r.hmget(self.keys.job(job_id), ["cancel", "ended"])
        if cancel is None and ended is None and not self.r.exists(self.keys.job(job_id)):
            return "gone"
        return "ended" if b"1" in (cancel, ended) else "active"

    def has_ended(self, job_id: str) -> bool:
        return self.r.hget(self.keys.job(job_id), "ended") == b"1"

    def emit(self, job_id: str, events: list[tuple]) -> int:
        """Append events exactly once (see the module docstring); -1 when the job has ended, -2 gone."""
        return int(self._emit(**self._emit_call(job_id, events)))

    def finish(self, job_id: str, *, status: str, result: dict | None = None, error: dict | None = None) -> int:
        owner = self.r.hget(self.keys.job(job_id), "owner")
        return int(self._finish(**self._finish_call(job_id, status=status, owner=owner, result=result, error=error)))

    def fail(self, job_id: str, *, message: str, attempts: int, dead_letter: bool) -> None:
        self.finish(job_id, status="failed",
                    error={"message": message[:2000], "attempts": attempts, "dead_letter": dead_letter})
        if dead_letter:
            self.r.xadd(self.keys.deadletter, {"job": job_id, "error": message[:2000], "attempts": attempts,
                                               "at": repr(time.time())}, maxlen=10_000, approximate=True)

    def task_done(self, job_id: str, task: int) -> tuple[int, int]:
        """Record a finished task of a sweep; returns (tasks finished, tasks of the job)."""
        k = self.keys
        p = self.r.pipeline(transaction=True)
        p.sadd(k.done(job_id), task)
        p.expire(k.done(job_id), self.job_ttl)
        p.scard(k.done(job_id))
        p.hget(k.job(job_id), "num_tasks")
        _, _, finished, num_tasks = p.execute()
        return int(finished), int(num_tasks or 1)

    def points(self, job_id: str) -> list[dict]:
        """The sweep's points, by index."""
        raw = decode_hash(self.r.hgetall(self.keys.points(job_id)))
        return sorted((json.loads(v) for v in raw.values()), key=lambda p: p["index"])

    # ------------------------------------------------------------------------------- heartbeats
    def heartbeat(self, worker: str, info: dict[str, Any]) -> None:
        self.r.hset(self.keys.workers, worker, json.dumps(info))

    def forget_worker(self, worker: str) -> None:
        self.r.hdel(self.keys.workers, worker)
