"""A sweep's figures over its parameters: a heat map for a two-parameter
grid, a line per parameter otherwise, every axis named with its unit."""

import numpy as np
import pandas as pd
import pytest

from smtrack_blocks.sweep.grid_plots import figure_label, plot_sweep


def _table(mu, eta, repeats=2):
    rows = [{"mu": m, "eta": e, "steady_state_max_distance": m / e + r,
             "capture_time": 1.0}
            for m in mu for e in eta for r in range(repeats)]
    return pd.DataFrame(rows)


def test_a_two_parameter_grid_is_a_heat_map_of_the_medians():
    table = _table([0.1, 0.5, 1.0], [5.0, 10.0])
    fig = plot_sweep(table, ["mu", "eta"])
    ax, colorbar = fig.axes
    image = ax.images[0].get_array()
    assert image.shape == (2, 3)        # eta rows, mu columns
    # median of m / e + {0, 1}
    assert image[1, 2] == pytest.approx(1.0 / 10.0 + 0.5)
    assert [t.get_text() for t in ax.get_xticklabels()] == ["0.1", "0.5",
                                                            "1"]
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("mu", "eta")
    assert colorbar.get_ylabel() == "median steady-state max distance [m]"


def test_other_sweeps_draw_a_line_per_parameter_with_the_runs_range():
    table = _table([0.1, 0.5], [5.0, 10.0], repeats=1).iloc[:-1]  # no grid
    fig = plot_sweep(table, ["mu", "eta"], figure="capture_time")
    assert len(fig.axes) == 2
    for ax, name in zip(fig.axes, ["mu", "eta"]):
        assert ax.get_xlabel() == name
        assert ax.get_ylabel() == "capture time [s]"
        median, = ax.lines
        assert np.allclose(median.get_ydata(), 1.0)
        assert [t.get_text() for t in ax.get_legend().get_texts()] == [
            "range of the runs", "median"]


def test_a_missing_column_or_figure_is_named():
    table = _table([0.1], [5.0])
    with pytest.raises(ValueError, match=r"missing \['alpha'\]"):
        plot_sweep(table, ["alpha"])
    with pytest.raises(ValueError, match="'figure' = 'mu' must be one of"):
        plot_sweep(table, ["eta"], figure="mu")


def test_figure_labels_carry_units():
    assert figure_label("switch_rate") == "switch rate [1/s]"
    assert figure_label("s_rms") == "s rms [m/s]"


def test_the_robustness_histogram_counts_whole_runs():
    from smtrack_blocks.sweep.robustness import plot_robustness

    table = pd.DataFrame({"steady_state_max_distance":
                          [0.01, 0.02, 0.02, 0.03, 0.05]})
    ax = plot_robustness(table, bins=4).axes[0]
    ticks = ax.get_yticks()
    assert np.all(ticks == np.round(ticks))
    assert ax.get_ylabel() == "runs"
    assert ax.get_xlabel().endswith("[m]")
