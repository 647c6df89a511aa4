"""Compiled engine: a diagram fused into one numba kernel (extra ``fast``).

:func:`compile` turns a ``ct.interconnect`` of this project's blocks and
python-control LTI systems into a :class:`CompiledSystem`;
:func:`simulate_compiled` is ``simulate(..., engine='compiled')``;
:func:`simulate_batch` runs many parameter sets or initial states in
parallel over the cores and returns the metrics per run.

The names are imported on first use; importing this package does not
import numba, compiling does.
"""

import lazy_loader as _lazy

__getattr__, __dir__, __all__ = _lazy.attach(__name__, submod_attrs={
    "batch": ["BatchTrajectories", "simulate_batch"],
    "engine": ["CompiledSystem", "compile", "simulate_compiled"],
    "graph": ["AlgebraicLoopError", "UnsupportedBlockError"],
})
