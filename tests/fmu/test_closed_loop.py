"""The FMU plant in the paper's dynamic loop against the Python plant."""

import numpy as np
import pytest

from smtrack_blocks.fmu.crosscheck import run_setup

# several seconds each (clusters, FMU runs, compiles): pytest -m "not slow"
# leaves them out of the quick loop
pytestmark = pytest.mark.slow


def _xp(response):
    labels = list(response.output_labels)
    i = labels.index("xp[0]")
    return np.asarray(response.outputs)[i:i + 2]


@pytest.fixture(scope="module")
def fig5(fmus):
    """Fig. 5 set-up (mu = 0.1), 2 s, h = 1e-3, all four runs."""
    return run_setup(fmus[2], "fig5", horizon=2.0, dt=1e-3)


def test_model_exchange_matches_python_plant(fig5):
    assert np.abs(_xp(fig5["ME"]) - _xp(fig5["python"])).max() <= 1e-6


def test_co_simulation_matches_sampled_python_loop(fig5):
    assert np.abs(_xp(fig5["CS"]) - _xp(fig5["sampled"])).max() <= 1e-9


def test_loops_moved_the_pursuer(fig5):
    """Guard against comparing two runs that did nothing."""
    assert np.abs(_xp(fig5["CS"])[:, -1]).min() > 0.5


def test_co_simulation_matches_continuous_loop_fig3(fmus):
    """Fig. 3 set-up (mu = 0.5), FMI 3, 2 s: sample-and-hold at h = 1e-3.

    (With mu = 0.1 the sign at the filter input makes the continuous
    reference itself move by ~1e-2 pointwise when h is halved, so that
    comparison is a chattering-band figure, reported by crosscheck.)
    """
    runs = run_setup(fmus[3], "fig3", horizon=2.0, dt=1e-3, interfaces=("CS",))
    assert np.abs(_xp(runs["CS"]) - _xp(runs["python"])).max() <= 1e-2
