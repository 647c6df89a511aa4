"""Figures laid out like the paper's: paths in the plane, distance in time."""

from __future__ import annotations

import numpy as np

from ..metrics import signal

__all__ = ["plot_trajectories", "plot_distance"]


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt
        _, ax = plt.subplots(figsize=(5.5, 4.5))
    return ax


def plot_trajectories(response, ax=None, title: str | None = None,
                      obstacles=()):
    """Target and pursuer paths in the (x1, x2) plane.

    Parameters
    ----------
    response : control.TimeResponseData
        Response of a loop (outputs ``xp[i]`` and ``xt[i]``).
    ax : matplotlib Axes, optional
        Where to draw (default: a new figure).
    title : str, optional
        Axes title.
    obstacles : sequence of (centre, magnitude, spread)
        Drawn as circles of radius spread.

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = _axes(ax)
    xp, xt = signal(response, "xp"), signal(response, "xt")
    ax.plot(xt[0], xt[1], "-", color="tab:red", lw=1.2, label="target")
    ax.plot(xp[0], xp[1], "--", color="tab:blue", lw=1.0, label="pursuer")
    ax.plot(xt[0, 0], xt[1, 0], "o", color="tab:red", ms=5)
    ax.plot(xp[0, 0], xp[1, 0], "s", color="tab:blue", ms=5)
    for centre, _, spread in obstacles:
        ax.add_patch(_circle(centre, spread))
    ax.set_xlabel("$x_1$")
    ax.set_ylabel("$x_2$")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best", fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    return ax


def _circle(centre, radius):
    from matplotlib.patches import Circle
    return Circle(tuple(centre), radius, color="0.6", alpha=0.4,
                  label="obstacle (1 spread)")


def plot_distance(response, ax=None, title: str | None = None,
                  log: bool = True):
    """Distance ``||x_p - x_t||`` against time (log scale by default)."""
    ax = _axes(ax)
    t = np.asarray(response.time)
    d = signal(response, "distance")[0]
    if log:
        ax.semilogy(t, np.maximum(d, 1e-12), color="tab:blue", lw=0.8)
    else:
        ax.plot(t, d, color="tab:blue", lw=0.8)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(r"$\|x_p - x_t\|$")
    ax.grid(True, which="both", alpha=0.3)
    if title:
        ax.set_title(title, fontsize=10)
    return ax
