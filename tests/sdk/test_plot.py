"""``syncpin.plot`` and the CLI's ``--plot`` (matplotlib, the SDK's ``plot`` extra), drawing real results of
the live service."""
from __future__ import annotations

import io
import json
import xml.etree.ElementTree as ET

import pytest

pytest.importorskip("matplotlib", reason="syncpin[plot] needs matplotlib")
from syncpin import Client, plot  # noqa: E402

from tests.sdk.test_cli import run  # noqa: E402

SIX = {"num_nodes": 6, "edges": [[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 0], [0, 3, 0.8], [1, 5], [2, 4]]}
S1 = [[0], [1, 5], [2, 4], [3]]
PNG = b"\x89PNG\r\n\x1a\n"


def _svg(fig) -> ET.Element:
    buf = io.BytesIO()
    plot.save(fig, buf, format="svg")
    return ET.fromstring(buf.getvalue())


def test_sweep_figure_draws_each_nontrivial_cluster_and_the_predicted_lines(live_service):
    with Client(live_service) as c:
        job = c.simulate(network=SIX, pattern={"kind": "clusters", "clusters": S1}, model={"name": "lorenz"},
                         coupling=[[0, 0, 0], [1, 0, 0], [0, 0, 0]], epsilon=1.0, control={"eta": 0.0},
                         sweep={"parameter": "eta", "values": [0.0, 6.0, 12.0]}, stability={"sigma_c": 8.3},
                         t_transient=1.0, t_measure=2.0)
        points = [e.data for e in job.events() if e.type == "point"]
        result = job.result()
    fig = plot.sweep(points, result, clusters=S1)
    ax = fig.axes[0]
    labels = [l.get_label() for l in ax.get_lines()]
    assert [l for l in labels if not l.startswith("_")] == ["cluster 1", "controller 1", "cluster 2", "controller 2"]
    # eq. (12): eta_induce = 8.3 - 3 = 5.3, eq. (13): eta_control = 8.3 (Fig. 3), both as vertical lines
    xs = sorted(round(line[0], 6) for line in plot.predicted_lines(result, "eta"))
    assert 5.3 in xs and 8.3 in xs
    assert ax.get_yscale() == "log" and ax.get_xlabel().startswith("η")
    assert _svg(fig).tag.endswith("svg")


def test_msf_figure_shades_the_stable_intervals():
    result = {"sigma": [0, 5, 10, 15], "exponent": [0.9, 0.2, -0.5, -1.0], "stderr": [0.01] * 4,
              "stable_intervals": [[8.0, None]], "sigma_c": 8.0}
    ax = plot.msf(result).axes[0]
    assert len(ax.patches) == 1  # the interval (8, inf) drawn to the grid's end
    x = ax.patches[0].get_x() if hasattr(ax.patches[0], "get_x") else None
    assert x == pytest.approx(8.0)
    assert [round(l.get_xdata()[0], 6) for l in ax.get_lines() if l.get_linestyle() == "-."] == [8.0]


def test_cli_msf_and_verify_write_plots(live_service, tmp_path):
    six = tmp_path / "six.edges"
    six.write_text("\n".join(" ".join(map(str, e)) for e in SIX["edges"]) + "\n")
    out = run("msf", "--from", "0", "--to", "16", "--num", "5", "--plot", str(tmp_path / "msf.png"), url=live_service)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "msf.png").read_bytes()[:8] == PNG
    out = run("verify", str(six), "--pattern", "0|1,5|2,4|3", "--sigma-c", "8.3", "--epsilon", "1", "--from", "0",
              "--to", "10", "--num", "3", "--t-transient", "1", "--t-measure", "2", "--no-progress",
              "--plot", str(tmp_path / "sweep.svg"), url=live_service)
    assert out.returncode == 0, out.stderr
    assert ET.parse(tmp_path / "sweep.svg").getroot().tag.endswith("svg")
    out = run("verify", str(six), "--pattern", "0|1,5|2,4|3", "--sigma-c", "8.3", "--epsilon", "1", "--from", "0",
              "--to", "10", "--num", "3", "--t-transient", "1", "--t-measure", "2", "--json", url=live_service)
    assert out.returncode == 0, out.stderr
    # the JSON output is a figure's whole input: points, result (predicted lines), analysis (clusters)
    labels = [l.get_label() for l in plot.sweep(json.loads(out.stdout)).axes[0].get_lines()]
    assert [l for l in labels if not l.startswith("_")] == ["cluster 1", "controller 1", "cluster 2", "controller 2"]
