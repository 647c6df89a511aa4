"""Time per element of the vectorisable math against ``math.*`` in a loop.

The loop is the lane loop of the SIMD batches, ``for j in range(L):
out[j] = f(x[j])``, compiled with ``error_model="numpy"`` and no fastmath
(as the engine does, the vmath functions jitted with the engine's
``JIT_OPTIONS``).  Each figure is the median over ``--repeats`` timings of
``--calls`` calls on ``--lanes`` elements (warm, compile not timed); the
arguments are spread over a typical range: tanh on [-3, 3], exp on
[-20, 20], sin and cos on [-1e3, 1e3].

Run: ``python benchmarks/vmath_speed.py [--lanes 4096] [--calls 200]
[--repeats 15]``.  Prints ns per element and the ratio math / vmath.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numba
import numpy as np

from smtrack_blocks.compiled import vmath
from smtrack_blocks.compiled.jitlib import JIT_OPTIONS

CASES = [("tanh", vmath.vtanh, math.tanh, 3.0),
         ("exp", vmath.vexp, math.exp, 20.0),
         ("sin", vmath.vsin, math.sin, 1e3),
         ("cos", vmath.vcos, math.cos, 1e3)]


def lane_loop(func):
    """``out[j] = func(x[j])`` over the lanes, ``calls`` times."""
    @numba.njit(fastmath=False, error_model="numpy")
    def run(x, out, calls):
        for _ in range(calls):
            for j in range(x.shape[0]):
                out[j] = func(x[j])
    return run


def ns_per_element(run, x, calls: int, repeats: int) -> float:
    out = np.empty_like(x)
    run(x, out, 1)                                  # compile, warm up
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run(x, out, calls)
        times.append(time.perf_counter() - start)
    return statistics.median(times) / (calls * x.size) * 1e9


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--lanes", type=int, default=4096)
    parser.add_argument("--calls", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=15)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    print(f"{args.lanes} elements, {args.calls} calls per timing, median of "
          f"{args.repeats}; numba {numba.__version__}")
    print(f"{'function':>8} {'vmath ns':>9} {'math ns':>9} {'math/vmath':>11}")
    for name, vfunc, mfunc, span in CASES:
        x = rng.uniform(-span, span, args.lanes)
        fast = ns_per_element(lane_loop(numba.njit(**JIT_OPTIONS)(vfunc)),
                              x, args.calls, args.repeats)
        slow = ns_per_element(lane_loop(mfunc), x, args.calls, args.repeats)
        print(f"{name:>8} {fast:9.3f} {slow:9.3f} {slow / fast:11.2f}")


if __name__ == "__main__":
    main()
