"""Step responses of any diagram, linear or not, on the default engine.

``control.step_response`` takes linear systems only.  CI tests of a
closed loop (the use this project exists for) need the same for nonlinear
diagrams: step one input, hold the others, and compare with an analytic
answer or a bound.  :func:`step_response` returns what python-control's
does (a :class:`control.TimeResponseData` with one trace per stepped input,
``plot()`` included), simulated by :func:`smtrack_blocks.simulate`.
"""

from __future__ import annotations

import numbers

import control as ct
import numpy as np

from ..framework.checks import number_array
from .engine_choice import ENGINES
from .runs import simulate

__all__ = ["step_response"]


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


def step_response(sys, timepts, initial_state=None, input=None, output=None,
                  params=None, *, amplitude: float = 1.0, held=0.0,
                  engine: str = "auto", **simulate_kwargs
                  ) -> ct.TimeResponseData:
    """Response to a step of one input, the others held.

    Parameters
    ----------
    sys : control.InputOutputSystem
        Any diagram with inputs (a ``TransferFunction`` is realised).
    timepts : float or array_like
        Horizon in seconds, or time points (as in :func:`simulate`).
    initial_state : array_like, optional
        Initial state (default zeros).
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
        traces.append(simulate(sys, timepts, initial_state, params,
                               engine=engine, inputs=inputs,
                               **simulate_kwargs))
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
