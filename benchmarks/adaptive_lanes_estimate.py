"""Would adaptive steps pay in lanes?  An estimate from measured steps.

Runs the Fig. 3 batch at the default accuracy (adaptive RK45, rtol 1e-7,
switches located) over ``--runs`` masses, one run per thread, and reads
each run's accepted steps, rejected steps and located switch events (the
adaptive kernel's counters).  From them, per group of ``LANES`` runs:

* lockstep (one step for all lanes, chosen from the worst lane's error):
  every lane's events must be located, and a located event ends the
  common step, so a group takes at least ``max(steps) + sum(events)``
  steps, each evaluating all lanes;
* per-lane steps with masks: each lane keeps its own time and step, so a
  group takes ``max(steps + rejected + events)`` iterations; the shared
  sines are per lane again (times differ).

Both are printed as the work per run relative to one run per thread
(lane evaluations counted as 1 / ``--speedup`` of a scalar evaluation,
``--speedup`` being the measured fixed-step lane speedup of one
evaluation).  An estimate, not a kernel: it bounds what either design
could gain here.

    python benchmarks/adaptive_lanes_estimate.py --runs 256 --speedup 5
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np

import smtrack_blocks as sb
from smtrack_blocks.simulation import batches
from smtrack_blocks.compiled import engine
from smtrack_blocks.compiled.integrators.c_library import METHODS as ADAPTIVE_METHODS
from smtrack_blocks.compiled.runtime.kernel_cache import quiet_first_class
from smtrack_blocks.compiled.lanes.batch_kernel import LANES


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=256)
    parser.add_argument("--speedup", type=float, default=5.0)
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    fig3 = sb.scenarios.get("fig3")
    loop = fig3.system()
    compiled = engine.compiled_for(loop)
    x0 = fig3.initial_state(loop)
    rows = [{**fig3.params, "mass": m}
            for m in np.linspace(0.5, 1.5, args.runs)]
    method, rtol, atol = sb.numerics.default_settings("compiled", None, None,
                                                      None)
    kind = engine.resolve_method(method)
    rtol, atol, max_step = engine._tolerances(rtol, atol, None)
    PP = batches._pack_rows(compiled, rows)
    X0 = np.tile(x0, (args.runs, 1))
    T = compiled.time_points(60.0, kind, None)
    mi, mf = compiled._metric_spec(T, 20.0, 0.1, 1e-2)
    nacc = engine._nacc(mi)
    M = np.full((args.runs, 10), np.nan)
    OK = np.zeros(args.runs, dtype=np.bool_)
    INFO = np.zeros((args.runs, 8), dtype=np.int64)
    with quiet_first_class():
        compiled.kernel("adaptive_batch")(
            ADAPTIVE_METHODS[kind], compiled.model, T, X0, PP, rtol,
            atol, max_step, False, np.zeros((args.runs, 0, 0)),
            np.zeros((args.runs, 0, 0)), mi, mf, nacc, M, OK, INFO)
    steps, rejected, events = INFO[:, 1], INFO[:, 2], INFO[:, 3]
    print(f"{method} rtol {rtol:g}, {args.runs} runs of 60 s: per run, "
          f"median {np.median(steps):.0f} accepted steps, "
          f"{np.median(rejected):.0f} rejected, {np.median(events):.0f} "
          f"located events")
    scalar = steps + rejected + events
    lockstep, masked = [], []
    for a in range(0, args.runs, LANES):
        g = slice(a, a + LANES)
        n = min(LANES, args.runs - a)
        lockstep.append((steps[g].max() + events[g].sum()) / args.speedup
                        * LANES / n)
        masked.append(scalar[g].max() / args.speedup * LANES / n)
    per_run = scalar.mean()
    print(f"work per run relative to one run per thread (lane evaluation "
          f"= 1/{args.speedup:g} scalar):")
    print(f"  lockstep:             {np.mean(lockstep) / per_run:6.2f}")
    print(f"  per-lane steps, masks: {np.mean(masked) / per_run:6.2f}")


if __name__ == "__main__":
    main()
