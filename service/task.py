"""The state of the task a worker is running, shared by the worker loop (``service.worker``), its heartbeat
thread and the task code (``service.jobs``), which import this module and not each other.

- :class:`Stop`: the task must stop now.
- :class:`Current`: the running task and its stop flag, set by the heartbeat thread (cancel, claim lost,
  job expired), by a shutdown signal or by the event writer, and polled by the simulation through
  ``should_stop``.
- :class:`EventWriter`: the task's batched, exactly-once event writer.
"""
from __future__ import annotations

import json
import threading
import time
from dataclasses import dataclass, field

from syncpin import wire

from service.responses import strict
from service.store import WorkerStore

#: Every event body is checked against its strict wire model before it is written, so that a mistyped key
#: fails the task (and its test) instead of reaching clients whose tolerant models would drop it.
EVENTS = {name: strict(model) for name, model in wire.EVENT_MODELS.items()}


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

    def request_stop(self, reason: str, *, lost: bool = False) -> None:
        """Ask the task to stop; the first reason given is kept."""
        self.stop = True
        self.lost = self.lost or lost
        self.reason = self.reason or reason


class EventWriter:
    """Buffers a task's events and writes them in batches through the store's EMIT (exactly once).

    A writer thread flushes the buffer every ``flush_every`` seconds, so the simulation (whose kernels
    release the GIL) never waits on Redis; ``flush()`` writes what is left and waits for it. One writer
    keeps the order of the events. A write that finds the job ended stops the task (``Stop``).
    """

    def __init__(self, store: WorkerStore, cur: Current, flush_every: float, batch: int = 256):
        self.store = store
        self.cur = cur
        self.job_id = cur.job_id
        self.flush_every = flush_every
        self.batch = batch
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
        EVENTS[event].model_validate(data)
        item = (channel, seq, event, json.dumps(data, allow_nan=False),
                "" if point_index is None else str(point_index), "" if progress is None else repr(progress))
        with self._lock:
            self.buf.append(item)
            full = len(self.buf) >= self.batch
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
            self._wake.wait(self.flush_every)
            self._wake.clear()
            try:
                self._write()
            except BaseException as exc:  # noqa: BLE001 - handed to the simulation thread
                self._error = exc
                self.cur.request_stop("ended" if isinstance(exc, Stop) else "error")
                return

    def _write(self) -> None:
        with self._write_lock:
            with self._lock:
                buf, self.buf = self.buf, []
            if not buf:
                return
            if self.store.emit(self.job_id, buf) < 0:  # the job ended (cancelled) or expired
                self.cur.request_stop("ended")
                raise Stop("the job has ended")
