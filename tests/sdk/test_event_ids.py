"""Event-id bookkeeping of Job.events(): a replayed event is never yielded twice."""

from __future__ import annotations


def test_event_replays_are_dropped_by_stream_order_and_by_id():
    from syncpin import wire
    from syncpin.jobs import Event, _JobBase

    job = _JobBase("j")
    ev = lambda i: Event("progress", wire.ProgressEvent(fraction=0.5), i)  # noqa: E731
    got = [e.id for e in map(ev, ["5-0", "5-1", "5-1", "4-9", "6-0", "10-0", "9-99"]) if job._accept(e)]
    assert got == ["5-0", "5-1", "6-0", "10-0"]  # numeric order, not string order ("10-0" > "9-99")
    assert job.stream_stats.duplicates_dropped == 3 and job._headers()["last-event-id"] == "10-0"
    other = _JobBase("k")
    assert [e.id for e in map(ev, ["a", "b", "a"]) if other._accept(e)] == ["a", "b"]
