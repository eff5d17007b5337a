"""The service's Prometheus metrics (``GET /metrics``), one registry per app.

They are service-wide (every key's requests and jobs, the workers and their hosts), so only the operator
sees them (``METRICS_KEY``, or the first of ``API_KEYS``); any other key gets :func:`key_exposition`, the
counts of its own jobs."""
from __future__ import annotations

from prometheus_client import CollectorRegistry, Gauge, Histogram, generate_latest


class Metrics:
    def __init__(self):
        self.registry = CollectorRegistry()
        self.latency = Histogram("syncpin_request_seconds", "HTTP request latency", ["method", "route", "status"],
                                 registry=self.registry,
                                 buckets=(.001, .0025, .005, .01, .025, .05, .1, .25, .5, 1, 2.5, 5, 10, 30, 60))
        self.queue_depth = Gauge("syncpin_queue_depth", "tasks waiting for a worker", registry=self.registry)
        self.tasks_pending = Gauge("syncpin_tasks_pending", "tasks claimed by a worker and not yet acked",
                                   registry=self.registry)
        self.jobs = Gauge("syncpin_jobs", "jobs by state (queued/running: now; terminal: total since the "
                                          "Redis was created)", ["state"], registry=self.registry)
        self.heartbeat = Gauge("syncpin_worker_heartbeat_age_seconds", "seconds since each worker's last "
                                                                        "heartbeat", ["worker"], registry=self.registry)
        self.workers_alive = Gauge("syncpin_workers_alive", "workers with a heartbeat in the last 3 claim "
                                                             "timeouts", registry=self.registry)
        self.pool_busy = Gauge("syncpin_pool_busy", "engine pool processes computing", registry=self.registry)
        self.redis_restarts = Gauge("syncpin_redis_restarts", "restarts of the embedded redis-server by this "
                                                              "process after it died", registry=self.registry)
        self.pool_wait = Gauge("syncpin_pool_expected_wait_seconds", "expected wait of a new request for an "
                                                                     "engine process", registry=self.registry)

    def observe_store(self, snap: dict, claim_timeout: float) -> None:
        self.queue_depth.set(snap["queue_depth"])
        self.tasks_pending.set(snap["pending"])
        for state, count in snap["jobs"].items():
            self.jobs.labels(state).set(count)
        self.heartbeat.clear()
        alive = 0
        for name, age in snap["worker_ages"].items():
            self.heartbeat.labels(name).set(age)
            alive += age < 3 * claim_timeout
        self.workers_alive.set(alive)


def key_exposition(counts: dict[str, int]) -> bytes:
    """The metrics of a key that is not the operator's: its own jobs by state."""
    registry = CollectorRegistry()
    jobs = Gauge("syncpin_key_jobs", "this key's jobs by state (queued/running: now; terminal: total since "
                                     "the Redis was created)", ["state"], registry=registry)
    for state, count in counts.items():
        jobs.labels(state).set(count)
    return generate_latest(registry)
