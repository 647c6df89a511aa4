"""Tools of the fault matrix: a Dask cluster of real processes to kill, a
sweep in a subprocess, and a row-by-row comparison with a reference.

The runner is :func:`~smtrack_blocks.sweep.stand_in.formula_runner` with a
``log`` file, so the runs computed are counted wherever they ran (this
process, a subprocess, a worker).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from smtrack_blocks.sweep.space import RUN_ID

# 24 runs in 12 chunks; every test of the matrix sweeps this space
SPACE = dict(grid={"mu": [0.1, 0.5], "eta": [5.0, 20.0]},
             samples={"mass": (0.5, 1.5), "target_speed": (0.0, 2.0)},
             runs=6, seed=5, chunk_size=2, progress=False)
RUNS, CHUNKS = 24, 12

SWEEP_SCRIPT = """
import functools, json, sys
from smtrack_blocks.sweep import sweep
from smtrack_blocks.sweep.stand_in import formula_runner
args = json.loads(sys.argv[1])
runner = functools.partial(formula_runner, delay=args["delay"],
                           log=args["log"])
table = sweep("fig3", runner=runner, out=args["out"],
              scheduler=args["scheduler"], **args["space"])
print(len(table))
"""


def runs_logged(log) -> int:
    """Runs the formula runner computed with ``log`` (0 if none)."""
    path = Path(log)
    if not path.exists():
        return 0
    return sum(int(line) for line in path.read_text().split())


def row_faults(reference: pd.DataFrame, table: pd.DataFrame) -> dict:
    """Rows of ``reference`` lost, duplicated or changed in ``table``,
    compared by run id, every column exactly (NaN equals NaN)."""
    counts = table[RUN_ID].value_counts()
    duplicated = int((counts - 1).clip(lower=0).sum())
    ids = reference[RUN_ID]
    lost = int((~ids.isin(table[RUN_ID])).sum())
    if list(table.columns) != list(reference.columns):
        return {"lost": lost, "duplicated": duplicated,
                "changed": len(reference) - lost}
    mine = table.drop_duplicates(RUN_ID).set_index(RUN_ID)
    theirs = reference.set_index(RUN_ID).loc[ids[ids.isin(mine.index)]]
    mine = mine.loc[theirs.index]
    differs = np.zeros(len(theirs), bool)
    for column in theirs.columns:
        a, b = theirs[column].to_numpy(), mine[column].to_numpy()
        same = a == b
        if a.dtype.kind == "f" and b.dtype.kind == "f":
            same |= np.isnan(a) & np.isnan(b)
        differs |= ~same
    changed = int(differs.sum())
    return {"lost": lost, "duplicated": duplicated, "changed": changed}


def start_sweep(out, log, *, delay=0.2, scheduler=None, space=SPACE,
                **popen) -> subprocess.Popen:
    """The sweep of ``space`` in a fresh Python process (no Dask client of
    its own making but the one the sweep opens)."""
    args = json.dumps({"out": str(out), "log": str(log), "delay": delay,
                       "scheduler": scheduler, "space": space})
    return subprocess.Popen([sys.executable, "-c", SWEEP_SCRIPT, args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, **popen)


def wait_for_chunks(parts: Path, n: int, proc=None, timeout=60.0) -> int:
    """Wait until ``parts`` holds at least ``n`` chunk files."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        have = len(list(parts.glob("chunk-*.csv"))) if parts.exists() else 0
        if have >= n:
            return have
        if proc is not None and proc.poll() is not None:
            raise AssertionError(f"the sweep ended early: "
                                 f"{proc.communicate()}")
        time.sleep(0.02)
    raise AssertionError(f"fewer than {n} chunks in {parts} after {timeout} s")


class ProcessCluster:
    """A Dask scheduler and workers, each a process of its own (no nanny,
    so a killed worker stays dead)."""

    def __init__(self, folder: Path, workers: int = 2):
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.file = self.folder / "scheduler.json"
        self.scheduler = self._spawn("scheduler", "--no-dashboard",
                                     "--port", "0")
        deadline = time.monotonic() + 60
        while not self.file.exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        self.address = json.loads(self.file.read_text())["address"]
        self.workers = [self.add_worker() for _ in range(workers)]
        self.wait_for_workers(workers)

    def _spawn(self, *args) -> subprocess.Popen:
        return subprocess.Popen(
            [sys.executable, "-m", "dask", *args[:1],
             "--scheduler-file", str(self.file), *args[1:]],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            env={**os.environ, "PYTHONWARNINGS": "ignore"})

    def add_worker(self) -> subprocess.Popen:
        worker = self._spawn("worker", "--no-nanny", "--nthreads", "1",
                             "--no-dashboard", "--death-timeout", "30")
        return worker

    def wait_for_workers(self, n: int, timeout: float = 60.0) -> None:
        from distributed import Client

        with Client(self.address, set_as_default=False, timeout=30) as c:
            c.wait_for_workers(n, timeout=timeout)

    def busy_worker(self) -> subprocess.Popen | None:
        """A worker process computing a task now (or None)."""
        from distributed import Client

        with Client(self.address, set_as_default=False, timeout=30) as c:
            busy = {w for w, keys in c.processing().items() if keys}
            pids = c.run(os.getpid)
        for worker in self.workers:
            if worker.poll() is None and any(
                    pids[w] == worker.pid for w in busy if w in pids):
                return worker
        return None

    def kill(self, proc: subprocess.Popen) -> None:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()

    def close(self) -> None:
        for proc in [*self.workers, self.scheduler]:
            if proc.poll() is None:
                proc.kill()
            proc.wait()
