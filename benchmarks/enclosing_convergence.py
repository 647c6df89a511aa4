"""Convergence of the enclosing goal's figures (issue 12, N = 4, R = 1).

The goal run of ``smtrack study enclose`` (four dynamic pursuers from the
seed-0 random starts, the paper's target, 60 s, figures over the last
20 s) at tighter and tighter settings: the default adaptive RK45 with
located switches at rtol 1e-6 ... 1e-9, and fixed-step RK4 with the step
halved.  Printed per setting: the three figures of the goal and the run
time.  The test tolerances of ``tests/paper/test_enclosing.py`` are justified by
how little the figures move here against the goal's margins.

    python benchmarks/enclosing_convergence.py
    python benchmarks/enclosing_convergence.py --rtols 1e-7,1e-8 --steps ""
"""

from __future__ import annotations

import argparse
import time
import warnings

import smtrack_blocks as sb
from smtrack_blocks.paper.enclosing import (enclosing_figures,
                                      enclosing_initial_state,
                                      enclosing_loop, random_placements)

KEYS = ("radius_error_max", "angle_gap_error_max_deg", "min_pair_distance")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rtols", default="1e-6,1e-7,1e-8,1e-9")
    parser.add_argument("--steps", default="2e-3,1e-3,5e-4")
    parser.add_argument("--pursuers", type=int, default=4)
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    loop = enclosing_loop(args.pursuers)
    x0 = enclosing_initial_state(
        loop, random_placements(args.pursuers, [1.0, 1.0], seed=0),
        xt=[1.0, 1.0])
    settings = [("RK45", {"rtol": float(r)})
                for r in args.rtols.split(",") if r]
    settings += [("rk4", {"dt": float(h)})
                 for h in args.steps.split(",") if h]
    print(f"{'setting':>16} " + " ".join(f"{k:>24}" for k in KEYS)
          + f" {'seconds':>8}")
    for method, options in settings:
        # a 10 ms output grid for every setting: the figures compare alike
        grid = 0.01 if method == "RK45" else options["dt"]
        start = time.perf_counter()
        response = sb.simulate(loop, 60.0, initial_state=x0, method=method,
                               error_estimate=False,
                               **({"dt": grid} | options))
        seconds = time.perf_counter() - start
        figures = enclosing_figures(response, 1.0, 20.0)
        label = f"{method} " + ", ".join(f"{k}={v:g}"
                                         for k, v in options.items())
        print(f"{label:>16} " + " ".join(f"{figures[k]:>24.10f}"
                                         for k in KEYS)
              + f" {seconds:>8.2f}")


if __name__ == "__main__":
    main()
