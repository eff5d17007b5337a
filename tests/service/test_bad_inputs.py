"""Regression corpus of bad inputs (``corpus/bad_inputs.json``): each is refused with its status, the 422
names the field (``loc`` starts with the expected path) with a reason, no input is echoed back, and none
produces a 500. Runs against the real ``live_service``."""
from __future__ import annotations

import json
from pathlib import Path

import httpx
import pytest

CORPUS = json.loads((Path(__file__).parent / "corpus" / "bad_inputs.json").read_text())["cases"]


@pytest.fixture(scope="module")
def client(live_service):
    with httpx.Client(base_url=live_service, timeout=60) as c:
        yield c


@pytest.mark.parametrize("case", CORPUS, ids=[c["name"] for c in CORPUS])
def test_bad_input_is_refused_with_the_field(client, case):
    content = case["raw"].encode() if "raw" in case else json.dumps(case["body"]).encode()
    r = client.post(case["path"], content=content,
                    headers={"content-type": case.get("content_type", "application/json")})
    assert r.status_code == case["status"], r.text[:500]
    assert len(r.content) < 4000, "the error echoes the input"
    if r.status_code == 422:
        detail = r.json()["detail"]
        assert detail and all(d["msg"] and isinstance(d["loc"], list) for d in detail)
        assert all("input" not in d for d in detail)
        if "loc" in case:
            want = case["loc"]
            assert any(d["loc"][:len(want)] == want for d in detail), detail
