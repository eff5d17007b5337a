"""Issue 18 item 1 through the live service: an eta sweep's trajectory prediction streams ``progress`` events
of its own stage, the SDK exposes ``predict_trajectory``, and a prediction over a limit is a 422 at submission
naming the setting (engine.cost.trajectory_cost, the function /v1/thresholds is priced with too)."""
from __future__ import annotations

import httpx
import pytest
from svc_helpers import read_events, status

import syncpin
from syncpin import wire

SIX_EDGES = [[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 0], [0, 3, 0.8], [1, 5], [2, 4]]  # Fig. 3(a)
S1 = [[0], [1, 5], [2, 4], [3]]
X_TO_Y = [[0, 0, 0], [1, 0, 0], [0, 0, 0]]


def _sweep(**kw):
    return {"network": {"num_nodes": 6, "edges": SIX_EDGES}, "pattern": {"kind": "clusters", "clusters": S1},
            "model": {"name": "lorenz"}, "coupling": X_TO_Y, "epsilon": 1.0, "control": {"eta": 1.0},
            "sweep": {"parameter": "eta", "values": [2.0, 6.0, 10.0]}, "t_transient": 5.0, "t_measure": 20.0,
            **kw}


def test_the_prediction_streams_progress_of_its_own_stage(live_service):
    r = httpx.post(live_service + "/v1/simulations", json=_sweep(), timeout=60)
    assert r.status_code == 202, r.text
    job = r.json()["id"]
    events = read_events(live_service, job, timeout=600)
    kinds = [e.event for e in events]
    assert kinds[-2:] == ["result", "end"] and events[-1].data["status"] == "succeeded", kinds
    progress = [wire.ProgressEvent.model_validate(e.data) for e in events if e.event == "progress"]
    points = [p.fraction for p in progress if p.stage == "points"]
    predicted = [p.stage_fraction for p in progress if p.stage == "prediction"]
    assert points and points[-1] == 1.0  # the points' progress, as before (no stage on the wire: "points")
    # a client that reads fraction alone sees it never decrease (it stays 1 through the prediction)
    assert [p.fraction for p in progress] == sorted(p.fraction for p in progress)
    assert {p.fraction for p in progress if p.stage == "prediction"} == {1.0}
    # the prediction's own stage: after the last point, before the result, rising to 1
    last_point = max(i for i, k in enumerate(kinds) if k == "point")
    at = [i for i, e in enumerate(events) if e.event == "progress" and e.data.get("stage") == "prediction"]
    assert len(predicted) >= 3 and at[0] > last_point and at[-1] < kinds.index("result"), kinds
    assert predicted == sorted(predicted) and len(set(predicted)) == len(predicted) and predicted[-1] == 1.0
    st = status(live_service, job)
    assert st["stage"] == "prediction" and st["prediction_progress"] == 1.0 and st["progress"] == 1.0
    result = events[-2].data
    assert result["predicted"]["trajectory"] is not None


def test_the_sdk_passes_predict_trajectory(live_service):
    with syncpin.Client(live_service, timeout=120) as api:
        job = api.simulate(_sweep()["network"], {"name": "lorenz"}, X_TO_Y, 1.0, pattern=S1, control=1.0,
                           sweep={"parameter": "eta", "values": [2.0, 6.0]}, t_transient=5.0, t_measure=20.0,
                           predict_trajectory=False)
        events = list(job.events(timeout=300))
    assert not [e for e in events if e.type == "progress" and e.data.stage == "prediction"]
    result = next(e.data for e in events if e.type == "result")
    assert result.predicted.trajectory is None
    assert "predict_trajectory: false" in result.predicted.reasons["trajectory"]


def test_a_prediction_over_the_limit_is_refused_at_submission_naming_the_setting(live_service):
    # Points: 10 rows x 2 values x 16 seeds x 3.6e5 steps, about 5 s; the prediction after them may run 18 rows x
    # (17 + 2 x 96) eta lanes x 16 seeds x 3.6e5 steps = 2.2e10 node-steps > MAX_SIM_NODE_STEPS = 2e10
    # (engine.trajectory.trajectory_price).
    body = _sweep(sweep={"parameter": "eta", "values": [2.0, 6.0]}, t_transient=3500.0, t_measure=100.0,
                  seeds=list(range(16)))
    r = httpx.post(live_service + "/v1/simulations", json=body, timeout=60)
    assert r.status_code == 422, r.text
    d = r.json()["detail"][0]
    assert d["loc"] == ["body", "predict_trajectory"], d
    assert "setting MAX_SIM_NODE_STEPS" in d["msg"] and "predict_trajectory: false" in d["msg"], d
    # the points alone are within the limits: the refusal is the prediction's
    with syncpin.Client(live_service, timeout=60) as api:
        job = api.simulate(body["network"], {"name": "lorenz"}, X_TO_Y, 1.0, pattern=S1, control=1.0,
                           sweep=body["sweep"], t_transient=3500.0, t_measure=100.0, seeds=body["seeds"],
                           predict_trajectory=False)
        job.cancel()
        with pytest.raises(syncpin.errors.ValidationError) as e:  # the SDK sees the same 422
            api.simulate(body["network"], {"name": "lorenz"}, X_TO_Y, 1.0, pattern=S1, control=1.0,
                         sweep=body["sweep"], t_transient=3500.0, t_measure=100.0, seeds=body["seeds"])
    assert e.value.status == 422 and e.value.field.startswith("predict_trajectory")
