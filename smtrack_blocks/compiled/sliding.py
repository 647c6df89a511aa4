"""The switches of the adaptive integrators: locking, crossings, sliding.

Source text, part of the library of :mod:`.adaptive` (it needs that
module's types and the diagram's ``model`` tuple).  Why it is shaped so:

* A locked switch holds +1 or -1 between zero crossings of its signal
  (``_margin`` says how far the nearest switch is from switching;
  ``_locate`` finds the first instant it has, on the step's dense output).
* At a crossing, ``_decide`` asks the field on both sides: if it pushes
  the signal back from both (laws (7) and (8), or sign in the law (14):
  relative degree one) the switch *slides*: it takes the equivalent value
  in [-1, 1] that keeps the signal's derivative zero (Utkin's equivalent
  control; Filippov's solution for a field affine in the switch), found at
  every evaluation by ``_slide_rhs`` from the field at switch values 0 and
  1 and directional differences.  Sliding ends where the equivalent value
  leaves [-1, 1], located like a crossing.
* A relay on a signal whose derivative does not feel it (relative degree
  two: the filter's relay on grad J once s_new slides, or the twisting
  controller) accumulates its crossings at a Zeno point; crossing by
  crossing cost one located event each (6-27 s per 30 s run of the law
  (14) with sign).  Once its excursions are below what the tolerance
  resolves, and its second derivatives point at each other, it slides at
  order two, holding ``g'' = -K1 g' - K0 g``: zero on the exact solution, a
  pull (two poles at -SLIDE_OMEGA) without which the differences' error
  would make the signal drift.  The same run then takes 0.2 s, with the
  same energy to 11 digits.
* While a switch slides an ideal relay chatters infinitely fast: the
  recorded outputs are the equivalent ones, and the mean-square ripple the
  relay adds to each output, ``sum_k (dy/dsigma_k)^2 (1 - sigma_k^2)``, is
  recorded beside them (``_sample``): the control energy of a chattering
  run tends to the outputs' energy plus that ripple as its step goes to
  zero.
"""

from __future__ import annotations

__all__ = ["SOURCE", "EVENT_KINDS"]

EVENT_KINDS = {0: "crossing", 1: "sliding starts", 2: "sliding ends"}

_CONSTANTS = '''
# entered once the excursions between crossings are below SLIDE_EXCURSION
# times the integration tolerance (atol + rtol |x|): no finer than that can
# the integrator follow them
SLIDE_OMEGA = 20.0
SLIDE_K1 = 2.0 * SLIDE_OMEGA
SLIDE_K0 = SLIDE_OMEGA * SLIDE_OMEGA
SLIDE_EXCURSION = 10.0
'''

_SWITCHING = '''
@njit(cache=True, error_model="numpy", inline="always")
def _rms(v):
    s = 0.0
    for i in range(v.shape[0]):
        s += v[i] * v[i]
    return np.sqrt(s / max(v.shape[0], 1))


@njit(cache=True, error_model="numpy", inline="always")
def _set_mode(model, pk, k, value):
    slot_ptr = model[4]
    slot_idx = model[5]
    for j in range(slot_ptr[k], slot_ptr[k + 1]):
        pk[slot_idx[j]] = value


@njit(cache=True, error_model="numpy", inline="always")
def _signals(model, U, g):
    rows = model[3]
    for k in range(rows.shape[0]):
        g[k] = U[rows[k]]


@njit(cache=True, error_model="numpy")
def _solve_small(B, r, m):
    """Solve B[:m, :m] s = r[:m] in place (partial pivoting); False if
    singular."""
    for c in range(m):
        piv = c
        for i in range(c + 1, m):
            if abs(B[i, c]) > abs(B[piv, c]):
                piv = i
        if not abs(B[piv, c]) > 0.0:
            return False
        if piv != c:
            for j in range(m):
                tmp = B[c, j]
                B[c, j] = B[piv, j]
                B[piv, j] = tmp
            tmp = r[c]
            r[c] = r[piv]
            r[piv] = tmp
        for i in range(c + 1, m):
            f = B[i, c] / B[c, c]
            for j in range(c, m):
                B[i, j] -= f * B[c, j]
            r[i] -= f * r[c]
    for c in range(m - 1, -1, -1):
        s = r[c]
        for j in range(c + 1, m):
            s -= B[c, j] * r[j]
        r[c] = s / B[c, c]
    return True


@njit(cache=True, error_model="numpy", inline="always")
def _shift(x, v, e, out):
    """out = x + e v: the point of a directional difference."""
    for i in range(x.shape[0]):
        out[i] = x[i] + e * v[i]


@njit(cache=True, error_model="numpy")
def _step_scale(x, v):
    """A difference step that moves x by ~1e-7 of its size along v."""
    xm = 1.0
    vm = 0.0
    for i in range(x.shape[0]):
        xm = max(xm, abs(x[i]))
        vm = max(vm, abs(v[i]))
    return 1e-7 * xm / max(vm, 1.0)


@njit(cache=True, error_model="numpy")
def _slide_rhs(model, t, x, pk, st, ws, dx):
    """Field with the sliding switches at their equivalent values.

    A switch sliding at order 1 keeps its signal's derivative at zero, one
    at order 2 (its signal's derivative does not feel it) keeps the second
    derivative at ``-K1 g' - K0 g``: zero on the exact solution, a pull
    (poles at -SLIDE_OMEGA) without which the differences' error would
    make the signal drift quadratically.  (At order 1 the drift is linear
    and stays ~1e-9; a pull there measured worse: in smooth sliding the
    steps outgrow its stability limit, which the error control does not
    see while the signal is below atol.)  Both
    rows are affine in the switch values: ``a + B sigma``, ``a`` from the
    field at switch values 0, column j of ``B`` from the field at switch
    value 1, each through directional differences (order 2 adds the
    field's own derivative along itself, and the signal's curvature along
    the field, once).  ``sig`` gets the unclipped solution (its leaving
    [-1, 1] ends sliding); the mode slots get it clipped, and ``dx`` and
    ``U`` come from a last evaluation there.  False if ``B`` is singular.
    """
    fdx = model[0]
    rows = model[3]
    mode, sig, slide, band, gs, rd = st
    Y, U, W, F, B, r, g0, iw, left, V = ws
    nx = x.shape[0]
    m = np.int64(0)        # not a literal: one compile of _solve_small
    second = False
    for k in range(rows.shape[0]):
        if slide[k]:
            iw[m] = k
            m += 1
            _set_mode(model, pk, k, 0.0)
            if rd[k] == 2:
                second = True
    # the field at switch values 0 and the signals' derivatives along it
    fdx(t, x, pk, Y, U, W[0])
    for q in range(m):
        g0[q] = U[rows[iw[q]]]
    e = _step_scale(x, W[0])
    e = (t + e) - t
    _shift(x, W[0], e, W[1])
    fdx(t + e, W[1], pk, Y, U, W[2])
    for q in range(m):
        gd = (U[rows[iw[q]]] - g0[q]) / e
        # order 1: minus a = g'; order 2: the target -K1 g' - K0 g, minus
        # a (below)
        if rd[iw[q]] == 1:
            r[q] = -gd
        else:
            r[q] = -SLIDE_K1 * gd - SLIDE_K0 * g0[q]
    if second:
        # g'' = (curvature of g along (1, f)) + grad g . f', at values 0
        for i in range(nx):
            W[4, i] = (W[2, i] - W[0, i]) / e
        e3 = 1e3 * _step_scale(x, W[0])
        _shift(x, W[0], e3, W[3])
        fdx(t + e3, W[3], pk, Y, U, W[5])
        for q in range(m):
            F[q, 0] = U[rows[iw[q]]]
        _shift(x, W[0], -e3, W[3])
        fdx(t - e3, W[3], pk, Y, U, W[5])
        for q in range(m):
            F[q, 0] = (F[q, 0] - 2.0 * g0[q] + U[rows[iw[q]]]) / (e3 * e3)
        e2 = _step_scale(x, W[4])
        _shift(x, W[4], e2, W[3])
        fdx(t, W[3], pk, Y, U, W[5])
        for q in range(m):
            if rd[iw[q]] == 2:
                r[q] -= F[q, 0] + (U[rows[iw[q]]] - g0[q]) / e2
    for j in range(m):
        _set_mode(model, pk, iw[j], 1.0)
        fdx(t, x, pk, Y, U, W[5])
        # order 1: grad g . (f_j - f_0)
        for i in range(nx):
            W[6, i] = W[5, i] - W[0, i]
        e1 = _step_scale(x, W[6])
        _shift(x, W[6], e1, W[3])
        fdx(t, W[3], pk, Y, U, W[7])
        for q in range(m):
            B[q, j] = (U[rows[iw[q]]] - g0[q]) / e1
        if second:
            # order 2: grad g . (f_j' - f_0'), f' along the field itself
            ej = _step_scale(x, W[5])
            ej = (t + ej) - t
            _shift(x, W[5], ej, W[3])
            fdx(t + ej, W[3], pk, Y, U, W[7])
            for i in range(nx):
                W[8, i] = (W[7, i] - W[5, i]) / ej - W[4, i]
            e2 = _step_scale(x, W[8])
            _shift(x, W[8], e2, W[3])
            fdx(t, W[3], pk, Y, U, W[7])
            for q in range(m):
                if rd[iw[q]] == 2:
                    B[q, j] = (U[rows[iw[q]]] - g0[q]) / e2
        _set_mode(model, pk, iw[j], 0.0)
    ok = _solve_small(B, r, m)
    for j in range(m):
        v = r[j] if ok else 0.0
        sig[iw[j]] = v
        _set_mode(model, pk, iw[j], min(1.0, max(-1.0, v)))
    fdx(t, x, pk, Y, U, dx)
    return ok


# _rhs and _phi are inlined: a call increfs and decrefs every array of the
# tuples it is passed (model, st, ws: ~20, atomics, the model's shared by
# every thread of a batch), and locating one switch calls _phi ~12 times
# (with _metric_add inlined too, measured 6 % more runs per second for the
# Fig. 3 lanes and 8 % for one run per thread at the defaults)
@njit(cache=True, error_model="numpy", inline="always")
def _rhs(model, t, x, pk, st, ws, nslide, dx):
    """The field: the diagram's own, or the sliding one while switches
    slide.  ``U`` holds the inputs at (t, x) afterwards."""
    if nslide == 0:
        model[0](t, x, pk, ws[0], ws[1], dx)
        return True
    return _slide_rhs(model, t, x, pk, st, ws, dx)


@njit(cache=True, error_model="numpy")
def _sample(model, t, x, pk, st, ws, nslide, yo, ro, yb):
    """Outputs ``yo`` at (t, x) and the mean-square ripple ``ro`` an ideal
    relay adds to them while switches slide; ``U`` holds the inputs
    afterwards.  False if a sliding solve failed."""
    feval = model[1]
    fout = model[2]
    mode, sig, slide, band, gs, rd = st
    Y, U, V = ws[0], ws[1], ws[9]
    for i in range(yo.shape[0]):
        ro[i] = 0.0
    if nslide == 0:
        feval(t, x, pk, Y, U, V[0])
        fout(Y, yo)
        return True
    ok = _slide_rhs(model, t, x, pk, st, ws, V[0])
    feval(t, x, pk, Y, U, V[0])
    fout(Y, yo)
    # outputs are affine in each switch value: dy/dsigma from one more
    # evaluation per sliding switch
    for k in range(slide.shape[0]):
        if slide[k]:
            v = min(1.0, max(-1.0, sig[k]))
            _set_mode(model, pk, k, v + 1.0)
            feval(t, x, pk, Y, U, V[0])
            fout(Y, yb)
            _set_mode(model, pk, k, v)
            for i in range(yo.shape[0]):
                d = yb[i] - yo[i]
                ro[i] += d * d * (1.0 - v * v)
    feval(t, x, pk, Y, U, V[0])
    return ok
'''

_EVENTS = '''
@njit(cache=True, error_model="numpy", inline="always")
def _margin(g, st, hyst):
    """How far the nearest switch is from switching: ``mode * signal`` for
    locked switches, ``1 - |equivalent value|`` for sliding ones; negative
    once one has switched.  A switch locked on a side its signal has not
    reached yet (just after sliding ends, or after a decision on a drift
    of rounding size) tolerates ``band`` to the wrong side."""
    mode, sig, slide, band, gs, rd = st
    v = np.inf
    for k in range(g.shape[0]):
        if slide[k]:
            w = 1.0 - abs(sig[k])
        elif mode[k] == 0.0:        # at rest on zero: until it leaves
            w = hyst - abs(g[k])
        else:
            w = mode[k] * g[k]
            if w < 0.0 and w >= -band[k]:
                w = 0.0
        v = min(v, w)
    return v


@njit(cache=True, error_model="numpy")
def _derivs(model, k, t, x, g, pk, st, ws, nslide):
    """Derivatives of switch k's signal ``g`` at (t, x) with the switch at -1
    and at +1.  Their difference comes from a difference along the change
    of the field, so it is exactly zero when the signal does not feel the
    switch directly (relative degree two or more: it cannot slide)."""
    fdx = model[0]
    rows = model[3]
    Y, U, V = ws[0], ws[1], ws[9]
    nx = x.shape[0]
    _set_mode(model, pk, k, -1.0)
    _rhs(model, t, x, pk, st, ws, nslide, V[0])
    e = _step_scale(x, V[0])
    e = (t + e) - t
    _shift(x, V[0], e, V[1])
    fdx(t + e, V[1], pk, Y, U, V[2])
    dm = (U[rows[k]] - g) / e
    _set_mode(model, pk, k, 1.0)
    _rhs(model, t, x, pk, st, ws, nslide, V[2])
    for i in range(nx):
        V[2, i] -= V[0, i]
    e = _step_scale(x, V[2])
    _shift(x, V[2], e, V[1])
    fdx(t, V[1], pk, Y, U, V[0])
    return dm, dm + (U[rows[k]] - g) / e


@njit(cache=True, error_model="numpy")
def _log(EV, n, t, k, kind):
    if n < EV.shape[0]:
        EV[n, 0] = t
        EV[n, 1] = k
        EV[n, 2] = kind
    return n + 1


@njit(cache=True, error_model="numpy")
def _second_derivs(model, k, value, t, x, g, pk, st, ws, nslide):
    """First and second derivative of switch k's signal ``g`` at (t, x)
    with the switch held at ``value`` (for a signal whose first derivative
    does not feel the switch)."""
    fdx = model[0]
    rows = model[3]
    Y, U, V = ws[0], ws[1], ws[9]
    nx = x.shape[0]
    _set_mode(model, pk, k, value)
    _rhs(model, t, x, pk, st, ws, nslide, V[0])
    e = _step_scale(x, V[0])
    e = (t + e) - t
    _shift(x, V[0], e, V[1])
    _rhs(model, t + e, V[1], pk, st, ws, nslide, V[2])
    gdot = (U[rows[k]] - g) / e
    # grad g . f' (f' the field's derivative along itself) ...
    for i in range(nx):
        V[3, i] = (V[2, i] - V[0, i]) / e
    e2 = _step_scale(x, V[3])
    _shift(x, V[3], e2, V[1])
    fdx(t, V[1], pk, Y, U, V[4])
    gdd = (U[rows[k]] - g) / e2
    # ... plus the curvature of g along (1, f)
    e3 = 1e3 * _step_scale(x, V[0])
    _shift(x, V[0], e3, V[1])
    fdx(t + e3, V[1], pk, Y, U, V[4])
    gp = U[rows[k]]
    _shift(x, V[0], -e3, V[1])
    fdx(t - e3, V[1], pk, Y, U, V[4])
    return gdot, gdd + (gp - 2.0 * g + U[rows[k]]) / (e3 * e3)


@njit(cache=True, error_model="numpy")
def _decide(model, k, t, x, g, pk, st, ws, nslide, EV, nev, heading, hyst,
            excursion):
    """Set switch k, whose signal ``g`` is at zero, where the field takes
    it: the side both fields point to, sliding if they point at each
    other, ``heading`` if they point apart.  A signal whose derivative does
    not feel the switch (both fields give the same one) slides at order 2
    once its excursions between crossings are below ``excursion`` (what
    the integration tolerances resolve) and its second derivatives point at
    each other: the crossings then accumulate at this instant (a Zeno
    point).  Returns (sliding, events)."""
    mode, sig, slide, band, gs, rd = st
    dm, dp = _derivs(model, k, t, x, g, pk, st, ws, nslide)
    band[k] = 0.0
    if dp < 0.0 and dm > 0.0:
        slide[k] = True
        rd[k] = 1
        return nslide + 1, _log(EV, nev, t, k, 1.0)
    if dp == dm:
        gd_m, gdd_m = _second_derivs(model, k, -1.0, t, x, g, pk, st, ws,
                                     nslide)
        gd_p, gdd_p = _second_derivs(model, k, 1.0, t, x, g, pk, st, ws,
                                     nslide)
        least = min(abs(gdd_m), abs(gdd_p))
        if gdd_p < 0.0 and gdd_m > 0.0 and \
                gd_m * gd_m <= 2.0 * least * excursion:
            slide[k] = True
            rd[k] = 2
            return nslide + 1, _log(EV, nev, t, k, 1.0)
        if g == 0.0 and dp == 0.0 and gd_m == 0.0 and gd_p == 0.0 \
                and gdd_m == 0.0 and gdd_p == 0.0:
            # at rest on zero whatever the switch (an input held at 0): the
            # sign of 0, as computed, until the signal leaves zero
            mode[k] = 0.0
            _set_mode(model, pk, k, 0.0)
            return nslide, _log(EV, nev, t, k, 0.0)
    if dp >= 0.0 and dm >= 0.0 and (dp > 0.0 or dm > 0.0):
        mode[k] = 1.0
    elif dp <= 0.0 and dm <= 0.0 and (dp < 0.0 or dm < 0.0):
        mode[k] = -1.0
    else:
        mode[k] = heading
    if mode[k] * g < 0.0:
        # heading for a side the signal has not reached (it is off by a
        # rounding-size drift): tolerate that until it gets there
        band[k] = 2.0 * abs(g) + hyst
    _set_mode(model, pk, k, mode[k])
    return nslide, _log(EV, nev, t, k, 0.0)


@njit(cache=True, error_model="numpy")
def _apply(model, t, x, pk, st, ws, nslide, EV, nev, hyst, excursion):
    """Switch what has switched at the located instant (t, x): a sliding
    switch whose equivalent value has reached +-1 locks at that sign (its
    field is tangent there, so it is not decided again at this instant); a
    locked switch whose signal has changed sign is decided by
    :func:`_decide`.  Returns (number sliding, events, solvable)."""
    mode, sig, slide, band, gs, rd = st
    ok = _rhs(model, t, x, pk, st, ws, nslide, ws[9][0])
    _signals(model, ws[1], gs)
    left = ws[8]        # which switches left sliding here
    nleft = 0
    for k in range(gs.shape[0]):
        if slide[k] and abs(sig[k]) >= 1.0:
            slide[k] = False
            rd[k] = 0
            nslide -= 1
            mode[k] = 1.0 if sig[k] > 0.0 else -1.0
            _set_mode(model, pk, k, mode[k])
            band[k] = 2.0 * abs(gs[k]) + hyst
            nev = _log(EV, nev, t, k, 2.0)
            left[nleft] = k
            nleft += 1
    for k in range(gs.shape[0]):
        if slide[k]:
            continue
        just_left = False
        for j in range(nleft):
            if left[j] == k:
                just_left = True
        if just_left:
            continue
        if mode[k] == 0.0:
            if abs(gs[k]) > hyst:
                nslide, nev = _decide(model, k, t, x, gs[k], pk, st, ws,
                                      nslide, EV, nev,
                                      1.0 if gs[k] > 0.0 else -1.0, hyst,
                                      excursion)
            continue
        w = mode[k] * gs[k]
        if w < 0.0 and w < -band[k]:
            nslide, nev = _decide(model, k, t, x, gs[k], pk, st, ws, nslide,
                                  EV, nev, -mode[k], hyst, excursion)
    return nslide, nev, ok


@njit(cache=True, error_model="numpy")
def _start_modes(model, t, x, pk, st, ws, EV):
    """Lock every switch on the side its signal starts on; one whose signal
    starts at zero is decided as at an event.  Returns (sliding, events)."""
    mode, sig, slide, band, gs, rd = st
    model[0](t, x, pk, ws[0], ws[1], ws[9][0])
    _signals(model, ws[1], gs)
    for k in range(gs.shape[0]):
        mode[k] = 1.0 if gs[k] >= 0.0 else -1.0
        _set_mode(model, pk, k, mode[k])
    nslide = np.int64(0)   # not literals (see _integrate)
    nev = np.int64(0)
    for k in range(gs.shape[0]):
        if gs[k] == 0.0:
            nslide, nev = _decide(model, k, t, x, 0.0, pk, st, ws, nslide,
                                  EV, nev, 1.0, 0.0, 0.0)
    return nslide, nev


@njit(cache=True, error_model="numpy", inline="always")
def _phi(model, th, t, h, x, Q, xd, pk, st, ws, nslide, hyst):
    _dense(x, Q, th, xd)
    _rhs(model, t + th * h, xd, pk, st, ws, nslide, ws[9][0])
    _signals(model, ws[1], st[4])
    return _margin(st[4], st, hyst)


@njit(cache=True, error_model="numpy")
def _locate(model, a, b, t, h, x, Q, xd, pk, st, ws, nslide, hyst):
    """First instant in [a, b] (fractions of the step) where a switch has
    switched: Illinois' regula falsi on the margin, to 1e-12 relative in
    time.  Returns the end of the final bracket (already switched)."""
    fa = _phi(model, a, t, h, x, Q, xd, pk, st, ws, nslide, hyst)
    if fa < 0.0:
        return a
    fb = _phi(model, b, t, h, x, Q, xd, pk, st, ws, nslide, hyst)
    if not fb < 0.0:
        return b
    tol = 1e-12 * max(1.0, abs(t)) / h
    side = 0
    for _ in range(200):
        if b - a <= tol:
            break
        c = b - fb * (b - a) / (fb - fa)
        if not (a < c < b):
            c = 0.5 * (a + b)
        fc = _phi(model, c, t, h, x, Q, xd, pk, st, ws, nslide, hyst)
        if fc < 0.0:
            b = c
            fb = fc
            if side == -1:
                fa *= 0.5
            side = -1
        else:
            a = c
            fa = fc
            if side == 1:
                fb *= 0.5
            side = 1
    return b
'''

SOURCE = _CONSTANTS + _SWITCHING + _EVENTS
