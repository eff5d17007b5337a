"""Redis for workers on other hosts: the embedded server on TCP with its password (REDIS_BIND, REDIS_PORT,
REDIS_PASSWORD; service/embedded.py), and a REDIS_URL with a password over TLS (rediss://).

Real redis-servers and real service and worker processes; the cross-host run itself is tests/service/test_netns.py.
"""
from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
import redis
from svc_helpers import read_events, run_body, submit, wait_for

from service.embedded import EmbeddedRedis, servers_in

ROOT = Path(__file__).resolve().parents[2]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_on_tcp_the_embedded_redis_needs_its_password_which_is_kept_private(tmp_path):
    port = free_port()
    server = EmbeddedRedis(tmp_path / "data", bind="127.0.0.1", port=port)
    try:
        pw_file = tmp_path / "data" / "redis.password"
        password = pw_file.read_text().strip()
        assert len(password) == 64 and int(password, 16) >= 0  # 256 random bits, hex
        for f in (pw_file, tmp_path / "data" / "redis.url", tmp_path / "data" / "redis.remote-url"):  # all hold it
            assert f.stat().st_mode & 0o777 == 0o600, f
        with pytest.raises(redis.AuthenticationError):
            redis.Redis(host="127.0.0.1", port=port, socket_timeout=5).ping()
        with pytest.raises(redis.AuthenticationError):
            redis.Redis(host="127.0.0.1", port=port, password="not-" + password, socket_timeout=5).ping()
        assert redis.Redis.from_url(server.remote_url, socket_timeout=5).ping()
        assert server.remote_url == f"redis://:{password}@127.0.0.1:{port}/0"
        url = subprocess.run([sys.executable, "-m", "service.redis_host", "--url"], cwd=ROOT, capture_output=True,
                             text=True, env={**os.environ, "DATA_DIR": str(tmp_path / "data")}, check=True).stdout
        assert url == server.remote_url + "\n"  # what an operator hands to the other hosts
        redis.Redis.from_url(server.url).set("kept", "1")  # the unix socket needs it too (server.url has it)
    finally:
        server.close()
    # The next start keeps the password, so the URL the remote workers were given stays valid.
    again = EmbeddedRedis(tmp_path / "data", bind="127.0.0.1", port=port)
    try:
        assert again.password == password and again.remote_url == server.remote_url
        assert redis.Redis.from_url(again.remote_url, socket_timeout=5).get("kept") == b"1"
    finally:
        again.close()


def test_a_restarted_server_listens_on_tcp_with_the_same_password(tmp_path):
    """Supervision (EmbeddedRedis.supervise) restarts a killed server as it was configured: on TCP, with
    the same password, on the same data."""
    import os
    import signal

    port = free_port()
    server = EmbeddedRedis(tmp_path / "data", bind="127.0.0.1", port=port)
    try:
        server.supervise(0.2)
        client = redis.Redis.from_url(server.remote_url, socket_timeout=5)
        client.set("kept", "1")
        time.sleep(1.5)  # appendfsync everysec: the AOF has it
        old = server.pid
        os.kill(old, signal.SIGKILL)
        wait_for(lambda: server.pid != old and server.alive(), timeout=60, interval=0.1)
        assert redis.Redis.from_url(server.remote_url, socket_timeout=5).get("kept") == b"1"
        with pytest.raises(redis.AuthenticationError):
            redis.Redis(host="127.0.0.1", port=port, socket_timeout=5).ping()
    finally:
        server.close()


def test_a_server_left_running_that_listens_otherwise_is_replaced(service_factory, tmp_path):
    """After a kill -9, the next start adopts the redis-server left running only when it listens as the
    settings now say; one started without TCP is stopped (it saves) and a new one listens on TCP."""
    import signal

    data = tmp_path / "data"
    a = service_factory(workers=0, data_dir=data)
    redis.Redis.from_url(a.redis_url).set("kept", "1")
    (orphan,) = servers_in(data)
    os.killpg(a.proc.pid, signal.SIGKILL)
    a.proc.wait()
    port = free_port()
    b = service_factory(workers=0, data_dir=data, redis_bind="127.0.0.1", redis_port=port, log_level="INFO")
    (server,) = servers_in(data)
    assert server != orphan
    password = (data / "redis.password").read_text().strip()
    assert redis.Redis(host="127.0.0.1", port=port, password=password, socket_timeout=5).get("kept") == b"1"
    log = (data / f"service-{b.port}.log").read_text()
    assert password not in log and "redis://:***@127.0.0.1" in log  # the log names the URL, not the password


def test_a_bind_address_not_on_this_host_is_one_line_and_exit_1(tmp_path, process_env):
    # 192.0.2.1 (TEST-NET-1, RFC 5737) is on no host: binding to it fails at once, nothing is sent.
    p = subprocess.run([sys.executable, "-m", "service"], cwd=ROOT, capture_output=True, text=True, timeout=120,
                       env=process_env(DATA_DIR=tmp_path / "data", PORT=free_port(), WORKERS=0,
                                       REDIS_BIND="192.0.2.1", REDIS_PORT=free_port()))
    assert p.returncode == 1
    err = [ln for ln in (p.stdout + p.stderr).splitlines() if ln.strip()]
    assert "Traceback" not in p.stderr
    assert "REDIS_BIND='192.0.2.1'" in err[-1] and "Cannot assign requested address" in err[-1], err[-3:]


def test_a_worker_with_a_wrong_password_says_so_in_one_line(tmp_path, process_env):
    port = free_port()
    server = EmbeddedRedis(tmp_path / "data", bind="127.0.0.1", port=port)
    try:
        wrong = server.remote_url.replace("://:", "://:wrong")
        p = subprocess.run([sys.executable, "-m", "service.worker"], cwd=ROOT, capture_output=True, text=True,
                           timeout=120, env=process_env(REDIS_URL=wrong))
    finally:
        server.close()
    assert p.returncode == 1
    last = p.stderr.strip().splitlines()[-1]
    assert last.startswith(f"REDIS_URL=redis://:***@127.0.0.1:{port}/0: Redis refused the password"), last
    assert server.password not in p.stdout + p.stderr


# ---------------------------------------------------------------------------------------------- TLS

def _tls_redis(tmp_path: Path, password: str) -> tuple[list, str]:
    """The command line of a plain redis-server on TLS only, with a self-signed certificate for 127.0.0.1,
    and its URL; skipped where redis-server or openssl is missing."""
    binary, openssl = shutil.which("redis-server"), shutil.which("openssl")
    if not binary or not openssl:
        pytest.skip("redis-server and openssl are needed for the TLS test")
    cert, key = tmp_path / "cert.pem", tmp_path / "key.pem"
    subprocess.run([openssl, "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1", "-subj", "/CN=127.0.0.1",
                    "-addext", "subjectAltName=IP:127.0.0.1", "-keyout", key, "-out", cert],
                   check=True, capture_output=True)
    port = free_port()
    argv = [binary, "--port", "0", "--tls-port", str(port), "--bind", "127.0.0.1", "--tls-cert-file", cert,
            "--tls-key-file", key, "--tls-ca-cert-file", cert, "--tls-auth-clients", "no", "--requirepass", password,
            "--save", "", "--appendonly", "no", "--dir", tmp_path]
    return argv, f"rediss://:{password}@127.0.0.1:{port}/0?ssl_ca_certs={cert}"


def test_a_worker_waits_for_a_tls_redis_and_runs_a_job_over_it(service_factory, worker_factory, tmp_path):
    """The worker starts before its Redis (another host, another container) and waits for it, logging the
    URL without the password; then a job runs over rediss:// with a password."""
    password = "tls-test-password-0123456789"
    argv, url = _tls_redis(tmp_path, password)
    port = int(url.split(":")[3].split("/")[0])
    worker = worker_factory(url, log_level="INFO")
    log = Path(worker.log.name)
    # It finds no Redis and waits, naming the URL without its password.
    wait_for(lambda: f"Redis at rediss://:***@127.0.0.1:{port}/0" in log.read_text(), timeout=120, interval=0.2)
    assert "is not reachable" in log.read_text() and worker.proc.poll() is None
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        deadline = time.monotonic() + 10
        while True:
            try:
                redis.Redis.from_url(url, socket_timeout=2).ping()
                break
            except redis.ConnectionError:
                if proc.poll() is not None:
                    pytest.skip(f"this redis-server did not start with TLS: {proc.stdout.read().strip()[-300:]}")
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.1)
        with pytest.raises(redis.ConnectionError):  # no plain RESP on the TLS port
            redis.Redis(host="127.0.0.1", port=port, password=password, socket_timeout=2).ping()
        api = service_factory(redis_url=url, workers=0)
        events = read_events(api.url, submit(api.url, run_body(20.0, samples=20)), timeout=180)
        assert events[-1].data == {"status": "succeeded"}
        assert sum(e.event == "sample" for e in events) == 21  # t = 0, 1, ..., 20
        assert worker.proc.poll() is None
        assert password not in log.read_text()
    finally:
        proc.terminate()
        proc.wait(10)
