"""One slider move of the explorer against one plain simulate (issue 35).

A move is what ``Explorer.set`` does and what a slider's change runs on
the worker thread: the run, its figures with their error estimates, the
redrawn plot (PNG) and the figures table, put into the widgets.  The
baseline is ``sb.simulate`` of the same set-up, the same engine and
accuracy, without figures or drawing.  Interleaved repeats at alternating
values, in one process, after one warm-up of each; medians.

* Fig. 3 (60 s, the default accuracy with its error estimate), the μ
  slider;
* the Fig. 3 loop with the exported plant FMU (Model Exchange) as its
  plant, the slider on the FMU's mass.

The targets: a move at most 1.5x the plain run + 50 ms, and at most 150 ms.

    python benchmarks/explorer_speed.py
    python benchmarks/explorer_speed.py --repeats 21 --record
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
import warnings
from pathlib import Path

import smtrack_blocks as sb

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _results import record  # noqa: E402


def _fig3():
    scenario = sb.scenarios.get("fig3")
    return scenario, "mu", (0.3, 0.7), {}, {"mu": (0.05, 2.0)}


def _fmu_plant(folder: str):
    from smtrack_blocks.fmu import export_plant, fmu_block

    path = export_plant(f"{folder}/plant.fmu", fmi_version=2)
    plant = fmu_block(path, "ME", name="plant")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        loop = sb.dynamic_loop(mu=0.5, gamma_t=2.0, plant=plant,
                               plant_signals={"u": "u", "xp": "x",
                                              "vp": "v"})
    setup = {"horizon": 60.0, "window": 20.0,
             "initial_state": sb.initial_state(loop, xt=[1, 1])}
    return loop, "mass", (0.8, 1.2), setup, {"mass": (0.5, 1.5)}


def measure(system, name, values, setup, controls, repeats: int) -> dict:
    explorer = sb.explore(system, controls, **setup)
    explorer.widget                     # the widgets get every update
    horizon = setup.get("horizon")
    args = () if horizon is None else (horizon,)
    options = {"engine": "compiled"}
    if "initial_state" in setup:
        options["initial_state"] = setup["initial_state"]

    def plain(value):
        sb.simulate(system, *args, params={name: value}, **options)

    def move(value):
        explorer.set(**{name: value})

    plain(values[0])
    move(values[0])
    times = {"plain": [], "move": []}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for k in range(repeats):
            value = values[k % 2]
            for label, call in (("plain", plain), ("move", move)):
                start = time.perf_counter()
                call(value)
                times[label].append(time.perf_counter() - start)
    plain_ms = 1e3 * statistics.median(times["plain"])
    move_ms = 1e3 * statistics.median(times["move"])
    parts = {part: 1e3 * statistics.median(t[part] for t in
                                           list(explorer.timings)[-repeats:])
             for part in ("simulate", "figures", "draw")}
    return {"plain_simulate_ms": plain_ms, "slider_move_ms": move_ms,
            "ratio": move_ms / plain_ms,
            "budget_ms": 1.5 * plain_ms + 50.0,
            "within_budget": move_ms <= 1.5 * plain_ms + 50.0,
            "within_150_ms": move_ms <= 150.0,
            "parts_ms": parts}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=11)
    parser.add_argument("--record", action="store_true",
                        help="write benchmarks/results/explorer_speed.json")
    args = parser.parse_args(argv)
    figures = {"repeats": args.repeats}
    with tempfile.TemporaryDirectory() as folder:
        for label, case in (("fig3", _fig3()),
                            ("fig3_fmu_plant", _fmu_plant(folder))):
            result = measure(*case, repeats=args.repeats)
            figures[label] = result
            parts = ", ".join(f"{k} {v:.0f}" for k, v in
                              result["parts_ms"].items())
            print(f"{label}: slider move {result['slider_move_ms']:.0f} ms "
                  f"({parts}) against simulate "
                  f"{result['plain_simulate_ms']:.0f} ms: "
                  f"{result['ratio']:.2f}x; budget 1.5x + 50 ms = "
                  f"{result['budget_ms']:.0f} ms "
                  f"({'met' if result['within_budget'] else 'missed'}), "
                  f"150 ms {'met' if result['within_150_ms'] else 'missed'}")
    if args.record:
        print(f"wrote {record('explorer_speed', figures, argv)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
