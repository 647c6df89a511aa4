"""Monte Carlo of the paper's uncertain plant (Section 3's guarantees).

Each run draws, from its own generator ``run_rng(seed, r)``:

* the true mass, uniform in the controller's bounds ``[mass_min, mass_max]``
  (the same on every axis: a point mass);
* the unknown force ``a_i sin(w t + phi_i)``: ``||a||`` uniform in
  ``[0, fbar]`` along a uniformly random direction, phases uniform in
  ``[0, 2 pi)``, so ``||f_p^u(t)|| <= ||a|| <= fbar`` at every instant;
* the target motion: its speed bound uniform in ``[0, gamma_t]`` (the
  paper's motion scaled, see ``target_speed`` in
  :mod:`smtrack_blocks.sweep.params`) and its mode phases uniform in
  ``[0, 2 pi)``.

A run *reaches* the surface if ``reaching_time <= t_max = 2 ||s(0)|| / eps``
(``reaching_time`` is the first time ``||s_new|| <= s_tol``) and stays
*within bound (16)* if ``steady_state_max_distance <= (beta + gamma_t) /
alpha``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import pandas as pd

from ..blocks import gains
from .core import (_check_chunk_size, _check_scheduler,
                   _scenario, _settings, check_trajectory_options,
                   run_sweep_table)
from .params import TARGET_SPEED, ParameterInfo
from .space import RUN_ID, _check_count, run_rng

__all__ = ["robustness", "RobustnessResult", "plot_robustness",
           "robustness_table"]


def _scalar(info: ParameterInfo, name: str) -> float:
    return float(info.default(name).reshape(-1)[0])


def robustness_table(info: ParameterInfo, runs: int, seed: int) -> pd.DataFrame:
    """The drawn parameters of ``runs`` Monte Carlo runs (see module docs)."""
    n = info.specs["disturbance_amplitude"][0].size
    modes = info.specs["target_phase"][0].size
    lo, hi = _scalar(info, "mass_min"), _scalar(info, "mass_max")
    fbar, gamma_t = _scalar(info, "fbar"), _scalar(info, "gamma_t")
    rows = []
    for r in range(runs):
        rng = run_rng(seed, r)
        row = {RUN_ID: r, "mass": rng.uniform(lo, hi)}
        direction = rng.standard_normal(n)
        direction /= max(np.linalg.norm(direction), 1e-300)
        amplitude = rng.uniform(0.0, fbar) * direction
        phase = rng.uniform(0.0, 2 * math.pi, n)
        for i in range(n):
            row[f"disturbance_amplitude[{i}]"] = float(amplitude[i])
        for i in range(n):
            row[f"disturbance_phase[{i}]"] = float(phase[i])
        row[TARGET_SPEED] = rng.uniform(0.0, gamma_t)
        for j, value in enumerate(rng.uniform(0.0, 2 * math.pi, modes)):
            row[f"target_phase[{j}]"] = float(value)
        rows.append(row)
    return pd.DataFrame(rows)


@dataclass
class RobustnessResult:
    """Outcome of :func:`robustness`.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per run: drawn parameters, metrics, ``success``,
        ``s0_norm``, ``t_max``, ``reached``, ``within_bound``.
    summary : dict
        ``runs``, ``reached``, ``within_bound``, ``both`` (counts),
        ``tracking_bound`` (16), the steady-state distance's ``min``,
        ``median``, ``p95``, ``max``, and the scenario key.
    """

    table: pd.DataFrame
    summary: dict = field(default_factory=dict)

    def plot(self, ax=None, bins: int = 30):
        """Histogram of the steady-state distance; returns the Figure."""
        return plot_robustness(self.table, self.summary, ax=ax, bins=bins)


def _summarise(table: pd.DataFrame, bound: float, key: str) -> dict:
    d = table["steady_state_max_distance"].to_numpy(float)
    finite = d[np.isfinite(d)]
    q = (lambda p: float(np.quantile(finite, p))) if finite.size else (
        lambda p: float("nan"))
    return {"scenario": key, "runs": int(len(table)),
            "reached": int(table["reached"].sum()),
            "within_bound": int(table["within_bound"].sum()),
            "both": int((table["reached"] & table["within_bound"]).sum()),
            "tracking_bound": float(bound), "min": q(0.0), "median": q(0.5),
            "p95": q(0.95), "max": q(1.0)}


def plot_robustness(table: pd.DataFrame, summary: dict | None = None,
                    ax=None, bins: int = 30):
    """Histogram of ``steady_state_max_distance`` over the Monte Carlo runs.

    Parameters
    ----------
    table : pandas.DataFrame
        :attr:`RobustnessResult.table`.
    summary : dict, optional
        :attr:`RobustnessResult.summary` (for the counts in the title).
    ax : matplotlib.axes.Axes, optional
        Where to draw (default: a new figure).
    bins : int
        Histogram bins.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(figsize=(6.4, 3.8))
    else:
        fig = ax.figure
    d = table["steady_state_max_distance"].to_numpy(float)
    d = d[np.isfinite(d)]
    ax.hist(d, bins=bins, color="tab:blue", alpha=0.8)
    if d.size:
        ax.axvline(np.median(d), color="k", ls="--", lw=1,
                   label=f"median {np.median(d):.3g}")
    ax.set_xlabel("steady-state max distance $\\|x_p - x_t\\|$ [m]")
    ax.set_ylabel("runs")
    from matplotlib.ticker import MaxNLocator

    ax.yaxis.set_major_locator(MaxNLocator(integer=True))    # whole runs
    if summary:
        ax.set_title(
            f"{summary['scenario']}: {summary['runs']} runs; reached s=0 by "
            f"t_max: {summary['reached']}, within bound (16) = "
            f"{summary['tracking_bound']:.3g}: {summary['within_bound']}",
            fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def robustness(scenario="fig3", runs: int = 200, seed: int = 0,
               scheduler=None, out=None,
               chunk_size: int | None = None, progress: bool = True, *,
               horizon: float | None = None, method: str | None = None,
               dt: float | None = None, window: float | None = None,
               delta: float = 0.1, s_tol: float = 1e-2,
               runner: Callable | None = None, trajectories: bool = False,
               trajectory_stride: int = 1) -> RobustnessResult:
    """Monte Carlo of the uncertain plant: reaching time and bound (16).

    Parameters
    ----------
    scenario : Scenario or str
        A dynamic-loop scenario (default ``'fig3'``); its bounds
        ``mass_min``, ``mass_max``, ``fbar``, ``gamma_t``, ``eps``,
        ``alpha``, ``beta`` define the draws and the checks.
    runs : int
        Number of Monte Carlo runs.
    seed : int
        Seed; run ``r`` depends on ``(seed, r)`` only.
    scheduler, out, chunk_size, progress, horizon, method, dt, window, delta,
    s_tol, runner, trajectories, trajectory_stride
        As :func:`~smtrack_blocks.sweep.sweep` (resume works the same way).

    Returns
    -------
    RobustnessResult
        ``.table``, ``.summary`` and ``.plot()`` (histogram Figure).

    Raises
    ------
    ValueError
        Bad arguments, or a scenario without the uncertain plant's
        parameters.
    """
    scenario = _scenario(scenario)
    runs = _check_count("runs", runs, 1)
    seed = _check_count("seed", seed, 0)
    settings = _settings(scenario, horizon, method, dt, window, delta, s_tol)
    chunk_size = _check_chunk_size(chunk_size)
    _check_scheduler(scheduler)
    stride = check_trajectory_options(trajectories, trajectory_stride, runner)
    system = scenario.system()
    info = ParameterInfo(system, scenario.params)
    needed = ["mass", "mass_min", "mass_max", "fbar", "gamma_t", "eps",
              "alpha", "beta", "disturbance_amplitude", "disturbance_phase",
              "target_phase"]
    missing = [n for n in needed if n not in info.specs]
    if missing or not info.has_target:
        raise ValueError(
            f"parameter 'scenario' = {scenario.key!r}: robustness needs the "
            f"dynamic loop's uncertain plant and a sum-of-sinusoids target; "
            f"missing parameters {missing or ['target_offset']}")
    table = robustness_table(info, runs, seed)
    spec = {"kind": "robustness", "runs": runs, "seed": seed}
    frame = run_sweep_table(scenario, table, info, spec, settings,
                            scheduler=scheduler, out=out,
                            chunk_size=chunk_size, progress=progress,
                            runner=runner, s0_norm=True,
                            desc=f"robustness {scenario.key}",
                            trajectory_stride=stride)
    eps = _scalar(info, "eps")
    bound = gains.tracking_bound(_scalar(info, "alpha"), _scalar(info, "beta"),
                                 _scalar(info, "gamma_t"))
    frame["t_max"] = 2.0 * frame["s0_norm"] / eps
    frame["reached"] = (frame["reaching_time"] <= frame["t_max"]).fillna(False)
    frame["within_bound"] = (frame["steady_state_max_distance"]
                             <= bound).fillna(False)
    return RobustnessResult(frame, _summarise(frame, bound, scenario.key))
