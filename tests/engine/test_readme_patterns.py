"""The README's "Choosing a pattern" example runs on the shipped Nepal network and says what it claims."""
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def test_readme_choosing_a_pattern():
    text = (ROOT / "README.md").read_text()
    block = re.search(r"## Choosing a pattern\n.*?```python\n(.*?)```", text, re.S).group(1)
    scope: dict = {}
    exec(compile(block, "README.md", "exec"), scope)  # our own README, not user input
    tops = scope["tops"]
    # The comment in the README (Sec. IV.B, eq. 12 per factor at sigma_c 8.3, eps 0.3).
    assert [(list(s), o, n) for s, o, n, _ in tops] == [([0, 1, 2, 3, 4], 120, 52), ([5, 6, 7], 6, 5),
                                                         ([8, 9, 10, 11, 12], 120, 52)]
    assert [t[3] for t in tops] == pytest.approx([8.3 / 0.3 - 8, 8.3 / 0.3 - 14, 8.3 / 0.3 - 9])
    assert scope["v1_split"].as_lists()[:4] == [[0, 1, 2], [3, 4], [5, 6, 7], [8, 9, 10, 11, 12]]
