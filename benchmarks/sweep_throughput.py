"""Runs per second of ``sweep`` (local, in-process) vs ``simulate_batch`` direct.

Both run the same parameter sets of the Fig. 3 loop (mass drawn in
[0.5, 1.5]); the ratio is the sweep's overhead: building overrides, chunking,
dask's synchronous scheduler, writing chunk CSVs when ``--out`` is given.
Medians of ``--repeat`` timings, after one warm-up (compilation).

Usage::

    python benchmarks/sweep_throughput.py                     # real engine
    python benchmarks/sweep_throughput.py --runs 512 --chunk-size 256 --out
    python benchmarks/sweep_throughput.py --runner formula    # machinery only
    python benchmarks/sweep_throughput.py --lanes off         # no lanes
    python benchmarks/sweep_throughput.py --method default    # adaptive

Both sides run RK4 at the scenario's step (``--method default``: the
engine's default, adaptive RK45 with located switches, output every
step), with error estimates.  The compiled runner's default (``--lanes
auto``) runs batches of 64 runs or more, hence the sweep's default
chunks (128 runs: two groups of 64 lanes), as SIMD lanes; ``on``/``off``
pass ``lanes=True``/``False`` through ``functools.partial``.
"""

from __future__ import annotations

import argparse
import functools
import shutil
import statistics
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

from smtrack_blocks.paper import scenarios
from smtrack_blocks.sweep import DEFAULT_CHUNK_SIZE, sweep
from smtrack_blocks.sweep.execute import default_runner
from smtrack_blocks.sweep.params import ParameterInfo
from smtrack_blocks.sweep.space import check_space, run_table
from smtrack_blocks.sweep.stand_in import formula_runner


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="fig3")
    parser.add_argument("--runs", type=int, default=256)
    parser.add_argument("--chunk-size", type=int, default=DEFAULT_CHUNK_SIZE)
    parser.add_argument("--horizon", type=float, default=None)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--out", action="store_true",
                        help="also write chunk CSVs (resumable mode)")
    parser.add_argument("--runner", choices=["compiled", "formula"],
                        default="compiled")
    parser.add_argument("--lanes", choices=["auto", "on", "off"],
                        default="auto",
                        help="the compiled runner's lanes (default: its own "
                             "choice, lanes=None)")
    parser.add_argument("--method", default="rk4",
                        help="'rk4' (default) or 'default': the engine's "
                             "default method")
    args = parser.parse_args(argv)

    runner = formula_runner if args.runner == "formula" else default_runner()
    if args.lanes != "auto" and args.runner == "compiled":
        runner = functools.partial(runner, lanes=args.lanes == "on")
    sc = scenarios.get(args.scenario)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Unused output")
        system = sc.build()
    horizon = sc.horizon if args.horizon is None else args.horizon
    window = min(sc.window, horizon / 2)
    samples = {"mass": (0.5, 1.5)}
    info = ParameterInfo(system, sc.params)
    table = run_table(*check_space(info, None, samples, args.runs, 0))
    params = [info.overrides(r, ["mass"]) for r in
              table[["mass"]].to_dict("records")]
    x0 = np.tile(sc.initial_state(system), (args.runs, 1))
    target = system
    method = None if args.method == "default" else args.method
    if args.runner == "compiled":
        from smtrack_blocks.compiled import compile as compile_system
        target = compile_system(system)

    def direct():
        runner(target, params=params, initial_states=x0, timepts=horizon,
               method=method, dt=sc.dt, window=window, delta=0.1,
               s_tol=1e-2)

    def via_sweep():
        folder = Path(tempfile.mkdtemp()) if args.out else None
        try:
            # the same method and step as direct()
            sweep(sc, samples=samples, runs=args.runs, seed=0,
                  horizon=horizon, window=window, chunk_size=args.chunk_size,
                  progress=False, runner=runner, method=method, dt=sc.dt,
                  out=None if folder is None else folder / "s.csv")
        finally:
            if folder is not None:
                shutil.rmtree(folder)

    def timed(fn) -> float:
        start = time.perf_counter()
        fn()
        return time.perf_counter() - start

    direct(), via_sweep()  # warm-up: compilation, imports, caches
    t_direct, t_sweep = [], []
    for _ in range(args.repeat):  # interleaved so load drifts hit both
        t_direct.append(timed(direct))
        t_sweep.append(timed(via_sweep))
    d, s = statistics.median(t_direct), statistics.median(t_sweep)
    print(f"{args.scenario}, {args.runs} runs, {horizon:g} s horizon, "
          f"dt {sc.dt:g}, runner {args.runner}"
          f", method {args.method}, lanes {args.lanes}, "
          f"chunk {args.chunk_size}, "
          f"out {'yes' if args.out else 'no'}; medians of {args.repeat}")
    print(f"simulate_batch direct : {args.runs / d:10.1f} runs/s ({d:.3f} s)")
    print(f"sweep (local)         : {args.runs / s:10.1f} runs/s ({s:.3f} s)")
    print(f"overhead ratio sweep/direct time: {s / d:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
