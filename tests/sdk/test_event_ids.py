"""Event-id bookkeeping of the event-stream core (syncpin._protocol.EventLog): a replayed event is never
handed out twice."""

from __future__ import annotations


def test_event_replays_are_dropped_by_stream_order_and_by_id():
    from syncpin import wire
    from syncpin._protocol import Event, EventLog

    log = EventLog("j")
    ev = lambda i: Event("progress", wire.ProgressEvent(fraction=0.5), i)  # noqa: E731
    got = [e.id for e in map(ev, ["5-0", "5-1", "5-1", "4-9", "6-0", "10-0", "9-99"]) if log.accept(e)]
    assert got == ["5-0", "5-1", "6-0", "10-0"]  # numeric order, not string order ("10-0" > "9-99")
    assert log.stats.duplicates_dropped == 3 and log.headers()["last-event-id"] == "10-0"
    other = EventLog("k")
    assert [e.id for e in map(ev, ["a", "b", "a"]) if other.accept(e)] == ["a", "b"]
