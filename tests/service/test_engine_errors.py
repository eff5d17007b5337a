"""The engine's error branches (engine.errors) through the live service (issue 21 item 6): each is mapped
once (service/api/handlers.py), bad input and divergence stay apart in the 422 item's ``type``, and both
name the field. Real uvicorn and real pool processes."""
from __future__ import annotations

import httpx

BLOWUP = {"name": "custom", "state": ["x"], "params": {}, "rhs": {"x": "x**2 + 1"}}  # finite-time blow-up


def _items(r: httpx.Response) -> list[tuple[str, str]]:
    return [(".".join(str(p) for p in item["loc"]), item["type"]) for item in r.json()["detail"]]


def test_a_diverging_model_is_a_422_of_its_own_type(live_service):
    r = httpx.post(live_service + "/v1/msf", json={"model": BLOWUP, "coupling": [[1.0]], "num_points": 5,
                                                   "t_transient": 10, "t_measure": 10}, timeout=120)
    assert r.status_code == 422, r.text
    assert _items(r) == [("body.model", "model_diverged")], r.text
    assert "diverged" in r.json()["detail"][0]["msg"]


def test_a_diverging_stability_model_is_named_under_stability(live_service):
    body = {"network": {"num_nodes": 3, "edges": [[0, 1], [1, 2], [2, 0]]},
            "stability": {"model": BLOWUP, "coupling": [[1.0]]}, "epsilon": 1.0}
    r = httpx.post(live_service + "/v1/analyses", json=body, timeout=120)
    assert r.status_code == 422, r.text
    assert _items(r) == [("body.stability.model", "model_diverged")], r.text


def test_bad_input_stays_invalid_input(live_service):
    r = httpx.post(live_service + "/v1/msf", json={"model": {"name": "lorenz"}, "coupling": [[0] * 3] * 3},
                   timeout=120)
    assert r.status_code == 422, r.text
    assert _items(r) == [("body.coupling", "invalid_input")], r.text
