"""The web app at ``/`` driven in a real headless Chromium (Debian's ``chromium``, through Playwright) against
a real ``python -m service`` with real workers. Skipped, saying why, only when no Chromium can be had
(``scripts/find_chromium.sh``, run by ``make test``, installs it when root).

Expected numbers are the paper's: the Nepal grid of Sec. IV.B has |Aut| = 86400 and eta_induce = 19.67
(eq. 12 with sigma_c = 8.3, epsilon = 0.3: 8.3/0.3 - 8)."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

pytest.importorskip("playwright.sync_api", reason="playwright is in the test extra")

#: Where the screenshots go: only when SYNCPIN_SCREENSHOTS names a folder (``SYNCPIN_SCREENSHOTS=docs`` renews
#: the README's), so that a test run leaves the work tree as it was.
SHOTS = os.environ.get("SYNCPIN_SCREENSHOTS")
def run_sweep(pg, *, to: float, num: int, t: float, first_point: bool = False) -> None:
    """Sweep eta over [0, to] in ``num`` values with transient and window ``t``; wait for the end."""
    for sel, value in (("#sweep-from", 0), ("#sweep-to", to), ("#sweep-num", num), ("#t-transient", t),
                       ("#t-measure", t)):
        pg.fill(sel, str(value))
    pg.click("#run")
    if first_point:  # the points arrive one by one, before the job ends
        pg.wait_for_function("Number(document.querySelector('#sweep-status').dataset.points || 0) >= 1",
                             timeout=180_000)
    pg.wait_for_function("document.querySelector('#sweep-status').textContent.includes('succeeded')",
                         timeout=180_000)


def test_nepal_example_shows_the_papers_numbers(page, live_service):
    page.goto(f"{live_service}/?example=nepal")
    page.wait_for_function("document.querySelector('#aut') && document.querySelector('#aut').textContent.length > 0",
                           timeout=120_000)
    assert page.text_content("#aut") == "86400"            # Sec. IV.B: |Aut| = 86400
    assert page.text_content("#eta-induce") == "19.67"     # eq. (12): 8.3/0.3 - 8
    assert page.locator("#graph circle").count() == 15      # every node drawn (15 < the quotient limit)
    assert page.locator("#heatmap rect[fill^='rgb']").count() == 25  # C is 5 x 5 (five orbits)
    if SHOTS:
        page.screenshot(path=str(Path(SHOTS) / "webapp-analysis.png"), full_page=False)
    assert page.problems == {"console": [], "foreign": []}


def test_sweep_points_arrive_live(page, live_service):
    page.goto(f"{live_service}/?example=six-node")
    page.wait_for_function("document.querySelector('#aut') && document.querySelector('#aut').textContent === '4'",
                           timeout=120_000)
    # a short sweep: 7 values, short transient and window, so the workers finish in seconds
    run_sweep(page, to=12, num=7, t=20, first_point=True)
    assert page.get_attribute("#sweep-status", "data-points") == "7"
    # the curves are drawn: one path per non-trivial cluster's errors and its controller's (S1: 2 of 4)
    assert page.locator("#sweep path").count() >= 2
    with page.expect_download() as dl:
        page.click("#dl-csv")
    lines = Path(dl.value.path()).read_text().splitlines()
    # the non-trivial clusters' columns (S1: clusters 1 and 2; the single nodes 0 and 3 are left out)
    assert lines[0].startswith("value,seed,cluster_error_1,cluster_error_2,") and len(lines) == 1 + 7
    if SHOTS:
        page.screenshot(path=str(Path(SHOTS) / "webapp-sweep.png"), full_page=True)
    assert page.problems == {"console": [], "foreign": []}


GRAPHML = """<?xml version="1.0" encoding="UTF-8"?>
<graphml xmlns="http://graphml.graphdrawing.org/xmlns">
  <key id="w" for="edge" attr.name="weight" attr.type="double"/>
  <graph edgedefault="undirected">
    <node id="a"/><node id="b"/><node id="c"/><node id="d"/>
    <edge source="a" target="b"><data key="w">1</data></edge>
    <edge source="b" target="c"><data key="w">1</data></edge>
    <edge source="c" target="d"><data key="w">1</data></edge>
    <edge source="d" target="a"><data key="w">2</data></edge>
  </graph>
</graphml>
"""
# The same 4-cycle with one heavy link, as a symmetric Matrix Market file (one triangle, 1-based).
MTX = """%%MatrixMarket matrix coordinate real symmetric
4 4 4
2 1 1
3 2 1
4 3 1
4 1 2
"""


@pytest.mark.parametrize("name, content", [("cycle.graphml", GRAPHML), ("cycle.mtx", MTX)])
def test_uploaded_graphml_and_matrix_market_are_read_in_the_page(page, live_service, tmp_path, name, content):
    # a 4-cycle whose link 0-3 weighs 2: its only non-trivial automorphism is the reflection swapping
    # 0<->3 and 1<->2, so |Aut| = 2 and the orbits are {0, 3} and {1, 2} (a wrong weight reading gives 8)
    f = tmp_path / name
    f.write_text(content)
    page.goto(live_service + "/")
    page.set_input_files("#file", str(f))
    page.wait_for_function("document.querySelector('#aut') && document.querySelector('#aut').textContent !== ''",
                           timeout=60_000)
    assert page.text_content("#aut") == "2"
    shown = [t.split("  ")[0] for t in page.locator("#clusters .cluster").all_text_contents()]
    if name.endswith(".graphml"):  # the GraphML node ids are the nodes' labels, shown beside the ids
        assert shown == ["0: {0 (a), 3 (d)}", "1: {1 (b), 2 (c)}"]
    else:
        assert shown == ["0: {0, 3}", "1: {1, 2}"]
    assert page.problems == {"console": [], "foreign": []}


def test_a_large_network_is_drawn_as_its_cluster_graph(page, live_service):
    # a star with 400 leaves: 401 nodes (over the page's limit of 300) in two orbits, hub and leaves
    page.goto(live_service + "/")
    page.fill("#edges", "\n".join(f"0 {k}" for k in range(1, 401)))
    page.click("#analyse")
    page.wait_for_function("document.querySelector('#aut') && document.querySelector('#aut').textContent !== ''",
                           timeout=60_000)
    assert page.text_content("#graph-title").startswith("Cluster graph (quotient: 2 clusters of 401 nodes)")
    assert page.locator("#graph circle").count() == 2
    assert page.problems == {"console": [], "foreign": []}


def test_msf_curve_with_stable_intervals(page, live_service):
    page.goto(live_service + "/")
    page.fill("#msf-num", "5")
    page.click("#msf-btn")
    page.wait_for_function("document.querySelector('#msf-status').textContent.startsWith('σ_c')", timeout=240_000)
    assert page.locator("#msf path").count() >= 1 and page.locator("#msf circle").count() == 5
    assert page.problems == {"console": [], "foreign": []}


def test_a_pattern_from_the_catalogue_is_analysed(page, live_service):
    page.goto(f"{live_service}/?example=six-node")
    page.wait_for_function("document.querySelector('#aut') && document.querySelector('#aut').textContent === '4'",
                           timeout=120_000)
    page.click("#catalogue-btn")
    page.wait_for_selector(".pattern-row", timeout=120_000)
    first = page.locator(".pattern-row").first
    listed_eta = first.text_content().split("η_induce ")[1].split()[0]
    page.evaluate("document.querySelector('#eta-induce').textContent = ''")
    first.click()
    page.wait_for_function("document.querySelector('#eta-induce').textContent !== ''", timeout=60_000)
    # the catalogue's eta_induce is that of the whole network's pattern (PatternsEntry): the analysis of the
    # chosen pattern gives the same number
    assert page.text_content("#eta-induce") == listed_eta
    assert page.is_checked("input[name=pkind][value=clusters]")
    assert page.problems == {"console": [], "foreign": []}


@pytest.mark.parametrize("path, ready", [("/docs", ".opblock-tag"), ("/redoc", "[data-section-id]")])
def test_api_docs_render_offline(page, live_service, path, ready):
    page.goto(live_service + path)
    page.wait_for_selector(ready, timeout=60_000)  # rendered from the local bundle and /openapi.json
    assert "createAnalysis" in page.content() or path == "/redoc"
    assert page.problems["foreign"] == []


def test_with_api_keys_the_page_sends_the_typed_key(browser, service_factory):
    # a service with API_KEYS and one worker: the page's calls, the event stream included (read with fetch,
    # since EventSource cannot send a header), carry the key typed into the page
    url = service_factory(workers=1, api_keys="webapp-key").url
    context = browser.new_context()
    pg = context.new_page()
    try:
        pg.goto(url + "/")
        pg.fill("#edges", "0 1\n1 2\n2 3\n3 0")
        pg.click("#analyse")
        pg.wait_for_function("document.querySelector('#status').textContent.startsWith('401')", timeout=60_000)
        pg.fill("#api-key", "webapp-key")
        pg.click("#analyse")
        pg.wait_for_function("document.querySelector('#aut') && document.querySelector('#aut').textContent === '8'",
                             timeout=60_000)  # the 4-cycle: the dihedral group of order 8
        run_sweep(pg, to=4, num=2, t=1)
        assert pg.get_attribute("#sweep-status", "data-points") == "2"
    finally:
        context.close()
