"""Argument checks shared by the block factories."""

from __future__ import annotations

import numbers

import numpy as np


def check_dimension(n) -> int:
    """Return ``n`` as an int >= 1 or raise naming the rule."""
    if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 1:
        raise ValueError(f"dimension n = {n!r} must be an integer >= 1")
    return int(n)


def check_positive(name: str, value) -> float:
    """Return ``value`` as a float > 0 or raise naming the rule."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"parameter {name!r} = {value!r} must be a number") from None
    if not np.isfinite(v) or v <= 0:
        raise ValueError(f"parameter {name!r} = {value!r} must be finite and > 0")
    return v


def check_vector(name: str, value, n: int) -> np.ndarray:
    """Return ``value`` broadcast to shape (n,) or raise naming the rule."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(
            f"parameter {name!r} has shape {arr.shape}; dimension n = {n} "
            f"needs a scalar or shape ({n},)")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"parameter {name!r} = {arr!r} must be finite")
    return arr
