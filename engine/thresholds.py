"""Critical coupling and pinning strengths from mode spectra and the MSF (paper Sec. III, eqs. 12, 13, 29).

A mode with eigenvalue ``lambda <= 0`` of the coupling matrix is stable when ``sigma = -eps * lambda`` lies
where the master stability function is negative (eq. 10). Pinning every node to its controller with
strength ``eta * eps`` shifts every eigenvalue of B and D by ``-eta`` (eq. 11), so a mode needs
``eps * (|lambda| + eta)`` in the stable region. This module does that arithmetic for both shapes of MSF:

- ``Stability.threshold(sigma_c)``: stable for ``sigma > sigma_c`` (Lorenz, x -> y: sigma_c ~ 8.3);
- ``Stability.bounded([(sigma_1, sigma_2), ...])``: stable on bounded intervals (Sec. III's remark).

Intervals are open; ``None`` as an upper end means +infinity. No value here is ever NaN or infinite: where
there is no finite answer the functions return ``None`` and say why.

:func:`pattern_thresholds` puts it together for one pattern: from the transverse and synchronous spectra to
``lambda_min``, ``lambda^s_2``, the uncontrolled epsilon window, eqs. (12), (13) and (29), each null with its
reason. ``engine.analysis.analyze`` and ``engine.catalogue`` both call it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Mapping, Sequence

import numpy as np

from engine import _validate as check
from engine.errors import InvalidInput

__all__ = ["Stability", "eta_intervals", "epsilon_intervals", "first_point", "Interval", "PatternThresholds",
           "BlockThreshold", "ClusterThreshold", "SharedModes", "shared_modes", "pattern_thresholds",
           "set_thresholds", "out_of_scope"]

Interval = tuple  # (lo: float, hi: float | None)

#: The reason of every threshold that is null because no stability (eq. 10's MSF or its summary) was given.
NEEDS_STABILITY = "needs the stability of the node model (sigma_c, stable intervals or a model)"
_NEEDS_BOTH = "needs stability and epsilon"


@dataclass(frozen=True)
class Stability:
    """Where the MSF is negative: a union of open intervals ``(lo, hi)`` of sigma, ``hi=None`` for +inf.

    ``global_only``: why the MSF holds only at global synchronisation (a difference coupling G whose DG is
    not constant: DG(y_m - y_l) differs between cluster pairs), else None; eqs. (12)-(13) of a pattern with
    several clusters are then null with this reason (``engine.analysis``, ``engine.catalogue``)."""

    intervals: tuple
    global_only: str | None = None

    def scoped(self, reason: str | None) -> "Stability":
        """This stable region, holding only at global synchronisation for ``reason`` (None: everywhere)."""
        return Stability(self.intervals, reason)

    @classmethod
    def threshold(cls, sigma_c: float, *, field: str = "stability.sigma_c") -> "Stability":
        """Stable for every ``sigma > sigma_c``."""
        return cls(((check.nonnegative(field, sigma_c, subject="sigma_c"), None),))

    @classmethod
    def bounded(cls, intervals: Iterable[Sequence], *, field: str = "stability.intervals") -> "Stability":
        """Stable on the given disjoint intervals (sorted on return); the last may be unbounded."""
        out = []
        for k, iv in enumerate(intervals):
            f = f"{field}[{k}]"
            if len(iv) != 2:
                raise InvalidInput(f, "an interval is [lo, hi] (hi may be null for +infinity)")
            lo, hi = iv
            lo = check.nonnegative(f, lo, subject="lower end")
            hi = None if hi is None else check.finite(f, hi, lo=lo, lo_open=True, subject="upper end (or null)")
            out.append((lo, hi))
        if not out:
            raise InvalidInput(field, "give at least one stable interval")
        out.sort()
        for k in range(1, len(out)):
            if out[k - 1][1] is None or out[k - 1][1] > out[k][0]:
                raise InvalidInput(field, f"intervals {out[k - 1]} and {out[k]} overlap")
        return cls(tuple(out))

    @property
    def sigma_c(self) -> float | None:
        """sigma_c when the stable region is a single half-line ``(sigma_c, inf)``, else None."""
        if len(self.intervals) == 1 and self.intervals[0][1] is None:
            return self.intervals[0][0]
        return None

    def check_epsilon(self, epsilon: float, field: str = "epsilon") -> None:
        """InvalidInput on ``field`` unless every end of the stable region over epsilon is a finite number:
        eqs. (12), (13) read the region in units of eta = sigma / epsilon."""
        if not all(math.isfinite(lo / epsilon) and (hi is None or math.isfinite(hi / epsilon))
                   for lo, hi in self.intervals):
            raise InvalidInput(field, f"the stable region divided by epsilon = {epsilon:g} overflows double "
                                      "precision: epsilon is too small for this MSF")


def _intersect(a: list, b: list) -> list:
    out = []
    for lo1, hi1 in a:
        for lo2, hi2 in b:
            lo = max(lo1, lo2)
            hi = hi1 if hi2 is None else (hi2 if hi1 is None else min(hi1, hi2))
            if hi is None or hi > lo:
                out.append((lo, hi))
    return sorted(out)


def _distinct(values: np.ndarray) -> np.ndarray:
    """Distinct magnitudes, to 12 digits relative to the largest (not absolute: every eigenvalue scales
    with the weights, which may be tiny)."""
    values = np.abs(np.asarray(values, dtype=np.float64))
    if not values.size:
        return values
    top = float(values.max())
    digits = 12 - math.floor(math.log10(top)) if top > 0 else 12
    return np.unique(np.round(values, digits))


def eta_intervals(magnitudes: np.ndarray, stability: Stability, epsilon: float) -> list:
    """The pinning strengths ``eta >= 0`` for which every mode ``|lambda|`` in ``magnitudes`` is stable.

    Mode ``|lambda|`` is stable under pinning when ``eps * (|lambda| + eta)`` is in a stable interval,
    i.e. ``eta`` in ``(lo/eps - |lambda|, hi/eps - |lambda|)``. With the transverse eigenvalues of B this is
    the set that *induces* the pattern (eq. 12: ``eta > sigma_c/eps - lambda_min``); with those of B and D
    (D contains 0) the set that *controls* it (eq. 13: ``eta > sigma_c/eps``); with one block's, eq. (29).
    """
    result = [(0.0, None)]
    for a in _distinct(magnitudes):
        allowed = [(lo / epsilon - a, None if hi is None else hi / epsilon - a) for lo, hi in stability.intervals]
        result = _intersect(result, allowed)
        if not result:
            break
    return [(max(lo, 0.0), hi) for lo, hi in result]


def epsilon_intervals(magnitudes: np.ndarray, stability: Stability) -> list:
    """Coupling strengths ``eps > 0`` for which every mode in ``magnitudes`` is stable without control.

    A zero magnitude is a mode no coupling can stabilise (``sigma = 0`` is outside every open stable
    interval): the result is then empty. Callers leave out the synchronous manifold's own zero mode;
    further zeros are disconnected parts (a second zero of D, a zero of B). Raises OverflowError when an
    end of the window is beyond double precision (a huge stable region over a tiny eigenvalue)."""
    result = [(0.0, None)]
    for a in _distinct(magnitudes):
        if a == 0:
            return []
        allowed = [(lo / a, None if hi is None else hi / a) for lo, hi in stability.intervals]
        if not all(math.isfinite(lo) and (hi is None or math.isfinite(hi)) for lo, hi in allowed):
            raise OverflowError(f"the stable region divided by |lambda| = {a:.3g} overflows double precision")
        result = _intersect(result, allowed)
        if not result:
            break
    return result


def subtract(a: list, b: list) -> list:
    """Set difference of two unions of open intervals (``a`` minus ``b``)."""
    out = list(a)
    for lo2, hi2 in b:
        nxt = []
        for lo1, hi1 in out:
            if lo1 < lo2:  # part below b's interval
                top = lo2 if hi1 is None else min(hi1, lo2)
                if top > lo1:
                    nxt.append((lo1, top))
            if hi2 is not None and (hi1 is None or hi1 > hi2):  # part above
                bottom = max(lo1, hi2)
                nxt.append((bottom, hi1))
        out = nxt
    return sorted(out)


def first_point(intervals: list) -> float | None:
    """The infimum of a union of intervals (the threshold), or None when it is empty."""
    return float(intervals[0][0]) if intervals else None


def _epsilon_intervals(magnitudes: np.ndarray, stability: Stability) -> list:
    """epsilon_intervals, with an overflow reported against the stability input."""
    try:
        return epsilon_intervals(magnitudes, stability)
    except OverflowError as exc:
        raise InvalidInput("stability", f"{exc}: the stable region's ends are too large for this "
                                        "network's eigenvalues") from None


@dataclass(frozen=True, eq=False)
class SharedModes:
    """Synchronous modes that many patterns share, with where they are stable, worked out once (the
    catalogue's: the orbit pattern's D and the other factors' blocks, see :mod:`engine.catalogue`)."""

    magnitudes: np.ndarray  # |lambda|; only their smallest and largest are read besides the intervals
    epsilon_intervals: list | None  # epsilon_intervals(magnitudes); None without a stability
    eta_intervals: list | None  # eta_intervals(magnitudes); None without a stability and an epsilon


def shared_modes(magnitudes: np.ndarray, stability: Stability | None, epsilon: float | None) -> SharedModes:
    """:class:`SharedModes` of ``magnitudes`` under ``stability`` at ``epsilon``."""
    magnitudes = np.abs(np.asarray(magnitudes, dtype=np.float64))
    eps_iv = eta_iv = None
    if stability is not None:
        eps_iv = _epsilon_intervals(magnitudes, stability)
        if epsilon is not None:
            stability.check_epsilon(epsilon)
            eta_iv = eta_intervals(magnitudes, stability, epsilon)
    return SharedModes(magnitudes, eps_iv, eta_iv)


@dataclass(frozen=True, eq=False)
class BlockThreshold:
    """Pinning strength that synchronises one transverse block (eq. 29), or None with the reason in
    ``reasons``."""

    clusters: tuple
    eta: float | None


@dataclass(frozen=True, eq=False)
class ClusterThreshold:
    """Pinning strength that synchronises one cluster: eq. (29) for every finest transverse block touching
    it at once (for a threshold MSF, the worst of those blocks). None with the reason in ``reasons``."""

    cluster: int
    eta: float | None


@dataclass(frozen=True, eq=False)
class PatternThresholds:
    """What :func:`pattern_thresholds` gives. Field names are the wire fields of ``POST /v1/analyses``.
    Every None comes with ``reasons[field]`` (``block_thresholds[k]``, ``cluster_thresholds[k]`` for the
    k-th entry)."""

    lambda_min: float | None
    lambda_s2: float | None
    structurally_stable: bool | None
    epsilon_window: tuple | None
    eta_induce: float | None
    eta_control: float | None
    eta_induce_intervals: tuple | None
    eta_control_intervals: tuple | None
    block_thresholds: tuple  # BlockThreshold per block given
    cluster_thresholds: tuple  # ClusterThreshold per cluster given, by index
    reasons: dict


def _as_tuple(intervals: list) -> tuple:
    return tuple((float(lo), None if hi is None else float(hi)) for lo, hi in intervals)


def set_thresholds(mode_sets: Sequence[np.ndarray], stability: Stability | None, epsilon: float | None,
                   name: str) -> tuple[tuple, dict]:
    """Eq. (29) for each set of modes: the smallest pinning strength that stabilises all of them, with the
    reasons of the nulls under ``name[k]`` (``name`` alone when stability or epsilon is missing).

    A threshold MSF needs only the smallest ``|lambda|`` (``sigma_c/eps - min |lambda|``, clipped at 0);
    other shapes go through :func:`eta_intervals`, once per distinct set of modes (finest blocks repeat).
    """
    if stability is None or epsilon is None:
        return (), {name: _NEEDS_BOTH}
    if stability.sigma_c is not None:
        low = stability.sigma_c / epsilon
        # min |lambda| of every set by one reduceat (10^5 sets at 10^6 nodes: a numpy call each took ~1 s)
        sizes = np.fromiter((np.size(m) for m in mode_sets), dtype=np.int64, count=len(mode_sets))
        if not sizes.size or not sizes.all():  # nothing, or an empty set (np.min raises on it, as before)
            return tuple(max(low - float(np.min(np.abs(m))), 0.0) for m in mode_sets), {}
        smallest = np.minimum.reduceat(np.abs(np.concatenate([np.ravel(m) for m in mode_sets])),
                                       np.cumsum(sizes) - sizes)
        return tuple(np.maximum(low - smallest, 0.0).tolist()), {}
    cache: dict = {}
    etas = []
    reasons = {}
    for k, m in enumerate(mode_sets):
        key = np.unique(np.round(np.abs(m), 12)).tobytes()
        if key not in cache:
            cache[key] = first_point(eta_intervals(m, stability, epsilon))
        etas.append(cache[key])
        if cache[key] is None:
            reasons[f"{name}[{k}]"] = (f"its modes span more than any stable interval of the MSF at "
                                       f"epsilon = {epsilon:g}")
    return tuple(etas), reasons


def out_of_scope(reasons: Mapping[str, str], why: str) -> dict:
    """``reasons`` with every "needs a stability" replaced by ``why`` (a stability that does not apply to the
    pattern: :attr:`Stability.global_only`)."""
    return {k: (why if v in (NEEDS_STABILITY, _NEEDS_BOTH) else v) for k, v in reasons.items()}


def pattern_thresholds(transverse: np.ndarray, synchronous: np.ndarray, stability: Stability | None,
                       epsilon: float | None, *, blocks: Sequence | None = None,
                       clusters: Mapping[int, np.ndarray] | None = None, shared: SharedModes | None = None,
                       disconnected: str | None = None) -> PatternThresholds:
    """The thresholds of one pattern from its spectra (Sec. III).

    Parameters
    ----------
    transverse : array
        Every transverse eigenvalue (of B); only magnitudes are read.
    synchronous : array
        The synchronous eigenvalues (of D) *without* the synchronous manifold's own zero; with ``shared``,
        the part that ``shared`` does not hold.
    stability, epsilon
        Where the MSF is negative, and the coupling strength. Without a stability every threshold is null;
        without epsilon only the epsilon window is given.
    blocks, clusters : optional
        Sets of modes for eq. (29): the finest transverse blocks (``engine.modes.TransverseBlock``: their
        ``clusters`` and ``eigenvalues``), and for each cluster (by index) the eigenvalues of the finest
        blocks touching it.
    shared : SharedModes, optional
        More synchronous modes, whose stable ranges are already known.
    disconnected : str, optional
        Why the pattern is structurally unstable whatever the spectra say (a disconnected network: some
        zero eigenvalue beyond the manifold's own); ``structurally_stable`` is then False with this reason.

    Returns
    -------
    PatternThresholds
        ``lambda_min`` is the smallest ``|lambda|`` over the transverse modes (erratum 7), ``lambda_s2`` the
        smallest over the synchronous ones; the epsilon window is where every transverse mode and not every
        synchronous one is stable. ``eta_induce`` is eq. (12) (``sigma_c/eps - lambda_min`` for a threshold
        MSF), ``eta_control`` eq. (13) (``sigma_c/eps``: every mode, D's zero included), both clipped at 0;
        for a bounded MSF, the smallest strengths of ``eta_induce_intervals`` / ``eta_control_intervals``.
    """
    reasons: dict[str, str] = {}
    transverse = np.abs(np.asarray(transverse, dtype=np.float64))
    synchronous = np.abs(np.asarray(synchronous, dtype=np.float64))
    lambda_min = float(transverse.min()) if transverse.size else None
    if lambda_min is None:
        reasons["lambda_min"] = "no transverse modes: every cluster has a single node"
    sync_all = synchronous if shared is None else np.concatenate([synchronous, shared.magnitudes])
    lambda_s2 = float(sync_all.min()) if sync_all.size else None
    if lambda_s2 is None:
        reasons["lambda_s2"] = "one cluster (global synchronization): D has only the zero eigenvalue"
    if disconnected is not None:
        structurally_stable = False
        reasons["structurally_stable"] = disconnected
    elif lambda_min is not None and lambda_s2 is not None:
        structurally_stable = lambda_s2 < lambda_min
    else:
        structurally_stable = None
        reasons["structurally_stable"] = reasons.get("lambda_min") or reasons["lambda_s2"]

    window = eta_induce = eta_control = induce_iv = control_iv = None
    block_thresholds: tuple = ()
    cluster_thresholds: tuple = ()
    if stability is None:
        for key in ("epsilon_window", "eta_induce", "eta_control"):
            reasons[key] = NEEDS_STABILITY
    else:
        # Uncontrolled window (Sec. III): all transverse modes stable, some synchronous mode not.
        if lambda_min is None:
            reasons["epsilon_window"] = reasons["lambda_min"]
        else:
            stable_t = _epsilon_intervals(transverse, stability)
            if lambda_s2 is None:
                w = stable_t
            else:
                stable_s = _epsilon_intervals(synchronous, stability)
                if shared is not None:
                    stable_s = _intersect(stable_s, shared.epsilon_intervals)
                w = subtract(stable_t, stable_s)
            if w:
                window = _as_tuple(w[:1])[0]
            elif lambda_min == 0:
                reasons["epsilon_window"] = ("a transverse eigenvalue is 0 (components mapped onto each other): "
                                             "no coupling strength stabilises that mode without control")
            elif structurally_stable is False:
                reasons["epsilon_window"] = (
                    f"structurally unstable: |lambda^s_2| = {lambda_s2:.6g} >= lambda_min = {lambda_min:.6g}, "
                    "so the transverse modes stabilise only after the synchronous ones (global sync)")
            else:
                reasons["epsilon_window"] = "no coupling strength stabilises every transverse mode alone"
        if epsilon is None:
            reasons["eta_induce"] = reasons["eta_control"] = "needs the coupling strength epsilon"
        else:
            stability.check_epsilon(epsilon)
            every = np.concatenate([transverse, synchronous, [0.0]])  # D's zero mode: eq. (13)
            control = eta_intervals(every, stability, epsilon)
            if shared is not None:
                control = _intersect(control, shared.eta_intervals)
            control_iv = _as_tuple(control)
            eta_control = first_point(control)
            if eta_control is None:
                top = max(float(every.max()), float(shared.magnitudes.max()) if shared is not None
                          and shared.magnitudes.size else 0.0)
                reasons["eta_control"] = (
                    f"not controllable at epsilon = {epsilon:g}: the shifted modes span "
                    f"{epsilon * top:.6g} in sigma, wider than any stable interval")
            if transverse.size:
                induce = eta_intervals(transverse, stability, epsilon)
                induce_iv = _as_tuple(induce)
                eta_induce = first_point(induce)
                if eta_induce is None:
                    reasons["eta_induce"] = (
                        f"not inducible at epsilon = {epsilon:g}: the transverse modes span more than any "
                        "stable interval of the MSF")
            else:
                reasons["eta_induce"] = reasons["lambda_min"]
    if blocks is not None:
        etas, why = set_thresholds([b.eigenvalues for b in blocks], stability, epsilon, "block_thresholds")
        block_thresholds = tuple(BlockThreshold(b.clusters, eta) for b, eta in zip(blocks, etas))
        reasons.update(why)
    if clusters is not None:
        order = sorted(clusters)
        etas, why = set_thresholds([clusters[l] for l in order], stability, epsilon, "cluster_thresholds")
        cluster_thresholds = tuple(ClusterThreshold(l, eta) for l, eta in zip(order, etas))
        reasons.update(why)
    return PatternThresholds(lambda_min, lambda_s2, structurally_stable, window, eta_induce, eta_control,
                             induce_iv, control_iv, block_thresholds, cluster_thresholds, reasons)
