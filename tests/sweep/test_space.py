"""Sweep spaces: validation before any work, seeding, overrides."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from smtrack_blocks.paper import scenarios
from smtrack_blocks.blocks.targets import speed_bound
from smtrack_blocks.sweep import sweep
from smtrack_blocks.sweep.params import ParameterInfo
from smtrack_blocks.sweep.stand_in import formula_runner


def never(*args, **kwargs):
    raise AssertionError("the runner must not be called for bad input")


never.sweep_name = "never"


@pytest.mark.parametrize("kwargs, words", [
    (dict(grid={"masss": [1.0]}), ["'masss'", "not a parameter", "mass"]),
    (dict(grid={}), ["'grid'", "empty"]),
    (dict(grid={"mu": []}), ["'mu'", "empty"]),
    (dict(grid={"mu": [0.1, float("nan")]}), ["'mu'", "nan", "finite"]),
    (dict(grid={"mass": [-1.0]}), ["'mass'", "-1.0", "> 0"]),
    (dict(grid={"mass[2]": [1.0]}), ["'mass[2]'", "index 2", "< 2"]),
    (dict(samples={"mass": (1.5, 0.5)}, runs=3),
     ["'mass'", "low = 1.5 > high = 0.5", "low <= high"]),
    (dict(samples={"mass": (float("nan"), 1.0)}, runs=3),
     ["'mass'", "low", "nan", "finite"]),
    (dict(samples={"mass": (0.5, 1.5)}, runs=0), ["'runs'", "0", ">= 1"]),
    (dict(samples={"mass": (0.5, 1.5)}, runs=-2), ["'runs'", "-2", ">= 1"]),
    (dict(samples={"mass": (0.5, 1.5)}), ["'runs'", "required"]),
    (dict(samples={"eta": ("loguniform", 0.0, 10.0)}, runs=2),
     ["'eta'", "low = 0.0", "low > 0"]),
    (dict(samples={"mu": ("gauss", 0.1, 1.0)}, runs=2),
     ["'mu'", "'gauss'", "uniform"]),
    (dict(samples={"target_speed": (-1.0, 1.0)}, runs=2),
     ["'target_speed'", "-1.0", ">= 0"]),
    (dict(grid={"mu": [0.1]}, samples={"mu": (0.1, 1.0)}, runs=2),
     ["'mu'", "also in the grid"]),
    (dict(), ["grid", "samples"]),
    (dict(grid={"mu": [0.1]}, chunk_size=0), ["'chunk_size'", "0", ">= 1"]),
    (dict(grid={"mu": [0.1]}, scheduler="localhost"),
     ["'scheduler'", "'localhost'", "tcp://"]),
    (dict(grid={"mu": [0.1]}, seed=-1), ["'seed'", "-1", ">= 0"]),
])
def test_bad_input_is_refused_before_any_run(kwargs, words, tmp_path):
    out = tmp_path / "bad.csv"
    with pytest.raises(ValueError) as err:
        sweep("fig3", runner=never, progress=False, out=out, **kwargs)
    message = str(err.value)
    for word in words:
        assert word in message, message
    assert not out.exists()


def test_unknown_scenario_lists_keys():
    with pytest.raises(ValueError, match="fig3"):
        sweep("fig99", grid={"mu": [0.1]}, runner=never, progress=False)


def test_grid_is_full_factorial_in_order():
    table = sweep("fig3", grid={"mu": [0.1, 0.5], "eta": [5, 10, 20]},
                  runner=formula_runner, progress=False, chunk_size=4)
    assert list(table["run_id"]) == list(range(6))
    assert list(table["mu"]) == [0.1] * 3 + [0.5] * 3
    assert list(table["eta"]) == [5.0, 10.0, 20.0] * 2
    assert table["final_distance"].nunique() == 6  # every run differs


def test_seeded_draws_reproducible_and_independent_of_run_count():
    kw = dict(samples={"mass": (0.5, 1.5), "eta": ("loguniform", 1, 100)},
              seed=7, runner=formula_runner, progress=False)
    a = sweep("fig3", runs=20, chunk_size=3, **kw)
    b = sweep("fig3", runs=20, chunk_size=8, **kw)
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    head = sweep("fig3", runs=5, **kw)
    pd.testing.assert_frame_equal(head, a.iloc[:5], check_exact=True)
    other = sweep("fig3", runs=5, **{**kw, "seed": 8})
    assert not np.allclose(other["mass"], head["mass"])
    assert a["mass"].between(0.5, 1.5).all()
    assert a["eta"].between(1, 100).all()


def test_grid_points_share_draws():
    table = sweep("fig3", grid={"mu": [0.1, 0.5]},
                  samples={"mass": (0.5, 1.5)}, runs=4, seed=3,
                  runner=formula_runner, progress=False)
    assert np.array_equal(table["mass"][:4], table["mass"][4:])


def test_overrides_index_and_target_speed():
    sc = scenarios.get("fig3")
    info = ParameterInfo(sc.build(), sc.params)
    out = info.overrides({"mass[1]": 2.0, "target_speed": 1.0, "mu": 0.2})
    assert np.array_equal(out["mass"], [1.0, 2.0])
    assert out["mu"] == 0.2
    assert speed_bound(out["target_offset"], out["target_amplitude"]) == \
        pytest.approx(1.0)
    # shape kept: the paper's motion, scaled
    ratio = out["target_amplitude"] / info.default("target_amplitude")
    assert np.allclose(ratio, ratio.flat[0])


def test_package_is_callable_as_sweep():
    import smtrack_blocks.sweep as package
    import smtrack_blocks.cli.sweep_commands  # noqa: F401  (submodules still import)

    a = package("fig3", grid={"mu": [0.1, 0.2]}, runner=formula_runner,
                progress=False)
    b = sweep("fig3", grid={"mu": [0.1, 0.2]}, runner=formula_runner,
              progress=False)
    pd.testing.assert_frame_equal(a, b)


def test_a_grid_of_strings_is_refused():
    # float('0.1') used to read them as numbers
    import smtrack_blocks as sb

    with pytest.raises(ValueError, match=r"grid: parameter 'mu' = '0.1' "
                                         r"must be a number, not str"):
        sb.sweep(sb.scenarios.get("fig3"), grid={"mu": ["0.1"]},
                 out=None)
