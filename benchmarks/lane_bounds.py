"""What bounds the generated Fig. 3 lanes against the hand-fused ones.

The Fig. 3 loop, ``--runs`` runs over the mass in [0.5, 1.5], 60 s at RK4
1 ms, in one run, medians of interleaved repeats (runs per second):

* ``simulate_batch(..., lanes=True)`` with the figures taken at every
  step, as batches, sweeps and the robustness Monte Carlo run it;
* the same batch with its outputs and metrics taken at every
  ``--stride``-th step only (``timepts`` on a coarser grid, the steps
  unchanged; its figures differ, from fewer samples): the difference is
  what evaluating the 19 outputs and accumulating the metrics at every
  step costs;
* the hand-fused lane kernel (``fused_fig3_lanes.py``: no outputs, no
  metrics, the final states only);
* the same with its divisions by the mass and mu made multiplications by
  reciprocals computed once per group (the package's point mass and filter
  multiply by ``1.0 / mass`` and ``1.0 / mu``, the first computed at
  every stage).  Printed beside it: the largest difference of its final
  states from the dividing kernel's, relative to each state's largest
  value over the runs.

    python benchmarks/lane_bounds.py
    python benchmarks/lane_bounds.py --runs 512 --repeats 7 --stride 10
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

sys.path.insert(0, str(Path(__file__).resolve().parent))


def main(argv=None) -> None:
    import fused_fig3
    import fused_fig3_lanes

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=256,
                        help="a multiple of fused_fig3_lanes.LANES (64)")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--stride", type=int, default=100,
                        help="steps between two output times of the "
                             "coarse batch (>= 2)")
    args = parser.parse_args(argv)
    lanes = fused_fig3_lanes.LANES
    if args.runs < lanes or args.runs % lanes:
        parser.error(f"--runs {args.runs} must be a positive multiple of "
                     f"{lanes} (the hand-fused kernels' groups)")
    if args.stride < 2 or 60000 % args.stride:
        parser.error(f"--stride {args.stride} must be >= 2 and divide the "
                     f"60,000 steps")
    warnings.simplefilter("ignore")
    fig3 = sb.scenarios.get("fig3")
    loop = fig3.system()
    x0 = fig3.initial_state(loop)
    masses = np.linspace(0.5, 1.5, args.runs)
    rows = [{**fig3.params, "mass": m} for m in masses]
    fixed = dict(method="rk4", dt=1e-3, error_estimate=False,
                 progress=False, window=20.0, lanes=True)
    every_step = dict(fixed, horizon=60.0)
    coarse = dict(fixed, timepts=np.linspace(0.0, 60.0,
                                             60000 // args.stride + 1))
    c = fused_fig3.FIG3.copy()
    X0 = np.tile(x0, (args.runs, 1))
    hand = {"divisions": fused_fig3_lanes.batch_final_states,
            "reciprocals": fused_fig3_lanes.batch_final_states_reciprocals}
    cases = {
        "generated, figures at every step": lambda: sb.simulate_batch(
            loop, rows, x0, **every_step),
        f"generated, outputs and metrics every {args.stride}th step":
            lambda: sb.simulate_batch(loop, rows, x0, **coarse),
        "hand-fused lanes, divisions": lambda: hand["divisions"](
            X0, masses, c, 1e-3, 60000),
        "hand-fused lanes, reciprocals": lambda: hand["reciprocals"](
            X0, masses, c, 1e-3, 60000),
    }
    for settings in (every_step, coarse):        # compile, or load
        sb.simulate_batch(loop, rows[:2], x0, **settings)
    for kernel in hand.values():
        kernel(X0[:lanes], masses[:lanes], c, 1e-3, 10)
    rates = {label: [] for label in cases}
    for _ in range(args.repeats):
        for label, func in cases.items():
            start = time.perf_counter()
            func()
            rates[label].append(args.runs / (time.perf_counter() - start))
    medians = {label: statistics.median(v) for label, v in rates.items()}
    base = medians["hand-fused lanes, divisions"]
    print(f"Fig. 3 loop, {args.runs} runs of 60 s at RK4 1 ms, "
          f"{lanes} lanes per group, medians of {args.repeats}")
    for label, value in medians.items():
        print(f"  {label:>50}: {value:8.1f} runs/s  "
              f"({value / base:.2f}x the hand-fused lanes)")
    cost = 1.0 - medians["generated, figures at every step"] / medians[
        f"generated, outputs and metrics every {args.stride}th step"]
    print(f"  outputs and metrics at every step: {cost:.0%} of the "
          f"generated batch's time")
    divided = hand["divisions"](X0, masses, c, 1e-3, 60000)
    multiplied = hand["reciprocals"](X0, masses, c, 1e-3, 60000)
    scale = np.max(np.abs(divided), axis=0)      # per state, over runs
    gap = np.max(np.abs(multiplied - divided) / scale)
    print(f"  final states, reciprocals against divisions: largest "
          f"difference {gap:.1e} of the state's largest value")


if __name__ == "__main__":
    main()
