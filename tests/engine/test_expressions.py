"""The whitelisted grammar of user models (syncpin.wire): what it accepts, what it refuses, and that
its symbolic derivatives are right."""

import math
import random

import pytest

from engine import expressions as ex
from engine.errors import InvalidInput

NAMES = frozenset({"x", "y", "z", "a", "b"})


@pytest.mark.parametrize(
    "text, expected",
    [
        ("a*(y - x)", lambda x, y, z, a, b: a * (y - x)),
        ("x*(b - z) - y", lambda x, y, z, a, b: x * (b - z) - y),
        ("-x**3 + 3*x**2 - 2.5e-1*z", lambda x, y, z, a, b: -x**3 + 3 * x**2 - 0.25 * z),
        ("sin(x) * exp(-y**2) + tanh(z) / (1 + abs(a))", lambda x, y, z, a, b: math.sin(x) * math.exp(-y**2) + math.tanh(z) / (1 + abs(a))),
        ("sqrt(1 + x*x) + log(2 + cos(y)) + atan(z) + pi*e", lambda x, y, z, a, b: math.sqrt(1 + x * x) + math.log(2 + math.cos(y)) + math.atan(z) + math.pi * math.e),
        ("x**(1/3 + 2/3) + y**-2", lambda x, y, z, a, b: x + y**-2),
        ("+x - -y", lambda x, y, z, a, b: x + y),
    ],
)
def test_parse_and_evaluate_match_python(text, expected):
    tree = ex.parse(text, NAMES)
    rnd = random.Random(1)
    for _ in range(20):
        env = {n: rnd.uniform(0.5, 2.0) for n in NAMES}
        assert ex.evaluate(tree, env) == pytest.approx(expected(**env), rel=1e-12, abs=1e-12)


@pytest.mark.parametrize(
    "text, why",
    [
        ("x.__class__", "Attribute"),
        ("x[0]", "Subscript"),
        ("eval('1')", "only the functions"),
        ("__import__('os').system('true')", "only the functions"),
        ("(lambda: 1)()", "only the functions"),
        ("[x for x in y]", "ListComp"),
        ("'abc'", "not a real number"),
        ("x**100", "too large"),
        ("10**10**10", "too large"),
        ("x**y", "constant"),
        ("x^2", "'^'"),
        ("q + x", "unknown name 'q'"),
        ("x if y else z", "IfExp"),
        ("x < y", "Compare"),
        ("sin(x, y)", "exactly one argument"),
        ("sin(x=1)", "exactly one argument"),
        ("True + x", "not a real number"),
        ("1j * x", "not a real number"),
        ("1e400", "out of range"),
        ("x = 1", "syntax error"),
        ("", "empty"),
        ("x +", "syntax error"),
        ("sin(" * 100 + "x" + ")" * 100, "nested too deeply"),
        ("(" * 5000 + "x" + ")" * 5000, "longer than"),
        ("x" + " + x" * 300, "nested too deeply"),
        (None, "terms"),  # a balanced sum of 256 terms: shallow, but more nodes than allowed
        ("x" * 3000, "longer than"),
        # issue 10: constant folding must not hand a complex or infinite number to the compiler
        ("(-2)**0.5*x", "complex"),
        ("1e12*" * 30 + "x", "overflows"),
        ("x/0", "division by the constant 0"),
        ("x/(1 - 1)", "division by the constant 0"),
        ("0**-1 + x", "negative power"),
        # a 400-digit integer overflowed float() before the range check
        ("1" * 400 + "*x", "numeric literal of 400 characters"),
        ("0." + "0" * 80 + "1*x", "numeric literal of 83 characters"),
    ],
)
def test_refuses_everything_outside_the_grammar(text, why):
    if text is None:
        text = "x"
        for _ in range(8):
            text = f"({text}+{text})"
    with pytest.raises(InvalidInput) as err:
        ex.parse(text, NAMES, "model.rhs.x")
    assert err.value.field == "model.rhs.x"
    assert why in err.value.reason


def test_non_string_is_refused():
    with pytest.raises(InvalidInput):
        ex.parse(3.0, NAMES)


@pytest.mark.parametrize("name", ["sin", "pi", "lambda", "__x", "1x", "a-b", "x" * 40, 7])
def test_bad_names_are_refused(name):
    with pytest.raises(InvalidInput):
        ex.check_name(name, "model.state[0]")


@pytest.mark.parametrize(
    "text",
    ["a*(y - x)", "x*(b - z) - y", "sin(x*y) + cos(z)**2", "exp(-x) / (1 + y**2)", "tanh(a*x) - sqrt(2 + y)",
     "log(1 + x*x) * atan(y)", "sinh(x) + cosh(y) + tan(0.3*z)", "abs(x - 3) * y", "x**-1.5 + y**0.5"],
)
def test_symbolic_derivatives_match_finite_differences(text):
    tree = ex.parse(text, NAMES)
    rnd = random.Random(7)
    for _ in range(10):
        env = {n: rnd.uniform(0.5, 2.0) for n in NAMES}
        for var in ("x", "y", "z", "a"):
            h = 1e-6
            up, dn = dict(env), dict(env)
            up[var] += h
            dn[var] -= h
            fd = (ex.evaluate(tree, up) - ex.evaluate(tree, dn)) / (2 * h)
            assert ex.evaluate(ex.diff(tree, var), env) == pytest.approx(fd, rel=1e-5, abs=1e-6)


def test_generated_source_uses_only_our_identifiers():
    tree = ex.parse("a*(y - x) + sin(z)", NAMES)
    src = ex.to_source(tree, {"x": "x0", "y": "x1", "z": "x2", "a": "p0", "b": "p1"})
    assert src == "((p0 * (x1 - x0)) + math.sin(x2))"


def test_simplification_drops_zero_terms_in_jacobians():
    tree = ex.parse("a*(y - x)", NAMES)
    assert ex.diff(tree, "z").op == "num" and ex.diff(tree, "z").args[0] == 0.0
    assert ex.to_text(ex.diff(tree, "y")) == "a"


from hypothesis import given, settings, strategies as st  # noqa: E402

_leaf = st.one_of(st.sampled_from(["x", "y", "a"]), st.floats(0.1, 3.0).map(lambda v: f"{v:.3f}"))


def _expr(children):
    return st.one_of(
        st.tuples(children, st.sampled_from(["+", "-", "*"]), children).map(lambda t: f"({t[0]} {t[1]} {t[2]})"),
        st.tuples(children, children).map(lambda t: f"({t[0]} / (2 + {t[1]}**2))"),
        st.tuples(st.sampled_from(["sin", "cos", "tanh", "atan"]), children).map(lambda t: f"{t[0]}({t[1]})"),
        children.map(lambda c: f"exp(-({c})**2)"),
        st.tuples(children, st.integers(2, 4)).map(lambda t: f"({t[0]})**{t[1]}"),
    )


@settings(max_examples=60, deadline=None)
@given(st.recursive(_leaf, _expr, max_leaves=8), st.floats(-1.5, 1.5), st.floats(-1.5, 1.5))
def test_random_expressions_differentiate_correctly(text, x, y):
    tree = ex.parse(text, NAMES)
    env = {"x": x, "y": y, "z": 0.3, "a": 0.7, "b": 1.1}
    for var in ("x", "y"):
        h = 1e-6
        up, dn = dict(env), dict(env)
        up[var] += h
        dn[var] -= h
        fd = (ex.evaluate(tree, up) - ex.evaluate(tree, dn)) / (2 * h)
        d = ex.evaluate(ex.diff(tree, var), env)
        assert d == pytest.approx(fd, rel=1e-4, abs=1e-4 * (1 + abs(ex.evaluate(tree, env))))
