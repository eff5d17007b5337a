"""Critical coupling and pinning strengths from mode spectra and the MSF (paper Sec. III, eqs. 12, 13, 29).

A mode with eigenvalue ``lambda <= 0`` of the coupling matrix is stable when ``sigma = -eps * lambda`` lies
where the master stability function is negative (eq. 10). Pinning every node to its controller with
strength ``eta * eps`` shifts every eigenvalue of B and D by ``-eta`` (eq. 11), so a mode needs
``eps * (|lambda| + eta)`` in the stable region. This module does that arithmetic for both shapes of MSF:

- ``Stability.threshold(sigma_c)``: stable for ``sigma > sigma_c`` (Lorenz, x -> y: sigma_c ~ 8.3);
- ``Stability.bounded([(sigma_1, sigma_2), ...])``: stable on bounded intervals (Sec. III's remark).

Intervals are open; ``None`` as an upper end means +infinity. No value here is ever NaN or infinite: where
there is no finite answer the functions return ``None`` and say why.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np

from engine.errors import InvalidInput

__all__ = ["Stability", "eta_intervals", "epsilon_intervals", "first_point", "Interval"]

Interval = tuple  # (lo: float, hi: float | None)

#: The reason of every threshold that is null because no stability (eq. 10's MSF or its summary) was given.
NEEDS_STABILITY = "needs the stability of the node model (sigma_c, stable intervals or a model)"


@dataclass(frozen=True)
class Stability:
    """Where the MSF is negative: a union of open intervals ``(lo, hi)`` of sigma, ``hi=None`` for +inf."""

    intervals: tuple

    @classmethod
    def threshold(cls, sigma_c: float, *, field: str = "stability.sigma_c") -> "Stability":
        """Stable for every ``sigma > sigma_c``."""
        if isinstance(sigma_c, bool) or not isinstance(sigma_c, (int, float)) or not math.isfinite(sigma_c) \
                or sigma_c < 0:
            raise InvalidInput(field, f"sigma_c must be a finite number >= 0, got {sigma_c!r}")
        return cls(((float(sigma_c), None),))

    @classmethod
    def bounded(cls, intervals: Iterable[Sequence], *, field: str = "stability.intervals") -> "Stability":
        """Stable on the given disjoint intervals (sorted on return); the last may be unbounded."""
        out = []
        for k, iv in enumerate(intervals):
            f = f"{field}[{k}]"
            if len(iv) != 2:
                raise InvalidInput(f, "an interval is [lo, hi] (hi may be null for +infinity)")
            lo, hi = iv
            if isinstance(lo, bool) or not isinstance(lo, (int, float)) or not math.isfinite(lo) or lo < 0:
                raise InvalidInput(f, f"lower end must be a finite number >= 0, got {lo!r}")
            if hi is not None and (isinstance(hi, bool) or not isinstance(hi, (int, float))
                                   or not math.isfinite(hi) or hi <= lo):
                raise InvalidInput(f, f"upper end must be a finite number > {lo} or null, got {hi!r}")
            out.append((float(lo), None if hi is None else float(hi)))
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
