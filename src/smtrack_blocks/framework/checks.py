"""Argument checks shared across the package.

Each check names the parameter, the value and the rule it broke, and runs
before any work.  Numbers must be numbers: ``"0.1"`` and ``True`` are
refused, though ``float()`` would take them, because a string where a gain
belongs is a mistake upstream that a silent conversion would hide.
"""

from __future__ import annotations

import numbers

import numpy as np

__all__ = ["check_dimension", "check_integer", "check_nonnegative",
           "check_number", "check_positive", "check_seed", "check_vector", "number_array",
           "check_window", "check_memory", "available_memory",
           "MAX_DIMENSION"]


def check_integer(name: str, value, minimum: int = 1,
                  owner: str | None = None) -> int:
    """Return ``value`` as an int >= ``minimum`` or raise
    :class:`ValueError` naming the parameter, the value and the rule
    (booleans are not integers).  ``owner`` prefixes the message with the
    caller's name instead of ``parameter``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(
            value, numbers.Integral) or value < minimum:
        where = f"{owner}: {name}" if owner else f"parameter {name!r}"
        raise ValueError(f"{where} = {value!r} must be an integer >= "
                         f"{minimum}")
    return int(value)


# a block's dimension beyond this is a typo, not a pursuit: its labels
# alone would take the memory of the machine
MAX_DIMENSION = 10_000


def check_seed(name: str, seed) -> None:
    """Refuse a seed numpy's generators do not take (an integer >= 0, a
    sequence of them, a ``SeedSequence`` or a ``Generator``), naming it."""
    if seed is None or isinstance(seed, (np.random.SeedSequence,
                                         np.random.Generator)):
        return
    values = seed if isinstance(seed, (list, tuple)) else [seed]
    for value in values:
        if isinstance(value, (bool, np.bool_)) or not isinstance(
                value, numbers.Integral) or value < 0:
            raise ValueError(f"parameter {name!r} = {seed!r} must be an "
                             f"integer >= 0 (or a sequence of them, or a "
                             f"numpy SeedSequence or Generator)")


def check_dimension(n) -> int:
    """Return ``n`` as an int in ``[1, MAX_DIMENSION]`` or raise naming the
    rule."""
    if isinstance(n, (bool, np.bool_)) or not isinstance(
            n, numbers.Integral) or not 1 <= n <= MAX_DIMENSION:
        raise ValueError(f"dimension n = {n!r} must be an integer from 1 to "
                         f"{MAX_DIMENSION}")
    return int(n)


def _is_number(value) -> bool:
    if isinstance(value, np.ndarray):      # a 0-d array (a NamedSignal's)
        return value.ndim == 0 and value.dtype.kind in "fiu"
    return isinstance(value, numbers.Real) and not isinstance(
        value, (bool, np.bool_))


def check_number(name: str, value) -> float:
    """Return ``value`` as a float, or raise :class:`TypeError` if it is not
    a real number (strings and booleans are not)."""
    if not _is_number(value):
        raise TypeError(f"parameter {name!r} = {value!r} must be a number, "
                        f"not {type(value).__name__}")
    return float(value)


def check_positive(name: str, value) -> float:
    """Return ``value`` as a float > 0 or raise naming the rule."""
    v = check_number(name, value)
    if not np.isfinite(v) or v <= 0:
        raise ValueError(f"parameter {name!r} = {value!r} must be finite and > 0")
    return v


def check_nonnegative(name: str, value, what: str = "") -> float:
    """Return ``value`` as a finite float >= 0 or raise naming the rule
    (``what``, if given, says what the value is: ``'a bound on a norm'``)."""
    v = check_number(name, value)
    if not np.isfinite(v) or v < 0:
        raise ValueError(f"parameter {name!r} = {value!r} must be finite and "
                         f">= 0{f' ({what})' if what else ''}")
    return v


def number_array(label: str, value) -> np.ndarray:
    """``value`` as a float array, or :class:`TypeError` naming ``label``
    (e.g. ``"parameter 'mu'"``) if any element is not a real number."""
    try:
        arr = np.asarray(value)
    except ValueError:           # ragged nesting
        raise TypeError(f"{label} = {value!r} must be a number or array of "
                        f"numbers") from None
    kind = arr.dtype.kind
    if kind == "O":
        ok = all(_is_number(v) for v in arr.reshape(-1))
    else:
        ok = kind in "iuf"
    if not ok:
        raise TypeError(f"{label} = {value!r} must be a number or array of "
                        f"numbers")
    return arr.astype(float)


def check_vector(name: str, value, n: int) -> np.ndarray:
    """Return ``value`` broadcast to shape (n,) or raise naming the rule."""
    arr = number_array(f"parameter {name!r}", value)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(
            f"parameter {name!r} has shape {arr.shape}; dimension n = {n} "
            f"needs a scalar or shape ({n},)")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"parameter {name!r} = {arr!r} must be finite")
    return arr


def check_window(window, horizon, window_name: str = "window",
                 horizon_name: str = "horizon") -> float:
    """``window`` as a float in ``(0, horizon)``.

    A steady-state window as long as the run would average the transient
    from the initial state and call it the steady state (a run of 20 s with
    the 20 s window reported the starting distance), so it is an error.
    The horizon is checked first, so that its own mistake is named.
    """
    horizon = check_positive(horizon_name, horizon)
    window = check_positive(window_name, window)
    if window >= horizon:
        raise ValueError(
            f"parameter {window_name!r} = {window:g} must be shorter than "
            f"{horizon_name} = {horizon:g} (the steady state is the last "
            f"{window_name} seconds of the run, after the transient)")
    return window


def available_memory() -> int:
    """Bytes of memory available to a new allocation now (psutil's
    ``available``: free plus reclaimable cache)."""
    import psutil

    return int(psutil.virtual_memory().available)


def check_memory(nbytes: float, what: str, fix: str,
                 fraction: float = 0.8) -> None:
    """Refuse, before allocating, a request for more than ``fraction`` of
    the available memory.

    Parameters
    ----------
    nbytes : float
        Bytes the request needs.
    what : str
        What the memory is for (named in the message).
    fix : str
        What the user can change.
    """
    available = available_memory()
    if not nbytes <= fraction * available:
        raise MemoryError(
            f"{what} needs {nbytes / 2**30:.3g} GiB but this machine has "
            f"{available / 2**30:.3g} GiB available (limit: {fraction:.0%} "
            f"of it); {fix}")
