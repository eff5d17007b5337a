"""Every number of every request is bounded: extreme floats and integers in every numeric field of every
endpoint give a 200/202 or a 422 naming the field, never a 5xx, and an accepted simulation job never fails.

Against a real ``python -m service`` (uvicorn, embedded Redis, one worker) over HTTP. Its limits are the
defaults with a COST_FACTOR of 100, so that whatever it accepts runs in about a second and the module stays
within a minute or two on two cores (a request the cost model prices wrongly still shows: as a 504 or a
slow job). Bodies are written as JSON text, so that values Python's json cannot write (10^400, 1e400, -0.0,
NaN) go on the wire exactly.

- ``test_every_numeric_field_takes_every_extreme``: each numeric leaf of a set of valid bodies (one or more
  per endpoint, together holding every numeric field of the request models, which
  ``test_the_bodies_cover_every_numeric_field`` checks against the models' JSON schema) is replaced, one at
  a time, by each value of EXTREMES.
- ``test_random_extremes_in_several_fields``: hypothesis puts extreme and random numbers into several fields
  at once (bounded budget, derandomized).
- ``test_the_reported_requests_name_field_and_range``: the requests of issue 20 that gave a 500 (or a
  failed job), and ``eta_max: 1e6`` of issue 18, are 422s naming the field and its range or its setting.
"""
from __future__ import annotations

import copy
import json
import re
import time

import httpx
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from syncpin import wire

BIG = "1" + "0" * 400  # 10^400, an integer JSON allows and no float holds
EXTREMES = ["1e308", "-1e308", "5e-324", BIG, "-" + BIG, "-0.0", "1e20", "18446744073709551616", "1e400", "NaN"]

RING = {"num_nodes": 4, "edges": [[0, 1, 1.0], [1, 2, 1.0], [2, 3, 1.0], [3, 0, 1.0]]}
LORENZ = {"name": "lorenz", "params": {"sigma": 10.0, "rho": 28.0, "beta": 2.667}}
GAMMA = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
PAIRS = {"kind": "clusters", "clusters": [[0, 2], [1, 3]]}
FAST = {"t_transient": 1.0, "t_measure": 2.0}

#: (method, path, body or query) that the service accepts, cheap to run; together they hold every numeric
#: field of every request model.
BASES = [
    ("POST", "/v1/analyses", {"network": RING, "pattern": PAIRS, "stability": {"sigma_c": 8.0}, "epsilon": 1.0}),
    ("POST", "/v1/analyses", {"network": {"adjacency": [[0, 1, 0, 1], [1, 0, 1, 0], [0, 1, 0, 1], [1, 0, 1, 0]],
                                          "weight_tolerance": 0.01},
                              "pattern": {"kind": "subgroup", "generators": [[1, 2, 3, 0], [[0, 2]]]},
                              "stability": {"intervals": [[1.0, 9.0], [12.0, None]]}, "epsilon": 2.0}),
    ("POST", "/v1/analyses", {"network": RING, "pattern": {"kind": "factors", "rest": "orbits",
                                                           "choice": [{"factor": 0, "clusters": [[0, 2], [1, 3]]}],
                                                           "min_cluster_size": 2},
                              "stability": {"model": LORENZ, "coupling": GAMMA}, "epsilon": 1.0}),
    ("POST", "/v1/patterns", {"network": RING, "stability": {"sigma_c": 8.0}, "epsilon": 1.0, "limit": 2,
                              "factors": [0], "min_cluster_size": 2}),
    ("POST", "/v1/msf", {"model": LORENZ, "coupling": GAMMA, "sigma_range": [0.0, 10.0], "num_points": 3,
                         "t_transient": 1.0, "t_measure": 2.0, "seed": 1}),
    ("POST", "/v1/thresholds", {"network": RING, "model": LORENZ, "coupling": GAMMA, "epsilon": 1.0,
                                "pattern": {"kind": "factors", "choice": [], "min_cluster_size": 2},
                                "stability": {"sigma_c": 8.0}, "eta_max": 20.0, **FAST, "seeds": [0, 1],
                                "decay_rate": 0.0, "tolerance": 0.005, "run_transient": 10.0, "run_measure": 5.0,
                                "lock_transient": 2.0, "clusters": [0]}),
    ("POST", "/v1/thresholds", {"network": RING, "pattern": PAIRS, "model": LORENZ, "coupling": GAMMA,
                                "epsilon": 1.0, "stability": {"intervals": [[1.0, None]]}, "eta_max": 10.0, **FAST,
                                "seed": 2}),
    ("POST", "/v1/control-designs", {"network": RING, "pattern": PAIRS, "model": LORENZ, "coupling": GAMMA,
                                     "epsilon": 1.0, "eta_max": 20.0, "stability": {"sigma_c": 8.0}, **FAST,
                                     "seeds": [0, 1]}),
    ("POST", "/v1/control-designs", {"network": RING, "model": LORENZ, "coupling": GAMMA, "epsilon": 1.0,
                                     "pattern": {"kind": "factors", "choice": [], "min_cluster_size": 2},
                                     "eta_max": 20.0, "stability": {"sigma_c": 8.0}}),
    ("POST", "/v1/simulations", {"network": RING, "pattern": PAIRS, "model": LORENZ, "coupling": GAMMA,
                                 "epsilon": 1.0, "control": {"eta": [1.0, 0.5]}, "stability": {"sigma_c": 8.0},
                                 **FAST, "dt": 0.01, "sample_every": 0.5, "seed": 3, "noise": 0.0,
                                 "mismatch": 0.0, "tolerance": 0.1}),
    ("POST", "/v1/simulations", {"network": RING, "model": LORENZ, "coupling": GAMMA, "epsilon": 1.0,
                                 "pattern": {"kind": "factors", "choice": [], "min_cluster_size": 2},
                                 "control": {"eta": 1.0, "clusters": [0]},
                                 "sweep": {"parameter": "eta", "values": [0.5, 2.0]}, "seeds": [1, 2],
                                 "stability": {"intervals": [[1.0, None]]}, **FAST}),
    ("GET", "/v1/simulations", {"limit": 5}),
]

#: One test service with the default limits, made 100 times stricter by COST_FACTOR (see the module
#: docstring); a high admission budget so that a slow request never turns the next into a 503.
SERVICE_SETTINGS = {"cost_factor": 100, "admission_budget": 1e6, "workers": 1}
#: Seconds a request may take (a kernel compile included): more is a request the cost model let through.
TIMEOUT = 60.0


class Raw(str):
    """A JSON token written as it is (``10^400``, ``-0.0``, ``NaN``)."""


def dumps(body) -> str:
    tokens: dict[str, str] = {}

    def mark(x):
        if isinstance(x, Raw):
            key = f"__raw{len(tokens)}__"
            tokens[key] = str(x)
            return key
        if isinstance(x, dict):
            return {k: mark(v) for k, v in x.items()}
        if isinstance(x, list):
            return [mark(v) for v in x]
        return x

    text = json.dumps(mark(body))
    for key, token in tokens.items():
        text = text.replace(f'"{key}"', token)
    return text


def numeric_leaves(body, path=()):
    """Paths of every number (not boolean) in a JSON body."""
    if isinstance(body, dict):
        for k, v in body.items():
            yield from numeric_leaves(v, path + (k,))
    elif isinstance(body, list):
        for i, v in enumerate(body):
            yield from numeric_leaves(v, path + (i,))
    elif isinstance(body, (int, float)) and not isinstance(body, bool):
        yield path


#: Lists whose entries differ by position (an edge's ids and weight, an interval's ends); the entries of
#: any other list are one field (every entry of Gamma: one, since each value of Gamma compiles a kernel).
POSITIONAL = {"edges", "intervals", "sigma_range"}


def field_key(path: tuple) -> tuple:
    """The field a path is an entry of: list positions and parameter names dropped (kept where POSITIONAL)."""
    key = tuple("[]" if isinstance(k, int) else k for k in path)
    if len(key) >= 2 and key[-2] == "params":
        key = key[:-1] + ("*",)
    if "node_params" in key[:-1]:  # network.node_params.<name>[i]: one field whatever the name
        at = key.index("node_params") + 1
        key = key[:at] + ("*",) + key[at + 1:]
    if isinstance(path[-1], int) and POSITIONAL & set(p for p in path if isinstance(p, str)):
        key = key[:-1] + (path[-1],)
    return key


def replaced(body, path, value):
    out = copy.deepcopy(body)
    node = out
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value
    return out


#: The other forms of the parts every endpoint shares, tried in each endpoint's bodies.
ADJACENCY = {"adjacency": [[0, 1, 0, 1], [1, 0, 1, 0], [0, 1, 0, 1], [1, 0, 1, 0]], "weight_tolerance": 0.01}
#: Node attributes (issue 17): classes and a per-node value of the Lorenz model's rho, consistent with PAIRS.
ATTRIBUTED = {**RING, "node_classes": [0, 1, 0, 1], "node_params": {"rho": [28.0, 30.0, 28.0, 30.0]}}
STABILITIES = [{"intervals": [[1.0, 9.0], [12.0, None]]}, {"model": LORENZ, "coupling": GAMMA}]
PATTERNS = [{"kind": "subgroup", "generators": [[1, 2, 3, 0], [[0, 2]]]},
            {"kind": "factors", "rest": "orbits", "choice": [{"factor": 0, "clusters": [[0, 2], [1, 3]]}]}]


def variants(base: dict):
    yield base
    if "network" in base:
        yield {**base, "network": ADJACENCY}
        yield {**base, "network": ATTRIBUTED}
    if "stability" in base:
        for form in STABILITIES:
            yield {**base, "stability": form}
    if "pattern" in base:
        for form in PATTERNS:
            yield {**base, "pattern": form}


def _cases():
    """(method, url, body, path): each numeric field of each endpoint (a sweep and a single run apart) once,
    in the first body that has it."""
    seen, out = set(), []
    for method, url, first in BASES:
        for base in variants(first):
            for path in numeric_leaves(base):
                key = (url, "sweep" in base, field_key(path))  # a sweep runs other code than a single run
                if key not in seen:
                    seen.add(key)
                    out.append((method, url, base, path))
    return out


CASES = _cases()


@pytest.fixture(scope="module")
def service(tmp_path_factory):
    svc = _top_conftest().ServiceProcess(tmp_path_factory.mktemp("bounds"), **SERVICE_SETTINGS)
    try:
        svc.wait()
    except Exception:
        svc.kill()
        raise
    with httpx.Client(base_url=svc.url, timeout=httpx.Timeout(TIMEOUT)) as client:
        client.jobs = []  # accepted simulations, checked at the end of each test
        yield client
    svc.stop()


def _top_conftest():
    """tests/conftest.py as a module (``import conftest`` finds this directory's own)."""
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location("_syncpin_top_conftest", Path(__file__).parents[1] / "conftest.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def send(client: httpx.Client, method: str, url: str, body) -> httpx.Response:
    if method == "GET":
        query = "&".join(f"{k}={v}" for k, v in body.items())
        return client.get(f"{url}?{query}")
    return client.post(url, content=dumps(body), headers={"content-type": "application/json"})


def check(client: httpx.Client, r: httpx.Response, what: str, path: tuple) -> None:
    """No 5xx; a 422 names a field of the body (the one changed, a part of it, or the one whose setting
    refused the cost); a 202 is a job that must succeed (``finish``)."""
    assert r.status_code < 500, f"{what}: {r.status_code} {r.text[:500]}"
    assert r.status_code in (200, 202, 422), f"{what}: {r.status_code} {r.text[:300]}"
    if r.status_code == 422:
        detail = r.json()["detail"]
        assert detail and all(d["msg"] and d["loc"] for d in detail), what
        where = ["query" if path and path[0] == "query" else "body"] + list(path[1:] if path[:1] == ("query",)
                                                                            else path)
        named = [d for d in detail if d["loc"][:len(where)] == where or where[:len(d["loc"])] == d["loc"]]
        assert named or any(d["type"] in ("limit_exceeded", "invalid_input") for d in detail), (what, detail)
    if r.status_code == 202:
        client.jobs.append((what, r.json()["id"]))


def finish(client: httpx.Client, timeout: float = 180.0) -> list[str]:
    """Every accepted simulation ends ``succeeded`` (a diverged run succeeds, with its reason): the ones that
    did not, described."""
    deadline = time.monotonic() + timeout
    failures = []
    try:
        for what, job in client.jobs:
            while True:
                s = client.get(f"/v1/simulations/{job}").json()
                if s["status"] in wire.TERMINAL_STATUSES or time.monotonic() > deadline:
                    break
                time.sleep(0.1)
            if s["status"] != "succeeded":
                failures.append(f"{what}: job {s['status']} {s.get('error')}")
    finally:
        for _, job in client.jobs:
            client.delete(f"/v1/simulations/{job}")
        client.jobs.clear()
    return failures


def test_every_numeric_field_takes_every_extreme(service):
    failures = []
    for method, url, base, path, token in ((*case, token) for case in CASES for token in EXTREMES):
        if method == "GET":
            body, where = {**base, path[0]: token}, ("query",) + path
            what = f"GET {url}?{path[0]}={token[:12]}"
        else:
            body, where = replaced(base, path, Raw(token)), path
            what = f"{url} {'.'.join(map(str, path))} = {token[:12]}"
        try:
            check(service, send(service, method, url, body), what, where)
        except AssertionError as exc:
            failures.append(str(exc)[:400])
        except httpx.TimeoutException:  # the engine process is stuck on it: the rest would queue behind
            failures.append(f"{what}: no answer in {TIMEOUT:g} s")
            break
    failures += finish(service)
    assert not failures, f"{len(failures)} failures:\n" + "\n".join(failures)


numbers = st.one_of(st.sampled_from(EXTREMES).map(Raw),
                    st.floats(allow_nan=False, allow_infinity=False),
                    st.integers(min_value=-(10 ** 30), max_value=10 ** 30),
                    st.integers(min_value=0, max_value=2 ** 70))


@settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(data=st.data())
def test_random_extremes_in_several_fields(service, data):
    method, url, base = data.draw(st.sampled_from([b for b in BASES if b[0] == "POST"]), label="endpoint")
    paths = data.draw(st.lists(st.sampled_from(list(numeric_leaves(base))), min_size=2, max_size=4, unique=True),
                      label="fields")
    body = base
    for path in paths:
        body = replaced(body, path, data.draw(numbers, label=".".join(map(str, path))))
    r = send(service, method, url, body)
    check(service, r, f"{url} {dumps(body)[:300]}", ())
    failures = finish(service)
    assert not failures, failures


ENDPOINT_MODELS = {"/v1/analyses": wire.AnalysisRequest, "/v1/patterns": wire.PatternsRequest,
                   "/v1/msf": wire.MSFRequest, "/v1/thresholds": wire.ThresholdsRequest,
                   "/v1/simulations": wire.SimulationRequest, "/v1/control-designs": wire.ControlDesignRequest}


def schema_numbers(schema: dict, defs: dict, path=()):
    """Paths (list entries as "[]", mapping values as "*") of every number or integer in a JSON schema."""
    if "$ref" in schema:
        yield from schema_numbers(defs[schema["$ref"].split("/")[-1]], defs, path)
        return
    for key in ("anyOf", "oneOf", "allOf"):
        for sub in schema.get(key, []):
            yield from schema_numbers(sub, defs, path)
    if schema.get("type") in ("number", "integer"):
        yield path
    for name, sub in schema.get("properties", {}).items():
        yield from schema_numbers(sub, defs, path + (name,))
    if isinstance(schema.get("items"), dict):
        yield from schema_numbers(schema["items"], defs, path + ("[]",))
    if isinstance(schema.get("additionalProperties"), dict):
        yield from schema_numbers(schema["additionalProperties"], defs, path + ("*",))
    for sub in schema.get("patternProperties", {}).values():  # a mapping with constrained names (dict[Name, ...])
        yield from schema_numbers(sub, defs, path + ("*",))


def test_the_bodies_cover_every_numeric_field():
    """The bodies above reach every numeric field of every request model (a new field needs a body here),
    and the JSON schema gives each a range (but a network's edges and adjacency, whose weights the engine
    checks against engine.network.WEIGHT_RANGE: the extremes above show those 422s too)."""
    for url, model in ENDPOINT_MODELS.items():
        schema = model.model_json_schema()
        wanted = set(schema_numbers(schema, schema.get("$defs", {})))
        covered = {tuple("[]" if isinstance(k, int) else k for k in field_key(path))
                   for _, u, _, path in CASES if u == url}
        assert wanted - covered == set(), (url, sorted(wanted - covered))

    def ranged(schema, defs):
        if "$ref" in schema:
            return ranged(defs[schema["$ref"].split("/")[-1]], defs)
        bad = []
        if schema.get("type") in ("number", "integer") and not (
                {"minimum", "exclusiveMinimum"} & schema.keys() and {"maximum", "exclusiveMaximum"} & schema.keys()):
            bad.append(schema)
        for sub in [*schema.get("anyOf", []), *schema.get("oneOf", []), *schema.get("properties", {}).values(),
                    *schema.get("patternProperties", {}).values()]:
            bad += ranged(sub, defs)
        for key in ("items", "additionalProperties"):
            if isinstance(schema.get(key), dict):
                bad += ranged(schema[key], defs)
        return bad

    for url, model in ENDPOINT_MODELS.items():
        schema = model.model_json_schema()
        defs = dict(schema.get("$defs", {}))
        network = defs.get("Network")  # its weights: engine.network.WEIGHT_RANGE (README, "Extreme numbers")
        defs["Network"] = {}
        unbounded = ranged(schema, defs)
        assert not unbounded, (url, unbounded[:3])
        if network is not None:
            others = ("num_nodes", "weight_tolerance", "node_classes", "node_params")
            assert [p for p in schema_numbers(network, defs) if p[0] not in ("edges", "adjacency")] == [
                ("num_nodes",), ("weight_tolerance",), ("node_classes", "[]"), ("node_params", "*", "[]")] \
                and not ranged({"properties": {k: network["properties"][k] for k in others}}, defs)


NET = '{"num_nodes": 4, "edges": [[0, 1], [1, 2], [2, 3], [3, 0]]}'
MODEL = '"model": {"name": "lorenz"}, "coupling": [[0, 0, 0], [1, 0, 0], [0, 0, 0]]'


@pytest.mark.parametrize("url, body, loc, says", [
    ("/v1/msf", f'{{{MODEL}, "t_transient": 1e308}}', ["body", "t_transient"], "[0, 1e+09]"),
    ("/v1/msf", f'{{{MODEL}, "t_measure": 1e308}}', ["body", "t_measure"], "(0, 1e+09]"),
    ("/v1/thresholds", f'{{"network": {NET}, {MODEL}, "epsilon": 1, "stability": {{"sigma_c": 8}}, "eta_max": 1e308}}',
     ["body", "eta_max"], "(0, 1e+12]"),
    ("/v1/thresholds", f'{{"network": {NET}, {MODEL}, "epsilon": 1, "stability": {{"sigma_c": 8}}, "eta_max": 1e20}}',
     ["body", "eta_max"], "(0, 1e+12]"),
    ("/v1/thresholds", f'{{"network": {NET}, {MODEL}, "epsilon": 1e308, "stability": {{"sigma_c": 8}}}}',
     ["body", "epsilon"], "(0, 1e+150]"),
    # issue 18: priced at submission (the step at eta_max = 1e6 is 2e-6: 2.5e8 steps)
    ("/v1/thresholds", f'{{"network": {NET}, {MODEL}, "epsilon": 1, "stability": {{"sigma_c": 8}}, "eta_max": 1e6}}',
     ["body", "eta_max"], "setting MAX_STEPS"),
    ("/v1/simulations", f'{{"network": {NET}, {MODEL}, "epsilon": 1, "sample_every": 1e308}}',
     ["body", "sample_every"], "(0, 1e+09]"),
    ("/v1/simulations", f'{{"network": {NET}, {MODEL}, "epsilon": 1e-300, "stability": {{"sigma_c": 1e308}}}}',
     ["body", "stability", "sigma_c"], "(0, 1e+12]"),
    # within the ranges, the prediction's sigma_c / epsilon (eqs. 12, 13) overflows: refused at submission
    ("/v1/simulations", f'{{"network": {NET}, {MODEL}, "epsilon": 5e-324, "stability": {{"sigma_c": 8}}}}',
     ["body", "epsilon"], "overflows double precision"),
    # and the decay rate of an eta sweep's trajectory prediction (an error at the tolerance, averaged over a
    # window of t_measure after t_transient; engine.trajectory.finite_time_rate)
    ("/v1/simulations", f'{{"network": {NET}, {MODEL}, "epsilon": 1, "t_transient": 5e-324, "t_measure": 5e-324, '
                        f'"control": {{"eta": 1}}, "sweep": {{"parameter": "eta", "values": [1, 2]}}}}',
     ["body", "t_transient"],
     "overflows double precision"),
])
def test_the_reported_requests_name_field_and_range(live_service, url, body, loc, says):
    """The requests of issue 20 that gave a 500 (or a job that failed after its 202), and issue 18's
    ``eta_max: 1e6``: each a 422 on its field, saying the range (or the setting that raises the limit)."""
    r = httpx.post(live_service + url, content=body, headers={"content-type": "application/json"}, timeout=60)
    assert r.status_code == 422, r.text[:500]
    detail = r.json()["detail"]
    assert [d["loc"] for d in detail] == [loc], detail
    assert says in detail[0]["msg"], detail
