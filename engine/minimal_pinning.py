"""The fewest controllers: the smallest set of clusters to pin so that a pattern is stable, within eta_max.

With every cluster pinned, eq. (12) gives the strength that induces the pattern, ``eta_induce = sigma_c/eps -
lambda_min``, and eq. (13) the one that locks it to its controllers, ``eta_control = sigma_c/eps``; eq. (29)
gives each block's own ``sigma_c/eps - |lambda_1|``. Partial control (``engine.partial_control``) pins only
the clusters ``P``: linearised about the pattern, the pinning term ``-eta eps G (x) Gamma`` (eqs. 3-4, ``G``
the indicator of the pinned clusters' nodes) leaves every finest transverse block (``engine.blocks``)
invariant, and block ``b`` obeys ``eps (B_b - eta P_b)``. The pattern is stable (every cluster synchronises,
the partial-control analogue of eq. 12) when every block's largest eigenvalue is below ``-sigma_c/eps``.
:func:`minimal_pinning` answers: which fewest clusters, and at which eta each (at most ``eta_max``)?

Why the search splits exactly
-----------------------------
Clusters whose link block ``W[V_l, V_m]`` is neither empty nor uniform are *intertwined* (erratum 8); the
cluster-level groups of ``engine.modes.transverse_blocks`` are the classes of that relation and ``B_lm = 0``
between groups, so every finest block lies in one group. For an orbit pattern a group lies in one factor of
the geometric decomposition (``engine.factors``): a factor moves the nodes of its own orbits and fixes every
other node, so between orbits of two factors each node of one sees the other orbit uniformly, and
``B_lm = 0`` -- the blocks of different factors decouple, and the groups refine the factors (they are defined
for any admissible pattern, not only orbits). Whether a block is stable depends only on which of *its own*
clusters are pinned, so a set of pins works exactly when its part in every group works for that group, and

    fewest(pattern) = sum over groups of fewest(group),  the union of the groups' smallest sets being one.

Within a group the search is exact by enumeration: every subset of the group's clusters in order of size
(the first size with a feasible subset is the minimum; among them the one with the smallest eta). A subset
is feasible when each block of the group is stable at its threshold (``engine.partial_control``'s: eq. 29
when every cluster the block touches is pinned, else a bisection on ``B_b - eta P_b``, whose top eigenvalue
decreases with eta towards that of ``B_b`` compressed to the unpinned modes, so some blocks can never be
stabilised) and that threshold is at most ``eta_max``. Groups of more than :data:`EXACT_GROUP_CLUSTERS`
clusters are searched greedily instead (start from all, drop a cluster while the rest still works, cheapest
eta first): the set works, its size is an **upper bound** and the design says so (``exact`` False, a reason).
So does a group too large to diagonalise (``engine.modes.DENSE_BLOCK_LIMIT``): every cluster of it is pinned,
with eq. (29) on its known extreme eigenvalue.

One common eta per group loses nothing: gains ``g_l <= eta_max`` of their own give ``B_b - G_b >= B_b -
eta_max P_b`` (Loewner order), so a set that works with gains of its own works with the common eta_max, and
the smallest count is the same either way.

The etas: each pinned cluster gets its group's threshold (groups decouple, so each may have its own); since
every block's top eigenvalue decreases with eta, any common eta at least ``eta`` (the largest) works too,
which is what the verification sweep (``control: {clusters, eta}``) sweeps.

What it does not cover: the thresholds need a threshold MSF (``Stability.threshold``); for a bounded one the
design is exact only when the pattern is already stable without control (the empty set), else ``pinned`` is
None with the reason. The locking onto the controllers (eq. 13 under partial control, ``D - eta P``) couples
every cluster through C and is not minimised here; ``engine.verification.linear_prediction`` gives it for the
chosen pins.

Cost: the exact search evaluates, per group, at most ``2^K`` subsets (``K`` its clusters) times its blocks'
eigen-solves; ``engine.cost.design_work`` counts them before the search, the limit is
``max_work`` (the service's ``MAX_DESIGN_WORK``). A grid is cheap: single-node clusters have no transverse
block, and case2869pegase (2534 clusters, 212 groups of at most 3) is a few thousand small solves.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from itertools import combinations

import numpy as np

from engine import _validate as check
from engine.blocks import block_operators
from engine.cost import BISECTION_SOLVES, EXACT_GROUP_CLUSTERS, design_work
from engine.errors import InvalidInput
from engine.modes import Modes, mode_spectra
from engine.network import Network
from engine.partial_control import _all_stable, _block_threshold
from engine.patterns import Pattern
from engine.thresholds import Stability

__all__ = ["GroupDesign", "PinningDesign", "minimal_pinning", "design_work", "EXACT_GROUP_CLUSTERS",
           "BISECTION_SOLVES"]

@dataclass(frozen=True, eq=False)
class GroupDesign:
    """One group of intertwined clusters (a cluster-level block of B, ``engine.modes.transverse_blocks``)
    that is unstable without control, and what it needs.

    ``clusters``: the group's clusters; ``pinned``: the fewest of them to pin (None: no set within eta_max);
    ``eta``: the smallest common eta on ``pinned`` that makes every finest block of the group stable;
    ``exact``: ``pinned`` is a smallest set (else an upper bound); ``method``: ``"enumeration"``,
    ``"greedy"`` or ``"every cluster"``; ``reason``: why it is a bound, or why there is no set."""

    clusters: tuple
    pinned: tuple | None
    eta: float | None
    exact: bool
    method: str
    reason: str | None = None


@dataclass(frozen=True, eq=False)
class PinningDesign:
    """Result of :func:`minimal_pinning`.

    ``pinned``: the clusters to pin, sorted (``()``: the pattern is stable without control; None: no set
    within ``eta_max``, see ``reasons["pinned"]``); ``etas``: the eta of each, its group's threshold;
    ``eta``: the largest of them (a common eta that works for the whole set; 0 for the empty set);
    ``exact``: the count is the minimum (every group searched exhaustively); ``lower_bound``: a lower bound on
    the count when it is not exact; ``groups``: the groups unstable without control, each with its design;
    ``num_groups``: all groups with transverse modes; ``every_cluster_eta``: eq. (12), the eta that induces
    the pattern with every cluster pinned (None with a threshold beyond eta_max or a bounded MSF);
    ``pinned_nodes``: how many nodes the pinned clusters hold (the pinning links). ``reasons`` names each
    None and each bound."""

    pinned: tuple | None
    etas: tuple | None
    eta: float | None
    exact: bool
    lower_bound: int | None
    groups: tuple
    num_groups: int
    num_clusters: int
    every_cluster_eta: float | None
    pinned_nodes: int | None
    epsilon: float
    eta_max: float
    reasons: dict = field(default_factory=dict)


def _stable_alone(eigenvalues, stability: Stability, epsilon: float) -> bool:
    return _all_stable(np.asarray(eigenvalues, dtype=float), stability, epsilon)


def _subset_eta(ops: list, subset: frozenset, target: float, eta_max: float) -> float | None:
    """Smallest common eta on ``subset`` that makes every block of ``ops`` stable (None: none <= eta_max)."""
    worst = 0.0
    for op in ops:
        mask = np.array([int(c) in subset for c in op.cluster_of])
        if not mask.any():
            if float(np.linalg.eigvalsh(op.coupling)[-1]) >= -target:
                return None
            continue
        eta = _block_threshold(op.coupling, mask, target)
        if eta is None or eta > eta_max:
            return None
        worst = max(worst, eta)
    return worst


def _group(network: Network, pattern: Pattern, g, stability: Stability, epsilon: float,
           eta_max: float, exact_limit: int) -> GroupDesign | None:
    """The design of one cluster-level group, or None when it is stable without control."""
    clusters = tuple(int(c) for c in g.clusters)
    if _stable_alone(g.eigenvalues, stability, epsilon):  # extreme eigenvalues suffice (engine.modes)
        return None
    sigma_c = stability.sigma_c
    if sigma_c is None:
        return GroupDesign(clusters, None, None, False, "none",
                           "unstable without control, and pinning thresholds are computed for a threshold MSF "
                           "(a single stable half-line sigma > sigma_c)")
    target = sigma_c / epsilon
    top = float(np.max(g.eigenvalues))
    if len(clusters) == 1 or not g.complete:
        # Every cluster pinned: all modes shift by -eta (eq. 29). For one cluster that is the only option.
        eta = max(0.0, target + top)
        exact = len(clusters) == 1
        why = None if exact else (f"the group of clusters {list(clusters)} is too large to diagonalise "
                                  "(engine.modes.DENSE_BLOCK_LIMIT): every cluster of it is pinned (eq. 29 on "
                                  "its extreme eigenvalue), an upper bound")
        if eta > eta_max:
            return GroupDesign(clusters, None, None, exact, "every cluster",
                               f"needs eta = {eta:.6g} with every cluster of {list(clusters)} pinned (eq. 29), "
                               f"above eta_max = {eta_max:g}")
        return GroupDesign(clusters, clusters, eta, exact, "enumeration" if exact else "every cluster", why)
    ops = list(block_operators(network, pattern, (g,)))
    # Pinning more clusters only lowers every block's spectrum (B - eta P decreases with P in the Loewner
    # order), so when every cluster of the group pinned does not suffice, no subset does.
    if _subset_eta(ops, frozenset(clusters), target, eta_max) is None:
        return GroupDesign(clusters, None, None, True, "enumeration" if len(clusters) <= exact_limit else "greedy",
                           f"even every cluster of {list(clusters)} pinned needs eta above eta_max = {eta_max:g}")
    if len(clusters) <= exact_limit:
        for size in range(1, len(clusters) + 1):
            best = None
            for subset in combinations(clusters, size):
                eta = _subset_eta(ops, frozenset(subset), target, eta_max)
                if eta is not None and (best is None or eta < best[1]):
                    best = (subset, eta)
            if best is not None:
                return GroupDesign(clusters, tuple(best[0]), best[1], True, "enumeration")
        return GroupDesign(clusters, None, None, True, "enumeration",
                           f"no set of clusters {list(clusters)} makes their blocks stable with eta <= "
                           f"eta_max = {eta_max:g}")
    chosen = set(clusters)
    eta = _subset_eta(ops, frozenset(chosen), target, eta_max)
    improved = True
    while improved:
        improved = False
        trials = [(e, c) for c in sorted(chosen)
                  if (e := _subset_eta(ops, frozenset(chosen - {c}), target, eta_max)) is not None]
        if trials:
            e, c = min(trials)
            chosen.discard(c)
            eta, improved = e, True
    return GroupDesign(clusters, tuple(sorted(chosen)), eta, False, "greedy",
                       f"a group of {len(clusters)} intertwined clusters, more than EXACT_GROUP_CLUSTERS = "
                       f"{exact_limit}: searched greedily (no cluster can be dropped), an upper bound")


def minimal_pinning(network: Network, pattern: Pattern, stability: Stability, epsilon: float, eta_max: float,
                    *, modes: Modes | None = None, max_work: float | None = None,
                    exact_limit: int = EXACT_GROUP_CLUSTERS) -> PinningDesign:
    """The fewest clusters to pin, each with its eta <= ``eta_max``, that make ``pattern`` stable at coupling
    ``epsilon`` by the partial-control prediction (module docstring: exact per group, hence overall, unless
    a group is searched greedily or is too large to diagonalise). Raises InvalidInput on ``pattern`` when
    ``max_work`` is given and :func:`engine.cost.design_work` exceeds it, on ``epsilon`` / ``eta_max`` when
    they are not finite positive numbers.

    Parameters
    ----------
    network, pattern : the network and the admissible pattern (``engine.patterns``).
    stability : Stability
        The MSF's stable region (eq. 10); thresholds need ``Stability.threshold(sigma_c)``.
    epsilon : float
        The coupling strength of eq. (1), > 0.
    eta_max : float
        The largest pinning strength allowed, > 0.
    modes : Modes, optional
        ``engine.modes.mode_spectra(network, pattern)``, when already computed (an analysis has it).
    max_work : float, optional
        Refuse, with an InvalidInput on ``pattern``, a search whose :func:`design_work` exceeds it.
    exact_limit : int
        Groups of more clusters than this are searched greedily (an upper bound); default
        :data:`EXACT_GROUP_CLUSTERS`.
    """
    epsilon = check.positive("epsilon", epsilon)
    eta_max = check.positive("eta_max", eta_max)
    modes = modes or mode_spectra(network, pattern)
    if max_work is not None:
        work = design_work(modes.transverse_blocks)
        if work > max_work:
            raise InvalidInput("pattern", f"the search for the fewest controllers costs {work:.3g} units of "
                                          f"eigen-solve work (groups of intertwined clusters x their subsets), "
                                          f"above the limit of {max_work:.3g}")
    stability.check_epsilon(epsilon)
    reasons: dict[str, str] = {}
    groups = [d for g in modes.transverse_blocks
              if (d := _group(network, pattern, g, stability, epsilon, eta_max, exact_limit)) is not None]
    sigma_c = stability.sigma_c
    every = None
    if sigma_c is None:
        reasons["every_cluster_eta"] = "computed for a threshold MSF"
    elif modes.transverse_blocks:
        every = max(0.0, sigma_c / epsilon + max(float(np.max(g.eigenvalues)) for g in modes.transverse_blocks))
        if every > eta_max:
            reasons["every_cluster_eta"] = f"eq. (12) gives {every:.6g} with every cluster pinned, above eta_max"
    else:
        every = 0.0
    exact = all(d.exact for d in groups)
    failed = [d for d in groups if d.pinned is None]
    if failed:
        d = failed[0]
        reasons["pinned"] = f"group of clusters {list(d.clusters)}: {d.reason}" + (
            f" (and {len(failed) - 1} more group(s))" if len(failed) > 1 else "")
        pinned = etas = eta = None
        lower = None
    else:
        pairs = sorted((c, d.eta) for d in groups for c in d.pinned)
        pinned = tuple(c for c, _ in pairs)
        etas = tuple(float(e) for _, e in pairs)
        eta = max(etas, default=0.0)
        # A greedy group still needs at least one controller: each of its unstable blocks needs a pinned cluster.
        lower = None if exact else sum(len(d.pinned) if d.exact else 1 for d in groups)
        if not exact:
            reasons["exact"] = "; ".join(f"clusters {list(d.clusters)}: {d.reason}" for d in groups if not d.exact)
        if not pinned:
            reasons["eta"] = "the pattern is stable without control: no cluster needs pinning"
    nodes = None if pinned is None else int(sum(int(pattern.sizes[c]) for c in pinned))
    return PinningDesign(pinned, etas, eta, exact, lower, tuple(groups), len(modes.transverse_blocks),
                         pattern.num_clusters, None if every is not None and every > eta_max else every, nodes,
                         float(epsilon), float(eta_max), reasons)
