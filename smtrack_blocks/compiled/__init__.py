"""Compiled engine: a diagram fused into one numba kernel (extra ``fast``).

:func:`compile` turns a ``ct.interconnect`` of this project's blocks and
python-control LTI systems into a :class:`CompiledSystem`;
:func:`simulate_compiled` is ``simulate(..., engine='compiled')``;
:func:`simulate_batch` runs many parameter sets or initial states in
parallel over the cores and returns the metrics per run.

Importing this package does not import numba; compiling does.
"""

from .batch import BatchTrajectories, simulate_batch
from .engine import CompiledSystem, compile, simulate_compiled
from .graph import AlgebraicLoopError, UnsupportedBlockError

__all__ = ["compile", "CompiledSystem", "simulate_compiled", "simulate_batch",
           "BatchTrajectories", "AlgebraicLoopError", "UnsupportedBlockError"]
