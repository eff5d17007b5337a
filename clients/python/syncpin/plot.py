"""Figures of sweeps, single runs and master stability functions (matplotlib: ``pip install syncpin[plot]``).

``sweep(points, result)`` draws the paper's Fig. 3(d)/4(d): the time-averaged cluster errors (solid) and
controller errors (dashed) of every non-trivial cluster against the swept eta or epsilon, on a log axis,
with the predicted thresholds (eqs. 12, 13, and eq. 29 per cluster) as vertical lines. ``samples(samples)``
draws a single run's errors against time; ``msf(result)`` the master stability function Λ(σ) (eq. 10) with
its stable intervals shaded. Each returns a ``matplotlib.figure.Figure`` (no pyplot state, so it is safe in
a server thread); ``save(fig, path_or_file, format)`` writes it. The service's ``/plot.svg`` and
``/plot.png`` routes draw with these same functions.

Inputs are the SDK's wire models or the plain dicts of the JSON they come from.

Big networks stay readable (:mod:`syncpin.display`): only the non-trivial clusters are drawn unless
``all_clusters=True`` (a single-node cluster's error is 0); the legend sits outside the axes, lists at most
``LEGEND_ENTRIES`` clusters and counts the rest; the predicted thresholds' labels never overlap: lines closer
than ``LABEL_GAP`` of the axis width share one label, and at most ``LINE_LABELS`` labels are printed
(eta_induce and eta_control first, then the lines shared by the most clusters).
"""
from __future__ import annotations

import math
from typing import Any, Iterable, Mapping, Sequence

from .display import members_text, shown_clusters, single_node_line

__all__ = ["sweep", "samples", "msf", "save", "LEGEND_ENTRIES", "LINE_LABELS"]

#: Most clusters named in a legend; the others are counted in its last entry.
LEGEND_ENTRIES = 12
#: Most labels of predicted-threshold lines on one figure.
LINE_LABELS = 6
#: Lines closer than this fraction of the axis width share one label (a label is ~10 px wide, rotated).
LABEL_GAP = 0.035

#: One colour per cluster, cycled (the web app uses the same list: service/web/app.js CLUSTER_COLOURS).
CLUSTER_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
                   "#bcbd22", "#7f7f7f")
#: Errors below this are drawn at it: a locked cluster's error is often exactly 0, which a log axis cannot show.
FLOOR = 1e-12


def _figure(width: float = 7.0, height: float = 4.2):
    try:
        from matplotlib.figure import Figure
    except ImportError as exc:  # pragma: no cover - the message is the point
        raise ImportError("syncpin.plot needs matplotlib: pip install 'syncpin[plot]'") from exc
    fig = Figure(figsize=(width, height), layout="constrained")
    return fig, fig.add_subplot()


def _get(obj: Any, name: str, default: Any = None) -> Any:
    if obj is None:
        return default
    if isinstance(obj, Mapping):
        return obj.get(name, default)
    return getattr(obj, name, default)


def _floor(v: Any) -> float:
    if v is None or not isinstance(v, (int, float)) or math.isnan(v):
        return math.nan
    return max(float(v), FLOOR)


def _cluster_name(k: int, clusters, labels) -> str:
    if labels and clusters is not None and k < len(clusters):
        return f"cluster {k} {members_text(clusters[k], labels, shown=2)}"
    return f"cluster {k}"


def _legend(fig, ax, clusters, shown: Sequence[int]) -> None:
    """The legend outside the axes (right), at most LEGEND_ENTRIES clusters (their two lines each) and a
    last entry counting the clusters not named, and the single-node clusters left out."""
    handles, names = ax.get_legend_handles_labels()
    if not handles:
        return
    from matplotlib.lines import Line2D

    named = [k for k in shown][:LEGEND_ENTRIES]
    keep = [(h, n) for h, n in zip(handles, names)
            if not n.startswith(("cluster ", "controller ")) or int(n.split()[1]) in named]
    extra = []
    if len(shown) > LEGEND_ENTRIES:
        extra.append(f"+{len(shown) - LEGEND_ENTRIES} more clusters drawn")
    if single_node_line(clusters, shown):
        left = len(clusters) - len(shown)
        extra.append(f"{left} single-node cluster{'s' if left != 1 else ''} not drawn")
    blank = [Line2D([], [], lw=0) for _ in extra]
    hs, ns = [h for h, _ in keep] + blank, [n for _, n in keep] + extra
    fig.legend(hs, ns, loc="outside right upper", fontsize=7, ncols=1 if len(hs) <= 26 else 2)


def _line_labels(ax, lines: list[tuple[float, str, str]]) -> None:
    """Label the predicted lines without overlaps (module docstring): group the lines closer than LABEL_GAP
    of the axis width, name each group once, print at most LINE_LABELS groups."""
    if not lines:
        return
    lo, hi = ax.get_xlim()
    span = (hi - lo) or 1.0
    ordered = sorted(lines, key=lambda t: t[0])
    groups: list[list] = []
    for line in ordered:
        if groups and (line[0] - groups[-1][0][0]) / span < LABEL_GAP:
            groups[-1].append(line)
        else:
            groups.append([line])

    def rank(g):  # eta_induce / eta_control first, then the groups of most lines
        main = any(not t[1].startswith("η cluster") for t in g)
        return (not main, -len(g), g[0][0])

    chosen = sorted(groups, key=rank)[:LINE_LABELS]
    placed: list[float] = []
    for g in sorted(chosen, key=lambda g: g[0][0]):
        x = g[0][0]
        if any(abs(x - p) / span < LABEL_GAP for p in placed):
            continue
        placed.append(x)
        main = [t for t in g if not t[1].startswith("η cluster")]
        head = main[0] if main else g[0]
        text = head[1] if len(g) == 1 else f"{head[1]} (+{len(g) - 1})"
        ax.annotate(text, (x, 1), xycoords=("data", "axes fraction"), rotation=90, va="top", ha="right",
                    fontsize=8, color=head[2], annotation_clip=False)


def sweep(points: Iterable[Any], result: Any = None, *, clusters: Sequence[Sequence[int]] | None = None,
          parameter: str | None = None, title: str | None = None, labels: Sequence[str] | None = None,
          all_clusters: bool = False):
    """Fig. 3(d)/4(d): cluster errors (solid) and controller errors (dashed) per non-trivial cluster
    against the swept value, with predicted thresholds as vertical lines.

    ``points``: the sweep's ``point`` events (any order: they are sorted by value; with several seeds the
    seeds are averaged per value), or the whole output of ``syncpin verify --json`` (a dict with ``points``,
    ``result`` and ``analysis``, whose clusters are then used). ``result``: the ``SimulationResult`` (for
    ``parameter`` and the ``predicted`` lines), optional. ``clusters``: the pattern's clusters, to draw only
    non-trivial ones (trivial clusters have no cluster error) unless ``all_clusters``; ``labels``: the
    network's node labels, named in the legend beside the node ids."""
    if isinstance(points, Mapping) and "points" in points:
        result = result if result is not None else points.get("result")
        clusters = clusters if clusters is not None else _get(points.get("analysis"), "clusters")
        points = points["points"]
    pts = sorted(points, key=lambda p: _get(p, "value"))
    parameter = parameter or _get(result, "parameter") or "eta"
    fig, ax = _figure()
    by_value: dict[float, list[Any]] = {}
    for p in pts:
        by_value.setdefault(float(_get(p, "value")), []).append(p)
    xs = sorted(by_value)
    width = max((len(_get(p, "cluster_errors") or []) for p in pts), default=0)

    def mean_of(name: str, k: int) -> list[float]:
        out = []
        for x in xs:
            vals = [_floor((_get(p, name) or [None] * width)[k]) for p in by_value[x]
                    if k < len(_get(p, name) or [])]
            vals = [v for v in vals if not math.isnan(v)]
            out.append(sum(vals) / len(vals) if vals else math.nan)
        return out

    shown = shown_clusters(clusters, width, all_clusters)
    drawn = []
    for n, k in enumerate(shown):
        colour = CLUSTER_COLOURS[n % len(CLUSTER_COLOURS)]
        ys = mean_of("cluster_errors", k)
        if clusters is None and not all_clusters and all(math.isnan(v) or v <= FLOOR for v in ys):
            continue  # a trivial cluster (one node): its error is 0 throughout
        drawn.append(k)
        ax.plot(xs, ys, "-o", ms=3, color=colour, label=_cluster_name(k, clusters, labels))
        ctrl = mean_of("controller_errors", k)
        if any(not math.isnan(v) for v in ctrl):
            ax.plot(xs, ctrl, "--", color=colour, alpha=0.7, label=f"controller {k}")
    diverged = [x for x in xs if all(_get(p, "diverged") for p in by_value[x])]
    for x in diverged:
        ax.axvline(x, color="#999999", lw=0.6, ls=":")
    lines = predicted_lines(result, parameter, clusters=None if all_clusters else clusters)
    for x, label, colour in lines:
        ax.axvline(x, color=colour, lw=1.2 if not label.startswith("η cluster") else 0.6, ls="-.")
    if xs:
        ax.set_yscale("log")
    _line_labels(ax, lines)
    ax.set_xlabel("η (pinning strength)" if parameter == "eta" else "ε (coupling strength)")
    ax.set_ylabel("time-averaged error")
    ax.set_title(title or f"verification sweep over {parameter}")
    _legend(fig, ax, clusters, drawn if clusters is None else shown)
    return fig


def predicted_lines(result: Any, parameter: str, clusters: Sequence[Sequence[int]] | None = None
                    ) -> list[tuple[float, str, str]]:
    """The vertical lines of a sweep figure: (x, label, colour) for eta_induce, eta_control and each
    cluster's eq. (29) eta (eta sweeps; with ``clusters``, the non-trivial ones only), or the epsilon
    window's ends (epsilon sweeps)."""
    pred = _get(result, "predicted")
    if pred is None:
        return []
    out: list[tuple[float, str, str]] = []
    if parameter == "eta":
        for name, colour in (("eta_induce", "#000000"), ("eta_control", "#555555")):
            v = _get(pred, name)
            if v is not None:
                out.append((float(v), f"{name} {v:.4g}", colour))
        for k, v in enumerate(_get(pred, "cluster_eta") or []):
            if clusters is not None and k < len(clusters) and len(clusters[k]) < 2:
                continue
            if v is not None:
                out.append((float(v), f"η cluster {k} {v:.4g}", CLUSTER_COLOURS[k % len(CLUSTER_COLOURS)]))
    else:
        window = _get(pred, "epsilon_window") or []
        for name, v in zip(("ε1", "ε2"), window):
            if v is not None:
                out.append((float(v), f"{name} {v:.4g}", "#000000"))
    return out


def samples(samples: Iterable[Any], result: Any = None, *, clusters: Sequence[Sequence[int]] | None = None,
            title: str | None = None, labels: Sequence[str] | None = None, all_clusters: bool = False):
    """A single run: cluster errors (solid), controller errors (dashed) and the network error (grey)
    against time, on a log axis (the non-trivial clusters unless ``all_clusters``, as :func:`sweep`)."""
    ss = sorted(samples, key=lambda s: _get(s, "t"))
    fig, ax = _figure()
    ts = [float(_get(s, "t")) for s in ss]
    width = max((len(_get(s, "cluster_errors") or []) for s in ss), default=0)
    shown = shown_clusters(clusters, width, all_clusters)
    for n, k in enumerate(shown):
        colour = CLUSTER_COLOURS[n % len(CLUSTER_COLOURS)]
        ax.plot(ts, [_floor((_get(s, "cluster_errors") or [])[k]) for s in ss], "-", color=colour,
                label=_cluster_name(k, clusters, labels))
        ctrl = [_floor(c[k]) if k < len(c) else math.nan for c in (_get(s, "controller_errors") or [] for s in ss)]
        if any(not math.isnan(v) for v in ctrl):
            ax.plot(ts, ctrl, "--", color=colour, alpha=0.7, label=f"controller {k}")
    net = [_floor(_get(s, "network_error")) for s in ss]
    if any(not math.isnan(v) for v in net):
        ax.plot(ts, net, "-", color="#999999", lw=0.8, label="network")
    if ts:
        ax.set_yscale("log")
    ax.set_xlabel("t")
    ax.set_ylabel("error")
    ax.set_title(title or "single run")
    _legend(fig, ax, clusters, shown)
    return fig


def msf(result: Any, *, title: str | None = None):
    """Λ(σ) of eq. (10) with ±stderr, the zero line, the stable intervals shaded and σ_c marked."""
    sigma = [float(x) for x in _get(result, "sigma") or []]
    lam = [float(x) for x in _get(result, "exponent") or []]
    err = [float(x) for x in _get(result, "stderr") or [0.0] * len(sigma)]
    fig, ax = _figure()
    hi_sigma = max(sigma) if sigma else 1.0
    for lo, hi in _get(result, "stable_intervals") or []:
        ax.axvspan(lo, hi if hi is not None else hi_sigma, color="#2ca02c", alpha=0.15, lw=0)
    ax.fill_between(sigma, [a - e for a, e in zip(lam, err)], [a + e for a, e in zip(lam, err)],
                    color="#1f77b4", alpha=0.25, lw=0)
    ax.plot(sigma, lam, "-o", ms=3, color="#1f77b4", label="Λ(σ)")
    ax.axhline(0.0, color="#000000", lw=0.8)
    sc = _get(result, "sigma_c")
    if sc is not None:
        ax.axvline(sc, color="#d62728", ls="-.", lw=1.2)
        ax.annotate(f"σ_c {sc:.4g}", (sc, 1), xycoords=("data", "axes fraction"), rotation=90, va="top",
                    ha="right", fontsize=8, color="#d62728")
    ax.set_xlabel("σ")
    ax.set_ylabel("largest transverse Lyapunov exponent Λ")
    ax.set_title(title or "master stability function (stable intervals shaded)")
    return fig


def save(fig, target: Any, format: str | None = None, dpi: int = 120) -> None:
    """Write ``fig`` to a path or binary file; ``format`` 'png' or 'svg' (default: from the path)."""
    fig.savefig(target, format=format, dpi=dpi, metadata={"Date": None} if (format or str(target)).endswith("svg")
                else None)
