"""Local workers of ``python -m service`` run below the API's priority (WORKER_NICE), so that requests and
event streams do not wait behind simulations on a shared machine (issue 10: p99 with 1000 streams connecting
to a busy job, docs/benchmarks-service.md)."""
from __future__ import annotations

import psutil
from svc_helpers import wait_for


def test_local_workers_run_at_worker_nice_and_the_api_does_not(service_factory):
    svc = service_factory(workers=2, worker_nice=7)
    api = psutil.Process(svc.proc.pid)

    def workers():
        found = [p for p in api.children(recursive=True) if "service.worker" in " ".join(p.cmdline())]
        return found if len(found) == 2 else None

    found = wait_for(workers, timeout=30)
    assert [p.nice() for p in found] == [api.nice() + 7] * 2
    assert api.nice() == psutil.Process().nice()  # the API itself keeps the priority it was started with
