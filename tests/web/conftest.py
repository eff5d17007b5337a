"""Fixtures of the browser tests: a real headless Chromium (Debian's ``chromium``, through Playwright) and a
page on the live service that records console errors, page errors and requests to other origins."""
from __future__ import annotations

import os
import shutil
from pathlib import Path
from urllib.parse import urlsplit

import pytest

ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]


def chromium_path() -> str | None:
    for candidate in (os.environ.get("SYNCPIN_CHROMIUM"), "/usr/bin/chromium", shutil.which("chromium")):
        if candidate and Path(candidate).exists():
            return candidate
    return None


@pytest.fixture(scope="module")
def browser():
    sync_playwright = pytest.importorskip("playwright.sync_api", reason="playwright is in the test extra").sync_playwright
    path = chromium_path()
    if path is None:
        pytest.skip("no Chromium: install Debian's 'chromium' package (make test does, as root)")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=path, args=ARGS)
        try:
            yield b
        finally:
            b.close()


@pytest.fixture
def page(browser, live_service):
    """A page that records console errors, page errors and every request to another origin."""
    context = browser.new_context(viewport={"width": 1100, "height": 900}, accept_downloads=True)
    pg = context.new_page()
    origin = urlsplit(live_service)
    problems: dict[str, list[str]] = {"console": [], "foreign": []}
    pg.on("console", lambda m: problems["console"].append(m.text) if m.type == "error" else None)
    pg.on("pageerror", lambda e: problems["console"].append(str(e)))

    def on_request(req):
        u = urlsplit(req.url)
        if u.scheme in ("data", "blob"):
            return
        if (u.scheme, u.hostname, u.port) != (origin.scheme, origin.hostname, origin.port):
            problems["foreign"].append(req.url)

    pg.on("request", on_request)
    pg.problems = problems
    yield pg
    context.close()
