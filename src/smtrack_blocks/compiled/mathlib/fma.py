"""``fma(a, b, c)``: ``a * b + c`` rounded once, for :mod:`.vmath`.

numba compiles without floating-point contraction (the engine keeps
IEEE evaluation in program order, see :mod:`.vmath`), so ``a * b + c`` is
a multiplication and an addition, each rounded.  vmath's polynomials are
chains of such pairs; written with :func:`fma` they are one fused
instruction each (``llvm.fma``, ``vfmadd`` on x86 with FMA), half the
arithmetic of the chain and one rounding less per step.

The result is defined to the bit (the exact ``a * b + c``, rounded once),
so scalar and vector code, and every kernel that calls vmath, get the
same bits.  On a CPU without FMA instructions ``llvm.fma`` would become a
call into libm, which keeps loops scalar; there, and when numba compiles
for a named CPU or feature list without ``+fma``
(``NUMBA_CPU_NAME``/``NUMBA_CPU_FEATURES``), :func:`fma` is ``a * b + c``
rounded twice instead.  :data:`FUSED` says which; it is part of every
kernel's cache key (:func:`.kernel_math.math_fingerprint`).

Called from Python, :func:`fma` compiles like any numba function.
"""

from __future__ import annotations

from numba import njit, types
from numba.core import config
from numba.extending import intrinsic

__all__ = ["FUSED", "fma"]


def _target_has_fma() -> bool:
    """Whether the CPU numba compiles for has FMA instructions."""
    features = config.CPU_FEATURES
    if features is None:
        if config.CPU_NAME not in (None, "host"):
            return False            # a named CPU: its features are not known
        import llvmlite.binding as llvm

        features = llvm.get_host_cpu_features().flatten()
    return "+fma" in features.split(",")


FUSED = _target_has_fma()


@intrinsic
def _fused(typingctx, a, b, c):
    signature = types.float64(types.float64, types.float64, types.float64)

    def fused_source(context, builder, sig, args):
        return builder.fma(*args)

    return signature, fused_source


if FUSED:
    @njit(error_model="numpy", inline="always")
    def fma(a, b, c):
        """``a * b + c`` rounded once (``llvm.fma``)."""
        return _fused(float(a), float(b), float(c))
else:
    @njit(error_model="numpy", inline="always")
    def fma(a, b, c):
        """``a * b + c``, rounded twice: no FMA instructions here."""
        return a * b + c
