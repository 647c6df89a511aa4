"""Arguments of a simulation, validated before any run.

Both engines take the same arguments with the same rules: time points
(a horizon or an array; on the step grid for a fixed step; python-control's
rules for a discrete-time system), external inputs with python-control's
meaning of ``U``, initial states (an FMU block's own by default),
parameter overrides (every key must belong to a block) and adaptive
tolerances.  They live here, below :mod:`smtrack_blocks.simulation.runs` and
:mod:`smtrack_blocks.compiled`, which both import them; a bad value gets a
``ValueError``/``TypeError`` naming the parameter, the value and the rule.
"""

from __future__ import annotations

import inspect
import numbers
import warnings
from typing import Mapping

import control as ct
import numpy as np

from . import fixed_step_solvers
from .checks import check_memory, check_positive, number_array
from .contract import holds_instance

__all__ = ["time_grid", "evaluation_times", "is_discrete", "discrete_times",
           "check_discrete_method",
           "check_inputs", "check_params", "check_initial_state",
           "default_initial_state", "check_tolerances",
           "check_step_budget", "either", "refuse_old_argument_order",
           "warn_shared_defaults", "sized_inputs", "leaf_blocks",
           "MIN_RTOL", "MAX_STEPS"]


def time_grid(horizon: float, dt: float, t0: float = 0.0) -> np.ndarray:
    """Step grid ``t0, t0 + dt, ..., t0 + horizon`` (horizon a multiple of dt)."""
    if not (np.isfinite(horizon) and horizon > 0):
        raise ValueError(f"parameter 'horizon' = {horizon!r} must be finite "
                         f"and > 0")
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"parameter 'dt' = {dt!r} must be finite and > 0")
    steps = int(round(horizon / dt))
    if steps < 1 or abs(steps * dt - horizon) > 1e-9 * max(1.0, horizon):
        raise ValueError(f"parameter 'horizon' = {horizon} must be a whole "
                         f"number of steps dt = {dt}")
    return t0 + dt * np.arange(steps + 1)


def evaluation_times(timepts, dt: float, method: str) -> np.ndarray:
    """Validated evaluation times from a horizon or an array.

    Parameters
    ----------
    timepts : float or array_like
        A horizon in seconds (then the grid of step ``dt``) or increasing,
        finite times (on the step grid for a fixed-step method).
    dt : float
        Step of a fixed-step method; spacing of the horizon's grid otherwise.
    method : str
        Integration method (fixed-step names are in ``fixed_step_solvers.METHODS``).
    """
    fixed = method.lower() in fixed_step_solvers.METHODS
    if not (isinstance(dt, numbers.Real) and np.isfinite(dt) and dt > 0):
        raise ValueError(f"parameter 'dt' = {dt!r} must be finite and > 0")
    _require_timepts(timepts)
    if np.ndim(timepts) == 0:
        horizon = check_positive("timepts", timepts)
        check_memory(8.0 * (horizon / dt + 1),
                     f"the time grid of timepts = {timepts!r} s at dt = {dt!r}",
                     "give a shorter horizon or a larger dt")
        if horizon < dt:
            raise ValueError(f"parameter 'timepts' = {timepts!r} is a horizon "
                             f"shorter than one output spacing dt = {dt!r}: "
                             f"give a longer horizon or a smaller dt")
        if fixed:
            return time_grid(horizon, dt)
        points = max(int(round(horizon / dt)), 1)
        if abs(horizon / points - dt) > 1e-3 * dt:
            raise ValueError(
                f"parameter 'dt' = {dt!r} does not divide the horizon "
                f"{horizon!r}: the output spacing would be "
                f"{horizon / points:g}; give a dt that divides it, or the "
                f"time points")
        return np.linspace(0.0, horizon, points + 1)
    T = _time_array(timepts)
    if fixed:
        k = (T - T[0]) / dt
        off = np.abs(k - np.round(k)) > 1e-6
        if np.any(off):
            raise ValueError(
                f"parameter 'timepts' has {float(T[off][0])!r} off the step "
                f"grid; timepts must lie on the step grid of "
                f"dt = {dt} for fixed-step method {method!r}")
    return T


def _require_timepts(timepts) -> None:
    if timepts is None:
        raise ValueError("parameter 'timepts' is required for a system "
                         "(a horizon in seconds or an array of times)")


def _time_array(timepts) -> np.ndarray:
    """``timepts`` given as times: increasing, finite, two or more."""
    T = np.ascontiguousarray(number_array("parameter 'timepts'", timepts))
    if T.ndim != 1 or T.size < 2 or not np.all(np.isfinite(T)) \
            or not np.all(np.diff(T) > 0):
        raise ValueError("parameter 'timepts' must be increasing and finite "
                         "with at least two points")
    return T


def check_discrete_method(sys, method) -> None:
    """A discrete-time system takes no integration method."""
    if method not in (None, "discrete"):
        raise ValueError(
            f"parameter 'method' = {method!r} does not apply: {sys.name!r} "
            f"is discrete-time (dt = {sys.dt}) and is iterated at its "
            f"sampling instants")


def is_discrete(sys) -> bool:
    """Whether ``sys`` is a discrete-time system (python-control's ``dt``
    is a period or True)."""
    return bool(ct.isdtime(sys, strict=True))


def discrete_times(timepts, sys, dt=None) -> np.ndarray:
    """Time points of a discrete-time system, python-control's rules: equally
    spaced, by the sampling period (any spacing for ``dt = True``).

    Parameters
    ----------
    timepts : float or array_like
        A horizon (then ``0, dt, ..., horizon``) or the sampling instants.
    sys : control.InputOutputSystem
        The discrete-time system.
    dt : float, optional
        Must be the system's period if given.
    """
    period = 1.0 if sys.dt is True else float(sys.dt)
    if dt is not None and not (sys.dt is True or np.isclose(dt, period)):
        raise ValueError(
            f"parameter 'dt' = {dt!r} differs from the sampling period "
            f"dt = {sys.dt} of discrete-time system {sys.name!r}; leave dt "
            f"out (the system is iterated at its sampling instants)")
    _require_timepts(timepts)
    if np.ndim(timepts) == 0:
        horizon = check_positive("timepts", timepts)
        steps = int(round(horizon / period))
        if steps < 1 or abs(steps * period - horizon) > 1e-9 * max(1.0,
                                                                  horizon):
            raise ValueError(
                f"parameter 'timepts' = {timepts!r} must be a whole number "
                f"of sampling periods dt = {sys.dt} of {sys.name!r}")
        check_memory(8.0 * (steps + 1), f"the time grid of timepts = "
                     f"{timepts!r}", "give a shorter horizon")
        return period * np.arange(steps + 1)
    T = _time_array(timepts)
    spacing = np.diff(T)
    if not np.allclose(spacing, spacing[0]):
        raise ValueError("parameter 'timepts' must be equally spaced for "
                         f"discrete-time system {sys.name!r}")
    if sys.dt is not True and not np.isclose(spacing[0], period):
        raise ValueError(
            f"parameter 'timepts' has spacing {spacing[0]:g}; it must be the "
            f"sampling period dt = {sys.dt} of discrete-time system "
            f"{sys.name!r}")
    return T


def _known_params(sys) -> set[str]:
    names = set(getattr(sys, "params", {}) or {})
    from .translate.nlsys import is_user_nlsys, params_read

    if is_user_nlsys(sys):
        names |= params_read(sys)        # params.get('k', d) has no default
    for sub in getattr(sys, "syslist", []):
        names |= _known_params(sub)
    return names


def leaf_blocks(sys):
    """The blocks of ``sys`` that are not interconnects (``sys`` itself if
    it is one of them), in ``syslist`` order."""
    subsystems = getattr(sys, "syslist", None)
    if subsystems is None:
        yield sys
        return
    for sub in subsystems:
        yield from leaf_blocks(sub)


def warn_shared_defaults(sys, given=()) -> None:
    """Warn when blocks give one parameter name different defaults; refuse
    it between two blocks that hold an instance (FMU blocks).

    python-control merges the subsystems' defaults into one dictionary (the
    last block wins) and passes it to every block, so such a block would
    silently run with another block's value.  ``given``: the names the run
    sets (every block then gets the value the caller chose).

    Raises
    ------
    ValueError
        Two FMU blocks with different values of a name the run does not
        set, naming both blocks.
    """
    seen: dict[str, tuple[object, object]] = {}
    for block in leaf_blocks(sys):
        for name, value in (getattr(block, "params", {}) or {}).items():
            if name in seen and name not in given and not np.array_equal(
                    np.asarray(seen[name][1]), np.asarray(value)):
                first = seen[name][0]
                if holds_instance(first) and holds_instance(block):
                    raise ValueError(
                        f"parameter {name!r} is {seen[name][1]!r} in block "
                        f"{first.name!r} and {value!r} in block "
                        f"{block.name!r}: python-control passes one value "
                        f"to every block of an interconnect, so one of them "
                        f"would run with the other's.  Build them with "
                        f"param_names= (a prefix such as "
                        f"'{block.name}.'), or give {name!r} in params=")
                warnings.warn(
                    f"parameter {name!r} has default {seen[name][1]!r} in "
                    f"block {first.name!r} and {value!r} in block "
                    f"{block.name!r}; python-control passes one value to "
                    f"both (names are global in an interconnect): pass it "
                    f"in params= or rename it (param_names=)", stacklevel=3)
            seen.setdefault(name, (block, value))


def check_params(sys, params: Mapping | None, known: set | None = None
                 ) -> dict:
    """Reject parameter names that no block of ``sys`` has.

    python-control passes the whole dictionary to every subsystem and
    silently ignores a misspelt key; here it is an error.  ``known``: the
    names of ``sys``'s parameters, if the caller has them already (a batch
    checks every row against the same ones).
    """
    if params is not None and not isinstance(params, Mapping):
        raise TypeError(f"parameter 'params' = {params!r} must be a dict of "
                        f"parameter overrides {{name: value}}")
    params = dict(params or {})
    for name, value in params.items():
        if np.asarray(value).dtype.kind != "b":   # FMU booleans are values
            number_array(f"params[{name!r}]", value)
    if known is None:
        known = _known_params(sys)
    unknown = set(params) - known
    if unknown:
        raise ValueError(
            f"params: no block of {sys.name!r} has parameter(s) "
            f"{sorted(unknown)}; known are {sorted(known)}")
    return params


def default_initial_state(sys, params: Mapping | None = None) -> np.ndarray:
    """The state a run starts from when none is given: each block's own
    ``initial_state()`` where it has one (an FMU block: its start values,
    with the parameters the run gives it), zeros elsewhere, stacked as
    python-control stacks an interconnect's states (in ``syslist`` order).

    ``params`` are the run's: each block gets them merged as
    python-control's interconnect merges them (its own, the
    interconnect's, the run's).
    """
    own = getattr(sys, "initial_state", None)
    if callable(own):
        if params and "params" in inspect.signature(own).parameters:
            return np.asarray(own(params=dict(params)),
                              dtype=float).reshape(-1)
        return np.asarray(own(), dtype=float).reshape(-1)
    subsystems = getattr(sys, "syslist", None)
    if subsystems:
        parts = []
        for sub in subsystems:
            local = {**(getattr(sub, "params", {}) or {}),
                     **(getattr(sys, "params", {}) or {}), **(params or {})}
            parts.append(default_initial_state(sub, local))
        return np.concatenate([np.zeros(0)] + parts)
    return np.zeros(sys.nstates)


def check_initial_state(sys, x0, params: Mapping | None = None
                        ) -> np.ndarray:
    """Initial state as a finite vector of length ``sys.nstates`` (default:
    :func:`default_initial_state` with the run's ``params``)."""
    if x0 is None:
        return default_initial_state(sys, params)
    arr = number_array("initial_state", x0)
    if arr.ndim == 0:
        arr = np.full(sys.nstates, float(arr))
    if arr.ndim > 1 and arr.size != max(arr.shape):
        raise ValueError(
            f"initial_state has shape {arr.shape}; system {sys.name!r} takes "
            f"a vector of its {sys.nstates} states {list(sys.state_labels)}")
    arr = arr.reshape(-1)
    if arr.shape[0] != sys.nstates:
        raise ValueError(
            f"initial_state has length {arr.shape[0]}; system {sys.name!r} "
            f"has {sys.nstates} states {list(sys.state_labels)}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"initial_state = {arr.tolist()} must be finite "
                         f"(no NaN or inf)")
    return arr


def sized_inputs(sys):
    """``sys``, its input count set to 0 if it was left unsized.

    ``ct.nlsys(f, g, states=1, outputs=1)`` without ``inputs=`` has
    ``ninputs`` None, which python-control runs as a system without
    inputs; so does this library, by making the count say so.
    """
    if isinstance(sys, ct.InputOutputSystem) and sys.ninputs is None:
        sys.ninputs = 0
    return sys


def check_inputs(sys, inputs, T: np.ndarray) -> np.ndarray:
    """External inputs as python-control's ``U``, shape ``(ninputs, len(T))``.

    A scalar is every input at all times; a list with one entry per input
    broadcasts each (a scalar, or values at ``T``); an array gives the
    values at ``T`` (shape ``(ninputs, len(T))``, or ``(len(T),)`` for one
    input).  Between time points the engines interpolate linearly.
    """
    nin, nT = sys.ninputs, T.shape[0]
    if isinstance(inputs, (list, tuple)) and nin > 1 and len(inputs) == nin \
            and nT != nin:
        inputs = [np.broadcast_to(number_array(f"inputs[{i}]", u), (nT,))
                  if np.ndim(u) == 0 or np.shape(u) == (nT,) else u
                  for i, u in enumerate(inputs)]
    U = number_array("parameter 'inputs'", inputs)
    if U.ndim == 0:
        U = np.full((nin, nT), float(U))
    elif U.shape == (nT,) and nin == 1:
        U = U.reshape(1, nT)
    elif U.shape != (nin, nT):
        raise ValueError(
            f"parameter 'inputs' has shape {U.shape}; system {sys.name!r} has "
            f"{nin} input(s) {list(sys.input_labels)} and timepts has {nT} "
            f"points: give a scalar, or an array of shape ({nin}, {nT})"
            + (f" or ({nT},)" if nin == 1 else ""))
    if not np.all(np.isfinite(U)):
        i, k = np.argwhere(~np.isfinite(U))[0]
        raise ValueError(
            f"parameter 'inputs' must be finite; input "
            f"{sys.input_labels[i]!r} is {float(U[i, k])!r} at t = "
            f"{T[k]:g}")
    return np.array(U, dtype=float)


def either(name: str, value, alias: str, alias_value):
    """``value``, or python-control's short name for it (``T``, ``U``,
    ``X0``); both given is an error naming the two."""
    if alias_value is None:
        return value
    if value is not None:
        raise TypeError(f"parameter {name!r} and its python-control alias "
                        f"{alias!r} are both given: give one")
    return alias_value


def refuse_old_argument_order(sys, inputs, points: int | None) -> None:
    """Refuse an initial state given where python-control's ``inputs`` go.

    Before python-control's order, the third argument of ``simulate`` was
    the initial state: a vector of the states' length where the system
    takes no inputs, or not that many, is one of those calls.
    """
    if inputs is None:
        return
    if np.ndim(inputs) == 0:
        # a scalar is every input's value; with no inputs only 0 means that
        looks_like_a_state = sys.ninputs == 0 and inputs != 0
    else:
        length = len(inputs) if np.ndim(inputs) == 1 else None
        looks_like_a_state = sys.ninputs == 0 or (
            length == sys.nstates and length not in (sys.ninputs, points))
    if looks_like_a_state:
        shown = np.array2string(np.asarray(inputs, dtype=object),
                                threshold=6) if np.ndim(inputs) else inputs
        has = f"has {sys.ninputs} input(s)" if sys.ninputs else \
            "has no inputs"
        raise TypeError(
            f"parameter 'inputs' = {shown}: {sys.name!r} {has}.  The third "
            f"argument of simulate is python-control's inputs "
            f"(simulate(sys, timepts, inputs, initial_state, params)); give "
            f"an initial state as initial_state=... (or X0=...)")


# below this a relative tolerance asks float64 for digits it does not have
MIN_RTOL = 1e-14


def check_tolerances(rtol, atol, max_step) -> tuple:
    """``(rtol, atol, max_step)`` of an adaptive method, validated (None
    keeps a default)."""
    for name, value in (("rtol", rtol), ("atol", atol)):
        if value is not None and not (
                isinstance(value, numbers.Real)
                and not isinstance(value, (bool, np.bool_))
                and np.isfinite(value) and value > 0):
            raise ValueError(f"parameter {name!r} = {value!r} must be a "
                             f"finite number > 0")
    if rtol is not None and not MIN_RTOL <= rtol < 1.0:
        raise ValueError(f"parameter 'rtol' = {rtol!r} must be in "
                         f"[{MIN_RTOL:g}, 1): a relative tolerance of 1 or "
                         f"more accepts any step, one below {MIN_RTOL:g} asks "
                         f"for more digits than float64 has")
    if max_step is not None and not (isinstance(max_step, numbers.Real)
                                     and np.isfinite(max_step)
                                     and max_step > 0):
        raise ValueError(f"parameter 'max_step' = {max_step!r} must be a "
                         f"finite number > 0")
    return rtol, atol, max_step


# steps one run may take: beyond this a run would not end in a session
MAX_STEPS = 10**9


def check_step_budget(horizon: float, step: float | None, name: str) -> None:
    """Refuse a run whose ``horizon / step`` exceeds :data:`MAX_STEPS`
    before it starts, naming the setting (``max_step`` or ``dt``)."""
    if step is None or not horizon > 0:
        return
    steps = horizon / step
    if steps > MAX_STEPS:
        raise ValueError(f"parameter {name!r} = {step!r} asks for {steps:.2g} "
                         f"steps over {horizon:g} s; a run may take at most "
                         f"{MAX_STEPS:.0e} (arguments.MAX_STEPS): give a "
                         f"larger {name} or a shorter horizon")
