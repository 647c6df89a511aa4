"""Vectorisable ``tanh``, ``exp``, ``sin`` and ``cos`` for lane loops.

numba lowers ``math.tanh`` and friends to calls into libm, and a call in a
loop body keeps LLVM's loop vectoriser from packing the loop over the
innermost "lane" axis of a batch into SIMD registers (LLVM may still write
``llvm.tanh.v4f64``, which the backend splits into four scalar calls).
The functions here use only float64 arithmetic (their polynomials with
:func:`.fma.fma`, one fused multiply-add per step), comparisons, ``abs``,
``math.copysign`` and a float64 <-> int64 reinterpretation: no calls, no
tables (a gather keeps the loop scalar) and no branches beyond
``a if c else b`` selects, which LLVM turns into vector blends.  A numba
loop ``for j in range(L): out[j] = vtanh(x[j])`` then compiles to
``<4 x double>`` code on AVX2.

They are plain functions, self-contained (no calls to each other: the
engine jits plain functions itself, and a plain helper would be an
untyped global to numba; :func:`.fma.fma` is a numba function, so
importing this module imports numba).
Callers must let numba inline them (the engine's ``inline="always"``):
``vexp`` and ``vtanh`` are beyond LLVM's own inlining threshold, and a
call left in the loop keeps it scalar.

Two tricks stand in for integer operations:

* rounding to the nearest integer as ``(t + 1.5 * 2**52) - 1.5 * 2**52``,
  exact for ``|t| < 2**51`` in round-to-nearest float64 arithmetic;
* ``2**k`` for an integral ``k`` in [-1022, 1023]: the low bits of
  ``k + 1.5 * 2**52``, viewed as an int64, are ``k``, so
  ``((bits + 1023) & 2047) << 52`` viewed as a float64 is ``2**k`` --
  64-bit integer add, and, shift, which AVX2 has (``<4 x i64>``).

Both rely on IEEE evaluation in program order, so compile the callers
without ``fastmath`` (reassociation would fold the rounding constant
away).  The engine's kernels use ``error_model="numpy"`` and no fastmath.

The coefficients are Taylor coefficients (``exp`` and ``tanh`` share
those of ``e**r``; ``sin``, ``cos``), each an exact rational rounded
once; ``tests/compiled/mathlib/test_vmath.py`` re-derives them with
:mod:`fractions` and checks them.
"""

import math

import numpy as np

from .fma import fma

__all__ = ["vtanh", "vexp", "vsin", "vcos"]

# Round-to-nearest-integer constant: adding it leaves no fraction bits.
_ROUND = 6755399441055744.0            # 1.5 * 2**52
_NAN = math.nan

# ---------------------------------------------------------------- exp ----
_LOG2E = 1.4426950408889634
# ln 2 split so that k * _LN2_HI is exact for |k| < 2**21 (32-bit head).
_LN2_HI = 0.6931471806019545           # 0x1.62e42ff000000p-1
_LN2_LO = -4.2009150726810846e-11      # ln 2 - _LN2_HI
# Clamps: above 710 the result is inf, below -746 it is 0; clamping maps
# +-inf onto finite arguments so that no inf - inf NaN appears.
_EXP_HI = 710.0
_EXP_LO = -746.0

# Taylor coefficients 1/n! of e**r; for |r| <= ln(2)/2 the first omitted
# term r**14/14! is below 5e-18.
_E2 = 1.0 / 2.0
_E3 = 1.0 / 6.0
_E4 = 1.0 / 24.0
_E5 = 1.0 / 120.0
_E6 = 1.0 / 720.0
_E7 = 1.0 / 5040.0
_E8 = 1.0 / 40320.0
_E9 = 1.0 / 362880.0
_E10 = 1.0 / 3628800.0
_E11 = 1.0 / 39916800.0
_E12 = 1.0 / 479001600.0
_E13 = 1.0 / 6227020800.0

# --------------------------------------------------------------- tanh ----
# tanh(20) rounds to 1 (it does from 19.06 on); clamping keeps e**(2|x|)
# finite, so that the quotient is 1.0 and never inf/inf.
_TANH_CLAMP = 20.0

# ------------------------------------------------------------ sin/cos ----
_TWO_OVER_PI = 0.6366197723675814
# pi/2 = _PIO2_1 + _PIO2_2 + _PIO2_3 + _PIO2_4 + O(2**-160).  The first three
# have at most 33 significant bits, so k * _PIO2_i is exact for |k| < 2**20,
# that is for |x| below _SIN_EXACT = 2**20 * pi/2.
_PIO2_1 = 1.5707963267341256           # 0x1.921fb54400000p+0
_PIO2_2 = 6.077100506303966e-11        # 0x1.0b4611a600000p-34
_PIO2_3 = 2.0222662487111665e-21       # 0x1.3198a2e000000p-69
_PIO2_4 = 8.4784276603689e-32          # 0x1.b839a252049c1p-104
_SIN_EXACT = 1647099.3291652855        # 2**20 * pi/2 (documentation, tests)
# From here on the reduction has no correct digits left (ulp(x) >= 1/4).
_SIN_LIMIT = 1125899906842624.0        # 2**50

# Taylor coefficients for |r| <= pi/4 (+ rounding): the first omitted terms
# are r**19/19! < 1e-19 (sin) and r**18/18! < 3e-18 (cos).
_S1 = -1.0 / 6.0
_S2 = 1.0 / 120.0
_S3 = -1.0 / 5040.0
_S4 = 1.0 / 362880.0
_S5 = -1.0 / 39916800.0
_S6 = 1.0 / 6227020800.0
_S7 = -1.0 / 1307674368000.0
_S8 = 1.0 / 355687428096000.0
_C1 = -1.0 / 2.0
_C2 = 1.0 / 24.0
_C3 = -1.0 / 720.0
_C4 = 1.0 / 40320.0
_C5 = -1.0 / 3628800.0
_C6 = 1.0 / 479001600.0
_C7 = -1.0 / 87178291200.0
_C8 = 1.0 / 20922789888000.0


def vexp(x):
    """Exponential, written so that a loop calling it vectorises.

    Cody-Waite reduction ``x = k ln2 + r`` with ``k`` rounded by the
    ``1.5 * 2**52`` trick and ``|r| <= ln(2)/2``, a degree-13 Taylor
    polynomial for ``e**r``, and ``2**k`` applied as two factors
    ``2**k1 * 2**k2`` (``k1 = round(k/2)``) written into the exponent
    field, so that a subnormal result is rounded once and ``k = 1024``
    overflows only in the last product.

    Parameters
    ----------
    x : float
        Argument.

    Returns
    -------
    float
        ``e**x``.

    Notes
    -----
    Accuracy against ``np.exp``: relative error below 1e-15 (measured
    2.2e-16, 1 ulp, on 6e6 points) on ``[-708.39, 709.78]``, where the
    result is a normal float.  Between -745.13 and -708.39 the result is
    subnormal and its absolute error is at most 1 unit of the last
    subnormal place (4.9e-324) beyond the error inherited from ``e**r``,
    i.e. relative accuracy degrades like that of any subnormal.
    ``exp(x) = inf`` for ``x > 709.79``, ``0.0`` below about -745.13,
    ``exp(+inf) = inf``, ``exp(-inf) = 0``, ``exp(+-0) = 1``, NaN gives
    NaN.
    """
    # Clamp with comparisons that are false for NaN, so NaN passes through.
    x = _EXP_HI if x > _EXP_HI else x
    x = _EXP_LO if x < _EXP_LO else x
    k = (x * _LOG2E + _ROUND) - _ROUND            # |k| <= 1076, integral
    r = (x - k * _LN2_HI) - k * _LN2_LO           # first product exact
    # Estrin's scheme: its short dependency chain lets the core overlap
    # loop iterations (Horner's was 30% slower); small terms summed first.
    r2 = r * r
    r4 = r2 * r2
    y = 1.0 + (r + fma(r2, fma(r, _E3, _E2), fma(
        r4 * r4, fma(r4, fma(r, _E13, _E12),
                     fma(r2, fma(r, _E11, _E10), fma(r, _E9, _E8))),
        r4 * fma(r2, fma(r, _E7, _E6), fma(r, _E5, _E4)))))
    # 2**k = 2**k1 * 2**k2 with |k1|, |k2| <= 539, both normal floats, so
    # the first product is exact and only the second can round (once, for
    # a subnormal result) or overflow.  k1 + _ROUND comes out of the same
    # rounding trick; its low bits hold k1, which becomes the exponent field.
    h = k * 0.5 + _ROUND                          # = k1 + _ROUND
    k2 = k - (h - _ROUND)
    s1 = np.int64(((np.float64(h).view(np.int64) + 1023) & 2047) << 52)
    s2 = np.int64(((np.float64(k2 + _ROUND).view(np.int64) + 1023) & 2047)
                  << 52)
    return (y * s1.view(np.float64)) * s2.view(np.float64)


def vtanh(x):
    """Hyperbolic tangent, written so that a loop calling it vectorises.

    ``tanh(|x|) = m / (m + 2)`` with ``m = e**u - 1``, ``u = 2|x|``
    (``|x|`` clamped to 20, where tanh is 1.0), and the sign of ``x``
    copied on.  ``m`` comes from the reduction of :func:`vexp`,
    ``u = k ln2 + r``: ``m = 2**k q + (2**k - 1)`` with ``q = e**r - 1``
    from the Taylor polynomial without its constant term, so that no
    ``e - 1`` cancels for small ``|x|`` (``k = 0`` there and ``m = q``).
    One formula for all reals, one division.

    Parameters
    ----------
    x : float
        Argument.

    Returns
    -------
    float
        ``tanh(x)``.

    Notes
    -----
    Accuracy against ``np.tanh`` over all reals: relative error below 1e-15
    (measured 4.8e-16, 3 ulp, on 2e7 points).  Near 0 the result is
    relative-accurate down to the subnormals, where ``tanh(x) = x``
    exactly; ``tanh(+-0) = +-0``.  ``|x| >= 19.07`` gives exactly
    ``+-1.0``, ``tanh(+-inf) = +-1``, NaN gives NaN.

    An earlier form selected a Padé approximant for ``|x| < 0.625``
    against ``(e - 1) / (e + 1)``: as selects, every lane computed both.
    """
    ax = abs(x)
    u = 2.0 * (_TANH_CLAMP if ax > _TANH_CLAMP else ax)   # NaN stays NaN
    km = u * _LOG2E + _ROUND                      # = k + _ROUND, k in [0, 58]
    k = km - _ROUND
    r = (u - k * _LN2_HI) - k * _LN2_LO
    r2 = r * r
    r4 = r2 * r2
    q = r + fma(r2, fma(r, _E3, _E2), fma(
        r4 * r4, fma(r4, fma(r, _E13, _E12),
                     fma(r2, fma(r, _E11, _E10), fma(r, _E9, _E8))),
        r4 * fma(r2, fma(r, _E7, _E6), fma(r, _E5, _E4))))
    # s = 2**k written into the exponent field.  s * q is exact, and so is
    # s - 1 for k <= 53 (beyond, its rounding is far below m's last bit),
    # so m is rounded once; m >= 0.41 when k >= 1: little cancellation.
    s = np.int64(((np.float64(km).view(np.int64) + 1023) & 2047)
                 << 52).view(np.float64)
    m = s * q + (s - 1.0)
    return math.copysign(m / (m + 2.0), x)


def vsin(x):
    """Sine, written so that a loop calling it vectorises.

    Reduction ``x = k pi/2 + r``, ``|r| <= pi/4``, with ``pi/2`` in four
    parts (three of them with products by ``k`` exact) and the two
    leading subtractions done as error-free TwoSums, so that ``r`` is
    accurate to a relative 1e-16 even next to the zeros of sin.  Taylor
    polynomials for ``sin r`` and ``cos r`` (both are evaluated) and a
    select by ``k mod 4``.

    Parameters
    ----------
    x : float
        Argument.

    Returns
    -------
    float
        ``sin(x)``.

    Notes
    -----
    For ``|x| <= 2**20 pi/2 = 1.647e6`` the relative error is below 1e-15
    in all tests (measured 2.2e-16 against ``np.sin`` on 8e6 points;
    3.1e-16 before the fused multiply-adds),
    including next to the zeros ``n pi`` (1.5e-16 against a 110-digit
    reference at the doubles nearest to them): ``r`` carries an absolute
    error of about ``|k| 2**-157`` (< 1e-41) plus a relative 2**-53, and
    no double comes closer than about 4e-19 to a nonzero multiple of pi/2
    (for ``k = 0``, ``r = x`` exactly).  Beyond that, ``k * pi/2`` is
    rounded: the absolute error grows like ``|x| 2**-53`` (measured at
    most ``1.0 |x| 2**-53``), about the rounding error of ``x`` itself
    (at ``|x| = 1e9``: 1e-7), so relative accuracy is lost near the zeros
    first.  ``|x| >= 2**50`` (ulp(x) >= 1/4: no phase information left)
    returns NaN, as do ``+-inf`` and NaN.  ``sin(+-0) = +-0`` and tiny
    (also subnormal) ``x`` give ``x``.
    """
    k = (x * _TWO_OVER_PI + _ROUND) - _ROUND
    a = x - k * _PIO2_1                      # exact (Sterbenz)
    b = k * _PIO2_2                          # exact
    s = a - b
    t = s - a                                # TwoSum: a - b = s + e1
    e1 = (a - (s - t)) + (-b - t)
    c = k * _PIO2_3                          # exact
    s2 = s - c
    t = s2 - s                               # TwoSum: s - c = s2 + e2
    e2 = (s - (s2 - t)) + (-c - t)
    r = s2 + ((e1 + e2) - k * _PIO2_4)
    r = x if k == 0.0 else r                 # keeps -0.0 (s2 + 0.0 is +0)
    z = r * r
    z2 = z * z
    sn = fma(r * z, fma(z2 * z2, fma(z2, fma(z, _S8, _S7), fma(z, _S6, _S5)),
                        fma(z2, fma(z, _S4, _S3), fma(z, _S2, _S1))),
             r)                                              # Estrin
    # sin r has the sign of r; -0.0 + 0.0 would have lost it for r = -0.0.
    sn = math.copysign(sn, r)
    cs = fma(z, fma(z2 * z2, fma(z2, fma(z, _C8, _C7), fma(z, _C6, _C5)),
                    fma(z2, fma(z, _C4, _C3), fma(z, _C2, _C1))), 1.0)
    q = k - 4.0 * ((k * 0.25 + _ROUND) - _ROUND)   # k mod 4 in [-2, 2]
    v = cs if abs(q) == 1.0 else sn
    # sin: quadrants 0, 1, 2, 3 give s, c, -s, -c; q = -1 is quadrant 3.
    v = -v if (q < 0.0) | (q > 1.5) else v
    return _NAN if abs(x) >= _SIN_LIMIT else v


def vcos(x):
    """Cosine, written so that a loop calling it vectorises.

    The reduction and polynomials of :func:`vsin`, with the quadrant
    select shifted by one.

    Parameters
    ----------
    x : float
        Argument.

    Returns
    -------
    float
        ``cos(x)``.

    Notes
    -----
    As for :func:`vsin`: relative error below 1e-15 for
    ``|x| <= 2**20 pi/2 = 1.647e6``, next to the zeros ``(n + 1/2) pi``
    too; beyond, absolute error growing like ``|x| 2**-53``;
    ``|x| >= 2**50``, ``+-inf`` and NaN give NaN.  ``cos(+-0) = 1``.
    """
    k = (x * _TWO_OVER_PI + _ROUND) - _ROUND
    a = x - k * _PIO2_1
    b = k * _PIO2_2
    s = a - b
    t = s - a
    e1 = (a - (s - t)) + (-b - t)
    c = k * _PIO2_3
    s2 = s - c
    t = s2 - s
    e2 = (s - (s2 - t)) + (-c - t)
    r = s2 + ((e1 + e2) - k * _PIO2_4)
    z = r * r
    z2 = z * z
    sn = fma(r * z, fma(z2 * z2, fma(z2, fma(z, _S8, _S7), fma(z, _S6, _S5)),
                        fma(z2, fma(z, _S4, _S3), fma(z, _S2, _S1))),
             r)                                              # Estrin
    cs = fma(z, fma(z2 * z2, fma(z2, fma(z, _C8, _C7), fma(z, _C6, _C5)),
                    fma(z2, fma(z, _C4, _C3), fma(z, _C2, _C1))), 1.0)
    q = k - 4.0 * ((k * 0.25 + _ROUND) - _ROUND)
    v = sn if abs(q) == 1.0 else cs
    # cos: quadrants 0, 1, 2, 3 give c, -s, -c, s; q = -1 is quadrant 3.
    v = -v if (q > 0.5) | (q < -1.5) else v
    return _NAN if abs(x) >= _SIN_LIMIT else v
