"""Partial control: pinning only some clusters, or each with its own eta (engine.partial_control, engine.simulate).

Nepal at eps = 0.3 with sigma_c = 8.3 (Sec. IV.B): V2's transverse eigenvalue is -14, so eq. (29) gives
8.3/0.3 - 14 = 13.67 for V2; V1 (-8) and V3 (-9) need 19.67 and 18.67.
"""
import numpy as np
import pytest

from engine.partial_control import _block_threshold, pinning, predict_partial_control
from engine.errors import InvalidInput
from engine.examples import SIX_NODE_PATTERNS, nepal_network, six_node_network
from engine.models import get_model
from engine.modes import transverse_basis
from engine.patterns import given_pattern, orbit_pattern
from engine.simulate import simulate, sweep
from engine.thresholds import Stability

X_TO_Y = [[0, 0, 0], [1, 0, 0], [0, 0, 0]]
SHORT = dict(t_transient=100.0, t_measure=200.0, seed=1)


@pytest.mark.parametrize("eta, clusters, fld", [
    (18.0, [7], "control.clusters[0]"), (18.0, [1, 1], "control.clusters[1]"), (-1.0, [1], "control.eta"),
    ([1.0, 2.0], None, "control.eta"), ([1.0] * 5, [1], "control.clusters"), ([1, 2, 3, -4, 5], None, "control.eta[3]"),
])
def test_bad_pinning_names_the_field(eta, clusters, fld):
    p = orbit_pattern(nepal_network())
    with pytest.raises(InvalidInput) as err:
        pinning(p, eta, clusters)
    assert err.value.field == fld


def test_prediction_pins_only_v2():
    net = nepal_network()
    p = orbit_pattern(net)
    pred = predict_partial_control(net, p, pinning(p, 18.0, [1]), Stability.threshold(8.3), 0.3)
    assert pred.clusters_synchronized == (False, True, False, None, None)
    v2 = [b for b in pred.blocks if b.clusters == (1,)]
    assert [b.eta for b in v2] == pytest.approx([8.3 / 0.3 - 14] * 2)  # eq. (29)
    assert all(b.eigenvalues[0] == pytest.approx(-14 - 18) for b in v2)
    assert all(b.eta is None for b in pred.blocks if b.clusters != (1,))
    assert pred.controlled is False  # V1 and V3 drift: nothing locks the whole network


def test_mixed_block_threshold_against_the_helmert_basis():
    # S3 on the 6-node network is one intertwined block of three clusters (erratum 8). Pin only cluster 0:
    # the threshold from the block's own basis must be where B - eta P, built in the Helmert basis of the
    # whole transverse space, crosses -sigma_c/eps. B's eigenvalues are (-1.85, -3, -4.7) (docs/paper-notes.md, reference numbers) and
    # its compression to the unpinned clusters' modes has -3 at the top, so sigma_c/eps must lie between.
    net = six_node_network()
    p = given_pattern(net, SIX_NODE_PATTERNS["S3"])
    pred = predict_partial_control(net, p, pinning(p, 1.0, [0]), Stability.threshold(2.5), 1.0)
    t = transverse_basis(p).toarray()
    b = t.T @ net.laplacian.toarray() @ t
    pin = t.T @ np.diag((p.membership == 0).astype(float)) @ t
    eta = min(x.eta for x in pred.blocks if x.eta is not None)
    top = lambda e: np.linalg.eigvalsh(b - e * pin)[-1]  # noqa: E731
    assert top(eta * (1 + 1e-6)) < -2.5 < top(eta * (1 - 1e-6))
    # Beyond the unpinned modes' own -3 no eta helps.
    strict = predict_partial_control(net, p, pinning(p, 1.0, [0]), Stability.threshold(3.5), 1.0)
    assert all(x.eta is None for x in strict.blocks)
    assert _block_threshold(np.array([[-1.0, 0.5], [0.5, -3.0]]), np.array([True, False]), 5.0) is None


def test_simulation_pin_only_v2_at_18():
    # Issue 12 / eq. (29): at eta = 18 > 13.67 only V2 is pinned and only V2 synchronises. Well below, at
    # eta = 1 (eps (14 + 1) = 4.5, under the eps ~ 0.4 where V2 locks uncontrolled, Fig. 4b), it does not.
    # (eq. 29 is sufficient, not sharp: at eta = 10 V2 already locks in this run.) Errors relative to the
    # attractor's scale.
    net = nepal_network()
    p = orbit_pattern(net)
    lorenz = get_model("lorenz")
    r = simulate(net, p, lorenz, X_TO_Y, 0.3, 18.0, clusters=[1], **SHORT)
    e = r.cluster_errors / r.scale
    assert e[1] < 1e-6 and e[0] > 0.1 and e[2] > 0.1
    same = simulate(net, p, lorenz, X_TO_Y, 0.3, [0.0, 18.0, 0.0, 0.0, 0.0], **SHORT)
    assert same.cluster_errors[1] / same.scale < 1e-6 and same.cluster_errors[0] / same.scale > 0.1
    weak = simulate(net, p, lorenz, X_TO_Y, 0.3, 1.0, clusters=[1], **SHORT)
    assert weak.cluster_errors[1] / weak.scale > 0.01
    every = simulate(net, p, lorenz, X_TO_Y, 0.3, 18.0, **SHORT)  # all pinned at 18 < 19.67: V1 stays out
    assert every.cluster_errors[1] / every.scale < 1e-6 and every.cluster_errors[2] / every.scale < 1e-6


def test_eta_sweep_of_the_pinned_clusters_only():
    net = nepal_network()
    p = orbit_pattern(net)
    res = sweep(net, p, get_model("lorenz"), X_TO_Y, parameter="eta", values=[1.0, 18.0], epsilon=0.3,
                clusters=[1], workers=1, **SHORT)
    rel = res.cluster_errors / np.nanmax(res.cluster_errors)
    assert rel[1, 1] < 1e-6 < rel[0, 1] and rel[1, 0] > 0.1 and rel[1, 2] > 0.1


def test_trajectory_thresholds_pin_only_the_listed_clusters():
    # engine.trajectory with partial control: V2 alone pinned has a threshold (near eq. 29's 13.67, the
    # trajectory-aware value is lower, errata 10 and Fig. 4d), V1 and V3 never synchronise.
    from engine.trajectory import trajectory_thresholds

    net = nepal_network()
    p = orbit_pattern(net)
    r = trajectory_thresholds(net, p, get_model("lorenz"), X_TO_Y, 0.3, eta_max=30.0, t_transient=50.0,
                              t_measure=200.0, clusters=[1])
    by_cluster = {c.cluster: c.eta for c in r.cluster_thresholds}
    assert by_cluster[0] is None and by_cluster[2] is None and 5.0 < by_cluster[1] < 8.3 / 0.3 - 14 + 2
    assert r.eta_induce is None
    with pytest.raises(InvalidInput) as err:
        trajectory_thresholds(net, p, get_model("lorenz"), X_TO_Y, 0.3, eta_max=30.0, clusters=[5])
    assert err.value.field == "clusters[0]"
