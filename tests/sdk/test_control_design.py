"""``POST /v1/control-designs`` through the SDK (sync, async), its verification sweep as a real job, and
``syncpin design``, against the live service.

Nepal at eps = 0.62 with sigma_c = 8.3 (Sec. IV.B; B of eq. 27: -8 on V1, -14 on V2, -9 on V3): eq. (29)
pins V1 at 8.3/0.62 - 8 = 5.39 and V3 at 4.39; V2 (0.62 x 14 > 8.3) needs no controller
(tests/engine/test_minimal_pinning.py checks the same answer against every smaller subset in simulation).
"""
from __future__ import annotations

import asyncio

import pytest

import syncpin
from syncpin import wire

from tests.sdk.test_cli import run
from tests.sdk.test_patterns_sdk import nepal_graph

ARGS = dict(model="lorenz", coupling="x->y", epsilon=0.62, eta_max=10.0, stability=8.3)


def test_design_and_its_verification_job(client):
    d = client.control_design(nepal_graph(), **ARGS, t_transient=100.0, t_measure=200.0)
    assert isinstance(d, wire.ControlDesign)
    assert d.pinned == [0, 2] and d.exact and d.num_controllers == 2 and d.num_clusters == 5
    assert d.etas == pytest.approx([8.3 / 0.62 - 8, 8.3 / 0.62 - 9])
    v = d.verification
    assert v.control.clusters == [0, 2] and v.sweep.parameter == "eta" and max(v.sweep.values) == 10.0
    result = client.verify_design(d).result(timeout=300)
    # the job's prediction is that of the same pins (engine.verification.linear_prediction): the design's eta
    assert result.predicted.eta_induce == pytest.approx(d.eta, rel=1e-6)
    # measured: unlocked at eta = 0, locked from at most 1.1 x the design's eta (eq. 29 is sufficient)
    m = result.measured.eta_induce
    assert m is not None and 0.0 < m <= 1.1 * d.eta + 1e-9


def test_async_design_stable_without_control(live_service):
    async def go():
        async with syncpin.AsyncClient(live_service, timeout=120) as api:
            return await api.control_design(nepal_graph(), **{**ARGS, "epsilon": 2.0})
    d = asyncio.run(go())
    assert d.pinned == [] and d.exact and d.eta == 0.0 and d.verification.control is None


def test_no_design_within_eta_max(client):
    d = client.control_design(nepal_graph(), **{**ARGS, "epsilon": 0.3, "eta_max": 15.0})
    assert d.pinned is None and d.verification is None and "eta_max = 15" in d.reasons["pinned"]
    with pytest.raises(syncpin.InvalidInput) as err:
        client.verify_design(d)
    assert err.value.field == "design"


def test_bad_eta_max_is_a_422_naming_it(client):
    with pytest.raises(syncpin.InvalidInput) as err:  # refused by the SDK's own wire model
        client.control_design(nepal_graph(), **{**ARGS, "eta_max": 0.0})
    assert err.value.field == "eta_max"


def test_cli_design(live_service, tmp_path):
    path = tmp_path / "nepal.edges"
    path.write_text("\n".join(f"{a} {b}" for a, b in nepal_graph().edges) + "\n")
    out = run("design", str(path), "--epsilon", "0.62", "--eta-max", "10", "--sigma-c", "8.3", url=live_service)
    assert out.returncode == 0, out.stderr
    assert "2 of 5 clusters to pin at epsilon = 0.62, eta <= 10; exact (the minimum)" in out.stdout
    assert "V0        5.387" in out.stdout and "V2        4.387" in out.stdout
    none = run("design", str(path), "--epsilon", "0.3", "--eta-max", "15", "--sigma-c", "8.3", url=live_service)
    assert none.returncode == 1 and "no set of clusters within eta_max = 15" in none.stdout
