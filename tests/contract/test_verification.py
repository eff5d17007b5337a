"""Verification runs streamed through the SDK: the measured thresholds of Figs. 3(d), 3(f), 4(b), 4(d).

Each sweep is one simulation job; its ``point`` events (one per swept value, errors time-averaged over
``t_measure``) are streamed to the client over SSE and the ``result`` event carries the thresholds the
service measured from them, next to the ones predicted by eqs. (12)-(13).

Tolerances. The figure values are read off the paper's plots and the transition near a threshold is
intermittent (chaotic transients), so the measured threshold depends on the initial condition. The
scatter over seeds 1..6 (measured 2026-12-13 with the engine of that day) sets the tolerances:

- 6-node, t_transient = t_measure = 200: S1 eta_1 4.5, eta_2 8.5-9.0; S3 eta_1 5.0-6.0, eta_2 8.0-8.5
  -> |measured - figure| <= 1.0 in eta (grid 0.25);
- Nepal eta sweep, t = 200: see its test (median over three seeds, the single-seed scatter is wider);
- Nepal epsilon sweep, t = 100: V2 0.4-0.5, V3 0.7-0.9, V1 1.0-1.1, global 8.6-8.9
  -> +-0.2 for the cluster locks, +-0.35 for global synchronization (grid 0.1).
"""

from __future__ import annotations

import time

import pytest

import syncpin
from syncpin import wire

from .conftest import S1_PAPER, S3_PAPER, window_rate, wire_clusters

LORENZ = {"name": "lorenz", "params": {"sigma": 10, "rho": 35, "beta": 8 / 3}}  # Sec. IV.A
X_TO_Y = [[0, 0, 0], [1, 0, 0], [0, 0, 0]]  # H([x, y, z]) = [0, x, 0]
HORIZON = dict(t_transient=200.0, t_measure=200.0, seed=1)


def _stream(job: syncpin.Job, timeout: float = 120):
    events = []
    for ev in job.events(timeout=timeout):
        events.append((time.monotonic(), ev))
    return events


# Measured medians over seeds 0-5 (bench/reproduce_paper.py, docs/reproduction.md): (eta_induce, eta_control).
MEDIANS = {"S1, Fig. 3(d)": (4.50, 8.65), "S3, Fig. 3(f)": (5.70, 8.50)}


@pytest.mark.parametrize("name, clusters, fig_induce, fig_control", [
    ("S1, Fig. 3(d)", S1_PAPER, 5.0, 8.6),
    ("S3, Fig. 3(f)", S3_PAPER, 5.7, 8.6),
])
def test_eta_sweep_on_the_six_node_network(api, six_node, name, clusters, fig_induce, fig_control):
    values = syncpin.linspace(0.0, 14.0, 57)
    analysis = api.analyze(network=six_node, pattern=wire_clusters(clusters), stability=8.3, epsilon=1.0)
    t0 = time.monotonic()
    job = api.simulate(network=six_node, pattern=wire_clusters(clusters), model=LORENZ, coupling=X_TO_Y,
                       epsilon=1.0, control={"eta": 0.0}, stability={"sigma_c": 8.3},
                       sweep={"parameter": "eta", "values": values}, **HORIZON)
    events = _stream(job)
    elapsed = time.monotonic() - t0
    kinds = [ev.type for _, ev in events]
    assert kinds[-1] == "end" and events[-1][1].data.status == "succeeded"
    assert kinds.count("result") == 1 and "error" not in kinds

    # Streamed: one point per value (the service may finish values out of order; ``index`` places
    # them), each event id once.
    points = [ev.data for _, ev in events if ev.type == "point"]
    assert sorted(p.index for p in points) == list(range(len(values)))
    points.sort(key=lambda p: p.index)
    assert [p.value for p in points] == pytest.approx(values)
    assert len({ev.id for _, ev in events}) == len(events)
    fractions = [ev.data.fraction for _, ev in events if ev.type == "progress"]
    assert fractions == sorted(fractions) and fractions[-1] == pytest.approx(1.0)
    assert all(len(p.cluster_errors) == len(clusters) == len(p.controller_errors) for p in points)

    result = next(ev.data for _, ev in events if ev.type == "result")
    assert result.model_dump() == job.result().model_dump(exclude={"kind"}) | {"kind": result.kind}
    assert result.kind == "sweep" and result.parameter == "eta" and result.num_points == len(values)

    # Predicted (eqs. 12-13) as the analysis gives them.
    assert result.predicted.eta_induce == pytest.approx(analysis.eta_induce, abs=1e-9)
    assert result.predicted.eta_control == pytest.approx(analysis.eta_control, abs=1e-9)
    # ... and engine.trajectory's (issue 11 item 2) on the swept range, at this sweep's finite-time decay rate:
    # within the issue's +-0.5 of the measured medians, and closer to them than eq. (12).
    tr = result.predicted.trajectory
    induce, control = MEDIANS[name]
    assert tr.decay_rate == pytest.approx(window_rate(HORIZON["t_transient"], HORIZON["t_measure"],
                                                      result.measured.relative_tolerance), rel=1e-6)
    assert tr.eta_induce == pytest.approx(induce, abs=0.5), tr
    assert tr.eta_control == pytest.approx(control, abs=0.5), tr
    assert abs(tr.eta_induce - induce) < abs(result.predicted.eta_induce - induce)
    # control also needs the pinned quotient to reach its controllers, read over this sweep's seeds
    assert tr.seeds == [HORIZON["seed"]]
    assert tr.eta_quotient_lock is not None and tr.eta_control >= tr.eta_quotient_lock - 1e-9
    assert [c.cluster for c in tr.cluster_thresholds] == [k for k, c in enumerate(clusters) if len(c) > 1]

    # Measured against the figure.
    m = result.measured
    assert m.eta_induce == pytest.approx(fig_induce, abs=1.0), name
    assert m.eta_control == pytest.approx(fig_control, abs=1.0), name
    assert m.eta_induce < m.eta_control

    # The points agree with the thresholds: at eta = 0 (eps = 1 < eps_1 = 2.77, Fig. 3(b)) no
    # non-trivial cluster is synchronized; well past eta_control every node follows its controller.
    nontrivial = [k for k, c in enumerate(clusters) if len(c) > 1]
    assert min(points[0].cluster_errors[k] for k in nontrivial) > 0.1
    for p in points:
        if p.value >= m.eta_control + 0.5:
            assert max(p.controller_errors) < 1e-3, p
    assert elapsed < 60


def test_nepal_eta_sweep_fig4d(api, nepal):
    """Fig. 4(d), eps = 0.3: clusters V2, V3, V1 lock at eta ~ 13, 15, 16; controlled at eta ~ 29.

    One seed is not enough here: near each lock the transition is intermittent and seeds 1-9 (measured
    2026-12-13, t = 200 + 200, grid 0.5) put V2 at 9.5-13.5, V3 at 11.5-16.5, V1 at 13.5-16.0. The median
    over three seeds is steadier: the triples (1-3), (4-6), (7-9) give V2 12.5-13.0, V3 13.5-14.5,
    V1 14.0-15.5, eta_induce 14.0-16.0 and eta_control 29.0. So: the median of seeds 1-3, within 2.0 of
    the figure for the locks and eta_induce, 1.0 for eta_control. The three jobs run side by side on the
    workers; the first one's points are streamed to the client."""
    jobs = [api.simulate(network=nepal, model=LORENZ, coupling=X_TO_Y, epsilon=0.3, control=0.0, stability=8.3,
                         sweep=("eta", syncpin.linspace(0.0, 40.0, 81)), **{**HORIZON, "seed": seed})
            for seed in (1, 2, 3)]
    points = [ev.data for ev in jobs[0].events(timeout=300) if ev.type == "point"]
    assert len(points) == 81
    measured = [job.result(timeout=300).measured for job in jobs]

    def median(values):
        return sorted(values)[1]

    v1, v2, v3 = (median([m.cluster_eta[k] for m in measured]) for k in range(3))
    assert v2 == pytest.approx(13, abs=2.0) and v3 == pytest.approx(15, abs=2.0) and v1 == pytest.approx(16, abs=2.0)
    assert v2 <= v3 <= v1  # the order of Fig. 4(d) and of eq. (29): lambda = -14 (V2), -9 (V3), -8 (V1)
    assert median([m.eta_induce for m in measured]) == pytest.approx(16, abs=2.0)
    assert median([m.eta_control for m in measured]) == pytest.approx(29, abs=1.0)


def test_nepal_epsilon_sweep_without_control_fig4b(api, nepal):
    """Fig. 4(b): uncontrolled, V2, V3, V1 lock at eps ~ 0.4, 0.8, 1.1; global sync at eps ~ 8.9."""
    job = api.simulate(network=nepal, model=LORENZ, coupling=X_TO_Y, epsilon=1.0, stability=8.3,
                       sweep={"parameter": "epsilon", "values": syncpin.linspace(0.1, 10.0, 100)},
                       t_transient=100.0, t_measure=100.0, seed=1)
    result = job.result(timeout=180)
    assert isinstance(result, wire.SimulationResult) and result.parameter == "epsilon"
    m = result.measured
    v1, v2, v3 = m.cluster_epsilon[:3]
    assert v2 == pytest.approx(0.4, abs=0.2) and v3 == pytest.approx(0.8, abs=0.2) and v1 == pytest.approx(1.1, abs=0.2)
    assert m.epsilon_window[0] == pytest.approx(1.1, abs=0.2)
    assert m.epsilon_window[1] == pytest.approx(8.9, abs=0.35)
    # Sec. III: the window predicted from the spectra, (sigma_c/lambda_min, sigma_c/|lambda_s2|).
    assert result.predicted.epsilon_window[0] == pytest.approx(8.3 / 8, rel=1e-6)


def test_six_node_epsilon_sweep_without_control_fig3b(api, six_node):
    """Fig. 3(b): without control only the S1 pattern appears, for eps in (2.6, 4.5); the window from the
    spectra (Sec. III) is (8.3/3, 8.3/1.854) = (2.77, 4.48). Grid 0.1. The lower edge is intermittent:
    with t_transient = t_measure = 200 and seeds 1-6 the pattern is measured from eps = 2.3-2.6, the
    upper edge at 4.4-4.5 (measured 2026-12-13). Tolerance 0.4 on the lower edge, 0.3 on the upper."""
    job = api.simulate(network=six_node, pattern=wire_clusters(S1_PAPER), model=LORENZ, coupling=X_TO_Y,
                       epsilon=1.0, stability=8.3, sweep=("epsilon", syncpin.linspace(1.0, 6.0, 51)), **HORIZON)
    result = job.result(timeout=180)
    lo, hi = result.measured.epsilon_window
    assert lo == pytest.approx(2.6, abs=0.4) and hi == pytest.approx(4.5, abs=0.3)
    assert result.measured.cluster_epsilon[1] == result.measured.cluster_epsilon[2] == lo  # {2,6}, {3,5} together
    plo, phi = result.predicted.epsilon_window
    assert plo == pytest.approx(8.3 / 3, rel=1e-6) and phi == pytest.approx(4.48, abs=0.01)
