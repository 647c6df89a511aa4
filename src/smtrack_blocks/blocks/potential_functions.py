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
attractive part and (5) is exact for it.  The kernel is numba-compilable.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["potential_kernel", "pack", "potential", "potential_gradient"]


def potential_kernel(n, m):
    """The formula above as a block kernel ``output(t, x, u, p, y)``.

    ``u = [x_p (n), x_t (n)]``; ``p = [n, m, centres (m*n, row by row),
    magnitudes (m), spreads (m)]``; writes ``y = [grad_{x_p} J (n), J]``.
    The sizes (n, m) are fixed in the closure, so numba unrolls the loops;
    offsets are computed, not sliced (a view costs more than the arithmetic
    in the compiled kernel).
    """
    a0 = 2 + m * n          # magnitudes
    s0 = a0 + m             # spreads

    def potential_output(t, x, u, p, y):
        value = 0.0
        for i in range(n):
            e = u[i] - u[n + i]
            y[i] = e
            value += 0.5 * e * e
        for k in range(m):
            r2 = 0.0
            for i in range(n):
                d = u[i] - p[2 + k * n + i]
                r2 += d * d
            s2 = p[s0 + k] * p[s0 + k]
            bump = p[a0 + k] * math.exp(-r2 / (2.0 * s2))
            value += bump
            for i in range(n):
                y[i] -= bump / s2 * (u[i] - p[2 + k * n + i])
        y[n] = value
    return potential_output


def pack(n, centres=(), magnitudes=(), spreads=()):
    """The kernel's ``p`` for ``m`` obstacles (centres of shape (m, n))."""
    magnitudes = np.asarray(magnitudes, float).reshape(-1)
    m = magnitudes.shape[0]
    return np.concatenate([[float(n), float(m)],
                           np.asarray(centres, float).reshape(m * n),
                           magnitudes,
                           np.asarray(spreads, float).reshape(m)])


def _evaluate(xp, xt, centres, magnitudes, spreads):
    xp = np.asarray(xp, float).reshape(-1)
    n = xp.shape[0]
    p = pack(n, centres, magnitudes, spreads)
    y = np.empty(n + 1)
    potential_kernel(n, int(p[1]))(0.0, None, np.concatenate(
        [xp, np.asarray(xt, float).reshape(n)]), p, y)
    return y


def potential(xp, xt, centres=(), magnitudes=(), spreads=()):
    """Total potential J (attraction (4) plus obstacles)."""
    return float(_evaluate(xp, xt, centres, magnitudes, spreads)[-1])


def potential_gradient(xp, xt, centres=(), magnitudes=(), spreads=()):
    """Gradient of J with respect to ``xp``."""
    return _evaluate(xp, xt, centres, magnitudes, spreads)[:-1]
