"""Actuator and speed constraints, as blocks between the law and the plant.

The paper leaves them out ("we did not impose velocity constraints on the
pursuer").  Two blocks of the contract bound what reaches the plant:

* :func:`actuator_saturation`: ``|u_i| <= u_max`` on every axis (a clip);
* :func:`speed_limit`: keeps ``||v|| <= v_max`` for the point-mass plant
  ``M v' = u - c v - f(t)`` with ``c >= 0`` and ``||f|| <= fbar``.  Inside
  ``||v|| <= (1 - band) v_max`` it passes ``u`` through; above, it takes off
  the part of ``u`` along ``v_hat = v / ||v||`` that would speed the
  pursuer up, blended in linearly over the band.  At ``||v|| >= v_max`` the
  force along ``v_hat`` is at most ``-fbar``, so
  ``M d||v||/dt = v_hat . (u_lim - c v - f) <= -fbar - c ||v|| + fbar <= 0``:
  the speed cannot pass ``v_max`` (a bound the tests check on simulated
  loops).

Both are continuous with corners: where a component reaches ``u_max``,
where the speed enters and leaves the band, where the braking force
reaches zero.  Their clips and maxima are declared as switches
(:func:`smtrack_blocks.framework.discontinuities.declare_switches`), so that the
adaptive methods step onto each corner instead of across it.

The capture guarantees of the paper assume neither: with ``v_max`` below
the target's speed, or ``u_max`` below the law's gain, capture is lost.
"""

from __future__ import annotations

import math

from ..framework.checks import check_dimension
from ..framework.contract import (BlockDefinition, BlockSystem, ParamSpec,
                                  vector_labels)
from ..framework.discontinuities import continuous, declare_switches

__all__ = ["actuator_saturation", "speed_limit"]


def _saturation_kernel(n):
    """``p = [n, u_max]``."""
    def saturation_output(t, x, u, p, y):
        limit = p[1]
        for i in range(n):
            y[i] = min(max(u[i], -limit), limit)
    return saturation_output


def actuator_saturation(n: int = 2, u_max: float = 5.0,
                        name: str = "saturation") -> BlockSystem:
    """``u_sat[i] = clip(u[i], -u_max, u_max)``.

    Parameters
    ----------
    n : int
        Dimension.
    u_max : float
        Force limit per axis (param ``u_max``, > 0).
    name : str
        System name.

    Notes
    -----
    Inputs ``u[i]``, outputs ``u_sat[i]``; feeds through.
    """
    n = check_dimension(n)
    definition = BlockDefinition(
        kind="actuator_saturation", update=None,
        output=_saturation_kernel(n), inputs=vector_labels("u", n),
        outputs=vector_labels("u_sat", n),
        params=(ParamSpec("u_max", (), u_max, rule="positive",
                          doc="force limit per axis"),),
        config=(float(n),), feedthrough=True)
    return BlockSystem(declare_switches(definition), name=name)


@continuous
def _ratio(a, speed):
    """``a / speed``, 0 at rest (where the speed limit has nothing to do:
    not a switch)."""
    return a / speed if speed > 0.0 else 0.0


def _speed_limit_kernel(n):
    """``p = [n, v_max, fbar, band]``; ``u = [u (n), vp (n)]``."""
    def speed_limit_output(t, x, u, p, y):
        v_max, fbar, band = p[1], p[2], p[3]
        v2 = 0.0
        for i in range(n):
            v2 += u[n + i] * u[n + i]
        speed = math.sqrt(v2)
        start = (1.0 - band) * v_max
        # how far into the band: 0 below it, 1 at and above v_max
        ramp = min(max((speed - start) / (v_max - start), 0.0), 1.0)
        push = 0.0
        for i in range(n):
            push += _ratio(u[i] * u[n + i], speed)
        # the force along v_hat is lowered by `cut`: down to -fbar at v_max
        cut = ramp * max(push + fbar, 0.0)
        for i in range(n):
            y[i] = u[i] - _ratio(cut * u[n + i], speed)
    return speed_limit_output


def speed_limit(n: int = 2, v_max: float = 3.0, fbar: float = 1.0,
                band: float = 0.05, name: str = "speed_limit") -> BlockSystem:
    """Force command that keeps the point-mass pursuer below ``v_max``.

    Parameters
    ----------
    n : int
        Dimension.
    v_max : float
        Speed limit (param ``v_max``, > 0).
    fbar : float
        Bound of the unknown force ``||f(t)||`` (param ``fbar``, >= 0): the
        braking margin at the limit.
    band : float
        Relative width of the blend below ``v_max`` (param ``band``, in
        (0, 1)).
    name : str
        System name.

    Notes
    -----
    Inputs ``u[i]`` (the law's force) and ``vp[i]`` (the pursuer's
    velocity), outputs ``u_lim[i]``; feeds through.  See the module doc for
    the bound it guarantees.
    """
    n = check_dimension(n)

    def check(values, owner):
        b = float(values["band"][0])
        if not 0.0 < b < 1.0:
            raise ValueError(f"{owner}: parameter 'band' = {b!r} must be in "
                             f"(0, 1)")

    definition = BlockDefinition(
        kind="speed_limit", update=None, output=_speed_limit_kernel(n),
        inputs=vector_labels("u", n) + vector_labels("vp", n),
        outputs=vector_labels("u_lim", n),
        params=(ParamSpec("v_max", (), v_max, rule="positive",
                          doc="speed limit"),
                ParamSpec("fbar", (), fbar, rule="nonnegative",
                          doc="bound of the unknown force"),
                ParamSpec("band", (), band, rule="positive",
                          doc="relative width of the blend below v_max")),
        config=(float(n),), feedthrough=True, check=check)
    return BlockSystem(declare_switches(definition), name=name)
