"""What the adaptive lane groups call, in the numba code the lane modules
run: the tableaus, the lanes' addresses for the C library, an output
pass's margins and metrics, and the evaluations over the lanes.

A template (see ``smtrack_blocks.compiled.templates``):
``smtrack_blocks.compiled.lanes.adaptive_groups`` appends its text to the
adaptive lane module of a diagram, before the group
(``templates/adaptive_lane_group.py``).  The placeholders and imports
below only make the file stand alone for readers and linters.
"""

import numpy as np
from numba import njit

# Defined by the generated lane module (lanes.adaptive_groups._HEADER):
# the method's code.
DOPRI5 = 0


# The fused evaluations over the lanes, injected into the generated module
# (lanes.fuse.fused_evaluations, every array flat, lane l of row i at
# i * LANES + l): each lane at its own time T[l], the switches' signals
# into G.

def _F_dx(T, X, P, PU, DX, G):
    """The state derivatives DX."""


def _F_all(T, X, P, PU, YO, DX, G):
    """The diagram's outputs YO and DX."""


def _F_rec(T, X, P, PU, YO, DX, G):
    """_F_all with only the outputs the metrics read."""


# The scalar library's coefficients (csrc/tableaus.h), which the lanes'
# stages repeat operation for operation.
# ---- templates.text(): the generated module's text from here on ----
_C_DP = np.array([0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0])
_A_DP = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0],
    [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0,
     0.0],
    [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0,
     -5103.0 / 18656.0]])
_B_DP = np.array([35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0,
                  -2187.0 / 6784.0, 11.0 / 84.0])
_E_DP = np.array([-71.0 / 57600.0, 0.0, 71.0 / 16695.0, -71.0 / 1920.0,
                  17253.0 / 339200.0, -22.0 / 525.0, 1.0 / 40.0])
_P_DP = np.array([
    [1.0, -8048581381.0 / 2820520608.0, 8663915743.0 / 2820520608.0,
     -12715105075.0 / 11282082432.0],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 131558114200.0 / 32700410799.0, -68118460800.0 / 10900136933.0,
     87487479700.0 / 32700410799.0],
    [0.0, -1754552775.0 / 470086768.0, 14199869525.0 / 1410260304.0,
     -10690763975.0 / 1880347072.0],
    [0.0, 127303824393.0 / 49829197408.0, -318862633887.0 / 49829197408.0,
     701980252875.0 / 199316789632.0],
    [0.0, -282668133.0 / 205662961.0, 2019193451.0 / 616988883.0,
     -1453857185.0 / 822651844.0],
    [0.0, 40617522.0 / 29380423.0, -110615467.0 / 29380423.0,
     69997945.0 / 29380423.0]])

_C_BS = np.array([0.0, 1.0 / 2.0, 3.0 / 4.0, 0.0, 0.0, 0.0])
_A_BS = np.array([[0.0, 0.0, 0.0, 0.0, 0.0],
                  [1.0 / 2.0, 0.0, 0.0, 0.0, 0.0],
                  [0.0, 3.0 / 4.0, 0.0, 0.0, 0.0],
                  [0.0, 0.0, 0.0, 0.0, 0.0],
                  [0.0, 0.0, 0.0, 0.0, 0.0],
                  [0.0, 0.0, 0.0, 0.0, 0.0]])
_B_BS = np.array([2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0, 0.0, 0.0, 0.0])
_E_BS = np.array([5.0 / 72.0, -1.0 / 12.0, -1.0 / 9.0, 1.0 / 8.0, 0.0, 0.0,
                  0.0])


@njit(cache=True, error_model="numpy", inline="always")
def _tableau(method):
    """Nodes, coefficients, weights and error weights of ``method``, its
    stages, its step-size exponent and the order of its error estimate."""
    if method == DOPRI5:
        return _C_DP, _A_DP, _B_DP, _E_DP, 7, 5.0, 4.0
    return _C_BS, _A_BS, _B_BS, _E_BS, 4, 3.0, 2.0


@njit(cache=True, error_model="numpy", forceinline=True)
def _point_switches(SW, MODE, SIG, SLIDE, BAND, GS, RD, l, row):
    """``SW`` = the smt_lane_switches of lane ``l``: the addresses of its
    rows (``row`` bytes of float64 or int64, a bool row an eighth)."""
    at = np.uintp(l * row)
    SW[0] = MODE.ctypes.data + at
    SW[1] = SIG.ctypes.data + at
    SW[2] = SLIDE.ctypes.data + np.uintp(l * (row // 8))
    SW[3] = BAND.ctypes.data + at
    SW[4] = GS.ctypes.data + at
    SW[5] = RD.ctypes.data + at


@njit(cache=True, error_model="numpy", forceinline=True)
def _at(a, offset):
    """The address ``offset`` bytes into ``a``'s data."""
    return a.ctypes.data + np.uintp(offset)


# What the lanes do at an output pass's slots, on the group's 2-D arrays
# by index: sliding's _margin (column k of G the switches' signals of
# lane SL[k]) and metric_accumulators's _metric_add (row SL[k] of A the lane's
# accumulator, column k of YO its outputs), with the same arithmetic.
# Without sliding (a lane that slides leaves the lanes) the relay's ripple
# is zero and the margin is that of locked switches.  Row views of the
# group's arrays, as the library's functions take them, cost an atomic
# reference count each, and so does every array passed to a function numba
# inlines, once per call: so the lanes make one call per pass, not per
# slot, which LLVM inlines (the measurements are on the internals page).
# tests/compiled/lanes/test_adaptive_groups.py checks both against the originals.
@njit(cache=True, error_model="numpy", forceinline=True)
def _margins(G, SL, n, MODE, BAND, HYST, nind, V):
    for k in range(n):
        l = SL[k]
        v = np.inf
        for j in range(nind):
            m = MODE[l, j]
            if m == 0.0:
                w = HYST[l] - abs(G[j, k])
            else:
                w = m * G[j, k]
                if w < 0.0 and w >= -BAND[l, j]:
                    w = 0.0
            v = min(v, w)
        V[k] = v


@njit(cache=True, error_model="numpy", forceinline=True)
def _metric_add_slots(A, SL, IK, TD, YO, n, mi, mf):
    # slot k is output time IK[k] of lane SL[k] (none where IK[k] < 0);
    # a lane's slots come in its time order, which the sums need
    itail = mi[0]
    ns = mi[2]
    nu = mi[3]
    for k in range(n):
        i = IK[k]
        if i < 0:
            continue
        l = SL[k]
        t = TD[k]
        d = YO[mi[1], k]
        A[l, 0] = d
        s2 = 0.0
        for j in range(ns):
            v = YO[mi[4 + j], k]
            s2 += v * v
        if i >= itail:
            if i == itail or d > A[l, 1] or d != d:
                A[l, 1] = d
            A[l, 2] += d
            A[l, 3] += 1.0
            A[l, 7] += s2 + 0.0
            for j in range(ns):
                sg = np.sign(YO[mi[4 + j], k])
                if i > itail and sg != A[l, 14 + j]:
                    A[l, 6] += 1.0
                A[l, 14 + j] = sg
        if d > A[l, 12]:
            A[l, 12] = d
        if s2 > A[l, 13]:
            A[l, 13] = s2
        if d > mf[0]:
            A[l, 4] = i
        if A[l, 5] < 0.0 and np.sqrt(s2) <= mf[1]:
            A[l, 5] = i
        power = 0.0
        for j in range(nu):
            v = YO[mi[4 + ns + j], k]
            power += v * v + 0.0
        if i > 0:
            A[l, 8] += 0.5 * (power + A[l, 9]) * (t - A[l, 10])
        A[l, 9] = power
        A[l, 10] = t


# the two evaluations, compiled once each (one call site each in the
# group), over flat views of the lane arrays (see fuse.fused_evaluations)
@njit(cache=True, error_model="numpy")
def _eval_dx_lanes(T, X, P, PU, DX, G):
    _F_dx(T, X.reshape(X.size), P.reshape(P.size), PU, DX.reshape(DX.size),
          G.reshape(G.size))


@njit(cache=True, error_model="numpy")
def _eval_lanes(T, X, P, PU, YO, DX, G):
    _F_all(T, X.reshape(X.size), P.reshape(P.size), PU, YO.reshape(YO.size),
           DX.reshape(DX.size), G.reshape(G.size))


# an output pass of a batch that keeps no trajectories: only the outputs
# the metrics read (fuse.fused_evaluations' _F_rec)
@njit(cache=True, error_model="numpy")
def _eval_recorded_lanes(T, X, P, PU, YO, DX, G):
    _F_rec(T, X.reshape(X.size), P.reshape(P.size), PU, YO.reshape(YO.size),
           DX.reshape(DX.size), G.reshape(G.size))
