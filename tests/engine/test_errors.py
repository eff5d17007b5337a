"""The engine's exception tree (engine/errors.py) and its number checks (engine/_validate.py), issue 21
item 6: bad input, divergence, compiler failure and cancellation are separate branches of one root."""
from __future__ import annotations

import math

import numpy as np
import pytest

from engine import _validate as check
from engine import errors, kernels
from engine.expressions import FoldError
from engine.msf import ModelDiverged
from engine.simulate import Cancelled


def test_the_branches_are_apart_under_one_root():
    branches = [errors.InvalidInput, errors.ModelDiverged, errors.CompileFailed, errors.Cancelled]
    for a in branches:
        assert issubclass(a, errors.SyncpinError)
        assert not any(issubclass(a, b) for b in branches if b is not a), a
    assert issubclass(errors.CompileTimeout, errors.CompileFailed)
    assert issubclass(errors.CompileCancelled, errors.Cancelled)
    assert issubclass(FoldError, errors.InvalidInput) and issubclass(errors.InvalidInput, ValueError)
    # the modules that raise them re-export the same classes
    assert ModelDiverged is errors.ModelDiverged and Cancelled is errors.Cancelled
    assert kernels.CompileFailed is errors.CompileFailed and kernels.CompileCancelled is errors.CompileCancelled


def test_an_error_carries_its_field_and_reason():
    e = errors.CompileTimeout("model", "took too long", output="tail", returncode=-9)
    assert (e.field, e.reason, e.output, e.returncode, str(e)) == ("model", "took too long", "tail", -9,
                                                                   "model: took too long")
    assert str(errors.Cancelled()) == "" and errors.Cancelled().field == ""


@pytest.mark.parametrize("value", [True, None, "1", math.nan, math.inf, -math.inf, 0, -1.0])
def test_positive_refuses_what_is_not_a_finite_number_above_zero(value):
    with pytest.raises(errors.InvalidInput) as err:
        check.positive("epsilon", value)
    assert err.value.field == "epsilon" and err.value.reason == f"must be a finite number > 0, got {value!r}"


def test_the_checks_accept_numpy_scalars_and_return_plain_types():
    assert check.positive("x", np.float32(0.5)) == 0.5 and type(check.positive("x", np.float32(0.5))) is float
    assert check.nonnegative("x", 0) == 0.0
    assert check.integer("n", np.int64(3), lo=1) == 3 and type(check.integer("n", np.int64(3))) is int
    assert check.index("c", np.int32(2), 3, "cluster") == 2
    assert check.finite("t", 0.5, lo=0, hi=1, lo_open=True, hi_open=True) == 0.5


@pytest.mark.parametrize("call, reason", [
    (lambda: check.integer("n", 2.0, lo=1), "must be an integer >= 1, got 2.0"),
    (lambda: check.integer("n", False), "must be an integer, got False"),
    (lambda: check.integer("n", 2002, lo=2, hi=2001), "must be an integer >= 2 and <= 2001, got 2002"),
    (lambda: check.index("c", 3, 3, "cluster"), "must be a cluster index 0..2, got 3"),
    (lambda: check.finite("t", 1.0, lo=0, hi=1, hi_open=True), "must be a finite number >= 0 and < 1, got 1.0"),
    (lambda: check.nonnegative("iv", -1, subject="lower end"), "lower end must be a finite number >= 0, got -1"),
    (lambda: check.positive("e", 10 ** 400), f"must be a finite number > 0, got {str(10 ** 400)[:60]}"),
])
def test_each_refusal_says_what_was_expected_and_what_came(call, reason):
    with pytest.raises(errors.InvalidInput) as err:
        call()
    assert err.value.reason == reason
