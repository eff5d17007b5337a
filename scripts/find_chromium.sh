#!/usr/bin/env bash
# Find a Chromium for the browser tests (tests/web), or install Debian's `chromium` package when running as
# root with apt-get. Never fails the build: without a browser, tests/web skips and says why.
set -u
for c in "${SYNCPIN_CHROMIUM:-}" /usr/bin/chromium "$(command -v chromium 2>/dev/null)"; do
    if [ -n "$c" ] && [ -x "$c" ]; then
        echo "browser tests: using $c"
        exit 0
    fi
done
if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1; then
    echo "browser tests: installing Debian's chromium package"
    if ! DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium >/dev/null 2>&1; then
        apt-get update -q >/dev/null 2>&1 && DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium >/dev/null 2>&1
    fi
    if [ -x /usr/bin/chromium ]; then
        echo "browser tests: using /usr/bin/chromium"
        exit 0
    fi
fi
echo "browser tests: no Chromium found and none could be installed (not root, or no apt-get); tests/web will skip"
exit 0
