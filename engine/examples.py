"""The paper's worked networks, 0-based (the paper numbers nodes from 1).

``six_node_network``: Fig. 3(a), a 6-ring with shortcuts 1-4 (weight 0.8), 2-6 and 3-5; W is eq. (17) with
erratum 1 (entry (2,3) is +1). ``nepal_network``: the Nepal power grid of Sec. IV.B, reconstructed from
eq. (26), B, D and |Aut| = 86400 (DESIGN.md erratum 6).
"""
from __future__ import annotations

from itertools import combinations

from engine.network import Network, network_from_edges

__all__ = ["six_node_network", "nepal_network", "SIX_NODE_PATTERNS", "NEPAL_CLUSTERS"]

#: Fig. 3: S1 (reflection through nodes 1 and 4), S2 (reflection through the 2-3 and 5-6 links)
#: and S3 (180-degree rotation), as clusters of 0-based ids. S1 is the automorphism orbit pattern of the
#: weighted network only in part: the full group (order 4) has orbits {1,4}, {2,3,5,6} in paper ids.
SIX_NODE_PATTERNS = {
    "S1": [[0], [1, 5], [2, 4], [3]],
    "S2": [[0, 3], [1, 2], [4, 5]],
    "S3": [[0, 3], [1, 4], [2, 5]],
}

#: Sec. IV.B: V1 = {1..5}, V2 = {6,7,8}, V3 = {9..13}, V4 = {14}, V5 = {15} (paper ids).
NEPAL_CLUSTERS = [[0, 1, 2, 3, 4], [5, 6, 7], [8, 9, 10, 11, 12], [13], [14]]


def six_node_network() -> Network:
    """The 6-node network of Fig. 3(a): ring weights 1, shortcut 1-4 weight 0.8, shortcuts 2-6, 3-5."""
    ring = [(k, (k + 1) % 6, 1.0) for k in range(6)]
    shortcuts = [(0, 3, 0.8), (1, 5, 1.0), (2, 4, 1.0)]
    return network_from_edges(6, ring + shortcuts)


def nepal_network() -> Network:
    """The 15-node, 62-link Nepal power grid (unweighted), as fixed by DESIGN.md erratum 6."""
    v1, v2, v3 = range(0, 5), range(5, 8), range(8, 13)
    edges = set()
    for group in (v1, v2, v3):
        edges.update(combinations(group, 2))
    edges.update((a, b) for a in v1 for b in v2)
    edges.update((a, b) for a in v2 for b in v3)
    edges.update((a, 13) for a in list(v2) + list(v3))
    edges.add((13, 14))
    return network_from_edges(15, sorted(edges))
