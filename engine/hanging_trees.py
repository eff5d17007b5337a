"""Hanging trees: pruned before the automorphism search, their automorphisms counted exactly.

Peeling leaves repeatedly leaves the 2-core of a network (every node of degree >= 2 in what remains); each
peeled node belongs to a rooted tree hanging from one core node. Every automorphism maps the core onto
itself and the trees hanging from ``v`` onto those hanging from ``g(v)``, so with each core node coloured
by the isomorphism class of its hanging forest (edge weights and node colours included)

    Aut(G) = (prod_v Aut(F_v)) x| Aut_coloured(core),   |Aut(G)| = |Aut_coloured(core)| * prod_v |Aut(F_v)|,

where ``Aut(F_v)`` fixes the root ``v``. Isomorphism classes of rooted trees are canonical labels in the
manner of Aho, Hopcroft and Ullman: a node's label is the class of (its colour, the weight class of the
link to its parent, the sorted labels of its children), assigned bottom-up, one peeling round at a time:
a node peeled in round r has height r, so equal subtrees are always labelled in the same round, by one
exact ``np.unique`` over the rows (colour, weight class, children's labels) of the nodes with the same
number of children (no hashing, no Python loop over nodes).
A node whose children fall into groups of equal labels of sizes k_1, k_2, ... contributes
``k_1! k_2! ...`` to the order, and for each group a transposition and a k-cycle of the children's whole
subtrees to the generators. Subtrees with equal labels are mapped onto each other position by position in
their canonical order (children sorted by label, then by node id), which is an isomorphism; the same map
lifts a generator of the core to the network.

On a random recursive tree with 10 % extra links (10^6 nodes), most nodes hang in trees; the search then
runs on the core only.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

__all__ = ["HangingForest", "leaf_rounds", "prune_hanging_trees"]


@dataclass(frozen=True, eq=False)
class HangingForest:
    """The 2-core of a network and the trees hanging from it.

    ``core`` are the core nodes (sorted); ``core_colour[k]`` the colour class of ``core[k]`` (its own
    colour and its forest's class); ``parent[v]`` the node a peeled node hangs from (-1 on the core);
    ``label[v]`` the canonical class of the subtree rooted at peeled node ``v``; the children of node ``v``
    are ``child_ids[child_ptr[v]:child_ptr[v + 1]]``, sorted by (label, id); ``order`` the exact ``prod_v |Aut(F_v)|``; ``generators`` those of
    ``prod_v Aut(F_v)`` as tuples of cycles.
    """

    core: np.ndarray
    core_colour: np.ndarray
    parent: np.ndarray
    label: np.ndarray
    child_ptr: list
    child_ids: list
    order: int
    generators: tuple

    def subtree(self, v: int) -> list:
        """The nodes of the subtree rooted at ``v`` in canonical order (preorder, children by label, id)."""
        out = []
        stack = [v]
        ptr, ids = self.child_ptr, self.child_ids
        while stack:
            x = stack.pop()
            out.append(x)
            if ptr[x + 1] > ptr[x]:
                stack.extend(reversed(ids[ptr[x]:ptr[x + 1]]))
        return out

    def forest(self, v: int) -> list:
        """The nodes hanging from core node ``v`` (without ``v``), in canonical order."""
        out = []
        for c in self.child_ids[self.child_ptr[v]:self.child_ptr[v + 1]]:
            out.extend(self.subtree(c))
        return out


def leaf_rounds(ptr: np.ndarray, ind: np.ndarray):
    """Peel the leaves of a graph (CSR structure without diagonal) round by round until only its 2-core is
    left: vectorised, O(N + E) plus a small cost per round.

    Returns ``(rounds, parent, link)``: the nodes peeled in each round, each peeled node's parent (the one
    neighbour left when it was peeled; -1 on the core) and the position in ``ind`` of that link; or None
    when some component is a tree (or an isolated node), which peeling would consume whole.
    """
    n = ptr.size - 1
    full_degree = np.diff(ptr).astype(np.int64)
    deg = full_degree.copy()
    if (deg == 0).any():
        return None
    alive = np.ones(n, dtype=bool)
    parent = np.full(n, -1, dtype=np.int64)
    link = np.full(n, -1, dtype=np.int64)
    rounds = []
    frontier = np.flatnonzero(deg == 1)
    while frontier.size:
        full = full_degree[frontier]  # scan each whole row for the one living neighbour
        pos = np.repeat(ptr[frontier], full) + (np.arange(full.sum()) - np.repeat(np.cumsum(full) - full, full))
        live = alive[ind[pos]]
        pos = pos[live]
        p = ind[pos]
        alive[frontier] = False
        if not alive[p].all():  # two leaves linked to each other: their component is a tree
            return None
        parent[frontier] = p
        link[frontier] = pos
        rounds.append(frontier)
        np.subtract.at(deg, p, 1)
        cand = np.unique(p)
        if (deg[cand] == 0).any():
            return None
        frontier = cand[deg[cand] == 1]
    return rounds, parent, link


def prune_hanging_trees(n: int, src: np.ndarray, dst: np.ndarray, wclass: np.ndarray,
                        colours: np.ndarray) -> HangingForest | None:
    """Peel the hanging trees of a network given by its links (``src``, ``dst``, weight class ``wclass``) and
    node colours. None when nothing hangs, or when some component is a tree (no core to hang from: the
    caller searches that network whole)."""
    m = src.size
    if m == 0:
        return None
    adj = sp.csr_matrix((np.concatenate([wclass, wclass]).astype(np.int64) + 1,
                         (np.concatenate([src, dst]), np.concatenate([dst, src]))), shape=(n, n))
    ptr, ind, wcl = adj.indptr, adj.indices, adj.data - 1
    peeled = leaf_rounds(ptr, ind)
    if peeled is None:
        return None
    rounds, parent, link = peeled
    if not rounds:
        return None
    alive = parent < 0
    up_class = np.full(n, -1, dtype=np.int64)  # weight class of the link to the parent
    up_class[~alive] = wcl[link[~alive]]
    core = np.flatnonzero(alive)
    peeled = np.concatenate(rounds)

    # Children of every node, grouped by parent (CSR: child_ptr, child_ids), filled in as labels come.
    count = np.bincount(parent[peeled], minlength=n)
    child_ptr = np.concatenate([[0], np.cumsum(count)])
    child_ids = peeled[np.lexsort((peeled, parent[peeled]))]
    label = np.full(n, -1, dtype=np.int64)
    factorial_runs: list[np.ndarray] = []
    groups: list[np.ndarray] = []
    next_label = 0
    for frontier in rounds:  # a node peeled in round r has height r: equal subtrees share a round
        ids, children = _classes(frontier, colours, up_class, label, child_ptr, child_ids, factorial_runs, groups)
        label[frontier] = next_label + ids
        next_label += int(ids.max()) + 1
        child_ptr, child_ids = children
    ids, _ = _classes(core, colours, np.full(n, -1, dtype=np.int64), label, child_ptr, child_ids,
                      factorial_runs, groups)
    core_colour = ids

    order = 1
    runs, multiplicity = np.unique(np.concatenate(factorial_runs), return_counts=True) if factorial_runs else ((), ())
    for k, times in zip(np.asarray(runs).tolist(), np.asarray(multiplicity).tolist()):
        order *= math.factorial(k) ** times
    forest = HangingForest(core, core_colour, parent, label, child_ptr.tolist(), child_ids.tolist(), order, ())
    generators = []
    for group in groups:
        blocks = [forest.subtree(c) for c in group.tolist()]
        generators.append(tuple(zip(blocks[0], blocks[1])))
        if len(blocks) > 2:
            generators.append(tuple(zip(*blocks)))
    return HangingForest(core, core_colour, parent, label, forest.child_ptr, forest.child_ids, order,
                         tuple(generators))


def _classes(nodes, colours, up_class, label, child_ptr, child_ids, factorial_runs, groups):
    """Canonical classes (0, 1, ...) of the rooted subtrees at ``nodes``, whose children are all labelled:
    equal (colour, weight class up, sorted children's labels) rows, found exactly by ``np.unique`` on one
    matrix per number of children. Reorders each node's children by (label, id) in ``child_ids``, in place, appends the sizes
    of its runs of equal children to ``factorial_runs`` and those runs (of two or more) to ``groups``."""
    k = child_ptr[nodes + 1] - child_ptr[nodes]
    total = int(k.sum())
    ids = np.zeros(nodes.size, dtype=np.int64)
    if total:
        owner = np.repeat(np.arange(nodes.size), k)
        pos = np.repeat(child_ptr[nodes], k) + (np.arange(total) - np.repeat(np.cumsum(k) - k, k))
        kids = child_ids[pos]
        lab = label[kids]
        order = np.lexsort((kids, lab, owner))
        kids, lab = kids[order], lab[order]
        child_ids[pos] = kids  # pos runs owner by owner, each owner's positions ascending, like kids
        boundary = np.flatnonzero(np.concatenate([[True], (owner[1:] != owner[:-1]) | (lab[1:] != lab[:-1]),
                                                  [True]]))
        sizes = np.diff(boundary)
        factorial_runs.append(sizes[sizes > 1])
        for a, b in zip(boundary[:-1][sizes > 1].tolist(), boundary[1:][sizes > 1].tolist()):
            groups.append(kids[a:b])
    else:
        lab = np.zeros(0, dtype=np.int64)
    offset = 0
    starts = np.concatenate([[0], np.cumsum(k)])
    for width in np.unique(k).tolist():
        rows = np.flatnonzero(k == width)
        key = np.empty((rows.size, width + 2), dtype=np.int64)
        key[:, 0] = colours[nodes[rows]]
        key[:, 1] = up_class[nodes[rows]]
        if width:
            key[:, 2:] = lab[starts[rows][:, None] + np.arange(width)]
        _, inverse = np.unique(key, axis=0, return_inverse=True)
        ids[rows] = offset + inverse.ravel()
        offset += int(inverse.max()) + 1
    return ids, (child_ptr, child_ids)
