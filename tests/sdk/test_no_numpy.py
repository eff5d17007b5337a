"""The SDK installs and runs without numpy, numba, pynauty, scipy or networkx (docs/architecture.md, issue 5)."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import tomllib
import venv
from importlib import metadata
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SDK = ROOT / "clients" / "python"
HEAVY = ("numpy", "numba", "pynauty", "pybliss", "scipy", "networkx", "llvmlite")
ALLOWED = {"httpx", "httpx-sse", "pydantic"}


def _name(requirement: str) -> str:
    for sep in "<>=!~;[ (":
        requirement = requirement.split(sep)[0]
    return requirement.strip().lower().replace("_", "-")


def test_declared_requirements_are_httpx_httpx_sse_and_pydantic_only():
    declared = tomllib.loads((SDK / "pyproject.toml").read_text())["project"]["dependencies"]
    assert {_name(r) for r in declared} == ALLOWED
    try:
        installed = metadata.requires("syncpin") or []
    except metadata.PackageNotFoundError:
        pytest.skip("syncpin is not installed in this environment (make installs it)")
    runtime = {_name(r) for r in installed if "extra ==" not in r}
    assert runtime == ALLOWED


BLOCKER = textwrap.dedent(f"""
    import importlib.abc, sys
    HEAVY = {HEAVY!r}
    class Block(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name.split('.')[0] in HEAVY:
                raise ImportError('blocked for the test: ' + name)
    sys.meta_path.insert(0, Block())
""")


def test_sdk_imports_and_works_with_heavy_packages_unimportable():
    code = BLOCKER + textwrap.dedent("""
        import syncpin, syncpin.cli
        from syncpin._requests import analysis_request
        body = analysis_request([(1, 2), (2, 3, 0.8)], [[0], [1, 3], [2]], 8.3, 1.0)
        assert body["network"]["num_nodes"] == 4
        syncpin.Client("http://127.0.0.1:9").close()
        a = syncpin.wire.Analysis.model_validate({
            "num_nodes": 1, "num_edges": 0, "symmetry": {"group_order": 1, "log10_group_order": 0,
            "generators": [], "orbits": [[0]]}, "clusters": [[0]], "control_matrix": [[0.0]],
            "transverse_blocks": [], "synchronous_eigenvalues": [0.0], "control_eigenvalues": [0.0]})
        assert a.symmetry.group_order == "1"
        loaded = sorted(m for m in sys.modules if m.split('.')[0] in HEAVY)
        assert not loaded, loaded
        print("ok")
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                         cwd=str(SDK))
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


def test_plain_import_does_not_pull_numpy_even_when_installed():
    code = "import sys, syncpin, syncpin.cli; print(sorted(m for m in sys.modules if m.split('.')[0] in %r))" % (HEAVY,)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


# pip's own words when it could not reach the package index it is configured with (no network, no mirror):
# only then is a failed install the machine's fault rather than the SDK's.
_UNREACHABLE = ("No matching distribution found", "Could not fetch URL", "NewConnectionError",
                "Max retries exceeded", "Temporary failure in name resolution", "Network is unreachable")


def test_pip_install_in_a_fresh_venv_pulls_no_numpy(tmp_path):
    """`pip install ./clients/python` into an empty venv: the resolved set holds no heavy package."""
    if os.environ.get("SYNCPIN_SKIP_FRESH_VENV"):
        pytest.skip("SYNCPIN_SKIP_FRESH_VENV is set")
    env_dir = tmp_path / "fresh"
    venv.EnvBuilder(with_pip=True, clear=True).create(env_dir)
    py = env_dir / "bin" / "python"
    report = tmp_path / "report.json"
    run = subprocess.run([str(py), "-m", "pip", "install", "-q", "--disable-pip-version-check",
                          "--report", str(report), str(SDK)], capture_output=True, text=True, timeout=240)
    if run.returncode != 0 and any(m in run.stderr for m in _UNREACHABLE):
        pytest.skip("pip could not reach its configured package index: " + run.stderr.strip().splitlines()[-1])
    assert run.returncode == 0, run.stderr[-2000:]
    listed = subprocess.run([str(py), "-m", "pip", "list", "--format=freeze"], capture_output=True, text=True,
                            timeout=60).stdout.lower()
    names = {_name(line) for line in listed.splitlines() if line}
    assert "syncpin" in names
    assert not names & set(HEAVY), names & set(HEAVY)
    check = subprocess.run([str(py), "-c", "import sys, syncpin, syncpin.cli; assert 'numpy' not in sys.modules;"
                            " print(syncpin.__version__)"], capture_output=True, text=True, timeout=60,
                           cwd=str(tmp_path))
    assert check.returncode == 0, check.stderr
    cli = subprocess.run([str(env_dir / "bin" / "syncpin"), "--version"], capture_output=True, text=True, timeout=60)
    assert cli.returncode == 0 and "syncpin" in cli.stdout
