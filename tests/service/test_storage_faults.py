"""Storage faults (issue 20), under real conditions: a full disk (a small tmpfs, filled mid-job) under the
embedded Redis, and a DATA_DIR the service cannot use at start.

A full disk makes Redis refuse writes (MISCONF: it cannot write its AOF). A write request is then a 507
naming the cause, and the job running at that moment is neither lost nor left ``running``: its worker
waits until the store takes writes again and retries the task, or (attempts spent) fails the job with
the reason.
"""
from __future__ import annotations

import contextlib
import errno
import os
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest
import redis
from svc_helpers import read_events, run_body, status, submit, wait_for

ROOT = Path(__file__).resolve().parents[2]


@contextlib.contextmanager
def tmpfs(path: Path, size: str, *options: str):
    """A tmpfs of ``size`` at ``path`` (root only; the test is skipped where mounting is not permitted)."""
    path.mkdir(parents=True, exist_ok=True)
    opts = ",".join((f"size={size}", *options))
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", opts, "tmpfs", str(path)], capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({done.stderr.strip() or done.returncode}): the test needs root "
                    f"and mount permission")
    try:
        yield path
    finally:
        for _ in range(50):
            if subprocess.run(["umount", str(path)], capture_output=True).returncode == 0:
                break
            time.sleep(0.2)  # a redis-server still closing its files


def fill(path: Path) -> Path:
    """Write a file into ``path`` until its file system is full."""
    filler = path / "filler"
    chunk = b"\0" * 65536
    with open(filler, "wb", buffering=0) as f:
        try:
            while True:
                f.write(chunk)
        except OSError as exc:
            assert exc.errno == errno.ENOSPC, exc
    with contextlib.suppress(OSError), open(filler, "ab", buffering=0) as f:  # the last partial block
        while True:
            f.write(b"\0" * 512)
    return filler


def job_hash(url: str, job_id: str) -> dict:
    c = redis.Redis.from_url(url, decode_responses=True)
    try:
        return c.hgetall(f"syncpin:job:{job_id}")
    finally:
        c.close()


@pytest.mark.parametrize("max_attempts", [3, 1])
def test_a_disk_that_fills_mid_job_is_a_507_and_the_job_is_retried_or_failed(service_factory, tmp_path,
                                                                             max_attempts):
    with tmpfs(tmp_path / "data", "16m") as data:
        svc = service_factory(workers=1, data_dir=data, max_attempts=max_attempts)
        os.posix_fallocate(svc.log.fileno(), 0, 4 << 20)  # the service's log (in DATA_DIR) keeps its room
        try:
            job = submit(svc.url, run_body(30000.0, samples=6000))
            wait_for(lambda: status(svc.url, job)["progress"] >= 0.05, timeout=120, interval=0.2)
            filler = fill(data)

            def refused():
                r = httpx.post(svc.url + "/v1/simulations", json=run_body(10.0, samples=5), timeout=30)
                return r if r.status_code != 202 else None

            r = wait_for(refused, timeout=60, interval=0.2)
            assert r.status_code == 507, r.text
            assert "Redis cannot write to its disk" in r.json()["detail"]
            assert "No space left on device" in r.json()["detail"] or "RDB" in r.json()["detail"]
            ready = httpx.get(svc.url + "/readyz", timeout=10)
            assert ready.status_code == 503 and "cannot write to its disk" in ready.json()["checks"]["redis"]
            assert httpx.get(svc.url + "/healthz", timeout=10).json()["status"] == "degraded"
            assert httpx.get(f"{svc.url}/v1/simulations/{job}", timeout=10).status_code == 200  # reads still work
            time.sleep(2)

            filler.unlink()  # space returns: Redis writes again (its retry of the AOF write, or of the RDB save)
            wait_for(lambda: httpx.get(svc.url + "/readyz", timeout=10).status_code == 200, timeout=60, interval=0.5)
            events = read_events(svc.url, job, timeout=300)
            h = job_hash(svc.redis_url, job)
            assert "the job store failed under the task: Redis cannot write to its disk" in h["last_error"]
            final = status(svc.url, job)
            kinds = [e.event for e in events]
            assert kinds.count("end") == 1
            if max_attempts == 1:  # no attempt left: failed, with the reason
                assert final["status"] == "failed" and events[-1].data == {"status": "failed"}
                assert "Redis cannot write to its disk" in final["error"]["message"]
            else:  # retried: the job goes on, every sample once
                assert final["status"] == "succeeded" and int(h["attempts:0"]) == 2
                ts = [e.data["t"] for e in events if e.event == "sample"]
                assert len(ts) == 6001 and ts == sorted(set(ts))
        finally:
            svc.stop()  # before the tmpfs is unmounted


def start_service(data_dir, tmp_path) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("REDIS_URL", "WORKERS", "PORT", "HOST")}
    env.update(DATA_DIR=str(data_dir), WORKERS="0", PORT="0", LOG_LEVEL="WARNING",
               PYTHONPATH=str(ROOT) + os.pathsep + str(ROOT / "clients" / "python"))
    return subprocess.run([sys.executable, "-m", "service"], cwd=tmp_path, env=env, capture_output=True,
                          text=True, timeout=120)


def assert_one_line_exit(done: subprocess.CompletedProcess, *words: str) -> None:
    out = (done.stdout + done.stderr).strip().splitlines()
    assert done.returncode == 1, (done.returncode, out)
    assert len(out) == 1 and "Traceback" not in out[0], out
    for w in ("DATA_DIR", *words):
        assert w in out[0], out


def test_a_data_dir_that_is_a_file_is_one_line_and_exit_1(tmp_path):
    f = tmp_path / "a-file"
    f.write_text("not a directory\n")
    assert_one_line_exit(start_service(f, tmp_path), str(f), "is not a directory")
    assert_one_line_exit(start_service(f / "below", tmp_path), "is not usable")  # a path through a file


def test_an_unwritable_data_dir_is_one_line_and_exit_1(tmp_path):
    # Root writes anywhere whatever the permission bits: a read-only mount is what it cannot write.
    with tmpfs(tmp_path / "ro", "1m", "ro") as ro:
        assert_one_line_exit(start_service(ro, tmp_path), str(ro), "Read-only file system")
        assert_one_line_exit(start_service(ro / "data", tmp_path), "Read-only file system")
