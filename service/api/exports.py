"""A job's results as files: ``points.csv`` (sweeps), ``samples.csv`` (single runs), ``plot.svg`` and
``plot.png`` (drawn by the SDK's :mod:`syncpin.plot`, the one drawing code). They read the job's event
stream (the same events SSE sends) through the job store."""
from __future__ import annotations

import csv
import io
import json

import anyio
from fastapi import APIRouter
from fastapi.responses import Response

from service.api.deps import REQUIRE_KEY, JobNotFound, OwnedJob, StoreDep
from service.api.documented import NOT_FOUND, UNAUTHORIZED
from service.responses import strict
from syncpin import wire

router = APIRouter(tags=["simulations"], dependencies=[REQUIRE_KEY], responses=UNAUTHORIZED)

NOT_READY = {409: {"model": strict(wire.ErrorResponse),
                   "description": "the job has no data of that kind (a sweep has points, a single run samples)"}}


async def _events(store, job_id: str, kind: str) -> list[dict]:
    """Every event of type ``kind`` streamed so far (a running job gives what it has)."""
    out, last = [], "0-0"
    while True:
        got = await store.events_after(job_id, last, count=5000)
        if not got:
            return out
        for entry_id, event, data in got:
            last = entry_id
            if event == kind:
                out.append(json.loads(data))


async def _job(store, job_id: str) -> tuple[dict, dict]:
    """(the job's hash, its status view)."""
    h, status = await store.job(job_id), await store.status(job_id)
    if h is None or status is None:
        raise JobNotFound(job_id)
    return h, status


def _kind(h: dict) -> str:
    """'sweep' or 'simulation' (recorded at enqueue)."""
    return h.get("kind") or "simulation"


def _csv(header: list[str], rows: list[list]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(["" if v is None else v for v in row] for row in rows)
    return buf.getvalue()


def _width(events: list[dict], name: str) -> int:
    return max((len(e.get(name) or []) for e in events), default=0)


def points_csv(points: list[dict]) -> str:
    """One row per sweep point, sorted by seed then value: value, seed, each cluster's error, each
    controller's error, the network error, diverged. Empty cells are nulls (a diverged run)."""
    points = sorted(points, key=lambda p: (p.get("seed") or 0, p["value"]))
    m, c = _width(points, "cluster_errors"), _width(points, "controller_errors")
    header = (["value", "seed"] + [f"cluster_error_{k}" for k in range(m)]
              + [f"controller_error_{k}" for k in range(c)] + ["network_error", "diverged"])
    rows = [[p["value"], p.get("seed")] + _pad(p.get("cluster_errors"), m) + _pad(p.get("controller_errors"), c)
            + [p.get("network_error"), int(bool(p.get("diverged")))] for p in points]
    return _csv(header, rows)


def samples_csv(samples: list[dict]) -> str:
    """One row per sample of a single run: t, each cluster's error, each controller's error, network error."""
    samples = sorted(samples, key=lambda s: s["t"])
    m, c = _width(samples, "cluster_errors"), _width(samples, "controller_errors")
    header = ["t"] + [f"cluster_error_{k}" for k in range(m)] + [f"controller_error_{k}" for k in range(c)] \
        + ["network_error"]
    rows = [[s["t"]] + _pad(s.get("cluster_errors"), m) + _pad(s.get("controller_errors"), c)
            + [s.get("network_error")] for s in samples]
    return _csv(header, rows)


def _pad(values, width: int) -> list:
    values = list(values or [])
    return values + [None] * (width - len(values))


async def _csv_file(job_id: str, store, kind: str, event: str, to_csv) -> Response:
    """The job's ``event`` events as CSV by ``to_csv``; a 409 when the job is not of ``kind``."""
    h, _ = await _job(store, job_id)
    if _kind(h) != kind:
        what = {"sweep": "single run", "simulation": "sweep"}[kind]
        return Response(json.dumps({"detail": f"simulation {job_id} is a {what}, which has no {event}s"}),
                        status_code=409, media_type="application/json")
    return Response(to_csv(await _events(store, job_id, event)), media_type="text/csv",
                    headers={"content-disposition": f'attachment; filename="{job_id}-{event}s.csv"'})


@router.get("/v1/simulations/{job_id}/points.csv", response_class=Response, responses={
    200: {"content": {"text/csv": {}}, "description": "one row per sweep point"}, **NOT_FOUND, **NOT_READY})
async def get_simulation_points_csv(job_id: OwnedJob, store: StoreDep):
    """The sweep's points as CSV: ``value, seed, cluster_error_0.., controller_error_0.., network_error,
    diverged``, sorted by seed then value (the points streamed so far, while the job runs). The errors are
    time averages over the measuring window, as in the ``point`` events."""
    return await _csv_file(job_id, store, "sweep", "point", points_csv)


@router.get("/v1/simulations/{job_id}/samples.csv", response_class=Response, responses={
    200: {"content": {"text/csv": {}}, "description": "one row per sample"}, **NOT_FOUND, **NOT_READY})
async def get_simulation_samples_csv(job_id: OwnedJob, store: StoreDep):
    """A single run's error time series as CSV: ``t, cluster_error_0.., controller_error_0..,
    network_error`` (the samples streamed so far, while the job runs)."""
    return await _csv_file(job_id, store, "simulation", "sample", samples_csv)


MEDIA = {"svg": "image/svg+xml", "png": "image/png"}


def render(kind: str, events: list[dict], result: dict | None, clusters, fmt: str) -> bytes:
    from syncpin import plot

    if kind == "sweep":
        fig = plot.sweep(events, result, clusters=clusters)
    else:
        fig = plot.samples(events, result, clusters=clusters)
    buf = io.BytesIO()
    plot.save(fig, buf, format=fmt)
    return buf.getvalue()


async def _plot(job_id: str, store, fmt: str) -> Response:
    h, status = await _job(store, job_id)
    kind = _kind(h)
    events = await _events(store, job_id, "point" if kind == "sweep" else "sample")
    # matplotlib is not async: draw off the event loop
    data = await anyio.to_thread.run_sync(render, kind, events, status.get("result"), _clusters(h), fmt)
    return Response(data, media_type=MEDIA[fmt])


PLOT_DOC = ("The job drawn by ``syncpin.plot``: a sweep's cluster and controller errors against eta or epsilon "
            "with the predicted thresholds as vertical lines (Fig. 3(d)/4(d)); a single run's errors against "
            "time. While the job runs, what has streamed so far.")


@router.get("/v1/simulations/{job_id}/plot.svg", response_class=Response, description=PLOT_DOC, responses={
    200: {"content": {"image/svg+xml": {}}, "description": "the figure as SVG"}, **NOT_FOUND})
async def get_simulation_plot_svg(job_id: OwnedJob, store: StoreDep):
    return await _plot(job_id, store, "svg")


@router.get("/v1/simulations/{job_id}/plot.png", response_class=Response, description=PLOT_DOC, responses={
    200: {"content": {"image/png": {}}, "description": "the figure as PNG"}, **NOT_FOUND})
async def get_simulation_plot_png(job_id: OwnedJob, store: StoreDep):
    return await _plot(job_id, store, "png")


def _clusters(h: dict):
    """The pattern's clusters when the request gave them (to draw only the non-trivial ones); else None."""
    try:
        pattern = json.loads(h.get("request") or "{}").get("pattern") or {}
    except ValueError:
        return None
    if pattern.get("kind") == "clusters":
        return pattern.get("clusters")
    return None

