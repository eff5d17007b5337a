"""Compiled kernels: the tangent-space integration of eq. (10) and the network of eqs. (3)-(4).

For each (node model structure, coupling Gamma) pair one Python source file of numba functions is
generated, written into a cache directory and imported. Three modules, one idea each:

- :mod:`engine.kernels.codegen`: the text of a kernel file (literal driver templates, per-model point
  functions from the validated expression trees, Runge-Kutta stages from a tableau);
- :mod:`engine.kernels.cache`: the files on disk and the modules in memory (LRU-bounded), the cache key,
  the killable compile process and the warm-up of the built-in models;
- :mod:`engine.kernels.runtime`: how the network kernel is called (:func:`run_network` with the named
  tuples :class:`System`, :class:`Lanes`, :class:`Measurement`) and the compiled helpers every kernel
  links (error sums, finiteness check, the noise generator's seed).

This package re-exports what the rest of the engine and the service use.
"""

from engine.kernels.cache import (
    PARTS,
    CompileCancelled,
    CompileFailed,
    CompileTimeout,
    builtin_couplings,
    configure,
    kernel_dir,
    kernel_key,
    load,
    prepare,
    warm,
    warm_builtins,
)
from engine.kernels.codegen import MAX_SOURCE_CHARS, RK4, Tableau, check_source_size, generate_source
from engine.kernels.runtime import (
    Lanes,
    Measurement,
    System,
    accumulate_errors,
    finite_lane0,
    lanes,
    run_network,
    seed_rng,
    unmeasured,
)

__all__ = [
    "PARTS", "CompileCancelled", "CompileFailed", "CompileTimeout", "builtin_couplings", "configure", "kernel_dir",
    "kernel_key", "load", "prepare", "warm", "warm_builtins", "MAX_SOURCE_CHARS", "RK4", "Tableau",
    "check_source_size", "generate_source", "Lanes", "Measurement", "System", "accumulate_errors", "finite_lane0",
    "lanes", "run_network", "seed_rng", "unmeasured",
]
