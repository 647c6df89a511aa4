"""A batch run one at a time, for diagrams the parallel kernel cannot take.

:func:`~smtrack_blocks.simulation.batches.simulate_batch` runs its runs as threads of
one ``prange`` kernel.  Two kinds of diagram cannot go there:

* a diagram with a block numba cannot compile (or an algebraic loop):
  each run goes through python-control's engine;
* a diagram with an FMU block, which holds one FMU instance that cannot
  run on several threads at once: each run goes through the compiled
  single-run engine, which calls the instance from its kernel.

Either way every run is ``sb.simulate`` with the batch's settings and its
figures are :func:`smtrack_blocks.metrics.summary`'s, so the table has the
columns of the parallel batch.  Every row's parameters and initial state
are checked before the first run.
"""

from __future__ import annotations

import warnings

import numpy as np

from ..framework.arguments import check_initial_state, check_params
from .batch_results import BatchTrajectories, check_trajectory_memory
from ..compiled.integrators.metric_accumulators import METRIC_NAMES

__all__ = ["run_one_by_one"]


def run_one_by_one(system, rows: list[dict], initial_states, *, engine: str,
                   timepts, horizon, default_x0, scenario_params: dict,
                   method, dt, rtol, atol, max_step, window, delta, s_tol,
                   error_estimate, figure_rtol, return_trajectories,
                   max_memory, progress):
    """``simulate_batch``'s table (and trajectories), one ``simulate`` per
    row on ``engine``; the other arguments are ``simulate_batch``'s."""
    import pandas as pd
    from tqdm.auto import tqdm

    from ..metrics import ConvergenceWarning
    from .runs import EngineFallbackWarning, simulate

    nruns = len(rows)
    X0 = _initial_states(system, initial_states, nruns, default_x0)
    merged = []
    for r, row in enumerate(rows):
        try:
            merged.append(check_params(system, {**scenario_params, **row}))
        except (TypeError, ValueError) as err:
            raise type(err)(f"run {r}: {err}") from None
    T = _output_times(system, horizon if timepts is None else timepts,
                      engine, method, dt, rtol, atol)
    if return_trajectories:
        check_trajectory_memory(nruns, T.size,
                                system.nstates + system.noutputs, max_memory)
    settings = dict(engine=engine, method=method, dt=dt, rtol=rtol,
                    atol=atol, max_step=max_step,
                    error_estimate=error_estimate)
    table_rows, responses, failed = [], [], []
    with tqdm(total=nruns, disable=not progress, desc="runs",
              unit="run") as bar:
        for r in range(nruns):
            try:
                with warnings.catch_warnings():
                    # said once for the batch, not once per run
                    warnings.simplefilter("ignore", EngineFallbackWarning)
                    response = simulate(system, T, initial_state=X0[r],
                                        params=merged[r], **settings)
            except Exception as err:      # an FMU's error, a solver's
                # the run fails, not the batch: the other rows are kept
                failed.append(f"run {r}: {type(err).__name__}: {err}")
                response = None
            table_rows.append(_row(rows[r], response, window, delta, s_tol,
                                   figure_rtol, error_estimate))
            if return_trajectories:
                responses.append(response)
            bar.update(1)
    table = pd.DataFrame(table_rows)
    table.index.name = "run"
    if failed:
        warnings.warn(f"{len(failed)} of {nruns} runs failed (success "
                      f"False, figures NaN): " + "; ".join(failed[:3])
                      + (" ..." if len(failed) > 3 else ""), RuntimeWarning,
                      stacklevel=3)
    beyond = int((~table["within_tolerance"]).sum()) if error_estimate else 0
    if beyond:
        warnings.warn(
            f"{beyond} of {nruns} runs have figures whose error estimate "
            f"exceeds figure_rtol = {figure_rtol:g} (column "
            f"'within_tolerance'); tighten rtol or the step",
            ConvergenceWarning, stacklevel=3)
    if not return_trajectories:
        return table
    nan_x = np.full((system.nstates, T.size), np.nan)
    nan_y = np.full((system.noutputs, T.size), np.nan)
    states = np.stack([nan_x if resp is None else
                       np.reshape(resp.states, nan_x.shape)
                       for resp in responses])
    outputs = np.stack([nan_y if resp is None else
                        np.reshape(resp.outputs, nan_y.shape)
                        for resp in responses])
    return table, BatchTrajectories(T, states, outputs, None,
                                    [dict(m) for m in merged], responses)


def _row(overrides: dict, response, window, delta, s_tol, figure_rtol,
         error_estimate: bool) -> dict:
    """One table row: the overrides, ``success``, the figures (NaN for a
    run that raised) and, with ``error_estimate``, their errors and
    ``within_tolerance``."""
    from ..metrics import first_non_finite, summary

    row = dict(overrides)
    row["success"] = response is not None and \
        first_non_finite(response) is None
    figures = None if response is None else summary(
        response, window, delta, s_tol, rtol=figure_rtol, warn=False)
    for name in METRIC_NAMES:
        row[name] = np.nan if figures is None else figures[name]
    if error_estimate:
        for name in METRIC_NAMES:
            row[f"{name}_error"] = np.nan if figures is None else \
                figures.error.get(name, np.nan)
        row["within_tolerance"] = row["success"] and all(
            value is not False
            for value in figures.within_tolerance.values())
    return row


def _output_times(system, grid, engine, method, dt, rtol, atol):
    """The time points every run returns (``simulate``'s rules), so that the
    memory of the trajectories is known before the first run."""
    from ..framework import numerics
    from ..framework.arguments import (discrete_times, evaluation_times,
                                       is_discrete)
    from .runs import DEFAULT_DT

    if grid is None:
        raise ValueError("give 'timepts' or 'horizon'")
    if is_discrete(system):
        return discrete_times(grid, system, dt)
    method, _, _ = numerics.default_settings(engine, method, rtol, atol)
    return evaluation_times(grid, DEFAULT_DT if dt is None else dt, method)


def _initial_states(system, initial_states, nruns: int, default) -> np.ndarray:
    """One checked initial state per run (default: ``default``, else the
    diagram's own default initial state)."""
    if initial_states is None:
        x = check_initial_state(system, default)
        return np.broadcast_to(x, (nruns, x.shape[0]))
    X0 = np.asarray(initial_states, dtype=float)
    if X0.ndim == 1:
        X0 = np.broadcast_to(X0, (nruns, X0.shape[0]))
    out = []
    for r, x in enumerate(X0):
        try:
            out.append(check_initial_state(system, x))
        except (TypeError, ValueError) as err:
            raise ValueError(f"parameter 'initial_states' row {r}: {err}") \
                from None
    return np.array(out)
