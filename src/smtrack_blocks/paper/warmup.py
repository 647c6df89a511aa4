"""Compile diagrams ahead of the runs that need them, several at once.

:func:`compile_systems` compiles (or loads) the kernels of the diagrams
some picklable builders make into the disk cache
(:func:`~smtrack_blocks.compiled.runtime.kernel_cache.cache_dir`), on several processes
at once; this process then loads each in a fraction of a second.
:func:`warmup` does it for the paper's scenarios (``smtrack warmup``: a CI
job's first step), :func:`~smtrack_blocks.paper.reproduce.reproduce` and the
studies for the diagrams they are about to run.
"""

from __future__ import annotations

import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor

from ..framework.checks import check_integer

__all__ = ["warmup", "compile_systems"]


def _compile(builder) -> dict:
    """Compile the kernel of the system ``builder()`` (in a worker)."""
    from ..compiled import engine

    system = builder()
    state = engine.kernel_status(system).state
    start = time.perf_counter()
    engine.compile(system)
    return {"system": system.name, "kernel": state,
            "seconds": time.perf_counter() - start}


def _cpus() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(
        os, "sched_getaffinity") else (os.cpu_count() or 1)


def compile_systems(builders, *, jobs: int | None = None) -> list[dict]:
    """Compile the kernels of the systems ``builders`` make.

    Parameters
    ----------
    builders : iterable of callable
        Each returns a diagram when called with no arguments, and pickles
        (a module-level function, a ``functools.partial`` of one, a
        scenario's ``system``).  Diagrams of one structure share a kernel
        and a job.
    jobs : int, optional
        Processes compiling at once (default: the CPUs this process may
        use, at most one per new kernel).  With one, all compile here.

    Returns
    -------
    list of dict
        Per distinct kernel, in the order of ``builders``: ``system`` (the
        first diagram's name), ``kernel`` (``'loaded'``, ``'cached'`` or
        ``'new'`` before) and ``seconds`` (its compile or load here, or in
        a worker).
    """
    from ..compiled import engine

    if jobs is None:
        jobs = _cpus()
    jobs = check_integer("jobs", jobs, 1)
    distinct: dict[str, object] = {}
    fresh = []
    for builder in builders:
        system = builder()
        key = engine.structure_key(system)
        if key not in distinct:
            distinct[key] = builder
            if engine.kernel_status(system).state == "new":
                fresh.append(key)
    jobs = min(jobs, len(fresh))
    done: dict[str, dict] = {}
    if jobs > 1:
        # fresh processes (spawn: nothing of this one's threads or numba
        # state is copied); what they compile reaches this one by the cache
        with ProcessPoolExecutor(
                max_workers=jobs,
                mp_context=multiprocessing.get_context("spawn")) as pool:
            done = dict(zip(fresh, pool.map(
                _compile, [distinct[key] for key in fresh])))
    return [done.get(key) or _compile(builder)
            for key, builder in distinct.items()]


def warmup(keys=None, *, jobs: int | None = None) -> list[dict]:
    """Compile the kernels of scenarios ``keys`` (default: all the paper's).

    Parameters
    ----------
    keys : iterable of str, optional
        Scenario keys (:data:`~smtrack_blocks.paper.scenarios.SCENARIOS`).
    jobs : int, optional
        As in :func:`compile_systems`.

    Returns
    -------
    list of dict
        :func:`compile_systems`' rows, each with the ``scenario`` it
        stands for.
    """
    from . import scenarios

    keys = sorted(scenarios.SCENARIOS) if keys is None else list(keys)
    rows = compile_systems([scenarios.get(key).system for key in keys],
                           jobs=jobs)
    for row, key in zip(rows, _first_of_each(keys)):
        row["scenario"] = key
    return rows


def _first_of_each(keys) -> list[str]:
    """The first scenario of each distinct kernel, in order."""
    from . import scenarios
    from ..compiled import engine

    seen, first = set(), []
    for key in keys:
        structure = engine.structure_key(scenarios.get(key).system())
        if structure not in seen:
            seen.add(structure)
            first.append(key)
    return first
