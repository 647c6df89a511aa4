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
measurements are in :mod:`smtrack_blocks.framework.numerics`.

Every run can carry its error: with ``error_estimate=True`` (the default)
a companion run at a looser tolerance (half the step for a fixed-step
method) is attached as ``response.companion``, and
:func:`smtrack_blocks.metrics.summary` reports each figure with the gap
between the two.
"""

from __future__ import annotations

import contextlib
import time
import warnings
from typing import Mapping

import control as ct
import numpy as np

from ..framework import diagram, fixed_step_solvers, numerics
from ..framework.arguments import (check_discrete_method, check_initial_state,
                                   check_inputs, check_params,
                                   check_step_budget, check_tolerances,
                                   discrete_times, either, evaluation_times,
                                   is_discrete, leaf_blocks,
                                   refuse_old_argument_order, sized_inputs,
                                   time_grid, warn_shared_defaults)
from ..framework.checks import check_memory
from ..framework.run_setup import run_setup_of
from ..framework.user_blocks import check_user_blocks
from . import exact
from .engine_choice import (ENGINES, EngineFallbackWarning, Plan,
                            choose_engine, fall_back, plan)
from .response_plot import Response

# the argument checks are re-exported: they were defined here before
# smtrack_blocks.framework.arguments
__all__ = ["simulate", "DEFAULT_DT", "choose_engine", "EngineFallbackWarning",
           "time_grid", "evaluation_times", "check_params",
           "check_initial_state", "check_inputs", "check_tolerances"]

DEFAULT_DT = numerics.OUTPUT_DT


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


def simulate(system, timepts=None, inputs=None, initial_state=None,
             params=None, *, engine: str = "auto", method: str | None = None,
             dt: float | None = None, rtol: float | None = None,
             atol: float | None = None, max_step: float | None = None,
             error_estimate: bool = True, T=None, U=None, X0=None
             ) -> ct.TimeResponseData:
    """Simulate a system or a paper scenario with converged defaults.

    The arguments are python-control's, in its order
    (``control.input_output_response(sys, timepts, inputs, initial_state,
    params)``), with its short names ``T``, ``U`` and ``X0``.

    Parameters
    ----------
    system : control.InputOutputSystem or Scenario
        A block, a loop, any python-control system, or a
        :class:`~smtrack_blocks.paper.scenarios.Scenario` (which supplies the
        time grid, initial state and parameters).
    timepts : array_like or float, optional
        Time points, or a horizon in seconds (then a grid of spacing
        ``dt``).  Default: the scenario's horizon.  For fixed-step methods
        the points must lie on the step grid.  Alias ``T``.
    inputs : float or array_like, optional
        External inputs, as python-control's ``U`` (alias ``U``; default
        0): a scalar for every input at all times, or values at the time
        points (shape ``(ninputs, len(timepts))``; ``(len(timepts),)`` for
        one input), linearly interpolated between them on both engines.
    initial_state : array_like, optional
        Initial state (see :func:`~smtrack_blocks.paper.loops.initial_state`;
        default the system's own, zeros for most).  Alias ``X0``.
    params : dict, optional
        Parameter overrides; every key must belong to some block.
    engine : {'auto', 'compiled', 'python-control'}
        ``'compiled'``: the fused numba kernel (extra ``fast``), whose
        adaptive methods locate the switching instants.
        ``'python-control'``: ``control.input_output_response`` (an
        interconnection is evaluated in feed-through order, see
        :mod:`smtrack_blocks.framework.diagram`: same answers, 2-3x fewer calls).
        ``'auto'`` (default): the path that answers first at the default
        accuracy (:mod:`smtrack_blocks.simulation.engine_choice`): an LTI system
        exactly (``control.forced_response``), a diagram with switches
        compiled, a smooth diagram whose kernel is not compiled yet on
        python-control at the compiled engine's tolerances unless that
        takes longer than the compile; a diagram the compiled engine
        cannot take on python-control, with an
        :class:`EngineFallbackWarning` naming the block.
        ``response.solver['choice']`` says which.
    method : str, optional
        Default: the engine's (``numerics.DEFAULTS``: ``'RK45'`` at rtol
        1e-7 on the compiled engine, ``'rk4'`` at 1 ms on python-control).
        ``'exact'``: the exact solution of an LTI system by
        ``control.forced_response`` (equally spaced time points).
        ``'rk4'``, ``'heun'``, ``'euler'`` take a fixed step ``dt``; the compiled
        engine's adaptive ``'RK45'`` and ``'RK23'`` lock and locate the
        switches; python-control takes any ``solve_ivp`` method.
    dt : float, optional
        Fixed step, or the spacing of a horizon's output grid (default 1e-3
        s, or the scenario's).
    rtol, atol, max_step : float, optional
        Tolerances of an adaptive method (default: the engine's for its
        default method, solve_ivp's otherwise).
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
        :class:`~smtrack_blocks.framework.switchlog.SwitchLog`).
    """
    from ..errors import UnsupportedBlockError

    timepts = either("timepts", timepts, "T", T)
    inputs = either("inputs", inputs, "U", U)
    initial_state = either("initial_state", initial_state, "X0", X0)
    if not isinstance(engine, str) or engine not in ENGINES:
        raise ValueError(f"parameter 'engine' = {engine!r} must be one of "
                         f"{list(ENGINES)}")
    merged: dict = {}
    setup = run_setup_of(system)
    if setup is not None:
        system = setup.system
        merged.update(setup.params)
        if timepts is None:
            timepts = setup.horizon
        if initial_state is None:
            initial_state = setup.initial_state
        dt = setup.dt if dt is None else dt
    elif isinstance(system, ct.TransferFunction):
        # Neither input_output_response nor an initial state can take a
        # transfer function (it has no states): use its realization.
        system = ct.ss(system, name=system.name)
    elif not isinstance(system, ct.InputOutputSystem):
        raise TypeError(f"parameter 'system' = {system!r} must be a "
                        f"python-control system or a Scenario")
    system = sized_inputs(system)
    _check_params_mapping(params)
    refuse_old_argument_order(system, inputs,
                              None if np.ndim(timepts) == 0 else
                              len(np.atleast_1d(timepts)))
    inputs = 0.0 if inputs is None else inputs
    merged.update(params or {})
    params = check_params(system, merged)
    warn_shared_defaults(system, given=set(params))
    x0 = check_initial_state(system, initial_state, params)
    if method is not None:
        _check_method(method)
    check_tolerances(rtol, atol, max_step)
    if not isinstance(error_estimate, (bool, np.bool_)):
        raise TypeError(f"parameter 'error_estimate' = {error_estimate!r} "
                        f"must be True or False")
    discrete = is_discrete(system)
    if discrete:
        check_discrete_method(system, method)
        T = discrete_times(timepts, system, dt)
    else:
        dt = DEFAULT_DT if dt is None else dt
        T = evaluation_times(timepts, dt, method or "RK45")
    inputs = check_inputs(system, inputs, T)
    check_step_budget(float(T[-1] - T[0]), max_step, "max_step")
    check_user_blocks(system, float(T[0]), x0, params)
    how = plan(system, engine, method, T, discrete)
    if how.method == "exact":
        return _plottable(_exact(system, T, x0, params, inputs, how), system)
    for attempt in range(2):
        try:
            return _plottable(_simulate(system, T, timepts, x0, params,
                                        inputs, dt, rtol, atol, max_step,
                                        error_estimate, how, discrete),
                              system)
        except fixed_step_solvers.DeadlineExceeded:
            how = Plan("compiled", method,
                       choice=f"auto: compiled, since python-control had not "
                              f"answered in the {how.budget:.2g} s its "
                              f"kernel's compile was predicted to take")
        except RuntimeError as err:
            if how.budget is None:
                raise
            # solve_ivp gave up (a blow-up): the compiled engine returns
            # the rows up to it, NaN after, and says where
            how = Plan("compiled", method,
                       choice=f"auto: compiled, since python-control failed "
                              f"({err})")
        except UnsupportedBlockError as err:
            if engine != "auto" or how.engine != "compiled":
                raise
            # numba refused a block: what analysis could not tell
            fall_back(system, f"block {err.block!r} {err.reason}"
                      if err.block else err.reason)
            how = Plan("python-control", method,
                       choice=f"auto: python-control, since the compiled "
                              f"engine cannot take it ({err.reason})")
    return _plottable(_simulate(system, T, timepts, x0, params, inputs, dt,
                                rtol, atol, max_step, error_estimate, how,
                                discrete), system)


def _exact(system, T, x0, params, inputs, how: Plan) -> ct.TimeResponseData:
    """The exact response of an LTI system (no step, no error to
    estimate: ``companion`` is None and ``solver['exact']`` True)."""
    start = time.perf_counter()
    response = exact.exact_response(system, T, x0, inputs, params)
    response.solver = {"engine": "python-control", "method": "exact",
                       "function": "control.forced_response", "exact": True,
                       "wall_seconds": time.perf_counter() - start,
                       "choice": how.choice}
    response.companion = None
    return response


def _simulate(system, T, timepts, x0, params, inputs, dt, rtol, atol,
              max_step, error_estimate, how: Plan, discrete: bool
              ) -> ct.TimeResponseData:
    """The run and its companion, as ``how`` says."""
    engine, method = how.engine, how.method
    rtol = how.rtol if rtol is None else rtol
    atol = how.atol if atol is None else atol
    if discrete:
        method, rtol, atol, dt = "discrete", None, None, T[1] - T[0]
        error_estimate = False     # a map has no step error to estimate
    else:
        method, rtol, atol = numerics.default_settings(engine, method, rtol,
                                                       atol)
        T = evaluation_times(timepts, dt, method)
    signals = 1 + system.nstates + system.noutputs + system.ninputs
    check_memory(8.0 * T.size * signals * (2 if error_estimate else 1),
                 f"the response ({T.size} times x {signals} signals"
                 f"{', and its companion' if error_estimate else ''})",
                 "give a shorter horizon or a larger dt (the output grid's "
                 "spacing)")
    if engine == "compiled" and method != "discrete":
        from ..compiled.engine import resolve_method
        resolve_method(method)      # an unknown method fails before any run
    deadline = None if how.budget is None else \
        time.perf_counter() + how.budget
    run = (system, T, x0, params, engine, inputs, max_step, deadline)
    response = _run(*run, method, dt, rtol, atol)
    response.companion = None
    if error_estimate:
        twin = numerics.companion(method, dt, rtol, atol)
        response.companion = _run(*run, twin["method"], twin["dt"],
                                  twin["rtol"], twin["atol"])
        response.solver["companion"] = response.companion.solver
    response.solver["choice"] = how.choice
    return response


def _plottable(response, system):
    """``response.plot()`` plots what there is (:class:`.Response`): a
    system without inputs has no input panels (python-control's default
    asks for them), and vector signals share a panel."""
    response.plot_inputs = bool(system.ninputs)
    if type(response) is ct.TimeResponseData:
        response.__class__ = Response
    return response


def _check_params_mapping(params) -> None:
    if params is not None and not isinstance(params, Mapping):
        raise TypeError(
            f"parameter 'params' = {params!r} must be a dict of parameter "
            f"values by name (the fifth argument, as in python-control's "
            f"input_output_response(sys, T, U, X0, params))")


def _warn_non_finite(response, engine: str, method: str) -> None:
    from ..metrics import first_non_finite

    broken = first_non_finite(response)
    if broken is not None:
        when, what = broken
        warnings.warn(
            f"the simulation ({engine}, {method}) is not finite from t = "
            f"{when:g}: {what!r} is the first NaN or infinite signal; the "
            f"loop diverged or the integration failed (try a smaller step "
            f"or tolerance, or check the parameters)", RuntimeWarning,
            stacklevel=4)


@contextlib.contextmanager
def _blocks_told_of_the_run(system, stop: float):
    """Tell the blocks that can use it the run's last time point (sampled
    FMU blocks: no step past the horizon) and that this run gave their
    initial state (Model Exchange FMU blocks refuse python-control's
    zeros otherwise), for the duration of the run."""
    leaves = list(leaf_blocks(system))
    blocks = [b for b in leaves if callable(getattr(b, "set_horizon", None))]
    given = [b for b in leaves if hasattr(b, "initial_state_given")]
    for block in blocks:
        block.set_horizon(stop)
    for block in given:
        block.initial_state_given = True
    try:
        yield
    finally:
        for block in blocks:
            block.set_horizon(None)
        for block in given:
            block.initial_state_given = False


def _run(system, T, x0, params, engine, inputs, max_step, deadline, method,
         dt, rtol, atol) -> ct.TimeResponseData:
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
        from ..compiled import simulate_compiled
        response = simulate_compiled(
            system, T, x0, params, method=method.lower() if fixed else method,
            dt=dt, rtol=rtol, atol=atol, max_step=max_step, inputs=inputs)
    elif method == "discrete":
        with _blocks_told_of_the_run(system, float(T[-1])):
            response = ct.input_output_response(
                _one_sweep(system), T, inputs, x0, params=params,
                return_states=True)
    else:
        if fixed:
            ivp_method = fixed_step_solvers.METHODS[method.lower()]
            ivp_kwargs = {"first_step": float(dt)}
        else:
            ivp_method = method if deadline is None else \
                fixed_step_solvers.with_deadline(method, deadline)
            ivp_kwargs = {k: v for k, v in (("rtol", rtol), ("atol", atol),
                                            ("max_step", max_step))
                          if v is not None}
        with _blocks_told_of_the_run(system, float(T[-1])):
            response = ct.input_output_response(
                _one_sweep(system), T, inputs, x0, params=params,
                return_states=True, solve_ivp_method=ivp_method,
                solve_ivp_kwargs=ivp_kwargs)
    settings["wall_seconds"] = time.perf_counter() - start
    if getattr(response, "undeclared", None):
        settings["undeclared"] = list(response.undeclared)
    response.solver = settings
    ended = _fmu_termination(system, T) if engine != "compiled" else None
    if ended:
        # the block warned already; the run did not diverge
        response.success = False
        response.message = ended
    else:
        _warn_non_finite(response, engine, method)
    return response


def _fmu_termination(system, T) -> str | None:
    """Which FMU block ended the run before its last time point, and when
    (a Co-Simulation FMU that asked to terminate); None if none did."""
    ended = []
    for block in leaf_blocks(system):
        at = getattr(block, "terminated_at", None)
        if at is not None and at < T[-1] - 1e-9 * max(1.0, abs(T[-1])):
            ended.append(f"{block.name}: the FMU terminated the simulation "
                         f"at t = {at:g}; the rows after that are NaN")
    return "; ".join(ended) or None
