"""Fuzz the API with schemathesis against the committed ``openapi.yaml`` (bounded run, real uvicorn).

Checks: no 5xx for any input, status codes and content types documented, responses valid against their
schemas. The SSE route is included: generated job ids never exist, so it answers 404 at once.
"""
from __future__ import annotations

from pathlib import Path

import pytest
import schemathesis
from schemathesis import checks
from hypothesis import HealthCheck, settings

OPENAPI = Path(__file__).resolve().parents[2] / "openapi.yaml"
schema = schemathesis.openapi.from_path(str(OPENAPI))


@pytest.fixture(scope="module")
def base_url(live_service):
    return live_service


@schema.parametrize()
@settings(max_examples=25, deadline=None, derandomize=True,
          suppress_health_check=list(HealthCheck))
def test_api_never_500_and_matches_schema(case, base_url):
    case.call_and_validate(base_url=base_url, timeout=60, excluded_checks=[checks.positive_data_acceptance])
