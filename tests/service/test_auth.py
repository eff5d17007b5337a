"""Optional API keys (API_KEYS), over a real uvicorn with real workers: without a key every /v1 route and
/metrics is a 401; /healthz and /readyz stay open; a job is visible (read, stream, cancel, list) only to the
key that created it, any other key gets a 404."""
from __future__ import annotations

import httpx
import pytest
import syncpin
from svc_helpers import read_events

from service.app import open_access_warning
from service.settings import Settings

SIX_EDGES = [[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 0], [0, 3, 0.8], [1, 5], [2, 4]]
RUN = {"network": {"num_nodes": 6, "edges": SIX_EDGES}, "pattern": {"kind": "clusters",
                                                                    "clusters": [[0], [1, 5], [2, 4], [3]]},
       "model": {"name": "lorenz"}, "coupling": [[0, 0, 0], [1, 0, 0], [0, 0, 0]], "epsilon": 1,
       "control": {"eta": 10}, "t_transient": 0, "t_measure": 20000.0, "sample_every": 50.0}


def bearer(key: str) -> dict:
    return {"Authorization": f"Bearer {key}"}


@pytest.fixture(scope="module")
def svc(tmp_path_factory):
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from conftest import ServiceProcess

    s = ServiceProcess(tmp_path_factory.mktemp("auth"), workers=1, api_keys="alpha-key, beta-key")
    try:
        s.wait()
    except Exception:
        s.kill()
        raise
    yield s
    s.stop()


@pytest.mark.parametrize("method, path", [("GET", "/v1/models"), ("POST", "/v1/analyses"), ("POST", "/v1/msf"),
                                          ("POST", "/v1/simulations"), ("GET", "/v1/simulations"),
                                          ("GET", "/v1/simulations/" + "0" * 32),
                                          ("DELETE", "/v1/simulations/" + "0" * 32),
                                          ("GET", "/v1/simulations/" + "0" * 32 + "/events"), ("GET", "/metrics"),
                                          ("POST", "/v1/patterns"), ("POST", "/v1/thresholds"),
                                          ("GET", "/v1/simulations/" + "0" * 32 + "/points.csv"),
                                          ("GET", "/v1/simulations/" + "0" * 32 + "/plot.svg")])
@pytest.mark.parametrize("headers", [{}, bearer("gamma-key"), {"Authorization": "alpha-key"},
                                     {"Authorization": "Basic YWxwaGEta2V5Og=="}, bearer("alpha-key-")])
def test_no_or_unknown_key_is_401(svc, method, path, headers):
    r = httpx.request(method, svc.url + path, headers=headers, json={}, timeout=30)
    assert r.status_code == 401, r.text
    assert r.headers["www-authenticate"] == "Bearer"
    assert "alpha" not in r.text and "API_KEYS" in r.json()["detail"]


def test_health_and_readiness_stay_open(svc):
    assert httpx.get(svc.url + "/healthz").status_code == 200
    assert httpx.get(svc.url + "/readyz").status_code == 200


def test_a_job_is_visible_only_to_the_key_that_created_it(svc):
    a, b = bearer("alpha-key"), bearer("beta-key")
    assert httpx.get(svc.url + "/metrics", headers=a).status_code == 200
    r = httpx.post(svc.url + "/v1/simulations", json=RUN, headers=a, timeout=60)
    assert r.status_code == 202, r.text
    job = r.json()["id"]
    for method, path in [("GET", f"/v1/simulations/{job}"), ("GET", f"/v1/simulations/{job}/events"),
                         ("GET", f"/v1/simulations/{job}/samples.csv"), ("GET", f"/v1/simulations/{job}/plot.png"),
                         ("DELETE", f"/v1/simulations/{job}")]:
        r = httpx.request(method, svc.url + path, headers=b, timeout=30)
        assert r.status_code == 404, (method, path, r.status_code)
        assert r.json() == httpx.request(method, svc.url + path.replace(job, "f" * 32), headers=b).json() | {
            "detail": r.json()["detail"].replace("f" * 32, job)}  # the same answer as for no job at all
    assert httpx.get(f"{svc.url}/v1/simulations/{job}", headers=a).json()["status"] in ("queued", "running")
    assert [j["id"] for j in httpx.get(svc.url + "/v1/simulations", headers=b).json()["items"]] == []
    assert job in [j["id"] for j in httpx.get(svc.url + "/v1/simulations", headers=a).json()["items"]]
    r = httpx.delete(f"{svc.url}/v1/simulations/{job}", headers=a)
    assert r.status_code == 200 and r.json()["status"] == "cancelled"
    events = read_events(svc.url, job, headers=a)
    assert events[-1].event == "end" and events[-1].data == {"status": "cancelled"}


def test_the_sdk_takes_the_key_from_the_environment_or_the_argument(svc, monkeypatch):
    monkeypatch.delenv("SYNCPIN_API_KEY", raising=False)
    with syncpin.Client(svc.url, retry=syncpin.RetryPolicy(max_retries=0)) as c:
        with pytest.raises(syncpin.Unauthorized):
            c.models()
    with syncpin.Client(svc.url, api_key="beta-key") as c:
        assert any(m.name == "lorenz" for m in c.models())
    monkeypatch.setenv("SYNCPIN_API_KEY", "alpha-key")
    with syncpin.Client(svc.url) as c:
        job = c.simulate(RUN["network"], pattern=RUN["pattern"]["clusters"], model="lorenz", coupling="x->y",
                         epsilon=1, control=10, t_transient=0, t_measure=200.0)
        assert job.result(timeout=120).kind == "simulation"
    with syncpin.Client(svc.url, api_key="beta-key") as c:
        with pytest.raises(syncpin.NotFound):
            c.job(job.id).status()


@pytest.mark.parametrize("host, warns", [("127.0.0.1", False), ("::1", False), ("localhost", False),
                                         ("0.0.0.0", True), ("192.0.2.7", True), ("example.org", True)])
def test_open_access_warning_when_not_on_loopback(host, warns):
    assert (open_access_warning(Settings(host=host)) is not None) is warns
    assert open_access_warning(Settings(host=host, api_keys="k")) is None
