"""Step responses and their figures for any diagram, on converged defaults.

:func:`step_response` returns what python-control's does (a
:class:`control.TimeResponseData` with one trace per stepped input,
``plot()`` included), simulated by :func:`smtrack_blocks.simulate`, so a
switching loop's response is converged and carries its companion.
:func:`step_info` gives python-control's ``step_info`` figures of it, each
with its error estimate.
"""

from __future__ import annotations

import numbers

import control as ct
import numpy as np

from ..framework.arguments import either
from ..framework.checks import number_array
from .engine_choice import ENGINES
from .runs import simulate

__all__ = ["step_response", "step_info", "STEP_FIGURES", "TIME_FIGURES"]


def _index(sys, which, kind: str) -> int:
    """Index of a signal given by number or label."""
    labels = list(getattr(sys, f"{kind}_labels"))
    if isinstance(which, str):
        if which not in labels:
            raise ValueError(f"parameter '{kind}' = {which!r} is not an "
                             f"{kind} of {sys.name!r}; its {kind}s are "
                             f"{labels}")
        return labels.index(which)
    if not isinstance(which, numbers.Integral) or isinstance(which, bool) \
            or not 0 <= which < len(labels):
        raise ValueError(f"parameter '{kind}' = {which!r} must be an index "
                         f"0..{len(labels) - 1} or a label of {labels}")
    return int(which)


def step_response(sys, timepts=None, initial_state=None, input=None,
                  output=None, params=None, *, amplitude: float = 1.0,
                  held=0.0, engine: str = "auto", T=None, X0=None,
                  **simulate_kwargs) -> ct.TimeResponseData:
    """Response to a step of one input, the others held.

    The arguments are ``control.step_response``'s, in its order, with its
    short names ``T`` and ``X0``.

    Parameters
    ----------
    sys : control.InputOutputSystem
        Any diagram with inputs (a ``TransferFunction`` is realised).
    timepts : float or array_like
        Horizon in seconds, or time points (as in :func:`simulate`).
        Alias ``T``.
    initial_state : array_like, optional
        Initial state (default zeros).  Alias ``X0``.
    input : int or str, optional
        The input stepped (index or label).  Default: each input in turn,
        one trace each, as ``control.step_response`` does.
    output : int or str, optional
        Keep only this output.
    params : dict, optional
        Parameter overrides.
    amplitude : float
        Size of the step (from ``held`` to ``held + amplitude``, at the
        first time point).
    held : float or array_like
        Value of every input not stepped, and the stepped input's level
        before the step (one value, or one per input).
    engine : {'auto', 'compiled', 'python-control'}
        See :func:`simulate`.
    **simulate_kwargs
        ``method``, ``dt``, ``rtol``, ``atol``, ``max_step``,
        ``error_estimate`` of :func:`simulate`.

    Returns
    -------
    control.TimeResponseData
        ``outputs`` of shape ``(noutputs, ntraces, len(time))`` (squeezed
        like python-control's for one input and one output), ``states``,
        ``inputs``, trace labels ``'From <input>'``; ``solver`` of the
        first trace.

    Examples
    --------
    >>> import control as ct, smtrack_blocks as sb
    >>> lag = ct.nlsys(lambda t, x, u, p: -x + u, None, inputs=1, states=1,
    ...                outputs=1, name="lag")
    >>> r = sb.step_response(lag, 5.0)           # doctest: +SKIP
    >>> r.outputs[-1]                            # doctest: +SKIP
    0.993...
    """
    timepts = either("timepts", timepts, "T", T)
    initial_state = either("initial_state", initial_state, "X0", X0)
    if timepts is None:
        raise TypeError("step_response() needs timepts (or T): a horizon in "
                        "seconds or the time points")
    if isinstance(sys, ct.TransferFunction):
        sys = ct.ss(sys, name=sys.name)
    if not isinstance(sys, ct.InputOutputSystem):
        raise TypeError(f"parameter 'sys' = {sys!r} must be a python-control "
                        f"system")
    if not sys.ninputs:
        raise ValueError(f"system {sys.name!r} has no inputs to step")
    amplitude = float(number_array("parameter 'amplitude'", amplitude))
    base = number_array("parameter 'held'", held)
    base = np.broadcast_to(base, (sys.ninputs,)) if base.ndim == 0 or \
        base.shape == (sys.ninputs,) else None
    if base is None:
        raise ValueError(f"parameter 'held' = {held!r} must be one value or "
                         f"{sys.ninputs} (one per input)")
    stepped = range(sys.ninputs) if input is None else \
        [_index(sys, input, "input")]
    out_row = None if output is None else _index(sys, output, "output")
    if engine not in ENGINES:
        raise ValueError(f"parameter 'engine' = {engine!r} must be one of "
                         f"{list(ENGINES)}")

    traces = []
    for i in stepped:
        level = base.copy()
        level[i] += amplitude
        # U is constant from the first time point on: the step is at t0
        inputs = list(level) if sys.ninputs > 1 else level[0]
        traces.append(simulate(sys, timepts, inputs, initial_state, params,
                               engine=engine, **simulate_kwargs))
    first = traces[0]
    nT = first.time.shape[0]
    y = np.stack([np.asarray(r.outputs).reshape(sys.noutputs, nT)
                  for r in traces], axis=1)
    x = np.stack([np.asarray(r.states).reshape(sys.nstates, nT)
                  for r in traces], axis=1)
    u = np.stack([np.asarray(r.inputs).reshape(sys.ninputs, nT)
                  for r in traces], axis=1)
    labels = list(sys.output_labels)
    if out_row is not None:
        y, labels = y[out_row:out_row + 1], [labels[out_row]]
    if input is not None:
        u = u[stepped[0]:stepped[0] + 1]
    response = ct.TimeResponseData(
        first.time, y, x, u, issiso=(len(labels) == 1 and len(traces) == 1),
        output_labels=labels,
        input_labels=[sys.input_labels[i] for i in stepped],
        state_labels=sys.state_labels, title="Step response for " + sys.name,
        sysname=sys.name, params=params,
        trace_labels=[f"From {sys.input_labels[i]}" for i in stepped],
        trace_types=["step"] * len(traces), plot_inputs=False,
        return_x=True, success=all(r.success for r in traces))
    response.solver = first.solver
    response.traces = traces
    return response


# python-control's step_info figures, in its order; the ones that are times
STEP_FIGURES = ("RiseTime", "SettlingTime", "SettlingMin", "SettlingMax",
                "Overshoot", "Undershoot", "Peak", "PeakTime",
                "SteadyStateValue")
TIME_FIGURES = ("RiseTime", "SettlingTime", "PeakTime")


def step_info(sys, timepts=None, *, input=None, output=None,
              final_output=None, params=None,
              SettlingTimeThreshold: float = 0.02, RiseTimeLimits=(0.1, 0.9),
              engine: str = "auto", T=None, yfinal=None, **simulate_kwargs):
    """Step-response figures of any diagram, each with its numerical error.

    The figures of :func:`control.step_info` (same names, same units:
    overshoot and undershoot in percent), computed by python-control's
    own ``step_info`` from a :func:`step_response` of ``sys`` on this
    library's engines, so that a nonlinear or switching loop gets them
    too, converged.  Each figure carries the error estimate of the
    response's companion run (see :func:`smtrack_blocks.simulate`).

    Parameters
    ----------
    sys : control.InputOutputSystem
        Any diagram with inputs (a ``TransferFunction`` is realised).
    timepts : float or array_like, optional
        Horizon in seconds, or time points (alias ``T``).  Default, for an
        LTI system: the time points ``control.step_response`` would
        choose, so the figures equal ``control.step_info``'s.  A nonlinear
        system needs them.
    input, output : int or str, optional
        The input stepped and the output read (index or label).  Default:
        every pair, as ``control.step_info`` does.
    final_output : float or array_like, optional
        The steady-state value the figures are relative to (python-control's
        ``final_output``, alias ``yfinal``).  Default: the DC gain for an LTI
        system, else the last value of the response.
    params : dict, optional
        Parameter overrides.
    SettlingTimeThreshold : float
        Half-width of the settling band, relative to the steady-state value
        (python-control's default 2 %).
    RiseTimeLimits : tuple of float
        Fractions of the steady-state value between which the rise time is
        measured.
    engine : {'auto', 'compiled', 'python-control'}
        See :func:`smtrack_blocks.simulate`.
    **simulate_kwargs
        ``method``, ``dt``, ``rtol``, ``atol``, ``max_step``,
        ``error_estimate`` of :func:`smtrack_blocks.simulate`.

    Returns
    -------
    smtrack_blocks.metrics.Figures or list of list of Figures
        For one input and one output (given, or the system's only ones) a
        dict of the figures with ``.error`` (the companion's gap; 0 for the
        exact solution of an LTI system, NaN without a companion),
        ``.resolution`` (what the sampled figure resolves: one output
        spacing for the times, the most a peak can hide between samples
        for the extrema, 0 for the steady state) and ``.note``; otherwise
        ``info[i][j]`` for output ``i`` and input ``j``, as
        ``control.step_info`` returns.  ``.response`` of each is the trace
        it was computed from, ``.output`` the row of its output.

    Raises
    ------
    ValueError
        For a nonlinear system without ``T``, an unknown input or output,
        or a settling threshold or rise-time limits outside (0, 1).

    Examples
    --------
    >>> import control as ct, smtrack_blocks as sb
    >>> info = sb.step_info(ct.tf([4.0], [1.0, 2.0, 4.0]))
    >>> round(info["Overshoot"], 2), info.error["Overshoot"]
    (16.3, 0.0)
    """
    T = either("timepts", timepts, "T", T)
    final_output = either("final_output", final_output, "yfinal", yfinal)
    if isinstance(sys, ct.TransferFunction):
        sys = ct.ss(sys, name=sys.name)
    if not isinstance(sys, ct.InputOutputSystem):
        raise TypeError(f"parameter 'sys' = {sys!r} must be a python-control "
                        f"system")
    threshold = float(number_array("parameter 'SettlingTimeThreshold'",
                                   SettlingTimeThreshold))
    if not 0.0 < threshold < 1.0:
        raise ValueError(f"parameter 'SettlingTimeThreshold' = "
                         f"{SettlingTimeThreshold!r} must be in (0, 1)")
    limits = number_array("parameter 'RiseTimeLimits'", RiseTimeLimits)
    if limits.shape != (2,) or not 0.0 <= limits[0] < limits[1] <= 1.0:
        raise ValueError(f"parameter 'RiseTimeLimits' = {RiseTimeLimits!r} "
                         f"must be two fractions 0 <= low < high <= 1")
    lti = isinstance(sys, ct.LTI)
    if T is None:
        if not lti:
            raise ValueError(f"parameter 'timepts' (or T) is required for the "
                             f"nonlinear system {sys.name!r}: give the "
                             f"horizon in seconds (python-control chooses "
                             f"one for LTI systems only)")
        T = ct.step_response(sys, params=params).time
    outputs = range(sys.noutputs) if output is None else \
        [_index(sys, output, "output")]
    inputs = range(sys.ninputs) if input is None else \
        [_index(sys, input, "input")]
    gain = np.atleast_2d(ct.dcgain(sys)) if lti and final_output is None \
        else None
    finals = None if final_output is None else np.broadcast_to(
        number_array("parameter 'final_output'", final_output),
        (sys.noutputs, sys.ninputs))
    # one run per input stepped; every output is read from it
    columns = []
    for j in inputs:
        trace = step_response(sys, T, input=j, params=params, engine=engine,
                              **simulate_kwargs).traces[0]
        columns.append([_step_figures(
            trace, i, _final(finals, gain, i, j), threshold, tuple(limits))
            for i in outputs])
    table = [list(row) for row in zip(*columns)] if columns else \
        [[] for _ in outputs]
    if len(table) == 1 and len(table[0]) == 1:
        return table[0][0]
    return table


def _final(finals, gain, i: int, j: int):
    """The steady state output ``i`` is measured against for input ``j``:
    the given one, else the DC gain of an LTI system, else None (the last
    value)."""
    if finals is not None:
        return finals[i, j]
    return gain[i, j] if gain is not None else None


def _figures_of(time, y, final, threshold, limits) -> dict:
    info = ct.step_info(y, time, yfinal=final,
                        SettlingTimeThreshold=threshold,
                        RiseTimeLimits=limits)
    return {name: float(info[name]) for name in STEP_FIGURES}


def _resolution(time, y, final) -> dict:
    """What the sampled figures resolve: one output spacing for the times;
    for the extrema, the most a sample can miss a peak between two
    others by, |second difference| / 8 (the parabola through them)."""
    spacing = float(np.max(np.diff(time))) if time.size > 1 else 0.0
    curve = float(np.max(np.abs(np.diff(y, 2)))) / 8.0 if y.size > 2 else 0.0
    percent = 100.0 * curve / abs(final) if final else np.inf
    out = dict.fromkeys(STEP_FIGURES, 0.0)
    out.update(dict.fromkeys(TIME_FIGURES, spacing))
    out.update(dict.fromkeys(("Peak", "SettlingMin", "SettlingMax"), curve))
    out.update(dict.fromkeys(("Overshoot", "Undershoot"), percent))
    return out


def _step_figures(trace, row: int, final, threshold, limits):
    """The figures of output ``row`` of one simulated trace, with errors."""
    from ..metrics import DEFAULT_RTOL, Figures, _fixed_step, _gap

    time = np.asarray(trace.time, dtype=float)
    y = np.asarray(trace.outputs).reshape(-1, time.size)[row]
    values = _figures_of(time, y, final, threshold, limits)
    resolution = _resolution(time, y, values["SteadyStateValue"])
    note = {}
    companion = getattr(trace, "companion", None)
    if trace.solver.get("exact"):
        error = dict.fromkeys(STEP_FIGURES, 0.0)
        note = dict.fromkeys(STEP_FIGURES, "exact solution (LTI)")
    elif companion is None:
        error = dict.fromkeys(STEP_FIGURES, np.nan)
        note = dict.fromkeys(STEP_FIGURES, "no error estimate: run with "
                                           "error_estimate=True")
    else:
        ct_time = np.asarray(companion.time, dtype=float)
        yc = np.asarray(companion.outputs).reshape(-1, ct_time.size)[row]
        if ct_time.shape != time.shape or np.any(ct_time != time):
            yc = np.interp(time, ct_time, yc)
        twin = _figures_of(time, yc, final, threshold, limits)
        factor = 2.0 if _fixed_step(trace) else 1.0
        error = {name: _gap(values[name], twin[name]) * factor
                 for name in STEP_FIGURES}
    figures = Figures(values, error, resolution, note, DEFAULT_RTOL)
    figures.response, figures.output = trace, row
    return figures
