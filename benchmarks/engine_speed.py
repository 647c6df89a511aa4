"""Speed of the compiled engine against honest baselines, in one run.

Every ratio is measured in this run, on the Fig. 3 loop (60 s), and every
baseline is labelled with its error against the converged reference (the
compiled engine's located RK45 at rtol 1e-10, computed here too): the
largest relative error over the figures of ``metrics.summary``.

(a) one run at the compiled engine's defaults (RK45 with located
    switching instants, rtol 1e-7), alone and with its error-estimating
    companion, against ``ct.input_output_response`` on the same plain
    interconnect at python-control's cheapest setting within 2 % of the
    converged figures (``--python-method``/``--python-rtol``, default LSODA
    at 1e-6: ``benchmarks/python_control_settings.py`` measured it within
    0.25 % on all eight figures, while RK23 at 1e-6 and RK45 at 1e-7 miss
    the final distance by 2.0 and 2.3 %), at python-control's
    defaults (RK45, rtol 1e-3) and at the python-control engine's default
    (RK4, 1 ms);
(b) per-call overhead: ``sb.simulate(scenario, engine='compiled')`` at
    RK4 1 ms, warm and called repeatedly, against the hand-fused kernel of
    ``fused_fig3.py`` recording the same states and 19 outputs on the same
    grid; and the default ``sb.simulate(scenario, engine='compiled')``;
(c) batch runs per second at the default accuracy, with and without the
    error estimates, and the batch rows' error against the reference;
(d) compile latency: the adaptive library (C, built at install), a new
    diagram, and a second process (warm cache).

Run: ``python benchmarks/engine_speed.py [--repeats 9] [--python-repeats 2]
[--batch-runs 32]``.  Ratios are medians of interleaved pairs (the
machine's speed drifts by +-30 %).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
warnings.filterwarnings("ignore")

import control as ct  # noqa: E402

import smtrack_blocks as sb  # noqa: E402
from smtrack_blocks import metrics  # noqa: E402
from smtrack_blocks.compiled import compile as compile_system  # noqa: E402
from smtrack_blocks.simulation.batches import simulate_batch  # noqa: E402
from smtrack_blocks.framework.arguments import time_grid  # noqa: E402

HORIZON = 60.0


def median_time(func, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        func()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def interleaved(func, baseline, repeats: int) -> tuple[float, float, float]:
    """Median times of ``func`` and ``baseline`` run in alternation, and the
    median of the per-pair ratios (robust to the machine's speed drifting)."""
    a, b = [], []
    for _ in range(repeats):
        a.append(median_time(func, 1))
        b.append(median_time(baseline, 1))
    ratios = [x / y for x, y in zip(a, b)]
    return statistics.median(a), statistics.median(b), statistics.median(ratios)


def worst_error(figures: dict, reference: metrics.Figures) -> float:
    """Largest relative error over the figures (a gap within a figure's
    resolution counts as zero)."""
    worst = 0.0
    for name, ref in reference.items():
        value = figures[name]
        if not (np.isfinite(ref) and np.isfinite(value)):
            worst = max(worst, 0.0 if value == ref else np.inf)
            continue
        gap = abs(value - ref)
        if gap > 1.0001 * reference.resolution[name]:
            worst = max(worst, gap / max(abs(ref),
                                         reference.resolution[name]))
    return worst


COLD_SCRIPT = """
import json, time, warnings
warnings.filterwarnings("ignore")
start = time.perf_counter()
from smtrack_blocks.compiled.integrators import c_library
c_library.library()             # the C integrators, built at install
library = time.perf_counter() - start
import smtrack_blocks as sb
from smtrack_blocks.compiled import compile
c = compile(sb.scenarios.SCENARIOS["fig3"].build())
print(json.dumps({"library": library, "seconds": c.compile_seconds,
                  "hit": c.cache_hit}))
"""


def compile_in_subprocess(cache: str) -> dict:
    env = {**os.environ, "SMTRACK_CACHE_DIR": cache}
    out = subprocess.run([sys.executable, "-c", COLD_SCRIPT], env=env,
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("--python-repeats", type=int, default=2)
    parser.add_argument("--batch-runs", type=int, default=32)
    parser.add_argument("--python-method", default="LSODA")
    parser.add_argument("--python-rtol", type=float, default=1e-6)
    parser.add_argument("--skip-cold", action="store_true",
                        help="skip (d), which compiles the library anew")
    parser.add_argument("--only-cold", action="store_true",
                        help="run (d) only")
    args = parser.parse_args()
    if args.only_cold:
        compile_latency()
        return

    import fused_fig3
    import numba

    scenario = sb.scenarios.SCENARIOS["fig3"]
    sys_ = scenario.build()
    x0 = scenario.initial_state(sys_)
    T = time_grid(HORIZON, 1e-3)
    compiled = compile_system(sys_)
    window = scenario.window
    print(f"Fig. 3 loop, {HORIZON:.0f} s, {numba.get_num_threads()} threads; "
          f"medians of {args.repeats} repeats\n")

    def figures(resp):
        return metrics.summary(resp, window=window, warn=False)

    reference = figures(compiled.run(T, x0, rtol=1e-10, atol=1e-12))

    # (a) one run: ours at the defaults vs python-control's settings
    ours = lambda: compiled.run(T, x0)  # noqa: E731
    ours_estimated = lambda: sb.simulate(  # noqa: E731
        sys_, HORIZON, initial_state=x0, engine="compiled")
    err_ours = worst_error(figures(ours()), reference)
    est = figures(ours_estimated())
    python = {
        f"cheapest within 2 %: {args.python_method}, rtol "
        f"{args.python_rtol:g}": dict(
            solve_ivp_method=args.python_method,
            solve_ivp_kwargs={"rtol": args.python_rtol,
                              "atol": args.python_rtol * 1e-2}),
        "python-control's defaults: RK45, rtol 1e-3": {},
        "the python-control engine's default: RK4, 1 ms": dict(
            solve_ivp_method=sb.solvers.METHODS["rk4"],
            solve_ivp_kwargs={"first_step": 1e-3}),
    }
    t_ours = median_time(ours, args.repeats)
    t_est = median_time(ours_estimated, args.repeats)
    print(f"(a) compiled, defaults (RK45, rtol 1e-7, located switching) "
          f"{t_ours * 1e3:8.1f} ms   error {err_ours:.1e}")
    print(f"    ... with the error estimate (companion at 1e-6)      "
          f"{t_est * 1e3:8.1f} ms   largest estimate "
          f"{max(v / abs(est[k]) for k, v in est.error.items() if est[k] and np.isfinite(v)):.1e}")
    plain = sb.ordered(sys_)
    for label, kwargs in python.items():
        run = lambda kw=kwargs: ct.input_output_response(  # noqa: E731
            plain, T, 0.0, x0, return_states=True, **kw)
        pairs, err = [], None
        for _ in range(args.python_repeats):
            start = time.perf_counter()
            resp = run()
            t_py = time.perf_counter() - start
            pairs.append((t_py, median_time(ours, 3)))
            err = worst_error(figures(resp), reference)
        t_py = statistics.median(p for p, _ in pairs)
        ratio = statistics.median(p / o for p, o in pairs)
        print(f"    python-control, {label:<46} {t_py:8.2f} s    error "
              f"{err:.1e}   ratio to ours {ratio:7.0f} x")
    print()

    # (b) per-call overhead on the same scheme as the hand-fused kernel
    nsteps = int(round(HORIZON / 1e-3))
    fused_fig3.run(x0, fused_fig3.FIG3, 1e-3, 10, True)
    call = lambda: sb.simulate(scenario, engine="compiled",  # noqa: E731
                               method="rk4", error_estimate=False)
    call()
    t_call, t_fused, ratio = interleaved(
        call, lambda: fused_fig3.run(x0, fused_fig3.FIG3, 1e-3, nsteps, True),
        args.repeats)
    default_call = lambda: sb.simulate(scenario,  # noqa: E731
                                       engine="compiled")
    t_default = median_time(default_call, args.repeats)
    print(f"(b) sb.simulate(scenarios.get('fig3'), engine='compiled', "
          f"method='rk4', error_estimate=False) {t_call * 1e3:7.1f} ms")
    print(f"    hand-fused RK4 kernel recording states and 19 outputs, "
          f"same grid (fused_fig3.py)     {t_fused * 1e3:7.1f} ms")
    print(f"    ratio                                                  "
          f"                          {ratio:7.2f} x  (target <= 1.2 x)")
    print(f"    sb.simulate(scenarios.get('fig3'), engine='compiled') at "
          f"the defaults, with estimate {t_default * 1e3:7.1f} ms\n")

    # (c) batch at the default accuracy
    masses = np.linspace(0.5, 1.5, args.batch_runs)
    rows = [{"mass": float(m)} for m in masses]
    # warm (a window shorter than the 1 s run, which the checks demand)
    simulate_batch(compiled, rows[:2], x0, horizon=1.0, window=0.5,
                   progress=False)
    for estimate in (False, True):
        t_batch = median_time(lambda: simulate_batch(
            compiled, rows, x0, horizon=HORIZON, progress=False,
            error_estimate=estimate), max(2, args.repeats // 3))
        print(f"(c) batch of {len(rows)} runs at the defaults"
              f"{' with error estimates' if estimate else '':<22} "
              f"{t_batch:6.2f} s = {len(rows) / t_batch:6.1f} runs/s")
    t_rk4 = median_time(lambda: simulate_batch(
        compiled, rows, x0, horizon=HORIZON, progress=False, method="rk4",
        error_estimate=False), max(2, args.repeats // 3))
    print(f"    the same batch at RK4 1 ms (the old default)          "
          f"{t_rk4:6.2f} s = {len(rows) / t_rk4:6.1f} runs/s")
    table = simulate_batch(compiled, rows, x0, horizon=HORIZON,
                           progress=False, window=window)
    rk4 = simulate_batch(compiled, rows, x0, horizon=HORIZON, progress=False,
                         window=window, method="rk4", error_estimate=False)
    worst_rows, worst_rk4 = 0.0, 0.0
    for i, row in enumerate(rows):
        ref = figures(compiled.run(T, x0, row, rtol=1e-10, atol=1e-12))
        worst_rows = max(worst_rows, worst_error(
            {k: table.loc[i, k] for k in ref}, ref))
        worst_rk4 = max(worst_rk4, worst_error(
            {k: rk4.loc[i, k] for k in ref}, ref))
    print(f"    largest relative error of a row (any figure) against the "
          f"reference: defaults {worst_rows:.1e}, RK4 1 ms {worst_rk4:.1e}; "
          f"rows within tolerance {int(table['within_tolerance'].sum())}/"
          f"{len(rows)}\n")

    if not args.skip_cold:
        compile_latency()


def compile_latency() -> None:
    """(d): an empty cache, then a warm one, each in a new process."""
    with tempfile.TemporaryDirectory() as cache:
        cold = compile_in_subprocess(cache)
        warm = compile_in_subprocess(cache)
    print(f"(d) empty cache, new process: adaptive library (C) loaded in "
          f"{cold['library']:6.2f} s, then the Fig. 3 diagram "
          f"{cold['seconds']:6.2f} s")
    print(f"    warm cache, new process:  adaptive library "
          f"{warm['library']:6.2f} s, Fig. 3 diagram {warm['seconds']:6.2f} s"
          f" (cache hit: {warm['hit']})")


if __name__ == "__main__":
    main()
