"""A sweep's figures drawn over its parameters: a line per parameter, or a
heat map over a two-parameter grid."""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pandas as pd

from ..metrics import FIGURE_NAMES, FIGURE_UNITS

__all__ = ["plot_sweep", "figure_label"]


def figure_label(name: str) -> str:
    """``'steady-state max distance [m]'`` for a figure's name."""
    unit = FIGURE_UNITS.get(name)
    text = name.replace("_", " ").replace("steady state", "steady-state")
    return f"{text} [{unit}]" if unit else text


def plot_sweep(table: pd.DataFrame, parameters: Sequence[str],
               figure: str = "steady_state_max_distance"):
    """The figure ``figure`` of a sweep's runs over its swept parameters.

    Two parameters that form a full grid make a heat map of the median
    over each grid point's runs; otherwise each parameter gets a panel
    with the median (line) and the range (band) of the runs at each of
    its values.

    Parameters
    ----------
    table : pandas.DataFrame
        What :func:`~smtrack_blocks.sweep.sweep` returned (or its CSV).
    parameters : sequence of str
        The swept parameters (columns of ``table``).
    figure : str
        Which figure (a column of ``table``).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    parameters = list(parameters)
    missing = [p for p in [*parameters, figure] if p not in table.columns]
    if not parameters or missing:
        raise ValueError(f"parameter 'parameters' = {parameters!r} and "
                         f"'figure' = {figure!r} must be columns of the "
                         f"sweep's table; missing {missing or 'parameters'} "
                         f"(its columns: {list(table.columns)})")
    if figure not in FIGURE_NAMES:
        raise ValueError(f"parameter 'figure' = {figure!r} must be one of "
                         f"{list(FIGURE_NAMES)}")
    values = table[figure].astype(float)
    if len(parameters) == 2 and _full_grid(table, parameters):
        fig = Figure(figsize=(6.4, 4.8))
        _heat_map(fig.subplots(), table, parameters, values, figure)
    else:
        fig = Figure(figsize=(4.6 * len(parameters), 3.8))
        axes = np.atleast_1d(fig.subplots(1, len(parameters)))
        for ax, name in zip(axes, parameters):
            _line(ax, table[name], values, name, figure)
    fig.suptitle(f"{figure_label(figure)} over {len(table)} runs",
                 fontsize=10)
    fig.tight_layout()
    return fig


def _full_grid(table, parameters) -> bool:
    a, b = (table[p].nunique() for p in parameters)
    points = table.groupby(parameters).ngroups
    return a > 1 and b > 1 and points == a * b


def _line(ax, x, values, name: str, figure: str) -> None:
    stats = values.groupby(x).agg(["median", "min", "max"])
    ax.fill_between(stats.index, stats["min"], stats["max"], alpha=0.25,
                    label="range of the runs")
    ax.plot(stats.index, stats["median"], "o-", label="median")
    ax.set_xlabel(name)
    ax.set_ylabel(figure_label(figure))
    ax.legend(fontsize=8)


def _heat_map(ax, table, parameters, values, figure: str) -> None:
    a, b = parameters
    grid = values.groupby([table[b], table[a]]).median().unstack()
    image = ax.imshow(grid.to_numpy(), origin="lower", aspect="auto",
                      cmap="viridis")
    ax.set_xticks(range(grid.shape[1]), [f"{v:g}" for v in grid.columns])
    ax.set_yticks(range(grid.shape[0]), [f"{v:g}" for v in grid.index])
    ax.set_xlabel(a)
    ax.set_ylabel(b)
    colorbar = ax.figure.colorbar(image, ax=ax)
    colorbar.set_label(f"median {figure_label(figure)}")
