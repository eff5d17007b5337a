"""``POST /v1/patterns`` and ``symmetry.factors`` over real HTTP (``live_service``).

Expected numbers: Nepal (Sec. IV.B, erratum 6) has |Aut| = 86400 = 5! 3! 5! from the cliques V1, V2, V3,
whose patterns are all set partitions, Bell(5) = 52 and Bell(3) = 5; the 6-node network of Fig. 3(a) has
exactly the patterns trivial, S1, S2, S3 and the orbits, with eta_induce 5.3 (S1) and 8.3 - 1.8543 (S3,
B of eq. 22) at sigma_c = 8.3, eps = 1 (eq. 12, docs/paper-notes.md, reference numbers).
"""
from __future__ import annotations

import math

import httpx
import pytest
from syncpin import wire
from test_api import SIX_EDGES, nepal_edges

NEPAL = {"num_nodes": 15, "edges": nepal_edges()}


@pytest.fixture(scope="module")
def client(live_service):
    with httpx.Client(base_url=live_service, timeout=60) as c:
        yield c


def _post(client, body):
    r = client.post("/v1/patterns", json=body)
    assert r.status_code == 200, r.text
    return wire.PatternsResponse.model_validate(r.json())


def test_nepal_patterns_paged_to_the_end(client):
    body = {"network": NEPAL, "stability": {"sigma_c": 8.3}, "epsilon": 0.3, "limit": 20}
    seen: dict[int, list] = {}
    pages = 0
    while True:
        page = _post(client, body)
        pages += 1
        assert [f.order for f in page.factors] == ["120", "6", "120"] and page.group_order == "86400"
        for f in page.factors:
            assert f.complete and f.enumeration == "set_partitions"
            seen.setdefault(f.index, []).extend(tuple(map(tuple, p.clusters)) for p in f.patterns)
        if page.next_cursor is None:
            break
        body["cursor"] = page.next_cursor
    assert pages == 3  # 52 patterns at 20 a page
    assert [len(set(seen[i])) for i in range(3)] == [52, 5, 52] == [len(seen[i]) for i in range(3)]
    assert [f.num_patterns for f in page.factors] == ["52", "5", "52"]


def test_six_node_patterns(client):
    page = _post(client, {"network": {"num_nodes": 6, "edges": SIX_EDGES}, "stability": {"sigma_c": 8.3},
                          "epsilon": 1, "limit": 10})
    (f,) = page.factors
    assert f.num_patterns == "5" and f.enumeration == "subgroup_lattice"
    by_clusters = {tuple(map(tuple, p.clusters)): p for p in f.patterns}
    assert by_clusters[((0,), (1, 5), (2, 4), (3,))].eta_induce == pytest.approx(5.3, abs=1e-9)
    assert by_clusters[((0, 3), (1, 4), (2, 5))].eta_induce == pytest.approx(6.4457, abs=5e-5)
    assert by_clusters[tuple((v,) for v in range(6))].eta_induce is None
    assert [p.eta_induce or math.inf for p in f.patterns] == sorted(p.eta_induce or math.inf for p in f.patterns)


def test_every_analysis_carries_the_factors(client):
    r = client.post("/v1/analyses", json={"network": NEPAL})
    sym = wire.Analysis.model_validate(r.json()).symmetry
    assert [f.support for f in sym.factors] == [[0, 1, 2, 3, 4], [5, 6, 7], [8, 9, 10, 11, 12]]
    assert math.prod(int(f.order) for f in sym.factors) == int(sym.group_order) == 86400


def test_every_analysis_carries_the_summary_by_kind(client):
    # Nepal's three cliques are classes of twins (erratum 6: |Aut| = 5! 3! 5!). A 5-cycle with 4 leaves on
    # node 0 (pairs {1,4}, {2,3} of the reflection, not twins; the leaves twins hanging from 0).
    sym = wire.Analysis.model_validate(client.post("/v1/analyses", json={"network": NEPAL}).json()).symmetry
    s = sym.summary
    assert (s.num_clusters, s.num_nontrivial_clusters, s.clusters.twins, s.num_factors, s.factors.twins) == \
        (len(sym.orbits), 3, 3, 3, 3)
    edges = [[0, 1], [1, 2], [2, 3], [3, 4], [0, 4]] + [[0, 5 + k] for k in range(4)]
    r = client.post("/v1/analyses", json={"network": {"num_nodes": 9, "edges": edges}})
    s = wire.Analysis.model_validate(r.json()).symmetry.summary
    assert (s.num_single_node_clusters, s.clusters.twins, s.clusters.hanging_twins, s.clusters.other) == (1, 1, 1, 2)
    assert s.num_hanging_nodes == 4


def test_the_filter_leaves_out_factors_by_kind_and_size(client):
    # Nepal's factors are three classes of twins of 5, 3 and 5 nodes (erratum 6); the 6-node network's one
    # factor is not symmetric (its patterns come from the subgroup lattice).
    base = {"network": NEPAL, "limit": 1}
    assert [f.index for f in _post(client, base).factors] == [0, 1, 2]
    page = _post(client, dict(base, exclude=["twins"]))
    assert page.factors == [] and page.num_filtered == 3 and page.num_factors == 3
    page = _post(client, dict(base, min_cluster_size=4))
    assert [f.index for f in page.factors] == [0, 2] and page.num_filtered == 1
    page = _post(client, dict(base, factors=[1, 2], min_cluster_size=4))
    assert [f.index for f in page.factors] == [2] and page.num_filtered == 1
    six = {"network": {"num_nodes": 6, "edges": SIX_EDGES}, "limit": 1}
    assert [f.index for f in _post(client, dict(six, exclude=["twins", "leaves"])).factors] == [0]
    assert _post(client, dict(six, exclude=["other"])).factors == []


def test_a_factors_pattern_can_leave_out_the_twins(client):
    # Nepal's three factors are all twins: without them every cluster is a single node
    r = client.post("/v1/analyses", json={"network": NEPAL, "pattern": {"kind": "factors", "choice": [],
                                                                        "exclude": ["twins"]}})
    assert r.status_code == 200, r.text
    assert all(len(c) == 1 for c in r.json()["clusters"])
    r = client.post("/v1/analyses", json={"network": NEPAL, "pattern": {"kind": "factors", "choice": [],
                                                                        "min_cluster_size": 4}})
    assert [c for c in r.json()["clusters"] if len(c) > 1] == [[0, 1, 2, 3, 4], [8, 9, 10, 11, 12]]
    r = client.post("/v1/analyses", json={"network": NEPAL, "pattern": {"kind": "factors", "choice": [],
                                                                        "exclude": ["twin"]}})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"][:2] == ["body", "pattern"]
    assert "exclude" in r.json()["detail"][0]["loc"]


@pytest.mark.parametrize("extra, loc", [({"exclude": ["twin"]}, ["body", "exclude", 0]),
                                        ({"exclude": "twins"}, ["body", "exclude"]),
                                        ({"min_cluster_size": 0}, ["body", "min_cluster_size"]),
                                        ({"min_cluster_size": 2.5}, ["body", "min_cluster_size"])])
def test_a_bad_filter_is_422_naming_the_field(client, extra, loc):
    r = client.post("/v1/patterns", json={"network": NEPAL, **extra})
    assert r.status_code == 422, r.text
    assert [str(x) for x in r.json()["detail"][0]["loc"]] == [str(x) for x in loc]


@pytest.mark.parametrize("extra, loc", [({"cursor": "bogus"}, ["body", "cursor"]),
                                        ({"factors": [3]}, ["body", "factors", 0]),
                                        ({"limit": 0}, ["body", "limit"]),
                                        ({"limit": 10**6}, ["body", "limit"])])
def test_bad_page_arguments_are_422_naming_the_field(client, extra, loc):
    r = client.post("/v1/patterns", json={"network": NEPAL, **extra})
    assert r.status_code == 422, r.text
    assert [str(x) for x in r.json()["detail"][0]["loc"]] == [str(x) for x in loc]


def test_factors_pattern_through_analyses(client):
    # Compose V2's orbit with V1 split in two and V3 left at its orbit: eta_induce is the largest of the
    # parts' (decoupled blocks): V1 {0,1,2},{3,4} at 8.3/0.3 - 8 = 19.67 (eq. 12; B eigenvalue -8 of V1).
    pattern = {"kind": "factors", "choice": [{"factor": 0, "clusters": [[0, 1, 2], [3, 4]]}], "rest": "orbits"}
    r = client.post("/v1/analyses", json={"network": NEPAL, "pattern": pattern, "stability": {"sigma_c": 8.3},
                                          "epsilon": 0.3})
    assert r.status_code == 200, r.text
    a = wire.Analysis.model_validate(r.json())
    assert a.pattern_kind == "factors"
    assert a.clusters[:4] == [[0, 1, 2], [3, 4], [5, 6, 7], [8, 9, 10, 11, 12]]
    assert a.eta_induce == pytest.approx(8.3 / 0.3 - 8)
    bad = dict(pattern, choice=[{"factor": 0, "clusters": [[0, 1, 2]]}])
    r = client.post("/v1/analyses", json={"network": NEPAL, "pattern": bad})
    assert r.status_code == 422
    assert r.json()["detail"][0]["loc"] == ["body", "pattern", "choice", 0, "clusters"]


def test_a_page_beyond_max_pattern_entries_is_422_naming_limit_and_the_setting(client):
    # A path 0..24 with two leaves on every node and a tail 24-75-76 (no reversal): 25 factors (the pairs of
    # leaves), so 1000 patterns each is a page of 25 000 > MAX_PATTERN_ENTRIES = 20 000 (the default).
    edges = [[i, i + 1] for i in range(24)] + [[i, 25 + 2 * i] for i in range(25)] + \
        [[i, 26 + 2 * i] for i in range(25)] + [[24, 75], [75, 76]]
    body = {"network": {"num_nodes": 77, "edges": edges}, "limit": 1000}
    r = client.post("/v1/patterns", json=body)
    assert r.status_code == 422, r.text
    item = r.json()["detail"][0]
    assert item["loc"] == ["body", "limit"] and "MAX_PATTERN_ENTRIES" in item["msg"]
    assert _post(client, dict(body, limit=800)).num_factors == 25  # 20 000 entries: allowed
