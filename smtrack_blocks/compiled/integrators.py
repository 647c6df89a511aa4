"""Integrators of the fused kernel (source text, appended to it).

Fixed step (``rk4``, ``heun``, ``euler``) repeat the arithmetic of
:mod:`smtrack_blocks.solvers` operation for operation -- the same stage
times ``t + 0.5 * h``, the same step times ``t0 + k h`` (the last clipped
to the end), the same sums in the same order -- so that a sign-switched run
follows the python-control engine's run as closely as floating point
allows.  The outputs at a grid point come from the first stage of the step
that starts there (the same ``(t, x)``), so recording costs no extra call.

``dopri5`` is the Dormand-Prince 5(4) pair with the step-size control,
initial step and fourth-order dense output of scipy's ``RK45``, with
``rtol``, ``atol`` and ``max_step``.

Every integrator stores states/outputs at the requested times
(``store``) and/or feeds them to the metric accumulator (``metric``), and
returns False as soon as the state is not finite (the remaining rows are
NaN).
"""

from __future__ import annotations

__all__ = ["SOURCE", "FIXED", "ADAPTIVE"]

FIXED = ("rk4", "heun", "euler")
ADAPTIVE = {"rk45": "dopri5", "dopri5": "dopri5"}

_STAGES = {
    "rk4": '''
        h2 = 0.5 * h
        for i in range(nx):
            xs[i] = x[i] + h2 * k1[i]
        _eval_dx(t + 0.5 * h, xs, P, Y, U, k2)
        for i in range(nx):
            xs[i] = x[i] + h2 * k2[i]
        _eval_dx(t + 0.5 * h, xs, P, Y, U, k3)
        for i in range(nx):
            xs[i] = x[i] + h * k3[i]
        _eval_dx(t + h, xs, P, Y, U, k4)
        c = h / 6.0
        for i in range(nx):
            x[i] = x[i] + c * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
''',
    "heun": '''
        for i in range(nx):
            xs[i] = x[i] + h * k1[i]
        _eval_dx(t + h, xs, P, Y, U, k2)
        c = 0.5 * h
        for i in range(nx):
            x[i] = x[i] + c * (k1[i] + k2[i])
''',
    "euler": '''
        for i in range(nx):
            x[i] = x[i] + h * k1[i]
''',
}

_FIXED = '''
@njit(cache=True, error_model="numpy")
def _fixed_NAME(T0, hnom, tend, nsteps, rec, x0, params, store, Xo, Yo,
                metric, acc, Tgrid, mi, mf):
    P = _param_tuple(params)
    # Sizes as constants, so that the blocks' views of x fold away.
    nx = NX
    x = np.empty(NX)
    x[:] = x0
    xs = np.empty(nx)
    k1 = np.empty(nx)
    k2 = np.empty(nx)
    k3 = np.empty(nx)
    k4 = np.empty(nx)
    Y = np.zeros(NY)
    U = np.zeros(NU)
    yo = np.zeros(NO)
    nrec = rec.shape[0]
    ir = 0
    t = T0
    ok = True
    for k in range(nsteps + 1):
        _eval(t, x, P, Y, U, k1)
        if ir < nrec and rec[ir] == k:
            _outputs(Y, yo)
            if store:
                Xo[ir, :] = x
                Yo[ir, :] = yo
            if metric:
                _metric_add(acc, ir, Tgrid[ir], yo, mi, mf)
            ir += 1
        if k == nsteps:
            break
        t_new = T0 + (k + 1) * hnom
        if t_new - tend > -1e-12 * hnom:
            t_new = tend
        h = t_new - t
STAGES
        t = t_new
        for i in range(nx):
            if not np.isfinite(x[i]):
                ok = False
        if not ok:
            break
    if store:
        for j in range(ir, nrec):
            Xo[j, :] = np.nan
            Yo[j, :] = np.nan
    return ok
'''

_DOPRI = '''
_DP_C = np.array([0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0])
_DP_A = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0],
    [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0,
     0.0],
    [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0,
     -5103.0 / 18656.0]])
_DP_B = np.array([35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0,
                  -2187.0 / 6784.0, 11.0 / 84.0])
_DP_E = np.array([-71.0 / 57600.0, 0.0, 71.0 / 16695.0, -71.0 / 1920.0,
                  17253.0 / 339200.0, -22.0 / 525.0, 1.0 / 40.0])
_DP_P = np.array([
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


@njit(cache=True, error_model="numpy")
def _rms(v):
    s = 0.0
    for i in range(v.shape[0]):
        s += v[i] * v[i]
    return np.sqrt(s / max(v.shape[0], 1))


@njit(cache=True, error_model="numpy")
def _dopri5(Tgrid, x0, params, rtol, atol, max_step, store, Xo, Yo, metric,
            acc, mi, mf):
    P = _param_tuple(params)
    nx = NX
    nT = Tgrid.shape[0]
    t = Tgrid[0]
    tend = Tgrid[nT - 1]
    x = np.empty(NX)
    x[:] = x0
    xn = np.empty(nx)
    xs = np.empty(nx)
    sc = np.empty(nx)
    err = np.empty(nx)
    K = np.zeros((7, nx))
    dummy = np.empty(nx)
    Y = np.zeros(NY)
    U = np.zeros(NU)
    yo = np.zeros(NO)
    _eval(t, x, P, Y, U, K[0])
    _outputs(Y, yo)
    if store:
        Xo[0, :] = x
        Yo[0, :] = yo
    if metric:
        _metric_add(acc, 0, Tgrid[0], yo, mi, mf)
    ir = 1
    ok = True
    # initial step: scipy's select_initial_step (error order 4)
    for i in range(nx):
        sc[i] = atol + abs(x[i]) * rtol
        xs[i] = x[i] / sc[i]
        err[i] = K[0, i] / sc[i]
    d0 = _rms(xs)
    d1 = _rms(err)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, tend - t)
    for i in range(nx):
        xs[i] = x[i] + h0 * K[0, i]
    _eval_dx(t + h0, xs, P, Y, U, K[1])
    for i in range(nx):
        err[i] = (K[1, i] - K[0, i]) / sc[i]
    d2 = _rms(err) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 5.0)
    h_abs = min(100.0 * h0, h1, tend - t, max_step)
    while t < tend and ok:
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if h_abs > max_step:
            h_abs = max_step
        elif h_abs < min_step:
            h_abs = min_step
        accepted = False
        rejected = False
        while not accepted:
            if h_abs < min_step:
                ok = False
                break
            t_new = t + h_abs
            if t_new - tend > 0:
                t_new = tend
            h = t_new - t
            h_abs = abs(h)
            for s in range(1, 6):
                for i in range(nx):
                    dy = 0.0
                    for j in range(s):
                        dy += K[j, i] * _DP_A[s, j]
                    xs[i] = x[i] + dy * h
                _eval_dx(t + _DP_C[s] * h, xs, P, Y, U, K[s])
            for i in range(nx):
                dy = 0.0
                for j in range(6):
                    dy += K[j, i] * _DP_B[j]
                xn[i] = x[i] + h * dy
            _eval_dx(t + h, xn, P, Y, U, K[6])
            for i in range(nx):
                sc[i] = atol + max(abs(x[i]), abs(xn[i])) * rtol
                e = 0.0
                for j in range(7):
                    e += K[j, i] * _DP_E[j]
                err[i] = e * h / sc[i]
            en = _rms(err)
            if en != en:
                ok = False
                break
            if en < 1.0:
                if en == 0.0:
                    factor = 10.0
                else:
                    factor = min(10.0, 0.9 * en ** (-1.0 / 5.0))
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                accepted = True
            else:
                h_abs *= max(0.2, 0.9 * en ** (-1.0 / 5.0))
                rejected = True
        if not ok:
            break
        while ir < nT and Tgrid[ir] <= t_new:
            sigma = (Tgrid[ir] - t) / h
            for i in range(nx):
                q = 0.0
                for j in range(7):
                    q += K[j, i] * (_DP_P[j, 0] * sigma + _DP_P[j, 1] * sigma ** 2
                                    + _DP_P[j, 2] * sigma ** 3
                                    + _DP_P[j, 3] * sigma ** 4)
                xs[i] = x[i] + h * q
            _eval(Tgrid[ir], xs, P, Y, U, dummy)
            _outputs(Y, yo)
            if store:
                Xo[ir, :] = xs
                Yo[ir, :] = yo
            if metric:
                _metric_add(acc, ir, Tgrid[ir], yo, mi, mf)
            ir += 1
        for i in range(nx):
            x[i] = xn[i]
            K[0, i] = K[6, i]
            if not np.isfinite(x[i]):
                ok = False
        t = t_new
    if store:
        for j in range(ir, nT):
            Xo[j, :] = np.nan
            Yo[j, :] = np.nan
    return ok and ir == nT
'''

_BATCH = '''
@njit(parallel=True, cache=True, error_model="numpy")
def _batch_NAME(T0, hnom, tend, nsteps, rec, X0, PP, store, XS, YS, Tgrid, mi,
                mf, nacc, M, OK):
    R = X0.shape[0]
    for r in prange(R):
        acc = np.zeros(nacc)
        _metric_start(acc)
        ok = _fixed_NAME(T0, hnom, tend, nsteps, rec, X0[r], PP[r], store,
                         XS[r], YS[r], True, acc, Tgrid, mi, mf)
        OK[r] = ok
        _metric_finish(acc, Tgrid, mi, M[r], ok)
'''

SOURCE = "\n".join(
    _FIXED.replace("NAME", name).replace("STAGES\n", stages.lstrip("\n"))
    + _BATCH.replace("NAME", name)
    for name, stages in _STAGES.items()) + _DOPRI
