"""The worker: ``python -m service.worker`` (any number, on any machine reaching ``REDIS_URL``).

A worker reads tasks from the ``P:tasks`` stream through the consumer group ``workers`` and runs them with
``engine.simulate``; it acks a task only when it is done. While it runs one, a heartbeat thread keeps the
claim fresh (XCLAIM ... JUSTID resets the idle time), publishes the worker's heartbeat, and polls the job's
cancel flag every ``cancel_poll`` seconds so that a cancellation reaches the simulation (through
``should_stop``) within a second. Tasks whose worker died go idle and are taken over with XAUTOCLAIM after
``claim_timeout``; their events are deduplicated by the EMIT script (see ``service.store``), and a sweep task
resumes after its last emitted point. A task started more than ``max_attempts`` times, or one that keeps
raising, dead-letters its job (status ``failed`` with the error).

Redis going away is not the task's failure. Every command reconnects with backoff for ``redis_reconnect``
seconds (``service.store.connect``), which covers a restart of the embedded server: the task goes on. When
the store stays unreachable, or refuses writes (a full disk: MISCONF), the worker keeps the task, waits until
the store writes again, records the reason as the job's ``last_error`` and retries the task like any
failure: after ``max_attempts`` the job fails with that reason, and it is never left ``running``.
"""
from __future__ import annotations

import logging
import os
import signal
import socket
import threading
import time
import uuid

import redis
from redis.exceptions import AuthenticationError, RedisError, ResponseError

from service import jobs
from service.embedded import redacted
from service.settings import Settings, get_settings
from service.store import WorkerStore, connect, outage
from service.task import Current, Stop

log = logging.getLogger("syncpin.worker")


class Worker:
    def __init__(self, settings: Settings | None = None, redis_url: str | None = None, name: str | None = None):
        self.settings = settings or get_settings()
        url = redis_url or self.settings.redis_url
        if not url:
            raise SystemExit("REDIS_URL is not set: a standalone worker needs the service's Redis "
                             "(python -m service starts local workers itself)")
        self.url = url
        self.store = WorkerStore(connect(url, retry_seconds=self.settings.redis_reconnect,
                                         timeout=self.settings.redis_timeout),
                                 prefix=self.settings.key_prefix, job_ttl=self.settings.job_ttl)
        self.name = name or f"{socket.gethostname()}-{os.getpid()}-{uuid.uuid4().hex[:6]}"
        self.stopping = threading.Event()
        self.current: Current | None = None
        self._lock = threading.Lock()

    # ----------------------------------------------------------------------------------- lifecycle
    def request_stop(self, *_args) -> None:
        self.stopping.set()
        cur = self.current
        if cur is not None:
            cur.stop, cur.reason = True, "shutdown"

    def run(self) -> None:
        from service import bridge

        bridge.configure_kernels(self.settings)
        threading.Thread(target=self._warm_kernels, name="warm-kernels", daemon=True).start()
        if not self._wait_for_redis():
            return
        hb = threading.Thread(target=self._heartbeat_loop, name="heartbeat", daemon=True)
        hb.start()
        log.info("worker %s started", self.name)
        last_autoclaim = 0.0
        while not self.stopping.is_set():
            try:
                entry = None
                if time.monotonic() - last_autoclaim >= self.settings.claim_timeout / 2:
                    last_autoclaim = time.monotonic()
                    entry = self.store.reclaim_task(self.name, min_idle_ms=int(self.settings.claim_timeout * 1000))
                    if entry is not None:
                        log.info("worker %s reclaimed task %s", self.name, entry[0])
                if entry is None:
                    entry = self.store.next_task(self.name, block_ms=1000)
                if entry is not None:
                    self.process(*entry)
            except ResponseError as exc:
                if "NOGROUP" in str(exc):  # a Redis that came back empty (REDIS_URL without persistence)
                    log.warning("the consumer group is gone; creating it again")
                    if not self._ignore_outage(self.store.ensure_group):
                        time.sleep(1.0)
                else:
                    log.warning("redis error: %s; retrying", outage(exc) or exc)
                    time.sleep(1.0)
            except RedisError as exc:
                log.warning("redis error: %s; retrying", outage(exc) or exc)
                time.sleep(1.0)
        self._ignore_outage(self.store.forget_worker, self.name)  # a clean stop leaves no stale entry behind
        log.info("worker %s stopped", self.name)

    def _wait_for_redis(self) -> bool:
        """Create the consumer group, waiting (with backoff) for a Redis on another host or in another
        container that is not up yet. Refused credentials are a configuration error: exit with one line."""
        delay = 0.5
        while not self.stopping.is_set():
            try:
                self.store.ensure_group()
                return True
            except AuthenticationError as exc:
                raise SystemExit(f"REDIS_URL={redacted(self.url)}: Redis refused the password ({exc})") from None
            except RedisError as exc:
                log.warning("Redis at %s is not reachable (%s); retrying in %.1f s", redacted(self.url), exc, delay)
                self.stopping.wait(delay)
                delay = min(2 * delay, 10.0)
        return False

    @staticmethod
    def _ignore_outage(call, *args) -> bool:
        """Call ``call(*args)``; a Redis error is logged, not raised. True when the call succeeded."""
        try:
            call(*args)
            return True
        except RedisError as exc:
            log.warning("redis error: %s", outage(exc) or exc)
            return False

    def _await_store(self, job_id: str, reason: str) -> bool:
        """Wait until the store takes writes again (it is down, or refuses them: a full disk), then record
        ``reason`` as the job's last error. False when the worker is stopping first (the task stays pending,
        to be reclaimed)."""
        delay, said = 0.1, 0.0
        while not self.stopping.is_set():
            try:
                self.store.record(job_id, last_error=reason[:2000])
                return True
            except RedisError as exc:
                if time.monotonic() - said > 30:
                    said = time.monotonic()
                    log.warning("job %s waits for the job store: %s", job_id, outage(exc) or exc)
            self.stopping.wait(delay)
            delay = min(2.0, delay * 2)
        return False

    def _warm_kernels(self) -> None:
        """The built-in models' network (and MSF, for predictions) kernels, compiled once per kernel
        directory and loaded here while tasks are already being taken."""
        from engine.kernels import CompileCancelled
        from service import bridge

        try:
            n = bridge.warm_kernels(self.settings, parts=("net", "msf"), should_stop=self.stopping.is_set)
            log.info("worker %s: %d built-in kernels ready", self.name, n)
        except CompileCancelled:
            pass
        except Exception:  # noqa: BLE001 - warm-up is an optimisation; a task compiles what it needs
            log.exception("warming the built-in kernels failed")

    # ----------------------------------------------------------------------------------- heartbeat
    def _publish_heartbeat(self, store: WorkerStore) -> None:
        cur = self.current
        store.heartbeat(self.name, {"heartbeat": time.time(), "pid": os.getpid(), "host": socket.gethostname(),
                                    "job": cur.job_id if cur else "", "task": cur.task if cur else None})
        path = os.environ.get("HEARTBEAT_FILE")
        if path:  # for the container HEALTHCHECK (service.healthcheck)
            try:
                with open(path, "a"):
                    os.utime(path)
            except OSError:
                pass

    def _heartbeat_loop(self) -> None:
        last_beat = 0.0
        # Its own client on the same connection pool: a blocking XREADGROUP of the main loop never delays it.
        store = WorkerStore(redis.Redis(connection_pool=self.store.r.connection_pool),
                            prefix=self.settings.key_prefix, job_ttl=self.settings.job_ttl)
        while not (self.stopping.is_set() and self.current is None):
            try:
                cur = self.current
                if cur is not None and not cur.stop:
                    flags = store.flags(cur.job_id)
                    if flags == "gone":
                        cur.stop, cur.reason = True, "expired"
                    elif flags == "ended":
                        cur.stop, cur.reason = True, "ended"
                if time.monotonic() - last_beat >= self.settings.heartbeat_interval:
                    last_beat = time.monotonic()
                    if not self.stopping.is_set():  # the final stop removes the entry; do not re-add it
                        self._publish_heartbeat(store)
                    if cur is not None:
                        self._refresh_claim(store, cur)
            except RedisError as exc:
                log.warning("heartbeat: %s", exc)
            time.sleep(self.settings.cancel_poll)

    def _refresh_claim(self, store: WorkerStore, cur: Current) -> None:
        owner = store.claim_owner(cur.entry_id)
        if owner is None:
            return
        if owner != self.name:  # someone reclaimed it: we were considered dead; let them have it
            cur.stop, cur.lost, cur.reason = True, True, "lost"
            return
        store.claim(self.name, cur.entry_id)

    # ------------------------------------------------------------------------------------- a task
    def process(self, entry_id: str, fields: dict) -> None:
        store = self.store
        job_id, task = fields.get("job", ""), int(fields.get("task", 0))
        h = store.job(job_id)
        if not h or h.get("ended") == "1":
            store.ack(entry_id)
            return
        attempts = store.count_attempt(job_id, task)
        if attempts > self.settings.max_attempts:
            last = h.get("last_error") or "the worker running it stopped responding"
            store.fail(job_id, message=f"gave up after {attempts - 1} attempts: {last}", attempts=attempts - 1,
                       dead_letter=True)
            store.ack(entry_id)
            return
        if store.start(job_id, self.name) != "running":
            store.ack(entry_id)
            return
        cur = Current(job_id, entry_id, task)
        with self._lock:
            self.current = cur
        try:
            store.claim(self.name, entry_id)
            store.record(job_id, **{f"task_worker:{task}": self.name})
            jobs.run_task(store, self.settings, cur, h, fields)
        except Stop:
            # When the simulation actually stopped, for operators and for the cancellation test (< 1 s).
            if cur.reason != "expired":
                store.record(job_id, **{f"stopped_at:{task}": repr(time.time()), f"stop_reason:{task}": cur.reason})
            if cur.lost:
                return  # another worker owns the task now
            if cur.reason == "shutdown" and not store.has_ended(job_id):
                store.requeue(entry_id, fields, job_id=job_id, refund_attempt=True)
                return
            store.ack(entry_id)
            return
        except Exception as exc:  # noqa: BLE001
            from engine.errors import CompileFailed, InvalidInput, ModelDiverged

            if cur.lost:
                return
            if cur.reason == "shutdown" and not store.has_ended(job_id):
                store.requeue(entry_id, fields, job_id=job_id, refund_attempt=True)
                return
            # The request's own (engine.errors; Cancelled ends as Stop in jobs.run_task): a retry fails again.
            if isinstance(exc, (InvalidInput, ModelDiverged, CompileFailed)):
                store.fail(job_id, message=f"{exc.field}: {exc.reason}", attempts=attempts, dead_letter=False)
                store.ack(entry_id)
                return
            down = outage(exc)
            if down is not None:  # the store failed under the task, not the task itself
                message = f"the job store failed under the task: {down}"
                log.warning("task %s/%s stopped (attempt %d): %s", job_id, task, attempts, message)
                if not self._await_store(job_id, message) or store.claim_owner(entry_id) != self.name:
                    return  # stopping, or reclaimed meanwhile: the task is pending or someone else's
            else:
                from service.bridge import public_error

                message = public_error(exc)
                log.exception("task %s/%s failed (attempt %d)", job_id, task, attempts)
                store.record(job_id, last_error=message[:2000])
            if attempts >= self.settings.max_attempts:
                store.fail(job_id, message=message, attempts=attempts, dead_letter=True)
                store.ack(entry_id)
            else:
                store.requeue(entry_id, fields)
            return
        finally:
            with self._lock:
                self.current = None
        store.ack(entry_id)


def main(argv: list[str] | None = None) -> None:
    logging.basicConfig(level=os.environ.get("LOG_LEVEL", "INFO").upper(),
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    worker = Worker()
    signal.signal(signal.SIGTERM, worker.request_stop)
    signal.signal(signal.SIGINT, worker.request_stop)
    worker.run()


if __name__ == "__main__":
    main()
