"""Code generation: the text of a kernel module, the tangent-space integration of eq. (10) and the network
of eqs. (3)-(4), for one (node model structure, coupling Gamma) pair.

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
  ``{base_step}``/``{tangent_step}`` holes), and :func:`network_step` into the network driver's
  low-storage stage loop.
- Indentation comes from :class:`Emitter`.

State and tangent vectors are tuples inside the kernels (``x = (x0, x1, x2)``): numba keeps them in
registers, and the tuple helpers (``axpy``, ``lane``...) are emitted for the model's dimension only.
Parameter values stay runtime arguments: changing them never recompiles. The text holds nothing but what
the structure of the model and Gamma determine (no model name), so it is its own cache key
(:func:`engine.kernels.kernel_key`).

The entry points of a kernel module:
- ``msf_run(s, P, sig, V, logacc, dt, n_steps, renorm)``: base state ``s[DIM]``, parameters ``P[NPAR]``,
  tangent vectors ``V[DIM, L]`` for the L values ``sig`` of sigma (structure of arrays), see
  :data:`MSF_DRIVER` (called by ``engine.msf``);
- ``net_run(system, lanes, measurement, dt, n_steps, noise)``: the network, called only through
  :func:`engine.kernels.runtime.run_network`, whose module documents the three named tuples;
- ``rhs(s, P)``: F at one point (tests).
The layouts put the lanes innermost, so that the innermost loop runs over independent lanes and vectorises.
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass

import numpy as np

from engine import expressions as ex
from engine.errors import InvalidInput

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
# models need 1-3 KB; the service passes its own limit (Settings.max_kernel_source, through
# engine.kernels.configure).
MAX_SOURCE_CHARS = 60_000
_SOURCE_LIMIT = {"chars": MAX_SOURCE_CHARS}


def set_max_source(chars: int) -> None:
    """The size limit of :func:`check_source_size` for this process (``engine.kernels.configure``)."""
    _SOURCE_LIMIT["chars"] = chars


def check_source_size(model, limit: int | None = None, field: str = "model.rhs") -> int:
    """Characters of ``model``'s generated point functions; InvalidInput(field) above ``limit``
    (default: the configured ``max_source``). Cheap: runs the expression emitter, compiles nothing."""
    limit = _SOURCE_LIMIT["chars"] if limit is None else limit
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
def net_run(system, lanes, measurement, dt, n_steps, noise):
    # n_steps of the network (RK4 stages from the tableau, or map iterations), additive noise, errors.
    # Returns 0, or 1 if the state became non-finite (the step where it was detected is lost).
    # The arguments: engine.kernels.runtime (System, Lanes, Measurement), called through run_network.
    X = lanes.X
    eps = lanes.eps
    eta = lanes.eta
    P = system.params
    indptr = system.indptr
    indices = system.indices
    data = system.weights
    pin = system.pin
    # the working set: one stage derivative K1, the weighted stage sum K2, the stage point T (the lanes'),
    # neighbour sums ACC of the NQ components Gamma reads, and scratch for the errors
    K1 = lanes.K1
    K2 = lanes.K2
    T = lanes.T
{scratch}
    SCR = np.empty(X.shape[2])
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
        if measurement.every > 0 and (measurement.step0 + step + 1) % measurement.every == 0:
            accumulate_errors(X, measurement.observable, measurement.cl_ptr, measurement.cl_idx,
                              measurement.n_nodes, measurement.n_ctrl, measurement.errors, SCR,
                              measurement.period)
            measurement.count[0] += 1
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


def network_step(tab: Tableau, scratch: str = "ACC") -> list[str]:
    """The network driver's step for ``tab``: one stage buffer K1 and the running weighted sum S (K2),
    so the working set is X, T, K1, K2 (it matters once the network no longer fits in L2). Needs a
    tableau whose stages use only the previous stage (RK4 does). ``scratch``: the scratch arguments of
    ``net_deriv`` (an H coupling adds its buffer of H-values)."""
    if not _low_storage_ok(tab):
        raise ValueError(f"{tab.name}: the low-storage network step needs a[i][j] = 0 for j < i - 1")
    bmin = min(abs(c) for c in tab.b if c != 0.0)
    em = Emitter()
    for i in range(tab.stages):
        src = "X" if i == 0 else "T"
        em(f"net_deriv({src}, K1, P, eps, eta, indptr, indices, data, pin, {scratch})")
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


def _point_function(em: Emitter, header: str, model, exprs, result, uses_params: bool = True,
                    rename: dict | None = None) -> None:
    """A point function: unpack x (and p), the CSE'd program of ``exprs``, then ``result(values)``."""
    d, npar = model.dim, len(model.param_names)
    ren = _rename(model) if rename is None else rename
    lines, vals = ex.emit_program(exprs, ren)
    with em.block(header):
        em(f"{_tuple(f'x{i}' for i in range(d))} = x" if d > 1 else "x0 = x[0]")
        if uses_params:
            for k in range(npar):
                em(f"p{k} = p[{k}]")
        em(*lines)
        em(f"return {result(vals)}")
    em("")


def _as_coupling(model, coupling):
    from engine.coupling import parse_coupling

    return parse_coupling(model, coupling)


def generate_source(model, coupling, tableau: Tableau = RK4) -> str:
    """The kernel file for ``model`` with ``coupling`` (Gamma, or an :class:`engine.coupling.Coupling` of any
    kind): per-model point functions + the drivers. Raises InvalidInput on ``model.rhs`` (or ``coupling``)
    when the point functions would exceed the configured size.

    A matrix coupling generates exactly the text it always has (its trajectories, bitwise, and its cache
    key are those of the matrix-only generator); an H or G coupling adds its point functions (``h`` or
    ``g``, and ``hv``: DH(x) v for the tangent) and its own network functions."""
    c = _as_coupling(model, coupling)
    check_source_size(model)
    if c.kind != "matrix":
        check_coupling_size(model, c)
    d = model.dim
    # the tangent's coupling term: Gamma, DG(0) for a G (eq. 10 at global synchronisation), or DH(x) for an H
    tg = c.gamma if c.kind == "matrix" else c.msf_matrix() if c.kind == "g" else None
    g = None if tg is None else [[float(tg[a][b]) for b in range(d)] for a in range(d)]
    jac = [[model.jacobian[a][b] for b in range(d)] for a in range(d)]
    nz = [[not (e.op == "num" and e.args[0] == 0.0) for e in row] for row in jac]
    if c.kind == "matrix":
        src_comps = [b for b in range(d) if any(g[a][b] != 0.0 for a in range(d))]
    else:  # the buffer rows are the receiving components
        src_comps = list(c.receiving)

    em = Emitter()
    em("# Generated by engine.kernels.codegen from validated expression trees; do not edit.")
    # no user text and no model name: the right-hand sides are re-emitted from the validated trees, and
    # two models of one structure share this file (its text is its cache key)
    if c.kind == "matrix":
        em(f"# Gamma = {g!r}")
    else:
        em(f"# coupling {c.kind}: receiving components {list(c.receiving)!r}")
    em("import math", "import numpy as np", "from numba import njit",
       "from engine.kernels.runtime import accumulate_errors, finite_lane0", "")
    em(f"DIM = {d}", f"NPAR = {len(model.param_names)}", f"DISCRETE = {bool(model.discrete)}",
       f"NQ = {_num_sums(src_comps)}", "")
    _dimension_helpers(em, d)
    _param_helpers(em, len(model.param_names))

    # F(x)
    _point_function(em, "def f(x, p):", model, model.trees, _tuple)
    # DF(x) v - sg Gamma v (eq. 10): the Jacobian's non-zero entries are lane-invariant, LLVM hoists them
    flat = [jac[a][b] for a in range(d) for b in range(d) if nz[a][b]]
    pos = [(a, b) for a in range(d) for b in range(d) if nz[a][b]]
    if g is None:  # DH(x) v: its non-zero entries join the program of DF's
        hpos = [(a, b) for a in c.receiving for b in range(d)
                if not (c.jacobian[a][b].op == "num" and c.jacobian[a][b].args[0] == 0.0)]
        hflat = [c.jacobian[a][b] for a, b in hpos]
    else:
        hpos, hflat = [], []

    def jv_result(vals, with_gamma):
        comps = []
        hvals = vals[len(pos):]
        for a in range(d):
            terms = [f"{vals[q]} * v[{b}]" for q, (aa, b) in enumerate(pos) if aa == a]
            if not with_gamma:
                gterms = []
            elif g is not None:
                gterms = _gamma_terms(g, a)
            else:
                gterms = [f"{hvals[q]} * v[{b}]" for q, (aa, b) in enumerate(hpos) if aa == a]
            comp = _sum(terms)
            if with_gamma and gterms:
                comp = f"{comp} - sg * ({_sum(gterms)})"
            comps.append(comp)
        return _tuple(comps)

    _point_function(em, "def tangent(x, v, sg, p):", model, flat + hflat, lambda vals: jv_result(vals, True))
    _point_function(em, "def jv(x, v, p):", model, flat, lambda vals: jv_result(vals, False))
    if g is not None:
        em("def gv(v):", "    return " + _tuple(_sum(_gamma_terms(g, a)) for a in range(d)), "")
    else:  # DH(x) v, for the map's tangent (the coupling acts on the mapped state x = F(s_n))
        def hv_result(vals):
            return _tuple(_sum([f"{vals[q]} * v[{b}]" for q, (aa, b) in enumerate(hpos) if aa == a])
                          for a in range(d))
        _point_function(em, "def hv(x, v):", model, hflat, hv_result, uses_params=False)
    if c.kind != "matrix":  # H(x) or G(x_j - x_i), the receiving components only
        _point_function(em, f"def {c.kind}(x):", model, [c.trees[a] for a in src_comps], _tuple, uses_params=False,
                        rename=_coupling_rename(c))
    # f, jv, gv are strict (the network kernel's lanes must stay bitwise independent); tangent runs only
    # inside the MSF driver and shares its fast-math flags
    strict = ("f", "jv", "gv") if c.kind == "matrix" else ("f", "jv", "gv" if g is not None else "hv", c.kind)
    for name in strict:
        em(f"{name} = njit(cache=True, error_model='numpy')({name})")
    em(f"tangent = njit(cache=True, error_model='numpy', fastmath={_fm(MSF_FASTMATH)})(tangent)", "")

    # the MSF driver, its holes filled with the tableau's stages
    fill = Emitter(2)
    fill(*(MSF_MAP_STEP if model.discrete else MSF_FLOW_STEP))
    tang = Emitter(3)
    tang(*((MSF_MAP_TANGENT if g is not None else MSF_MAP_TANGENT_H) if model.discrete else MSF_TANGENT_STEP))
    em(MSF_DRIVER.format(fm=_fm(MSF_FASTMATH), base_step="\n".join(fill.lines),
                         tangent_step="\n".join(tang.lines)))
    em(RHS_FUNCTION)
    scratch = "ACC, HX" if c.kind == "h" else "ACC"
    if c.kind == "matrix":
        _network_functions(em, model, g, src_comps)
    elif c.kind == "h":
        _network_functions_h(em, model, src_comps)
    else:
        _network_functions_g(em, model, src_comps)
    step = Emitter(2)
    if model.discrete:
        step(f"net_map(X, K1, P, eps, eta, indptr, indices, data, pin, {scratch})")
    else:
        step(*network_step(tableau, scratch))
    alloc = "    ACC = np.empty((NQ, X.shape[2]))"
    if c.kind == "h":  # H of every node's state, once per node per stage; the neighbour sums then read it
        alloc += "\n    HX = np.empty((X.shape[0], NQ, X.shape[2]))"
    em(NETWORK_DRIVER.format(fm=_fm(FASTMATH), network_step="\n".join(step.lines), scratch=alloc))
    return em.text()


MSF_MAP_TANGENT_H = ["u = jv(X1, v, pp)", "v = axpy(u, -sg, hv(x, u))"]


def _coupling_rename(c) -> dict[str, str]:
    return {(f"{s}_d" if c.kind == "g" else s): f"x{i}" for i, s in enumerate(c.state)}


def check_coupling_size(model, coupling, limit: int | None = None, field: str = "coupling") -> int:
    """Characters of the point functions of an H or G coupling (the expressions and their derivatives), added
    to the model's own; InvalidInput(field) when the total exceeds ``limit`` (default: the configured
    ``max_source``). A matrix coupling adds nothing. Cheap: compiles nothing."""
    limit = _SOURCE_LIMIT["chars"] if limit is None else limit
    own = check_source_size(model, limit)
    c = coupling
    if c.kind == "matrix":
        return own
    exprs = [t for t in c.trees if t is not None] + [e for row in c.jacobian if row is not None for e in row]
    lines, _ = ex.emit_program(exprs, _coupling_rename(c))
    size = own + sum(len(s) + 1 for s in lines)
    if size > limit:
        raise InvalidInput(field, f"the generated kernel code would be {size} characters (limit {limit}): the "
                                  "coupling's expressions and their derivatives have too many distinct terms")
    return size


def _num_sums(src_comps) -> int:
    """Rows of the neighbour-sum buffer ACC: one per component Gamma reads (one row even for Gamma = 0)."""
    return max(1, len(src_comps))


def _emit_neighbour_sums(em: Emitter, src: str, src_comps, qidx, nq: int) -> None:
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


def _network_functions(em: Emitter, model, g, src_comps) -> None:
    """net_deriv (flows) or net_map (maps): neighbour sums of Gamma's non-zero columns, then F + coupling.

    Per model and Gamma because the neighbour sums are formed only for the components that Gamma reads
    (one pass over a node's links serves all of them)."""
    d = model.dim
    nq = _num_sums(src_comps)
    qidx = {b: q for q, b in enumerate(src_comps)}
    xs = _tuple(f"X[i, {a}, l]" for a in range(d))

    def neighbour_sums(src):
        _emit_neighbour_sums(em, src, src_comps, qidx, nq)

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


def _network_functions_h(em: Emitter, model, recv) -> None:
    """net_deriv / net_map of an H coupling: H(x_j) of every node once per stage (into HX, row q for the q-th
    receiving component), then the neighbour sums of HX: node i receives eps (sum_j A_ij H(x_j) +
    eta (H(x_pin(i)) - H(x_i))), with A's Laplacian diagonal that is eps sum_j w_ij (H(x_j) - H(x_i))."""
    d = model.dim
    nq = len(recv)
    rows = list(range(nq))
    ident = {q: q for q in rows}
    xs = _tuple(f"X[i, {a}, l]" for a in range(d))
    qof = {a: q for q, a in enumerate(recv)}

    def coupled(a, base):
        if a not in qof:
            return base
        q = qof[a]
        return f"{base} + e * (ACC[{q}, l] + et * (HX[c, {q}, l] - HX[i, {q}, l]))"

    em(_JIT.format(fm=_fm(FASTMATH)))
    kind = "net_map(X, FX" if model.discrete else "net_deriv(X, OUT"
    with em.block(f"def {kind}, P, eps, eta, indptr, indices, data, pin, ACC, HX):"):
        if not model.discrete:
            em("# eq. (1) with H, errata 3-4: F(x_i) + eps (sum_j A_ij H(x_j) + eta (H(x_pin(i)) - H(x_i)))",
               "nl = X.shape[2]")
            with em.block("for i in range(X.shape[0]):"):
                with em.block("for l in range(nl):"):
                    em(f"hx = h({xs})", *[f"HX[i, {q}, l] = hx[{q}]" for q in rows])
            with em.block("for i in range(X.shape[0]):"):
                _emit_neighbour_sums(em, "HX", rows, ident, nq)
                em("c = pin[i]", "p = params_row(P, i)")
                with em.block("for l in range(nl):"):
                    em(f"x = {xs}", "fx = f(x, p)", "e = eps[l]", "et = eta[l]")
                    em(*[f"OUT[i, {a}, l] = " + coupled(a, f"fx[{a}]") for a in range(d)])
        else:
            em("# coupled maps: x_i <- F(x_i) + eps (sum_j A_ij H(F(x_j)) + eta (H(F(x_pin(i))) - H(F(x_i))))",
               "nl = X.shape[2]")
            with em.block("for i in range(X.shape[0]):"):
                em("p = params_row(P, i)")
                with em.block("for l in range(nl):"):
                    em(f"fx = f({xs}, p)", *[f"FX[i, {a}, l] = fx[{a}]" for a in range(d)])
                    em("hx = h(fx)", *[f"HX[i, {q}, l] = hx[{q}]" for q in rows])
            with em.block("for i in range(X.shape[0]):"):
                _emit_neighbour_sums(em, "HX", rows, ident, nq)
                em("c = pin[i]")
                with em.block("for l in range(nl):"):
                    em("e = eps[l]", "et = eta[l]")
                    em(*[f"X[i, {a}, l] = " + coupled(a, f"FX[i, {a}, l]") for a in range(d)])
    em("")


def _network_functions_g(em: Emitter, model, recv) -> None:
    """net_deriv / net_map of a difference coupling G: per link eps w_ij G(x_j - x_i) (A's diagonal is skipped,
    G(0) = 0), and the pin eta eps G(x_pin(i) - x_i). G reads differences, so there is nothing to share
    between a node's links: one evaluation per link and lane."""
    d = model.dim
    nq = len(recv)
    qof = {a: q for q, a in enumerate(recv)}
    src = "FX" if model.discrete else "X"
    diff = lambda j: _tuple(f"{src}[{j}, {a}, l] - {src}[i, {a}, l]" for a in range(d))  # noqa: E731
    zero = _tuple("0.0" for _ in range(nq))

    def coupled(a, base):
        if a not in qof:
            return base
        q = qof[a]
        return f"{base} + e * (ACC[{q}, l] + et * gp[{q}])"

    em(_JIT.format(fm=_fm(FASTMATH)))
    kind = "net_map(X, FX" if model.discrete else "net_deriv(X, OUT"
    with em.block(f"def {kind}, P, eps, eta, indptr, indices, data, pin, ACC):"):
        em("# eq. (1) with G, errata 3-4: F(x_i) + eps (sum_j A_ij G(x_j - x_i) + eta G(x_pin(i) - x_i))",
           "nl = X.shape[2]")
        if model.discrete:
            xs = _tuple(f"X[i, {a}, l]" for a in range(d))
            with em.block("for i in range(X.shape[0]):"):
                em("p = params_row(P, i)")
                with em.block("for l in range(nl):"):
                    em(f"fx = f({xs}, p)", *[f"FX[i, {a}, l] = fx[{a}]" for a in range(d)])
        with em.block("for i in range(X.shape[0]):"):
            with em.block("for l in range(nl):"):
                em(*[f"ACC[{q}, l] = 0.0" for q in range(nq)])
            with em.block("for kk in range(indptr[i], indptr[i + 1]):"):
                em("j = indices[kk]")
                with em.block("if j != i:"):
                    em("wt = data[kk]")
                    with em.block("for l in range(nl):"):
                        em(f"gd = g({diff('j')})", *[f"ACC[{q}, l] += wt * gd[{q}]" for q in range(nq)])
            em("c = pin[i]")
            if not model.discrete:
                em("p = params_row(P, i)")
            with em.block("for l in range(nl):"):
                em("e = eps[l]", "et = eta[l]", f"gp = g({diff('c')}) if c != i else {zero}")
                if model.discrete:
                    em(*[f"X[i, {a}, l] = " + coupled(a, f"FX[i, {a}, l]") for a in range(d)])
                else:
                    em(f"x = {_tuple(f'X[i, {a}, l]' for a in range(d))}", "fx = f(x, p)")
                    em(*[f"OUT[i, {a}, l] = " + coupled(a, f"fx[{a}]") for a in range(d)])
    em("")
