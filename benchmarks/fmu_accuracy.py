"""FMUs with events and every type, as blocks: deviation from fmpy and from
the analytic answers, per test model (the C models of tests/fmu/models).

    python benchmarks/fmu_accuracy.py

Prints, for FMI 2 and 3: the bouncing ball's located impacts against the
analytic times and its heights against fmpy's CVode (rtol 1e-10) on the
communication grid; the staircase's time events and state against the
closed form and fmpy; the counter's discrete input and termination against
the closed form; the typed model's outputs against fmpy's; the Fig. 5
pursuer against an end stop, FMU against its Python twin, with wall times.
"""

from __future__ import annotations

import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "fmu"))

import fmpy  # noqa: E402
from conftest import bounce_times  # noqa: E402
from testmodels import build_fmu  # noqa: E402

import smtrack_blocks as sb  # noqa: E402
from smtrack_blocks.blocks.rates import sampled_loop  # noqa: E402
from smtrack_blocks.blocks.sampled import end_stop_step  # noqa: E402
from smtrack_blocks.fmu import export_plant, fmu_block  # noqa: E402


def _on_grid(result, T):
    """fmpy's samples at the grid ``T`` (it also records every event,
    twice: keep the last sample of each grid time)."""
    keep = np.r_[np.diff(result["time"]) > 0, True]
    keep &= np.isin(np.round(result["time"], 9), np.round(T, 9))
    return {name: result[name][keep] for name in result.dtype.names}


def ball(path):
    block = fmu_block(path, "ME", dt=0.01)
    T = np.arange(0.0, 3.0 + 1e-9, 0.01)
    y = dict(zip(block.output_labels,
                 np.asarray(sb.simulate(block, T, initial_state=block.initial_state())
                            .outputs)))
    impacts = np.array([e.time for e in block.events
                        if e.kind == "state" and e.states_changed])
    ref = _on_grid(fmpy.simulate_fmu(
        str(path), fmi_type="ModelExchange", stop_time=3.0,
        output_interval=0.01,
        relative_tolerance=1e-10), T)
    return (f"{len(impacts)} impacts, max |t - analytic| "
            f"{np.max(np.abs(impacts - bounce_times())):.1e} s; "
            f"max |h - fmpy| {np.max(np.abs(y['h'] - ref['h'])):.1e}")


def staircase(path):
    block = fmu_block(path, "ME", dt=0.1)
    T = np.arange(0.0, 2.0 + 1e-9, 0.1)
    y = dict(zip(block.output_labels,
                 np.asarray(sb.simulate(block, T, initial_state=block.initial_state())
                            .outputs)))
    times = np.array([e.time for e in block.events
                      if e.kind == "time" and e.time <= 2.0])
    k = np.floor(T / 0.5 + 1e-9)
    exact = 0.25 * k * (k - 1) + k * (T - 0.5 * k)
    ref = _on_grid(fmpy.simulate_fmu(str(path), fmi_type="ModelExchange",
                                     stop_time=2.0, output_interval=0.1), T)
    return (f"time events max |t - k T| "
            f"{np.max(np.abs(times - 0.5 * np.arange(1, 5))):.1e} s; "
            f"max |x - exact| {np.max(np.abs(y['x'] - exact)):.1e}, "
            f"|x - fmpy| {np.max(np.abs(y['x'] - ref['x'])):.1e}")


def counter(path):
    out = []
    for interface in ("ME", "CS"):
        block = fmu_block(path, interface, dt=0.1, params={"x_stop": 0.95})
        T = np.arange(0.0, 1.0 + 1e-9, 0.1)
        k = np.where(T < 0.5, 1.0, 2.0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            x = np.asarray(sb.simulate(
                block, T, initial_state=block.initial_state(),
                inputs=np.vstack([k, 0 * T])).outputs)[0]
        exact = np.where(T <= 0.5, T, 0.5 + 2 * (T - 0.5))
        kept = np.isfinite(x)
        out.append(f"{interface}: max |x - exact| "
                   f"{np.max(np.abs(x[kept] - exact[kept])):.1e}, ends after "
                   f"t = {T[kept][-1]:.1f}")
    return "; ".join(out)


def types(path):
    block = fmu_block(path, "CS", dt=0.1)
    T = np.array([0.0, 0.1])
    labels = list(block.input_labels)
    # array inputs stay at their start (0): fmpy takes scalar start values
    values = {label: 0.0 if "[" in label else 1.0 + i
              for i, label in enumerate(labels)}
    values.update(b=1.0, mode=2.0)
    y = dict(zip(block.output_labels, np.asarray(sb.simulate(
        block, T, initial_state=block.initial_state(),
        inputs=np.array([[values[lab]] * 2 for lab in labels])).outputs)))
    start = {lab: (values[lab] if lab in ("x", "f32") else
                   True if lab == "b" else int(values[lab]))
             for lab in labels if "[" not in lab}
    ref = fmpy.simulate_fmu(str(path), fmi_type="CoSimulation",
                            stop_time=0.1, output_interval=0.1,
                            start_values=start)
    scalars = [name for name in ref.dtype.names
               if name != "time" and np.ndim(ref[name][-1]) == 0]
    gap = max(abs(float(ref[name][-1]) - y[name][-1]) for name in scalars)
    return f"{len(scalars)} scalar outputs, max |ours - fmpy| {gap:.1e}"


def wall(folder, version):
    path = export_plant(folder / f"wall{version}.fmu", fmi_version=version,
                        wall=0.6)
    dt, base = 0.01, sb.dynamic_loop(mu=0.1, gamma_t=2.0)
    plant = fmu_block(path, "ME", dt=dt, name="plant")
    x0 = sb.initial_state(base, xt=[1, 1])
    T = np.arange(0.0, 6.0 + 1e-9, dt)
    timed = {}
    runs = {}
    for label, loop in (
            ("fmu", sampled_loop(base, dt, replace={"plant": plant})),
            ("python", sampled_loop(base, dt,
                                    steps={"plant": end_stop_step(0.6)}))):
        start = time.perf_counter()
        runs[label] = sb.simulate(loop, T, initial_state=x0)
        timed[label] = time.perf_counter() - start
    i = list(runs["fmu"].output_labels).index("xp[0]")
    a, b = (np.asarray(runs[k].outputs)[i:i + 2] for k in ("fmu", "python"))
    impacts = sum(e.kind == "state" and e.states_changed
                  for e in plant.events)
    return (f"{impacts} impacts; max |xp fmu - python| "
            f"{np.max(np.abs(a - b)):.1e}; max x[0] {a[0].max():.12f}; "
            f"6 s of the loop: FMU {timed['fmu']:.1f} s, Python twin "
            f"{timed['python']:.1f} s")


def main() -> None:
    warnings.simplefilter("ignore", sb.EngineFallbackWarning)
    with tempfile.TemporaryDirectory() as temp:
        folder = Path(temp)
        for version in (2, 3):
            print(f"FMI {version}")
            for model, check in (("bouncing_ball", ball),
                                 ("staircase", staircase),
                                 ("counter", counter), ("types", types)):
                print(f"  {model:14s} {check(build_fmu(model, version, folder))}")
            print(f"  {'end stop loop':14s} {wall(folder, version)}")


if __name__ == "__main__":
    main()
