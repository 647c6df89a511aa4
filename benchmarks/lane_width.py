"""Runs per second of the Fig. 3 lane batch for several group widths.

The lane kernel runs ``LANES`` runs per group (32 in the package: two
groups keep both cores busy on a sweep's 64-run chunk).  Here the lane
module of the Fig. 3 loop is generated and compiled for each width in
``--widths`` (one ~20 s compile each, cached), and the batch kernel is
timed on the same ``--runs`` runs (60 s at RK4 1 ms, figures recorded at
every step), the widths interleaved in each repeat; medians.

    python benchmarks/lane_width.py
    python benchmarks/lane_width.py --widths 32 64 128 --repeats 5
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings

import numpy as np

import smtrack_blocks as sb
from smtrack_blocks.compiled import batch, lane_batch
from smtrack_blocks.compiled.cache import load_kernel
from smtrack_blocks.compiled.engine import _nacc


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=256)
    parser.add_argument("--widths", type=int, nargs="+", default=[32, 64, 128])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    fig3 = sb.scenarios.get("fig3")
    compiled = sb.compile(fig3.system())
    rows = [{"mass": m} for m in np.linspace(0.5, 1.5, args.runs)]
    PP = batch._pack_rows(compiled, rows)
    uniform = tuple(batch._shared_entries(PP))
    X0 = np.tile(fig3.initial_state(compiled.system), (args.runs, 1))
    T = compiled.time_points(60.0, "rk4", 1e-3)
    mi, mf = compiled._metric_spec(T, 20.0, 0.1, 1e-2)
    h, rec = compiled._grid(T, 1e-3)

    def call(kernel, R):
        M = np.full((R, 10), np.nan)
        OK = np.zeros(R, dtype=np.bool_)
        empty = np.zeros((R, 0, 0))
        kernel(T[0], h, T[-1], int(rec[-1]), rec, X0[:R], PP[:R], False,
               empty, empty, T, mi, mf, _nacc(mi), M, OK)
        return M

    kernels = {}
    default = lane_batch.LANES
    try:
        for width in args.widths:
            lane_batch.LANES = width
            module, _ = load_kernel(*lane_batch.lane_module(compiled,
                                                            uniform))
            kernels[width] = module._batch_lanes_rk4
            call(kernels[width], 2)              # compile (or load)
    finally:
        lane_batch.LANES = default
    rates = {width: [] for width in kernels}
    figures = {}
    for _ in range(args.repeats):
        for width, kernel in kernels.items():
            start = time.perf_counter()
            figures[width] = call(kernel, args.runs)
            rates[width].append(args.runs / (time.perf_counter() - start))
    base = figures[args.widths[0]]
    print(f"Fig. 3 lane batch, {args.runs} runs of 60 s at RK4 1 ms, medians "
          f"of {args.repeats}, widths interleaved")
    for width in kernels:
        gap = np.nanmax(np.abs(figures[width] - base)
                        / np.maximum(np.abs(base), 1e-300))
        print(f"  {width:4d} lanes: {statistics.median(rates[width]):7.1f} "
              f"runs/s  (largest figure gap to {args.widths[0]} lanes "
              f"{gap:.1e})")


if __name__ == "__main__":
    main()
