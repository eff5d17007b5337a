"""The wire models of syncpin's HTTP API (v1): the one definition of every request,
response and event body. The service validates with them and generates ``openapi.yaml`` from them; the
SDK builds requests and parses responses with them. Pydantic v2 only (no numpy).

Conventions:

- node ids are 0-based integers; a network is ``{num_nodes, edges: [[i, j, w?], ...]}`` or
  ``{adjacency: [[...], ...]}``; W is its Laplacian, ``w_ii = -sum_j w_ij`` (paper, Sec. II);
- every number is finite (NaN/inf are rejected on input and never sent on output); "no finite value" is
  ``null`` and ``reasons[field]`` says why;
- every number of a request has a range (``Range``: MAX_TIME for times, MAX_MAGNITUDE for the rest), in the
  JSON schema and in the 422 of a number outside it; the network's weights are the engine's to check
  (``engine.network.WEIGHT_RANGE``);
- eigenvalues are listed in descending order (closest to 0 first);
- requests are strict: unknown fields are rejected, strings are not numbers, booleans are not numbers.

The structural caps here (``MAX_*``) only bound what the parser will look at; the service enforces its own,
usually tighter, limits from its settings (nodes, edges, sweep points, seeds, and what a simulation or an MSF
costs, priced with the engine's own step rule) and answers 422 naming the field and the setting.
"""

from __future__ import annotations

import math
import re
from typing import Annotated, Any, Literal, Sequence, Union, get_args

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, StrictBool, field_validator, model_validator
from pydantic_core import PydanticCustomError

__all__ = [
    "API_VERSION",
    "Network", "Pattern", "PATTERN_MODELS", "body_path", "OrbitsPattern", "SubgroupPattern", "ClustersPattern",
    "EquitablePattern",
    "Model", "Coupling", "CouplingMatrix", "HCoupling", "GCoupling", "Stability", "AnalysisRequest", "Symmetry", "SymmetrySummary", "KindCounts", "TransverseBlock", "BlockThreshold", "Analysis",
    "Factor", "FactorChoice", "FactorsPattern", "PinnedBlock", "PartialPrediction", "PatternsRequest", "PatternsEntry", "PatternsFactor", "PatternsResponse",
    "ClusterThreshold", "ThresholdsRequest", "ThresholdsResult", "ClusterCrossing", "PaperThresholds",
    "TrajectoryPrediction", "Predicted",
    "ControlDesignRequest", "GroupDesign", "ControlDesign", "DESIGN_SWEEP_FRACTIONS",
    "MSFRequest", "MSFResult", "Control", "Sweep", "SimulationRequest", "Links", "SimulationCreated",
    "JobStatus", "JobError", "Thresholds", "Measured", "SeedThresholds", "Spread", "SimulationResult",
    "SimulationStatus", "SimulationList",
    "SampleEvent", "PointEvent", "ProgressEvent", "ResultEvent", "ErrorEvent", "EndEvent",
    "EVENT_MODELS", "TERMINAL_STATUSES", "parse_event",
    "ModelParameter", "ModelInfo", "ModelsResponse",
    "ValidationErrorItem", "ValidationErrorResponse", "ErrorResponse", "Health",
]

API_VERSION = "v1"

# Parser-level caps (the service's settings are the operative, tighter limits).
MAX_NODES = 1_000_000
MAX_LIST = 5_000_000
MAX_NAME = 64
MAX_EXPRESSION = 4_000
MAX_STATE = 32
MAX_PARAMS = 64

# Ranges of the numbers a request gives: wide enough for any physical scale, narrow enough that the sums,
# products and quotients the engine forms from two or three of them (a degree times a gain times a coupling,
# a time over a step) stay finite in double precision.
MAX_MAGNITUDE = 1e12
"""Largest magnitude of an entry of Gamma, a model parameter, epsilon, eta, sigma, a noise level (a network's
weights are checked by the engine against engine.network.WEIGHT_RANGE)."""
MAX_EPSILON = 1e150
"""Largest coupling strength epsilon: the reciprocal of the smallest weight (engine.network.WEIGHT_RANGE), so
that W -> cW, epsilon -> epsilon / c (which leaves eps W, and the dynamics, unchanged) stays expressible for
every admissible weight scale."""
MAX_TIME = 1e9
"""Largest time of a request (t_transient, t_measure, dt, sample_every, run_transient): time units, or
iterations of a map. The service's cost limits refuse far less (setting MAX_STEPS)."""
MAX_SEED = 2**32 - 1


def _show(x: float) -> str:
    return str(x) if isinstance(x, int) or float(f"{x:g}") != x else f"{x:g}"


def Range(lo: float, hi: float, *, lo_open: bool = False, hi_open: bool = False, integer: bool = False):
    """A number in [lo, hi] (``lo_open``/``hi_open``: that end excluded), an integer when ``integer``.

    Booleans and strings are refused (strict); a number outside the range, infinite, NaN or too large for a
    double (``1e400``, ``10^400`` for a float) is a 422 whose message names the range, e.g. ``must be a finite
    number in (0, 1e+12]``. The JSON schema carries the range (minimum/maximum, exclusive where open)."""
    text = f"{'(' if lo_open else '['}{_show(lo)}, {_show(hi)}{')' if hi_open else ']'}"
    what = "an integer" if integer else "a finite number"

    def check(v):
        if not (lo < v if lo_open else lo <= v) or not (v < hi if hi_open else v <= hi):  # NaN fails both
            raise PydanticCustomError("out_of_range", "must be {what} in {range}", {"what": what, "range": text})
        return v

    schema = {"exclusiveMinimum" if lo_open else "minimum": lo, "exclusiveMaximum" if hi_open else "maximum": hi}
    if integer:
        return Annotated[int, Field(strict=True, json_schema_extra=schema), AfterValidator(check)]
    return Annotated[float, Field(strict=True, allow_inf_nan=True, json_schema_extra=schema), AfterValidator(check)]


Finite = Annotated[float, Field(allow_inf_nan=False, strict=True)]
"""A finite JSON number (integers accepted, booleans and strings rejected): an entry of an edge or of an
adjacency row, whose range the engine checks (``engine.network.WEIGHT_RANGE``, weights and weighted degrees in
[1e-150, 1e150], a 422 naming the edge)."""
Magnitude = Range(-MAX_MAGNITUDE, MAX_MAGNITUDE)
"""A signed physical value: an entry of Gamma, a model parameter, an end of a stable interval."""
Positive = Range(0.0, MAX_MAGNITUDE, lo_open=True)
NonNegative = Range(0.0, MAX_MAGNITUDE)
Epsilon = Range(0.0, MAX_EPSILON, lo_open=True)
"""A coupling strength epsilon (its range follows the weights' scale: MAX_EPSILON)."""
Time = Range(0.0, MAX_TIME)
PositiveTime = Range(0.0, MAX_TIME, lo_open=True)
Fraction = Range(0.0, 1.0, hi_open=True)
Index = Range(0, MAX_NODES - 1, integer=True)
"""An index into the clusters or the factors of a pattern."""
NodeId = Annotated[int, Field(strict=True, ge=0, lt=MAX_NODES)]
Name = Annotated[str, Field(strict=True, min_length=1, max_length=MAX_NAME, pattern=r"^[A-Za-z_][A-Za-z0-9_]*$")]
Expression = Annotated[str, Field(strict=True, min_length=1, max_length=MAX_EXPRESSION)]
MAX_LABEL = 200
"""Longest node label (``network.labels``), in characters."""
Label = Annotated[str, Field(strict=True, max_length=MAX_LABEL)]
OptFinite = Union[float, None]
"""Response-side: a finite float or null (the reason is in ``reasons``)."""


class _Request(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class _Response(BaseModel):
    model_config = ConfigDict(extra="ignore", from_attributes=True)


# --------------------------------------------------------------------------------------------- inputs

NodeClass = Union[Annotated[int, Field(strict=True, gt=-2**53, lt=2**53)],
                  Annotated[str, Field(strict=True, min_length=1, max_length=MAX_NAME)]]
"""A node's class label: an integer (1 and "1" are different labels) or a string of at most MAX_NAME characters."""

Edge = Annotated[list[Finite], Field(min_length=2, max_length=3)]
"""``[i, j]`` (weight 1) or ``[i, j, w]`` with w > 0; undirected, each pair once."""


class Network(_Request):
    """One of ``{num_nodes, edges}`` or ``{adjacency}``. W is the Laplacian (paper, Sec. II).

    Options for real data (all off by default): ``require_connected`` refuses a disconnected network
    (accepted by default: the analysis covers every component); ``parallel_edges`` says what several rows
    for one pair mean; ``self_loops: "drop"`` leaves self-loops out (they do not change a Laplacian);
    ``weight_tolerance`` makes weights within a relative tolerance one weight class for the symmetry search
    and the admissibility checks (sorted weights are split where the relative gap exceeds it, so chains
    of close weights join one class).
    """

    num_nodes: Range(1, MAX_NODES, integer=True) | None = None
    edges: Annotated[list[Edge], Field(max_length=MAX_LIST)] | None = None
    adjacency: Annotated[list[Annotated[list[Finite], Field(max_length=MAX_NODES)]],
                         Field(min_length=1, max_length=MAX_NODES)] | None = None
    require_connected: StrictBool = Field(
        default=False, description="refuse a disconnected network (the 422 names its components)")
    parallel_edges: Literal["refuse", "sum", "max"] = Field(
        default="refuse", description="several edges for one pair: refuse (naming both), add their weights "
                                      "(parallel lines under Laplacian coupling), or keep the largest")
    self_loops: Literal["refuse", "drop"] = Field(
        default="refuse", description="self-loops (an [i, i, w] edge or a nonzero adjacency diagonal): refuse, "
                                      "or drop them (a self-loop has no effect on a Laplacian)")
    weight_tolerance: Fraction = Field(
        default=0.0, description="relative tolerance under which weights count as equal in the symmetry search "
                                 "and the admissibility checks (0: exact); spectra use the weights as given")
    node_classes: Annotated[list[NodeClass], Field(max_length=MAX_NODES)] | None = Field(
        default=None, description="a label per node (an integer or a string, e.g. 'generator' / 'load'): "
                                  "symmetries never map a node onto one of another label, and no cluster mixes "
                                  "labels")
    node_params: Annotated[dict[Name, Annotated[list[Magnitude], Field(max_length=MAX_NODES)]],
                           Field(max_length=MAX_PARAMS)] | None = Field(
        default=None, description="per-node parameter values, {name: [one value per node]} (e.g. a grid's "
                                  "injections P): nodes of different values are told apart like node classes "
                                  "(exact comparison), and a model parameter of that name takes each node's "
                                  "value in simulations and thresholds; controllers take their cluster's value")
    labels: Annotated[list[Label], Field(max_length=MAX_NODES)] | None = Field(
        default=None, description="one name per node (a bus name, a GraphML id), shown beside the node ids in "
                                  "tables, CSV headers and plots; ids stay the 0-based integers")

    @field_validator("edges")
    @classmethod
    def _edges_integral(cls, edges: list[list[float]] | None) -> list[list[float]] | None:
        if edges is None:
            return edges
        for k, edge in enumerate(edges):
            i, j = edge[0], edge[1]
            if i != int(i) or j != int(j) or not 0 <= i < MAX_NODES or not 0 <= j < MAX_NODES:
                raise ValueError(f"edge {k}: node ids must be integers in [0, {MAX_NODES - 1}], got {edge[:2]}")
            if len(edge) == 3 and not edge[2] > 0:
                raise ValueError(f"edge {k}: weight must be > 0, got {edge[2]}")
        return edges

    @model_validator(mode="after")
    def _one_form(self) -> "Network":
        by_edges = self.num_nodes is not None or self.edges is not None
        if by_edges and self.adjacency is not None:
            raise ValueError("give either {num_nodes, edges} or {adjacency}, not both")
        if not by_edges and self.adjacency is None:
            raise ValueError("give {num_nodes, edges} or {adjacency}")
        if by_edges and (self.num_nodes is None or self.edges is None):
            raise ValueError("{num_nodes, edges} needs both num_nodes and edges")
        return self

    def edge_list(self) -> list[tuple[int, int, float]]:
        """Edges as ``(i, j, w)`` with integer node ids (weight 1 when omitted)."""
        return [(int(e[0]), int(e[1]), float(e[2]) if len(e) == 3 else 1.0) for e in (self.edges or [])]


class OrbitsPattern(_Request):
    """Orbits of the full automorphism group of the weighted network."""

    kind: Literal["orbits"]


Cycle = Annotated[list[NodeId], Field(min_length=1, max_length=MAX_NODES)]


class SubgroupPattern(_Request):
    """Orbits of the group generated by ``generators``. Each generator is an image list (``g[i]`` is the
    image of node i) or a list of disjoint cycles (``[[0, 5], [1, 4]]``), the form of
    ``Analysis.symmetry.generators``: an analysis's generators can be sent back as they are."""

    kind: Literal["subgroup"]
    generators: Annotated[list[Union[Annotated[list[NodeId], Field(min_length=1, max_length=MAX_NODES)],
                                     Annotated[list[Cycle], Field(min_length=1, max_length=MAX_NODES)]]],
                          Field(min_length=1, max_length=MAX_LIST)]


class ClustersPattern(_Request):
    """A given partition; it must be admissible (eq. 2: equal total input weight from each cluster)."""

    kind: Literal["clusters"]
    clusters: Annotated[list[Annotated[list[NodeId], Field(min_length=1, max_length=MAX_NODES)]],
                        Field(min_length=1, max_length=MAX_NODES)]


class EquitablePattern(_Request):
    """The coarsest equitable partition (colour refinement): every node of a cluster receives the same weight
    from each cluster, its own included. Not the coarsest admissible partition for Laplacian coupling (that
    is the trivial one); external equitable partitions that are not equitable are given as ``clusters``."""

    kind: Literal["equitable"]


class FactorChoice(_Request):
    """One factor's pattern: ``clusters`` partition the factor's support (``symmetry.factors[factor]``), e.g.
    one of the patterns ``POST /v1/patterns`` lists for it."""

    factor: Index
    clusters: Annotated[list[Annotated[list[NodeId], Field(min_length=1, max_length=MAX_NODES)]],
                        Field(min_length=1, max_length=MAX_NODES)]


class FactorsPattern(_Request):
    """A network pattern composed factor by factor: the chosen factors take the given clusters, every other
    factor its orbits (``rest: "orbits"``) or single nodes (``rest: "trivial"``); nodes no symmetry moves
    are single nodes. The transverse blocks of different factors decouple, so eta_induce is the largest of
    the chosen factors' (threshold MSF) and of the other factors' at their orbits."""

    kind: Literal["factors"]
    choice: Annotated[list[FactorChoice], Field(max_length=MAX_NODES)]
    rest: Literal["orbits", "trivial"] = "orbits"
    exclude: Annotated[list[Literal["twins", "leaves", "other"]], Field(max_length=3)] | None = Field(
        default=None, description="factors of these kinds (symmetry.summary) that are not chosen are single "
                                  "nodes: with choice [] the orbits without, e.g., the twins and the leaves")
    min_cluster_size: Range(1, MAX_NODES, integer=True) | None = Field(
        default=None, description="factors not chosen whose orbits are all smaller are single nodes")


Pattern = Annotated[Union[OrbitsPattern, SubgroupPattern, ClustersPattern, EquitablePattern, FactorsPattern],
                    Field(discriminator="kind")]
"""The pattern of a request, told apart by ``kind``: the one list of pattern kinds. A new kind is a model
here and its engine function (``engine.patterns.PATTERN_BUILDERS``); ``PATTERN_MODELS``, the SDK's
builders, the service's error paths and the engine's dispatch follow (docs/architecture.md)."""

#: Every pattern kind, by its ``kind`` tag, derived from the union above.
PATTERN_MODELS: dict[str, type[_Request]] = {
    get_args(model.model_fields["kind"].annotation)[0]: model for model in get_args(get_args(Pattern)[0])}


#: What pydantic names the members of untagged unions and its validator steps in error locations
#: (``list[constrained-int]``, ``function-after[check(), float]``), which no field name (an identifier) has.
_UNION_MEMBER = re.compile(r"[\[\](),]")


def body_path(loc: Sequence[Any]) -> list:
    """A pydantic error location as the path of the field in the request body: without the tag pydantic
    puts after ``pattern`` for the pattern union (``pattern.factors.choice.0`` -> ``pattern.choice.0``), so
    that a field has one path whichever layer refuses it (the engine names ``pattern.choice[0]``), and
    without the names of other unions' members and validator steps."""
    loc = list(loc)
    return [x for i, x in enumerate(loc) if not (i > 0 and loc[i - 1] == "pattern" and x in PATTERN_MODELS)
            and not (isinstance(x, str) and _UNION_MEMBER.search(x))]


class Model(_Request):
    """A node model: a built-in ``{name, params}`` or a user model ``{name: "custom", state, params, rhs}``.

    User right-hand sides are parsed by the engine's whitelisted grammar (never ``eval``). ``discrete``
    marks a map x_{k+1} = f(x_k) instead of a flow dx/dt = f(x). ``periodic`` names the state variables
    that are angles (a phase theta): errors, the attractor's scale and "locked" then use the wrapped
    difference in (-pi, pi], and their random initial values are drawn from [-pi, pi]. The built-ins
    declare their own (``kuramoto`` and ``swing``: theta; ``GET /v1/models``).
    """

    name: Name
    params: Annotated[dict[Name, Magnitude], Field(max_length=MAX_PARAMS)] = Field(default_factory=dict)
    state: Annotated[list[Name], Field(min_length=1, max_length=MAX_STATE)] | None = None
    rhs: Annotated[dict[Name, Expression], Field(min_length=1, max_length=MAX_STATE)] | None = None
    discrete: StrictBool = False
    periodic: Annotated[list[Name], Field(max_length=MAX_STATE)] | None = None

    @model_validator(mode="after")
    def _custom_needs_state(self) -> "Model":
        if self.name == "custom":
            if self.state is None or self.rhs is None:
                raise ValueError("a custom model needs 'state' and 'rhs'")
        elif self.state is not None or self.rhs is not None or self.discrete or self.periodic is not None:
            raise ValueError("'state', 'rhs', 'discrete' and 'periodic' are only for name='custom'")
        return self


CouplingMatrix = Annotated[list[Annotated[list[Magnitude], Field(min_length=1, max_length=MAX_STATE)]],
                           Field(min_length=1, max_length=MAX_STATE)]
"""Γ with H(x) = Γx; ``Γ[i][j] = 1``: component j of the sender drives component i of the receiver."""

CouplingExpressions = Annotated[dict[Name, Expression], Field(min_length=1, max_length=MAX_STATE)]


class HCoupling(_Request):
    """A coupling function H of eq. (1), one expression per receiving component in the sender's state names
    (model expression grammar): node i receives ε Σ_j w_ij (H(x_j) − H(x_i)), a controller pins with
    ηε (H(s_l) − H(x_i)); a component not named receives 0. ``{"h": {"y": "x"}}`` is Γ with x → y."""

    h: CouplingExpressions = Field(description="receiving component -> expression of the sender's state, "
                                               "e.g. {\"y\": \"4*tanh(x/4)\"}")


class GCoupling(_Request):
    """A difference coupling: node i receives ε Σ_j w_ij G(x_j − x_i), a controller pins with ηε G(s_l − x_i).
    Expressions use ``<state>_d``, the difference of that component (``{"omega": "sin(theta_d)"}``); G(0) must
    be 0."""

    g: CouplingExpressions = Field(description="receiving component -> expression of the differences "
                                               "<state>_d, with G(0) = 0, e.g. {\"theta\": \"sin(theta_d)\"}")


Coupling = Union[CouplingMatrix, HCoupling, GCoupling]
"""The coupling of eq. (1): Γ (H(x) = Γx), ``{"h": {...}}`` (a function H of the sender's state) or
``{"g": {...}}`` (a function G of the difference x_j − x_i)."""

Interval = Annotated[list[Union[NonNegative, None]], Field(min_length=2, max_length=2)]
"""``[lo, hi]`` with ``hi = null`` for +∞."""


class Stability(_Request):
    """Stability of the node model, one of: ``{sigma_c}`` (Λ(σ) < 0 for σ > σ_c), ``{intervals}``
    (bounded stable regions of the MSF), or ``{model, coupling}`` (the service computes the MSF, eq. 10;
    ``coupling`` defaults to the model's ``default_coupling``)."""

    sigma_c: Positive | None = None
    intervals: Annotated[list[Interval], Field(min_length=1, max_length=1000)] | None = None
    model: Model | None = None
    coupling: Coupling | None = None

    @field_validator("intervals")
    @classmethod
    def _intervals_ordered(cls, intervals: list[list[float | None]] | None) -> list[list[float | None]] | None:
        for k, (lo, hi) in enumerate(intervals or []):
            if lo is None:
                raise ValueError(f"interval {k}: the lower end must be a number")
            if hi is not None and not hi > lo:
                raise ValueError(f"interval {k}: needs lo < hi, got [{lo}, {hi}]")
        return intervals

    @model_validator(mode="after")
    def _one_form(self) -> "Stability":
        forms = [self.sigma_c is not None, self.intervals is not None,
                 self.model is not None or self.coupling is not None]
        if sum(forms) != 1:
            raise ValueError("give exactly one of {sigma_c}, {intervals}, {model, coupling}")
        if forms[2] and self.model is None:  # coupling may be omitted: the model's default_coupling
            raise ValueError("{model, coupling} needs a model (and a coupling unless the model has a default)")
        return self


class AnalysisRequest(_Request):
    """Body of ``POST /v1/analyses``. Thresholds need ``stability`` and ``epsilon`` (else null)."""

    network: Network
    pattern: Pattern = Field(default_factory=lambda: OrbitsPattern(kind="orbits"))
    stability: Stability | None = None
    epsilon: Epsilon | None = None


class MSFRequest(_Request):
    """Body of ``POST /v1/msf``: the master stability function Λ(σ) of eq. (10) on a grid."""

    model: Model
    coupling: Coupling | None = Field(
        default=None, description="default: the model's default_coupling (GET /v1/models; the sin of the phase "
                                  "difference for kuramoto and swing); required for a model without one")
    sigma_range: Annotated[list[NonNegative], Field(min_length=2, max_length=2)] = Field(
        default_factory=lambda: [0.0, 20.0])
    num_points: Range(2, 100_000, integer=True) = 81
    t_transient: Time = 100.0
    t_measure: PositiveTime = 1000.0
    seed: Range(0, MAX_SEED, integer=True) = 0

    @field_validator("sigma_range")
    @classmethod
    def _range_ordered(cls, r: list[float]) -> list[float]:
        if not r[1] > r[0]:
            raise ValueError(f"needs lo < hi, got {r}")
        return r


Seed = Range(0, MAX_SEED, integer=True)
MAX_SEEDS = 64


def _distinct(seeds: list[int]) -> list[int]:
    if len(set(seeds)) != len(seeds):
        raise ValueError("`seeds` must not repeat a seed")
    return seeds


#: Several random starts (a simulation sweep's, a thresholds request's): one to MAX_SEEDS, none repeated.
Seeds = Annotated[list[Seed], Field(min_length=1, max_length=MAX_SEEDS), AfterValidator(_distinct)]


class Control(_Request):
    """Pinning control of eqs. (3)-(4): one controller per cluster, gain η.

    Partial control: ``clusters`` pins only those clusters (indices into the pattern's clusters) at ``eta``;
    ``eta`` as a list gives each cluster its own gain (0: not pinned). The controllers stay coupled through
    C (eq. 3). An eta sweep sweeps the common eta of the listed clusters."""

    eta: Union[NonNegative, Annotated[list[NonNegative], Field(min_length=1, max_length=MAX_NODES)]]
    clusters: Annotated[list[Index], Field(min_length=1, max_length=MAX_NODES)] | None = None

    @model_validator(mode="after")
    def _one_form(self) -> "Control":
        if isinstance(self.eta, list) and self.clusters is not None:
            raise ValueError("give one eta per cluster, or eta with clusters, not both")
        return self

    def largest(self) -> float:
        """The largest gain: the eta of the step rule and of the cost model."""
        return max(self.eta) if isinstance(self.eta, list) else self.eta


class Sweep(_Request):
    """Sweep one parameter; each value is one time-averaged ``point`` event."""

    parameter: Literal["eta", "epsilon"]
    values: Annotated[list[NonNegative], Field(min_length=1, max_length=MAX_LIST)]


class SimulationRequest(_Request):
    """Body of ``POST /v1/simulations``: a verification run of the enlarged network (eqs. 3-4).

    ``control: null`` runs the network uncontrolled. With ``sweep`` the run is repeated for each value of
    ``eta`` or ``epsilon`` (the swept value overrides the one given). ``stability`` is optional and only
    feeds ``predicted`` thresholds in the ``result`` event (eqs. 12, 13). Defaults of the times are those
    of ``engine.simulate``.
    """

    network: Network
    pattern: Pattern = Field(default_factory=lambda: OrbitsPattern(kind="orbits"))
    model: Model
    coupling: Coupling | None = Field(
        default=None, description="default: the model's default_coupling (GET /v1/models; the sin of the phase "
                                  "difference for kuramoto and swing); required for a model without one")
    epsilon: Range(0.0, MAX_EPSILON)
    control: Control | None = None
    sweep: Sweep | None = None
    stability: Stability | None = None
    t_transient: Time = 100.0
    t_measure: PositiveTime = 500.0
    dt: PositiveTime | None = Field(default=None, description="RK4 step; default: the engine's step rule")
    sample_every: PositiveTime | None = Field(
        default=None, description="time between sample events of a single run; default (t_transient + t_measure)/500")
    seed: Seed = 0
    seeds: Seeds | None = Field(
        default=None, description="run the sweep once per seed (initial conditions, noise, mismatch): points "
        "stream per seed (their `seed` field) and the measured thresholds are the median over the seeds, "
        "with `spread` [min, max]; instead of `seed`")
    noise: NonNegative = 0.0
    mismatch: Fraction = 0.0
    tolerance: Positive | None = Field(
        default=None, description="errors below this (units of the observed state component) count as locked; "
        "default: 0.005 x the attractor's scale measured in the same run (its mean absolute difference)")
    predict_trajectory: StrictBool = Field(
        default=True, description="an eta sweep's result carries engine.trajectory's thresholds on the swept "
        "range (predicted.trajectory), computed after the points and streamed as `progress` events of stage "
        "`prediction`; priced at submission with the points (engine.cost.trajectory_cost: refused on this "
        "field beyond MAX_JOB_SECONDS); false skips it")

    @model_validator(mode="after")
    def _seeds(self):
        if self.seeds is None:
            return self
        if self.seed != 0:  # 0 is the default, which a normalised request (all defaults written) carries
            raise ValueError("give `seed` or `seeds`, not both")
        if self.sweep is None and len(self.seeds) > 1:
            raise ValueError("several `seeds` need a `sweep` (a single run takes one `seed`)")
        return self

    def seed_list(self) -> list[int]:
        """The seeds the job runs, in order."""
        return list(self.seeds) if self.seeds is not None else [self.seed]


# -------------------------------------------------------------------------------------------- outputs

class Factor(_Response):
    """One factor of the geometric decomposition of Aut (MacArthur, Sánchez-García & Anderson 2008): the
    finest direct product of subgroups with disjoint supports (engine.factors says why it is the finest)."""

    support: list[int] = Field(description="the nodes this factor moves (a union of orbits)")
    order: str = Field(description="exact order of the factor, as a decimal string")
    log10_order: float
    generators: list[list[list[int]]] = Field(description="cycles of moved points, all inside support")
    orbits: list[list[int]]
    symmetric: bool = Field(description="the full symmetric group on its support (a class of twins)")

    @field_validator("order", mode="before")
    @classmethod
    def _order_str(cls, v: Any) -> str:
        return str(v)


class ThresholdsRequest(_Request):
    """Body of ``POST /v1/thresholds``: trajectory-aware thresholds (Lyapunov exponents along the pinned
    quotient trajectory, beyond the paper) beside eqs. (12), (13), (29)."""

    network: Network
    pattern: Pattern = Field(default_factory=lambda: OrbitsPattern(kind="orbits"))
    model: Model
    coupling: Coupling | None = Field(
        default=None, description="default: the model's default_coupling (GET /v1/models; the sin of the phase "
                                  "difference for kuramoto and swing); required for a model without one")
    epsilon: Epsilon
    stability: Stability | None = Field(
        default=None, description="for the paper's thresholds and the default eta_max; default: the MSF of "
                                  "model and coupling (eq. 10)")
    eta_max: Positive | None = Field(
        default=None, description="top of the eta grid; default 1.5 x eq. (13)'s eta_control (every "
                                  "cluster pinned) + 1")
    t_transient: Time = 100.0
    t_measure: PositiveTime = 400.0
    seed: Seed | None = Field(default=None, description="one random start; instead of `seeds`")
    seeds: Seeds | None = Field(
        default=None, description="random starts (initial conditions, perturbation directions): the exponents "
        "are averaged over them and the quotient's lock is their median; default 0..7 (eight), as many seeds "
        "as a sweep's measured median needs")
    decay_rate: NonNegative = Field(
        default=0.0, description="thresholds where the largest exponent falls below -decay_rate; 0 is the "
                                 "stability boundary (`finite_time` reads the rate of a simulation run)")
    tolerance: Range(0.0, 1.0, lo_open=True, hi_open=True) = Field(
        default=0.005, description="relative lock tolerance: the quotient counts as locked to its controllers "
        "below tolerance x their attractor's scale (engine.simulate's default, 0.005)")
    run_transient: PositiveTime | None = Field(
        default=100.0, description="`finite_time` predicts a simulation with this transient, measuring window "
        "`run_measure` and `tolerance`: the thresholds where an error decaying at the exponent, averaged over "
        "the window, falls below tolerance; null: not read")
    run_measure: Time = Field(
        default=500.0, description="the measuring window of the simulation `finite_time` predicts (a sweep's "
        "t_measure; 0: its error read at the end of the transient)")
    lock_transient: Time | None = Field(
        default=None, description="the locks of the stability boundary are read after this transient, in a "
        "second run of the controllers, the quotient and the bursts; default 10 x t_transient; at most "
        "t_transient: no second run")
    clusters: Annotated[list[Index], Field(min_length=1, max_length=MAX_NODES)] | None = Field(default=None, description="partial control: pin only these clusters (at the eta of the "
                                                 "grid); default every cluster")

    @model_validator(mode="after")
    def _one_seed_field(self):
        if self.seed is not None and self.seeds is not None:
            raise ValueError("give `seed` or `seeds`, not both")
        return self

    def seed_list(self) -> list[int] | None:
        """The seeds asked for, in order; None: the engine's default (engine.trajectory.DEFAULT_SEEDS)."""
        if self.seeds is not None:
            return list(self.seeds)
        return [self.seed] if self.seed is not None else None


class KindCounts(_Response):
    """Clusters or factors by kind, each counted once under its first kind in the order twins, leaves, other
    (engine.kinds): ``twins + leaves + other`` is the total."""

    twins: int = Field(description="twins: members with identical weighted neighbour sets (a factor: the full "
                                   "symmetric group on its support)")
    leaves: int = Field(description="not twins, every node in a tree hanging from the 2-core (leaves included) "
                                    "or in a tree component")
    other: int = Field(description="the rest: the symmetry a user is usually looking for")
    hanging_twins: int = Field(description="of the twins, those whose nodes also all hang in trees (the "
                                           "leaves of one hub)")


class SymmetrySummary(_Response):
    """The analysed pattern's clusters and Aut's factors by kind (engine.kinds): real grids are mostly twins
    and leaves. Filters on ``POST /v1/patterns`` (``exclude``, ``min_cluster_size``) leave them out."""

    num_clusters: int
    num_single_node_clusters: int = Field(description="clusters of one node: no transverse block, nothing to "
                                                      "control")
    num_nontrivial_clusters: int
    clusters: KindCounts = Field(description="the non-trivial clusters by kind")
    num_factors: int | None = None
    factors: KindCounts | None = Field(default=None, description="the factors of symmetry.factors by kind")
    num_hanging_nodes: int = Field(description="nodes outside the 2-core (in hanging trees or tree components)")


class Symmetry(_Response):
    """Automorphism group of the weighted network."""

    group_order: str = Field(description="exact |Aut|, as a decimal string")
    log10_group_order: float
    generators: list[list[list[int]]] = Field(description="each generator as a list of cycles (moved points only)")
    orbits: list[list[int]]
    factors: list[Factor] = Field(default_factory=list, description=(
        "the geometric decomposition: Aut is the direct product of these factors; the product of their "
        "orders is group_order exactly"))
    summary: SymmetrySummary | None = Field(default=None, description=(
        "the pattern's clusters and the factors by kind: twins, leaves (hanging trees), other"))

    @field_validator("group_order", mode="before")
    @classmethod
    def _order_str(cls, v: Any) -> str:
        return str(v)


class TransverseBlock(_Response):
    """One block of the finest orthogonal simultaneous block decomposition of B = T'WT and the cluster
    projectors (Zhang & Motter 2020; erratum 8 of docs/paper-notes.md):
    the clusters it touches and its eigenvalues (descending)."""

    clusters: list[int]
    eigenvalues: list[float]
    complete: bool = Field(
        default=True, description="false for a block too large to diagonalise: then `eigenvalues` are the few "
                                  "nearest 0 and the most negative one, all that the thresholds use")


class BlockThreshold(_Response):
    """Per-block control threshold η of eq. (29); null with a reason when there is no finite value."""

    clusters: list[int]
    eta: OptFinite = None


class ClusterThreshold(_Response):
    """Eq. (29) per cluster: the pinning strength η that stabilises every finest transverse block touching
    the cluster (for a threshold MSF, the worst of them); null with a reason when there is no finite value."""

    cluster: int
    eta: OptFinite = None


class Analysis(_Response):
    """Response of ``POST /v1/analyses`` (paper Secs. II-III, eqs. 2, 12, 13, 29)."""

    num_nodes: int
    num_edges: int
    num_components: int | None = Field(default=None, description="connected components of the network")
    num_weight_classes: int | None = Field(
        default=None, description="weight classes the symmetry search told apart (distinct weights, or classes "
                                  "within network.weight_tolerance)")
    symmetry: Symmetry
    pattern_kind: str | None = None
    clusters: list[list[int]]
    control_matrix: list[list[float]] | None = Field(
        default=None, description="dense C of eq. (2) (Laplacian diagonal) when M <= 1000 clusters; else null "
                                  "(a 4466-cluster grid would be 20 M numbers): use control_links")
    control_links: list[tuple[int, int, float]] = Field(
        default_factory=list, description="the directed links of the control network, [l, m, c_lm] for every "
                                          "nonzero c_lm with l != m; c_ll = -sum of row l (erratum 5)")
    transverse_blocks: list[TransverseBlock]
    synchronous_eigenvalues: list[float]
    synchronous_eigenvalues_complete: bool | None = Field(
        default=None, description="false when only the part of D's spectrum nearest 0 was computed")
    control_eigenvalues: list[float]
    lambda_min: OptFinite = None
    lambda_s2: OptFinite = None
    structurally_stable: bool | None = None
    epsilon_window: list[OptFinite] | None = Field(default=None, description="[eps_1, eps_2]; eps_2 null for +inf")
    eta_induce: OptFinite = None
    eta_control: OptFinite = None
    eta_induce_intervals: list[list[OptFinite]] | None = None
    eta_control_intervals: list[list[OptFinite]] | None = None
    block_thresholds: list[BlockThreshold] = Field(default_factory=list)
    cluster_thresholds: list[ClusterThreshold] = Field(
        default_factory=list, description="eq. (29) per non-trivial cluster over the finest blocks touching it")
    coupling_residual: float = 0.0
    reasons: dict[str, str] = Field(default_factory=dict)


class PatternsRequest(_Request):
    """Body of ``POST /v1/patterns``: the symmetry-induced patterns of every factor of Aut, ranked by cost.

    Each page holds patterns ``offset .. offset + limit - 1`` of every listed factor; pass ``next_cursor``
    back as ``cursor`` for the next page. ``stability`` and ``epsilon`` price the patterns (else null)."""

    network: Network
    stability: Stability | None = None
    epsilon: Epsilon | None = None
    limit: Range(1, 1000, integer=True) = 10
    cursor: Annotated[str, Field(strict=True, min_length=1, max_length=64)] | None = None
    factors: Annotated[list[Index], Field(min_length=1, max_length=MAX_NODES)] | None = Field(default=None, description="only these factors (indices into symmetry.factors)")
    exclude: Annotated[list[Literal["twins", "leaves", "other"]], Field(max_length=3)] | None = Field(
        default=None, description="leave out the factors of these kinds (symmetry.summary): twins (the full "
                                  "symmetric group on its support), leaves (support in hanging trees), other")
    min_cluster_size: Range(1, MAX_NODES, integer=True) | None = Field(
        default=None, description="leave out the factors whose orbits all have fewer nodes (no pattern of "
                                  "theirs has a cluster this large)")


class PatternsEntry(_Response):
    """One pattern of a factor. ``clusters`` partition the factor's support; the numbers are those of the
    network pattern in which every node outside the support is a cluster of its own (what
    ``POST /v1/analyses`` gives for it). The composed pattern's ``eta_induce`` is the largest of its factors'
    (threshold MSF): the transverse blocks of different factors decouple."""

    clusters: list[list[int]]
    num_controllers: int = Field(description="clusters on the factor's support (one controller each)")
    eta_induce: OptFinite = None
    eta_control: OptFinite = None
    epsilon_window: list[OptFinite] | None = None
    structurally_stable: bool | None = None
    lambda_min: OptFinite = None
    lambda_s2: OptFinite = None
    cluster_thresholds: list[ClusterThreshold] = Field(default_factory=list, description=(
        "eq. (29) per non-trivial cluster (index into clusters), every finest block touching it"))
    reasons: dict[str, str] = Field(default_factory=dict)


class PatternsFactor(_Response):
    """The page of one factor's ranked patterns (eta_induce, then controllers; null eta_induce last)."""

    index: int
    support: list[int]
    order: str
    enumeration: Literal["set_partitions", "subgroup_lattice", "cyclic_joins"] = Field(description=(
        "set_partitions: the factor is Sym(support), every set partition (Bell(k)); subgroup_lattice: every "
        "subgroup's orbit partition; cyclic_joins: cyclic subgroups of the generators and their pairwise "
        "products, and joins, up to a budget (complete false)"))
    num_patterns: str | None = Field(default=None, description="exact count (decimal string); null if unknown")
    complete: bool
    has_more: bool
    patterns: list[PatternsEntry]

    @field_validator("order", "num_patterns", mode="before")
    @classmethod
    def _count_str(cls, v: Any) -> str | None:
        return None if v is None else str(v)


class PatternsResponse(_Response):
    """Response of ``POST /v1/patterns``."""

    num_nodes: int
    group_order: str
    num_factors: int
    factors: list[PatternsFactor]
    num_filtered: int = Field(default=0, description="factors left out by exclude / min_cluster_size")
    limit: int
    next_cursor: str | None = None
class ClusterCrossing(_Response):
    """Trajectory-aware threshold of one non-trivial cluster, with its error bar."""

    cluster: int
    eta: OptFinite = None
    error: OptFinite = None
    synchronized_without_control: bool = Field(
        default=False, description="every block touching it is stable at eta = 0, along the uncontrolled "
        "trajectory (eta is then 0, as the uncontrolled network shows it: Fig. 4(b))")


class FiniteTimeThresholds(_Response):
    """What a simulation measures that reads 'locked' where its errors, averaged over run_measure after
    run_transient, are below tolerance x the attractor's scale: the same exponents read at the decay rate
    that leaves an error of the attractor's size at tolerance, averaged over that window, guarded by the
    locks read after the integration's own t_transient."""

    decay_rate: float = Field(description="r with e^{-r run_transient} (1 - e^{-r run_measure}) / (r run_measure) "
                              "= tolerance")
    run_transient: float
    run_measure: float
    eta_quotient_lock: OptFinite = Field(default=None, description="the quotient's lock after t_transient")
    eta_burst_lock: OptFinite = Field(default=None, description="the bursts' lock after t_transient")
    eta_induce: OptFinite = None
    eta_induce_error: OptFinite = None
    eta_control: OptFinite = None
    eta_control_error: OptFinite = None
    cluster_thresholds: list[ClusterCrossing] = Field(default_factory=list)


class PaperThresholds(_Response):
    """The same thresholds from eqs. (12), (13) and (29) (the MSF of an isolated node). With ``clusters``
    (partial control) their analogues for the same pins (engine.verification.linear_prediction): the
    common eta on the pinned clusters that stabilises every finest block (per cluster: the blocks touching
    it), and for eta_control also D - eta P; a threshold MSF only."""

    eta_induce: OptFinite = None
    eta_control: OptFinite = None
    cluster_thresholds: list[ClusterThreshold] = Field(default_factory=list)
    sigma_c: OptFinite = Field(default=None, description="the MSF threshold used (null for a bounded MSF)")
    reasons: dict[str, str] = Field(default_factory=dict)


class ThresholdsResult(_Response):
    """Response of ``POST /v1/thresholds``: where the largest Lyapunov exponents along the controllers' and
    the clusters' pinned trajectories cross 0 (each with an error bar), and ``paper`` (eqs. 12, 13, 29)."""

    eta_induce: OptFinite = Field(default=None, description="the larger of eta_induce_exponents and "
                                  "eta_burst_lock")
    eta_induce_error: OptFinite = None
    eta_induce_exponents: OptFinite = Field(default=None, description="where every transverse exponent along "
                                            "the pinned quotient falls below -decay_rate")
    eta_control: OptFinite = Field(default=None, description="the larger of eta_control_exponents and "
                                   "eta_quotient_lock")
    eta_control_error: OptFinite = None
    eta_control_exponents: OptFinite = Field(default=None, description="where every exponent along the "
                                             "controllers' trajectory falls below -decay_rate")
    eta_quotient_lock: OptFinite = Field(default=None, description="from which the pinned quotient, integrated "
                                         "from random starts, stays within tolerance of its controllers after "
                                         "t_transient or after lock_transient (median over the seeds)")
    eta_quotient_lock_error: OptFinite = None
    quotient_lock_by_seed: list[OptFinite] = Field(default_factory=list, description="each seed's quotient "
                                                   "lock (null: never locked on the grid)")
    eta_burst_lock: OptFinite = Field(default=None, description="from which the blocks' finite copies along "
                                      "the pinned quotient (the bursts), from random starts, stay within "
                                      "tolerance of the quotient, read as eta_quotient_lock")
    eta_burst_lock_error: OptFinite = None
    burst_lock_by_seed: list[OptFinite] = Field(default_factory=list)
    cluster_thresholds: list[ClusterCrossing] = Field(default_factory=list)
    finite_time: FiniteTimeThresholds | None = None
    eta_induce_upper: OptFinite = Field(default=None, description="end of a bounded stable region (exponents "
                                        "positive again or divergence above it); null: stable up to eta_max")
    eta_control_upper: OptFinite = None
    paper: PaperThresholds
    eta_grid: list[float] = Field(default_factory=list, description="every eta integrated, ascending")
    induce_exponent: list[OptFinite] = Field(
        default_factory=list, description="largest transverse exponent along the quotient trajectory, per eta")
    control_exponent: list[OptFinite] = Field(
        default_factory=list, description="largest exponent of all modes along the controllers, per eta")
    quotient_error: list[OptFinite] = Field(
        default_factory=list, description="the quotient's time-averaged distance to its controllers over their "
        "attractor's scale, per eta (median over the seeds; null: diverged)")
    burst_error: list[OptFinite] = Field(
        default_factory=list, description="the bursts' time-averaged distance to the quotient over its "
        "attractor's scale, per eta (median over the seeds; null: diverged)")
    epsilon: float
    t_transient: float
    t_measure: float
    dt: float
    seed: int = Field(description="the first of `seeds`")
    seeds: list[int] = Field(default_factory=list)
    decay_rate: float = 0.0
    tolerance: float = 0.005
    reasons: dict[str, str] = Field(default_factory=dict)


class MSFResult(_Response):
    """Response of ``POST /v1/msf``: Λ(σ) (eq. 10) with its standard error, stable intervals, σ_c."""

    sigma: list[float]
    exponent: list[float]
    stderr: list[float]
    stable_intervals: list[list[OptFinite]]
    sigma_c: OptFinite = None
    sigma_c_uncertainty: OptFinite = None
    interval_uncertainties: list[list[OptFinite]] | None = None
    dt: OptFinite = None
    reasons: dict[str, str] = Field(default_factory=dict)



# ------------------------------------------------------------------------- the fewest controllers

#: sweep values of a control design's verification (engine.minimal_pinning): fractions of the design's eta
#: (below it: the lock must not hold yet where eq. 29 is sharp; above: it must), and eta_max itself.
DESIGN_SWEEP_FRACTIONS = (0.0, 0.5, 0.9, 1.1, 1.5)


class ControlDesignRequest(_Request):
    """Body of ``POST /v1/control-designs``: the fewest clusters to pin, each with its eta <= ``eta_max``,
    that make the pattern stable at ``epsilon`` by the partial-control prediction (engine.minimal_pinning:
    eqs. 12, 29 on the finest blocks of B - eta P). ``model`` and ``coupling`` give the default stability
    (their MSF, eq. 10) and the verification sweep of the answer; ``t_transient``, ``t_measure`` and
    ``seeds`` are that sweep's."""

    network: Network
    pattern: Pattern = Field(default_factory=lambda: OrbitsPattern(kind="orbits"))
    model: Model
    coupling: Coupling
    epsilon: Epsilon
    eta_max: Positive = Field(description="the largest pinning strength allowed on any cluster")
    stability: Stability | None = Field(
        default=None, description="the MSF's stable region; default: the MSF of model and coupling (eq. 10). "
                                  "Pinning thresholds need a threshold MSF")
    t_transient: Time = 100.0
    t_measure: PositiveTime = 500.0
    seeds: Seeds | None = Field(default=None, description="the verification sweep's seeds (default: seed 0)")


class GroupDesign(_Response):
    """One group of intertwined clusters (a cluster-level block of B) unstable without control: its fewest
    pins. ``method``: ``enumeration`` (every subset, exact), ``greedy`` (an upper bound: a group of more than
    EXACT_GROUP_CLUSTERS clusters), ``every cluster`` (too large to diagonalise: an upper bound) or ``none``
    (a bounded MSF: no thresholds)."""

    clusters: list[int]
    pinned: list[int] | None = Field(default=None, description="null: no set within eta_max (see reason)")
    eta: OptFinite = Field(default=None, description="the smallest common eta on `pinned` that stabilises every "
                                                     "finest block of the group")
    exact: bool
    method: str
    reason: str | None = None


class ControlDesign(_Response):
    """Response of ``POST /v1/control-designs``. ``pinned``: the clusters to pin, with ``etas`` (each its
    group's threshold; any common eta >= ``eta`` works for all); ``[]``: stable without control; null: no set
    within eta_max (``reasons.pinned``). ``exact``: the count is the minimum; else it is an upper bound,
    ``lower_bound`` below it and ``reasons.exact`` why. ``verification``: a ready ``POST /v1/simulations``
    body, an eta sweep of exactly these pins (``control.clusters``), to submit as a job; priced now as that
    submission will price it (``reasons.verification`` says when it would be a 422, and why)."""

    pinned: list[int] | None = None
    etas: list[float] | None = None
    eta: OptFinite = Field(default=None, description="the largest of etas: one common eta for the whole set")
    num_controllers: int | None = Field(default=None, description="len(pinned); null with pinned")
    pinned_nodes: int | None = Field(default=None, description="nodes in the pinned clusters (pinning links)")
    exact: bool
    lower_bound: int | None = Field(default=None, description="with exact false: at least this many controllers")
    num_clusters: int = Field(description="controllers if every cluster were pinned (eqs. 3-4)")
    every_cluster_eta: OptFinite = Field(default=None, description="eq. (12): the eta that induces the pattern "
                                         "with every cluster pinned (null above eta_max)")
    num_groups: int = Field(description="groups of intertwined clusters with transverse modes")
    groups: list[GroupDesign] = Field(default_factory=list, description="the groups unstable without control")
    sigma_c: OptFinite = Field(default=None, description="the MSF threshold used (null for a bounded MSF)")
    epsilon: float
    eta_max: float
    verification: SimulationRequest | None = Field(
        default=None, description="an eta sweep of the pinned clusters only (values: fractions "
        "DESIGN_SWEEP_FRACTIONS of eta, and eta_max); for [] a single uncontrolled run; null with pinned")
    reasons: dict[str, str] = Field(default_factory=dict)

JobStatus = Literal["queued", "running", "succeeded", "failed", "cancelled"]
TERMINAL_STATUSES: frozenset[str] = frozenset({"succeeded", "failed", "cancelled"})


class Links(_Response):
    self: str
    events: str


class SimulationCreated(_Response):
    """``202`` answer of ``POST /v1/simulations``."""

    id: str
    status: JobStatus
    links: Links


class JobError(_Response):
    """Why a job failed. ``dead_letter`` is true when it was given up after ``attempts`` tries."""

    message: str
    attempts: int = 0
    dead_letter: bool = False


class Thresholds(_Response):
    """Thresholds of a sweep: measured from the simulation or predicted by eqs. (12), (13).

    For an eta sweep: ``eta_induce`` (the lowest η from which every cluster stays synchronized) and
    ``eta_control`` (from which the controllers' pattern is followed); ``cluster_eta`` per cluster.
    For an epsilon sweep: the window ``epsilon_window`` and ``cluster_epsilon`` per cluster.
    Every null has its reason: ``reasons["eta_induce"]``, ``reasons["cluster_eta[2]"]`` (cluster 2),
    ``reasons["epsilon_window[1]"]``, ... (no lock up to the largest swept value, a value this kind of sweep
    does not give). The nulls of single-node clusters (nothing to synchronize) share one entry,
    ``reasons["single_node_clusters"]``, which counts them: a grid's reasons stay as many as its non-trivial
    clusters.
    """

    eta_induce: OptFinite = None
    eta_control: OptFinite = None
    epsilon_window: list[OptFinite] | None = None
    cluster_eta: list[OptFinite] | None = None
    cluster_epsilon: list[OptFinite] | None = None
    reasons: dict[str, str] = Field(default_factory=dict)


class SeedThresholds(Thresholds):
    """The thresholds one seed's sweep measured, with the tolerance it used (``Measured.by_seed``)."""

    seed: int
    tolerance: OptFinite = Field(default=None, description="absolute lock tolerance used (units of the "
                                 "observed component); null when every value diverged")
    induce_intervals: list[list[float]] = Field(
        default_factory=list, description="maximal runs [first, last] of swept values where every cluster is "
        "locked (a bounded MSF, eq. 10, gives bounded runs)")
    control_intervals: list[list[float]] = Field(
        default_factory=list, description="the same for the controllers (eta sweeps)")
    diverged: list[float] = Field(default_factory=list, description="swept values whose run diverged")


class Spread(_Response):
    """[min, max] over the seeds of each measured threshold (null: not reached within the sweep)."""

    eta_induce: list[OptFinite] | None = None
    eta_control: list[OptFinite] | None = None
    epsilon_window: list[list[OptFinite]] | None = None
    cluster_eta: list[list[OptFinite]] | None = None
    cluster_epsilon: list[list[OptFinite]] | None = None


class Measured(Thresholds):
    """Measured thresholds of a sweep: the median over the seeds (a threshold not reached in a seed counts
    as beyond the sweep), ``spread`` their [min, max], ``by_seed`` each seed's own."""

    tolerance: OptFinite = Field(default=None, description="lock tolerance (median over the seeds; units of "
                                 "the observed component)")
    relative_tolerance: OptFinite = Field(default=None, description="the fraction of the attractor's scale "
                                          "used, or null when the request gave an absolute `tolerance`")
    seeds: list[int] = Field(default_factory=list)
    spread: Spread | None = None
    by_seed: list[SeedThresholds] = Field(default_factory=list)
    diverged: list[float] = Field(default_factory=list, description="swept values that diverged in some seed")


class TrajectoryPrediction(_Response):
    """engine.trajectory's thresholds on a sweep's range (Lyapunov exponents along the pinned quotient
    trajectory, beyond the paper), each with its error bar."""

    eta_induce: OptFinite = None
    eta_induce_error: OptFinite = None
    eta_control: OptFinite = None
    eta_control_error: OptFinite = None
    eta_quotient_lock: OptFinite = Field(default=None, description="from which the pinned quotient stays within "
                                         "the sweep's tolerance of its controllers (median over the seeds); "
                                         "eta_control is at least this")
    eta_burst_lock: OptFinite = Field(default=None, description="from which the blocks' finite copies along the "
                                      "pinned quotient stay within the sweep's tolerance of it (median over the "
                                      "seeds); eta_induce is at least this")
    cluster_thresholds: list[ClusterCrossing] = Field(default_factory=list)
    seeds: list[int] = Field(default_factory=list, description="the sweep's seeds, over which the exponents "
                             "are averaged")
    decay_rate: OptFinite = Field(default=None, description="the exponents asked for are below -decay_rate: the "
                                  "rate that leaves an error of the attractor's size at the relative tolerance, "
                                  "averaged over this sweep's measuring window after its transient; 0 (the "
                                  "stability boundary) with an absolute tolerance")
    reasons: dict[str, str] = Field(default_factory=dict)


class PinnedBlock(_Response):
    """One finest transverse block under partial control: eigenvalues of B - G on it (G: the gains of the
    clusters its modes live on), whether eps*|mu| is stable for all, and the smallest common eta on its
    pinned clusters that makes it so (null with a reason: none pinned, or its unpinned modes stay unstable)."""

    clusters: list[int]
    pinned: list[bool]
    eigenvalues: list[float]
    stable: bool | None = None
    eta: OptFinite = None


class PartialPrediction(_Response):
    """What partial control (``control.clusters`` or one eta per cluster) does, at the request's gains (an eta
    sweep: at its largest value): per finest block, per cluster (synchronises or not), and whether the errors
    to the controllers (D - diag(eta)) decay too (``controlled``)."""

    blocks: list[PinnedBlock]
    clusters_synchronized: list[bool | None]
    controller_eigenvalues: list[float] | None = None
    controlled: bool | None = None
    controller_eta: OptFinite = Field(default=None, description="the smallest common eta on the pinned "
                                      "clusters from which D - eta P is stable (the synchronous half of eq. 13 "
                                      "under these pins)")
    reasons: dict[str, str] = Field(default_factory=dict)


class Predicted(Thresholds):
    """Predicted thresholds: eqs. (12), (13) and (29) per cluster (``cluster_eta``) when the request gives a
    stability, and for an eta sweep ``trajectory`` (engine.trajectory); ``partial`` under partial control,
    where eta_induce, eta_control and cluster_eta are those of the same pins (as ``PaperThresholds``)."""

    trajectory: TrajectoryPrediction | None = None
    partial: PartialPrediction | None = None


class SimulationResult(_Response):
    """Payload of the ``result`` event and of ``result`` in the job status."""

    kind: Literal["simulation", "sweep"]
    parameter: Literal["eta", "epsilon"] | None = None
    measured: Measured | None = None
    predicted: Predicted | None = None
    final_cluster_errors: list[OptFinite] | None = Field(
        default=None, description="single run: each cluster's error (the mean |x_i - xbar_l| over its nodes, on "
        "the observed component) time-averaged over the t_measure window after t_transient, not its value at "
        "the last instant; 0 for a single-node cluster")
    final_controller_errors: list[OptFinite] | None = Field(
        default=None, description="single run: each cluster's mean |x_i - x_l'| to its controller, time-averaged "
        "over the t_measure window like final_cluster_errors")
    final_network_error: OptFinite = Field(
        default=None, description="single run: the mean |x_i - xbar| over all nodes, time-averaged over the "
        "t_measure window")
    num_samples: int | None = None
    num_points: int | None = None
    diverged: bool = Field(default=False, description="a single run whose state diverged: its final errors "
                           "are null and `reason` says where")
    reason: str | None = None


class SimulationStatus(_Response):
    """``GET /v1/simulations/{id}``."""

    id: str
    status: JobStatus
    progress: float = Field(ge=0, le=1)
    stage: Literal["points", "prediction"] = Field(
        default="points", description="what the job is doing: its points (or single run), or an eta sweep's "
        "trajectory prediction after them (progress is then 1: every point is in)")
    prediction_progress: float | None = Field(
        default=None, ge=0, le=1, description="the share of the trajectory prediction done (its priced work); "
        "null before it starts or when there is none")
    result: SimulationResult | None = None
    error: JobError | None = None
    created_at: float | None = None
    updated_at: float | None = None
    links: Links | None = None


class SimulationList(_Response):
    """``GET /v1/simulations``: jobs newest first (with API keys: the caller's only). ``result`` is left out
    (null) of the items; ``next_cursor``, when not null, fetches the next page (``?cursor=``)."""

    items: list[SimulationStatus]
    next_cursor: str | None = None


# ---------------------------------------------------------------------------------------------- events

class SampleEvent(_Response):
    """``sample``: the errors at time t of a single run (cluster error δx̂_l, controller error δx̃_l,
    network error δx̂_net, on the first state component)."""

    t: float
    cluster_errors: list[OptFinite]
    controller_errors: list[OptFinite]
    network_error: OptFinite = None


class PointEvent(_Response):
    """``point``: one sweep value, errors time-averaged over the measuring window. Points arrive in the order
    the workers finish them, which is not the sweep's order when several workers share a sweep: ``index``
    is the value's place in the sweep (``syncpin.sorted_points`` sorts by it)."""

    value: float
    index: int | None = Field(default=None, description="position of the value in the sweep's values (0-based); "
                              "points arrive in the order they finish, not in this order")
    seed: int | None = Field(default=None, description="the seed of this run (a request with `seeds` streams "
                             "one point per value and seed)")
    cluster_errors: list[OptFinite] | None = Field(description="null when the run diverged")
    controller_errors: list[OptFinite] | None = Field(description="null when the run diverged")
    network_error: OptFinite = None
    scale: OptFinite = Field(default=None, description="the attractor's scale measured in this run: the mean "
                             "absolute difference of the observed component between two independent points")
    diverged: bool = False
    reason: str | None = Field(default=None, description="why the run diverged")


class ProgressEvent(_Response):
    """``progress``: ``fraction`` is the share of the job's points streamed (or of a single run's time), and
    never decreases. ``stage``: ``points`` (the default, so that streams written before stages existed read
    the same), or ``prediction``: an eta sweep's trajectory prediction, after its points (``fraction`` is
    then 1), whose own share of its priced work done is ``stage_fraction`` (docs/cost-model.md)."""

    fraction: float = Field(ge=0, le=1)
    stage: Literal["points", "prediction"] = "points"
    stage_fraction: float | None = Field(default=None, ge=0, le=1,
                                         description="the share of the stage done (null: the stage is points, "
                                                     "whose share is fraction)")


class ResultEvent(SimulationResult):
    """``result``: measured (and, given a stability, predicted) thresholds."""


class ErrorEvent(_Response):
    message: str


class EndEvent(_Response):
    """``end``: the last event of every stream."""

    status: JobStatus


EVENT_MODELS: dict[str, type[BaseModel]] = {
    "sample": SampleEvent,
    "point": PointEvent,
    "progress": ProgressEvent,
    "result": ResultEvent,
    "error": ErrorEvent,
    "end": EndEvent,
}


def parse_event(event: str, data: str | bytes | dict) -> BaseModel:
    """Parse one SSE event (its ``event:`` name and ``data:`` JSON) into its wire model."""
    model = EVENT_MODELS.get(event)
    if model is None:
        raise ValueError(f"unknown event type {event!r}")
    if isinstance(data, dict):
        return model.model_validate(data)
    return model.model_validate_json(data)


# -------------------------------------------------------------------------------------------- catalogue

class ModelParameter(_Response):
    name: str
    default: float


class ModelInfo(_Response):
    """A built-in node model of ``GET /v1/models``."""

    name: str
    state: list[str]
    params: list[ModelParameter]
    rhs: dict[str, str] = Field(default_factory=dict, description="right-hand sides in the model grammar")
    discrete: bool = False
    description: str = ""
    periodic: list[str] = Field(default_factory=list,
                                description="state variables that are angles: distances wrap into (-pi, pi]")
    default_coupling: Union[list[list[float]], dict[str, dict[str, str]], None] = Field(
        default=None, description="the coupling a request that omits 'coupling' gets (null: it must give one)")


class ModelsResponse(_Response):
    models: list[ModelInfo]


class ValidationErrorItem(_Response):
    """One reason a request was rejected; ``loc`` is the path of the offending field."""

    loc: list[Union[str, int]]
    msg: str
    type: str = "value_error"


class ValidationErrorResponse(_Response):
    """422: every item names the field (``loc``) and the reason (``msg``); large inputs are not echoed."""

    detail: list[ValidationErrorItem]


class ErrorResponse(_Response):
    """4xx/5xx other than 422."""

    detail: str


class Health(_Response):
    status: str
    checks: dict[str, str] = Field(default_factory=dict)
