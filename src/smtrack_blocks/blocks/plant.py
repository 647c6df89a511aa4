"""Point-mass pursuer plant ``M x'' + f_p^k(x, x') + f_p^u(t) = u``.

The known part is linear damping ``f_p^k = c x'``; the unknown bounded part
is a per-axis sinusoid ``f_p^u,i(t) = a_i sin(w_i t + phi_i)`` (the paper's
``sin(0.2 t)`` by default).  The mass is scalar or diagonal.

States and outputs ``xp[i]``, ``vp[i]`` (no feed-through); input ``u[i]``.
Params ``mass``, ``damping``, ``disturbance_amplitude``,
``disturbance_frequency``, ``disturbance_phase`` (each scalar or shape (n,)).
"""

from __future__ import annotations

import math

from ..framework.contract import (BlockDefinition, BlockSystem, ParamSpec,
                                  vector_labels)
from ..framework.checks import check_dimension


def disturbance(t, amplitude, frequency, phase):
    """Unknown force ``a sin(w t + phi)`` on one axis."""
    return amplitude * math.sin(frequency * t + phase)


def plant_kernels(n):
    """``(update, output)``; ``p = [n, mass (n), damping (n), a (n), w (n),
    phi (n)]``.  n is fixed in the closures."""
    def plant_update(t, x, u, p, dx):
        shape = 0.0
        for i in range(n):
            v = x[n + i]
            w, phi = p[1 + 3 * n + i], p[1 + 4 * n + i]
            # The paper's disturbance is one sinusoid on every axis: its sine
            # is computed once (the sines are most of a step's cost).
            if i == 0 or w != p[3 * n + i] or phi != p[4 * n + i]:
                shape = disturbance(t, 1.0, w, phi)
            force = p[1 + 2 * n + i] * shape
            dx[i] = v
            # times 1/mass rather than over it: 1/mass does not wait for
            # the state, so the lanes overlap its division with the stage
            # (benchmarks/lane_choices.py)
            dx[n + i] = (u[i] - p[1 + n + i] * v - force) * (1.0 / p[1 + i])

    def plant_output(t, x, u, p, y):
        for i in range(2 * n):
            y[i] = x[i]
    return plant_update, plant_output


def point_mass_plant(n: int = 2, mass=1.0, damping=0.0,
                     disturbance_amplitude=1.0, disturbance_frequency=0.2,
                     disturbance_phase=0.0, name: str = "plant"):
    """Point-mass plant block (equation (9) with diagonal M).

    Parameters
    ----------
    n : int
        Dimension.
    mass : float or array_like (n,)
        Diagonal of M (> 0).
    damping : float or array_like (n,)
        Known linear damping c (>= 0).
    disturbance_amplitude, disturbance_frequency, disturbance_phase :
        float or array_like (n,)
        The unknown force ``a sin(w t + phi)`` per axis.
    name : str
        System name.
    """
    n = check_dimension(n)
    update, output = plant_kernels(n)
    definition = BlockDefinition(
        kind="point_mass_plant", update=update, output=output,
        inputs=vector_labels("u", n),
        outputs=vector_labels("xp", n) + vector_labels("vp", n),
        states=vector_labels("xp", n) + vector_labels("vp", n),
        params=(
            ParamSpec("mass", (n,), mass, rule="positive", doc="mass diagonal"),
            ParamSpec("damping", (n,), damping, rule="nonnegative",
                      doc="known linear damping"),
            ParamSpec("disturbance_amplitude", (n,), disturbance_amplitude,
                      doc="unknown force amplitude"),
            ParamSpec("disturbance_frequency", (n,), disturbance_frequency,
                      doc="unknown force angular frequency"),
            ParamSpec("disturbance_phase", (n,), disturbance_phase,
                      doc="unknown force phase"),
        ),
        config=(float(n),), feedthrough=False)
    return BlockSystem(definition, name=name)
