"""``syncpin``: the command line of the SDK.

    syncpin analyze NETWORK [--pattern P] [--sigma-c X | --intervals LO:HI,...] [--epsilon E]
    syncpin verify NETWORK --sweep eta --from 0 --to 15 --num 31 [--epsilon 1] [--sigma-c 8.3] [--plot out.png] ...
    syncpin patterns NETWORK [--top 10] [--sigma-c X] [--epsilon E] [--cursor C] [--factor K]
                     [--exclude twins,leaves] [--min-cluster-size 3]
    syncpin design NETWORK --epsilon E --eta-max H [--sigma-c X] [--model lorenz --coupling 'x->y'] [--submit]
    syncpin msf --model lorenz --coupling 'x->y' [--from 0 --to 20 --num 41] [--plot msf.png]
    syncpin models

NETWORK is a file read by its extension: ``.mtx`` (Matrix Market), ``.graphml``, ``.gml`` (through
networkx), ``.json`` (a wire network, a request holding one, or a pandapower net saved by
``pandapower.to_json``; ``--grid-weight unit|susceptance``, ``--grid-injections``), anything else an edge list (``i j [w]`` per
line, 0-based ids, ``#`` comments). ``--parallel-edges``, ``--self-loops``, ``--weight-tolerance`` and
``--require-connected`` set the network's options. The service is ``--url``, else ``$SYNCPIN_URL``, else
http://127.0.0.1:8000; its API key, when it needs one, is ``$SYNCPIN_API_KEY`` (an environment variable
only, so that the key never shows in the process list). Patterns: ``orbits`` (default), ``equitable``,
clusters as ``"0|1,5|2,4|3"`` or JSON
``[[0],[1,5],[2,4],[3]]``, or a JSON pattern object. ``--one-based`` reads and prints node ids from 1 as the
paper does. Quote ``--coupling 'x->y'``: unquoted, the shell reads ``>`` as a redirection.

Output: node ids count from 0, and so do the cluster labels V0, V1, ... (cluster k of the wire's lists is
Vk); with ``--one-based`` both count from 1 (node k + 1, V(k + 1): the paper's numbering). Every number
has 4 significant digits (3 in the error columns), plain for 1e-3 <= |x| < 1e5 and scientific outside
(:func:`format_number`); "—" is a null, whose reason is printed below the table. Sweep points arrive as
the workers finish them; ``verify`` prints them (table and ``--json``) in the sweep's order. The errors are
time averages over the measuring window (``--t-measure``, after ``--t-transient``). The paper's errata and
reference numbers are in docs/paper-notes.md.
``design`` prints the fewest clusters to pin with their eta (``--submit`` also queues the verification sweep
and prints its job id); with no set within ``--eta-max`` it says why and exits 1.
Exit status: 0 success, 1 job failed/cancelled (or no design), 2 invalid input, 3 service unreachable or error.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from typing import Any, Sequence, TextIO

from . import __version__, errors, wire
from ._network import read_network
from ._requests import BARE_PATTERN_KINDS, linspace
from ._transport import RetryPolicy, default_url
from .client import Client
from .display import members_text, network_labels, shown_clusters, single_node_line
from .jobs import sorted_points

EXIT_OK, EXIT_JOB, EXIT_INPUT, EXIT_SERVICE = 0, 1, 2, 3


# ------------------------------------------------------------------------------------------ formatting

def format_number(x: float | None, digits: int = 4) -> str:
    """The one format of every number the CLI prints: ``digits`` significant digits, trailing zeros
    dropped, in plain notation for 1e-3 <= |x| < 1e5 and in scientific notation outside (1.03e-3 is
    "0.00103", 4.57e-4 is "4.57e-04"); a non-zero value never prints as "0". None (no finite value, see
    ``reasons``) is "—"."""
    if x is None:
        return "—"
    if x == 0:
        return "0"
    if not math.isfinite(x):
        return str(x)
    if 1e-3 <= abs(x) < 1e5:
        text = f"{x:.{max(0, digits - 1 - math.floor(math.log10(abs(x))))}f}"
        return text.rstrip("0").rstrip(".") if "." in text else text
    return f"{x:.{digits - 1}e}"


def _nodes(nodes: Sequence[int], base: int) -> str:
    return "{" + ", ".join(str(i + base) for i in nodes) + "}"


def cluster_label(k: int, base: int = 0) -> str:
    """The label of cluster ``k`` (its 0-based index on the wire): ``V<k + base>``, counted from the same base
    as the node ids printed beside it (0, or 1 with ``--one-based``, the paper's V1..Vm)."""
    return f"V{k + base}"


def _cluster_names(ids: Sequence[int], base: int) -> str:
    return ", ".join(cluster_label(k, base) for k in ids)


def _matrix(rows: Sequence[Sequence[float]], indent: str = "    ") -> str:
    cells = [[format_number(v) for v in row] for row in rows]
    width = max((len(c) for row in cells for c in row), default=1)
    return "\n".join(indent + "  ".join(c.rjust(width) for c in row) for row in cells)


def _interval(iv: Sequence[float | None] | None) -> str:
    if not iv:
        return "—"
    lo, hi = iv[0], iv[1] if len(iv) > 1 else None
    return f"({format_number(lo)}, {'+inf' if hi is None else format_number(hi)})"


def format_analysis(a: wire.Analysis, base: int = 0, full: bool = False, labels: Sequence[str] | None = None,
                    all_clusters: bool = False) -> str:
    """A human report of an analysis, in the paper's terms (Secs. II-III).

    Large results are summarised (single-node clusters counted, C printed only up to 12 clusters)
    unless ``full`` (``all_clusters``: every cluster listed, the rest summarised). ``labels`` (the network's
    node labels) are printed beside the node ids.
    """
    out = []
    sym = a.symmetry
    extra = ""
    if a.num_components is not None and a.num_components > 1:
        extra += f", {a.num_components} components"
    if a.num_weight_classes is not None:
        extra += f", {a.num_weight_classes} weight class{'es' if a.num_weight_classes != 1 else ''}"
    out.append(f"network: {a.num_nodes} nodes, {a.num_edges} links{extra}")
    out.append(f"symmetry: |Aut| = {sym.group_order} (log10 {sym.log10_group_order:.3f}), "
               f"{len(sym.generators)} generator(s), {len(sym.orbits)} orbit(s)")
    kind = f" ({a.pattern_kind})" if a.pattern_kind else ""
    trivial = sum(1 for cl in a.clusters if len(cl) == 1)
    out.append(f"pattern{kind}: {len(a.clusters)} clusters, {len(a.clusters) - trivial} non-trivial")
    summary = sym.summary
    if summary is not None:
        c = summary.clusters
        line = (f"by kind: non-trivial clusters {c.twins} twins, {c.leaves} leaves (hanging trees), {c.other} other; "
                f"{summary.num_single_node_clusters} single-node")
        if summary.factors is not None:
            f = summary.factors
            line += f"; factors {f.twins} twins, {f.leaves} leaves, {f.other} other"
        out.append(line)
    shown = 0
    for k, cl in enumerate(a.clusters):
        if len(cl) == 1 and not (full or all_clusters) and len(a.clusters) > 12:
            continue
        if shown >= 40 and not (full or all_clusters):
            out.append(f"    ... ({len(a.clusters) - trivial - shown} more non-trivial; --full lists all)")
            break
        shown += 1
        nodes = _nodes(cl, base) if labels is None else members_text(cl, labels, base, shown=len(cl) if full else 8)
        out.append(f"    {cluster_label(k, base)} = {nodes}" + ("   (trivial)" if len(cl) == 1 else ""))
    if trivial and not (full or all_clusters) and len(a.clusters) > 12:
        out.append(f"    and {trivial} single-node (trivial) clusters")
    m = len(a.clusters)
    if a.control_matrix is not None and (m <= 12 or full):
        out.append("control matrix C (eq. 2):")
        out.append(_matrix(a.control_matrix))
    else:
        out.append(f"control matrix C (eq. 2): {m} x {m}, {len(a.control_links)} directed links "
                   "(--json to print them)")
    out.append("transverse blocks of B (eigenvalues, descending):")
    if not a.transverse_blocks:
        out.append("    none (every cluster is a single node)")
    for k, b in enumerate(a.transverse_blocks):
        if k >= 40 and not full:
            out.append(f"    ... ({len(a.transverse_blocks) - k} more blocks)")
            break
        vals = b.eigenvalues if full or len(b.eigenvalues) <= 12 else b.eigenvalues[:12]
        more = "" if len(vals) == len(b.eigenvalues) else f", ... ({len(b.eigenvalues)} in all)"
        out.append(f"    {_cluster_names(b.clusters, base)}: " + ", ".join(format_number(v) for v in vals) + more)

    def spectrum(values: Sequence[float]) -> str:
        if full or len(values) <= 12:
            return ", ".join(format_number(v) for v in values)
        return ", ".join(format_number(v) for v in values[:12]) + f", ... ({len(values)} in all)"

    out.append("synchronous eigenvalues (D): " + spectrum(a.synchronous_eigenvalues))
    out.append("control eigenvalues (C):     " + spectrum(a.control_eigenvalues))
    stable = {True: "yes", False: "no", None: "—"}[a.structurally_stable]
    out.append(f"lambda_min = {format_number(a.lambda_min)}   |lambda_s2| = {format_number(a.lambda_s2)}   "
               f"structurally stable: {stable}")
    out.append(f"epsilon window without control: {_interval(a.epsilon_window)}")
    out.append(f"eta_induce (eq. 12) = {format_number(a.eta_induce)}   "
               f"eta_control (eq. 13) = {format_number(a.eta_control)}")
    if a.eta_induce_intervals:
        out.append("eta_induce intervals: " + ", ".join(_interval(iv) for iv in a.eta_induce_intervals))
    if a.eta_control_intervals:
        out.append("eta_control intervals: " + ", ".join(_interval(iv) for iv in a.eta_control_intervals))
    if a.block_thresholds:
        blocks = a.block_thresholds if full else a.block_thresholds[:20]
        out.append("per-block eta (eq. 29): " + "   ".join(
            f"{_cluster_names(b.clusters, base)}: {format_number(b.eta)}" for b in blocks)
            + ("" if len(blocks) == len(a.block_thresholds) else f"   ... ({len(a.block_thresholds)} blocks)"))
    for key, why in sorted(a.reasons.items()):
        out.append(f"    {key}: {why}")
    return "\n".join(out)


def format_points(points: Sequence[wire.PointEvent], parameter: str, clusters: Sequence[Sequence[int]] | None,
                  base: int = 0, all_clusters: bool = False) -> str:
    """The sweep as a table, one row per value in the order given: the cluster errors δx̂_l, controller
    errors δx̃_l and δx̂_net, each time-averaged over the measuring window. Only the non-trivial clusters
    have columns (a single-node cluster's error is 0), the others are counted in one line below, unless
    ``all_clusters``."""
    m = max((len(p.cluster_errors or []) for p in points), default=0)
    c = max((len(p.controller_errors or []) for p in points), default=0)
    cols = shown_clusters(clusters, m, all_clusters)
    ctrl = [k for k in shown_clusters(clusters, c, all_clusters) if k < c]
    head = ([parameter] + [f"dx^{cluster_label(k, base)}" for k in cols]
            + [f"dx~{cluster_label(k, base)}" for k in ctrl] + ["dx^net"])

    def pick(values, keep, width):
        values = values or [None] * width
        return [format_number(values[k] if k < len(values) else None, 3) for k in keep]

    # a diverged value has no errors (null on the wire): its row shows the missing marks
    rows = [[format_number(p.value)] + pick(p.cluster_errors, cols, m) + pick(p.controller_errors, ctrl, c)
            + [format_number(p.network_error, 3)] for p in points]
    widths = [max(len(h), *(len(r[k]) for r in rows)) if rows else len(h) for k, h in enumerate(head)]
    lines = ["  ".join(h.rjust(w) for h, w in zip(head, widths))]
    lines += ["  ".join(v.rjust(w) for v, w in zip(r, widths)) for r in rows]
    left = single_node_line(clusters, cols, "--all-clusters shows them")
    if left:
        lines.append(left)
    return "\n".join(lines)


def format_comparison(result: wire.SimulationResult, analysis: wire.Analysis | None, parameter: str,
                      base: int = 0) -> str:
    """Predicted (eqs. 12, 13, 29) against measured thresholds."""
    measured = result.measured or wire.Thresholds()
    predicted = result.predicted or wire.Thresholds()
    rows: list[tuple[str, float | None, float | None]] = []
    if parameter == "eta":
        p_ind = predicted.eta_induce if predicted.eta_induce is not None else (analysis.eta_induce if analysis else None)
        p_ctl = predicted.eta_control if predicted.eta_control is not None else (analysis.eta_control if analysis else None)
        rows.append(("eta_induce (eq. 12)", p_ind, measured.eta_induce))
        rows.append(("eta_control (eq. 13)", p_ctl, measured.eta_control))
        per_pred: dict[int, float | None] = {}
        if predicted.cluster_eta:
            per_pred = dict(enumerate(predicted.cluster_eta))
        elif analysis is not None:
            # Eq. (29) per transverse block; the clusters of one (intertwined) block lock together.
            for b in analysis.block_thresholds:
                for k in b.clusters:
                    per_pred[k] = b.eta
        for k, v in enumerate(measured.cluster_eta or []):
            if v is None and per_pred.get(k) is None:
                continue  # a single-node cluster has nothing to synchronize
            rows.append((f"cluster {cluster_label(k, base)} locks (eq. 29)", per_pred.get(k), v))
    else:
        pw = predicted.epsilon_window or (analysis.epsilon_window if analysis else None) or [None, None]
        mw = measured.epsilon_window or [None, None]
        rows.append(("epsilon_1 (pattern appears)", pw[0], mw[0]))
        rows.append(("epsilon_2 (global sync)", pw[1] if len(pw) > 1 else None, mw[1] if len(mw) > 1 else None))
        for k, v in enumerate(measured.cluster_epsilon or []):
            pc = (predicted.cluster_epsilon or [])
            if v is None and (k >= len(pc) or pc[k] is None):
                continue
            rows.append((f"cluster {cluster_label(k, base)} locks", pc[k] if k < len(pc) else None, v))
    width = max(len(r[0]) for r in rows)
    lines = [f"{'threshold'.ljust(width)}  {'predicted':>10}  {'measured':>10}"]
    for name, p, mv in rows:
        lines.append(f"{name.ljust(width)}  {format_number(p):>10}  {format_number(mv):>10}")
    for key, why in sorted({**predicted.reasons, **measured.reasons}.items()):
        lines.append(f"  {key}: {why}")
    return "\n".join(lines)


class ProgressBar:
    """A progress bar on stderr: redrawn in place on a terminal, a line per 10 % otherwise."""

    def __init__(self, stream: TextIO, total: int, label: str, enabled: bool = True) -> None:
        self.stream, self.total, self.label, self.enabled = stream, max(1, total), label, enabled
        self.tty = hasattr(stream, "isatty") and stream.isatty()
        self.start = time.monotonic()
        self.last_decile = -1
        self.fraction = 0.0
        self.done = 0
        self.note = ""
        self.prediction: float | None = None  # the trajectory prediction's share done, once it runs

    def update(self, fraction: float | None = None, done: int | None = None, note: str = "",
               prediction: float | None = None) -> None:
        if prediction is not None:  # the prediction's stage: after every point, a bar of its own
            self.prediction = max(self.prediction or 0.0, min(1.0, prediction))
            self.fraction, self.note = 1.0, "predicting"
        if fraction is not None:
            self.fraction = max(self.fraction, min(1.0, fraction))
        if done is not None:
            self.done = done
            self.fraction = max(self.fraction, done / self.total)
        if note:
            self.note = note
        self._draw()

    def _draw(self, final: bool = False) -> None:
        if not self.enabled:
            return
        width = 30
        shown = self.fraction if self.prediction is None else self.prediction
        filled = int(round(shown * width))
        bar = "#" * filled + "-" * (width - filled)
        what = (f"{self.done}/{self.total} points" if self.prediction is None
                else f"prediction (after {self.done}/{self.total} points)")
        line = (f"{self.label} [{bar}] {shown * 100:3.0f}%  {what}"
                f"  {self.note}  {time.monotonic() - self.start:.1f}s")
        if self.tty:
            self.stream.write("\r" + line.ljust(100))
            if final:
                self.stream.write("\n")
        else:
            decile = int(shown * 10) + (0 if self.prediction is None else 11)  # the prediction's own deciles
            if decile != self.last_decile or final:
                self.last_decile = decile
                self.stream.write(line + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled and (self.tty or self.last_decile not in (10, 21)):  # the last line not yet drawn
            self._draw(final=True)


# ---------------------------------------------------------------------------------------------- inputs

def parse_pattern(text: str | None, generators: str | None = None, base: int = 0) -> Any:
    """``orbits``, ``equitable``, ``"0|1,5|2,4|3"``, JSON clusters or a JSON pattern -> wire pattern."""
    if generators:
        gens = json.loads(generators)

        def shift(x: Any) -> Any:  # an image list's ids, or a cycle list's
            return [shift(v) for v in x] if isinstance(x, list) else int(x) - base
        return {"kind": "subgroup", "generators": [shift(g) for g in gens]}
    if text is None:
        return None
    t = text.strip()
    if t.lower() in BARE_PATTERN_KINDS:
        return {"kind": t.lower()}
    if t.startswith("{"):
        return json.loads(t)
    if t.startswith("["):
        clusters = json.loads(t)
    else:
        clusters = [[int(x) for x in part.replace(" ", ",").split(",") if x.strip()]
                    for part in t.replace(";", "|").split("|")]
    if any(not isinstance(c, list) or not c for c in clusters):
        raise errors.InvalidInput("pattern.clusters", f"cannot read clusters from {text!r}")
    return {"kind": "clusters", "clusters": [[int(i) - base for i in c] for c in clusters]}


def parse_stability(sigma_c: float | None, intervals: str | None) -> Any:
    if sigma_c is not None and intervals:
        raise errors.InvalidInput("stability", "give --sigma-c or --intervals, not both")
    if sigma_c is not None:
        return {"sigma_c": sigma_c}
    if intervals:
        out = []
        for part in intervals.split(","):
            lo, _, hi = part.partition(":")
            out.append([float(lo), None if hi.strip().lower() in ("", "inf", "+inf", "none") else float(hi)])
        return {"intervals": out}
    return None


def parse_model(name: str, params: Sequence[str] | None) -> dict[str, Any]:
    if name.strip().startswith("{"):
        return json.loads(name)
    out: dict[str, Any] = {"name": name}
    if params:
        values = {}
        for item in params:
            key, sep, value = item.partition("=")
            if not sep:
                raise errors.InvalidInput("model.params", f"expected name=value, got {item!r}")
            values[key.strip()] = float(value)
        out["params"] = values
    return out


def parse_coupling_arg(text: str) -> Any:
    t = text.strip()
    return json.loads(t) if t.startswith("[") else t


# -------------------------------------------------------------------------------------------- commands

def cmd_models(api: Client, args: argparse.Namespace, out: TextIO) -> int:
    models = api.models()
    if args.json:
        json.dump([m.model_dump(mode="json") for m in models], out, indent=2)
        out.write("\n")
        return EXIT_OK
    for m in models:
        params = ", ".join(f"{p.name}={format_number(p.default)}" for p in m.params)
        kind = "map" if m.discrete else "flow"
        out.write(f"{m.name:16s} {kind:4s} state ({', '.join(m.state)})  {params}\n")
    return EXIT_OK


def _analysis_args(args: argparse.Namespace) -> dict[str, Any]:
    base = 1 if args.one_based else 0
    network = read_network(args.network, parallel_edges=args.parallel_edges, self_loops=args.self_loops,
                           weight=args.weight, grid_weight=args.grid_weight, grid_injections=args.grid_injections)
    if args.require_connected:
        network = {**network, "require_connected": True}
    if args.weight_tolerance is not None:
        network = {**network, "weight_tolerance": args.weight_tolerance}
    return dict(
        network=network,
        pattern=parse_pattern(args.pattern, args.generators, base),
        stability=parse_stability(args.sigma_c, args.intervals),
        epsilon=args.epsilon,
    )


def cmd_analyze(api: Client, args: argparse.Namespace, out: TextIO) -> int:
    inputs = _analysis_args(args)
    a = api.analyze(**inputs)
    if args.json:
        out.write(a.model_dump_json(indent=2) + "\n")
    else:
        out.write(format_analysis(a, base=1 if args.one_based else 0, full=args.full,
                                  labels=network_labels(inputs["network"]), all_clusters=args.all_clusters) + "\n")
    return EXIT_OK


def _short(nodes: Sequence[int], base: int, shown: int = 8, labels: Sequence[str] | None = None) -> str:
    if labels is not None:
        return members_text(nodes, labels, base, shown=shown)
    if len(nodes) <= shown:
        return _nodes(nodes, base)
    return "{" + ", ".join(str(i + base) for i in nodes[:shown]) + f", ... ({len(nodes)} nodes)}}"


def format_patterns(page: wire.PatternsResponse, base: int = 0, labels: Sequence[str] | None = None) -> str:
    """One row per pattern, factor by factor, cheapest first (eta_induce, then controllers)."""
    lines = [f"|Aut| = {page.group_order}: {page.num_factors} factors (direct product, disjoint supports)"]
    for f in page.factors:
        count = f.num_patterns if f.num_patterns is not None else "?"
        more = "" if f.complete else ", incomplete"
        lines.append(f"\nfactor {f.index}: order {f.order} on {_short(f.support, base, labels=labels)}; "
                     f"{count} patterns ({f.enumeration}{more})")
        lines.append(f"  {'#':>3}  {'ctrl':>4}  {'eta_induce':>10}  {'eta_control':>11}  {'eps window':>18}  "
                     f"{'stable':>6}  clusters")
        for k, p in enumerate(f.patterns):
            stable = "-" if p.structurally_stable is None else ("yes" if p.structurally_stable else "no")
            clusters = " ".join(_short(c, base, labels=labels) for c in p.clusters)
            lines.append(f"  {k:>3}  {p.num_controllers:>4}  {format_number(p.eta_induce):>10}  "
                         f"{format_number(p.eta_control):>11}  "
                         f"{_interval(p.epsilon_window):>18}  {stable:>6}  {clusters}")
        if f.has_more:
            lines.append("  ...")
    if page.num_filtered:
        lines.append(f"\n{page.num_filtered} factors left out by the filter (--exclude, --min-cluster-size)")
    if page.next_cursor:
        lines.append(f"\nnext page: --cursor {page.next_cursor}")
    return "\n".join(lines)


def _kinds(values: Sequence[str] | None) -> list[str] | None:
    """``--exclude twins,leaves`` and ``--exclude twins --exclude leaves`` alike."""
    if not values:
        return None
    return [k.strip() for v in values for k in v.split(",") if k.strip()]


def cmd_patterns(api: Client, args: argparse.Namespace, out: TextIO) -> int:
    network = read_network(args.network)
    page = api.patterns(network, parse_stability(args.sigma_c, args.intervals), args.epsilon,
                        limit=args.top, cursor=args.cursor, factors=args.factor,
                        exclude=_kinds(args.exclude), min_cluster_size=args.min_cluster_size)
    if args.json:
        out.write(page.model_dump_json(indent=2) + "\n")
    else:
        out.write(format_patterns(page, base=1 if args.one_based else 0, labels=network_labels(network)) + "\n")
    return EXIT_OK


def cmd_msf(api: Client, args: argparse.Namespace, out: TextIO) -> int:
    r = api.msf(parse_model(args.model, args.param), parse_coupling_arg(args.coupling),
                sigma_range=[args.sigma_from, args.sigma_to], num_points=args.num,
                t_transient=args.t_transient, t_measure=args.t_measure)
    if args.plot:
        _save_plot(lambda plot: plot.msf(r), args.plot)
    if args.json:
        out.write(r.model_dump_json(indent=2) + "\n")
        return EXIT_OK
    out.write(f"{'sigma':>8}  {'Lambda':>10}  {'stderr':>8}\n")
    for s, e, se in zip(r.sigma, r.exponent, r.stderr):
        out.write(f"{format_number(s):>8}  {e:>10.4f}  {se:>8.4f}\n")
    out.write(f"sigma_c = {format_number(r.sigma_c)}   stable intervals: "
              + (", ".join(_interval(iv) for iv in r.stable_intervals) or "none") + "\n")
    for key, why in sorted(r.reasons.items()):
        out.write(f"    {key}: {why}\n")
    return EXIT_OK


def _save_plot(draw, path: str) -> None:
    """Draw with syncpin.plot (matplotlib: the ``plot`` extra) and write ``path`` (.png or .svg, by suffix)."""
    try:
        from syncpin import plot
    except ImportError as exc:  # pragma: no cover - syncpin.plot itself imports nothing optional
        raise errors.InvalidInput("plot", str(exc)) from None
    try:
        fig = draw(plot)
    except ImportError as exc:
        raise errors.InvalidInput("plot", str(exc)) from None
    plot.save(fig, path)


def cmd_verify(api: Client, args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    inputs = _analysis_args(args)
    if args.epsilon is None:
        if args.sweep == "eta":
            raise errors.InvalidInput("epsilon", "an eta sweep needs --epsilon (the coupling strength)")
        inputs["epsilon"] = 1.0  # overridden by the swept value; fixes the analysis' thresholds only
    values = linspace(args.sweep_from, args.sweep_to, args.num)
    analysis = api.analyze(**inputs)
    if not args.json:
        out.write(format_analysis(analysis, base=1 if args.one_based else 0, full=args.full,
                                  labels=network_labels(inputs["network"])) + "\n\n")
        out.flush()
    job = api.simulate(
        network=inputs["network"], pattern=inputs["pattern"], stability=inputs["stability"],
        model=parse_model(args.model, args.param), coupling=parse_coupling_arg(args.coupling),
        epsilon=inputs["epsilon"], control={"eta": 0.0} if args.sweep == "eta" else None,
        sweep={"parameter": args.sweep, "values": values}, t_transient=args.t_transient,
        t_measure=args.t_measure, dt=args.dt, seed=args.seed,
        predict_trajectory=False if args.no_predict_trajectory else None)
    bar = ProgressBar(err, len(values), f"verify {job.id[:12]}", enabled=not args.no_progress)
    points: list[wire.PointEvent] = []
    result: wire.SimulationResult | None = None
    final = "failed"
    message = None
    try:
        for ev in job.events(timeout=args.wait):
            if ev.type == "point":
                points.append(ev.data)
                bar.update(done=len(points), note=f"{args.sweep}={format_number(ev.data.value)}")
            elif ev.type == "progress" and ev.data.stage == "prediction":
                bar.update(prediction=ev.data.stage_fraction)
            elif ev.type == "progress":
                bar.update(fraction=ev.data.fraction)
            elif ev.type == "result":
                result = ev.data
            elif ev.type == "error":
                message = ev.data.message
            elif ev.type == "end":
                final = ev.data.status
    except KeyboardInterrupt:
        job.cancel()
        bar.close()
        err.write(f"syncpin: cancelled simulation {job.id}\n")
        return EXIT_JOB
    bar.close()
    if result is None and final == "succeeded":
        result = job.result()
    points = sorted_points(points)  # they arrive as the workers finish them; tables and JSON follow the sweep
    base = 1 if args.one_based else 0
    everything = args.all_clusters or args.full
    if args.json:
        json.dump({"analysis": analysis.model_dump(mode="json"), "job": job.id, "status": final,
                   "points": [p.model_dump(mode="json") for p in points],
                   "result": result.model_dump(mode="json") if result else None}, out, indent=2)
        out.write("\n")
    else:
        out.write(f"simulation {job.id}: {final}\n")
        if points:
            out.write(format_points(points, args.sweep, analysis.clusters, base, all_clusters=everything) + "\n\n")
        if result is not None:
            out.write("predicted vs measured:\n" + format_comparison(result, analysis, args.sweep, base) + "\n")
    if args.plot and points:
        _save_plot(lambda plot: plot.sweep(points, result, clusters=analysis.clusters,
                                           labels=network_labels(inputs["network"]), all_clusters=everything),
                   args.plot)
    if final != "succeeded":
        err.write(f"syncpin: simulation {job.id} {final}" + (f": {message}" if message else "") + "\n")
        return EXIT_JOB
    return EXIT_OK


def format_design(d: wire.ControlDesign, base: int = 0, labels: Sequence[Any] | None = None) -> str:
    """The fewest controllers as a few lines: the pinned clusters with their eta, exact or a bound, and the
    groups that needed them."""
    lines = []
    if d.pinned is None:
        return "no set of clusters within eta_max = " + format_number(d.eta_max) + ": " + d.reasons.get("pinned", "")
    kind = "exact (the minimum)" if d.exact else f"an upper bound (at least {d.lower_bound}): {d.reasons.get('exact')}"
    lines.append(f"{len(d.pinned)} of {d.num_clusters} clusters to pin at epsilon = {format_number(d.epsilon)}, "
                 f"eta <= {format_number(d.eta_max)}; {kind}")
    if not d.pinned:
        lines.append("the pattern is stable without control")
    else:
        lines.append(f"common eta {format_number(d.eta)} (every cluster pinned, eq. 12: "
                     f"{format_number(d.every_cluster_eta)}); {d.pinned_nodes} pinned nodes")
        lines.append("cluster   eta")
        for c, e in zip(d.pinned, d.etas or []):
            lines.append(f"{cluster_label(c, base):9s} {format_number(e)}")
    lines.append(f"{len(d.groups)} of {d.num_groups} groups of intertwined clusters unstable without control")
    return "\n".join(lines)


def cmd_design(api: Client, args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    inputs = _analysis_args(args)
    if args.epsilon is None:
        raise errors.InvalidInput("epsilon", "a control design needs --epsilon (the coupling strength)")
    design = api.control_design(network=inputs["network"], pattern=inputs["pattern"], stability=inputs["stability"],
                                model=parse_model(args.model, args.param), coupling=parse_coupling_arg(args.coupling),
                                epsilon=args.epsilon, eta_max=args.eta_max, t_transient=args.t_transient,
                                t_measure=args.t_measure)
    job = api.verify_design(design) if args.submit and design.verification is not None else None
    if args.json:
        json.dump({"design": design.model_dump(mode="json"), "job": job.id if job else None}, out, indent=2)
        out.write("\n")
    else:
        out.write(format_design(design, base=1 if args.one_based else 0) + "\n")
        if job is not None:
            out.write(f"verification sweep submitted: simulation {job.id}\n")
    return EXIT_OK if design.pinned is not None else EXIT_JOB


# ------------------------------------------------------------------------------------------------ main

def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="syncpin", description="Analyse, control and verify synchronous "
                                "patterns of networks with the syncpin service (Lin et al.).")
    p.add_argument("--version", action="version", version=f"syncpin {__version__}")
    p.add_argument("--url", default=None, help="service URL (default: $SYNCPIN_URL or http://127.0.0.1:8000)")
    p.add_argument("--timeout", type=float, default=300.0, help="seconds per request (default 300)")
    p.add_argument("--retries", type=int, default=4, help="retries on 429/503 and connection failures (default 4)")
    sub = p.add_subparsers(dest="command", required=True)

    def service_args(sp: argparse.ArgumentParser) -> None:
        # Also accepted after the command (`syncpin analyze net.edges --url ...`).
        sp.add_argument("--url", default=argparse.SUPPRESS, help="service URL")
        sp.add_argument("--timeout", type=float, default=argparse.SUPPRESS, help="seconds per request")
        sp.add_argument("--retries", type=int, default=argparse.SUPPRESS, help="retries on 429/503/connection failures")

    def network_args(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("network", help="network file, read by extension: .mtx (Matrix Market), .graphml, .gml, "
                                        ".json (wire network or pandapower net), else an edge list ('i j [w]', "
                                        "0-based, # comments)")
        sp.add_argument("--pattern", help="orbits (default) | equitable | '0|1,5|2,4|3' | JSON clusters/pattern")
        sp.add_argument("--generators", help="JSON list of permutations, each an image list or a list of cycles "
                                             "(as in an analysis's symmetry.generators): subgroup pattern")
        sp.add_argument("--require-connected", action="store_true", help="refuse a disconnected network")
        sp.add_argument("--parallel-edges", choices=["refuse", "sum", "max"], default="refuse",
                        help="several edges for one pair: refuse (default), sum (parallel lines) or max")
        sp.add_argument("--self-loops", choices=["refuse", "drop"], default="refuse",
                        help="self-loops: refuse (default) or drop (no effect on a Laplacian)")
        sp.add_argument("--weight-tolerance", type=float, default=None,
                        help="relative tolerance under which weights count as equal in the symmetry search")
        sp.add_argument("--weight", default="weight", help="edge attribute holding the weight (GraphML, GML)")
        sp.add_argument("--grid-weight", choices=["unit", "susceptance"], default="unit",
                        help="weight of a pandapower net's branches (default unit)")
        sp.add_argument("--grid-injections", action="store_true",
                        help="a pandapower net's bus classes and injections P as node attributes (symmetries "
                             "keep them apart)")
        sp.add_argument("--sigma-c", type=float, help="MSF threshold: Lambda(sigma) < 0 for sigma > sigma_c")
        sp.add_argument("--intervals", help="bounded MSF stable regions, e.g. '0.19:4.61' or '2:inf'")
        sp.add_argument("--epsilon", type=float, help="coupling strength epsilon")
        sp.add_argument("--one-based", action="store_true", help="node ids in --pattern and output from 1")
        sp.add_argument("--json", action="store_true", help="print JSON instead of a report")
        sp.add_argument("--full", action="store_true", help="print every cluster, C and spectrum in full")
        sp.add_argument("--all-clusters", action="store_true",
                        help="tables and plots cover every cluster, single-node ones included (default: the "
                             "non-trivial clusters, the rest counted in one line)")

    sp = sub.add_parser("models", help="list the built-in node models")
    sp.add_argument("--json", action="store_true")
    service_args(sp)

    sp = sub.add_parser("analyze", help="symmetry, clusters, control network and thresholds of a network")
    network_args(sp)
    service_args(sp)

    sp = sub.add_parser("patterns", help="each symmetry factor's patterns, cheapest to induce first")
    sp.add_argument("network", help="edge-list file ('i j [w]', 0-based, # comments) or JSON network")
    sp.add_argument("--top", type=int, default=10, help="patterns per factor on a page (default 10)")
    sp.add_argument("--cursor", help="the next page (printed at the end of a page)")
    sp.add_argument("--factor", type=int, action="append", help="only this factor (repeatable)")
    sp.add_argument("--exclude", action="append", metavar="KINDS",
                    help="leave out factors of these kinds: twins, leaves, other (comma-separated or repeated)")
    sp.add_argument("--min-cluster-size", type=int, help="leave out factors whose orbits are all smaller")
    sp.add_argument("--sigma-c", type=float, help="MSF threshold: Lambda(sigma) < 0 for sigma > sigma_c")
    sp.add_argument("--intervals", help="bounded MSF stable regions, e.g. '0.19:4.61' or '2:inf'")
    sp.add_argument("--epsilon", type=float, help="coupling strength epsilon")
    sp.add_argument("--one-based", action="store_true", help="node ids in the output from 1")
    sp.add_argument("--json", action="store_true", help="print JSON instead of a table")
    service_args(sp)

    sp = sub.add_parser("msf", help="master stability function of a node model (eq. 10)")
    sp.add_argument("--model", default="lorenz")
    sp.add_argument("--param", action="append", help="model parameter name=value (repeatable)")
    sp.add_argument("--coupling", default="x->y", help="'x->y' (x drives y) or a JSON matrix Gamma")
    sp.add_argument("--from", dest="sigma_from", type=float, default=0.0)
    sp.add_argument("--to", dest="sigma_to", type=float, default=20.0)
    sp.add_argument("--num", type=int, default=41)
    sp.add_argument("--t-transient", type=float)
    sp.add_argument("--t-measure", type=float)
    sp.add_argument("--json", action="store_true")
    sp.add_argument("--plot", metavar="FILE", help="also draw the result to FILE (.png or .svg; needs "
                    "matplotlib: pip install 'syncpin[plot]')")
    service_args(sp)

    sp = sub.add_parser("design", help="the fewest clusters to pin (with their eta) that make the pattern stable")
    network_args(sp)
    sp.add_argument("--eta-max", type=float, required=True, help="the largest pinning strength allowed")
    sp.add_argument("--model", default="lorenz", help="built-in model name or a JSON model")
    sp.add_argument("--param", action="append", help="model parameter name=value (repeatable)")
    sp.add_argument("--coupling", default="x->y", help="'x->y' (x drives y) or a JSON matrix Gamma")
    sp.add_argument("--t-transient", type=float, help="of the verification sweep")
    sp.add_argument("--t-measure", type=float, help="of the verification sweep")
    sp.add_argument("--submit", action="store_true", help="also submit the verification sweep as a job")
    service_args(sp)

    sp = sub.add_parser("verify", help="simulate a sweep and compare measured with predicted thresholds")
    network_args(sp)
    sp.add_argument("--sweep", choices=["eta", "epsilon"], default="eta")
    sp.add_argument("--from", dest="sweep_from", type=float, required=True)
    sp.add_argument("--to", dest="sweep_to", type=float, required=True)
    sp.add_argument("--num", type=int, required=True, help="number of sweep values (inclusive grid)")
    sp.add_argument("--model", default="lorenz", help="built-in model name or a JSON model")
    sp.add_argument("--param", action="append", help="model parameter name=value (repeatable)")
    sp.add_argument("--coupling", default="x->y", help="'x->y' (x drives y) or a JSON matrix Gamma")
    sp.add_argument("--t-transient", type=float)
    sp.add_argument("--t-measure", type=float)
    sp.add_argument("--dt", type=float)
    sp.add_argument("--seed", type=int)
    sp.add_argument("--wait", type=float, default=None, help="give up streaming after this many seconds")
    sp.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    sp.add_argument("--no-predict-trajectory", action="store_true",
                    help="an eta sweep without predicted.trajectory (its Lyapunov-exponent prediction, run after "
                    "the points and priced with them at submission)")
    sp.add_argument("--plot", metavar="FILE", help="also draw the result to FILE (.png or .svg; needs "
                    "matplotlib: pip install 'syncpin[plot]')")
    service_args(sp)
    return p


def main(argv: Sequence[str] | None = None, out: TextIO | None = None, err: TextIO | None = None) -> int:
    out = out or sys.stdout
    err = err or sys.stderr
    args = build_parser().parse_args(argv)
    url = args.url or default_url()
    try:
        with Client(url, timeout=args.timeout, retry=RetryPolicy(max_retries=max(0, args.retries))) as api:
            if args.command == "models":
                return cmd_models(api, args, out)
            if args.command == "analyze":
                return cmd_analyze(api, args, out)
            if args.command == "patterns":
                return cmd_patterns(api, args, out)
            if args.command == "msf":
                return cmd_msf(api, args, out)
            if args.command == "verify":
                return cmd_verify(api, args, out, err)
            if args.command == "design":
                return cmd_design(api, args, out, err)
    except BrokenPipeError:
        # The reader went away (`syncpin ... | head`): not an error of ours; silence the flush at exit.
        try:
            import os

            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError):
            pass
        return EXIT_OK
    except errors.FieldError as exc:
        where = f" [{exc.field}]" if getattr(exc, "field", None) else ""
        err.write(f"syncpin: invalid input{where}: {exc.message}\n")
        return EXIT_INPUT
    except (json.JSONDecodeError, ValueError) as exc:
        err.write(f"syncpin: invalid input: {exc}\n")
        return EXIT_INPUT
    except errors.JobError as exc:
        err.write(f"syncpin: {exc}\n")
        return EXIT_JOB
    except errors.SyncpinError as exc:
        err.write(f"syncpin: {exc}\n")
        return EXIT_SERVICE
    return EXIT_INPUT


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
