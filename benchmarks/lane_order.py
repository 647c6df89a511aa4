"""Adaptive lane batches: rows run in the order of their parameters against
the order given (issue 34).

A group of adaptive lanes steps together, each lane masked once it has
reached its next output time, so a group whose rows take different steps
keeps lanes idle.  ``simulate_batch`` runs the rows sorted by what varies
between them, so that a group holds neighbours, and puts the results back
in the rows' order.  Here: Fig. 3 at the default accuracy (adaptive RK45,
rtol 1e-7, no error estimate), ``--runs`` masses drawn uniformly in
[0.5, 1.5] in random order, lanes on; the sorted order (the default)
against the given one (the ordering switched off), interleaved repeats in
one process, medians.  The rows are the same either way, bit for bit.

    python benchmarks/lane_order.py
    python benchmarks/lane_order.py --runs 256 --repeats 7 --record
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np

import smtrack_blocks as sb
from smtrack_blocks.simulation import batches

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _results import record  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=256)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--horizon", type=float, default=20.0)
    parser.add_argument("--record", action="store_true",
                        help="write benchmarks/results/lane_order.json")
    args = parser.parse_args(argv)
    scenario = sb.scenarios.get("fig3")
    masses = np.random.default_rng(0).uniform(0.5, 1.5, args.runs)
    rows = [{"mass": float(m)} for m in masses]
    options = dict(horizon=args.horizon, window=args.horizon / 2,
                   error_estimate=False, lanes=True, progress=False)
    ordering = batches._neighbour_order
    times = {"sorted": [], "given": []}
    tables = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sb.simulate_batch(scenario, rows[:64], **options)   # compiled
        for _ in range(args.repeats):
            for label in times:
                batches._neighbour_order = ordering if label == "sorted" \
                    else (lambda PP, X0: None)
                try:
                    start = time.perf_counter()
                    tables[label] = sb.simulate_batch(scenario, rows,
                                                      **options)
                    times[label].append(time.perf_counter() - start)
                finally:
                    batches._neighbour_order = ordering
    same = tables["sorted"].equals(tables["given"])
    rate = {label: args.runs / statistics.median(t)
            for label, t in times.items()}
    figures = {"runs": args.runs, "repeats": args.repeats,
               "horizon": args.horizon,
               "sorted_runs_per_s": rate["sorted"],
               "given_order_runs_per_s": rate["given"],
               "speedup": rate["sorted"] / rate["given"],
               "tables_equal": same}
    print(f"{args.runs} masses, adaptive lanes: sorted rows "
          f"{rate['sorted']:.0f} runs/s, given order {rate['given']:.0f} "
          f"runs/s: {figures['speedup']:.2f}x; tables equal: {same}")
    if args.record:
        print(f"wrote {record('lane_order', figures, argv)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
