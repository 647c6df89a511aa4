"""Sliding surfaces: ``s_new = v + alpha grad + z`` and the ideal s of (10)."""

from __future__ import annotations

from ..framework.contract import (BlockDefinition, BlockSystem, ParamSpec,
                                  mode_offset, vector_labels)
from ..framework.switch_functions import locked_sign
from ..framework.checks import check_dimension

FILTERED, IDEAL = 0, 1


def surface_kernel(n, mode, modes):
    """``output(t, x, u, p, y)``; ``p = [n, mode, alpha, beta]`` then, for
    the ideal surface, one mode slot per axis from ``p[modes]``; inputs v,
    grad (, z when filtered).  (n, mode, modes) are fixed in the closure."""
    def surface_output(t, x, u, p, y):
        for i in range(n):
            grad = u[n + i]
            if mode == FILTERED:
                y[i] = u[i] + p[2] * grad + u[2 * n + i]
            else:
                y[i] = (u[i] + p[2] * grad
                        + p[3] * locked_sign(grad, p[modes + i]))
    return surface_output


def sliding_surface(n: int = 2, alpha: float = 0.01, beta: float = 2.0,
                    ideal: bool = False, name: str = "surface"):
    """Sliding surface block.

    Parameters
    ----------
    n : int
        Dimension.
    alpha, beta : float
        Params ``alpha`` (> 0) and ``beta`` (> 0; used by the ideal surface).
    ideal : bool
        False: the implementable ``s_new = v + alpha grad + z`` (inputs
        ``vp``, ``grad``, ``z``); True: (10), ``s = v + alpha grad + beta
        sign(grad)`` (inputs ``vp``, ``grad``).
    name : str
        System name.

    Notes
    -----
    Output ``s[i]``, feed-through.
    """
    n = check_dimension(n)
    inputs = vector_labels("vp", n) + vector_labels("grad", n)
    if not ideal:
        inputs += vector_labels("z", n)
    mode = IDEAL if ideal else FILTERED
    params = (ParamSpec("alpha", (), alpha, rule="positive",
                        doc="potential gain"),
              ParamSpec("beta", (), beta, rule="positive",
                        doc="switching gain"))
    config = (float(n), float(mode))
    definition = BlockDefinition(
        kind="sliding_surface", update=None,
        output=surface_kernel(n, mode, mode_offset(config, params)),
        inputs=inputs, outputs=vector_labels("s", n),
        params=params, config=config, feedthrough=True,
        switches=tuple(range(n, 2 * n)) if ideal else ())
    return BlockSystem(definition, name=name)
