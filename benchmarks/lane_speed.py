"""Batch runs per second: lanes against one run per thread (issue 13).

In one run, on this machine, medians of interleaved repeats:

* the Fig. 3 loop (60 s, RK4 at 1 ms), ``--runs`` runs over the mass:
  ``simulate_batch(..., lanes=True)``, ``lanes=False`` (one run per thread
  under ``prange``, the scalar path), the hand-fused scalar kernel of
  ``fused_fig3.py`` under ``prange`` and the hand-fused lane kernel of
  ``fused_fig3_lanes.py`` (both recording nothing but the final states:
  the best a batch of each kind can do);
* the Fig. 7 obstacle loop (60 s), the kinematic loop of law (7) (60 s)
  and the Fig. 3 loop with its plant written as a user's ``ct.nlsys``
  (:func:`user_plant`: the same point mass, the python-control way), lanes
  against one run per thread;
* the same four loops at the default accuracy (adaptive RK45 with
  located switches, rtol 1e-7, 60 s): the adaptive lanes (per-lane steps
  with masks, :mod:`smtrack_blocks.compiled.lanes.adaptive_groups`) against one
  run per thread.

Also printed: the largest relative difference of any figure between the
lane rows and the one-run-per-thread rows (0: every kernel calls the same
math, :mod:`smtrack_blocks.compiled.mathlib.kernel_math`), and each lane module's
compile time (first use in this cache).  For the adaptive loops, beside
it, what that equality is worth: the largest difference one run per
thread shows when every initial state moves by one ulp (adaptive steps
amplify rounding; a step size is a continuous function of the state).

    python benchmarks/lane_speed.py
    python benchmarks/lane_speed.py --runs 512 --repeats 5 --only adaptive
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


def _plant_update(t, x, u, params):
    # M v' = u - a sin(w t): the paper's point mass, as a user writes it
    m, a, w = params["mass"], params.get("amplitude", 1.0), \
        params.get("frequency", 0.2)
    d = a * np.sin(w * t)
    return np.array([x[2], x[3], (u[0] - d) / m, (u[1] - d) / m])


def user_plant():
    """The point-mass plant as a plain ``ct.nlsys`` (numpy, params dict)."""
    import control as ct

    return ct.nlsys(_plant_update, lambda t, x, u, params: x,
                    inputs=["u[0]", "u[1]"],
                    states=["xp[0]", "xp[1]", "vp[0]", "vp[1]"],
                    outputs=["xp[0]", "xp[1]", "vp[0]", "vp[1]"],
                    name="plant", params={"mass": 1.0})


def _rate(runs: int, func) -> float:
    start = time.perf_counter()
    func()
    return runs / (time.perf_counter() - start)


def _gap(a, b) -> float:
    names = list(sb.metrics.FIGURE_NAMES)
    x, y = a[names].to_numpy(), b[names].to_numpy()
    same = (x == y) | (np.isnan(x) & np.isnan(y))
    with np.errstate(invalid="ignore", divide="ignore"):
        rel = np.where(same, 0.0, np.abs(x - y) / np.abs(y))
    return float(np.nanmax(rel))


def _ulp_spread(system, rows, x0, scalar, **settings) -> float:
    """Largest figure gap one run per thread shows for initial states one
    ulp away (a rounding-size change) from its rows ``scalar``."""
    x0 = np.asarray(x0, dtype=float)
    moved = sb.simulate_batch(system, rows,
                              np.tile(np.nextafter(x0, np.inf), (len(rows), 1)),
                              lanes=False, **settings)
    return _gap(moved, scalar)


def _compare(name, system, rows, x0, repeats, extra=None, spread=False,
             **settings):
    """Lanes against one run per thread on one diagram, interleaved."""
    runs = len(rows)
    start = time.perf_counter()
    lanes = sb.simulate_batch(system, rows[:2], x0, lanes=True, **settings)
    compile_seconds = time.perf_counter() - start
    sb.simulate_batch(system, rows[:2], x0, lanes=False, **settings)
    rates = {"lanes": [], "one run per thread": []}
    extra = extra or {}
    for label in extra:
        rates[label] = []
    for _ in range(repeats):
        rates["lanes"].append(_rate(runs, lambda: sb.simulate_batch(
            system, rows, x0, lanes=True, **settings)))
        rates["one run per thread"].append(_rate(
            runs, lambda: sb.simulate_batch(system, rows, x0, lanes=False,
                                            **settings)))
        for label, func in extra.items():
            rates[label].append(_rate(runs, func))
    lanes = sb.simulate_batch(system, rows, x0, lanes=True, **settings)
    scalar = sb.simulate_batch(system, rows, x0, lanes=False, **settings)
    medians = {k: statistics.median(v) for k, v in rates.items()}
    base = medians["one run per thread"]
    print(f"\n{name}: {runs} runs, lane module first use "
          f"{compile_seconds:.1f} s; largest figure gap lanes vs one run per "
          f"thread {_gap(lanes, scalar):.1e}")
    if spread:
        print(f"  the integrator's own spread (initial states one ulp away, "
              f"one run per thread): "
              f"{_ulp_spread(system, rows, x0, scalar, **settings):.1e}")
    for label, value in medians.items():
        print(f"  {label:>28}: {value:8.1f} runs/s  "
              f"({value / base:.2f}x one run per thread)")
    return medians


def benchmark_loops(runs: int) -> list:
    """The four loops measured, as ``(name, system, rows, x0)``: Fig. 3
    and Fig. 7 over the mass in [0.5, 1.5], the kinematic loop of law (7)
    over alpha in [0.01, 1], and Fig. 3 with :func:`user_plant`."""
    masses = np.linspace(0.5, 1.5, runs)
    fig3, fig7 = sb.scenarios.get("fig3"), sb.scenarios.get("fig7")
    loop, loop7 = fig3.system(), fig7.system()
    kin = sb.kinematic_loop(law=7)
    user = sb.dynamic_loop(**{**fig3.options, "plant": user_plant()})
    return [
        ("Fig. 3 loop", loop, [{**fig3.params, "mass": m} for m in masses],
         fig3.initial_state(loop)),
        ("Fig. 7 obstacle loop", loop7,
         [{**fig7.params, "mass": m} for m in masses],
         fig7.initial_state(loop7)),
        ("kinematic loop, law (7)", kin,
         [{"alpha": a} for a in np.linspace(0.01, 1.0, runs)],
         sb.initial_state(kin, xt=[1.0, 1.0])),
        ("Fig. 3 loop, plant a user's ct.nlsys", user,
         [{"mass": m} for m in masses], fig3.initial_state(user)),
    ]


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=256)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--only", choices=("fixed", "adaptive"),
                        help="only the fixed-step or the adaptive loops")
    parser.add_argument("--record", action="store_true",
                        help="write the medians to benchmarks/results/"
                             "lane_speed.json (the documentation's page)")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    masses = np.linspace(0.5, 1.5, args.runs)
    loops = benchmark_loops(args.runs)
    figures = {"runs": args.runs, "repeats": args.repeats}
    if args.only != "adaptive":
        figures["RK4 1 ms"] = _fixed_steps(loops, masses, args.repeats)
    if args.only != "fixed":
        default = dict(horizon=60.0, error_estimate=False, progress=False,
                       window=20.0)
        figures["default accuracy"] = {
            name: _ratios(_compare(
                f"{name}, default accuracy (RK45, rtol 1e-7)", system, rows,
                x0, args.repeats, spread=True, **default))
            for name, system, rows, x0 in loops}
    if args.record:
        from _results import record

        print("wrote", record("lane_speed", figures, argv))


def _ratios(medians: dict) -> dict:
    """Runs per second of each variant, and lanes over one run per thread."""
    out = {f"{label} (runs/s)": value for label, value in medians.items()}
    out["lanes / one run per thread"] = (medians["lanes"]
                                         / medians["one run per thread"])
    return out


def _fixed_steps(loops, masses, repeats) -> dict:
    """The loops at RK4 1 ms, the Fig. 3 one with the hand-fused kernels
    beside it; their medians by loop."""
    import fused_fig3
    import fused_fig3_lanes

    fixed = dict(horizon=60.0, method="rk4", dt=1e-3, error_estimate=False,
                 progress=False, window=20.0)
    (_, loop, rows, x0), *others = loops
    runs = len(rows)
    c = fused_fig3.FIG3.copy()
    X0 = np.tile(x0, (runs, 1))
    fused_fig3.batch_final_states(X0[:2], c, 1e-3, 10)
    # one mass for all: the hand-fused kernel has the mass in c
    hand = {"hand-fused scalar, prange": lambda: fused_fig3.batch_final_states(
        X0, c, 1e-3, 60000)}
    groups = fused_fig3_lanes.LANES * max(1, runs // fused_fig3_lanes.LANES)
    fused_fig3_lanes.batch_final_states(X0[:groups], masses[:groups], c,
                                        1e-3, 10)
    hand["hand-fused lanes, prange"] = (
        lambda: fused_fig3_lanes.batch_final_states(
            X0[:groups], masses[:groups], c, 1e-3, 60000))
    out = {"Fig. 3 loop": _ratios(_compare(
        "Fig. 3 loop, RK4 1 ms", loop, rows, x0, repeats, extra=hand,
        **fixed))}
    for name, system, rows, x0 in others:
        out[name] = _ratios(_compare(f"{name}, RK4 1 ms", system, rows, x0,
                                     repeats, **fixed))
    return out


if __name__ == "__main__":
    main()
