"""Verification of a simulation: the thresholds a sweep measured beside the ones predicted for it.

The paper verifies its thresholds by simulation (Sec. IV): sweep the pinning strength eta (or the coupling
epsilon), read off where the clusters lock, and compare with eqs. (12), (13) and (29). This module does the
comparison in one call, :func:`verify_sweep`: from a sweep's points (each seed's, as
``engine.simulate.sweep`` hands them to ``on_point``) and the :class:`Experiment` that produced them, a
frozen :class:`VerificationReport` with

- ``measured``: each seed's thresholds (``engine.simulate.measured_thresholds``), their median over the
  seeds (a threshold not reached in a seed counts as beyond the sweep, +inf, so the median of 5, 6 and
  "never" is 6) and their ``spread`` [min, max];
- ``predicted`` (:func:`predict`): the linear prediction about the pattern (:func:`linear_prediction`:
  eqs. 12, 13, 29 with every cluster pinned; under partial control the same thresholds for a common eta on
  the pinned clusters only), what partial control does at the requested gains
  (``engine.partial_control.predict_partial_control``), and for an eta sweep the thresholds of
  ``engine.trajectory`` (Lyapunov exponents along the pinned quotient trajectory) on the swept range.

Every null comes with its reason, keyed by the value's name on the wire: ``reasons["eta_induce"]``,
``reasons["cluster_eta[2]"]`` (cluster 2), ``reasons["epsilon_window"]``; the nulls of the single-node
clusters (nothing to synchronize) share one entry, ``reasons["single_node_clusters"]``, so that the reasons
of a grid with thousands of them stay bounded by its non-trivial clusters (:data:`SINGLE_NODE_KEY`). The field names of the report
are those of ``syncpin.wire.Measured`` and ``syncpin.wire.Predicted``, so a report serialises field by
field. Pure computation: no I/O, the service reads the points and writes the result.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from engine.analysis import Analysis, ClusterThreshold, analyze
from engine.attributes import uniform_reason
from engine.errors import InvalidInput
from engine.models import NodeModel
from engine.network import Network
from engine.partial_control import pinning, predict_partial_control
from engine.patterns import Pattern
from engine.simulate import RELATIVE_TOLERANCE, MeasuredThresholds, SweepPoint, SweepResult, measured_thresholds
from engine.thresholds import Stability

__all__ = ["SINGLE_NODE_KEY", "fold_single_nodes", "Experiment", "LinearPrediction", "linear_prediction", "Thresholds", "TrajectoryPrediction", "Prediction",
           "predict", "SeedThresholds", "Spread", "Measured", "VerificationReport", "verify_sweep",
           "TRAJECTORY_MEASURE", "trajectory_cost"]

#: The trajectory prediction of a sweep averages its exponents over at most this many time units (its
#: error bars say how well that suffices; the simulation's own t_measure is usually longer than needed).
TRAJECTORY_MEASURE = 400.0

#: the thresholds each kind of sweep measures; the others are null for it
_MEASURES = {"eta": ("eta_induce", "eta_control", "cluster_eta"), "epsilon": ("epsilon_window", "cluster_epsilon")}
_NAMES = ("eta_induce", "eta_control", "epsilon_window", "cluster_eta", "cluster_epsilon")
#: The one reason for every null per-cluster entry of a single-node cluster.
SINGLE_NODE_KEY = "single_node_clusters"
#: Single-node clusters listed by index in that reason (beyond it: counted only).
SINGLE_NODE_LISTED = 10


def fold_single_nodes(reasons: dict, pattern: Pattern) -> dict:
    """``reasons`` with the entries ``cluster_eta[k]`` / ``cluster_epsilon[k]`` of single-node clusters ``k``
    replaced by one entry ``reasons[SINGLE_NODE_KEY]`` (module docstring). Returns a new dict."""
    single = [k for k, c in enumerate(pattern.clusters) if len(c) == 1]
    if not single:
        return dict(reasons)
    drop = {f"{name}[{k}]" for name in ("cluster_eta", "cluster_epsilon") for k in single}
    out = {key: why for key, why in reasons.items() if key not in drop}
    if len(out) < len(reasons):
        shown = ", ".join(map(str, single[:SINGLE_NODE_LISTED])) + (", ..." if len(single) > SINGLE_NODE_LISTED else "")
        what = "single-node cluster" + ("s" if len(single) != 1 else "")
        out[SINGLE_NODE_KEY] = (f"{len(single)} {what} ({shown}): one node each, nothing to synchronize; their "
                                "cluster_eta / cluster_epsilon entries are null")
    return out


@dataclass(frozen=True, eq=False)
class Experiment:
    """What a simulation ran, as the engine's objects: the inputs of ``engine.simulate.simulate`` (a single
    run, ``parameter=None``) or ``engine.simulate.sweep`` and what the prediction needs besides.

    ``eta`` is the control's gain (one per cluster, or one for the ``clusters`` listed; None: no
    controllers, eq. 1); an eta sweep sweeps it. ``stability`` is the MSF's stable region behind eqs. (12),
    (13), (29) (None: no linear prediction); ``stability_reason`` says why a stability the caller asked for
    gives none (e.g. an MSF positive everywhere). ``tolerance``: the absolute lock tolerance, None for the
    relative one (``engine.simulate.lock_tolerance``). ``predict_trajectory``: an eta sweep's report carries
    ``engine.trajectory``'s thresholds (about as much work as the sweep itself)."""

    network: Network
    pattern: Pattern
    model: NodeModel
    coupling: object  # the coupling of the state components, as ``simulate`` takes it
    epsilon: float
    eta: float | tuple | None = None
    clusters: tuple | None = None
    parameter: str | None = None  # "eta", "epsilon", or None for a single run
    values: tuple = ()
    seeds: tuple = (0,)
    t_transient: float = 100.0
    t_measure: float = 500.0
    tolerance: float | None = None
    stability: Stability | None = None
    stability_reason: str | None = None
    predict_trajectory: bool = True

    @property
    def partial(self) -> bool:
        """Only some clusters are pinned, or each at its own gain (``engine.partial_control.pinning``)."""
        return self.clusters is not None or isinstance(self.eta, (list, tuple, np.ndarray))

    def pinned_clusters(self) -> tuple | None:
        """The clusters a common eta pins: the listed ones, or those with a nonzero gain of their own; None:
        every cluster (full control; or no control, where eqs. 12-13 say what pinning every cluster does)."""
        if self.clusters is not None:
            return tuple(int(c) for c in self.clusters)
        if isinstance(self.eta, (list, tuple, np.ndarray)):
            return tuple(l for l, g in enumerate(self.eta) if g > 0)
        return None


# --- the linear prediction: eqs. (12), (13), (29), or their partial-control analogues ----------------------

@dataclass(frozen=True, eq=False)
class LinearPrediction:
    """Thresholds of the linearisation about the pattern for a common eta on the pinned clusters.

    Every cluster pinned (``pinned`` None): ``eta_induce`` (eq. 12), ``eta_control`` (eq. 13) and
    ``cluster_thresholds`` (eq. 29 per non-trivial cluster), exactly those of ``engine.analysis.analyze``.
    Partial control (``pinned``: the pinned clusters' indices): the same three from the finest blocks of
    ``engine.partial_control.predict_partial_control`` -- ``eta_induce`` is the largest of the blocks' thresholds
    (every cluster synchronises inside), a cluster's threshold the largest over the blocks touching it,
    ``eta_control`` also needs ``D - eta P`` stable (the errors to the controllers decay). A block no pinned
    cluster touches counts 0 when it is stable without control, else it has no threshold. Computed for a
    threshold MSF; a bounded one gives them only with every cluster pinned. ``epsilon_window`` is Sec. III's
    (no control), ``reasons`` says why each None is None (keys ``eta_induce``, ``eta_control``,
    ``cluster_thresholds[k]``, ``epsilon_window``, ...)."""

    eta_induce: float | None
    eta_control: float | None
    cluster_thresholds: tuple  # engine.analysis.ClusterThreshold, by cluster index
    epsilon_window: tuple | None
    pinned: tuple | None
    reasons: dict = field(default_factory=dict)


def _global_only(a: Analysis) -> bool:
    """The stability holds only at global synchronisation (a G coupling, engine.coupling) and the pattern has
    several clusters: the analysis' nulls and reasons stand, partial control included."""
    return a.stability is not None and a.stability.global_only is not None and a.pattern.num_clusters > 1


def linear_prediction(network: Network, analysis: Analysis, pinned=None, *, field: str = "control") -> LinearPrediction:
    """The linear prediction for ``analysis`` (``engine.analysis.analyze`` of ``network`` with a stability
    and an epsilon) when a common eta pins the clusters ``pinned`` (None: every cluster), see
    :class:`LinearPrediction`. Bad cluster indices are an InvalidInput on ``<field>.clusters[k]``."""
    a = analysis
    if a.stability is not None and uniform_reason(network):  # analyze() has nulled them already
        why = uniform_reason(network)
        if pinned is not None:
            pinning(a.pattern, 1.0, list(pinned), field=field)  # bad cluster indices are still a 422
        per_cluster = tuple(ClusterThreshold(c.cluster, None) for c in a.cluster_thresholds)
        reasons = {k: v for k, v in a.reasons.items() if not k.startswith(("eta_", "cluster_thresholds"))}
        reasons.update({"eta_induce": why, "eta_control": why, "epsilon_window": why},
                       **{f"cluster_thresholds[{k}]": why for k in range(len(per_cluster))})
        return LinearPrediction(None, None, per_cluster, None, None if pinned is None else tuple(pinned), reasons)
    if pinned is None or a.stability is None or a.epsilon is None or _global_only(a):
        return LinearPrediction(a.eta_induce, a.eta_control, tuple(a.cluster_thresholds), a.epsilon_window,
                                None if pinned is None else tuple(pinned), dict(a.reasons))
    pattern = a.pattern
    pins = pinning(pattern, 1.0, list(pinned), field=field)  # thresholds depend on which clusters, not the gain
    if pins.pinned.all():
        return linear_prediction(network, analysis, None)
    reasons = {k: v for k, v in a.reasons.items()
               if not k.startswith(("eta_induce", "eta_control", "cluster_thresholds", "block_thresholds"))}
    pinned = tuple(int(l) for l in np.flatnonzero(pins.pinned))
    if a.stability.sigma_c is None:
        why = ("thresholds of partial control are computed for a threshold MSF (predicted.partial has the "
               "stability at the requested gains)")
        per_cluster = tuple(ClusterThreshold(c.cluster, None) for c in a.cluster_thresholds)
        reasons.update({"eta_induce": why, "eta_control": why},
                       **{f"cluster_thresholds[{k}]": why for k in range(len(per_cluster))})
        return LinearPrediction(None, None, per_cluster, a.epsilon_window, pinned, reasons)
    pred = predict_partial_control(network, pattern, pins, a.stability, a.epsilon, modes=a.modes)
    # each finest block: the smallest common eta on the pinned clusters that stabilises it, or why none does
    block_eta, block_why = [], []
    for k, b in enumerate(pred.blocks):
        if any(b.pinned):
            block_eta.append(b.eta)
            block_why.append(pred.reasons.get(f"blocks[{k}].eta"))
        else:
            block_eta.append(0.0 if b.stable else None)
            block_why.append(None if b.stable else "unstable without control, and no pinned cluster touches it")

    def worst(ks, what):
        """(largest threshold of the blocks ks, None) or (None, why the first failing block has none)."""
        for k in ks:
            if block_eta[k] is None:
                return None, f"{what}: block {k} (clusters {list(pred.blocks[k].clusters)}) {block_why[k]}"
        return max((block_eta[k] for k in ks), default=0.0), None

    every = range(len(pred.blocks))
    if pred.blocks:
        eta_induce, why = worst(every, f"not inducible by pinning clusters {list(pinned)}")
    else:
        eta_induce, why = None, a.reasons.get("eta_induce") or "no transverse modes: every cluster has a single node"
    if why:
        reasons["eta_induce"] = why
    synced, why = worst(every, f"not controllable by pinning clusters {list(pinned)}")
    if why is None and pred.controller_eta is None:
        why = f"not controllable by pinning clusters {list(pinned)}: {pred.reasons.get('controller_eta')}"
    eta_control = None if why else max(synced, pred.controller_eta)
    if why:
        reasons["eta_control"] = why
    touching: dict[int, list] = {}
    for k, b in enumerate(pred.blocks):
        for l in b.clusters:
            touching.setdefault(int(l), []).append(k)
    per_cluster = []
    for k, l in enumerate(sorted(touching)):
        eta, why = worst(touching[l], f"cluster {l} does not synchronise by pinning clusters {list(pinned)}")
        per_cluster.append(ClusterThreshold(l, eta))
        if why:
            reasons[f"cluster_thresholds[{k}]"] = why
    return LinearPrediction(eta_induce, eta_control, tuple(per_cluster), a.epsilon_window, pinned, reasons)


# --- the prediction of a run or a sweep ----------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class TrajectoryPrediction:
    """``engine.trajectory``'s thresholds on a sweep's range (``syncpin.wire.TrajectoryPrediction``), asked
    at ``decay_rate``: what the sweep's transient, measuring window and relative tolerance need
    (``engine.trajectory.finite_time_rate``), 0 (the stability boundary) with an absolute tolerance."""

    eta_induce: float | None
    eta_induce_error: float | None
    eta_control: float | None
    eta_control_error: float | None
    eta_quotient_lock: float | None
    eta_burst_lock: float | None
    cluster_thresholds: tuple
    seeds: tuple
    decay_rate: float
    reasons: dict


@dataclass(frozen=True, eq=False, kw_only=True)
class Thresholds:
    """The thresholds of a sweep, measured or predicted (``syncpin.wire.Thresholds``): an eta sweep's
    ``eta_induce``, ``eta_control`` and ``cluster_eta`` per cluster, an epsilon sweep's ``epsilon_window``
    and ``cluster_epsilon``; ``reasons`` says why each None is None (module docstring)."""

    eta_induce: float | None = None
    eta_control: float | None = None
    epsilon_window: tuple | None = None
    cluster_eta: tuple | None = None
    cluster_epsilon: tuple | None = None
    reasons: dict = field(default_factory=dict)


@dataclass(frozen=True, eq=False, kw_only=True)
class Prediction(Thresholds):
    """What the theory predicts for an experiment (``syncpin.wire.Predicted``): the linear prediction
    (:class:`LinearPrediction`; for an eta sweep or a controlled run ``cluster_eta`` per cluster, None for a
    single-node cluster), ``trajectory`` for an eta sweep, ``partial`` (the prediction at the requested
    gains, ``engine.partial_control.PartialControlPrediction``) under partial control, and a reason for each None."""

    trajectory: TrajectoryPrediction | None = None
    partial: object = None  # engine.partial_control.PartialControlPrediction


def predict(experiment: Experiment, *, relative_tolerance: float | None = None,
            should_stop=None, on_progress=None) -> Prediction | None:
    """The prediction for ``experiment`` (:class:`Prediction`), or None when there is nothing to predict
    (no stability and no eta sweep).

    The linear part needs ``experiment.stability``. For an eta sweep (over some eta > 0) the trajectory
    part integrates the pinned quotient (``engine.trajectory.trajectory_thresholds``) up to the largest
    swept eta, over at most :data:`TRAJECTORY_MEASURE` time units, pinning the experiment's clusters only.
    With ``relative_tolerance`` (the sweep's relative lock tolerance) it asks for the decay the sweep's
    transient and tolerance need, so it predicts what the sweep measures; without, the stability boundary
    (decay rate 0), its quotient lock judged at the default relative tolerance, since an absolute one has
    no scale in the quotient. ``should_stop`` is polled by that integration, ``on_progress(fraction)``
    follows it (``engine.trajectory.trajectory_thresholds``)."""
    e = experiment
    kind = e.parameter or ("eta" if e.eta is not None else "epsilon")
    sweeping_eta = e.parameter == "eta" and max(e.values) > 0
    if e.stability_reason is not None:
        return Prediction(reasons=_explain_nulls({"reasons": {"stability": e.stability_reason}}, kind,
                                                 unexplained=f"no prediction: {e.stability_reason}")["reasons"])
    if e.stability is None and not sweeping_eta:
        return None
    out: dict = {"reasons": {}}
    if e.stability is not None:
        analysis = analyze(e.network, pattern=e.pattern, stability=e.stability,
                           epsilon=e.epsilon if e.epsilon > 0 else None)
        linear = linear_prediction(e.network, analysis, e.pinned_clusters())
        out.update(eta_induce=linear.eta_induce, eta_control=linear.eta_control,
                   epsilon_window=linear.epsilon_window, reasons=dict(linear.reasons))
        if kind == "eta":
            out["cluster_eta"] = _per_cluster(e.pattern, linear, out["reasons"])
        if e.partial and e.epsilon > 0 and uniform_reason(e.network):
            out["reasons"]["partial"] = uniform_reason(e.network)
        elif e.partial and e.epsilon > 0 and _global_only(analysis):
            out["reasons"]["partial"] = e.stability.global_only
        elif e.partial and e.epsilon > 0:
            gain = max(e.values) if e.parameter == "eta" else e.eta  # an eta sweep: at its largest value
            out["partial"] = predict_partial_control(e.network, e.pattern, pinning(e.pattern, gain, e.clusters),
                                                     e.stability, e.epsilon, modes=analysis.modes)
    else:
        out["reasons"]["eta_induce"] = out["reasons"]["eta_control"] = "eqs. (12)-(13) need the request's stability"
        out["reasons"]["epsilon_window"] = "the window of Sec. III needs the request's stability"
    if sweeping_eta:
        why = _no_trajectory(e)
        if why is not None:
            out["reasons"]["trajectory"] = why
        else:
            out["trajectory"] = _trajectory(e, relative_tolerance, should_stop, on_progress)
    out = _explain_nulls(out, kind)
    out["reasons"] = fold_single_nodes(out["reasons"], e.pattern)
    return Prediction(**out)


def _per_cluster(pattern: Pattern, linear: LinearPrediction, reasons: dict) -> tuple:
    """The linear prediction's per-cluster thresholds by cluster index (``cluster_eta``), with a reason in
    ``reasons`` for each None."""
    per_cluster = [None] * pattern.num_clusters
    index = {}
    for k, c in enumerate(linear.cluster_thresholds):
        per_cluster[c.cluster] = c.eta
        index[c.cluster] = k
    for l, eta in enumerate(per_cluster):
        if eta is None:
            reasons[f"cluster_eta[{l}]"] = (
                f"cluster {l} has a single node: nothing to synchronize" if len(pattern.clusters[l]) == 1
                else linear.reasons.get(f"cluster_thresholds[{index.get(l)}]") or linear.reasons.get("cluster_thresholds")
                or "eq. (29) gives no finite eta for this cluster")
    return tuple(per_cluster)


def _no_trajectory(e: Experiment) -> str | None:
    """Why an eta sweep's report carries no trajectory prediction (None: it does)."""
    if not e.predict_trajectory:
        return "not asked for (predict_trajectory: false)"
    if not len(e.pattern.nontrivial):
        return "every cluster has a single node: nothing to synchronize"
    if not e.epsilon > 0:
        return "needs a coupling strength epsilon > 0"
    return None


def _trajectory_run(e: Experiment) -> dict:
    """The arguments of ``engine.trajectory.trajectory_thresholds`` that :func:`_trajectory` and
    :func:`trajectory_cost` share (the times, seeds and eta range of the sweep's prediction)."""
    return dict(eta_max=max(e.values), t_transient=e.t_transient, t_measure=min(e.t_measure, TRAJECTORY_MEASURE),
                seeds=tuple(e.seeds),
                # the sweep reads its locks after its transient: no longer run for them
                lock_transient=e.t_transient)


def trajectory_cost(e: Experiment, *, max_steps: int | None = None):
    """The price (``engine.trajectory.trajectory_price``) of the trajectory prediction in the report of the sweep
    ``e``, or None when the report carries none (not an eta sweep over some eta > 0, not asked for, no
    non-trivial cluster, epsilon 0). The service refuses a sweep at submission with it; InvalidInput as
    ``engine.cost.trajectory_cost``."""
    from engine.trajectory import trajectory_price

    if e.parameter != "eta" or not max(e.values, default=0) > 0 or _no_trajectory(e) is not None:
        return None
    return trajectory_price(e.network, e.pattern, e.model, e.coupling,
                            epsilon=e.epsilon, max_steps=max_steps, **_trajectory_run(e))


def _trajectory(e: Experiment, relative_tolerance: float | None, should_stop,
                on_progress=None) -> TrajectoryPrediction:
    """engine.trajectory's thresholds on the sweep's range: with a relative tolerance the ``finite_time``
    reading for this sweep's own transient, measuring window and tolerance (what it measures), else the
    stability boundary (decay rate 0)."""
    from engine.trajectory import trajectory_thresholds

    relative = relative_tolerance is not None and e.t_transient + e.t_measure > 0
    t = trajectory_thresholds(e.network, e.pattern, e.model, e.coupling, e.epsilon, **_trajectory_run(e),
                              run_transient=e.t_transient if relative else None, run_measure=e.t_measure,
                              # an absolute tolerance has no scale to be read against in the quotient: its
                              # lock is then judged at the default relative one
                              tolerance=relative_tolerance or RELATIVE_TOLERANCE, should_stop=should_stop,
                              clusters=None if e.clusters is None else list(e.clusters), on_progress=on_progress)
    read = t.finite_time if relative else t
    reasons = {k.removeprefix("finite_time."): v for k, v in t.reasons.items()
               if k.startswith("finite_time.") == relative}
    return TrajectoryPrediction(read.eta_induce, read.eta_induce_error, read.eta_control, read.eta_control_error,
                                read.eta_quotient_lock, read.eta_burst_lock, tuple(read.cluster_thresholds),
                                tuple(t.seeds), read.decay_rate, reasons)


def _explain_nulls(thresholds: dict, parameter: str, per_seed: Sequence[MeasuredThresholds] = (),
                   unexplained: str | None = None) -> dict:
    """Give every null threshold in ``thresholds`` (a dict of :class:`Measured` or :class:`Prediction`
    fields; modified and returned) its reason in ``thresholds["reasons"]``, unless it has one: the seeds' own
    reasons (over several seeds, how many of them missed it), or that this kind of sweep gives no such
    value, or else ``unexplained``."""
    reasons = thresholds.setdefault("reasons", {})
    for name in _NAMES:
        value = thresholds.get(name)
        if value is None:
            keys = [name]
        elif isinstance(value, (list, tuple)):
            keys = [f"{name}[{k}]" for k, v in enumerate(value) if v is None]
        else:
            continue
        for key in keys:
            if key in reasons:
                continue
            why = [m.reasons[key] for m in per_seed if key in m.reasons]
            if why:
                reasons[key] = why[0] if len(per_seed) == 1 else f"{len(why)} of {len(per_seed)} seeds: {why[0]}"
            elif name not in _MEASURES[parameter]:
                reasons[key] = f"not given for an {parameter} sweep"
            elif unexplained is not None:
                reasons[key] = unexplained
    return thresholds


# --- what a sweep measured -----------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False, kw_only=True)
class SeedThresholds(Thresholds):
    """The thresholds one seed's sweep measured (``engine.simulate.MeasuredThresholds`` under the wire's
    names: ``cluster_eta`` / ``cluster_epsilon`` for its ``cluster_lock``), with the tolerance it used."""

    seed: int
    tolerance: float | None
    induce_intervals: tuple = ()
    control_intervals: tuple = ()
    diverged: tuple = ()


@dataclass(frozen=True, eq=False)
class Spread:
    """[min, max] over the seeds of each measured threshold (None: not reached within the sweep)."""

    eta_induce: tuple | None = None
    eta_control: tuple | None = None
    epsilon_window: tuple | None = None
    cluster_eta: tuple | None = None
    cluster_epsilon: tuple | None = None


@dataclass(frozen=True, eq=False, kw_only=True)
class Measured(Thresholds):
    """A sweep's measured thresholds over its seeds: the median of each (a threshold a seed never reached
    counts as beyond the sweep), ``spread`` their [min, max], ``by_seed`` each seed's own; ``tolerance`` the
    median of the seeds' absolute lock tolerances, ``relative_tolerance`` the fraction of the attractor's
    scale (None for an absolute tolerance); ``diverged``: the values that diverged in some seed."""

    tolerance: float | None = None
    relative_tolerance: float | None = None
    seeds: tuple = ()
    spread: Spread | None = None
    by_seed: tuple = ()
    diverged: tuple = ()


@dataclass(frozen=True, eq=False)
class VerificationReport:
    """A sweep's measured thresholds beside the predicted ones (``syncpin.wire.SimulationResult`` of a
    sweep, without its ``kind``); ``predicted`` is None when nothing is predicted."""

    parameter: str
    measured: Measured
    predicted: Prediction | None
    num_points: int


def verify_sweep(experiment: Experiment, points: Mapping[int, Sequence[SweepPoint]], *,
                 should_stop=None, on_progress=None) -> VerificationReport:
    """The report of a finished sweep (module docstring): ``points[seed]`` holds that seed's
    ``SweepPoint``s, one per swept value in any order (their ``index`` is the value's position), for every
    seed of ``experiment.seeds``. ``should_stop`` is polled by the trajectory prediction, and
    ``on_progress(fraction)`` follows it (the share of its priced work done, :func:`trajectory_cost`)."""
    e = experiment
    if e.parameter not in _MEASURES:
        raise InvalidInput("parameter", f"must be 'eta' or 'epsilon' for a sweep, got {e.parameter!r}")
    per_seed = [measured_thresholds(_sweep_result(e, seed, points.get(seed, ())), e.tolerance) for seed in e.seeds]
    return VerificationReport(e.parameter, _measured(e, per_seed),
                              predict(e, relative_tolerance=per_seed[0].relative, should_stop=should_stop,
                                      on_progress=on_progress),
                              sum(len(points.get(seed, ())) for seed in e.seeds))


def _sweep_result(e: Experiment, seed: int, points: Sequence[SweepPoint]) -> SweepResult:
    """One seed's points as the SweepResult ``engine.simulate.sweep`` returns (rows in the order of the
    values); errors of a diverged point, or given as None, are NaN."""
    pts = sorted(points, key=lambda p: p.index)
    if [p.index for p in pts] != list(range(len(e.values))):
        raise InvalidInput("points", f"seed {seed}: needs one point for each of the {len(e.values)} swept values, "
                                     f"got indices {[p.index for p in pts]}")
    m = e.pattern.num_clusters
    controllers = m if e.parameter == "eta" or e.eta is not None else 0

    def rows(name, width):
        out = np.full((len(pts), width), np.nan)
        for r, p in enumerate(pts):
            row = getattr(p, name)
            if row is not None and len(row) == width:
                out[r] = np.asarray(row, dtype=float)
        return out

    def column(name):
        return np.asarray([np.nan if getattr(p, name) is None else getattr(p, name) for p in pts], dtype=float)

    eta = e.eta if e.parameter == "epsilon" else None
    if isinstance(eta, (list, tuple, np.ndarray)):
        eta = max(eta)
    return SweepResult(parameter=e.parameter, values=np.asarray([p.value for p in pts], dtype=float),
                       cluster_errors=rows("cluster_errors", m), controller_errors=rows("controller_errors", controllers),
                       network_error=column("network_error"), nontrivial=e.pattern.nontrivial,
                       epsilon=e.epsilon if e.parameter == "eta" else None, eta=eta, dt=0.0,
                       scale=column("scale"), diverged=np.asarray([bool(p.diverged) for p in pts]))


def _median_inf(xs) -> tuple:
    """Median and (min, max) of thresholds where None means "beyond the swept range" (+inf); None back out."""
    v = np.array([math.inf if x is None else float(x) for x in xs])
    if v.size == 0:
        return None, None

    def out(x):
        return float(x) if math.isfinite(x) else None

    return out(float(np.median(v))), (out(float(v.min())), out(float(v.max())))


def _measured(e: Experiment, per_seed: list[MeasuredThresholds]) -> Measured:
    """The seeds' thresholds, their medians and spread, and a reason for each null (class Measured)."""
    locks = "cluster_eta" if e.parameter == "eta" else "cluster_epsilon"
    by_seed = []
    for seed, mt in zip(e.seeds, per_seed):
        one = dict(seed=seed, tolerance=mt.tolerance, diverged=mt.diverged, reasons=dict(mt.reasons),
                   induce_intervals=mt.induce_intervals, control_intervals=mt.control_intervals,
                   **{locks: mt.cluster_lock})
        if e.parameter == "eta":
            one.update(eta_induce=mt.eta_induce, eta_control=mt.eta_control)
        else:
            one["epsilon_window"] = mt.epsilon_window
        one["reasons"] = fold_single_nodes(one["reasons"], e.pattern)
        by_seed.append(SeedThresholds(**one))
    medians: dict = {"reasons": dict(per_seed[0].reasons) if len(per_seed) == 1 else {}}
    spread: dict = {}
    if e.parameter == "eta":
        for name in ("eta_induce", "eta_control"):
            medians[name], spread[name] = _median_inf([getattr(m, name) for m in per_seed])
    else:
        ends = [_median_inf([m.epsilon_window[j] if m.epsilon_window else None for m in per_seed]) for j in (0, 1)]
        medians["epsilon_window"] = (ends[0][0], ends[1][0])
        spread["epsilon_window"] = (ends[0][1], ends[1][1])
    per_cluster = [_median_inf([m.cluster_lock[l] for m in per_seed]) for l in range(len(per_seed[0].cluster_lock))]
    medians[locks] = tuple(med for med, _ in per_cluster)
    spread[locks] = tuple(sp for _, sp in per_cluster)
    tolerances = [m.tolerance for m in per_seed if m.tolerance is not None]
    _explain_nulls(medians, e.parameter, per_seed)
    medians["reasons"] = fold_single_nodes(medians["reasons"], e.pattern)
    return Measured(**medians, tolerance=float(np.median(tolerances)) if tolerances else None,
                    relative_tolerance=per_seed[0].relative, seeds=tuple(e.seeds), spread=Spread(**spread),
                    by_seed=tuple(by_seed), diverged=tuple(sorted({v for m in per_seed for v in m.diverged})))
