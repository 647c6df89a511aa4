"""FMU blocks in the fused kernel.

The python-control face of an ME block (:mod:`.block`) makes its FMI calls
from Python: four ctypes calls and two array copies per evaluation, ~10 us,
so a 60 s loop at the compiled engine's step counts spends seconds in
them.  Here the same calls are made from the compiled kernel through the
FMU's C function pointers: :func:`me_definition` gives the block a
:class:`~smtrack_blocks.framework.contract.BlockDefinition` whose ``update`` and
``output`` call ``fmi*SetTime``, ``SetContinuousStates``, ``Set*`` of the
inputs and ``GetDerivatives`` / ``Get*`` of the outputs on the block's own
instance, with the component pointer, value references and function
pointers fixed in the closure (numba calls a ctypes function with ``void*``
arguments directly, ~20 ns a call measured here).

What stays in Python: instantiation and initialization (each run starts
with :meth:`prepare_run`, python-control's ``_update_params`` then the
FMU's reset, parameters, start values and initialization), and the error
message: a status worse than Warning makes the evaluation NaN, so the run
stops as non-finite, and the engine reports the FMU's log.  One instance
cannot be evaluated from several threads, so batches refuse FMU blocks.

A Co-Simulation block (:func:`cs_definition`) is a discrete-time leaf: its
update sets the inputs, makes one ``doStep`` from the communication point
the kernel's time grid gives (``t0 + k h``) and reads the outputs, its new
state; the kernel's discrete map calls it once per step, in order, so the
Python face's cache and state restore are not needed.  An FMU that ends the
simulation makes the rest of the run NaN.
"""

from __future__ import annotations

import ctypes

import numpy as np

__all__ = ["me_definition", "cs_definition", "feeds_through",
           "pointer_function", "typed_writer"]

_VOID = ctypes.c_void_p
_INT = ctypes.c_int


def pointer_function(function, *argtypes):
    """``function`` (a ctypes function of the binary) with ``void*``
    arguments, which numba passes arrays' data to."""
    address = ctypes.cast(function, ctypes.c_void_p).value
    return ctypes.CFUNCTYPE(_INT, *argtypes)(address)


def _no_call(values) -> int:
    return 0


def _typed_chain(inst, component: int, ports, direction: str, make,
                 discrete: bool | None = None):
    """One closure per FMI function of ``ports`` (``direction`` 'Get' or
    'Set'; ``discrete`` as :meth:`Ports.groups_of`), each calling the one
    built before it: numba compiles the chain into one function.
    ``make(function, component, vrs, positions, dtype, call, v3,
    previous)`` builds a link."""
    size = ctypes.c_size_t
    v3 = inst.version == 3
    chain = _no_call
    for call, dtype, vrs, positions in ports.groups_of(discrete):
        function = pointer_function(
           inst.fn[f"fmi{inst.version}{direction}{call}"], _VOID, _VOID,
           size, _VOID, *((size,) if v3 else ()))
        chain = make(function, component, vrs, positions, dtype, call, v3,
                     chain)
    return chain


def typed_writer(inst, component: int, ports,
                 discrete: bool | None = None) -> object:
    """``write(u) -> status``: the signals ``u`` written through each FMI
    function of ``ports``, in its C type (rounded and range-checked for
    integers: a value the type cannot take is an Error, which stops the
    run as non-finite); only the discrete ports (``discrete=True``), only
    the others (False), or all (None)."""
    return _typed_chain(inst, component, ports, "Set", _group_writer,
                        discrete)


def _typed_reader(inst, component: int, ports) -> object:
    """``read(y) -> status``: every output into the float vector ``y``."""
    return _typed_chain(inst, component, ports, "Get", _group_reader)


def _group_writer(setter, component, vrs, positions, dtype, call, v3,
                  previous):
    n, m = vrs.shape[0], positions.shape[0]
    boolean = call == "Boolean"
    floating = dtype in (np.float64, np.float32)
    if not floating and not boolean:
        info = np.iinfo(dtype)
        low, high = float(info.min), float(info.max)
    else:
        low = high = 0.0

    def write(u):
        status = previous(u)
        buf = np.empty(m, dtype)
        for i in range(m):
            value = u[positions[i]]
            if floating:
                buf[i] = value
            elif boolean:
                buf[i] = value != 0.0
            else:
                rounded = np.rint(value)
                if not (low <= rounded <= high):
                    return 3             # Error: NaN or out of range
                buf[i] = rounded
        if v3:
            return max(status, setter(component, vrs.ctypes, n, buf.ctypes,
                                      m))
        return max(status, setter(component, vrs.ctypes, n, buf.ctypes))
    return write


def _group_reader(getter, component, vrs, positions, dtype, call, v3,
                  previous):
    n, m = vrs.shape[0], positions.shape[0]

    def read(y):
        status = previous(y)
        buf = np.zeros(m, dtype)
        if v3:
            status = max(status, getter(component, vrs.ctypes, n,
                                        buf.ctypes, m))
        else:
            status = max(status, getter(component, vrs.ctypes, n,
                                        buf.ctypes))
        for i in range(m):
            y[positions[i]] = buf[i]      # cast to float64 on store
        return status
    return read


def feeds_through(description, inputs) -> bool:
    """Whether an output depends on an input at the same instant, from the
    model structure (an output without listed dependencies may depend on
    anything)."""
    names = {v.name for v in inputs}
    for output in description.outputs:
        if output.dependencies is None:
            return True
        if any(d.name in names for d in output.dependencies):
            return True
    return False


def me_definition(block, events=None):
    """The contract definition of ``block`` (an FMUModelExchangeSystem).

    ``events(block, component, load)``, if given, makes the definition's
    :class:`~smtrack_blocks.framework.contract.EventHandling` (see
    :mod:`.event_kernel`) from the kernel's ``load(t, x, u)``; the discrete
    inputs are then written by the events only."""
    from ..framework.contract import BlockDefinition

    inst = block._inst
    v3 = inst.version == 3
    fn = inst.fn
    size = ctypes.c_size_t
    set_time = pointer_function(fn["fmi3SetTime" if v3 else "fmi2SetTime"],
                                _VOID, ctypes.c_double)
    set_x = pointer_function(fn["fmi3SetContinuousStates" if v3
                                else "fmi2SetContinuousStates"],
                             _VOID, _VOID, size)
    get_dx = pointer_function(fn["fmi3GetContinuousStateDerivatives" if v3
                                 else "fmi2GetDerivatives"],
                              _VOID, _VOID, size)
    if v3:   # (c, vr, nvr, values, nvalues)
        set_u = pointer_function(fn["fmi3SetFloat64"], _VOID, _VOID, size,
                                 _VOID, size)
        get_y = pointer_function(fn["fmi3GetFloat64"], _VOID, _VOID, size,
                                 _VOID, size)
    else:    # (c, vr, nvr, values)
        set_u = pointer_function(fn["fmi2SetReal"], _VOID, _VOID, size,
                                 _VOID)
        get_y = pointer_function(fn["fmi2GetReal"], _VOID, _VOID, size,
                                 _VOID)
    component = int(ctypes.cast(inst.component, ctypes.c_void_p).value
                    if not isinstance(inst.component, int)
                    else inst.component)
    nx, ni, no = block._nx, block._in_ports.size, block._out_ports.size
    vr_in = np.array([v.valueReference for v in block._inputs] or [0],
                     dtype=np.uint32)
    vr_out = np.array([v.valueReference for v in block._outputs] or [0],
                      dtype=np.uint32)

    # The FMI 2 and FMI 3 setters differ by one argument: two closures,
    # chosen here, so that the kernel has no branch on the version.
    discrete = bool(block._in_ports.discrete)
    if not block.all_real or discrete:   # typed or array signals, or some
        # set in event mode only: one call per type
        write_u = typed_writer(inst, component, block._in_ports,
                               discrete=False if discrete else None)
        read_y = _typed_reader(inst, component, block._out_ports)

        def load(t, x, u):
            s = set_time(component, t)
            if nx:
                s = max(s, set_x(component, x.ctypes, nx))
            return max(s, write_u(u))

        def read_outputs(y):
            return read_y(y)
    elif v3:
        def load(t, x, u):
            s = set_time(component, t)
            if nx:
                s = max(s, set_x(component, x.ctypes, nx))
            if ni:
                s = max(s, set_u(component, vr_in.ctypes, ni, u.ctypes, ni))
            return s

        def read_outputs(y):
            return get_y(component, vr_out.ctypes, no, y.ctypes, no)
    else:
        def load(t, x, u):
            s = set_time(component, t)
            if nx:
                s = max(s, set_x(component, x.ctypes, nx))
            if ni:
                s = max(s, set_u(component, vr_in.ctypes, ni, u.ctypes))
            return s

        def read_outputs(y):
            return get_y(component, vr_out.ctypes, no, y.ctypes)

    def fmu_update(t, x, u, p, dx):
        s = max(load(t, x, u), get_dx(component, dx.ctypes, nx))
        if s > 1:                  # Error, Fatal: stop the run (NaN)
            for i in range(nx):
                dx[i] = np.nan

    def fmu_output(t, x, u, p, y):
        s = max(load(t, x, u), read_outputs(y))
        if s > 1:
            for i in range(no):
                y[i] = np.nan

    return BlockDefinition(
        kind=f"fmu {block.name}", update=fmu_update if nx else None,
        output=fmu_output, inputs=tuple(block.input_labels),
        outputs=tuple(block.output_labels),
        states=tuple(block.state_labels),
        feedthrough=feeds_through(inst.description, block._inputs),
        events=events(block, component, load) if events else None)


def cs_definition(block):
    """The contract definition of ``block`` (an FMUCoSimulationSystem)."""
    from ..framework.contract import BlockDefinition, state_output

    inst = block._inst
    v3 = inst.version == 3
    fn = inst.fn
    size = ctypes.c_size_t
    component = int(ctypes.cast(inst.component, ctypes.c_void_p).value
                    if not isinstance(inst.component, int)
                    else inst.component)
    ni, no = block._in_ports.size, block._out_ports.size
    h = float(block.comm_step)
    vr_in = np.array([v.valueReference for v in block._inputs] or [0],
                     dtype=np.uint32)
    vr_out = np.array([v.valueReference for v in block._outputs] or [0],
                      dtype=np.uint32)
    typed = not block.all_real     # typed or array signals: a call per type
    if v3:
        set_u = pointer_function(fn["fmi3SetFloat64"], _VOID, _VOID, size,
                                 _VOID, size)
        get_y = pointer_function(fn["fmi3GetFloat64"], _VOID, _VOID, size,
                                 _VOID, size)
        if typed:
            write_u = typed_writer(inst, component, block._in_ports)
            read_y = _typed_reader(inst, component, block._out_ports)
        else:
            def write_u(u):
                return set_u(component, vr_in.ctypes, ni, u.ctypes, ni) \
                    if ni else 0

            def read_y(y):
                return get_y(component, vr_out.ctypes, no, y.ctypes, no)
        # (c, t, h, noSetFMUStatePriorToCurrentPoint, eventHandlingNeeded*,
        #  terminateSimulation*, earlyReturn*, lastSuccessfulTime*)
        do_step = pointer_function(fn["fmi3DoStep"], _VOID, ctypes.c_double,
                                   ctypes.c_double, ctypes.c_bool, _VOID,
                                   _VOID, _VOID, _VOID)
        def advance(t, u):
            # the flags the FMU writes, in memory of this call (bool = 1
            # byte): eventHandlingNeeded, terminateSimulation, earlyReturn
            flags = np.zeros(3, dtype=np.bool_)
            last = np.zeros(1)
            at = flags.ctypes.data
            s = write_u(u)
            s = max(s, do_step(component, t, h, False, at, at + 1, at + 2,
                               last.ctypes))
            if flags[0] or flags[1]:     # events are not handled: stop
                s = 5
            return s

    else:
        set_u = pointer_function(fn["fmi2SetReal"], _VOID, _VOID, size,
                                 _VOID)
        get_y = pointer_function(fn["fmi2GetReal"], _VOID, _VOID, size,
                                 _VOID)
        do_step = pointer_function(fn["fmi2DoStep"], _VOID, ctypes.c_double,
                                   ctypes.c_double, ctypes.c_int)
        if typed:
            write_u = typed_writer(inst, component, block._in_ports)
            read_y = _typed_reader(inst, component, block._out_ports)
        else:
            def write_u(u):
                return set_u(component, vr_in.ctypes, ni, u.ctypes) \
                    if ni else 0

            def read_y(y):
                return get_y(component, vr_out.ctypes, no, y.ctypes)

        def advance(t, u):
            return max(write_u(u), do_step(component, t, h, 0))

    def fmu_step(t, x, u, p, x_next):
        # > 1: Discard (an FMI 2 FMU that terminated), Error, Fatal, or
        # an FMI 3 FMU that asked for events or to terminate
        if advance(t, u) > 1 or read_y(x_next) > 1:
            for i in range(no):
                x_next[i] = np.nan

    return BlockDefinition(
        kind=f"fmu {block.name}", update=fmu_step, output=state_output(no),
        inputs=tuple(block.input_labels), outputs=tuple(block.output_labels),
        states=tuple(block.state_labels), feedthrough=False)
