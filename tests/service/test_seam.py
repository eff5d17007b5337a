"""The seam of the service code: strict server responses derived from the wire models, and no import cycle
between the worker loop and the task code."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest
from pydantic import ValidationError
from syncpin import wire

from service.responses import strict, validated

ROOT = Path(__file__).resolve().parents[2]


def test_a_mistyped_key_in_a_response_fails_on_the_server_and_is_ignored_by_the_sdk():
    body = {"kind": "sweep", "parameter": "eta", "measured": {"eta_induce": 1.0, "eta_contrl": 2.0}}
    assert wire.SimulationResult.model_validate(body).measured.eta_control is None  # the SDK: tolerant
    with pytest.raises(ValidationError, match="eta_contrl"):
        validated(wire.SimulationResult, body)  # nested model: strict too


def test_strict_variants_are_derived_not_copied():
    for model in (wire.Analysis, wire.MSFResult, wire.SimulationStatus, wire.ModelsResponse, wire.Health):
        s = strict(model)
        assert issubclass(s, model) and s.__name__ == model.__name__
        assert s.model_config["extra"] == "forbid"
        assert set(s.model_fields) == set(model.model_fields)
    assert strict(wire.AnalysisRequest) is wire.AnalysisRequest  # requests forbid extras already
    # validators are inherited: the exact group order stays a decimal string
    sym = strict(wire.Symmetry).model_validate({"group_order": 86400, "log10_group_order": 4.9, "generators": [],
                                                "orbits": []})
    assert sym.group_order == "86400"


def _imports(path: Path) -> set[str]:
    """Every module a file imports, at any depth (function-level imports included)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            out.add(node.module)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return out


def test_jobs_and_worker_do_not_import_each_other():
    assert "service.worker" not in _imports(ROOT / "service" / "jobs.py")
    assert "service.worker" not in _imports(ROOT / "service" / "worker.py")  # no __main__ re-import
    assert "service.app" not in _imports(ROOT / "service" / "worker.py")


def test_only_the_store_names_redis_keys_or_scripts():
    for path in sorted((ROOT / "service").rglob("*.py")):
        if path.name == "store.py":
            continue
        text = path.read_text()
        for needle in ("register_script", "xreadgroup", "hincrby", ":job:"):
            assert needle not in text, f"{path.relative_to(ROOT)} uses {needle!r}: that belongs in service/store.py"


def test_events_are_checked_against_their_strict_models_before_they_are_written(redis_url):
    import redis

    from service.store import WorkerStore
    from service.task import Current, EventWriter

    store = WorkerStore(redis.Redis.from_url(redis_url), prefix="seam-ev", job_ttl=60)
    emitter = EventWriter(store, Current("0" * 32, "0-0", 0), flush_every=10)
    try:
        emitter.add("x:0", 0, "point", {"value": 1.0, "index": 0, "cluster_errors": [0.1], "controller_errors": [],
                                        "network_error": 0.2})
        with pytest.raises(ValidationError, match="network_eror"):
            emitter.add("x:0", 1, "point", {"value": 1.0, "index": 1, "cluster_errors": [0.1],
                                            "controller_errors": [], "network_eror": 0.2})
        assert len(emitter.buf) == 1
    finally:
        emitter.close()
