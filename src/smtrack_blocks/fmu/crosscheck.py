"""Closed-loop cross-check: the paper's dynamic loop, Python plant vs FMU.

For each set-up (Fig. 3: mu = 0.5, Fig. 5: mu = 0.1; gamma_t = 2, target at
[1, 1], pursuer at rest at the origin) four runs share the controller:

* ``python``: the continuous loop with :func:`~smtrack_blocks.point_mass_plant`
  (fixed-step RK4, step ``dt``), the reference;
* ``ME``: the same loop with the FMU's Model Exchange interface as plant;
* ``sampled``: every block sampled at ``dt`` (input held), the plant by its
  exact held-input step;
* ``CS``: the sampled loop with the FMU's Co-Simulation interface as plant.

Reported per comparison: the largest deviation of the pursuer position
(max over time of the per-axis maximum) and of the steady-state distance
(mean distance over the last ``window`` seconds).  ME vs python and CS vs
sampled compare the same numerical scheme, so they measure the FMU; CS vs
python adds the sample-and-hold of the controller, and with the paper's sign
switching at the filter input it is bounded by the chattering band, not
by dt.
"""

from __future__ import annotations

import tempfile
import warnings
from pathlib import Path

import numpy as np

from ..framework.checks import check_positive, check_window

__all__ = ["crosscheck", "SETUPS", "run_setup"]

SETUPS = {"fig3": {"mu": 0.5, "gamma_t": 2.0},
          "fig5": {"mu": 0.1, "gamma_t": 2.0}}
SIGNALS = {"u": "u", "xp": "x", "vp": "v"}


def _loop_response(sys, timepts, x0):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)   # unused target outputs
        from ..simulation.runs import simulate
        # the default engine: the compiled one for the Python plant and the
        # FMU alike (its FMI calls made from the kernel), so that the two
        # differ by the plant alone; a sampled loop runs as its map
        return simulate(sys, timepts, initial_state=x0,
                        dt=float(timepts[1] - timepts[0]))


def _xp_and_distance(response):
    labels = list(response.output_labels)
    n = sum(1 for lab in labels if lab.startswith("xp["))
    i = labels.index("xp[0]")
    xp = np.asarray(response.outputs)[i:i + n]
    d = np.asarray(response.outputs)[labels.index("distance")]
    return xp, d


def run_setup(fmu_path, setup: str, horizon: float, dt: float,
              interfaces=("ME", "CS")) -> dict:
    """The responses of one set-up: keys 'python', 'sampled', 'ME', 'CS'."""
    from ..paper import loops
    from ..blocks.rates import sampled_loop
    from ..blocks.sampled import point_mass_exact_step
    from ..framework.arguments import time_grid
    from .block import fmu_block

    if setup not in SETUPS:
        raise ValueError(f"setup = {setup!r} must be one of {sorted(SETUPS)}")
    timepts = time_grid(horizon, dt)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        base = loops.dynamic_loop(**SETUPS[setup])
    x0 = loops.initial_state(base, xt=[1.0, 1.0])
    out = {"python": _loop_response(base, timepts, x0)}
    if "ME" in interfaces:
        me = fmu_block(fmu_path, "ME", name="plant")
        loop = loops.dynamic_loop(**SETUPS[setup], plant=me,
                                  plant_signals=SIGNALS)
        out["ME"] = _loop_response(loop, timepts, x0)
    if "CS" in interfaces:
        sampled = sampled_loop(base, dt, steps={"plant": point_mass_exact_step})
        out["sampled"] = _loop_response(sampled, timepts, x0)
        cs = fmu_block(fmu_path, "CS", dt=dt, name="plant")
        out["CS"] = _loop_response(sampled_loop(base, dt, replace={"plant": cs}),
                                   timepts, x0)
    return out


def crosscheck(fmu_path=None, setups=("fig3", "fig5"), horizon: float = 60.0,
               dt: float = 1e-3, window: float = 10.0, fmi_version: int = 2,
               interfaces=("ME", "CS"), progress: bool = False):
    """Run the dynamic loop with the Python plant and with the FMU plant.

    Parameters
    ----------
    fmu_path : path-like, optional
        FMU of the plant (default: export one with
        :func:`~smtrack_blocks.fmu.export_plant` to a temporary folder).
    setups : sequence of {'fig3', 'fig5'}
        Paper set-ups to run.
    horizon : float
        Simulated time in seconds (the paper: 60).
    dt : float
        RK4 step and Co-Simulation communication step.
    window : float
        Steady-state window (last ``window`` seconds).
    fmi_version : {2, 3}
        FMI version of the exported FMU when ``fmu_path`` is None.
    interfaces : sequence of {'ME', 'CS'}
        Which FMU interfaces to check.
    progress : bool
        Show a progress bar.

    Returns
    -------
    pandas.DataFrame
        One row per comparison: ``setup``, ``fmu``, ``reference``,
        ``max_position_deviation``, ``steady_state_distance_fmu``,
        ``steady_state_distance_reference``, ``steady_state_deviation``.
    """
    import pandas as pd
    from tqdm.auto import tqdm

    check_positive("dt", dt)
    check_window(window, horizon)       # names the horizon's own mistake
    bad = set(interfaces) - {"ME", "CS"}
    if bad or not interfaces:
        raise ValueError(f"interfaces = {interfaces!r} must be a non-empty "
                         f"subset of ('ME', 'CS')")
    rows = []
    with tempfile.TemporaryDirectory(prefix="smtrack_crosscheck_") as tmp:
        if fmu_path is None:
            from .export import export_plant
            fmu_path = export_plant(Path(tmp) / "plant.fmu",
                                    fmi_version=fmi_version)
        for setup in tqdm(list(setups), desc="crosscheck", disable=not progress):
            runs = run_setup(fmu_path, setup, horizon, dt, interfaces)
            pairs = [("ME", "python")] * ("ME" in runs) + [
                ("CS", "sampled"), ("CS", "python")] * ("CS" in runs)
            for fmu_run, ref in pairs:
                xp_f, d_f = _xp_and_distance(runs[fmu_run])
                xp_r, d_r = _xp_and_distance(runs[ref])
                t = np.asarray(runs[ref].time)
                tail = t >= t[-1] - window - 1e-12
                ss_f, ss_r = float(d_f[tail].mean()), float(d_r[tail].mean())
                rows.append({
                    "setup": setup, "fmu": fmu_run, "reference": ref,
                    "max_position_deviation": float(np.abs(xp_f - xp_r).max()),
                    "steady_state_distance_fmu": ss_f,
                    "steady_state_distance_reference": ss_r,
                    "steady_state_deviation": abs(ss_f - ss_r)})
    return pd.DataFrame(rows)
