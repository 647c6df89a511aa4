"""Simulation of blocks, loops and scenarios with converged defaults.

:func:`simulate` runs python-control's ``input_output_response`` (engine
``'python-control'``) or the fused kernel of :mod:`smtrack_blocks.compiled`
(engine ``'compiled'``) and returns a :class:`control.TimeResponseData`.

Why the defaults are what they are
----------------------------------
The paper's laws switch: ``sign`` in (7), (8) and at the filter input.  A
fixed step puts each switch on the step grid, a first-order error at every
crossing whatever the method's order; an adaptive solver that does not know
about the switches has its error estimate fooled by them (scipy's default
RK45 settles on a band ~100 times too wide on Fig. 1).  The compiled
engine's adaptive methods lock every switch between located zero crossings
and slide where the law slides (Filippov), so their steps follow the smooth
field.  python-control's solvers cannot; none of them converges everywhere
in bounded time, so that engine keeps RK4 at 1 ms, whose half-step error
estimate says where it is not converged.  The settings and their
measurements are in :mod:`smtrack_blocks.numerics`.

Every run can carry its error: with ``error_estimate=True`` (the default)
a companion run at a looser tolerance (half the step for a fixed-step
method) is attached as ``response.companion``, and
:func:`smtrack_blocks.metrics.summary` reports each figure with the gap
between the two.
"""

from __future__ import annotations

import numbers
import time
import warnings
from typing import Mapping

import control as ct
import numpy as np

from . import diagram, numerics, solvers
from .checks import check_memory, check_positive, number_array

__all__ = ["simulate", "DEFAULT_DT", "time_grid", "evaluation_times",
           "check_params", "check_initial_state", "check_inputs",
           "check_tolerances", "choose_engine", "EngineFallbackWarning"]

DEFAULT_DT = numerics.OUTPUT_DT
ENGINES = ("auto", "python-control", "compiled")


class EngineFallbackWarning(UserWarning):
    """``engine='auto'`` ran a diagram on python-control: the message names
    the block the compiled engine could not fuse, and why."""


def choose_engine(system, engine: str = "auto") -> str:
    """The engine ``engine='auto'`` means for ``system``.

    The compiled engine when every block of the diagram compiles (it is
    compiled here, once per system object, and reused by the run);
    otherwise ``'python-control'``, with an :class:`EngineFallbackWarning`
    of one line naming the block that forced it and why.

    Parameters
    ----------
    system : control.InputOutputSystem
        The diagram.
    engine : {'auto', 'compiled', 'python-control'}
        Anything but ``'auto'`` is returned as it is.
    """
    if engine not in ENGINES:
        raise ValueError(f"parameter 'engine' = {engine!r} must be one of "
                         f"{list(ENGINES)}")
    if engine != "auto":
        return engine
    try:
        import numba  # noqa: F401
    except ImportError:
        _fall_back(system, "numba is not installed (pip install "
                           "'smtrack_blocks[fast]')")
        return "python-control"
    from .compiled.engine import compiled_for
    from .compiled.graph import UnsupportedBlockError

    try:
        compiled_for(system)
    except UnsupportedBlockError as err:
        where = f"block {err.block!r} " if err.block else ""
        _fall_back(system, f"{where}{err.reason}")
        return "python-control"
    except diagram.AlgebraicLoopError as err:
        # python-control solves the loop at every evaluation; the kernel,
        # which evaluates in one pass, cannot
        _fall_back(system, str(err))
        return "python-control"
    return "compiled"


def _fall_back(system, why: str) -> None:
    warnings.warn(f"engine='auto' runs {system.name!r} on python-control "
                  f"(slow): {why}", EngineFallbackWarning, stacklevel=4)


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
        Integration method (fixed-step names are in ``solvers.METHODS``).
    """
    fixed = method.lower() in solvers.METHODS
    if not (isinstance(dt, numbers.Real) and np.isfinite(dt) and dt > 0):
        raise ValueError(f"parameter 'dt' = {dt!r} must be finite and > 0")
    if timepts is None:
        raise ValueError("parameter 'timepts' is required for a system "
                         "(a horizon in seconds or an array of times)")
    if np.ndim(timepts) == 0:
        horizon = check_positive("timepts", timepts)
        check_memory(8.0 * (horizon / dt + 1),
                     f"the time grid of timepts = {timepts!r} s at dt = {dt!r}",
                     "give a shorter horizon or a larger dt")
        return time_grid(horizon, dt) if fixed else np.linspace(
            0.0, horizon, int(round(horizon / dt)) + 1)
    T = np.ascontiguousarray(number_array("parameter 'timepts'", timepts))
    if T.ndim != 1 or T.size < 2 or not np.all(np.isfinite(T)) \
            or not np.all(np.diff(T) > 0):
        raise ValueError("parameter 'timepts' must be increasing and finite "
                         "with at least two points")
    if fixed:
        k = (T - T[0]) / dt
        off = np.abs(k - np.round(k)) > 1e-6
        if np.any(off):
            raise ValueError(
                f"parameter 'timepts' has {float(T[off][0])!r} off the step "
                f"grid; timepts must lie on the step grid of "
                f"dt = {dt} for fixed-step method {method!r}")
    return T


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
    if timepts is None:
        raise ValueError("parameter 'timepts' is required for a system "
                         "(a horizon in seconds or an array of times)")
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
    T = np.ascontiguousarray(number_array("parameter 'timepts'", timepts))
    if T.ndim != 1 or T.size < 2 or not np.all(np.isfinite(T)) \
            or not np.all(np.diff(T) > 0):
        raise ValueError("parameter 'timepts' must be increasing and finite "
                         "with at least two points")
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
    from .compiled.nlsys_blocks import is_user_nlsys, params_read

    if is_user_nlsys(sys):
        names |= params_read(sys)        # params.get('k', d) has no default
    for sub in getattr(sys, "syslist", []):
        names |= _known_params(sub)
    return names


def _leaf_blocks(sys):
    for sub in getattr(sys, "syslist", []):
        yield from _leaf_blocks(sub) if hasattr(sub, "syslist") else [sub]


def warn_shared_defaults(sys) -> None:
    """Warn when blocks give one parameter name different defaults.

    python-control merges the subsystems' defaults into one dictionary (the
    last block wins) and passes it to every block, so such a block would
    silently run with another block's value.
    """
    seen: dict[str, tuple[str, object]] = {}
    for block in _leaf_blocks(sys):
        for name, value in (getattr(block, "params", {}) or {}).items():
            if name in seen and not np.array_equal(
                    np.asarray(seen[name][1]), np.asarray(value)):
                warnings.warn(
                    f"parameter {name!r} has default {seen[name][1]!r} in "
                    f"block {seen[name][0]!r} and {value!r} in block "
                    f"{block.name!r}; python-control passes one value to "
                    f"both (names are global in an interconnect): pass it "
                    f"in params= or rename it (param_names=)", stacklevel=3)
            seen.setdefault(name, (block.name, value))


def check_params(sys, params: Mapping | None) -> dict:
    """Reject parameter names that no block of ``sys`` has.

    python-control passes the whole dictionary to every subsystem and
    silently ignores a misspelt key; here it is an error.
    """
    if params is not None and not isinstance(params, Mapping):
        raise TypeError(f"parameter 'params' = {params!r} must be a dict of "
                        f"parameter overrides {{name: value}}")
    params = dict(params or {})
    for name, value in params.items():
        if np.asarray(value).dtype.kind != "b":   # FMU booleans are values
            number_array(f"params[{name!r}]", value)
    unknown = set(params) - _known_params(sys)
    if unknown:
        raise ValueError(
            f"params: no block of {sys.name!r} has parameter(s) "
            f"{sorted(unknown)}; known are {sorted(_known_params(sys))}")
    return params


def default_initial_state(sys) -> np.ndarray:
    """The state a run starts from when none is given: each block's own
    ``initial_state()`` where it has one (an FMU block: its start values),
    zeros elsewhere, stacked as python-control stacks an interconnect's
    states (in ``syslist`` order)."""
    own = getattr(sys, "initial_state", None)
    if callable(own):
        return np.asarray(own(), dtype=float).reshape(-1)
    subsystems = getattr(sys, "syslist", None)
    if subsystems:
        return np.concatenate([np.zeros(0)] + [default_initial_state(sub)
                                               for sub in subsystems])
    return np.zeros(sys.nstates)


def check_initial_state(sys, x0) -> np.ndarray:
    """Initial state as a finite vector of length ``sys.nstates`` (default:
    :func:`default_initial_state`)."""
    if x0 is None:
        return default_initial_state(sys)
    arr = number_array("initial_state", x0)
    if arr.ndim == 0:
        arr = np.full(sys.nstates, float(arr))
    arr = arr.reshape(-1)
    if arr.shape[0] != sys.nstates:
        raise ValueError(
            f"initial_state has length {arr.shape[0]}; system {sys.name!r} "
            f"has {sys.nstates} states {list(sys.state_labels)}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"initial_state = {arr.tolist()} must be finite "
                         f"(no NaN or inf)")
    return arr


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


def _one_sweep(system):
    """The interconnection evaluated in feed-through order (same answers)."""
    if isinstance(system, ct.InterconnectedSystem) and not isinstance(
            system, diagram.OrderedInterconnect):
        try:
            return diagram.ordered(system)
        except diagram.AlgebraicLoopError:
            return system   # python-control's own sweep reports the loop
    return system


def _check_method(method: str) -> str:
    if not isinstance(method, str):
        raise TypeError(f"parameter 'method' = {method!r} must be a string")
    return method


def check_tolerances(rtol, atol, max_step) -> tuple:
    """``(rtol, atol, max_step)`` of an adaptive method, validated (None
    keeps a default)."""
    for name, value in (("rtol", rtol), ("atol", atol)):
        if value is not None and not (
                isinstance(value, numbers.Real) and np.isfinite(value)
                and value > 0):
            raise ValueError(f"parameter {name!r} = {value!r} must be a "
                             f"finite number > 0")
    if max_step is not None and not (isinstance(max_step, numbers.Real)
                                     and max_step > 0):
        raise ValueError(f"parameter 'max_step' = {max_step!r} must be > 0")
    return rtol, atol, max_step


def simulate(system, timepts=None, initial_state=None, params=None, *,
             engine: str = "auto", method: str | None = None,
             dt: float | None = None, rtol: float | None = None,
             atol: float | None = None, max_step: float | None = None,
             inputs=0.0, error_estimate: bool = True) -> ct.TimeResponseData:
    """Simulate a system or a paper scenario with converged defaults.

    Parameters
    ----------
    system : control.InputOutputSystem or Scenario
        A block, a loop, any python-control system, or a
        :class:`~smtrack_blocks.scenarios.Scenario` (which supplies the
        time grid, initial state and parameters).
    timepts : array_like or float, optional
        Time points, or a horizon in seconds (then a grid of spacing
        ``dt``).  Default: the scenario's horizon.  For fixed-step methods
        the points must lie on the step grid.
    initial_state : array_like, optional
        Initial state (see :func:`~smtrack_blocks.loops.initial_state`).
    params : dict, optional
        Parameter overrides; every key must belong to some block.
    engine : {'auto', 'compiled', 'python-control'}
        ``'compiled'``: the fused numba kernel (extra ``fast``), whose
        adaptive methods locate the switching instants.
        ``'python-control'``: ``control.input_output_response`` (an
        interconnection is evaluated in feed-through order, see
        :mod:`smtrack_blocks.diagram`: same answers, 2-3x fewer calls).
        ``'auto'`` (default): compiled when every block compiles,
        otherwise python-control with an :class:`EngineFallbackWarning`
        naming the block (see :func:`choose_engine`).
    method : str, optional
        Default: the engine's (``numerics.DEFAULTS``: ``'RK45'`` at rtol
        1e-7 on the compiled engine, ``'rk4'`` at 1 ms on python-control).
        ``'rk4'``,
        ``'heun'``, ``'euler'`` take a fixed step ``dt``; the compiled
        engine's adaptive ``'RK45'`` and ``'RK23'`` lock and locate the
        switches; python-control takes any ``solve_ivp`` method.
    dt : float, optional
        Fixed step, or the spacing of a horizon's output grid (default 1e-3
        s, or the scenario's).
    rtol, atol, max_step : float, optional
        Tolerances of an adaptive method (default: the engine's for its
        default method, solve_ivp's otherwise).
    inputs : float or array_like
        External inputs, as python-control's ``U``: a scalar for every
        input at all times, or values at the time points (shape
        ``(ninputs, len(timepts))``; ``(len(timepts),)`` for one input),
        linearly interpolated between them on both engines.
    error_estimate : bool
        Also run the companion (``numerics.companion``: tolerances ten times
        looser, or half the step) and attach it as ``response.companion``;
        :func:`~smtrack_blocks.metrics.summary` then reports every figure
        with its error.

    Returns
    -------
    control.TimeResponseData
        With ``states``, ``params`` and the extra attributes ``solver`` (a
        dict of the engine, method, step/tolerances, wall time and the
        companion's settings), ``companion`` (or None) and, from the
        compiled engine's adaptive methods, ``switching`` (a
        :class:`~smtrack_blocks.switchlog.SwitchLog`).
    """
    from .scenarios import Scenario  # late import: scenarios builds loops

    if engine not in ENGINES:
        raise ValueError(f"parameter 'engine' = {engine!r} must be one of "
                         f"{list(ENGINES)}")
    merged: dict = {}
    if isinstance(system, Scenario):
        scenario = system
        system = scenario.system()
        merged.update(scenario.params)
        if timepts is None:
            timepts = scenario.horizon
        if initial_state is None:
            initial_state = scenario.initial_state(system)
        dt = scenario.dt if dt is None else dt
    elif isinstance(system, ct.TransferFunction):
        # Neither input_output_response nor an initial state can take a
        # transfer function (it has no states): use its realization.
        system = ct.ss(system, name=system.name)
    elif not isinstance(system, ct.InputOutputSystem):
        raise TypeError(f"parameter 'system' = {system!r} must be a "
                        f"python-control system or a Scenario")
    _refuse_control_argument_order(params)
    merged.update(params or {})
    params = check_params(system, merged)
    warn_shared_defaults(system)
    x0 = check_initial_state(system, initial_state)
    if method is not None:
        _check_method(method)
    check_tolerances(rtol, atol, max_step)
    engine = choose_engine(system, engine)
    if is_discrete(system):
        if method not in (None, "discrete"):
            raise ValueError(
                f"parameter 'method' = {method!r} does not apply: "
                f"{system.name!r} is discrete-time (dt = {system.dt}) and is "
                f"iterated at its sampling instants")
        T = discrete_times(timepts, system, dt)
        method, rtol, atol, dt = "discrete", None, None, T[1] - T[0]
        error_estimate = False     # a map has no step error to estimate
    else:
        method, rtol, atol = numerics.default_settings(engine, method, rtol,
                                                       atol)
        dt = DEFAULT_DT if dt is None else dt
        T = evaluation_times(timepts, dt, method)
    inputs = check_inputs(system, inputs, T)
    signals = 1 + system.nstates + system.noutputs + system.ninputs
    check_memory(8.0 * T.size * signals * (2 if error_estimate else 1),
                 f"the response ({T.size} times x {signals} signals"
                 f"{', and its companion' if error_estimate else ''})",
                 "give a shorter horizon or a larger dt (the output grid's "
                 "spacing)")
    if engine == "compiled" and method != "discrete":
        from .compiled.engine import resolve_method
        resolve_method(method)      # an unknown method fails before any run

    run = (system, T, x0, params, engine, inputs, max_step)
    response = _run(*run, method, dt, rtol, atol)
    response.companion = None
    if error_estimate:
        twin = numerics.companion(method, dt, rtol, atol)
        response.companion = _run(*run, twin["method"], twin["dt"],
                                  twin["rtol"], twin["atol"])
        response.solver["companion"] = response.companion.solver
    return response


def _refuse_control_argument_order(params) -> None:
    """``simulate(sys, T, U, X0)`` is python-control's order
    (``input_output_response(sys, T, U, X0, params)``); here the third
    argument is the initial state and the fourth the params."""
    if params is not None and not isinstance(params, Mapping):
        raise TypeError(
            f"parameter 'params' = {params!r} is not a dict: this looks like "
            f"python-control's argument order input_output_response(sys, T, "
            f"U, X0). smtrack_blocks.simulate takes (system, timepts, "
            f"initial_state, params); write simulate(sys, T, "
            f"initial_state=X0, inputs=U, params={{...}})")


def _warn_non_finite(response, engine: str, method: str) -> None:
    from .metrics import first_non_finite

    broken = first_non_finite(response)
    if broken is not None:
        when, what = broken
        warnings.warn(
            f"the simulation ({engine}, {method}) is not finite from t = "
            f"{when:g}: {what!r} is the first NaN or infinite signal; the "
            f"loop diverged or the integration failed (try a smaller step "
            f"or tolerance, or check the parameters)", RuntimeWarning,
            stacklevel=4)


def _run(system, T, x0, params, engine, inputs, max_step, method, dt, rtol,
         atol) -> ct.TimeResponseData:
    """One run; ``response.solver`` says how it was made."""
    fixed = method == "discrete" or numerics.is_fixed(method)
    settings = {"engine": engine, "method": method}
    if fixed:
        settings["dt"] = float(dt)
    else:
        settings.update(rtol=rtol, atol=atol, max_step=max_step,
                        output_dt=float(dt))
    start = time.perf_counter()
    if engine == "compiled":
        from .compiled import simulate_compiled
        response = simulate_compiled(
            system, T, x0, params, method=method.lower() if fixed else method,
            dt=dt, rtol=rtol, atol=atol, max_step=max_step, inputs=inputs)
    elif method == "discrete":
        response = ct.input_output_response(
            _one_sweep(system), T, inputs, x0, params=params,
            return_states=True)
    else:
        if fixed:
            ivp_method = solvers.METHODS[method.lower()]
            ivp_kwargs = {"first_step": float(dt)}
        else:
            ivp_method = method
            ivp_kwargs = {k: v for k, v in (("rtol", rtol), ("atol", atol),
                                            ("max_step", max_step))
                          if v is not None}
        response = ct.input_output_response(
            _one_sweep(system), T, inputs, x0, params=params, return_states=True,
            solve_ivp_method=ivp_method, solve_ivp_kwargs=ivp_kwargs)
    settings["wall_seconds"] = time.perf_counter() - start
    response.solver = settings
    _warn_non_finite(response, engine, method)
    return response
