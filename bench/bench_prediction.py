"""An eta sweep's trajectory prediction at grid size, through the service (issue 18 item 1; prints tables,
nothing is asserted).

The sweep: a pandapower grid (default ``case2869pegase``, unit weights through the SDK's ``from_pandapower``,
its orbits pattern), Lorenz nodes, x -> y coupling, eps = 1, every cluster pinned, ``--values`` eta values
(default 4, evenly up to ``--eta-to``). Measured in the same run, on a fresh service (two workers):

1. the points alone (``predict_trajectory: false``): POST -> points -> ``end``, the baseline;
2. the same sweep with the default prediction: either the 422 at submission (its field, setting and
   price, ``engine.cost.trajectory_cost``), or its wall time, the ratio against 1 (target <= 3x), the
   prediction's ``progress`` events (stage ``prediction``) and the longest wait between two events.

Usage: ``.venv/bin/python bench/bench_prediction.py [--case case2869pegase] [--values 4] [--eta-to 16]
[--quick]`` (``--quick``: case118). Starts its own ``python -m service`` (embedded Redis) on a free port.
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import httpx

ROOT = Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT.parent))
sys.path.insert(0, str(ROOT.parent / "clients" / "python"))
sys.path.insert(0, str(ROOT))

from _machine import cpu_ticks, load_note  # noqa: E402
from bench_service import Service, table  # noqa: E402

X_TO_Y = [[0, 0, 0], [1, 0, 0], [0, 0, 0]]


def grid_body(case: str, values: list[float], predict: bool) -> dict:
    import pandapower.networks as pn
    from syncpin import from_pandapower

    grid = from_pandapower(getattr(pn, case)())
    return {"network": grid.network, "model": {"name": "lorenz"}, "coupling": X_TO_Y, "epsilon": 1.0,
            "control": {"eta": 1.0}, "sweep": {"parameter": "eta", "values": values},
            "predict_trajectory": predict}


def run(svc: Service, body: dict, timeout: float) -> dict:
    """POST the sweep and read its stream to ``end``: wall time, the events by kind, the longest silence."""
    t0 = time.perf_counter()
    r = httpx.post(svc.url + "/v1/simulations", json=body, timeout=120)
    if r.status_code != 202:
        return {"status": r.status_code, "detail": r.json().get("detail"), "wall": time.perf_counter() - t0}
    job = r.json()["id"]
    last, gap, kinds, prediction, first_prediction, points_done = t0, 0.0, {}, [], None, None
    event = None
    with httpx.stream("GET", f"{svc.url}/v1/simulations/{job}/events", timeout=timeout) as s:
        for line in s.iter_lines():
            if line.startswith("event: "):
                event = line[7:]
            elif line.startswith("data: ") and event:
                now = time.perf_counter()
                gap, last = max(gap, now - last), now
                kinds[event] = kinds.get(event, 0) + 1
                data = json.loads(line[6:])
                if event == "point":
                    points_done = now - t0
                if event == "progress" and data.get("stage") == "prediction":
                    prediction.append(data["stage_fraction"])
                    first_prediction = first_prediction or now - t0
                if event == "end":
                    end = data["status"]
                    break
    wall = time.perf_counter() - t0
    result = httpx.get(f"{svc.url}/v1/simulations/{job}", timeout=60).json().get("result") or {}
    trajectory = (result.get("predicted") or {}).get("trajectory")
    return {"status": 202, "end": end, "wall": wall, "kinds": kinds, "gap": gap, "points_done": points_done,
            "prediction": prediction, "first_prediction": first_prediction, "trajectory": trajectory}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", default="case2869pegase")
    ap.add_argument("--values", type=int, default=4)
    ap.add_argument("--eta-to", type=float, default=16.0)
    ap.add_argument("--timeout", type=float, default=3600.0)
    ap.add_argument("--quick", action="store_true", help="case118")
    args = ap.parse_args()
    case = "case118" if args.quick else args.case
    values = [args.eta_to * (k + 1) / args.values for k in range(args.values)]
    ticks = cpu_ticks()
    with tempfile.TemporaryDirectory() as tmp:
        svc = Service(2, tmp)
        try:
            points = run(svc, grid_body(case, values, False), args.timeout)
            full = run(svc, grid_body(case, values, True), args.timeout)
        finally:
            svc.stop()
    print(f"{case}, unit weights, orbits pattern, Lorenz x -> y, eps = 1, eta = {values}, 2 workers "
          f"({load_note(ticks)})\n")
    rows = [("points only (predict_trajectory: false)", f"{points['wall']:.1f}", points.get("end"),
             json.dumps(points.get("kinds")), f"{points.get('gap', 0):.1f}", "1.00")]
    if full["status"] == 202:
        rows.append(("default prediction", f"{full['wall']:.1f}", full["end"], json.dumps(full["kinds"]),
                     f"{full['gap']:.1f}", f"{full['wall'] / points['wall']:.2f}"))
    else:
        detail = full["detail"]
        d = detail[0] if isinstance(detail, list) and detail else {"loc": None, "msg": detail}
        rows.append((f"default prediction: {full['status']} at submission", f"{full['wall']:.2f}", "refused",
                     "-", "-", "-"))
    table(["run", "wall s", "end", "events", "longest wait s", "x points"], rows)
    if full["status"] != 202:
        print(f"refused on {d['loc']}: {d['msg']}\n")
    else:
        pr = full["prediction"]
        print(f"prediction: {len(pr)} progress events (stage prediction) from {full['first_prediction']:.1f} s, "
              f"last fraction {pr[-1] if pr else None}; points done at {full['points_done']:.1f} s; "
              f"target <= 3x the points alone: {'met' if full['wall'] <= 3 * points['wall'] else 'missed'}\n")


if __name__ == "__main__":
    main()
