"""The fixed-step lane groups, in the numba code the lane modules run.

A template (see ``smtrack_blocks.compiled.templates``): for each fixed-step
method ``smtrack_blocks.compiled.lanes.batch_kernel`` pastes the body of
its ``_stage_<method>`` into ``_group_NAME`` in place of the call to
``_stage_NAME``, names the two functions after the method and appends them
to the lane module of a diagram.  The placeholders and imports below only
make the file stand alone for readers and linters; a group's arithmetic is
the scalar kernel's (``templates/fixed_step_loops.py``) per lane, row ``i``
of lane ``l`` at ``[i, l]``.
"""

import numpy as np
from numba import njit, prange

from .metric_steps import _metric_finish

# Defined by the generated lane module (lanes.batch_kernel.lane_module): the
# lanes of a group, the sizes of its buffers, the shared parameters as a
# tuple, its evaluations over the lanes and its metric accumulator.
LANES = NX = NY = NU = NO = NP = 1


def _uniform_tuple(p):
    """The entries of the packed parameters every run shares, as values."""


def _eval_lanes(t, X, P, PU, Y, U, YO, DX):
    """Every output (into YO) and the state derivatives DX of the lanes."""


def _eval_recorded_lanes(t, X, P, PU, Y, U, YO, DX):
    """_eval_lanes with only the outputs the metrics read."""


def _eval_dx_lanes(t, X, P, PU, Y, U, DX):
    """The state derivatives DX of the lanes at the states X."""


def _eval_stage_lanes(t, X, K, a, XS, P, PU, Y, U, DX):
    """DX at the states X + a K (XS a buffer for them)."""


def _metric_add_lanes(A, i, t, YO, mi, mf):
    """_metric_add for every lane, on flat views of ACC and YO."""


def _stage_NAME(t, h, X, xs, k1, k2, k3, k4, P, PU, Y, U, L):
    """Stands for a method's ``_stage_<method>``: its body replaces the
    call in ``_group_NAME``."""


# Each method's step of the L lanes from (t, X), k1 their derivatives
# there, to X at t + h, in place: the body is pasted into _group_NAME, whose
# locals these arguments are.

def _stage_rk4(t, h, X, xs, k1, k2, k3, k4, P, PU, Y, U, L):
    """Runge-Kutta 4: stages at t + h/2, t + h/2 and t + h."""
    h2 = 0.5 * h
    _eval_stage_lanes(t + 0.5 * h, X, k1, h2, xs, P, PU, Y, U, k2)
    _eval_stage_lanes(t + 0.5 * h, X, k2, h2, xs, P, PU, Y, U, k3)
    _eval_stage_lanes(t + h, X, k3, h, xs, P, PU, Y, U, k4)
    c = h / 6.0
    for i in range(NX):
        for l in range(L):
            X[i, l] = X[i, l] + c * (k1[i, l] + 2.0 * k2[i, l]
                                     + 2.0 * k3[i, l] + k4[i, l])


def _stage_heun(t, h, X, xs, k1, k2, k3, k4, P, PU, Y, U, L):
    """Heun: a stage at t + h, the mean of the two slopes."""
    _eval_stage_lanes(t + h, X, k1, h, xs, P, PU, Y, U, k2)
    c = 0.5 * h
    for i in range(NX):
        for l in range(L):
            X[i, l] = X[i, l] + c * (k1[i, l] + k2[i, l])


def _stage_euler(t, h, X, xs, k1, k2, k3, k4, P, PU, Y, U, L):
    """Explicit Euler."""
    for i in range(NX):
        for l in range(L):
            X[i, l] = X[i, l] + h * k1[i, l]


# One group of lanes from T0 to tend; the step grid, the clipped last step,
# the recording and the metrics are the scalar _fixed_<method>'s.
# ---- templates.text(): the generated module's text from here on ----
@njit(cache=True, nogil=True, error_model="numpy")
def _group_NAME(T0, hnom, tend, nsteps, rec, X, P, PU, store, XS, YS, r0,
                used, ACC, Tgrid, mi, mf, ok, stop):
    L = LANES
    xs = np.empty((NX, L))
    k1 = np.empty((NX, L))
    k2 = np.empty((NX, L))
    k3 = np.empty((NX, L))
    k4 = np.empty((NX, L))
    Y = np.zeros((NY, L))
    U = np.zeros((NU, L))
    YO = np.zeros((NO, L))
    nrec = rec.shape[0]
    ir = 0
    t = T0
    for k in range(nsteps + 1):
        if ir < nrec and rec[ir] == k:
            # the first stage, with the outputs (into YO) where recorded:
            # all of them for the trajectories, else the metrics' rows
            if store:
                _eval_lanes(t, X, P, PU, Y, U, YO, k1)
            else:
                _eval_recorded_lanes(t, X, P, PU, Y, U, YO, k1)
            # flat views (see _metric_lanes_source)
            _metric_add_lanes(ACC.reshape(ACC.size), ir, Tgrid[ir],
                              YO.reshape(YO.size), mi, mf)
            # a lane that is not finite any more is not recorded (scalar
            # kernel: it stops); its figures are dropped at the end
            if store:
                for l in range(used):
                    if ok[l]:
                        for i in range(NX):
                            XS[r0 + l, ir, i] = X[i, l]
                        for i in range(NO):
                            YS[r0 + l, ir, i] = YO[i, l]
            ir += 1
        else:
            _eval_dx_lanes(t, X, P, PU, Y, U, k1)
        if k == nsteps:
            break
        if (k & 1023) == 1023 and stop[0] != 0:     # Ctrl-C (see _fixed_)
            for l in range(L):
                ok[l] = False
            break
        t_new = T0 + (k + 1) * hnom
        if t_new - tend > -1e-12 * hnom:
            t_new = tend
        h = t_new - t
        _stage_NAME(t, h, X, xs, k1, k2, k3, k4, P, PU, Y, U, L)
        t = t_new
        if store:
            # a lane's trajectory stops at its first state not finite
            for i in range(NX):
                for l in range(L):
                    ok[l] = ok[l] & np.isfinite(X[i, l])
    # a state not finite stays so (inf or NaN plus anything is inf or NaN),
    # so without trajectories one check at the end finds the same lanes
    for i in range(NX):
        for l in range(L):
            ok[l] = ok[l] & np.isfinite(X[i, l])


@njit(parallel=True, cache=True, nogil=True, error_model="numpy")
def _batch_lanes_NAME(T0, hnom, tend, nsteps, rec, X0, PP, store, XS, YS,
                      Tgrid, mi, mf, nacc, M, OK, stop):
    R = X0.shape[0]
    # the entries every run shares (UNIFORM), as values
    PU = _uniform_tuple(PP[0])
    groups = (R + LANES - 1) // LANES
    for g in prange(groups):
        a = g * LANES
        used = min(LANES, R - a)
        X = np.empty((NX, LANES))
        P = np.empty((NP, LANES))
        for l in range(LANES):
            r = a + min(l, used - 1)     # spare lanes repeat the last run
            for i in range(NX):
                X[i, l] = X0[r, i]
            for i in range(NP):
                P[i, l] = PP[r, i]
        ACC = np.zeros((nacc, LANES))
        for l in range(LANES):
            ACC[4, l] = -1.0
            ACC[5, l] = -1.0
        ok = np.ones(LANES, dtype=np.bool_)
        _group_NAME(T0, hnom, tend, nsteps, rec, X, P, PU, store, XS, YS,
                    a, used, ACC, Tgrid, mi, mf, ok, stop)
        for l in range(used):
            OK[a + l] = ok[l]
            _metric_finish(ACC[:, l].copy(), Tgrid, mi, M[a + l], ok[l])
