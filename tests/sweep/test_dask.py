"""Scale-out on Dask: a LocalCluster of two worker processes.

The runner is the formula stand-in (importable on the workers), so these
tests check the scheduling, gathering and rescheduling, not the physics.
"""

from __future__ import annotations

import functools
import logging
import os
import signal
import threading
import time

import pandas as pd
import pytest

distributed = pytest.importorskip("distributed")

from smtrack_blocks.sweep import robustness, sweep  # noqa: E402
from smtrack_blocks.sweep.store import SweepStore  # noqa: E402
from smtrack_blocks.sweep.stand_in import formula_runner  # noqa: E402

# several seconds each (clusters, FMU runs, compiles): pytest -m "not slow"
# leaves them out of the quick loop
pytestmark = pytest.mark.slow

KW = dict(grid={"mu": [0.1, 0.5], "eta": [5.0, 20.0]},
          samples={"mass": (0.5, 1.5), "target_speed": (0.0, 2.0)},
          runs=6, seed=5, chunk_size=2, progress=False)  # 24 runs, 12 chunks


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1,
        dashboard_address=None, silence_logs=logging.ERROR)
    client = distributed.Client(cluster)
    yield client
    client.close()
    cluster.close()


def test_cluster_sweep_equals_local_row_for_row(client):
    local = sweep("fig3", runner=formula_runner, **KW)
    remote = sweep("fig3", runner=formula_runner, scheduler=client, **KW)
    pd.testing.assert_frame_equal(remote, local, check_exact=True)
    # both workers took part (chunks were spread, not run on the client)
    seen = client.run(lambda: __import__(
        "smtrack_blocks.sweep.execute", fromlist=["_PREPARED"])._PREPARED)
    assert len(seen) == 2 and all(seen.values())


def test_scheduler_address_string(client):
    address = client.scheduler.address
    local = robustness("fig3", runs=6, seed=1, chunk_size=2,
                       runner=formula_runner, progress=False)
    remote = robustness("fig3", runs=6, seed=1, chunk_size=2,
                        runner=formula_runner, progress=False,
                        scheduler=address)
    pd.testing.assert_frame_equal(remote.table, local.table, check_exact=True)


def test_killing_a_worker_mid_sweep_loses_nothing(client, tmp_path):
    local = sweep("fig3", runner=formula_runner, **KW)
    slow = functools.partial(formula_runner, delay=0.4)
    out = tmp_path / "killed.csv"
    parts = SweepStore(out).parts
    result: dict = {}

    def run():
        try:
            result["table"] = sweep("fig3", runner=slow, scheduler=client,
                                    out=out, **KW)
        except BaseException as exc:  # reported by the main thread
            result["error"] = exc

    thread = threading.Thread(target=run)
    thread.start()
    victim = None
    deadline = time.monotonic() + 60
    while victim is None and time.monotonic() < deadline:
        if parts.exists() and any(parts.glob("chunk-*.csv")):
            busy = [w for w, keys in client.processing().items() if keys]
            if busy:
                victim = busy[0]
        time.sleep(0.05)
    assert victim is not None, "no worker was busy mid-sweep"
    pids = client.run(os.getpid)
    os.kill(pids[victim], signal.SIGKILL)
    thread.join(timeout=120)
    assert not thread.is_alive()
    assert "error" not in result, result.get("error")
    assert len(list(parts.glob("chunk-*.csv"))) == 12
    pd.testing.assert_frame_equal(result["table"], local, check_exact=True)
    assert victim not in client.scheduler_info()["workers"]  # it really died


def test_cluster_sweep_on_the_compiled_engine_equals_local(client):
    # The real batch engine on the workers: they load the kernel the local
    # run compiled from the disk cache, and give the same rows bit for bit.
    pytest.importorskip("numba")
    kw = dict(grid={"mu": [0.2, 0.5], "eta": [5.0, 10.0]}, horizon=5.0,
              window=2.0, chunk_size=2, progress=False)
    local = sweep("fig3", **kw)
    remote = sweep("fig3", scheduler=client, **kw)
    pd.testing.assert_frame_equal(remote, local, check_exact=True)
    assert local["success"].all()


def test_cluster_sweep_keeps_the_same_trajectories(client, tmp_path):
    pytest.importorskip("pyarrow")
    from smtrack_blocks.sweep import read_trajectories

    kw = {**KW, "horizon": 2.0, "window": 1.0, "dt": 0.01,
          "trajectories": True, "trajectory_stride": 20}
    local = sweep("fig3", runner=formula_runner, out=tmp_path / "l.csv", **kw)
    remote = sweep("fig3", runner=formula_runner, scheduler=client,
                   out=tmp_path / "r.csv", **kw)
    pd.testing.assert_frame_equal(remote, local, check_exact=True)
    pd.testing.assert_frame_equal(read_trajectories(tmp_path / "r.csv"),
                                  read_trajectories(tmp_path / "l.csv"),
                                  check_exact=True)
