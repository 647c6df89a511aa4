"""python-control's solvers on our loops: accuracy and cost per setting.

For a few points of the parameter box (the paper's Fig. 3 and Fig. 5
set-ups, the Fig. 3 loop at mass 0.75 and at a stiff corner, and law (7)
of Fig. 1), every setting of ``control.input_output_response`` listed in
``--settings`` runs on the plain ``ct.interconnect`` of the loop, and its
figures are compared with the converged reference (the compiled engine's
Dormand-Prince with located switching instants at rtol 1e-10).  Printed:
per setting, the worst relative error of each figure over the points and
the median wall time.  The python-control engine's default is the
cheapest setting whose worst error is within 2 % (see
``smtrack_blocks.simulation.runs``).

    python benchmarks/python_control_settings.py
    python benchmarks/python_control_settings.py --settings "RK23:3e-5,rk4:1e-3"
"""

from __future__ import annotations

import argparse
import time
import warnings

import control as ct
import numpy as np

import smtrack_blocks as sb
from smtrack_blocks import metrics
from smtrack_blocks.paper import scenarios
from smtrack_blocks.framework import fixed_step_solvers

FIGURES = ("final_distance", "steady_state_max_distance",
           "steady_state_mean_distance", "capture_time", "reaching_time",
           "switch_rate", "s_rms", "control_energy")

POINTS = [
    ("fig3", {}),
    ("fig5", {}),
    ("fig3", {"mass": 0.75}),
    ("fig3", {"mass": 0.55, "mu": 0.1, "eta": 30.0}),
    ("fig1", {}),
]


def _relative(value, ref, resolution):
    if not (np.isfinite(value) and np.isfinite(ref)):
        return 0.0 if value == ref else np.inf
    gap = abs(value - ref)
    return 0.0 if gap <= 1.0001 * resolution else gap / max(abs(ref),
                                                           resolution)


def python_control_run(system, T, x0, params, method, tol):
    if method.lower() in fixed_step_solvers.METHODS:
        kwargs = dict(solve_ivp_method=fixed_step_solvers.METHODS[method.lower()],
                      solve_ivp_kwargs={"first_step": tol})
        T = np.arange(0.0, T[-1] + tol / 2, tol)
    else:
        kwargs = dict(solve_ivp_method=method,
                      solve_ivp_kwargs={"rtol": tol, "atol": tol * 1e-2})
    start = time.perf_counter()
    resp = ct.input_output_response(sb.ordered(system), T, 0.0, x0,
                                    params=params, return_states=True,
                                    **kwargs)
    return resp, time.perf_counter() - start


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--settings", default="RK23:1e-5,RK23:1e-6,"
                        "RK45:1e-6,RK45:1e-7,LSODA:1e-6,LSODA:1e-7,"
                        "rk4:1e-3,rk4:5e-4")
    parser.add_argument("--points", default=None,
                        help="comma-separated indices into POINTS (default "
                             "all)")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    settings = [(m, float(t)) for m, t in
                (item.split(":") for item in args.settings.split(","))]
    errors = {s: [] for s in settings}
    walls = {s: [] for s in settings}
    chosen = POINTS if args.points is None else [
        POINTS[int(i)] for i in args.points.split(",")]
    for key, params in chosen:
        scenario = scenarios.get(key)
        system = scenario.build()
        x0 = scenario.initial_state(system)
        T = np.linspace(0.0, scenario.horizon,
                        int(round(scenario.horizon / 1e-3)) + 1)
        merged = {**scenario.params, **params}
        ref = metrics.summary(sb.compile(system).run(
            T, x0, merged, method="RK45", rtol=1e-10, atol=1e-12),
            window=scenario.window, warn=False)
        for setting in settings:
            resp, wall = python_control_run(system, T, x0, merged, *setting)
            figs = metrics.summary(resp, window=scenario.window, warn=False)
            err = {k: _relative(figs[k], ref[k], ref.resolution[k])
                   for k in FIGURES}
            if key == "fig1":       # its distances, s and switch rate
                err = {k: v for k, v in err.items()   # have no limit here
                       if k in ("capture_time", "reaching_time",
                                "control_energy")}
            errors[setting].append(err)
            walls[setting].append(wall)
            print(f"{key} {params} {setting[0]}:{setting[1]:g} "
                  f"{wall:7.1f} s  worst {max(err.values()):.2e}  "
                  + " ".join(f"{k}={v:.1e}" for k, v in err.items()),
                  flush=True)
    print("\nsetting        median s   worst relative error over the points")
    for setting in settings:
        worst = max(max(e.values()) for e in errors[setting])
        print(f"{setting[0]}:{setting[1]:<9g} {np.median(walls[setting]):8.1f}"
              f"   {worst:.2e}{'  (within 2 %)' if worst <= 0.02 else ''}")


if __name__ == "__main__":
    main()
