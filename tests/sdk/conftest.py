"""Fixtures of the SDK tests: a client of the live service (``live_service`` from tests/conftest.py)."""

from __future__ import annotations

import pytest

import syncpin


@pytest.fixture()
def client(live_service):
    with syncpin.Client(live_service, timeout=120) as c:
        yield c


@pytest.fixture()
def path_network():
    """A 4-node path 0-1-2-3: Aut = Z2 (reversal), orbits {0,3}, {1,2}."""
    return {"num_nodes": 4, "edges": [[0, 1], [1, 2], [2, 3]]}
