"""A minimal text/event-stream reader for the tests (independent of the SDK under test elsewhere), and a
small simulation job for the stream and restart tests."""
from __future__ import annotations

import json
import time
from dataclasses import dataclass

import httpx


@dataclass
class Event:
    id: str
    event: str
    data: dict


def read_events(base_url: str, job_id: str, last_event_id: str | None = None, limit: int | None = None,
                timeout: float = 120.0, headers: dict | None = None) -> list[Event]:
    """Read the job's events until ``end`` (or ``limit`` events), then disconnect."""
    headers = {**(headers or {}), **({"Last-Event-ID": last_event_id} if last_event_id else {})}
    out: list[Event] = []
    deadline = time.monotonic() + timeout
    with httpx.Client(base_url=base_url, timeout=httpx.Timeout(30.0, read=30.0)) as c:
        with c.stream("GET", f"/v1/simulations/{job_id}/events", headers=headers) as r:
            assert r.status_code == 200, r.read()
            assert r.headers["content-type"].startswith("text/event-stream")
            cur: dict = {}
            for line in r.iter_lines():
                if time.monotonic() > deadline:
                    raise TimeoutError(f"stream of {job_id} did not end in {timeout} s ({len(out)} events)")
                if line == "":
                    if "data" in cur:
                        out.append(Event(cur.get("id", ""), cur.get("event", "message"), json.loads(cur["data"])))
                        if out[-1].event == "end" or (limit is not None and len(out) >= limit):
                            return out
                    cur = {}
                    continue
                if line.startswith(":"):
                    continue
                key, _, value = line.partition(":")
                cur[key] = value[1:] if value.startswith(" ") else value
    return out


def submit(base_url: str, body: dict) -> str:
    r = httpx.post(base_url + "/v1/simulations", json=body, timeout=60)
    assert r.status_code == 202, r.text
    return r.json()["id"]


def status(base_url: str, job_id: str) -> dict:
    r = httpx.get(f"{base_url}/v1/simulations/{job_id}", timeout=30)
    assert r.status_code == 200, r.text
    return r.json()


def wait_for(pred, timeout: float = 60.0, interval: float = 0.05):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        v = pred()
        if v:
            return v
        time.sleep(interval)
    raise TimeoutError("condition not met in time")


# The paper's 6-node network of Fig. 3(a) with pattern S1, Lorenz nodes, x -> y coupling (Gamma[1][0] = 1).
SIX_EDGES = [[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 0], [0, 3, 0.8], [1, 5], [2, 4]]
S1 = [[0], [1, 5], [2, 4], [3]]
XY = [[0, 0, 0], [1, 0, 0], [0, 0, 0]]


def run_body(t_measure: float, samples: int) -> dict:
    """One controlled run (eta = 10) of ``t_measure`` time units with ``samples`` sample events."""
    return {"network": {"num_nodes": 6, "edges": SIX_EDGES}, "pattern": {"kind": "clusters", "clusters": S1},
            "model": {"name": "lorenz"}, "coupling": XY, "epsilon": 1, "control": {"eta": 10},
            "t_transient": 0, "t_measure": t_measure, "sample_every": t_measure / samples, "seed": 3}


# An MSF that holds an engine process for seconds (2000 grid points x 10 100 time units of eq. 10; about 5 s
# of one core with the fast-math kernel, docs/benchmarks-dynamics.md), and the limits that let it through.
LONG_MSF = {"model": {"name": "lorenz"}, "coupling": [[0, 0, 0], [1, 0, 0], [0, 0, 0]], "num_points": 2000,
            "t_transient": 100, "t_measure": 10000, "seed": 11}
BIG = {"max_msf_seconds": 1e4, "max_msf_points": 2001}
