"""Node models F(x) of eq. (1) and their Jacobians DF (eq. 10).

Every model, built-in or user-defined, is a set of right-hand sides in the whitelisted grammar of
``engine.expressions``; the Jacobian is derived symbolically and both are compiled into the same
numba kernels (``engine.kernels``). Parameters are runtime values of the kernels, so changing them
(Rossler c = 7 vs c = 9, Lorenz rho, per-node mismatch) does not recompile anything.

Maps (``discrete=True``, the logistic map) are iterated as maps: x_{n+1} = F(x_n). In a network of maps
the coupling acts on the mapped states (the usual coupled-map convention, see ``engine.simulate``), so the
variational equation of eq. (10) reads dy_{n+1} = (I - sigma*Gamma) DF(s_n) dy_n.

``coupling_matrix`` validates Gamma of eq. (1) (H(x) = Gamma x) against a model's dimension: every layer that
takes a model takes its coupling (MSF, simulation, cost), so it lives beside the models.

Periodic components (``periodic``): state components that are angles, such as a phase theta. Their values
are defined modulo 2 pi, so every distance on them (the cluster, controller and network errors of Sec. IV.B,
the attractor's scale, the trajectory thresholds' locks) takes the wrapped difference in (-pi, pi]
(:func:`wrap`). The dynamics are integrated unwrapped: a model whose right-hand side is 2 pi-periodic in the
component (sin, cos of it) is unchanged by the wrap, which is what declaring it periodic asserts.

Phase models (the built-ins ``kuramoto`` and ``swing``) couple through differences, G(x_j - x_i) of
``engine.coupling``, and say so in ``default_coupling``: the wire form of the coupling a request that omits
``coupling`` gets (``coupling_or_default``).

The swing equation (second-order Kuramoto model of a power grid, Filatrella et al. 2008),
``M theta_i'' + D theta_i' = P_i + K sum_j w_ij sin(theta_j - theta_i)``, is written as a first-order
system per unit inertia: ``theta' = omega``, ``omega' = (P - D omega) / M``, with the default coupling
``G = {"omega": "sin(theta_d)"}`` entering omega' as ``eps sum_j w_ij sin(theta_j - theta_i)``. So 1/M is
in F, not in G (a G may only use differences, G(0) = 0, and must be the same for every node for the MSF of
eq. 10 to apply): eps is the coupling gain per unit inertia, K = eps * M. With the default M = 1 (and the
per-unit weights of ``from_pandapower(weight="susceptance")``, w_ij = 1/x_ij) eps is K in p.u.: eps = 1 is
the lossless power flow at unit voltages. A controller (eq. 4) adds ``eta eps sin(s_l - theta_i)`` to
omega': a virtual machine at the cluster's reference angle s_l behind a line of eta times the coupling gain,
so eta eps (times M) is the controller's synchronising torque coefficient. Heterogeneous inertias with a
uniform K are a custom model in momentum form (state theta, p = M omega; ``theta' = p / M``,
``p' = P - D p / M`` with G on p), README "Power grids".
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field

import numpy as np

from engine import _validate as check
from engine import expressions as ex
from engine.errors import InvalidInput

MAX_STATE = 12
MAX_PARAMS = 32


@dataclass(frozen=True)
class NodeModel:
    """One oscillator (or map) F with parameters; see eq. (1) and eq. (10) for DF."""

    name: str
    state: tuple[str, ...]
    param_names: tuple[str, ...]
    param_values: tuple[float, ...]
    rhs: tuple[str, ...]  # canonical text of each right-hand side, in state order
    discrete: bool = False
    description: str = ""
    initial: tuple[tuple[float, float], ...] = ()  # box for seeded random initial conditions
    dt: float = 0.01  # default RK4 step of the uncoupled node (time units); 1 for maps
    periodic: tuple[str, ...] = ()  # state components that are angles: distances on them wrap (module docstring)
    # the wire form of the coupling a request without ``coupling`` gets (None: the request must give one)
    default_coupling: object = field(default=None, compare=False)
    trees: tuple = field(default=(), compare=False, repr=False)
    jacobian: tuple = field(default=(), compare=False, repr=False)  # jacobian[a][b] = d f_a / d x_b

    @property
    def dim(self) -> int:
        return len(self.state)

    @property
    def periodic_mask(self) -> tuple[bool, ...]:
        """For each state component (in state order), whether it is periodic."""
        return tuple(s in self.periodic for s in self.state)

    def period(self, component: int) -> float:
        """The period of state component ``component`` for distances: 2 pi if periodic, else 0 (none)."""
        return 2.0 * math.pi if self.state[component] in self.periodic else 0.0

    @property
    def params(self) -> dict[str, float]:
        return dict(zip(self.param_names, self.param_values))

    @property
    def structure_key(self) -> str:
        """Hash of what the compiled kernels depend on (not the parameter values)."""
        ren = _rename(self.state, self.param_names)
        src = "|".join(ex.to_source(t, ren) for t in self.trees)
        h = hashlib.sha256(f"{int(self.discrete)}|{self.dim}|{len(self.param_names)}|{src}".encode())
        return h.hexdigest()[:20]

    @property
    def key(self) -> tuple:
        """Identity of the model including parameter values (for result caches)."""
        return (self.structure_key, self.param_values)

    def with_params(self, params: dict | None) -> "NodeModel":
        """A copy with some parameters overridden; unknown names raise InvalidInput."""
        if not params:
            return self
        if not isinstance(params, dict):
            raise InvalidInput("model.params", "must be an object of parameter values")
        values = dict(self.params)
        for k, v in params.items():
            if k not in values:
                raise InvalidInput(
                    f"model.params.{k}",
                    f"unknown parameter of {self.name} (known: {', '.join(self.param_names) or 'none'})",
                )
            values[k] = _finite(v, f"model.params.{k}")
        return _replace_params(self, tuple(values[k] for k in self.param_names))

    def evaluate(self, x, params=None) -> list[float]:
        """F(x) by walking the expression trees (reference implementation for tests)."""
        env = dict(self.params if params is None else params)
        env.update(zip(self.state, map(float, x)))
        return [ex.evaluate(t, env) for t in self.trees]

    def evaluate_jacobian(self, x, params=None) -> list[list[float]]:
        env = dict(self.params if params is None else params)
        env.update(zip(self.state, map(float, x)))
        return [[ex.evaluate(j, env) for j in row] for row in self.jacobian]

    def describe(self) -> dict:
        return {
            "name": self.name,
            "state": list(self.state),
            "params": self.params,
            "rhs": dict(zip(self.state, self.rhs)),
            "discrete": self.discrete,
            "description": self.description,
            "periodic": list(self.periodic),
            "default_coupling": self.default_coupling,
        }


def _replace_params(m: NodeModel, values: tuple[float, ...]) -> NodeModel:
    return NodeModel(
        name=m.name, state=m.state, param_names=m.param_names, param_values=values, rhs=m.rhs,
        discrete=m.discrete, description=m.description, initial=m.initial, dt=m.dt, periodic=m.periodic,
        default_coupling=m.default_coupling, trees=m.trees, jacobian=m.jacobian,
    )


def _rename(state, param_names) -> dict[str, str]:
    ren = {s: f"x{i}" for i, s in enumerate(state)}
    ren.update({p: f"p{i}" for i, p in enumerate(param_names)})
    return ren


def _finite(v, fieldname: str) -> float:
    return check.finite(fieldname, v)


def custom_model(
    state: list[str],
    params: dict[str, float],
    rhs: dict[str, str],
    discrete: bool = False,
    *,
    name: str = "custom",
    description: str = "user-defined model",
    initial: dict[str, tuple[float, float]] | None = None,
    dt: float | None = None,
    periodic: list[str] | None = None,
    default_coupling=None,
) -> NodeModel:
    """A user model: state names, parameters and right-hand sides as expression strings.

    The right-hand sides are parsed by the whitelisted grammar of ``engine.expressions`` (never
    evaluated as Python), the Jacobian DF of eq. (10) is derived symbolically. ``discrete=True``
    declares a map x_{n+1} = F(x_n). ``initial`` gives the box of random initial conditions per state
    (default [-1, 1], [-pi, pi] for a periodic component). ``periodic`` names the state components that are
    angles (distances on them wrap to (-pi, pi]); ``default_coupling`` is the wire form of the coupling used
    when a request gives none. Raises InvalidInput naming the offending field.
    """
    if not isinstance(state, (list, tuple)) or not state:
        raise InvalidInput("model.state", "must be a non-empty list of names")
    if len(state) > MAX_STATE:
        raise InvalidInput("model.state", f"at most {MAX_STATE} state variables")
    state = tuple(ex.check_name(s, f"model.state[{i}]") for i, s in enumerate(state))
    if len(set(state)) != len(state):
        raise InvalidInput("model.state", "state names must be distinct")
    params = {} if params is None else params
    if not isinstance(params, dict):
        raise InvalidInput("model.params", "must be an object {name: value}")
    if len(params) > MAX_PARAMS:
        raise InvalidInput("model.params", f"at most {MAX_PARAMS} parameters")
    pnames = tuple(ex.check_name(p, f"model.params.{p}") for p in params)
    for p in pnames:
        if p in state:
            raise InvalidInput(f"model.params.{p}", "a parameter cannot share a state variable's name")
    pvals = tuple(_finite(params[p], f"model.params.{p}") for p in pnames)
    if not isinstance(rhs, dict):
        raise InvalidInput("model.rhs", "must be an object {state: expression}")
    for k in rhs:
        if k not in state:
            raise InvalidInput(f"model.rhs.{k}", "not a declared state variable")
    names = frozenset(state) | frozenset(pnames)
    trees = []
    for s in state:
        if s not in rhs:
            raise InvalidInput(f"model.rhs.{s}", "missing right-hand side for this state variable")
        trees.append(ex.parse(rhs[s], names, f"model.rhs.{s}"))
    if not isinstance(discrete, bool):
        raise InvalidInput("model.discrete", "must be true or false")
    periodic = _periodic(periodic, state)
    box = []
    for s in state:
        default = (-math.pi, math.pi) if s in periodic else (-1.0, 1.0)
        lo, hi = default if not initial or s not in initial else initial[s]
        lo, hi = _finite(lo, f"model.initial.{s}"), _finite(hi, f"model.initial.{s}")
        if hi < lo:
            raise InvalidInput(f"model.initial.{s}", "lower bound above upper bound")
        box.append((lo, hi))
    if dt is None:
        dt = 1.0 if discrete else 0.01
    jac = tuple(tuple(ex.diff(t, s) for s in state) for t in trees)
    return NodeModel(
        name=name, state=state, param_names=pnames, param_values=pvals,
        rhs=tuple(ex.to_text(t) for t in trees), discrete=discrete, description=description,
        initial=tuple(box), dt=float(dt), periodic=periodic, default_coupling=default_coupling,
        trees=tuple(trees), jacobian=jac,
    )


def _periodic(periodic, state: tuple[str, ...]) -> tuple[str, ...]:
    """The validated periodic components: distinct state names (InvalidInput on ``model.periodic[k]``)."""
    if periodic is None:
        return ()
    if not isinstance(periodic, (list, tuple)):
        raise InvalidInput("model.periodic", "must be a list of state names")
    out = []
    for k, name in enumerate(periodic):
        if not isinstance(name, str) or name not in state:
            raise InvalidInput(f"model.periodic[{k}]", f"{name!r} is not a state variable of the model "
                                                       f"(state: {', '.join(state)})")
        if name in out:
            raise InvalidInput(f"model.periodic[{k}]", f"{name!r} is listed twice")
        out.append(name)
    return tuple(out)


def wrap(d, period: float = 2.0 * math.pi):
    """A difference of periodic values mapped into (-period/2, period/2] (numpy arrays or floats);
    ``period`` 0 returns ``d`` unchanged (a component that is not periodic)."""
    if not period:
        return d
    return d - period * np.ceil((np.asarray(d) - 0.5 * period) / period)


def coupling_or_default(model: NodeModel, coupling, field: str = "coupling"):
    """``coupling`` as given, or the model's ``default_coupling`` when it is None (the request omitted it);
    InvalidInput(field) when neither exists."""
    if coupling is not None:
        return coupling
    if model.default_coupling is None:
        raise InvalidInput(field, f"required: the model {model.name!r} has no default coupling")
    return model.default_coupling


# Built-in models. Defaults are the paper's values where the paper uses the model.
_BUILTINS: dict[str, dict] = {
    "lorenz": dict(
        state=["x", "y", "z"],
        params={"sigma": 10.0, "rho": 35.0, "beta": 8.0 / 3.0},
        rhs={"x": "sigma*(y - x)", "y": "x*(rho - z) - y", "z": "x*y - beta*z"},
        initial={"x": (-10.0, 10.0), "y": (-10.0, 10.0), "z": (10.0, 40.0)},
        description="Lorenz oscillator (paper Sec. IV.A: sigma=10, rho=35, beta=8/3)",
    ),
    "rossler": dict(
        state=["x", "y", "z"],
        params={"a": 0.2, "b": 0.2, "c": 9.0},
        rhs={"x": "-y - z", "y": "x + a*y", "z": "b + z*(x - c)"},
        initial={"x": (-5.0, 5.0), "y": (-5.0, 5.0), "z": (0.0, 1.0)},
        dt=0.02,
        description="Rossler oscillator (a=b=0.2, c=9: Barahona-Pecora's MSF example, x->x stable in (0.19, 4.61))",
    ),
    "hindmarsh_rose": dict(
        state=["x", "y", "z"],
        params={"a": 1.0, "b": 3.0, "c": 1.0, "d": 5.0, "r": 0.006, "s": 4.0, "I": 3.2},
        rhs={
            "x": "y - a*x**3 + b*x**2 - z + I",
            "y": "c - d*x**2 - y",
            "z": "r*(s*(x + 1.6) - z)",
        },
        initial={"x": (-1.5, 1.5), "y": (-8.0, 0.0), "z": (2.5, 3.5)},
        description="Hindmarsh-Rose neuron, eq. (30) with (a,b,c,d,r,s)=(1,3,1,5,0.006,4), I=3.2",
    ),
    "chua": dict(
        state=["x", "y", "z"],
        params={"alpha": 15.6, "beta": 28.0, "m0": -8.0 / 7.0, "m1": -5.0 / 7.0},
        rhs={
            "x": "alpha*(y - x - (m1*x + 0.5*(m0 - m1)*(abs(x + 1) - abs(x - 1))))",
            "y": "x - y + z",
            "z": "-beta*y",
        },
        initial={"x": (-0.5, 0.5), "y": (-0.5, 0.5), "z": (-0.5, 0.5)},
        description="Chua's circuit, double-scroll parameters",
    ),
    "logistic": dict(
        state=["x"],
        params={"r": 4.0},
        rhs={"x": "r*x*(1 - x)"},
        initial={"x": (0.05, 0.95)},
        discrete=True,
        description="logistic map x -> r x (1 - x) (a map; networks couple the mapped states)",
    ),
    "kuramoto": dict(
        state=["theta"],
        params={"omega": 1.0},
        rhs={"theta": "omega"},
        initial={"theta": (-math.pi, math.pi)},
        periodic=["theta"],
        default_coupling={"g": {"theta": "sin(theta_d)"}},
        dt=0.02,
        description="Kuramoto phase oscillator theta' = omega + eps sum_j w_ij sin(theta_j - theta_i) "
                    "(default coupling G = sin of the phase difference; omega per node via node_params)",
    ),
    "swing": dict(
        state=["theta", "omega"],
        params={"M": 1.0, "D": 1.0, "P": 0.0},
        rhs={"theta": "omega", "omega": "(P - D*omega)/M"},
        initial={"theta": (-math.pi, math.pi), "omega": (-1.0, 1.0)},
        periodic=["theta"],
        default_coupling={"g": {"omega": "sin(theta_d)"}},
        dt=0.01,
        description="swing equation of a grid bus (second-order Kuramoto) M theta'' + D theta' = P + "
                    "eps M sum_j w_ij sin(theta_j - theta_i): eps is the coupling gain per unit inertia "
                    "(K in p.u. at M = 1); P per bus via node_params",
    ),
}

_CACHE: dict[str, NodeModel] = {}


def _builtin(name: str) -> NodeModel:
    m = _CACHE.get(name)
    if m is None:
        spec = _BUILTINS[name]
        m = custom_model(
            spec["state"], spec["params"], spec["rhs"], spec.get("discrete", False), name=name,
            description=spec["description"], initial=spec["initial"], dt=spec.get("dt"),
            periodic=spec.get("periodic"), default_coupling=spec.get("default_coupling"),
        )
        _CACHE[name] = m
    return m


def get_model(name: str, params: dict | None = None) -> NodeModel:
    """A built-in model by name (``lorenz``, ``rossler``, ``hindmarsh_rose``, ``chua``, ``logistic``,
    ``kuramoto``, ``swing``),
    with parameters overridden by ``params``. Raises InvalidInput for an unknown name or parameter."""
    if not isinstance(name, str) or name not in _BUILTINS:
        raise InvalidInput("model.name", f"unknown model {name!r} (built-in: {', '.join(_BUILTINS)})")
    return _builtin(name).with_params(params)


def builtin_models() -> list[dict]:
    """The built-in models: name, state names, parameters with defaults, rhs, discrete flag, description,
    periodic components and default coupling (wire form, None: a request must give one)."""
    return [_builtin(n).describe() for n in _BUILTINS]


def coupling_matrix(coupling, dim: int, field: str = "coupling") -> np.ndarray:
    """Validate Gamma (H(x) = Gamma x; Gamma[i][j] = 1: component j of the sender drives component i)."""
    try:
        g = np.asarray(coupling, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInput(field, "must be a square matrix of numbers, or {\"h\": {...}} or {\"g\": {...}}") from None
    if g.shape != (dim, dim):
        raise InvalidInput(field, f"must be {dim}x{dim} for a model with {dim} state variables, got shape {g.shape}")
    if not np.all(np.isfinite(g)):
        raise InvalidInput(field, "entries must be finite")
    if not np.any(g):
        raise InvalidInput(field, "is all zeros: the nodes would not be coupled")
    return g
