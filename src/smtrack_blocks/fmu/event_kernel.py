"""The events of a Model Exchange FMU in the compiled kernel.

:func:`me_events` gives an ME block's
:class:`~smtrack_blocks.framework.contract.EventHandling`: its event
indicators (``GetEventIndicators``, then one per discrete input, negative
once the input's value differs from the value last set in event mode) and
its handler (``CompletedIntegratorStep`` after a step; ``EnterEventMode``,
the discrete inputs, ``NewDiscreteStates`` / ``UpdateDiscreteStates`` until
no more updates are needed, the re-initialised states and
``EnterContinuousTimeMode`` at an event).  The calls go through the FMU's
function pointers, as in :mod:`.kernel`.

What must outlive one call (the next time event, the discrete inputs last
set) sits in the block's ``event_memory`` array, which the kernel reads
and writes through ``memcpy`` at its address: numba keeps the arrays a
kernel closes over as constants.
"""

from __future__ import annotations

import ctypes
import ctypes.util

import numpy as np

from .kernel import pointer_function, typed_writer

__all__ = ["me_events", "MAX_EVENT_ITERATIONS"]

_VOID = ctypes.c_void_p
_SIZE = ctypes.c_size_t
# updates of one event iteration before it is called endless
MAX_EVENT_ITERATIONS = 1000


def _memcpy():
    """libc's ``memcpy(dst, src, n)`` as a ctypes function numba calls."""
    libc = ctypes.CDLL(ctypes.util.find_library("c") or None)
    address = ctypes.cast(libc.memcpy, ctypes.c_void_p).value
    return ctypes.CFUNCTYPE(_VOID, _VOID, _VOID, _SIZE)(address)


# how a discrete input's value reaches the FMU (kernel.typed_writer)
AS_FLOAT, ROUNDED, NONZERO = 0, 1, 2


def _discrete_levels(block) -> tuple[np.ndarray, np.ndarray]:
    """Positions of the discrete inputs in the block's input vector, and
    how each reaches the FMU: as a float, rounded (an integer or an
    Enumeration) or as whether it is nonzero (a Boolean)."""
    positions, kinds = [], []
    at = 0
    for port in block._in_ports.ports:
        for _ in port.labels:
            if port.discrete:
                positions.append(at)
                kinds.append(NONZERO if port.call == "Boolean" else
                             AS_FLOAT if port.dtype in (np.float64,
                                                        np.float32)
                             else ROUNDED)
            at += 1
    # (never an empty array: a view of one entry, as numba takes constants)
    n = len(positions)
    return (np.array(positions or [0], dtype=np.int64)[:n],
            np.array(kinds or [0], dtype=np.int64)[:n])


def me_events(block, component: int, load):
    """The events of ``block`` (an FMUModelExchangeSystem) for the kernel.

    Parameters
    ----------
    block : FMUModelExchangeSystem
        With ``event_memory``, ``event_indicators`` and
        ``needs_step_calls`` set.
    component : int
        The instance's address.
    load : callable
        ``load(t, x, u) -> status``: time, states and continuous inputs
        set on the instance (the kernel's own).
    """
    from ..framework.contract import EventHandling

    inst = block._inst
    v3 = inst.version == 3
    fn = inst.fn
    prefix = "fmi3" if v3 else "fmi2"
    nx, nz = block._nx, block.event_indicators
    get_z = pointer_function(fn[f"{prefix}GetEventIndicators"], _VOID, _VOID,
                             _SIZE)
    get_x = pointer_function(fn[f"{prefix}GetContinuousStates"], _VOID,
                             _VOID, _SIZE)
    enter_event = pointer_function(fn[f"{prefix}EnterEventMode"], _VOID)
    enter_continuous = pointer_function(
        fn[f"{prefix}EnterContinuousTimeMode"], _VOID)
    flag = ctypes.c_bool if v3 else ctypes.c_int
    completed = pointer_function(fn[f"{prefix}CompletedIntegratorStep"],
                                 _VOID, flag, _VOID, _VOID)
    if v3:   # (instance, five bool*, double*)
        update = pointer_function(fn["fmi3UpdateDiscreteStates"], _VOID,
                                  _VOID, _VOID, _VOID, _VOID, _VOID, _VOID)
    else:    # (component, fmi2EventInfo*)
        update = pointer_function(fn["fmi2NewDiscreteStates"], _VOID, _VOID)
    copy = _memcpy()
    memory = block.event_memory
    address = memory.ctypes.data
    nmem = memory.shape[0]
    nbytes = 8 * nmem
    dpos, kinds = _discrete_levels(block)
    nd = dpos.shape[0]
    write_discrete = typed_writer(inst, component, block._in_ports,
                                  discrete=True) if nd else None
    step_calls = bool(block.needs_step_calls)

    def read_memory():
        mem = np.empty(nmem)
        copy(mem.ctypes, address, nbytes)
        return mem

    def level(value, k):
        # the value the FMU receives
        if kinds[k] == NONZERO:
            return 1.0 if value != 0.0 else 0.0
        if kinds[k] == ROUNDED:
            return np.rint(value)
        return value

    def indicators(t, x, u, p, z):
        s = load(t, x, u)
        if nz:
            s = max(s, get_z(component, z.ctypes, nz))
        if nd:
            mem = read_memory()
            for k in range(nd):
                z[nz + k] = 1.0 if level(u[dpos[k]], k) == mem[1 + k] \
                    else -1.0
        if s > 1:
            for j in range(nz + nd):
                z[j] = np.nan

    def iterate(flags, when, info):
        # one update of the event iteration: (status, again, terminate,
        # states changed, next time event or inf)
        if v3:
            at = flags.ctypes.data
            s = update(component, at, at + 1, at + 2, at + 3, at + 4,
                       when.ctypes)
            timed = flags[4]
            return (s, flags[0], flags[1], flags[3],
                    when[0] if timed else np.inf)
        s = update(component, info.ctypes)
        copy(when.ctypes, info.ctypes.data + 24, 8)   # after five ints
        return (s, info[0] != 0, info[1] != 0, info[3] != 0,
                when[0] if info[4] != 0 else np.inf)

    def handle(what, t, x, u, p, out):
        mem = read_memory()
        s = 0
        if what == 0:
            # the discrete inputs are not set yet (the memory holds NaN):
            # an event at t0 sets them
            for k in range(nd):
                if level(u[dpos[k]], k) != mem[1 + k]:
                    out[0] = 1.0
        elif what == 1:
            if step_calls:
                asked = np.zeros(2, dtype=np.int32)
                if v3:
                    b = np.zeros(2, dtype=np.bool_)
                    s = completed(component, True, b.ctypes,
                                  b.ctypes.data + 1)
                    asked[0], asked[1] = b[0], b[1]
                else:
                    s = completed(component, 1, asked.ctypes,
                                  asked.ctypes.data + 4)
                if asked[0]:
                    out[0] = 1.0
                if asked[1]:
                    out[1] = 1.0
        else:
            s = enter_event(component)
            if nd:
                s = max(s, write_discrete(u))
                for k in range(nd):
                    mem[1 + k] = level(u[dpos[k]], k)
            flags = np.zeros(8, dtype=np.bool_)
            info = np.zeros(8, dtype=np.int32)
            when = np.zeros(1)
            changed = False
            stop = False
            next_time = np.inf
            settled = False
            for _ in range(MAX_EVENT_ITERATIONS):
                status, again, stop, values, next_time = iterate(flags, when,
                                                                 info)
                s = max(s, status)
                changed = changed or values
                if stop or not again or s > 1:
                    settled = True
                    break
            if not settled:
                s = 3                       # endless: an Error
            if stop:
                out[1] = 1.0
            else:
                s = max(s, enter_continuous(component))
            if changed and nx:
                s = max(s, get_x(component, x.ctypes, nx))
            mem[0] = next_time
            copy(address, mem.ctypes, nbytes)
            out[0] = 1.0
        if s > 1:
            out[2] = 1.0
        out[3] = min(out[3], mem[0])

    labels = tuple(f"z[{j}]" for j in range(nz)) + tuple(
        f"{block.input_labels[int(i)]} changed" for i in dpos)
    return EventHandling(indicators=indicators, count=nz + nd, handle=handle,
                         step_calls=step_calls, labels=labels, pending=nd)
