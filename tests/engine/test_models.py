"""Node models: built-ins with the paper's defaults, user models, Jacobians, compiled kernels."""

import numpy as np
import pytest

from engine import kernels
from engine.errors import InvalidInput
from engine.models import NodeModel, builtin_models, custom_model, get_model


def test_builtins_are_listed_with_their_defaults():
    models = {m["name"]: m for m in builtin_models()}
    assert set(models) == {"lorenz", "rossler", "hindmarsh_rose", "chua", "logistic", "kuramoto", "swing"}
    # Sec. IV.A: Lorenz (10, 35, 8/3); eq. (30): HR (1, 3, 1, 5, 6e-3, 4) with I = 3.2 (syncpin.wire)
    assert models["lorenz"]["params"] == pytest.approx({"sigma": 10.0, "rho": 35.0, "beta": 8.0 / 3.0})
    assert models["hindmarsh_rose"]["params"] == pytest.approx(
        {"a": 1.0, "b": 3.0, "c": 1.0, "d": 5.0, "r": 0.006, "s": 4.0, "I": 3.2})
    assert models["logistic"]["discrete"] is True
    assert all(m["discrete"] is False for n, m in models.items() if n != "logistic")
    assert models["lorenz"]["state"] == ["x", "y", "z"]
    for m in models.values():
        assert set(m["rhs"]) == set(m["state"]) and m["description"]


def test_parameters_are_overridable_and_checked():
    m = get_model("rossler", {"c": 7})
    assert m.params["c"] == 7.0 and get_model("rossler").params["c"] != 7.0
    with pytest.raises(InvalidInput) as err:
        get_model("rossler", {"k": 1.0})
    assert err.value.field == "model.params.k"
    with pytest.raises(InvalidInput) as err:
        get_model("lorenz", {"rho": float("nan")})
    assert err.value.field == "model.params.rho"
    with pytest.raises(InvalidInput) as err:
        get_model("duffing")
    assert err.value.field == "model.name"


@pytest.mark.parametrize("name", ["lorenz", "rossler", "hindmarsh_rose", "chua", "logistic", "kuramoto", "swing"])
def test_jacobians_match_finite_differences(name):
    m = get_model(name)
    rng = np.random.default_rng(3)
    for _ in range(5):
        x = rng.uniform(0.1, 0.9, m.dim) if m.discrete else rng.uniform(-3, 3, m.dim)
        J = np.array(m.evaluate_jacobian(x))
        fd = np.empty_like(J)
        for b in range(m.dim):
            h = np.zeros(m.dim)
            h[b] = 1e-6
            fd[:, b] = (np.array(m.evaluate(x + h)) - np.array(m.evaluate(x - h))) / 2e-6
        np.testing.assert_allclose(J, fd, rtol=1e-6, atol=1e-6)


def test_lorenz_right_hand_side_is_the_papers():
    m = get_model("lorenz")
    x, y, z = 1.5, -2.0, 20.0
    # Sec. IV.A: (alpha (y - x), r x - y - x z, x y - b z)
    assert m.evaluate([x, y, z]) == pytest.approx([10 * (y - x), 35 * x - y - x * z, x * y - 8 / 3 * z])


@pytest.mark.parametrize("name", ["lorenz", "hindmarsh_rose", "chua", "logistic"])
def test_compiled_rhs_equals_the_tree(name, tmp_path, monkeypatch):
    m = get_model(name)
    mod = kernels.load(m, np.eye(m.dim))
    x = np.linspace(0.2, 0.7, m.dim)
    np.testing.assert_allclose(mod.rhs(x, np.array(m.param_values)), m.evaluate(x), rtol=1e-13)


def test_custom_model_validation_names_the_field():
    ok = dict(state=["x", "y"], params={"k": 1.0}, rhs={"x": "y", "y": "-k*x"})
    assert isinstance(custom_model(**ok), NodeModel)
    cases = [
        (dict(ok, state=[]), "model.state"),
        (dict(ok, state=["x", "x"]), "model.state"),
        (dict(ok, state=["x", "import"]), "model.state[1]"),
        (dict(ok, rhs={"x": "y"}), "model.rhs.y"),
        (dict(ok, rhs={"x": "y", "y": "-k*x", "w": "1"}), "model.rhs.w"),
        (dict(ok, rhs={"x": "y", "y": "os.system('ls')"}), "model.rhs.y"),
        (dict(ok, params={"x": 1.0}), "model.params.x"),
        (dict(ok, params={"k": "one"}), "model.params.k"),
        (dict(ok, params={"k": float("inf")}), "model.params.k"),
    ]
    for kwargs, fieldname in cases:
        with pytest.raises(InvalidInput) as err:
            custom_model(**kwargs)
        assert err.value.field == fieldname, kwargs


def test_custom_lorenz_compiles_to_the_same_kernel_as_the_builtin():
    user = custom_model(["x", "y", "z"], {"sigma": 10.0, "rho": 35.0, "beta": 8 / 3},
                        {"x": "sigma*(y - x)", "y": "x*(rho - z) - y", "z": "x*y - beta*z"})
    assert user.structure_key == get_model("lorenz").structure_key


def test_generated_source_contains_no_user_text():
    m = custom_model(["zeta_state"], {"qwerty_param": 1.0}, {"zeta_state": "-qwerty_param*zeta_state"},
                     name="x\nimport os")
    src = kernels.generate_source(m, np.eye(1))
    assert "import os" not in src and "qwerty" not in src and "zeta" not in src
