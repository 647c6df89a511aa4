"""What the engine's math costs the scalar kernels: vmath against libm.

Every kernel the engine compiles calls vmath's ``tanh``/``exp``/``sin``/
``cos`` (:mod:`smtrack_blocks.compiled.mathlib.kernel_math`), so that lane rows
and single runs agree bit for bit.  This compiles the Fig. 3 loop twice
in one process, once as the engine does and once with libm's functions
left in the scalar kernels (the engine before ``kernel_math``: its
globals swap undone for this benchmark only, with its own cache key),
and times, interleaved, medians of ``--repeats``:

* a single ``sb.simulate`` of 60 s at the default accuracy (adaptive
  RK45, located switches) and at RK4 1 ms;
* ``simulate_batch(..., lanes=False)`` of ``--runs`` runs over the mass
  (one run per thread) at both.

Also printed: the largest relative difference between the two variants'
figures, and in how many rows (vmath and libm differ by an ulp at a few
arguments in a thousand, so a run may meet none).

    python benchmarks/kernel_math_cost.py --repeats 5
"""

from __future__ import annotations

import argparse
import contextlib
import statistics
import time
import warnings

import numpy as np

import smtrack_blocks as sb
from smtrack_blocks.compiled.runtime import (kernel_cache as cache,
                                             jitting as jitting)
from smtrack_blocks.compiled import engine
from smtrack_blocks.compiled.mathlib import kernel_math


@contextlib.contextmanager
def _libm():
    """Compile with the functions' own globals (libm's math) under a
    cache key of their own, reusing none of this process's kernels (an
    equal diagram reuses them, engine._STRUCTURES, and a scenario's loop
    is one object, whose kernels engine._COMPILED keeps)."""
    saved = kernel_math.kernel_globals, cache.math_fingerprint
    kernel_math.kernel_globals = lambda namespace, lanes: dict(namespace)
    cache.math_fingerprint = lambda: "libm"
    _forget()
    try:
        yield
    finally:
        kernel_math.kernel_globals, cache.math_fingerprint = saved
        _forget()


def _forget():
    for table in (jitting._CACHE, engine._STRUCTURES, engine._COMPILED):
        table.clear()


def _cases(fig3, runs):
    """name -> (function of a CompiledSystem and an initial state, runs)."""
    rows = [{**fig3.params, "mass": m} for m in np.linspace(0.5, 1.5, runs)]
    default = dict(error_estimate=False, progress=False)
    rk4 = dict(default, method="rk4", dt=1e-3)

    def single(settings):
        def run(compiled, x0):
            return compiled.run(60.0, x0, params=fig3.params,
                                method=settings.get("method"),
                                dt=settings.get("dt"))
        return run

    def batch(settings):
        def run(compiled, x0):
            return sb.simulate_batch(compiled, rows, x0, horizon=60.0,
                                     lanes=False, **settings)
        return run

    return {"single run, default accuracy": (single(default), 1),
            "single run, RK4 1 ms": (single(rk4), 1),
            f"batch of {runs}, default accuracy": (batch(default), runs),
            f"batch of {runs}, RK4 1 ms": (batch(rk4), runs)}


def _figures(result):
    if hasattr(result, "columns"):
        return result[list(sb.metrics.FIGURE_NAMES)].to_numpy(float)
    figures = sb.metrics.summary(result, window=20.0, warn=False)
    return np.array([[figures[name] for name in sb.metrics.FIGURE_NAMES]])


def _gap(a, b) -> str:
    """Largest relative difference, and in how many rows."""
    same = (a == b) | (np.isnan(a) & np.isnan(b))
    with np.errstate(invalid="ignore", divide="ignore"):
        gap = float(np.nanmax(np.where(same, 0.0, np.abs(a - b) / abs(b))))
    return f"{gap:.1e} ({int((~same.all(axis=1)).sum())} of {len(a)} rows)"


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--runs", type=int, default=64)
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    fig3 = sb.scenarios.get("fig3")
    cases = _cases(fig3, args.runs)
    variants = {}
    for label, context in (("vmath (the engine)", contextlib.nullcontext),
                           ("libm", _libm)):
        with context():
            # the CompiledSystem itself from here on: looking the loop up
            # again would find whichever variant the process kept
            compiled = sb.compile(fig3.system())
            x0 = fig3.initial_state(compiled.system)
            start = time.perf_counter()
            outputs = {name: run(compiled, x0) for name, (run, _) in
                       cases.items()}         # compiles every kernel
            print(f"{label}: compiled and ran once in "
                  f"{time.perf_counter() - start:.1f} s")
        variants[label] = (compiled, x0, outputs)
    times = {(v, name): [] for v in variants for name in cases}
    for _ in range(args.repeats):
        for name, (run, _) in cases.items():
            for label, (compiled, x0, _) in variants.items():
                start = time.perf_counter()
                run(compiled, x0)
                times[label, name].append(time.perf_counter() - start)
    (engine, (_, _, ours)), (base, (_, _, theirs)) = variants.items()
    print(f"\nFig. 3, 60 s, medians of {args.repeats} interleaved repeats")
    for name, (_, runs) in cases.items():
        a = statistics.median(times[engine, name])
        b = statistics.median(times[base, name])
        print(f"  {name:>32}: {engine} {runs / a:8.2f} runs/s, {base} "
              f"{runs / b:8.2f} runs/s: {b / a:.3f}x; figures differ by "
              f"{_gap(_figures(ours[name]), _figures(theirs[name]))}")


if __name__ == "__main__":
    main()
