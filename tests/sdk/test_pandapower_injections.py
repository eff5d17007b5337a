"""``from_pandapower(net, injections=True)`` (issue 17, item 5): bus classes and net injections P per bus, in
per unit of ``net.sn_mva``, checked against pandas' own group sums of pandapower's element tables."""
from __future__ import annotations

import math

import pytest

import syncpin
from syncpin import wire

pp = pytest.importorskip("pandapower")
import pandapower.networks as pn  # noqa: E402


def _reference(net):
    """(P per bus in p.u., classes per bus) by pandas: generation minus load, the slack taking the balance."""
    mw = {b: 0.0 for b in net.bus.index}
    kinds = {b: set() for b in net.bus.index}
    for table, kind, sign in ((net.gen, "generator", 1), (net.sgen, "sgen", 1), (net.load, "load", -1)):
        on = table[table.in_service]
        for b, p in (on.p_mw * on.scaling).groupby(on.bus).sum().items():
            mw[b] += sign * p
            kinds[b].add(kind)
    slack = list(net.ext_grid[net.ext_grid.in_service].bus)
    balance = -sum(mw.values())
    for b in slack:
        mw[b] += balance / len(slack)
        kinds[b].add("ext_grid")
    order = ("ext_grid", "generator", "sgen", "load")
    classes = [next((k for k in order if k in kinds[b]), "none") for b in net.bus.index]
    return [mw[b] / net.sn_mva for b in net.bus.index], classes


@pytest.mark.parametrize("case", ["case118", "case2869pegase"])
def test_injections_are_generation_minus_load_per_bus(case):
    net = getattr(pn, case)()
    grid = syncpin.from_pandapower(net, injections=True)
    power, classes = grid.network["node_params"]["P"], grid.network["node_classes"]
    ref_power, ref_classes = _reference(net)
    assert classes == ref_classes
    assert power == pytest.approx(ref_power, abs=1e-9)
    assert math.fsum(power) == pytest.approx(0.0, abs=1e-9)  # lossless balance: the slack takes the rest
    wire.Network.model_validate(grid.network)  # a valid request network
    assert set(classes) <= set(syncpin.BUS_CLASSES)


def test_a_bus_with_a_generator_and_a_load_is_a_generator_bus_with_the_net_injection():
    net = pn.case118()
    both = sorted(set(net.gen.bus) & set(net.load.bus) - set(net.ext_grid.bus))
    assert both, "case118 has generator buses with loads"
    b = both[0]
    grid = syncpin.from_pandapower(net, injections=True)
    k = list(net.bus.index).index(b)
    assert grid.network["node_classes"][k] == "generator"
    want = (net.gen[net.gen.bus == b].p_mw.sum() - net.load[net.load.bus == b].p_mw.sum()) / net.sn_mva
    assert grid.network["node_params"]["P"][k] == pytest.approx(want, abs=1e-12)


def test_without_injections_there_are_no_attributes():
    grid = syncpin.from_pandapower(pn.case39())
    assert "node_classes" not in grid.network and "node_params" not in grid.network


def test_read_network_reads_a_saved_grid_with_its_injections(tmp_path):
    net = pn.case118()
    path = tmp_path / "case118.json"
    pp.to_json(net, str(path))
    read = syncpin.read_network(path, grid_injections=True)
    direct = syncpin.from_pandapower(net, injections=True).network
    assert read["node_classes"] == direct["node_classes"]
    assert read["node_params"]["P"] == pytest.approx(direct["node_params"]["P"], abs=1e-12)
    assert "node_classes" not in syncpin.read_network(path)
