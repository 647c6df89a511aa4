"""Artificial potentials: the quadratic attraction (4) and Gaussian obstacles.

The total potential used by the blocks is

.. math::

    J(x_p, x_t) = \\tfrac12 \\|x_p - x_t\\|^2
        + \\sum_k A_k \\exp\\left(-\\frac{\\|x_p - c_k\\|^2}{2\\sigma_k^2}\\right)

with obstacle centre :math:`c_k`, magnitude :math:`A_k` and spread (standard
deviation) :math:`\\sigma_k`.  Its gradient with respect to :math:`x_p` is

.. math::

    \\nabla_{x_p} J = (x_p - x_t)
        - \\sum_k \\frac{A_k}{\\sigma_k^2}
          \\exp\\left(-\\frac{\\|x_p - c_k\\|^2}{2\\sigma_k^2}\\right)(x_p - c_k).

The obstacle terms depend on :math:`x_p` only, so (3) holds for the
attractive part and (5) is exact for it.  Functions are numba-compilable.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["evaluate", "potential", "potential_gradient"]


def evaluate(xp, xt, centres, magnitudes, spreads, grad):
    """J at ``xp``; writes grad_{x_p} J into ``grad`` (allocation-free).

    Parameters
    ----------
    xp, xt : ndarray, shape (n,)
        Pursuer and target positions.
    centres : ndarray, shape (m * n,)
        Obstacle centres, flattened row by row (no reshape: it would cost
        more than the arithmetic in the compiled kernel).
    magnitudes, spreads : ndarray, shape (m,)
        Obstacle magnitudes A_k and spreads sigma_k.
    grad : ndarray, shape (n,)
        Output: the gradient.

    Returns
    -------
    float
        The potential J.
    """
    n = xp.shape[0]
    value = 0.0
    for i in range(n):
        e = xp[i] - xt[i]
        grad[i] = e
        value += 0.5 * e * e
    for k in range(magnitudes.shape[0]):
        r2 = 0.0
        for i in range(n):
            d = xp[i] - centres[k * n + i]
            r2 += d * d
        s2 = spreads[k] * spreads[k]
        bump = magnitudes[k] * math.exp(-r2 / (2.0 * s2))
        value += bump
        for i in range(n):
            grad[i] -= bump / s2 * (xp[i] - centres[k * n + i])
    return value


def _obstacle_arrays(xp, centres, magnitudes, spreads):
    xp = np.asarray(xp, dtype=float)
    m = np.size(magnitudes)
    return (xp, np.asarray(centres, float).reshape(m * xp.shape[0]),
            np.asarray(magnitudes, float).reshape(m),
            np.asarray(spreads, float).reshape(m))


def potential(xp, xt, centres=(), magnitudes=(), spreads=()):
    """Total potential J (attraction (4) plus obstacles)."""
    xp, centres, magnitudes, spreads = _obstacle_arrays(
        xp, centres, magnitudes, spreads)
    return evaluate(xp, np.asarray(xt, float), centres, magnitudes, spreads,
                    np.empty_like(xp))


def potential_gradient(xp, xt, centres=(), magnitudes=(), spreads=()):
    """Gradient of J with respect to ``xp``."""
    xp, centres, magnitudes, spreads = _obstacle_arrays(
        xp, centres, magnitudes, spreads)
    grad = np.empty_like(xp)
    evaluate(xp, np.asarray(xt, float), centres, magnitudes, spreads, grad)
    return grad
