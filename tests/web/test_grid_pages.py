"""The web app on networks with thousands of clusters, and on Nepal (issue 18, item 6), in a real headless
Chromium against a real service (the fixtures of test_browser.py).

For each page: no horizontal overflow (``document.documentElement.scrollWidth <= window.innerWidth``), no two
SVG text labels overlapping (each label's ``getBBox()`` mapped to the screen by its ``getScreenCTM()``), at
most a handful of threshold labels, circles inside the drawing's frame, and the cluster counts shown equal
to those of the analysis that the API gives for the same network (fetched here over HTTP, not read from the
page)."""
from __future__ import annotations

import json
import re

import httpx
import pytest

pytest.importorskip("playwright.sync_api", reason="playwright is in the test extra")


#: A tree with more than 2000 clusters: a path b0..b1799 (single nodes: the leaves below break its
#: reflection, 1799 - i has another residue mod 3), two twin leaves on every b with i % 3 == 0 and three on
#: every b with i % 7 == 0 (both: five). Every such b's leaves form one orbit, so |Aut| = 2^k 6^m 120^j
#: (hundreds of digits).
BACKBONE = 1800


def big_tree() -> tuple[int, list[tuple[int, int]], dict[int, str]]:
    edges = [(i, i + 1) for i in range(BACKBONE - 1)]
    labels = {}
    n = BACKBONE
    for i in range(BACKBONE):
        leaves = (2 if i % 3 == 0 else 0) + (3 if i % 7 == 0 else 0)
        for j in range(leaves):
            edges.append((i, n))
            labels[n] = f"leaf-{i}.{j}"
            n += 1
    return n, edges, labels


def edge_text(n, edges, labels) -> str:
    return "\n".join([f"# n={n}"] + [f"# label {i} {l}" for i, l in labels.items()] + [f"{i} {j}" for i, j in edges])


OVERLAPS = """(sel) => {
  const boxes = [];
  for (const t of document.querySelectorAll(sel)) {
    if (!t.textContent.trim() || !t.getBBox) continue;
    const b = t.getBBox(), m = t.getScreenCTM();
    if (!b.width || !m) continue;
    const pts = [[b.x, b.y], [b.x + b.width, b.y], [b.x, b.y + b.height], [b.x + b.width, b.y + b.height]]
      .map(([x, y]) => [m.a * x + m.c * y + m.e, m.b * x + m.d * y + m.f]);
    const xs = pts.map((p) => p[0]), ys = pts.map((p) => p[1]);
    boxes.push({ s: t.textContent, svg: t.ownerSVGElement.id, x0: Math.min(...xs), x1: Math.max(...xs), y0: Math.min(...ys), y1: Math.max(...ys) });
  }
  const out = [];
  for (let i = 0; i < boxes.length; i++) for (let j = i + 1; j < boxes.length; j++) {
    const a = boxes[i], b = boxes[j];
    if (a.svg !== b.svg) continue;
    const w = Math.min(a.x1, b.x1) - Math.max(a.x0, b.x0), h = Math.min(a.y1, b.y1) - Math.max(a.y0, b.y0);
    if (w > 0.5 && h > 0.5) out.push([a.s, b.s]);
  }
  return out;
}"""

FRAME = """(sel) => {
  const svg = document.querySelector(sel), W = +svg.getAttribute('width'), H = +svg.getAttribute('height');
  return [...svg.querySelectorAll('circle')].map((c) => {
    const x = +c.getAttribute('cx'), y = +c.getAttribute('cy'), r = +c.getAttribute('r');
    return Math.min(x - r, y - r, W - x - r, H - y - r);
  });
}"""

CHARTS = "#graph text, #sweep text, #msf text, #spectra text, #heatmap text"


def no_overflow(pg) -> None:
    sw, iw = pg.evaluate("[document.documentElement.scrollWidth, window.innerWidth]")
    assert sw <= iw, f"horizontal overflow: scrollWidth {sw} > innerWidth {iw}"


def wait_analysed(pg) -> None:
    pg.wait_for_function("(document.querySelector('#aut') && document.querySelector('#aut').textContent !== '')"
                         " || document.querySelector('#status').classList.contains('error')", timeout=180_000)
    assert not pg.evaluate("document.querySelector('#status').classList.contains('error')"), pg.text_content("#status")


def shown_counts(pg) -> dict[str, int]:
    return pg.evaluate("Object.fromEntries([...document.querySelectorAll('#cluster-summary [data-count]')]"
                       ".map((b) => [b.dataset.count, Number(b.textContent)]))")


def api_counts(a: dict) -> dict[str, int]:
    nontrivial = sum(1 for c in a["clusters"] if len(c) > 1)
    return {"clusters": len(a["clusters"]), "nontrivial": nontrivial, "singletons": len(a["clusters"]) - nontrivial}


def flat_summary(summary) -> dict[str, int]:
    out = {}

    def walk(prefix, v):
        if isinstance(v, bool):
            return
        if isinstance(v, (int, float)):
            out[prefix] = v
        elif isinstance(v, dict):
            for k, x in v.items():
                walk(f"{prefix}.{k}" if prefix else k, x)
    walk("", summary or {})
    return out


#: symmetry.summary's counts that the page shows as its own data-count (the rest, by kind, as data-kind)
COUNTS = {"num_clusters": "clusters", "num_nontrivial_clusters": "nontrivial", "num_single_node_clusters": "singletons"}


def check_summary(pg, analysis: dict) -> None:
    shown = shown_counts(pg)
    assert shown == api_counts(analysis)
    summary = flat_summary(analysis["symmetry"]["summary"])
    assert {COUNTS[k]: v for k, v in summary.items() if k in COUNTS} == shown
    kinds = pg.evaluate("Object.fromEntries([...document.querySelectorAll('#cluster-summary [data-kind]')]"
                        ".map((b) => [b.dataset.kind, Number(b.textContent)]))")
    assert kinds == {k: v for k, v in summary.items() if k not in COUNTS}


def threshold_labels(pg) -> list[str]:
    return [t for t in pg.locator("#sweep text").all_text_contents() if t.startswith(("η", "← η"))]


def test_a_network_of_thousands_of_clusters_fits_the_page(page, live_service):
    n, edges, labels = big_tree()
    network = {"num_nodes": n, "edges": [[i, j, 1] for i, j in edges]}
    body = {"network": network, "pattern": {"kind": "orbits"}, "stability": {"sigma_c": 8.3}, "epsilon": 1.0}
    analysis = httpx.post(live_service + "/v1/analyses", json=body, timeout=300).json()
    assert len(analysis["clusters"]) > 2000
    page.goto(live_service + "/")
    # pasted at once (typing 6000 lines is not the subject)
    page.eval_on_selector("#edges", "(e, v) => { e.value = v; }", edge_text(n, edges, labels))
    page.click("#analyse")
    wait_analysed(page)
    # |Aut| as a power of ten, the exact digits on demand (the API's decimal string)
    order = analysis["symmetry"]["group_order"]
    assert len(order) > 100
    assert page.text_content("#aut") == f"{order[0]}.{order[1:4]} × 10^{len(order) - 1}"
    no_overflow(page)
    page.click("#aut-exact-btn")
    assert page.text_content("#aut-exact") == order
    no_overflow(page)
    check_summary(page, analysis)
    # non-trivial clusters first, largest first; the single nodes in one line
    rows = page.locator("#clusters .cluster").all_text_contents()
    assert len(rows) <= 102 and sum("single-node" in r for r in rows) == 1
    assert rows[-1].startswith(f"{api_counts(analysis)['singletons']} single-node clusters")
    sizes = [len(analysis["clusters"][int(r.split(":")[0])]) for r in rows if r[0].isdigit() and ":" in r[:8]]
    assert sizes and min(sizes) > 1 and sizes == sorted(sizes, reverse=True)
    # labels beside ids: a leaf's label is shown next to its id
    first = rows[0]
    assert "(leaf-" in first, first
    # colours: the listed clusters that are not grey have pairwise different colours, 20 of them
    chips = page.evaluate("[...document.querySelectorAll('#clusters .cluster .chip')].map((c) => c.style.background)")
    coloured = [c for c in chips if c not in ("rgb(140, 140, 140)", "rgb(212, 212, 212)")]
    assert len(coloured) == len(set(coloured)) == 20, chips[:30]
    # the drawing: readable (circles inside the frame, with room), threshold labels few and apart
    gaps = page.evaluate(FRAME, "#graph")
    assert gaps and min(gaps) >= 2, min(gaps)
    # drawn at its size, not squeezed by a wide cluster list (issue 18: a 75 px thumbnail)
    assert page.evaluate("document.querySelector('#graph').getBoundingClientRect().width") >= 400
    assert len(threshold_labels(page)) <= 5, threshold_labels(page)[:10]
    # the spectra strip shows the last rows only, and says how many blocks it leaves out
    blocks = len(analysis["transverse_blocks"])
    assert page.text_content("#spectra .clipped-note").startswith(f"{blocks - 11} of {blocks} B blocks not shown")
    assert page.evaluate(OVERLAPS, CHARTS) == []
    assert page.problems == {"console": [], "foreign": []}


def test_nepal_labels_do_not_overlap_and_the_counts_are_the_analysis(page, live_service):
    page.goto(f"{live_service}/?example=nepal")
    wait_analysed(page)
    ex = httpx.get(live_service + "/app/examples/nepal").json()
    body = {"network": ex["network"], "pattern": ex["pattern"], "stability": {"sigma_c": ex["sigma_c"]},
            "epsilon": ex["epsilon"]}
    analysis = httpx.post(live_service + "/v1/analyses", json=body, timeout=120).json()
    assert page.text_content("#aut") == "86400"  # Sec. IV.B
    check_summary(page, analysis)
    no_overflow(page)
    labels = threshold_labels(page)
    # eta_induce 19.67 (eq. 12) and V1's eq. (29) value 19.67 coincide: one line, one label naming both
    assert any("η_induce" in t and "19.67" in t for t in labels), labels
    assert sum("19.67" in t for t in labels) == 1, labels
    assert len(labels) <= 5
    assert page.evaluate(OVERLAPS, CHARTS) == []
    gaps = page.evaluate(FRAME, "#graph")
    assert len(gaps) == 15 and min(gaps) >= 2, gaps
    assert page.problems == {"console": [], "foreign": []}


def test_a_large_star_is_drawn_inside_its_frame(page, live_service):
    # the quotient of a 400-leaf star: the leaves' cluster is a big circle; it stays inside the frame
    page.goto(live_service + "/")
    page.fill("#edges", "\n".join(f"0 {k}" for k in range(1, 401)))
    page.click("#analyse")
    wait_analysed(page)
    gaps = page.evaluate(FRAME, "#graph")
    assert len(gaps) == 2 and min(gaps) >= 2, gaps


def test_a_threshold_not_reached_in_the_range_says_so(page, live_service):
    # Nepal at eps = 0.3 locks at eta_control ~ 29 (docs/reproduction.md): a sweep to 6 cannot reach it
    page.goto(f"{live_service}/?example=nepal")
    wait_analysed(page)
    for sel, value in (("#sweep-from", 0), ("#sweep-to", 6), ("#sweep-num", 3), ("#t-transient", 5),
                       ("#t-measure", 5), ("#seeds", "0")):
        page.fill(sel, str(value))
    page.click("#run")
    page.wait_for_function("document.querySelector('#measured').textContent.includes('η_control')", timeout=180_000)
    text = page.text_content("[data-measured=eta_control]")
    assert "not reached in [0, 6]" in text, text
    assert "measured 6" not in text
    # a value locked only at the last swept value is reported as the range end, not as a threshold
    end = page.evaluate("measuredText(6, null)")
    assert end.startswith("6 (the range end"), end
    assert page.problems == {"console": [], "foreign": []}


def test_values_below_the_log_floor_are_marked_clipped(page, live_service):
    page.goto(live_service + "/")
    page.wait_for_function("typeof lineChart === 'function'")
    page.evaluate("""lineChart(document.querySelector('#sweep'), {series: [{label: 'cluster 0', colour: '#1f77b4',
        markers: true, points: [[0, 1], [1, 1e-3], [2, 0], [3, 1e-20]]}], logy: true,
        vlines: [{x: 50, name: 'η_control', colour: '#000'}], xdomain: [0, 3]})""")
    assert page.locator("#sweep path.clipped").count() == 3  # two points under the floor, one line beyond x
    legend = page.locator("#sweep text").all_text_contents()
    assert any("clipped" in t for t in legend), legend
    assert any("η_control 50 → (beyond the range)" in t for t in legend), legend


def test_the_msf_asks_for_the_apis_default_resolution(page, live_service):
    from syncpin.wire import MSFRequest

    sent = []
    page.on("request", lambda r: sent.append(json.loads(r.post_data)) if r.url.endswith("/v1/msf") else None)
    page.goto(live_service + "/")
    page.click("#msf-btn")
    page.wait_for_function("document.querySelector('#msf-status').textContent.startsWith('σ_c')", timeout=300_000)
    assert len(sent) == 1
    # no resolution of its own: the API's defaults apply (issue 18: 21 points gave sigma_c 8.104, not 8.173)
    request = MSFRequest.model_validate(sent[0])
    for name in ("num_points", "t_transient", "t_measure"):
        assert getattr(request, name) == MSFRequest.model_fields[name].default, name
    assert page.locator("#msf circle").count() == MSFRequest.model_fields["num_points"].default


def test_the_s3_example_measures_the_readmes_numbers(page, live_service):
    """Issue 18, item 7: the web app's six-node-s3 example runs the README's S3 experiment (seeds 0-4, eta step
    0.25, transient 100, window 500, tolerance 0.005 x scale) through the service's workers; the page reports
    the numbers the README prints (which tests/engine/test_readme_numbers.py checks against the engine)."""
    from tests.engine.test_readme_numbers import assert_within_a_step, readme_numbers, sdk_snippet

    want = readme_numbers(sdk_snippet())
    page.goto(f"{live_service}/?example=six-node-s3")
    wait_analysed(page)
    assert page.input_value("#seeds") == "0,1,2,3,4" and page.input_value("#sweep-num") == "57"
    page.click("#run")
    page.wait_for_function("document.querySelector('#measured').textContent.includes('η_control')", timeout=300_000)
    induce, control = (page.text_content(f"[data-measured={k}]") for k in ("eta_induce", "eta_control"))
    shown = [re.search(r"measured ([\d.]+) \[([\d.]+)–([\d.]+)\]", t) for t in (induce, control)]
    assert all(shown), (induce, control)
    (i, ilo, ihi), (c, clo, chi) = ([float(x) for x in m.groups()] for m in shown)
    assert_within_a_step({"eta_induce": i, "eta_control": c, "spread_induce": [ilo, ihi],
                          "spread_control": [clo, chi]}, want)
    assert "median over seeds 0, 1, 2, 3, 4" in page.text_content("#measured")
    assert page.problems == {"console": [], "foreign": []}
