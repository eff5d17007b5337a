"""syncpin engine: controlling synchronous patterns in networks of coupled oscillators.

Pure computation over numpy/scipy arrays (no I/O). The method of Lin, Fan, Wang, Ying & Wang,
"Controlling synchronous patterns in complex networks". Docstrings cite the paper's equations, and its
"erratum N" as numbered in docs/paper-notes.md (with the paper's reference numbers):

>>> import engine
>>> net = engine.network_from_edges(6, [[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 0],
...                                     [0, 3, 0.8], [1, 5], [2, 4]])
>>> engine.analyze(net, stability=engine.Stability.threshold(8.3), epsilon=1.0).eta_control
8.3

Modules: ``network`` (input, validation, Laplacian), ``symmetry`` (automorphisms), ``factors`` (the
geometric decomposition of Aut), ``kinds`` (clusters and factors by kind: twins, hanging trees, other), ``catalogue`` (each factor's patterns, ranked by cost), ``patterns``
(clusters), ``control`` (control network, eq. 2; partial control), ``modes`` (B, D and their cluster-level blocks), ``blocks`` (the
finest transverse blocks), ``laplacian`` (Laplacian solves and
the eigenvalues of D nearest 0 for large patterns), ``thresholds`` (eqs. 12, 13, 29),
``analysis`` (all of it in one call), ``models``, ``expressions``, ``kernels``, ``msf`` and ``simulate``
(node dynamics, master stability function, verification simulations), ``trajectory`` (thresholds along the
pinned quotient trajectory) and ``verification`` (a sweep's measured thresholds beside the predicted ones).
"""
from engine.analysis import Analysis, BlockThreshold, ClusterThreshold, analyze
from engine.control import control_matrix
from engine.errors import InvalidInput
from engine.modes import Modes, TransverseBlock, mode_spectra
from engine.network import Network, network_from_adjacency, network_from_edges, read_edge_list
from engine.patterns import (Pattern, check_admissible, equitable_pattern, factors_pattern, given_pattern,
                             orbit_pattern, subgroup_pattern)
from engine.factors import Factor, geometric_factors
from engine.catalogue import pattern_catalogue
from engine.symmetry import Symmetry, automorphisms
from engine.thresholds import Stability
from engine.models import NodeModel, builtin_models, custom_model, get_model
from engine.msf import MSFResult, ModelDiverged, master_stability
from engine.simulate import (Cancelled, MeasuredThresholds, SimulationResult, SweepResult, measured_thresholds,
                             simulate, sweep)
from engine.verification import Experiment, VerificationReport, linear_prediction, predict, verify_sweep

__all__ = [
    "Cancelled", "MSFResult", "MeasuredThresholds", "ModelDiverged", "NodeModel", "SimulationResult",
    "SweepResult", "builtin_models", "custom_model", "get_model", "master_stability", "measured_thresholds",
    "simulate", "sweep", "Experiment", "VerificationReport", "linear_prediction", "predict", "verify_sweep",
    "Analysis", "BlockThreshold", "ClusterThreshold", "InvalidInput", "Modes", "Network", "Pattern", "Stability", "Symmetry",
    "TransverseBlock", "analyze", "automorphisms", "check_admissible", "control_matrix", "equitable_pattern",
    "given_pattern", "mode_spectra", "network_from_adjacency", "network_from_edges", "orbit_pattern",
    "read_edge_list", "subgroup_pattern", "Factor", "geometric_factors", "pattern_catalogue", "factors_pattern",
]
