"""``smtrack sweep`` / ``smtrack robustness`` through the real parser."""

from __future__ import annotations

import argparse

import pandas as pd
import pytest

from smtrack_blocks.sweep import sweep
from smtrack_blocks.cli.sweep_commands import add_sweep_commands, parse_grid, parse_sample
from smtrack_blocks.sweep.store import SweepStore
from smtrack_blocks.sweep.stand_in import formula_runner

RUNNER = "smtrack_blocks.sweep.stand_in:formula_runner"


def run(argv) -> int:
    parser = argparse.ArgumentParser()
    add_sweep_commands(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return args.func(args)


def test_parsers():
    assert parse_grid(["mu=0.1,0.5", "eta=10"]) == {"mu": [0.1, 0.5],
                                                    "eta": [10.0]}
    assert parse_sample(["mass=0.5:1.5", "eta=log:1:100",
                         "beta=choice:2,3"]) == {
        "mass": (0.5, 1.5), "eta": ("loguniform", 1.0, 100.0),
        "beta": ("choice", [2.0, 3.0])}
    with pytest.raises(ValueError, match="name=value"):
        parse_grid(["mu"])
    with pytest.raises(ValueError, match="'x' is not a number"):
        parse_sample(["mass=x:1"])


def test_sweep_command_writes_the_api_table(tmp_path, capsys):
    out = tmp_path / "s.csv"
    code = run(["sweep", "fig3", "--grid", "mu=0.1,0.5", "--sample",
                "mass=0.5:1.5", "--samples", "3", "--seed", "4", "--out",
                str(out), "--no-progress", "--runner", RUNNER])
    assert code == 0 and "6 runs" in capsys.readouterr().out
    assert out.with_suffix(".png").stat().st_size > 1000
    api = sweep("fig3", grid={"mu": [0.1, 0.5]}, samples={"mass": (0.5, 1.5)},
                runs=3, seed=4, runner=formula_runner, progress=False)
    pd.testing.assert_frame_equal(pd.read_csv(out), api, check_exact=True)


def test_robustness_command_writes_csv_and_png(tmp_path, capsys):
    out = tmp_path / "r.csv"
    code = run(["robustness", "--runs", "5", "--out", str(out),
                "--no-progress", "--runner", RUNNER])
    assert code == 0
    assert len(pd.read_csv(out)) == 5
    assert out.with_suffix(".png").stat().st_size > 1000
    assert "within bound (16) = 400" in capsys.readouterr().out


def test_bad_sweep_arguments_raise_value_error(tmp_path):
    with pytest.raises(ValueError, match="'masss'"):
        run(["sweep", "fig3", "--grid", "masss=1", "--out",
             str(tmp_path / "x.csv"), "--runner", RUNNER])


# -- one line, one exit code per kind of failure ------------------------------
def main(argv, capsys):
    from smtrack_blocks.cli import main as cli

    code = cli.main(argv)
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err, err
    return code, err


def test_chunk_size_zero_is_an_error_not_the_default(tmp_path, capsys):
    code, err = main(["sweep", "fig3", "--grid", "mu=0.1", "--chunk-size", "0",
                      "--out", str(tmp_path / "x.csv"), "--runner", RUNNER],
                     capsys)
    assert code == 2
    assert err == ("smtrack sweep: error: parameter 'chunk_size' = 0 must be "
                   "an integer >= 1")


@pytest.mark.parametrize("command", [["sweep", "fig3", "--grid", "mu=0.1"],
                                     ["robustness", "fig3", "--runs", "2"]])
def test_window_is_an_option_and_must_be_shorter_than_the_horizon(
        tmp_path, capsys, command):
    out = tmp_path / "x.csv"
    code, err = main([*command, "--horizon", "10", "--window", "10", "--out",
                      str(out), "--runner", RUNNER, "--no-progress"], capsys)
    assert code == 2 and not out.exists()
    assert "parameter 'window' = 10 must be shorter than horizon = 10" in err
    code, _ = main([*command, "--horizon", "10", "--window", "5", "--out",
                    str(out), "--runner", RUNNER, "--no-progress"], capsys)
    assert code == 0 and len(pd.read_csv(out)) >= 1


def test_robustness_takes_the_scenario_positionally(tmp_path, capsys):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    assert run(["robustness", "fig5", "--runs", "3", "--out", str(a),
                "--no-progress", "--runner", RUNNER]) == 0
    # the option form of earlier releases still works
    assert run(["robustness", "--scenario", "fig5", "--runs", "3", "--out",
                str(b), "--no-progress", "--runner", RUNNER]) == 0
    pd.testing.assert_frame_equal(pd.read_csv(a), pd.read_csv(b))
    assert "runs of fig5" in capsys.readouterr().out


def test_ctrl_c_ends_in_one_line_that_says_how_to_resume(tmp_path, capsys,
                                                         monkeypatch,
                                                         counting):
    from smtrack_blocks.cli import sweep_commands as sweep_cli

    out = tmp_path / "x.csv"
    monkeypatch.setattr(sweep_cli, "_runner",
                        lambda text: counting(fail_on_call=3))
    argv = ["sweep", "fig3", "--grid", "mu=0.1,0.2,0.3,0.4", "--chunk-size",
            "1", "--out", str(out), "--no-progress", "--runner", RUNNER]
    code, err = main(argv, capsys)
    assert code == 130
    assert err == (f"smtrack sweep: error: interrupted; 2 of 4 chunks are "
                   f"saved in '{out}.parts'; run the same command again to "
                   f"compute only the rest")
    resumed = counting()
    monkeypatch.setattr(sweep_cli, "_runner", lambda text: resumed)
    assert main(argv, capsys)[0] == 0
    assert resumed.runs == 2


def test_a_lost_scheduler_ends_in_one_line(tmp_path, capsys, monkeypatch):
    from smtrack_blocks.sweep import SweepError, core

    def lost(*args, **kwargs):
        error = SweepError("lost the Dask scheduler at 'tcp://h:1' "
                           "(FutureCancelledError: scheduler-connection-lost)")
        error.add_note("3 of 9 chunks are saved in 'x.csv.parts'; run the "
                       "same sweep again to compute only the rest")
        raise error

    monkeypatch.setattr(core, "sweep", lost)
    code, err = main(["sweep", "fig3", "--grid", "mu=0.1", "--out",
                      str(tmp_path / "x.csv")], capsys)
    assert code == 1
    assert err.startswith("smtrack sweep: error: lost the Dask scheduler")
    assert err.endswith("3 of 9 chunks are saved in 'x.csv.parts'; run the "
                        "same command again to compute only the rest")


def test_an_unwritable_output_fails_before_any_run(tmp_path, capsys,
                                                   monkeypatch, counting):
    from smtrack_blocks.cli import sweep_commands as sweep_cli

    blocker = tmp_path / "file"
    blocker.write_text("")
    runner = counting()
    monkeypatch.setattr(sweep_cli, "_runner", lambda text: runner)
    code, err = main(["sweep", "fig3", "--grid", "mu=0.1", "--out",
                      str(blocker / "x.csv"), "--runner", RUNNER], capsys)
    assert code == 1 and runner.calls == 0
    assert err.startswith(f"smtrack sweep: error: out = '{blocker}/x.csv' "
                          f"cannot be written")


def test_an_unreachable_scheduler_fails_before_any_file(tmp_path, capsys,
                                                        monkeypatch):
    pytest.importorskip("distributed")
    from smtrack_blocks.sweep import execute

    monkeypatch.setattr(execute, "CONNECT_TIMEOUT", 0.5)
    out = tmp_path / "x.csv"
    code, err = main(["sweep", "fig3", "--grid", "mu=0.1", "--scheduler",
                      "tcp://127.0.0.1:9", "--out", str(out), "--runner",
                      RUNNER], capsys)
    assert code == 1 and not SweepStore(out).parts.exists()
    assert err.startswith("smtrack sweep: error: cannot reach the Dask "
                          "scheduler at 'tcp://127.0.0.1:9' within 0.5 s")
