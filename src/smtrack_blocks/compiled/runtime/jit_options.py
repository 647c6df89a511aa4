"""The numba options every kernel of the engine is compiled with."""

__all__ = ["JIT_OPTIONS", "LANE_JIT_OPTIONS"]

# Options of every block dispatcher; part of the kernel cache key.
# forceinline: LLVM inlines the block kernels into the fused kernel, so the
# views passed to them cost nothing, and numba types each kernel once, not
# once per call site (numba's own inlining, inline="always", retyped every
# site: the 8-pursuer enclosing loop compiled in 33-41 s against 12 s).
# error_model="numpy": x / 0.0 gives inf/nan as numpy scalars do on the
# python-control path, instead of raising ZeroDivisionError.
JIT_OPTIONS = {"error_model": "numpy", "forceinline": True}
# Lane code (lanes=True): inlined by LLVM instead (forceinline), which
# vectorises it as well and compiles each helper once, not once per call
# site: numba's own inlining of the fused lane body's ~20 helper calls cost
# most of its compile time.
LANE_JIT_OPTIONS = {"error_model": "numpy", "forceinline": True}
