"""Master stability function (eq. 10): systems with known answers, the paper's Lorenz sigma_c, parameters
passing through, caching, bad input, and divergence reported as such."""

import math

import numpy as np
import pytest

from engine.errors import InvalidInput, SyncpinError
from engine.models import custom_model, get_model
from engine.msf import ModelDiverged, master_stability

X_TO_Y = [[0, 0, 0], [1, 0, 0], [0, 0, 0]]  # Sec. IV.A: H([x, y, z]) = [0, x, 0]
X_TO_X = [[1, 0, 0], [0, 0, 0], [0, 0, 0]]


def test_lorenz_x_to_y_sigma_c():
    # Sec. IV.A quotes sigma_c ~ 8.3; docs/paper-notes.md erratum 10: a careful computation gives 8.1-8.2.
    r = master_stability(get_model("lorenz"), X_TO_Y)  # defaults: (0, 20), 81 points, 100 + 1000
    assert 8.0 <= r.sigma_c <= 8.4
    assert r.stable_intervals == ((r.sigma_c, None),)
    assert 0 < r.sigma_c_uncertainty < 0.3
    assert np.all(np.isfinite(r.exponent)) and np.all(r.stderr > 0)
    # Lambda(0) is the largest Lyapunov exponent of the Lorenz system at rho = 35 (~1.0-1.1)
    assert 0.9 < r.exponent[0] < 1.2


def test_linear_oscillator_has_the_closed_form_exponent():
    # u' = v, v' = -u, Gamma = e1 e1^T: Lambda(sigma) = max Re eig([[-sigma, 1], [-1, 0]])
    #   = -sigma/2 for sigma <= 2, (-sigma + sqrt(sigma^2 - 4)) / 2 beyond.
    model = custom_model(["u", "v"], {}, {"u": "v", "v": "-u"})
    r = master_stability(model, [[1, 0], [0, 0]], sigma_range=(0.2, 4.0), num_points=20, t_transient=20,
                         t_measure=400)
    s = r.sigma
    exact = np.where(s <= 2, -s / 2, (-s + np.sqrt(np.maximum(s * s - 4, 0))) / 2)
    # near sigma = 2 (a double eigenvalue) the finite-time estimate converges like log(t)/t
    far = np.abs(s - 2) > 0.3
    np.testing.assert_allclose(r.exponent[far], exact[far], atol=0.02)
    assert r.sigma_c == pytest.approx(0.2)  # stable from the start of the range on: only a bound
    assert r.sigma_c_uncertainty is None and "at most" in r.reasons["sigma_c"]


def test_logistic_map_closed_form_and_bounded_interval():
    # maps as maps: dy' = (1 - sigma) f'(s) dy, Lambda = ln 2 + ln|1 - sigma| at r = 4,
    # stable for sigma in (1/2, 3/2): a bounded interval, so no sigma_c.
    r = master_stability(get_model("logistic"), [[1.0]], sigma_range=(0.0, 2.0), num_points=41,
                         t_transient=100, t_measure=20000)
    s = r.sigma
    away = np.abs(s - 1) > 1e-9
    np.testing.assert_allclose(r.exponent[away], math.log(2) + np.log(np.abs(1 - s[away])), atol=0.01)
    assert r.exponent[~away][0] < -10  # sigma = 1 collapses the tangent vector: clamped, finite
    assert np.all(np.isfinite(r.exponent))
    assert len(r.stable_intervals) == 1 and r.sigma_c is None and "bounded" in r.reasons["sigma_c"]
    lo, hi = r.stable_intervals[0]
    assert lo == pytest.approx(0.5, abs=0.01) and hi == pytest.approx(1.5, abs=0.01)


def test_rossler_parameters_pass_through():
    # Rossler a = b = 0.2, x -> x coupling: c = 9 gives (0.186, 4.614) (Barahona & Pecora 2002; the
    # example interval of syncpin.wire); c = 7 gives a different interval.
    opts = dict(sigma_range=(0.0, 6.0), num_points=31, t_transient=200, t_measure=1000)
    r9 = master_stability(get_model("rossler", {"c": 9.0}), X_TO_X, **opts)
    r7 = master_stability(get_model("rossler", {"c": 7.0}), X_TO_X, **opts)
    (lo9, hi9), = r9.stable_intervals
    (lo7, hi7), = r7.stable_intervals
    assert lo9 == pytest.approx(0.186, abs=0.06) and hi9 == pytest.approx(4.614, abs=0.15)
    assert abs(hi9 - hi7) > 0.08
    assert r9.sigma_c is None and r7.sigma_c is None


def test_hindmarsh_rose_eq30_crosses_near_one():
    # docs/paper-notes.md erratum 11: the MSF of eq. (30) as printed crosses zero near sigma ~ 1 (x -> x coupling)
    r = master_stability(get_model("hindmarsh_rose"), X_TO_X, sigma_range=(0, 5), num_points=21,
                         t_transient=100, t_measure=1000)
    assert 0.5 < r.sigma_c < 1.5


def test_results_are_cached_and_seeded():
    m = get_model("lorenz")
    a = master_stability(m, X_TO_Y, num_points=11, t_measure=100)
    assert master_stability(m, X_TO_Y, num_points=11, t_measure=100) is a
    b = master_stability(m, X_TO_Y, num_points=11, t_measure=100, seed=1)
    assert b is not a and not np.array_equal(a.exponent, b.exponent)
    c = master_stability(get_model("lorenz", {"rho": 28.0}), X_TO_Y, num_points=11, t_measure=100)
    assert not np.array_equal(a.exponent, c.exponent)


@pytest.mark.parametrize(
    "kwargs, fieldname",
    [
        (dict(coupling=[[1, 0], [0, 1]]), "coupling"),
        (dict(coupling=np.zeros((3, 3))), "coupling"),
        (dict(coupling=[[float("nan")] * 3] * 3), "coupling"),
        (dict(sigma_range=(5, 1)), "sigma_range"),
        (dict(sigma_range="ab"), "sigma_range"),
        (dict(num_points=1), "num_points"),
        (dict(num_points=10**6), "num_points"),
        (dict(t_measure=-1.0), "t_measure"),
        (dict(t_transient=float("inf")), "t_transient"),
        (dict(t_measure=1e9), "t_measure"),
        (dict(dt=1.0), "dt"),
    ],
)
def test_bad_settings_name_the_field(kwargs, fieldname):
    args = dict(coupling=X_TO_Y)
    args.update(kwargs)
    with pytest.raises(InvalidInput) as err:
        master_stability(get_model("lorenz"), **args)
    assert err.value.field == fieldname


@pytest.mark.parametrize("rhs", ["x**2 + 1", "1 / (x - x)", "sqrt(x - 10)", "log(0*x)"])
def test_a_diverging_user_model_is_reported_not_crashed(rhs):
    # blow-up, division by zero, domain errors: all end as non-finite states, reported as ModelDiverged
    blowup = custom_model(["x"], {}, {"x": rhs})
    with pytest.raises(ModelDiverged) as err:
        master_stability(blowup, [[1.0]], num_points=5, t_transient=10, t_measure=10)
    assert err.value.field == "model" and "diverged" in err.value.reason
    # an algorithmic failure, not bad input: its own branch of engine.errors (issue 21 item 6)
    assert isinstance(err.value, SyncpinError) and not isinstance(err.value, InvalidInput)
