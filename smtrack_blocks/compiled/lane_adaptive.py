"""Adaptive batches with the runs as SIMD lanes: per-lane steps, masks.

The engine's default methods (:mod:`.adaptive`: Dormand-Prince 5(4) or
Bogacki-Shampine 3(2), switches locked between located crossings) give
every run its own steps, so the lanes of a group cannot share a time as
the fixed-step lanes do (:mod:`.lane_batch`).  Each lane keeps its own
time, step and switch modes instead, and each iteration of a group tries
one step in every lane that is still running:

* the stages are one lane loop each (:mod:`.lane_fuse`, every lane at its
  own time; the target's sines are per lane again), and so are the error
  norm and the dense-output coefficients;
* each lane accepts or rejects its own step and picks its next one, with
  the scalar integrator's rules, operation for operation;
* the output times inside the accepted steps are sampled in passes of
  ``LANES`` slots, a slot being one output time of one lane (one lane loop
  per pass); then each lane checks its switches and feeds its metrics at
  its times, in order;
* a lane whose switch has switched locates the instant and decides it
  with the scalar integrator's own functions (:mod:`.sliding`), on its own
  copy of the state: events are rare next to steps (Fig. 3: 513 events in
  11,524 steps), so they need not be vectorised.

Why per-lane masks, not one common step per group (lockstep): the common
step is the smallest any lane asks for, and every lane's switching
instant cuts it for all.  ``benchmarks/lockstep_lanes.py`` builds that
group over this module (``group=``) and measures it: on Fig. 3 and Fig. 7
it tries four (32 lanes) to five (64 lanes) times the steps per run, and
the masks made 1.5-2.0x its converged runs per second.

What the lanes leave to the scalar integrator: a lane that starts to
slide (its switch takes an equivalent value, :mod:`.sliding`) or ends
other than finished (non-finite state, step underflow, Zeno, singular
sliding) is run again from its start by the scalar ``_integrate``, after
its group, so its row is exactly the one-run-per-thread row; in the
group it is masked from then on.

The arithmetic per lane is the scalar integrator's, operation for
operation, and the evaluations call the scalar kernels' transcendental
functions (:mod:`.kernel_math`), so the rows equal the one-run-per-thread
rows bit for bit.  They would not otherwise: an adaptive step is a
continuous function of the state, so a rounding-size change moves every
later step; with libm in the scalar kernels the rows differed by what one
ulp of initial state moves them (Fig. 3: 3.6e-6 relative).
"""

from __future__ import annotations

from . import adaptive, metrics_kernel, sliding
from .codegen import evaluation_plans
from .lane_fuse import fused_evaluations
from .lanes import LaneUnsupported

__all__ = ["adaptive_lane_module", "AdaptiveLanes", "LIBRARY_FUNCTIONS"]

# what the lane module calls in the scalar library (:func:`.cache.load_library`)
LIBRARY_FUNCTIONS = ("_integrate", "_tableau", "_workspace", "_start_modes",
                     "_rhs", "_sample", "_initial_step", "_locate", "_apply")

# What the lanes do at an output pass's slots, on the group's 2-D arrays
# by index: sliding's _margin (column k of G the switches' signals of
# lane SL[k]) and metrics_kernel's _metric_add (row SL[k] of A the lane's
# accumulator, column k of YO its outputs), with the same arithmetic.
# Without sliding (a lane that slides leaves the lanes) the relay's ripple
# is zero and the margin is that of locked switches.  Row views of the
# group's arrays, as the library's functions take them, cost an atomic
# reference count each (at ~10 views per output time that was 45 % of a
# group's time, Fig. 3), and so does every array passed to a function
# numba inlines (inline="always"), once per call.  So the lanes make one
# call per pass, not per slot, which LLVM inlines (forceinline): about
# 1.16x the per-slot calls on Fig. 3, where numba's inlining of the same
# calls gave about 1.11x (A/B runs in one process, /tmp diagnostics).
# tests/compiled/test_lane_adaptive.py checks both against the originals.
_SLOT = '''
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
'''

# the two evaluations, compiled once each (one call site each in the
# group), over flat views of the lane arrays (see lane_fuse.fused_evaluations)
_EVALUATIONS = '''
@njit(cache=True, error_model="numpy")
def _eval_dx_lanes(T, X, P, PU, DX, G):
    _F_dx(T, X.reshape(X.size), P.reshape(P.size), PU, DX.reshape(DX.size),
          G.reshape(G.size))


@njit(cache=True, error_model="numpy")
def _eval_lanes(T, X, P, PU, YO, DX, G):
    _F_all(T, X.reshape(X.size), P.reshape(P.size), PU, YO.reshape(YO.size),
           DX.reshape(DX.size), G.reshape(G.size))


# an output pass of a batch that keeps no trajectories: only the outputs
# the metrics read (lane_fuse.fused_evaluations' _F_rec)
@njit(cache=True, error_model="numpy")
def _eval_recorded_lanes(T, X, P, PU, YO, DX, G):
    _F_rec(T, X.reshape(X.size), P.reshape(P.size), PU, YO.reshape(YO.size),
           DX.reshape(DX.size), G.reshape(G.size))
'''

_GROUP = '''
@njit(types.void(types.int64, MODEL, a1, a2, a2, types.UniTuple(f8, NP),
                 types.int64, types.int64, f8, f8, f8, types.boolean, a3, a3,
                 i1, a1, types.int64, a2, b1, i2),
      cache=True, nogil=True, error_model="numpy")
def _adaptive_group(method, model, Tgrid, X0, PP, PU, a, used, rtol, atol,
                    max_step, store, XS, YS, mi, mf, nacc, M, OK, INFO):
    L = LANES
    C, A, Bw, E, ns, expo, order = _tableau(method)
    rows = model[3]
    slot_idx = model[5]
    dims = model[6]
    nind = rows.shape[0]
    ni = max(nind, 1)
    nT = Tgrid.shape[0]
    tend = Tgrid[nT - 1]
    no = dims[2]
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
    # one lane at a time: the library's scratch and a lane's own copies
    ws = _workspace(dims, NX, ni)
    EV = np.zeros((1, 3))
    x = np.zeros(NX)
    xd = np.zeros(NX)
    xs = np.zeros(NX)
    sc = np.zeros(NX)
    err = np.zeros(NX)
    k0 = np.zeros(NX)
    k1 = np.zeros(NX)
    q = np.zeros((4, NX))
    yo = np.zeros(no)
    ro = np.zeros(no)
    yb = np.zeros(no)
    zero = np.int64(0)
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
        st = (MODE[l], SIG[l], SLIDE[l], BAND[l], GS[l], RD[l])
        t = Tgrid[0]
        _metric_start(acc)
        xscale = 1.0
        for i in range(NX):
            xscale = max(xscale, abs(x[i]))
        HYST[l] = 1e-9 * xscale
        EXC[l] = SLIDE_EXCURSION * (atol + rtol * xscale)
        nslide = np.int64(0)
        nev = np.int64(0)
        if nind > 0:
            nslide, nev = _start_modes(model, t, x, pk, st, ws, EV)
        ok = _rhs(model, t, x, pk, st, ws, nslide, k0)
        _sample(model, t, x, pk, st, ws, nslide, yo, ro, yb)
        if nslide > 0 or not ok:
            again[l] = True
            continue
        _metric_add(acc, zero, t, yo, ro, SLIDE[l], mi, mf)
        ACC[l] = acc
        if store and l < used:
            for i in range(NX):
                XS[r, 0, i] = x[i]
            for i in range(no):
                YS[r, 0, i] = yo[i]
        HABS[l] = _initial_step(model, t, x, k0, pk, st, ws, nslide, rtol,
                                atol, max_step, tend, order, sc, xs, err, k1)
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
                st = (MODE[l], SIG[l], SLIDE[l], BAND[l], GS[l], RD[l])
                pk = PK[l]
                for i in range(NX):
                    x[i] = X[i, l]
                    for mm in range(4):
                        q[mm, i] = Q[mm, i, l]
                th = _locate(model, LO[l], HI[l], T[l], H[l], x, q, xd, pk,
                             st, ws, zero, HYST[l])
                t = T[l] + th * H[l] if th < 1.0 else TN[l]
                _dense(x, q, th, xd)
                x[:] = xd
                nslide, nev, ok = _apply(model, t, x, pk, st, ws, zero, EV,
                                         NEV[l], HYST[l], EXC[l])
                NEV[l] = nev
                if t - LAST[l] <= 1e-9 * max(1.0, abs(t)):
                    REP[l] += 1
                    if REP[l] > 50:
                        ok = False
                else:
                    REP[l] = 0
                LAST[l] = t
                if ok:
                    ok = _rhs(model, t, x, pk, st, ws, nslide, k0)
                if nslide > 0 or not ok:
                    live[l] = False
                    again[l] = True
                    continue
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
    none2 = np.zeros((0, 1))
    noneb = np.zeros((0, 1), dtype=np.bool_)
    for l in range(used):
        r = a + l
        INFO[r, 6] = iterations
        INFO[r, 7] = passes
        if again[l]:
            acc = np.zeros(nacc)
            _metric_start(acc)
            status = _integrate(method, model, Tgrid, X0[r], PP[r], rtol,
                                atol, max_step, store, XS[r], YS[r], none2,
                                noneb, none2, True, acc, mi, mf, EV, INFO[r])
            OK[r] = status == 0
            _metric_finish(acc, Tgrid, mi, M[r], status == 0)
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


'''


def adaptive_lane_module(compiled, uniform, library, group=None
                         ) -> tuple[str, dict]:
    """Source and functions of the adaptive lane module of a diagram.

    Parameters
    ----------
    compiled : CompiledSystem
        The diagram.
    uniform : sequence of bool
        Per packed parameter entry: equal in every run (as for
        :func:`.lane_batch.lane_module`).  The switches' mode slots are
        per lane whatever it says: each lane locks its own switches.
    library : module
        The adaptive library (:func:`.cache.load_library`), whose file name
        goes into the text (a new library is a new module) and whose
        functions the module calls (``LIBRARY_FUNCTIONS``).
    group : str, optional
        Text of another ``_adaptive_group`` of the same signature, and of
        what it calls beyond the module (default: per-lane steps with
        masks).  ``benchmarks/lockstep_lanes.py`` passes its lockstep group
        (one common step per group) to measure it against the masks.

    Returns
    -------
    source : str
    functions : dict
        Name in the source -> function to inject.

    Raises
    ------
    LaneUnsupported
        For a diagram the lanes do not cover (see :mod:`.lane_batch`), or
        one whose evaluation cannot be fused (:mod:`.lane_fuse`): the
        adaptive lanes have no per-block fallback.
    """
    from pathlib import Path

    from .lane_batch import LANES, _metric_description, _metric_rows

    graph = compiled.graph
    if graph.dt:
        raise LaneUnsupported("a discrete-time diagram")
    if graph.ninputs:
        raise LaneUnsupported("a diagram with external inputs")
    if not compiled.nparams:
        raise LaneUnsupported("a diagram without parameters")
    uniform = [bool(flag) for flag in uniform]
    if len(uniform) != compiled.nparams:
        raise ValueError(f"uniform has {len(uniform)} entries; the diagram "
                         f"packs {compiled.nparams} parameters")
    switches = compiled.switches
    for j in switches.slot_idx:
        uniform[int(j)] = False
    uniform = tuple(uniform)
    dx_plan, full_plan, _ = evaluation_plans(graph, switches)
    recorded = _metric_rows(_metric_description(compiled))
    functions = fused_evaluations(graph, dx_plan, full_plan, compiled._slices,
                                  uniform,
                                  signal_rows=[int(r) for r in switches.rows],
                                  flat=True, recorded_rows=recorded)
    for name in LIBRARY_FUNCTIONS:
        functions[name] = getattr(library, name)
    nY = sum(leaf.noutputs for leaf in graph.leaves)
    nU = sum(leaf.ninputs for leaf in graph.leaves)
    nparams = compiled.nparams
    library_key = Path(library.__file__).stem
    header = adaptive._HEADER.replace(
        "smtrack_blocks.compiled.adaptive",
        f"smtrack_blocks.compiled.lane_adaptive for {graph.system.name!r}, "
        f"over library {library_key}")
    lines = [
        header,
        f"LANES = {LANES}",
        f"NX = {graph.nstates}",
        f"NY = {max(nY, 1)}",
        f"NU = {max(nU, 1)}",
        f"NO = {max(graph.noutputs, 1)}",
        f"NP = {nparams}",
        # which parameters every run shares: part of the cache key
        f"UNIFORM = {uniform!r}",
        # the per-lane ones, gathered into an output pass's slots
        f"VARY = np.array({[i for i, flag in enumerate(uniform) if not flag]!r}"
        f", dtype=np.int64)",
        f"NVARY = {uniform.count(False)}",
        "",
        "",
        '@njit(cache=True, error_model="numpy")',
        "def _uniform_tuple(p):",
        f"    return ({''.join(f'p[{i}], ' for i in range(nparams))})",
        "",
        sliding._CONSTANTS,
    ]
    source = "\n".join([*lines, metrics_kernel.SOURCE, adaptive._TABLEAUS,
                        _SLOT, _EVALUATIONS, group or _GROUP])
    return source, functions


class AdaptiveLanes:
    """The adaptive lane batch of one lane module: ``adaptive_batch``'s
    signature, one group of ``LANES`` runs per task, on as many threads as
    numba's (``numba.get_num_threads()``).

    The groups are spread by a :class:`concurrent.futures.ThreadPoolExecutor`
    over ``_adaptive_group``, which releases the GIL, rather than by a numba
    ``prange``: the parallel loop cost ~20 s more to compile here (53 s
    against ~30 s for the Fig. 3 module), for a loop whose every iteration
    runs for a second.  A free thread takes the next group, which also
    balances groups of unequal length.

    A diagram whose every lane leaves the lanes (the kinematic loop of law
    (7) slides from its first seconds, and a sliding lane runs again one
    run per thread) would pay for each run twice.  So the first groups, one
    per thread, run alone; if none of their lanes stayed, the other runs go
    to the one-run-per-thread kernel (``scalar``) straight away.  The rows
    are the same either way, bit for bit.

    ``INFO`` gets ``adaptive_batch``'s counters per run (status, accepted
    and rejected steps, events, output times reached) and three more:
    ``[:, 5]`` 1 for a run that left the lanes or never entered them and
    ran one run per thread, ``[:, 6]`` and ``[:, 7]`` its group's
    iterations and output passes (0 for a run that never entered them).

    Parameters
    ----------
    module : module
        The loaded lane module (:func:`adaptive_lane_module`'s source).
    scalar : callable, optional
        Returns the one-run-per-thread kernel (``adaptive_batch``), called
        the first time it is needed; without it every group runs in lanes.
    """

    def __init__(self, module, scalar=None):
        self.module = module
        self.group = module._adaptive_group
        self.scalar = scalar

    @property
    def stats(self):
        """The group kernel's compile statistics (numba's)."""
        return self.group.stats

    def __call__(self, method, model, Tgrid, X0, PP, rtol, atol, max_step,
                 store, XS, YS, mi, mf, nacc, M, OK, INFO):
        from concurrent.futures import ThreadPoolExecutor

        import numba

        lanes = self.module.LANES
        runs = X0.shape[0]
        shared = self.module._uniform_tuple(PP[0])
        starts = range(0, runs, lanes)
        workers = min(numba.get_num_threads(), len(starts))

        def group(a):
            self.group(method, model, Tgrid, X0, PP, shared, a,
                       min(lanes, runs - a), rtol, atol, max_step, store, XS,
                       YS, mi, mf, nacc, M, OK, INFO)

        def groups(starts):
            if workers <= 1:
                for a in starts:
                    group(a)
                return
            with ThreadPoolExecutor(max_workers=workers) as pool:
                for done in [pool.submit(group, a) for a in starts]:
                    done.result()

        if self.scalar is None or len(starts) <= workers:
            groups(starts)
            return
        groups(starts[:workers])
        rest = workers * lanes
        if not (INFO[:rest, 5] == 1).all():
            groups(starts[workers:])
            return
        # no lane of the first groups stayed: the others run one run per
        # thread from the start (rows are sliced along their first axis,
        # so the slices stay C-contiguous)
        self.scalar()(method, model, Tgrid, X0[rest:], PP[rest:], rtol, atol,
                      max_step, store, XS[rest:], YS[rest:], mi, mf, nacc,
                      M[rest:], OK[rest:], INFO[rest:])
        INFO[rest:, 5] = 1
        INFO[rest:, 6:8] = 0
