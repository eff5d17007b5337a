"""Hosts made of Linux network namespaces, for the scale-out test and bench (``ip`` from iproute2, root).

Each host is a namespace with one interface, ``eth0``, addressed ``10.200.0.<n>/24``; its cable is a veth
pair whose other end is a port of the bridge ``br0`` in a namespace of its own (the switch). Only
namespaces made here carry these addresses: the machine's own namespace gets no interface, address or
route. Cutting a host's link sets its switch port down (``ip link set down``): the host keeps its address
and its TCP connections, and its packets go nowhere until the port is up again, as with a pulled cable.

Processes run in a host with ``ip netns exec`` (each in its own session, so that a stop reaches its
children). The test process talks to the hosts from a host of its own (``Lab.call``): Linux switches the
network namespace per thread, so one thread of this process enters that namespace and runs the calls.
``Lab.close`` stops every process in every namespace (also the daemonized redis-server) and deletes the
namespaces; it runs however the test ends, and a later run removes what a killed run left behind.
"""
from __future__ import annotations

import concurrent.futures
import ctypes
import os
import shutil
import signal
import subprocess
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

PREFIX = "syncpin-lab-"
SUBNET = "10.200.0"
CLONE_NEWNET = 0x40000000


def unavailable() -> str | None:
    """Why this machine cannot build a lab (for ``pytest.skip``), or None."""
    if shutil.which("ip") is None:
        return "no `ip` command (Debian: apt-get install iproute2)"
    probe = f"{PREFIX}probe-{os.getpid()}"
    r = subprocess.run(["ip", "netns", "add", probe], capture_output=True, text=True)
    if r.returncode != 0:
        return f"cannot create network namespaces here (`ip netns add`: {r.stderr.strip() or r.returncode}; needs root)"
    try:
        r = subprocess.run(["ip", "-n", probe, "link", "add", "v0", "type", "veth", "peer", "name", "v1"],
                           capture_output=True, text=True)
        if r.returncode != 0:
            return f"cannot create veth pairs here (`ip link add ... type veth`: {r.stderr.strip()})"
    finally:
        subprocess.run(["ip", "netns", "del", probe], capture_output=True)
    return None


def _ip(*args: str) -> None:
    r = subprocess.run(["ip", *args], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"ip {' '.join(args)}: {r.stderr.strip()}")


def _pids_in(ns: str) -> list[int]:
    r = subprocess.run(["ip", "netns", "pids", ns], capture_output=True, text=True)
    return [int(p) for p in r.stdout.split()] if r.returncode == 0 else []


def _delete(ns: str) -> None:
    """Kill whatever still runs in ``ns`` (SIGTERM, then SIGKILL), then delete it."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        pids = _pids_in(ns)
        for pid in pids:
            try:
                os.kill(pid, sig)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + 10
        while pids and _pids_in(ns) and time.monotonic() < deadline:
            time.sleep(0.1)
    subprocess.run(["ip", "netns", "del", ns], capture_output=True)


def remove_leftovers() -> None:
    """Delete the namespaces of earlier labs whose test process is gone (a killed run)."""
    r = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True)
    for line in r.stdout.splitlines():
        name = line.split()[0] if line.split() else ""
        if not name.startswith(PREFIX) or name.startswith(PREFIX + "probe"):
            continue
        try:
            owner = int(name[len(PREFIX):].split("-")[0])
        except ValueError:
            continue
        if owner != os.getpid() and not Path(f"/proc/{owner}").exists():
            _delete(name)


@dataclass(frozen=True)
class Host:
    name: str      # also the switch port's name
    ns: str        # the network namespace
    address: str   # of its eth0


class Lab:
    def __init__(self):
        remove_leftovers()
        self.tag = f"{PREFIX}{os.getpid()}-{uuid.uuid4().hex[:4]}-"
        self.switch = self.tag + "sw"
        self.hosts: dict[str, Host] = {}
        self.procs: list[subprocess.Popen] = []
        self._threads: dict[str, concurrent.futures.ThreadPoolExecutor] = {}
        _ip("netns", "add", self.switch)
        _ip("-n", self.switch, "link", "add", "br0", "type", "bridge")
        _ip("-n", self.switch, "link", "set", "br0", "up")

    def host(self, name: str) -> Host:
        """A new host on the switch, with the next address."""
        h = Host(name, self.tag + name, f"{SUBNET}.{len(self.hosts) + 1}")
        _ip("netns", "add", h.ns)
        self.hosts[name] = h
        _ip("-n", self.switch, "link", "add", name, "type", "veth", "peer", "name", "eth0", "netns", h.ns)
        _ip("-n", self.switch, "link", "set", name, "master", "br0", "up")
        _ip("-n", h.ns, "addr", "add", f"{h.address}/24", "dev", "eth0")
        _ip("-n", h.ns, "link", "set", "eth0", "up")
        _ip("-n", h.ns, "link", "set", "lo", "up")
        return h

    def cut(self, host: Host) -> None:
        _ip("-n", self.switch, "link", "set", host.name, "down")

    def restore(self, host: Host) -> None:
        _ip("-n", self.switch, "link", "set", host.name, "up")

    def run(self, host: Host, argv: list[str], *, env: dict, log: Path, cpu: int | None = None,
            cwd: Path | None = None) -> subprocess.Popen:
        """Start ``argv`` in ``host`` (on CPU ``cpu`` only, with taskset, when given); output to ``log``."""
        pin = ["taskset", "-c", str(cpu)] if cpu is not None else []
        with open(log, "ab") as out:
            p = subprocess.Popen(["ip", "netns", "exec", host.ns, *pin, *argv], env=env, cwd=cwd, stdout=out,
                                 stderr=subprocess.STDOUT, start_new_session=True)
        self.procs.append(p)
        return p

    def call(self, host: Host, fn, *args, **kwargs):
        """``fn(*args, **kwargs)`` in ``host``'s network: in a thread of this process that entered it."""
        if host.name not in self._threads:
            fd = os.open(f"/run/netns/{host.ns}", os.O_RDONLY)

            def enter() -> None:
                try:
                    if ctypes.CDLL(None, use_errno=True).setns(fd, CLONE_NEWNET) != 0:
                        raise OSError(ctypes.get_errno(), f"setns into {host.ns}")
                finally:
                    os.close(fd)

            self._threads[host.name] = concurrent.futures.ThreadPoolExecutor(1, initializer=enter)
        return self._threads[host.name].submit(fn, *args, **kwargs).result()

    @staticmethod
    def stop(proc: subprocess.Popen, timeout: float = 15.0) -> None:
        """SIGTERM to the process' session, SIGKILL after ``timeout``."""
        if proc.poll() is not None:
            return
        try:
            os.killpg(proc.pid, signal.SIGTERM)
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        except ProcessLookupError:
            pass

    def close(self) -> None:
        for ex in self._threads.values():
            ex.shutdown(wait=False, cancel_futures=True)
        for p in reversed(self.procs):  # workers and the API before Redis, which saves as it stops
            self.stop(p)
        for h in self.hosts.values():
            _delete(h.ns)
        _delete(self.switch)
