"""A bounded pool of engine processes for the synchronous endpoints (analyses, MSFs, simulation plans).

CPU work never runs on the event loop. Each call takes an idle process, or waits for one.

Admission is by expected wait, not by count: the pool keeps, per endpoint, an exponentially weighted mean
of measured service times (the first calls of an endpoint assume ``prior``). A new call is admitted while
the work ahead of it, divided among the processes, fits ``budget`` seconds:

    wait = (sum over running calls of their expected remaining time + sum over waiting calls of their
            endpoint's mean) / size

where a running call's remaining time is its mean minus its elapsed time, or, once it has overrun its mean,
as long again as it has already run (an overrun says this call is not a typical one), and never beyond its
time limit. Otherwise the call is refused at once with that estimate (the route answers 503 with
``Retry-After``). ``queue`` caps the number of waiting calls whatever their estimate (memory).

A call that exceeds its time limit has its process killed and replaced, so a runaway computation cannot pin
a core after its client was told no; that is :class:`TimedOut` (a 504: the same request would run out of
time again).
"""
from __future__ import annotations

import asyncio
import itertools
import multiprocessing as mp
import signal
import threading
import traceback
from dataclasses import dataclass


class Saturated(Exception):
    """The pool cannot take the request now: the expected wait is over the budget, or the waiting line is full.
    ``retry_after``: seconds after which the backlog is expected to have drained."""

    def __init__(self, reason: str, retry_after: float):
        super().__init__(reason)
        self.reason = reason
        self.retry_after = retry_after


class TimedOut(Exception):
    """The computation itself ran out of its time limit: the same request would again (no retry helps)."""

    def __init__(self, limit: float, setting: str = ""):
        super().__init__(f"the computation exceeded the time limit of {limit:g} s"
                         + (f" ({setting})" if setting else ""))
        self.limit = limit
        self.setting = setting


@dataclass
class EngineError(Exception):
    """The engine raised one of its own errors (``engine.errors.SyncpinError``); ``branch`` names its class in
    engine.errors (``InvalidInput``, ``ModelDiverged``, ...), which service/api/handlers.py maps to an answer."""

    field: str
    reason: str
    branch: str = "InvalidInput"


class Unprocessable(Exception):
    """The body does not parse or breaks a limit: the 422 items, ready to send."""

    def __init__(self, items: list[dict]):
        super().__init__(items[0]["msg"] if items else "invalid")
        self.items = items


class Crashed(Exception):
    """The computation raised an unexpected error or its process died."""


def _child(conn, settings_json: str) -> None:
    # Ignore SIGINT: the parent decides when the pool stops (Ctrl-C in a terminal reaches the whole group).
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    from pydantic import ValidationError

    from service import bridge, errors, limits
    from service.settings import Settings

    settings = Settings.model_validate_json(settings_json)

    try:  # warm the imports so that the first request does not pay for them
        import engine.analysis  # noqa: F401
        import engine.msf  # noqa: F401
    except Exception:
        pass
    bridge.configure_kernels(settings)
    # The built-in models' MSF kernels, loaded in the background while requests are served (numba's
    # compiler lock keeps this and a request's own compile apart).
    threading.Thread(target=_warm, args=(settings,), name="warm-kernels", daemon=True).start()
    from engine.errors import SyncpinError

    try:
        conn.send(("ready",))
    except (EOFError, OSError):
        return
    while True:
        try:
            fn, body = conn.recv()
        except (EOFError, OSError):
            return
        try:
            out = ("ok", bridge.FUNCTIONS[fn](body, settings))
        except ValidationError as exc:  # the body itself: parsed here, not on the API's event loop
            out = ("unprocessable", errors.from_pydantic(exc.errors(include_input=False), root=("body",)))
        except limits.LimitExceeded as exc:
            out = ("unprocessable", [errors.item(exc.loc, exc.msg, "limit_exceeded")])
        except SyncpinError as exc:  # by its branch of engine.errors (FoldError is an InvalidInput)
            branch = next(c.__name__ for c in type(exc).__mro__ if c.__module__ == "engine.errors")
            out = ("invalid", exc.field, exc.reason, branch)
        except Exception as exc:  # noqa: BLE001 - reported to the caller, never a crash of the pool
            out = ("error", bridge.public_error(exc), traceback.format_exc(limit=5))
        try:
            conn.send(out)
        except (EOFError, OSError):
            return


def _warm(settings) -> None:
    from service import bridge

    try:
        bridge.warm_kernels(settings, parts=("msf",))
        from engine import laplacian

        laplacian.warm()  # the analysis's compiled Laplacian solver (large patterns)
    except Exception:  # noqa: BLE001 - warm-up is an optimisation; a request compiles what it needs
        traceback.print_exc()


class _Proc:
    #: seconds a new process may take to import the engine before it is used anyway
    READY_TIMEOUT = 60.0

    def __init__(self, ctx, settings_json: str):
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_child, args=(child, settings_json), daemon=True, name="syncpin-engine")
        self.process.start()
        child.close()
        # Wait for its imports: a replacement after a time-out must not spend the next request's time limit
        # on them.
        try:
            if self.conn.poll(self.READY_TIMEOUT):
                self.conn.recv()
        except (EOFError, OSError):
            pass  # it died at start: the first call finds out and replaces it

    def kill(self) -> None:
        try:
            self.process.kill()
        except Exception:
            pass
        self.process.join(timeout=5)
        self.conn.close()

    def call_blocking(self, fn: str, body):
        self.conn.send((fn, body))
        return self.conn.recv()


class EnginePool:
    def __init__(self, size: int, queue: int, settings_json: str = "{}", *, budget: float = 2.0,
                 prior: float = 0.05, smoothing: float = 0.2):
        self.size = size
        self.queue = queue
        self.budget = budget
        self.prior = prior
        self.smoothing = smoothing
        self.settings_json = settings_json
        self._ctx = mp.get_context("spawn")
        self._idle: asyncio.Queue[_Proc] | None = None
        self._procs: list[_Proc] = []
        self._mean: dict[str, float] = {}
        self._waiting: dict[int, str] = {}  # call id -> endpoint
        self._running: dict[int, tuple[str, float, float]] = {}  # call id -> (endpoint, start, deadline)
        self._ids = itertools.count()

    @property
    def busy(self) -> int:
        return len(self._running)

    async def start(self) -> None:
        self._idle = asyncio.Queue()
        loop = asyncio.get_running_loop()
        procs = await asyncio.gather(*[loop.run_in_executor(None, _Proc, self._ctx, self.settings_json)
                                       for _ in range(self.size)])
        for p in procs:
            self._procs.append(p)
            self._idle.put_nowait(p)

    def alive(self) -> bool:
        return bool(self._procs) and all(p.process.is_alive() or p.process.exitcode is None for p in self._procs)

    async def stop(self) -> None:
        for p in self._procs:
            p.kill()
        self._procs.clear()

    def _replace(self, proc: _Proc) -> _Proc:
        proc.kill()
        new = _Proc(self._ctx, self.settings_json)
        self._procs = [new if p is proc else p for p in self._procs]
        return new

    # ---------------------------------------------------------------------------------- admission
    def service_time(self, fn: str) -> float:
        """The measured mean service time of an endpoint (``prior`` until one call was measured)."""
        return self._mean.get(fn, self.prior)

    def _measured(self, fn: str, seconds: float) -> None:
        old = self._mean.get(fn)
        self._mean[fn] = seconds if old is None else old + self.smoothing * (seconds - old)

    def expected_wait(self, now: float | None = None) -> float:
        """Seconds a call arriving now is expected to wait for a process (see the module docstring)."""
        now = asyncio.get_running_loop().time() if now is None else now
        ahead = 0.0
        for fn, start, deadline in self._running.values():
            elapsed = now - start
            mean = self.service_time(fn)
            ahead += min(max(mean - elapsed, elapsed if elapsed > mean else 0.0), max(0.0, deadline - now))
        ahead += sum(self.service_time(fn) for fn in self._waiting.values())
        return ahead / max(1, self.size)

    def _admit(self) -> None:
        assert self._idle is not None, "pool not started"
        if not self._idle.empty():
            return
        if len(self._waiting) >= self.queue:
            raise Saturated(f"{len(self._waiting)} requests are already waiting for an engine process, the "
                            "limit of POOL_QUEUE", max(1.0, self.expected_wait()))
        wait = self.expected_wait()
        if wait > self.budget:
            raise Saturated(f"the expected wait for an engine process is {wait:.2g} s, over the admission "
                            f"budget of {self.budget:g} s (ADMISSION_BUDGET)", wait)

    # -------------------------------------------------------------------------------------- calls
    async def run(self, fn: str, body, timeout: float, *, setting: str = ""):
        """Run ``bridge.FUNCTIONS[fn](body)`` in a pool process within ``timeout`` seconds (waiting
        included); ``setting`` names the setting of that limit in the time-out's message."""
        self._admit()
        loop = asyncio.get_running_loop()
        deadline = loop.time() + timeout
        call = next(self._ids)
        self._waiting[call] = fn
        try:
            proc = await asyncio.wait_for(self._idle.get(), timeout)
        except asyncio.TimeoutError:
            raise Saturated(f"no engine process became free within the time limit of {timeout:g} s"
                            + (f" ({setting})" if setting else ""), self.expected_wait()) from None
        finally:
            del self._waiting[call]
        start = loop.time()
        self._running[call] = (fn, start, deadline)
        try:
            remaining = max(0.01, deadline - start)
            try:
                out = await asyncio.wait_for(loop.run_in_executor(None, proc.call_blocking, fn, body), remaining)
            except asyncio.TimeoutError:
                self._measured(fn, loop.time() - start)
                proc = await loop.run_in_executor(None, self._replace, proc)
                raise TimedOut(timeout, setting) from None
            except (EOFError, OSError, BrokenPipeError):
                proc = await loop.run_in_executor(None, self._replace, proc)
                raise Crashed("the engine process died") from None
            self._measured(fn, loop.time() - start)
        finally:
            del self._running[call]
            self._idle.put_nowait(proc)
        if out[0] == "ok":
            return out[1]
        if out[0] == "invalid":
            raise EngineError(out[1], out[2], out[3])
        if out[0] == "unprocessable":
            raise Unprocessable(out[1])
        raise Crashed(out[1])

