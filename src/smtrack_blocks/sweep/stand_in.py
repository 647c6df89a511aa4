"""A cheap deterministic stand-in for the batch engine, for testing sweeps.

:func:`formula_runner` has the signature of
``smtrack_blocks.simulation.batches.simulate_batch`` but computes each "metric" as a
closed-form function of the run's parameter values, initial state and
settings, so sweep machinery (chunking, seeding, Dask, resume) can be tested
in milliseconds and on any worker that can import this package.  Its numbers
mean nothing physically.
"""

from __future__ import annotations

import time
from types import SimpleNamespace
from typing import Mapping, Sequence

import numpy as np
import pandas as pd

from ..metrics import FIGURE_NAMES

__all__ = ["formula_runner", "METRICS"]

METRICS = FIGURE_NAMES       # the columns a runner returns


def _fingerprint(params: Mapping, x0: np.ndarray) -> float:
    # Every value moves the result, with a weight per name, so two runs that
    # differ in any parameter get different rows.
    total = 0.0
    for k, name in enumerate(sorted(params)):
        values = np.asarray(params[name], float).reshape(-1)
        weights = np.arange(1, values.size + 1)
        total += (k + 1.37) * float(np.dot(weights, values))
    return total + 0.01 * float(np.dot(np.arange(1, x0.size + 1), x0))


def formula_runner(system, params: Sequence[Mapping] | pd.DataFrame,
                   initial_states=None, timepts=60.0, method=None,
                   dt: float = 1e-3, window: float = 20.0, delta: float = 0.1,
                   s_tol: float = 1e-2, return_trajectories: bool = False,
                   delay: float = 0.0, log: str | None = None
                   ) -> pd.DataFrame:
    """Metrics as formulas of the parameters (signature of ``simulate_batch``).

    Parameters
    ----------
    system : object
        Ignored (the loop or compiled kernel).
    params : list of dict or DataFrame
        Overrides, one per run.
    initial_states : array_like (R, nstates), optional
        Initial states.
    timepts, method, dt, window, delta, s_tol, return_trajectories
        As ``simulate_batch``; ``timepts``, ``dt``, ``window`` enter the
        formulas.  With ``return_trajectories``, also an object with
        ``time``, ``states`` and ``outputs`` shaped as
        ``simulate_batch``'s, sinusoids of the run's fingerprint.
    delay : float
        Seconds to sleep per call (to make a chunk last, e.g. to kill a
        worker while it runs).
    log : str, optional
        A file to which each call appends one line, its number of runs
        (``O_APPEND``, so processes and workers may share it): tests count
        the runs a sweep computed, wherever they ran.

    Returns
    -------
    pandas.DataFrame or (pandas.DataFrame, SimpleNamespace)
        The metric columns and ``success``, one row per run (and the
        trajectories with ``return_trajectories``).
    """
    if isinstance(params, pd.DataFrame):
        params = params.to_dict("records")
    params = list(params)
    x0s = (np.zeros((len(params), 1)) if initial_states is None
           else np.asarray(initial_states, float))
    if delay:
        time.sleep(delay)
    if log is not None:
        with open(log, "a") as file:       # one short write: atomic
            file.write(f"{len(params)}\n")
    horizon = float(np.max(timepts))
    rows = []
    for p, x0 in zip(params, x0s):
        f = _fingerprint(p, x0) + horizon / 1000.0 + dt + window / 100.0
        rows.append({
            "final_distance": abs(np.sin(f)),
            "steady_state_max_distance": abs(np.sin(f)) + 0.1,
            "steady_state_mean_distance": abs(np.sin(f)) / 2,
            "capture_time": abs(np.cos(f)) * horizon,
            "reaching_time": abs(np.sin(2 * f)) * 10,
            "switch_rate": abs(f) % 97.0,
            "s_rms": abs(np.cos(3 * f)),
            "control_energy": f * f,
            "success": bool(np.sin(f) < 0.9),
        })
    table = pd.DataFrame(rows, columns=[*METRICS, "success"])
    if not return_trajectories:
        return table
    # trajectories as formulas too: signal j of run r at time t is
    # sin(f_r + t + j), on the grid of spacing dt
    t = np.linspace(0.0, horizon, int(round(horizon / dt)) + 1)
    f = np.array([_fingerprint(p, x0) for p, x0 in zip(params, x0s)])
    nx, ny = system.nstates, system.noutputs
    signals = np.sin(f[:, None, None] + t[None, None, :]
                     + np.arange(nx + ny)[None, :, None])
    return table, SimpleNamespace(time=t, states=signals[:, :nx],
                                  outputs=signals[:, nx:])
