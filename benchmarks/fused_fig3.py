"""Hand-fused numba kernel of the Fig. 3 loop: the baseline of engine_speed.

Written out by hand, scalar by scalar, with no array allocation in the
right-hand side: target (paper's evader), point-mass plant (M = 1,
disturbance sin 0.2 t), sign-switched filter (mu), surface s_new, and the
law (14) with u0 from (13) and the conservative gain rule, tanh(eta s).
Fixed-step RK4 (``run``); records the states and the distance at every
step and, on request, the loop's 19 outputs computed with the step's first
stage, as the engine does.  ``batch_final_states`` runs many in parallel
(the best a batch can do), ``batch_transcendentals`` only the sines and
tanh a step needs (an upper bound on the rate of any kernel calling them).  State order as in
``loops.dynamic_loop``: ``xt[0:2], xp[0:2], vp[0:2], z[0:2]``.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

# alpha, beta, mu, eta, mass_min, mass_max, fbar, eps, gamma_t, mass
FIG3 = np.array([0.01, 2.0, 0.5, 10.0, 0.5, 1.5, 1.0, 1.0, 2.0, 1.0])


@njit(cache=True, error_model="numpy", inline="always")
def stage(t, x, c, dx, y, record):
    """dx/dt at (t, x); with ``record``, also the loop's 19 outputs in
    ``dynamic_loop``'s order (sharing the stage's arithmetic, as the engine
    does at a step's first stage)."""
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
    vt0 = 0.05 + 0.1 * np.sin(2.0 * t)
    vt1 = 1.9 * np.sin(0.5 * t)
    u_0 = -u0 * np.tanh(eta * s0)
    u_1 = -u0 * np.tanh(eta * s1)
    sg0 = np.sign(g0)
    sg1 = np.sign(g1)
    dx[0] = vt0
    dx[1] = vt1
    dx[2] = x[4]
    dx[3] = x[5]
    dx[4] = (u_0 - dist) / mass
    dx[5] = (u_1 - dist) / mass
    dx[6] = (beta * sg0 - x[6]) / mu
    dx[7] = (beta * sg1 - x[7]) / mu
    if record:
        y[0], y[1], y[2], y[3] = x[2], x[3], x[0], x[1]
        y[4] = gn
        y[5], y[6] = g0, g1
        y[7] = 0.5 * gn * gn
        y[8], y[9] = s0, s1
        y[10], y[11] = u_0, u_1
        y[12], y[13] = x[6], x[7]
        y[14], y[15] = x[4], x[5]
        y[16] = x[4] + alpha * g0 + beta * sg0
        y[17] = x[5] + alpha * g1 + beta * sg1
        y[18] = u0


@njit(cache=True, error_model="numpy", inline="always")
def finish_rk4_step(t, x, c, h, xs, k1, k2, k3, k4, y):
    """Stages 2-4 of the RK4 step from (t, x) whose first stage is k1;
    advances x in place."""
    nx = x.shape[0]
    for i in range(nx):
        xs[i] = x[i] + 0.5 * h * k1[i]
    stage(t + 0.5 * h, xs, c, k2, y, False)
    for i in range(nx):
        xs[i] = x[i] + 0.5 * h * k2[i]
    stage(t + 0.5 * h, xs, c, k3, y, False)
    for i in range(nx):
        xs[i] = x[i] + h * k3[i]
    stage(t + h, xs, c, k4, y, False)
    for i in range(nx):
        x[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i]
                                  + k4[i])


@njit(cache=True, error_model="numpy")
def run(x0, c, h, nsteps, with_outputs=False):
    """RK4 with step h: states (nsteps+1, 8) and distance at every step, and,
    with ``with_outputs``, all 19 outputs per step (what the engine returns
    in its TimeResponseData; else an empty array)."""
    nx = 8
    X = np.empty((nsteps + 1, nx))
    D = np.empty(nsteps + 1)
    Y = np.empty((nsteps + 1 if with_outputs else 0, 19))
    y = np.empty(19)
    x = x0.copy()
    xs = np.empty(nx)
    k1 = np.empty(nx)
    k2 = np.empty(nx)
    k3 = np.empty(nx)
    k4 = np.empty(nx)
    t = 0.0
    for k in range(nsteps + 1):
        X[k] = x
        stage(t, x, c, k1, y, with_outputs)
        if with_outputs:
            Y[k] = y
            D[k] = y[4]
        else:
            D[k] = np.sqrt((x[2] - x[0]) ** 2 + (x[3] - x[1]) ** 2)
        if k == nsteps:
            break
        finish_rk4_step(t, x, c, h, xs, k1, k2, k3, k4, y)
        t = (k + 1) * h
    return X, D, Y


@njit(cache=True, error_model="numpy", parallel=True)
def batch_final_states(X0, c, h, nsteps):
    """The best a batch can do: RK4 runs from the rows of ``X0`` in
    parallel (prange), recording nothing but each run's final state."""
    R, nx = X0.shape
    out = np.empty((R, nx))
    for r in prange(R):
        y = np.empty(19)
        x = X0[r].copy()
        xs = np.empty(nx)
        k1 = np.empty(nx)
        k2 = np.empty(nx)
        k3 = np.empty(nx)
        k4 = np.empty(nx)
        for k in range(nsteps):
            t = k * h
            stage(t, x, c, k1, y, False)
            finish_rk4_step(t, x, c, h, xs, k1, k2, k3, k4, y)
        out[r] = x
    return out


@njit(cache=True, error_model="numpy", parallel=True)
def batch_transcendentals(R, h, nsteps, with_sines=True):
    """What bounds the rate of any kernel of this loop that calls the scalar
    ``sin`` and ``tanh``: per RK4 step, only
    the sines of its three distinct stage times (target and disturbance;
    left out with ``with_sines=False``, as a kernel that advanced them by
    recurrence could) and the two tanh of each of its four stages, for
    ``R`` runs in parallel.  Returns a checksum so that nothing is
    optimised away."""
    out = np.empty(R)
    for r in prange(R):
        acc = 0.0
        s = 0.1 * r
        for k in range(nsteps):
            t = k * h
            if with_sines:
                for tau in (t, t + 0.5 * h, t + h):
                    acc += (np.sin(2.0 * tau) + np.sin(0.5 * tau)
                            + np.sin(0.2 * tau))
            for j in range(8):
                acc += np.tanh(s + 1e-3 * t + 0.1 * j)
        out[r] = acc
    return out
