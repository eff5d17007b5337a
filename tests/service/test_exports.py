"""A job's files: points.csv, samples.csv, plot.svg/.png (real uvicorn, real Redis, real workers), and the
offline API docs (/docs, /redoc load only local files)."""
from __future__ import annotations

import csv
import io
import re

import httpx
from svc_helpers import read_events, submit

SIX_EDGES = [[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 0], [0, 3, 0.8], [1, 5], [2, 4]]
S1 = [[0], [1, 5], [2, 4], [3]]  # Fig. 3's pattern S1
BASE = {"network": {"num_nodes": 6, "edges": SIX_EDGES}, "model": {"name": "lorenz"},
        "pattern": {"kind": "clusters", "clusters": S1},
        "coupling": [[0, 0, 0], [1, 0, 0], [0, 0, 0]], "epsilon": 1.0, "t_transient": 1.0, "t_measure": 2.0}
SWEEP = {**BASE, "control": {"eta": 0.0}, "sweep": {"parameter": "eta", "values": [8.0, 0.0, 4.0]},
         "stability": {"sigma_c": 8.3}}


def test_points_csv_has_one_row_per_point_in_value_order(live_service):
    job = submit(live_service, SWEEP)
    events = read_events(live_service, job)
    points = {e.data["value"]: e.data for e in events if e.event == "point"}
    r = httpx.get(f"{live_service}/v1/simulations/{job}/points.csv", timeout=30)
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/csv")
    rows = list(csv.DictReader(io.StringIO(r.text)))
    assert [float(row["value"]) for row in rows] == [0.0, 4.0, 8.0]
    # by default the non-trivial clusters 1 = {1, 5} and 2 = {2, 4}; a header counts the two single nodes
    assert list(rows[0]) == (["value", "seed"] + [f"cluster_error_{k}" for k in (1, 2)]
                             + [f"controller_error_{k}" for k in (1, 2)] + ["network_error", "diverged"])
    assert r.headers["x-syncpin-left-out"].startswith("not shown: 2 single-node clusters")
    everything = httpx.get(f"{live_service}/v1/simulations/{job}/points.csv", params={"all": "true"}, timeout=30)
    assert "x-syncpin-left-out" not in everything.headers
    rows = list(csv.DictReader(io.StringIO(everything.text)))
    assert list(rows[0]) == (["value", "seed"] + [f"cluster_error_{k}" for k in range(4)]
                             + [f"controller_error_{k}" for k in range(4)] + ["network_error", "diverged"])
    for row in rows:  # the CSV holds exactly the streamed numbers
        p = points[float(row["value"])]
        assert [float(row[f"cluster_error_{k}"]) for k in range(4)] == p["cluster_errors"]
        assert [float(row[f"controller_error_{k}"]) for k in range(4)] == p["controller_errors"]
    assert httpx.get(f"{live_service}/v1/simulations/{job}/samples.csv").status_code == 409

    svg = httpx.get(f"{live_service}/v1/simulations/{job}/plot.svg", timeout=60)
    assert svg.status_code == 200 and svg.headers["content-type"] == "image/svg+xml"
    assert svg.text.lstrip().startswith("<?xml") and "<svg" in svg.text
    # the predicted eta_induce of S1 (eq. 12: 8.3/1 - 3 = 5.3) is drawn as a labelled line
    assert "5.3" in svg.text
    png = httpx.get(f"{live_service}/v1/simulations/{job}/plot.png", timeout=60)
    assert png.status_code == 200 and png.content[:8] == b"\x89PNG\r\n\x1a\n"


def test_csv_headers_and_plots_name_the_clusters_by_their_labels(live_service):
    labels = ["hub", "north", "east", "south", "west", "up"]
    job = submit(live_service, {**SWEEP, "network": {**SWEEP["network"], "labels": labels}})
    read_events(live_service, job)
    r = httpx.get(f"{live_service}/v1/simulations/{job}/points.csv", timeout=30)
    head = next(csv.reader(io.StringIO(r.text)))
    assert head[2:4] == ['cluster_error_1 {1 "north", 5 "up"}', 'cluster_error_2 {2 "east", 4 "west"}']
    svg = httpx.get(f"{live_service}/v1/simulations/{job}/plot.svg", timeout=60)
    assert svg.status_code == 200 and "north" in svg.text  # the legend names the nodes


def test_samples_csv_of_a_single_run(live_service):
    job = submit(live_service, BASE)
    events = read_events(live_service, job)
    samples = [e.data for e in events if e.event == "sample"]
    r = httpx.get(f"{live_service}/v1/simulations/{job}/samples.csv", timeout=30)
    assert r.status_code == 200
    rows = list(csv.DictReader(io.StringIO(r.text)))
    assert len(rows) == len(samples) > 1
    assert [float(row["t"]) for row in rows] == sorted(s["t"] for s in samples)
    assert httpx.get(f"{live_service}/v1/simulations/{job}/points.csv").status_code == 409
    png = httpx.get(f"{live_service}/v1/simulations/{job}/plot.png", timeout=60)
    assert png.status_code == 200 and png.content[:4] == b"\x89PNG"


def test_exports_of_an_unknown_job_are_404(live_service):
    for path in ("points.csv", "samples.csv", "plot.svg"):
        assert httpx.get(f"{live_service}/v1/simulations/{'0' * 32}/{path}").status_code == 404


def test_api_docs_load_only_local_assets(live_service):
    for page in ("/docs", "/redoc"):
        r = httpx.get(live_service + page)
        assert r.status_code == 200
        refs = re.findall(r'(?:src|href)="([^"]+)"', r.text) + re.findall(r"url: *'([^']+)'", r.text)
        assert refs and all(ref.startswith("/") for ref in refs), refs  # nothing from another origin
        assert "http://" not in r.text.replace(live_service, "") and "https://" not in r.text, page
        for ref in refs:
            if ref.startswith("/"):
                asset = httpx.get(live_service + ref)
                assert asset.status_code == 200 and len(asset.content) > 100, ref
