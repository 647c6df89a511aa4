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


def eval_dx_c(t, x, p, Y, U, dx):
    """The C face of the derivatives (a numba cfunc, ``.address``)."""


def eval_all_c(t, x, p, Y, U, dx):
    """The C face of every output and the derivatives."""


def event_c(what, t, x, p, Y, U, out):
    """The C face of the blocks' events."""


# ---- templates.text(): the generated module's text from here on ----
import ctypes  # noqa: E402 (the generated module's)

_ZR = np.array(ZROWS + (0,), dtype=np.int64)

# The diagram through its C functions, compiled as the module loads (the
# adaptive integrators' eval_dx_c, eval_all_c and event_c), called by
# address: P here is the packed parameter array.  Inlining the diagram at
# each place an event loop evaluates it made numba's first compile of the
# loop take ~12 s per FMU diagram.
_VP = ctypes.c_void_p
_C_EVAL = ctypes.CFUNCTYPE(None, ctypes.c_double, _VP, _VP, _VP, _VP, _VP)
_C_DX = _C_EVAL(eval_dx_c.address)
_C_ALL = _C_EVAL(eval_all_c.address)
_C_EVENT = ctypes.CFUNCTYPE(None, ctypes.c_int64, ctypes.c_double, _VP, _VP,
                            _VP, _VP, _VP)(event_c.address)


@njit(cache=True, nogil=True, error_model="numpy")
def _fx_field(t, x, P, Y, U, f):
    _C_DX(t, x.ctypes, P.ctypes, Y.ctypes, U.ctypes, f.ctypes)


@njit(cache=True, nogil=True, error_model="numpy")
def _fx_all(t, x, P, Y, U, f):
    _C_ALL(t, x.ctypes, P.ctypes, Y.ctypes, U.ctypes, f.ctypes)


@njit(cache=True, nogil=True, error_model="numpy")
def _fx_event(what, t, x, P, Y, U, out):
    _C_EVENT(what, t, x.ctypes, P.ctypes, Y.ctypes, U.ctypes, out.ctypes)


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
    _fx_event(2, t, x, P, Y, U, out)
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
