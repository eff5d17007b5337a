"""The README's SDK snippet, run as it is against the live service (real workers): it prints the S3
experiment's measured thresholds that its comments give (issue 18, item 7: one set of numbers; the engine's
side of the check is tests/engine/test_readme_numbers.py)."""
from __future__ import annotations

import contextlib
import io

from tests.engine.test_readme_numbers import assert_within_a_step, readme_numbers, sdk_snippet


def test_the_readme_sdk_snippet_prints_its_numbers(live_service, monkeypatch):
    monkeypatch.setenv("SYNCPIN_URL", live_service)
    block = sdk_snippet()
    out = io.StringIO()
    scope: dict = {}
    with contextlib.redirect_stdout(out):
        exec(compile(block, "README.md", "exec"), scope)  # our own README, not user input
    r = scope["r"]
    want = readme_numbers(block)
    got = {"eta_induce": r.measured.eta_induce, "eta_control": r.measured.eta_control,
           "spread_induce": list(r.measured.spread.eta_induce), "spread_control": list(r.measured.spread.eta_control)}
    assert_within_a_step(got, want)
    assert list(r.measured.seeds) == [0, 1, 2, 3, 4]
