"""Hanging trees: pruned before the automorphism search, their automorphisms counted exactly.

Peeling leaves repeatedly leaves the 2-core of a network (every node of degree >= 2 in what remains); each
peeled node belongs to a rooted tree hanging from one core node. Every automorphism maps the core onto
itself and the trees hanging from ``v`` onto those hanging from ``g(v)``, so with each core node coloured
by the isomorphism class of its hanging forest (edge weights and node colours included)

    Aut(G) = (prod_v Aut(F_v)) x| Aut_coloured(core),   |Aut(G)| = |Aut_coloured(core)| * prod_v |Aut(F_v)|,

where ``Aut(F_v)`` fixes the root ``v``. Isomorphism classes of rooted trees are canonical labels in the
manner of Aho, Hopcroft and Ullman: a node's label is the class of (its colour, the weight class of the
link to its parent, the sorted labels of its children), assigned bottom-up, one peeling round at a time.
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
from collections import Counter
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

__all__ = ["HangingForest", "leaf_rounds", "prune_hanging_trees"]


@dataclass(frozen=True, eq=False)
class HangingForest:
    """The 2-core of a network and the trees hanging from it.

    ``core`` are the core nodes (sorted); ``core_colour[k]`` the colour class of ``core[k]`` (its own
    colour and its forest's class); ``parent[v]`` the node a peeled node hangs from (-1 on the core);
    ``label[v]`` the canonical class of the subtree rooted at peeled node ``v``; ``children`` per node (peeled
    children sorted by (label, id)); ``order`` the exact ``prod_v |Aut(F_v)|``; ``generators`` those of
    ``prod_v Aut(F_v)`` as tuples of cycles.
    """

    core: np.ndarray
    core_colour: np.ndarray
    parent: np.ndarray
    label: np.ndarray
    children: dict
    order: int
    generators: tuple

    def subtree(self, v: int) -> list:
        """The nodes of the subtree rooted at ``v`` in canonical order (preorder, children by label, id)."""
        out = []
        stack = [v]
        children = self.children
        while stack:
            x = stack.pop()
            out.append(x)
            kids = children.get(x)
            if kids:
                stack.extend(reversed(kids))
        return out

    def forest(self, v: int) -> list:
        """The nodes hanging from core node ``v`` (without ``v``), in canonical order."""
        out = []
        for c in self.children.get(v, ()):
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

    # Canonical labels, one round at a time (all children of a round's nodes were peeled before it).
    label = np.full(n, -1, dtype=np.int64)
    classes: dict = {}
    kids: dict = {}  # node -> list of (label, child)
    order_counts: Counter = Counter()
    groups_of: dict = {}  # node -> list of lists of children with equal labels (size >= 2)

    def settle(v: int) -> tuple:
        mine = kids.pop(v, None)
        if not mine:
            return ()
        mine.sort()
        key = tuple(l for l, _ in mine)
        ordered = [c for _, c in mine]
        settled[v] = ordered
        run = 1
        for i in range(1, len(mine) + 1):
            if i < len(mine) and mine[i][0] == mine[i - 1][0]:
                run += 1
                continue
            if run > 1:
                order_counts[run] += 1
                groups_of.setdefault(v, []).append(ordered[i - run:i])
            run = 1
        return key

    settled: dict = {}
    col = colours.tolist()
    for frontier in rounds:
        fl = frontier.tolist()
        for v in fl:
            key = (col[v], int(up_class[v]), settle(v))
            label[v] = classes.setdefault(key, len(classes))
        for v, p, l in zip(fl, parent[frontier].tolist(), label[frontier].tolist()):
            kids.setdefault(p, []).append((l, v))
    forest_classes: dict = {}
    core_colour = np.empty(core.size, dtype=np.int64)
    for k, v in enumerate(core.tolist()):
        key = (col[v], settle(v))
        core_colour[k] = forest_classes.setdefault(key, len(forest_classes))

    order = 1
    for k, count in sorted(order_counts.items()):
        order *= math.factorial(k) ** count
    forest = HangingForest(core, core_colour, parent, label, settled, order, ())
    generators = []
    for v, groups in groups_of.items():
        for group in groups:
            blocks = [forest.subtree(c) for c in group]
            generators.append(tuple(zip(blocks[0], blocks[1])))
            if len(blocks) > 2:
                generators.append(tuple(zip(*blocks)))
    return HangingForest(core, core_colour, parent, label, settled, order, tuple(generators))
