"""Discontinuous functions whose switch the compiled engine can lock.

A user's block that calls ``np.sign``, ``abs``, ``min``/``max``,
``np.clip``, a comparison or an ``if`` on a signal is rewritten
(:mod:`smtrack_blocks.framework.discontinuities`) to call these functions instead.
Each takes the *mode* of its switch, a slot of the block's packed
parameters: NaN, and the function is the plain one (bit for bit); or the
value the engine's adaptive methods lock it to, +1 or -1 on either side of
a located crossing of the switching function, and a value in between while
the signal slides on it.  Every function is affine in the mode between
-1 and +1, so a sliding mode's value is Filippov's convex combination of
the two sides.

The switching function of each is named in its docstring: it is what the
engine watches for zero crossings.  Scalars only; plain Python that numba
compiles.
"""

from __future__ import annotations

import math

from .switch_functions import locked_sign

__all__ = ["sign", "absolute", "minimum", "maximum", "clip", "greater",
           "greater_equal", "less", "less_equal", "truth", "blend",
           "copysign", "heaviside"]


def sign(v, m):
    """``sign(v)`` (0 at 0); switching function ``v``."""
    return locked_sign(v, m)


def absolute(v, m):
    """``|v|``; switching function ``v``."""
    if m == m:
        return v * m
    return abs(v)


def minimum(a, b, m):
    """``min(a, b)``; switching function ``a - b``."""
    if m == m:
        if m <= -1.0:
            return a
        if m >= 1.0:
            return b
        return b + (a - b) * (0.5 - 0.5 * m)
    return min(a, b)


def maximum(a, b, m):
    """``max(a, b)``; switching function ``a - b``."""
    if m == m:
        if m >= 1.0:
            return a
        if m <= -1.0:
            return b
        return b + (a - b) * (0.5 + 0.5 * m)
    return max(a, b)


def clip(v, lo, hi, m_lo, m_hi):
    """``np.clip(v, lo, hi)``; switching functions ``v - lo`` and
    ``v - hi``."""
    return minimum(maximum(v, lo, m_lo), hi, m_hi)


def greater(a, b, m):
    """``a > b`` as 1.0 or 0.0; switching function ``a - b``."""
    if m == m:
        return 0.5 + 0.5 * m
    return 1.0 if a > b else 0.0


def greater_equal(a, b, m):
    """``a >= b`` as 1.0 or 0.0; switching function ``a - b``."""
    if m == m:
        return 0.5 + 0.5 * m
    return 1.0 if a >= b else 0.0


def less(a, b, m):
    """``a < b`` as 1.0 or 0.0; switching function ``a - b``."""
    if m == m:
        return 0.5 - 0.5 * m
    return 1.0 if a < b else 0.0


def less_equal(a, b, m):
    """``a <= b`` as 1.0 or 0.0; switching function ``a - b``."""
    if m == m:
        return 0.5 - 0.5 * m
    return 1.0 if a <= b else 0.0


def truth(c):
    """A condition that depends on no signal, as 1.0 or 0.0."""
    return 1.0 if c else 0.0


def blend(h, a, b):
    """``a`` where the indicator ``h`` is 1, ``b`` where it is 0, and
    ``h a + (1 - h) b`` in between (while a switch slides, or rests on
    its surface).  In between, a side that is not finite (a division the
    branch guards against) gives way to the other."""
    if h == 1.0:
        return a
    if h == 0.0:
        return b
    mixed = h * a + (1.0 - h) * b
    if mixed - mixed != 0.0:            # NaN or infinite
        if a - a == 0.0:
            return a
        if b - b == 0.0:
            return b
    return mixed


def copysign(a, v, m):
    """``math.copysign(a, v)``; switching function ``v``."""
    if m == m:
        return abs(a) * m
    return math.copysign(a, v)


def heaviside(v, h0, m):
    """``np.heaviside(v, h0)``; switching function ``v``."""
    if m == m:
        return 0.5 + 0.5 * m
    if v > 0.0:
        return 1.0
    if v < 0.0:
        return 0.0
    return h0
