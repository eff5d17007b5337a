"""``python -m service.redis_host``: the embedded Redis alone, for workers and API replicas on other hosts.

The usual Redis host is the service itself (``REDIS_BIND=0.0.0.0 python -m service``: its embedded Redis
also listens on TCP); this runs the same server (``service.embedded``: ``DATA_DIR``, AOF, one server per
directory, password) without an API, on a host of its own. It needs ``REDIS_BIND`` and runs until
SIGTERM or SIGINT, when the server saves and stops.

``python -m service.redis_host --url`` prints the ``REDIS_URL`` that workers on other hosts use for the
Redis of this ``DATA_DIR`` (with its password; written by the server's last start with ``REDIS_BIND``,
into ``DATA_DIR/redis.remote-url``, mode 0600), and nothing else::

    REDIS_URL="$(ssh redis-host 'cd /srv/syncpin && python -m service.redis_host --url')" python -m service.worker
"""
from __future__ import annotations

import argparse
import logging
import os
import signal
import sys
import threading

from service.embedded import DataDirBusy, EmbeddedRedis, RedisStartFailed, redacted
from service.settings import Settings

log = logging.getLogger("syncpin.redis_host")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m service.redis_host", description=__doc__.split("\n\n")[0])
    parser.add_argument("--url", action="store_true", help="print the REDIS_URL for other hosts and exit")
    args = parser.parse_args(argv)
    settings = Settings()
    if args.url:
        try:
            print((settings.data_dir / "redis.remote-url").read_text().strip())
        except FileNotFoundError:
            sys.exit(f"{settings.data_dir / 'redis.remote-url'} does not exist: the Redis of DATA_DIR={settings.data_dir} "
                     "has not listened on TCP yet (start it with REDIS_BIND: python -m service, or "
                     "python -m service.redis_host)")
        return
    tcp = settings.embedded_tcp()
    if not tcp["bind"]:
        sys.exit("REDIS_BIND is not set: say which addresses the Redis listens on for other hosts "
                 "(e.g. REDIS_BIND=0.0.0.0)")
    logging.basicConfig(level=os.environ.get("LOG_LEVEL", "INFO").upper(),
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    try:
        server = EmbeddedRedis(settings.data_dir, stop_timeout=settings.redis_stop_timeout, **tcp)
    except (DataDirBusy, RedisStartFailed) as exc:
        sys.exit(str(exc))
    server.supervise(settings.redis_watch_interval)  # a redis-server that dies is started again on its data
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    log.info("Redis (pid %d) on %s port %d, data in %s; other hosts use REDIS_URL=%s (the password is in %s)",
             server.pid, server.bind, server.port, server.data_dir, redacted(server.remote_url),
             server.data_dir / "redis.password")
    try:
        stop.wait()
    finally:
        server.close()


if __name__ == "__main__":
    main()
