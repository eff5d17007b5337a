"""The Nepal power grid of Lin et al., Sec. IV.B and Fig. 4, from analysis to a verified control design.

    make serve                               # in one terminal
    python clients/python/examples/nepal.py  # in another (--url, or $SYNCPIN_URL)

The paper does not print the adjacency; erratum 6 of docs/paper-notes.md reconstructs it from eq. (26), B,
D and |Aut| = 86400 (15 nodes, 62 unweighted links; examples/nepal.edges is the same network as a file). Prints, next to the paper's values: the symmetry group and
clusters V1..V5 (Fig. 4a), the control matrix C (eq. 26), the transverse eigenvalues (eq. 27), the
thresholds at eps = 0.3 (eqs. 12, 13, 29 and erratum 9), the uncontrolled epsilon sweep (Fig. 4b), the
controlled eta sweep (Fig. 4d), and a control design verified by one controlled run. Paper numbering: nodes
1..15 and clusters V1..V5 (wire node k and cluster k are printed as k + 1). The errors are time averages over
the measuring window; the pattern is induced once every cluster is locked, whichever locks last.
"""

from __future__ import annotations

import argparse
import sys

import syncpin
from syncpin.cli import ProgressBar, format_number

LORENZ = {"name": "lorenz", "params": {"sigma": 10, "rho": 35, "beta": 8 / 3}}
SIGMA_C = 8.3
EPS = 0.3  # the reference state of Fig. 4(d): no cluster synchronized without control


def nepal_edges():
    """Erratum 6 (docs/paper-notes.md): V1 = {1..5}, V2 = {6,7,8}, V3 = {9..13} complete; V2 linked to all of V1 and V3; node 14
    linked to all of V2 and V3; node 15 linked to 14 only (10+3+10+15+15+3+5+1 = 62 links)."""
    v1, v2, v3 = range(1, 6), range(6, 9), range(9, 14)
    edges = set()
    for group in (v1, v2, v3):
        edges |= {(a, b) for a in group for b in group if a < b}
    edges |= {(a, b) for a in v2 for b in (*v1, *v3)}
    edges |= {(b, 14) for b in (*v2, *v3)}
    edges.add((14, 15))
    return sorted((min(a, b), max(a, b)) for a, b in edges)


def fmt(x, digits=3):
    if x is None:
        return "—"
    if isinstance(x, (list, tuple)):
        return "(" + ", ".join(fmt(v, digits) for v in x) + ")"
    return format_number(x, digits)


def table(title, rows):
    print(f"\n{title}")
    width = max(len(r[0]) for r in rows)
    print(f"  {'':{width}}  {'paper':>22}  {'syncpin':>22}")
    for name, paper, ours in rows:
        print(f"  {name:{width}}  {fmt(paper):>22}  {fmt(ours):>22}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--url", default=None, help="service URL (default $SYNCPIN_URL or http://127.0.0.1:8000)")
    ap.add_argument("--quick", action="store_true", help="shorter horizons and coarser sweeps")
    args = ap.parse_args(argv)
    horizon = dict(t_transient=50.0, t_measure=50.0) if args.quick else dict(t_transient=100.0, t_measure=100.0)
    network = syncpin.from_edges(nepal_edges(), one_based=True)

    with syncpin.Client(args.url, timeout=300) as api:
        a = api.analyze(network=network, stability=SIGMA_C, epsilon=EPS)
        print(f"Fig. 4(a): {a.num_nodes} nodes, {a.num_edges} links (paper: 15, 62); "
              f"|Aut| = {a.symmetry.group_order} (paper: 86400)")
        for k, c in enumerate(a.clusters):
            print(f"  V{k + 1} = {{{', '.join(str(i + 1) for i in c)}}}")
        print("control matrix C (eq. 2), paper's eq. (26):")
        for row in a.control_matrix:
            print("   " + "  ".join(f"{v:5.3g}" for v in row))
        print("transverse blocks of B (eq. 27: diagonal, -8 x4, -14 x2, -9 x4):")
        for b in a.transverse_blocks:
            print(f"   V{b.clusters[0] + 1}: {fmt(b.eigenvalues)}" if len(b.clusters) == 1 else
                  f"   {b.clusters}: {fmt(b.eigenvalues)}")
        print(f"synchronous eigenvalues (D, eq. 25): {fmt(a.synchronous_eigenvalues)}")
        per_cluster = {tuple(b.clusters): b.eta for b in a.block_thresholds}
        table(f"thresholds at eps = {EPS}, sigma_c = {SIGMA_C} (Sec. IV.B, erratum 9)", [
            ("lambda_min", 8, a.lambda_min),
            ("eta_induce (eq. 12), 'eta_3'", 20, a.eta_induce),
            ("eta_control (eq. 13), 'eta_4'", 28, a.eta_control),
            ("V2 locks (eq. 29), 'eta_1'", 14, per_cluster.get((1,))),
            ("V3 locks (eq. 29), 'eta_2'", 19, per_cluster.get((2,))),
            ("V1 locks (eq. 29)", None, per_cluster.get((0,))),
        ])

        # ---- Fig. 4(b): no control, epsilon sweep ----------------------------------------------------
        job = api.simulate(network=network, model=LORENZ, coupling="x->y", epsilon=1.0, stability=SIGMA_C,
                           sweep=("epsilon", syncpin.linspace(0.1, 10.0, 100)), seed=1, **horizon)
        r = job.result(timeout=900)
        ce = r.measured.cluster_epsilon or [None] * 3
        table("Fig. 4(b): without control, clusters lock as eps grows", [
            ("V2 locks at eps", 0.4, ce[1]),
            ("V3 locks at eps", 0.8, ce[2]),
            ("V1 locks at eps", 1.1, ce[0]),
            ("global sync at eps", 8.9, (r.measured.epsilon_window or [None, None])[1]),
            ("window predicted (Sec. III)", None, tuple(r.predicted.epsilon_window)),
        ])

        # ---- Fig. 4(d): eps = 0.3, eta sweep with the control network of Fig. 4(c) --------------------
        job = api.simulate(network=network, model=LORENZ, coupling="x->y", epsilon=EPS, control=0.0,
                           stability=SIGMA_C, sweep=("eta", syncpin.linspace(0.0, 40.0, 81)), seed=1, **horizon)
        bar = ProgressBar(sys.stderr, 81, "Fig. 4(d) eta sweep")
        done = 0
        for ev in job.events(timeout=900):  # streamed as the workers finish each value
            if ev.type == "point":
                done += 1
                bar.update(done=done, note=f"eta={ev.data.value:g}")
            elif ev.type == "result":
                r = ev.data
        bar.close()
        ceta = r.measured.cluster_eta or [None] * 3
        table(f"Fig. 4(d): eps = {EPS}, controlled", [
            ("V2 locks at eta", 13, ceta[1]),
            ("V3 locks at eta", 15, ceta[2]),
            ("V1 locks at eta", 16, ceta[0]),
            # measured: all three clusters locked from here on, whichever locked last (the paper's V1 at 16)
            ("pattern induced at eta (V1-V3 locked)", 16, r.measured.eta_induce),
            ("pattern controlled at eta", 29, r.measured.eta_control),
            ("eta_induce predicted (eq. 12)", 20, r.predicted.eta_induce),
            ("eta_control predicted (eq. 13)", 28, r.predicted.eta_control),
        ])

        # ---- A verified control design: eta 20 % above eta_control -------------------------------------
        eta = round(1.2 * a.eta_control, 2)
        job = api.simulate(network=network, model=LORENZ, coupling="x->y", epsilon=EPS, control={"eta": eta},
                           seed=11, t_transient=100.0, t_measure=50.0)
        r = job.result(timeout=900)
        ok = max(r.final_controller_errors) < 1e-3
        print(f"\nverified design: eps = {EPS}, eta = {eta} (1.2 x eta_control): controller errors "
              f"{fmt(r.final_controller_errors)}, network error {fmt(r.final_network_error)} -> "
              f"{'controlled' if ok else 'NOT controlled'}")
        return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
