"""Everything the engine raises on purpose, under one root.

::

    SyncpinError                 anything the engine raises on purpose (``field``, ``reason``)
    ├── InvalidInput             the input is refused: bad or too big (also a ValueError)
    │   └── FoldError            constant folding of a model's expression gave no kernel value (expressions)
    ├── ModelDiverged            the node model's trajectory or a tangent vector became non-finite (msf)
    ├── CompileFailed            the compiling child process failed (kernels.prepare)
    │   └── CompileTimeout       ... or ran past the caller's limit and was killed
    └── Cancelled                ``should_stop()`` returned true (simulate, sweep, trajectory)
        └── CompileCancelled     ... while a kernel compiled; the compiling child was killed

The branches keep bad input apart from algorithmic failure: an ``InvalidInput`` names what the caller must
change, a ``ModelDiverged`` says the model has no bounded trajectory to linearise about (eq. 10), a
``CompileFailed`` is the compiler's, and a ``Cancelled`` is the caller's own request. ``field`` is a dotted
path into the caller's request (``"network.edges[3]"``, ``"pattern.clusters"``) and ``reason`` a sentence
for a person, so that the service can answer naming the field (each branch is mapped to an HTTP answer
and a job error once: service/api/handlers.py and service/worker.py).
"""
from __future__ import annotations


class SyncpinError(Exception):
    """The root of the engine's own errors. ``field``: the dotted path of what the error is about (may be
    empty); ``reason``: a sentence for a person."""

    def __init__(self, field: str = "", reason: str = ""):
        super().__init__(f"{field}: {reason}" if field else reason)
        self.field = field
        self.reason = reason


class InvalidInput(SyncpinError, ValueError):
    """Input that the engine refuses, with the offending field and why (the service answers HTTP 422)."""


class ModelDiverged(SyncpinError):
    """The node model's trajectory (or a tangent vector) became non-finite: reported, never a crash. Not bad
    input as such (the expressions are valid); the model has no bounded trajectory for the MSF of eq. (10)."""


class CompileFailed(SyncpinError):
    """The compiling process failed. ``reason`` is for the user (no compiler internals); ``output`` is the
    tail of the child's stderr and ``returncode`` its exit status, for the operator's log."""

    def __init__(self, field: str, reason: str, *, output: str = "", returncode: int | None = None):
        super().__init__(field, reason)
        self.output = output
        self.returncode = returncode


class CompileTimeout(CompileFailed):
    """Compiling the kernel took longer than the caller's limit; the compiling process was killed."""


class Cancelled(SyncpinError):
    """Raised by simulate/sweep (and the trajectory thresholds) when ``should_stop()`` returned True."""


class CompileCancelled(Cancelled):
    """``kernels.prepare`` was asked to stop (``should_stop`` returned true); the compiling process was killed."""
