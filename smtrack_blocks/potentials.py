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

import numpy as np

__all__ = ["quadratic_potential", "quadratic_gradient", "obstacle_potential",
           "obstacle_gradient", "potential", "potential_gradient"]


def quadratic_potential(xp, xt):
    """J of (4): one half of the squared distance."""
    e = xp - xt
    return 0.5 * np.dot(e, e)


def quadratic_gradient(xp, xt):
    """Gradient of (4) with respect to ``xp``: ``xp - xt``."""
    return xp - xt


def obstacle_potential(xp, centres, magnitudes, spreads):
    """Sum of Gaussian obstacle potentials at ``xp``.

    ``centres`` has shape (m, n); ``magnitudes`` and ``spreads`` shape (m,).
    """
    total = 0.0
    for k in range(magnitudes.shape[0]):
        d = xp - centres[k]
        total += magnitudes[k] * np.exp(-np.dot(d, d)
                                        / (2.0 * spreads[k] ** 2))
    return total


def obstacle_gradient(xp, centres, magnitudes, spreads):
    """Gradient of :func:`obstacle_potential` with respect to ``xp``."""
    grad = np.zeros_like(xp)
    for k in range(magnitudes.shape[0]):
        d = xp - centres[k]
        s2 = spreads[k] ** 2
        grad -= (magnitudes[k] / s2) * np.exp(-np.dot(d, d) / (2.0 * s2)) * d
    return grad


def potential(xp, xt, centres, magnitudes, spreads):
    """Total potential J (attraction plus obstacles)."""
    return quadratic_potential(xp, xt) + obstacle_potential(
        xp, centres, magnitudes, spreads)


def potential_gradient(xp, xt, centres, magnitudes, spreads):
    """Total gradient of J with respect to ``xp``."""
    return quadratic_gradient(xp, xt) + obstacle_gradient(
        xp, centres, magnitudes, spreads)
