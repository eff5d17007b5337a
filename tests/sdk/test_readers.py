"""Network readers of the SDK and the CLI (issue 9 item 8): edge lists, Matrix Market, GraphML, GML,
networkx multigraphs and pandapower grids (case39 and case118, shipped with pandapower: no network access).

The 6-node network of Fig. 3(a) has |Aut| = 4 (paper Sec. IV.A); every reader must give that network back.
"""
from __future__ import annotations

import json
import math

import pytest

import syncpin
from syncpin import InvalidInput, read_network

from .test_cli import run

SIX = [(0, 1, 1.0), (1, 2, 1.0), (2, 3, 1.0), (3, 4, 1.0), (4, 5, 1.0), (0, 5, 1.0), (0, 3, 0.8), (1, 5, 1.0),
       (2, 4, 1.0)]


def as_set(net: dict) -> set:
    return {(min(e[0], e[1]), max(e[0], e[1]), float(e[2])) for e in net["edges"]}


def write_six(tmp_path, ext: str) -> str:
    """The 6-node network written by the format's own library (scipy.io, networkx), not by us."""
    path = tmp_path / f"six{ext}"
    if ext == ".mtx":
        sio = pytest.importorskip("scipy.io")
        sp = pytest.importorskip("scipy.sparse")
        rows = [i for i, j, _ in SIX] + [j for i, j, _ in SIX]
        cols = [j for i, j, _ in SIX] + [i for i, j, _ in SIX]
        vals = [w for *_, w in SIX] * 2
        sio.mmwrite(str(path), sp.coo_matrix((vals, (rows, cols)), shape=(6, 6)), symmetry="symmetric")
    else:
        nx = pytest.importorskip("networkx")
        g = nx.Graph()
        g.add_weighted_edges_from(SIX)
        (nx.write_graphml if ext == ".graphml" else nx.write_gml)(g, str(path))
    return str(path)


@pytest.mark.parametrize("ext", [".mtx", ".graphml", ".gml"])
def test_readers_by_extension_give_the_network_back(tmp_path, ext):
    net = read_network(write_six(tmp_path, ext))
    assert net["num_nodes"] == 6 and as_set(net) == set(SIX)


def test_matrix_market_diagonal_is_a_self_loop_choice(tmp_path):
    path = tmp_path / "loop.mtx"
    path.write_text("%%MatrixMarket matrix coordinate real symmetric\n3 3 3\n2 1 1.0\n3 2 2.0\n2 2 5.0\n")
    with pytest.raises(InvalidInput, match="self_loops"):
        read_network(path)
    net = read_network(path, self_loops="drop")
    assert net["self_loops"] == "drop" and [1, 1, 5.0] in net["edges"]  # the service drops it


def test_networkx_multigraph_parallel_edges(tmp_path):
    nx = pytest.importorskip("networkx")
    g = nx.MultiGraph()
    g.add_edge("a", "b", weight=1.0)
    g.add_edge("a", "b", weight=2.0)
    g.add_edge("b", "c")
    with pytest.raises(InvalidInput) as exc:
        syncpin.from_networkx(g)
    assert "'a'-'b'" in exc.value.reason and "parallel_edges" in exc.value.reason
    net, labels = syncpin.from_networkx(g, parallel_edges="sum")
    assert labels == ["a", "b", "c"] and net["parallel_edges"] == "sum" and len(net["edges"]) == 3
    nx.write_graphml(g, str(tmp_path / "multi.graphml"))
    assert read_network(tmp_path / "multi.graphml", parallel_edges="max")["parallel_edges"] == "max"


def test_networkx_self_loop_choice():
    nx = pytest.importorskip("networkx")
    g = nx.path_graph(3)
    g.add_edge(1, 1)
    with pytest.raises(InvalidInput, match="self-loop"):
        syncpin.from_networkx(g)
    assert syncpin.from_networkx(g, self_loops="drop")[0]["self_loops"] == "drop"


def test_multigraph_through_the_service(client):
    # Parallel lines summed by the service: a triangle with one doubled side (1 + 1) is a weighted
    # triangle with weights 2, 1, 1: |Aut| = 2 (the swap of the two ends of the doubled side).
    nx = pytest.importorskip("networkx")
    g = nx.MultiGraph([(0, 1), (0, 1), (1, 2), (0, 2)])
    a = client.analyze(network=syncpin.from_networkx(g, parallel_edges="sum")[0])
    assert a.num_edges == 3 and a.symmetry.group_order == "2" and a.num_weight_classes == 2


# ------------------------------------------------------------------------------------------ pandapower

def _case(name: str):
    pytest.importorskip("pandapower")
    import pandapower.networks as pn

    return getattr(pn, name)()


@pytest.mark.parametrize("case, buses, branches, pairs", [("case39", 39, 46, 46), ("case118", 118, 186, 179)])
def test_pandapower_unit_weights_sum_parallel_branches(case, buses, branches, pairs):
    net = _case(case)
    assert len(net.line) + len(net.trafo) == branches
    grid = syncpin.from_pandapower(net)
    assert grid.labels == list(net.bus.index) and grid.isolated == [] and len(grid.network["edges"]) == branches
    assert grid.network["parallel_edges"] == "sum"
    merged: dict = {}
    for i, j, w in grid.network["edges"]:
        merged[(min(i, j), max(i, j))] = merged.get((min(i, j), max(i, j)), 0) + w
    assert len(merged) == pairs and sum(merged.values()) == branches  # 7 double circuits in case118


@pytest.mark.parametrize("case", ["case39", "case118"])
def test_pandapower_susceptance_matches_pandapowers_own_dc_model(case):
    # Each pair's summed 1/x against the branch reactances pandapower itself builds for a DC power flow
    # (net._ppc after rundcpp): lines agree to rounding; transformers to 1 % (pandapower's model keeps
    # the case file's magnetising data, which a symmetric Laplacian weight leaves out).
    pp = pytest.importorskip("pandapower")
    net = _case(case)
    grid = syncpin.from_pandapower(net, weight="susceptance")
    ours: dict = {}
    for i, j, w in grid.network["edges"]:
        key = (min(i, j), max(i, j))
        ours[key] = ours.get(key, 0.0) + w
    pp.rundcpp(net)
    to_bus = {int(net._pd2ppc_lookups["bus"][b]): k for k, b in enumerate(net.bus.index)}
    ref: dict = {}
    for row in net._ppc["branch"]:
        a, b = to_bus[int(row[0].real)], to_bus[int(row[1].real)]
        key = (min(a, b), max(a, b))
        ref[key] = ref.get(key, 0.0) + 1.0 / row[3].real
    assert set(ours) == set(ref)
    trafo_pairs = {(min(a, b), max(a, b)) for a, b in zip(net.trafo.hv_bus, net.trafo.lv_bus)}
    for key in ref:
        assert ours[key] == pytest.approx(ref[key], rel=1e-2 if key in trafo_pairs else 1e-12), key


def test_pandapower_out_of_service_branches_and_isolated_buses():
    net = _case("case39")
    leaf = int(net.line.index[(net.line.from_bus == 0) & (net.line.to_bus == 38)][0])
    net.line.loc[leaf, "in_service"] = False
    radial = net.trafo.index[net.trafo.lv_bus == 29].tolist() + net.trafo.index[net.trafo.hv_bus == 29].tolist()
    net.trafo.loc[radial, "in_service"] = False  # bus 29 hangs off one transformer: now isolated
    grid = syncpin.from_pandapower(net)
    assert len(grid.network["edges"]) == 46 - 1 - len(radial)
    assert 29 in grid.isolated and any("out-of-service" in n for n in grid.notes)


def test_pandapower_series_capacitor_is_refused_in_susceptance_mode():
    net = _case("case39")
    net.line.loc[net.line.index[0], "x_ohm_per_km"] *= -1
    with pytest.raises(InvalidInput) as exc:
        syncpin.from_pandapower(net, weight="susceptance")
    assert exc.value.field == f"net.line[{net.line.index[0]}]" and "series capacitor" in exc.value.reason
    assert len(syncpin.from_pandapower(net).network["edges"]) == 46  # unit weights do not care


def test_pandapower_grid_through_the_service(client):
    # The real-grid example of the README: case118 -> analysis. Its unit-weight group has order 4 (two
    # pairs of twin leaves; the analysis finds them, nothing here assumes which).
    grid = syncpin.from_pandapower(_case("case118"))
    a = client.analyze(network=grid.network, stability=8.3, epsilon=1.0)
    assert a.num_nodes == 118 and a.num_edges == 179 and a.num_components == 1
    assert int(a.symmetry.group_order) == math.prod(math.factorial(len(o)) for o in a.symmetry.orbits)
    assert a.eta_control == pytest.approx(8.3)  # eq. 13: sigma_c / eps
    assert a.eta_induce == pytest.approx(8.3 - a.lambda_min)  # eq. 12


def test_cli_picks_the_reader_by_extension(live_service, tmp_path):
    for ext in (".mtx", ".graphml", ".gml"):
        out = run("analyze", write_six(tmp_path, ext), url=live_service)
        assert out.returncode == 0, out.stderr
        assert "|Aut| = 4" in out.stdout and "2 weight classes" in out.stdout, ext
    pp = pytest.importorskip("pandapower")
    path = tmp_path / "case39.json"
    pp.to_json(_case("case39"), str(path))
    out = run("analyze", str(path), "--grid-weight", "susceptance", "--json", url=live_service)
    assert out.returncode == 0, out.stderr
    a = json.loads(out.stdout)
    assert a["num_nodes"] == 39 and a["num_edges"] == 46 and a["num_weight_classes"] == 40


def test_cli_network_options_and_cycle_generators(live_service, tmp_path):
    # Fig. 3(a) with each weight perturbed by a distinct relative 1e-9: |Aut| = 1 exactly, 4 within 1e-6.
    path = tmp_path / "perturbed.edges"
    path.write_text("".join(f"{i} {j} {w * (1 + (k + 1) * 1e-9)!r}\n" for k, (i, j, w) in enumerate(SIX)))
    exact = run("analyze", str(path), url=live_service)
    assert exact.returncode == 0, exact.stderr
    assert "|Aut| = 1 " in exact.stdout and "9 weight classes" in exact.stdout
    tolerant = run("analyze", str(path), "--weight-tolerance", "1e-6", url=live_service)
    assert tolerant.returncode == 0, tolerant.stderr
    assert "|Aut| = 4 " in tolerant.stdout and "2 weight classes" in tolerant.stdout
    # A doubled line: refused by default (exit 2, naming the option), summed on request.
    doubled = tmp_path / "doubled.edges"
    doubled.write_text("0 1\n1 2\n0 1\n")
    out = run("analyze", str(doubled), url=live_service)
    assert out.returncode == 2 and "parallel_edges" in out.stderr
    out = run("analyze", str(doubled), "--parallel-edges", "sum", "--json", url=live_service)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["control_matrix"][0][0] == -2.0  # c_00 = -(1 + 1): the summed link (eq. 2)
    # Generators in the cycle form an analysis prints, one-based like the paper: the reflection (2 6)(3 5).
    six = tmp_path / "six.edges"
    six.write_text("".join(f"{i} {j} {w}\n" for i, j, w in SIX))
    out = run("analyze", str(six), "--generators", "[[[2, 6], [3, 5]]]", "--one-based", url=live_service)
    assert out.returncode == 0, out.stderr
    assert "V2 = {2, 6}" in out.stdout and "V3 = {3, 5}" in out.stdout
    disconnected = tmp_path / "two.edges"
    disconnected.write_text("0 1\n2 3\n")
    out = run("analyze", str(disconnected), "--require-connected", url=live_service)
    assert out.returncode == 2 and "2 components" in out.stderr
    out = run("analyze", str(disconnected), url=live_service)
    assert out.returncode == 0 and "2 components" in out.stdout


# ------------------------------------------------------------------------------------------ node labels

def test_graphml_ids_and_bus_names_become_labels(tmp_path):
    nx = pytest.importorskip("networkx")
    g = nx.Graph([("gen", "load"), ("load", "sub"), ("sub", "gen")])
    nx.write_graphml(g, str(tmp_path / "named.graphml"))
    net = read_network(tmp_path / "named.graphml")
    assert net["labels"] == [str(v) for v in nx.read_graphml(str(tmp_path / "named.graphml")).nodes]
    assert "labels" not in syncpin.from_networkx(nx.path_graph(3))[0]  # ids 0..N-1: nothing to add
    net = _case("case39")
    net.bus.loc[net.bus.index[0], "name"] = None  # a bus without a name is labelled by its index
    net.bus.loc[net.bus.index[1], "name"] = "Bus Two"
    grid = syncpin.from_pandapower(net)
    assert grid.network["labels"][:2] == [str(net.bus.index[0]), "Bus Two"]
    assert grid.network["labels"][2:] == [str(v) for v in net.bus.name.tolist()[2:]]
    assert len(grid.network["labels"]) == grid.network["num_nodes"]


def test_labels_through_the_service(client, live_service, tmp_path):
    grid = syncpin.from_pandapower(_case("case39"))
    client.analyze(network=grid.network)  # accepted as they are
    bad = {**grid.network, "labels": grid.network["labels"][:-1]}
    with pytest.raises(syncpin.errors.ValidationError) as exc:
        client.analyze(network=bad)
    assert exc.value.field == "network.labels" and "38 labels for 39 nodes" in exc.value.message
    # the CLI's report prints them beside the ids
    nx = pytest.importorskip("networkx")
    g = nx.Graph([("hub", f"leaf{k}") for k in range(3)] + [("hub", "tail"), ("tail", "end")])
    nx.write_graphml(g, str(tmp_path / "star.graphml"))
    out = run("analyze", str(tmp_path / "star.graphml"), url=live_service)
    assert out.returncode == 0, out.stderr
    assert '"leaf0"' in out.stdout and '"leaf2"' in out.stdout
