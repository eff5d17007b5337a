"""One set of numbers (issue 18, item 7): the S3 experiment of Fig. 3(f) is defined once
(``engine.examples.S3_EXPERIMENT``), the README's SDK snippet, ``clients/python/examples/six_node.py`` and the
web app's ``six-node-s3`` example run it with those settings, and the measured values the README prints are
what a run of it gives here (the engine's own sweep and verification, the code the workers run).

Before, the README text said 5.7 / 8.6 (the paper's Fig. 3(f)), its snippet gave 6.0 / 9.0 (seed 0, a grid of
0.5) and six_node.py 5.25 / 8.25 (seed 1, a grid of 0.25, transient and window 200): three experiments."""
from __future__ import annotations

import ast
import importlib.util
import re
from pathlib import Path

import numpy as np

from engine.examples import S3_EXPERIMENT, six_node_network
from engine.models import get_model
from engine.patterns import given_pattern
from engine.simulate import RELATIVE_TOLERANCE, sweep
from engine.verification import Experiment, verify_sweep

ROOT = Path(__file__).resolve().parents[2]
X_TO_Y = np.array([[0, 0, 0], [1, 0, 0], [0, 0, 0]], float)


def sdk_snippet() -> str:
    text = (ROOT / "README.md").read_text()
    return re.search(r"## The SDK\n.*?```python\n(.*?)```", text, re.S).group(1)


def readme_settings(block: str) -> dict:
    """The S3 sweep's settings as the README's snippet writes them."""
    lo, hi, num = re.search(r'sweep=\("eta", syncpin\.linspace\(([\d.]+), ([\d.]+), (\d+)\)\)', block).groups()
    seeds = ast.literal_eval(re.search(r"seeds=(\[[\d, ]+\])", block).group(1))
    call = re.search(r"api\.simulate\((.*?)\)\n", block, re.S).group(1)
    return {"eta": (float(lo), float(hi), int(num)), "seeds": tuple(seeds),
            "t_transient": float(re.search(r"t_transient=([\d.]+)", call).group(1)),
            "t_measure": float(re.search(r"t_measure=([\d.]+)", call).group(1)),
            "epsilon": float(re.search(r"epsilon=([\d.]+)", call).group(1)),
            "pattern": ast.literal_eval(re.search(r"^S3 = (\[.*\])$", block, re.M).group(1))}


def readme_numbers(block: str) -> dict:
    """What the snippet's comments say the run prints: the medians, then the spreads."""
    medians = re.search(r"print\(r\.measured\.eta_induce, r\.measured\.eta_control\)\s+# ([\d.]+) ([\d.]+)", block)
    spreads = re.search(r"print\(r\.measured\.spread\.eta_induce, r\.measured\.spread\.eta_control\)\s+"
                        r"# (\[[\d., ]+\]) (\[[\d., ]+\])", block)
    return {"eta_induce": float(medians.group(1)), "eta_control": float(medians.group(2)),
            "spread_induce": ast.literal_eval(spreads.group(1)), "spread_control": ast.literal_eval(spreads.group(2))}


def test_the_readme_snippet_runs_the_s3_experiment():
    got = readme_settings(sdk_snippet())
    want = {k: S3_EXPERIMENT[k] for k in got}
    assert got == want
    assert S3_EXPERIMENT["relative_tolerance"] == RELATIVE_TOLERANCE  # the snippet leaves the default


def test_six_node_example_and_web_app_run_the_s3_experiment():
    spec = importlib.util.spec_from_file_location("six_node", ROOT / "clients" / "python" / "examples" / "six_node.py")
    six = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(six)  # defines constants and main(); runs nothing
    assert six.S3_EXPERIMENT == {k: S3_EXPERIMENT[k] for k in six.S3_EXPERIMENT}
    assert set(six.S3_EXPERIMENT) >= {"eta", "seeds", "t_transient", "t_measure", "epsilon"}
    from service.api.web import EXAMPLES

    web = EXAMPLES["six-node-s3"]
    assert web["pattern"] == {"kind": "clusters", "clusters": S3_EXPERIMENT["pattern"]}
    assert web["epsilon"] == S3_EXPERIMENT["epsilon"] and web["sigma_c"] == S3_EXPERIMENT["sigma_c"]
    sw = web["sweep"]
    assert (sw["from"], sw["to"], sw["num"]) == S3_EXPERIMENT["eta"]
    assert tuple(sw["seeds"]) == S3_EXPERIMENT["seeds"]
    assert (sw["t_transient"], sw["t_measure"]) == (S3_EXPERIMENT["t_transient"], S3_EXPERIMENT["t_measure"])


def run_s3() -> dict:
    """The S3 experiment, run: one sweep per seed, the verification's medians and spreads."""
    e = S3_EXPERIMENT
    net = six_node_network()
    pattern = given_pattern(net, e["pattern"])
    model = get_model("lorenz")
    values = np.linspace(*e["eta"])
    experiment = Experiment(network=net, pattern=pattern, model=model, coupling=X_TO_Y, epsilon=e["epsilon"],
                            eta=0.0, parameter="eta", values=tuple(values), seeds=e["seeds"],
                            t_transient=e["t_transient"], t_measure=e["t_measure"], predict_trajectory=False)
    points = {}
    for seed in e["seeds"]:
        got = points.setdefault(seed, [])
        sweep(net, pattern, model, X_TO_Y, parameter="eta", values=values, epsilon=e["epsilon"], eta=0.0,
              t_transient=e["t_transient"], t_measure=e["t_measure"], seed=seed, on_point=got.append)
    m = verify_sweep(experiment, points).measured
    return {"eta_induce": m.eta_induce, "eta_control": m.eta_control,
            "spread_induce": list(m.spread.eta_induce), "spread_control": list(m.spread.eta_control)}


def grid_step() -> float:
    lo, hi, num = S3_EXPERIMENT["eta"]
    return (hi - lo) / (num - 1)


def assert_within_a_step(got: dict, want: dict) -> None:
    """Every number within one step of the eta grid of the README's. Each is a swept value, but the chaotic
    runs amplify the last bit of the compiled kernel's arithmetic (LLVM's code for a changed kernel, another
    CPU's vector width), which moves a seed's lock by a grid step now and then (seen here: a build that
    changed only the error measurement moved two seeds of five by 0.25 and 0.5, the medians not)."""
    step = grid_step()
    flat = lambda d: [d["eta_induce"], d["eta_control"], *d["spread_induce"], *d["spread_control"]]
    assert np.all(np.abs(np.subtract(flat(got), flat(want))) <= step + 1e-12), (got, want)


def test_the_readme_prints_what_the_s3_experiment_measures():
    assert_within_a_step(run_s3(), readme_numbers(sdk_snippet()))
