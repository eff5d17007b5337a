"""The SDK against a real running service (real HTTP over a socket, real Redis, real workers)."""

from __future__ import annotations

import asyncio
import socket
import time

import pytest

import syncpin
from syncpin import wire

# 6-node network of Fig. 3(a), wire ids (paper id - 1).
SIX = {"num_nodes": 6, "edges": [[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [0, 5], [0, 3, 0.8], [1, 5], [2, 4]]}
S1 = [[0], [1, 5], [2, 4], [3]]
SHORT = dict(t_transient=2.0, t_measure=2.0)


def test_health_and_readiness(client):
    assert client.health().status == "ok"
    assert client.ready().status == "ok"


def test_models_lists_the_builtins_with_their_defaults(client):
    models = {m.name: m for m in client.models()}
    assert {"lorenz", "rossler", "hindmarsh_rose", "chua", "logistic"} <= set(models)
    lorenz = models["lorenz"]
    assert lorenz.state == ["x", "y", "z"]
    defaults = {p.name: p.default for p in lorenz.params}
    # syncpin.wire: lorenz (sigma, rho, beta) default 10, 35, 8/3 (the paper's Sec. IV.A values).
    assert defaults["sigma"] == pytest.approx(10) and defaults["rho"] == pytest.approx(35)
    assert defaults["beta"] == pytest.approx(8 / 3, rel=1e-3)
    assert models["logistic"].discrete is True


def test_analyze_returns_typed_results(client, path_network):
    a = client.analyze(network=path_network)
    assert isinstance(a, wire.Analysis)
    assert a.symmetry.group_order == "2"
    assert sorted(map(sorted, a.clusters)) == [[0, 3], [1, 2]]
    assert a.eta_induce is None and "eta_induce" in a.reasons  # no stability/epsilon: null with a reason


def test_inadmissible_clusters_are_a_422_naming_the_field(client, path_network):
    # {0,1},{2,3}: node 0 gets 0 from {2,3}, node 1 gets 1 -> not admissible (eq. 2 needs equal input).
    with pytest.raises(syncpin.ValidationError) as exc:
        client.analyze(network=path_network, pattern=[[0, 1], [2, 3]])
    e = exc.value
    assert e.status == 422 and isinstance(e, syncpin.FieldError) and isinstance(e, ValueError)
    assert e.field and e.field.startswith("pattern")
    assert e.message


def test_a_non_automorphism_generator_is_a_422(client, path_network):
    with pytest.raises(syncpin.ValidationError) as exc:
        client.analyze(network=path_network, pattern={"kind": "subgroup", "generators": [[1, 0, 2, 3]]})
    assert exc.value.field.startswith("pattern")


def test_unknown_simulation_is_not_found(client):
    job = client.job("0123456789abcdef0123456789abcdef")
    with pytest.raises(syncpin.NotFound) as exc:
        job.status()
    assert exc.value.status == 404
    with pytest.raises(syncpin.NotFound):
        list(job.events())


def test_simulation_wait_result_and_events(client):
    job = client.simulate(network=SIX, pattern=S1, model="lorenz", coupling="x->y", epsilon=1.0,
                          control={"eta": 12.0}, seed=3, t_transient=20.0, t_measure=2.0)
    assert isinstance(job, syncpin.Job)
    events = list(job.events(timeout=120))
    assert events[-1].type == "end" and events[-1].data.status == "succeeded"
    ids = [e.id for e in events]
    assert len(ids) == len(set(ids)) and all(ids)
    samples = [e.data for e in events if e.type == "sample"]
    assert samples and all(isinstance(s, wire.SampleEvent) for s in samples)
    assert [s.t for s in samples] == sorted(s.t for s in samples)
    assert len(samples[0].cluster_errors) == len(S1)
    st = job.wait(timeout=30)
    assert st.status == "succeeded" and st.progress == pytest.approx(1.0)
    res = job.result()
    assert isinstance(res, wire.SimulationResult) and res.kind == "simulation"
    # eta = 12 > eta_control = 8.3 (eq. 13): the pattern follows its controllers.
    assert res.final_controller_errors is not None
    assert max(res.final_controller_errors) < 1e-3 < res.final_network_error
    # A second call continues after the last event: nothing left to yield.
    assert list(job.events()) == []


def test_cancel_is_idempotent_and_result_raises(client):
    job = client.simulate(network=SIX, pattern=S1, model="lorenz", coupling="x->y", epsilon=1.0,
                          control=10.0, t_transient=0.0, t_measure=100000.0)
    first = job.cancel()
    assert first.status in ("queued", "running", "cancelled")
    assert job.cancel().status in ("cancelled", "running")
    st = job.wait(timeout=60)
    assert st.status == "cancelled"
    with pytest.raises(syncpin.JobCancelled):
        job.result()
    kinds = [e.type for e in job.events(timeout=60)]
    assert kinds[-1] == "end"


def test_wait_times_out_with_syncpin_timeout(client):
    job = client.simulate(network=SIX, pattern=S1, model="lorenz", coupling="x->y", epsilon=1.0,
                          control=10.0, t_transient=0.0, t_measure=100000.0)
    try:
        with pytest.raises(syncpin.Timeout) as exc:
            job.wait(timeout=0.3)
        assert isinstance(exc.value, TimeoutError)
    finally:
        job.cancel()


def test_unreachable_service_is_connection_failed_after_retries():
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    policy = syncpin.RetryPolicy(max_retries=2, backoff=0.05)
    t0 = time.monotonic()
    with syncpin.Client(f"http://127.0.0.1:{port}", retry=policy) as c:
        with pytest.raises(syncpin.ConnectionFailed) as exc:
            c.models()
    assert isinstance(exc.value, ConnectionError)
    assert time.monotonic() - t0 < 5


def test_a_silent_server_is_a_timeout():
    with socket.socket() as s:  # accepts connections (kernel backlog) but never answers
        s.bind(("127.0.0.1", 0))
        s.listen(8)
        url = f"http://127.0.0.1:{s.getsockname()[1]}"
        with syncpin.Client(url, timeout=0.5, retry=syncpin.RetryPolicy(max_retries=1, backoff=0.05)) as c:
            t0 = time.monotonic()
            with pytest.raises(syncpin.Timeout):
                c.health()
            assert time.monotonic() - t0 < 5


def test_async_client_same_flow(live_service):
    async def flow():
        async with syncpin.AsyncClient(live_service, timeout=120) as api:
            models = await api.models()
            assert any(m.name == "lorenz" for m in models)
            a = await api.analyze(network=SIX, pattern=S1, stability=8.3, epsilon=1.0)
            job = await api.simulate(network=SIX, pattern=S1, model="lorenz", coupling="x->y", epsilon=1.0,
                                     control=12.0, seed=1, **SHORT)
            assert isinstance(job, syncpin.AsyncJob)
            kinds = [e.type async for e in job.events(timeout=120)]
            res = await job.result(timeout=60)
            with pytest.raises(syncpin.ValidationError):
                await api.analyze(network=SIX, pattern=[[0, 1], [2, 3, 4, 5]])
            return a, kinds, res

    a, kinds, res = asyncio.run(flow())
    # Eq. (12)-(13) for S1 at eps = 1, sigma_c = 8.3 (Sec. IV.A): 5.3 and 8.3.
    assert a.eta_induce == pytest.approx(5.3, abs=0.01) and a.eta_control == pytest.approx(8.3, abs=1e-9)
    assert kinds[-1] == "end" and "sample" in kinds
    assert res.kind == "simulation"


def test_numpy_and_networkx_networks_analyse_like_the_edge_list(client):
    np = pytest.importorskip("numpy")
    nx = pytest.importorskip("networkx")
    adjacency = np.zeros((6, 6))
    for i, j, *w in SIX["edges"]:
        adjacency[i, j] = adjacency[j, i] = w[0] if w else 1.0
    graph = nx.Graph()
    for i, j, *w in SIX["edges"]:
        graph.add_edge(i, j, weight=w[0] if w else 1.0)
    pattern = np.array([[0, 3], [1, 4], [2, 5]])
    ref = client.analyze(network=SIX, pattern=pattern.tolist(), stability=8.3, epsilon=np.float64(1.0))
    for net in (adjacency, graph):
        a = client.analyze(network=net, pattern=pattern, stability=np.float64(8.3), epsilon=1.0)
        assert a.clusters == ref.clusters and a.control_matrix == ref.control_matrix
        assert a.eta_induce == ref.eta_induce and a.symmetry.group_order == ref.symmetry.group_order


def test_a_diverging_model_is_a_result_with_the_services_reason(client):
    """x' = x^2 + 1 blows up in finite time: the job succeeds with ``diverged`` and the engine's reason (issue
    11 item 4: divergence is a result, not a failure), streamed as result then end(succeeded)."""
    job = client.simulate(network=[(0, 1), (1, 2)], model={"name": "custom", "state": ["x"], "params": {},
                                                            "rhs": {"x": "x*x + 1"}},
                          coupling=[[1]], epsilon=1.0, t_transient=0.0, t_measure=10.0)
    events = list(job.events(timeout=120))
    assert [e.type for e in events][-2:] == ["result", "end"] and events[-1].data.status == "succeeded"
    r = job.result(timeout=30)
    assert r.diverged and "diverged" in r.reason and r.final_network_error is None
    assert r.model_dump() == events[-2].data.model_dump()
