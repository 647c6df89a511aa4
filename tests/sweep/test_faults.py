"""The fault matrix: every fault ends with every row of an uninterrupted
reference sweep, none lost, duplicated or changed, and only the runs that
were not saved computed again.

Each test prints one ``fault-matrix`` line (run with ``-s`` to see them):
the fault, the row counts and the runs computed beyond the 24 of the sweep.
"""

from __future__ import annotations

import contextlib
import functools
import os
import signal
import subprocess
import time
import warnings

import pytest

from smtrack_blocks.sweep import SweepError, sweep
from smtrack_blocks.sweep.store import SweepStore, read_csv
from smtrack_blocks.sweep.stand_in import formula_runner

# several seconds each (clusters, FMU runs, compiles): pytest -m "not slow"
# leaves them out of the quick loop
pytestmark = pytest.mark.slow

from faults import (RUNS, SPACE, ProcessCluster, row_faults,
                     runs_logged, start_sweep, wait_for_chunks)

CLEAN = {"lost": 0, "duplicated": 0, "changed": 0}


@pytest.fixture(scope="module")
def reference():
    return sweep("fig3", runner=formula_runner, **SPACE)


def logged_runner(log, delay=0.0):
    return functools.partial(formula_runner, delay=delay, log=str(log))


def report(fault: str, faults: dict, recomputed: int) -> None:
    print(f"\nfault-matrix | {fault} | lost {faults['lost']} | duplicated "
          f"{faults['duplicated']} | changed {faults['changed']} | "
          f"recomputed {recomputed}")


def finish(out, log, reference, fault, delay=0.0, **kw):
    """Run the sweep (``delay`` as it was started) to its end on ``out``;
    check and report the rows."""
    table = sweep("fig3", runner=logged_runner(log, delay), out=out,
                  **SPACE, **kw)
    faults = row_faults(reference, table)
    assert row_faults(reference, read_csv(out)) == faults
    recomputed = runs_logged(log) - RUNS
    report(fault, faults, recomputed)
    assert faults == CLEAN
    return recomputed


def _saved_and_computed(out, log) -> tuple[int, int]:
    return (len(list(SweepStore(out).parts.glob("chunk-*.csv"))),
            runs_logged(log))


def _assert_resume_computed_only_the_rest(log, saved, computed):
    """The resumed sweep computed exactly the runs of the chunks that were
    not saved: none saved was computed again (the runs recomputed are
    those computed but not saved when the fault struck)."""
    assert runs_logged(log) - computed == RUNS - 2 * saved


@contextlib.contextmanager
def read_only(path):
    """``path`` read-only even for root (``chattr +i``), else skip."""
    if os.geteuid() != 0:
        mode = path.stat().st_mode
        path.chmod(0o555)
        try:
            yield
        finally:
            path.chmod(mode)
        return
    if subprocess.run(["chattr", "+i", str(path)],
                      capture_output=True).returncode != 0:
        pytest.skip("running as root where chattr +i is not available: "
                    "nothing can be made read-only")
    try:
        yield
    finally:
        subprocess.run(["chattr", "-i", str(path)], check=True)


# -- the sweep's own process dies -------------------------------------------
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL],
                         ids=["SIGINT", "SIGKILL"])
def test_killed_sweep_resumes(tmp_path, reference, sig):
    out, log = tmp_path / "s.csv", tmp_path / "runs.log"
    # 0.3 s a chunk: the 8 chunks left after the 4th outlast a test process
    # slowed by a loaded machine (at 0.15 s the sweep could end first)
    proc = start_sweep(out, log, delay=0.3)
    wait_for_chunks(SweepStore(out).parts, 4, proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode != 0 and not out.exists()
    if sig == signal.SIGINT:
        assert "KeyboardInterrupt" in err
        assert "run the same sweep again to compute only the rest" in err
    resumed_from = _saved_and_computed(out, log)
    recomputed = finish(out, log, reference, f"sweep {sig.name}, resumed",
                        delay=0.3)
    _assert_resume_computed_only_the_rest(log, *resumed_from)
    assert recomputed <= 2      # one chunk computed, not yet saved, at most


# -- files of the sweep damaged or missing ----------------------------------
def _torn_mid_line(path):
    text = path.read_text()
    path.write_text(text[:len(text) - 7])     # the last row loses its end


def _empty(path):
    path.write_bytes(b"")


def _undecodable(path):
    path.write_bytes(b"\xff\xfe\x00garbage\x80\n")


def _foreign_stamp(path):
    head, _, body = path.read_text().partition("\n")
    path.write_text(head.replace(head.split()[2], "0" * 64) + "\n" + body)


@pytest.mark.parametrize("damage", [_torn_mid_line, _empty, _undecodable,
                                    _foreign_stamp],
                         ids=["torn mid-line", "empty", "undecodable",
                              "another sweep's"])
def test_a_damaged_chunk_is_named_and_recomputed(tmp_path, reference, damage):
    out, log = tmp_path / "s.csv", tmp_path / "runs.log"
    sweep("fig3", runner=logged_runner(log), out=out, **SPACE)
    path = SweepStore(out).chunk_path(5)
    damage(path)
    out.unlink()
    with pytest.warns(RuntimeWarning, match=f"1 chunk file.*computed again: {path.name}"):
        recomputed = finish(out, log, reference,
                            f"chunk {damage.__name__.strip('_')}")
    assert recomputed == 2            # that chunk's runs, no other


@pytest.mark.parametrize("damage", ["deleted", "torn"])
def test_a_lost_spec_reuses_only_this_sweeps_chunks(tmp_path, reference,
                                                    damage):
    out, log = tmp_path / "s.csv", tmp_path / "runs.log"
    sweep("fig3", runner=logged_runner(log), out=out, **SPACE)
    spec = SweepStore(out).spec_path
    if damage == "deleted":
        spec.unlink()
    else:
        spec.write_text(spec.read_text()[:40])
    with pytest.warns(RuntimeWarning, match="spec.json.*(missing|unreadable)"):
        recomputed = finish(out, log, reference, f"spec {damage}")
    assert recomputed == 0
    assert spec.exists()


def test_another_sweep_without_spec_reuses_nothing(tmp_path):
    # the seed-2 sweep on a seed-1 output whose spec.json was lost
    out, log = tmp_path / "s.csv", tmp_path / "runs.log"
    seed2 = {**SPACE, "seed": 6}
    reference = sweep("fig3", runner=formula_runner, **seed2)
    sweep("fig3", runner=logged_runner(log), out=out, **SPACE)
    SweepStore(out).spec_path.unlink()
    with pytest.warns(RuntimeWarning, match="spec.json' is missing"), \
            pytest.warns(RuntimeWarning, match="12 chunk file.*written by "
                         "another sweep"):
        table = sweep("fig3", runner=logged_runner(log), out=out, **seed2)
    faults = row_faults(reference, table)
    recomputed = runs_logged(log) - 2 * RUNS
    report("another sweep, spec deleted", faults, recomputed)
    assert faults == CLEAN and recomputed == 0  # all 24 of seed 6 computed


def test_another_sweep_on_the_same_output_is_refused(tmp_path, reference):
    out, log = tmp_path / "s.csv", tmp_path / "runs.log"
    sweep("fig3", runner=logged_runner(log), out=out, **SPACE)
    before = out.read_bytes()
    with pytest.raises(ValueError, match="holds a different sweep.*seed"):
        sweep("fig3", runner=logged_runner(log), out=out,
              **{**SPACE, "seed": 6})
    assert out.read_bytes() == before and runs_logged(log) == RUNS
    report("another sweep, refused", row_faults(reference, read_csv(out)), 0)


def test_read_only_output_fails_before_any_work(tmp_path, reference):
    out, log = tmp_path / "s.csv", tmp_path / "runs.log"
    proc = start_sweep(out, log, delay=0.0)
    assert proc.wait(timeout=60) == 0
    parts = SweepStore(out).parts
    for chunk in (3, 7):
        SweepStore(out).chunk_path(chunk).unlink()
    out.unlink()
    before = runs_logged(log)
    with read_only(parts):
        with pytest.raises(PermissionError, match="cannot be written"):
            sweep("fig3", runner=logged_runner(log), out=out, **SPACE)
        assert runs_logged(log) == before     # no chunk of work lost
    recomputed = finish(out, log, reference, "read-only .parts (2 chunks "
                        "missing), then writable")
    assert recomputed == 4            # the two chunks deleted above
    folder = tmp_path / "ro"
    folder.mkdir()
    with read_only(folder), pytest.raises(PermissionError,
                                          match=str(folder)):
        sweep("fig3", runner=logged_runner(log), out=folder / "x.csv",
              **SPACE)


# -- two sweeps at once ------------------------------------------------------
@pytest.mark.parametrize("attempt", range(3))
def test_concurrent_identical_sweeps_share_the_work(tmp_path, reference,
                                                    attempt):
    out, log = tmp_path / "s.csv", tmp_path / "runs.log"
    procs = [start_sweep(out, log, delay=0.05) for _ in range(2)]
    results = [p.communicate(timeout=120) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], results
    assert sum("waiting for it to finish" in err for _, err in results) <= 1
    faults = row_faults(reference, read_csv(out))
    recomputed = runs_logged(log) - RUNS
    report("two identical sweeps at once", faults, recomputed)
    assert faults == CLEAN and recomputed == 0


def test_concurrent_different_sweeps_one_refuses(tmp_path, reference):
    out, log = tmp_path / "s.csv", tmp_path / "runs.log"
    other = {**SPACE, "seed": 6}
    procs = [start_sweep(out, log, delay=0.05),
             start_sweep(out, tmp_path / "other.log", delay=0.05,
                         space=other)]
    results = [p.communicate(timeout=120) for p in procs]
    codes = [p.returncode for p in procs]
    assert sorted(codes) == [0, 1], results
    refused = results[codes.index(1)][1]
    assert "holds a different sweep" in refused
    winner = reference if codes[0] == 0 else sweep(
        "fig3", runner=formula_runner, **other)
    faults = row_faults(winner, read_csv(out))
    report("two different sweeps at once", faults, 0)
    assert faults == CLEAN


# -- the cluster loses workers or its scheduler -----------------------------
@pytest.fixture
def cluster(tmp_path):
    distributed = pytest.importorskip("distributed")  # noqa: F841
    cluster = ProcessCluster(tmp_path / "cluster")
    yield cluster
    cluster.close()


def _kill_busy(cluster, proc, timeout=60):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        victim = cluster.busy_worker()
        if victim is not None:
            cluster.kill(victim)
            return
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    raise AssertionError("no worker was busy")


def test_a_killed_worker_recomputes_no_saved_chunk(tmp_path, reference,
                                                   cluster):
    out, log = tmp_path / "s.csv", tmp_path / "runs.log"
    proc = start_sweep(out, log, delay=0.3, scheduler=cluster.address)
    wait_for_chunks(SweepStore(out).parts, 4, proc)
    _kill_busy(cluster, proc)
    out_text, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    faults = row_faults(reference, read_csv(out))
    recomputed = runs_logged(log) - RUNS
    report("one worker killed", faults, recomputed)
    assert faults == CLEAN
    # at most the dead worker's chunk in flight, and one it finished but
    # whose result had not reached the sweep
    assert recomputed <= 2 * 2


def test_no_worker_left_stops_with_what_was_saved(tmp_path, reference,
                                                  cluster):
    out, log = tmp_path / "s.csv", tmp_path / "runs.log"
    proc = start_sweep(out, log, delay=0.3, scheduler=cluster.address,
                       env={**os.environ,
                            "DASK_SMTRACK__SWEEP__NO_WORKERS_TIMEOUT": "2"})
    wait_for_chunks(SweepStore(out).parts, 4, proc)
    for worker in cluster.workers:
        cluster.kill(worker)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 1
    assert "SweepError: the Dask cluster has had no worker for 2 s" in err
    assert "chunks are saved in" in err and "run the same sweep again" in err
    cluster.workers = [cluster.add_worker() for _ in range(2)]
    cluster.wait_for_workers(2)
    resumed_from = _saved_and_computed(out, log)
    finish(out, log, reference, "both workers killed, resumed", delay=0.3,
           scheduler=cluster.address)
    _assert_resume_computed_only_the_rest(log, *resumed_from)


def test_a_killed_scheduler_stops_with_what_was_saved(tmp_path, reference,
                                                      cluster):
    out, log = tmp_path / "s.csv", tmp_path / "runs.log"
    proc = start_sweep(out, log, delay=0.3, scheduler=cluster.address)
    wait_for_chunks(SweepStore(out).parts, 4, proc)
    cluster.kill(cluster.scheduler)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 1
    assert "SweepError: lost the Dask scheduler at" in err, err
    assert "run the same sweep again" in err
    resumed_from = _saved_and_computed(out, log)
    finish(out, log, reference, "scheduler killed, resumed locally",
           delay=0.3)
    _assert_resume_computed_only_the_rest(log, *resumed_from)


def test_scheduler_address_from_a_fresh_process(tmp_path, reference,
                                                cluster):
    out, log = tmp_path / "s.csv", tmp_path / "runs.log"
    proc = start_sweep(out, log, delay=0.0, scheduler=cluster.address)
    printed, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert printed.split() == [str(RUNS)]
    assert row_faults(reference, read_csv(out)) == CLEAN
    assert runs_logged(log) == RUNS


def test_an_unreachable_scheduler_is_a_clear_error(monkeypatch):
    pytest.importorskip("distributed")
    from smtrack_blocks.sweep import execute

    monkeypatch.setattr(execute, "CONNECT_TIMEOUT", 1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(SweepError, match="cannot reach the Dask "
                           "scheduler at 'tcp://127.0.0.1:9' within 1 s"):
            sweep("fig3", runner=formula_runner,
                  scheduler="tcp://127.0.0.1:9", **SPACE)
