"""Whitelisted expression grammar for user-defined node models (syncpin.wire, "custom" model).

A right-hand side such as ``"sigma*(y - x)"`` is turned into a small expression tree of our own
(:class:`Expr`), then differentiated symbolically (the Jacobian DF of eq. 10) and emitted as Python
source for the compiled kernels (``engine.kernels``).

Safety: user text is never passed to ``eval``/``exec``/``compile``. It is tokenised and parsed by
``ast.parse`` (which only builds a syntax tree and runs nothing), every node of that tree is checked
against a whitelist, and it is converted into :class:`Expr`. The kernels are generated from that
validated tree: every token of the generated source (identifiers ``x0``/``p0``, ``repr`` of a finite
float, operators, ``math.<whitelisted function>``) is produced by this module, none is copied from the
user's text. That is the distinction between code generation from our own AST (done) and executing user
text (never done).

Grammar: numeric literals, declared state and parameter names, the constants ``pi`` and ``e``, ``+ - * /``,
unary ``-``/``+``, ``**`` with a constant exponent of magnitude at most :data:`MAX_EXPONENT`, and calls of
the one-argument functions in :data:`FUNCTIONS`.
"""

from __future__ import annotations

import ast
import keyword
import math
import re
from dataclasses import dataclass

from engine.errors import InvalidInput

MAX_LENGTH = 2000  # characters per expression
MAX_NODES = 400  # tree nodes per expression, after parsing
MAX_DEPTH = 60  # nesting depth
MAX_EXPONENT = 16.0  # |c| in x**c; larger powers overflow on any chaotic attractor
MAX_LITERAL = 1e12  # magnitude of a numeric literal
MAX_LITERAL_CHARS = 64  # characters of one numeric literal, checked on the text before any conversion

# Whitelisted one-argument functions: name -> name in the math module used by generated code.
FUNCTIONS = {
    "sin": "sin",
    "cos": "cos",
    "tan": "tan",
    "exp": "exp",
    "log": "log",
    "sqrt": "sqrt",
    "tanh": "tanh",
    "sinh": "sinh",
    "cosh": "cosh",
    "atan": "atan",
    "arctan": "atan",
    "abs": "fabs",
}
CONSTANTS = {"pi": math.pi, "e": math.e}
NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]{0,31}$")
RESERVED = set(FUNCTIONS) | set(CONSTANTS) | {"math", "np", "numba", "t"}


@dataclass(frozen=True)
class Expr:
    """A node of the validated expression tree.

    op is one of ``num`` (value), ``var`` (name), ``neg`` (a), ``add``/``sub``/``mul``/``div`` (a, b),
    ``pow`` (a, value: constant exponent), ``call`` (name, a).
    """

    op: str
    args: tuple

    def __str__(self) -> str:  # readable form, used in error messages and docs
        return to_text(self)


class FoldError(InvalidInput):
    """Constant folding produced a value no kernel can hold (complex, infinite, a division by zero).

    Raised with the field ``model.rhs``; ``parse`` re-raises it with the field of the expression."""

    def __init__(self, reason: str):
        super().__init__("model.rhs", reason)


def num(v: float) -> Expr:
    if isinstance(v, complex):
        raise FoldError(f"a constant part of the expression is complex ({v!r}); kernels are real-valued")
    v = float(v)
    if not math.isfinite(v):
        raise FoldError(f"a constant part of the expression is {v!r} (it overflows double precision)")
    return Expr("num", (v,))


ZERO = num(0.0)
ONE = num(1.0)


def check_name(name: object, field: str) -> str:
    """A declared state or parameter name must be a plain identifier that shadows nothing."""
    if not isinstance(name, str) or not NAME_RE.match(name):
        raise InvalidInput(field, f"name {name!r} must be an identifier of at most 32 characters")
    if keyword.iskeyword(name) or name in RESERVED or name.startswith("__"):
        raise InvalidInput(field, f"name {name!r} is reserved")
    return name


def parse(text: object, names: set[str] | frozenset[str], field: str = "rhs") -> Expr:
    """Parse one right-hand side into an :class:`Expr`, allowing only the declared ``names``.

    Raises InvalidInput(field, reason) for anything outside the grammar.
    """
    if not isinstance(text, str):
        raise InvalidInput(field, "expression must be a string")
    if len(text) > MAX_LENGTH:
        raise InvalidInput(field, f"expression longer than {MAX_LENGTH} characters")
    if not text.strip():
        raise InvalidInput(field, "expression is empty")
    if "^" in text:
        raise InvalidInput(field, "'^' is not a power operator; write x**2")
    # before ast.parse and float(): a 400-digit integer would overflow float() (and one of 4300 digits
    # is refused by Python's int parser with a message about its own limits)
    for m in _LITERAL_RE.finditer(text):
        if len(m.group(0)) > MAX_LITERAL_CHARS:
            raise InvalidInput(field, f"numeric literal of {len(m.group(0))} characters (at most {MAX_LITERAL_CHARS})")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError) as exc:
        raise InvalidInput(field, f"syntax error: {exc.msg if isinstance(exc, SyntaxError) else exc}") from None
    except (RecursionError, MemoryError):
        raise InvalidInput(field, "expression nested too deeply") from None
    counter = [0]
    try:
        return _convert(tree.body, frozenset(names), field, counter, 0)
    except RecursionError:
        raise InvalidInput(field, "expression nested too deeply") from None
    except FoldError as exc:
        raise InvalidInput(field, exc.reason) from None


_LITERAL_RE = re.compile(r"(?<![A-Za-z_0-9])[0-9.][0-9_.]*(?:[eE][+-]?[0-9_]*)?")


_BINOPS = {ast.Add: "add", ast.Sub: "sub", ast.Mult: "mul", ast.Div: "div"}


def _convert(node: ast.AST, names: frozenset, field: str, counter: list, depth: int) -> Expr:
    counter[0] += 1
    if counter[0] > MAX_NODES:
        raise InvalidInput(field, f"expression has more than {MAX_NODES} terms")
    if depth > MAX_DEPTH:
        raise InvalidInput(field, "expression nested too deeply")
    d = depth + 1
    if isinstance(node, ast.Constant):
        v = node.value
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise InvalidInput(field, f"literal {v!r} is not a real number")
        # abs(v) > MAX_LITERAL first: exact for ints of any size, where float(v) could overflow
        if abs(v) > MAX_LITERAL or not math.isfinite(v):
            raise InvalidInput(field, f"literal {v!r:.40} is out of range (|value| <= {MAX_LITERAL:g})")
        return num(float(v))
    if isinstance(node, ast.Name):
        if node.id in CONSTANTS:
            return num(CONSTANTS[node.id])
        if node.id not in names:
            raise InvalidInput(field, f"unknown name {node.id!r} (declared: {', '.join(sorted(names))})")
        return Expr("var", (node.id,))
    if isinstance(node, ast.UnaryOp):
        if isinstance(node.op, ast.USub):
            return simplify_neg(_convert(node.operand, names, field, counter, d))
        if isinstance(node.op, ast.UAdd):
            return _convert(node.operand, names, field, counter, d)
        raise InvalidInput(field, f"operator {type(node.op).__name__} is not allowed")
    if isinstance(node, ast.BinOp):
        if isinstance(node.op, ast.Pow):
            base = _convert(node.left, names, field, counter, d)
            expo = _convert(node.right, names, field, counter, d)
            if expo.op != "num":
                raise InvalidInput(field, "the exponent of ** must be a constant")
            c = expo.args[0]
            if abs(c) > MAX_EXPONENT:
                raise InvalidInput(field, f"exponent {c:g} too large (|exponent| <= {MAX_EXPONENT:g})")
            return simplify_pow(base, c)
        op = _BINOPS.get(type(node.op))
        if op is None:
            raise InvalidInput(field, f"operator {type(node.op).__name__} is not allowed")
        a = _convert(node.left, names, field, counter, d)
        b = _convert(node.right, names, field, counter, d)
        return _SIMPLIFY[op](a, b)
    if isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
            raise InvalidInput(field, f"only the functions {', '.join(sorted(FUNCTIONS))} may be called")
        if node.keywords or len(node.args) != 1 or isinstance(node.args[0], ast.Starred):
            raise InvalidInput(field, f"{node.func.id}() takes exactly one argument")
        arg = _convert(node.args[0], names, field, counter, d)
        return call(node.func.id, arg)
    raise InvalidInput(field, f"{type(node).__name__} is not allowed in a model expression")


# --- construction with light simplification (keeps generated kernels free of 0*x terms) -------------


def _is(e: Expr, v: float) -> bool:
    return e.op == "num" and e.args[0] == v


def simplify_neg(a: Expr) -> Expr:
    if a.op == "num":
        return num(-a.args[0])
    if a.op == "neg":
        return a.args[0]
    return Expr("neg", (a,))


def add(a: Expr, b: Expr) -> Expr:
    if a.op == "num" and b.op == "num":
        return num(a.args[0] + b.args[0])
    if _is(a, 0.0):
        return b
    if _is(b, 0.0):
        return a
    if b.op == "neg":
        return sub(a, b.args[0])
    return Expr("add", (a, b))


def sub(a: Expr, b: Expr) -> Expr:
    if a.op == "num" and b.op == "num":
        return num(a.args[0] - b.args[0])
    if _is(b, 0.0):
        return a
    if _is(a, 0.0):
        return simplify_neg(b)
    if b.op == "neg":
        return add(a, b.args[0])
    return Expr("sub", (a, b))


def mul(a: Expr, b: Expr) -> Expr:
    if a.op == "num" and b.op == "num":
        return num(a.args[0] * b.args[0])
    if _is(a, 0.0) or _is(b, 0.0):
        return ZERO
    if _is(a, 1.0):
        return b
    if _is(b, 1.0):
        return a
    if _is(a, -1.0):
        return simplify_neg(b)
    if _is(b, -1.0):
        return simplify_neg(a)
    return Expr("mul", (a, b))


def div(a: Expr, b: Expr) -> Expr:
    if _is(a, 0.0):
        return ZERO
    if _is(b, 1.0):
        return a
    if _is(b, 0.0):
        raise FoldError("division by the constant 0")
    if a.op == "num" and b.op == "num":
        return num(a.args[0] / b.args[0])
    return Expr("div", (a, b))


def simplify_pow(a: Expr, c: float) -> Expr:
    if c == 0.0:
        return ONE
    if c == 1.0:
        return a
    if a.op == "num":
        try:
            v = a.args[0] ** c
        except OverflowError:
            v = math.inf
        except ZeroDivisionError:
            raise FoldError("0 raised to a negative power") from None
        return num(v)  # FoldError when complex ((-2)**0.5) or infinite
    return Expr("pow", (a, float(c)))


def call(name: str, a: Expr) -> Expr:
    return Expr("call", (name, a))


_SIMPLIFY = {"add": add, "sub": sub, "mul": mul, "div": div}


# --- symbolic differentiation (DF of eq. 10) ---------------------------------------------------------


def diff(e: Expr, var: str) -> Expr:
    """d e / d var, simplified."""
    op = e.op
    if op == "num":
        return ZERO
    if op == "var":
        return ONE if e.args[0] == var else ZERO
    if op == "neg":
        return simplify_neg(diff(e.args[0], var))
    if op in ("add", "sub"):
        a, b = e.args
        return (add if op == "add" else sub)(diff(a, var), diff(b, var))
    if op == "mul":
        a, b = e.args
        return add(mul(diff(a, var), b), mul(a, diff(b, var)))
    if op == "div":
        a, b = e.args
        da, db = diff(a, var), diff(b, var)
        return sub(div(da, b), div(mul(a, db), mul(b, b)))
    if op == "pow":
        a, c = e.args
        return mul(mul(num(c), simplify_pow(a, c - 1.0)), diff(a, var))
    if op == "call":
        name, a = e.args
        da = diff(a, var)
        if _is(da, 0.0):
            return ZERO
        outer = {
            "sin": lambda u: call("cos", u),
            "cos": lambda u: simplify_neg(call("sin", u)),
            "tan": lambda u: add(ONE, simplify_pow(call("tan", u), 2.0)),
            "exp": lambda u: call("exp", u),
            "log": lambda u: div(ONE, u),
            "sqrt": lambda u: div(num(0.5), call("sqrt", u)),
            "tanh": lambda u: sub(ONE, simplify_pow(call("tanh", u), 2.0)),
            "sinh": lambda u: call("cosh", u),
            "cosh": lambda u: call("sinh", u),
            "atan": lambda u: div(ONE, add(ONE, simplify_pow(u, 2.0))),
            "arctan": lambda u: div(ONE, add(ONE, simplify_pow(u, 2.0))),
            # d|u|/du = sign(u), written as u/|u| guarded at 0 by the kernel's generated code
            "abs": lambda u: Expr("sign", (u,)),
        }[name](a)
        return mul(outer, da)
    if op == "sign":
        return ZERO
    raise AssertionError(op)


# --- evaluation (tests, validation) and code generation ----------------------------------------------


def evaluate(e: Expr, env: dict[str, float]) -> float:
    """Numeric value of the tree (a tree walk; used for validation and tests, never on the hot path)."""
    op = e.op
    if op == "num":
        return e.args[0]
    if op == "var":
        return float(env[e.args[0]])
    if op == "neg":
        return -evaluate(e.args[0], env)
    if op == "add":
        return evaluate(e.args[0], env) + evaluate(e.args[1], env)
    if op == "sub":
        return evaluate(e.args[0], env) - evaluate(e.args[1], env)
    if op == "mul":
        return evaluate(e.args[0], env) * evaluate(e.args[1], env)
    if op == "div":
        b = evaluate(e.args[1], env)
        return evaluate(e.args[0], env) / b if b != 0.0 else math.copysign(math.inf, evaluate(e.args[0], env))
    if op == "pow":
        try:
            v = evaluate(e.args[0], env) ** e.args[1]
        except (OverflowError, ZeroDivisionError):
            return math.inf
        return math.nan if isinstance(v, complex) else float(v)  # a negative base: NaN, as in the kernels
    if op == "sign":
        v = evaluate(e.args[0], env)
        return (v > 0) - (v < 0)
    if op == "call":
        fn = getattr(math, FUNCTIONS[e.args[0]])
        try:
            return fn(evaluate(e.args[1], env))
        except (ValueError, OverflowError):
            return math.nan
    raise AssertionError(op)


def to_source(e: Expr, rename: dict[str, str]) -> str:
    """One-line source of the tree; identifiers come from ``rename`` (ours), numbers from ``repr``.

    Every operand is written once (``x ** 2``, never ``x * x`` with ``x`` spelt twice), so the text is
    as long as the tree. Used for the canonical text of a model and its cache key; the kernels are
    written by :func:`emit_program`, which also shares repeated subexpressions."""
    op = e.op
    if op == "num":
        v = e.args[0]
        return f"({v!r})" if v < 0 else repr(v)
    if op == "var":
        return rename[e.args[0]]
    if op == "neg":
        return f"(-{to_source(e.args[0], rename)})"
    if op in _SYMBOLS:
        return f"({to_source(e.args[0], rename)} {_SYMBOLS[op]} {to_source(e.args[1], rename)})"
    if op == "pow":
        a, c = e.args
        return f"({to_source(a, rename)} ** {_exponent(c)})"
    if op == "sign":
        return f"sign({to_source(e.args[0], rename)})"
    if op == "call":
        return f"math.{FUNCTIONS[e.args[0]]}({to_source(e.args[1], rename)})"
    raise AssertionError(op)


_SYMBOLS = {"add": "+", "sub": "-", "mul": "*", "div": "/"}


def _exponent(c: float) -> str:
    return str(int(c)) if c == int(c) else repr(c)


def emit_program(exprs, rename: dict[str, str], prefix: str = "t") -> tuple[list[str], list[str]]:
    """Straight-line code for several trees at once, each distinct subexpression computed once.

    Returns ``(lines, results)``: assignments ``t0 = ...`` in dependency order, and for each input tree
    the operand (a temporary, an identifier of ``rename`` or a literal) that holds its value. Integer
    powers are built by repeated squaring through temporaries (``x**4``: ``t0 = x * x``,
    ``t1 = t0 * t0``), which is exact for squares and keeps the code linear in the size of the
    expression DAG: ``((x**2)**2 ...)**2`` at depth 20 is 20 lines, not 2**20 copies of ``x``.

    Identity of subexpressions is structural (two equal subtrees share one temporary, whether they came
    from one right-hand side or from its derivatives); the walk is memoised on the node objects, so a
    tree whose subtrees are shared objects is visited once per object, not once per path.
    """
    lines: list[str] = []
    seen: dict[str, str] = {}  # right-hand side text -> temporary holding it
    memo: dict[int, str] = {}  # id(node) -> operand
    keep: list = []  # keeps the memoised nodes alive, so that their ids are not reused during the walk

    def temp(rhs: str) -> str:
        name = seen.get(rhs)
        if name is None:
            name = f"{prefix}{len(seen)}"
            seen[rhs] = name
            lines.append(f"{name} = {rhs}")
        return name

    def power(a: str, n: int) -> str:
        # a**n for an integer n >= 2 by binary powering; every intermediate is a temporary
        result, base = None, a
        while True:
            if n & 1:
                result = base if result is None else temp(f"{result} * {base}")
            n >>= 1
            if not n:
                return result
            base = temp(f"{base} * {base}")

    def walk(e: Expr) -> str:
        got = memo.get(id(e))
        if got is not None:
            return got
        op = e.op
        if op == "num":
            v = e.args[0]
            out = f"({v!r})" if v < 0 else repr(v)
        elif op == "var":
            out = rename[e.args[0]]
        elif op == "neg":
            out = temp(f"-{walk(e.args[0])}")
        elif op in _SYMBOLS:
            out = temp(f"{walk(e.args[0])} {_SYMBOLS[op]} {walk(e.args[1])}")
        elif op == "pow":
            a, c = walk(e.args[0]), e.args[1]
            if c == int(c) and 2 <= abs(c) <= MAX_EXPONENT:
                out = power(a, int(abs(c)))
                if c < 0:
                    out = temp(f"1.0 / {out}")
            else:
                out = temp(f"{a} ** {c!r}")
        elif op == "sign":
            a = walk(e.args[0])
            out = temp(f"(1.0 if {a} > 0.0 else (-1.0 if {a} < 0.0 else 0.0))")
        elif op == "call":
            out = temp(f"math.{FUNCTIONS[e.args[0]]}({walk(e.args[1])})")
        else:
            raise AssertionError(op)
        memo[id(e)] = out
        keep.append(e)
        return out

    results = [walk(e) for e in exprs]
    return lines, results


def to_text(e: Expr) -> str:
    """Human-readable form of the tree (same syntax as the input grammar)."""
    ident = _Ident()
    return to_source(e, ident).replace("math.fabs", "abs").replace("math.", "")


class _Ident(dict):
    def __missing__(self, key):
        return key
