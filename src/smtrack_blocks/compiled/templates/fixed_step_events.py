"""The fixed-step integrators of a diagram with FMU events, in the numba
code it runs.

A template (see ``smtrack_blocks.compiled.templates``), appended to the
generated module of a diagram whose blocks have events
(``graph.fused_source``), after ``fixed_step_loops``: one
``_events_<method>`` per fixed-step method, its step pasted into
``_advance_NAME``.  The grid is the plain loop's (``t0 + k h``); a step
that an event falls in is cut there:

* after each step the event indicators are compared with their domains;
  the first instant one has left its domain is located on the step's cubic
  Hermite interpolant (the states and derivatives at both ends) by
  Illinois' regula falsi, as the adaptive methods locate it on their
  dense output, and the event is handled at the end of the final bracket;
* a step ends at a time event, and ``completedIntegratorStep`` follows
  every step;
* the rest of the step to the grid point is taken from the event.

The sign switches stay unlocked, as on the plain fixed step.
"""

import numpy as np
from numba import njit

from .metric_steps import _metric_add

# Defined by the generated kernel module: sizes, the indicators' rows in U
# (ZROWS), the outputs' map; and by fixed_step_event_helpers.
NX = NY = NU = NO = NIND = 1
ZROWS = ()


def _outputs(Y, yo):
    """The diagram's outputs yo from Y."""


def _stage_NAME(t, h, nx, x, xs, k1, k2, k3, k4, P, Y, U):
    """Stands for a method's ``_stage_<method>`` (fixed_step_loops)."""


def _fx_field(t, x, P, Y, U, f):
    """Stands for the helper of the generated text (below the cut)."""


def _fx_all(t, x, P, Y, U, f):
    """Stands for the helper of the generated text (below the cut)."""


def _fx_event(what, t, x, P, Y, U, out):
    """Stands for the helper of the generated text (below the cut)."""


def _fx_domains(t, x, P, Y, U, dom, f, xs):
    """Stands for the helper of the generated text (below the cut)."""


def _fx_margin(t, x, P, Y, U, dom, f):
    """Stands for the helper of the generated text (below the cut)."""


def _fx_locate(t, h, xa, fa, xb, fb, P, Y, U, dom, f, xe):
    """Stands for the helper of the generated text (below the cut)."""


def _fx_handle(t, x, cause, P, Y, U, out, EV, nev, before):
    """Stands for the helper of the generated text (below the cut)."""


# ---- templates.text(): the generated module's text from here on ----
@njit(cache=True, nogil=True, error_model="numpy")
def _advance_NAME(t, h, x, xs, k1, k2, k3, k4, P, Y, U):
    # one step of the method from (t, x), k1 the derivative there
    nx = NX
    _stage_NAME(t, h, nx, x, xs, k1, k2, k3, k4, P, Y, U)


@njit(cache=True, nogil=True, error_model="numpy")
def _events_NAME(T0, hnom, tend, nsteps, rec, x0, params, store, Xo, Yo,
                 metric, acc, Tgrid, mi, mf, stop, EV, info):
    # info gets: status (0 finished, 1 not finite, 3 Zeno, 6 interrupted,
    # 7 terminated, 8 an event call failed), events logged, output times
    # reached; returns the time the run ended at
    # the diagram is called through its C functions, with the packed array
    P = params
    nx = NX
    x = np.empty(NX)
    x[:] = x0
    xs = np.empty(nx)
    k1 = np.empty(nx)
    k2 = np.empty(nx)
    k3 = np.empty(nx)
    k4 = np.empty(nx)
    xa = np.empty(nx)
    fa = np.empty(nx)
    fb = np.empty(nx)
    xe = np.empty(nx)
    before = np.empty(nx)
    Y = np.zeros(NY)
    U = np.zeros(NU)
    yo = np.zeros(NO)
    ro = np.zeros(NO)
    slide = np.zeros(max(NIND, 1), dtype=np.bool_)
    dom = np.ones(max(len(ZROWS), 1))
    out = np.zeros(4)
    nrec = rec.shape[0]
    ir = 0
    t = T0
    status = 0
    nev = 0
    _fx_all(t, x, P, Y, U, k1)
    _fx_event(0, t, x, P, Y, U, out)
    t_next = out[3]
    if out[2] != 0.0:
        status = 8
    elif out[0] != 0.0:                # discrete inputs at the start
        status = _fx_handle(t, x, 3, P, Y, U, out, EV, nev, before)
        nev += 1
        t_next = out[3]
    _fx_domains(t, x, P, Y, U, dom, fb, xs)
    for k in range(nsteps + 1):
        if status != 0:
            break
        _fx_all(t, x, P, Y, U, k1)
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
            status = 6
            break
        t_grid = T0 + (k + 1) * hnom
        if t_grid - tend > -1e-12 * hnom:
            t_grid = tend
        events_here = 0
        # whether k1 is the field at (t, x): after the evaluation above, or
        # from the indicators' check at the end of a step no event changed
        fresh = True
        while t < t_grid and status == 0:
            t_to = t_grid
            timed = t_next < tend and t_next <= t_to
            if timed:
                t_to = t_next
            h = t_to - t
            if not fresh:
                _fx_field(t, x, P, Y, U, k1)
            xa[:] = x
            fa[:] = k1
            _advance_NAME(t, h, x, xs, k1, k2, k3, k4, P, Y, U)
            fresh = False
            if len(ZROWS) > 0 and _fx_margin(t_to, x, P, Y, U, dom, fb) < 0.0:
                # an indicator left its domain inside: the event at the
                # located instant, the state from the interpolant there
                th = _fx_locate(t, h, xa, fa, x, fb, P, Y, U, dom, k2, xe)
                x[:] = xe
                t = t + th * h if th < 1.0 else t_to
                status = _fx_handle(t, x, 0, P, Y, U, out, EV, nev, before)
                nev += 1
                t_next = out[3]
                _fx_domains(t, x, P, Y, U, dom, fb, xs)
            else:
                t = t_to
                if len(ZROWS) > 0:
                    k1[:] = fb              # _fx_margin's field at (t, x)
                    fresh = True
                _fx_event(1, t, x, P, Y, U, out)
                t_next = out[3]
                if out[2] != 0.0:
                    status = 8
                elif out[1] != 0.0:
                    status = 7
                elif out[0] != 0.0 or timed:
                    cause = 2 if out[0] != 0.0 else 1
                    status = _fx_handle(t, x, cause, P, Y, U, out, EV, nev,
                                        before)
                    nev += 1
                    t_next = out[3]
                    _fx_domains(t, x, P, Y, U, dom, fb, xs)
                    fresh = False
            events_here += 1
            if events_here > 1000 and status == 0:
                status = 3                 # events without end: Zeno
            for i in range(nx):
                if not np.isfinite(x[i]):
                    status = 1
    if store:
        for j in range(ir, nrec):
            Xo[j, :] = np.nan
            Yo[j, :] = np.nan
    info[0] = status
    info[1] = nev
    info[2] = ir
    return t
