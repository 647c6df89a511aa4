"""Speed of the compiled engine, measured in one run (medians of repeats).

(a) compiled engine at its defaults (RK4, 1 ms) vs
    ``ct.input_output_response`` with python-control's defaults (RK45) on
    the same plain ``ct.interconnect`` diagram, Fig. 3 loop, 60 s;
(b) compiled engine vs the hand-fused kernel of ``fused_fig3.py`` recording
    what the engine returns (states and the 19 outputs), and states only;
(c) batch runs per second of the Fig. 3 loop (60 s, 1 ms RK4) on all cores,
    beside the hand-fused kernel's batch and the cost of the step's sines
    and tanh alone (what bounds any scalar kernel);
(d) compile latency: cold (empty cache) vs warm (second process).

Run: ``python benchmarks/engine_speed.py [--repeats 15] [--python-repeats 3]
[--batch-runs 64]``.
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
from smtrack_blocks.compiled import compile as compile_system  # noqa: E402
from smtrack_blocks.compiled import simulate_batch  # noqa: E402
from smtrack_blocks.simulate import time_grid  # noqa: E402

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


COLD_SCRIPT = """
import json, warnings
warnings.filterwarnings("ignore")
import smtrack_blocks as sb
from smtrack_blocks.compiled import compile
c = compile(sb.scenarios.SCENARIOS["fig3"].build())
print(json.dumps({"seconds": c.compile_seconds, "hit": c.cache_hit}))
"""


def compile_in_subprocess(cache: str) -> dict:
    env = {**os.environ, "SMTRACK_CACHE_DIR": cache}
    out = subprocess.run([sys.executable, "-c", COLD_SCRIPT], env=env,
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--python-repeats", type=int, default=2)
    parser.add_argument("--batch-runs", type=int, default=16)
    args = parser.parse_args()

    import fused_fig3
    import numba

    scenario = sb.scenarios.SCENARIOS["fig3"]
    sys_ = scenario.build()
    x0 = scenario.initial_state(sys_)
    T = time_grid(HORIZON, 1e-3)
    compiled = compile_system(sys_)
    print(f"Fig. 3 loop, {HORIZON:.0f} s, {numba.get_num_threads()} threads; "
          f"medians of {args.repeats} repeats\n")

    run_compiled = lambda: sb.simulate(sys_, HORIZON, x0,  # noqa: E731
                                       engine="compiled")
    run_compiled()

    # (a) python-control defaults on the plain interconnect; each python
    # run is paired with the median of `repeats` compiled runs next to it.
    run_python = lambda: ct.input_output_response(  # noqa: E731
        sys_, T, 0.0, x0, return_states=True)
    pairs = [(median_time(run_python, 1),
              median_time(run_compiled, args.repeats))
             for _ in range(args.python_repeats)]
    t_python = statistics.median(p for p, _ in pairs)
    t_compiled = statistics.median(c for _, c in pairs)
    ratio_a = statistics.median(p / c for p, c in pairs)
    print(f"(a) compiled engine (defaults: RK4, dt 1 ms)   {t_compiled*1e3:9.1f} ms")
    print(f"    ct.input_output_response (defaults: RK45) {t_python*1e3:9.1f} ms")
    print(f"    ratio python-control / compiled          {ratio_a:9.1f} x"
          f"   (target >= 300 x; median of interleaved pairs)\n")

    # (b) hand-fused kernel.  The engine's run returns states and all 19
    # outputs at every step (a TimeResponseData), so the like-for-like
    # baseline records them too; the states-only kernel is shown beside it.
    nsteps = int(round(HORIZON / 1e-3))
    fused_fig3.run(x0, fused_fig3.FIG3, 1e-3, 10)
    fused_fig3.run(x0, fused_fig3.FIG3, 1e-3, 10, True)
    X, _, Y = fused_fig3.run(x0, fused_fig3.FIG3, 1e-3, nsteps, True)
    ref = compiled.run(HORIZON, x0)
    gap = np.max(np.abs(X.T - ref.states))
    gap_y = np.max(np.abs(Y.T - ref.outputs))
    t_run, t_fused_y, ratio_y = interleaved(
        lambda: compiled.run(HORIZON, x0),
        lambda: fused_fig3.run(x0, fused_fig3.FIG3, 1e-3, nsteps, True),
        args.repeats)
    _, t_fused, ratio = interleaved(
        lambda: compiled.run(HORIZON, x0),
        lambda: fused_fig3.run(x0, fused_fig3.FIG3, 1e-3, nsteps),
        args.repeats)
    print(f"(b) hand-fused kernel recording states and the 19 outputs "
          f"(fused_fig3.py) {t_fused_y*1e3:6.1f} ms")
    print(f"    compiled engine, CompiledSystem.run       {t_run*1e3:9.1f} ms"
          f"   (max difference: states {gap:.1e}, outputs {gap_y:.1e})")
    print(f"    ratio compiled / hand-fused              {ratio_y:9.2f} x"
          f"   (target <= 1.5 x; median of interleaved pairs)")
    print(f"    hand-fused kernel recording states only   {t_fused*1e3:9.1f} ms")
    print(f"    ratio compiled / that kernel             {ratio:9.2f} x\n")

    # (c) batch throughput, beside the hand-fused kernel on all cores
    # recording nothing but the final state, and the rate of the step's
    # sines and tanh alone (an upper bound for any kernel calling them).
    rows = [{"mu": m} for m in np.linspace(0.2, 0.8, args.batch_runs)]
    simulate_batch(compiled, rows[:2], x0, horizon=1.0, progress=False)
    X0 = np.tile(x0, (len(rows), 1))
    fused_fig3.batch_final_states(X0[:2], fused_fig3.FIG3, 1e-3, 10)
    t_batch, t_fused_batch, _ = interleaved(
        lambda: simulate_batch(compiled, rows, x0, horizon=HORIZON,
                               progress=False),
        lambda: fused_fig3.batch_final_states(X0, fused_fig3.FIG3, 1e-3,
                                              nsteps),
        max(2, args.repeats // 3))
    print(f"(c) batch of {len(rows)} runs (60 s, RK4 1 ms), metrics per run "
          f"{t_batch:6.2f} s = {len(rows)/t_batch:7.1f} runs/s   "
          f"(target >= 300/s)")
    print(f"    hand-fused kernel, prange, final state only         "
          f"{t_fused_batch:5.2f} s = {len(rows)/t_fused_batch:7.1f} runs/s")
    t_bounds = []
    for with_sines in (True, False):
        fused_fig3.batch_transcendentals(2, 1e-3, 10, with_sines)
        t_bounds.append(median_time(lambda: fused_fig3.batch_transcendentals(
            len(rows), 1e-3, nsteps, with_sines), max(2, args.repeats // 3)))
    print(f"    bound: the 9 sines and 8 tanh of each step alone, prange "
          f"{t_bounds[0]:5.2f} s = {len(rows)/t_bounds[0]:7.1f} runs/s")
    print(f"    bound: the 8 tanh of each step alone, prange          "
          f"{t_bounds[1]:5.2f} s = {len(rows)/t_bounds[1]:7.1f} runs/s")
    print(f"    single-run rate x threads                 "
          f"{numba.get_num_threads()/t_run:9.1f} runs/s\n")

    # (d) compile latency
    with tempfile.TemporaryDirectory() as cache:
        cold = compile_in_subprocess(cache)
        warm = compile_in_subprocess(cache)
    print(f"(d) compile latency, cold cache (new process) {cold['seconds']:9.2f} s"
          f"   (cache hit: {cold['hit']})")
    print(f"    compile latency, warm cache (new process) {warm['seconds']:9.2f} s"
          f"   (cache hit: {warm['hit']})")
    print(f"    ratio cold / warm                        "
          f"{cold['seconds']/warm['seconds']:9.1f} x")


if __name__ == "__main__":
    main()
