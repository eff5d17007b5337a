"""What a worker does with one task: build the engine inputs from the stored request, run
``engine.simulate.simulate`` (a single run, task 0) or ``engine.simulate.sweep`` (one chunk of values), and
stream the events through the worker's exactly-once emitter. The last task of a sweep to finish reads all
points back and hands them to ``engine.verification.verify_sweep``, which measures the thresholds and puts
the predicted ones beside them; this module only serialises the report and validates it against the wire.

Event keys (channel, seq): ``s:0`` samples (seq = sample number), ``p:0`` progress of a single run (seq = the
5% step reached), ``x:{task}`` sweep points (seq = position within the task), ``q:0`` progress of an eta
sweep's trajectory prediction (stage ``prediction``, seq = the permille of its priced work reached). A
rerun of a task after a crash produces the same keys, so the EMIT script drops what was already written.

Seeds: a sweep over several seeds is one list of values x seeds points, seed after seed (service/sweeps.py
numbers them and cuts the tasks); a task's [lo, hi) lies within one seed, and its points carry ``seed`` and
``index`` (the value's position). A diverged value is a point with ``diverged: true``, null errors and a ``reason``; the job still succeeds. The engine runs with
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
from service.sweeps import task_seed
from service.task import Current, EventWriter, Stop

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
    coupling = bridge.build_coupling(model, req.coupling)
    try:  # numba's compiler cannot be interrupted in-process: compile in a child that a DELETE can kill
        bridge.prepare_kernel(settings, model, coupling, ("net",), should_stop)
        st = req.stability
        if st is not None and st.model is not None:  # the MSF behind the predicted thresholds
            sm = bridge.build_model(st.model, "stability.model")
            bridge.prepare_kernel(settings, sm, _msf_coupling(sm, bridge.build_coupling(sm, st.coupling,
                                                                                       "stability.coupling")),
                                  ("msf",), should_stop)
    except CompileCancelled:
        raise Stop("stopped while compiling") from None
    return network, pattern, model, coupling


def _msf_coupling(model, coupling):
    """The coupling whose kernel the MSF runs (engine.msf.msf_coupling: DG(0) for a G)."""
    from engine.msf import msf_coupling

    return msf_coupling(model, coupling)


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
    emitter = EventWriter(store, cur, settings.sample_flush)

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
    from engine.verification import predict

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
        "predicted": bridge.jsonable(predict(_experiment(req, network, pattern, model, coupling))),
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
    seed_pos, base = task_seed(lo, len(req.sweep.values))  # lo, hi: positions in the values x seeds list
    seed = req.seed_list()[seed_pos]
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
        _finish_sweep(store, settings, cur, req, network, pattern, model, coupling)


def _finish_sweep(store: WorkerStore, settings: Settings, cur: Current, req: wire.SimulationRequest, network,
                  pattern, model, coupling) -> None:
    """The last task of a sweep: its points, read back from the store, through engine.verification."""
    from engine.verification import verify_sweep

    points = store.points(cur.job_id)
    seeds = req.seed_list()
    if len(points) != len(req.sweep.values) * len(seeds):
        raise RuntimeError(f"the sweep has {len(points)} of {len(req.sweep.values) * len(seeds)} points")
    by_seed: dict[int, list] = {seed: [] for seed in seeds}
    for p in points:  # a point stored before seeds existed has no "seed": it belongs to the only seed
        by_seed[p.get("seed", seeds[0])].append(_sweep_point(p))
    emitter = EventWriter(store, cur, settings.sample_flush)
    try:
        report = verify_sweep(_experiment(req, network, pattern, model, coupling), by_seed,
                              should_stop=lambda: cur.stop, on_progress=_prediction_progress(emitter))
        emitter.flush()
    finally:
        emitter.close()
    if cur.stop:
        raise Stop(cur.reason)
    _succeed(store, cur.job_id, {"kind": "sweep", **bridge.jsonable(report)})


#: The prediction streams a progress event each time it has done another 1/PREDICTION_STEPS of its work.
PREDICTION_STEPS = 1000


def _prediction_progress(emitter: EventWriter):
    """The trajectory prediction's ``on_progress``: a ``progress`` event of stage ``prediction`` (channel
    ``q:0``, seq the permille reached) each time another permille of its priced work is done; the job
    hash's ``prediction_progress`` follows."""
    state = {"seq": -1}

    def on_progress(fraction: float) -> None:
        seq = min(PREDICTION_STEPS, int(math.floor(fraction * PREDICTION_STEPS + 1e-9)))
        if seq > state["seq"]:
            state["seq"] = seq
            frac = seq / PREDICTION_STEPS
            emitter.add("q:0", seq, "progress", {"fraction": 1.0, "stage": "prediction", "stage_fraction": frac},
                        progress=frac)

    return on_progress


def _sweep_point(p: dict):
    """A stored ``point`` event as the engine's SweepPoint (a null error: NaN)."""
    import numpy as np
    from engine.simulate import SweepPoint

    def array(name):
        return np.asarray(p.get(name) or [], dtype=float)

    def number(name):
        return math.nan if p.get(name) is None else float(p[name])

    return SweepPoint(value=float(p["value"]), index=int(p["index"]), cluster_errors=array("cluster_errors"),
                      controller_errors=array("controller_errors"), network_error=number("network_error"),
                      scale=number("scale"), diverged=bool(p.get("diverged")), reason=p.get("reason"))


def _experiment(req: wire.SimulationRequest, network, pattern, model, coupling):
    """The request as engine.verification's Experiment. A stability that gives no prediction (e.g. an MSF
    positive everywhere) is a reason in the prediction, not a failure of the job."""
    from engine.errors import InvalidInput, ModelDiverged
    from engine.verification import Experiment

    stability = reason = None
    try:
        stability = bridge.build_stability(req.stability)
    except (InvalidInput, ModelDiverged) as exc:
        reason = f"{exc.field}: {exc.reason}"
    if stability is not None:  # eqs. (12)-(13) of a G coupling: only at global synchronisation
        stability = stability.scoped(stability.global_only or bridge.coupling_scope(model, coupling))
    eta, clusters = _control_eta(req), _clusters(req)
    return Experiment(
        network=network, pattern=pattern, model=model, coupling=coupling, epsilon=req.epsilon,
        eta=tuple(eta) if isinstance(eta, list) else eta, clusters=None if clusters is None else tuple(clusters),
        parameter=None if req.sweep is None else req.sweep.parameter,
        values=() if req.sweep is None else tuple(req.sweep.values), seeds=tuple(req.seed_list()),
        t_transient=req.t_transient, t_measure=req.t_measure, tolerance=req.tolerance, stability=stability,
        stability_reason=reason, predict_trajectory=req.predict_trajectory)


def _succeed(store: WorkerStore, job_id: str, result: dict) -> None:
    """Validated by the strict server model: a mistyped key is an error here, not a silently lost field."""
    body = strict(wire.SimulationResult).model_validate(result).model_dump(mode="json")
    store.finish(job_id, status="succeeded", result=body)
