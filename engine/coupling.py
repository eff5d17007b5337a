"""The coupling of eq. (1): a constant matrix Gamma, a coupling function H of the sender's state, or a
difference coupling G of the state difference.

Three kinds, one :class:`Coupling` (made by :func:`parse_coupling`):

- ``matrix``: H(x) = Gamma x (``Gamma[a][b] = 1``: component b of the sender drives component a). Node i
  receives eps * sum_j w_ij Gamma (x_j - x_i), a controller pins with eta*eps*Gamma (s_l - x_i).
- ``h``: ``{"h": {"<receiving component>": "<expression of the sender's state names>"}}``, one expression per
  receiving component (a component not named receives 0). Node i receives eps * sum_j w_ij (H(x_j) - H(x_i))
  (eq. 1 with the Laplacian W), a controller pins with eta*eps*(H(s_l) - H(x_i)). The MSF (eq. 10) is
  DF(s) - sigma DH(s) along the synchronous trajectory s.
- ``g``: ``{"g": {"<receiving component>": "<expression of <state>_d names>"}}``, where ``<state>_d`` is the
  difference x_j - x_i of that component; G(0) = 0 is required (it makes every cluster-synchronous manifold
  of an equitable partition invariant). Node i receives eps * sum_j w_ij G(x_j - x_i), a controller pins with
  eta*eps*G(s_l - x_i). The linearisation couples clusters l, m through DG(y_m - y_l); at global
  synchronisation that is the constant DG(0), and the MSF of eq. (10) is that of Gamma = DG(0).

Expressions use the whitelisted grammar of :mod:`engine.expressions` (never Python evaluation), with the
state names only (no model parameters: the coupling is the same for every node), and their Jacobians DH / DG
are derived symbolically there, as the model's DF is.

A linear H or G (constant Jacobian) is the matrix form with Gamma = DH: :func:`Coupling.linear_matrix` says
so (used where the paper's eqs. 12-13 need one Gamma for every pair of clusters); the kernels still run the
expression as written.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field

import numpy as np

from engine import expressions as ex
from engine.errors import InvalidInput
from engine.models import coupling_matrix

__all__ = ["Coupling", "KINDS", "parse_coupling", "as_coupling", "matrix_coupling", "coupling_norm", "global_only_reason"]

KINDS = ("matrix", "h", "g")


@dataclass(frozen=True)
class Coupling:
    """A validated coupling of eq. (1) for a model with ``dim`` state components (see the module docstring).

    ``matrix``: Gamma as a tuple of rows (kind ``matrix``). ``texts``: the canonical text of each receiving
    component's expression, None where a component receives nothing (kinds ``h`` and ``g``). ``trees`` and
    ``jacobian`` (``jacobian[a][b]`` = dH_a/dx_b, or dG_a/d(x_b_d)) are the validated expression trees."""

    kind: str
    dim: int
    matrix: tuple[tuple[float, ...], ...] = ()
    texts: tuple[str | None, ...] = ()
    state: tuple[str, ...] = ()
    trees: tuple = field(default=(), compare=False, repr=False)
    jacobian: tuple = field(default=(), compare=False, repr=False)

    @property
    def gamma(self) -> np.ndarray:
        """Gamma of a matrix coupling (ValueError for the other kinds: use :meth:`linear_matrix`)."""
        if self.kind != "matrix":
            raise ValueError(f"a {self.kind!r} coupling has no matrix Gamma")
        return np.array(self.matrix, dtype=np.float64)

    @property
    def receiving(self) -> tuple[int, ...]:
        """The components that receive coupling (rows of Gamma with a non-zero entry; named expressions)."""
        if self.kind == "matrix":
            return tuple(a for a in range(self.dim) if any(v != 0.0 for v in self.matrix[a]))
        return tuple(a for a in range(self.dim) if self.trees[a] is not None)

    @property
    def key(self) -> str:
        """What the compiled kernels depend on (the kind, Gamma's entries or the canonical expressions)."""
        if self.kind == "matrix":
            body = np.array(self.matrix, dtype=np.float64).tobytes().hex()
        else:
            ren = _rename(self.kind, self.state)
            body = "|".join("" if t is None else ex.to_source(t, ren) for t in self.trees)
        return hashlib.sha256(f"{self.kind}|{self.dim}|{body}".encode()).hexdigest()[:20]

    def evaluate(self, x) -> np.ndarray:
        """H(x) (kind ``h``), G(x) with x the difference (kind ``g``), Gamma x (``matrix``): reference walk."""
        x = np.asarray(x, dtype=np.float64)
        if self.kind == "matrix":
            return self.gamma @ x
        env = dict(zip(self._names(), map(float, x)))
        return np.array([0.0 if t is None else ex.evaluate(t, env) for t in self.trees])

    def jacobian_at(self, x) -> np.ndarray:
        """DH(x) / DG(x) / Gamma as a dim x dim matrix (reference walk of the symbolic derivative)."""
        if self.kind == "matrix":
            return self.gamma
        env = dict(zip(self._names(), map(float, np.asarray(x, dtype=np.float64))))
        return np.array([[ex.evaluate(e, env) for e in row] if row is not None else [0.0] * self.dim
                         for row in self.jacobian])

    def linear_matrix(self) -> np.ndarray | None:
        """The constant Gamma this coupling equals, or None when its Jacobian is not constant.

        A matrix is itself. An H with constant DH differs from DH x by a constant, which the Laplacian
        coupling (H(x_j) - H(x_i)) cancels; a G with constant DG and G(0) = 0 is DG d. Either is then the
        matrix form with Gamma = DH (the same dynamics, MSF and eqs. 12-13)."""
        if self.kind == "matrix":
            return self.gamma
        for row in self.jacobian:
            if row is not None and any(e.op != "num" for e in row):
                return None
        return self.jacobian_at(np.zeros(self.dim))

    def msf_matrix(self) -> np.ndarray | None:
        """The constant Gamma of eq. (10) at global synchronisation: Gamma, DG(0) for a G (the difference of
        two synchronous nodes is 0), or DH when it is constant; None for an H whose DH varies along s."""
        if self.kind == "g":
            return self.jacobian_at(np.zeros(self.dim))
        return self.linear_matrix()

    def to_wire(self):
        """The wire form: Gamma's rows, or ``{kind: {component: expression}}``."""
        if self.kind == "matrix":
            return [list(r) for r in self.matrix]
        return {self.kind: {s: t for s, t in zip(self.state, self.texts) if t is not None}}

    def _names(self) -> tuple[str, ...]:
        return tuple(f"{s}_d" for s in self.state) if self.kind == "g" else self.state


def _rename(kind: str, state) -> dict[str, str]:
    return {(f"{s}_d" if kind == "g" else s): f"x{i}" for i, s in enumerate(state)}


def matrix_coupling(gamma, dim: int, field: str = "coupling") -> Coupling:
    """A matrix coupling from Gamma (validated by ``engine.models.coupling_matrix``: dim x dim, finite, not
    all zeros)."""
    g = coupling_matrix(gamma, dim, field)
    return Coupling(kind="matrix", dim=dim, matrix=tuple(tuple(float(v) for v in row) for row in g))


def parse_coupling(model, spec, field: str = "coupling") -> Coupling:
    """Validate ``spec`` against ``model`` (a :class:`engine.models.NodeModel`): Gamma (rows of numbers),
    ``{"h": {component: expression}}`` or ``{"g": {component: expression}}``, or a :class:`Coupling`
    already made for this model. Raises InvalidInput naming the field: an unknown receiving component,
    a name in an expression that is not a state (H) or not ``<state>_d`` (G), G(0) != 0, a coupling that
    couples nothing, a matrix of the wrong size."""
    dim = model.dim
    if isinstance(spec, Coupling):
        if spec.dim != dim or (spec.kind != "matrix" and spec.state != tuple(model.state)):
            raise InvalidInput(field, f"was made for another model (dimension {spec.dim})")
        return spec
    if hasattr(spec, "model_dump"):  # a wire model of the h / g form
        spec = spec.model_dump(exclude_none=True)
    if not isinstance(spec, dict):
        return matrix_coupling(spec, dim, field)
    kinds = [k for k in spec if k in ("h", "g")]
    if len(spec) != 1 or len(kinds) != 1:
        raise InvalidInput(field, "must be Gamma (a matrix), {\"h\": {component: expression}} or "
                                  "{\"g\": {component: expression}}")
    kind = kinds[0]
    body = spec[kind]
    f = f"{field}.{kind}"
    if not isinstance(body, dict) or not body:
        raise InvalidInput(f, "must be a non-empty object {receiving component: expression}")
    state = tuple(model.state)
    for comp in body:
        if comp not in state:
            raise InvalidInput(f"{f}.{comp}", f"not a state component of the model (state: {', '.join(state)})")
    names = tuple(f"{s}_d" for s in state) if kind == "g" else state
    trees, texts, jac = [], [], []
    for s in state:
        if s not in body:
            trees.append(None), texts.append(None), jac.append(None)
            continue
        t = ex.parse(body[s], frozenset(names), f"{f}.{s}")
        trees.append(t)
        texts.append(ex.to_text(t))
        jac.append(tuple(ex.diff(t, n) for n in names))
    c = Coupling(kind=kind, dim=dim, texts=tuple(texts), state=state, trees=tuple(trees), jacobian=tuple(jac))
    if kind == "g":
        g0 = c.evaluate(np.zeros(dim))
        for a, s in enumerate(state):
            if trees[a] is not None and not (math.isfinite(g0[a]) and g0[a] == 0.0):
                raise InvalidInput(f"{f}.{s}", f"G(0) must be 0 (the difference of two synchronous nodes), "
                                               f"this expression is {g0[a]!r} at 0")
    if all(row is None or all(e.op == "num" and e.args[0] == 0.0 for e in row) for row in jac):
        raise InvalidInput(f, "is constant: the nodes would not be coupled")
    return c


def as_coupling(model, coupling, field: str = "coupling") -> Coupling:
    """:func:`parse_coupling`, for engine entry points that take any form (an ndarray Gamma included)."""
    return parse_coupling(model, coupling, field)


def coupling_norm(coupling: Coupling, model) -> float:
    """The size ||DH||_2 that the RK4 step rule of ``engine.cost.step_size`` needs in place of ||Gamma||_2.

    Gamma's own norm for a matrix (and for a linear H or G, DH's); otherwise the largest ||DH(x)||_2 over
    a fixed sample of the model's initial box (G: of differences of two points of the box, which span the
    differences two nodes take). A heuristic bound, like the step rule itself: an H steeper on the attractor
    than on the box would need a smaller ``dt`` given explicitly."""
    lin = coupling.linear_matrix()
    if lin is not None:
        return float(np.linalg.norm(lin, 2))
    box = np.array(model.initial if model.initial else [(-1.0, 1.0)] * model.dim, dtype=np.float64)
    rng = np.random.default_rng(0)
    pts = box[:, 0] + (box[:, 1] - box[:, 0]) * rng.random((64, model.dim))
    if coupling.kind == "g":
        pts = np.concatenate([pts - pts[::-1], np.zeros((1, model.dim))])
    else:
        pts = np.concatenate([pts, box.mean(axis=1)[None, :]])
    best = 0.0
    for x in pts:
        j = coupling.jacobian_at(x)
        if np.all(np.isfinite(j)):
            best = max(best, float(np.linalg.norm(j, 2)))
    return best if best > 0.0 else 1.0


def global_only_reason(coupling: Coupling) -> str | None:
    """Why the MSF of ``coupling`` (eq. 10) holds only at global synchronisation, or None when it holds for
    every pattern: a difference coupling G couples clusters l, m through DG(y_m - y_l), one matrix per pair of
    cluster trajectories, unless DG is constant (G linear: Gamma = DG). Eqs. (12)-(13) need one Gamma."""
    if coupling.kind != "g" or coupling.linear_matrix() is not None:
        return None
    return ("the difference coupling G couples the clusters through DG(y_m - y_l), which differs between cluster "
            "pairs (DG is not constant): the MSF (eq. 10, with DG(0)) holds only at global synchronisation; "
            "the trajectory thresholds (POST /v1/thresholds, a sweep's predicted.trajectory) are the prediction")
