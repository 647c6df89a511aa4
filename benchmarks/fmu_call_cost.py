"""Per-call cost of the FMU blocks, as ratios to the Python plant block.

Baseline (measured in the same run): one ``_rhs`` + one ``_out`` call of
:func:`smtrack_blocks.point_mass_plant` (the call pair python-control makes
per right-hand-side evaluation of a plant in a loop).  Measured:

* ME block: one ``_rhs`` + one ``_out`` (set time, states, inputs; get
  derivatives / outputs);
* CS block: one step ``_rhs`` (save FMU state, set inputs, doStep, get
  outputs), also against the sampled Python plant's exact step.

Each figure is the median over repeats of the mean over ``--calls`` calls.

    python benchmarks/fmu_call_cost.py [--fmi 2|3] [--calls N] [--repeats R]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

import smtrack_blocks as sb
from smtrack_blocks.blocks.sampled import point_mass_exact_step, sampled_block
from smtrack_blocks.fmu import export_plant, fmu_block


def per_call(fn, calls: int, repeats: int) -> float:
    fn()                                      # warm-up
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            fn()
        times.append((time.perf_counter() - start) / calls)
    return statistics.median(times)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmi", type=int, choices=(2, 3), default=2)
    parser.add_argument("--calls", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args(argv)

    x, u = np.array([0.1, 0.2, 0.3, 0.4]), np.array([1.0, -1.0])
    with tempfile.TemporaryDirectory() as tmp:
        path = export_plant(Path(tmp) / "plant.fmu", fmi_version=args.fmi)
        python = sb.point_mass_plant()
        python._update_params({})
        me = fmu_block(path, "ME")
        me._update_params({})
        cs = fmu_block(path, "CS", dt=1e-3)
        cs._update_params({})
        sampled = sampled_block(sb.point_mass_plant(), 1e-3,
                                step=point_mass_exact_step)
        sampled._update_params({})

        base = per_call(lambda: (python._rhs(0.5, x, u), python._out(0.5, x, u)),
                        args.calls, args.repeats)
        me_cost = per_call(lambda: (me._rhs(0.5, x, u), me._out(0.5, x, u)),
                           args.calls, args.repeats)
        state = {"t": 0.0, "x": np.zeros(4)}

        def cs_step():
            state["x"] = cs._rhs(state["t"], state["x"], u)
            state["t"] += 1e-3

        cs_cost = per_call(cs_step, args.calls, args.repeats)
        exact = per_call(lambda: sampled._rhs(0.5, x, u), args.calls,
                         args.repeats)
    print(f"FMI {args.fmi}.0, median of {args.repeats} x {args.calls} calls")
    print(f"baseline  Python point_mass_plant _rhs+_out : {base * 1e6:8.2f} us")
    print(f"ME block  _rhs+_out                         : {me_cost * 1e6:8.2f} us"
          f"  = {me_cost / base:5.2f} x baseline")
    print(f"CS block  one step (_rhs)                   : {cs_cost * 1e6:8.2f} us"
          f"  = {cs_cost / base:5.2f} x baseline")
    print(f"sampled Python plant, exact step (_rhs)     : {exact * 1e6:8.2f} us"
          f"  (CS step = {cs_cost / exact:5.2f} x this)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
