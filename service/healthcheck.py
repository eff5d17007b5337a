"""``python -m service.healthcheck``: the container HEALTHCHECK, one image for both roles.

API (default): ``GET /healthz`` on ``PORT`` answers 200. Worker (``SYNCPIN_ROLE=worker``): the worker's
heartbeat file (``HEARTBEAT_FILE``) was touched in the last 30 s (the heartbeat thread touches it every
``HEARTBEAT_INTERVAL``, also while a simulation runs).
"""
from __future__ import annotations

import os
import sys
import time
import urllib.request


def main() -> int:
    if os.environ.get("SYNCPIN_ROLE") == "worker":
        path = os.environ.get("HEARTBEAT_FILE", "/tmp/syncpin-worker.alive")
        try:
            return 0 if time.time() - os.path.getmtime(path) < 30 else 1
        except OSError:
            return 1
    port = os.environ.get("PORT", "8000")
    try:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/healthz", timeout=3) as r:
            return 0 if r.status == 200 else 1
    except Exception:  # noqa: BLE001
        return 1


if __name__ == "__main__":
    sys.exit(main())
