"""The worker: ``python -m service.worker`` (any number, on any machine reaching ``REDIS_URL``).

A worker reads tasks from the ``P:tasks`` stream through the consumer group ``workers`` and runs them with
``engine.simulate``; it acks a task only when it is done. While it runs one, a heartbeat thread keeps the
claim fresh (XCLAIM ... JUSTID resets the idle time), publishes the worker's heartbeat, and polls the job's
cancel flag every ``cancel_poll`` seconds so that a cancellation reaches the simulation (through
``should_stop``) within a second. Tasks whose worker died go idle and are taken over with XAUTOCLAIM after
``claim_timeout``; their events are deduplicated by the EMIT script (see ``service.queue``), and a sweep task
resumes after its last emitted point. A task started more than ``max_attempts`` times, or one that keeps
raising, dead-letters its job (status ``failed`` with the error).
"""
from __future__ import annotations

import json
import logging
import os
import signal
import socket
import threading
import time
import uuid
from dataclasses import dataclass, field

import redis
from redis.exceptions import RedisError

from service import queue
from service.settings import Settings, get_settings

log = logging.getLogger("syncpin.worker")


class Stop(Exception):
    """The task must stop now (cancelled, job ended, claim lost, or worker shutting down)."""


@dataclass
class Current:
    job_id: str
    entry_id: str
    task: int
    stop: bool = False
    lost: bool = False
    reason: str = ""
    started: float = field(default_factory=time.time)


class Emitter:
    """Buffers a task's events and writes them in batches through the EMIT script (exactly once).

    A writer thread flushes the buffer every ``sample_flush`` seconds, so the simulation (whose kernels
    release the GIL) never waits on Redis; ``flush()`` writes what is left and waits for it. One writer
    keeps the order of the events. A write that finds the job ended stops the task (``Stop``).
    """

    def __init__(self, worker: "Worker", job_id: str):
        self.w = worker
        self.job_id = job_id
        self.buf: list[tuple] = []
        self.spent = 0.0  # seconds the simulation thread spent on events (serialising, final flush)
        self._lock = threading.Lock()
        self._write_lock = threading.Lock()
        self._wake = threading.Event()
        self._closed = False
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._writer, name="emitter", daemon=True)
        self._thread.start()

    def add(self, channel: str, seq: int, event: str, data: dict, point_index: int | None = None,
            progress: float | None = None) -> None:
        t0 = time.perf_counter()
        self._raise_pending()
        item = (channel, seq, event, json.dumps(data, allow_nan=False),
                "" if point_index is None else str(point_index), "" if progress is None else repr(progress))
        with self._lock:
            self.buf.append(item)
            full = len(self.buf) >= 256
        if full:
            self._wake.set()
        self.spent += time.perf_counter() - t0

    def flush(self) -> None:
        """Write everything buffered, now, and stop the writer."""
        t0 = time.perf_counter()
        try:
            self._closed = True
            self._wake.set()
            self._thread.join()
            self._write()
            self._raise_pending()
        finally:
            self.spent += time.perf_counter() - t0

    def close(self) -> None:
        """Stop the writer without writing (after a failure or a stop; written events stay written)."""
        self._closed = True
        self._wake.set()
        self._thread.join(timeout=10)

    def pending_error(self) -> BaseException | None:
        return self._error

    def _raise_pending(self) -> None:
        if self._error is not None:
            err, self._error = self._error, None
            raise err

    def _writer(self) -> None:
        while not self._closed:
            self._wake.wait(self.w.settings.sample_flush)
            self._wake.clear()
            try:
                self._write()
            except BaseException as exc:  # noqa: BLE001 - handed to the simulation thread
                self._error = exc
                cur = self.w.current
                if cur is not None and cur.job_id == self.job_id:
                    cur.stop = True
                    cur.reason = cur.reason or ("ended" if isinstance(exc, Stop) else "error")
                return

    def _write(self) -> None:
        with self._write_lock:
            with self._lock:
                buf, self.buf = self.buf, []
            if not buf:
                return
            k = self.w.keys
            n = self.w.emit(keys=[k.job(self.job_id), k.events(self.job_id), k.points(self.job_id)],
                            args=queue.emit_args(self.w.settings.job_ttl, buf))
            if int(n) < 0:  # the job ended (cancelled) or expired: nothing more may be written
                cur = self.w.current
                if cur is not None and cur.job_id == self.job_id:
                    cur.stop, cur.reason = True, "ended"
                raise Stop("the job has ended")


class Worker:
    def __init__(self, settings: Settings | None = None, redis_url: str | None = None, name: str | None = None):
        self.settings = settings or get_settings()
        url = redis_url or self.settings.redis_url
        if not url:
            raise SystemExit("REDIS_URL is not set: a standalone worker needs the service's Redis "
                             "(python -m service starts local workers itself)")
        self.r = redis.Redis.from_url(url, decode_responses=False, health_check_interval=30)
        self.keys = queue.Keys(self.settings.key_prefix)
        self.emit = self.r.register_script(queue.EMIT)
        self.start_script = self.r.register_script(queue.START)
        self.finish = self.r.register_script(queue.FINISH)
        self.name = name or f"{socket.gethostname()}-{os.getpid()}-{uuid.uuid4().hex[:6]}"
        self.stopping = threading.Event()
        self.current: Current | None = None
        self._lock = threading.Lock()

    # ----------------------------------------------------------------------------------- lifecycle
    def ensure_group(self) -> None:
        try:
            self.r.xgroup_create(self.keys.tasks, queue.GROUP, id="0", mkstream=True)
        except RedisError as exc:
            if "BUSYGROUP" not in str(exc):
                raise

    def request_stop(self, *_args) -> None:
        self.stopping.set()
        cur = self.current
        if cur is not None:
            cur.stop, cur.reason = True, "shutdown"

    def run(self) -> None:
        self.ensure_group()
        hb = threading.Thread(target=self._heartbeat_loop, name="heartbeat", daemon=True)
        hb.start()
        log.info("worker %s started", self.name)
        last_autoclaim = 0.0
        while not self.stopping.is_set():
            try:
                entry = None
                if time.monotonic() - last_autoclaim >= self.settings.claim_timeout / 2:
                    last_autoclaim = time.monotonic()
                    entry = self._autoclaim()
                if entry is None:
                    got = self.r.xreadgroup(queue.GROUP, self.name, {self.keys.tasks: ">"}, count=1, block=1000)
                    if got:
                        entries = got[0][1]
                        if entries:
                            entry = entries[0]
                if entry is not None:
                    self.process(queue.decode(entry[0]), queue.decode_hash(entry[1]))
            except RedisError as exc:
                log.warning("redis error: %s; retrying", exc)
                time.sleep(1.0)
        self._publish_heartbeat(final=True)
        log.info("worker %s stopped", self.name)

    def _autoclaim(self):
        """Take over one task whose worker stopped refreshing its claim (XAUTOCLAIM)."""
        res = self.r.xautoclaim(self.keys.tasks, queue.GROUP, self.name,
                                min_idle_time=int(self.settings.claim_timeout * 1000), start_id="0-0", count=1)
        entries = res[1] if len(res) > 1 else []
        for entry in entries:
            if entry is None or entry[1] is None:  # deleted meanwhile (Redis 6.2 returns nil fields)
                try:
                    self.r.xack(self.keys.tasks, queue.GROUP, entry[0])
                except Exception:  # noqa: BLE001
                    pass
                continue
            log.info("worker %s reclaimed task %s", self.name, queue.decode(entry[0]))
            return entry
        return None

    # ----------------------------------------------------------------------------------- heartbeat
    def _publish_heartbeat(self, final: bool = False) -> None:
        if final:  # a clean stop leaves no stale entry behind
            self.r.hdel(self.keys.workers, self.name)
            return
        cur = self.current
        info = {"heartbeat": time.time(), "pid": os.getpid(), "host": socket.gethostname(),
                "job": cur.job_id if cur else "", "task": cur.task if cur else None}
        self.r.hset(self.keys.workers, self.name, json.dumps(info))
        path = os.environ.get("HEARTBEAT_FILE")
        if path:  # for the container HEALTHCHECK (service.healthcheck)
            try:
                with open(path, "a"):
                    os.utime(path)
            except OSError:
                pass

    def _heartbeat_loop(self) -> None:
        last_beat = 0.0
        r = redis.Redis(connection_pool=self.r.connection_pool)
        while not (self.stopping.is_set() and self.current is None):
            try:
                cur = self.current
                if cur is not None and not cur.stop:
                    h = r.hmget(self.keys.job(cur.job_id), ["cancel", "ended"])
                    if h[0] is None and h[1] is None and not r.exists(self.keys.job(cur.job_id)):
                        cur.stop, cur.reason = True, "expired"
                    elif h[0] == b"1" or h[1] == b"1":
                        cur.stop, cur.reason = True, "ended"
                if time.monotonic() - last_beat >= self.settings.heartbeat_interval:
                    last_beat = time.monotonic()
                    if not self.stopping.is_set():  # the final stop removes the entry; do not re-add it
                        self._publish_heartbeat()
                    if cur is not None:
                        self._refresh_claim(r, cur)
            except RedisError as exc:
                log.warning("heartbeat: %s", exc)
            time.sleep(self.settings.cancel_poll)

    def _refresh_claim(self, r, cur: Current) -> None:
        pend = r.xpending_range(self.keys.tasks, queue.GROUP, min=cur.entry_id, max=cur.entry_id, count=1)
        if not pend:
            return
        owner = queue.decode(pend[0].get("consumer"))
        if owner != self.name:  # someone reclaimed it: we were considered dead; let them have it
            cur.stop, cur.lost, cur.reason = True, True, "lost"
            return
        r.xclaim(self.keys.tasks, queue.GROUP, self.name, min_idle_time=0, message_ids=[cur.entry_id], justid=True)

    # ------------------------------------------------------------------------------------- a task
    def ack(self, entry_id: str) -> None:
        p = self.r.pipeline(transaction=True)
        p.xack(self.keys.tasks, queue.GROUP, entry_id)
        p.xdel(self.keys.tasks, entry_id)
        p.execute()

    def release(self, entry_id: str, job_id: str, fields: dict) -> None:
        """Hand a task back at shutdown: re-queue it now instead of waiting for its claim to expire."""
        p = self.r.pipeline(transaction=True)
        p.hincrby(self.keys.job(job_id), f"attempts:{fields.get('task')}", -1)
        p.xadd(self.keys.tasks, fields)
        p.xack(self.keys.tasks, queue.GROUP, entry_id)
        p.xdel(self.keys.tasks, entry_id)
        p.execute()

    def fail(self, job_id: str, message: str, attempts: int, dead_letter: bool) -> None:
        err = {"message": message[:2000], "attempts": attempts, "dead_letter": dead_letter}
        k = self.keys
        self.finish(keys=[k.job(job_id), k.events(job_id), k.stats],
                    args=["failed", repr(time.time()), self.settings.job_ttl, "", json.dumps(err), ""])
        if dead_letter:
            self.r.xadd(k.deadletter, {"job": job_id, "error": message[:2000], "attempts": attempts,
                                       "at": repr(time.time())}, maxlen=10_000, approximate=True)

    def process(self, entry_id: str, fields: dict) -> None:
        from service import jobs

        job_id, task = fields.get("job", ""), int(fields.get("task", 0))
        k = self.keys
        h = queue.decode_hash(self.r.hgetall(k.job(job_id)))
        if not h or h.get("ended") == "1":
            self.ack(entry_id)
            return
        attempts = int(self.r.hincrby(k.job(job_id), f"attempts:{task}", 1))
        if attempts > self.settings.max_attempts:
            last = h.get("last_error") or "the worker running it stopped responding"
            self.fail(job_id, f"gave up after {attempts - 1} attempts: {last}", attempts - 1, dead_letter=True)
            self.ack(entry_id)
            return
        status = queue.decode(self.start_script(keys=[k.job(job_id), k.stats], args=[repr(time.time()), self.name]))
        if status != "running":
            self.ack(entry_id)
            return
        cur = Current(job_id, entry_id, task)
        with self._lock:
            self.current = cur
        try:
            self.r.xclaim(k.tasks, queue.GROUP, self.name, min_idle_time=0, message_ids=[entry_id], justid=True)
            self.r.hset(k.job(job_id), f"task_worker:{task}", self.name)
            jobs.run_task(self, cur, h, fields)
        except Stop:
            # When the simulation actually stopped, for operators and for the cancellation test (< 1 s).
            if cur.reason != "expired":
                self.r.hset(k.job(job_id), mapping={f"stopped_at:{task}": repr(time.time()),
                                                    f"stop_reason:{task}": cur.reason})
            if cur.lost:
                return  # another worker owns the task now
            if cur.reason == "shutdown" and not self._ended(job_id):
                self.release(entry_id, job_id, fields)
                return
            self.ack(entry_id)
            return
        except Exception as exc:  # noqa: BLE001
            from engine.errors import InvalidInput

            if cur.lost:
                return
            if cur.reason == "shutdown" and not self._ended(job_id):
                self.release(entry_id, job_id, fields)
                return
            if isinstance(exc, InvalidInput):
                self.fail(job_id, f"{exc.field}: {exc.reason}", attempts, dead_letter=False)
                self.ack(entry_id)
                return
            message = f"{type(exc).__name__}: {exc}"
            log.exception("task %s/%s failed (attempt %d)", job_id, task, attempts)
            self.r.hset(k.job(job_id), "last_error", message[:2000])
            if attempts >= self.settings.max_attempts:
                self.fail(job_id, message, attempts, dead_letter=True)
                self.ack(entry_id)
            else:
                p = self.r.pipeline(transaction=True)
                p.xadd(k.tasks, fields)
                p.xack(k.tasks, queue.GROUP, entry_id)
                p.xdel(k.tasks, entry_id)
                p.execute()
            return
        finally:
            with self._lock:
                self.current = None
        self.ack(entry_id)

    def _ended(self, job_id: str) -> bool:
        return self.r.hget(self.keys.job(job_id), "ended") == b"1"


def main(argv: list[str] | None = None) -> None:
    logging.basicConfig(level=os.environ.get("LOG_LEVEL", "INFO").upper(),
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    worker = Worker()
    signal.signal(signal.SIGTERM, worker.request_stop)
    signal.signal(signal.SIGINT, worker.request_stop)
    worker.run()


if __name__ == "__main__":
    # Run the canonical module, not this __main__ copy, so that jobs.py and the worker share one Stop class.
    from service.worker import main as _main

    _main()
