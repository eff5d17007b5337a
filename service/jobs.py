"""What a worker does with one task: build the engine inputs from the stored request, run
``engine.simulate.simulate`` (a single run, task 0) or ``engine.simulate.sweep`` (one chunk of values), and
stream the events through the worker's exactly-once emitter. The last task of a sweep to finish computes the
measured thresholds over all points (and the predicted ones of eqs. 12, 13 when a stability was given).

Event keys (channel, seq): ``s:0`` samples (seq = sample number), ``p:0`` progress of a single run (seq = the
5% step reached), ``x:{task}`` sweep points (seq = position within the task). A rerun of a task after a
crash produces the same keys, so the EMIT script drops what was already written.

Seeds: a sweep over several seeds is one list of values x seeds points, seed after seed; a task's [lo, hi)
lies within one seed, and its points carry ``seed`` and ``index`` (the value's position). A diverged value is
a point with ``diverged: true``, null errors and a ``reason``; the job still succeeds. The engine runs with
the settings' ``max_steps`` / ``max_samples``, the limits the request was priced with at submission.
"""
from __future__ import annotations

import json
import math
import time

from syncpin import wire

from service import bridge, limits
from service.responses import strict
from service.settings import Settings
from service.store import WorkerStore
from service.task import Current, Emitter, Stop

PROGRESS_STEPS = 20


def _f(x):
    return bridge.jsonable(float(x))


def _errors(values) -> list:
    return [_f(v) for v in values]


def _control_eta(req: wire.SimulationRequest) -> float | list | None:
    """The pinning gain of the request (one per cluster under partial control); None: no controllers (eq. 1)."""
    return req.control.eta if req.control is not None else None


def _largest_eta(req: wire.SimulationRequest) -> float | None:
    return req.control.largest() if req.control is not None else None


def _clusters(req: wire.SimulationRequest) -> list | None:
    """The pinned clusters of partial control (None: every cluster, or one eta per cluster)."""
    return req.control.clusters if req.control is not None else None


def _inputs(req: wire.SimulationRequest, settings: Settings, should_stop):
    from engine.kernels import CompileCancelled

    network = bridge.build_network(req.network)
    pattern = bridge.build_pattern(network, req.pattern)
    model = bridge.build_model(req.model)
    coupling = bridge.coupling_matrix(req.coupling)
    try:  # numba's compiler cannot be interrupted in-process: compile in a child that a DELETE can kill
        bridge.prepare_kernel(settings, model, coupling, ("net",), should_stop)
        st = req.stability
        if st is not None and st.model is not None:  # the MSF behind the predicted thresholds
            bridge.prepare_kernel(settings, bridge.build_model(st.model, "stability.model"),
                                  bridge.coupling_matrix(st.coupling, "stability.coupling"), ("msf",), should_stop)
    except CompileCancelled:
        raise Stop("stopped while compiling") from None
    return network, pattern, model, coupling


def sweep_dt(req: wire.SimulationRequest, network, pattern, model, coupling) -> float:
    """One RK4 step for the whole sweep, whichever task runs a chunk of it (``engine.simulate.sweep_step``)."""
    from engine.simulate import sweep_step

    if req.dt is not None:
        return req.dt
    return sweep_step(network, pattern, model, coupling, parameter=req.sweep.parameter, values=req.sweep.values,
                      epsilon=req.epsilon, eta=_largest_eta(req))


def run_task(store: WorkerStore, settings: Settings, cur: Current, job: dict, fields: dict) -> None:
    """Run one task of the job ``job`` (its decoded hash) to its end; raises :class:`Stop` when stopped."""
    req = wire.SimulationRequest.model_validate_json(job["request"])
    emitter = Emitter(store, cur, settings.sample_flush)

    def should_stop() -> bool:
        return cur.stop

    try:
        if req.sweep is None:
            _single(store, settings, cur, req, emitter, should_stop)
        else:
            _sweep_task(store, settings, cur, req, emitter, should_stop, int(fields.get("lo", 0)),
                        int(fields.get("hi", 0)))
    except Exception as exc:
        from engine.simulate import Cancelled

        if isinstance(exc, Stop):
            raise
        pending = emitter.pending_error()
        if pending is not None and not isinstance(pending, Stop):
            raise pending from None  # Redis failed under the writer: retry the task, do not drop it
        if cur.reason == "error":
            raise  # the writer's error, re-raised in this thread by emitter.add()
        if isinstance(exc, Cancelled) or cur.stop:
            raise Stop(cur.reason or "stopped") from None
        raise
    finally:
        emitter.close()


def _single(store: WorkerStore, settings: Settings, cur: Current, req: wire.SimulationRequest, emitter,
            should_stop) -> None:
    from engine.simulate import simulate

    network, pattern, model, coupling = _inputs(req, settings, should_stop)
    horizon = req.t_transient + req.t_measure
    sample_every = limits.sample_every(req, model.discrete)
    state = {"seq": -1, "step": 0}

    def on_sample(t, cluster_errors, controller_errors, network_error):
        state["seq"] += 1
        emitter.add("s:0", state["seq"], "sample", {
            "t": _f(t), "cluster_errors": _errors(cluster_errors), "controller_errors": _errors(controller_errors),
            "network_error": _f(network_error)})
        step = min(PROGRESS_STEPS, int(math.floor(t / horizon * PROGRESS_STEPS + 1e-9)))
        if step > state["step"]:
            state["step"] = step
            frac = step / PROGRESS_STEPS
            emitter.add("p:0", step, "progress", {"fraction": frac}, progress=frac)

    t0 = time.perf_counter()
    result = simulate(network, pattern, model, coupling, req.epsilon, _control_eta(req),
                      t_transient=req.t_transient, t_measure=req.t_measure, dt=req.dt, sample_every=sample_every,
                      seed=req.seed_list()[0], noise=req.noise, mismatch=req.mismatch, on_sample=on_sample,
                      should_stop=should_stop, max_steps=settings.max_steps, max_samples=settings.max_samples,
                      clusters=_clusters(req))
    emitter.flush()
    run = time.perf_counter() - t0
    if cur.stop:
        raise Stop(cur.reason)
    # For operators and bench/bench_service.py: the engine's wall time and the part spent streaming.
    store.record(cur.job_id, **{f"timing:{cur.task}": json.dumps({"run": run, "emit": emitter.spent})})
    out = {
        "kind": "simulation",
        "final_cluster_errors": _errors(result.cluster_errors),
        "final_controller_errors": _errors(result.controller_errors),
        "final_network_error": _f(result.network_error),
        "num_samples": state["seq"] + 1,
        "predicted": _predicted(req, network, pattern, "eta" if req.control else "epsilon"),
        "diverged": result.diverged, "reason": result.reason,
    }
    _succeed(store, cur.job_id, out)


def _sweep_task(store: WorkerStore, settings: Settings, cur: Current, req: wire.SimulationRequest, emitter,
                should_stop, lo: int, hi: int) -> None:
    from engine.simulate import sweep

    t0 = time.perf_counter()
    network, pattern, model, coupling = _inputs(req, settings, should_stop)
    dt = sweep_dt(req, network, pattern, model, coupling)
    t_inputs = time.perf_counter() - t0
    n_values = len(req.sweep.values)
    seed_pos = lo // n_values
    seed = req.seed_list()[seed_pos]
    base = seed_pos * n_values  # lo, hi are positions in the values x seeds list
    channel = f"x:{cur.task}"
    mark = store.mark(cur.job_id, channel)
    done = int(mark) + 1 if mark is not None else 0  # resume: points below the mark are already streamed
    start = lo + done
    if start < hi:
        values = req.sweep.values[start - base:hi - base]
        state = {"j": done - 1}

        def on_point(p):
            state["j"] += 1
            g = lo + state["j"]
            emitter.add(channel, state["j"], "point", {
                "value": _f(p.value), "index": g - base, "seed": seed,
                "cluster_errors": None if p.diverged else _errors(p.cluster_errors),
                "controller_errors": None if p.diverged else _errors(p.controller_errors),
                "network_error": None if p.diverged else _f(p.network_error),
                "scale": _f(p.scale), "diverged": p.diverged, "reason": p.reason}, point_index=g)

        sweep(network, pattern, model, coupling, parameter=req.sweep.parameter, values=values,
              epsilon=req.epsilon if req.sweep.parameter == "eta" else None,
              eta=_control_eta(req) if req.sweep.parameter == "epsilon" else None,
              t_transient=req.t_transient, t_measure=req.t_measure, dt=dt, seed=seed, noise=req.noise,
              mismatch=req.mismatch, on_point=on_point, should_stop=should_stop, workers=1,
              max_steps=settings.max_steps, clusters=_clusters(req))
        emitter.flush()
    t_run = time.perf_counter() - t0 - t_inputs
    if cur.stop:
        raise Stop(cur.reason)
    # For operators and bench/bench_service.py: where a task's time goes.
    store.record(cur.job_id, **{f"timing:{cur.task}": json.dumps(
        {"inputs": t_inputs, "run": t_run, "emit": emitter.spent, "lanes": hi - lo})})
    finished, num_tasks = store.task_done(cur.job_id, cur.task)
    if finished >= num_tasks:
        _finish_sweep(store, cur, req, network, pattern)


def _finish_sweep(store: WorkerStore, cur: Current, req: wire.SimulationRequest, network, pattern) -> None:
    import numpy as np
    from engine.simulate import SweepResult, measured_thresholds, seed_summary

    points = store.points(cur.job_id)
    seeds = req.seed_list()
    n_values = len(req.sweep.values)
    if len(points) != n_values * len(seeds):
        raise RuntimeError(f"the sweep has {len(points)} of {n_values * len(seeds)} points")
    m = len(pattern.clusters)
    nontrivial = np.flatnonzero(np.asarray([len(c) for c in pattern.clusters]) > 1)
    sweep_param = req.sweep.parameter
    ctrl_width = m if sweep_param == "eta" or req.control is not None else 0  # the controllers are integrated

    def rows(pts, name, width):
        out = np.full((len(pts), width), np.nan)
        for r, p in enumerate(pts):
            if p.get(name) is not None:
                out[r] = [np.nan if x is None else x for x in p[name]]
        return out

    per_seed, by_seed, diverged = [], [], set()
    for seed in seeds:
        # a point stored before seeds existed has no "seed": it belongs to the only seed
        pts = sorted((p for p in points if p.get("seed", seeds[0]) == seed), key=lambda p: p["index"])
        result = SweepResult(
            parameter=sweep_param, values=np.asarray([p["value"] for p in pts], dtype=float),
            cluster_errors=rows(pts, "cluster_errors", m), controller_errors=rows(pts, "controller_errors", ctrl_width),
            network_error=np.asarray([np.nan if p.get("network_error") is None else p["network_error"] for p in pts]),
            nontrivial=nontrivial, epsilon=req.epsilon if sweep_param == "eta" else None,
            eta=_largest_eta(req) if sweep_param == "epsilon" else None, dt=0.0,
            scale=np.asarray([np.nan if p.get("scale") is None else p["scale"] for p in pts]),
            diverged=np.asarray([bool(p.get("diverged")) for p in pts]),
        )
        mt = measured_thresholds(result, req.tolerance)
        per_seed.append(mt)
        diverged.update(mt.diverged)
        one = {"seed": seed, "tolerance": mt.tolerance, "diverged": list(mt.diverged), "reasons": dict(mt.reasons),
               "induce_intervals": [list(r) for r in mt.induce_intervals],
               "control_intervals": [list(r) for r in mt.control_intervals]}
        if sweep_param == "eta":
            one.update(eta_induce=mt.eta_induce, eta_control=mt.eta_control, cluster_eta=list(mt.cluster_lock))
        else:
            one.update(epsilon_window=list(mt.epsilon_window) if mt.epsilon_window else None,
                       cluster_epsilon=list(mt.cluster_lock))
        by_seed.append(one)
    summary = seed_summary(per_seed)
    locks = "cluster_eta" if sweep_param == "eta" else "cluster_epsilon"
    spread = {k: v for k, v in summary["spread"].items() if k != "cluster_lock"}
    spread[locks] = summary["spread"]["cluster_lock"]
    tols = [t.tolerance for t in per_seed if t.tolerance is not None]
    measured = {k: v for k, v in summary.items() if k not in ("spread", "cluster_lock")}
    measured.update({locks: summary["cluster_lock"], "spread": spread, "by_seed": by_seed, "seeds": seeds,
                     "tolerance": float(np.median(tols)) if tols else None,
                     "relative_tolerance": per_seed[0].relative, "diverged": sorted(diverged),
                     "reasons": dict(per_seed[0].reasons) if len(seeds) == 1 else {}})
    if sweep_param == "eta":
        measured.setdefault("epsilon_window", None)
    _explain_nulls(measured, sweep_param, per_seed)
    out = {"kind": "sweep", "parameter": sweep_param, "measured": bridge.jsonable(measured),
           "predicted": _predicted(req, network, pattern, sweep_param, lambda: cur.stop, per_seed[0].relative),
           "num_points": len(points)}
    _succeed(store, cur.job_id, out)


#: the thresholds each kind of sweep measures (wire.Thresholds); the others are null for it
_MEASURES = {"eta": ("eta_induce", "eta_control", "cluster_eta"), "epsilon": ("epsilon_window", "cluster_epsilon")}


def _explain_nulls(thresholds: dict, parameter: str, per_seed: list = ()) -> None:
    """A reason for every null in ``thresholds`` (measured or predicted; the wire's rule: ``reasons[field]``
    says why): the seeds' own reasons (over several seeds, how many of them missed it), or that this kind of
    sweep has no such value."""
    reasons = thresholds.setdefault("reasons", {})
    for name in ("eta_induce", "eta_control", "epsilon_window", "cluster_eta", "cluster_epsilon"):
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


def _predicted(req: wire.SimulationRequest, network, pattern, parameter: str, should_stop=None,
               relative_tolerance: float | None = None) -> dict | None:
    """Thresholds of eqs. (12), (13), (29) per cluster (eta) or the window of Sec. III (epsilon), when a
    stability was given; for an eta sweep also ``trajectory``: engine.trajectory's thresholds (Lyapunov
    exponents along the pinned quotient trajectory) on the swept range, whether or not a stability was given.
    With a relative lock tolerance they are the ``finite_time`` reading for this sweep's transient, measuring
    window and tolerance (engine.trajectory.finite_time_rate), so they predict what the sweep measures; with
    an absolute one, the stability boundary (decay rate 0)."""
    sweeping_eta = req.sweep is not None and parameter == "eta" and max(req.sweep.values) > 0
    if req.stability is None and not sweeping_eta:
        return None
    out: dict = {"reasons": {}}
    if req.stability is not None:
        from engine.analysis import analyze
        from engine.errors import InvalidInput

        try:
            stability = bridge.build_stability(req.stability)
        except InvalidInput as exc:  # e.g. an MSF positive everywhere: a prediction that does not exist, not a failure
            return bridge.jsonable({"reasons": {"stability": f"{exc.field}: {exc.reason}"}})
        a = analyze(network, pattern=pattern, stability=stability, epsilon=req.epsilon if req.epsilon > 0 else None)
        per_cluster = [None] * len(pattern.clusters)
        for c in a.cluster_thresholds:
            per_cluster[c.cluster] = c.eta
        out.update({"eta_induce": a.eta_induce, "eta_control": a.eta_control,
                    "epsilon_window": list(a.epsilon_window) if a.epsilon_window is not None else None,
                    "reasons": dict(a.reasons)})
        if parameter == "eta":
            out["cluster_eta"] = per_cluster
            index = {c.cluster: k for k, c in enumerate(a.cluster_thresholds)}
            for l, eta in enumerate(per_cluster):
                if eta is None:
                    out["reasons"][f"cluster_eta[{l}]"] = (
                        f"cluster {l} has a single node: nothing to synchronize" if len(pattern.clusters[l]) == 1
                        else a.reasons.get(f"cluster_thresholds[{index.get(l)}]") or a.reasons.get("cluster_thresholds")
                        or "eq. (29) gives no finite eta for this cluster")
        partial = _partial_prediction(req, network, pattern, stability)
        if partial is not None:
            out["partial"] = partial
    else:
        out["reasons"]["eta_induce"] = out["reasons"]["eta_control"] = "eqs. (12)-(13) need the request's stability"
        out["reasons"]["epsilon_window"] = "the window of Sec. III needs the request's stability"
    if sweeping_eta and not req.predict_trajectory:
        out["reasons"]["trajectory"] = "not asked for (predict_trajectory: false)"
    elif sweeping_eta and len(pattern.nontrivial) and req.epsilon > 0:
        from engine.simulate import RELATIVE_TOLERANCE
        from engine.trajectory import trajectory_thresholds

        relative = relative_tolerance is not None and req.t_transient + req.t_measure > 0
        model, coupling = bridge.build_model(req.model), bridge.coupling_matrix(req.coupling)
        t = trajectory_thresholds(network, pattern, model, coupling, req.epsilon, eta_max=max(req.sweep.values),
                                  t_transient=req.t_transient, t_measure=min(req.t_measure, TRAJECTORY_MEASURE),
                                  seeds=req.seed_list(), run_transient=req.t_transient if relative else None,
                                  run_measure=req.t_measure,
                                  # the sweep reads its locks after its transient: no longer run for them
                                  lock_transient=req.t_transient,
                                  # an absolute tolerance has no scale to be read against in the quotient:
                                  # its lock is then judged at the default relative one
                                  tolerance=relative_tolerance or RELATIVE_TOLERANCE, should_stop=should_stop,
                                  clusters=_clusters(req))
        # with a relative tolerance what this sweep measures (finite_time), else the stability boundary
        read = t.finite_time if relative else t
        reasons = {k.removeprefix("finite_time."): v for k, v in t.reasons.items()
                   if k.startswith("finite_time.") == relative}
        out["trajectory"] = {"eta_induce": read.eta_induce, "eta_induce_error": read.eta_induce_error,
                             "decay_rate": read.decay_rate, "eta_control": read.eta_control,
                             "eta_control_error": read.eta_control_error, "eta_quotient_lock": read.eta_quotient_lock,
                             "eta_burst_lock": read.eta_burst_lock, "seeds": list(t.seeds),
                             "cluster_thresholds": read.cluster_thresholds, "reasons": reasons}
    _explain_nulls(out, parameter)
    return bridge.jsonable(out)


def _partial_prediction(req: wire.SimulationRequest, network, pattern, stability) -> dict | None:
    """engine.control.predict_partial_control at the request's gains (an eta sweep: its largest value)."""
    ctl = req.control
    if ctl is None or (ctl.clusters is None and not isinstance(ctl.eta, list)) or not req.epsilon > 0:
        return None
    from engine.control import pinning, predict_partial_control

    eta = max(req.sweep.values) if req.sweep is not None and req.sweep.parameter == "eta" else ctl.eta
    p = predict_partial_control(network, pattern, pinning(pattern, eta, ctl.clusters), stability, req.epsilon)
    return {"blocks": [{"clusters": list(b.clusters), "pinned": list(b.pinned), "eigenvalues": b.eigenvalues,
                        "stable": b.stable, "eta": b.eta} for b in p.blocks],
            "clusters_synchronized": list(p.clusters_synchronized), "controller_eigenvalues": p.controller_eigenvalues,
            "controlled": p.controlled, "reasons": p.reasons}


#: The trajectory prediction of a sweep averages its exponents over at most this many time units (its
#: error bars say how well that suffices; the simulation's own t_measure is usually longer than needed).
TRAJECTORY_MEASURE = 400.0


def _succeed(store: WorkerStore, job_id: str, result: dict) -> None:
    """Validated by the strict server model: a mistyped key is an error here, not a silently lost field."""
    body = strict(wire.SimulationResult).model_validate(result).model_dump(mode="json")
    store.finish(job_id, status="succeeded", result=body)
