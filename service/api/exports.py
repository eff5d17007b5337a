"""A job's results as files: ``points.csv`` (sweeps), ``samples.csv`` (single runs), ``plot.svg`` and
``plot.png`` (drawn by the SDK's :mod:`syncpin.plot`, the one drawing code). They read the job's event
stream (the same events SSE sends) through the job store.

By default they cover the non-trivial clusters (a single-node cluster's error is 0: a grid has thousands),
named by the job's cluster digest (service.bridge.cluster_digest: its first nodes, with their labels when the
network has them); the header ``X-Syncpin-Left-Out`` says, in one line, what was left out. ``?all=true``
gives every cluster."""
from __future__ import annotations

import csv
import io
import json

from typing import Annotated

import anyio
from fastapi import APIRouter, Query
from fastapi.responses import Response
from syncpin.display import members_text, single_node_line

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


class Clusters:
    """A job's cluster digest (service.bridge.cluster_digest) read back: which clusters its outputs cover,
    how they are named, and the clusters (first members, padded to their size) the plots take."""

    def __init__(self, digest: dict | None, all_clusters: bool):
        self.known = digest is not None
        self.all = all_clusters or digest is None
        self.num = int(digest["num_clusters"]) if digest else 0
        self.rows = {int(r[0]): r for r in (digest or {}).get("nontrivial", [])}
        self.labelled = any(r[3] is not None for r in self.rows.values())

    def shown(self, width: int) -> list[int]:
        return list(range(width)) if self.all else [k for k in sorted(self.rows) if k < width]

    def name(self, k: int) -> str:
        """``cluster_error_<k>`` gets this suffix: the cluster's first nodes with their labels."""
        row = self.rows.get(k)
        if not self.labelled or row is None:
            return ""
        _, size, members, labels = row
        local = {i: lab for i, lab in zip(members, labels or [])}
        ids = list(members) + [-1] * (size - len(members))  # members_text counts the rest
        return " " + members_text(ids, _Lookup(local), shown=len(members))

    def clusters(self):
        """Clusters for syncpin.plot: non-trivial ones as their first members padded to their size, the
        others as one node; None when the job has no digest."""
        if not self.known:
            return None
        out = [[k] for k in range(self.num)]
        for k, (_, size, members, _) in self.rows.items():
            out[k] = list(members) + [members[-1]] * (size - len(members))
        return out

    def labels(self):
        if not self.labelled:
            return None
        return _Lookup({i: lab for r in self.rows.values() for i, lab in zip(r[2], r[3] or [])})

    def left_out(self, shown: list[int]) -> str | None:
        if self.all:
            return None
        return single_node_line([[0]] * self.num, shown, "?all=true gives every cluster")


class _Lookup(dict):
    """Labels of the digest's nodes, indexable by node id like a list (display.node_text)."""

    def __len__(self):
        return (max(self) + 1) if dict.__len__(self) else 0

    def __getitem__(self, i):
        return dict.get(self, i, "")


def points_csv(points: list[dict], clusters: Clusters | None = None) -> tuple[str, str | None]:
    """One row per sweep point, sorted by seed then value: value, seed, each shown cluster's error, each
    shown controller's error, the network error, diverged. Empty cells are nulls (a diverged run). Returns
    the CSV and the line saying what was left out (or None)."""
    clusters = clusters or Clusters(None, True)
    points = sorted(points, key=lambda p: (p.get("seed") or 0, p["value"]))
    m, c = _width(points, "cluster_errors"), _width(points, "controller_errors")
    cols, ctrl = clusters.shown(m), clusters.shown(c)
    header = (["value", "seed"] + [f"cluster_error_{k}{clusters.name(k)}" for k in cols]
              + [f"controller_error_{k}" for k in ctrl] + ["network_error", "diverged"])
    rows = [[p["value"], p.get("seed")] + _pick(p.get("cluster_errors"), cols) + _pick(p.get("controller_errors"), ctrl)
            + [p.get("network_error"), int(bool(p.get("diverged")))] for p in points]
    return _csv(header, rows), clusters.left_out(cols)


def samples_csv(samples: list[dict], clusters: Clusters | None = None) -> tuple[str, str | None]:
    """One row per sample of a single run: t, each shown cluster's error, each shown controller's error,
    network error (and the line saying what was left out, or None)."""
    clusters = clusters or Clusters(None, True)
    samples = sorted(samples, key=lambda s: s["t"])
    m, c = _width(samples, "cluster_errors"), _width(samples, "controller_errors")
    cols, ctrl = clusters.shown(m), clusters.shown(c)
    header = ["t"] + [f"cluster_error_{k}{clusters.name(k)}" for k in cols] \
        + [f"controller_error_{k}" for k in ctrl] + ["network_error"]
    rows = [[s["t"]] + _pick(s.get("cluster_errors"), cols) + _pick(s.get("controller_errors"), ctrl)
            + [s.get("network_error")] for s in samples]
    return _csv(header, rows), clusters.left_out(cols)


def _pick(values, keep: list[int]) -> list:
    values = list(values or [])
    return [values[k] if k < len(values) else None for k in keep]


def _digest(h: dict, all_clusters: bool) -> Clusters:
    try:
        digest = json.loads(h["clusters"]) if h.get("clusters") else None
    except ValueError:
        digest = None
    return Clusters(digest, all_clusters)


ALL = Annotated[bool, Query(alias="all", description="every cluster, single-node ones included (default: the "
                                                      "non-trivial clusters; X-Syncpin-Left-Out counts the rest)")]


async def _csv_file(job_id: str, store, kind: str, event: str, to_csv, all_clusters: bool) -> Response:
    """The job's ``event`` events as CSV by ``to_csv``; a 409 when the job is not of ``kind``."""
    h, _ = await _job(store, job_id)
    if _kind(h) != kind:
        what = {"sweep": "single run", "simulation": "sweep"}[kind]
        return Response(json.dumps({"detail": f"simulation {job_id} is a {what}, which has no {event}s"}),
                        status_code=409, media_type="application/json")
    text, left = to_csv(await _events(store, job_id, event), _digest(h, all_clusters))
    headers = {"content-disposition": f'attachment; filename="{job_id}-{event}s.csv"'}
    if left:
        headers["x-syncpin-left-out"] = left
    return Response(text, media_type="text/csv", headers=headers)


@router.get("/v1/simulations/{job_id}/points.csv", response_class=Response, responses={
    200: {"content": {"text/csv": {}}, "description": "one row per sweep point"}, **NOT_FOUND, **NOT_READY})
async def get_simulation_points_csv(job_id: OwnedJob, store: StoreDep, all_clusters: ALL = False):
    """The sweep's points as CSV: ``value, seed, cluster_error_<k>.., controller_error_<k>.., network_error,
    diverged``, sorted by seed then value (the points streamed so far, while the job runs). The errors are
    time averages over the measuring window, as in the ``point`` events. Columns for the non-trivial clusters
    ``k`` (their first nodes and labels beside, when the network has labels), unless ``all=true``."""
    return await _csv_file(job_id, store, "sweep", "point", points_csv, all_clusters)


@router.get("/v1/simulations/{job_id}/samples.csv", response_class=Response, responses={
    200: {"content": {"text/csv": {}}, "description": "one row per sample"}, **NOT_FOUND, **NOT_READY})
async def get_simulation_samples_csv(job_id: OwnedJob, store: StoreDep, all_clusters: ALL = False):
    """A single run's error time series as CSV: ``t, cluster_error_<k>.., controller_error_<k>..,
    network_error`` (the samples streamed so far, while the job runs); the non-trivial clusters unless
    ``all=true``."""
    return await _csv_file(job_id, store, "simulation", "sample", samples_csv, all_clusters)


MEDIA = {"svg": "image/svg+xml", "png": "image/png"}


def render(kind: str, events: list[dict], result: dict | None, clusters, fmt: str, labels=None,
           all_clusters: bool = False) -> bytes:
    from syncpin import plot

    draw = plot.sweep if kind == "sweep" else plot.samples
    fig = draw(events, result, clusters=clusters, labels=labels, all_clusters=all_clusters)
    buf = io.BytesIO()
    plot.save(fig, buf, format=fmt)
    return buf.getvalue()


async def _plot(job_id: str, store, fmt: str, all_clusters: bool) -> Response:
    h, status = await _job(store, job_id)
    kind = _kind(h)
    events = await _events(store, job_id, "point" if kind == "sweep" else "sample")
    digest = _digest(h, all_clusters)
    clusters = digest.clusters() if digest.known else _clusters(h)
    # matplotlib is not async: draw off the event loop
    data = await anyio.to_thread.run_sync(render, kind, events, status.get("result"), clusters, fmt,
                                          digest.labels(), all_clusters)
    return Response(data, media_type=MEDIA[fmt])


PLOT_DOC = ("The job drawn by ``syncpin.plot``: a sweep's cluster and controller errors against eta or epsilon "
            "with the predicted thresholds as vertical lines (Fig. 3(d)/4(d)); a single run's errors against "
            "time. While the job runs, what has streamed so far.")


@router.get("/v1/simulations/{job_id}/plot.svg", response_class=Response, description=PLOT_DOC, responses={
    200: {"content": {"image/svg+xml": {}}, "description": "the figure as SVG"}, **NOT_FOUND})
async def get_simulation_plot_svg(job_id: OwnedJob, store: StoreDep, all_clusters: ALL = False):
    return await _plot(job_id, store, "svg", all_clusters)


@router.get("/v1/simulations/{job_id}/plot.png", response_class=Response, description=PLOT_DOC, responses={
    200: {"content": {"image/png": {}}, "description": "the figure as PNG"}, **NOT_FOUND})
async def get_simulation_plot_png(job_id: OwnedJob, store: StoreDep, all_clusters: ALL = False):
    return await _plot(job_id, store, "png", all_clusters)


def _clusters(h: dict):
    """The pattern's clusters when the request gave them (to draw only the non-trivial ones); else None."""
    try:
        pattern = json.loads(h.get("request") or "{}").get("pattern") or {}
    except ValueError:
        return None
    if pattern.get("kind") == "clusters":
        return pattern.get("clusters")
    return None

