"""Integrators of the fused kernel (source text, appended to it).

Fixed step (``rk4``, ``heun``, ``euler``) repeat the arithmetic of
:mod:`smtrack_blocks.framework.fixed_step_solvers` operation for operation -- the same stage
times ``t + 0.5 * h``, the same step times ``t0 + k h`` (the last clipped
to the end), the same sums in the same order -- so that a sign-switched run
follows the python-control engine's run as closely as floating point
allows.  The outputs at a grid point come from the first stage of the step
that starts there (the same ``(t, x)``), so recording costs no extra call.

A fixed step leaves every switch unlocked (its mode slot NaN: ``sign`` is
computed at every evaluation), so each crossing of a switch's signal falls
on the step grid.  The adaptive methods, which locate the crossings, are in
:mod:`.adaptive`.

Every integrator stores states/outputs at the requested times
(``store``) and/or feeds them to the metric accumulator (``metric``), and
returns False as soon as the state is not finite (the remaining rows are
NaN).
"""

from __future__ import annotations

from ...framework.numerics import ADAPTIVE_METHODS, FIXED_METHODS

__all__ = ["SOURCE", "FIXED", "ADAPTIVE", "DISCRETE"]

FIXED = FIXED_METHODS
# the map of a discrete-time diagram (not a method a user picks)
DISCRETE = "discrete"
ADAPTIVE = ADAPTIVE_METHODS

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
    # A discrete-time diagram: its leaves' "derivatives" are their next
    # states, x[k+1] = f(t_k, x_k, u_k), iterated at the time points as
    # python-control's input_output_response does (outputs at t_k from x_k
    # and u_k); the engine gives the sampling period as the step.
    DISCRETE: '''
        for i in range(nx):
            x[i] = k1[i]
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
    # no switch is locked on a fixed step: no ripple, nothing slides
    ro = np.zeros(NO)
    slide = np.zeros(max(NIND, 1), dtype=np.bool_)
    nrec = rec.shape[0]
    ir = 0
    t = T0
    ok = True
    for k in range(nsteps + 1):
        if OUTPUTS_AT_END and k == nsteps:
            _eval_outputs(t, x, P, Y, U)     # no update past the horizon
        else:
            _eval(t, x, P, Y, U, k1)
        if ir < nrec and rec[ir] == k:
            _outputs(Y, yo)
            if store:
                Xo[ir, :] = x
                Yo[ir, :] = yo
            if metric:
                _metric_add(acc, ir, Tgrid[ir], yo, ro, slide, mi, mf)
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
    for name, stages in _STAGES.items())
