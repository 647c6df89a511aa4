"""``sweep``: a grid or seeded random draws over block parameters."""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import logging
import warnings
from typing import Callable, Mapping

import numpy as np
import pandas as pd

from ..paper import scenarios as _scenarios
from ..framework.checks import check_integer, check_positive, check_window
from . import execute
from .params import ParameterInfo
from .space import RUN_ID, check_space, run_table
from .store import SweepStore, read_csv, to_jsonable

__all__ = ["sweep", "run_sweep_table", "DEFAULT_CHUNK_SIZE",
           "check_trajectory_options"]

_LOG = logging.getLogger(__name__)

# Big enough that the batch kernel's prange keeps both cores busy (two
# groups of SIMD lanes, compiled.batch_kernel.LANES = 64 runs each) and the
# per-chunk Python work (task, CSV) stays small; small enough for progress
# and for little loss on an interruption.
DEFAULT_CHUNK_SIZE = 128


def _scenario(scenario) -> "_scenarios.Scenario":
    if isinstance(scenario, _scenarios.Scenario):
        return scenario
    if isinstance(scenario, str):
        return _scenarios.get(scenario)
    raise ValueError(f"parameter 'scenario' = {scenario!r} must be a Scenario "
                     f"or one of {sorted(_scenarios.SCENARIOS)}")


def _settings(scenario, horizon, method, dt, window, delta, s_tol) -> dict:
    horizon = check_positive("horizon", scenario.horizon if horizon is None
                             else horizon)
    dt = check_positive("dt", scenario.dt if dt is None else dt)
    window = check_window(scenario.window if window is None else window,
                          horizon)
    if method is not None and not isinstance(method, str):
        raise ValueError(f"parameter 'method' = {method!r} must be a string "
                         f"or None (the engine's default)")
    return {"timepts": horizon, "method": method, "dt": dt, "window": window,
            "delta": check_positive("delta", delta),
            "s_tol": check_positive("s_tol", s_tol)}


def _check_chunk_size(chunk_size) -> int | None:
    if chunk_size is None:
        return None                 # the default, or a resumed sweep's own
    return check_integer("chunk_size", chunk_size, 1)


def _check_scheduler(scheduler) -> None:
    if scheduler is None or scheduler == "synchronous":
        return
    if isinstance(scheduler, str):
        if "://" not in scheduler:
            raise ValueError(f"parameter 'scheduler' = {scheduler!r} must be "
                             f"None, 'synchronous' or an address like "
                             f"'tcp://host:8786'")
        return
    try:
        from distributed import Client
    except ImportError:  # pragma: no cover - dask is an optional extra
        Client = ()
    if not isinstance(scheduler, Client):
        raise ValueError(f"parameter 'scheduler' = {scheduler!r} must be "
                         f"None, 'synchronous', a scheduler address or a "
                         f"distributed.Client")


def check_trajectory_options(trajectories, stride, runner) -> int:
    """The stride to keep (0: no trajectories), or an error naming the
    argument."""
    if not isinstance(trajectories, (bool, np.bool_)):
        raise TypeError(f"parameter 'trajectories' = {trajectories!r} must "
                        f"be True or False")
    stride = check_integer("trajectory_stride", stride, 1)
    if isinstance(runner, functools.partial) and \
            runner.keywords.get("return_trajectories"):
        raise ValueError("parameter 'runner' has return_trajectories=True; "
                         "a sweep asks its runner for trajectories itself: "
                         "pass trajectories=True (and out=) to the sweep "
                         "instead")
    return int(stride) if trajectories else 0


def _table_hash(table: pd.DataFrame) -> str:
    hashed = pd.util.hash_pandas_object(table, index=False).to_numpy()
    return hashlib.sha256(hashed.tobytes()).hexdigest()


def run_sweep_table(scenario, table: pd.DataFrame, info: ParameterInfo,
                    spec: Mapping, settings: Mapping, *, scheduler=None,
                    out=None, chunk_size: int | None = None,
                    progress: bool = True, runner: Callable | None = None,
                    s0_norm: bool = False, desc: str = "sweep",
                    trajectory_stride: int = 0) -> pd.DataFrame:
    """Run every row of ``table`` (validated), chunked, saved, resumable.

    The shared back end of :func:`sweep` and
    :func:`~smtrack_blocks.sweep.robustness`; see :func:`sweep` for the
    parameters.  ``spec`` identifies the sweep for resuming;
    ``trajectory_stride`` > 0 keeps the trajectories (every k-th sample).
    ``chunk_size`` None: the chunk size of the sweep saved in ``out``, so
    that a sweep started before the default changed still resumes, else
    ``DEFAULT_CHUNK_SIZE``.
    """
    store = SweepStore(out) if out is not None else None
    if chunk_size is None:
        chunk_size = (store and store.saved_chunk_size()) or DEFAULT_CHUNK_SIZE
    columns = [c for c in table.columns if c != RUN_ID]
    run_ids = table[RUN_ID].to_numpy()
    bounds = range(0, len(table), chunk_size)
    expected = {k: run_ids[start:start + chunk_size]
                for k, start in enumerate(bounds)}
    runner_id = execute.runner_name(runner or execute.default_runner())
    full_spec = {**spec, "scenario": to_jsonable(dataclasses.asdict(scenario)),
                 "settings": dict(settings), "chunk_size": chunk_size,
                 "runner": runner_id, "s0_norm": s0_norm,
                 "runs_total": len(table), "table_sha256": _table_hash(table)}
    if trajectory_stride:
        full_spec["trajectory_stride"] = trajectory_stride
    token = full_spec["table_sha256"]
    samples_per_run = None
    if trajectory_stride:
        samples_per_run = _check_trajectories(scenario, settings, store,
                                              len(table), chunk_size,
                                              trajectory_stride)

    def tasks(finished):
        records = table[columns].to_dict("records")
        return [execute.ChunkTask(
                    chunk=k, run_ids=ids,
                    params=[info.overrides(r, columns) for r in
                            records[k * chunk_size:k * chunk_size + len(ids)]],
                    scenario=scenario, settings=dict(settings),
                    runner=runner, s0_norm=s0_norm,
                    trajectory_stride=trajectory_stride,
                    runs_total=len(table))
                for k, ids in expected.items() if k not in finished]

    if store is not None:
        store.preflight()
        store.check_same(full_spec)
    # an unreachable scheduler fails here, before any file is written
    client, owned = None, False
    if scheduler not in (None, "synchronous"):
        client, owned = execute.connect(scheduler)
    try:
        if store is None:
            return _merged(table, _run_tasks(tasks({}), {}, len(table), None,
                                             client, token, progress, desc))
        with store.locked(f"another sweep is running on out = {str(out)!r}; "
                          f"waiting for it to finish (its lock: "
                          f"{str(store.lock_path)!r})"):
            store.open(full_spec)
            finished = store.done(expected, samples_per_run)
            table.to_csv(store.parts / "runs.csv", index=False)
            results = _run_tasks(tasks(finished), finished, len(table),
                                 store, client, token, progress, desc)
            store.save_table(_merged(table, results))
    finally:
        if owned:
            client.close()
    return read_csv(store.csv)  # same values whether fresh or resumed


def _check_trajectories(scenario, settings, store, runs: int,
                        chunk_size: int, stride: int) -> int:
    """Check that trajectories can be kept, before any run; return the
    samples kept per run."""
    from . import trajectories

    if store is None:
        raise ValueError("trajectories=True needs out= (the trajectories "
                         "are written beside the result CSV, in Parquet)")
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        raise ImportError("trajectories=True writes Parquet and needs "
                          "pyarrow: pip install 'smtrack_blocks[traj]'"
                          ) from None
    system = scenario.system()
    samples = int(round(settings["timepts"] / settings["dt"])) + 1
    sizes = trajectories.estimate(runs, chunk_size, samples,
                                  system.nstates + system.noutputs, stride)
    trajectories.check_estimate(sizes, store.parts)
    kept = sizes["samples_kept"]
    _LOG.info("trajectories: %d samples x %d signals per run, %.3g MiB per "
              "run, up to %.3g GiB uncompressed in %s", kept,
              system.nstates + system.noutputs, sizes["per_run"] / 2**20,
              sizes["total"] / 2**30, store.parts / "traj-*.parquet")
    return kept


def _merged(table: pd.DataFrame, finished: Mapping[int, pd.DataFrame]
            ) -> pd.DataFrame:
    results = pd.concat([finished[k] for k in sorted(finished)],
                        ignore_index=True)
    frame = table.merge(results, on=RUN_ID, how="left", validate="one_to_one")
    if "within_tolerance" in frame:
        beyond = int((frame["within_tolerance"] == False).sum())  # noqa: E712
        if beyond:
            from ..metrics import ConvergenceWarning
            warnings.warn(
                f"{beyond} of {len(frame)} runs have figures whose error "
                f"estimate exceeds the tolerance (column "
                f"'within_tolerance'); tighten rtol or the step",
                ConvergenceWarning, stacklevel=4)
    return frame


def _run_tasks(tasks, finished: dict, runs_total: int, store, client,
               token: str, progress: bool, desc: str) -> dict:
    """Run ``tasks`` (on ``client``'s cluster, else here), saving each chunk
    as it arrives; ``finished`` (chunk -> rows) gains them and is
    returned."""
    from tqdm.auto import tqdm

    chunks_total = len(finished) + len(tasks)
    bar = tqdm(total=runs_total,
               initial=sum(len(f) for f in finished.values()),
               unit="run", desc=desc, disable=not progress)
    stream = iter(())
    try:
        if tasks and client is not None:
            stream = execute.iter_distributed(tasks, client, token)
        else:
            stream = execute.iter_local(tasks)
        for k, result in stream:
            if isinstance(result, tuple):      # (rows, trajectories): the
                result, trajectories = result  # sweep made sure of a store
                store.save_trajectories(k, trajectories)
            if store is not None:
                store.save_chunk(k, result)
            finished[k] = result
            bar.update(len(result))
    except BaseException as exc:
        if store is not None and hasattr(exc, "add_note"):
            # what a user needs to resume: the work is not lost
            exc.add_note(f"{len(finished)} of {chunks_total} chunks are "
                         f"saved in {str(store.parts)!r}; run the same sweep "
                         f"again to compute only the rest")
        raise
    finally:
        if hasattr(stream, "close"):
            stream.close()  # cancels a cluster's unfinished chunks now
        bar.close()
    return finished


def sweep(scenario, grid: Mapping | None = None,
          samples: Mapping | None = None, runs: int | None = None,
          seed: int = 0, scheduler=None, out=None,
          chunk_size: int | None = None, progress: bool = True, *,
          horizon: float | None = None, method: str | None = None,
          dt: float | None = None, window: float | None = None,
          delta: float = 0.1, s_tol: float = 1e-2,
          runner: Callable | None = None, trajectories: bool = False,
          trajectory_stride: int = 1) -> pd.DataFrame:
    """Sweep block parameters of a paper scenario on the compiled engine.

    Parameters
    ----------
    scenario : Scenario or str
        A :class:`~smtrack_blocks.paper.scenarios.Scenario` or its key
        (``'fig3'`` ...); its ``params`` are the base of every run.
    grid : dict of str to list of float, optional
        Full factorial grid, ``{'mu': [0.1, 0.5], 'eta': [5, 10, 20]}``.
    samples : dict of str to distribution, optional
        Seeded random draws, ``{'mass': (0.5, 1.5)}`` (uniform) or
        ``('loguniform', lo, hi)`` / ``('choice', [...])``; see
        :mod:`smtrack_blocks.sweep.space`.  With a grid, every grid point
        gets the same ``runs`` draws.
    runs : int, optional
        Number of draws (per grid point); required with ``samples``.
    seed : int
        Seed of the draws; draw ``r`` depends on ``(seed, r)`` only.
    scheduler : None, 'synchronous', str or distributed.Client
        None/'synchronous': in this process (dask's synchronous scheduler,
        chunk after chunk; the batch kernel itself uses all cores).  An
        address ``'tcp://host:8786'`` or a ``distributed.Client``: chunks
        run on the cluster's workers and are gathered as they complete.
    out : str or path-like, optional
        Result CSV; chunks are saved in ``out + '.parts/'`` as they finish
        and a sweep started again with the same ``out`` (and the same
        arguments) computes only the missing chunks.  See
        :mod:`smtrack_blocks.sweep.store`.
    chunk_size : int, optional
        Runs per task (default ``DEFAULT_CHUNK_SIZE``, 128: two groups of
        SIMD lanes per chunk).  Left out when resuming ``out``: the saved
        sweep's own.
    progress : bool
        tqdm progress bar (terminal or Jupyter).
    horizon, dt, window : float, optional
        Simulated time, output spacing (the step of a fixed-step method)
        and steady-state window (default: the scenario's).
    method : str, optional
        Integrator of the batch engine (default: the engine's, adaptive with
        located switching instants; see ``smtrack_blocks.framework.numerics``).
    delta, s_tol : float
        Capture radius and ``||s||`` tolerance of the metrics.
    runner : callable, optional
        Batch runner with the signature of
        ``smtrack_blocks.simulation.batches.simulate_batch`` (the default); it must be
        importable on the workers when a cluster runs the sweep.
    trajectories : bool
        Also keep every run's states and outputs, as Parquet chunks beside
        ``out`` (required); read them with
        :func:`~smtrack_blocks.sweep.read_trajectories`.  Their size is
        estimated first: a chunk beyond the available memory is an error.
    trajectory_stride : int
        Keep every k-th sample of the trajectories (and the last).

    Returns
    -------
    pandas.DataFrame
        One row per run, ordered by ``run_id``: ``run_id``, the swept
        parameters, the metrics (``final_distance``,
        ``steady_state_max_distance``, ``steady_state_mean_distance``,
        ``capture_time``, ``reaching_time``, ``switch_rate``, ``s_rms``,
        ``control_energy``) and ``success``.

    Raises
    ------
    ValueError, TypeError
        Before any run, for an unknown parameter name, an empty grid, a
        non-finite, wrongly typed or rule-breaking value, ``low > high``,
        ``runs < 1``, a window not shorter than the horizon, a bad
        scheduler, or an ``out`` that holds a different sweep.
    PermissionError
        Before any run, if ``out`` cannot be written.
    MemoryError
        Before any run, if a chunk of trajectories would not fit in the
        available memory.
    SweepError
        If the scheduler cannot be reached (before any file is written),
        is lost, or the cluster has no worker for a while; the chunks
        finished are saved and the same call resumes.

    Examples
    --------
    >>> table = sweep('fig3', grid={'mu': [0.1, 0.5], 'eta': [5, 20]},
    ...               horizon=30.0)                        # doctest: +SKIP
    >>> table = sweep('fig3', samples={'mass': (0.5, 1.5)}, runs=200,
    ...               seed=1, scheduler='tcp://10.0.0.5:8786',
    ...               out='mass.csv')                      # doctest: +SKIP
    """
    scenario = _scenario(scenario)
    settings = _settings(scenario, horizon, method, dt, window, delta, s_tol)
    chunk_size = _check_chunk_size(chunk_size)
    _check_scheduler(scheduler)
    stride = check_trajectory_options(trajectories, trajectory_stride, runner)
    system = scenario.system()
    info = ParameterInfo(system, scenario.params)
    grid, dists, runs, seed = check_space(info, grid, samples, runs, seed)
    table = run_table(grid, dists, runs, seed)
    spec = {"kind": "sweep", "grid": grid,
            "samples": {k: d.to_json() for k, d in dists.items()},
            "runs": runs, "seed": seed}
    return run_sweep_table(scenario, table, info, spec, settings,
                           scheduler=scheduler, out=out,
                           chunk_size=chunk_size, progress=progress,
                           runner=runner, desc=f"sweep {scenario.key}",
                           trajectory_stride=stride)
