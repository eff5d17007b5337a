"""The examples in the docs run and say what they claim."""
import doctest
import re
from pathlib import Path

import pytest

import engine
import engine.analysis

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("module", [engine, engine.analysis])
def test_docstring_examples(module):
    result = doctest.testmod(module)
    assert result.attempted > 0 and result.failed == 0


def test_readme_engine_example():
    text = (ROOT / "README.md").read_text()
    block = re.search(r"## The engine in three lines\n\n```python\n(.*?)```", text, re.S).group(1)
    scope: dict = {}
    exec(compile(block, "README.md", "exec"), scope)  # our own README, not user input
    a = scope["a"]
    # The comment in the README: |Aut| = 86400, eta_induce ~ 19.67, eta_control ~ 27.67 (Sec. IV.B).
    assert a.symmetry.group_order == 86400
    assert round(a.eta_induce, 2) == 19.67 and round(a.eta_control, 2) == 27.67
