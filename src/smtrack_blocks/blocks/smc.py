"""Sliding-mode control law (14): ``u = -u0 switch(s) + f_p^k``.

The gain u0 is either fixed (param ``u0``) or computed on line from the
bounds: J-bar by (12) or (13), J-bar_s = 2 beta / mu by (15), the mass bounds,
the disturbance bound and epsilon (see :func:`smtrack_blocks.blocks.gains.switching_gain`).
The known part ``f_p^k`` is linear damping ``damping_known * v`` (zero by
default, as in the paper's examples).

Inputs ``s[i]``, ``vp[i]``, ``grad[i]``; outputs ``u[i]`` and ``u0``.
"""

from __future__ import annotations

import math
import warnings

from . import gains
from .gains import (jbar_distance_formula, jbar_s_formula,
                    jbar_velocity_formula, switching_gain_formula)
from ..framework.contract import (BlockDefinition, BlockSystem, ParamSpec,
                                  mode_offset, vector_labels)
from ..framework.discontinuities import declare_switches
from ..framework.switch_functions import (SATURATION, SIGN, kind_code,
                                          locked_sign, switch_value)
from ..framework.checks import check_dimension

FIXED, JBAR_12, JBAR_13 = 0, 1, 2
_U0_MODES = {"fixed": FIXED, "12": JBAR_12, "13": JBAR_13}
_RULES = {"conservative": gains.CONSERVATIVE, "paper": gains.PAPER}


def smc_gain(mode, rule, u0_fixed, mass_min, mass_max, fbar, eps, alpha,
             beta, gamma_t, mu, s_norm, v_norm, grad_norm):
    """u0 of the law: fixed, or from the bounds with J-bar by (12) or (13).

    Scalars only: handing arrays to helpers costs more than this arithmetic
    in the compiled kernel (reference counting of every array argument).
    """
    if mode == FIXED:
        return u0_fixed
    if mode == JBAR_12:
        jbar = jbar_velocity_formula(alpha, v_norm, gamma_t)
    else:
        jbar = jbar_distance_formula(alpha, beta, gamma_t, grad_norm,
                                     s_norm)
    return switching_gain_formula(mass_min, mass_max, fbar, jbar,
                                  jbar_s_formula(beta, mu), eps, rule)


def smc_kernel(n, kind, mode, rule, modes):
    """``output(t, x, u, p, y)`` with ``p = [n, kind, u0_mode, rule, u0, eta,
    phi, mass_min, mass_max, fbar, eps, alpha, beta, gamma_t, mu,
    damping_known (n)]`` then, for sign, one mode slot per axis from
    ``p[modes]``; ``u = [s (n), v (n), grad (n)]``, ``y = [u (n), u0]``.
    The structure (n, kind, mode, rule, modes) is fixed in the closure."""
    def smc_output(t, x, u, p, y):
        s2 = v2 = g2 = 0.0
        for i in range(n):
            s2 += u[i] * u[i]
            v2 += u[n + i] * u[n + i]
            g2 += u[2 * n + i] * u[2 * n + i]
        u0 = smc_gain(mode, rule, p[4], p[7], p[8], p[9], p[10], p[11],
                      p[12], p[13], p[14], math.sqrt(s2), math.sqrt(v2),
                      math.sqrt(g2))
        for i in range(n):
            if kind == SIGN:
                w = locked_sign(u[i], p[modes + i])
            elif kind == SATURATION:
                w = min(max(u[i] / p[6], -1.0), 1.0)
            else:
                w = switch_value(u[i], kind, p[5], p[6])
            y[i] = -u0 * w + p[15 + i] * u[n + i]
        y[n] = u0
    return smc_output


def _check_bounds(values, owner):
    lo, hi = float(values["mass_min"][0]), float(values["mass_max"][0])
    if lo > hi:
        raise ValueError(f"{owner}: mass bounds mass_min = {lo} > mass_max = "
                         f"{hi}; they must satisfy mass_min <= mass_max")
    beta, gamma = float(values["beta"][0]), float(values["gamma_t"][0])
    if beta < gamma:
        warnings.warn(
            f"{owner}: beta = {beta} < gamma_t = {gamma}; the theory needs "
            f"beta >= gamma_t (law (7), Assumption 1), tracking is not "
            f"guaranteed", stacklevel=4)


def smc_law(n: int = 2, u0="13", switch="tanh", eta: float = 10.0,
            phi: float = 0.1, gain_rule: str = "conservative",
            mass_min: float = 0.5, mass_max: float = 1.5, fbar: float = 1.0,
            eps: float = 1.0, alpha: float = 0.01, beta: float = 2.0,
            gamma_t: float = 2.0, mu: float = 0.5, damping_known=0.0,
            name: str = "smc") -> BlockSystem:
    """Sliding-mode law block.

    Parameters
    ----------
    n : int
        Dimension.
    u0 : float or {'12', '13'}
        A number fixes the gain (param ``u0``); '12' or '13' computes it on
        line with J-bar from (12) (pursuer speed) or (13) (distance and
        ``||s||``).
    switch : {'sign', 'tanh', 'saturation'}
        Switching function of s (param ``eta`` / ``phi`` for its shape).
    gain_rule : {'conservative', 'paper'}
        Whether the disturbance bound is divided by ``M_`` (conservative,
        default) or by ``M^`` (the paper's expression).
    mass_min, mass_max, fbar, eps, alpha, beta, gamma_t, mu : float
        Bounds and controller constants (params of the same names).
    damping_known : float or array_like
        Known linear damping c of ``f_p^k = c v`` (param ``damping_known``).
    name : str
        System name.
    """
    n = check_dimension(n)
    if isinstance(u0, str):
        if u0 not in ("12", "13"):
            raise ValueError(f"parameter 'u0' = {u0!r} must be a number or "
                             f"one of '12', '13' (the J-bar bound used)")
        mode, u0_value = _U0_MODES[u0], 0.0
    else:
        mode, u0_value = FIXED, u0
    if gain_rule not in _RULES:
        raise ValueError(f"parameter 'gain_rule' = {gain_rule!r} must be "
                         f"'conservative' or 'paper'")
    kind = kind_code(switch)
    params = (
        ParamSpec("u0", (), u0_value, rule="nonnegative", doc="fixed gain"),
        ParamSpec("eta", (), eta, rule="positive", doc="tanh slope"),
        ParamSpec("phi", (), phi, rule="positive", doc="boundary layer"),
        ParamSpec("mass_min", (), mass_min, rule="positive",
                  doc="lower mass bound"),
        ParamSpec("mass_max", (), mass_max, rule="positive",
                  doc="upper mass bound"),
        ParamSpec("fbar", (), fbar, rule="nonnegative",
                  doc="disturbance bound"),
        ParamSpec("eps", (), eps, rule="positive", doc="reaching margin"),
        ParamSpec("alpha", (), alpha, rule="positive", doc="potential gain"),
        ParamSpec("beta", (), beta, rule="positive", doc="switching gain"),
        ParamSpec("gamma_t", (), gamma_t, rule="nonnegative",
                  doc="target speed bound"),
        ParamSpec("mu", (), mu, rule="positive", doc="filter time constant"),
        ParamSpec("damping_known", (n,), damping_known, doc="known damping"),
    )
    config = (float(n), float(kind), float(mode), float(_RULES[gain_rule]))
    definition = BlockDefinition(
        kind="smc_law", update=None,
        output=smc_kernel(n, kind, mode, _RULES[gain_rule],
                          mode_offset(config, params)),
        inputs=vector_labels("s", n) + vector_labels("vp", n)
        + vector_labels("grad", n),
        outputs=vector_labels("u", n) + ("u0",),
        params=params, config=config, feedthrough=True, check=_check_bounds,
        switches=tuple(range(n)) if kind == SIGN else ())
    if kind == SATURATION:          # its corners at s = +-phi
        definition = declare_switches(definition)
    return BlockSystem(definition, name=name)
