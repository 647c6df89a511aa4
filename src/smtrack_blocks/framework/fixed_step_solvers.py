"""Fixed-step integrators as :class:`scipy.integrate.OdeSolver` classes.

python-control's ``input_output_response`` hands its ``solve_ivp_method`` to
``scipy.integrate.solve_ivp``, which accepts an ``OdeSolver`` subclass.  These
classes give it the fixed-step methods that sliding-mode simulation needs: an
adaptive step rides the chattering of a discontinuous right-hand side and
settles on a band far wider than the step it could afford (see the numerics
page of the documentation, docs/guide/numerics.md).

The step is ``first_step`` (required).  Dense output between two steps is
linear, so evaluation times should lie on the step grid; :func:`simulate`
arranges that.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import DenseOutput, OdeSolver

from ..errors import DeadlineExceeded
from .numerics import FIXED_METHODS

__all__ = ["FixedStepEuler", "FixedStepHeun", "FixedStepRK4", "METHODS",
           "DeadlineExceeded", "with_deadline"]


class _LinearDense(DenseOutput):
    def __init__(self, t_old, t, y_old, y):
        super().__init__(t_old, t)
        self._y_old = y_old
        self._slope = (y - y_old) / (t - t_old) if t != t_old else 0 * y

    def _call_impl(self, t):
        t = np.asarray(t)
        if t.ndim == 0:
            return self._y_old + self._slope * (t - self.t_old)
        return self._y_old[:, None] + np.outer(self._slope, t - self.t_old)


class _FixedStep(OdeSolver):
    """Shared stepping: ``t_k = t0 + k h``, last step clipped to ``t_bound``."""

    order = 1

    def __init__(self, fun, t0, y0, t_bound, vectorized=False,
                 first_step=None, **extraneous):
        if first_step is None or not np.isfinite(first_step) or first_step <= 0:
            raise ValueError(
                f"fixed-step method: first_step = {first_step!r} must be "
                f"given and > 0 (it is the step)")
        super().__init__(fun, t0, y0, t_bound, vectorized,
                         support_complex=False)
        self.h = float(first_step)
        self._t0 = t0
        self._k = 0
        self._y_old = None

    def _step_impl(self):
        t = self.t
        self._k += 1
        t_new = self._t0 + self.direction * self._k * self.h
        if self.direction * (t_new - self.t_bound) > -1e-12 * self.h:
            t_new = self.t_bound
        self._y_old = self.y
        self.y = self._advance(t, self.y, t_new - t)
        self.t = t_new
        return True, None

    def _dense_output_impl(self):
        return _LinearDense(self.t_old, self.t, self._y_old, self.y)

    def _advance(self, t, y, h):
        raise NotImplementedError


class FixedStepEuler(_FixedStep):
    """Explicit Euler with a fixed step."""

    order = 1

    def _advance(self, t, y, h):
        return y + h * self.fun(t, y)


class FixedStepHeun(_FixedStep):
    """Heun's method (explicit trapezoid) with a fixed step."""

    order = 2

    def _advance(self, t, y, h):
        k1 = self.fun(t, y)
        k2 = self.fun(t + h, y + h * k1)
        return y + 0.5 * h * (k1 + k2)


class FixedStepRK4(_FixedStep):
    """Classical fourth-order Runge-Kutta with a fixed step."""

    order = 4

    def _advance(self, t, y, h):
        k1 = self.fun(t, y)
        k2 = self.fun(t + 0.5 * h, y + 0.5 * h * k1)
        k3 = self.fun(t + 0.5 * h, y + 0.5 * h * k2)
        k4 = self.fun(t + h, y + h * k3)
        return y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


# numerics.FIXED_METHODS, as scipy OdeSolver classes
METHODS = {"euler": FixedStepEuler, "heun": FixedStepHeun, "rk4": FixedStepRK4}
assert set(METHODS) == set(FIXED_METHODS)


def with_deadline(method: str | type, deadline: float) -> type:
    """``method`` (a ``solve_ivp`` method name or class) that stops with
    :class:`DeadlineExceeded` once ``time.perf_counter()`` passes
    ``deadline``, checked before each step.

    ``engine='auto'`` gives python-control's run of a smooth diagram the
    time its kernel's compile would take (:mod:`smtrack_blocks.simulation.engine_choice`).
    """
    import time

    import scipy.integrate

    # solve_ivp's method names are the names of its public solver classes
    base = getattr(scipy.integrate, method) if isinstance(method, str) \
        else method

    class Deadline(base):
        def _step_impl(self):
            if time.perf_counter() > deadline:
                raise DeadlineExceeded(f"{base.__name__} not done by its "
                                       f"deadline")
            return super()._step_impl()

    Deadline.__name__ = f"{base.__name__}WithDeadline"
    return Deadline
