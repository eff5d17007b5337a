"""The 6-node network of Lin et al., Sec. IV.A and Fig. 3, from analysis to a verified control design.

    make serve                                  # in one terminal
    python clients/python/examples/six_node.py  # in another (--url, or $SYNCPIN_URL)

Prints, next to the paper's values: the symmetry of Fig. 3(a); the uncontrolled epsilon window of
Fig. 3(b); for the patterns S1, S2 and S3 the control matrix C (eqs. 14, 20), the transverse and
synchronous spectra (eqs. 18-19, 22-23), the thresholds eta_1, eta_2 (eqs. 12-13) and the measured ones
from an eta sweep (Figs. 3d, 3f); the master stability function of the Lorenz oscillator (sigma_c);
the HR-circuit experiment's thresholds (Sec. IV.C); and finally a control design verified by one
controlled run. The paper numbers nodes 1..6 and clusters V1..; the wire counts both from 0 (printed here as
the paper does, k + 1). Errors are time averages over the measuring window. The errata cited are those of
docs/paper-notes.md.
"""

from __future__ import annotations

import argparse
import sys

import syncpin
from syncpin.cli import format_number

# Fig. 3(a): ring 1..6 (weight 1), shortcuts 1-4 (weight 0.8), 2-6 and 3-5 (weight 1); paper numbering.
PAPER_EDGES = [(1, 2), (2, 3), (3, 4), (4, 5), (5, 6), (6, 1), (1, 4, 0.8), (2, 6), (3, 5)]
LORENZ = {"name": "lorenz", "params": {"sigma": 10, "rho": 35, "beta": 8 / 3}}
SIGMA_C = 8.3  # quoted by the paper (Sec. IV.A)
#: The eta sweeps of S1, S2, S3 run the README's S3 experiment (engine.examples.S3_EXPERIMENT, also the web
#: app's /?example=six-node-s3): eta = linspace(0, 14, 57), seeds 0-4 (the measured thresholds are their
#: median), transient 100, window 500, a cluster locked below 0.005 x the attractor's scale (the default). So
#: S3's measured eta_1, eta_2 here are the README's 5.75 and 8.5. --quick runs a coarser, shorter one instead.
S3_EXPERIMENT = {"epsilon": 1.0, "eta": (0.0, 14.0, 57), "seeds": (0, 1, 2, 3, 4), "t_transient": 100.0,
                 "t_measure": 500.0}
QUICK = {"epsilon": 1.0, "eta": (0.0, 14.0, 29), "seeds": (0,), "t_transient": 50.0, "t_measure": 50.0}

# The three symmetries of Fig. 3(a) as image lists on paper ids (node i -> g[i-1]).
SYMMETRIES = {
    "S1": [1, 6, 5, 4, 3, 2],   # reflection through nodes 1 and 4
    "S2": [4, 3, 2, 1, 6, 5],   # the other reflection, S1 o S3 ("similar to S3", results omitted there)
    "S3": [4, 5, 6, 1, 2, 3],   # 180-degree rotation
}
PAPER = {  # what Sec. IV.A prints; None where the paper gives nothing
    "S1": dict(C="eq. (14)", B=[-3, -5], D=[0, -1.85, -3, -4.75], stable=True, eta1=5.3, eta2=8.3, fig="3(d)",
               num=(5.0, 8.6)),
    "S2": dict(C=None, B=None, D=None, stable=None, eta1=None, eta2=None, fig=None, num=(None, None)),
    "S3": dict(C="eq. (20)", B=[-1.85, -3, -4.7], D=[0, -3, -5], stable=False, eta1=6.4, eta2=8.3, fig="3(f)",
               num=(5.7, 8.6)),
}


def fmt(x, digits=3):
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (list, tuple)):
        return "(" + ", ".join(fmt(v, digits) for v in x) + ")"
    return format_number(x, digits)


def table(title, rows):
    print(f"\n{title}")
    width = max(len(r[0]) for r in rows)
    print(f"  {'':{width}}  {'paper':>24}  {'syncpin':>24}")
    for name, paper, ours in rows:
        print(f"  {name:{width}}  {fmt(paper):>24}  {fmt(ours):>24}")


def paper_sets(clusters):
    return " ".join("{" + ",".join(str(i + 1) for i in c) + "}" for c in clusters)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--url", default=None, help="service URL (default $SYNCPIN_URL or http://127.0.0.1:8000)")
    ap.add_argument("--quick", action="store_true", help="shorter horizons and coarser sweeps")
    args = ap.parse_args(argv)
    horizon = dict(t_transient=50.0, t_measure=50.0) if args.quick else dict(t_transient=200.0, t_measure=200.0)
    step = 0.5 if args.quick else 0.25
    network = syncpin.from_edges(PAPER_EDGES, one_based=True)

    with syncpin.Client(args.url, timeout=300) as api:
        # ---- Fig. 3(a): the symmetry group ---------------------------------------------------------
        a = api.analyze(network=network)
        print(f"Fig. 3(a): {a.num_nodes} nodes, {a.num_edges} links, |Aut| = {a.symmetry.group_order} "
              f"(paper: S1, S2, S3 and the identity), orbits {paper_sets(a.symmetry.orbits)}")

        # ---- MSF of the Lorenz oscillator, x -> y (eq. 10) -------------------------------------------
        msf = api.msf(model=LORENZ, coupling="x->y", sigma_range=[0, 16], num_points=33)
        print(f"MSF (eq. 10), Lorenz x->y: Lambda < 0 for sigma > {fmt(msf.sigma_c, 4)} "
              f"(paper quotes 8.3 from the literature; erratum 10 of docs/paper-notes.md); the thresholds below use 8.3")

        # ---- Fig. 3(b): no control, epsilon sweep ----------------------------------------------------
        s1 = [[i - 1 for i in c] for c in ([1], [2, 6], [3, 5], [4])]
        job = api.simulate(network=network, pattern=s1, model=LORENZ, coupling="x->y", epsilon=1.0,
                           stability=SIGMA_C, sweep=("epsilon", syncpin.linspace(0.5, 6.0, int(5.5 / step) + 1)),
                           seed=1, **horizon)
        res = job.result(timeout=600)
        table("Fig. 3(b): uncontrolled, S1 appears for eps in (eps_1, eps_2)", [
            ("eps window, predicted (Sec. III)", (2.77, 4.48), tuple(res.predicted.epsilon_window)),
            ("eps window, measured", (2.6, 4.5), tuple(res.measured.epsilon_window or (None, None))),
        ])

        # ---- Figs. 3(c)-(f): control networks for S1, S2, S3 at eps = 1 ------------------------------
        designs = {}
        for name, image in SYMMETRIES.items():
            gen = [image[i] - 1 for i in range(6)]
            an = api.analyze(network=network, pattern={"kind": "subgroup", "generators": [gen]},
                             stability=SIGMA_C, epsilon=1.0)
            p = PAPER[name]
            print(f"\n=== {name}: clusters {paper_sets(an.clusters)} ===")
            print(f"control matrix C (eq. 2){' = ' + p['C'] if p['C'] else ''}:")
            for row in an.control_matrix:
                print("   " + "  ".join(f"{v:6.3g}" for v in row))
            blocks = "; ".join("{" + ",".join(f"V{k + 1}" for k in b.clusters) + "}: " + fmt(b.eigenvalues)
                               for b in an.transverse_blocks)
            nontrivial = sum(1 for c in an.clusters if len(c) > 1)
            intertwined = len(an.transverse_blocks) < nontrivial
            print(f"transverse blocks of B: {blocks}"
                  + ("   <- intertwined: one block couples several clusters (erratum 8)" if intertwined else ""))
            ex = QUICK if args.quick else S3_EXPERIMENT
            job = api.simulate(network=network, pattern=an.clusters, model=LORENZ, coupling="x->y",
                               epsilon=ex["epsilon"], control=0.0, stability=SIGMA_C,
                               sweep=("eta", syncpin.linspace(*ex["eta"])), seeds=list(ex["seeds"]),
                               t_transient=ex["t_transient"], t_measure=ex["t_measure"])
            points = {}
            for ev in job.events(timeout=600):
                if ev.type == "point":
                    points[ev.data.value] = ev.data
                elif ev.type == "result":
                    res = ev.data
            transverse = sorted((v for b in an.transverse_blocks for v in b.eigenvalues), reverse=True)
            table(f"{name}: spectra and thresholds (eqs. 12-13; numerics: Fig. {p['fig'] or '—'})", [
                ("B eigenvalues", p["B"], transverse),
                ("D eigenvalues", p["D"], an.synchronous_eigenvalues),
                ("structurally stable", p["stable"], an.structurally_stable),
                ("eta_1 predicted (eq. 12)", p["eta1"], an.eta_induce),
                ("eta_2 predicted (eq. 13)", p["eta2"], an.eta_control),
                ("eta_1 measured", p["num"][0], res.measured.eta_induce),
                ("eta_2 measured", p["num"][1], res.measured.eta_control),
            ])
            lo, hi, num = ex["eta"]
            print(f"  measured: median over seeds {', '.join(map(str, ex['seeds']))} of an eta sweep "
                  f"linspace({fmt(lo)}, {fmt(hi)}, {num}), transient {fmt(ex['t_transient'])}, window "
                  f"{fmt(ex['t_measure'])}, locked below {fmt(res.measured.relative_tolerance)} x the attractor's "
                  f"scale ({fmt(res.measured.tolerance)})" + (" [--quick: not the README's experiment]" if args.quick else ""))
            print(f"  lambda_min = {fmt(an.lambda_min)}, |lambda_s2| = {fmt(an.lambda_s2)}"
                  + ("" if an.structurally_stable else ": the pattern cannot appear by varying eps alone (Fig. 2b)"))
            designs[name] = (an, res)

        # ---- Sec. IV.C: the HR-circuit experiment (S3, eps = 1.53, sigma_c = 9.5) --------------------
        s3 = designs["S3"][0].clusters
        hr = api.analyze(network=network, pattern=s3, stability={"sigma_c": 9.5}, epsilon=1.53)
        hr_msf = api.msf(model="hindmarsh_rose", coupling="x", sigma_range=[0, 12], num_points=25)
        table("Sec. IV.C: HR circuits, S3, eps = 1.53, sigma_c = 9.5 (from the circuit, erratum 11)", [
            ("eta_1 (eq. 12)", 4.4, hr.eta_induce),
            ("eta_2 (eq. 13)", 6.2, hr.eta_control),
        ])
        print(f"  note: the MSF of eq. (30) as printed crosses zero at sigma = {fmt(hr_msf.sigma_c)}, "
              "not 9.5 (erratum 11)")

        # ---- A verified control design: S3, eta 20 % above eta_2 ------------------------------------
        an = designs["S3"][0]
        eta = round(1.2 * an.eta_control, 2)
        job = api.simulate(network=network, pattern=an.clusters, model=LORENZ, coupling="x->y", epsilon=1.0,
                           control={"eta": eta}, seed=7, t_transient=100.0, t_measure=50.0)
        r = job.result(timeout=600)
        ok = max(r.final_controller_errors) < 1e-3
        print(f"\nverified design: S3 at eps = 1 with eta = {eta} (1.2 x eta_2): controller errors "
              f"{fmt(r.final_controller_errors)}, cluster errors {fmt(r.final_cluster_errors)}, "
              f"network error {fmt(r.final_network_error)} -> {'controlled' if ok else 'NOT controlled'}")
        return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
