"""Per-node parameters in the dynamics: the parameter rows of the network's nodes and of its controllers.

Eq. (1) with node attributes reads ``dx_i/dt = F(x_i; p_i) + eps sum_j w_ij H(x_j)``: node ``i`` has its own
parameter vector ``p_i``, the model's defaults with every parameter named in ``network.node_params``
replaced by node ``i``'s value (a grid's injection ``P_i`` in the swing equation). A cluster-synchronous
state needs every node of a cluster to have the same ``p_i`` (otherwise the nodes do not have the same
synchronous solution), which the symmetry search and the patterns guarantee (:attr:`Network.colours`):
so cluster ``l`` has one parameter vector ``p_l``, and its controller of eq. (2), ``ds_l/dt = F(s_l; p_l)``,
takes it, as do the quotient and perturbation rows of :mod:`engine.trajectory`.

The master stability function (eq. 10) assumes every node has the same F: where clusters differ in their
parameters, the linear predictions of eqs. (12)-(13) do not apply (:func:`uniform_reason`).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from engine.errors import InvalidInput

__all__ = ["check_node_params", "node_parameter_rows", "cluster_parameter_rows", "parameter_rows",
           "uniform_reason", "without_msf_predictions", "MSF_FIELDS"]

#: The fields of a result that come from the MSF (eqs. 10, 12, 13, 29): null where the nodes differ.
MSF_FIELDS = ("epsilon_window", "eta_induce", "eta_control", "eta_induce_intervals", "eta_control_intervals")


def check_node_params(network, model) -> None:
    """Raise InvalidInput ``network.node_params.<name>`` for a name that is not a parameter of ``model``."""
    for name in network.node_params or {}:
        if name not in model.param_names:
            known = ", ".join(model.param_names) or "none"
            raise InvalidInput(f"{network.attributes_field}.node_params.{name}",
                               f"is not a parameter of the model {model.name!r} (its parameters: {known}); "
                               "node_params override model parameters of the same name")


def node_parameter_rows(network, model) -> np.ndarray:
    """``float64[N, len(model.param_names)]``: each node's parameter vector ``p_i`` (module docstring)."""
    check_node_params(network, model)
    n = network.num_nodes
    rows = np.repeat(np.array(model.param_values, dtype=np.float64)[None, :], n, axis=0)
    for name, values in (network.node_params or {}).items():
        rows[:, model.param_names.index(name)] = values
    return rows


def cluster_parameter_rows(network, pattern, model) -> np.ndarray:
    """``float64[M, len(model.param_names)]``: cluster ``l``'s parameter vector ``p_l``, that of its nodes
    (the patterns never mix nodes of different parameters; the first member's is taken)."""
    rows = node_parameter_rows(network, model)
    first = np.fromiter((c[0] for c in pattern.clusters), dtype=np.int64, count=pattern.num_clusters)
    return rows[first]


def parameter_rows(network, pattern, model, *, controllers: bool) -> np.ndarray:
    """The rows of the enlarged system of eq. (2): the N nodes' vectors, then (``controllers``) one per
    cluster's controller, its cluster's."""
    rows = node_parameter_rows(network, model)
    if not controllers:
        return rows
    first = np.fromiter((c[0] for c in pattern.clusters), dtype=np.int64, count=pattern.num_clusters)
    return np.concatenate([rows, rows[first]])


def uniform_reason(network, pattern=None) -> str | None:
    """None when every node has the same parameters (the MSF of eq. 10 describes every cluster); otherwise
    why the MSF-based predictions (eqs. 12-13) are null. ``pattern`` is unused today: any difference between
    nodes' parameters changes the synchronous solutions, whichever clusters they are in."""
    if not network.node_params:
        return None
    differ = [name for name, values in sorted(network.node_params.items()) if values.size and values.min() != values.max()]
    if not differ:
        return None
    return (f"the nodes differ in the parameter{'s' if len(differ) > 1 else ''} {', '.join(differ)} "
            "(network.node_params): the master stability function (eq. 10) assumes identical nodes, so eqs. (12)-(13) "
            "do not apply; the trajectory thresholds (POST /v1/thresholds) are the prediction")


def without_msf_predictions(result, reason: str | None):
    """``result`` (a dataclass with some of :data:`MSF_FIELDS`, ``block_thresholds``, ``cluster_thresholds``
    and ``reasons``: ``PatternThresholds``, a catalogue entry, a linear prediction) with every MSF-based
    number null and ``reason`` as its reason; ``result`` itself when ``reason`` is None. Spectra and
    structural quantities (``lambda_min``, ``lambda_s2``, ``structurally_stable``) are the network's and stay."""
    if reason is None:
        return result
    names = {f.name for f in dataclasses.fields(result)}
    reasons = dict(getattr(result, "reasons", {}) or {})
    changes = {}
    for name in MSF_FIELDS:
        if name in names:
            changes[name] = None
            reasons[name] = reason
    for name in ("block_thresholds", "cluster_thresholds"):
        if name in names:
            entries = tuple(getattr(result, name) or ())
            changes[name] = tuple(dataclasses.replace(e, eta=None) for e in entries)
            reasons.pop(name, None)
            reasons.update({f"{name}[{k}]": reason for k in range(len(entries))})
            if not entries:
                reasons[name] = reason
    if "reasons" in names:
        changes["reasons"] = reasons
    return dataclasses.replace(result, **changes)
