"""The CLI commands of README.md and clients/python/README.md run as written, from the repository's root,
on files the repository ships (issue 13: they used ../shared/networks/karate.edges and net.edges, and an
unquoted ``--coupling x->y`` that makes the shell write a file named ``y``)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
READMES = [ROOT / "README.md", ROOT / "clients" / "python" / "README.md"]
CLI = ROOT / "clients" / "python" / "syncpin" / "cli.py"


def commands(path: Path) -> list[str]:
    """The complete ``syncpin ...`` commands of the file's sh blocks (continuation lines joined); synopses
    with placeholders (NETWORK, [--option]) are left out."""
    out = []
    for block in re.findall(r"```sh\n(.*?)```", path.read_text(), flags=re.S):
        for line in block.replace("\\\n", " ").splitlines():
            line = line.strip()
            if line.startswith("syncpin ") and not re.search(r"\[|\b[A-Z]{2,}\b", line):
                out.append(re.sub(r"\s+", " ", line))
    return out


def test_every_coupling_string_on_a_command_line_is_quoted():
    for path in [*READMES, CLI]:
        unquoted = re.findall(r"--coupling\s+[a-z]+->\S*", path.read_text())
        assert not unquoted, (path.name, unquoted)


@pytest.mark.parametrize("readme", READMES, ids=lambda p: str(p.relative_to(ROOT)))
def test_the_readme_cli_commands_run_as_written(readme, live_service, tmp_path):
    found = commands(readme)
    assert found, f"no complete syncpin command in {readme}"
    # A copy of what the commands may read, so that a stray redirection cannot write into the checkout.
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    env = {**os.environ, "SYNCPIN_URL": live_service,
           "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"}
    for command in found:
        for arg in command.split():
            if "/" in arg and not arg.startswith(("'", "-")):
                assert (ROOT / arg).is_file(), f"{readme.name}: {command!r} needs {arg}, not in the repository"
        done = subprocess.run(["bash", "-c", command], cwd=tmp_path, env=env, capture_output=True, text=True,
                              timeout=600)
        assert done.returncode == 0, (command, done.stderr[-2000:])
        assert sorted(p.name for p in tmp_path.iterdir()) == ["examples"], command  # nothing written
