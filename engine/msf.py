"""Master stability function (paper eq. 10) and the critical coupling sigma_c.

Lambda(sigma) is the largest Lyapunov exponent of dy' = [DF(s) - sigma*Gamma] dy along a trajectory s(t)
of one uncoupled node. All sigma values of the grid share one base trajectory: the compiled kernel
advances s(t) once per RK4 step (stages and Jacobians shared) and every tangent vector with it, each
renormalised every few steps (Benettin's method). For a map (``model.discrete``) the variational equation
is dy_{n+1} = (I - sigma*Gamma) DF(s_n) dy_n (coupling acts on the mapped states, see ``engine.models``).

A coupling function H (``engine.coupling``) replaces Gamma by DH(s) along the same trajectory:
dy' = [DF(s) - sigma*DH(s)] dy (a map: (I - sigma*DH(F(s_n))) DF(s_n) dy_n), with DH the symbolic
derivative. A difference coupling G couples two synchronous nodes through DG(0) (their difference is 0),
so the MSF of global synchronisation is that of the constant Gamma = DG(0) (:func:`msf_coupling`).

The standard error of each point comes from splitting the measuring time into batches. Sign changes of
Lambda on the grid are refined by a second pass over the same base trajectory (same seed) with points
inside each bracket; a crossing is then located by linear interpolation and its uncertainty combines the
final bracket width with the statistical error of Lambda divided by the slope.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np
from numba.core.errors import NumbaError

from engine import _validate as check
from engine import kernels
from engine import cost
from engine.errors import InvalidInput, ModelDiverged
from engine.coupling import Coupling, matrix_coupling, parse_coupling
from engine.models import NodeModel, coupling_matrix  # noqa: F401 (coupling_matrix re-exported)

__all__ = ["MSFResult", "master_stability", "ModelDiverged", "lyapunov_curve", "msf_coupling"]

_REFINE_POINTS = cost.MSF_REFINE_POINTS  # interior points per bracketed sign change (priced by engine.cost)
_RENORM_EVERY = 10  # steps between renormalisations of the tangent vectors
_CACHE: "OrderedDict[tuple, MSFResult]" = OrderedDict()
_CACHE_SIZE = 64


@dataclass(frozen=True)
class MSFResult:
    """Lambda(sigma) on a grid (eq. 10), the stable intervals and sigma_c.

    stable_intervals: maximal runs with Lambda < 0, ends refined; ``hi=None`` when the run reaches the
    end of the grid (read as +infinity, syncpin.wire). sigma_c: the lower end of that last, unbounded
    interval (Lambda < 0 for sigma > sigma_c), else None. Uncertainties are one-sided half widths.
    """

    sigma: np.ndarray
    exponent: np.ndarray
    stderr: np.ndarray
    stable_intervals: tuple
    sigma_c: float | None
    sigma_c_uncertainty: float | None
    interval_uncertainties: tuple  # (lo_unc | None, hi_unc | None) per interval
    dt: float
    settings: dict
    reasons: dict = field(default_factory=dict)  # why sigma_c (or an uncertainty) is None or only a bound


def _initial_state(model: NodeModel, rng) -> np.ndarray:
    box = np.array(model.initial, dtype=np.float64)
    return rng.uniform(box[:, 0], box[:, 1])


def lyapunov_curve(model: NodeModel, gamma, sigmas: np.ndarray, *, t_transient: float,
                   t_measure: float, seed: int = 0, dt: float | None = None, num_batches: int = 10):
    """Lambda(sigma) and its batch standard error for each sigma (one pass, shared base trajectory).

    Returns (mean[L], stderr[L], batches[num_batches, L]). Raises ModelDiverged if the base trajectory
    or a tangent vector becomes non-finite.
    """
    mod = kernels.load(model, gamma)
    dt = 1.0 if model.discrete else float(dt or model.dt)
    rng = np.random.default_rng(seed)
    s = _initial_state(model, rng)
    P = np.array(model.param_values, dtype=np.float64)
    sig = np.ascontiguousarray(sigmas, dtype=np.float64)
    nl = sig.size
    # the same initial tangent vector in every lane: Lambda(sigma) then does not depend on the grid
    v0 = rng.standard_normal(model.dim)
    v0 /= np.linalg.norm(v0)
    V = np.ascontiguousarray(np.repeat(v0[:, None], nl, axis=1))
    logacc = np.zeros(nl)
    n_tr = int(round(t_transient / dt))
    n_batch = max(1, int(round(t_measure / dt / num_batches)))

    def run(n):
        if n <= 0:
            return
        try:
            status = mod.msf_run(s, P, sig, V, logacc, dt, n, _RENORM_EVERY)
        except NumbaError:
            # the first call compiles; the compiler's message names our generated code, not the user's input
            raise InvalidInput("model", "the model's kernel could not be compiled (the expressions are valid, "
                                        "but the compiler refused the generated code); simplify the "
                                        "right-hand sides") from None
        # checked here as well: the kernel's own checks end a diverging run early, but under its fast-math
        # flags LLVM may fold an isfinite test on a value it derived; these arrays are tiny
        if status == 0 and not np.all(np.isfinite(s)):
            status = 1
        elif status == 0 and not np.all(np.isfinite(V)):
            status = 2
        if status == 1:
            raise ModelDiverged("model", f"the trajectory of {model.name} diverged (non-finite state); "
                                         "check the parameters and the initial box")
        if status == 2:
            # a tangent vector grew by more than 1e308 within one renormalisation interval: either Lambda
            # is beyond measuring at these sigma, or the trajectory is escaping faster than the state check
            # (every few steps) sees it; both are a divergence of the model's variational equation
            raise ModelDiverged("model", f"the variational equation of {model.name} diverged: a tangent vector "
                                         "overflowed (Lambda too large to measure at these sigma values, or the "
                                         "trajectory itself escaping)")

    run(n_tr)
    batches = np.empty((num_batches, nl))
    for b in range(num_batches):
        logacc[:] = 0.0
        run(n_batch)
        batches[b] = logacc / (n_batch * dt)
    mean = batches.mean(axis=0)
    stderr = batches.std(axis=0, ddof=1) / math.sqrt(num_batches) if num_batches > 1 else np.zeros(nl)
    return mean, stderr, batches


def msf_coupling(model: NodeModel, coupling, field: str = "coupling") -> Coupling:
    """The coupling of eq. (10) for ``coupling`` in any form: Gamma, an H (DH(s) along the trajectory), or
    for a G the matrix DG(0) of global synchronisation (InvalidInput naming ``field`` when DG(0) = 0: the
    linearised coupling then vanishes and no sigma synchronises)."""
    c = parse_coupling(model, coupling, field)
    if c.kind == "g":
        g0 = c.msf_matrix()
        if not np.any(g0):
            raise InvalidInput(f"{field}.g", "DG(0) = 0: at synchronisation the linearised coupling vanishes, so "
                                             "the master stability function (eq. 10) has no coupling term")
        return matrix_coupling(g0, model.dim, field)
    return c


def master_stability(model: NodeModel, coupling, sigma_range=(0.0, 20.0), num_points: int = 81,
                     t_transient: float = 100.0, t_measure: float = 1000.0, seed: int = 0, *,
                     dt: float | None = None, num_batches: int = 10, refine: bool = True) -> MSFResult:
    """The master stability function Lambda(sigma) of eq. (10), its stable intervals and sigma_c.

    ``coupling`` is Gamma (H(x) = Gamma x), an H or a G in any form of ``engine.coupling``
    (see :func:`msf_coupling`). Times are in the model's time units (iterations for a map).
    Results are cached by (model structure and parameters, Gamma, all settings).
    Raises InvalidInput for bad settings and ModelDiverged (on ``model``; engine.errors) when the
    model's trajectory becomes non-finite.
    """
    if not isinstance(model, NodeModel):
        raise InvalidInput("model", "must be a NodeModel (engine.models.get_model / custom_model)")
    gamma = msf_coupling(model, coupling)
    try:
        lo, hi = (float(v) for v in sigma_range)
    except (TypeError, ValueError):
        raise InvalidInput("sigma_range", "must be two numbers [lo, hi]") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or not lo < hi:
        raise InvalidInput("sigma_range", "must be two finite numbers with lo < hi")
    num_points = check.integer("num_points", num_points, lo=2, hi=2001)
    t_transient = check.nonnegative("t_transient", t_transient)
    t_measure = check.positive("t_measure", t_measure)
    if dt is not None:
        dt = check.positive("dt", dt)
        if dt > 0.1:
            raise InvalidInput("dt", "must be at most 0.1 for RK4 on a chaotic flow")
    if not isinstance(num_batches, int) or not 2 <= num_batches <= 100:
        raise InvalidInput("num_batches", "must be an integer between 2 and 100")
    step = 1.0 if model.discrete else (dt or model.dt)
    if t_measure / step < num_batches:
        raise InvalidInput("t_measure", f"too short: needs at least {num_batches} steps")
    cost.msf_cost(model, num_points=num_points, t_transient=t_transient, t_measure=t_measure, dt=dt)  # its limit

    key = (model.key, gamma.kind, gamma.key, lo, hi, int(num_points), t_transient, t_measure, int(seed), dt,
           num_batches, refine)
    hit = _CACHE.get(key)
    if hit is not None:
        _CACHE.move_to_end(key)
        return hit

    sigma = np.linspace(lo, hi, int(num_points))
    opts = dict(t_transient=t_transient, t_measure=t_measure, seed=seed, dt=dt, num_batches=num_batches)
    mean, se, _ = lyapunov_curve(model, gamma, sigma, **opts)

    # sign changes of Lambda on the grid: refine each bracket in one more pass
    neg = mean < 0
    brackets = [k for k in range(len(sigma) - 1) if neg[k] != neg[k + 1]]
    crossings = {}
    if brackets:
        if refine:
            extra = np.concatenate([np.linspace(sigma[k], sigma[k + 1], _REFINE_POINTS + 2)[1:-1] for k in brackets])
            emean, ese, _ = lyapunov_curve(model, gamma, extra, **opts)
        for bi, k in enumerate(brackets):
            if refine:
                xs = np.concatenate([[sigma[k]], extra[bi * _REFINE_POINTS:(bi + 1) * _REFINE_POINTS], [sigma[k + 1]]])
                ys = np.concatenate([[mean[k]], emean[bi * _REFINE_POINTS:(bi + 1) * _REFINE_POINTS], [mean[k + 1]]])
                es = np.concatenate([[se[k]], ese[bi * _REFINE_POINTS:(bi + 1) * _REFINE_POINTS], [se[k + 1]]])
            else:
                xs, ys, es = sigma[k:k + 2], mean[k:k + 2], se[k:k + 2]
            crossings[k] = _locate(xs, ys, es, going_negative=not neg[k])

    intervals, uncs = [], []
    k = 0
    n = len(sigma)
    while k < n:
        if not neg[k]:
            k += 1
            continue
        start = k
        while k < n and neg[k]:
            k += 1
        if start == 0:
            a, ua = float(sigma[0]), None
        else:
            a, ua = crossings[start - 1]
        if k == n:
            b, ub = None, None
        else:
            b, ub = crossings[k - 1]
        intervals.append((a, b))
        uncs.append((ua, ub))
    sigma_c = sigma_c_unc = None
    reasons = {}
    if intervals and intervals[-1][1] is None:
        sigma_c, sigma_c_unc = intervals[-1][0], uncs[-1][0]
        if sigma_c_unc is None:
            reasons["sigma_c"] = (f"Lambda < 0 already at the lower end of sigma_range: the true sigma_c is at most "
                                  f"{sigma_c:g}; widen sigma_range to locate it")
    elif intervals:
        reasons["sigma_c"] = "Lambda < 0 only on bounded intervals of sigma_range (see stable_intervals)"
    else:
        reasons["sigma_c"] = "Lambda >= 0 on the whole sigma_range: no stable interval found"
    res = MSFResult(
        sigma=sigma, exponent=mean, stderr=se, stable_intervals=tuple(intervals), sigma_c=sigma_c,
        sigma_c_uncertainty=sigma_c_unc, interval_uncertainties=tuple(uncs), reasons=reasons,
        dt=1.0 if model.discrete else float(dt or model.dt),
        settings=dict(sigma_range=(lo, hi), num_points=int(num_points), **opts),
    )
    for arr in (res.sigma, res.exponent, res.stderr):
        arr.setflags(write=False)
    _CACHE[key] = res
    if len(_CACHE) > _CACHE_SIZE:
        _CACHE.popitem(last=False)
    return res


def _locate(xs, ys, es, going_negative: bool):
    """Zero of Lambda within a refined bracket: (sigma*, uncertainty)."""
    neg = ys < 0
    # the crossing nearest the bracket's side that matches the grid's sign change
    idx = [i for i in range(len(xs) - 1) if neg[i] != neg[i + 1] and neg[i + 1] == going_negative]
    if not idx:  # noise in the refined pass: fall back to the whole bracket
        idx = [0]
        i0, i1 = 0, len(xs) - 1
    else:
        i0 = idx[0]
        i1 = i0 + 1
    x0, x1, y0, y1 = xs[i0], xs[i1], ys[i0], ys[i1]
    z = x0 + (x1 - x0) * (y0 / (y0 - y1)) if y0 != y1 else 0.5 * (x0 + x1)
    slope = abs((y1 - y0) / (x1 - x0)) if x1 != x0 else 0.0
    e = max(es[i0], es[i1])
    stat = 2.0 * e / slope if slope > 0 else (x1 - x0)
    # several sign changes inside one bracket = Lambda within noise of 0: widen to cover them all
    allc = [i for i in range(len(xs) - 1) if neg[i] != neg[i + 1]]
    spread = (xs[allc[-1] + 1] - xs[allc[0]]) / 2 if len(allc) > 1 else 0.0
    unc = max(0.5 * (x1 - x0), min(stat, xs[-1] - xs[0]), spread)
    return float(z), float(unc)
