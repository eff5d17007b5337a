"""A bounded pool of engine processes for the synchronous endpoints (analyses, MSFs).

CPU work never runs on the event loop. Each call takes an idle process; when every process is busy and
``queue`` calls are already waiting, the call is refused at once (the route answers 503 with
``Retry-After``). A call that exceeds its time limit has its process killed and replaced, so a runaway
computation cannot pin a core after its client was told no.
"""
from __future__ import annotations

import asyncio
import multiprocessing as mp
import os
import signal
import threading
import traceback
from dataclasses import dataclass


class Saturated(Exception):
    """Every process is busy and the waiting line is full."""


class TimedOut(Exception):
    def __init__(self, limit: float):
        super().__init__(f"the computation exceeded the time limit of {limit:g} s")
        self.limit = limit


@dataclass
class EngineError(Exception):
    """The engine refused the input (``engine.errors.InvalidInput``)."""

    field: str
    reason: str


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
    from engine.errors import InvalidInput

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
        except InvalidInput as exc:
            out = ("invalid", exc.field, exc.reason)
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
    except Exception:  # noqa: BLE001 - warm-up is an optimisation; a request compiles what it needs
        traceback.print_exc()


class _Proc:
    def __init__(self, ctx, settings_json: str):
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_child, args=(child, settings_json), daemon=True, name="syncpin-engine")
        self.process.start()
        child.close()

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
    def __init__(self, size: int, queue: int, settings_json: str = "{}"):
        self.size = size
        self.queue = queue
        self.settings_json = settings_json
        self._ctx = mp.get_context("spawn")
        self._idle: asyncio.Queue[_Proc] | None = None
        self._procs: list[_Proc] = []
        self._waiting = 0
        self.busy = 0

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

    async def run(self, fn: str, body, timeout: float):
        assert self._idle is not None, "pool not started"
        if self._idle.empty() and self._waiting >= self.queue:
            raise Saturated()
        loop = asyncio.get_running_loop()
        deadline = loop.time() + timeout
        self._waiting += 1
        try:
            proc = await asyncio.wait_for(self._idle.get(), timeout)
        except asyncio.TimeoutError:
            raise Saturated() from None
        finally:
            self._waiting -= 1
        self.busy += 1
        try:
            remaining = max(0.01, deadline - loop.time())
            try:
                out = await asyncio.wait_for(loop.run_in_executor(None, proc.call_blocking, fn, body), remaining)
            except asyncio.TimeoutError:
                proc = await loop.run_in_executor(None, self._replace, proc)
                raise TimedOut(timeout) from None
            except (EOFError, OSError, BrokenPipeError):
                proc = await loop.run_in_executor(None, self._replace, proc)
                raise Crashed("the engine process died") from None
        finally:
            self.busy -= 1
            self._idle.put_nowait(proc)
        if out[0] == "ok":
            return out[1]
        if out[0] == "invalid":
            raise EngineError(out[1], out[2])
        if out[0] == "unprocessable":
            raise Unprocessable(out[1])
        raise Crashed(out[1])


def default_size() -> int:
    return max(1, os.cpu_count() or 1)
