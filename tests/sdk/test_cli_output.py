"""What the CLI prints tells the truth (issue 13 item 9): one number format that never rounds a non-zero
value to "0", cluster labels counted from the same base as the node ids beside them, sweep points in the
sweep's order. Pure formatting: no service needed."""

from __future__ import annotations

import math

import pytest

from syncpin import sorted_points, wire
from syncpin.cli import format_analysis, format_comparison, format_number, format_points

# S1 of the 6-node network (Sec. IV.A): clusters {0}, {1,5}, {2,4}, {3}
S1 = [[0], [1, 5], [2, 4], [3]]


def test_one_number_format_keeps_significant_digits():
    # The two values: 1.03e-3 printed "0" while the smaller 4.57e-4 kept its digits.
    assert format_number(1.03e-3, 3) == "0.00103"
    assert format_number(4.57e-4, 3) == "4.57e-04"
    assert format_number(19.6667) == "19.67" and format_number(-2.8) == "-2.8" and format_number(8.0) == "8"
    assert format_number(0.0) == "0" and format_number(None) == "—"
    for digits in (3, 4):
        for exponent in range(-16, 9):
            for mantissa in (1.0, 1.03, 4.567, 9.9949):
                x = mantissa * 10.0**exponent
                text = format_number(x, digits)
                assert text != "0"
                assert float(text) == pytest.approx(x, rel=0.5 * 10 ** (1 - digits) + 1e-12), (x, text)
                assert format_number(-x, digits) == "-" + text


def _analysis() -> wire.Analysis:
    return wire.Analysis(
        num_nodes=6, num_edges=9, clusters=S1,
        symmetry=wire.Symmetry(group_order="4", log10_group_order=math.log10(4), generators=[], orbits=S1),
        transverse_blocks=[wire.TransverseBlock(clusters=[1], eigenvalues=[-3.0]),
                           wire.TransverseBlock(clusters=[2], eigenvalues=[-5.0])],
        synchronous_eigenvalues=[0.0, -1.85, -3.0, -4.75], control_eigenvalues=[0.0, -1.85, -3.0, -4.75])


def test_cluster_labels_count_from_the_base_of_the_node_ids():
    zero = format_analysis(_analysis(), base=0)
    assert "V0 = {0}" in zero and "V1 = {1, 5}" in zero and "V3 = {3}" in zero
    assert "    V1: -3" in zero  # the transverse block of cluster {1, 5}
    one = format_analysis(_analysis(), base=1)
    assert "V1 = {1}" in one and "V2 = {2, 6}" in one and "V4 = {4}" in one and "    V2: -3" in one
    point = wire.PointEvent(value=6.0, index=0, cluster_errors=[0.0, 1e-3, 2e-3, 0.0],
                            controller_errors=[1.0] * 4, network_error=1.0)
    assert format_points([point], "eta", S1, base=0, all_clusters=True).split()[1:3] == ["dx^V0", "dx^V1"]
    assert format_points([point], "eta", S1, base=1, all_clusters=True).split()[1:3] == ["dx^V1", "dx^V2"]
    # by default only the non-trivial clusters V1 = {1, 5} and V2 = {2, 4} have columns; V0, V3 one line
    table = format_points([point], "eta", S1, base=0)
    assert table.split("\n")[0].split() == ["eta", "dx^V1", "dx^V2", "dx~V1", "dx~V2", "dx^net"]
    assert table.split("\n")[-1].startswith("not shown: 2 single-node clusters")
    result = wire.SimulationResult(kind="sweep", parameter="eta", measured=wire.Measured(
        eta_induce=6.0, eta_control=8.5, cluster_eta=[None, 5.5, 6.0, None]))
    assert "cluster V1 locks" in format_comparison(result, None, "eta", base=0)
    assert "cluster V2 locks" in format_comparison(result, None, "eta", base=1)


def test_points_are_put_back_in_the_sweeps_order():
    def point(index, value):
        return wire.PointEvent(value=value, index=index, cluster_errors=[0.0], controller_errors=[0.0])

    arrived = [point(2, 1.0), point(0, 0.0), point(3, 1.5), point(1, 0.5)]
    assert [p.index for p in sorted_points(arrived)] == [0, 1, 2, 3]
    # the sweep's order is its values' order in the request, not ascending values
    down = [point(1, 4.0), point(0, 8.0)]
    assert [p.value for p in sorted_points(down)] == [8.0, 4.0]


def test_labels_and_the_summary_by_kind_are_printed_beside_the_ids():
    a = _analysis()
    labels = ["hub", "north", "east", "south", "west", "up"]
    text = format_analysis(a, base=0, labels=labels)
    assert 'V1 = {1 "north", 5 "up"}' in text and 'V0 = {0 "hub"}' in text
    summary = wire.SymmetrySummary(
        num_clusters=4, num_single_node_clusters=2, num_nontrivial_clusters=2,
        clusters=wire.KindCounts(twins=1, leaves=0, other=1, hanging_twins=0), num_factors=1,
        factors=wire.KindCounts(twins=0, leaves=0, other=1, hanging_twins=0), num_hanging_nodes=0)
    a = a.model_copy(update={"symmetry": a.symmetry.model_copy(update={"summary": summary})})
    assert ("by kind: non-trivial clusters 1 twins, 0 leaves (hanging trees), 1 other; 2 single-node; "
            "factors 0 twins, 0 leaves, 1 other") in format_analysis(a)
    page = wire.PatternsResponse(num_nodes=6, group_order="4", num_factors=1, limit=1, num_filtered=0, factors=[
        wire.PatternsFactor(index=0, support=[1, 2, 4, 5], order="4", enumeration="subgroup_lattice",
                            complete=True, has_more=False,
                            patterns=[wire.PatternsEntry(clusters=[[1, 5], [2, 4]], num_controllers=2)])])
    from syncpin.cli import format_patterns

    assert '{1 "north", 5 "up"} {2 "east", 4 "west"}' in format_patterns(page, labels=labels)
