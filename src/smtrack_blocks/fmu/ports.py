"""An FMU's variables of every type as python-control's float signals.

python-control signals and parameters are floats.  Here each FMU variable
becomes one signal (a scalar) or one per element (an FMI 3 array
``u`` of shape (2,) gives ``u[0]``, ``u[1]``; shape (2, 3) gives
``u[0,0]`` ... in row-major order), and the values cross the FMI
interface in their own type:

* FMI 2: Real (``fmi2SetReal``), Integer and Enumeration (``fmi2SetInteger``),
  Boolean (``fmi2SetBoolean``, an int);
* FMI 3: Float64, Float32, Int8 ... UInt64 and Boolean with their own
  functions, Enumeration through ``fmi3SetInt64``.

A float written to an integer or Enumeration variable is rounded to the
nearest integer (halves to even, numpy's ``rint``) and must fit the type;
to a Boolean, anything but 0.0 is true.  Reading turns every type into a
float (true is 1.0).  String, Binary and Clock variables are not signals:
:func:`ports` refuses them by name.
"""

from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass

import numpy as np

from .loader import FMUError

__all__ = ["Port", "Ports", "ports", "variable_shape", "start_value",
           "to_fmi", "REAL_CALLS"]

# FMI type -> (the name in fmi*Get<name> / fmi*Set<name>, numpy dtype)
_FMI2 = {"Real": ("Real", np.float64), "Integer": ("Integer", np.int32),
         "Enumeration": ("Integer", np.int32),
         "Boolean": ("Boolean", np.int32)}
_FMI3 = {"Float64": ("Float64", np.float64), "Float32": ("Float32", np.float32),
         "Int8": ("Int8", np.int8), "UInt8": ("UInt8", np.uint8),
         "Int16": ("Int16", np.int16), "UInt16": ("UInt16", np.uint16),
         "Int32": ("Int32", np.int32), "UInt32": ("UInt32", np.uint32),
         "Int64": ("Int64", np.int64), "UInt64": ("UInt64", np.uint64),
         "Boolean": ("Boolean", np.bool_),
         "Enumeration": ("Int64", np.int64)}
REAL_CALLS = ("Real", "Float64")


@dataclass
class Port:
    """One FMU variable as signals.

    Attributes
    ----------
    variable : fmpy ScalarVariable
    labels : list of str
        Its signal names (one per element).
    shape : tuple
        () for a scalar, else the FMI 3 array's dimensions.
    call : str
        ``Real``, ``Integer``, ``Float32``, ... (the FMI function's name part).
    dtype : numpy dtype
        The C type of the values at the interface.
    """

    variable: object
    labels: list
    shape: tuple
    call: str
    dtype: type

    @property
    def size(self) -> int:
        return len(self.labels)

    @property
    def discrete(self) -> bool:
        """Only settable in event mode (Model Exchange)."""
        return self.variable.variability in ("discrete", "fixed", "tunable",
                                             "constant")


def variable_shape(description, variable) -> tuple:
    """The dimensions of an FMI 3 array variable (() for a scalar): each
    a number, or the start value of the structural parameter it names."""
    by_vr = None
    shape = []
    for dim in variable.dimensions or ():
        if dim.start is not None:
            shape.append(int(dim.start))
            continue
        if by_vr is None:
            by_vr = {v.valueReference: v for v in description.modelVariables}
        size = by_vr.get(dim.valueReference)
        if size is None or size.start is None:
            raise FMUError(f"variable {variable.name!r}: its dimension names "
                           f"value reference {dim.valueReference}, which has "
                           f"no start value")
        shape.append(int(float(size.start)))
    return tuple(shape)


def start_value(variable, shape=()) -> float | np.ndarray | None:
    """The start value as a float (an array for an FMI 3 array variable;
    Booleans as 0.0 / 1.0), None without one; Strings stay strings."""
    raw = variable.start
    if raw is None:
        return None
    if variable.type == "String":
        return raw
    words = str(raw).split() if isinstance(raw, str) else [raw]

    def number(word):
        if isinstance(word, str) and word.lower() in ("true", "false"):
            return 1.0 if word.lower() == "true" else 0.0
        return float(word)

    values = [number(w) for w in words]
    if not shape:
        return values[0]
    size = math.prod(shape)
    if len(values) == 1:
        values = values * size
    return np.array(values, dtype=float).reshape(shape)


def _labels(name: str, shape: tuple) -> list[str]:
    if not shape:
        return [name]
    return [f"{name}[{','.join(str(i) for i in index)}]"
            for index in np.ndindex(*shape)]


def ports(inst, variables, role: str) -> list[Port]:
    """``variables`` of ``inst`` as ports (``role`` names them in
    messages: 'input', 'output').

    Raises
    ------
    FMUError
        For a String, Binary or Clock variable, which has no float signal.
    """
    table = _FMI3 if inst.version == 3 else _FMI2
    out = []
    for v in variables:
        if v.type not in table:
            raise FMUError(
                f"{inst.path!r}: {role} {v.name!r} is of type {v.type}, which "
                f"is not a number; python-control signals are floats "
                f"(String, Binary and Clock {role}s are not supported)")
        call, dtype = table[v.type]
        shape = variable_shape(inst.description, v)
        out.append(Port(v, _labels(v.name, shape), shape, call, dtype))
    return out


def to_fmi(values: np.ndarray, port_dtype, labels,
           boolean: bool = False) -> np.ndarray:
    """Floats as the values of a variable of C type ``port_dtype``
    (rounded for integers; for a Boolean, ``boolean`` True: nonzero is
    true, in C type ``port_dtype``, FMI 2's int or FMI 3's bool).

    Raises
    ------
    ValueError
        For NaN, or a value outside the integer type's range, naming the
        signal.
    """
    values = np.asarray(values, dtype=float)
    if port_dtype is np.float64:
        return values
    if port_dtype is np.float32:
        return values.astype(np.float32)
    if boolean or port_dtype is np.bool_:
        return (values != 0.0).astype(port_dtype)
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        i = bad[0]
        raise ValueError(f"signal {labels[i]!r} = {float(values[i])!r} "
                         f"cannot be written to an integer variable (it must "
                         f"be finite)")
    rounded = np.rint(values)
    info = np.iinfo(port_dtype)
    outside = np.flatnonzero((rounded < info.min) | (rounded > info.max))
    if outside.size:
        i = outside[0]
        raise ValueError(f"signal {labels[i]!r} = {float(values[i])!r} is "
                         f"outside the range of its FMU type "
                         f"{np.dtype(port_dtype).name} [{info.min}, "
                         f"{info.max}]")
    return rounded.astype(port_dtype)


class Ports:
    """Reads and writes of a list of ports, grouped by FMI function.

    Parameters
    ----------
    inst : FMUInstance
    port_list : list of Port
        In signal order.
    """

    def __init__(self, inst, port_list: list[Port]):
        self._inst = inst
        self.ports = list(port_list)
        self.labels = [label for p in self.ports for label in p.labels]
        self.size = len(self.labels)
        # which signals belong to discrete variables (event mode only)
        self.discrete_mask = np.array([p.discrete for p in self.ports
                                       for _ in p.labels], dtype=bool)
        groups: dict[str, list] = {}
        at = 0
        for p in self.ports:
            groups.setdefault(p.call, []).append((p, at))
            at += p.size
        self._groups = []
        version = inst.version
        for call, members in groups.items():
            dtype = members[0][0].dtype
            vrs = [p.variable.valueReference for p, _ in members]
            positions = np.concatenate([np.arange(a, a + p.size)
                                        for p, a in members])
            labels = [self.labels[i] for i in positions]
            ctype = ctypes.c_bool if dtype is np.bool_ else \
                np.ctypeslib.as_ctypes_type(np.dtype(dtype))
            offsets, start = [], 0
            for p, _ in members:
                offsets.append((start, p.size))
                start += p.size
            self._groups.append(dict(
                call=call, dtype=dtype, positions=positions, labels=labels,
                vrs=vrs, offsets=offsets, pointer=ctypes.POINTER(ctype),
                discrete=[p.discrete for p, _ in members],
                get=inst.fn[f"fmi{version}Get{call}"],
                set=inst.fn[f"fmi{version}Set{call}"]))

    @property
    def groups(self) -> list[tuple]:
        """``(call, dtype, value references, positions)`` per FMI function:
        the positions of its values in the signal vector (what the
        compiled kernel's typed calls need)."""
        return self.groups_of(None)

    def groups_of(self, discrete: bool | None) -> list[tuple]:
        """:attr:`groups` of the discrete ports only (``discrete=True``),
        of the others (False) or of all (None); groups left empty are
        dropped."""
        out = []
        for g in self._groups:
            keep = [k for k, d in enumerate(g["discrete"])
                    if discrete is None or d == discrete]
            if not keep:
                continue
            positions = np.asarray(g["positions"], dtype=np.int64)
            chosen = np.concatenate([positions[a:a + n] for k, (a, n)
                                     in enumerate(g["offsets"]) if k in keep])
            out.append((g["call"], g["dtype"],
                        np.array([g["vrs"][k] for k in keep], dtype=np.uint32),
                        chosen))
        return out

    @property
    def all_real_scalars(self) -> bool:
        """Every port a scalar Real / Float64 (the compiled engine's case)."""
        return all(p.call in REAL_CALLS and not p.shape for p in self.ports)

    @property
    def discrete(self) -> list[Port]:
        return [p for p in self.ports if p.discrete]

    def _call(self, function, vrs, data) -> int:
        args = [self._inst.component, (ctypes.c_uint * len(vrs))(*vrs),
                len(vrs), data.ctypes.data_as(ctypes.POINTER(
                    ctypes.c_bool if data.dtype == np.bool_ else
                    np.ctypeslib.as_ctypes_type(data.dtype)))]
        if self._inst.version == 3:
            args.append(data.size)
        return function(*args)

    def write(self, values, discrete: bool | None = None) -> int:
        """Write the signals ``values`` (floats, in signal order): all of
        them, only the discrete ports (``discrete=True``) or only the
        others (False).  Returns the worst FMI status."""
        values = np.asarray(values, dtype=float).reshape(-1)
        worst = 0
        for g in self._groups:
            keep = [k for k, d in enumerate(g["discrete"])
                    if discrete is None or d == discrete]
            if not keep:
                continue
            data = to_fmi(values[g["positions"]], g["dtype"], g["labels"],
                          boolean=g["call"] == "Boolean")
            parts = [data[a:a + n] for k, (a, n) in enumerate(g["offsets"])
                     if k in keep]
            data = np.ascontiguousarray(np.concatenate(parts))
            worst = max(worst, self._call(g["set"],
                                          [g["vrs"][k] for k in keep], data))
        return worst

    def read(self) -> tuple[np.ndarray, int]:
        """All signals as floats, and the worst FMI status."""
        out = np.empty(self.size)
        worst = 0
        for g in self._groups:
            data = np.zeros(len(g["positions"]), dtype=g["dtype"])
            worst = max(worst, self._call(g["get"], g["vrs"], data))
            out[g["positions"]] = data.astype(float)
        return out, worst
