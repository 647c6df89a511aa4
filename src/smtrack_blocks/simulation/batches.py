"""Many runs of one compiled diagram, in parallel over the cores.

:func:`simulate_batch` validates every parameter set and initial state in
Python first (errors name the run, the parameter, the value and the rule),
then hands all of them to one numba ``prange`` kernel that integrates the
runs on all cores and accumulates the figures of
:func:`smtrack_blocks.metrics.summary` as it goes, so no trajectory has to
be kept unless asked for.  The default method is the engine's (adaptive,
with located switching instants; see :mod:`smtrack_blocks.framework.numerics`), and
with ``error_estimate=True`` (the default) every run also runs its
companion, so every row carries the error of each figure.
"""

from __future__ import annotations

import time
import warnings
from typing import Mapping

import numpy as np

from ..framework import numerics
from ..framework.arguments import sized_inputs
from ..framework.checks import check_number
from ..framework.run_setup import run_setup_of
from ..compiled.integrators.c_library import METHODS as ADAPTIVE_METHODS
from ..compiled.integrators.c_library import interruptible, stop_flag_array
from .batch_results import BatchTrajectories, check_trajectory_memory
from ..compiled.runtime.kernel_cache import quiet_first_class
from ..compiled.engine import (CompiledSystem, _nacc, _tolerances,
                               compiled_for, resolve_method)
from ..compiled.graph.analysis import UnsupportedBlockError, analyse
from ..compiled.lanes.batch_kernel import LANES
from ..compiled.integrators.metric_accumulators import (METRIC_NAMES,
                                                        SCALE_NAMES)

__all__ = ["simulate_batch", "BatchTrajectories", "DEFAULT_MAX_MEMORY"]

# Fewest runs of a batch that runs in lanes by default (simulate_batch(
# lanes=None)): one group of lanes, on one core, is still several times
# one run per thread on all of them (benchmarks/lane_speed.py --runs 64:
# 4.3-5.6x at RK4).  A sweep's default chunk
# (sweep.DEFAULT_CHUNK_SIZE) is two groups, one per core here.
LANE_MIN_RUNS = 64
# Lanes a batch has not compiled yet are compiled by default only when the
# time they save is predicted to repay their compile: their speed-up over
# one run per thread, and their compile as a multiple of the kernel's
# predicted compile (engine_choice.predicted_compile_seconds), by method
# family (benchmarks/lane_speed.py and first_answer.py: Fig. 3, 8-10x
# and 2.2x; lanes 27-30 s and 18-24 s against a kernel of ~4 s).
LANE_SPEEDUP = {"fixed": 8.0, "adaptive": 2.0}
LANE_COMPILE_FACTOR = {"fixed": 5.0, "adaptive": 4.0}

DEFAULT_MAX_MEMORY = 2 * 1024 ** 3


def _rows(params, nruns: int | None, defaults=None) -> list[dict]:
    """One dict of overrides per run.  A key some rows give and others do
    not is filled in from ``defaults`` (the diagram's), so that the table
    shows the value each run ran with, not NaN."""
    rows = _given_rows(params, nruns)
    keys = set().union(*rows) if rows else set()
    if defaults and any(set(row) != keys for row in rows):
        rows = [{**{k: defaults[k] for k in keys - set(row)
                    if k in defaults}, **row} for row in rows]
    return rows


def _defaults(system, scenario_params) -> dict:
    """The values a run takes for a parameter its row does not give."""
    diagram = getattr(system, "system", system)      # a CompiledSystem's
    return {**(getattr(diagram, "params", None) or {}), **scenario_params}


def _given_rows(params, nruns: int | None) -> list[dict]:
    if params is None:
        return [{} for _ in range(nruns or 1)]
    try:
        import pandas as pd
    except ImportError:  # pragma: no cover - pandas is a dependency
        pd = None
    if pd is not None and isinstance(params, pd.DataFrame):
        return [dict(row) for row in params.to_dict(orient="records")]
    if isinstance(params, Mapping):
        raise TypeError("parameter 'params' must be a list of dicts or a "
                        "pandas DataFrame (one row per run), not one dict")
    rows = list(params)
    for i, row in enumerate(rows):
        if not isinstance(row, Mapping):
            raise TypeError(f"params row {i} = {row!r} must be a dict of "
                            f"parameter overrides")
    return [dict(row) for row in rows]


def _pack_rows(compiled: CompiledSystem, rows: list[dict]) -> np.ndarray:
    PP = np.empty((len(rows), compiled.packed_size))
    memo: dict = {}
    blocks: dict = {}           # each block's packing, by its values
    for i, row in enumerate(rows):
        key = repr(sorted((k, np.asarray(v).tolist()) for k, v in row.items()))
        if key in memo:
            PP[i] = memo[key]
            continue
        try:
            PP[i] = memo[key] = compiled.pack(row, memo=blocks)
        except (ValueError, TypeError) as err:
            raise type(err)(f"params row {i}: {err}") from None
    return PP


def _initial_states(compiled: CompiledSystem, initial_states, nruns: int,
                    default) -> np.ndarray:
    nx = compiled.nstates
    if initial_states is None:
        x = np.zeros(nx) if default is None else np.asarray(default, float)
        # a copy: the kernels take writable arrays
        return np.array(np.broadcast_to(x, (nruns, nx)), order="C")
    try:
        X0 = np.asarray(initial_states, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"parameter 'initial_states' must be an array of "
                        f"numbers, shape (R, {nx})") from None
    if X0.ndim == 1 and X0.shape[0] == nx:
        X0 = np.array(np.broadcast_to(X0, (nruns, nx)), order="C")
    if X0.ndim != 2 or X0.shape[1] != nx:
        raise ValueError(
            f"parameter 'initial_states' has shape {X0.shape}; it must be "
            f"(R, {nx}) for the {nx} states {compiled.state_labels}")
    bad = np.argwhere(~np.isfinite(X0))
    if bad.size:
        r, j = bad[0]
        raise ValueError(
            f"parameter 'initial_states' row {r}, state "
            f"{compiled.state_labels[j]!r} = {X0[r, j]!r} must be finite")
    return np.array(X0, dtype=float, order="C")


def simulate_batch(system, params=None, initial_states=None, *, timepts=None,
                   horizon: float | None = None, method: str | None = None,
                   dt: float | None = None, rtol: float | None = None,
                   atol: float | None = None, max_step: float | None = None,
                   window: float | None = None, delta: float = 0.1,
                   s_tol: float = 1e-2, error_estimate: bool = True,
                   figure_rtol: float = 0.02,
                   return_trajectories: bool = False,
                   max_memory: float = DEFAULT_MAX_MEMORY,
                   progress: bool | None = None, engine: str = "auto",
                   lanes: bool | None = None,
                   expected_runs: int | None = None):
    """Run one diagram for many parameter sets and/or initial states.

    Parameters
    ----------
    system : control.InputOutputSystem, CompiledSystem or Scenario
        The diagram (a loop of :mod:`smtrack_blocks.paper.loops`: the metrics
        read its ``distance``, ``s[i]`` and ``u[i]`` outputs).  A Scenario
        supplies the horizon, step, window, parameters and initial state.
    params : list of dict or pandas.DataFrame, optional
        One row of parameter overrides per run.
    initial_states : array_like, shape (R, nstates) or (nstates,), optional
        Initial state per run (default: the scenario's, else zeros).
    timepts, horizon : array_like or float
        Output times, or a horizon in seconds (a grid of spacing ``dt``).
    method : {'RK45', 'RK23', 'rk4', 'heun', 'euler'}, optional
        Default: the compiled engine's (``numerics.DEFAULTS``); the adaptive
        methods locate the switching instants, on an output grid
        independent of their steps.
    dt : float, optional
        Fixed step, or the output spacing of a horizon (default 1e-3 s, or
        the scenario's).
    rtol, atol, max_step : float, optional
        Adaptive tolerances (default: the engine's).
    window, delta, s_tol : float
        As in :func:`smtrack_blocks.metrics.summary` (window default 20 s,
        or the scenario's).
    error_estimate : bool
        Also run every run's companion (``numerics.companion``) and add a
        ``<figure>_error`` column per figure and ``within_tolerance``.
    figure_rtol : float
        Tolerance of the figures: rows with an error estimate beyond
        ``max(figure_rtol |value|, resolution)`` have ``within_tolerance``
        False, and a :class:`~smtrack_blocks.metrics.ConvergenceWarning`
        counts them.
    return_trajectories : bool
        Also return a :class:`BatchTrajectories`.
    max_memory : float
        Bytes the trajectories may take; checked before allocating.
    progress : bool, optional
        tqdm progress bar (default: when there is more than one chunk).
    engine : {'auto', 'compiled', 'python-control'}
        ``'compiled'``: all runs in one parallel kernel; a diagram it cannot
        take raises.  ``'auto'`` (default): the same, or, for a diagram with
        a block numba cannot compile, the runs one at a time on
        python-control, and for one with an FMU block (one instance, one
        thread) one at a time on the compiled single-run engine, with an
        :class:`~smtrack_blocks.EngineFallbackWarning` saying which and
        why (:mod:`.serial_batches`).  ``'python-control'``: one at a time
        on python-control.
    lanes : bool, optional
        Run the batch with the runs as SIMD lanes, 64 runs per group, each
        evaluation one loop over the lanes that LLVM vectorises: fixed
        steps in :mod:`.batch_kernel` (the lanes share their time), adaptive
        ones in :mod:`.adaptive_groups` (each lane keeps its own time, step
        and switches; a lane that starts to slide or fails runs again one
        run per thread).  Rows equal the one-run-per-thread rows to
        rounding, as amplified by the integrator (adaptive steps: as much
        as a one-ulp change of the initial state moves them).  ``True``:
        in lanes, or, for a diagram the lanes do not cover, one run per
        thread with an :class:`~smtrack_blocks.EngineFallbackWarning`
        saying why; ``False``: one run per thread.  ``None`` (default): in
        lanes for a batch of at least ``LANE_MIN_RUNS`` (64) runs whose
        lanes are compiled already (in this process or the disk cache);
        lanes not compiled yet only when the batch is long enough to repay
        their first compile (per diagram, method family and pattern of
        shared parameters, then cached): the first chunk runs one run per
        thread, and its time per run predicts the rest
        (``LANE_SPEEDUP``, ``LANE_COMPILE_FACTOR``).  ``lane_note`` of
        the compiled diagram says why it has no lanes.
    expected_runs : int, optional
        Runs of the whole job this batch is one chunk of (a sweep's
        total): with ``lanes=None``, the runs whose time decides whether
        compiling the lanes repays (default: this batch's).

    Returns
    -------
    pandas.DataFrame or (pandas.DataFrame, BatchTrajectories)
        One row per run: the override columns, ``success`` (False when the
        state became non-finite; its metrics are NaN), the metrics of
        :func:`~smtrack_blocks.metrics.summary` and, with
        ``error_estimate``, their ``_error`` columns and
        ``within_tolerance``.

    Raises
    ------
    ValueError, TypeError
        For a bad row, initial state, grid, tolerance or memory estimate,
        before any run starts.
    """
    import pandas as pd

    if lanes is not None and not isinstance(lanes, (bool, np.bool_)):
        raise ValueError(f"parameter 'lanes' = {lanes!r} must be True, "
                         f"False or None")
    if expected_runs is not None and (
            isinstance(expected_runs, bool)
            or not isinstance(expected_runs, (int, np.integer))
            or expected_runs < 1):
        raise ValueError(f"parameter 'expected_runs' = {expected_runs!r} "
                         f"must be an integer >= 1")
    if timepts is not None and horizon is not None:
        raise TypeError(f"give 'timepts' or 'horizon', not both (horizon "
                        f"= {horizon!r} with timepts given)")
    default_x0 = None
    scenario_params: dict = {}
    setup = run_setup_of(system)
    if setup is not None:
        system = setup.system
        default_x0 = setup.initial_state
        scenario_params = dict(setup.params)
        horizon = setup.horizon if horizon is None and timepts is None \
            else horizon
        dt = setup.dt if dt is None else dt
        window = setup.window if window is None else window
    system = sized_inputs(system)
    window = 20.0 if window is None else window
    one_by_one = _one_by_one_engine(system, engine)
    if one_by_one is not None:
        from .serial_batches import run_one_by_one

        if isinstance(system, CompiledSystem):
            system = system.system
        return run_one_by_one(
            system, _rows(params, _given_runs(initial_states),
                          _defaults(system, scenario_params)),
            initial_states, engine=one_by_one, timepts=timepts,
            horizon=horizon, default_x0=default_x0,
            scenario_params=scenario_params, method=method, dt=dt,
            rtol=rtol, atol=atol, max_step=max_step, window=window,
            delta=delta, s_tol=s_tol, error_estimate=error_estimate,
            figure_rtol=figure_rtol, return_trajectories=return_trajectories,
            max_memory=max_memory, progress=progress)
    compiled = system if isinstance(system, CompiledSystem) else \
        compiled_for(system)
    method, rtol, atol = numerics.default_settings("compiled", method, rtol,
                                                   atol)
    kind = resolve_method(method)
    adaptive = kind in ADAPTIVE_METHODS
    if adaptive:
        rtol, atol, max_step = _tolerances(rtol, atol, max_step)
    if not (np.isfinite(figure_rtol) and figure_rtol > 0):
        raise ValueError(f"parameter 'figure_rtol' = {figure_rtol!r} must be "
                         f"finite and > 0")
    if not check_number("max_memory", max_memory) > 0:   # inf is allowed
        raise ValueError(f"parameter 'max_memory' = {max_memory!r} must be "
                         f"> 0 bytes")
    runs_given = _given_runs(initial_states)
    rows = _rows(params, runs_given, _defaults(system, scenario_params))
    if runs_given is not None and params is not None and len(rows) != runs_given:
        raise ValueError(f"params has {len(rows)} rows but initial_states has "
                         f"{runs_given}; they must match (one per run)")
    if not rows:
        raise ValueError("parameter 'params' is empty; give at least one run")
    nruns = len(rows)
    PP = _pack_rows(compiled, [{**scenario_params, **row} for row in rows])
    X0 = _initial_states(compiled, initial_states, nruns, default_x0)
    # adaptive steps: rows run in the order of their parameters, so that a
    # group of lanes holds neighbours, whose steps stay close (fewer lanes
    # wait on masks); the results go back to the rows' order at the end
    order = _neighbour_order(PP, X0) if adaptive else None
    if order is not None:
        PP, X0 = PP[order], X0[order]
    if timepts is None and horizon is None:
        raise ValueError("give 'timepts' or 'horizon'")
    dt = numerics.OUTPUT_DT if dt is None else dt
    T = compiled.time_points(horizon if timepts is None else timepts, kind, dt)
    for name, value in (("delta", delta), ("s_tol", s_tol)):
        if not (np.isscalar(value) and np.isfinite(value) and value >= 0):
            raise ValueError(f"parameter {name!r} = {value!r} must be finite "
                             f"and >= 0")
    mi, mf = compiled._metric_spec(T, window, delta, s_tol)
    nT = T.shape[0]
    ny = max(compiled.noutputs, 1)
    if return_trajectories:
        check_trajectory_memory(nruns, nT, compiled.nstates + ny, max_memory)
        XS = np.full((nruns, nT, compiled.nstates), np.nan)
        YS = np.full((nruns, nT, ny), np.nan)
    else:
        XS = np.zeros((nruns, 0, 0))
        YS = np.zeros((nruns, 0, 0))
    ncols = len(METRIC_NAMES) + len(SCALE_NAMES)
    M = np.full((nruns, ncols), np.nan)
    OK = np.zeros(nruns, dtype=np.bool_)
    if error_estimate:
        twin = numerics.companion(method, dt, rtol, atol)
        Mc = np.full((nruns, ncols), np.nan)
        OKc = np.zeros(nruns, dtype=np.bool_)
    nacc = _nacc(mi)
    lane_kernel = _lane_kernel(compiled, kind, lanes, PP)
    # lanes=None and lanes not compiled yet: decided after the first chunk,
    # from what it took one run per thread
    deferred = lanes is None and lane_kernel is None and \
        nruns >= LANE_MIN_RUNS and compiled.lane_status(
            kind, _shared_entries(PP)) == "new"

    def run(a, b, rtol_, atol_, h, store, XS_, YS_, M_, OK_):
        with compiled.naming_raising_block():
            run_chunk(a, b, rtol_, atol_, h, store, XS_, YS_, M_, OK_)

    def run_chunk(a, b, rtol_, atol_, h, store, XS_, YS_, M_, OK_):
        if adaptive:
            with quiet_first_class():
                (lane_kernel or compiled.kernel("adaptive_batch"))(
                    ADAPTIVE_METHODS[kind], compiled.model, T, X0[a:b],
                    PP[a:b], rtol_, atol_, max_step, store, XS_[a:b],
                    YS_[a:b], mi, mf, nacc, M_[a:b], OK_[a:b],
                    np.zeros((b - a, 8), dtype=np.int64))
        else:
            hh, rec = compiled._grid(T, h)
            kernel = lane_kernel or compiled.kernel(f"_batch_{kind}")
            interruptible(kernel, T[0], hh, T[-1], int(rec[-1]), rec, X0[a:b],
                          PP[a:b], store, XS_[a:b], YS_[a:b], T, mi, mf, nacc,
                          M_[a:b], OK_[a:b], stop_flag_array(),
                          steps=int(rec[-1]) * (b - a))

    import numba
    chunk = max(8 * numba.get_num_threads(), 64)
    if lane_kernel is not None:
        # whole groups of lanes per thread in every chunk
        chunk = max(chunk, 2 * LANES * numba.get_num_threads())
    show = progress if progress is not None else nruns > chunk
    from tqdm.auto import tqdm
    started = time.perf_counter()
    with tqdm(total=nruns, disable=not show, desc="runs", unit="run") as bar:
        a = 0
        while a < nruns:
            b = min(a + chunk, nruns)
            run(a, b, rtol, atol, dt, bool(return_trajectories), XS, YS, M,
                OK)
            if error_estimate:
                run(a, b, twin["rtol"], twin["atol"], twin["dt"], False,
                    np.zeros((nruns, 0, 0)), np.zeros((nruns, 0, 0)), Mc,
                    OKc)
            bar.update(b - a)
            a = b
            if deferred and a < nruns:
                deferred = False
                per_run = (time.perf_counter() - started) / a
                ahead = max(expected_runs or 0, nruns) - a
                if _lanes_repay(compiled, kind, per_run * ahead):
                    lane_kernel = compiled.batch_kernel(kind,
                                                      _shared_entries(PP))
                    if lane_kernel is not None:
                        chunk = max(chunk,
                                    2 * LANES * numba.get_num_threads())

    if order is not None:
        back = np.argsort(order)
        M, OK, XS, YS = M[back], OK[back], XS[back], YS[back]
        if error_estimate:
            Mc, OKc = Mc[back], OKc[back]
    table = pd.DataFrame(rows) if any(rows) else pd.DataFrame(index=range(nruns))
    table = table.reset_index(drop=True)
    table["success"] = OK
    for j, name in enumerate(METRIC_NAMES):
        table[name] = M[:, j]
    if error_estimate:
        _add_errors(table, M, Mc, twin["factor"], T, window, figure_rtol)
    table.index.name = "run"
    if not return_trajectories:
        return table
    traj = BatchTrajectories(T, XS.transpose(0, 2, 1),
                             YS[:, :, :compiled.noutputs].transpose(0, 2, 1),
                             compiled, [dict(r) for r in rows])
    return table, traj


def _neighbour_order(PP: np.ndarray, X0: np.ndarray):
    """The rows sorted by the parameters and initial states that vary
    between them (the first varying entry first); None if nothing varies
    or the rows are in that order already."""
    keys = np.concatenate([PP, X0], axis=1)
    varying = [keys[:, j] for j in np.flatnonzero(~_shared_entries(keys))]
    if not varying:
        return None
    order = np.lexsort(varying[::-1])
    return None if np.array_equal(order, np.arange(order.size)) else order


def _shared_entries(PP: np.ndarray) -> np.ndarray:
    """Per packed parameter: equal in every row of ``PP`` (NaN mode slots
    included), i.e. one of the lanes' shared values."""
    first = PP[:1]
    return np.all((PP == first) | (np.isnan(PP) & np.isnan(first)), axis=0)


def _lanes_repay(compiled, kind: str, seconds: float) -> bool:
    """Whether lanes would save more of ``seconds`` of one run per thread
    than their first compile is predicted to take (``LANE_SPEEDUP``,
    ``LANE_COMPILE_FACTOR``)."""
    from .engine_choice import predicted_compile_seconds

    family = "adaptive" if kind in ADAPTIVE_METHODS else "fixed"
    saved = seconds * (1.0 - 1.0 / LANE_SPEEDUP[family])
    return saved > LANE_COMPILE_FACTOR[family] * predicted_compile_seconds(
        compiled.graph)


def _lane_kernel(compiled, kind: str, lanes: bool | None, PP: np.ndarray):
    """The lane batch kernel to use, or None (see ``simulate_batch``)."""
    from .engine_choice import EngineFallbackWarning

    if lanes is None:
        if PP.shape[0] < LANE_MIN_RUNS or compiled.lane_status(
                kind, _shared_entries(PP)) not in ("loaded", "cached"):
            return None         # lanes the batch would compile: deferred
        return compiled.batch_kernel(kind, _shared_entries(PP))
    if not lanes:
        return None
    kernel = compiled.batch_kernel(kind, _shared_entries(PP))
    if kernel is None:
        warnings.warn(f"simulate_batch: {compiled.name!r} runs one run per "
                      f"thread, not in lanes: {compiled.lane_note}",
                      EngineFallbackWarning, stacklevel=3)
    return kernel


def _given_runs(initial_states) -> int | None:
    """The number of runs a 2-D ``initial_states`` gives, else None."""
    if initial_states is not None and np.ndim(initial_states) == 2:
        return np.shape(initial_states)[0]
    return None


def _one_by_one_engine(system, engine: str) -> str | None:
    """The single-run engine a batch of ``system`` runs on, one run at a
    time, or None for the parallel kernel (see ``simulate_batch``)."""
    from ..framework.diagram import AlgebraicLoopError
    from .engine_choice import ENGINES, EngineFallbackWarning

    if engine not in ENGINES:
        raise ValueError(f"parameter 'engine' = {engine!r} must be one of "
                         f"{list(ENGINES)}")
    if engine == "python-control":
        return "python-control"
    try:
        graph = system.graph if isinstance(system, CompiledSystem) else \
            analyse(system)
        # an FMU block before compiling: its refusal should not cost one
        serial = [leaf.path for leaf in graph.leaves if leaf.holds_instance]
        if not serial:
            if not isinstance(system, CompiledSystem):
                compiled_for(system)
            return None
    except (UnsupportedBlockError, AlgebraicLoopError) as err:
        if engine == "compiled":
            raise
        why = (f"block {err.block!r} {err.reason}" if isinstance(
            err, UnsupportedBlockError) and err.block else str(err))
        warnings.warn(
            f"simulate_batch: engine='auto' runs the runs of "
            f"{system.name!r} one at a time on python-control (slow): "
            f"{why}", EngineFallbackWarning, stacklevel=3)
        return "python-control"
    if engine == "compiled":
        raise UnsupportedBlockError(
            f"simulate_batch: block(s) {serial} hold one FMU instance, which "
            f"cannot run on several threads at once; engine='auto' runs the "
            f"runs one at a time", block=serial[0],
            reason="an FMU instance cannot run in parallel")
    warnings.warn(
        f"simulate_batch: engine='auto' runs the runs of {system.name!r} one "
        f"at a time on the compiled engine: block(s) {serial} hold one FMU "
        f"instance, which cannot run on several threads at once",
        EngineFallbackWarning, stacklevel=3)
    return "compiled"


def _add_errors(table, M, Mc, factor, T, window, figure_rtol) -> None:
    """``<figure>_error`` and ``within_tolerance`` columns, as
    :class:`smtrack_blocks.metrics.Figures` has them per run."""
    from ..metrics import ConvergenceWarning

    spacing = float(np.max(np.diff(T))) if T.size > 1 else 0.0
    n = len(METRIC_NAMES)
    length = 1e-6 * M[:, n]
    s_scale = 1e-6 * M[:, n + 1]
    resolution = {"final_distance": length,
                  "steady_state_max_distance": length,
                  "steady_state_mean_distance": length,
                  "capture_time": spacing, "reaching_time": spacing,
                  "switch_rate": 1.0 / window, "s_rms": s_scale,
                  "control_energy": 1e-9 * np.abs(M[:, n - 1])}
    ok = np.ones(M.shape[0], dtype=bool)
    with np.errstate(invalid="ignore"):
        for j, name in enumerate(METRIC_NAMES):
            a, b = M[:, j], Mc[:, j]
            both_nan = np.isnan(a) & np.isnan(b)
            same = (a == b) | both_nan
            gap = np.where(same, 0.0, np.where(
                np.isfinite(a) & np.isfinite(b), np.abs(a - b), np.inf))
            error = gap * factor
            table[f"{name}_error"] = error
            bound = np.maximum(figure_rtol * np.abs(np.nan_to_num(a)),
                               resolution[name] * (1.0 + 1e-9))
            # an infinite switch rate (sliding) has no converged value
            counts = ~((name == "switch_rate") & np.isinf(a) & same)
            ok &= ~counts | (error <= bound)
    table["within_tolerance"] = ok & table["success"].to_numpy()
    beyond = int((~table["within_tolerance"]).sum())
    if beyond:
        warnings.warn(
            f"{beyond} of {len(table)} runs have figures whose error estimate "
            f"exceeds figure_rtol = {figure_rtol:g} (column "
            f"'within_tolerance'); tighten rtol or the step",
            ConvergenceWarning, stacklevel=3)
