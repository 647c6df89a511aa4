"""Compiled engine: a diagram fused into one numba kernel (extra ``fast``).

:func:`compile` turns a ``ct.interconnect`` of this project's blocks and
python-control LTI systems into a :class:`CompiledSystem`;
:func:`simulate_compiled` is ``simulate(..., engine='compiled')``.  The
stages, each a sub-package: ``graph`` (the diagram's leaves, switches and
the fused kernel's source), ``integrators`` (the C library of the
adaptive methods and the fixed-step templates), ``lanes`` (runs as SIMD
lanes), ``mathlib`` (the kernels' transcendental functions),
``runtime`` (jitting, the kernel caches and the compile notice) and
``templates`` (the static numba code of the generated modules, as files).

The names are imported on first use; importing this package does not
import numba, compiling does.
"""

import lazy_loader as _lazy

from ..errors import AlgebraicLoopError, UnsupportedBlockError

__getattr__, __dir__, __all__ = _lazy.attach(__name__, submod_attrs={
    "engine": ["CompiledSystem", "compile", "simulate_compiled"],
})
__all__ = [*__all__, "AlgebraicLoopError", "UnsupportedBlockError"]
