"""The kernel cache: kernel files on disk and imported modules in memory, both LRU-bounded, and the
compile processes.

A kernel module (:mod:`engine.kernels.codegen` writes its text) is stored as ``syncpin_k_<key>.py`` in
``$SYNCPIN_KERNEL_DIR`` (default ``~/.cache/syncpin/kernels``) and imported from there; its functions are
numba ``@njit(cache=True)``, so a new process loads their machine code from numba's on-disk cache beside
the file instead of compiling again. The key (:func:`kernel_key`) is a hash of the generated text and of
the runtime helpers it links, so the cache outlives edits that do not change the compiled code.

Bounds (:func:`configure`): at most ``memory`` kernel modules stay imported in one process (about 2 MB of
RSS each, both parts loaded) and at most ``disk`` kernels stay on disk (source and numba's machine code,
about 0.4 MB each with both parts); both evict the least recently used. :func:`prepare` compiles kernels
in a separate process that a caller can kill (time limit, cancellation): numba's compiler holds the GIL
and cannot be interrupted in-process. :func:`warm_builtins` compiles and loads the built-in models'
kernels once per kernel directory.

Files per kernel: the source, ``.used`` (its mtime is the last use, for eviction), ``.msf.ready`` and
``.net.ready`` (that part was compiled into numba's cache by :func:`prepare`).
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import os
import subprocess
import sys
import tempfile
import threading
import time
from collections import OrderedDict
from pathlib import Path

import numpy as np

from engine import _validate as check
from engine.errors import CompileCancelled, CompileFailed, CompileTimeout, InvalidInput  # noqa: F401 (re-exported)
from engine.kernels import codegen, runtime


_LOCK = threading.Lock()
_LOADED: "OrderedDict[str, object]" = OrderedDict()
_LIMITS = {"memory": 64, "disk": 256}  # see configure()
# a kernel's compiled code is its generated text plus the compiled helpers it imports from runtime.py
# (numba's cache of a kernel would not notice a change there)
_RUNTIME_HASH = hashlib.sha256(Path(runtime.__file__).read_bytes()).hexdigest()
_KEYS: "OrderedDict[tuple, str]" = OrderedDict()  # (structure_key, gamma) -> kernel_key, bounded below
_MAX_KEYS = 1024


def configure(*, memory: int | None = None, disk: int | None = None, max_source: int | None = None) -> None:
    """Process-wide limits (the service passes its settings at process start): at most ``memory``
    imported kernel modules per process and ``disk`` kernels in the cache directory, least recently used
    evicted first (defaults 64 and 256); ``max_source``: characters of generated point functions above
    which a model is refused (default :data:`engine.kernels.codegen.MAX_SOURCE_CHARS`)."""
    for name, v in (("memory", memory), ("disk", disk), ("max_source", max_source)):
        if v is not None:
            check.integer(name, v, lo=1)
    for name, v in (("memory", memory), ("disk", disk)):
        if v is not None:
            _LIMITS[name] = v
    if max_source is not None:
        codegen.set_max_source(max_source)


def kernel_dir() -> Path:
    """The kernel directory (``$SYNCPIN_KERNEL_DIR``, else ``~/.cache/syncpin/kernels``), created if missing."""
    d = os.environ.get("SYNCPIN_KERNEL_DIR") or os.path.join(os.path.expanduser("~"), ".cache", "syncpin", "kernels")
    p = Path(d)
    p.mkdir(parents=True, exist_ok=True)
    return p


def kernel_key(model, gamma) -> str:
    """The cache key of ``model``'s kernel with coupling ``gamma`` (Gamma, or any
    :class:`engine.coupling.Coupling`): a hash of the generated text
    (:func:`engine.kernels.codegen.generate_source`) and of the runtime helpers it imports, so it changes
    exactly when the compiled code would (not with parameter values, the model's name, or edits to this
    module). Remembered per (structure, Gamma) in this process; the first time, generating the text raises
    InvalidInput on ``model.rhs`` when it would exceed the configured size."""
    key, _ = _key_and_source(model, _coupling(model, gamma))
    return key


def _coupling(model, coupling):
    """Gamma as an ndarray (a matrix coupling, in any form), or the validated H / G coupling
    (:func:`engine.coupling.parse_coupling`; a dict spec is parsed here)."""
    from engine.coupling import Coupling, parse_coupling

    if isinstance(coupling, dict):
        coupling = parse_coupling(model, coupling)
    if isinstance(coupling, Coupling):
        return coupling.gamma if coupling.kind == "matrix" else coupling
    return np.asarray(coupling, dtype=np.float64)


def _key_and_source(model, gamma) -> tuple[str, str | None]:
    """The key, and the source when it had to be generated for it (None when the key was remembered).
    ``gamma``: an ndarray, or an H / G :class:`engine.coupling.Coupling` (keyed on its canonical text)."""
    if isinstance(gamma, np.ndarray):
        memo = (model.structure_key, gamma.shape, gamma.tobytes())
    else:
        memo = (model.structure_key, gamma.kind, gamma.key)
    key = _KEYS.get(memo)
    if key is not None:
        return key, None
    src = codegen.generate_source(model, gamma)
    key = hashlib.sha256((src + _RUNTIME_HASH).encode()).hexdigest()[:24]
    _KEYS[memo] = key
    while len(_KEYS) > _MAX_KEYS:
        _KEYS.popitem(last=False)
    return key, src


def _paths(key: str) -> tuple[Path, Path]:
    d = kernel_dir()
    return d / f"syncpin_k_{key}.py", d / f"syncpin_k_{key}.used"


def _ready(path: Path, part: str) -> Path:
    return path.with_suffix(f".{part}.ready")


def _write_source(model, gamma, path: Path, src: str | None = None) -> bool:
    """Write the kernel file unless it exists (``src``: its text, if already generated)."""
    if path.exists():
        return False
    if src is None:
        src = codegen.generate_source(model, gamma)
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


def load(model, gamma):
    """The compiled kernel module for ``model``'s structure and the coupling ``gamma`` (Gamma, or any
    :class:`engine.coupling.Coupling` or its wire spec).

    Its functions compile (or load from numba's disk cache) at their first call, in this process; use
    :func:`prepare` first to compile in a killable process. Marks the kernel as recently used in memory
    and on disk, evicting the least recently used beyond the limits of :func:`configure`."""
    gamma = _coupling(model, gamma)
    with _LOCK:
        key, src = _key_and_source(model, gamma)
        mod = _LOADED.get(key)
        if mod is not None:
            _LOADED.move_to_end(key)
            return mod
        path, used = _paths(key)
        if _write_source(model, gamma, path, src):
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
    """Compile (or load from numba's disk cache) the kernel module's functions for ``parts``, with the
    argument types of ``engine.msf`` (``msf``) and of :func:`engine.kernels.runtime.run_network` (``net``:
    the named tuples of runtime.py with the dtypes they document), so that their first real call does not."""
    d, npar = mod.DIM, mod.NPAR
    i8 = np.int64
    if "msf" in parts:
        mod.msf_run(np.zeros(d), np.zeros(npar), np.zeros(2), np.ones((d, 2)), np.zeros(2), 0.01, 0, 10)
    if "net" in parts:
        X = np.zeros((1, d, 1))
        one = np.zeros(1)
        system = runtime.System(params=np.zeros((1, npar)), indptr=np.zeros(2, i8), indices=np.zeros(1, i8),
                                weights=one, pin=np.zeros(1, i8))
        runtime.run_network(mod, system, runtime.lanes(X, one, one), runtime.unmeasured(), dt=0.01,
                            n_steps=0)
        runtime.finite_lane0(X)
        # one cluster of one node: an empty cluster would divide by zero, which numba's python error model
        # raises or not depending on how LLVM placed the division (a warm-up that failed in some processes)
        runtime.accumulate_errors(X, 0, np.array([0, 1], i8), np.zeros(1, i8), 1, 0, np.zeros((3, 1)), one, 0.0)
        runtime.seed_rng(0)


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
        gamma = _coupling(model, gamma)
        key, src = _key_and_source(model, gamma)
        path, _ = _paths(key)
        missing = [p for p in parts if not _ready(path, p).exists()]
        if missing:
            if _write_source(model, gamma, path, src):
                _prune_disk(keep=path)
            todo.append(str(path))
    if not todo:
        return 0
    env = dict(os.environ, SYNCPIN_KERNEL_DIR=str(kernel_dir()))
    root = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    code = "import sys; from engine.kernels.cache import _compile_files; _compile_files(sys.argv[1], sys.argv[2:])"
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
    with each coupling of :func:`builtin_couplings` (and, for the network kernel, the phase models with their
    default coupling), so that their first use pays neither. The compiling
    is done by one low-priority child under a lock in the kernel directory, so that processes starting
    together compile each kernel once. If that child fails, each kernel is retried in a child of its own;
    the ones that still fail raise :class:`CompileFailed` (with the compiler's output) after the others
    are loaded. Returns the number of kernels loaded."""
    import fcntl

    from engine.models import builtin_models, get_model

    models = [get_model(m["name"]) for m in builtin_models()]
    pairs = [(m, g) for m in models for g in builtin_couplings(m.dim, which)]
    # the phase models' own coupling (engine.models default_coupling, G = sin of the phase difference), for
    # the network kernel: the MSF runs G's DG(0), a Gamma of builtin_couplings (x -> x, x -> y)
    net_parts = tuple(p for p in parts if p == "net")
    defaults = [(m, m.default_coupling) for m in models if m.default_coupling is not None] \
        if which != "none" and net_parts else []
    groups = [(g, ps) for g, ps in ((pairs, parts), (defaults, net_parts)) if g]
    if not groups:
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
            failed = []
            for group, group_parts in groups:
                try:
                    prepare(group, parts=group_parts, timeout=timeout, should_stop=should_stop, nice=10)
                except CompileFailed:
                    # One child compiles them all, so one failure (a kernel the compiler refuses, a child
                    # killed from outside) would leave every kernel cold: retry them one by one, keeping what
                    # works.
                    for pair in group:
                        try:
                            prepare([pair], parts=group_parts, timeout=timeout, should_stop=should_stop, nice=10)
                        except CompileFailed as exc:
                            failed.append((pair, exc))
            if failed:
                for group, group_parts in groups:
                    _load_all([p for p in group if all(p is not f for f, _ in failed)], group_parts, should_stop)
                (m, _), exc = failed[0]
                total = sum(len(g) for g, _ in groups)
                raise CompileFailed("kernel_warm", f"{len(failed)} of {total} built-in kernels could not "
                                                   f"be compiled, the first for model {m.name!r}",
                                    output=exc.output, returncode=exc.returncode) from None
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)
    for group, group_parts in groups:
        _load_all(group, group_parts, should_stop)
    return sum(len(g) for g, _ in groups)


def _load_all(pairs, parts, should_stop=None) -> None:
    """Load (and compile, if need be, in this process) the kernels of ``pairs`` for ``parts``."""
    for m, g in pairs:
        if should_stop is not None and should_stop():
            raise CompileCancelled()
        warm(load(m, g), parts)
