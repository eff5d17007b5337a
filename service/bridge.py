"""Translation between the wire models (``syncpin.wire``) and the engine. No physics here: the engine
computes; this module only builds its inputs from request bodies and turns its results into JSON.

Everything here runs in a pool process or a worker, never on the API's event loop.
"""
from __future__ import annotations

import dataclasses
import logging
import math
from typing import Any

import numpy as np
from pydantic import BaseModel
from syncpin import wire

from service import limits, paging
from service.inputs import build_coupling, build_model, coupling_spec
from service.responses import strict

log = logging.getLogger("syncpin.service.kernels")  # compiler output: for the operator, never for users


def jsonable(obj: Any) -> Any:
    """numpy arrays/scalars, tuples and frozen dataclasses -> JSON types; non-finite floats -> None
    (syncpin.wire: numbers in responses are always finite)."""
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if type(obj) in (list, tuple) and all(type(v) is int for v in obj):  # orbits, cycles: most of a large answer
        return list(obj)
    if isinstance(obj, int):
        return obj
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if hasattr(obj, "toarray"):  # scipy sparse
        return jsonable(obj.toarray())
    tolist = getattr(obj, "tolist", None)
    if tolist is not None:  # numpy array or scalar
        if isinstance(obj, np.ndarray) and obj.dtype.kind == "f" and obj.ndim == 1 and np.isfinite(obj).all():
            return obj.tolist()
        return jsonable(tolist())
    if isinstance(obj, (list, tuple, set, frozenset)):
        return [jsonable(v) for v in obj]
    if hasattr(obj, "__float__"):
        return jsonable(float(obj))
    return str(obj)


# ---------------------------------------------------------------------------------------- engine inputs

def build_network(net: wire.Network, field: str = "network"):
    from engine.network import network_from_adjacency, network_from_edges, with_labels

    options = {"field": field, "require_connected": net.require_connected, "self_loops": net.self_loops,
               "weight_tolerance": net.weight_tolerance, "node_classes": net.node_classes,
               "node_params": net.node_params}
    if net.adjacency is not None:
        network = network_from_adjacency(net.adjacency, **options)
    else:
        network = network_from_edges(net.num_nodes, net.edge_list(), parallel_edges=net.parallel_edges, **options)
    return with_labels(network, net.labels, f"{field}.labels")


def check_node_params(network, model) -> None:
    """422 ``network.node_params.<name>`` for a per-node parameter the model does not have."""
    from engine.attributes import check_node_params as check

    check(network, model)


def pattern_spec(pattern: wire.Pattern | None) -> dict:
    """A request's pattern as the engine's plain description (``engine.patterns.build_pattern``): its kind and
    fields, nested models (a factors pattern's choices) as dicts. Shallow: a pattern can list a million node
    ids, which are passed on as the parsed lists, not copied."""
    if pattern is None:
        return {"kind": "orbits"}
    return {name: [dict(v) for v in value] if isinstance(value, list) and value and isinstance(value[0], BaseModel)
            else value for name, value in pattern}


def build_pattern(network, pattern: wire.Pattern | None):
    from engine.patterns import build_pattern as engine_pattern

    return engine_pattern(network, pattern_spec(pattern))


def public_error(exc: BaseException) -> str:
    """What a job error or a 500 body may say about an unexpected exception: its type and message, except
    for the compiler's (numba, llvmlite), whose messages quote generated code and compiler internals."""
    mod = type(exc).__module__ or ""
    if mod.split(".")[0] in ("numba", "llvmlite"):
        return "the model's kernel could not be compiled; simplify the right-hand sides"
    return f"{type(exc).__name__}: {exc}"


def configure_kernels(settings) -> None:
    """The kernel cache bounds and the code-size limit of ``settings``, for this process (pool processes and
    workers call it at start)."""
    from engine import kernels

    kernels.configure(memory=settings.kernel_cache_memory, disk=settings.kernel_cache_disk,
                      max_source=settings.max_kernel_source)


def warm_kernels(settings, parts, should_stop=None) -> int:
    """Compile (once per kernel directory, in a child) and load the built-in models' kernels, so that the
    first MSF or simulation of a built-in model pays neither (``KERNEL_WARM`` chooses the couplings)."""
    from engine import kernels

    if settings.kernel_warm == "none":
        return 0
    try:
        return kernels.warm_builtins(parts=parts, which=settings.kernel_warm, should_stop=should_stop)
    except kernels.CompileFailed as exc:
        log.error("warming the built-in kernels: %s (compiler exit status %s); its output ends:\n%s",
                  exc.reason, exc.returncode, exc.output)
        raise


def prepare_kernel(settings, model, coupling, parts, should_stop=None) -> None:
    """Compile the kernel of (model, coupling) in a killable child under ``KERNEL_COMPILE_TIMEOUT``
    (engine.kernels.prepare); raises engine.kernels.CompileCancelled when ``should_stop`` turns true."""
    from engine import kernels

    try:
        kernels.prepare([(model, coupling)], parts=parts, timeout=settings.kernel_compile_timeout,
                        should_stop=should_stop)
    except kernels.CompileTimeout as exc:
        raise kernels.CompileTimeout(exc.field, f"{exc.reason} (setting KERNEL_COMPILE_TIMEOUT)") from None
    except kernels.CompileFailed as exc:
        log.error("compiling a kernel for model %r failed (exit status %s); the compiler's output ends:\n%s",
                  model.name, exc.returncode, exc.output)
        raise


def coupling_matrix(coupling, field: str = "coupling", model=None):
    """The engine's form of a wire coupling (service.inputs.coupling_spec): Gamma as an ndarray, or the
    ``{"h": ...}`` / ``{"g": ...}`` spec; None (omitted) is ``model``'s default coupling."""
    return coupling_spec(coupling, field, model)


def build_stability(stability: wire.Stability | None, field: str = "stability"):
    from engine.thresholds import Stability

    if stability is None:
        return None
    if stability.sigma_c is not None:
        return Stability.threshold(stability.sigma_c)
    if stability.intervals is not None:
        return Stability.bounded([(lo, hi) for lo, hi in stability.intervals])
    from engine.errors import InvalidInput, ModelDiverged

    try:
        result = run_msf_engine(stability.model, stability.coupling)
        scope = coupling_scope(build_model(stability.model), stability.coupling)
    except (InvalidInput, ModelDiverged) as exc:  # the engine names fields of an MSF request: re-root them
        raise type(exc)(f"{field}.{exc.field}", exc.reason) from None
    return stability_from_msf(result).scoped(scope)


def coupling_scope(model, coupling) -> str | None:
    """Why eqs. (12)-(13) hold only at global synchronisation for this coupling (a G with DG not constant:
    engine.coupling.global_only_reason), else None."""
    from engine.coupling import global_only_reason, parse_coupling

    return global_only_reason(parse_coupling(model, coupling_spec(coupling, model=model)
                                             if not hasattr(coupling, "kind") else coupling))


def stability_from_msf(result):
    """Λ(σ) < 0 above σ_c -> a threshold; bounded stable regions -> intervals (eq. 10)."""
    from engine.errors import InvalidInput
    from engine.thresholds import Stability

    intervals = [tuple(iv) for iv in (result.stable_intervals or ())]
    if result.sigma_c is not None and (not intervals or intervals[-1][1] is None):
        return Stability.threshold(float(result.sigma_c))
    if intervals:
        return Stability.bounded([(float(lo), None if hi is None else float(hi)) for lo, hi in intervals])
    raise InvalidInput("stability.model", "the master stability function is positive on the whole sigma "
                                          "range: no coupling strength synchronizes this model")


#: The sigma grid of an MSF that stands in for a stability (a request's ``{model, coupling}``, or none given).
DEFAULT_SIGMA_RANGE = (0.0, 20.0)


def run_msf_engine(model: wire.Model, coupling, *, sigma_range=DEFAULT_SIGMA_RANGE, num_points=81, t_transient=100.0,
                   t_measure=1000.0, seed=0, field: str = "model"):
    from engine.msf import master_stability

    node_model = build_model(model, field=field)
    return master_stability(node_model, coupling_matrix(coupling, model=node_model), sigma_range=tuple(sigma_range),
                            num_points=num_points, t_transient=t_transient, t_measure=t_measure, seed=seed)


# ------------------------------------------------------------------------------------------ entry points

def analysis(body, settings=None) -> bytes:
    """``POST /v1/analyses``: paper Secs. II-III through ``engine.analysis.analyze``."""
    from engine.analysis import analyze

    req = _parse(wire.AnalysisRequest, body)
    if settings is not None:
        limits.check_analysis(req, settings)
    network = build_network(req.network)
    stability = build_stability(req.stability)
    # The pattern is built by analyze(), which needs the group anyway: one search, not two.
    result = analyze(network, pattern=pattern_spec(req.pattern), stability=stability, epsilon=req.epsilon)
    return analysis_json(result, as_bytes=True, network=network)


def thresholds(body, settings=None) -> bytes:
    """``POST /v1/thresholds``: ``engine.trajectory`` beside eqs. (12), (13), (29) of ``engine.analysis`` (for
    partial control, ``clusters``, their analogues for the same pins: ``engine.verification.linear_prediction``)."""
    from engine.analysis import analyze
    from engine.errors import InvalidInput
    from engine.trajectory import default_eta_max, seed_tuple, trajectory_thresholds
    from engine.verification import linear_prediction

    req = _parse(wire.ThresholdsRequest, body)
    if settings is not None:
        limits.check_thresholds(req, settings)
    network = build_network(req.network)
    pattern = build_pattern(network, req.pattern)
    model = build_model(req.model)
    check_node_params(network, model)
    gamma = build_coupling(model, req.coupling)
    if settings is not None and req.eta_max is not None:  # priced before the MSF and the analysis
        limits.check_thresholds_cost(req, settings, network, pattern, model, gamma, req.eta_max)
    if req.stability is not None:
        stability = build_stability(req.stability)
    else:  # the MSF of the same model and coupling (eq. 10)
        stability = stability_from_msf(run_msf_engine(req.model, req.coupling))
    paper = analyze(network, pattern, stability.scoped(stability.global_only or coupling_scope(model, gamma)),
                    req.epsilon)
    eta_max = req.eta_max if req.eta_max is not None else default_eta_max(paper)
    if eta_max is None:
        why = paper.reasons.get("eta_control") or "no finite eta_control for this stability and epsilon"
        raise InvalidInput("eta_max", f"the default eta_max is 1.5 x eq. (13)'s eta_control + 1, and {why}: give "
                                      "the top of the eta grid explicitly")
    if settings is not None and req.eta_max is None:
        limits.check_thresholds_cost(req, settings, network, pattern, model, gamma, eta_max,
                                     default=", the default 1.5 x eq. (13)'s eta_control + 1: give a smaller eta_max")
    result = trajectory_thresholds(network, pattern, model, gamma, req.epsilon, eta_max=eta_max,
                                   t_transient=req.t_transient, t_measure=req.t_measure,
                                   seeds=seed_tuple(req.seed_list()), decay_rate=req.decay_rate,
                                   tolerance=req.tolerance, run_transient=req.run_transient,
                                   run_measure=req.run_measure, lock_transient=req.lock_transient,
                                   clusters=req.clusters)
    linear = linear_prediction(network, paper, req.clusters, field="")  # the same pins as the trajectory
    fields = wire.ThresholdsResult.model_fields
    data = {k: v for k, v in jsonable(result).items() if k in fields}
    data["paper"] = {
        "eta_induce": linear.eta_induce, "eta_control": linear.eta_control,
        "cluster_thresholds": jsonable(linear.cluster_thresholds), "sigma_c": stability.sigma_c,
        "reasons": {k: v for k, v in linear.reasons.items() if k.startswith(("eta_", "cluster_thresholds"))},
    }
    return strict(wire.ThresholdsResult).model_validate(data).model_dump_json().encode()


def control_design(body, settings=None) -> bytes:
    """``POST /v1/control-designs``: the fewest clusters to pin (``engine.minimal_pinning``), with a ready
    verification sweep of exactly those pins (a ``POST /v1/simulations`` body)."""
    from engine.errors import InvalidInput
    from engine.minimal_pinning import minimal_pinning
    from engine.modes import mode_spectra

    req = _parse(wire.ControlDesignRequest, body)
    if settings is not None:
        limits.check_control_design(req, settings)
    network = build_network(req.network)
    pattern = build_pattern(network, req.pattern)
    model = build_model(req.model)
    coupling = build_coupling(model, req.coupling)  # 422 on coupling, as every other route
    modes = mode_spectra(network, pattern)
    if settings is not None:  # priced before the MSF
        limits.check_design_cost(modes.transverse_blocks, settings)
    if req.stability is not None:
        stability, given = build_stability(req.stability), req.stability.model_dump(exclude_none=True)
    else:  # the MSF of the same model and coupling (eq. 10)
        stability, given = stability_from_msf(run_msf_engine(req.model, req.coupling)), None
    design = minimal_pinning(network, pattern, stability, req.epsilon, req.eta_max, modes=modes)
    data = {k: jsonable(getattr(design, k)) for k in ("pinned", "etas", "eta", "exact", "lower_bound",
                                                       "num_clusters", "every_cluster_eta", "num_groups",
                                                       "pinned_nodes", "epsilon", "eta_max", "reasons")}
    data["num_controllers"] = None if design.pinned is None else len(design.pinned)
    data["groups"] = [jsonable(g) for g in design.groups]
    data["sigma_c"] = stability.sigma_c
    data["verification"] = _verification(req, design, stability, given)
    if settings is not None and data["verification"] is not None:
        # Priced as POST /v1/simulations will price it: the answer says now when that would be a 422.
        try:
            limits.check_simulation_cost(wire.SimulationRequest.model_validate(data["verification"]), settings,
                                         network, pattern, model, coupling)
        except (limits.LimitExceeded, InvalidInput) as exc:
            why = exc.msg if isinstance(exc, limits.LimitExceeded) else f"{exc.field}: {exc.reason}"
            data["reasons"]["verification"] = (f"submitted as it is, the sweep would be refused: {why}; "
                                               "shorten t_transient / t_measure in the design request")
    return strict(wire.ControlDesign).model_validate(data).model_dump_json().encode()


def _verification(req: wire.ControlDesignRequest, design, stability, given) -> dict | None:
    """The ``POST /v1/simulations`` body that verifies a design: an eta sweep of its pins only (values
    ``wire.DESIGN_SWEEP_FRACTIONS`` of its eta, and eta_max), with the stability it was designed for, so that
    the job's ``predicted`` carries the same pins' thresholds (engine.verification.linear_prediction). The
    trajectory prediction is left out (``predict_trajectory: false``): at grid size it costs as much as the
    sweep, and the sweep's measured locks are what verify the design. ``[]``: one uncontrolled run."""
    if design.pinned is None:
        return None
    body = {"network": req.network.model_dump(mode="json", exclude_none=True),
            "pattern": req.pattern.model_dump(mode="json", exclude_none=True),
            "model": req.model.model_dump(mode="json", exclude_none=True), "coupling": req.coupling,
            "epsilon": req.epsilon, "t_transient": req.t_transient, "t_measure": req.t_measure,
            "stability": given if given is not None else (
                {"sigma_c": stability.sigma_c} if stability.sigma_c is not None
                else {"intervals": [list(iv) for iv in stability.intervals]}),
            "predict_trajectory": False}
    if req.seeds is not None:
        body["seeds"] = list(req.seeds)
    if design.pinned:
        values = sorted({round(f * design.eta, 12) for f in wire.DESIGN_SWEEP_FRACTIONS
                         if f * design.eta <= design.eta_max} | {design.eta_max})
        body["control"] = {"eta": 0.0, "clusters": list(design.pinned)}
        body["sweep"] = {"parameter": "eta", "values": values}
    else:
        body.pop("seeds", None)  # a single run takes one seed
        if req.seeds is not None:
            body["seed"] = req.seeds[0]
    return wire.SimulationRequest.model_validate(body).model_dump(mode="json", exclude_none=True)


def _parse(model, body):
    """Bodies come as JSON text from the API (parsed by pydantic's Rust core) or as dicts."""
    if isinstance(body, (bytes, str)):
        return model.model_validate_json(body)
    return model.model_validate(body)


#: Above this many clusters the dense control matrix is left out of the response (control_links has it all).
DENSE_CONTROL_LIMIT = 1000


def factors_json(factors) -> list[dict]:
    """``symmetry.factors``: the geometric decomposition (engine.factors)."""
    return [{"support": list(f.support), "order": f.order_decimal, "log10_order": math.log10(f.order),
             "generators": jsonable(f.generators), "orbits": jsonable(f.orbits), "symmetric": f.symmetric}
            for f in factors]


def analysis_json(result, as_bytes: bool = False, network=None):
    """Only the wire fields: the engine's Analysis also carries the bases (``modes``), which can be large.
    With ``network``, ``symmetry.factors`` and ``symmetry.summary`` are filled in (they need the links)."""
    data = {}
    for name in wire.Analysis.model_fields:
        if name in ("symmetry", "pattern_kind", "control_matrix", "control_links"):
            continue
        if hasattr(result, name):
            data[name] = jsonable(getattr(result, name))
    sym = result.symmetry
    data["symmetry"] = {"group_order": sym.group_order_decimal, "log10_group_order": jsonable(sym.log10_group_order),
                        "generators": jsonable(sym.generators), "orbits": jsonable(sym.orbits)}
    if network is not None:
        from engine.factors import geometric_factors

        from engine.kinds import symmetry_summary

        factors = geometric_factors(network, sym)
        data["symmetry"]["factors"] = factors_json(factors)
        data["symmetry"]["summary"] = jsonable(symmetry_summary(network, result.clusters, factors))
    data["pattern_kind"] = getattr(getattr(result, "pattern", None), "kind", None)
    c = result.control_matrix.tocoo()  # sparse in the engine: M can be in the thousands
    link = (c.row != c.col) & (c.data != 0)
    data["control_links"] = [list(t) for t in zip(c.row[link].tolist(), c.col[link].tolist(), c.data[link].tolist())]
    data["control_matrix"] = jsonable(result.control_matrix) if c.shape[0] <= DENSE_CONTROL_LIMIT else None
    try:
        out = strict(wire.Analysis).model_validate(data)
    except ValueError as exc:  # pydantic's ValidationError: our bug, never a 422 locating a response field
        raise RuntimeError(f"the analysis does not fit its wire model: {exc}") from None
    return out.model_dump_json().encode() if as_bytes else out.model_dump(mode="json")


def patterns(body, settings=None) -> bytes:
    """``POST /v1/patterns``: the ranked symmetry-induced patterns of every factor (engine.catalogue)."""
    from engine.catalogue import PATTERN_WORK, pattern_catalogue
    from engine.kinds import filter_factors
    from engine.factors import geometric_factors
    from engine.symmetry import automorphisms

    req = _parse(wire.PatternsRequest, body)
    if settings is not None:
        limits.check_patterns(req, settings)
    network = build_network(req.network)
    offset = paging.decode_cursor(req.cursor)
    stability = build_stability(req.stability)
    symmetry = automorphisms(network)
    decomposition = geometric_factors(network, symmetry)
    if settings is not None:  # before any pattern is costed; filtered factors cost nothing
        kept = filter_factors(network, decomposition, req.factors, req.exclude, req.min_cluster_size)
        limits.check_pattern_page(req, settings, len(decomposition), listed=len(kept))
    cat = pattern_catalogue(network, stability, req.epsilon, limit=req.limit, offset=offset, factors=req.factors,
                            symmetry=symmetry, decomposition=decomposition,
                            work=settings.pattern_work if settings is not None else PATTERN_WORK,
                            exclude=req.exclude, min_cluster_size=req.min_cluster_size)
    factors = []
    for page in cat.factors:
        f = page.factor
        factors.append({
            "index": page.index, "support": list(f.support), "order": f.order_decimal,
            "enumeration": page.enumeration, "num_patterns": page.num_patterns, "complete": page.complete,
            "has_more": page.has_more,
            "patterns": [{name: jsonable(getattr(p, name)) for name in wire.PatternsEntry.model_fields}
                         for p in page.patterns],
        })
    out = strict(wire.PatternsResponse).model_validate({
        "num_nodes": network.num_nodes, "group_order": cat.symmetry.group_order_decimal,
        "num_factors": cat.num_factors, "factors": factors, "num_filtered": cat.num_filtered, "limit": cat.limit,
        "next_cursor": paging.encode_cursor(cat.next_offset)})
    return out.model_dump_json().encode()


def msf(body, settings=None) -> bytes:
    """``POST /v1/msf``: the master stability function of eq. (10)."""
    req = _parse(wire.MSFRequest, body)
    if settings is not None:
        limits.check_msf(req, settings)
    result = run_msf_engine(req.model, req.coupling, sigma_range=req.sigma_range, num_points=req.num_points,
                            t_transient=req.t_transient, t_measure=req.t_measure, seed=req.seed)
    # Only the wire fields: the engine's result also carries its run settings, which the answer does not.
    data = {name: jsonable(getattr(result, name)) for name in wire.MSFResult.model_fields if hasattr(result, name)}
    return strict(wire.MSFResult).model_validate(data).model_dump_json().encode()


def models_catalogue() -> dict:
    """``GET /v1/models``: the engine's built-in models with their parameter defaults."""
    from engine.models import builtin_models

    out = []
    for m in builtin_models():
        out.append({
            "name": m["name"],
            "state": list(m["state"]),
            "params": [{"name": k, "default": float(v)} for k, v in dict(m["params"]).items()],
            "rhs": dict(m.get("rhs") or {}),
            "discrete": bool(m.get("discrete", False)),
            "description": str(m.get("description") or ""),
            "periodic": list(m.get("periodic") or ()),
            "default_coupling": m.get("default_coupling"),
        })
    return strict(wire.ModelsResponse).model_validate({"models": out}).model_dump(mode="json")


def plan(body, settings=None) -> dict:
    """Validate a simulation request in the engine before it is queued (so bad input is a 422 now, not a
    failed job later): the body, the limits, network, pattern, model and Γ's shape. Returns the normalised
    request (defaults filled in) and the number of sweep values."""
    req = _parse(wire.SimulationRequest, body)
    if settings is not None:
        limits.check_simulation(req, settings)
    network = build_network(req.network)
    pattern = build_pattern(network, req.pattern)
    model = build_model(req.model)
    check_node_params(network, model)  # a job that would fail on it is refused now
    build_coupling(model, req.coupling)
    if req.stability is not None and req.stability.model is not None:
        from engine.errors import InvalidInput

        try:
            sm = build_model(req.stability.model)
        except InvalidInput as exc:
            raise InvalidInput(f"stability.{exc.field}", exc.reason) from None
        build_coupling(sm, req.stability.coupling, "stability.coupling")
    if req.control is not None and (req.control.clusters is not None or isinstance(req.control.eta, list)):
        from engine.partial_control import pinning  # partial control: cluster indices and per-cluster gains now
        from engine.errors import InvalidInput

        pinning(pattern, req.control.eta, req.control.clusters)
        if req.sweep is not None and req.sweep.parameter == "eta" and isinstance(req.control.eta, list):
            raise InvalidInput("control.eta", "an eta sweep sweeps one common eta: pin some clusters with "
                                              "control.clusters instead of one eta per cluster")
    if req.stability is not None and req.epsilon > 0:  # the job's prediction (eqs. 12, 13) reads sigma / epsilon
        from engine.thresholds import Stability

        region = build_stability(req.stability) if req.stability.model is None else \
            Stability.bounded([DEFAULT_SIGMA_RANGE])  # the MSF's stable region lies within its grid
        region.check_epsilon(req.epsilon)
    if req.sweep is not None and req.sweep.parameter == "eta" and req.predict_trajectory and req.tolerance is None \
            and req.t_transient + req.t_measure > 0:  # the trajectory prediction's decay rate (service.jobs._predicted)
        from engine.simulate import RELATIVE_TOLERANCE
        from engine.trajectory import finite_time_rate

        finite_time_rate(req.t_transient, RELATIVE_TOLERANCE, req.t_measure, fields=("t_transient", "t_measure"))
    from engine.simulate import check_run_settings  # the engine's own checks (dt for the model, mismatch < 1)

    check_run_settings(model, t_transient=req.t_transient, t_measure=req.t_measure, dt=req.dt,
                       sample_every=req.sample_every, seed=req.seed, noise=req.noise, mismatch=req.mismatch)
    priced = limits.check_simulation_cost(req, settings, network, pattern, model,
                                          coupling_matrix(req.coupling, model=model)) \
        if settings is not None else None
    return {"num_nodes": int(network.num_nodes), "num_clusters": len(pattern.clusters),
            "request": req.model_dump_json(), "num_values": len(req.sweep.values) if req.sweep else 0,
            "num_seeds": len(req.seed_list()), "cost": priced, "clusters": cluster_digest(network, pattern)}


#: Nodes of each non-trivial cluster kept in a job's cluster digest (what its outputs name: the first few).
DIGEST_MEMBERS = 3


def cluster_digest(network, pattern) -> str:
    """What a job's exports need to know about its clusters, as JSON for the job hash: their number and,
    for each non-trivial one, ``[index, size, first members, their labels or null]`` (bounded by the
    non-trivial clusters, not the nodes: a grid's thousands of single-node clusters are one count)."""
    import json

    labels = network.labels
    rows = []
    for k in pattern.nontrivial.tolist():
        members = pattern.clusters[k][:DIGEST_MEMBERS].tolist()
        rows.append([k, int(len(pattern.clusters[k])), members,
                     None if labels is None else [labels[i] for i in members]])
    return json.dumps({"num_clusters": int(pattern.num_clusters), "nontrivial": rows})


FUNCTIONS = {"plan": plan, "analysis": analysis, "patterns": patterns, "msf": msf, "thresholds": thresholds,
             "control_design": control_design,
             "models": lambda body, settings=None: models_catalogue()}
