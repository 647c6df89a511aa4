"""Loops written the way a python-control user writes them.

Plain ``ct.nlsys`` blocks whose functions return arrays and read
``params[...]``, wired by ``ct.interconnect``: what the engine meets when
a user composes a loop without this project's blocks.  The tests, the
benchmarks and the documentation run them against the project's own loops.
"""

from __future__ import annotations

import math

import control as ct
import numpy as np

from ..blocks.gains import (jbar_distance_formula, jbar_s_formula,
                            switching_gain_formula)
from .scenarios import PAPER_GAMMA_T

__all__ = ["fig3_nlsys_loop", "fig3_initial_state", "FIG3_GAINS"]

# The Fig. 3 set-up (the scenario 'fig3' of smtrack_blocks.paper.scenarios).
FIG3_GAINS = dict(alpha=0.01, beta=2.0, eta=10.0, mu=0.5,
                  gamma_t=PAPER_GAMMA_T, mass_min=0.5, mass_max=1.5,
                  fbar=1.0, eps=1.0)


def target_update(t, x, u, params):
    return np.array([0.05 + 0.1 * math.sin(2.0 * t), 1.9 * math.sin(0.5 * t)])


def potential_output(t, x, u, params):
    # J = |xp - xt|^2 / 2, so grad J = xp - xt; inputs [xp, xt]
    g0, g1 = u[0] - u[2], u[1] - u[3]
    return np.array([g0, g1, math.sqrt(g0 * g0 + g1 * g1)])


def filter_update(t, x, u, params):
    # mu z' = -z + beta sign(grad J)
    mu, beta = params["mu"], params["beta"]
    return np.array([(-x[0] + beta * np.sign(u[0])) / mu,
                     (-x[1] + beta * np.sign(u[1])) / mu])


def law_output(t, x, u, params):
    # inputs [vp, grad, z]; s = vp + alpha grad + z; u = -u0 tanh(eta s),
    # u0 from the bound (13)
    alpha, beta = params["alpha"], params["beta"]
    eta, gamma_t, mu = params["eta"], params["gamma_t"], params["mu"]
    s0 = u[0] + alpha * u[2] + u[4]
    s1 = u[1] + alpha * u[3] + u[5]
    s_norm = math.sqrt(s0 * s0 + s1 * s1)
    g_norm = math.sqrt(u[2] * u[2] + u[3] * u[3])
    jbar = jbar_distance_formula(alpha, beta, gamma_t, g_norm, s_norm)
    jbar_s = jbar_s_formula(beta, mu)
    u0 = switching_gain_formula(params["mass_min"], params["mass_max"],
                                params["fbar"], jbar, jbar_s, params["eps"],
                                0)
    return np.array([-u0 * math.tanh(eta * s0), -u0 * math.tanh(eta * s1)])


def plant_update(t, x, u, params):
    # M v' = u - a sin(w t); states [xp (2), vp (2)]
    m, a, w = params["mass"], params["amplitude"], params["frequency"]
    d = a * math.sin(w * t)
    return np.array([x[2], x[3], (u[0] - d) / m, (u[1] - d) / m])


def fig3_nlsys_loop(name: str = "fig3_nlsys") -> ct.InterconnectedSystem:
    """The Fig. 3 loop as five plain ``ct.nlsys`` blocks.

    Target, potential gradient (with the distance), filter (``np.sign``
    of the gradient in its update), sliding-mode law (14) with the on-line
    gain (13), point-mass plant.  Parameters ``mass``, ``amplitude``,
    ``frequency`` (plant) and those of :data:`FIG3_GAINS`.

    Returns
    -------
    control.InterconnectedSystem
        Outputs ``xp[0]``, ``xp[1]``, ``xt[0]``, ``xt[1]`` and
        ``distance``; states ``target_xt[i]``, ``filter_z[i]``,
        ``plant_xp[i]``, ``plant_vp[i]``.  Start it with the target at
        ``[1, 1]`` (the paper's start, :func:`fig3_initial_state`).
    """
    gains = FIG3_GAINS
    blocks = [
        ct.nlsys(target_update, None, inputs=0, states=["xt[0]", "xt[1]"],
                 name="target"),
        ct.nlsys(None, potential_output,
                 inputs=["xp[0]", "xp[1]", "xt[0]", "xt[1]"],
                 outputs=["grad[0]", "grad[1]", "distance"],
                 name="potential"),
        ct.nlsys(filter_update, None, inputs=["grad[0]", "grad[1]"],
                 states=["z[0]", "z[1]"], name="filter",
                 params={k: gains[k] for k in ("mu", "beta")}),
        ct.nlsys(None, law_output, inputs=["vp[0]", "vp[1]", "grad[0]",
                                           "grad[1]", "z[0]", "z[1]"],
                 outputs=["u[0]", "u[1]"], name="law", params=dict(gains)),
        ct.nlsys(plant_update, lambda t, x, u, params: x,
                 inputs=["u[0]", "u[1]"],
                 states=["xp[0]", "xp[1]", "vp[0]", "vp[1]"],
                 outputs=["xp[0]", "xp[1]", "vp[0]", "vp[1]"], name="plant",
                 params={"mass": 1.0, "amplitude": 1.0, "frequency": 0.2}),
    ]
    return ct.interconnect(blocks, inputs=[],
                           outputs=["xp[0]", "xp[1]", "xt[0]", "xt[1]",
                                    "distance"], name=name)


def fig3_initial_state(loop: ct.InterconnectedSystem) -> np.ndarray:
    """The paper's start for :func:`fig3_nlsys_loop`: everything at rest
    at the origin, the target at ``[1, 1]``."""
    labels = list(loop.state_labels)
    x0 = np.zeros(loop.nstates)
    x0[labels.index("target_xt[0]")] = x0[labels.index("target_xt[1]")] = 1.0
    return x0
