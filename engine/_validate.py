"""The engine's checks of the plain numbers its callers pass (epsilon, times, counts, indices), in one
wording: ``must be a finite number > 0, got 'x'``. Each raises :class:`engine.errors.InvalidInput` on the
given field and returns the value as a float or an int. A bool is never a number here (``True`` is an int
in Python, never a coupling strength in a request), and numpy scalars are numbers.
"""
from __future__ import annotations

import math

import numpy as np

from engine.errors import InvalidInput

__all__ = ["finite", "positive", "nonnegative", "integer", "index"]

_REAL = (int, float, np.integer, np.floating)
_INTEGRAL = (int, np.integer)


def _bounds(lo, hi, lo_open: bool, hi_open: bool) -> str:
    parts = []
    if lo is not None:
        parts.append(f"{'>' if lo_open else '>='} {lo:g}")
    if hi is not None:
        parts.append(f"{'<' if hi_open else '<='} {hi:g}")
    return " and ".join(parts)


def _refuse(field: str, subject: str, kind: str, value) -> InvalidInput:
    return InvalidInput(field, f"{subject + ' ' if subject else ''}must be {kind}, got {value!r:.60}")


def finite(field: str, value, *, lo: float | None = None, hi: float | None = None, lo_open: bool = False,
           hi_open: bool = False, subject: str = "") -> float:
    """``value`` as a float: a real number, finite, within ``[lo, hi]`` (ends excluded with ``lo_open`` /
    ``hi_open``; None: unbounded). ``subject`` starts the reason (``"lower end must be ..."``)."""
    try:  # an int beyond a float's range (10**400) is not finite either, and must not raise OverflowError
        ok = not isinstance(value, bool) and isinstance(value, _REAL) and math.isfinite(value)
    except OverflowError:
        ok = False
    if ok:
        v = float(value)
        ok = (lo is None or v > lo or (v == lo and not lo_open)) and (hi is None or v < hi or (v == hi and not hi_open))
    if not ok:
        bounds = _bounds(lo, hi, lo_open, hi_open)
        raise _refuse(field, subject, "a finite number" + (f" {bounds}" if bounds else ""), value)
    return v


def positive(field: str, value, *, subject: str = "") -> float:
    """A finite number > 0 (a coupling strength, a time span)."""
    return finite(field, value, lo=0.0, lo_open=True, subject=subject)


def nonnegative(field: str, value, *, subject: str = "") -> float:
    """A finite number >= 0 (a gain, a transient, a noise level)."""
    return finite(field, value, lo=0.0, subject=subject)


def integer(field: str, value, *, lo: int | None = None, hi: int | None = None) -> int:
    """``value`` as an int: an integer (not a bool, not a float) within ``[lo, hi]`` (None: unbounded)."""
    if isinstance(value, bool) or not isinstance(value, _INTEGRAL) or (lo is not None and value < lo) \
            or (hi is not None and value > hi):
        bounds = _bounds(lo, hi, False, False)
        raise _refuse(field, "", "an integer" + (f" {bounds}" if bounds else ""), value)
    return int(value)


def index(field: str, value, size: int, what: str) -> int:
    """``value`` as an index into ``size`` things (``what``: ``"cluster"``, ``"factor"``, ``"state"``)."""
    if isinstance(value, bool) or not isinstance(value, _INTEGRAL) or not 0 <= value < size:
        raise _refuse(field, "", f"a {what} index 0..{size - 1}", value)
    return int(value)
