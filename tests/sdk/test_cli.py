"""The ``syncpin`` command, run for real as a subprocess against the live service."""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import pytest

SIX_EDGES = """# the 6-node network of Fig. 3(a), 0-based ids
0 1
1 2
2 3
3 4
4 5
0 5
0 3 0.8
1 5
2 4
"""


def _cmd() -> list[str]:
    exe = Path(sys.executable).parent / "syncpin"
    if exe.exists():
        return [str(exe)]
    found = shutil.which("syncpin")
    return [found] if found else [sys.executable, "-m", "syncpin"]


def run(*args: str, url: str | None = None, timeout: float = 180) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env.pop("SYNCPIN_URL", None)
    if url is not None:
        env["SYNCPIN_URL"] = url
    return subprocess.run(_cmd() + list(args), capture_output=True, text=True, timeout=timeout, env=env)


@pytest.fixture()
def six_file(tmp_path):
    p = tmp_path / "six.edges"
    p.write_text(SIX_EDGES)
    return str(p)


def test_analyze_prints_the_papers_s1_numbers(live_service, six_file):
    out = run("analyze", six_file, "--pattern", "1|2,6|3,5|4", "--one-based", "--sigma-c", "8.3",
              "--epsilon", "1", url=live_service)
    assert out.returncode == 0, out.stderr
    text = out.stdout
    assert "|Aut| = 4" in text
    assert "V2 = {2, 6}" in text and "V3 = {3, 5}" in text
    # Eq. (14) row 1 and the thresholds of eqs. (12)-(13) for S1 (Sec. IV.A).
    assert "-2.8     2     0   0.8" in text
    assert "eta_induce (eq. 12) = 5.3" in text and "eta_control (eq. 13) = 8.3" in text
    assert "structurally stable: yes" in text


def test_analyze_json_and_url_flag(live_service, six_file):
    out = run("--url", live_service, "analyze", six_file, "--generators", "[[4, 5, 6, 1, 2, 3]]", "--one-based",
              "--sigma-c", "8.3", "--epsilon", "1", "--json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["clusters"] == [[0, 3], [1, 4], [2, 5]]  # S3, wire ids
    assert data["structurally_stable"] is False


def test_invalid_pattern_exits_2_naming_the_field(live_service, six_file):
    out = run("analyze", six_file, "--pattern", "0,1|2,3,4,5", url=live_service)
    assert out.returncode == 2
    assert "invalid input [pattern" in out.stderr and "admissible" in out.stderr
    assert out.stdout == ""


def test_unreadable_network_file_exits_2(tmp_path):
    bad = tmp_path / "bad.edges"
    bad.write_text("0 1\nzero one\n")
    out = run("analyze", str(bad), url="http://127.0.0.1:9")
    assert out.returncode == 2 and "network" in out.stderr


def test_unreachable_service_exits_3():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    out = run("models", "--retries", "0", url=f"http://127.0.0.1:{port}", timeout=60)
    assert out.returncode == 3 and "cannot connect" in out.stderr


def test_verify_streams_a_sweep_with_progress_and_prints_the_comparison(live_service, six_file):
    out = run("verify", six_file, "--pattern", "1|2,6|3,5|4", "--one-based", "--sigma-c", "8.3", "--epsilon", "1",
              "--sweep", "eta", "--from", "0", "--to", "14", "--num", "29", "--t-transient", "100",
              "--t-measure", "100", "--seed", "1", url=live_service)
    assert out.returncode == 0, out.stderr
    # Progress bar on stderr (not a terminal here: a line per 10 %), ending at 100 %.
    bar_lines = [l for l in out.stderr.splitlines() if l.startswith("verify ")]
    assert bar_lines and "100%" in bar_lines[-1] and "29/29 points" in bar_lines[-1]
    text = out.stdout
    assert "succeeded" in text
    table = text.split("predicted vs measured:")[0]
    rows = [l.split() for l in table.splitlines() if l.strip() and l.split()[0].replace(".", "").isdigit()]
    assert [float(r[0]) for r in rows][-29:] == [k * 0.5 for k in range(29)]  # in sweep order
    comparison = text.split("predicted vs measured:")[1]
    induce = next(l for l in comparison.splitlines() if l.startswith("eta_induce"))
    control = next(l for l in comparison.splitlines() if l.startswith("eta_control"))
    # Predicted: eqs. (12)-(13); measured: Fig. 3(d) gives 5.0 and 8.6 (tolerance: tests/contract).
    assert float(induce.split()[-2]) == pytest.approx(5.3) and float(control.split()[-2]) == pytest.approx(8.3)
    assert float(induce.split()[-1]) == pytest.approx(5.0, abs=1.0)
    assert float(control.split()[-1]) == pytest.approx(8.6, abs=1.0)


def test_models_lists_lorenz(live_service):
    out = run("models", url=live_service)
    assert out.returncode == 0, out.stderr
    assert any(l.startswith("lorenz") and "rho=35" in l for l in out.stdout.splitlines())


def test_verify_json_epsilon_sweep(live_service, six_file):
    """An uncontrolled epsilon sweep (Fig. 3(b)) as JSON: points for every value, the measured window."""
    out = run("verify", six_file, "--pattern", "0|1,5|2,4|3", "--sigma-c", "8.3", "--sweep", "epsilon",
              "--from", "1", "--to", "6", "--num", "11", "--t-transient", "50", "--t-measure", "50", "--seed", "1",
              "--json", url=live_service)
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["status"] == "succeeded" and len(data["points"]) == 11
    assert data["result"]["parameter"] == "epsilon"
    lo, hi = data["result"]["measured"]["epsilon_window"]
    assert lo == pytest.approx(2.6, abs=0.6) and hi == pytest.approx(4.5, abs=0.6)  # Fig. 3(b), grid 0.5


def test_msf_command(live_service):
    out = run("msf", "--model", "lorenz", "--coupling", "x->y", "--from", "0", "--to", "16", "--num", "17",
              url=live_service)
    assert out.returncode == 0, out.stderr
    line = next(l for l in out.stdout.splitlines() if l.startswith("sigma_c"))
    # Errata 10: a careful computation gives sigma_c of about 8.1-8.2 (the paper quotes 8.3); grid step 1.
    assert float(line.split()[2]) == pytest.approx(8.2, abs=0.5)


def test_verify_draws_the_prediction_stage_and_can_skip_it(live_service, six_file):
    """Issue 18: an eta sweep's trajectory prediction has a bar of its own after the points (its progress
    events, stage "prediction"), and ``--no-predict-trajectory`` skips it."""
    args = ("verify", six_file, "--pattern", "0|1,5|2,4|3", "--sigma-c", "8.3", "--epsilon", "1", "--sweep", "eta",
            "--from", "2", "--to", "10", "--num", "3", "--t-transient", "5", "--t-measure", "20", "--json")
    out = run(*args, url=live_service)
    assert out.returncode == 0, out.stderr
    bar = [l for l in out.stderr.splitlines() if l.startswith("verify ")]
    assert any("prediction (after 3/3 points)" in l for l in bar) and "100%" in bar[-1], bar
    assert json.loads(out.stdout)["result"]["predicted"]["trajectory"] is not None
    out = run(*args, "--no-predict-trajectory", url=live_service)
    assert out.returncode == 0, out.stderr
    assert not [l for l in out.stderr.splitlines() if "prediction (after" in l]
    predicted = json.loads(out.stdout)["result"]["predicted"]
    assert predicted["trajectory"] is None and "predict_trajectory: false" in predicted["reasons"]["trajectory"]
