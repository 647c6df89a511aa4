"""What the fixed-step loops of a diagram with FMU events share
(``fixed_step_events``): the indicators' domains and margin, the location
of a crossing on a step's cubic Hermite interpolant, and an event's
handling.  A template (see ``smtrack_blocks.compiled.templates``),
appended once to such a diagram's generated module; the rules are the
adaptive methods' (``integrators/csrc/integrate.c``)."""

import numpy as np
from numba import njit

# Defined by the generated kernel module.
NX = 1
ZROWS = ()


def _eval(t, x, P, Y, U, dx):
    """Every output Y, input U and the state derivative dx at (t, x)."""


def _eval_dx(t, x, P, Y, U, dx):
    """dx at (t, x), with the blocks a derivative depends on only."""


def _event(what, t, x, P, Y, U, out):
    """The blocks' event call (see ``fused_source._event_source``)."""


# ---- templates.text(): the generated module's text from here on ----
_ZR = np.array(ZROWS + (0,), dtype=np.int64)


# The field, and every output with it, through functions that are not
# inlined: the event loops, their steps (fixed_step.EVENTS_SOURCE renames
# their calls) and these helpers evaluate the diagram at many places, and
# inlining it at each made the first compile of an event loop take ~13 s
# per FMU diagram.
@njit(cache=True, nogil=True, error_model="numpy")
def _fx_field(t, x, P, Y, U, f):
    _eval_dx(t, x, P, Y, U, f)


@njit(cache=True, nogil=True, error_model="numpy")
def _fx_all(t, x, P, Y, U, f):
    _eval(t, x, P, Y, U, f)


@njit(cache=True, nogil=True, error_model="numpy")
def _fx_domains(t, x, P, Y, U, dom, f, xs):
    # z > 0 (+1) or z < 0 (-1); one at zero takes the side its derivative
    # along the field heads for
    nz = len(ZROWS)
    _fx_field(t, x, P, Y, U, f)
    zero = np.zeros(max(nz, 1), dtype=np.bool_)
    any_zero = False
    for j in range(nz):
        z = U[_ZR[j]]
        dom[j] = 1.0 if z > 0.0 else -1.0
        zero[j] = z == 0.0
        any_zero = any_zero or zero[j]
    if not any_zero:
        return
    xm, fm = 1.0, 1.0
    for i in range(NX):
        xm = max(xm, abs(x[i]))
        fm = max(fm, abs(f[i]))
    e = 1e-7 * xm / fm
    e = (t + e) - t
    for i in range(NX):
        xs[i] = x[i] + e * f[i]
    _fx_field(t + e, xs, P, Y, U, f)
    for j in range(nz):
        if zero[j]:
            dom[j] = 1.0 if U[_ZR[j]] > 0.0 else -1.0


@njit(cache=True, nogil=True, error_model="numpy")
def _fx_margin(t, x, P, Y, U, dom, f):
    # the nearest indicator's distance from leaving its domain (negative
    # once one has); f gets the field at (t, x)
    _fx_field(t, x, P, Y, U, f)
    v = np.inf
    for j in range(len(ZROWS)):
        z = U[_ZR[j]]
        v = min(v, z if dom[j] > 0.0 else -z)
    return v


@njit(cache=True, nogil=True, error_model="numpy")
def _fx_hermite(xa, fa, xb, fb, h, th, out):
    th2 = th * th
    th3 = th2 * th
    a0 = 2.0 * th3 - 3.0 * th2 + 1.0
    a1 = th3 - 2.0 * th2 + th
    b0 = 3.0 * th2 - 2.0 * th3
    b1 = th3 - th2
    for i in range(NX):
        out[i] = a0 * xa[i] + a1 * h * fa[i] + b0 * xb[i] + b1 * h * fb[i]


@njit(cache=True, nogil=True, error_model="numpy")
def _fx_locate(t, h, xa, fa, xb, fb, P, Y, U, dom, f, xe):
    # the first fraction of the step where an indicator has left its
    # domain, to 1e-12 relative time (the end of the final bracket, xe the
    # interpolated state there); Illinois' regula falsi, as locate() in C
    a, b = 0.0, 1.0
    _fx_hermite(xa, fa, xb, fb, h, a, xe)
    ga = _fx_margin(t, xe, P, Y, U, dom, f)
    if ga < 0.0:
        return a
    _fx_hermite(xa, fa, xb, fb, h, b, xe)
    gb = _fx_margin(t + h, xe, P, Y, U, dom, f)
    tol = 1e-12 * max(1.0, abs(t)) / h
    side = 0
    for _ in range(200):
        if b - a <= tol:
            break
        c = b - gb * (b - a) / (gb - ga)
        if not (a < c < b):
            c = 0.5 * (a + b)
        _fx_hermite(xa, fa, xb, fb, h, c, xe)
        gc = _fx_margin(t + c * h, xe, P, Y, U, dom, f)
        if gc < 0.0:
            b, gb = c, gc
            if side == -1:
                ga *= 0.5
            side = -1
        else:
            a, ga = c, gc
            if side == 1:
                gb *= 0.5
            side = 1
    _fx_hermite(xa, fa, xb, fb, h, b, xe)
    return b


@njit(cache=True, nogil=True, error_model="numpy")
def _fx_handle(t, x, cause, P, Y, U, out, EV, nev, before):
    # an event at (t, x), logged as the adaptive methods log it (cause as
    # switch number -1 - cause; kind 4 if the states jumped, else 3);
    # returns the run's status
    before[:] = x
    _event(2, t, x, P, Y, U, out)
    jumped = False
    for i in range(NX):
        jumped = jumped or before[i] != x[i]
    if nev < EV.shape[0]:
        EV[nev, 0] = t
        EV[nev, 1] = -1.0 - cause
        EV[nev, 2] = 4.0 if jumped else 3.0
    if out[2] != 0.0:
        return 8
    if out[1] != 0.0:
        return 7
    return 0
