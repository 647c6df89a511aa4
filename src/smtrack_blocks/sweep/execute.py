"""Running chunks of a sweep: the task, and the two ways to schedule it.

A chunk is a plain, picklable :class:`ChunkTask`; :func:`run_chunk` runs it
wherever it lands (this process or a Dask worker), building the scenario's
loop once per process.  Scheduling is Dask's: in-process with dask's
synchronous scheduler (the default; the batch kernel already uses every
core), or ``distributed.Client.submit`` / ``as_completed`` on a cluster,
which also reschedules the chunks of a worker that dies.
"""

from __future__ import annotations

import functools
import json
import warnings
from dataclasses import dataclass, field
from typing import Callable, Iterator, Mapping, Sequence

import numpy as np
import pandas as pd

from ..metrics import ConvergenceWarning
from .space import RUN_ID
from ..errors import SweepError

__all__ = ["RESULT_COLUMNS", "ERROR_COLUMNS", "ChunkTask", "run_chunk",
           "iter_local", "iter_distributed", "default_runner", "runner_name",
           "connect", "SweepError"]

_FIGURES = ("final_distance", "steady_state_max_distance",
            "steady_state_mean_distance", "capture_time", "reaching_time",
            "switch_rate", "s_rms", "control_energy")
RESULT_COLUMNS = _FIGURES + ("success",)
# what simulate_batch adds with error_estimate=True (a runner may omit them)
ERROR_COLUMNS = tuple(f"{name}_error" for name in _FIGURES) + (
    "within_tolerance",)

# One loop (and compiled kernel) per process and scenario: workers run many
# chunks of the same sweep.
_PREPARED: dict[str, tuple] = {}


def default_runner() -> Callable:
    """The compiled batch engine, ``smtrack_blocks.simulation.batches.simulate_batch``."""
    try:
        from ..simulation.batches import simulate_batch
    except ImportError as exc:
        simulate_batch, why = None, exc
    else:
        why = "not available in this build"
    if not callable(simulate_batch):
        raise ImportError(
            "sweep needs the compiled engine smtrack_blocks.compiled."
            "simulate_batch (extra 'fast': numba); pass runner= to use "
            f"another batch runner ({why})")
    return simulate_batch


def runner_name(runner: Callable) -> str:
    """A stable name of a runner, saved in the sweep spec."""
    if isinstance(runner, functools.partial):
        args = ", ".join([*map(repr, runner.args), *(
            f"{k}={v!r}" for k, v in sorted(runner.keywords.items()))])
        return f"{runner_name(runner.func)}({args})"
    return getattr(runner, "sweep_name", None) or (
        f"{getattr(runner, '__module__', '?')}."
        f"{getattr(runner, '__qualname__', type(runner).__name__)}")


def _prepare(scenario, runner: Callable):
    from ..paper.scenarios import Scenario
    key = json.dumps([runner_name(runner), repr(scenario)])
    if key not in _PREPARED:
        system = scenario.system()
        compiled = system
        if runner_name(runner).startswith("smtrack_blocks.compiled."):
            try:
                from ..compiled import compile as compile_system
                compiled = compile_system(system)
            except ImportError:
                pass
        x0 = scenario.initial_state(system)
        assert isinstance(scenario, Scenario)
        _PREPARED[key] = (system, compiled, x0)
    return _PREPARED[key]


@dataclass
class ChunkTask:
    """Everything a worker needs for one chunk.

    Parameters
    ----------
    chunk : int
        Chunk index.
    run_ids : ndarray of int
        Run ids of the chunk, in order.
    params : list of dict
        python-control ``params`` overrides, one per run.
    scenario : Scenario
        The set-up (built on the worker).
    settings : dict
        ``timepts``, ``method``, ``dt``, ``window``, ``delta``, ``s_tol``
        passed to the runner.
    runner : callable or None
        Batch runner with the signature of ``simulate_batch``; None for
        the compiled engine (resolved on the worker).
    s0_norm : bool
        Also report ``||s(0)||`` of each run (for the reaching-time bound).
    trajectory_stride : int
        0: metrics only.  k >= 1: also the trajectories, every k-th sample
        (see :mod:`.trajectories`).
    runs_total : int
        Runs of the whole sweep: the compiled engine compiles its SIMD
        lanes when that many runs repay it (``simulate_batch``'s
        ``expected_runs``).  0: this chunk's.
    """

    chunk: int
    run_ids: np.ndarray
    params: list
    scenario: object
    settings: Mapping
    runner: Callable | None = None
    s0_norm: bool = False
    trajectory_stride: int = 0
    extra: dict = field(default_factory=dict)
    runs_total: int = 0


def _s0_norm(system, x0: np.ndarray, params: Mapping) -> float:
    labels = list(system.output_labels)
    rows = [i for i, lab in enumerate(labels) if lab.startswith("s[")]
    y = system.output(0.0, x0, np.zeros(system.ninputs), params=params)
    return float(np.linalg.norm(np.asarray(y)[rows]))


def run_chunk(task: ChunkTask):
    """Run one chunk: ``run_id``, the runner's metrics and ``success``
    (and, with ``task.trajectory_stride``, ``(rows, trajectories)``)."""
    from .trajectories import chunk_frame, signal_columns

    runner = task.runner or default_runner()
    system, compiled, x0 = _prepare(task.scenario, runner)
    n = len(task.run_ids)
    extra = {"return_trajectories": True} if task.trajectory_stride else {}
    if task.runner is None and task.runs_total:
        extra["expected_runs"] = task.runs_total
    with warnings.catch_warnings():
        # one warning per chunk would flood a sweep: the column
        # 'within_tolerance' keeps it, and the sweep counts it once
        warnings.simplefilter("ignore", ConvergenceWarning)
        result = runner(compiled, params=list(task.params),
                        initial_states=np.tile(x0, (n, 1)), **task.settings,
                        **extra)
    if isinstance(result, tuple) != bool(task.trajectory_stride):
        raise RuntimeError(
            f"runner {runner_name(runner)} returned "
            f"{'a tuple' if isinstance(result, tuple) else 'one table'}; "
            f"a sweep's runner returns its table, and (table, "
            f"trajectories) only when the sweep asks for them: use "
            f"sweep(..., trajectories=True) rather than a runner with "
            f"return_trajectories=True")
    trajectories = None
    if task.trajectory_stride:
        result, traj = result
        trajectories = chunk_frame(
            task.run_ids, traj.time, traj.states, traj.outputs,
            signal_columns(compiled.state_labels, compiled.output_labels),
            task.trajectory_stride)
    rows = _result_rows(task, runner, system, x0, result)
    return rows if trajectories is None else (rows, trajectories)


def _result_rows(task: ChunkTask, runner, system, x0, result) -> pd.DataFrame:
    n = len(task.run_ids)
    result = pd.DataFrame(result).reset_index(drop=True)
    if len(result) != n:
        raise RuntimeError(f"runner {runner_name(runner)} returned "
                           f"{len(result)} rows for a chunk of {n} runs")
    missing = [c for c in RESULT_COLUMNS if c not in result]
    if missing:
        raise RuntimeError(f"runner {runner_name(runner)} returned no "
                           f"column(s) {missing}; it has {list(result)}")
    # Only the figures (and their error estimates, when the runner gives
    # them): the parameters are the sweep table's own columns.
    extra = [c for c in ERROR_COLUMNS if c in result]
    result = result[list(RESULT_COLUMNS) + extra].copy()
    result.insert(0, RUN_ID, np.asarray(task.run_ids, dtype=np.int64))
    if task.s0_norm:
        result["s0_norm"] = [_s0_norm(system, x0, p) for p in task.params]
    return result


def iter_local(tasks: Sequence[ChunkTask]) -> Iterator[tuple[int, pd.DataFrame]]:
    """Run chunks in this process, one at a time, with dask's synchronous
    scheduler; yields ``(chunk, result)`` as each finishes."""
    import dask

    for task in tasks:
        result = dask.delayed(run_chunk, pure=False)(task).compute(
            scheduler="synchronous")
        yield task.chunk, result


# Seconds to reach a scheduler, and to go on without any worker.
CONNECT_TIMEOUT = 10.0
NO_WORKERS_TIMEOUT = 60.0


def connect(scheduler, timeout: float | None = None):
    """``(client, owned)`` for an address or a ``distributed.Client``.

    Raises
    ------
    SweepError
        If the address cannot be reached within ``timeout`` seconds
        (default :data:`CONNECT_TIMEOUT`).
    """
    from distributed import Client

    timeout = CONNECT_TIMEOUT if timeout is None else timeout

    if isinstance(scheduler, Client):
        return scheduler, False
    if isinstance(scheduler, str):
        try:
            return Client(scheduler, set_as_default=False,
                          timeout=timeout), True
        except (OSError, TimeoutError) as exc:
            raise SweepError(
                f"cannot reach the Dask scheduler at {scheduler!r} within "
                f"{timeout:g} s ({type(exc).__name__}: {exc}); is "
                f"'dask scheduler' running there?") from None
    raise ValueError(f"parameter 'scheduler' = {scheduler!r} must be None "
                     f"(in-process), 'synchronous', a scheduler address "
                     f"'tcp://host:port' or a distributed.Client")


def iter_distributed(tasks: Sequence[ChunkTask], client, token: str, *,
                     no_workers_timeout: float | None = None,
                     poll: float = 0.2
                     ) -> Iterator[tuple[int, pd.DataFrame]]:
    """Submit every chunk to the cluster; yield results as they complete.

    A chunk whose worker dies is recomputed by the scheduler on another
    worker (``distributed.scheduler.allowed-failures`` deaths per task).
    Once the caller has taken a result (and saved it) its future is
    released, so the cluster forgets it: no worker's death recomputes a
    saved chunk, and no result stays in cluster memory.  Without any
    worker for ``no_workers_timeout`` seconds, or if the scheduler is lost,
    it raises :class:`SweepError`.  If the caller stops iterating (error,
    interrupt), unfinished chunks are cancelled.

    ``no_workers_timeout`` defaults to the Dask configuration value
    ``smtrack.sweep.no-workers-timeout`` (environment variable
    ``DASK_SMTRACK__SWEEP__NO_WORKERS_TIMEOUT``), else
    :data:`NO_WORKERS_TIMEOUT`.
    """
    import time
    import uuid
    from concurrent.futures import CancelledError

    import dask.config
    from distributed import as_completed

    if no_workers_timeout is None:
        no_workers_timeout = float(dask.config.get(
            "smtrack.sweep.no-workers-timeout", NO_WORKERS_TIMEOUT))

    # Keys name the sweep and chunk (readable on the dashboard); the uuid
    # keeps a resumed sweep clear of futures a cancelled one left behind.
    tag = f"smtrack-sweep-{token[:12]}-{uuid.uuid4().hex[:8]}"
    futures = {client.submit(run_chunk, task, key=f"{tag}-chunk-{task.chunk}",
                             pure=False): task.chunk
               for task in tasks}
    # as_completed takes the default client's loop unless told: a sweep in
    # a fresh process has no default client
    queue = as_completed(list(futures), loop=client.loop)
    idle_since = None
    try:
        while not queue.is_empty():
            batch = queue.next_batch(block=False)
            if not batch:
                idle_since = _check_workers(client, idle_since,
                                            no_workers_timeout, len(futures))
                time.sleep(poll)
                continue
            idle_since = None
            for future in batch:
                chunk = futures.pop(future)
                try:
                    result = _gather(future, client, no_workers_timeout,
                                     len(futures) + 1)
                except (CancelledError, OSError) as exc:
                    # the client cancels every future when it loses the
                    # scheduler (reason 'scheduler-connection-lost'), or
                    # the gather's connection closes (CommClosedError)
                    if future.status == "error":
                        raise           # the chunk's own error, not the link
                    raise SweepError(
                        f"lost the Dask scheduler at "
                        f"{_address(client)!r} ({exc.__class__.__name__}: "
                        f"{getattr(exc, 'reason', exc)}) with "
                        f"{len(futures) + 1} chunk(s) not done") from None
                yield chunk, result
                future.release()      # saved by the caller: forget it
    finally:
        if futures:
            client.cancel(list(futures))


def _gather(future, client, no_workers_timeout: float, left: int,
            wait: float = 1.0):
    """The result of a finished future, watching the workers meanwhile.

    A worker killed after finishing a chunk but before its result is
    fetched takes the result with it; the scheduler then computes the
    chunk again, and with no worker left ``future.result()`` would wait
    forever.
    """
    idle_since = None
    while True:
        try:
            return future.result(timeout=wait)
        except TimeoutError:
            idle_since = _check_workers(client, idle_since,
                                        no_workers_timeout, left)


def _address(client) -> str:
    try:
        return client.scheduler.address
    except AttributeError:  # pragma: no cover - a closed client
        return "?"


def _check_workers(client, idle_since, timeout: float, left: int):
    """When the cluster has had no worker since ``idle_since`` (or now),
    raise after ``timeout`` seconds."""
    import time

    try:
        workers = len(client.nthreads())
    except (OSError, TimeoutError) as exc:
        raise SweepError(f"lost the Dask scheduler at {_address(client)!r} "
                         f"({type(exc).__name__}: {exc}) with {left} "
                         f"chunk(s) not done") from None
    if workers:
        return None
    now = time.monotonic()
    if idle_since is None:
        return now
    if now - idle_since > timeout:
        raise SweepError(
            f"the Dask cluster has had no worker for {timeout:g} s with "
            f"{left} chunk(s) not done (start workers for it)")
    return idle_since
