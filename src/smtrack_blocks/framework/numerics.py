"""Default simulation settings of both engines, and the companion run.

Why these defaults (``benchmarks/convergence_map.py``: 54 points of the
parameter box users sweep, against a reference converged to 1e-10; the
figures are on the numerics page of the documentation):

* A fixed step puts every switch of ``sign`` on the step grid, a
  first-order error at each crossing: RK4 at 1 ms, the old default, was
  within 2 % of the converged figures on fewer than half of the points (12 %
  off at a mass of 0.75 on Fig. 3; unstable where the law's gain eta u0 / M
  exceeds ~3000/s).
* The compiled engine's adaptive methods lock the switches and locate
  their crossings (see :mod:`smtrack_blocks.compiled.integrators.c_library`), so the
  steps follow the smooth field between crossings.  ``DEFAULTS`` gives the
  cheapest method and tolerances whose figures were within 2 % everywhere
  the loop has a converged value.
* python-control's solvers cannot lock the switches, and none of its
  settings is within 2 % everywhere in bounded time
  (``benchmarks/python_control_settings.py``): LSODA at rtol 1e-6 was
  within 0.25 % on the filtered loops (all eight figures) but took 116 s on
  a stiff one and did not finish Fig. 1 (law (7) slides) in 10 minutes;
  RK45 at rtol 1e-6 took 17 minutes there and was 9 % off at a mass of
  0.75; RK23 at 1e-5 was 10 % off.  So that engine keeps fixed-step RK4 at 1 ms, which never stalls, and
  its half-step error estimate says where it is not converged (9 % at a
  mass of 0.75, unstable where eta u0 / M exceeds ~3000/s).

Every figure carries an error estimate from a *companion* run of the same
diagram (:func:`companion`): a tolerance ``COMPANION_FACTOR`` times looser
for an adaptive method, half the step for a fixed one.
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
    if method is None:
        method = d_method
    if is_fixed(method):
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
