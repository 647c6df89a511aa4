"""``smtrack sweep`` / ``smtrack robustness`` through the real parser."""

from __future__ import annotations

import argparse

import pandas as pd
import pytest

from smtrack_blocks.sweep import sweep
from smtrack_blocks.sweep.cli import add_sweep_commands, parse_grid, parse_sample
from smtrack_blocks.sweep.testing import formula_runner

RUNNER = "smtrack_blocks.sweep.testing:formula_runner"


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
