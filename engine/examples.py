"""The paper's worked networks, 0-based (the paper numbers nodes from 1).

``six_node_network``: Fig. 3(a), a 6-ring with shortcuts 1-4 (weight 0.8), 2-6 and 3-5; W is eq. (17) with
erratum 1 (entry (2,3) is +1). ``nepal_network``: the Nepal power grid of Sec. IV.B, reconstructed from
eq. (26), B, D and |Aut| = 86400 (docs/paper-notes.md, erratum 6). ``pecora_network``: the 11-node network of Pecora
et al., Nat. Commun. 5, 4079 (2014), Fig. 1 (as given in Zhang & Motter's SBD examples, SIAM Rev. 2020): the
complete graph on 11 nodes minus six links, five orbits, two of them intertwined. ``schaub_network``: the
8-node network of Schaub et al., Chaos 26, 094821 (2016), whose partition {3, 6} / rest (1-based) is external
equitable (admissible for Laplacian coupling) but neither equitable nor produced by any symmetry.
"""
from __future__ import annotations

from itertools import combinations

from engine.network import Network, network_from_edges

__all__ = ["six_node_network", "nepal_network", "pecora_network", "schaub_network", "SIX_NODE_PATTERNS",
           "NEPAL_CLUSTERS", "PECORA_CLUSTERS", "SCHAUB_CLUSTERS", "S3_EXPERIMENT"]

#: Fig. 3: S1 (reflection through nodes 1 and 4), S2 (reflection through the 2-3 and 5-6 links)
#: and S3 (180-degree rotation), as clusters of 0-based ids. S1 is the automorphism orbit pattern of the
#: weighted network only in part: the full group (order 4) has orbits {1,4}, {2,3,5,6} in paper ids.
SIX_NODE_PATTERNS = {
    "S1": [[0], [1, 5], [2, 4], [3]],
    "S2": [[0, 3], [1, 2], [4, 5]],
    "S3": [[0, 3], [1, 4], [2, 5]],
}

#: The one S3 experiment that the README, ``clients/python/examples/six_node.py`` and the web app's
#: ``six-node-s3`` example all run and report (Fig. 3(f)): the 6-node network, pattern S3, Lorenz (10, 35, 8/3)
#: x -> y, eps = 1, an eta sweep 0, 0.25, ..., 14 (57 values), seeds 0-4, transient 100, window 500, a
#: cluster locked below 0.005 x the attractor's scale (``engine.simulate.RELATIVE_TOLERANCE``); the measured
#: thresholds are the median over the seeds (an odd count, so a swept value). tests/engine/test_readme_numbers.py
#: runs it and checks the numbers the README prints, and that the three places use these settings.
S3_EXPERIMENT = {
    "pattern": [[0, 3], [1, 4], [2, 5]],
    "epsilon": 1.0,
    "eta": (0.0, 14.0, 57),  # linspace(from, to, num)
    "seeds": (0, 1, 2, 3, 4),
    "t_transient": 100.0,
    "t_measure": 500.0,
    "relative_tolerance": 0.005,
    "sigma_c": 8.3,  # Sec. IV.A, for eqs. (12)-(13)
}

#: Sec. IV.B: V1 = {1..5}, V2 = {6,7,8}, V3 = {9..13}, V4 = {14}, V5 = {15} (paper ids).
NEPAL_CLUSTERS = [[0, 1, 2, 3, 4], [5, 6, 7], [8, 9, 10, 11, 12], [13], [14]]

#: Pecora et al. (2014), Fig. 1: the orbits {1,8}, {2,3,7,9}, {4,6}, {5,10}, {11} (1-based), 0-based here.
PECORA_CLUSTERS = [[0, 7], [1, 2, 6, 8], [3, 5], [4, 9], [10]]

#: Schaub et al. (2016): {3, 6} against the rest (1-based), 0-based here.
SCHAUB_CLUSTERS = [[2, 5], [0, 1, 3, 4, 6, 7]]


def six_node_network() -> Network:
    """The 6-node network of Fig. 3(a): ring weights 1, shortcut 1-4 weight 0.8, shortcuts 2-6, 3-5."""
    ring = [(k, (k + 1) % 6, 1.0) for k in range(6)]
    shortcuts = [(0, 3, 0.8), (1, 5, 1.0), (2, 4, 1.0)]
    return network_from_edges(6, ring + shortcuts)


def nepal_network() -> Network:
    """The 15-node, 62-link Nepal power grid (unweighted), as fixed by docs/paper-notes.md erratum 6."""
    v1, v2, v3 = range(0, 5), range(5, 8), range(8, 13)
    edges = set()
    for group in (v1, v2, v3):
        edges.update(combinations(group, 2))
    edges.update((a, b) for a in v1 for b in v2)
    edges.update((a, b) for a in v2 for b in v3)
    edges.update((a, 13) for a in list(v2) + list(v3))
    edges.add((13, 14))
    return network_from_edges(15, sorted(edges))


def pecora_network() -> Network:
    """Pecora et al. (2014), Fig. 1: all 55 links of 11 nodes but 1-5, 2-7, 3-9, 5-11, 8-10, 10-11 (1-based)."""
    missing = {(0, 4), (1, 6), (2, 8), (4, 10), (7, 9), (9, 10)}
    return network_from_edges(11, [e for e in combinations(range(11), 2) if e not in missing])


def schaub_network() -> Network:
    """Schaub et al. (2016): a triangle 1-2-3, the path 3-4-5-6 and two leaves 7, 8 on node 6 (1-based)."""
    return network_from_edges(8, [(0, 1), (0, 2), (1, 2), (2, 3), (3, 4), (4, 5), (5, 6), (5, 7)])
