"""Time per element of the vectorisable math against ``math.*`` in a loop.

The loop is the lane loop of the SIMD batches, ``for j in range(L):
out[j] = f(x[j])``, compiled with ``error_model="numpy"`` and no fastmath
(as the engine does, the vmath functions jitted with the engine's
``JIT_OPTIONS``).  Each figure is the median over ``--repeats`` timings of
``--calls`` calls on ``--lanes`` elements (warm, compile not timed); the
arguments are spread over a typical range: tanh on [-3, 3], exp on
[-20, 20], sin and cos on [-1e3, 1e3].

Run: ``python benchmarks/vmath_speed.py [--lanes 4096] [--calls 200]
[--repeats 15]``.  Prints ns per element and the ratio math / vmath; then
vmath's tanh against its previous form (``previous_vtanh``, the baseline
kept here), in the same loop on the same arguments, with both forms'
largest relative error against ``np.tanh`` there.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numba
import numpy as np

from smtrack_blocks.compiled.mathlib import vmath
from smtrack_blocks.compiled.runtime.jitting import JIT_OPTIONS
from smtrack_blocks.compiled.mathlib.vmath import (_E2, _E3, _E4, _E5, _E6, _E7,
                                           _E8, _E9, _E10, _E11, _E12, _E13,
                                           _LN2_HI, _LN2_LO, _LOG2E, _ROUND,
                                           _TANH_CLAMP)

CASES = [("tanh", vmath.vtanh, math.tanh, 3.0),
         ("exp", vmath.vexp, math.exp, 20.0),
         ("sin", vmath.vsin, math.sin, 1e3),
         ("cos", vmath.vcos, math.cos, 1e3)]


# Lambert's [7/8] Padé approximant of tanh(x)/x, in x**2
_PADE_P = (2.0 / 15.0, 2.0 / 585.0, 4.0 / 225225.0)
_PADE_Q = (7.0 / 15.0, 1.0 / 39.0, 2.0 / 6435.0, 1.0 / 2027025.0)


def previous_vtanh(x):
    """vmath's tanh before its ``m / (m + 2)`` form and its ``fma``: the
    Padé approximant for ``|x| < 0.625``, else ``(e - 1) / (e + 1)`` with
    ``e = e**(2|x|)`` from the same reduction and polynomial, every
    multiply-add rounded twice; as selects, so every lane computes both
    (relative error 4.7e-16 against ``np.tanh``)."""
    p1, p2, p3 = _PADE_P
    q1, q2, q3, q4 = _PADE_Q
    ax = abs(x)
    z = x * x
    num_small = x * (1.0 + z * (p1 + z * (p2 + z * p3)))
    den_small = 1.0 + z * (q1 + z * (q2 + z * (q3 + z * q4)))
    u = 2.0 * (_TANH_CLAMP if ax > _TANH_CLAMP else ax)
    km = u * _LOG2E + _ROUND
    k = km - _ROUND
    r = (u - k * _LN2_HI) - k * _LN2_LO
    r2 = r * r
    r4 = r2 * r2
    e = 1.0 + (r + (r2 * (_E2 + r * _E3) + (
        r4 * ((_E4 + r * _E5) + r2 * (_E6 + r * _E7))
        + (r4 * r4) * ((_E8 + r * _E9) + r2 * (_E10 + r * _E11)
                       + r4 * (_E12 + r * _E13)))))
    e = e * np.int64(((np.float64(km).view(np.int64) + 1023) & 2047)
                     << 52).view(np.float64)
    small = ax < 0.625
    num = num_small if small else e - 1.0
    den = den_small if small else e + 1.0
    return math.copysign(num / den, x)


def largest_error(run, x) -> float:
    """Largest relative error of ``run``'s values against ``np.tanh``."""
    out = np.empty_like(x)
    run(x, out, 1)
    ref = np.tanh(x)
    return float(np.max(np.abs(out - ref) / np.abs(ref)))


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
    x = rng.uniform(-3.0, 3.0, args.lanes)
    x[x == 0.0] = 1.0                                # relative errors
    forms = {"vmath": vmath.vtanh, "previous": previous_vtanh}
    loops = {label: lane_loop(numba.njit(**JIT_OPTIONS)(func))
             for label, func in forms.items()}
    # interleaved, so that a drift of the machine's speed hits both
    times = {label: [] for label in loops}
    for _ in range(args.repeats):
        for label, run in loops.items():
            times[label].append(ns_per_element(run, x, args.calls, 1))
    ns = {label: statistics.median(t) for label, t in times.items()}
    print(f"tanh forms on [-3, 3], medians of {args.repeats} interleaved:")
    for label, run in loops.items():
        print(f"{label:>9}: {ns[label]:7.3f} ns, largest relative error "
              f"{largest_error(run, x):.1e}")
    print(f"previous / vmath: {ns['previous'] / ns['vmath']:.2f}x")


if __name__ == "__main__":
    main()
