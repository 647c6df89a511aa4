"""Compile the paper's diagrams ahead of the runs that need them.

:func:`warmup` compiles (or loads) the kernel of every distinct diagram of
the paper's scenarios into the disk cache (:func:`~smtrack_blocks.
compiled.cache.cache_dir`), on several processes at once: a CI job runs
``smtrack warmup`` before its tests, or keeps the cache between runs under
``smtrack cache --key``.  :func:`~smtrack_blocks.reproduce.reproduce`
calls it first, so that its diagrams compile side by side.
"""

from __future__ import annotations

import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor

from . import scenarios

__all__ = ["warmup"]


def _warm(key: str) -> dict:
    """Compile the kernel of scenario ``key`` (in a worker process)."""
    from .compiled import engine

    system = scenarios.get(key).system()
    state = engine.kernel_status(system).state
    start = time.perf_counter()
    engine.compile(system)
    return {"scenario": key, "kernel": state,
            "seconds": time.perf_counter() - start}


def warmup(keys=None, *, jobs: int | None = None) -> list[dict]:
    """Compile the kernels of scenarios ``keys`` (default: all the paper's).

    Parameters
    ----------
    keys : iterable of str, optional
        Scenario keys (:data:`~smtrack_blocks.scenarios.SCENARIOS`).
        Scenarios that share a diagram's structure share one kernel and
        one job.
    jobs : int, optional
        Processes compiling at once (default: the CPUs this process may
        use, at most one per new kernel).  With one, all compile here.

    Returns
    -------
    list of dict
        Per kernel: ``scenario`` (the first that has it), ``kernel``
        (``'loaded'``, ``'cached'`` or ``'new'`` before the warm-up) and
        ``seconds`` (its compile or load).
    """
    from .compiled import engine

    keys = sorted(scenarios.SCENARIOS) if keys is None else list(keys)
    distinct: dict[str, str] = {}
    for key in keys:
        structure = engine.structure_key(scenarios.get(key).system())
        distinct.setdefault(structure, key)
    todo = list(distinct.values())
    fresh = [key for key in todo if engine.kernel_status(
        scenarios.get(key).system()).state == "new"]
    if jobs is None:
        jobs = len(os.sched_getaffinity(0)) if hasattr(
            os, "sched_getaffinity") else (os.cpu_count() or 1)
    if not isinstance(jobs, int) or isinstance(jobs, bool) or jobs < 1:
        raise ValueError(f"parameter 'jobs' = {jobs!r} must be an integer "
                         f">= 1")
    jobs = min(jobs, len(fresh))
    if jobs <= 1:
        return [_warm(key) for key in todo]
    # fresh processes (spawn: nothing of this one's threads or numba state
    # is copied); what they compile reaches this process through the cache
    with ProcessPoolExecutor(max_workers=jobs,
                             mp_context=multiprocessing.get_context("spawn")
                             ) as pool:
        compiled = dict(zip(fresh, pool.map(_warm, fresh)))
    return [compiled.get(key) or _warm(key) for key in todo]
