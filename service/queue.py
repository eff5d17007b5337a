"""The Redis layout of jobs, tasks and event streams, and the atomic transitions on it (Lua scripts).

Layout (``P`` is the key prefix, ``{id}`` a job id):

- ``P:tasks``: the jobs stream, read by the consumer group ``workers``; one entry per task
  (``job``, ``task``). A single run is one task; a sweep is one task per chunk of values, so that several
  workers share one job. Entries are acked (and deleted) only when the task is done.
- ``P:job:{id}``: the job hash (status, request, progress, result, error, attempts, cancel flag and the
  per-task high-water marks of emitted events), with a TTL.
- ``P:job:{id}:events``: the job's event stream; its entry ids are the SSE ids.
- ``P:job:{id}:points``: sweep points by index (the input of the final thresholds).
- ``P:job:{id}:done``: the set of finished task indices.
- ``P:stats``: job counts by state; ``P:workers``: worker heartbeats; ``P:deadletter``: given-up jobs.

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
import time
from dataclasses import dataclass

GROUP = "workers"
ACTIVE = ("queued", "running")
TERMINAL = ("succeeded", "failed", "cancelled")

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

# KEYS: job, stats.  ARGV: now, worker.  Returns the status after the call, or 'missing'.
START = """
if redis.call('EXISTS', KEYS[1]) == 0 then return 'missing' end
local status = redis.call('HGET', KEYS[1], 'status')
if redis.call('HGET', KEYS[1], 'ended') == '1' then return status end
if status == 'queued' then
  redis.call('HSET', KEYS[1], 'status', 'running', 'started_at', ARGV[1], 'updated_at', ARGV[1])
  redis.call('HINCRBY', KEYS[2], 'queued', -1)
  redis.call('HINCRBY', KEYS[2], 'running', 1)
  status = 'running'
end
redis.call('HSET', KEYS[1], 'worker', ARGV[2])
return status
"""

# KEYS: job, events, stats.  ARGV: status, now, ttl, result_json|'', error_json|'', cancel('1'|'').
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
if old == 'queued' or old == 'running' then redis.call('HINCRBY', KEYS[3], old, -1) end
redis.call('HINCRBY', KEYS[3], new, 1)
local ttl = tonumber(ARGV[3])
redis.call('EXPIRE', KEYS[1], ttl)
redis.call('EXPIRE', KEYS[2], ttl)
return 1
"""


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

    def job(self, job_id: str) -> str:
        return f"{self.prefix}:job:{job_id}"

    def events(self, job_id: str) -> str:
        return f"{self.prefix}:job:{job_id}:events"

    def points(self, job_id: str) -> str:
        return f"{self.prefix}:job:{job_id}:points"

    def done(self, job_id: str) -> str:
        return f"{self.prefix}:job:{job_id}:done"


def now() -> float:
    return time.time()


def decode(value) -> str | None:
    if value is None:
        return None
    return value.decode() if isinstance(value, (bytes, bytearray)) else str(value)


def decode_hash(raw: dict) -> dict[str, str]:
    return {decode(k): decode(v) for k, v in raw.items()}


def emit_args(ttl: int, events: list[tuple[str, int, str, str, str, str]]) -> list:
    """ARGV of the EMIT script for (channel, seq, event, data, point_index, progress) tuples."""
    args: list = [ttl, repr(now())]
    for ev in events:
        args.extend(ev)
    return args


def job_json(result=None, error=None) -> tuple[str, str]:
    return (json.dumps(result) if result is not None else "", json.dumps(error) if error is not None else "")


def sweep_chunks(num_values: int, chunk: int) -> list[tuple[int, int]]:
    """Value index ranges [lo, hi) of the tasks of a sweep."""
    return [(lo, min(lo + chunk, num_values)) for lo in range(0, num_values, chunk)]
