"""Hand-fused numba kernel of the Fig. 3 loop: the baseline of engine_speed.

Written out by hand, scalar by scalar, with no array allocation in the
right-hand side: target (paper's evader), point-mass plant (M = 1,
disturbance sin 0.2 t), sign-switched filter (mu), surface s_new, and the
law (14) with u0 from (13) and the conservative gain rule, tanh(eta s).
Fixed-step RK4; records the states and the distance at every step (what a
user of the engine reads).  State order as in ``loops.dynamic_loop``:
``xt[0:2], xp[0:2], vp[0:2], z[0:2]``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# alpha, beta, mu, eta, mass_min, mass_max, fbar, eps, gamma_t, mass
FIG3 = np.array([0.01, 2.0, 0.5, 10.0, 0.5, 1.5, 1.0, 1.0, 2.0, 1.0])


@njit(cache=True, error_model="numpy")
def rhs(t, x, c, dx):
    alpha, beta, mu, eta = c[0], c[1], c[2], c[3]
    mmin, mmax, fbar, eps, gamma, mass = c[4], c[5], c[6], c[7], c[8], c[9]
    g0 = x[2] - x[0]
    g1 = x[3] - x[1]
    s0 = x[4] + alpha * g0 + x[6]
    s1 = x[5] + alpha * g1 + x[7]
    gn = np.sqrt(g0 * g0 + g1 * g1)
    sn = np.sqrt(s0 * s0 + s1 * s1)
    jbar = alpha * alpha * gn + alpha * (sn + beta + gamma)
    u0 = mmax * (fbar / mmin + jbar + 2.0 * beta / mu + eps)
    dist = np.sin(0.2 * t)
    dx[0] = 0.05 + 0.1 * np.sin(2.0 * t)
    dx[1] = 1.9 * np.sin(0.5 * t)
    dx[2] = x[4]
    dx[3] = x[5]
    dx[4] = (-u0 * np.tanh(eta * s0) - dist) / mass
    dx[5] = (-u0 * np.tanh(eta * s1) - dist) / mass
    dx[6] = (beta * np.sign(g0) - x[6]) / mu
    dx[7] = (beta * np.sign(g1) - x[7]) / mu


@njit(cache=True, error_model="numpy")
def outputs(t, x, c, y):
    """The loop's 19 outputs, in ``dynamic_loop``'s order, written by hand."""
    alpha, beta, mu, eta = c[0], c[1], c[2], c[3]
    mmin, mmax, fbar, eps, gamma = c[4], c[5], c[6], c[7], c[8]
    g0 = x[2] - x[0]
    g1 = x[3] - x[1]
    s0 = x[4] + alpha * g0 + x[6]
    s1 = x[5] + alpha * g1 + x[7]
    gn = np.sqrt(g0 * g0 + g1 * g1)
    sn = np.sqrt(s0 * s0 + s1 * s1)
    u0 = mmax * (fbar / mmin + alpha * alpha * gn + alpha * (sn + beta + gamma)
                 + 2.0 * beta / mu + eps)
    y[0], y[1], y[2], y[3] = x[2], x[3], x[0], x[1]
    y[4] = gn
    y[5], y[6] = g0, g1
    y[7] = 0.5 * gn * gn
    y[8], y[9] = s0, s1
    y[10] = -u0 * np.tanh(eta * s0)
    y[11] = -u0 * np.tanh(eta * s1)
    y[12], y[13] = x[6], x[7]
    y[14], y[15] = x[4], x[5]
    y[16] = x[4] + alpha * g0 + beta * np.sign(g0)
    y[17] = x[5] + alpha * g1 + beta * np.sign(g1)
    y[18] = u0


@njit(cache=True, error_model="numpy")
def run(x0, c, h, nsteps, with_outputs=False):
    """RK4 with step h: states (nsteps+1, 8) and distance at every step, and,
    with ``with_outputs``, all 19 outputs per step (what the engine returns
    in its TimeResponseData; else an empty array)."""
    nx = 8
    X = np.empty((nsteps + 1, nx))
    D = np.empty(nsteps + 1)
    Y = np.empty((nsteps + 1 if with_outputs else 0, 19))
    x = x0.copy()
    xs = np.empty(nx)
    k1 = np.empty(nx)
    k2 = np.empty(nx)
    k3 = np.empty(nx)
    k4 = np.empty(nx)
    t = 0.0
    for k in range(nsteps + 1):
        X[k] = x
        if with_outputs:
            outputs(t, x, c, Y[k])
            D[k] = Y[k, 4]
        else:
            D[k] = np.sqrt((x[2] - x[0]) ** 2 + (x[3] - x[1]) ** 2)
        if k == nsteps:
            break
        rhs(t, x, c, k1)
        for i in range(nx):
            xs[i] = x[i] + 0.5 * h * k1[i]
        rhs(t + 0.5 * h, xs, c, k2)
        for i in range(nx):
            xs[i] = x[i] + 0.5 * h * k2[i]
        rhs(t + 0.5 * h, xs, c, k3)
        for i in range(nx):
            xs[i] = x[i] + h * k3[i]
        rhs(t + h, xs, c, k4)
        for i in range(nx):
            x[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i]
                                      + k4[i])
        t = (k + 1) * h
    return X, D, Y
