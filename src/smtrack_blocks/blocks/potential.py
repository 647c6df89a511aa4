"""Potential-gradient and distance blocks.

``potential_gradient`` evaluates
:func:`smtrack_blocks.blocks.potential_functions.potential_kernel`: the quadratic potential
(4) plus Gaussian obstacles ``A exp(-||x_p - c||^2 / (2 sigma^2))``.  Inputs ``xp[i]``,
``xt[i]``; outputs ``grad[i]`` (the gradient with respect to x_p) and ``J``.
"""

from __future__ import annotations

import math

import numpy as np

from . import potential_functions as potentials
from ..framework.contract import (BlockDefinition, BlockSystem, ParamSpec,
                                  vector_labels)
from ..framework.checks import check_dimension, check_number, number_array


def distance_kernel(n):
    """``output(t, x, u, p, y)``: the distance between the two halves of u."""
    def distance_output(t, x, u, p, y):
        total = 0.0
        for i in range(n):
            d = u[i] - u[n + i]
            total += d * d
        y[0] = math.sqrt(total)
    return distance_output


def split_obstacle(k: int, obstacle) -> tuple:
    """``(centre, magnitude, spread)`` of obstacle ``k``, as given, or a
    ValueError naming the obstacle and the form it must have."""
    try:
        centre, magnitude, spread = obstacle
    except (TypeError, ValueError):
        raise ValueError(f"obstacle {k} = {obstacle!r} must be "
                         f"(centre, magnitude, spread)") from None
    return centre, magnitude, spread


def potential_gradient(n: int = 2, obstacles=(), name: str = "potential"):
    """Block computing grad_{x_p} J and J for the attraction plus obstacles.

    Parameters
    ----------
    n : int
        Dimension.
    obstacles : sequence of (centre, magnitude, spread)
        Gaussian obstacles; centre has length n, magnitude >= 0, spread > 0.
        They become the params ``obstacle_centres`` (m, n),
        ``obstacle_magnitudes`` (m,) and ``obstacle_spreads`` (m,).
    name : str
        System name.
    """
    n = check_dimension(n)
    centres, magnitudes, spreads = [], [], []
    for k, obstacle in enumerate(obstacles):
        centre, magnitude, spread = split_obstacle(k, obstacle)
        centre = number_array(f"obstacle {k} centre", centre).reshape(-1)
        magnitude = check_number(f"obstacle {k} magnitude", magnitude)
        spread = check_number(f"obstacle {k} spread", spread)
        if centre.shape != (n,):
            raise ValueError(f"obstacle {k} centre {centre.tolist()} has length "
                             f"{centre.size}; dimension n = {n}")
        centres.append(centre)
        magnitudes.append(float(magnitude))
        spreads.append(float(spread))
    m = len(centres)
    definition = BlockDefinition(
        kind="potential_gradient",
        update=None,
        output=potentials.potential_kernel(n, m),
        inputs=vector_labels("xp", n) + vector_labels("xt", n),
        outputs=vector_labels("grad", n) + ("J",),
        params=(
            ParamSpec("obstacle_centres", (m, n),
                      np.array(centres).reshape(m, n), doc="obstacle centres"),
            ParamSpec("obstacle_magnitudes", (m,), np.array(magnitudes),
                      rule="nonnegative", doc="obstacle magnitudes A"),
            ParamSpec("obstacle_spreads", (m,), np.array(spreads),
                      rule="positive", doc="obstacle spreads sigma"),
        ),
        config=(float(n), float(m)),
        feedthrough=True,
    )
    return BlockSystem(definition, name=name)


def distance(n: int = 2, name: str = "distance") -> BlockSystem:
    """Static block: inputs ``xp[i]``, ``xt[i]``; output ``distance``."""
    n = check_dimension(n)
    definition = BlockDefinition(
        kind="distance", update=None, output=distance_kernel(n),
        inputs=vector_labels("xp", n) + vector_labels("xt", n),
        outputs=("distance",), config=(float(n),), feedthrough=True)
    return BlockSystem(definition, name=name)
