"""The kernels (engine.kernels): the generator's template drivers + per-model point functions, RK stages from a
tableau, expressions emitted by common subexpressions, a bounded cache, a killable compile."""

import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from engine import expressions as ex
from engine import kernels
from engine.kernels import cache, codegen
from engine.errors import InvalidInput
from engine.models import builtin_models, custom_model, get_model

ROOT = Path(__file__).resolve().parent.parent.parent
GOLDEN = Path(__file__).resolve().parent / "golden" / "lorenz_x_to_y.py.txt"
XY = np.array([[0, 0, 0], [1, 0, 0], [0, 0, 0]], dtype=float)


def nested_square(depth: int) -> str:
    t = "x"
    for _ in range(depth):
        t = f"({t})**2"
    return t


def test_lorenz_source_matches_the_golden_file():
    # Regenerate after an intended change of the generator with:
    #   python -c "...; open(GOLDEN, 'w').write(kernels.generate_source(get_model('lorenz'), XY))"
    assert kernels.generate_source(get_model("lorenz"), XY) == GOLDEN.read_text()


def test_only_point_functions_depend_on_the_model():
    # The drivers are literal template text: two models share every line outside their point functions
    # and neighbour sums.
    a = kernels.generate_source(get_model("lorenz"), XY)
    b = kernels.generate_source(get_model("rossler"), XY)
    assert codegen.MSF_DRIVER.split("{base_step}")[0].format(fm=codegen._fm(codegen.MSF_FASTMATH)) in a
    assert codegen.MSF_DRIVER.split("{base_step}")[0].format(fm=codegen._fm(codegen.MSF_FASTMATH)) in b
    tail = codegen.NETWORK_DRIVER.split("{network_step}")[1]
    assert tail in a and tail in b


def test_depth_20_powers_generate_a_few_lines():
    # issue 10: ((x**2)**2 ...)**2 at depth 20 was 7.3 MB of source per function (x**2 written as x*x with
    # x spelt twice); through temporaries it is one line per level, derivative included
    m = custom_model(["x"], {}, {"x": nested_square(20)})
    lines, _ = ex.emit_program([m.trees[0], m.jacobian[0][0]], {"x": "x0"})
    assert len(lines) <= 3 * 20 + 5
    assert kernels.check_source_size(m) < 5_000
    assert len(ex.to_text(m.trees[0])) < 400


@pytest.mark.parametrize("text", ["x**5 + x**-3 - 2*x**2.5 + abs(y)*x", "sin(x*y)**2 + cos(x*y)**2 * x",
                                  "exp(-(x - y)**2) / (1 + (x - y)**2)", nested_square(6) + " - y**4"])
def test_emitted_program_computes_the_tree(text):
    names = {"x", "y"}
    tree = ex.parse(text, names)
    exprs = [tree, ex.diff(tree, "x"), ex.diff(tree, "y")]
    lines, results = ex.emit_program(exprs, {"x": "x0", "y": "x1"})
    for x, y in [(0.7, 1.3), (1.1, -0.4), (0.3, 0.2)]:
        env = {"math": math, "x0": x, "x1": y}
        exec("\n".join(lines), env)  # our own generated code, from the validated tree
        for e, r in zip(exprs, results):
            assert eval(r, env) == pytest.approx(ex.evaluate(e, {"x": x, "y": y}), rel=1e-12, abs=1e-12)


def test_common_subexpressions_are_computed_once():
    tree = ex.parse("sin(x*y) + cos(x*y) + (x*y)**2", {"x", "y"})
    lines, _ = ex.emit_program([tree], {"x": "x0", "y": "x1"})
    assert sum(line.endswith("= x0 * x1") for line in lines) == 1


def test_oversized_kernels_are_refused_naming_the_field():
    terms = " + ".join(f"sin({k}.5*x*y + y)" for k in range(40))
    m = custom_model(["x", "y"], {}, {"x": terms, "y": "x"})
    size = kernels.check_source_size(m, limit=10**9)
    with pytest.raises(InvalidInput) as err:
        kernels.check_source_size(m, limit=size - 1, field="model.rhs")
    assert err.value.field == "model.rhs" and f"limit {size - 1}" in err.value.reason
    kernels.configure(max_source=size - 1)
    try:
        with pytest.raises(InvalidInput):
            kernels.generate_source(m, np.eye(2))
    finally:
        kernels.configure(max_source=kernels.MAX_SOURCE_CHARS)


def _step_lines(tab):
    return codegen.rk_step(tab, "x", lambda i, p: f"f({p})", point="X")


def _run_step(tab, h):
    env = {"axpy": lambda y, c, x: tuple(a + c * b for a, b in zip(y, x)),
           "add": lambda y, x: tuple(a + b for a, b in zip(y, x)),
           "scale": lambda x, c: tuple(c * a for a in x), "f": lambda x: tuple(-v for v in x), "x": (1.0,),
           "dt": h}
    exec("\n".join(_step_lines(tab)), env)
    return env["x"][0]


def test_an_rk_method_is_its_tableau():
    # One step of x' = -x: any 4-stage, 4th-order tableau gives the Taylor polynomial of exp(-h) to degree 4.
    h = 0.1
    taylor = 1 - h + h**2 / 2 - h**3 / 6 + h**4 / 24
    three_eighths = kernels.Tableau("3/8 rule", a=((), (1 / 3,), (-1 / 3, 1.0), (1.0, -1.0, 1.0)),
                                    b=(1 / 8, 3 / 8, 3 / 8, 1 / 8))
    heun = kernels.Tableau("Heun", a=((), (1.0,)), b=(0.5, 0.5))
    assert _run_step(kernels.RK4, h) == pytest.approx(taylor, rel=1e-15)
    assert _run_step(three_eighths, h) == pytest.approx(taylor, rel=1e-15)
    assert _run_step(heun, h) == pytest.approx(1 - h + h**2 / 2, rel=1e-15)
    # RK4's update: the exact small integers 1, 2, 2, 1 times dt / 6.0 (as hand-written RK4 rounds it)
    assert _step_lines(kernels.RK4)[-1] == "x = axpy(x, dt / 6.0, add(axpy(axpy(k1, 2.0, k2), 2.0, k3), k4))"
    assert any("axpy(axpy(x" in line for line in _step_lines(three_eighths))  # stage 3 uses k1 and k2


def test_network_step_comes_from_the_tableau():
    lines = codegen.network_step(kernels.RK4)
    assert sum("net_deriv(" in line for line in lines) == 4
    with pytest.raises(ValueError):  # stage 3 of the 3/8 rule needs k1: no low-storage form
        codegen.network_step(kernels.Tableau("3/8", a=((), (1 / 3,), (-1 / 3, 1.0), (1.0, -1.0, 1.0)),
                                             b=(1 / 8, 3 / 8, 3 / 8, 1 / 8)))


def test_the_memory_cache_is_lru_bounded(tmp_path, monkeypatch):
    monkeypatch.setenv("SYNCPIN_KERNEL_DIR", str(tmp_path))
    models = [custom_model(["u"], {}, {"u": f"-{k + 1}.25*u"}) for k in range(3)]
    kernels.configure(memory=2)
    try:
        mods = [kernels.load(m, np.eye(1)) for m in models[:2]]  # importing compiles nothing (lazy jit)
        kernels.load(models[0], np.eye(1))  # most recently used
        kernels.load(models[2], np.eye(1))
        keys = [kernels.kernel_key(m, np.eye(1)) for m in models]
        assert keys[0] in cache._LOADED and keys[2] in cache._LOADED and keys[1] not in cache._LOADED
        assert kernels.load(models[0], np.eye(1)) is mods[0]
    finally:
        kernels.configure(memory=64)


def test_the_disk_cache_is_lru_bounded(tmp_path, monkeypatch):
    monkeypatch.setenv("SYNCPIN_KERNEL_DIR", str(tmp_path))
    models = [custom_model(["u"], {}, {"u": f"-{k + 1}.5*u"}) for k in range(4)]
    kernels.configure(disk=2)
    try:
        for k, m in enumerate(models):
            kernels.load(m, np.eye(1))
            used = tmp_path / f"syncpin_k_{kernels.kernel_key(m, np.eye(1))}.used"
            os.utime(used, (1000.0 + k, 1000.0 + k))  # distinct last-use times
            if k == 1:
                kernels.load(models[0], np.eye(1))
                os.utime(tmp_path / f"syncpin_k_{kernels.kernel_key(models[0], np.eye(1))}.used", (2000.0, 2000.0))
        left = {p.name for p in tmp_path.glob("syncpin_k_*.py")}
        assert len(left) == 2
        # model 0 was used last before model 3 arrived; model 3 is the newest
        want = {f"syncpin_k_{kernels.kernel_key(models[i], np.eye(1))}.py" for i in (0, 3)}
        assert left == want
    finally:
        kernels.configure(disk=256)


def test_prepare_is_killed_on_stop_and_on_timeout(tmp_path, monkeypatch):
    monkeypatch.setenv("SYNCPIN_KERNEL_DIR", str(tmp_path))
    m = custom_model(["u", "v"], {"k": 2.0}, {"u": "v", "v": "-k*u + 0.37*v"})
    t0 = time.monotonic()
    with pytest.raises(kernels.CompileCancelled):
        kernels.prepare([(m, np.eye(2))], should_stop=lambda: time.monotonic() - t0 > 0.2)
    assert time.monotonic() - t0 < 5.0  # behavioural bound: the child was killed, not waited for
    with pytest.raises(kernels.CompileTimeout) as err:
        kernels.prepare([(m, np.eye(2))], timeout=0.2)
    assert err.value.field == "model" and "0.2 s" in err.value.reason
    assert not list(tmp_path.glob("*.ready"))


def test_prepare_compiles_in_a_child_and_load_then_hits_the_cache(tmp_path):
    code = f"""
import json, numpy as np
from engine.models import custom_model
from engine import kernels
m = custom_model(["u", "v"], {{"k": 2.0}}, {{"u": "v", "v": "-k*u - 0.1*v"}})
n = kernels.prepare([(m, np.eye(2))], parts=("msf",))
mod = kernels.load(m, np.eye(2))
kernels.warm(mod, ("msf",))
print(json.dumps({{"compiled": n, "hits": sum(mod.msf_run.stats.cache_hits.values()),
                  "misses": sum(mod.msf_run.stats.cache_misses.values())}}))
"""
    env = dict(os.environ, SYNCPIN_KERNEL_DIR=str(tmp_path))
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True,
                         check=True, timeout=300)
    import json

    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got == {"compiled": 1, "hits": 1, "misses": 0}
    assert len(list(tmp_path.glob("*.msf.ready"))) == 1


@pytest.mark.timeout(900)  # compiles the MSF kernel of every built-in twice (16 with the phase models)
def test_warm_builtins_then_a_new_process_loads_without_compiling(tmp_path, monkeypatch):
    monkeypatch.setenv("SYNCPIN_KERNEL_DIR", str(tmp_path))
    env = dict(os.environ)
    # One kernel the compiler refuses (its source file spoiled before the warm-up) must not leave the
    # other twelve cold: they are retried one by one, and the failure carries the compiler's output.
    warm = """
import sys
from engine import kernels
try:
    print(kernels.warm_builtins(parts=('msf',), which='diagonal'))
except kernels.CompileFailed as exc:
    print("failed", exc.field, exc.returncode, "|", exc.reason, file=sys.stderr)
    print(exc.output, file=sys.stderr)
    sys.exit(3)
"""
    m = get_model("logistic")
    spoiled, _ = cache._paths(kernels.kernel_key(m, np.ones((1, 1))))
    spoiled.write_text("def msf_run(:\n")
    out = subprocess.run([sys.executable, "-c", warm], cwd=ROOT, env=env, timeout=900, capture_output=True,
                         text=True)
    assert out.returncode == 3, out.stderr
    # 'diagonal': one Gamma per state component of each built-in (lorenz, rossler, hindmarsh_rose, chua: 3;
    # logistic, kuramoto: 1; swing: 2), MSF kernels only (the default couplings are warmed for 'net')
    expected = sum(len(m["state"]) for m in builtin_models())
    assert f"failed kernel_warm 1 | 1 of {expected} built-in kernels" in out.stderr and "'logistic'" in out.stderr
    assert "SyntaxError" in out.stderr  # the child's own traceback, for the operator's log
    assert len(list(tmp_path.glob("*.msf.ready"))) == expected - 1
    spoiled.unlink()  # the next warm-up compiles only what is missing
    out = subprocess.run([sys.executable, "-c", warm], cwd=ROOT, env=env, timeout=900, capture_output=True,
                         text=True)
    assert out.returncode == 0, out.stderr
    assert len(list(tmp_path.glob("*.msf.ready"))) == expected
    code = """
import numpy as np
from engine.models import get_model
from engine.msf import lyapunov_curve
from engine import kernels
m = get_model("rossler"); g = np.zeros((3, 3)); g[0, 0] = 1
lyapunov_curve(m, g, np.linspace(0, 5, 4), t_transient=1, t_measure=2)
mod = kernels.load(m, g)
print(sum(mod.msf_run.stats.cache_misses.values()), sum(mod.msf_run.stats.cache_hits.values()))
"""
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True,
                         check=True, timeout=300)
    assert out.stdout.split() == ["0", "1"]


def test_msf_lane_alone_equals_lane_in_a_grid():
    # MSF_FASTMATH: a sigma's exponent must not depend on the grid it is computed in (to well below the
    # batch standard error, which is ~1e-3 here)
    m = get_model("lorenz")
    from engine.msf import lyapunov_curve

    grid = np.linspace(0.0, 20.0, 81)
    many, _, _ = lyapunov_curve(m, XY, grid, t_transient=5, t_measure=20)
    for k in (0, 33, 80):
        one, _, _ = lyapunov_curve(m, XY, grid[k:k + 1], t_transient=5, t_measure=20)
        assert one[0] == pytest.approx(many[k], rel=1e-9, abs=1e-12)


def test_accumulate_errors_takes_an_empty_cluster_in_every_compilation():
    # warm() calls it with dummy arguments. With an empty cluster the old code divided by zero, which numba's
    # python error model raised or not depending on where LLVM put the division: in some processes the
    # warm-up's child then failed and the network kernels stayed cold (issue 10). The Python function is
    # the semantics every compilation must keep, so it is what is checked here.
    X = np.arange(12, dtype=float).reshape(4, 3, 1)
    ERR, SCR = np.zeros((5, 1)), np.zeros(1)
    cl_ptr = np.array([0, 0, 4], dtype=np.int64)  # cluster 0 empty, cluster 1 = nodes 0..3
    with np.errstate(all="raise"):  # a division by zero must not happen at all, whatever the error model
        kernels.accumulate_errors.py_func(X, 0, cl_ptr, np.arange(4, dtype=np.int64), 4, 0, ERR, SCR)
    xs = X[:, 0, 0]
    assert ERR[0, 0] == 0.0 and ERR[1, 0] == pytest.approx(np.abs(xs - xs.mean()).mean())
    assert ERR[4, 0] == pytest.approx(np.abs(xs - xs.mean()).mean())  # the network error
    kernels.accumulate_errors(X, 0, cl_ptr, np.arange(4, dtype=np.int64), 4, 0, ERR * 0, SCR)  # compiled: no raise


def _linear_network():
    """u_i' = -k_i u_i on three nodes with weighted links and pins: eqs. (3)-(4) are then linear, and one
    RK4 step is exactly the degree-4 Taylor polynomial of exp(h J) applied to the state."""
    m = custom_model(["u"], {"k": 0.7}, {"u": "-k*u"})
    k = np.array([0.7, 0.9, 0.5])
    A = np.array([[0.0, 0.4, 0.0], [0.0, 0.0, 0.0], [-0.3, 0.0, 0.0]])  # node 0 hears node 1, node 2 node 0
    pin = np.array([1, 1, 0], dtype=np.int64)  # node 1 pins to itself (no eta term)
    return m, k, A, pin


def test_run_network_integrates_eqs_3_4_and_adds_the_errors_on_its_instants():
    m, k, A, pin = _linear_network()
    mod = kernels.load(m, np.eye(1))
    rows, cols = np.nonzero(A)
    system = kernels.System(params=np.ascontiguousarray(k[:, None]), indptr=np.array([0, 1, 1, 2], dtype=np.int64),
                            indices=cols.astype(np.int64), weights=A[rows, cols], pin=pin)
    eps, eta = np.array([0.5, 1.0, 0.2]), np.array([0.0, 2.0, 1.5])
    x0 = np.array([1.0, -2.0, 0.5])
    X = np.ascontiguousarray(np.repeat(x0[:, None, None], 3, axis=2))
    cl_ptr, cl_idx = np.array([0, 2, 3], dtype=np.int64), np.array([0, 2, 1], dtype=np.int64)
    ERR, count = np.zeros((5, 3)), np.zeros(1, dtype=np.int64)
    # every 2nd step counted from step0 = 1 already measured: after steps 1, 3 and 5 of this call
    measurement = kernels.Measurement(every=2, step0=1, observable=0, cl_ptr=cl_ptr, cl_idx=cl_idx, n_nodes=3,
                                      n_ctrl=0, errors=ERR, count=count)
    dt, n = 0.05, 5
    status = kernels.run_network(mod, system, kernels.lanes(X, eps, eta), measurement, dt=dt, n_steps=n)
    assert status == 0 and count[0] == 3
    pins = np.zeros((3, 3))
    pins[np.arange(3), pin] = 1.0
    for lane in range(3):
        J = -np.diag(k) + eps[lane] * (A + eta[lane] * (pins - np.eye(3)))
        hJ = dt * J
        R = sum(np.linalg.matrix_power(hJ, j) / math.factorial(j) for j in range(5))
        xs = [np.linalg.matrix_power(R, s) @ x0 for s in range(n + 1)]
        assert X[:, 0, lane] == pytest.approx(xs[n], rel=1e-13)
        sampled = [xs[s] for s in (1, 3, 5)]
        cluster0 = sum(np.abs(x[[0, 2]] - x[[0, 2]].mean()).sum() / 2 for x in sampled)
        network = sum(np.abs(x - x.mean()).sum() / 3 for x in sampled)
        assert ERR[:, lane] == pytest.approx([cluster0, 0.0, 0.0, 0.0, network], rel=1e-12)


def test_the_warm_up_compiles_the_one_signature_every_engine_caller_uses():
    # numba compiles one version per combination of argument types: a caller whose tuple fields differ in
    # type from warm()'s would compile again at its first call (seconds) instead of using the warm kernel
    from engine.examples import SIX_NODE_PATTERNS, six_node_network
    from engine.patterns import given_pattern
    from engine.simulate import simulate, sweep
    from engine.trajectory import trajectory_thresholds

    m, _, _, _ = _linear_network()
    mod = kernels.load(m, np.eye(1))
    kernels.warm(mod, ("net",))
    assert len(mod.net_run.signatures) == 1
    net = six_node_network()
    pat = given_pattern(net, SIX_NODE_PATTERNS["S1"])
    simulate(net, pat, m, np.eye(1), 0.5, 1.0, t_transient=0.1, t_measure=0.2, noise=0.01, mismatch=0.1)
    sweep(net, pat, m, np.eye(1), parameter="epsilon", values=[0.1, 0.2], t_transient=0.1, t_measure=0.2)
    trajectory_thresholds(net, pat, m, np.eye(1), 0.5, eta_max=2.0, grid=3, t_transient=0.1, t_measure=1.0,
                          run_transient=None, seeds=[0])
    assert len(mod.net_run.signatures) == 1, mod.net_run.signatures


def test_a_kernel_file_holds_only_what_its_key_hashes():
    # the key is the hash of the generated text: two models of one structure (the name differs) share one
    # kernel, and a different coupling is a different kernel
    a = custom_model(["u", "v"], {"k": 2.0}, {"u": "v", "v": "-k*u"}, name="first")
    b = custom_model(["p", "q"], {"c": 5.0}, {"p": "q", "q": "-c*p"}, name="second")
    assert kernels.generate_source(a, np.eye(2)) == kernels.generate_source(b, np.eye(2))
    assert kernels.kernel_key(a, np.eye(2)) == kernels.kernel_key(b, np.eye(2))
    assert kernels.kernel_key(a, np.eye(2)) != kernels.kernel_key(a, np.ones((2, 2)))
