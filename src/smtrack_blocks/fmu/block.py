"""Any FMU as a python-control block.

* Model Exchange -> continuous-time :class:`control.NonlinearIOSystem`
  (:class:`FMUModelExchangeSystem`): the states are the FMU's continuous
  states; the update function sets time, states and inputs and returns the
  derivatives; the output function returns the outputs.  An FMU with
  events (indicators, time or step events, discrete inputs) runs so on the
  compiled engine, which handles them (:mod:`.event_kernel`);
  python-control's face refuses it.
* Co-Simulation -> discrete-time system with ``dt`` = communication step
  (:class:`FMUCoSimulationSystem`): the state is the vector of the FMU's
  outputs at the communication point, the update function does one
  ``doStep`` with the input held over the step, the output function returns
  that state.  Outputs that feed an input straight through therefore reach
  the loop one step late (sampled at the next communication point).
* Model Exchange with ``dt`` -> the same discrete-time face
  (:class:`FMUModelExchangeSampledSystem`), the block integrating the FMU
  between communication points and handling its events (:mod:`.events`):
  an FMU with events on either engine.

Signals and parameters of every numeric type cross as floats
(:mod:`.ports`).  The FMI functions are bound once (raw ctypes functions
with preallocated buffers); each simulation (each ``_update_params`` call,
which ``input_output_response`` makes) resets and re-initializes the
instance with the current params and start values.
"""

from __future__ import annotations

import contextlib
import ctypes
import math
import numbers
import re
import warnings
from typing import Mapping

import control as ct
import numpy as np

from .loader import FMUError, open_fmu
from .ports import Ports, ports, start_value, variable_shape

__all__ = ["fmu_block", "FMUModelExchangeSystem",
           "FMUModelExchangeSampledSystem", "FMUCoSimulationSystem",
           "FMUError", "event_indicator_count"]

_DOUBLE_P = ctypes.POINTER(ctypes.c_double)


def _buffer(n: int):
    """A float64 array and a ctypes pointer to it (kept together)."""
    array = np.zeros(max(n, 1))
    return array, array.ctypes.data_as(_DOUBLE_P)


def _vrs(variables):
    return (ctypes.c_uint * max(len(variables), 1))(
        *[v.valueReference for v in variables])


def event_indicator_count(description) -> int:
    """Number of event indicators (FMI 2 attribute, FMI 3 list)."""
    return int(description.numberOfEventIndicators
               or len(description.eventIndicators or ()))


def _refuse_clocks(inst) -> None:
    """Clocks and Scheduled Execution are not supported: said by name."""
    clocks = [v.name for v in inst.description.modelVariables
              if v.type == "Clock"]
    if clocks:
        raise FMUError(
            f"{inst.path!r} has Clock variables {clocks}; clocks (and "
            f"Scheduled Execution) are not supported: python-control has no "
            f"clocked partitions")


def _param_keys(names: list[str], param_names) -> dict[str, str]:
    """FMU parameter name -> its key in python-control's ``params``.

    python-control passes one ``params`` dictionary to every block of an
    interconnect, so two instances of one FMU need different keys to take
    different values: a prefix (``'a.'`` gives ``'a.mass'``) or a mapping
    of some names.
    """
    if param_names is None:
        return {n: n for n in names}
    if isinstance(param_names, str):
        return {n: param_names + n for n in names}
    if not isinstance(param_names, Mapping):
        raise TypeError(f"fmu_block: param_names = {param_names!r} must be a "
                        f"prefix (str) or a dict {{FMU parameter: key}}")
    unknown = set(param_names) - set(names)
    if unknown:
        raise ValueError(f"fmu_block: param_names has {sorted(unknown)}, "
                         f"which are not Real parameters of the FMU "
                         f"({sorted(names)})")
    keys = {n: param_names.get(n, n) for n in names}
    bad = [k for k in keys.values() if not isinstance(k, str) or not k]
    if bad or len(set(keys.values())) != len(keys):
        raise ValueError(f"fmu_block: param_names must map to distinct, "
                         f"non-empty strings; got {param_names!r}")
    return keys


# what a sampled Model Exchange block's integrator= takes
INTEGRATOR_KEYS = ("method", "rtol", "atol")


def _reopen(spec: dict, name: str):
    """A new block of the same FMU and settings, with its own instance
    (what copies, ``ct.interconnect([b, b])`` and pickling give)."""
    integrator = {k: spec[k] for k in INTEGRATOR_KEYS if k in spec}
    return fmu_block(spec["path"], spec["interface"], dt=spec.get("dt"),
                     name=name, params=spec["params"], start=spec["start"],
                     start_time=spec["start_time"],
                     param_names=spec["param_names"],
                     integrator=integrator or None)


class _FMUSystem(ct.NonlinearIOSystem):
    """Shared set-up of the two faces (not used directly)."""

    # The instance (a C pointer and callbacks) cannot be copied or pickled,
    # and a copy that shared it would free it under the original's feet when
    # collected: every copy opens the FMU again and owns its instance.
    def __reduce__(self):
        # the current params (not those given at construction) go along
        spec = dict(self._spec, params=dict(self.params or {}))
        return _reopen, (spec, self.name)

    def __copy__(self):
        rebuild, args = self.__reduce__()
        return rebuild(*args)

    def __deepcopy__(self, memo):
        return self.__copy__()

    def _setup(self, inst, params, start, start_time, param_names=None,
               **spec):
        self._inst = inst
        # how to open the same FMU again: copies own their own instance
        self._spec = dict(path=inst.path, interface=inst.interface,
                          params=dict(params or {}), start=dict(start or {}),
                          start_time=start_time, param_names=param_names,
                          **spec)
        md = inst.description
        variables = md.modelVariables
        _refuse_clocks(inst)
        self._inputs = [v for v in variables if v.causality == "input"]
        self._outputs = [v for v in variables if v.causality == "output"]
        self._in_ports = Ports(inst, ports(inst, self._inputs, "input"))
        self._out_ports = Ports(inst, ports(inst, self._outputs, "output"))
        numeric = [v for v in variables
                   if v.causality == "parameter" and v.start is not None
                   and v.type not in ("String", "Binary", "Clock")]
        self._text_params = {v.name: v for v in variables
                             if v.causality == "parameter"
                             and v.type in ("String", "Binary")}
        keys = _param_keys([v.name for v in numeric], param_names)
        self._param_vars = {keys[v.name]: v for v in numeric}
        defaults = {name: start_value(v, variable_shape(md, v))
                    for name, v in self._param_vars.items()}
        unknown = set(params or {}) - set(defaults)
        if unknown & set(self._text_params):
            name = sorted(unknown & set(self._text_params))[0]
            raise TypeError(
                f"fmu_block: parameter {name!r} is a "
                f"{self._text_params[name].type} variable; python-control's "
                f"params carry numbers only. Give a String with "
                f"start={{{name!r}: ...}} (set before initialization); "
                f"Binary values are not supported")
        if unknown:
            raise TypeError(f"fmu_block: unknown parameter(s) "
                            f"{sorted(unknown)}; the FMU's numeric "
                            f"parameters are {sorted(defaults)}")
        defaults.update(params or {})
        defaults = {k: self._coerce_param(k, v) for k, v in defaults.items()}
        by_name = {v.name: v for v in variables}
        self._start = {}
        for name, value in (start or {}).items():
            v = by_name.get(name)
            if v is not None and v.type == "String" and \
                    v.causality == "parameter":
                if not isinstance(value, str):
                    raise TypeError(f"fmu_block: start value for String "
                                    f"{name!r} = {value!r} must be a str")
                self._start[v] = value
                continue
            if v is None or v.type in ("String", "Binary", "Clock") or \
                    v.start is None or \
                    v.causality in ("parameter", "independent"):
                raise ValueError(
                    f"fmu_block: start value for {name!r} cannot be set: it "
                    f"must name a variable with a start value that is not a "
                    f"parameter (use params= for those), or a String "
                    f"parameter")
            shape = variable_shape(md, v)
            try:
                value = np.asarray(value, dtype=float)
            except (TypeError, ValueError):
                raise ValueError(f"fmu_block: start value for {name!r} = "
                                 f"{value!r} must be a number (an array of "
                                 f"the variable's shape for an array "
                                 f"variable)") from None
            if value.shape != shape:
                raise ValueError(f"fmu_block: start value for {name!r} has "
                                 f"shape {value.shape}; the variable has "
                                 f"shape {shape}")
            self._start[v] = value
        self._start_time = float(start_time)
        self._ready = False
        self._set_real = inst.fmu.setReal if inst.version == 2 else \
            inst.fmu.setFloat64
        self._get_real = inst.fmu.getReal if inst.version == 2 else \
            inst.fmu.getFloat64
        self._vr_in = _vrs(self._inputs)
        self._vr_out = _vrs(self._outputs)
        self._u, self._u_p = _buffer(self._in_ports.size)
        self._y, self._y_p = _buffer(self._out_ports.size)
        return defaults

    def _coerce_param(self, name: str, value):
        """A parameter value as a float (an array for an FMI 3 array)."""
        variable = self._param_vars[name]
        shape = variable_shape(self._inst.description, variable)
        owner = getattr(self, "name", None) or "fmu_block"
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise TypeError(f"{owner}: parameter {name!r} = {value!r} must "
                            f"be a number") from None
        if arr.shape != shape:
            raise ValueError(f"{owner}: parameter {name!r} = {value!r} has "
                             f"shape {arr.shape}; the FMU variable has shape "
                             f"{shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{owner}: parameter {name!r} = {value!r} must "
                             f"be finite")
        return float(arr) if not shape else arr

    def _read_typed(self) -> int:
        """The outputs of every type into the float buffer; the status."""
        values, status = self._out_ports.read()
        self._y[:self._out_ports.size] = values
        return status

    @property
    def all_real(self) -> bool:
        """Every input and output a scalar Real / Float64."""
        return (self._in_ports.all_real_scalars
                and self._out_ports.all_real_scalars)

    @property
    def fmu_path(self) -> str:
        """The FMU file this block was made from."""
        return self._inst.path

    @property
    def fmu_log(self) -> list[str]:
        """The FMU's log messages so far (the last 200)."""
        return list(self._inst.log)

    @property
    def fmu_log_count(self) -> int:
        """How many messages the FMU has logged (a mark for
        :meth:`fmu_log_since`)."""
        return self._inst.logged

    def fmu_log_since(self, mark: int) -> list[str]:
        """The messages logged after :attr:`fmu_log_count` was ``mark``."""
        new = self._inst.logged - mark
        return list(self._inst.log)[-new:] if new > 0 else []

    def _check_params(self, values: Mapping) -> dict:
        return {name: self._coerce_param(name, values.get(name,
                                                          self.params[name]))
                for name in self._param_vars}

    def _reset_and_set(self, extra: Mapping | None = None) -> None:
        """Reset (after the first run) and set params and start values,
        each in its own FMI type (``extra``: more Real values by value
        reference)."""
        inst = self._inst
        if getattr(self, "_used", False):
            inst.call("reset", inst.fmu.reset)
        self._used = True
        values = self._check_params(self._current_params)
        chosen = {self._param_vars[k]: v for k, v in values.items()}
        chosen.update({v: value for v, value in self._start.items()
                       if v.type != "String"})
        if chosen:
            writer = Ports(inst, ports(inst, list(chosen), "parameter"))
            flat = np.concatenate([np.ravel(v) for v in chosen.values()])
            try:
                status = writer.write(flat)
            except ValueError as err:
                raise ValueError(f"{self.name}: {err}") from None
            inst.check(status, "setting params and start values")
        texts = [(v, value) for v, value in self._start.items()
                 if v.type == "String"]
        if texts:
            inst.call("setting String start values",
                      inst.fmu.setString, [v.valueReference for v, _ in texts],
                      [value for _, value in texts])
        pairs = list((extra or {}).items())
        if pairs:
            inst.call("setting start values", self._set_real,
                      [p[0] for p in pairs], [p[1] for p in pairs])

    def _enter_init(self, start_time: float) -> None:
        inst, fmu = self._inst, self._inst.fmu
        if inst.version == 2:
            inst.call("setupExperiment", fmu.setupExperiment, None,
                      start_time)
            inst.call("enterInitializationMode", fmu.enterInitializationMode)
        else:
            inst.call("enterInitializationMode", fmu.enterInitializationMode,
                      None, start_time)
        inst.call("exitInitializationMode", fmu.exitInitializationMode)

    def _update_params(self, params):
        super()._update_params(params)
        self._check_params(self._current_params)
        self._ready = False       # re-initialize at the first call

    @contextlib.contextmanager
    def _params_of_a_run(self, params: Mapping | None):
        """Within: the block's own ``params`` updated by ``params``, as a
        run passes them; the parameters of the last run come back after."""
        previous = getattr(self, "_current_params", None)
        self._current_params = {**self.params, **(params or {})}
        try:
            yield
        finally:
            if previous is None:
                del self._current_params
            else:
                self._current_params = previous

    def __del__(self):
        inst = getattr(self, "_inst", None)
        if inst is not None:
            inst.free()


class FMUModelExchangeSystem(_FMUSystem):
    """A Model Exchange FMU as a continuous-time python-control system.

    Build it with :func:`fmu_block`.
    """

    def __init__(self, inst, name, params=None, start=None, start_time=0.0,
                 param_names=None):
        md = inst.description
        defaults = self._setup(inst, params, start, start_time, param_names)
        #: event indicators the FMU declares
        self.event_indicators = event_indicator_count(md)
        #: whether the FMU asks for completedIntegratorStep after each step
        self.needs_step_calls = bool(getattr(
            md.modelExchange, "needsCompletedIntegratorStep", True))
        ndiscrete = int(self._in_ports.discrete_mask.sum())
        # the compiled kernel's memory (.event_kernel): the next time event,
        # then the discrete inputs last set in event mode
        self.event_memory = np.full(1 + ndiscrete, np.nan)
        self._time_events = False
        self._states = [d.variable.derivative for d in md.derivatives]
        arrays = [v.name for v in self._states if v.dimensions]
        if arrays:
            raise FMUError(f"{inst.path!r}: continuous states {arrays} are "
                           f"arrays; array states are not supported")
        self._nx = len(self._states)
        self._x, self._x_p = _buffer(self._nx)
        self._dx, self._dx_p = _buffer(self._nx)
        self._bind()
        super().__init__(
            lambda t, x, u, params: self._rhs(t, x, u),
            lambda t, x, u, params: self._out(t, x, u),
            inputs=self._in_ports.labels, outputs=self._out_ports.labels,
            # a list even when empty: None would leave nstates unset
            states=[v.name for v in self._states],
            params=defaults, name=name, dt=0)

    def _bind(self):
        fn, v3 = self._inst.fn, self._inst.version == 3
        c = self._inst.component
        set_time = fn["fmi3SetTime" if v3 else "fmi2SetTime"]
        set_x = fn["fmi3SetContinuousStates" if v3 else "fmi2SetContinuousStates"]
        get_dx = fn["fmi3GetContinuousStateDerivatives" if v3
                    else "fmi2GetDerivatives"]
        nx, ni, no = self._nx, self._in_ports.size, self._out_ports.size
        x_p, u_p, y_p, dx_p = self._x_p, self._u_p, self._y_p, self._dx_p
        vr_in, vr_out = self._vr_in, self._vr_out
        if v3:
            set_u = fn["fmi3SetFloat64"]
            get_y = fn["fmi3GetFloat64"]
            self._set_inputs = lambda: set_u(c, vr_in, ni, u_p, ni) if ni else 0
            self._get_outputs = lambda: get_y(c, vr_out, no, y_p, no) if no else 0
        else:
            set_u = fn["fmi2SetReal"]
            get_y = fn["fmi2GetReal"]
            self._set_inputs = lambda: set_u(c, vr_in, ni, u_p) if ni else 0
            self._get_outputs = lambda: get_y(c, vr_out, no, y_p) if no else 0
        if not self.all_real:       # typed and array signals
            self._set_inputs = lambda: self._in_ports.write(self._u[:ni])
            self._get_outputs = self._read_typed
        self._set_time = lambda t: set_time(c, t)
        self._set_states = lambda: set_x(c, x_p, nx) if nx else 0
        self._get_derivatives = lambda: get_dx(c, dx_p, nx) if nx else 0

    def _initialize(self):
        inst, fmu = self._inst, self._inst.fmu
        self._reset_and_set()
        self._enter_init(self._start_time)
        for _ in range(100):                  # event iteration at t0
            update = (fmu.newDiscreteStates if inst.version == 2
                      else fmu.updateDiscreteStates)
            again, stop, _, _, timed, when = inst.call(
                "newDiscreteStates / updateDiscreteStates", update)
            if stop:
                raise FMUError(f"{inst.path!r}: the FMU asked to terminate "
                               f"during initialization", inst.log)
            if not again:
                break
        self._time_events |= bool(timed)
        self.event_memory[0] = float(when) if timed else np.inf
        self.event_memory[1:] = np.nan        # set at the first event
        inst.call("enterContinuousTimeMode", fmu.enterContinuousTimeMode)
        self._ready = True

    @property
    def has_events(self) -> bool:
        """Whether the FMU has events a continuous block must stop at:
        event indicators, discrete inputs, or a time event it scheduled
        at initialization."""
        return bool(self.event_indicators or self._in_ports.discrete
                    or self._time_events)

    def _refuse_events(self) -> None:
        """python-control's solvers cannot stop at events."""
        what = []
        if self.event_indicators:
            what.append(f"{self.event_indicators} event indicator(s)")
        if self._in_ports.discrete:
            what.append(f"discrete input(s) "
                        f"{[p.variable.name for p in self._in_ports.discrete]}"
                        f" (set in event mode only)")
        if self._time_events:
            what.append("time events")
        raise FMUError(
            f"{self.name}: the FMU {self._inst.path!r} has "
            f"{' and '.join(what)}; python-control's solvers cannot stop at "
            f"its events, and its states jump there. Run it on the "
            f"compiled engine (sb.simulate(..., engine='compiled'); "
            f"'auto' picks it), which locates them, or build it with dt= "
            f"(fmu_block(path, 'ME', dt=...)): a sampled block that "
            f"integrates the FMU and handles its events itself")

    # -- the compiled engine's face (see .kernel) -------------------------
    def kernel_definition(self):
        """This block as the compiled engine fuses it: its FMI calls made
        from the kernel through the FMU's function pointers."""
        from .event_kernel import me_events
        from .kernel import me_definition

        if getattr(self, "_definition", None) is None:
            if not self._ready:
                self._initialize()      # the engine evaluates it to check
            events = self.has_events or self.needs_step_calls
            self._definition = me_definition(
                self, events=me_events if events else None)
        return self._definition

    def prepare_run(self, params, t0=None, x0=None) -> None:
        """Before a compiled run: python-control's parameter update, then
        the FMU's reset and initialization with them."""
        self._update_params(params)
        self._initialize()
        if self._time_events and self.kernel_definition().events is None:
            raise FMUError(
                f"{self.name}: with these parameters the FMU schedules a "
                f"time event, which it did not when the kernel was built; "
                f"build the block again (fmu_block) to run it")

    def initial_state(self, params: Mapping | None = None) -> np.ndarray:
        """The continuous states after the FMU's initialization: its start
        values, with ``start=`` applied and the block's ``params`` updated
        by ``params`` (the default initial state of
        :func:`smtrack_blocks.simulate`, which passes the run's).  What
        earlier runs passed does not count."""
        if not self._nx:
            return np.zeros(0)
        with self._params_of_a_run(params):
            self._initialize()
            states = self._read_states()
        self._ready = False        # the next run initializes again
        return states

    def _read_states(self) -> np.ndarray:
        """The FMU's continuous states now (through the state buffer)."""
        v3 = self._inst.version == 3
        get_x = self._inst.fn["fmi3GetContinuousStates" if v3
                              else "fmi2GetContinuousStates"]
        self._inst.check(get_x(self._inst.component, self._x_p, self._nx),
                         "getContinuousStates")
        return self._x[:self._nx].copy()

    # True while sb.simulate runs the block: it gave the initial state
    initial_state_given = False

    def _load(self, t, x, u):
        if not self._ready:
            self._initialize()
            if self.has_events:
                self._refuse_events()
            if not self.initial_state_given:
                self._refuse_python_controls_zeros(x)
        self._x[:self._nx] = x
        self._u[:self._in_ports.size] = u
        status = self._set_time(t) | self._set_states() | self._set_inputs()
        if status > 1:
            self._inst.check(status, f"setting time {t}, states and inputs")

    def _refuse_python_controls_zeros(self, x) -> None:
        """python-control starts a run from zeros when no X0 is given; an
        FMU whose start values are not zeros would then silently run from
        a state nobody chose."""
        if not self._nx or np.any(np.asarray(x, dtype=float)):
            return
        start = self._read_states()
        if np.any(start):
            raise ValueError(
                f"{self.name}: the run starts from x = "
                f"{np.asarray(x, dtype=float).tolist()}, but the FMU's start "
                f"values are {start.tolist()}: python-control's "
                f"input_output_response starts from zeros when X0 is not "
                f"given.  Give X0=block.initial_state() (sb.simulate starts "
                f"from it), or start= values of zero to start there")

    def _rhs(self, t, x, u):
        self._load(t, x, u)
        status = self._get_derivatives()
        if status > 1:
            self._inst.check(status, f"getting derivatives at t = {t}")
        return self._dx[:self._nx].copy()

    def _out(self, t, x, u):
        self._load(t, x, u)
        status = self._get_outputs()
        if status > 1:
            self._inst.check(status, f"getting outputs at t = {t}")
        return self._y[:self._out_ports.size].copy()


class FMUCoSimulationSystem(_FMUSystem):
    """A Co-Simulation FMU as a discrete-time python-control system.

    Build it with :func:`fmu_block`.  The state is the outputs at the
    communication point.  Repeated or out-of-order update calls are served
    from a cache of the last step or by restoring the FMU state saved before
    it (``canGetAndSetFMUstate``); without that capability any call other
    than "the next step" is refused.
    """

    def __init__(self, inst, name, dt, params=None, start=None,
                 start_time=0.0, param_names=None):
        defaults = self._setup(inst, params, start, start_time, param_names,
                               dt=dt)
        if not self._outputs:
            raise FMUError(f"{inst.path!r} has no outputs; a sampled FMU "
                           f"block needs them as its state")
        kind = (inst.description.coSimulation if inst.interface == "CS"
                else inst.description.modelExchange)
        self._can_state = bool(kind.canGetAndSetFMUstate)
        self.comm_step = float(dt)
        self._last = self._prev_key = None
        self._time, self._x_now = None, None
        self._t0, self._steps, self._terminated = 0.0, 0, None
        self._horizon = None
        self._bind()
        super().__init__(
            lambda t, x, u, params: self._rhs(t, x, u),
            lambda t, x, u, params: np.asarray(x, float).copy(),
            inputs=self._in_ports.labels, outputs=self._out_ports.labels,
            states=self._out_ports.labels, params=defaults, name=name,
            dt=float(dt))

    def _bind(self):
        fn, v3 = self._inst.fn, self._inst.version == 3
        c = self._inst.component
        ni, no = self._in_ports.size, self._out_ports.size
        u_p, y_p, vr_in, vr_out = self._u_p, self._y_p, self._vr_in, self._vr_out
        h = self.comm_step
        if v3:
            set_u, get_y, step = (fn["fmi3SetFloat64"], fn["fmi3GetFloat64"],
                                  fn["fmi3DoStep"])
            flags = [ctypes.c_bool() for _ in range(3)]
            last = ctypes.c_double()
            refs = [ctypes.byref(f) for f in flags] + [ctypes.byref(last)]
            self._set_inputs = lambda: set_u(c, vr_in, ni, u_p, ni) if ni else 0
            self._get_outputs = lambda: get_y(c, vr_out, no, y_p, no)
            self._do_step = lambda t: step(c, t, h, False, *refs)
            self._step_flags = flags
            getter, setter = fn["fmi3GetFMUState"], fn["fmi3SetFMUState"]
            self._free_state = fn["fmi3FreeFMUState"]
        else:
            set_u, get_y, step = (fn["fmi2SetReal"], fn["fmi2GetReal"],
                                  fn["fmi2DoStep"])
            self._set_inputs = lambda: set_u(c, vr_in, ni, u_p) if ni else 0
            self._get_outputs = lambda: get_y(c, vr_out, no, y_p)
            self._do_step = lambda t: step(c, t, h, 0)
            self._step_flags = []
            getter, setter = fn["fmi2GetFMUstate"], fn["fmi2SetFMUstate"]
            self._free_state = fn["fmi2FreeFMUstate"]
        if not self.all_real:       # typed and array signals
            self._set_inputs = lambda: self._in_ports.write(self._u[:ni])
            self._get_outputs = self._read_typed
        self._saved = ctypes.c_void_p()
        self._save = lambda: getter(c, ctypes.byref(self._saved))
        self._restore = lambda: setter(c, self._saved)

    def _initialize(self, t, x):
        settable = {v.valueReference: x[k] for k, v in enumerate(self._outputs)
                    if v.initial in ("exact", "approx") and v.start is not None
                    and self.all_real}
        self._reset_and_set(settable)
        self._enter_init(float(t))
        y0 = self._read_outputs("reading the initial outputs")
        if not np.allclose(y0, x, rtol=1e-12, atol=1e-12):
            raise ValueError(
                f"{self.name}: initial state {np.asarray(x).tolist()} must "
                f"equal the FMU's initial outputs {y0.tolist()} "
                f"({self._out_ports.labels}) with this run's parameters; "
                f"only outputs with initial='exact' take their start from "
                f"x0.  sb.simulate starts from them when no initial state "
                f"is given; python-control starts from zeros: give it "
                f"X0=block.initial_state(params=...)")
        self._t0, self._steps = float(t), 0
        self._time = float(t)
        self._x_now = np.array(y0)
        self._prev_key = None
        self._terminated, self._told = None, False
        self._last = None
        self._ready = True

    # -- the compiled engine's face (see .kernel) -------------------------
    def kernel_definition(self):
        """This block as the compiled engine fuses it: one ``doStep`` per
        step of the kernel's discrete map, called through the FMU's
        function pointers."""
        from .kernel import cs_definition

        if getattr(self, "_definition", None) is None:
            self.initial_state()        # initialized: the engine checks it
            self._definition = cs_definition(self)
        return self._definition

    def prepare_run(self, params, t0=None, x0=None) -> None:
        """Before a compiled run: python-control's parameter update, then the
        FMU's reset and initialization at ``t0``, checked against ``x0``
        (the outputs there)."""
        self._update_params(params)
        t0 = self._start_time if t0 is None else float(t0)
        if x0 is None:
            x0 = self.initial_state()
        self._initialize(t0, np.asarray(x0, dtype=float))

    def initial_state(self, params: Mapping | None = None) -> np.ndarray:
        """The outputs after the FMU's initialization at ``start_time``,
        with ``start=`` applied and the block's ``params`` updated by
        ``params``: the state a simulation with those parameters must start
        from (the default initial state of :func:`smtrack_blocks.simulate`,
        which passes the run's).  What earlier runs passed does not
        count."""
        with self._params_of_a_run(params):
            self._reset_and_set()
            self._enter_init(self._start_time)
            y0 = self._read_outputs("reading the initial outputs")
        self._ready = False        # the next run initializes again
        return y0

    def set_horizon(self, stop: float | None) -> None:
        """The last time point of the coming run (``sb.simulate`` sets it):
        python-control's loop also updates from the last point and drops
        the result, and from there no ``doStep`` is made, so the FMU never
        steps past the horizon.  None: unknown (every update steps)."""
        self._horizon = None if stop is None else float(stop)

    def _read_outputs(self, what):
        status = self._get_outputs()
        if status > 1:
            self._inst.check(status, what)
        return self._y[:self._out_ports.size].copy()

    def _same_time(self, a, b):
        return abs(a - b) <= 1e-9 * max(1.0, abs(a), self.comm_step)

    def _rhs(self, t, x, u):
        x = np.asarray(x, float)
        u = np.asarray(u, float).reshape(-1)
        last = self._last
        if (last is not None and self._ready and t == last[0]
                and np.array_equal(x, last[1]) and np.array_equal(u, last[2])):
            return last[3].copy()          # the same call again
        if not self._ready:
            self._initialize(t, x)
        if self._terminated is not None:
            return self._after_termination(t)
        if self._horizon is not None and self._time >= self._horizon - \
                1e-9 * max(1.0, abs(self._horizon), self.comm_step) and \
                self._same_time(t, self._time):
            return self._x_now.copy()      # the dropped update: no step
        if self._same_time(t, self._time) and np.array_equal(x, self._x_now):
            if self._can_state:            # keep the state at t for re-calls
                self._inst.check(self._save(), "getFMUstate")
                self._prev_key = (self._time, self._x_now, self._steps)
        elif (self._prev_key is not None and self._same_time(t, self._prev_key[0])
              and np.array_equal(x, self._prev_key[1])):
            self._inst.check(self._restore(), "setFMUstate")
            self._time, self._x_now, self._steps = self._prev_key
        else:
            reason = ("" if self._can_state else
                      "; this FMU cannot save and restore its state "
                      "(canGetAndSetFMUstate is false), so only the next step "
                      "can be computed")
            raise FMUError(
                f"{self.name}: update called at t = {t} with state "
                f"{x.tolist()}, but the FMU is at t = {self._time} with "
                f"outputs {self._x_now.tolist()}: a Co-Simulation FMU steps "
                f"forward from its current communication point (or repeats "
                f"the last step){reason}")
        self._u[:self._in_ports.size] = u
        try:
            status = self._set_inputs()
        except ValueError as err:          # a value its type cannot take
            raise ValueError(f"{self.name}: at t = {t}: {err}") from None
        status |= self._do_step(self._time)
        if self._terminated_by(status):
            # python-control also steps from the last time point (and drops
            # the result): an FMU that stops there must not fail the run
            self._terminated = self._termination_time()
            return np.full(self._out_ports.size, np.nan)
        if status > 1:
            self._inst.check(status, f"doStep at t = {self._time}")
        if self._step_flags and self._step_flags[0].value:
            raise FMUError(f"{self.name}: the FMU asked for event handling "
                           f"at t = {self._time} (eventHandlingNeeded); "
                           f"Co-Simulation event mode is not supported",
                           self._inst.log)
        # communication points t0 + k h, not accumulated sums of h
        next_time = self._t0 + (self._steps + 1) * self.comm_step
        y = self._read_outputs(f"reading outputs at t = {next_time}")
        self._last = (t, x.copy(), u.copy(), y)
        self._steps += 1
        self._time = next_time
        self._x_now = y
        return y.copy()

    def _termination_time(self) -> float:
        """When the FMU ended the simulation: during the step from the
        current communication point."""
        return self._time

    @property
    def terminated_at(self) -> float | None:
        """When the FMU ended the simulation in the last run (the
        communication point its last step started from), or None."""
        return getattr(self, "_terminated", None)

    def run_note(self) -> str | None:
        """After a compiled run that stopped: what the FMU says about it
        (FMI 2: ``fmi2Terminated``), or None."""
        if self._inst.version != 2 or not self._inst.component:
            return None
        try:
            if self._terminated_by(2):          # Discard: ask the status
                return (f"{self.name}: the FMU terminated the simulation "
                        f"(fmi2Terminated)")
        except Exception:
            return None
        return None

    def _terminated_by(self, status: int) -> bool:
        """Whether the last doStep ended the simulation: FMI 3's
        terminateSimulation flag, or FMI 2's Discard with fmi2Terminated."""
        if self._step_flags:
            return bool(self._step_flags[1].value)
        if status != 2:                     # fmi2Discard
            return False
        flag = ctypes.c_int(0)
        query = self._inst.fn["fmi2GetBooleanStatus"]
        from fmpy.fmi2 import fmi2Terminated     # the status kind, 3

        if query(self._inst.component, fmi2Terminated,
                 ctypes.byref(flag)) > 1:
            return False
        return bool(flag.value)

    def _after_termination(self, t):
        """States after the FMU ended the simulation: NaN, said once."""
        if not getattr(self, "_told", False):
            self._told = True
            warnings.warn(
                f"{self.name}: the FMU terminated the simulation at t = "
                f"{self._terminated} (its log: {list(self._inst.log)[-3:]}); "
                f"the states after that are NaN", RuntimeWarning,
                stacklevel=3)
        return np.full(self._out_ports.size, np.nan)

    def __del__(self):
        inst = getattr(self, "_inst", None)
        if inst is not None and getattr(self, "_saved", None) and \
                self._saved.value and inst.component:
            try:
                self._free_state(inst.component, ctypes.byref(self._saved))
            except Exception:
                pass
        super().__del__()


class FMUModelExchangeSampledSystem(FMUCoSimulationSystem):
    """A Model Exchange FMU integrated by the block between communication
    points, events handled (:mod:`.events`), as a discrete-time system.

    Build it with ``fmu_block(path, 'ME', dt=h)``.  Like a Co-Simulation
    block its state is the outputs at the communication point (the FMU
    holds its continuous and discrete states); the inputs are held over a
    step.  ``events`` lists the events of the last run.
    """

    def __init__(self, inst, name, dt, params=None, start=None,
                 start_time=0.0, param_names=None, method="DOP853",
                 rtol=1e-10, atol=1e-12):
        from .events import EventStepper

        md = inst.description
        self._nx = len(md.derivatives)
        self._stepper_options = dict(method=method, rtol=rtol, atol=atol)
        super().__init__(inst, name, dt, params, start, start_time,
                         param_names)
        self._spec.update(method=method, rtol=rtol, atol=atol)
        self._stepper = EventStepper(inst, self._nx,
                                     event_indicator_count(md),
                                     self._in_ports, **self._stepper_options)

    @property
    def events(self) -> list:
        """Every event handled since the last initialization, as
        :class:`~smtrack_blocks.fmu.events.Event` ``(time, kind,
        states_changed)``; kind is 'state', 'time', 'step' or
        'discrete input'."""
        return list(self._stepper.events)

    def _bind(self):
        fn, v3 = self._inst.fn, self._inst.version == 3
        c = self._inst.component
        ni = self._in_ports.size
        if self.all_real:
            get_y = fn["fmi3GetFloat64" if v3 else "fmi2GetReal"]
            vr_out, no, y_p = self._vr_out, self._out_ports.size, self._y_p
            self._get_outputs = (lambda: get_y(c, vr_out, no, y_p, no)) if v3 \
                else (lambda: get_y(c, vr_out, no, y_p))
        else:
            self._get_outputs = self._read_typed
        self._set_inputs = lambda: self._stepper.set_inputs(
            self._time, self._u[:ni])
        h = self.comm_step
        self._do_step = lambda t: self._stepper.advance(t, t + h)
        self._step_flags = []
        prefix = "fmi3" if v3 else "fmi2"
        state = "FMUState" if v3 else "FMUstate"
        getter, setter = fn[f"{prefix}Get{state}"], fn[f"{prefix}Set{state}"]
        self._free_state = fn[f"{prefix}Free{state}"]
        self._saved = ctypes.c_void_p()

        # the stepper's own knowledge (next time event, discrete inputs
        # written) is saved and restored with the FMU's state
        def save():
            self._stepper_saved = self._stepper.snapshot()
            return getter(c, ctypes.byref(self._saved))

        def restore():
            self._stepper.restore(self._stepper_saved)
            return setter(c, self._saved)
        self._save, self._restore = save, restore

    def _enter_init(self, start_time: float) -> None:
        super()._enter_init(start_time)
        self._stepper.start(start_time)

    def _terminated_by(self, status: int) -> bool:
        return self._stepper.terminated is not None

    def _termination_time(self) -> float:
        return self._stepper.terminated

    def kernel_definition(self):
        """Refused: the stepper is Python (scipy's solvers); the diagram
        runs on python-control (``engine='auto'`` says so)."""
        from ..errors import UnsupportedBlockError

        raise UnsupportedBlockError(
            f"FMU block {self.name!r} integrates its Model Exchange FMU "
            f"between communication points with scipy, handling events; the "
            f"compiled engine cannot call it. Run it with "
            f"engine='python-control'", block=self.name,
            reason="integrates its Model Exchange FMU between communication "
                   "points with scipy, handling events")


def _communication_step(dt, what: str) -> float:
    """``dt`` as a float if it is a finite number > 0 (numpy's included);
    a bool is refused (True is not a step of 1 s)."""
    if isinstance(dt, (bool, np.bool_)) or not isinstance(dt, numbers.Real):
        raise TypeError(f"dt = {dt!r} must be a number: {what}")
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt = {dt!r} must be {what}, finite and > 0")
    return float(dt)


def _default_name(description) -> str:
    kind = description.modelExchange or description.coSimulation
    ident = getattr(kind, "modelIdentifier", None) or description.modelName
    return re.sub(r"\W", "_", ident or "fmu")


def fmu_block(path, interface: str | None = None, *, dt: float | None = None,
              name: str | None = None, params: Mapping | None = None,
              start: Mapping | None = None, start_time: float = 0.0,
              param_names=None, integrator: Mapping | None = None):
    """Load an FMU (FMI 2.0 or 3.0) as a python-control system.

    Parameters
    ----------
    path : str or path-like
        The ``.fmu`` file.
    interface : {'ME', 'CS'}, optional
        Model Exchange (continuous-time system) or Co-Simulation
        (discrete-time system); default: Model Exchange if the FMU has it.
    dt : float, optional
        Communication step of the Co-Simulation block (default: the FMU's
        DefaultExperiment stepSize).  For Model Exchange: None (default)
        gives a continuous-time block, whose events (state, time and step
        events, discrete inputs, termination) the compiled engine locates
        and handles like the diagram's switches; python-control's solvers
        cannot, and refuse such a block.  A step gives a sampled block that
        integrates the FMU between communication points itself and handles
        its events (:mod:`smtrack_blocks.fmu.events`) on either engine.
    name : str, optional
        System name (default: the model identifier).
    params : dict, optional
        Values of the FMU's Real parameters, by variable name; the system's
        ``params`` hold every Real parameter with its start value, and
        ``input_output_response(..., params=...)`` overrides them.
    start : dict, optional
        Start values of other Real variables by name (set before
        initialization).
    start_time : float
        Start time given to a Model Exchange FMU at initialization (the
        Co-Simulation FMU starts at the first time of the simulation).
    integrator : dict, optional
        For a sampled Model Exchange block: ``method`` (a
        ``scipy.integrate`` solver, default ``'DOP853'``), ``rtol`` (1e-10)
        and ``atol`` (1e-12) of its integration between events.
    param_names : str or dict, optional
        Keys of the FMU's parameters in python-control's ``params``: a
        prefix (``'left.'`` makes ``'left.mass'``) or ``{FMU name: key}``.
        python-control passes one dictionary to every block of an
        interconnect, so two instances of one FMU need this to take
        different values.

    Returns
    -------
    FMUModelExchangeSystem or FMUCoSimulationSystem
        Signal names are the FMU's variable names (``u[0]``, ``x[0]``, ...).

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    FMUError
        Not an FMU, a broken modelDescription.xml, no binary for this
        machine, or an error reported by the FMU (its log messages are in
        the message).
    ValueError, TypeError
        Bad arguments (named in the message).
    """
    if interface is not None and interface not in ("ME", "CS"):
        raise ValueError(f"interface = {interface!r} must be 'ME', 'CS' or None")
    from .loader import read_description

    description = read_description(path)
    if interface is None:
        interface = "ME" if description.modelExchange is not None else "CS"
    if interface == "CS":
        if dt is None:
            exp = description.defaultExperiment
            dt = float(exp.stepSize) if exp is not None and exp.stepSize else None
        if dt is None:
            raise ValueError("dt = None: give the communication step of the "
                             "Co-Simulation block (the FMU gives no default)")
        dt = _communication_step(dt, "the communication step")
    if interface == "ME" and dt is not None:
        dt = _communication_step(dt, "the communication step of the sampled "
                                     "Model Exchange block (or None for a "
                                     "continuous-time block)")
    if integrator is not None:
        if not isinstance(integrator, Mapping):
            raise TypeError(f"parameter 'integrator' = {integrator!r} must be "
                            f"a dict with keys {list(INTEGRATOR_KEYS)}")
        unknown = sorted(set(integrator) - set(INTEGRATOR_KEYS))
        if unknown:
            raise ValueError(f"parameter 'integrator' has unknown key(s) "
                             f"{unknown}; its keys are "
                             f"{list(INTEGRATOR_KEYS)}")
        if dt is None or interface != "ME":
            raise ValueError("parameter 'integrator' sets the integration of "
                             "a sampled Model Exchange block: give it with "
                             "interface='ME' and dt=")
    name = name or _default_name(description)
    inst = open_fmu(path, interface, name, description)
    if interface == "ME" and dt is not None:
        return FMUModelExchangeSampledSystem(
            inst, name, float(dt), params, start, start_time, param_names,
            **(integrator or {}))
    if interface == "ME":
        return FMUModelExchangeSystem(inst, name, params, start, start_time,
                                      param_names)
    return FMUCoSimulationSystem(inst, name, dt, params, start, start_time,
                                 param_names)
