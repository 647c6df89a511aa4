"""The fixed-step integrators of the fused kernel, in the numba code it runs.

A template (see ``smtrack_blocks.compiled.templates``): for each method
``smtrack_blocks.compiled.integrators.fixed_step`` pastes the body of its
``_stage_<method>`` into ``_fixed_NAME`` in place of the call to
``_stage_NAME``, names the two functions after the method and appends them
to every generated kernel module (``graph.fused_source``).  The
placeholders and imports below only make the file stand alone for readers
and linters; the arithmetic, and why it is so, is in ``fixed_step``'s
docstring.
"""

import numpy as np
from numba import njit, prange

from .metric_steps import _metric_add, _metric_finish, _metric_start

# Defined by the generated kernel module (graph.fused_source.generate):
# the sizes of its buffers, whether a last time point takes the outputs
# only (a discrete diagram), and its evaluations.
NX = NY = NU = NO = NIND = 1
OUTPUTS_AT_END = False


def _param_tuple(params):
    """The packed parameters as the tuple P the evaluations read."""


def _eval(t, x, P, Y, U, dx):
    """Every output Y, input U and the state derivative dx at (t, x)."""


def _eval_dx(t, x, P, Y, U, dx):
    """dx at (t, x), with the blocks a derivative depends on only."""


def _eval_outputs(t, x, P, Y, U):
    """Y and U at (t, x), without an update (a discrete diagram's end)."""


def _outputs(Y, yo):
    """The diagram's outputs yo from Y."""


def _stage_NAME(t, h, nx, x, xs, k1, k2, k3, k4, P, Y, U):
    """Stands for a method's ``_stage_<method>``: its body replaces the
    call in ``_fixed_NAME``."""


# Each method's step from (t, x), k1 the derivative there, to x at t + h,
# in place: the body is pasted into _fixed_NAME, whose locals these
# arguments are.

def _stage_rk4(t, h, nx, x, xs, k1, k2, k3, k4, P, Y, U):
    """Runge-Kutta 4: stages at t + h/2, t + h/2 and t + h."""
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


def _stage_heun(t, h, nx, x, xs, k1, k2, k3, k4, P, Y, U):
    """Heun: a stage at t + h, the mean of the two slopes."""
    for i in range(nx):
        xs[i] = x[i] + h * k1[i]
    _eval_dx(t + h, xs, P, Y, U, k2)
    c = 0.5 * h
    for i in range(nx):
        x[i] = x[i] + c * (k1[i] + k2[i])


def _stage_euler(t, h, nx, x, xs, k1, k2, k3, k4, P, Y, U):
    """Explicit Euler."""
    for i in range(nx):
        x[i] = x[i] + h * k1[i]


def _stage_discrete(t, h, nx, x, xs, k1, k2, k3, k4, P, Y, U):
    """A discrete-time diagram: its leaves' "derivatives" are their next
    states, x[k+1] = f(t_k, x_k, u_k), iterated at the time points as
    python-control's input_output_response does (outputs at t_k from x_k
    and u_k); the engine gives the sampling period as the step."""
    for i in range(nx):
        x[i] = k1[i]


# ---- templates.text(): the generated module's text from here on ----
# nogil, and the stop flag (the C library's, c_library.stop_flag_array)
# read every 1024 steps: a long run on a helper thread ends on Ctrl-C.
@njit(cache=True, nogil=True, error_model="numpy")
def _fixed_NAME(T0, hnom, tend, nsteps, rec, x0, params, store, Xo, Yo,
                metric, acc, Tgrid, mi, mf, stop):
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
        if (k & 1023) == 1023 and stop[0] != 0:
            ok = False
            break
        t_new = T0 + (k + 1) * hnom
        if t_new - tend > -1e-12 * hnom:
            t_new = tend
        h = t_new - t
        _stage_NAME(t, h, nx, x, xs, k1, k2, k3, k4, P, Y, U)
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

@njit(parallel=True, cache=True, nogil=True, error_model="numpy")
def _batch_NAME(T0, hnom, tend, nsteps, rec, X0, PP, store, XS, YS, Tgrid, mi,
                mf, nacc, M, OK, stop):
    R = X0.shape[0]
    for r in prange(R):
        acc = np.zeros(nacc)
        _metric_start(acc)
        ok = _fixed_NAME(T0, hnom, tend, nsteps, rec, X0[r], PP[r], store,
                         XS[r], YS[r], True, acc, Tgrid, mi, mf, stop)
        OK[r] = ok
        _metric_finish(acc, Tgrid, mi, M[r], ok)
