"""What a worker does with one task: build the engine inputs from the stored request, run
``engine.simulate.simulate`` (a single run, task 0) or ``engine.simulate.sweep`` (one chunk of values), and
stream the events through the worker's exactly-once emitter. The last task of a sweep to finish computes the
measured thresholds over all points (and the predicted ones of eqs. 12, 13 when a stability was given).

Event keys (channel, seq): ``s:0`` samples (seq = sample number), ``p:0`` progress of a single run (seq = the
5% step reached), ``x:{task}`` sweep points (seq = position within the task). A rerun of a task after a
crash produces the same keys, so the EMIT script drops what was already written.
"""
from __future__ import annotations

import json
import math
import time

from syncpin import wire

from service import bridge
from service.responses import strict
from service.settings import Settings
from service.store import WorkerStore
from service.task import Current, Emitter, Stop

PROGRESS_STEPS = 20
DEFAULT_SAMPLES = 500


def _f(x):
    return bridge.jsonable(float(x))


def _errors(values) -> list:
    return [_f(v) for v in values]


def _inputs(req: wire.SimulationRequest):
    network = bridge.build_network(req.network)
    pattern = bridge.build_pattern(network, req.pattern)
    model = bridge.build_model(req.model)
    return network, pattern, model, bridge.coupling_matrix(req.coupling)


def sweep_dt(req: wire.SimulationRequest, network, pattern, model, coupling) -> float:
    """One RK4 step for the whole sweep, whichever task runs a chunk of it (``engine.simulate.sweep_step``)."""
    from engine.simulate import sweep_step

    if req.dt is not None:
        return req.dt
    return sweep_step(network, pattern, model, coupling, parameter=req.sweep.parameter, values=req.sweep.values,
                      epsilon=req.epsilon, eta=req.control.eta if req.control is not None else None)


def run_task(store: WorkerStore, settings: Settings, cur: Current, job: dict, fields: dict) -> None:
    """Run one task of the job ``job`` (its decoded hash) to its end; raises :class:`Stop` when stopped."""
    req = wire.SimulationRequest.model_validate_json(job["request"])
    emitter = Emitter(store, cur, settings.sample_flush)

    def should_stop() -> bool:
        return cur.stop

    try:
        if req.sweep is None:
            _single(store, cur, req, emitter, should_stop)
        else:
            _sweep_task(store, cur, req, emitter, should_stop, int(fields.get("lo", 0)), int(fields.get("hi", 0)))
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


def _single(store: WorkerStore, cur: Current, req: wire.SimulationRequest, emitter, should_stop) -> None:
    from engine.simulate import simulate

    network, pattern, model, coupling = _inputs(req)
    horizon = req.t_transient + req.t_measure
    sample_every = req.sample_every or horizon / DEFAULT_SAMPLES
    if model.discrete:
        sample_every = max(1.0, float(round(sample_every)))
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
    result = simulate(network, pattern, model, coupling, req.epsilon, req.control.eta if req.control else None,
                      t_transient=req.t_transient, t_measure=req.t_measure, dt=req.dt, sample_every=sample_every,
                      seed=req.seed, noise=req.noise, mismatch=req.mismatch, on_sample=on_sample,
                      should_stop=should_stop)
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
    }
    _succeed(store, cur.job_id, out)


def _sweep_task(store: WorkerStore, cur: Current, req: wire.SimulationRequest, emitter, should_stop, lo: int,
                hi: int) -> None:
    from engine.simulate import sweep

    t0 = time.perf_counter()
    network, pattern, model, coupling = _inputs(req)
    dt = sweep_dt(req, network, pattern, model, coupling)
    t_inputs = time.perf_counter() - t0
    channel = f"x:{cur.task}"
    mark = store.mark(cur.job_id, channel)
    done = int(mark) + 1 if mark is not None else 0  # resume: points below the mark are already streamed
    start = lo + done
    if start < hi:
        values = req.sweep.values[start:hi]
        state = {"j": done - 1}

        def on_point(value, cluster_errors, controller_errors, network_error):
            state["j"] += 1
            index = lo + state["j"]
            emitter.add(channel, state["j"], "point", {
                "value": _f(value), "index": index, "cluster_errors": _errors(cluster_errors),
                "controller_errors": _errors(controller_errors), "network_error": _f(network_error)},
                point_index=index)

        sweep(network, pattern, model, coupling, parameter=req.sweep.parameter, values=values,
              epsilon=req.epsilon if req.sweep.parameter == "eta" else None,
              eta=(req.control.eta if req.control else None) if req.sweep.parameter == "epsilon" else None,
              t_transient=req.t_transient, t_measure=req.t_measure, dt=dt, seed=req.seed, noise=req.noise,
              mismatch=req.mismatch, on_point=on_point, should_stop=should_stop, workers=1)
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
    from engine.simulate import SweepResult, measured_thresholds

    points = store.points(cur.job_id)
    if len(points) != len(req.sweep.values):
        raise RuntimeError(f"the sweep has {len(points)} of {len(req.sweep.values)} points")

    def arr(name, width):
        rows = [[np.nan if x is None else x for x in p[name]] for p in points]
        return np.asarray(rows, dtype=float).reshape(len(points), width)

    m = len(pattern.clusters)
    ctrl_width = len(points[0]["controller_errors"])
    result = SweepResult(
        parameter=req.sweep.parameter, values=np.asarray([p["value"] for p in points], dtype=float),
        cluster_errors=arr("cluster_errors", m), controller_errors=arr("controller_errors", ctrl_width),
        network_error=np.asarray([np.nan if p["network_error"] is None else p["network_error"] for p in points]),
        nontrivial=np.flatnonzero(np.asarray([len(c) for c in pattern.clusters]) > 1),
        epsilon=req.epsilon if req.sweep.parameter == "eta" else None,
        eta=(req.control.eta if req.control else None) if req.sweep.parameter == "epsilon" else None,
        dt=0.0,
    )
    mt = measured_thresholds(result)
    measured = {"eta_induce": mt.eta_induce, "eta_control": mt.eta_control,
                "epsilon_window": list(mt.epsilon_window) if mt.epsilon_window is not None else None}
    locks = list(mt.cluster_lock)
    measured["cluster_eta" if req.sweep.parameter == "eta" else "cluster_epsilon"] = locks
    out = {"kind": "sweep", "parameter": req.sweep.parameter, "measured": bridge.jsonable(measured),
           "predicted": _predicted(req, network, pattern, req.sweep.parameter), "num_points": len(points)}
    _succeed(store, cur.job_id, out)


def _predicted(req: wire.SimulationRequest, network, pattern, parameter: str) -> dict | None:
    """Thresholds of eqs. (12), (13) (eta) or the window of Sec. III (epsilon), when a stability was given."""
    if req.stability is None:
        return None
    from engine.analysis import analyze

    stability = bridge.build_stability(req.stability)
    a = analyze(network, pattern=pattern, stability=stability, epsilon=req.epsilon if req.epsilon > 0 else None)
    out = {"eta_induce": a.eta_induce, "eta_control": a.eta_control,
           "epsilon_window": list(a.epsilon_window) if a.epsilon_window is not None else None,
           "reasons": dict(a.reasons)}
    return bridge.jsonable(out)


def _succeed(store: WorkerStore, job_id: str, result: dict) -> None:
    """Validated by the strict server model: a mistyped key is an error here, not a silently lost field."""
    body = strict(wire.SimulationResult).model_validate(result).model_dump(mode="json")
    store.finish(job_id, status="succeeded", result=body)
