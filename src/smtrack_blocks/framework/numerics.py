"""Default simulation settings of both engines, and the companion run.

``DEFAULTS`` holds each engine's default method, tolerances and output
spacing: on the compiled engine the adaptive ``RK45`` with located
switches (the cheapest setting whose figures were within 2 % of converged
ones everywhere the study of the documentation's numerics page looked);
on the python-control engine fixed-step RK4, which never stalls on a
switching loop.  Every figure carries an error estimate from a
*companion* run of the same diagram (:func:`companion`): a tolerance
``COMPANION_FACTOR`` times looser for an adaptive method, half the step
for a fixed one.
"""

from __future__ import annotations

__all__ = ["DEFAULTS", "COMPANION_FACTOR", "FIXED_METHODS",
           "ADAPTIVE_METHODS", "ADAPTIVE_SCHEMES", "OUTPUT_DT", "is_fixed",
           "default_settings", "companion"]

# The one registry of the integration methods every engine takes.
# Fixed steps, by name:
FIXED_METHODS = ("rk4", "heun", "euler")
# the compiled engine's adaptive schemes, in the order of the C library's
# method codes (SMT_DOPRI5 = 0, SMT_BS3 = 1)
ADAPTIVE_SCHEMES = ("dopri5", "bs3")
# a user's name of an adaptive method (scipy's where there is one) -> scheme
ADAPTIVE_METHODS = {"rk45": "dopri5", "dopri5": "dopri5", "rk23": "bs3",
                    "bs3": "bs3"}

# Spacing of the output grid of a horizon (and the step of a fixed method)
OUTPUT_DT = 1e-3

# engine -> (method, rtol, atol)
DEFAULTS = {
    "compiled": ("RK45", 1e-7, 1e-9),
    "python-control": ("rk4", None, None),
}

# An adaptive companion runs at COMPANION_FACTOR times the tolerances.
COMPANION_FACTOR = 10.0


def is_fixed(method: str) -> bool:
    """Whether ``method`` is one of the fixed-step methods."""
    return method.lower() in FIXED_METHODS


def default_settings(engine: str, method: str | None, rtol, atol) -> tuple:
    """``(method, rtol, atol)`` with the engine's defaults filled in.

    A method given without tolerances gets the engine's default
    tolerances if it is the default method, else solve_ivp's (1e-3, 1e-6)
    for python-control's own methods; fixed-step methods take none.
    """
    d_method, d_rtol, d_atol = DEFAULTS[engine]
    given = method
    if method is None:
        method = d_method
    if is_fixed(method):
        for name, value in (("rtol", rtol), ("atol", atol)):
            if value is not None:
                why = (f"method {method!r}" if given is not None else
                       f"the default method {method!r} of engine {engine!r}")
                raise ValueError(
                    f"parameter {name!r} = {value!r} has no effect: {why} "
                    f"is a fixed step, which no tolerance controls; give an "
                    f"adaptive method (method='RK45') or drop {name}")
        return method, None, None
    if method.lower() == d_method.lower():
        return (method, d_rtol if rtol is None else rtol,
                d_atol if atol is None else atol)
    return method, 1e-3 if rtol is None else rtol, \
        1e-6 if atol is None else atol


def companion(method: str, dt: float, rtol, atol) -> dict:
    """Settings of the run that estimates the error of ``(method, dt,
    rtol, atol)``: ``{'method', 'dt', 'rtol', 'atol', 'factor'}``.

    For a fixed step: half the step (a first-order error at each switch
    means the gap to it is about half the error; :mod:`.metrics` doubles
    it).  Adaptive: tolerances ``COMPANION_FACTOR`` times looser (its gap
    bounds the error of the tighter run).
    """
    if is_fixed(method):
        return {"method": method, "dt": dt / 2.0, "rtol": None,
                "atol": None, "factor": 2.0}
    return {"method": method, "dt": dt, "rtol": rtol * COMPANION_FACTOR,
            "atol": atol * COMPANION_FACTOR, "factor": 1.0}
