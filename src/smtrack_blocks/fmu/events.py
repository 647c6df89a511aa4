"""Model Exchange with events: the FMU integrated between communication
points by the block itself.

python-control's solvers cannot stop at what an FMU's events do: its
continuous states jump (a bounce re-initialises the velocity), and the
integrator must stop at time events and at located state events.  The
compiled engine can (:mod:`.event_kernel`); for python-control, an ME FMU
with events is a *sampled* block (``fmu_block(path, 'ME', dt=h)``), like a
Co-Simulation FMU: between two communication points :class:`EventStepper`
integrates it with the inputs held, as FMI 3 section 3.1 describes an
importer's loop:

* **state events**: after every accepted step the event indicators are
  compared with their values at the step's start; an indicator that
  changed its domain (``z > 0`` or ``z <= 0``, the standard's rule) is
  located by bisection on the step's dense output to ``event_tolerance``
  (relative time), and the event is handled at the right end of the final
  bracket, in the new domain.  The first step after an event is short
  (``first_step``), so that an indicator the event left at zero is seen
  leaving it before the solver's steps grow: otherwise a state that
  leaves a wall and comes back within one step would pass through it;
* **time events**: the integration stops at ``nextEventTime``;
* **step events**: ``completedIntegratorStep`` after every accepted step may
  ask for event mode;
* **event handling**: ``enterEventMode``, then ``newDiscreteStates`` /
  ``updateDiscreteStates`` until no more updates are needed (event
  iteration), the continuous states read back if they changed, the next
  time event noted, ``enterContinuousTimeMode``;
* **discrete inputs** are set in event mode at the communication point
  where they change;
* **termination**: ``terminateSimulation`` stops the stepper; the block
  reports the time and the states after it are NaN.

The integrator between events is scipy's ``DOP853`` (or any
``scipy.integrate.OdeSolver`` named by ``method``) with ``rtol`` and
``atol``.
"""

from __future__ import annotations

import ctypes
from typing import NamedTuple

import numpy as np

from .loader import FMUError

__all__ = ["EventStepper", "Event"]


class Event(NamedTuple):
    """One handled event: its time, its kind ('state', 'time', 'step',
    'discrete input') and whether the FMU re-initialised its continuous
    states there (``valuesOfContinuousStatesChanged``)."""

    time: float
    kind: str
    states_changed: bool

_DOUBLE_P = ctypes.POINTER(ctypes.c_double)
# events handled within one communication step before it is called Zeno
MAX_EVENTS_PER_STEP = 1000


class EventStepper:
    """Advances an ME instance over communication steps, handling events.

    Parameters
    ----------
    inst : FMUInstance
        Instantiated for Model Exchange.
    nx, nz : int
        Continuous states, event indicators.
    inputs : Ports
        The block's inputs (discrete ones set in event mode).
    method : str
        A ``scipy.integrate`` solver class name (``DOP853``, ``RK45``,
        ``Radau``, ...).
    rtol, atol : float
        Its tolerances.
    event_tolerance : float
        Relative width of the time bracket a state event is located to.
    """

    def __init__(self, inst, nx: int, nz: int, inputs, *,
                 method: str = "DOP853", rtol: float = 1e-10,
                 atol: float = 1e-12, event_tolerance: float = 1e-12):
        import scipy.integrate

        solver = getattr(scipy.integrate, method, None)
        if not (isinstance(solver, type)
                and issubclass(solver, scipy.integrate.OdeSolver)):
            raise ValueError(f"method = {method!r} must name a "
                             f"scipy.integrate ODE solver (DOP853, RK45, "
                             f"Radau, ...)")
        for name, value in (("rtol", rtol), ("atol", atol),
                            ("event_tolerance", event_tolerance)):
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} = {value!r} must be finite and > 0")
        self._inst, self.nx, self.nz = inst, nx, nz
        self._inputs = inputs
        self._solver, self._rtol, self._atol = solver, rtol, atol
        self._event_tol = event_tolerance
        v3 = inst.version == 3
        fn, c = inst.fn, inst.component
        self._x = np.zeros(max(nx, 1))
        self._dx = np.zeros(max(nx, 1))
        self._z = np.zeros(max(nz, 1))
        x_p = self._x.ctypes.data_as(_DOUBLE_P)
        dx_p = self._dx.ctypes.data_as(_DOUBLE_P)
        z_p = self._z.ctypes.data_as(_DOUBLE_P)
        set_time = fn["fmi3SetTime" if v3 else "fmi2SetTime"]
        set_x = fn["fmi3SetContinuousStates" if v3
                   else "fmi2SetContinuousStates"]
        get_x = fn["fmi3GetContinuousStates" if v3
                   else "fmi2GetContinuousStates"]
        get_dx = fn["fmi3GetContinuousStateDerivatives" if v3
                    else "fmi2GetDerivatives"]
        get_z = fn["fmi3GetEventIndicators" if v3 else "fmi2GetEventIndicators"]
        self._set_time = lambda t: set_time(c, t)
        self._set_x = lambda: set_x(c, x_p, nx) if nx else 0
        self._get_x = lambda: get_x(c, x_p, nx) if nx else 0
        self._get_dx = lambda: get_dx(c, dx_p, nx) if nx else 0
        self._get_z = lambda: get_z(c, z_p, nz) if nz else 0
        fmu = inst.fmu
        self._update = fmu.newDiscreteStates if not v3 else \
            fmu.updateDiscreteStates
        self.reset()

    def reset(self) -> None:
        """Forget the previous run (a new initialization follows)."""
        self.next_time = None
        self.terminated = None
        self.events = []          # every Event handled
        self._discrete = None     # the discrete inputs last written

    def snapshot(self) -> tuple:
        """What the stepper knows besides the FMU's own state (saved with
        ``getFMUState`` beside it, for a repeated step)."""
        discrete = None if self._discrete is None else self._discrete.copy()
        return (self.next_time, self.terminated, discrete, len(self.events))

    def restore(self, snapshot: tuple) -> None:
        """Back to a :meth:`snapshot` (with ``setFMUState``)."""
        self.next_time, self.terminated, discrete, count = snapshot
        self._discrete = None if discrete is None else discrete.copy()
        del self.events[count:]

    # -- FMI calls ----------------------------------------------------------
    def _check(self, status: int, what: str) -> None:
        if status > 1:
            self._inst.check(status, what)

    def _load(self, t: float, x: np.ndarray) -> None:
        self._x[:self.nx] = x
        self._check(self._set_time(t) | self._set_x(),
                    f"setting time {t} and states")

    def _indicators(self) -> np.ndarray:
        self._check(self._get_z(), "getEventIndicators")
        return self._z[:self.nz].copy()

    def _states(self) -> np.ndarray:
        self._check(self._get_x(), "getContinuousStates")
        return self._x[:self.nx].copy()

    def _derivatives(self, t: float, x: np.ndarray) -> np.ndarray:
        self._load(t, x)
        self._check(self._get_dx(), f"getDerivatives at t = {t}")
        return self._dx[:self.nx].copy()

    def _iterate(self, t: float) -> bool:
        """Event iteration in event mode: discrete states updated until the
        FMU needs no more; notes the next time event and termination.
        Returns whether the continuous states were re-initialised."""
        changed = False
        for _ in range(MAX_EVENTS_PER_STEP):
            again, stop, _, values, timed, when = self._inst.call(
                "newDiscreteStates / updateDiscreteStates", self._update)
            changed |= bool(values)
            if stop:
                self.terminated = t
                return changed
            if not again:
                break
        else:
            raise FMUError(f"{self._inst.path!r}: event iteration at t = {t} "
                           f"did not end after {MAX_EVENTS_PER_STEP} updates",
                           self._inst.log)
        self.next_time = float(when) if timed else None
        return changed

    def _event(self, t: float, kind: str) -> None:
        """Handle an event at ``t`` (time and states already set)."""
        fmu = self._inst.fmu
        self._inst.call("enterEventMode", fmu.enterEventMode)
        changed = self._iterate(t)
        self.events.append(Event(t, kind, changed))
        if self.terminated is None:
            self._inst.call("enterContinuousTimeMode",
                            fmu.enterContinuousTimeMode)

    # -- the block's calls --------------------------------------------------
    def start(self, t0: float) -> None:
        """After ``exitInitializationMode`` (the FMU in event mode): the
        event iteration at ``t0``, then continuous-time mode."""
        self.reset()
        self._iterate(t0)
        if self.terminated is None:
            self._inst.call("enterContinuousTimeMode",
                            self._inst.fmu.enterContinuousTimeMode)

    def set_inputs(self, t: float, u: np.ndarray) -> int:
        """Set the inputs at communication point ``t``: continuous ones
        directly, discrete ones in event mode when they change."""
        status = self._inputs.write(u, discrete=False)
        if not self._inputs.discrete:
            return status
        values = np.asarray(u, dtype=float).copy()
        mask = self._inputs.discrete_mask
        if self._discrete is not None and np.array_equal(
                values[mask], self._discrete):
            return status
        fmu = self._inst.fmu
        self._inst.call("enterEventMode", fmu.enterEventMode)
        status = max(status, self._inputs.write(values, discrete=True))
        changed = self._iterate(t)
        self.events.append(Event(t, "discrete input", changed))
        if self.terminated is None:
            self._inst.call("enterContinuousTimeMode",
                            fmu.enterContinuousTimeMode)
        self._discrete = values[mask]
        return status

    def advance(self, t0: float, t1: float) -> int:
        """Integrate from ``t0`` to ``t1``, handling every event on the way
        (stops early if the FMU terminates: ``terminated`` says when).
        Returns an FMI status (0: OK)."""
        t = t0
        before = len(self.events)
        slack = 1e-12 * max(1.0, abs(t1))
        while self.terminated is None:
            if self.next_time is not None and self.next_time <= t + slack:
                # a time event that is due (here, or at t1: it belongs to
                # this step, before the outputs are read)
                self._load(t, self._states())
                self._event(t, "time")
            elif t >= t1 - slack:
                break
            else:
                stop = t1 if self.next_time is None else \
                    min(t1, self.next_time)
                t = self._integrate(t, stop)
            if len(self.events) - before > MAX_EVENTS_PER_STEP:
                raise FMUError(
                    f"{self._inst.path!r}: more than {MAX_EVENTS_PER_STEP} "
                    f"events before t = {t} (chattering, Zeno)",
                    self._inst.log)
        return 0

    def _integrate(self, t: float, stop: float) -> float:
        """Integrate from ``t`` towards ``stop``; returns where it stopped:
        ``stop``, or a state or step event it handled first."""
        x = self._states()
        self._load(t, x)
        z_old = self._indicators()
        if self.nx:
            # short first step: see the module doc
            first = min(stop - t, 1e-9 * max(1.0, abs(t)))
            solver = self._solver(self._derivatives, t, x, stop,
                                  rtol=self._rtol, atol=self._atol,
                                  first_step=first)
        while True:
            if self.nx:
                message = solver.step()
                if solver.status == "failed":
                    raise FMUError(f"{self._inst.path!r}: the integrator "
                                   f"failed at t = {solver.t}: {message}",
                                   self._inst.log)
                ta, tb, dense = solver.t_old, solver.t, solver.dense_output()
                xb = solver.y
            else:
                ta, tb, xb = t, stop, np.zeros(0)
                dense = lambda s: np.zeros(0)      # noqa: E731
            self._load(tb, xb)
            z_new = self._indicators()
            if self._crossed(z_old, z_new):
                te = self._locate(ta, tb, dense, z_old)
                self._load(te, dense(te))
                self._event(te, "state")
                return te
            enter, stop_now = self._inst.call(
                "completedIntegratorStep",
                self._inst.fmu.completedIntegratorStep)
            if stop_now:
                self.terminated = tb
                return tb
            if enter:
                self._event(tb, "step")
                return tb
            if tb >= stop or not self.nx or solver.status == "finished":
                return tb
            z_old = z_new

    @staticmethod
    def _crossed(z_old: np.ndarray, z_new: np.ndarray) -> bool:
        """An indicator changed its domain: ``z > 0`` or ``z <= 0``."""
        return bool(np.any((z_old > 0.0) != (z_new > 0.0)))

    def _locate(self, a: float, b: float, dense, z_old) -> float:
        """Bisect [a, b] (crossing at b, not at a) down to the tolerance;
        returns the right end, where the indicator has changed."""
        width = self._event_tol * max(1.0, abs(b))
        while b - a > width:
            mid = 0.5 * (a + b)
            if mid <= a or mid >= b:
                break
            self._load(mid, dense(mid))
            if self._crossed(z_old, self._indicators()):
                b = mid
            else:
                a = mid
        return b
