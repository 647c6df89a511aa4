"""Command-line mistakes in a fresh process: one line naming the option,
before any work, and the exit code (2: a bad argument, 1: a path)."""

import subprocess
import sys

import pytest


def _smtrack(*args):
    done = subprocess.run([sys.executable, "-m", "smtrack_blocks.cli.main",
                           *args], capture_output=True, text=True,
                          timeout=300)
    return done.returncode, done.stderr


def test_a_runner_that_cannot_be_imported_is_one_line(tmp_path):
    pytest.importorskip("dask")
    code, err = _smtrack("sweep", "fig3", "--grid", "mu=0.1,0.2", "--runner",
                         "no_such_module:run", "--out", str(tmp_path / "s"))
    assert code == 2
    assert err.strip().splitlines() == [
        "smtrack sweep: error: --runner 'no_such_module:run': module "
        "'no_such_module' cannot be imported (No module named "
        "'no_such_module')"]


def test_an_unwritable_study_folder_names_out(tmp_path):
    pytest.importorskip("numba")
    blocker = tmp_path / "file"
    blocker.write_text("")
    code, err = _smtrack("study", "constraints", "--quick", "--out",
                         str(blocker / "inside"))
    assert code == 1
    assert "error: --out" in err and "is not a folder this process can " \
        "write to" in err
    assert len(err.strip().splitlines()) == 1


def test_an_unwritable_csv_fails_before_the_crosscheck_runs(tmp_path):
    pytest.importorskip("fmpy")
    code, err = _smtrack("fmu", "crosscheck", "--csv",
                         str(tmp_path / "missing" / "table.csv"))
    assert code == 1
    assert "error: --csv" in err and "cannot be written" in err


def test_a_runner_without_the_function_is_one_line(tmp_path):
    pytest.importorskip("dask")
    code, err = _smtrack("sweep", "fig3", "--grid", "mu=0.1,0.2", "--runner",
                         "json:no_such_function", "--out", str(tmp_path / "s"))
    assert code == 2
    assert err.strip().splitlines() == [
        "smtrack sweep: error: --runner 'json:no_such_function': module "
        "'json' has no 'no_such_function'"]


def test_a_csv_that_is_a_folder_is_named(tmp_path):
    from smtrack_blocks.cli.paths import writable_file

    with pytest.raises(OSError, match=r"--csv '.*' is a folder; give a file "
                                      r"name"):
        writable_file("--csv", tmp_path)
