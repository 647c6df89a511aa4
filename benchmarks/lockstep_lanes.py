"""Adaptive lanes: one common step per group (lockstep) against per-lane
steps with masks, measured (issue 13).

The engine's adaptive lanes (:mod:`smtrack_blocks.compiled.lane_adaptive`)
give each lane its own time and step.  The other design issue 13 names,
lockstep, is built here as a group kernel of the same signature, joined to
the same lane module (``adaptive_lane_module(..., group=LOCKSTEP)``):

* all the lanes of a group share one time and one step, so the stages are
  evaluated at that one time and what every lane shares (the target's and
  the disturbance's sines) is computed once per stage
  (``fused_evaluations(..., lane_time=False)``);
* the step is accepted or rejected for all lanes by the worst lane's error
  norm, and the next one chosen from it (scipy's RK45 rules applied to the
  group as one system);
* output times are sampled as in the masked kernel;
* a lane whose switch has switched locates the instant with the scalar
  integrator's functions, as there, and the group *cuts* the common step
  at the earliest instant of any lane: the lanes switching there switch,
  the others restart from their dense output at that instant (one more
  evaluation, all lanes at once).  Output samples a lane already took
  beyond the cut are kept (that lane had no event before them);
* a lane that starts to slide or fails runs again one run per thread, as
  in the masked kernel.

Lockstep rows are not those of single runs (each lane takes the group's
steps and restarts at the others' switching instants), so each design's
largest figure error against a converged reference (rtol 1e-10, atol
1e-12, on ``--reference-runs`` rows spread over the batch) is printed
beside its rate, with the rows within the figures' 2 % tolerance:
converged runs per second.  In one run, interleaved medians, on the Fig. 3
and Fig. 7 loops and the Fig. 3 loop with a user's ``ct.nlsys`` plant
(the loops of ``lane_speed.py``), ``--runs`` runs over the mass at the
default accuracy (adaptive RK45, rtol 1e-7, 60 s), error estimates off.

    python benchmarks/lockstep_lanes.py --runs 256 --repeats 3
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np

import smtrack_blocks as sb
from smtrack_blocks.compiled import batch, engine
from smtrack_blocks.compiled.adaptive import METHODS as ADAPTIVE_METHODS
from smtrack_blocks.compiled.cache import (load_kernel, load_library,
                                           quiet_first_class)
from smtrack_blocks.compiled.codegen import evaluation_plans
from smtrack_blocks.compiled.lane_adaptive import (AdaptiveLanes,
                                                   adaptive_lane_module)
from smtrack_blocks.compiled.lane_fuse import fused_evaluations

sys.path.insert(0, str(Path(__file__).resolve().parent))

# the stages' evaluation at the group's one time (fused with a scalar t)
_EVALUATION = '''
@njit(cache=True, error_model="numpy")
def _eval_dx_shared(t, X, P, PU, DX, G):
    _F_dx_shared(t, X.reshape(X.size), P.reshape(P.size), PU,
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
    X = np.zeros((NX, L))
    XN = np.zeros((NX, L))
    XST = np.zeros((NX, L))
    XD = np.zeros((NX, L))
    W = np.zeros((NX, L))
    KT = np.zeros((NX, L))
    K = np.zeros((7, NX, L))
    Q = np.zeros((4, NX, L))
    P = np.zeros((NP, L))
    YO = np.zeros((NO, L))
    G = np.zeros((ni, L))
    GO = np.zeros((ni, L))
    GT = np.zeros((ni, L))
    TD = np.zeros(L)
    TH = np.zeros(L)
    HABS = np.zeros(L)
    EN = np.zeros(L)
    SUM = np.zeros(L)
    LO = np.zeros(L)
    HI = np.zeros(L)
    THEV = np.zeros(L)
    HYST = np.zeros(L)
    EXC = np.zeros(L)
    LAST = np.full(L, -np.inf)
    IR = np.zeros(L, dtype=np.int64)
    NEV = np.zeros(L, dtype=np.int64)
    REP = np.zeros(L, dtype=np.int64)
    live = np.zeros(L, dtype=np.bool_)
    again = np.zeros(L, dtype=np.bool_)
    cut = np.zeros(L, dtype=np.bool_)
    SL = np.zeros(L, dtype=np.int64)
    CUR = np.zeros(L, dtype=np.int64)
    IK = np.zeros(L, dtype=np.int64)
    MG = np.zeros(L)
    LANE = np.arange(L)
    PS = np.zeros((NP, L))
    PK = np.zeros((L, NP))
    MODE = np.ones((L, ni))
    SIG = np.zeros((L, ni))
    SLIDE = np.zeros((L, ni), dtype=np.bool_)
    BAND = np.zeros((L, ni))
    GS = np.zeros((L, ni))
    RD = np.zeros((L, ni), dtype=np.int64)
    ACC = np.zeros((L, nacc))
    acc = np.zeros(nacc)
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
    nsteps = 0
    nrej = 0
    t = Tgrid[0]
    # start: the scalar integrator's, lane by lane
    for l in range(L):
        r = a + min(l, used - 1)     # spare lanes repeat the last run
        pk = PK[l]
        for i in range(NP):
            pk[i] = PP[r, i]
        for i in range(NX):
            x[i] = X0[r, i]
        st = (MODE[l], SIG[l], SLIDE[l], BAND[l], GS[l], RD[l])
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
        IR[l] = 1
        NEV[l] = nev
        for i in range(NP):
            P[i, l] = pk[i]
        for i in range(NX):
            X[i, l] = x[i]
            K[0, i, l] = k0[i]
        live[l] = t < tend
    # the group's first step: the smallest any lane would take
    habs = np.inf
    for l in range(L):
        if live[l]:
            habs = min(habs, HABS[l])
    rejected = False
    min_step = 0.0
    while True:
        running = 0
        for l in range(L):
            if live[l]:
                running += 1
        if running == 0:
            break
        iterations += 1
        if not rejected:
            min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
            if habs > max_step:
                habs = max_step
            elif habs < min_step:
                habs = min_step
        if habs < min_step:
            for l in range(L):
                if live[l]:
                    live[l] = False
                    again[l] = True
            break
        tn = t + habs
        if tn - tend > 0:
            tn = tend
        h = tn - t
        habs = abs(h)
        # the stages at the group's one time, the last the new point (FSAL)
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
                        XST[i, l] = X[i, l] + SUM[l] * h
                else:
                    for l in range(L):
                        XN[i, l] = X[i, l] + h * SUM[l]
                        XST[i, l] = XN[i, l]
            ts = t + C[s] * h if s < ns - 1 else tn
            _eval_dx_shared(ts, XST, P, PU, K[s], G)
        # the worst lane's error decides for all
        for l in range(L):
            EN[l] = 0.0
        for i in range(NX):
            for l in range(L):
                scl = atol + max(abs(X[i, l]), abs(XN[i, l])) * rtol
                e = 0.0
                for j in range(ns):
                    e += K[j, i, l] * E[j]
                v = e * h / scl
                EN[l] += v * v
        en = 0.0
        for l in range(L):
            if not live[l]:
                continue
            el = np.sqrt(EN[l] / max(NX, 1))
            if el != el:
                live[l] = False
                again[l] = True
            else:
                en = max(en, el)
        if en < 1.0:
            if en == 0.0:
                factor = 10.0
            else:
                factor = min(10.0, 0.9 * en ** (-1.0 / expo))
            if rejected:
                factor = min(1.0, factor)
            habs *= factor
            rejected = False
            nsteps += 1
        else:
            habs *= max(0.2, 0.9 * en ** (-1.0 / expo))
            rejected = True
            nrej += 1
            continue
        # the dense output of the step (_dense_prepare's, for all lanes)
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
                        Q[mm, i, l] = h * SUM[l]
        else:
            for i in range(NX):
                for l in range(L):
                    Q[0, i, l] = h * K[0, i, l]
                    Q[1, i, l] = 3.0 * (XN[i, l] - X[i, l]) - h * (
                        2.0 * K[0, i, l] + K[3, i, l])
                    Q[2, i, l] = 2.0 * (X[i, l] - XN[i, l]) + h * (
                        K[0, i, l] + K[3, i, l])
                    Q[3, i, l] = 0.0
        # the output times inside the step, LANES slots at a time
        nextl = 0
        for l in range(L):
            LO[l] = 0.0
            HI[l] = -1.0
            CUR[l] = IR[l]
        while True:
            n = 0
            while nextl < L and n < L:
                l = nextl
                if (live[l] and HI[l] < 0.0 and CUR[l] < nT
                        and Tgrid[CUR[l]] <= tn):
                    SL[n] = l
                    TD[n] = Tgrid[CUR[l]]
                    TH[n] = (TD[n] - t) / h
                    CUR[l] += 1
                    n += 1
                else:
                    nextl += 1
            if n == 0:
                break
            passes += 1
            for k in range(n, L):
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
        # each lane's switching instant, located; the earliest cuts the step
        thmin = 2.0
        if nind > 0:
            _margins(G, LANE, L, MODE, BAND, HYST, nind, MG)
        for l in range(L):
            THEV[l] = 2.0
            if not live[l]:
                continue
            if nind > 0 and HI[l] < 0.0 and MG[l] < 0.0:
                HI[l] = 1.0
            if HI[l] >= 0.0:
                st = (MODE[l], SIG[l], SLIDE[l], BAND[l], GS[l], RD[l])
                for i in range(NX):
                    x[i] = X[i, l]
                    for mm in range(4):
                        q[mm, i] = Q[mm, i, l]
                THEV[l] = _locate(model, LO[l], HI[l], t, h, x, q, xd, PK[l],
                                  st, ws, zero, HYST[l])
                thmin = min(thmin, THEV[l])
        if thmin > 1.0:
            # no switch: every lane on to the new point
            for l in range(L):
                if not live[l]:
                    continue
                for k in range(nind):
                    if BAND[l, k] > 0.0 and MODE[l, k] * G[k, l] > BAND[l, k]:
                        BAND[l, k] = 0.0
                for i in range(NX):
                    X[i, l] = XN[i, l]
                    K[0, i, l] = K[ns - 1, i, l]
            t = tn
        else:
            t_ev = t + thmin * h if thmin < 1.0 else tn
            ncut = 0
            for l in range(L):
                cut[l] = False
                if not live[l]:
                    continue
                if THEV[l] <= thmin:
                    # switches here, as the scalar integrator does
                    st = (MODE[l], SIG[l], SLIDE[l], BAND[l], GS[l], RD[l])
                    pk = PK[l]
                    for i in range(NX):
                        x[i] = X[i, l]
                        for mm in range(4):
                            q[mm, i] = Q[mm, i, l]
                    _dense(x, q, thmin, xd)
                    x[:] = xd
                    nslide, nev, ok = _apply(model, t_ev, x, pk, st, ws, zero,
                                             EV, NEV[l], HYST[l], EXC[l])
                    NEV[l] = nev
                    if t_ev - LAST[l] <= 1e-9 * max(1.0, abs(t_ev)):
                        REP[l] += 1
                        if REP[l] > 50:
                            ok = False
                    else:
                        REP[l] = 0
                    LAST[l] = t_ev
                    if ok:
                        ok = _rhs(model, t_ev, x, pk, st, ws, nslide, k0)
                    if nslide > 0 or not ok:
                        live[l] = False
                        again[l] = True
                        continue
                    for i in range(NX):
                        X[i, l] = x[i]
                        K[0, i, l] = k0[i]
                    for j in range(slot_idx.shape[0]):
                        P[slot_idx[j], l] = pk[slot_idx[j]]
                elif thmin < 1.0:
                    # no switch of its own yet: restarts at the cut
                    cut[l] = True
                    ncut += 1
                    for i in range(NX):
                        X[i, l] = X[i, l] + thmin * (Q[0, i, l] + thmin * (
                            Q[1, i, l] + thmin * (Q[2, i, l] + thmin
                                                  * Q[3, i, l])))
                else:
                    # the step ends at its own end: the lane's as above
                    for k in range(nind):
                        if BAND[l, k] > 0.0 and \\
                                MODE[l, k] * G[k, l] > BAND[l, k]:
                            BAND[l, k] = 0.0
                    for i in range(NX):
                        X[i, l] = XN[i, l]
                        K[0, i, l] = K[ns - 1, i, l]
            if ncut > 0:
                _eval_dx_shared(t_ev, X, P, PU, KT, GT)
                for l in range(L):
                    if cut[l]:
                        for i in range(NX):
                            K[0, i, l] = KT[i, l]
            t = t_ev
        for l in range(L):
            if not live[l]:
                continue
            for i in range(NX):
                if not np.isfinite(X[i, l]):
                    live[l] = False
                    again[l] = True
            if live[l] and not t < tend:
                live[l] = False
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
        INFO[r, 1] = nsteps
        INFO[r, 2] = nrej
        INFO[r, 3] = NEV[l]
        INFO[r, 4] = IR[l]
        INFO[r, 5] = 0


'''

LOCKSTEP = _EVALUATION + _GROUP


def lockstep_kernel(compiled, uniform):
    """The lockstep group over ``compiled``'s adaptive lane module, as an
    :class:`AdaptiveLanes` batch (every group in lanes), and its compile
    seconds (first use in this cache)."""
    with quiet_first_class():
        library = load_library()
        source, functions = adaptive_lane_module(compiled, uniform, library,
                                                 group=LOCKSTEP)
        # the stages' evaluation at one time for all lanes (with the
        # switches' mode slots per lane, as the module's own)
        uniform = list(uniform)
        for j in compiled.switches.slot_idx:
            uniform[int(j)] = False
        dx_plan, full_plan, _ = evaluation_plans(compiled.graph,
                                                 compiled.switches)
        shared = fused_evaluations(
            compiled.graph, dx_plan, full_plan, compiled._slices,
            tuple(uniform),
            signal_rows=[int(r) for r in compiled.switches.rows], flat=True,
            lane_time=False)
        functions["_F_dx_shared"] = shared["_F_dx"]
        start = time.perf_counter()
        module, _ = load_kernel(source, functions)
        seconds = time.perf_counter() - start
    return AdaptiveLanes(module), seconds


class Batch:
    """One diagram's batch at the default accuracy, run by any kernel of
    ``adaptive_batch``'s signature; keeps the last run's rows and
    counters."""

    def __init__(self, system, rows, x0, horizon=60.0, window=20.0):
        self.compiled = engine.compiled_for(system)
        method, rtol, atol = sb.numerics.default_settings("compiled", None,
                                                          None, None)
        self.kind = engine.resolve_method(method)
        self.rtol, self.atol, self.max_step = engine._tolerances(rtol, atol,
                                                                 None)
        self.rows = rows
        self.PP = batch._pack_rows(self.compiled, rows)
        self.X0 = np.tile(np.asarray(x0, dtype=float), (len(rows), 1))
        self.T = self.compiled.time_points(horizon, self.kind, None)
        self.x0 = x0
        self.window = window
        self.mi, self.mf = self.compiled._metric_spec(self.T, window, 0.1,
                                                      1e-2)
        self.uniform = batch._shared_entries(self.PP)

    def __call__(self, kernel):
        R = len(self.rows)
        M = np.full((R, 10), np.nan)
        OK = np.zeros(R, dtype=np.bool_)
        INFO = np.zeros((R, 8), dtype=np.int64)
        with quiet_first_class():
            kernel(ADAPTIVE_METHODS[self.kind], self.compiled.model, self.T,
                   self.X0, self.PP, self.rtol, self.atol, self.max_step,
                   False, np.zeros((R, 0, 0)), np.zeros((R, 0, 0)), self.mi,
                   self.mf, engine._nacc(self.mi), M, OK, INFO)
        return M[:, :len(sb.metrics.FIGURE_NAMES)], OK, INFO

    def errors(self, M, picks):
        """Largest relative figure error of rows ``picks`` of ``M`` against
        converged runs (a gap within a figure's resolution counts as 0)."""
        from engine_speed import worst_error

        names = sb.metrics.FIGURE_NAMES
        out = []
        for i in picks:
            ref = sb.metrics.summary(self.compiled.run(
                self.T, self.x0, self.rows[i], rtol=1e-10, atol=1e-12),
                window=self.window, warn=False)
            out.append(worst_error(dict(zip(names, M[i])), ref))
        return np.array(out)


def _rate(runs, func):
    start = time.perf_counter()
    func()
    return runs / (time.perf_counter() - start)


def compare(name, system, rows, x0, repeats, reference_runs):
    """Lockstep, masks and one run per thread on one loop, interleaved."""
    runs = len(rows)
    job = Batch(system, rows, x0)
    lock, compile_seconds = lockstep_kernel(job.compiled, job.uniform)
    kernels = {
        "lockstep lanes": lock,
        # the engine's lanes, every group in them (no sliding shortcut:
        # these loops keep their lanes)
        "per-lane steps, masks": job.compiled.lane_batch(job.kind,
                                                         job.uniform),
        "one run per thread": job.compiled.kernel("adaptive_batch"),
    }
    results = {label: job(kernel) for label, kernel in kernels.items()}
    rates = {label: [] for label in kernels}
    for _ in range(repeats):
        for label, kernel in kernels.items():
            rates[label].append(_rate(runs, lambda: job(kernel)))
    picks = np.unique(np.linspace(0, runs - 1, reference_runs).astype(int))
    base = statistics.median(rates["one run per thread"])
    print(f"\n{name}: {runs} runs, lockstep module first use "
          f"{compile_seconds:.1f} s; errors against the converged reference "
          f"on {len(picks)} rows")
    for label in kernels:
        M, OK, INFO = results[label]
        rate = statistics.median(rates[label])
        errors = job.errors(M, picks)
        within = float(np.mean(errors <= 0.02))
        steps = INFO[:, 1] + INFO[:, 2]
        print(f"  {label:>22}: {rate:7.1f} runs/s ({rate / base:.2f}x one "
              f"run per thread), largest error {errors.max():.1e}, within "
              f"2 % {within:.0%} -> {rate * within:7.1f} converged runs/s; "
              f"steps tried per run: median {np.median(steps):.0f}; rows "
              f"that left the lanes {int(INFO[:, 5].sum())}")
    gap = np.nanmax(np.abs(results["lockstep lanes"][0]
                           - results["one run per thread"][0])
                    / np.abs(results["one run per thread"][0]))
    print(f"  lockstep rows against one run per thread: largest relative "
          f"figure gap {gap:.1e} (masks: 0, bit for bit)")


def main(argv=None) -> None:
    from lane_speed import user_plant

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=256)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--reference-runs", type=int, default=8)
    args = parser.parse_args(argv)
    for name, value, rule in (("--runs", args.runs, 1),
                              ("--repeats", args.repeats, 1),
                              ("--reference-runs", args.reference_runs, 1)):
        if value < rule:
            parser.error(f"{name} = {value} must be at least {rule}")
    warnings.simplefilter("ignore")
    masses = np.linspace(0.5, 1.5, args.runs)
    fig3, fig7 = sb.scenarios.get("fig3"), sb.scenarios.get("fig7")
    loop, loop7 = fig3.system(), fig7.system()
    user = sb.dynamic_loop(**{**fig3.options, "plant": user_plant()})
    for name, system, rows, x0 in [
            ("Fig. 3 loop", loop, [{**fig3.params, "mass": m}
                                   for m in masses],
             fig3.initial_state(loop)),
            ("Fig. 7 obstacle loop", loop7, [{**fig7.params, "mass": m}
                                             for m in masses],
             fig7.initial_state(loop7)),
            ("Fig. 3 loop, plant a user's ct.nlsys", user,
             [{"mass": m} for m in masses], fig3.initial_state(user))]:
        compare(f"{name}, default accuracy (RK45, rtol 1e-7)", system, rows,
                x0, args.repeats, args.reference_runs)


if __name__ == "__main__":
    main()
