"""The worked examples of clients/python/examples run end to end against the live service."""

from __future__ import annotations

import re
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


def table(text: str, title: str) -> dict[str, tuple[str, str]]:
    """The rows of the example's table whose title starts with ``title``: name -> (paper, syncpin)."""
    block = text.split("\n" + title, 1)[1].split("\n\n", 1)[0]
    rows = [re.split(r"\s{2,}", line.strip()) for line in block.splitlines()[2:] if line.strip()]
    return {r[0]: (r[1], r[2]) for r in rows if len(r) == 3}


def test_nepal_says_the_pattern_is_induced_only_once_every_cluster_is_locked(live_service):
    """Issue 13: nepal.py printed "V1 locks (pattern induced) 13" where V3 locked only at 15.5. The pattern
    (V1..V3 synchronized) is induced from the last cluster's lock on, whichever cluster that is."""
    out = run_example("nepal.py", live_service)
    assert out.returncode == 0, out.stderr[-3000:]
    rows = table(out.stdout, "Fig. 4(d)")
    locks = {name: float(ours) for name, (_, ours) in rows.items() if re.fullmatch(r"V\d locks at eta", name)}
    assert len(locks) == 3, rows
    induced = [(name, ours) for name, (_, ours) in rows.items() if "induced" in name]
    assert induced, rows
    for name, ours in induced:
        assert "locks" not in name  # no single cluster's lock is called the pattern's
        assert float(ours) >= max(locks.values()), (name, ours, locks)
