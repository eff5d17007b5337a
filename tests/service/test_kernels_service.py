"""Kernels through the live service (issue 10): model expressions that cannot explode or leak compiler
internals, a DELETE that stops a job while its kernel compiles, and built-in kernels warmed at start.

Real uvicorn, real Redis, real worker processes; timing appears only as behavioural bounds (a DELETE must
stop the job within 1 s), never as a speed assertion."""
from __future__ import annotations

import uuid
from pathlib import Path

import httpx
import pytest
import redis
from svc_helpers import status, submit, wait_for

SIX_EDGES = [[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 0], [0, 3, 0.8], [1, 5], [2, 4]]
S1 = [[0], [1, 5], [2, 4], [3]]


def nested_square(depth: int) -> str:
    t = "x"
    for _ in range(depth):
        t = f"({t})**2"
    return t


def custom(rhs_x: str, rhs_y: str = "-x") -> dict:
    return {"name": "custom", "state": ["x", "y"], "params": {}, "rhs": {"x": rhs_x, "y": rhs_y}}


def sim_body(model: dict, t_measure: float = 5.0) -> dict:
    return {"network": {"num_nodes": 6, "edges": SIX_EDGES}, "pattern": {"kind": "clusters", "clusters": S1},
            "model": model, "coupling": [[1, 0], [0, 0]], "epsilon": 0.5, "t_transient": 0,
            "t_measure": t_measure, "seed": 1}


def msf_body(model: dict) -> dict:
    return {"model": model, "coupling": [[1, 0], [0, 0]], "num_points": 5, "t_transient": 1, "t_measure": 5}


def loc_of(r: httpx.Response) -> list[str]:
    return [".".join(str(p) for p in item["loc"]) for item in r.json()["detail"]]


@pytest.mark.parametrize("rhs, why", [
    ("(-2)**0.5*x", "complex"),
    ("1e12*" * 30 + "x", "overflows"),
    ("1" * 400 + "*x", "numeric literal"),
    ("x/0", "division"),
])
@pytest.mark.parametrize("endpoint", ["/v1/msf", "/v1/simulations"])
def test_bad_constants_are_422_naming_the_field(live_service, rhs, why, endpoint):
    model = custom(rhs)
    body = msf_body(model) if endpoint == "/v1/msf" else sim_body(model)
    r = httpx.post(live_service + endpoint, json=body, timeout=120)
    assert r.status_code == 422, r.text
    assert any(loc.endswith("model.rhs.x") for loc in loc_of(r)), r.text
    assert why in r.text
    assert "numba" not in r.text.lower() and "Typing" not in r.text


def test_depth_20_powers_are_answered_not_500(live_service):
    # 101 characters that were 7.3 MB of generated source; through temporaries it is ~60 lines
    r = httpx.post(live_service + "/v1/msf", json=msf_body(custom(nested_square(20), "-y")), timeout=300)
    assert r.status_code in (200, 422), r.text
    assert "numba" not in r.text.lower()


def test_oversized_kernel_is_422_naming_field_and_setting(service_factory, tmp_path):
    svc = service_factory(workers=0, max_kernel_source=800, syncpin_kernel_dir=tmp_path / "k", kernel_warm="none")
    terms = " + ".join(f"sin({k}.5*x*y + y)" for k in range(12))
    for endpoint, body in [("/v1/simulations", sim_body(custom(terms))), ("/v1/msf", msf_body(custom(terms)))]:
        r = httpx.post(svc.url + endpoint, json=body, timeout=120)
        assert r.status_code == 422, r.text
        assert any(loc.endswith("model.rhs") for loc in loc_of(r)), r.text
        assert "MAX_KERNEL_SOURCE" in r.text
    small = httpx.post(svc.url + "/v1/simulations", json=sim_body(custom("y", "-x")), timeout=120)
    assert small.status_code == 202, small.text


@pytest.fixture
def prefix():
    return "k" + uuid.uuid4().hex[:10]


def test_delete_stops_a_job_while_its_kernel_compiles(service_factory, worker_factory, redis_url, prefix,
                                                      tmp_path):
    kdir = tmp_path / "kernels"  # empty: the worker must compile this model's kernel
    api = service_factory(redis_url=redis_url, workers=0, key_prefix=prefix, syncpin_kernel_dir=kdir,
                          kernel_warm="none")
    worker_factory(redis_url, key_prefix=prefix, syncpin_kernel_dir=kdir, kernel_warm="none")
    # a structure no other test uses, so no kernel of it is on disk anywhere
    c = 0.1 + (uuid.uuid4().int % 10**6) / 10**7
    job = submit(api.url, sim_body(custom(f"y - {c!r}*x**3", "-x"), t_measure=100000.0))
    wait_for(lambda: status(api.url, job)["status"] == "running", timeout=60)
    r = httpx.delete(f"{api.url}/v1/simulations/{job}", timeout=30)
    assert r.status_code == 200 and r.json()["status"] == "cancelled"
    rr = redis.Redis.from_url(redis_url, decode_responses=True)
    h = wait_for(lambda: (lambda h: h if "stopped_at:0" in h else None)(rr.hgetall(f"{prefix}:job:{job}")),
                 timeout=5)
    assert float(h["stopped_at:0"]) - float(h["finished_at"]) < 1.0
    # it was stopped while compiling: the kernel never became ready, and the compiler child is gone
    assert not list(Path(kdir).glob("*.net.ready"))
    assert status(api.url, job)["status"] == "cancelled"


# 34 cold compiles (16 MSF kernels, 18 network kernels) take 1-5 minutes on a 2-core machine, longer on a
# loaded one: more than the suite's default per-test limit.
@pytest.mark.timeout(600)
def test_pool_and_workers_warm_the_builtin_kernels_at_start(service_factory, tmp_path):
    kdir = tmp_path / "kernels"
    svc = service_factory(workers=1, kernel_warm="diagonal", syncpin_kernel_dir=kdir)
    # 'diagonal': one Gamma per state component of each built-in (4 three-variable models, logistic,
    # kuramoto, swing: 16), MSF kernels for the pool, network kernels for the worker, which also warms the
    # phase models' default couplings (G = sin of the phase difference: 2 more); compiled once (one process
    # holds the directory's lock)
    from engine.models import builtin_models

    msf = sum(len(m["state"]) for m in builtin_models())
    net = msf + sum(m["default_coupling"] is not None for m in builtin_models())
    try:
        wait_for(lambda: len(list(kdir.glob("*.msf.ready"))) == msf and len(list(kdir.glob("*.net.ready"))) == net,
                 timeout=420, interval=1.0)
    except TimeoutError:  # say what the service saw: its log holds the compiler's output if one failed
        log = b"".join(p.read_bytes() for p in svc.data_dir.glob("service-*.log")).decode(errors="replace")
        raise AssertionError(f"kernel dir: {sorted(p.name for p in kdir.iterdir())}\nservice log:\n{log[-6000:]}")
    r = httpx.post(svc.url + "/v1/msf", json={"model": {"name": "rossler"}, "coupling": [[1, 0, 0], [0, 0, 0], [0, 0, 0]],
                                              "num_points": 5, "t_transient": 1, "t_measure": 5}, timeout=120)
    assert r.status_code == 200, r.text
    # nothing new was generated for a warmed model and coupling
    assert len(list(kdir.glob("syncpin_k_*.py"))) == net
