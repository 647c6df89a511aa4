"""The exact response of a linear time-invariant system.

For an LTI diagram (a ``StateSpace``, or a ``ct.interconnect`` of LTI
systems, which python-control builds as one) with inputs linear between
the time points (python-control's meaning of ``U``),
python-control's :func:`control.forced_response` is the exact solution:
the matrix exponential of the system over one spacing of the time points,
applied step by step.  ``engine='auto'`` runs it (method ``'exact'``):
nothing to compile, no step error, and faster than any integrator.
"""

from __future__ import annotations

import control as ct
import numpy as np

__all__ = ["is_lti", "exact_applies", "exact_response"]


def is_lti(system) -> bool:
    """Whether ``system`` is one python-control LTI object (a
    ``StateSpace``; transfer functions are realised before this)."""
    return isinstance(system, ct.StateSpace)


def exact_applies(system, T: np.ndarray) -> bool:
    """Whether :func:`exact_response` can run ``system`` on the times
    ``T``: an LTI system and equally spaced times (``forced_response``'s
    rule)."""
    if not is_lti(system) or T.shape[0] < 2:
        return False
    dt = (T[-1] - T[0]) / (T.shape[0] - 1)
    return bool(np.allclose(np.diff(T), dt))


def exact_response(system, T: np.ndarray, x0: np.ndarray,
                   inputs: np.ndarray, params: dict
                   ) -> ct.TimeResponseData:
    """The response of the LTI ``system`` by ``control.forced_response``.

    Parameters
    ----------
    system : control.StateSpace
        Continuous or discrete time.
    T : ndarray
        Equally spaced, increasing times (see :func:`exact_applies`).
    x0 : ndarray
        Initial state.
    inputs : ndarray, shape (ninputs, len(T))
        Input values at ``T``, linear in between.
    params : dict
        Recorded in the response (an LTI system has none to apply).

    Returns
    -------
    control.TimeResponseData
        With the labels, shapes and ``params`` of
        ``ct.input_output_response(..., return_states=True)``.
    """
    U = np.asarray(inputs, dtype=float).reshape(system.ninputs, T.shape[0])
    raw = ct.forced_response(system, T, U if system.ninputs else 0.0, x0,
                             return_states=True, squeeze=False)
    outputs = np.asarray(raw.outputs).reshape(system.noutputs, T.shape[0])
    states = np.asarray(raw.states).reshape(system.nstates, T.shape[0])
    return ct.TimeResponseData(
        T, outputs, states, U, params=params, issiso=system.issiso(),
        output_labels=system.output_labels, input_labels=system.input_labels,
        state_labels=system.state_labels, sysname=system.name,
        title="Input/output response for " + system.name, transpose=False,
        return_x=True, squeeze=None, success=True, message=None)
