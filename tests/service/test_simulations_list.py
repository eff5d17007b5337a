"""``GET /v1/simulations``: newest first, paginated by cursor, filtered by status (real uvicorn, real Redis)."""
from __future__ import annotations

import httpx
import pytest
import syncpin
from svc_helpers import submit

SIX_EDGES = [[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 0], [0, 3, 0.8], [1, 5], [2, 4]]
RUN = {"network": {"num_nodes": 6, "edges": SIX_EDGES}, "model": {"name": "lorenz"},
       "coupling": [[0, 0, 0], [1, 0, 0], [0, 0, 0]], "epsilon": 1, "t_transient": 0, "t_measure": 10.0}


def test_list_newest_first_paginated_and_filtered(service_factory, redis_url):
    # No workers: the jobs stay queued until cancelled, so the statuses are known.
    svc = service_factory(redis_url=redis_url, workers=0, key_prefix="list1")
    ids = [submit(svc.url, RUN) for _ in range(5)]
    httpx.delete(f"{svc.url}/v1/simulations/{ids[1]}")
    seen, cursor = [], None
    while True:
        r = httpx.get(svc.url + "/v1/simulations", params={"limit": 2, **({"cursor": cursor} if cursor else {})})
        assert r.status_code == 200, r.text
        page = r.json()
        assert len(page["items"]) <= 2 and all(j["result"] is None for j in page["items"])
        seen += [j["id"] for j in page["items"]]
        cursor = page["next_cursor"]
        if cursor is None:
            break
    assert seen == ids[::-1]
    r = httpx.get(svc.url + "/v1/simulations", params={"status": "cancelled"}).json()
    assert [j["id"] for j in r["items"]] == [ids[1]] and r["items"][0]["status"] == "cancelled"
    queued = httpx.get(svc.url + "/v1/simulations", params={"status": "queued", "limit": 3}).json()
    assert [j["id"] for j in queued["items"]] == [ids[4], ids[3], ids[2]] and queued["next_cursor"]
    with syncpin.Client(svc.url) as c:  # the SDK's view of the same pages
        page = c.simulations(status="queued", limit=3)
        assert [j.id for j in page.items] == [ids[4], ids[3], ids[2]]
        assert [j.id for j in c.simulations(status="queued", cursor=page.next_cursor).items] == [ids[0]]


@pytest.mark.parametrize("params, loc", [({"limit": 0}, ["query", "limit"]), ({"status": "done"}, ["query", "status"]),
                                         ({"cursor": "nan"}, ["query", "cursor"]),
                                         ({"cursor": "yesterday"}, ["query", "cursor"])])
def test_bad_list_parameters_are_422(live_service, params, loc):
    r = httpx.get(live_service + "/v1/simulations", params=params)
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == loc, r.text
