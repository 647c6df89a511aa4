"""Switching functions of the sliding-mode laws.

All functions act elementwise and are written in the numpy subset numba
compiles, so blocks can call them from their kernel functions.  The kind is
an integer code so that it can live in a block's packed parameter array.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["SIGN", "TANH", "SATURATION", "KINDS", "kind_code", "switch",
           "switch_value", "sign", "sign_value", "locked_sign"]

SIGN = 0
TANH = 1
SATURATION = 2
KINDS = {"sign": SIGN, "tanh": TANH, "saturation": SATURATION, "sat": SATURATION}


def kind_code(kind) -> int:
    """Integer code of a switching kind given by name or code.

    Raises
    ------
    ValueError
        If ``kind`` is not one of ``'sign'``, ``'tanh'``, ``'saturation'``.
    """
    if isinstance(kind, str):
        try:
            return KINDS[kind.lower()]
        except KeyError:
            pass
    elif kind in (SIGN, TANH, SATURATION):
        return int(kind)
    raise ValueError(
        f"switching kind {kind!r} is not one of 'sign', 'tanh', 'saturation'")


def sign(y):
    """Signum with sign(0) = 0, elementwise (the paper's definition)."""
    return np.sign(y)


def switch(y, kind, eta, phi):
    """Elementwise switching function.

    Parameters
    ----------
    y : ndarray
        Argument.
    kind : int or str
        ``SIGN``: sign(y) with sign(0) = 0; ``TANH``: tanh(eta * y);
        ``SATURATION``: clip(y / phi, -1, 1) (boundary layer of width phi).
    eta : float
        Slope of tanh at zero (used by ``TANH`` only).
    phi : float
        Boundary-layer width (used by ``SATURATION`` only).

    Returns
    -------
    ndarray
        Values in [-1, 1].
    """
    # One definition: the scalar form the block kernels use.
    return np.vectorize(switch_value, otypes=[float])(
        np.asarray(y, dtype=float), kind_code(kind), eta, phi)


def sign_value(v):
    """Scalar signum with sign(0) = 0; NaN stays NaN."""
    if v > 0.0:
        return 1.0
    if v < 0.0:
        return -1.0
    return v * 0.0      # 0 for 0, NaN for NaN


def locked_sign(v, mode):
    """``sign(v)``, or the switch's locked value ``mode`` unless it is NaN.

    The compiled engine's adaptive methods lock a switch between located
    zero crossings of ``v`` (``mode`` = +1 or -1) and while ``v`` slides on
    zero (``mode`` = the equivalent value in [-1, 1]); elsewhere the mode
    slot is NaN and the sign is computed (see
    :mod:`smtrack_blocks.framework.contract`).
    """
    if mode == mode:
        return mode
    return sign_value(v)


def switch_value(v, kind, eta, phi):
    """Scalar form of :func:`switch`, for allocation-free block kernels."""
    if kind == SIGN:
        return sign_value(v)
    if kind == TANH:
        return math.tanh(eta * v)
    r = v / phi
    if r > 1.0:
        return 1.0
    if r < -1.0:
        return -1.0
    return r
