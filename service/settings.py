"""Service settings, read from the environment (README, "Configuration").

Every limit on request sizes lives here, so that an operator can tighten or relax them without a code
change; the wire models only carry parser-level caps.
"""
from __future__ import annotations

import os
from functools import lru_cache
from pathlib import Path
from typing import Literal

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict


class Settings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="", extra="ignore", case_sensitive=False)

    host: str = "127.0.0.1"
    port: int = Field(8000, ge=0, le=65535)
    data_dir: Path = Path(".syncpin-data")
    redis_url: str | None = None
    workers: int | None = Field(None, ge=0, le=256, description="local worker processes; None: cores if embedded, 0 with REDIS_URL")
    worker_nice: int = Field(5, ge=0, le=19, description="niceness of the local workers: they share the machine "
                             "with the API, whose requests and event streams must not wait behind simulations "
                             "(python -m service.worker elsewhere is not affected)")
    key_prefix: str = "syncpin"

    # Access. Unset: the API is open (a warning at startup when HOST is not a loopback address).
    api_keys: str | None = Field(None, description="comma-separated keys; when set, every /v1 route and "
                                 "/metrics need 'Authorization: Bearer <key>', and a job is visible only "
                                 "to the key that created it")
    metrics_key: str | None = Field(None, description="the operator's key: /metrics shows service-wide counts "
                                    "(queue, workers, every key's jobs) only to it; any other key sees its own "
                                    "jobs' counts. Unset: the first key of API_KEYS")

    # Process pool for analyses and MSFs (never on the event loop).
    pool_workers: int = Field(max(1, os.cpu_count() or 1), ge=1, le=256)
    admission_budget: float = Field(2.0, gt=0, description="seconds a request may expect to wait for an engine "
                                    "process; beyond it the answer is 503 with Retry-After")
    admission_prior: float = Field(0.05, gt=0, description="service time (s) assumed for an endpoint before "
                                   "one of its requests was measured")
    pool_queue: int = Field(1024, ge=0, description="requests allowed to wait for a pool process at once, "
                            "whatever their expected wait (a bound on memory); beyond it, 503")
    analysis_timeout: float = Field(30.0, gt=0)
    msf_timeout: float = Field(120.0, gt=0)
    thresholds_timeout: float = Field(300.0, gt=0, description="POST /v1/thresholds (trajectory exponents)")
    retry_after: int = Field(2, ge=1, description="Retry-After (s) of a 503 when the job store is unavailable")

    # Input limits.
    max_body_bytes: int = Field(16 * 1024 * 1024, ge=1024)
    # 10^5 nodes, the engine's design size: measured through bridge.analysis on a 2-core machine, the
    # 10^5-node synthetic network takes 11.9 s (ca_condmat, 21 363 nodes: 2.6 s), inside analysis_timeout.
    max_nodes: int = Field(100_000, ge=1)
    max_edges: int = Field(500_000, ge=0)
    max_node_params: int = Field(16, ge=0, le=64, description="names in a network's node_params (each is one "
                                 "value per node; at most syncpin.wire.MAX_PARAMS = 64)")
    # Simulations are limited by what they cost (engine.cost: the engine's own step rule), not by their
    # node count: the US grid (4941 nodes) costs ~23 s per eta value and 1000 time units on one core.
    max_sweep_points: int = Field(1_000, ge=1)
    max_seeds: int = Field(16, ge=1, description="seeds of one simulation request")
    max_samples: int = Field(200_000, ge=1, description="samples of one run; the job's engine runs with it")
    max_steps: int = Field(20_000_000, ge=1, description="RK4 steps (t_transient + t_measure) / dt of one run, dt "
                           "from the engine's step rule; the job's engine runs with this limit")
    max_sim_node_steps: float = Field(2e10, gt=0, description="(nodes + controllers) x steps x sweep values x "
                                      "seeds of one job (engine.cost.simulation_cost)")
    max_job_seconds: float = Field(600.0, gt=0, description="estimated single-core seconds of one simulation "
                                   "job (engine.cost, times COST_FACTOR)")
    cost_factor: float = Field(1.0, gt=0, description="this machine's time per node-step relative to engine.cost's "
                               "calibration (4.6 ms per node x eta x 1000 t.u., bench/bench_simulate.py)")
    max_msf_points: int = Field(2_000, ge=2)
    max_msf_seconds: float = Field(30.0, gt=0, description="estimated single-core seconds of one master stability "
                                   "function (engine.cost.msf_cost, times COST_FACTOR)")
    max_expression_chars: int = Field(2_000, ge=1)
    max_design_work: float = Field(1e11, gt=0, description="eigen-solve work of one POST /v1/control-designs "
                                   "search (engine.cost.design_work: groups of intertwined clusters x their "
                                   "subsets x bisections; engine.cost.MAX_DESIGN_WORK, at most about 13 s of one core)")
    design_timeout: float = Field(60.0, gt=0, description="POST /v1/control-designs: the MSF, the spectra "
                                  "and the search")
    max_pattern_entries: int = Field(20_000, ge=1, description="patterns on one page of POST /v1/patterns "
                                     "(limit x listed factors; the US grid's 302 factors x 10 is 3020)")
    pattern_work: int = Field(2_000_000, ge=1, description="scoring work of POST /v1/patterns over its "
                              "non-symmetric factors, partitions x support size squared; factors cut by it "
                              "say complete: false (engine.catalogue)")
    max_kernel_source: int = Field(60_000, ge=1, description="characters of the generated per-model kernel code "
                                   "(right-hand sides and Jacobian, common subexpressions shared); a model above it "
                                   "is a 422 on model.rhs")

    # Compiled kernels (engine.kernels): bounded LRU caches, a killable compile, warm built-ins.
    kernel_cache_memory: int = Field(64, ge=1, description="kernel modules kept imported per process (LRU)")
    kernel_cache_disk: int = Field(256, ge=1, description="kernels kept in the kernel directory (LRU); each "
                                   "is about 0.4 MB of source and machine code (MSF and network parts)")
    kernel_compile_timeout: float = Field(60.0, gt=0, description="seconds a worker's kernel compile may take "
                                          "(in a child process, killed on cancel or timeout)")
    kernel_warm: Literal["single", "diagonal", "none"] = Field(
        "single", description="built-in kernels compiled/loaded when pool processes and workers start: every "
        "built-in model with every one-entry coupling (single), with the diagonal ones only, or none")

    # Queue and workers.
    job_ttl: int = Field(7 * 24 * 3600, ge=60, description="seconds a job and its events are kept")
    claim_timeout: float = Field(15.0, gt=0, description="a task idle this long is reclaimed (XAUTOCLAIM)")
    heartbeat_interval: float = Field(1.0, gt=0)
    cancel_poll: float = Field(0.2, gt=0, description="how often a running task checks for cancellation")
    max_attempts: int = Field(3, ge=1, description="starts of a task before the job is dead-lettered")
    sweep_chunk: int = Field(32, ge=1, description="at most this many sweep values per task (the engine "
                             "integrates a task's values as the lanes of one kernel call, 32 at most)")
    sample_flush: float = Field(0.1, gt=0, description="seconds between batched event writes")
    sse_ping: float = Field(10.0, gt=0)
    sse_block_ms: int = Field(1000, ge=10, description="block time of the event hub's one XREAD")
    sse_buffer: int = Field(10_000, ge=100, description="events an open stream may lag behind its job (kept "
                            "once per job, shared by its streams); a stream further behind is cut with a "
                            "'cut' event, and resumes by reconnecting with Last-Event-ID")
    sse_pool_reads: int = Field(8, ge=1, description="request-pool connections the event streams' short "
                                "reads (catch-up, job checks) may use at once")
    sse_coalesce: float = Field(0.2, ge=0, le=5, description="seconds the event hub waits after a fan-out "
                                "before reading again: events of a busy job reach each stream in fewer sends")

    # HTTP hygiene (service/http.py): read deadlines and the connection cap uvicorn lacks.
    header_timeout: float = Field(10.0, gt=0, description="seconds from connecting (or from a keep-alive "
                                  "request's first byte) to the end of the request headers; then 408, closed")
    body_timeout: float = Field(30.0, gt=0, description="seconds from the end of the headers to the end "
                                "of the body; then 408, closed")
    keep_alive_timeout: float = Field(5.0, gt=0, description="idle seconds before a keep-alive connection "
                                      "is closed")
    max_connections: int = Field(2048, ge=1, description="open connections (event streams included); one "
                                 "more gets a 503 with Retry-After")

    # The embedded Redis (service/embedded.py).
    redis_stop_timeout: float = Field(10.0, gt=0, description="seconds a stopping redis-server gets to "
                                      "save before it is killed")
    redis_watch_interval: float = Field(0.5, gt=0, le=60, description="seconds between checks that the "
                                        "embedded redis-server lives; a dead one is restarted on the same data")

    # Connections to Redis (embedded or REDIS_URL), service/store.py.
    redis_timeout: float = Field(10.0, gt=0, description="seconds to connect to Redis, or to wait for an answer, "
                                 "before the connection counts as lost")
    redis_reconnect: float = Field(10.0, ge=0, description="seconds a worker's Redis command keeps reconnecting "
                                   "(backoff from 0.1 s, doubling up to 1 s) before the worker gives the task "
                                   "back; an API request waits at most 1 s, then answers 503")
    worker_forget_after: float = Field(86400.0, gt=0, description="seconds after its last heartbeat that a "
                                       "worker which did not stop cleanly is dropped from /metrics")
    redis_bind: str | None = Field(None, description="addresses (space-separated, e.g. 0.0.0.0) on which the "
                                   "embedded Redis also listens over TCP, for workers on other hosts; it then "
                                   "requires REDIS_PASSWORD. Unset: its unix socket only")
    redis_port: int = Field(6379, ge=1, le=65535, description="TCP port of the embedded Redis (with REDIS_BIND)")
    # Letters, digits and ._~- only: the password goes verbatim into redis.conf and into redis:// URLs.
    redis_password: str | None = Field(None, min_length=16, max_length=512, pattern=r"^[A-Za-z0-9._~-]+$",
                                       description="password of the embedded Redis when it listens on TCP "
                                       "(16 to 512 of A-Z a-z 0-9 . _ ~ -); unset: one is generated once and "
                                       "kept in DATA_DIR/redis.password")


    def embedded_tcp(self) -> dict:
        """How the embedded Redis listens (``EmbeddedRedis`` keywords): REDIS_BIND, REDIS_PORT, REDIS_PASSWORD."""
        return {"bind": self.redis_bind.strip() if self.redis_bind and self.redis_bind.strip() else None,
                "port": self.redis_port, "password": self.redis_password}

    def keys(self) -> tuple[str, ...]:
        """The API keys (``API_KEYS`` split at commas, blanks dropped); empty: the API is open."""
        return tuple(k.strip() for k in (self.api_keys or "").split(",") if k.strip())

    def operator_key(self) -> str | None:
        """The key that sees service-wide metrics: ``METRICS_KEY``, else the first of ``API_KEYS``; None
        when neither is set (an open service shows them to everyone)."""
        return (self.metrics_key or "").strip() or next(iter(self.keys()), None)


@lru_cache(maxsize=1)
def get_settings() -> Settings:
    return Settings()
