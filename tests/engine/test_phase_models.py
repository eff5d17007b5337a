"""Phase and grid models (``kuramoto``, ``swing``) and periodic state components: the models' equations,
their catalogue entries, validation of ``periodic``, and the wrapped distances in (-pi, pi] of the errors
(engine.kernels.runtime.accumulate_errors), the attractor's scale (engine.simulate.mean_difference) and
the wrap itself, tested at +-pi."""
import math

import numpy as np
import pytest

from engine import kernels
from engine.errors import InvalidInput
from engine.models import builtin_models, coupling_or_default, custom_model, get_model, wrap
from engine.simulate import mean_difference

TWO_PI = 2.0 * math.pi


def test_swing_is_the_second_order_kuramoto_per_unit_inertia():
    # M theta'' + D theta' = P (+ the coupling, which enters omega' as eps sum w sin(theta_j - theta_i))
    m = get_model("swing", {"M": 2.0, "D": 0.5, "P": 1.5})
    theta, omega = 0.3, -0.7
    assert m.evaluate([theta, omega]) == pytest.approx([omega, (1.5 - 0.5 * omega) / 2.0])
    assert m.periodic == ("theta",) and m.periodic_mask == (True, False)
    assert m.default_coupling == {"g": {"omega": "sin(theta_d)"}}
    k = get_model("kuramoto", {"omega": 0.25})
    assert k.evaluate([1.0]) == pytest.approx([0.25])
    assert k.default_coupling == {"g": {"theta": "sin(theta_d)"}}
    # angles start anywhere on the circle
    assert m.initial[0] == pytest.approx((-math.pi, math.pi)) and k.initial[0] == pytest.approx((-math.pi, math.pi))


def test_catalogue_lists_periodic_components_and_default_couplings():
    models = {m["name"]: m for m in builtin_models()}
    assert models["swing"]["periodic"] == ["theta"] and models["kuramoto"]["periodic"] == ["theta"]
    assert models["swing"]["params"] == pytest.approx({"M": 1.0, "D": 1.0, "P": 0.0})
    assert models["lorenz"]["periodic"] == [] and models["lorenz"]["default_coupling"] is None
    assert models["swing"]["default_coupling"] == {"g": {"omega": "sin(theta_d)"}}


def test_default_coupling_is_used_only_when_the_request_omits_it():
    swing, lorenz = get_model("swing"), get_model("lorenz")
    assert coupling_or_default(swing, None) == {"g": {"omega": "sin(theta_d)"}}
    assert coupling_or_default(swing, [[0, 0], [1, 0]]) == [[0, 0], [1, 0]]
    with pytest.raises(InvalidInput) as err:
        coupling_or_default(lorenz, None, field="stability.coupling")
    assert err.value.field == "stability.coupling" and "no default coupling" in err.value.reason


def test_custom_periodic_components_are_validated():
    m = custom_model(["phi", "r"], {"w": 1.0}, {"phi": "w", "r": "-r"}, periodic=["phi"])
    assert m.periodic == ("phi",) and m.period(0) == pytest.approx(TWO_PI) and m.period(1) == 0.0
    assert m.initial == ((-math.pi, math.pi), (-1.0, 1.0))
    with pytest.raises(InvalidInput) as err:
        custom_model(["phi"], {"w": 1.0}, {"phi": "w"}, periodic=["w"])  # a parameter, not a state
    assert err.value.field == "model.periodic[0]" and "not a state variable" in err.value.reason
    with pytest.raises(InvalidInput) as err:
        custom_model(["phi", "r"], {}, {"phi": "1", "r": "-r"}, periodic=["phi", "phi"])
    assert err.value.field == "model.periodic[1]"


def test_wrap_is_into_minus_pi_pi_closed_above():
    assert wrap(math.pi) == pytest.approx(math.pi)
    assert wrap(-math.pi) == pytest.approx(math.pi)
    assert wrap((math.pi - 0.01) - (-math.pi + 0.01)) == pytest.approx(-0.02)
    d = np.linspace(-20, 20, 4001)
    w = wrap(d)
    assert np.all(w > -math.pi) and np.all(w <= math.pi + 1e-12)
    turns = (d - w) / TWO_PI  # the same angle: whole turns apart
    np.testing.assert_allclose(turns, np.round(turns), atol=1e-9)
    assert wrap(5.0, 0.0) == 5.0  # not periodic: unchanged


def _errors(values, period, controller=None):
    """accumulate_errors of one cluster of the given nodes (and a controller), one lane: (cluster,
    controller, network)."""
    n = len(values)
    X = np.array(list(values) + ([] if controller is None else [controller]), dtype=np.float64).reshape(-1, 1, 1)
    ERR, SCR = np.zeros((3, 1)), np.empty(1)
    kernels.accumulate_errors(X, 0, np.array([0, n]), np.arange(n), n, 0 if controller is None else 1, ERR, SCR,
                              float(period))
    return ERR[:, 0]


def test_errors_across_the_wrap_are_the_wrapped_distance():
    # a pair at pi - 0.01 and -pi + 0.01 is 0.02 apart on the circle: each is 0.01 from their mean (pi),
    # exactly the errors of the pair (0, 0.02), not of two angles 2 pi - 0.02 apart
    across = _errors([math.pi - 0.01, -math.pi + 0.01], TWO_PI, controller=math.pi - 0.01)
    away = _errors([0.0, 0.02], TWO_PI, controller=0.0)
    np.testing.assert_allclose(across, away, atol=1e-12)
    np.testing.assert_allclose(across, [0.01, 0.01, 0.01], atol=1e-12)
    # the same values as plain numbers are far apart: the wrap is what makes them close
    plain = _errors([math.pi - 0.01, -math.pi + 0.01], 0.0, controller=math.pi - 0.01)
    np.testing.assert_allclose(plain, [math.pi - 0.01] * 2 + [math.pi - 0.01], atol=1e-12)
    # whole turns do not count: a node 4 pi + 0.02 ahead is 0.02 ahead
    np.testing.assert_allclose(_errors([1.0, 1.0 + 4 * math.pi + 0.02], TWO_PI), [0.01, 0.0, 0.01], atol=1e-12)


def test_periodic_errors_of_a_spread_group_are_wrapped_distances_to_its_mean():
    rng = np.random.default_rng(5)
    base = rng.uniform(-math.pi, math.pi)
    spread = rng.uniform(-1.0, 1.0, 7)  # within half a period of each other: the mean is well defined
    turns = rng.integers(-3, 4, 7) * TWO_PI
    vals = base + spread + turns
    mean = base + spread.mean()
    expected = np.mean(np.abs(spread - spread.mean()))
    err = _errors(vals, TWO_PI, controller=mean + 2 * TWO_PI)
    np.testing.assert_allclose(err, [expected, expected, expected], atol=1e-12)


def test_circular_mean_difference_is_the_brute_force_one():
    rng = np.random.default_rng(0)
    for z in (rng.uniform(-10, 10, 300), rng.normal(3.0, 0.1, 200), np.array([math.pi - 0.01, -math.pi + 0.01])):
        d = np.abs(wrap(z[:, None] - z[None, :]))
        brute = d[np.triu_indices(z.size, 1)].mean()
        assert mean_difference(z, TWO_PI) == pytest.approx(brute, rel=1e-12, abs=1e-14)
    # uniform phases: E|wrap(X - Y)| = pi/2
    assert mean_difference(np.linspace(0, TWO_PI, 4000, endpoint=False), TWO_PI) == pytest.approx(math.pi / 2,
                                                                                                  rel=1e-3)
    # not periodic: Gini's mean difference as before
    z = rng.uniform(0, 1, 50)
    assert mean_difference(z) == pytest.approx(np.abs(z[:, None] - z[None, :])[np.triu_indices(50, 1)].mean())
