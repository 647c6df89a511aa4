"""Convergence map: simulation settings against a converged reference.

For points of the parameter box users sweep (issue 8: mass 0.5-1.5,
mu 0.05-1, eta 1-100, alpha 0.01-10, beta 1-5 on the Fig. 3 loop; the
paper's obstacle set-up of Fig. 7; the kinematic laws (7) and (8)), every
figure of ``metrics.summary`` from each candidate setting is compared with
a reference run: the compiled Dormand-Prince with located switching
instants at ``--ref-rtol`` (default 1e-10).  The reference is itself
checked against a second one (Bogacki-Shampine at ``--check-rtol``) on
every point; their gap is printed as the reference's own uncertainty.  A
point where the reference moves by more than 1 % when the initial state
is perturbed by 1e-9 of its size has no converged value (the loop is
chaotic there, or crosses its switching surface at grazing angles); it is
counted apart, with the error estimate's verdict on it.

The error estimate of a run at tolerance ``tol`` is its gap to the run at
``10 tol`` (the companion of ``simulate(..., error_estimate=True)``); for
every pair of settings of one method a factor 10 apart, printed: how
often that estimate brackets the true error, and its median overestimate.

The Fig. 3 loop written as plain ``ct.nlsys`` blocks
(:func:`smtrack_blocks.paper.examples.fig3_nlsys_loop`, its switch a ``np.sign``
inside the filter's update) is run on the first ``--nlsys`` points of the
same box: its figures at the compiled engine's default (RK45, rtol 1e-7)
against the project's loop's reference, whether the default's error
estimate (the gap to rtol 1e-6) brackets that error, and its cost against
the project's loop at the same setting (the median of 3 runs each).

Printed per setting: the worst and the 95th-percentile relative error of
each figure over the points (a figure with no converged value, such as
the switch rate of a sliding law, is counted apart), and the cost as the
median over the points of the run time relative to RK4 at 1 ms on the
same point, measured in the same run.

    python benchmarks/convergence_map.py                # 54 points
    python benchmarks/convergence_map.py --dynamic 10 --obstacle 2 --laws 2
    python benchmarks/convergence_map.py --settings "RK45:1e-5,RK23:1e-5"
    python benchmarks/convergence_map.py --json map.json
    python benchmarks/convergence_map.py --dynamic 10 --obstacle 0 --laws 0 \
        --nlsys 10 --settings RK45:1e-6      # the user-written loop only
"""

from __future__ import annotations

import argparse
import json
import time
import warnings

import numpy as np
from scipy.stats import qmc

import smtrack_blocks as sb
from smtrack_blocks.paper import examples, scenarios
from smtrack_blocks import metrics

FIGURES = ("final_distance", "steady_state_max_distance",
           "steady_state_mean_distance", "capture_time", "reaching_time",
           "switch_rate", "s_rms", "control_energy")
BASELINE = ("rk4", 1e-3)
DEFAULT = ("RK45", 1e-7)          # the compiled engine's default
NLSYS_FIGURES = ("final_distance", "steady_state_max_distance",
                 "steady_state_mean_distance", "capture_time")


def points(n_dynamic: int, n_obstacle: int, n_laws: int, seed: int):
    """(label, scenario, params) of the map, from scrambled Sobol draws."""
    out = []
    box = qmc.Sobol(5, seed=seed).random(max(n_dynamic, 1))[:n_dynamic]
    lo = np.array([0.5, np.log(0.05), np.log(1.0), np.log(0.01), 1.0])
    hi = np.array([1.5, np.log(1.0), np.log(100.0), np.log(10.0), 5.0])
    for u in box:
        m, lmu, leta, lalpha, beta = lo + u * (hi - lo)
        out.append(("fig3", scenarios.get("fig3"),
                    dict(mass=m, mu=np.exp(lmu), eta=np.exp(leta),
                         alpha=np.exp(lalpha), beta=beta)))
    box = qmc.Sobol(3, seed=seed + 1).random(max(n_obstacle, 1))[:n_obstacle]
    for u in box:
        out.append(("fig7", scenarios.get("fig7"),
                    dict(mass=0.5 + u[0], mu=float(np.exp(np.log(0.05) + u[1]
                                                          * np.log(20.0))),
                         eta=float(np.exp(u[2] * np.log(100.0))))))
    box = qmc.Sobol(2, seed=seed + 2).random(max(n_laws, 1))[:n_laws]
    for law in (7, 8):
        scenario = scenarios.get("fig1").with_options(law=law)
        for u in box:
            prm = dict(beta=1.0 + 4.0 * u[1])
            if law == 7:
                prm["alpha"] = float(np.exp(np.log(0.01) + u[0]
                                            * np.log(1000.0)))
            out.append((f"law{law}", scenario, prm))
    return out


def run(scenario, compiled, x0, params, method, tol, horizon):
    """Figures and wall time of one setting (tol: step or rtol)."""
    T = np.linspace(0.0, horizon, int(round(horizon / 1e-3)) + 1)
    start = time.perf_counter()
    if method.lower() in ("rk4", "heun", "euler"):
        resp = compiled.run(horizon, x0, params, method=method, dt=tol)
    else:
        resp = compiled.run(T, x0, params, method=method, rtol=tol,
                            atol=tol * 1e-2)
    wall = time.perf_counter() - start
    return metrics.summary(resp, window=scenario.window), wall


def relative(value, ref, resolution):
    """Relative error, zero within the figure's resolution."""
    if not (np.isfinite(value) and np.isfinite(ref)):
        return 0.0 if (value == ref or (np.isnan(value) and np.isnan(ref))) \
            else np.inf
    gap = abs(value - ref)
    if gap <= resolution * (1.0 + 1e-9):    # one grid step is agreement
        return 0.0
    return gap / max(abs(ref), resolution)


def floors(scenario) -> dict:
    """Resolution of each figure: one output spacing for the times, one
    switch in the window for the switch rate, 1e-6 for lengths."""
    return {"final_distance": 1e-6, "steady_state_max_distance": 1e-6,
            "steady_state_mean_distance": 1e-6, "capture_time": 1e-3,
            "reaching_time": 1e-3, "switch_rate": 1.0 / scenario.window,
            "s_rms": 1e-6, "control_energy": 1e-6}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--dynamic", type=int, default=40)
    parser.add_argument("--obstacle", type=int, default=6)
    parser.add_argument("--laws", type=int, default=4,
                        help="points per kinematic law (7 and 8)")
    parser.add_argument("--seed", type=int, default=8)
    parser.add_argument("--settings", default="RK45:1e-4,RK45:1e-5,"
                        "RK45:1e-6,RK23:1e-4,RK23:3e-5,RK23:1e-5,RK23:3e-6,"
                        "RK23:1e-6")
    parser.add_argument("--ref-rtol", type=float, default=1e-10)
    parser.add_argument("--check-rtol", type=float, default=1e-9)
    parser.add_argument("--nlsys", type=int, default=10,
                        help="points of the Fig. 3 box also run on the "
                             "loop written as plain ct.nlsys blocks")
    parser.add_argument("--json", help="write the per-point figures here")
    parser.add_argument("--record", action="store_true",
                        help="write the summary to benchmarks/results/"
                             "convergence_map.json (the docs' benchmarks "
                             "page)")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    settings = [BASELINE] + [(m, float(t)) for m, t in
                             (item.split(":") for item in
                              args.settings.split(","))]
    pts = points(args.dynamic, args.obstacle, args.laws, args.seed)
    compiled = {}
    rows = []
    for i, (label, scenario, params) in enumerate(pts):
        if label not in compiled:
            system = scenario.build()
            compiled[label] = (sb.compile(system),
                               scenario.initial_state(system))
            comp = compiled[label][0]
            for method, tol in settings:     # compile before timing
                comp.run(1.0, compiled[label][1], {}, method=method, dt=1e-3)
        comp, x0 = compiled[label]
        horizon = scenario.horizon
        ref, _ = run(scenario, comp, x0, params, "RK45", args.ref_rtol,
                     horizon)
        check, _ = run(scenario, comp, x0, params, "RK23", args.check_rtol,
                       horizon)
        shaken, _ = run(scenario, comp, x0 * (1.0 + 1e-9) + 1e-9, params,
                        "RK45", args.ref_rtol, horizon)
        fl = floors(scenario)
        row = {"label": label, "params": params, "reference": ref,
               "check": {k: relative(check[k], ref[k], fl[k])
                         for k in FIGURES},
               "sensitive": any(relative(shaken[k], ref[k], fl[k]) > 0.01
                                for k in FIGURES if k != "final_distance"),
               "settings": {}}
        for method, tol in settings:
            figs, wall = run(scenario, comp, x0, params, method, tol, horizon)
            row["settings"][f"{method}:{tol:g}"] = {
                "wall": wall, "figures": figs,
                "error": {k: relative(figs[k], ref[k], fl[k])
                          for k in FIGURES},
                "no_limit": {k: not np.isfinite(ref[k]) for k in FIGURES}}
        if label == "fig3" and sum(r["label"] == "fig3" for r in rows) < \
                args.nlsys:
            row["nlsys"] = nlsys_point(comp, x0, params, ref)
        rows.append(row)
        print(f"[{i + 1}/{len(pts)}] {label} "
              + " ".join(f"{k}={v:.3g}" for k, v in params.items()),
              flush=True)
    summary = {"points": len(rows), "settings": report(rows, settings)}
    nlsys = report_nlsys(rows)
    if nlsys:
        summary["fig3 as plain ct.nlsys blocks"] = nlsys
    if args.record:
        from _results import record

        print("wrote", record("convergence_map", summary))
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(rows, handle, indent=1, default=float)


def report(rows, settings):
    base = f"{BASELINE[0]}:{BASELINE[1]:g}"
    calm = [r for r in rows if not r["sensitive"]]
    print(f"\n{len(rows)} points; {len(rows) - len(calm)} without a converged "
          f"value (their reference moves by > 1 % under a 1e-9 perturbation "
          f"of the initial state): "
          + ", ".join(f"{r['label']} " + " ".join(
              f"{k}={v:.3g}" for k, v in r["params"].items())
              for r in rows if r["sensitive"]))
    worst_check = {k: max((r["check"][k] for r in calm), default=0.0)
                   for k in FIGURES}
    print("reference check (RK23 at --check-rtol vs the reference), worst "
          "relative gap per figure over the other points:")
    print("  " + "  ".join(f"{k}={v:.1e}" for k, v in worst_check.items()))
    print(f"\n{'setting':<12} {'cost':>6}  " + "  ".join(
        f"{k[:14]:>14}" for k in FIGURES) + "   (worst / 95th pct of "
        "relative error; n/c = no converged value)")
    out = {}
    for method, tol in settings:
        key = f"{method}:{tol:g}"
        ratios = [r["settings"][key]["wall"] / r["settings"][base]["wall"]
                  for r in rows]
        out[key] = {"median cost against rk4 1 ms": float(np.median(ratios))}
        cells = []
        for k in FIGURES:
            errs = [r["settings"][key]["error"][k] for r in calm
                    if not r["settings"][key]["no_limit"][k]]
            nc = sum(r["settings"][key]["no_limit"][k] for r in calm)
            if errs:
                cell = f"{max(errs):.1e}/{np.percentile(errs, 95):.0e}"
            else:
                cell = "-"
            cells.append(cell + (f" n/c{nc}" if nc else ""))
            out[key][f"worst relative error, {k}"] = \
                float(max(errs)) if errs else None
        print(f"{key:<12} {np.median(ratios):6.2f}  "
              + "  ".join(f"{c:>14}" for c in cells))
    print("\nerror estimate |F(tol) - F(10 tol)| against the true error of "
          "F(tol), over all points and figures with a finite true error > "
          "resolution:")
    for method, tol in settings:
        loose = f"{method}:{10 * tol:g}"
        key = f"{method}:{tol:g}"
        if loose not in rows[0]["settings"]:
            continue
        hits, ratios, missed = 0, [], []
        for r in rows:
            fl = floors_for(r["label"])
            for k in FIGURES:
                true = r["settings"][key]["error"][k]
                if not (np.isfinite(true) and true > 0):
                    continue
                est = relative(r["settings"][key]["figures"][k],
                               r["settings"][loose]["figures"][k], fl[k])
                ratios.append(est / true)
                if est >= true:
                    hits += 1
                else:
                    missed.append((r["label"], k, true, est))
        if ratios:
            print(f"  {key:<12} brackets {hits}/{len(ratios)}, median "
                  f"estimate/true {np.median(ratios):.1f}; largest missed "
                  f"true error: "
                  + (f"{max(m[2] for m in missed):.1e}" if missed else "-"))
            out[key]["estimate brackets the error"] = f"{hits}/{len(ratios)}"
    return out


_NLSYS = {}


def _timed_median(call, repeats=3):
    walls, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = call()
        walls.append(time.perf_counter() - start)
    return float(np.median(walls)), result


def nlsys_point(project, x0, params, reference) -> dict:
    """The user-written Fig. 3 loop at one point: its default run's error
    against the project's reference, its estimate, and its cost against
    the project's loop at the default."""
    if not _NLSYS:
        loop = examples.fig3_nlsys_loop()
        _NLSYS["compiled"] = sb.compile(loop)
        _NLSYS["x0"] = examples.fig3_initial_state(loop)
    user, ux0 = _NLSYS["compiled"], _NLSYS["x0"]
    scenario = scenarios.get("fig3")
    horizon = scenario.horizon
    method, tol = DEFAULT
    wall_user, figs = _timed_median(
        lambda: run(scenario, user, ux0, params, method, tol, horizon)[0])
    wall_project, _ = _timed_median(
        lambda: run(scenario, project, x0, params, method, tol, horizon)[0])
    companion, _ = run(scenario, user, ux0, params, method, 10 * tol, horizon)
    fl = floors(scenario)
    own_ref, _ = run(scenario, user, ux0, params, "RK45", 1e-10, horizon)
    return {"error": {k: relative(figs[k], reference[k], fl[k])
                      for k in NLSYS_FIGURES},
            "estimate": {k: relative(figs[k], companion[k], fl[k])
                         for k in NLSYS_FIGURES},
            "reference_gap": {k: relative(own_ref[k], reference[k], fl[k])
                              for k in NLSYS_FIGURES},
            "cost": wall_user / wall_project}


def report_nlsys(rows) -> None:
    done = [r for r in rows if "nlsys" in r and not r["sensitive"]]
    if not done:
        return None
    print(f"\nthe Fig. 3 loop as plain ct.nlsys blocks, {len(done)} points "
          f"of the box, at the default {DEFAULT[0]} rtol {DEFAULT[1]:g}:")
    print("  references (the user loop's against the project's, RK45 "
          "1e-10), worst relative gap: " + "  ".join(
              f"{k}={max(r['nlsys']['reference_gap'][k] for r in done):.1e}"
              for k in NLSYS_FIGURES))
    print("  error against the project's reference, worst: " + "  ".join(
        f"{k}={max(r['nlsys']['error'][k] for r in done):.1e}"
        for k in NLSYS_FIGURES))
    pairs = [(r["nlsys"]["error"][k], r["nlsys"]["estimate"][k])
             for r in done for k in NLSYS_FIGURES
             if r["nlsys"]["error"][k] > 0]
    hits = sum(est >= true for true, est in pairs)
    print(f"  estimate (gap to rtol {10 * DEFAULT[1]:g}) brackets the error "
          f"{hits}/{len(pairs)}"
          + (f", median estimate/true "
             f"{np.median([e / t for t, e in pairs]):.1f}" if pairs else ""))
    costs = [r["nlsys"]["cost"] for r in done]
    print(f"  cost against the project's loop at the same setting: median "
          f"{np.median(costs):.2f}x (worst {max(costs):.2f}x)")
    return {"points": len(done),
            **{f"worst relative error, {k}": max(r["nlsys"]["error"][k]
                                                 for r in done)
               for k in NLSYS_FIGURES},
            "estimate brackets the error": f"{hits}/{len(pairs)}",
            "median cost against the project's loop": float(np.median(costs)),
            "worst cost against the project's loop": float(max(costs))}


def floors_for(label: str) -> dict:
    key = {"fig3": "fig3", "fig7": "fig7"}.get(label, "fig1")
    return floors(scenarios.get(key))


if __name__ == "__main__":
    main()
