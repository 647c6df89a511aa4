"""Hand-fused lane kernel of the Fig. 3 loop: the baseline of the lanes.

The loop of ``fused_fig3.py`` written out by hand with the runs as the
lanes of the innermost loop (states ``(8, LANES)``, 64 runs per group
as the package's lane kernels and the issue's), the way issue 13
describes its throwaway kernel: the sines of the target and of the
disturbance once per stage for all lanes, one loop over the lanes per
stage with ``tanh`` from :mod:`smtrack_blocks.compiled.mathlib.vmath`, RK4 with
the lane loops innermost.  It records nothing but the final states, so it
bounds what a generated lane kernel recording its outputs and metrics at
every step can reach.  Each lane has its own mass.

``batch_final_states_reciprocals`` is the same kernel with its four
divisions per lane and stage (by the mass and by mu) made multiplications
by reciprocals computed once per group (the package's point mass and
filter multiply by ``1.0 / mass`` and ``1.0 / mu``, the first computed at
every stage); it measures what the divisions cost.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from smtrack_blocks.compiled.mathlib import vmath

LANES = 64

_vtanh = njit(error_model="numpy", forceinline=True)(vmath.vtanh)


def _build(reciprocals: bool):
    """The batch kernel; ``reciprocals`` (a closure constant, folded at
    compile time): divide by the mass and mu, or multiply by 1/mass and
    1/mu computed once per group."""

    @njit(cache=False, error_model="numpy", forceinline=True)
    def stage(t, X, mass, c, rmu, DX):
        alpha, beta, mu, eta = c[0], c[1], c[2], c[3]
        mmin, mmax, fbar, eps, gamma = c[4], c[5], c[6], c[7], c[8]
        push = math.sin(0.2 * t)
        vt0 = 0.05 + 0.1 * math.sin(2.0 * t)
        vt1 = 1.9 * math.sin(0.5 * t)
        for l in range(LANES):
            g0 = X[2, l] - X[0, l]
            g1 = X[3, l] - X[1, l]
            s0 = X[4, l] + alpha * g0 + X[6, l]
            s1 = X[5, l] + alpha * g1 + X[7, l]
            gn = math.sqrt(g0 * g0 + g1 * g1)
            sn = math.sqrt(s0 * s0 + s1 * s1)
            jbar = alpha * alpha * gn + alpha * (sn + beta + gamma)
            u0 = mmax * (fbar / mmin + jbar + 2.0 * beta / mu + eps)
            sg0 = 1.0 if g0 > 0.0 else (-1.0 if g0 < 0.0 else 0.0)
            sg1 = 1.0 if g1 > 0.0 else (-1.0 if g1 < 0.0 else 0.0)
            f0 = -u0 * _vtanh(eta * s0) - push
            f1 = -u0 * _vtanh(eta * s1) - push
            DX[0, l] = vt0
            DX[1, l] = vt1
            DX[2, l] = X[4, l]
            DX[3, l] = X[5, l]
            if reciprocals:         # mass holds 1/mass, rmu is 1/mu
                DX[4, l] = f0 * mass[l]
                DX[5, l] = f1 * mass[l]
                DX[6, l] = (beta * sg0 - X[6, l]) * rmu
                DX[7, l] = (beta * sg1 - X[7, l]) * rmu
            else:
                DX[4, l] = f0 / mass[l]
                DX[5, l] = f1 / mass[l]
                DX[6, l] = (beta * sg0 - X[6, l]) / mu
                DX[7, l] = (beta * sg1 - X[7, l]) / mu

    @njit(cache=False, error_model="numpy")
    def group(X, mass, c, rmu, h, nsteps):
        xs = np.empty((8, LANES))
        k1 = np.empty((8, LANES))
        k2 = np.empty((8, LANES))
        k3 = np.empty((8, LANES))
        k4 = np.empty((8, LANES))
        for k in range(nsteps):
            t = k * h
            stage(t, X, mass, c, rmu, k1)
            for i in range(8):
                for l in range(LANES):
                    xs[i, l] = X[i, l] + 0.5 * h * k1[i, l]
            stage(t + 0.5 * h, xs, mass, c, rmu, k2)
            for i in range(8):
                for l in range(LANES):
                    xs[i, l] = X[i, l] + 0.5 * h * k2[i, l]
            stage(t + 0.5 * h, xs, mass, c, rmu, k3)
            for i in range(8):
                for l in range(LANES):
                    xs[i, l] = X[i, l] + h * k3[i, l]
            stage(t + h, xs, mass, c, rmu, k4)
            for i in range(8):
                for l in range(LANES):
                    X[i, l] += h / 6.0 * (k1[i, l] + 2.0 * k2[i, l]
                                          + 2.0 * k3[i, l] + k4[i, l])

    @njit(cache=False, error_model="numpy", parallel=True)
    def batch(X0, masses, c, h, nsteps):
        """RK4 runs from the rows of ``X0`` with masses ``masses``,
        ``LANES`` at a time per thread; ``len(X0)`` a multiple of
        ``LANES``.  Returns the final states."""
        R = X0.shape[0]
        out = np.empty((R, 8))
        rmu = 1.0 / c[2]
        for g in prange(R // LANES):
            X = np.empty((8, LANES))
            mass = np.empty(LANES)
            for l in range(LANES):
                for i in range(8):
                    X[i, l] = X0[g * LANES + l, i]
                m = masses[g * LANES + l]
                mass[l] = 1.0 / m if reciprocals else m
            group(X, mass, c, rmu, h, nsteps)
            for l in range(LANES):
                for i in range(8):
                    out[g * LANES + l, i] = X[i, l]
        return out

    return batch


batch_final_states = _build(False)
batch_final_states_reciprocals = _build(True)
