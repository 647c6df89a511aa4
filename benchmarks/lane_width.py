"""Runs per second of the lane batches for several group widths.

The lane kernels run ``LANES`` runs per group (64 in the package).  Here
each loop of ``lane_speed.py`` gets its lane module generated and
compiled for each width in ``--widths`` (~20 s per module, then cached on
disk), and ``simulate_batch(..., lanes=True)`` runs the same ``--runs``
runs (60 s, figures recorded at every step) at RK4 1 ms and at the
default accuracy (adaptive RK45 with located switches), the widths
interleaved in each repeat; medians.  Also printed: the largest figure
gap to the first width (0: the lanes of a group do not see each other).

    python benchmarks/lane_width.py
    python benchmarks/lane_width.py --widths 32 64 128 --only fixed
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
import warnings
from pathlib import Path

import smtrack_blocks as sb
from smtrack_blocks.simulation import batches
from smtrack_blocks.compiled.lanes import batch_kernel

sys.path.insert(0, str(Path(__file__).resolve().parent))


def _with_width(width: int, compiled, lane_states: dict, func):
    """``func()`` with ``width`` lanes per group: the package's width set
    for the call, and the lane modules ``compiled`` loaded at that width
    (kept in ``lane_states`` between calls)."""
    default = batch_kernel.LANES
    batch_kernel.LANES = batches.LANES = width
    saved = compiled._lane_state
    compiled._lane_state = lane_states.setdefault(width, {})
    try:
        return func()
    finally:
        batch_kernel.LANES = batches.LANES = default
        compiled._lane_state = saved


def _measure(name, system, rows, x0, widths, repeats, settings) -> None:
    from lane_speed import _gap

    compiled = batches.compiled_for(system)
    states: dict = {}

    def run(width, rows):
        return _with_width(width, compiled, states, lambda: sb.simulate_batch(
            compiled, rows, x0, lanes=True, **settings))

    for width in widths:
        run(width, rows[:2])                     # compile (or load)
    rates = {width: [] for width in widths}
    figures = {}
    for _ in range(repeats):
        for width in widths:
            start = time.perf_counter()
            figures[width] = run(width, rows)
            rates[width].append(len(rows) / (time.perf_counter() - start))
    print(f"\n{name}:")
    for width in widths:
        print(f"  {width:4d} lanes: {statistics.median(rates[width]):7.1f} "
              f"runs/s  (largest figure gap to {widths[0]} lanes "
              f"{_gap(figures[width], figures[widths[0]]):.1e})")


def main(argv=None) -> None:
    from lane_speed import benchmark_loops

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=256)
    parser.add_argument("--widths", type=int, nargs="+", default=[32, 64, 128])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--only", choices=("fixed", "adaptive"),
                        help="only the fixed-step or the adaptive batches")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    common = dict(horizon=60.0, error_estimate=False, progress=False,
                  window=20.0)
    families = {"fixed": ("RK4 1 ms", dict(common, method="rk4", dt=1e-3)),
                "adaptive": ("default accuracy (RK45, rtol 1e-7)", common)}
    print(f"{args.runs} runs of 60 s per batch, medians of {args.repeats}, "
          f"widths interleaved")
    for family, (label, settings) in families.items():
        if args.only not in (None, family):
            continue
        for name, system, rows, x0 in benchmark_loops(args.runs):
            _measure(f"{name}, {label}", system, rows, x0, args.widths,
                     args.repeats, settings)


if __name__ == "__main__":
    main()
