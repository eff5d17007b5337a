"""Compiled kernels: the tangent-space integration of eq. (10) and the RK4 step of eqs. (3)-(4).

For each (node model structure, coupling Gamma) pair this module writes one Python source file into a
cache directory and imports it; the functions in it are numba ``@njit(cache=True)``, so a new process
loads the machine code from numba's on-disk cache instead of compiling again.

How a kernel file is made (read :data:`MSF_DRIVER` and :data:`NETWORK_DRIVER` first):

- The drivers (time stepping, lane loops, renormalisation, error sampling) are literal template text,
  the same for every model. They call a few *point functions* by name.
- Only the point functions are generated per model, from the *validated* expression trees of
  ``engine.expressions`` (see the note there): ``f(x, p)`` (the right-hand side F),
  ``tangent(x, v, sg, p)`` (DF(x) v - sg Gamma v, eq. 10), ``jv`` and ``gv`` (DF v and Gamma v, for maps),
  and the neighbour sums of the network, which depend on which columns of Gamma are non-zero. Their
  bodies are straight-line code with every common subexpression computed once
  (:func:`engine.expressions.emit_program`), so the code grows with the expression DAG, not with its
  textual expansion; Gamma's entries are float literals, so zero entries cost nothing.
- A Runge-Kutta method is data: a :class:`Tableau`. :func:`rk_step` turns a tableau into the stage
  lines of one step, used for the base trajectory and for the tangent vectors alike (the drivers'
  ``{base_step}``/``{tangent_step}`` holes), and the network driver's low-storage stage loop.
- Indentation comes from :class:`Emitter`.

State and tangent vectors are tuples inside the kernels (``x = (x0, x1, x2)``): numba keeps them in
registers, and the tuple helpers (``axpy``, ``lane``...) are emitted for the model's dimension only.
Parameter values stay runtime arguments: changing them never recompiles.

Layouts (chosen so that the innermost loop runs over independent lanes and vectorises):
- MSF: base state ``s[DIM]``, tangent vectors ``V[DIM, L]`` for L values of sigma (structure of arrays).
- network: ``X[n, DIM, L]`` for n = N nodes + M controllers and L lanes (sweep values of eta or epsilon).

Cache: ``$SYNCPIN_KERNEL_DIR`` or ``~/.cache/syncpin/kernels``. The file name is a hash of this module's
and ``engine.expressions``' source, the model structure and Gamma, so editing the generator invalidates
old kernels. The cache is bounded (:func:`configure`): at most ``memory`` kernel modules stay imported in
one process (about 2 MB of RSS each, both parts loaded) and at most ``disk`` kernels stay on disk (source
and numba's machine code, about 0.4 MB each with both parts); both evict the least recently used. :func:`prepare` compiles a kernel in a separate process that a caller can
kill (time limit, cancellation): numba's compiler holds the GIL and cannot be interrupted in-process.
"""

from __future__ import annotations

import contextlib
import hashlib
import math
import importlib.util
import os
import re
import subprocess
import sys
import tempfile
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from engine import _validate as check
from engine import expressions as ex
from engine.errors import CompileCancelled, CompileFailed, CompileTimeout, InvalidInput  # noqa: F401 (re-exported)

# The network kernel: no fast-math at all. With FMA contraction LLVM fuses differently in the vectorised
# lane loop and in its scalar remainder (and in alignment peeling), so a lane's chaotic trajectory would
# depend on how many lanes share the kernel call; without it every lane is bitwise the same computation as
# a single run (the service splits sweeps into chunks and relies on this). 'nnan'/'ninf' would also delete
# the divergence checks. Measured cost of giving up contraction: ~5% on the network kernel.
FASTMATH = False
# The MSF kernel: every fast-math flag except 'nnan'/'ninf' (with them LLVM may assume away the
# non-finite values that signal divergence; engine.msf re-checks after each call all the same). Its lanes
# are tangent vectors of one shared base trajectory, which is scalar code and the same for any grid; a
# lane's vector only sees last-bit differences between the vector body and the remainder loop, which a
# linear equation does not amplify in direction (measured: Lambda differs by at most 4e-16 relative between
# a sigma alone and inside an 81-lane grid; docs/benchmarks-dynamics.md). Worth ~1.6x on the MSF curve.
MSF_FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}


def _fm(flags) -> str:
    """Source text of a fastmath argument, in a fixed order (the kernel file must not depend on set order)."""
    return repr(flags) if isinstance(flags, bool) else "{" + ", ".join(repr(f) for f in sorted(flags)) + "}"


# Characters of the generated point functions above which a model is refused (InvalidInput on
# ``model.rhs``): numba's compile time grows faster than linearly with straight-line code. The built-in
# models need 1-3 KB; the service passes its own limit (Settings.max_kernel_source).
MAX_SOURCE_CHARS = 60_000

_LOCK = threading.Lock()
_LOADED: "OrderedDict[str, object]" = OrderedDict()
_LIMITS = {"memory": 64, "disk": 256, "max_source": MAX_SOURCE_CHARS}  # see configure()
# the generator is this module and the expression emitter: editing either invalidates old kernel files
_SELF_HASH = hashlib.sha256(Path(__file__).read_bytes() + Path(ex.__file__).read_bytes()).hexdigest()[:16]


def configure(*, memory: int | None = None, disk: int | None = None, max_source: int | None = None) -> None:
    """Process-wide limits (the service passes its settings at process start): at most ``memory``
    imported kernel modules per process and ``disk`` kernels in the cache directory, least recently used
    evicted first (defaults 64 and 256); ``max_source``: characters of generated point functions above
    which a model is refused (default :data:`MAX_SOURCE_CHARS`)."""
    for name, v in (("memory", memory), ("disk", disk), ("max_source", max_source)):
        if v is not None:
            _LIMITS[name] = check.integer(name, v, lo=1)


def kernel_dir() -> Path:
    d = os.environ.get("SYNCPIN_KERNEL_DIR") or os.path.join(os.path.expanduser("~"), ".cache", "syncpin", "kernels")
    p = Path(d)
    p.mkdir(parents=True, exist_ok=True)
    return p


def kernel_key(model, gamma: np.ndarray) -> str:
    gamma = np.asarray(gamma, dtype=np.float64)
    gkey = ",".join(repr(float(v)) for v in gamma.ravel())
    return hashlib.sha256(f"{_SELF_HASH}|{model.structure_key}|{gamma.shape}|{gkey}".encode()).hexdigest()[:24]


def _paths(key: str) -> tuple[Path, Path]:
    d = kernel_dir()
    return d / f"syncpin_k_{key}.py", d / f"syncpin_k_{key}.used"


def _ready(path: Path, part: str) -> Path:
    return path.with_suffix(f".{part}.ready")


def _write_source(model, gamma, path: Path) -> bool:
    if path.exists():
        return False
    src = generate_source(model, gamma)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    with os.fdopen(fd, "w") as fh:
        fh.write(src)
    os.replace(tmp, path)  # atomic: concurrent workers never import a half-written file
    return True


def _import(key: str, path: Path):
    name = f"syncpin_k_{key}"
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)  # our generated file (see module docstring), not user text
    return mod


def load(model, gamma: np.ndarray):
    """The compiled kernel module for ``model``'s structure and the coupling matrix ``gamma``.

    Its functions compile (or load from numba's disk cache) at their first call, in this process; use
    :func:`prepare` first to compile in a killable process. Marks the kernel as recently used in memory
    and on disk, evicting the least recently used beyond the limits of :func:`configure`."""
    gamma = np.asarray(gamma, dtype=np.float64)
    key = kernel_key(model, gamma)
    with _LOCK:
        mod = _LOADED.get(key)
        if mod is not None:
            _LOADED.move_to_end(key)
            return mod
        path, used = _paths(key)
        if _write_source(model, gamma, path):
            _prune_disk(keep=path)
        mod = _import(key, path)
        with contextlib.suppress(OSError):
            used.touch()  # the marker, never the .py: numba's cache index is keyed on the .py's mtime
        _LOADED[key] = mod
        while len(_LOADED) > _LIMITS["memory"]:
            old, _ = _LOADED.popitem(last=False)
            sys.modules.pop(f"syncpin_k_{old}", None)
        return mod


PARTS = ("msf", "net")  # what warm/prepare compile: the MSF kernel, the network kernel


def warm(mod, parts=PARTS) -> None:
    """Compile (or load from numba's disk cache) the kernel module's functions for ``parts``, with
    argument types equal to those of ``engine.msf`` (``msf``) and ``engine.simulate`` (``net``), so that
    their first real call does not."""
    d, npar = mod.DIM, mod.NPAR
    f8, i8 = np.float64, np.int64
    if "msf" in parts:
        mod.msf_run(np.zeros(d), np.zeros(npar), np.zeros(2), np.ones((d, 2)), np.zeros(2), 0.01, 0, 10)
    if "net" in parts:
        X = np.zeros((1, d, 1))
        z1, zi = np.zeros(1, f8), np.zeros(1, i8)
        mod.net_run(X, np.zeros((1, npar)), z1, z1, np.zeros(2, i8), zi, z1, zi, 0.01, 0, 0.0, 0, 0, 0,
                    np.zeros(2, i8), zi, 1, 0, np.zeros((3, 1)), zi, np.zeros_like(X), np.zeros_like(X), X[:0],
                    X[:0], np.zeros_like(X), np.zeros((max(1, d), 1)), z1)
        finite_lane0(X)
        # one cluster of one node: an empty cluster would divide by zero, which numba's python error model
        # raises or not depending on how LLVM placed the division (a warm-up that failed in some processes)
        accumulate_errors(X, 0, np.array([0, 1], i8), zi, 1, 0, np.zeros((3, 1)), z1)
        seed_rng(0)


def prepare(pairs, *, parts=PARTS, timeout: float = 120.0, should_stop=None, poll: float = 0.05,
            nice: int = 0) -> int:
    """Make sure the kernels of ``pairs`` (an iterable of ``(model, gamma)``) are compiled on disk for
    ``parts``, compiling the missing ones in one child process. Returns how many it compiled.

    The child can be killed: ``should_stop()`` (polled every ``poll`` s) true kills it and raises
    :class:`CompileCancelled`; running past ``timeout`` seconds kills it and raises :class:`CompileTimeout`
    (a CompileFailed on ``model``). A child that fails raises :class:`CompileFailed` (on ``model``) without
    the compiler's internals in its reason, with the child's stderr in ``output``.
    ``nice`` lowers the child's priority (background warm-up). Afterwards :func:`load` imports the kernels
    from numba's cache."""
    todo = []
    for model, gamma in pairs:
        gamma = np.asarray(gamma, dtype=np.float64)
        key = kernel_key(model, gamma)
        path, _ = _paths(key)
        missing = [p for p in parts if not _ready(path, p).exists()]
        if missing:
            if _write_source(model, gamma, path):
                _prune_disk(keep=path)
            todo.append(str(path))
    if not todo:
        return 0
    env = dict(os.environ, SYNCPIN_KERNEL_DIR=str(kernel_dir()))
    root = str(Path(__file__).resolve().parent.parent)
    env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    code = "import sys; from engine.kernels import _compile_files; _compile_files(sys.argv[1], sys.argv[2:])"
    # the child's stderr goes to an unnamed file (a pipe could fill and stall it), read back if it fails
    with tempfile.TemporaryFile() as errfile:
        proc = subprocess.Popen([sys.executable, "-c", code, ",".join(parts), *todo], env=env, cwd=root,
                                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=errfile,
                                preexec_fn=lambda: _child_setup(nice))
        deadline = time.monotonic() + timeout
        try:
            while True:
                try:
                    rc = proc.wait(timeout=poll)
                    break
                except subprocess.TimeoutExpired:
                    pass
                if should_stop is not None and should_stop():
                    raise CompileCancelled()
                if time.monotonic() > deadline:
                    raise CompileTimeout("model", f"compiling the kernel for this model took more than {timeout:g} "
                                                  "s; simplify its right-hand sides")
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        if rc != 0:
            errfile.seek(max(0, errfile.seek(0, os.SEEK_END) - 4000))
            raise CompileFailed("model", "the model's kernel could not be compiled (the expressions are valid, "
                                         "but the compiler refused the generated code); simplify the right-hand "
                                         "sides", output=errfile.read().decode(errors="replace"), returncode=rc)
    return len(todo)


def _child_setup(nice: int) -> None:
    # dies with its parent (a pool process killed at its time limit must not leave a compiler running)
    with contextlib.suppress(Exception):
        import ctypes
        import signal

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    if nice:
        os.nice(nice)


def _compile_files(parts: str, paths: list[str]) -> None:
    """Child side of :func:`prepare`: import each kernel file, compile ``parts``, mark them ready."""
    parts = tuple(parts.split(","))
    for path in paths:
        p = Path(path)
        warm(_import(p.stem[len("syncpin_k_"):], p), parts)
        for part in parts:
            _ready(p, part).touch()


def _prune_disk(keep: Path | None = None) -> None:
    """Keep at most ``disk`` kernels in the directory: remove the least recently used (by the mtime of
    their ``.used`` marker, else of their source) with their markers and numba's cache files."""
    d = kernel_dir()
    sources = list(d.glob("syncpin_k_*.py"))
    excess = len(sources) - _LIMITS["disk"]
    if excess <= 0:
        return

    def last_used(q: Path) -> float:
        for m in (q.with_suffix(".used"), q):
            with contextlib.suppress(OSError):
                return m.stat().st_mtime
        return 0.0

    victims = [q for q in sorted(sources, key=last_used) if q != keep][:excess]
    for q in victims:
        stem = q.stem
        for f in [q, *d.glob(f"{stem}.*"), *(d / "__pycache__").glob(f"{stem}.*")]:
            with contextlib.suppress(OSError):
                f.unlink()


def builtin_couplings(dim: int, which: str = "single") -> list[np.ndarray]:
    """The couplings warmed for each built-in model: ``single``, every Gamma with one entry 1 (component
    b of the sender drives component a: x -> x, x -> y, ...; the paper's couplings are all of this kind);
    ``diagonal``, only those with a == b; ``none``."""
    if which not in ("single", "diagonal", "none"):
        raise InvalidInput("kernel_warm", "must be one of single, diagonal, none")
    out = []
    for a in range(dim):
        for b in range(dim):
            if which == "single" or (which == "diagonal" and a == b):
                g = np.zeros((dim, dim))
                g[a, b] = 1.0
                out.append(g)
    return out


def warm_builtins(*, parts=PARTS, which: str = "single", timeout: float = 900.0, should_stop=None) -> int:
    """Compile (once per kernel directory) and load (in this process) the kernels of every built-in model
    with each coupling of :func:`builtin_couplings`, so that their first use pays neither. The compiling
    is done by one low-priority child under a lock in the kernel directory, so that processes starting
    together compile each kernel once. If that child fails, each kernel is retried in a child of its own;
    the ones that still fail raise :class:`CompileFailed` (with the compiler's output) after the others
    are loaded. Returns the number of kernels loaded."""
    import fcntl

    from engine.models import builtin_models, get_model

    models = [get_model(m["name"]) for m in builtin_models()]
    pairs = [(m, g) for m in models for g in builtin_couplings(m.dim, which)]
    if not pairs:
        return 0
    with open(kernel_dir() / ".compile.lock", "w") as lock:
        while True:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if should_stop is not None and should_stop():
                    raise CompileCancelled() from None
                time.sleep(0.1)
        try:
            try:
                prepare(pairs, parts=parts, timeout=timeout, should_stop=should_stop, nice=10)
            except CompileFailed:
                # One child compiles them all, so one failure (a kernel the compiler refuses, a child killed
                # from outside) would leave every kernel cold: retry them one by one, keeping what works.
                failed = []
                for pair in pairs:
                    try:
                        prepare([pair], parts=parts, timeout=timeout, should_stop=should_stop, nice=10)
                    except CompileFailed as exc:
                        failed.append((pair, exc))
                if failed:
                    _load_all([p for p in pairs if all(p is not f for f, _ in failed)], parts, should_stop)
                    (m, _), exc = failed[0]
                    raise CompileFailed("kernel_warm", f"{len(failed)} of {len(pairs)} built-in kernels could not "
                                                       f"be compiled, the first for model {m.name!r}",
                                        output=exc.output, returncode=exc.returncode) from None
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)
    _load_all(pairs, parts, should_stop)
    return len(pairs)


def _load_all(pairs, parts, should_stop=None) -> None:
    """Load (and compile, if need be, in this process) the kernels of ``pairs`` for ``parts``."""
    for m, g in pairs:
        if should_stop is not None and should_stop():
            raise CompileCancelled()
        warm(load(m, g), parts)


def check_source_size(model, limit: int | None = None, field: str = "model.rhs") -> int:
    """Characters of ``model``'s generated point functions; InvalidInput(field) above ``limit``
    (default: the configured ``max_source``). Cheap: runs the expression emitter, compiles nothing."""
    limit = _LIMITS["max_source"] if limit is None else limit
    ren = _rename(model)
    exprs = list(model.trees) + [j for row in model.jacobian for j in row]
    lines, _ = ex.emit_program(exprs, ren)
    size = sum(len(s) + 1 for s in lines)
    if size > limit:
        raise InvalidInput(field, f"the generated kernel code would be {size} characters (limit {limit}): "
                                  "the right-hand sides and their derivatives have too many distinct terms")
    return size


# --- numerical schemes as data ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Tableau:
    """An explicit Runge-Kutta method as its Butcher tableau: stage i evaluates the derivative at
    y + h * sum_j a[i][j] k_j (j < i), the step is y + h * sum_i b[i] k_i."""

    name: str
    a: tuple[tuple[float, ...], ...]
    b: tuple[float, ...]

    @property
    def stages(self) -> int:
        return len(self.b)


RK4 = Tableau("classical RK4", a=((), (0.5,), (0.0, 0.5), (0.0, 0.0, 1.0)), b=(1 / 6, 1 / 3, 1 / 3, 1 / 6))


def _coef(c: float, h: str) -> str:
    """c*h as source; 1/6 is written h / 6.0 (not 0.1666... * h, which rounds differently), as the
    hand-written RK4 does, so that trajectories do not change with the code generator."""
    if c == 1.0:
        return h
    inv = 1.0 / c
    if inv == round(inv) and abs(inv) > 1 and math.frexp(inv)[0] != 0.5:
        return f"{h} / {inv!r}"
    return f"{c!r} * {h}"


def rk_step(tab: Tableau, y: str, deriv, h: str = "dt", k: str = "k", point: str = "Y") -> list[str]:
    """Lines of one step of ``tab`` for the tuple variable ``y``: stage points ``Y1..``, derivatives
    ``k1..`` (``deriv(i, point)`` gives the text of the derivative at stage i), then ``y`` advanced.

    Zero coefficients are left out; the weights are written as multiples of the smallest one, so RK4's
    update is ``y + h/6 * (k1 + 2 k2 + 2 k3 + k4)`` with exact small integers."""
    out = []
    for i in range(tab.stages):
        terms = [(c, j) for j, c in enumerate(tab.a[i]) if c != 0.0]
        expr = y
        for c, j in terms:
            expr = f"axpy({expr}, {_coef(c, h)}, {k}{j + 1})"
        out.append(f"{point}{i + 1} = {expr}")
        out.append(f"{k}{i + 1} = {deriv(i + 1, f'{point}{i + 1}')}")
    bmin = min(abs(c) for c in tab.b if c != 0.0)
    acc = None
    for i, c in enumerate(tab.b):
        if c == 0.0:
            continue
        w = round(c / bmin, 12)
        if acc is None:
            acc = f"{k}{i + 1}" if w == 1.0 else f"scale({k}{i + 1}, {w!r})"
        else:
            acc = f"add({acc}, {k}{i + 1})" if w == 1.0 else f"axpy({acc}, {w!r}, {k}{i + 1})"
    out.append(f"{y} = axpy({y}, {_coef(bmin, h)}, {acc})")
    return out


def _low_storage_ok(tab: Tableau) -> bool:
    return all(all(c == 0.0 for c in tab.a[i][:-1]) for i in range(1, tab.stages))


# --- a small emitter ---------------------------------------------------------------------------------


class Emitter:
    """Lines with indentation kept by ``with em.block("for ...:"):``."""

    def __init__(self, indent: int = 0):
        self.lines: list[str] = []
        self.level = indent

    def __call__(self, *lines: str) -> "Emitter":
        pad = "    " * self.level
        for s in lines:
            self.lines.extend(pad + t if t else "" for t in s.split("\n"))
        return self

    @contextlib.contextmanager
    def block(self, header: str):
        self(header)
        self.level += 1
        try:
            yield self
        finally:
            self.level -= 1

    def text(self) -> str:
        return "\n".join(self.lines) + "\n"


# --- the model-independent drivers (literal template text) -----------------------------------------------

_JIT = '@njit(cache=True, nogil=True, boundscheck=False, fastmath={fm}, error_model="numpy")'

MSF_DRIVER = _JIT + '''
def msf_run(s, P, sig, V, logacc, dt, n_steps, renorm):
    # Integrates the base trajectory s and L tangent vectors V[:, k] of eq. (10) with sigma = sig[k],
    # renormalising every `renorm` steps (Benettin) into logacc. Returns 0, or 1 if the base trajectory
    # became non-finite, or 2 if a tangent vector did.
    nl = sig.shape[0]
    pp = params(P)
    # growth factors are multiplied up per lane and their log taken only when the product leaves
    # [1e-200, 1e200] or the call ends: one log per lane per call instead of one per renormalisation
    prod = np.ones(nl)
    x = load(s)
    for step in range(n_steps):
{base_step}
        for k in range(nl):
            sg = sig[k]
            v = lane(V, k)
{tangent_step}
            set_lane(V, k, v)
        if (step + 1) % renorm == 0 or step == n_steps - 1:
            if not finite(x):
                store(s, x)
                return 1
            for k in range(nl):
                v = lane(V, k)
                nrm = math.sqrt(dot(v, v))
                if not isfinite(nrm):
                    return 2
                if nrm < 1e-300:
                    # the tangent vector collapsed (e.g. the logistic map at sigma = 1, where the exponent
                    # is -inf): count a floor of 1e-300 and restart from a unit vector
                    logacc[k] += -690.7755278982137
                    set_lane(V, k, UNIT)
                else:
                    set_lane(V, k, scale(v, 1.0 / nrm))
                    p = prod[k] * nrm
                    if p > 1e200 or p < 1e-200:
                        logacc[k] += math.log(p)
                        p = 1.0
                    prod[k] = p
    for k in range(nl):
        logacc[k] += math.log(prod[k])
    store(s, x)
    return 0
'''

MSF_FLOW_STEP = rk_step(RK4, "x", lambda i, p: f"f({p}, pp)", point="X")
MSF_TANGENT_STEP = rk_step(RK4, "v", lambda i, p: f"tangent(X{i}, {p}, sg, pp)", k="l", point="W")
MSF_MAP_STEP = ["X1 = x", "x = f(x, pp)"]
MSF_MAP_TANGENT = ["u = jv(X1, v, pp)", "v = axpy(u, -sg, gv(u))"]

NETWORK_DRIVER = _JIT + '''
def net_run(X, P, eps, eta, indptr, indices, data, pin, dt, n_steps, noise, measure_every, step0,
            obs, cl_ptr, cl_idx, n_nodes, n_ctrl, ERR, count, K1, K2, K3, K4, T, ACC, SCR):
    # n_steps of the network (RK4 stages from the tableau, or map iterations), additive noise, errors.
    # Returns 0, or 1 if the state became non-finite (the step where it was detected is lost).
    Xf = X.reshape(-1)
    Tf = T.reshape(-1)
    k1 = K1.reshape(-1)
    S = K2.reshape(-1)
    m = Xf.shape[0]
    n = X.shape[0]
    nl = X.shape[2]
    amp = noise * (math.sqrt(dt) if not DISCRETE else 1.0)
    for step in range(n_steps):
{network_step}
        if amp > 0.0:
            # additive noise (Sec. IV.C), the same draw in every lane (common random numbers)
            for i in range(n):
                for a in range(DIM):
                    z = amp * np.random.standard_normal()
                    for l in range(nl):
                        X[i, a, l] += z
        # step0: steps already measured before this call, so that the sampling instants of the time
        # average do not depend on how the run was cut into calls
        if measure_every > 0 and (step0 + step + 1) % measure_every == 0:
            accumulate_errors(X, obs, cl_ptr, cl_idx, n_nodes, n_ctrl, ERR, SCR)
            count[0] += 1
        if (step + 1) % 64 == 0 or step == n_steps - 1:
            if not finite_lane0(X):
                return 1
    return 0
'''

RHS_FUNCTION = '''@njit(cache=True, error_model="numpy")
def rhs(s, P):
    # F(x) at one point (tests, reference)
    out = np.empty(DIM)
    store(out, f(load(s), params(P)))
    return out
'''


def network_step(tab: Tableau) -> list[str]:
    """The network driver's step for ``tab``: one stage buffer K1 and the running weighted sum S (K2),
    so the working set is X, T, K1, K2 (it matters once the network no longer fits in L2). Needs a
    tableau whose stages use only the previous stage (RK4 does)."""
    if not _low_storage_ok(tab):
        raise ValueError(f"{tab.name}: the low-storage network step needs a[i][j] = 0 for j < i - 1")
    bmin = min(abs(c) for c in tab.b if c != 0.0)
    em = Emitter()
    for i in range(tab.stages):
        src = "X" if i == 0 else "T"
        em(f"net_deriv({src}, K1, P, eps, eta, indptr, indices, data, pin, ACC)")
        w = round(tab.b[i] / bmin, 12)
        last = i == tab.stages - 1
        with em.block("for q in range(m):"):
            if i == 0:
                em(f"S[q] = {w!r} * k1[q]" if w != 1.0 else "S[q] = k1[q]")
            elif not last:
                em(f"S[q] += {w!r} * k1[q]" if w != 1.0 else "S[q] += k1[q]")
            if not last:
                c = tab.a[i + 1][i]
                em(f"Tf[q] = Xf[q] + {_coef(c, 'dt')} * k1[q]")
            else:
                term = "k1[q]" if w == 1.0 else f"{w!r} * k1[q]"
                em(f"Xf[q] += {_coef(bmin, 'dt')} * (S[q] + {term})")
    return em.lines


# --- code generation: the per-model parts ------------------------------------------------------------


def _rename(model) -> dict[str, str]:
    ren = {s: f"x{i}" for i, s in enumerate(model.state)}
    ren.update({p: f"p{i}" for i, p in enumerate(model.param_names)})
    return ren


def _tuple(items) -> str:
    items = list(items)
    return "(" + ", ".join(items) + ("," if len(items) == 1 else "") + ")"


def _sum(terms: list[str]) -> str:
    return " + ".join(terms) if terms else "0.0"


def _gamma_terms(g, a: int) -> list[str]:
    """Row a of Gamma v, zero entries left out (Gamma's entries are literals of the kernel)."""
    return [f"v[{b}]" if g[a][b] == 1.0 else f"{g[a][b]!r} * v[{b}]" for b in range(len(g)) if g[a][b] != 0.0]


def _dimension_helpers(em: Emitter, d: int) -> None:
    """Tuple arithmetic for d-vectors (numba keeps d-tuples in registers)."""
    r = range(d)
    # used by the MSF driver (and rhs, which only moves values), so they carry its fast-math flags;
    # inlined by numba itself (no dispatcher or cache file of their own: measured ~25% less cold compile)
    inl = f"@njit(inline=\"always\", error_model=\"numpy\", fastmath={_fm(MSF_FASTMATH)})"
    defs = {
        "load(a)": _tuple(f"a[{i}]" for i in r),
        "lane(V, k)": _tuple(f"V[{i}, k]" for i in r),
        "axpy(y, c, x)": _tuple(f"y[{i}] + c * x[{i}]" for i in r),
        "add(y, x)": _tuple(f"y[{i}] + x[{i}]" for i in r),
        "scale(x, c)": _tuple(f"c * x[{i}]" for i in r),
        "dot(a, b)": " + ".join(f"a[{i}] * b[{i}]" for i in r),
    }
    for sig, body in defs.items():
        em(inl, f"def {sig}:", f"    return {body}", "")
    # the divergence checks end a diverging MSF run early where they fire; inside the fast-math driver LLVM
    # may still fold them, so engine.msf checks the state and tangent vectors again after every call
    strict = "@njit(inline=\"always\", error_model=\"numpy\")"
    em(strict, "def finite(x):", "    return math.isfinite(" + " + ".join(f"x[{i}]" for i in r) + ")", "")
    em(strict, "def isfinite(a):", "    return math.isfinite(a)", "")
    em(inl, "def store(a, x):", *[f"    a[{i}] = x[{i}]" for i in r], "")
    em(inl, "def set_lane(V, k, x):", *[f"    V[{i}, k] = x[{i}]" for i in r], "")
    em(f"UNIT = {_tuple(repr(float(1.0 / np.sqrt(d))) for _ in r)}", "")


def _param_helpers(em: Emitter, npar: int) -> None:
    """Parameters as a tuple, read once per node (not once per lane: the lane loop stores to arrays
    that LLVM cannot prove distinct from P)."""
    r = range(npar)
    em("@njit(inline=\"always\", error_model=\"numpy\")", "def params(P):", f"    return {_tuple(f'P[{k}]' for k in r)}", "")
    em("@njit(inline=\"always\", error_model=\"numpy\")", "def params_row(P, i):",
       f"    return {_tuple(f'P[i, {k}]' for k in r)}", "")


def _point_function(em: Emitter, header: str, model, exprs, result, uses_params: bool = True) -> None:
    """A point function: unpack x (and p), the CSE'd program of ``exprs``, then ``result(values)``."""
    d, npar = model.dim, len(model.param_names)
    ren = _rename(model)
    lines, vals = ex.emit_program(exprs, ren)
    with em.block(header):
        em(f"{_tuple(f'x{i}' for i in range(d))} = x" if d > 1 else "x0 = x[0]")
        if uses_params:
            for k in range(npar):
                em(f"p{k} = p[{k}]")
        em(*lines)
        em(f"return {result(vals)}")
    em("")


def generate_source(model, gamma: np.ndarray, tableau: Tableau = RK4) -> str:
    """The kernel file for ``model`` with coupling ``gamma``: per-model point functions + the drivers.
    Raises InvalidInput on ``model.rhs`` when the point functions would exceed the configured size."""
    check_source_size(model)
    d = model.dim
    g = [[float(gamma[a][b]) for b in range(d)] for a in range(d)]
    ren = _rename(model)
    jac = [[model.jacobian[a][b] for b in range(d)] for a in range(d)]
    nz = [[not (e.op == "num" and e.args[0] == 0.0) for e in row] for row in jac]
    src_comps = [b for b in range(d) if any(g[a][b] != 0.0 for a in range(d))]

    em = Emitter()
    em("# Generated by engine.kernels from validated expression trees; do not edit.")
    # the comment carries no user text: the model name is reduced to identifier characters and the
    # right-hand sides are re-emitted from the validated trees
    safe_name = re.sub(r"[^A-Za-z0-9_]", "_", str(model.name))[:40]
    em(f"# model {safe_name}; Gamma = {g!r}")
    em("import math", "import numpy as np", "from numba import njit",
       "from engine.kernels import accumulate_errors, finite_lane0", "")
    em(f"DIM = {d}", f"NPAR = {len(model.param_names)}", f"DISCRETE = {bool(model.discrete)}", "")
    _dimension_helpers(em, d)
    _param_helpers(em, len(model.param_names))

    # F(x)
    _point_function(em, "def f(x, p):", model, model.trees, _tuple)
    # DF(x) v - sg Gamma v (eq. 10): the Jacobian's non-zero entries are lane-invariant, LLVM hoists them
    flat = [jac[a][b] for a in range(d) for b in range(d) if nz[a][b]]
    pos = [(a, b) for a in range(d) for b in range(d) if nz[a][b]]

    def jv_result(vals, with_gamma):
        comps = []
        for a in range(d):
            terms = [f"{vals[q]} * v[{b}]" for q, (aa, b) in enumerate(pos) if aa == a]
            gterms = _gamma_terms(g, a)
            comp = _sum(terms)
            if with_gamma and gterms:
                comp = f"{comp} - sg * ({_sum(gterms)})"
            comps.append(comp)
        return _tuple(comps)

    _point_function(em, "def tangent(x, v, sg, p):", model, flat, lambda vals: jv_result(vals, True))
    _point_function(em, "def jv(x, v, p):", model, flat, lambda vals: jv_result(vals, False))
    em("def gv(v):", "    return " + _tuple(_sum(_gamma_terms(g, a)) for a in range(d)), "")
    # f, jv, gv are strict (the network kernel's lanes must stay bitwise independent); tangent runs only
    # inside the MSF driver and shares its fast-math flags
    for name in ("f", "jv", "gv"):
        em(f"{name} = njit(cache=True, error_model='numpy')({name})")
    em(f"tangent = njit(cache=True, error_model='numpy', fastmath={_fm(MSF_FASTMATH)})(tangent)", "")

    # the MSF driver, its holes filled with the tableau's stages
    fill = Emitter(2)
    fill(*(MSF_MAP_STEP if model.discrete else MSF_FLOW_STEP))
    tang = Emitter(3)
    tang(*(MSF_MAP_TANGENT if model.discrete else MSF_TANGENT_STEP))
    em(MSF_DRIVER.format(fm=_fm(MSF_FASTMATH), base_step="\n".join(fill.lines),
                         tangent_step="\n".join(tang.lines)))
    em(RHS_FUNCTION)
    _network_functions(em, model, g, src_comps)
    step = Emitter(2)
    if model.discrete:
        step("net_map(X, K1, P, eps, eta, indptr, indices, data, pin, ACC)")
    else:
        step(*network_step(tableau))
    em(NETWORK_DRIVER.format(fm=_fm(FASTMATH), network_step="\n".join(step.lines)))
    return em.text()


def _network_functions(em: Emitter, model, g, src_comps) -> None:
    """net_deriv (flows) or net_map (maps): neighbour sums of Gamma's non-zero columns, then F + coupling.

    Per model and Gamma because the neighbour sums are formed only for the components that Gamma reads
    (one pass over a node's links serves all of them)."""
    d = model.dim
    nq = max(1, len(src_comps))
    qidx = {b: q for q, b in enumerate(src_comps)}
    xs = _tuple(f"X[i, {a}, l]" for a in range(d))

    def neighbour_sums(src):
        # ACC[q, :] = sum_j A_ij src[j, b_q, :]; four neighbours per pass over the lanes (fewer loop
        # entries and ACC round trips: measured 10-20% faster on the Nepal and 10^4-node sweeps)
        with em.block("for l in range(nl):"):
            em(*[f"ACC[{q}, l] = 0.0" for q in range(nq)])
        if not src_comps:
            return
        em("kk = indptr[i]", "kend = indptr[i + 1]")
        with em.block("while kk + 4 <= kend:"):
            for r in range(4):
                em(f"j{r} = indices[kk + {r}]", f"w{r} = data[kk + {r}]")
            with em.block("for l in range(nl):"):
                for b in src_comps:
                    em(f"ACC[{qidx[b]}, l] += " + " + ".join(f"w{r} * {src}[j{r}, {b}, l]" for r in range(4)))
            em("kk += 4")
        with em.block("while kk < kend:"):
            em("j = indices[kk]", "wt = data[kk]")
            with em.block("for l in range(nl):"):
                for b in src_comps:
                    em(f"ACC[{qidx[b]}, l] += wt * {src}[j, {b}, l]")
            em("kk += 1")

    def coupling(src, own):
        # u_b = sum_j A_ij src_j,b + eta (src_pin,b - src_i,b); c = eps Gamma u
        em("e = eps[l]", "et = eta[l]")
        u = _tuple(f"ACC[{qidx[b]}, l] + et * ({src}[c, {b}, l] - {own(b)})" if b in qidx else "0.0"
                   for b in range(d))
        em(f"cu = gv({u})")

    em(_JIT.format(fm=_fm(FASTMATH)))
    if not model.discrete:
        with em.block("def net_deriv(X, OUT, P, eps, eta, indptr, indices, data, pin, ACC):"):
            em("# eqs. (3)-(4) with errata 3-4: F(x_i) + eps Gamma (sum_j A_ij x_j + eta (x_pin(i) - x_i))",
               "nl = X.shape[2]")
            with em.block("for i in range(X.shape[0]):"):
                neighbour_sums("X")
                em("c = pin[i]", "p = params_row(P, i)")
                with em.block("for l in range(nl):"):
                    em(f"x = {xs}", "fx = f(x, p)")
                    coupling("X", lambda b: f"x[{b}]")
                    em(*[f"OUT[i, {a}, l] = fx[{a}] + e * cu[{a}]" for a in range(d)])
    else:
        with em.block("def net_map(X, FX, P, eps, eta, indptr, indices, data, pin, ACC):"):
            em("# coupled maps: x_i <- F(x_i) + eps Gamma (sum_j A_ij F(x_j) + eta (F(x_pin(i)) - F(x_i)))",
               "nl = X.shape[2]")
            with em.block("for i in range(X.shape[0]):"):
                em("p = params_row(P, i)")
                with em.block("for l in range(nl):"):
                    em(f"fx = f({xs}, p)", *[f"FX[i, {a}, l] = fx[{a}]" for a in range(d)])
            with em.block("for i in range(X.shape[0]):"):
                neighbour_sums("FX")
                em("c = pin[i]")
                with em.block("for l in range(nl):"):
                    coupling("FX", lambda b: f"FX[i, {b}, l]")
                    em(*[f"X[i, {a}, l] = FX[i, {a}, l] + e * cu[{a}]" for a in range(d)])
    em("")


# --- model-independent helpers (imported by the generated modules) -------------------------------------

from numba import njit  # noqa: E402


@njit(cache=True, nogil=True)
def seed_rng(seed):
    """Seed numba's per-thread generator (used for the additive noise)."""
    np.random.seed(seed)


@njit(cache=True, nogil=True, boundscheck=False)
def finite_lane0(X):
    # every lane sees every value of every node: summing all of X checks NaN/inf everywhere
    s = 0.0
    for v in X.reshape(-1):
        s += v
    return np.isfinite(s)


@njit(cache=True, nogil=True, boundscheck=False)
def accumulate_errors(X, obs, cl_ptr, cl_idx, n_nodes, n_ctrl, ERR, SCR):
    """Add the instantaneous errors (cluster, controller, network; syncpin.wire) to ERR[2M+1, L] (Sec. IV.B's definitions).

    Row m < M: cluster error sum_{i in V_m} |x_i - xbar_m| / n_m (0 for a trivial cluster);
    row M + m: controller error sum_{i in V_m} |x_i - x_m'| / n_m (0 without controllers);
    row 2M: network error sum_i |x_i - xbar| / N. All on state component ``obs``.
    """
    M = cl_ptr.shape[0] - 1
    nl = X.shape[2]
    for m in range(M):
        s0 = cl_ptr[m]
        s1 = cl_ptr[m + 1]
        nm = s1 - s0
        if nm == 0:
            continue
        inv = 1.0 / nm
        if nm > 1:
            for l in range(nl):
                SCR[l] = 0.0
            for q in range(s0, s1):
                i = cl_idx[q]
                for l in range(nl):
                    SCR[l] += X[i, obs, l]
            for l in range(nl):
                SCR[l] *= inv
            for q in range(s0, s1):
                i = cl_idx[q]
                for l in range(nl):
                    ERR[m, l] += abs(X[i, obs, l] - SCR[l]) * inv
        if n_ctrl > 0:
            c = n_nodes + m
            for q in range(s0, s1):
                i = cl_idx[q]
                for l in range(nl):
                    ERR[M + m, l] += abs(X[i, obs, l] - X[c, obs, l]) * inv
    for l in range(nl):
        SCR[l] = 0.0
    for i in range(n_nodes):
        for l in range(nl):
            SCR[l] += X[i, obs, l]
    invn = 1.0 / n_nodes
    for l in range(nl):
        SCR[l] *= invn
    for i in range(n_nodes):
        for l in range(nl):
            ERR[2 * M, l] += abs(X[i, obs, l] - SCR[l]) * invn

