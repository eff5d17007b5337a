"""How every output names clusters and nodes: the CLI's tables, the CSV headers of the service's exports and
the plots' legends all go through these functions, so they agree.

- By default an output covers the *non-trivial* clusters (more than one node): a single-node cluster has no
  transverse mode, no cluster error (always 0) and nothing to control, and real grids have thousands of
  them (pandapower's case2869pegase: 2304 of 2534 clusters). They are summarised in one line,
  :func:`single_node_line`. Each output has a switch for everything (``--all-clusters``, ``?all=true``,
  ``all_clusters=True``).
- A node is shown by its 0-based id, with its label beside it when the network has labels
  (``network.labels``: pandapower bus names, GraphML ids): ``17 "Bus 18"``.
"""
from __future__ import annotations

from typing import Any, Sequence

__all__ = ["shown_clusters", "single_node_line", "node_text", "members_text", "network_labels"]


def shown_clusters(clusters: Sequence[Sequence[int]] | None, width: int, all_clusters: bool = False) -> list[int]:
    """Indices of the clusters an output shows: every one of ``width`` when ``all_clusters`` or when the
    clusters are unknown, else those with more than one node."""
    if all_clusters or clusters is None:
        return list(range(width))
    return [k for k, c in enumerate(clusters) if len(c) > 1 and k < width]


def single_node_line(clusters: Sequence[Sequence[int]] | None, shown: Sequence[int], hint: str = "") -> str | None:
    """The one line that stands for the clusters left out ("not shown: 2304 single-node clusters ..."), or None
    when nothing is left out. ``hint`` names the switch that shows them."""
    if clusters is None:
        return None
    left = len(clusters) - len(shown)
    if left <= 0:
        return None
    what = "single-node cluster" + ("s" if left != 1 else "")
    return f"not shown: {left} {what} (one node each: nothing to synchronize)" + (f"; {hint}" if hint else "")


def network_labels(network: Any) -> list[str] | None:
    """``labels`` of a wire network (dict or model), or None."""
    if network is None:
        return None
    labels = network.get("labels") if isinstance(network, dict) else getattr(network, "labels", None)
    return list(labels) if labels else None


def node_text(i: int, labels: Sequence[str] | None = None, base: int = 0) -> str:
    """Node ``i`` (0-based) as printed: its id from ``base``, and its label beside it when there is one
    that says more than the id."""
    ident = str(i + base)
    if labels is None or i >= len(labels) or labels[i] in ("", ident):
        return ident
    return f'{ident} "{labels[i]}"'


def members_text(nodes: Sequence[int], labels: Sequence[str] | None = None, base: int = 0, shown: int = 3) -> str:
    """A cluster's nodes, the first ``shown`` of them in full, then how many more."""
    head = ", ".join(node_text(i, labels, base) for i in list(nodes)[:shown])
    more = len(nodes) - shown
    return "{" + head + (f", +{more} more" if more > 0 else "") + "}"
