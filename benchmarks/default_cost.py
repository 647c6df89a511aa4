"""Where the converged default's cost goes, against one RK4 1 ms run, in
one run (the Fig. 3 loop, 60 s, outputs every 1 ms).

Each line is a median over ``--repeats`` interleaved rounds, as a ratio to
``CompiledSystem.run`` at RK4 1 ms (the python-control engine's method, its
outputs free from its first stages):

* the default (RK45, rtol 1e-7, located switches) on the 1 ms output grid,
  and on a 10 ms grid (the same steps, a tenth of the output samples: the
  difference is what sampling the outputs costs), with the C library's
  share of the first (the loop; the rest is the Python around it);
* the companion run (rtol 1e-6) alone;
* ``sb.simulate`` at its defaults, which adds the companion for the error
  estimate.

``--record`` writes ``benchmarks/results/default_cost.json``.

    python benchmarks/default_cost.py [--repeats R] [--record]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import smtrack_blocks as sb
from smtrack_blocks.compiled import compile as compile_system
from smtrack_blocks.compiled.integrators import c_library
from smtrack_blocks.paper import scenarios


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("--record", action="store_true")
    args = parser.parse_args(argv)
    scenario = scenarios.get("fig3")
    system = scenario.system()
    x0 = scenario.initial_state(system)
    fine = np.arange(0.0, 60.0 + 1e-9, 1e-3)
    coarse = np.arange(0.0, 60.0 + 1e-9, 1e-2)
    compiled = compile_system(system)

    # the C library's share: its integrate() timed inside the run
    library = {"seconds": 0.0}
    original = c_library.integrate

    def timed_integrate(*a, **k):
        start = time.perf_counter()
        try:
            return original(*a, **k)
        finally:
            library["seconds"] = time.perf_counter() - start

    cases = {
        "rk4_1ms": lambda: compiled.run(fine, x0, method="rk4", dt=1e-3),
        "default_1ms_outputs": lambda: compiled.run(fine, x0),
        "default_10ms_outputs": lambda: compiled.run(coarse, x0),
        "companion_1ms_outputs": lambda: compiled.run(fine, x0, rtol=1e-6,
                                                      atol=1e-8),
        "simulate_with_estimate": lambda: sb.simulate(system, fine,
                                                      initial_state=x0),
    }
    for call in cases.values():
        call()                                        # warm-up
    times = {name: [] for name in cases}
    loop_share = []
    c_library.integrate = timed_integrate
    try:
        for _ in range(args.repeats):
            for name, call in cases.items():
                start = time.perf_counter()
                call()
                elapsed = time.perf_counter() - start
                times[name].append(elapsed)
                if name == "default_1ms_outputs":
                    loop_share.append(library["seconds"] / elapsed)
    finally:
        c_library.integrate = original
    medians = {name: statistics.median(v) for name, v in times.items()}
    base = medians["rk4_1ms"]
    figures = {name: {"ms": 1e3 * value, "ratio_to_rk4_1ms": value / base}
               for name, value in medians.items()}
    run = compiled.run(fine, x0)
    figures["default_run"] = {
        "steps": run.switching.steps, "rejected": run.switching.rejected,
        "switch_events": run.switching.nevents,
        "output_sampling_share": 1.0 - medians["default_10ms_outputs"]
        / medians["default_1ms_outputs"],
        "c_library_share": statistics.median(loop_share)}
    for name, value in figures.items():
        print(name, value)
    if args.record:
        from _results import record

        print(record("default_cost", figures, argv))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
