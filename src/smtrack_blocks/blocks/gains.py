"""The paper's bounds and gain formulas.

The formulas are plain scalar arithmetic (numba-compilable), so the
sliding-mode law block calls on line the same code that a user calls by
hand.  Each public function checks its arguments first (a bound of a
negative gain, a NaN distance or a zero divisor is refused, naming the
parameter) and calls its ``*_formula``, the unchecked form the compiled
kernels use.

Equation numbers are the paper's.
"""

from __future__ import annotations

import numpy as np

from ..framework.checks import (check_nonnegative, check_positive,
                               number_array)

__all__ = ["jbar_velocity", "jbar_distance", "jbar_s", "switching_gain",
           "jbar_velocity_formula", "jbar_distance_formula", "jbar_s_formula",
           "switching_gain_formula",
           "reaching_time_bound", "tracking_bound", "alpha_for_accuracy",
           "CONSERVATIVE", "PAPER"]

CONSERVATIVE = 0
PAPER = 1


def jbar_velocity(alpha, speed, gamma_t):
    """Bound (12) on ||d/dt[alpha grad J]||: ``alpha ||x_p'|| + alpha gamma_t``.

    Parameters
    ----------
    alpha : float
        Potential gain.
    speed : float
        Pursuer speed ``||x_p'||``.
    gamma_t : float
        Target speed bound.

    Raises
    ------
    ValueError
        Unless ``alpha > 0`` and ``speed``, ``gamma_t`` are finite and
        ``>= 0``.
    """
    check_positive("alpha", alpha)
    check_nonnegative("speed", speed)
    check_nonnegative("gamma_t", gamma_t)
    return jbar_velocity_formula(alpha, speed, gamma_t)


def jbar_velocity_formula(alpha, speed, gamma_t):
    """:func:`jbar_velocity` without its checks (for kernels)."""
    return alpha * speed + alpha * gamma_t


def jbar_distance(alpha, beta, gamma_t, distance, s_norm):
    """Bound (13): ``alpha^2 ||x_p - x_t|| + alpha (||s|| + beta + gamma_t)``.

    With obstacles the blocks pass ``||grad J||`` as ``distance`` (equal to
    ``||x_p - x_t||`` for the potential (4)); the paper keeps the same bound
    for its obstacle example.

    Raises
    ------
    ValueError
        Unless ``alpha > 0`` and ``beta``, ``gamma_t``, ``distance`` and
        ``s_norm`` are finite and ``>= 0``.
    """
    check_positive("alpha", alpha)
    for name, value in (("beta", beta), ("gamma_t", gamma_t),
                        ("distance", distance), ("s_norm", s_norm)):
        check_nonnegative(name, value)
    return jbar_distance_formula(alpha, beta, gamma_t, distance, s_norm)


def jbar_distance_formula(alpha, beta, gamma_t, distance, s_norm):
    """:func:`jbar_distance` without its checks (for kernels)."""
    return alpha * alpha * distance + alpha * (s_norm + beta + gamma_t)


def jbar_s(beta, mu):
    """Bound (15) on ||z'||: ``2 beta / mu`` (8 for beta=2, mu=0.5).

    Raises
    ------
    ValueError
        Unless ``beta >= 0`` and ``mu > 0`` are finite.
    """
    check_nonnegative("beta", beta)
    check_positive("mu", mu)
    return jbar_s_formula(beta, mu)


def jbar_s_formula(beta, mu):
    """:func:`jbar_s` without its checks (for kernels)."""
    return 2.0 * beta / mu


def switching_gain(mass_min, mass_max, fbar, jbar, jbar_s_value, eps,
                   rule=CONSERVATIVE):
    """Gain u0 of the sliding-mode law (14).

    Parameters
    ----------
    mass_min, mass_max : float
        Known bounds ``M_ <= M <= M^`` on the mass.
    fbar : float
        Bound on the unknown force ``||f_p^u||``.
    jbar, jbar_s_value : float
        Bounds J-bar ((12) or (13)) and J-bar_s (15).
    eps : float
        Reaching margin epsilon > 0.
    rule : {CONSERVATIVE, PAPER}
        ``CONSERVATIVE`` (default): ``u0 = M^ (fbar / M_ + J + J_s + eps)``.
        The disturbance enters s' as ``M^{-1} f``, largest for the smallest
        mass, so dividing by ``M_`` is what guarantees ``s's' < -eps ||s||`` for
        every mass in the bounds.  ``PAPER``: the paper's
        ``u0 = M^ (fbar / M^ + J + J_s + eps)``.

    Returns
    -------
    float

    Raises
    ------
    ValueError
        If a bound is not finite and >= 0 (masses and eps > 0), if
        ``mass_min > mass_max``, or if ``rule`` is unknown.
    """
    for name, value in (("mass_min", mass_min), ("mass_max", mass_max),
                        ("eps", eps)):
        check_positive(name, value)
    for name, value in (("fbar", fbar), ("jbar", jbar),
                        ("jbar_s_value", jbar_s_value)):
        check_nonnegative(name, value, "a bound on a norm")
    if mass_min > mass_max:
        raise ValueError(f"parameter 'mass_min' = {mass_min!r} > 'mass_max' "
                         f"= {mass_max!r}; the bounds must satisfy mass_min "
                         f"<= mass_max")
    if rule not in (CONSERVATIVE, PAPER):
        raise ValueError(f"parameter 'rule' = {rule!r} must be CONSERVATIVE "
                         f"({CONSERVATIVE}) or PAPER ({PAPER})")
    return switching_gain_formula(mass_min, mass_max, fbar, jbar,
                                  jbar_s_value, eps, rule)


def switching_gain_formula(mass_min, mass_max, fbar, jbar, jbar_s_value, eps,
                           rule=CONSERVATIVE):
    """:func:`switching_gain` without its checks (the compiled kernel calls
    it on every step, with values the block has validated)."""
    divisor = mass_min if rule == CONSERVATIVE else mass_max
    return mass_max * (fbar / divisor + jbar + jbar_s_value + eps)


def reaching_time_bound(s0, eps):
    """Finite reaching time ``t_max = 2 ||s(0)|| / eps`` (``eps > 0``)."""
    check_positive("eps", eps)
    s0 = number_array("parameter 's0'", s0)
    if not np.all(np.isfinite(s0)):
        raise ValueError(f"parameter 's0' = {s0.tolist()!r} must be finite")
    return 2.0 * float(np.linalg.norm(s0)) / eps


def tracking_bound(alpha, beta, gamma_t):
    """Ultimate bound (16) on the distance: ``(beta + gamma_t) / alpha``.

    400 for the paper's alpha = 0.01, beta = gamma_t = 2; 0.4 for alpha = 10.
    ``alpha > 0``; ``beta`` and ``gamma_t`` finite and ``>= 0``.
    """
    check_positive("alpha", alpha)
    check_nonnegative("beta", beta)
    check_nonnegative("gamma_t", gamma_t)
    return (beta + gamma_t) / alpha


def alpha_for_accuracy(beta, delta):
    """``alpha = 2 beta / delta`` for a wanted tracking accuracy delta
    (``beta > 0``, ``delta`` finite and ``> 0``)."""
    check_positive("beta", beta)
    check_positive("delta", delta)
    return 2.0 * beta / delta
