"""The SDK's I/O-free protocol core (syncpin/_protocol.py), driven with scripted replies.

The flows are pure state machines: they yield commands and receive what I/O gave back. These tests play
the I/O side from a script (responses built with ``httpx.Response``, no socket); tests/sdk/test_faults.py
and test_client_live.py run the same flows through the real drivers against the live service.
"""

from __future__ import annotations

import httpx
import pytest
from httpx_sse import ServerSentEvent

import syncpin
from syncpin._protocol import (READ_BODY, READ_EVENT, Connect, Deliver, EventLog, RetryPolicy, Send, Sleep,
                               event_flow, request_flow, wait_flow)
from syncpin import wire

URL = "http://svc/v1/analyses"


def run(flow, replies):
    """Drive ``flow`` with ``replies`` (one per command that expects one; an exception is thrown in).
    Sleep, ReadBody and Deliver commands get None without using a reply. Returns (commands, value)."""
    commands, replies = [], list(replies)
    try:
        command = next(flow)
        while True:
            commands.append(command)
            if isinstance(command, (Sleep, Deliver)) or command == READ_BODY:
                command = flow.send(None)
                continue
            reply = replies.pop(0)
            command = flow.throw(reply) if isinstance(reply, Exception) else flow.send(reply)
    except StopIteration as stop:
        assert not replies, f"unused replies: {replies}"
        return commands, stop.value


def sleeps(commands):
    return [c.seconds for c in commands if isinstance(c, Sleep)]


def ok(body=b'{"ok": true}'):
    return httpx.Response(200, content=body)


# ------------------------------------------------------------------------------------------------ retries

def test_retry_after_is_honoured_and_capped():
    policy = RetryPolicy(max_retries=3, max_retry_after=5.0)
    replies = [httpx.Response(503, headers={"retry-after": "2"}),
               httpx.Response(429, headers={"retry-after": "120"}), ok()]
    commands, response = run(request_flow(policy, True, URL), replies)
    assert sleeps(commands) == [2.0, 5.0]
    assert [type(c) for c in commands] == [Send, Sleep, Send, Sleep, Send]
    assert response.json() == {"ok": True}


def test_without_retry_after_the_backoff_doubles_with_jitter():
    policy = RetryPolicy(max_retries=4, backoff=0.2, max_backoff=0.5)
    commands, _ = run(request_flow(policy, True, URL), [httpx.Response(429)] * 4 + [ok()])
    waits = sleeps(commands)
    for got, base in zip(waits, [0.2, 0.4, 0.5, 0.5]):  # 0.2 * 2**k capped at 0.5, +-25 %
        assert 0.75 * base <= got <= 1.25 * base, waits


def test_a_busy_service_surfaces_after_max_retries():
    policy = RetryPolicy(max_retries=2, backoff=0.01)
    with pytest.raises(syncpin.ServiceUnavailable):
        run(request_flow(policy, True, URL), [httpx.Response(503, json={"detail": "busy"})] * 3)


def test_504_is_never_retried():
    flow = request_flow(RetryPolicy(max_retries=4), True, URL)
    assert next(flow) == Send()
    with pytest.raises(syncpin.TimeLimitExceeded):
        flow.send(httpx.Response(504, json={"detail": "ran out of ANALYSIS_TIMEOUT"}))


def test_connect_failures_are_retried_for_any_request_read_failures_only_for_idempotent_ones():
    request = httpx.Request("POST", URL)
    refused = httpx.ConnectError("refused", request=request)
    dropped = httpx.ReadError("reset", request=request)
    commands, _ = run(request_flow(RetryPolicy(backoff=0.01), False, URL), [refused, ok()])
    assert [type(c) for c in commands] == [Send, Sleep, Send]
    with pytest.raises(syncpin.TransportError) as exc:  # a simulation submit would run twice
        run(request_flow(RetryPolicy(backoff=0.01), False, URL), [dropped])
    assert isinstance(exc.value.__cause__, httpx.ReadError)
    commands, _ = run(request_flow(RetryPolicy(backoff=0.01), True, URL), [dropped, ok()])
    assert len(sleeps(commands)) == 1
    with pytest.raises(syncpin.ConnectionFailed):
        run(request_flow(RetryPolicy(max_retries=1, backoff=0.01), True, URL), [refused, refused])


def test_errors_that_retrying_cannot_fix_are_raised_at_once():
    flow = request_flow(RetryPolicy(), True, URL)
    next(flow)
    with pytest.raises(syncpin.ValidationError) as exc:
        flow.send(httpx.Response(422, json={"detail": [{"loc": ["body", "epsilon"], "msg": "must be > 0"}]}))
    assert exc.value.field == "epsilon"


# ------------------------------------------------------------------------------------------ event stream

class Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def stream(status=200, headers=None):
    return httpx.Response(status, headers={"content-type": "text/event-stream", **(headers or {})})


def sse(id, type="progress", data='{"fraction": 0.5}', retry=None):
    return ServerSentEvent(event=type, data=data, id=id, retry=retry)


END = sse("9-0", "end", '{"status": "succeeded"}')


def delivered(commands):
    return [c.event.id for c in commands if isinstance(c, Deliver)]


def connects(commands):
    return [c for c in commands if isinstance(c, Connect)]


def test_a_dropped_stream_resumes_after_the_last_event_and_drops_replays():
    log = EventLog("j")
    drop = httpx.ReadError("cut")
    replies = [stream(), sse("1-0"), sse("1-1"), drop,                # cut after two events
               stream(), sse("1-1"), sse("2-0"), None,               # replays 1-1; closes without end
               stream(), sse("2-0"), END]
    commands, _ = run(event_flow(log, RetryPolicy(backoff=0.01), "u"), replies)
    assert delivered(commands) == ["1-0", "1-1", "2-0", "9-0"]
    assert [c.headers.get("last-event-id") for c in connects(commands)] == [None, "1-1", "2-0"]
    assert sleeps(commands) == []  # each connection delivered events: no failure, reconnect at once
    assert log.ended and log.stats.duplicates_dropped == 2 and log.stats.reconnects == 2
    assert log.stats.resumed_from == [None, "1-1", "2-0"]
    # A second flow over an ended log does nothing: events() after `end` yields no more.
    assert run(event_flow(log, RetryPolicy(), "u"), []) == ([], None)


def test_a_busy_stream_waits_retry_after_and_the_streams_retry_field():
    log = EventLog("j")
    replies = [stream(503, {"retry-after": "3"}),
               stream(), sse("1-0"), httpx.RemoteProtocolError("cut"),
               stream(), sse(None, "from-the-future", "{}", retry=1500), None,
               stream(), END]
    commands, _ = run(event_flow(log, RetryPolicy(backoff=0.01), "u"), replies)
    # 503: Retry-After 3 s; the connection that delivered 1-0 is no failure (reconnect at once); the one
    # that closed with nothing but ``retry: 1500`` (ms) is a failure and waits what the stream asked.
    assert sleeps(commands) == [3.0, 1.5]
    assert delivered(commands) == ["1-0", "9-0"]


def test_an_error_status_reads_the_body_and_raises():
    log = EventLog("j")
    flow = event_flow(log, RetryPolicy(), "u")
    assert isinstance(next(flow), Connect)
    response = httpx.Response(404, json={"detail": "no simulation j"})
    assert flow.send(response) == READ_BODY
    with pytest.raises(syncpin.NotFound):
        flow.send(None)


def test_a_quiet_stream_is_no_failure_but_instant_closes_are_and_give_up():
    clock = Clock()
    log = EventLog("j")
    flow = event_flow(log, RetryPolicy(backoff=0.01), "u", max_reconnects=1, clock=clock)
    next(flow)
    assert flow.send(stream()) == READ_EVENT
    clock.now += 1.5                        # keep-alives only, then the read timed out
    assert isinstance(flow.throw(httpx.ReadTimeout("quiet")), Connect)   # at once: no failure
    assert flow.send(stream()) == READ_EVENT
    assert isinstance(flow.send(None), Sleep)        # closed at once: failure 1 of 1 allowed
    assert isinstance(flow.send(None), Connect)
    assert flow.send(stream()) == READ_EVENT
    with pytest.raises(syncpin.ServiceUnavailable, match="gave up after 2"):
        flow.send(None)


def test_persistent_connect_failures_raise_the_transport_error():
    log = EventLog("j")
    refused = httpx.ConnectError("refused")
    with pytest.raises(syncpin.ConnectionFailed):
        run(event_flow(log, RetryPolicy(backoff=0.01), "u", max_reconnects=2), [refused] * 3)


def test_the_overall_timeout_bounds_the_flow_and_each_read():
    clock = Clock()
    flow = event_flow(EventLog("j"), RetryPolicy(), "u", timeout=10.0, read_timeout=60.0, clock=clock)
    first = next(flow)
    assert first.read_timeout == 10.0               # no read outlasts the overall timeout
    flow.send(stream())
    clock.now = 10.0
    with pytest.raises(syncpin.Timeout, match="no end after 10.0 s"):
        flow.throw(httpx.ReadTimeout("quiet"))


def test_unknown_event_types_are_skipped_and_malformed_ones_raise():
    commands, _ = run(event_flow(EventLog("j"), RetryPolicy(), "u"),
                      [stream(), sse("1-0", "from-the-future", "{}"), END])
    assert delivered(commands) == ["9-0"]
    with pytest.raises(syncpin.SyncpinError, match="malformed 'point'"):
        run(event_flow(EventLog("j"), RetryPolicy(), "u"), [stream(), sse("1-0", "point", '{"value": "x"}')])


def test_a_non_network_transport_error_is_not_resumed():
    with pytest.raises(syncpin.TransportError, match="UnsupportedProtocol"):
        run(event_flow(EventLog("j"), RetryPolicy(), "u"), [httpx.UnsupportedProtocol("ftp://")])


# ---------------------------------------------------------------------------------------------- polling

def status(state):
    return wire.SimulationStatus(id="j", status=state, progress=1.0 if state == "succeeded" else 0.0)


def test_polling_backs_off_until_terminal_and_times_out():
    commands, final = run(wait_flow("j", poll_interval=0.1, max_interval=0.2),
                          [status("queued"), status("running"), status("running"), status("succeeded")])
    assert final.status == "succeeded"
    assert sleeps(commands) == pytest.approx([0.1, 0.15, 0.2])
    clock = Clock()
    flow = wait_flow("j", timeout=1.0, clock=clock)
    next(flow)
    clock.now = 0.99
    assert flow.send(status("running")).seconds == pytest.approx(0.01)  # never sleeps past the timeout
    flow.send(None)
    clock.now = 1.0
    with pytest.raises(syncpin.Timeout, match="still running after 1.0 s"):
        flow.send(status("running"))


# ------------------------------------------------------------------------------------------------ calls

PUBLIC = ("health", "ready", "models", "analyze", "patterns", "msf", "thresholds", "simulate", "simulations")


@pytest.mark.parametrize("name", PUBLIC)
def test_both_clients_have_one_signature_and_docstring_per_method(name):
    # AsyncClient was a hand copy of Client: without docstrings, and its thresholds() keywords had drifted
    import inspect

    sync, asynchronous = getattr(syncpin.Client, name), getattr(syncpin.AsyncClient, name)
    assert inspect.iscoroutinefunction(asynchronous) and not inspect.iscoroutinefunction(sync)
    a, b = inspect.signature(sync), inspect.signature(asynchronous)
    assert list(a.parameters.items()) == list(b.parameters.items())
    assert sync.__doc__ and sync.__doc__ == asynchronous.__doc__
    assert a.return_annotation is not inspect.Signature.empty
    if name == "simulate":
        assert (a.return_annotation, b.return_annotation) == (syncpin.Job, syncpin.AsyncJob)
    else:
        assert a.return_annotation is b.return_annotation


def test_a_call_asks_for_the_catalogue_only_for_a_coupling_string_it_cannot_read():
    api = syncpin.Client("http://svc")
    assert api._msf("lorenz", "x->y").needs_catalogue(None)
    assert not api._msf("lorenz", "x->y").needs_catalogue({})  # asked already (or it failed): defaults
    assert not api._msf({"name": "c", "state": ["u", "v"]}, "u->v").needs_catalogue(None)
    assert not api._msf("lorenz", [[0, 0, 0], [1, 0, 0], [0, 0, 0]]).needs_catalogue(None)
    # the body reads the string with the catalogue's state names, checked before anything is sent
    call = api._msf("two", "b->a")
    assert call.request({"two": ["a", "b"]})["json"]["coupling"] == [[0.0, 1.0], [0.0, 0.0]]
    with pytest.raises(syncpin.InvalidInput):
        call.request({"two": ["p", "q"]})
