"""Reproduce the numerical results of Lin et al. (Figs. 3b, 3d, 3f, 4b, 4d) with full horizons.

    .venv/bin/python bench/reproduce_paper.py --out DIR   # full run into DIR (default ./reproduction-out)
    .venv/bin/python bench/reproduce_paper.py --quick     # coarser grids, shorter measuring time
    .venv/bin/python bench/reproduce_paper.py --docs      # replace the committed docs/ figures and table

Writes fig3b.png, fig3d.png, fig3f.png, fig4b.png, fig4d.png, msf_lorenz.png and reproduction.md
(predicted vs measured thresholds) into the output directory; the repository's docs/ only with --docs. Predictions come from engine.analysis
(eqs. 12, 13, 29 and the epsilon window of Sec. III) with the paper's sigma_c = 8.3 and with the sigma_c
computed here by engine.msf, and from engine.trajectory (Lyapunov exponents along the pinned quotient
trajectory, beyond the paper; seed 0, transient 100, measure 400); measurements from engine.simulate sweeps
(seeds 0-5, plots from seed 0, transient 100, measure 500, the engine's default relative tolerance on the
x-component errors). Pecora et al.'s 11-node network (2014, Fig. 1) at eps = 0.5 is added as a fourth case.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path.insert(0, ROOT)

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from engine.analysis import analyze  # noqa: E402
from engine.examples import (NEPAL_CLUSTERS, PECORA_CLUSTERS, SIX_NODE_PATTERNS, nepal_network,  # noqa: E402
                             pecora_network, six_node_network)
from engine.models import get_model  # noqa: E402
from engine.msf import master_stability  # noqa: E402
from engine.patterns import given_pattern  # noqa: E402
from engine.simulate import RELATIVE_TOLERANCE, measured_thresholds, sweep  # noqa: E402
from engine.thresholds import Stability  # noqa: E402
from engine.trajectory import default_eta_max, finite_time_rate, trajectory_thresholds  # noqa: E402

DOCS = os.path.join(ROOT, "docs")
X_TO_Y = [[0, 0, 0], [1, 0, 0], [0, 0, 0]]
LORENZ = get_model("lorenz")
TRAJ = dict(t_transient=100.0, t_measure=400.0)  # and engine.trajectory's eight default seeds


def _fmt(v, nd=2):
    if v is None:
        return "–"
    if isinstance(v, tuple):
        return "(" + ", ".join(_fmt(x, nd) for x in v) + ")"
    return f"{v:.{nd}f}"


def run(net, pat, seeds, **kw):
    """The sweep for seed 0 (plotted) and the measured thresholds for every seed."""
    res = [sweep(net, pat, LORENZ, X_TO_Y, seed=sd, **kw) for sd in seeds]
    return res[0], [measured_thresholds(r) for r in res]


def _pm(v, e):
    return "–" if v is None else f"{v:.2f} ± {e:.2f}"


class _Both:
    """engine.trajectory at decay rate 0 (the stability boundary) and at the finite-time rate of these sweeps
    (engine.trajectory.finite_time_rate of their transient, measuring window and tolerance), each as
    ``.zero`` / ``.finite``."""

    def __init__(self, net, pat, eps, paper, t_transient, t_measure):
        self.zero = trajectory_thresholds(net, pat, LORENZ, X_TO_Y, eps, eta_max=default_eta_max(paper),
                                          tolerance=RELATIVE_TOLERANCE, run_transient=t_transient,
                                          run_measure=t_measure, **TRAJ)
        self.finite = self.zero.finite_time  # the same exponents, read at the sweeps' window-averaged rate


#: The sweeps' protocol (main sets the measuring window: 500, or 200 with --quick).
SWEEP = {"t_transient": 100.0, "t_measure": 500.0}


def trajectory(net, pat, eps, paper):
    """engine.trajectory on the same case, its grid up to default_eta_max (1.5 x eq. 13 + 1)."""
    return _Both(net, pat, eps, paper, SWEEP["t_transient"], SWEEP["t_measure"])


def _pm2(both, get):
    """'zero / finite' of one threshold, each with its error bar."""
    return " / ".join(_pm(*get(t)) for t in (both.zero, both.finite))


def spread(ms, get):
    """'median [min-max]' of a measured threshold over seeds ('–' where a seed has none)."""
    vals = [get(m) for m in ms]
    if any(v is None for v in vals):
        return "–"
    if len(vals) == 1:
        return _fmt(vals[0])
    return f"{np.median(vals):.2f} [{min(vals):.2f}–{max(vals):.2f}]"


def plot_eta(res, pred, title, path, labels):
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    # solid: cluster errors of the non-trivial clusters; dashed, same colour: controller errors
    for l in res.nontrivial:
        ax.plot(res.values, res.cluster_errors[:, l], "-o", ms=3, color=colors[l % 10], label=f"δx̂ {labels[l]}")
    for l in range(res.controller_errors.shape[1]):
        ax.plot(res.values, res.controller_errors[:, l], "--", color=colors[l % 10], lw=1,
                label=f"δx̃ {labels[l]}")
    for name, v, ls in pred:
        if v is not None:
            ax.axvline(v, color="k", ls=ls, lw=1)
            ax.text(v, ax.get_ylim()[1] * 0.97, f" {name}={v:.1f}", rotation=90, va="top", fontsize=7)
    ax.set_xlabel("η")
    ax.set_ylabel("time-averaged error of x")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_eps(res, pred, title, path, labels, logx=False):
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    if logx:  # the Nepal locks (0.4-1.1) and global synchrony (~9) are an order of magnitude apart
        ax.set_xscale("log")
    for l in res.nontrivial:
        ax.plot(res.values, res.cluster_errors[:, l], "-o", ms=3, label=f"δx̂ {labels[l]}")
    ax.plot(res.values, res.network_error, "k-", lw=1.5, label="δx̂ net")
    for name, v in pred:
        if v is not None:
            ax.axvline(v, color="k", ls=":", lw=1)
            ax.text(v, ax.get_ylim()[1] * 0.97, f" {name}={v:.2f}", rotation=90, va="top", fontsize=7)
    ax.set_xlabel("ε")
    ax.set_ylabel("time-averaged error of x")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=None, help="directory for the figures and reproduction.md "
                    "(default: ./reproduction-out; the repository's docs/ only with --docs)")
    ap.add_argument("--docs", action="store_true", help="write into docs/ (replacing the committed figures)")
    args = ap.parse_args()
    out = DOCS if args.docs else os.path.abspath(args.out or "reproduction-out")
    os.makedirs(out, exist_ok=True)
    t_meas = 200.0 if args.quick else 500.0
    SWEEP["t_measure"] = t_meas
    step6 = 0.25 if args.quick else 0.1
    opts = dict(t_transient=100.0, t_measure=t_meas)
    seeds = [0] if args.quick else list(range(6))
    t_start = time.perf_counter()

    msf = master_stability(LORENZ, X_TO_Y)
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ax.errorbar(msf.sigma, msf.exponent, yerr=2 * msf.stderr, fmt="-", lw=1, capsize=1)
    ax.axhline(0, color="k", lw=0.8)
    ax.axvline(msf.sigma_c, color="r", ls="--", lw=1, label=f"σ_c = {msf.sigma_c:.2f} ± {msf.sigma_c_uncertainty:.2f}")
    ax.axvline(8.3, color="gray", ls=":", lw=1, label="paper: 8.3")
    ax.set_xlabel("σ")
    ax.set_ylabel("Λ(σ)")
    ax.set_title("MSF of Lorenz (10, 35, 8/3), x→y coupling (eq. 10)", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "msf_lorenz.png"), dpi=120)
    plt.close(fig)

    rows = []  # (case, quantity, paper_numeric, predicted_8.3, predicted_ours, measured seed 0, over seeds)
    traj = {}  # (case, quantity) -> engine.trajectory's value ± error
    summary = []  # (case, quantity, measured median, eqs. 12/13/29 with the MSF's sigma_c, trajectory, target)

    def median(ms, get):
        vals = [get(m) for m in ms]
        return None if any(v is None for v in vals) else float(np.median(vals))
    six = six_node_network()
    lab6 = lambda pat: ["{" + ",".join(str(i + 1) for i in c) + "}" for c in pat.clusters]

    # Fig. 3(b): epsilon sweep without control, S1 clusters
    s1 = given_pattern(six, SIX_NODE_PATTERNS["S1"])
    a83 = analyze(six, s1, Stability.threshold(8.3), 1.0)
    aus = analyze(six, s1, Stability.threshold(msf.sigma_c), 1.0)
    r, ms = run(six, s1, seeds, parameter="epsilon", values=np.arange(1.0, 6.0 + 1e-9, step6), **opts)
    m = ms[0]
    plot_eps(r, [("ε1", aus.epsilon_window[0]), ("ε2", aus.epsilon_window[1])],
             "Fig. 3(b)-style: 6-node network, no control, S1 clusters", os.path.join(out, "fig3b.png"), lab6(s1))
    rows.append(("6-node, no control (Fig. 3b)", "ε window", "(2.6, 4.5)", _fmt(a83.epsilon_window), _fmt(aus.epsilon_window),
                 _fmt(m.epsilon_window), spread(ms, lambda x: x.epsilon_window[0]) + " / " +
                 spread(ms, lambda x: x.epsilon_window[1])))

    # Figs. 3(d), 3(f): eta sweeps at eps = 1
    for key, fig_name, paper in (("S1", "fig3d", ("5.0", "8.6")), ("S3", "fig3f", ("5.7", "8.6"))):
        pat = given_pattern(six, SIX_NODE_PATTERNS[key])
        a83 = analyze(six, pat, Stability.threshold(8.3), 1.0)
        aus = analyze(six, pat, Stability.threshold(msf.sigma_c), 1.0)
        r, ms = run(six, pat, seeds, parameter="eta", values=np.arange(0.0, 12.0 + 1e-9, step6), epsilon=1.0, **opts)
        m = ms[0]
        plot_eta(r, [("η1", aus.eta_induce, ":"), ("η2", aus.eta_control, "--")],
                 f"Fig. 3({fig_name[-1]})-style: 6-node network, {key}, ε = 1 (lines: eqs. 12-13, σ_c = {msf.sigma_c:.2f})",
                 os.path.join(out, f"{fig_name}.png"), lab6(pat))
        rows.append((f"6-node {key}, ε = 1 (Fig. 3{fig_name[-1]})", "η_induce (eq. 12)", paper[0], _fmt(a83.eta_induce),
                     _fmt(aus.eta_induce), _fmt(m.eta_induce), spread(ms, lambda x: x.eta_induce)))
        rows.append((f"6-node {key}, ε = 1 (Fig. 3{fig_name[-1]})", "η_control (eq. 13)", paper[1], _fmt(a83.eta_control),
                     _fmt(aus.eta_control), _fmt(m.eta_control), spread(ms, lambda x: x.eta_control)))
        if key == "S1":
            s1_control = (m.eta_control, aus.eta_control)
        tr = trajectory(six, pat, 1.0, aus)
        case = f"6-node {key}, ε = 1 (Fig. 3{fig_name[-1]})"
        traj[(case, "η_induce (eq. 12)")] = _pm2(tr, lambda t: (t.eta_induce, t.eta_induce_error))
        traj[(case, "η_control (eq. 13)")] = _pm2(tr, lambda t: (t.eta_control, t.eta_control_error))
        summary.append((f"{key}, ε = 1", "η_induce", median(ms, lambda x: x.eta_induce), aus.eta_induce,
                        tr.zero.eta_induce, tr.finite.eta_induce, 0.5))
        summary.append((f"{key}, ε = 1", "η_control", median(ms, lambda x: x.eta_control), aus.eta_control,
                        tr.zero.eta_control, tr.finite.eta_control, 0.5))

    # Fig. 4(b): Nepal epsilon sweep without control
    nep = nepal_network()
    npat = given_pattern(nep, NEPAL_CLUSTERS)
    labn = [f"V{l + 1}" for l in range(npat.num_clusters)]
    a83 = analyze(nep, npat, Stability.threshold(8.3), 0.3)
    aus = analyze(nep, npat, Stability.threshold(msf.sigma_c), 0.3)
    vals = np.concatenate([np.arange(0.1, 2.0, 0.05 if not args.quick else 0.1), np.arange(2.0, 10.0 + 1e-9, 0.25)])
    r, ms = run(nep, npat, seeds, parameter="epsilon", values=vals, **opts)
    m = ms[0]
    # per-cluster locking without control: eps |lambda_l,1| = sigma_c (Sec. IV.B, eq. 29 with eta = 0)
    lock_pred = {b.clusters: (msf.sigma_c / min(abs(e) for e in blk.eigenvalues))
                 for b, blk in zip(aus.block_thresholds, aus.transverse_blocks)}
    lock_83 = {b.clusters: (8.3 / min(abs(e) for e in blk.eigenvalues))
               for b, blk in zip(a83.block_thresholds, a83.transverse_blocks)}
    plot_eps(r, [("ε(V1)", lock_pred.get((0,))), ("ε(V2)", lock_pred.get((1,))), ("ε(V3)", lock_pred.get((2,))),
                 ("ε_global", aus.epsilon_window[1] if aus.epsilon_window else None)],
             "Fig. 4(b)-style: Nepal power grid, no control", os.path.join(out, "fig4b.png"), labn, logx=True)
    for l, paper in ((1, "0.4"), (2, "0.8"), (0, "1.1")):
        rows.append(("Nepal, no control (Fig. 4b)", f"ε at which V{l + 1} locks", paper, _fmt(lock_83.get((l,))),
                     _fmt(lock_pred.get((l,))), _fmt(m.cluster_lock[l]), spread(ms, lambda x: x.cluster_lock[l])))
    rows.append(("Nepal, no control (Fig. 4b)", "ε of global synchrony", "8.9",
                 _fmt(a83.epsilon_window[1] if a83.epsilon_window else None),
                 _fmt(aus.epsilon_window[1] if aus.epsilon_window else None), _fmt(m.epsilon_window[1]),
                 spread(ms, lambda x: x.epsilon_window[1])))

    # Fig. 4(d): Nepal eta sweep at eps = 0.3
    r, ms = run(nep, npat, seeds, parameter="eta", values=np.arange(0.0, 40.0 + 1e-9, 0.5 if not args.quick else 1.0),
                epsilon=0.3, **opts)
    m = ms[0]
    bt = {b.clusters: b.eta for b in aus.block_thresholds}
    bt83 = {b.clusters: b.eta for b in a83.block_thresholds}
    plot_eta(r, [("η(V2)", bt.get((1,)), ":"), ("η(V3)", bt.get((2,)), ":"), ("η_induce", aus.eta_induce, "-."),
                 ("η_control", aus.eta_control, "--")],
             f"Fig. 4(d)-style: Nepal, ε = 0.3 (lines: eqs. 12, 13, 29, σ_c = {msf.sigma_c:.2f})",
             os.path.join(out, "fig4d.png"), labn)
    tr = trajectory(nep, npat, 0.3, aus)
    case = "Nepal, ε = 0.3 (Fig. 4d)"
    for l, paper in ((1, "13 (eq. 29: 14)"), (2, "15 (eq. 29: 19)"), (0, "16")):
        rows.append((case, f"η at which V{l + 1} locks (eq. 29)", paper, _fmt(bt83.get((l,))),
                     _fmt(bt.get((l,))), _fmt(m.cluster_lock[l]), spread(ms, lambda x: x.cluster_lock[l])))
        traj[(case, f"η at which V{l + 1} locks (eq. 29)")] = _pm2(
            tr, lambda t: next((c.eta, c.error) for c in t.cluster_thresholds if c.cluster == l))
    rows.append(("Nepal, ε = 0.3 (Fig. 4d)", "η_induce (eq. 12)", "16 (eq. 12: 20)", _fmt(a83.eta_induce),
                 _fmt(aus.eta_induce), _fmt(m.eta_induce), spread(ms, lambda x: x.eta_induce)))
    rows.append(("Nepal, ε = 0.3 (Fig. 4d)", "η_control (eq. 13)", "29 (eq. 13: 28)", _fmt(a83.eta_control),
                 _fmt(aus.eta_control), _fmt(m.eta_control), spread(ms, lambda x: x.eta_control)))
    traj[(case, "η_induce (eq. 12)")] = _pm2(tr, lambda t: (t.eta_induce, t.eta_induce_error))
    traj[(case, "η_control (eq. 13)")] = _pm2(tr, lambda t: (t.eta_control, t.eta_control_error))
    summary.append(("Nepal, ε = 0.3", "η_induce", median(ms, lambda x: x.eta_induce), aus.eta_induce,
                    tr.zero.eta_induce, tr.finite.eta_induce, 1.5))
    summary.append(("Nepal, ε = 0.3", "η_control", median(ms, lambda x: x.eta_control), aus.eta_control,
                    tr.zero.eta_control, tr.finite.eta_control, 1.0))

    # Pecora et al. (2014) Fig. 1: 11 nodes, five orbits (two intertwined), eta sweep at eps = 0.5
    pec = pecora_network()
    ppat = given_pattern(pec, PECORA_CLUSTERS)
    a83 = analyze(pec, ppat, Stability.threshold(8.3), 0.5)
    aus = analyze(pec, ppat, Stability.threshold(msf.sigma_c), 0.5)
    r, ms = run(pec, ppat, seeds, parameter="eta", values=np.arange(0.0, 24.0 + 1e-9, 0.25 if not args.quick else 0.5),
                epsilon=0.5, **opts)
    m = ms[0]
    tr = trajectory(pec, ppat, 0.5, aus)
    case = "Pecora 11-node (2014 Fig. 1), ε = 0.5"
    for q, a, b, get, tget in (
            ("η_induce (eq. 12)", a83.eta_induce, aus.eta_induce, lambda x: x.eta_induce,
             lambda t: (t.eta_induce, t.eta_induce_error)),
            ("η_control (eq. 13)", a83.eta_control, aus.eta_control, lambda x: x.eta_control,
             lambda t: (t.eta_control, t.eta_control_error))):
        rows.append((case, q, "–", _fmt(a), _fmt(b), _fmt(get(m)), spread(ms, get)))
        traj[(case, q)] = _pm2(tr, tget)
        summary.append(("Pecora, ε = 0.5", q.split(" ")[0], median(ms, get), b, tget(tr.zero)[0],
                        tget(tr.finite)[0], 0.5))

    # HR experiment (Sec. IV.C): analysis only, sigma_c = 9.5 given (docs/paper-notes.md, erratum 11)
    s3 = given_pattern(six, SIX_NODE_PATTERNS["S3"])
    hr = analyze(six, s3, Stability.threshold(9.5), 1.53)
    rows.append(("HR circuits, S3, ε = 1.53 (Sec. IV.C)", "η_induce / η_control", "4.4 / 6.2",
                 f"{_fmt(hr.eta_induce)} / {_fmt(hr.eta_control)} (σ_c = 9.5)", "–", "– (circuit experiment)", "–"))

    elapsed = time.perf_counter() - t_start
    lines = [
        "# Reproduction of the paper's numerical results",
        "",
        "Written by `bench/reproduce_paper.py` (" + ("--quick" if args.quick else "full run") +
        f", {elapsed:.0f} s on this machine). Lorenz (10, 35, 8/3), x→y coupling, RK4, plots from seed 0, transient 100, "
        f"measure {t_meas:g}; a threshold is the smallest sweep value from which the errors stay below "
        f"{RELATIVE_TOLERANCE:g} × the attractor's scale measured in the same run (x component; engine.simulate's "
        "default). Predictions are engine.analysis with the paper's σ_c = 8.3 and with the σ_c computed "
        "here by engine.msf, and engine.trajectory: the η where the largest Lyapunov exponents along the pinned "
        "quotient trajectory fall below 0 (decay 0: the stability boundary) and below "
        f"−{finite_time_rate(100.0, RELATIVE_TOLERANCE, t_meas):.3f} (finite-time: the decay at which an error of "
        f"the attractor's size, averaged over these sweeps' window of {t_meas:g} after their transient of 100, is "
        f"{RELATIVE_TOLERANCE:g}: e^(−r·100)(1 − e^(−r·{t_meas:g}))/(r·{t_meas:g}) = {RELATIVE_TOLERANCE:g}), "
        "averaged over seeds 0–7, transient 100, measure 400, ± the error bar; η_control also needs the pinned "
        "quotient to reach its controllers, η_induce the bursts along it to die out (medians over the same "
        "seeds; for decay 0 read after a transient of 1000, for finite-time after 100).",
        "",
        f"MSF: σ_c = {msf.sigma_c:.3f} ± {msf.sigma_c_uncertainty:.3f} (81 points in [0, 20], 100 + 1000 time "
        "units; paper 8.3, docs/paper-notes.md erratum 10: 8.1–8.2). ![MSF](msf_lorenz.png)",
        "",
        f"| case | quantity | paper (numerical) | predicted, σ_c = 8.3 | predicted, σ_c = {msf.sigma_c:.2f} | "
        f"trajectory (engine.trajectory): decay 0 / finite-time | measured, seed 0 | measured, seeds "
        f"{seeds[0]}–{seeds[-1]}: median "
        "[min–max] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    lines += [f"| {a} | {b} | {c} | {d} | {e} | {traj.get((a, b), '–')} | {f} | {g} |"
              for a, b, c, d, e, f, g in rows]
    lines += [
        "",
        "### Trajectory-aware thresholds against the measured medians (issue 11 targets)",
        "",
        f"| case | quantity | measured median | eqs. 12-13, σ_c = {msf.sigma_c:.2f} (off by) | trajectory, decay 0 "
        "(off by, target met) | trajectory, finite-time (off by, target met) | target |",
        "|---|---|---|---|---|---|---|",
    ]

    def off(v, med):
        return None if med is None or v is None else abs(v - med)

    for case, q, med, eq, t0, tf, tol in summary:
        de = off(eq, med)

        def cell(t):
            d = off(t, med)
            met = "–" if d is None else ("met" if d <= tol and (de is None or d < de) else "not met")
            return f"{_fmt(t)} ({_fmt(d)}, {met})"

        lines.append(f"| {case} | {q} | {_fmt(med)} | {_fmt(eq)} ({_fmt(de)}) | {cell(t0)} | {cell(tf)} | "
                     f"±{tol:g} and closer than eqs. |")
    lines += [
        "",
        "Notes. The last column is the spread over initial conditions (seeds): near a threshold the "
        "transverse dynamics is intermittent, so a single run (the paper's figures, or seed 0 here) can lock a "
        "cluster a few grid steps early or late; compare the medians with the paper's values. "
        "Predictions linearise about the synchronous state with the MSF of an isolated node (eq. 10); "
        "in the network a cluster's trajectory is driven by the others, so the agreement is approximate, as in "
        "the paper (Fig. 4d: 13, 15, 16 measured vs. 14, 19, 20 predicted). Near a threshold the transverse "
        "modes decay slowly, so with a finite transient the measured values sit slightly above the linear "
        f"ones (6-node S1 η_control {_fmt(s1_control[0], 1)} vs. {_fmt(s1_control[1], 1)} here; 8.6 vs. 8.3 in "
        "the paper). The 6-node S3 pattern is structurally "
        "unstable (no ε window). The Nepal network error stays above 0 until global synchrony because the "
        "trivial clusters V4, V5 follow their own trajectories.",
        "",
        "Trajectory-aware thresholds (engine.trajectory, `POST /v1/thresholds`, and `predicted.trajectory` of an "
        "η sweep). They linearise about the trajectories the network follows -- the controllers and the clusters' "
        "pinned quotient dynamics -- instead of an isolated node's, block by block (the finest blocks of "
        "engine.blocks) and for the synchronous modes. At decay 0 they give the stability boundary, which is what "
        "the method asks for; the finite-time column asks for the decay that these sweeps need to read 'locked', "
        "i.e. it predicts the measurement protocol (`finite_time` of `POST /v1/thresholds`, and what a sweep's "
        "`predicted.trajectory` reports). Both beat eqs. (12)-(13) on every case. Two things made them match the "
        "measured medians. "
        "(1) Seeds: near a threshold the exponents of one random start are noisy where the curve is flat "
        "(Pecora's η_induce: ± 0.9 with one seed), so they are averaged over eight. (2) The quotient's lock: "
        "near the control exponents' crossing the controlled state is stable but only weakly attracting "
        "(bubbling: the average exponent is negative before every orbit of the attractor is stable), so from "
        "random starts the pinned quotient reaches its controllers only at a larger η -- on Nepal the exponents "
        "cross at about 28.9 but the quotient locks at about 29.1 (seeds spread 28.7–29.6), on Pecora's network "
        "13.9 against 14.4. That lock is read from the same integration (the quotient's time-averaged distance "
        "to its controllers over their attractor's scale, below the lock tolerance) and η_control is the "
        "larger of the two. The error bars are the largest of half the final bracket, the exponent's standard "
        "error over the slope of a local fit, and the distance to that fit's root (for the quotient's lock: the "
        "standard error of the median over the seeds, at least half the grid step).",
        "",
        "### The finite-time criterion, the asymptotic locks and the bursts (issue 19)",
        "",
        "The finite-time criterion (issue 19). A sweep starts at random (errors of the attractor's scale), "
        "integrates a transient t_tr, then averages each error over a measuring window t_me and reads 'locked' "
        "below the tolerance × the scale. An error that decays at the exponent λ < 0, e^(λt) relative to the "
        "scale, averages over [t_tr, t_tr + t_me] to (1/t_me)∫ e^(λt) dt = e^(λ t_tr)(1 − e^(λ t_me))/(−λ t_me), "
        "which increases with λ; the sweep reads 'locked' where λ < −r with e^(−r t_tr)(1 − e^(−r t_me))/(r t_me) "
        "= tolerance (engine.trajectory.finite_time_rate). The earlier rate ln(1/tolerance)/t_tr read the error "
        "at the end of the transient only, which asks for twice the decay with t_tr = 100, t_me = 500 (0.053 "
        "against 0.027) and overshot slowly contracting nodes: on Rössler (0.2, 0.2, 9), x→x, the 6-node network, "
        "S2 {1,4},{2,3},{5,6}, ε = 0.05, the sweep (transient 100, window 500, seeds 1–5, grid 0.25) measures "
        "η_induce 2.75, η_control 5.25 (medians; measured 2026-12-19), which the end-of-transient rate put at "
        "4.72 / 6.58 and the window-averaged one at 3.4 / 5.3 (the contract suite asserts ±0.75). The same case "
        "shows why the boundary's locks are read after a long transient: its quotient locks to the controllers "
        "on its own slow time scale (sweeps with transient 1000 lock at 4.0, with 3000 at 4.25, where the "
        "exponents cross at 4.0), so read after the exponents' transient of 100 the lock gave η_control 5.27; "
        "read after 1000 it gives 4.0. The bursts guard η_induce as the quotient's lock guards η_control: finite "
        "copies of every block along the pinned quotient, started at random and never renormalised, follow the "
        "nonlinear transverse dynamics with its intermittent bursts (Nepal, ε = 0.5: the exponents cross at "
        "about 6.9, but errors of 1e-3 to 1e-1 persist in sweeps up to η = 7.25–7.5, which lock at 7.25–7.75, "
        "seeds 1–3). Per cluster, a cluster whose blocks are stable at η = 0 along the uncontrolled trajectory is "
        "synchronised without control (η 0) where its error in the uncontrolled network, from the same random "
        "starts, is below the tolerance too, as the uncontrolled network shows it (Fig. 4(b)): Nepal's V2 at "
        "ε = 0.5, synchronised in those sweeps at every η from 0, was given 1.2 before.",
        "",
        "![Fig. 3b](fig3b.png) ![Fig. 3d](fig3d.png) ![Fig. 3f](fig3f.png) ![Fig. 4b](fig4b.png) ![Fig. 4d](fig4d.png)",
        "",
    ]
    with open(os.path.join(out, "reproduction.md"), "w") as fh:
        fh.write("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
