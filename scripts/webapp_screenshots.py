"""Screenshots of the web app for the docs: the Nepal example and the pandapower grid case2869pegase.

    make serve                                          # in one terminal
    python scripts/webapp_screenshots.py --url http://127.0.0.1:8000 --out docs

Needs playwright and a Chromium (``scripts/find_chromium.sh``; ``$SYNCPIN_CHROMIUM`` names one) and, for the
grid, pandapower. The grid is read as a user would: ``syncpin.from_pandapower`` (unit weights; the bus names
are its labels), written as the page's edge list with a ``# label <id> <name>`` line per bus and a
``# xy <id> <x> <y>`` line per bus from pandapower's bus coordinates (``net.bus.geo``, GeoJSON points, or
``net.bus_geodata`` in older pandapower), pasted into the page and analysed with its default inputs.
Writes ``webapp-nepal.png``, ``webapp-nepal-sweep.png`` (the example's sweep with shorter runs) and
``webapp-case2869pegase.png`` into ``--out``.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import time
from pathlib import Path


def grid_coordinates(net) -> dict:
    """Bus index -> (x, y) from pandapower's bus coordinates, where it has them."""
    out = {}
    geo = getattr(net, "bus_geodata", None)
    if geo is not None and len(geo):
        for idx, row in geo.iterrows():
            out[idx] = (float(row["x"]), float(row["y"]))
    elif "geo" in net.bus.columns:
        for idx, g in net.bus["geo"].items():
            if isinstance(g, str) and g:
                c = json.loads(g).get("coordinates")
                if c and len(c) == 2:
                    out[idx] = (float(c[0]), float(c[1]))
    return out


def grid_text(case: str = "case2869pegase") -> str:
    import pandapower.networks as pn
    import syncpin

    net = getattr(pn, case)()
    grid = syncpin.from_pandapower(net)  # labels: bus names; grid.labels[k]: the bus index of node k
    wire = grid.network
    xy = grid_coordinates(net)
    lines = [f"# {case} (pandapower), unit weights: {wire['num_nodes']} buses", f"# n={wire['num_nodes']}"]
    names = wire.get("labels") or [str(b) for b in grid.labels]
    lines += [f"# label {k} {name}" for k, name in enumerate(names) if str(name) != str(k)]
    lines += [f"# xy {k} {xy[b][0]:.5g} {xy[b][1]:.5g}" for k, b in enumerate(grid.labels) if b in xy]
    # parallel branches summed, as from_pandapower's parallel_edges "sum" says (the page's edge list lists each
    # pair once)
    summed: dict = {}
    for i, j, w in wire["edges"]:
        key = (min(i, j), max(i, j))
        summed[key] = summed.get(key, 0) + w
    lines += [f"{i} {j}" if w == 1 else f"{i} {j} {w:g}" for (i, j), w in summed.items()]
    return "\n".join(lines)


def chromium() -> str:
    for c in (os.environ.get("SYNCPIN_CHROMIUM"), "/usr/bin/chromium", shutil.which("chromium")):
        if c and Path(c).exists():
            return c
    sys.exit("no Chromium: run scripts/find_chromium.sh or set SYNCPIN_CHROMIUM")


def wait_analysed(pg) -> None:
    pg.wait_for_function("(document.querySelector('#aut') && document.querySelector('#aut').textContent !== '')"
                         " || document.querySelector('#status').classList.contains('error')", timeout=600_000)
    if pg.evaluate("document.querySelector('#status').classList.contains('error')"):
        sys.exit("the page says: " + pg.text_content("#status"))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--url", default=os.environ.get("SYNCPIN_URL", "http://127.0.0.1:8000"))
    ap.add_argument("--out", default="docs")
    args = ap.parse_args(argv)
    from playwright.sync_api import sync_playwright

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=chromium(), args=["--headless", "--no-sandbox", "--disable-gpu"])
        pg = b.new_page(viewport={"width": 1100, "height": 900})
        pg.goto(args.url + "/?example=nepal")
        wait_analysed(pg)
        pg.locator("#analysis").screenshot(path=str(out / "webapp-nepal.png"))
        print("wrote", out / "webapp-nepal.png")
        # the example's eta sweep (0..30, 16 values), shorter runs: the thresholds' labels and the measured ones
        for sel, value in (("#t-transient", 50), ("#t-measure", 100), ("#seeds", "0")):
            pg.fill(sel, str(value))
        pg.click("#run")
        pg.wait_for_function("document.querySelector('#measured').textContent.includes('η_control')", timeout=600_000)
        pg.locator("#sweep-card").screenshot(path=str(out / "webapp-nepal-sweep.png"))
        print("wrote", out / "webapp-nepal-sweep.png")
        text = grid_text()
        pg.goto(args.url + "/")
        pg.eval_on_selector("#edges", "(e, v) => { e.value = v; }", text)  # pasted at once
        t0 = time.monotonic()
        pg.click("#analyse")
        wait_analysed(pg)
        print(f"case2869pegase analysed in the page in {time.monotonic() - t0:.1f} s: {pg.text_content('#status')}")
        pg.locator("#analysis").screenshot(path=str(out / "webapp-case2869pegase.png"))
        print("wrote", out / "webapp-case2869pegase.png")
        b.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
