"""The adaptive lane group, in the numba code the lane modules run.

A template (see ``smtrack_blocks.compiled.templates``):
``smtrack_blocks.compiled.lanes.adaptive_groups`` appends its text to the
adaptive lane module of a diagram (unless given another group's text, for
a benchmark); how the group runs is in that module's docstring.  The
placeholders and imports below only make the file stand alone for readers
and linters (it is read, never run: the placeholders are not the types the
signature needs).
"""

import numpy as np
from numba import njit, types

from .adaptive_lane_helpers import (_P_DP, _at, _eval_dx_lanes, _eval_lanes,
                                    _eval_recorded_lanes, _margins,
                                    _metric_add_slots, _point_switches,
                                    _tableau)
from .metric_steps import _metric_add, _metric_finish, _metric_start

# Defined by the generated lane module (lanes.adaptive_groups._HEADER and
# the lines after it): the array types of the signature, the C library's
# function types (LIBRARY), the method's code, the sliding rule's excursion,
# the lanes of a group, the sizes of its buffers and the parameters that
# vary per lane (VARY, NVARY of them).
f8 = a1 = a2 = a3 = i1 = i2 = b1 = LIBRARY = None
DOPRI5 = 0
SLIDE_EXCURSION = 10.0
LANES = NX = NO = NP = NVARY = 1
VARY = np.zeros(0, dtype=np.int64)


# ---- templates.text(): the generated module's text from here on ----
@njit(types.void(types.int64, LIBRARY, types.uintp, i1, i1, a1, a2, a2,
                 types.UniTuple(f8, NP), types.int64, types.int64, f8, f8, f8,
                 types.boolean, a3, a3, i1, a1, types.int64, a2, b1, i2),
      cache=True, nogil=True, error_model="numpy")
def _adaptive_group(method, library, model, rows, slot_idx, Tgrid, X0, PP,
                    PU, a, used, rtol, atol, max_step, store, XS, YS, mi, mf,
                    nacc, M, OK, INFO):
    L = LANES
    lane_start, lane_event, run_row = library
    C, A, Bw, E, ns, expo, order = _tableau(method)
    nind = rows.shape[0]
    ni = max(nind, 1)
    nT = Tgrid.shape[0]
    tend = Tgrid[nT - 1]
    no = NO
    # the lanes: row i of lane l is [i, l]
    X = np.zeros((NX, L))
    XN = np.zeros((NX, L))
    XST = np.zeros((NX, L))
    XD = np.zeros((NX, L))
    W = np.zeros((NX, L))
    K = np.zeros((7, NX, L))
    Q = np.zeros((4, NX, L))
    P = np.zeros((NP, L))
    YO = np.zeros((NO, L))
    G = np.zeros((ni, L))
    GO = np.zeros((ni, L))
    T = np.zeros(L)
    TS = np.zeros(L)
    TN = np.zeros(L)
    TD = np.zeros(L)
    TH = np.zeros(L)
    H = np.zeros(L)
    HABS = np.zeros(L)
    MINS = np.zeros(L)
    EN = np.zeros(L)
    SUM = np.zeros(L)
    LO = np.zeros(L)
    HI = np.zeros(L)
    HYST = np.zeros(L)
    EXC = np.zeros(L)
    LAST = np.full(L, -np.inf)
    IR = np.zeros(L, dtype=np.int64)
    NSTEP = np.zeros(L, dtype=np.int64)
    NREJ = np.zeros(L, dtype=np.int64)
    NEV = np.zeros(L, dtype=np.int64)
    REP = np.zeros(L, dtype=np.int64)
    live = np.zeros(L, dtype=np.bool_)       # integrating in the lanes
    again = np.zeros(L, dtype=np.bool_)      # to be run by _integrate
    accepted = np.zeros(L, dtype=np.bool_)
    rejected = np.zeros(L, dtype=np.bool_)   # this step was rejected once
    # the slots of an output pass: lane, time, parameters (the rows VARY:
    # the evaluation reads the others from PU)
    SL = np.zeros(L, dtype=np.int64)
    CUR = np.zeros(L, dtype=np.int64)
    IK = np.zeros(L, dtype=np.int64)         # a slot's output time (or -1)
    MG = np.zeros(L)                         # a slot's switch margin
    LANE = np.arange(L)                      # the slots of lane l at l
    PS = np.zeros((NP, L))
    # each lane's switches and parameters, rows the library reads as its own
    PK = np.zeros((L, NP))
    MODE = np.ones((L, ni))
    SIG = np.zeros((L, ni))
    SLIDE = np.zeros((L, ni), dtype=np.bool_)
    BAND = np.zeros((L, ni))
    GS = np.zeros((L, ni))
    RD = np.zeros((L, ni), dtype=np.int64)
    ACC = np.zeros((L, nacc))
    acc = np.zeros(nacc)
    # one lane at a time: its own copies, and what the library returns
    SW = np.zeros(6, dtype=np.uintp)         # smt_lane_switches
    COUNT = np.zeros(2, dtype=np.int64)      # events, repeats
    OUT = np.zeros(2)                        # first step, last event
    NOUT = np.zeros(1, dtype=np.int64)
    x = np.zeros(NX)
    k0 = np.zeros(NX)
    q = np.zeros((4, NX))
    yo = np.zeros(no)
    ro = np.zeros(no)
    zero = np.int64(0)
    pk_size = NP * 8
    sw_size = ni * 8
    iterations = 0
    passes = 0
    # start: the scalar integrator's, lane by lane
    for l in range(L):
        r = a + min(l, used - 1)     # spare lanes repeat the last run
        pk = PK[l]
        for i in range(NP):
            pk[i] = PP[r, i]
        for i in range(NX):
            x[i] = X0[r, i]
        t = Tgrid[0]
        _metric_start(acc)
        xscale = 1.0
        for i in range(NX):
            xscale = max(xscale, abs(x[i]))
        HYST[l] = 1e-9 * xscale
        EXC[l] = SLIDE_EXCURSION * (atol + rtol * xscale)
        _point_switches(SW, MODE, SIG, SLIDE, BAND, GS, RD, l, sw_size)
        if not lane_start(model, method, t, x.ctypes.data,
                          _at(PK, l * pk_size), SW.ctypes.data, rtol,
                          atol, max_step, tend, k0.ctypes.data,
                          yo.ctypes.data, OUT.ctypes.data, NOUT.ctypes.data):
            again[l] = True
            continue
        _metric_add(acc, zero, t, yo, ro, SLIDE[l], mi, mf)
        ACC[l] = acc
        if store and l < used:
            for i in range(NX):
                XS[r, 0, i] = x[i]
            for i in range(no):
                YS[r, 0, i] = yo[i]
        HABS[l] = OUT[0]
        nev = NOUT[0]
        T[l] = t
        IR[l] = 1
        NEV[l] = nev
        for i in range(NP):
            P[i, l] = pk[i]
        for i in range(NX):
            X[i, l] = x[i]
            K[0, i, l] = k0[i]
        live[l] = t < tend
    while True:
        # a step in every running lane (a rejected one is tried again)
        running = 0
        for l in range(L):
            H[l] = 0.0
            if not live[l]:
                continue
            if not rejected[l]:
                MINS[l] = 10.0 * abs(np.nextafter(T[l], np.inf) - T[l])
                if HABS[l] > max_step:
                    HABS[l] = max_step
                elif HABS[l] < MINS[l]:
                    HABS[l] = MINS[l]
            if HABS[l] < MINS[l]:
                live[l] = False
                again[l] = True
                continue
            tn = T[l] + HABS[l]
            if tn - tend > 0:
                tn = tend
            TN[l] = tn
            H[l] = tn - T[l]
            HABS[l] = abs(H[l])
            running += 1
        if running == 0:
            break
        iterations += 1
        # the stages, the last one the new point itself (FSAL)
        for s in range(1, ns):
            m = s if s < ns - 1 else ns - 1
            for i in range(NX):
                for l in range(L):
                    SUM[l] = 0.0
                for j in range(m):
                    c = A[s, j] if s < ns - 1 else Bw[j]
                    for l in range(L):
                        SUM[l] += K[j, i, l] * c
                if s < ns - 1:
                    for l in range(L):
                        XST[i, l] = X[i, l] + SUM[l] * H[l]
                else:
                    for l in range(L):
                        XN[i, l] = X[i, l] + H[l] * SUM[l]
                        XST[i, l] = XN[i, l]
            for l in range(L):
                TS[l] = T[l] + C[s] * H[l] if s < ns - 1 else TN[l]
            _eval_dx_lanes(TS, XST, P, PU, K[s], G)
        # each lane's error, then its decision
        for l in range(L):
            EN[l] = 0.0
        for i in range(NX):
            for l in range(L):
                scl = atol + max(abs(X[i, l]), abs(XN[i, l])) * rtol
                e = 0.0
                for j in range(ns):
                    e += K[j, i, l] * E[j]
                v = e * H[l] / scl
                EN[l] += v * v
        for l in range(L):
            accepted[l] = False
            if not live[l]:
                continue
            en = np.sqrt(EN[l] / max(NX, 1))
            if en != en:
                live[l] = False
                again[l] = True
            elif en < 1.0:
                if en == 0.0:
                    factor = 10.0
                else:
                    factor = min(10.0, 0.9 * en ** (-1.0 / expo))
                if rejected[l]:
                    factor = min(1.0, factor)
                HABS[l] *= factor
                accepted[l] = True
                rejected[l] = False
                NSTEP[l] += 1
            else:
                HABS[l] *= max(0.2, 0.9 * en ** (-1.0 / expo))
                rejected[l] = True
                NREJ[l] += 1
        # the dense output of the accepted steps (_dense_prepare's)
        if method == DOPRI5:
            for mm in range(4):
                for i in range(NX):
                    for l in range(L):
                        SUM[l] = 0.0
                    for j in range(7):
                        c = _P_DP[j, mm]
                        for l in range(L):
                            SUM[l] += K[j, i, l] * c
                    for l in range(L):
                        Q[mm, i, l] = H[l] * SUM[l]
        else:
            for i in range(NX):
                for l in range(L):
                    Q[0, i, l] = H[l] * K[0, i, l]
                    Q[1, i, l] = 3.0 * (XN[i, l] - X[i, l]) - H[l] * (
                        2.0 * K[0, i, l] + K[3, i, l])
                    Q[2, i, l] = 2.0 * (X[i, l] - XN[i, l]) + H[l] * (
                        K[0, i, l] + K[3, i, l])
                    Q[3, i, l] = 0.0
        # the output times inside the accepted steps, LANES at a time: a
        # slot of a pass is one (lane, time), so a lane with many times in
        # its step fills several slots and a pass is full but for the last
        # (one time per lane per pass left three slots in four empty)
        nextl = 0
        for l in range(L):
            LO[l] = 0.0
            HI[l] = -1.0
            CUR[l] = IR[l]
        while True:
            n = 0
            while nextl < L and n < L:
                l = nextl
                if (accepted[l] and HI[l] < 0.0 and CUR[l] < nT
                        and Tgrid[CUR[l]] <= TN[l]):
                    SL[n] = l
                    TD[n] = Tgrid[CUR[l]]
                    TH[n] = (TD[n] - T[l]) / H[l]
                    CUR[l] += 1
                    n += 1
                else:
                    nextl += 1
            if n == 0:
                break
            passes += 1
            for k in range(n, L):       # the spare slots repeat the last
                SL[k] = SL[n - 1]
                TD[k] = TD[n - 1]
                TH[k] = TH[n - 1]
            for k in range(L):
                l = SL[k]
                th = TH[k]
                for i in range(NX):
                    XD[i, k] = X[i, l] + th * (Q[0, i, l] + th * (
                        Q[1, i, l] + th * (Q[2, i, l] + th * Q[3, i, l])))
                for j in range(NVARY):
                    PS[VARY[j], k] = P[VARY[j], l]
            if store:
                _eval_lanes(TD, XD, PS, PU, YO, W, GO)
            else:
                _eval_recorded_lanes(TD, XD, PS, PU, YO, W, GO)
            if nind > 0:
                _margins(GO, SL, n, MODE, BAND, HYST, nind, MG)
            # in time order per lane: a lane whose switch has switched by a
            # time stops there (its later slots are dropped)
            for k in range(n):
                l = SL[k]
                IK[k] = -1
                if HI[l] >= 0.0:
                    continue
                if nind > 0 and MG[k] < 0.0:
                    HI[l] = TH[k]
                    continue
                IK[k] = IR[l]
                if store and l < used:
                    r = a + l
                    for i in range(NX):
                        XS[r, IR[l], i] = XD[i, k]
                    for i in range(no):
                        YS[r, IR[l], i] = YO[i, k]
                LO[l] = TH[k]
                IR[l] += 1
            _metric_add_slots(ACC, SL, IK, TD, YO, n, mi, mf)
        # each accepted lane: its switches, then on to the new point
        if nind > 0:
            _margins(G, LANE, L, MODE, BAND, HYST, nind, MG)
        for l in range(L):
            if not accepted[l]:
                continue
            if nind > 0 and HI[l] < 0.0 and MG[l] < 0.0:
                HI[l] = 1.0
            if HI[l] >= 0.0:
                # a switch has switched: located and decided by the
                # scalar integrator's functions, on this lane's copy
                for i in range(NX):
                    x[i] = X[i, l]
                    for mm in range(4):
                        q[mm, i] = Q[mm, i, l]
                _point_switches(SW, MODE, SIG, SLIDE, BAND, GS, RD, l,
                                sw_size)
                COUNT[0] = NEV[l]
                COUNT[1] = REP[l]
                OUT[1] = LAST[l]
                stays = lane_event(model, LO[l], HI[l], T[l], H[l], TN[l],
                                   x.ctypes.data, q.ctypes.data,
                                   _at(PK, l * pk_size),
                                   SW.ctypes.data, HYST[l], EXC[l],
                                   COUNT.ctypes.data, _at(OUT, 8),
                                   OUT.ctypes.data, k0.ctypes.data)
                NEV[l] = COUNT[0]
                REP[l] = COUNT[1]
                LAST[l] = OUT[1]
                t = OUT[0]
                if not stays:
                    live[l] = False
                    again[l] = True
                    continue
                pk = PK[l]
                T[l] = t
                for i in range(NX):
                    X[i, l] = x[i]
                    K[0, i, l] = k0[i]
                for j in range(slot_idx.shape[0]):
                    P[slot_idx[j], l] = pk[slot_idx[j]]
            else:
                for k in range(nind):
                    if BAND[l, k] > 0.0 and MODE[l, k] * G[k, l] > BAND[l, k]:
                        BAND[l, k] = 0.0
                T[l] = TN[l]
                for i in range(NX):
                    X[i, l] = XN[i, l]
                    K[0, i, l] = K[ns - 1, i, l]
            for i in range(NX):
                if not np.isfinite(X[i, l]):
                    live[l] = False
                    again[l] = True
            if live[l] and not T[l] < tend:
                live[l] = False
    # the finished lanes' figures; the others run again, one by one
    row_x = NX * 8
    row_p = NP * 8
    row_t = nT * NX * 8
    row_y = nT * NO * 8
    nfig = M.shape[1]
    for l in range(used):
        r = a + l
        INFO[r, 6] = iterations
        INFO[r, 7] = passes
        if again[l]:
            run_row(model, method, Tgrid.ctypes.data, nT, _at(X0, r * row_x),
                    _at(PP, r * row_p), NP, rtol, atol, max_step, store,
                    _at(XS, r * row_t if store else 0),
                    _at(YS, r * row_y if store else 0), NO, mi.ctypes.data,
                    mf.ctypes.data, nacc, nfig, _at(M, r * nfig * 8),
                    _at(OK, r), _at(INFO, r * 64))
            INFO[r, 5] = 1
            continue
        OK[r] = True
        _metric_finish(ACC[l], Tgrid, mi, M[r], True)
        INFO[r, 0] = 0
        INFO[r, 1] = NSTEP[l]
        INFO[r, 2] = NREJ[l]
        INFO[r, 3] = NEV[l]
        INFO[r, 4] = IR[l]
        INFO[r, 5] = 0
