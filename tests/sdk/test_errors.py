"""Error bodies of the service become typed exceptions carrying the message and the field."""

from __future__ import annotations

import email.utils
import time

import pytest

import syncpin
from syncpin.errors import error_from_response, parse_retry_after


def test_422_names_the_field_path_without_the_body_prefix():
    e = error_from_response(422, {"detail": [{"loc": ["body", "pattern", "clusters", 1], "msg": "not admissible"},
                                             {"loc": ["body", "epsilon"], "msg": "must be > 0"}]})
    assert isinstance(e, syncpin.ValidationError) and isinstance(e, syncpin.FieldError)
    assert e.status == 422 and e.field == "pattern.clusters.1"
    assert e.message == "not admissible (and 1 more)"
    assert "[pattern.clusters.1]" in str(e)
    header = error_from_response(422, {"detail": [{"loc": ["header", "Last-Event-ID"], "msg": "bad id"}]})
    assert header.field == "header.Last-Event-ID"


@pytest.mark.parametrize("status, cls", [(400, syncpin.BadRequest), (404, syncpin.NotFound),
                                         (409, syncpin.Conflict), (429, syncpin.RateLimited),
                                         (500, syncpin.ServerError), (503, syncpin.ServiceUnavailable),
                                         (418, syncpin.APIError)])
def test_status_classes(status, cls):
    e = error_from_response(status, {"detail": "why"})
    assert type(e) is cls and e.message == "why" and e.field is None


def test_non_json_bodies_keep_their_text():
    e = error_from_response(502, None, text="<html>Bad gateway</html>")
    assert isinstance(e, syncpin.ServerError) and "Bad gateway" in e.message


def test_retry_after_seconds_and_http_date():
    assert parse_retry_after("3") == 3.0
    assert parse_retry_after("junk") is None and parse_retry_after(None) is None
    when = email.utils.formatdate(time.time() + 30, usegmt=True)
    assert 25 <= parse_retry_after(when) <= 31
    e = error_from_response(503, {"detail": "busy"}, retry_after="2")
    assert e.retry_after == 2.0


def test_backoff_policy_doubles_and_caps():
    p = syncpin.RetryPolicy(backoff=0.5, max_backoff=2.0, max_retry_after=10)
    for attempt, base in [(0, 0.5), (1, 1.0), (2, 2.0), (5, 2.0)]:
        assert 0.75 * base <= p.delay(attempt) <= 1.25 * base
    assert p.delay(0, retry_after=4) == 4 and p.delay(0, retry_after=100) == 10

