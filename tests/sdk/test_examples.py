"""The worked examples of clients/python/examples run end to end against the live service."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[2] / "clients" / "python" / "examples"


def run_example(name: str, url: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(EXAMPLES / name), "--url", url, "--quick"],
                          capture_output=True, text=True, timeout=600)


def test_six_node_example(live_service):
    out = run_example("six_node.py", live_service)
    assert out.returncode == 0, out.stderr[-3000:]
    text = out.stdout
    assert "|Aut| = 4" in text
    for name in ("S1", "S2", "S3"):
        assert f"=== {name}:" in text
    assert "eta_1 predicted (eq. 12)" in text and "Sec. IV.C" in text
    assert text.rstrip().endswith("-> controlled")


def test_nepal_example(live_service):
    out = run_example("nepal.py", live_service)
    assert out.returncode == 0, out.stderr[-3000:]
    text = out.stdout
    assert "|Aut| = 86400" in text and "V3 = {9, 10, 11, 12, 13}" in text
    assert "Fig. 4(b)" in text and "Fig. 4(d)" in text
    assert "100%" in out.stderr  # the streamed sweep's progress bar
    assert text.rstrip().endswith("-> controlled")
