"""The committed openapi.yaml serves a standard client generator: openapi-python-client (pinned in the test
extra) generates a client from it without a warning, with human method names (operationIds such as
``createAnalysis``), and that client calls /v1/analyses on a live service. Expected numbers: the 6-node
network of Fig. 3 under S1, |Aut| = 4 and eta_induce = 5.3 (eq. 12 with sigma_c = 8.3, epsilon = 1: 8.3 - 3)."""
from __future__ import annotations

import importlib
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
GENERATOR = Path(sys.executable).parent / "openapi-python-client"
# The generator reads only JSON, octet-stream and text bodies; our two image responses are bytes to it.
CONFIG = "content_type_overrides:\n  image/svg+xml: application/octet-stream\n  image/png: application/octet-stream\n"
SIX_EDGES = [[0, 1, 1], [1, 2, 1], [2, 3, 1], [3, 4, 1], [4, 5, 1], [5, 0, 1], [0, 3, 0.8], [1, 5, 1], [2, 4, 1]]


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    if not GENERATOR.exists():
        pytest.skip("openapi-python-client is not installed (it is in the test extra)")
    out = tmp_path_factory.mktemp("generated")
    (out / "config.yaml").write_text(CONFIG)
    env = {**os.environ, "PATH": f"{GENERATOR.parent}{os.pathsep}{os.environ.get('PATH', '')}"}  # its ruff hook
    run = subprocess.run([str(GENERATOR), "generate", "--path", str(ROOT / "openapi.yaml"), "--meta", "none",
                          "--output-path", str(out / "syncpin_generated"), "--config", str(out / "config.yaml")],
                         capture_output=True, text=True, env=env, timeout=240, cwd=out)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "Warning" not in run.stdout + run.stderr, run.stdout + run.stderr
    sys.path.insert(0, str(out))
    try:
        yield importlib.import_module("syncpin_generated")
    finally:
        sys.path.remove(str(out))


def test_operation_ids_are_human(generated):
    names = {p.stem for p in Path(generated.__file__).parent.glob("api/*/*.py") if p.stem != "__init__"}
    assert {"create_analysis", "list_patterns", "create_msf", "create_simulation", "get_simulation",
            "cancel_simulation", "list_simulations", "stream_simulation_events", "get_simulation_points_csv",
            "get_simulation_plot_svg"} <= names
    assert not [n for n in names if "_v1_" in n or n.endswith(("_post", "_get", "_delete"))], names


def test_generated_client_calls_analyses(generated, live_service):
    create_analysis = importlib.import_module("syncpin_generated.api.analysis.create_analysis")
    models = importlib.import_module("syncpin_generated.models")
    # API_KEYS is unset on this service: the security scheme is optional (openapi.yaml lists {} first)
    client = importlib.import_module("syncpin_generated.client").Client(base_url=live_service)
    body = models.AnalysisRequest.from_dict({
        "network": {"num_nodes": 6, "edges": SIX_EDGES},
        "pattern": {"kind": "clusters", "clusters": [[0], [1, 5], [2, 4], [3]]},
        "stability": {"sigma_c": 8.3}, "epsilon": 1.0})
    with client:
        r = create_analysis.sync_detailed(client=client, body=body)
    assert r.status_code == 200, r.content
    a = r.parsed
    assert isinstance(a, models.Analysis)
    assert a.symmetry.group_order == "4" and round(a.eta_induce, 6) == 5.3  # Fig. 3, eq. (12)
