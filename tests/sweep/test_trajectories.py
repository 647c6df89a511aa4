"""Trajectories from sweeps: Parquet chunks beside the CSV, estimated
first, resumed like the metrics."""

from __future__ import annotations

import functools

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("pyarrow")

from smtrack_blocks.sweep import read_trajectories, sweep  # noqa: E402
from smtrack_blocks.sweep.store import SweepStore  # noqa: E402
from smtrack_blocks.sweep.stand_in import formula_runner  # noqa: E402
from smtrack_blocks.sweep.trajectories import signal_columns  # noqa: E402

KW = dict(grid={"mu": [0.1, 0.5]}, samples={"mass": (0.5, 1.5)}, runs=3,
          seed=2, chunk_size=4, progress=False, horizon=2.0, window=1.0,
          dt=0.01)                              # 6 runs, 2 chunks, 201 samples


def test_trajectories_are_written_and_read_back(tmp_path):
    out = tmp_path / "t.csv"
    table = sweep("fig3", runner=formula_runner, out=out, trajectories=True,
                  trajectory_stride=10, **KW)
    traj = read_trajectories(out)
    assert sorted(traj["run_id"].unique()) == list(table["run_id"])
    times = np.round(np.arange(0.0, 2.0 + 1e-9, 0.1), 12)
    assert np.allclose(traj.loc[traj.run_id == 0, "time"], times)
    system = __import__("smtrack_blocks").scenarios.get("fig3").system()
    columns = signal_columns(system.state_labels, system.output_labels)
    assert list(traj.columns) == ["run_id", "time", *columns]
    # the formula runner's signal j is sin(theta + j), theta = f + t: each
    # column sits where its index says (sin(theta + 2) from the first two)
    s0, s1, s2 = (traj[c].to_numpy() for c in columns[:3])
    cos_theta = (s1 - s0 * np.cos(1.0)) / np.sin(1.0)
    np.testing.assert_allclose(s2, s0 * np.cos(2.0) + cos_theta * np.sin(2.0),
                               atol=1e-9)
    some = read_trajectories(out, runs=[1, 4], columns=[columns[1]])
    assert list(some.columns) == ["run_id", "time", columns[1]]
    assert sorted(some["run_id"].unique()) == [1, 4]


def test_the_real_engine_trajectories_end_at_the_final_distance(tmp_path):
    pytest.importorskip("numba")
    out = tmp_path / "real.csv"
    table = sweep("fig3", out=out, trajectories=True, trajectory_stride=50,
                  **KW)
    last = read_trajectories(out, columns=["distance"]).groupby(
        "run_id")["distance"].last()
    np.testing.assert_allclose(last.to_numpy(),
                               table["final_distance"].to_numpy(), rtol=0,
                               atol=0)


@pytest.mark.parametrize("damage", ["deleted", "torn", "another sweep's"])
def test_a_damaged_trajectory_chunk_is_recomputed(tmp_path, counting, damage):
    out = tmp_path / "t.csv"
    sweep("fig3", runner=formula_runner, out=out, trajectories=True, **KW)
    store = SweepStore(out)
    path = store.trajectory_path(1)
    reference = read_trajectories(out)
    if damage == "deleted":
        path.unlink()
    elif damage == "torn":
        path.write_bytes(path.read_bytes()[:-100])
    else:
        import pyarrow.parquet as pq
        table = pq.read_table(path)
        pq.write_table(table.replace_schema_metadata(
            {b"smtrack-sweep": b"0" * 64}), path)
    runner = counting()
    with pytest.warns(RuntimeWarning, match="traj-000001.parquet"):
        sweep("fig3", runner=runner, out=out, trajectories=True, **KW)
    assert (runner.calls, runner.runs) == (1, 2)      # chunk 1 only
    pd.testing.assert_frame_equal(read_trajectories(out), reference,
                                  check_exact=True)


def test_a_sweep_without_trajectories_is_another_sweep(tmp_path):
    out = tmp_path / "t.csv"
    sweep("fig3", runner=formula_runner, out=out, **KW)
    with pytest.raises(ValueError, match="holds a different sweep.*"
                       "trajectory_stride"):
        sweep("fig3", runner=formula_runner, out=out, trajectories=True,
              **KW)


@pytest.mark.parametrize("kwargs, error, match", [
    (dict(trajectories=True), ValueError, "trajectories=True needs out="),
    (dict(trajectories="yes"), TypeError, "'trajectories' = 'yes' must be"),
    (dict(trajectories=True, trajectory_stride=0), ValueError,
     "'trajectory_stride' = 0 must be an integer >= 1"),
    (dict(runner=functools.partial(formula_runner, return_trajectories=True)),
     ValueError, "has return_trajectories=True.*pass trajectories=True"),
])
def test_trajectory_options_are_checked_first(kwargs, error, match):
    with pytest.raises(error, match=match):
        sweep("fig3", **{"runner": formula_runner, **KW, **kwargs})


def test_trajectories_beyond_the_memory_are_refused_before_any_run(
        tmp_path, counting, monkeypatch):
    from smtrack_blocks.framework import checks

    monkeypatch.setattr(checks, "available_memory", lambda: 2**20)
    runner = counting()
    with pytest.raises(MemoryError, match=r"one chunk of trajectories .* "
                       r"MiB per run\) needs .*smaller chunk_size"):
        sweep("fig3", runner=runner, out=tmp_path / "t.csv",
              trajectories=True, **{**KW, "horizon": 60.0})
    assert runner.calls == 0


def test_the_cli_keeps_trajectories_and_says_how_big(tmp_path, capsys):
    from smtrack_blocks.cli import main as cli

    out = tmp_path / "t.csv"
    assert cli.main(["sweep", "fig3", "--grid", "mu=0.1,0.5", "--horizon",
                     "2", "--window", "1", "--dt", "0.01", "--trajectories",
                     "--trajectory-stride", "10", "--out", str(out),
                     "--no-progress", "--runner",
                     "smtrack_blocks.sweep.stand_in:formula_runner"]) == 0
    err = capsys.readouterr().err
    assert "smtrack: trajectories: 21 samples x" in err
    assert len(read_trajectories(out)) == 2 * 21
