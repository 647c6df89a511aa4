"""Model Exchange FMUs with events as continuous blocks on the compiled
engine: accuracy and cost, against fmpy and the sampled block, one run.

1. The bouncing ball (the test FMU of ``tests/fmu/models``, FMI 2): its
   impact times against the analytic ones, and the wall time of one 3 s
   run per impact, beside ``fmpy.simulate_fmu`` (CVode) on the same FMU,
   extracted once, at the loosest relative tolerance of 1e-10, 1e-11 and
   1e-12 whose impacts are within 1e-9 s.
2. The Fig. 5 loop with the exported plant and an end stop (``wall=``):
   the continuous ME block, its impacts located with the loop's sign
   switches, against its Python twin (the Python loop run piecewise, each
   impact found by root finding on its runs and the rebound applied by
   hand) up to the impact that pins the mass; and its wall time against
   the same loop with the sampled ME block (``dt=``).

Medians over ``--repeats``; ``--record`` writes
``benchmarks/results/fmu_events.json``.

    python benchmarks/fmu_events.py [--repeats R] [--record]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

import smtrack_blocks as sb
from smtrack_blocks.compiled import compile as compile_system
from smtrack_blocks.fmu import export_plant, fmu_block
from smtrack_blocks.fmu.crosscheck import SETUPS, SIGNALS

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "fmu"))   # the test FMUs

WALL, RESTITUTION, REST_SPEED = 0.6, 0.5, 0.01


def median_seconds(call, repeats: int) -> float:
    call()                                           # warm-up
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        call()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def impacts_of(response) -> np.ndarray:
    return np.array([t for t, _, kind in response.switching.events
                     if kind == "FMU event, states re-initialised"])


def fmpy_impacts(result) -> np.ndarray:
    same = np.diff(result["time"]) == 0
    twice = result["time"][:-1][same]
    counts = result["bounces"]
    return twice[counts[1:][same] > counts[:-1][same]]


def ball(folder: Path, repeats: int) -> dict:
    import fmpy
    from testmodels import bounce_times, build_fmu

    path = build_fmu("bouncing_ball", 2, folder)
    expected = bounce_times()
    block = fmu_block(path, "ME")
    T = np.arange(0.0, 3.0 + 1e-9, 0.01)
    ours = sb.simulate(block, T)
    error = float(np.max(np.abs(impacts_of(ours) - expected)))
    seconds = median_seconds(lambda: sb.simulate(block, T), repeats)
    unzipped = fmpy.extract(str(path), str(folder / "ball"))
    theirs = {}
    for rtol in (1e-10, 1e-11, 1e-12):
        run = lambda: fmpy.simulate_fmu(                     # noqa: E731
            unzipped, fmi_type="ModelExchange", stop_time=3.0,
            output_interval=0.01, relative_tolerance=rtol)
        found = fmpy_impacts(run())
        err = float(np.max(np.abs(found - expected))) \
            if len(found) == len(expected) else float("inf")
        theirs[rtol] = (err, median_seconds(run, repeats))
    meeting = [r for r, (err, _) in theirs.items() if err <= 1e-9]
    rtol = max(meeting) if meeting else min(theirs)
    n = len(expected)
    return {
        "impacts": n,
        "impact_time_error_s": error,
        "ours_seconds": seconds,
        "ours_ms_per_impact": 1e3 * seconds / n,
        "fmpy_rtol": rtol,
        "fmpy_impact_time_error_s": theirs[rtol][0],
        "fmpy_seconds": theirs[rtol][1],
        "fmpy_ms_per_impact": 1e3 * theirs[rtol][1] / n,
        "fmpy_by_rtol": {f"{r:g}": {"impact_time_error_s": e, "seconds": s}
                         for r, (e, s) in theirs.items()},
        "ratio_fmpy_over_ours": theirs[rtol][1] / seconds,
        "settings": "ours: sb.simulate at its defaults (RK45, rtol 1e-7, "
                    "with the error estimate's companion run); fmpy: "
                    "simulate_fmu (CVode) on the extracted FMU",
    }


def _twin(base, x0, T, rows, tolerances) -> tuple:
    """The Python loop run piecewise: each impact on the wall found by
    brentq on the runs' end times, the rebound applied to the state."""
    loop = compile_system(base)
    ix, iv = rows
    t0, x, pieces, impacts = T[0], np.array(x0, dtype=float), [], []

    def state_at(t_end, start, t_start):
        if t_end <= t_start:
            return start
        return loop.run(np.array([t_start, t_end]), start,
                        **tolerances).states[:, -1]

    def gap(t, start, t_start):
        # the wall itself, where a rebound starts, is not an impact
        return WALL - state_at(t, start, t_start)[ix] if t > t_start \
            else 1.0

    while t0 < T[-1]:
        grid = T[T > t0 + 1e-12]
        run = loop.run(np.r_[t0, grid], x, **tolerances)
        past = np.flatnonzero(WALL - run.states[ix][1:] < 0.0)
        if not past.size:
            pieces.append((grid, run.states[:, 1:]))
            break
        j = past[0]
        lo = t0 if j == 0 else grid[j - 1]
        start = x if j == 0 else run.states[:, j]
        t_hit = brentq(gap, lo, grid[j], args=(start, lo), xtol=1e-14,
                       rtol=1e-15)
        keep = grid < t_hit
        pieces.append((grid[keep], run.states[:, 1:][:, keep]))
        x = state_at(t_hit, start, lo).copy()
        speed = x[iv]
        x[ix], x[iv] = WALL, -RESTITUTION * speed
        impacts.append(t_hit)
        if RESTITUTION * speed < REST_SPEED:
            break                          # it would be pinned: stop here
        t0 = t_hit
    times = np.concatenate([p[0] for p in pieces])
    states = np.concatenate([p[1] for p in pieces], axis=1)
    return times, states, impacts


def wall_loop(folder: Path, repeats: int) -> dict:
    from smtrack_blocks.blocks.rates import sampled_loop

    path = export_plant(folder / "wall.fmu", fmi_version=2, wall=WALL,
                        wall_restitution=RESTITUTION,
                        wall_rest_speed=REST_SPEED)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        base = sb.dynamic_loop(**SETUPS["fig5"])
        plant = fmu_block(path, "ME", name="plant")
        loop = sb.dynamic_loop(**SETUPS["fig5"], plant=plant,
                               plant_signals=SIGNALS)
        sampled_plant = fmu_block(path, "ME", dt=0.01, name="plant")
        sampled = sampled_loop(base, 0.01, replace={"plant": sampled_plant})
    x0 = sb.initial_state(base, xt=[1, 1])
    T = np.arange(0.0, 4.0 + 1e-9, 0.01)
    tight = dict(rtol=1e-10, atol=1e-12)
    ours = sb.simulate(loop, T, initial_state=x0, **tight)
    labels = list(ours.state_labels)
    rows = labels.index("plant_x[0]"), labels.index("plant_v[0]")
    times, states, twin_impacts = _twin(base, x0, T, rows, tight)
    located = impacts_of(ours)
    n = len(twin_impacts)
    on = np.isin(np.round(T, 9), np.round(times, 9))
    if n:
        on &= T < twin_impacts[-1]
    deviation = float(np.max(np.abs(ours.states[:, on]
                                    - states[:, np.isin(np.round(times, 9),
                                                        np.round(T[on], 9))])))
    continuous = median_seconds(
        lambda: sb.simulate(loop, T, initial_state=x0), repeats)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sampled_seconds = median_seconds(
            lambda: sb.simulate(sampled, T, initial_state=x0), repeats)
    return {
        "impacts_compared": n,
        "impact_time_difference_s": float(np.max(np.abs(
            located[:n] - np.array(twin_impacts)))) if n else None,
        "state_difference_until_pinned": deviation,
        "continuous_seconds": continuous,
        "sampled_seconds": sampled_seconds,
        "ratio_sampled_over_continuous": sampled_seconds / continuous,
        "settings": "4 s of the Fig. 5 loop, wall at x0 = 0.6; accuracy at "
                    "rtol 1e-10 (both), speed at the defaults; the sampled "
                    "block dt = 0.01 (it integrates the FMU with scipy)",
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--record", action="store_true")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        figures = {"bouncing_ball": ball(folder, args.repeats),
                   "fig5_wall": wall_loop(folder, args.repeats)}
    for part, values in figures.items():
        print(part)
        for key, value in values.items():
            if not isinstance(value, dict):
                print(f"  {key}: {value}")
    if args.record:
        from _results import record

        print(record("fmu_events", figures, argv))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
