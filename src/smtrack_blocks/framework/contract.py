"""The block contract: one definition per block, two faces.

A block is defined once by a :class:`BlockDefinition`: plain functions
``update(t, x, u, p, dx)`` and ``output(t, x, u, p, y)`` written in the numpy
subset that numba compiles, the block's signal names, its parameters and
whether its output feeds the input straight through.  ``p`` is a flat
float64 array: the block's structural constants (``config``) first, then
every parameter flattened in declaration order, then the mode slots of its
switches.

The rules a kernel follows (the internals page of the documentation says
what each is worth):

* write the result into the last argument, do not return a new array;
* build kernels as closures over the block's structure (dimension,
  switching kind, law, obstacle count); ``config`` records it in ``p``;
* call helpers with scalars, not arrays;
* read ``p`` by integer index only (``p[j]``: no slices, no array
  operations); the compiled engine hands it over as a tuple;
* take ``sign`` of an input through
  :func:`smtrack_blocks.framework.switch_functions.locked_sign` with the input and its
  mode slot ``p[mode_offset + j]``, and declare the input in ``switches``
  (other discontinuities are declared as surfaces, see
  :func:`smtrack_blocks.framework.discontinuities.declare_switches`);
* for the SIMD lanes of batches: loop with ``for ... in range(...)`` whose
  bounds are literals once the closure is known, index the four arrays by
  what is then a literal, branch with ``if``/``else`` blocks that only
  assign; no ``while``, ``break``, early ``return``, nested function or
  array passed on or sliced; call arithmetic, ``abs``/``min``/``max``,
  ``np.clip`` on numbers, ``math.sqrt``/``copysign`` and
  ``tanh``/``exp``/``sin``/``cos`` (of ``math``, or of numpy in a user's
  module); divide by a parameter as a product with its reciprocal,
  ``x * (1.0 / p[k])``.

A user's function that *returns* its vector (a ``ct.nlsys``, an
:func:`~smtrack_blocks.equation_block`) becomes a kernel that is its own
body (:mod:`smtrack_blocks.framework.translate.direct_kernels`).

From that definition come :class:`BlockSystem`, the python-control face (a
:class:`control.NonlinearIOSystem` whose ``params`` dictionary holds the
defaults), and the compiled face (:mod:`smtrack_blocks.compiled`), which
fuses the same functions into one kernel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Callable, Mapping

import control as ct
import numpy as np

from .checks import number_array
from ..errors import ParameterError

__all__ = [
    "ParamSpec",
    "BlockDefinition",
    "EventHandling",
    "BlockSystem",
    "vector_labels",
    "mode_offset",
    "ParameterError",
    "state_output",
    "indexed_read",
    "rename_params",
    "holds_instance",
]


def vector_labels(base: str, n: int) -> tuple[str, ...]:
    """Indexed signal labels ``base[0] ... base[n-1]`` (``base`` if n == 0)."""
    return tuple(f"{base}[{i}]" for i in range(n))


def state_output(n: int):
    """``output(t, x, u, p, y)`` of a block whose ``n`` outputs are its
    states."""
    def output(t, x, u, p, y):
        for i in range(n):
            y[i] = x[i]
    return output


def indexed_read(p: str, start: int, shape: tuple) -> str:
    """Source of the value of a parameter packed at ``p[start]`` with
    ``shape``, read by index as the contract asks: ``p[3]`` for a scalar,
    ``np.array((p[3], p[4],)).reshape((2,))`` for a vector (the tuple the
    kernel hands a block cannot be sliced into an array)."""
    if shape == ():
        return f"{p}[{start}]"
    count = int(math.prod(shape))
    items = ", ".join(f"{p}[{start + j}]" for j in range(count))
    return f"np.array(({items},)).reshape({tuple(shape)!r})"


def mode_offset(config, params) -> int:
    """Index in ``p`` of a block's first mode slot: after ``config`` and
    every parameter.  Block factories compute it before building their
    kernels, which read ``p[mode_offset + j]`` for switch ``j``."""
    return len(config) + sum(spec.size for spec in params)


_RULES: dict[str, tuple[Callable[[np.ndarray], bool], str]] = {
    "finite": (lambda v: bool(np.all(np.isfinite(v))), "be finite"),
    "positive": (lambda v: bool(np.all(np.isfinite(v)) and np.all(v > 0)),
                 "be finite and > 0"),
    "nonnegative": (lambda v: bool(np.all(np.isfinite(v)) and np.all(v >= 0)),
                    "be finite and >= 0"),
}


@dataclass(frozen=True)
class ParamSpec:
    """One block parameter.

    Parameters
    ----------
    name : str
        Key in the system's ``params`` dictionary.  Names are global inside
        a ``ct.interconnect`` (python-control passes every key to every
        subsystem), so blocks that share a name (``alpha``, ``beta``) share
        the value on purpose.
    shape : tuple of int
        Shape of the packed value; a scalar given for a vector parameter is
        broadcast.
    default : array_like
        Default value.
    rule : {'finite', 'positive', 'nonnegative'}
        Condition the value must satisfy; checked before a simulation.
    doc : str
        One-line meaning, used in error messages and docs.
    """

    name: str
    shape: tuple[int, ...]
    default: object
    rule: str = "finite"
    doc: str = ""

    def __post_init__(self):
        # a factory's argument becomes the default: refuse "0.1" here,
        # before defaults() would float() it
        number_array(f"parameter {self.name!r}", self.default)

    @property
    def size(self) -> int:
        return int(math.prod(self.shape))

    def coerce(self, value, owner: str) -> np.ndarray:
        """Return ``value`` as a flat float array, or raise naming the rule."""
        arr = number_array(f"{owner}: parameter {self.name!r}", value)
        if self.size == 0 and arr.size > 0:
            # a scalar would broadcast to nothing and be dropped silently
            raise ParameterError(
                f"{owner}: parameter {self.name!r} = {np.asarray(value)!r} "
                f"has no entries to set: the block was built with none "
                f"(shape {self.shape}; a loop without obstacles has no "
                f"obstacle parameters: give the builder obstacles=...)")
        if arr.shape != self.shape:
            try:
                arr = np.broadcast_to(arr, self.shape)
            except ValueError:
                raise ParameterError(
                    f"{owner}: parameter {self.name!r} has shape {arr.shape}; "
                    f"it must be a scalar or have shape {self.shape}") from None
        check, words = _RULES[self.rule]
        if not check(arr):
            raise ParameterError(
                f"{owner}: parameter {self.name!r} = {np.asarray(value)!r} "
                f"must {words}")
        return np.ascontiguousarray(arr, dtype=float).reshape(-1)


@dataclass(frozen=True)
class EventHandling:
    """The events of a block whose states jump (a Model Exchange FMU), as
    the compiled engine takes them.

    Parameters
    ----------
    indicators : callable
        ``indicators(t, x, u, p, z)`` writes ``count`` event indicators
        into ``z``; an event is due when one leaves its domain (``z > 0``
        or ``z < 0``; zero belongs to both).  The engine locates that
        instant as it locates a switch.
    count : int
        Number of indicators.
    handle : callable
        ``handle(what, t, x, u, p, out)``, called with the block's inputs
        and states at ``t``: ``what`` 0 at the run's start, 1 after each
        accepted step (the block may ask for an event: ``out[0] = 1``),
        2 for an event (its handling, ``x`` rewritten where the states
        jump, ``out[0] = 1``).  Every call sets ``out[3]`` to
        ``min(out[3], next time event)``, ``out[1] = 1`` to end the run,
        ``out[2] = 1`` on failure.
    step_calls : bool
        Whether ``handle`` needs the calls after each step (``what`` 1).
    labels : tuple of str
        One per indicator.
    pending : int
        The last ``pending`` indicators are negative while an input the
        block takes in event mode only has changed since its last event:
        after an event of any block, the engine handles the events again
        at the same instant until none is pending.
    """

    indicators: Callable
    count: int
    handle: Callable
    step_calls: bool = True
    labels: tuple[str, ...] = ()
    pending: int = 0


@dataclass(frozen=True)
class BlockDefinition:
    """Everything the two faces of a block are generated from.

    Parameters
    ----------
    kind : str
        Short block type name (used as default system name).
    update : callable or None
        ``update(t, x, u, p, dx)`` writes dx/dt (or ``x[k+1]`` for sampled
        blocks) into ``dx``; None for static blocks.
    output : callable
        ``output(t, x, u, p, y)`` writes the outputs into ``y``.  Pure (no
        other side effect), safe at zero inputs.
    inputs, outputs, states : tuple of str
        Signal labels, e.g. ``('grad[0]', 'grad[1]')``.
    params : tuple of ParamSpec
        Parameters, packed after ``config`` in this order.
    config : tuple of float
        Structural constants fixed at construction (dimension, switching kind,
        obstacle count, ...), packed first.
    feedthrough : bool
        Whether ``output`` depends on ``u`` (orders evaluation).
    compilable : bool
        False when the functions call back into Python (user callables).
    check : callable, optional
        ``check(values, owner)``, given the coerced flat values, for rules that involve several parameters
        (``mass_min <= mass_max``); raises or warns.
    switches : tuple of int
        Inputs whose ``sign`` the kernels take (their zero crossings are
        the block's discontinuities).  Switch ``j`` of input
        ``switches[j]`` reads its mode from ``p[mode_offset + j]`` through
        :func:`~smtrack_blocks.framework.switch_functions.locked_sign`; :meth:`pack` leaves
        the slots NaN, which computes the sign.  The compiled engine's
        adaptive methods assume a switch's input does not depend, at the
        same instant, on the value of a switch (a sign that feeds another
        sign through feed-through blocks only): there must be a state
        between them.
    surfaces : tuple of (callable, int)
        Switches on expressions other than an input, each
        ``(kernel, count)``: ``kernel(t, x, u, p, g)`` writes ``count``
        switching functions into ``g`` (zero on the surface).  Surface
        ``j`` (counted over all kernels, in order) reads its mode from
        ``p[mode_offset + len(switches) + j]``.  The translators of users'
        functions declare them (:mod:`smtrack_blocks.framework.discontinuities`).
    surface_labels : tuple of str
        One per surface, as written (``'x[0] > 1'``).
    undeclared : tuple of str
        Discontinuities on signals the block's functions have but that are
        not declared (the engine integrates across them), with why.
    events : EventHandling, optional
        The block's events (an FMU's state, time and step events), which
        only the compiled engine can stop at.
    """

    kind: str
    update: Callable | None
    output: Callable
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    states: tuple[str, ...] = ()
    params: tuple[ParamSpec, ...] = ()
    config: tuple[float, ...] = ()
    feedthrough: bool = False
    compilable: bool = True
    check: Callable[[Mapping, str], None] | None = None
    switches: tuple[int, ...] = ()
    surfaces: tuple = ()
    surface_labels: tuple[str, ...] = ()
    undeclared: tuple[str, ...] = ()
    events: EventHandling | None = None

    def __post_init__(self):
        bad = [i for i in self.switches
               if not (isinstance(i, int) and 0 <= i < len(self.inputs))]
        if bad or len(set(self.switches)) != len(self.switches):
            raise ValueError(
                f"{self.kind}: switches = {self.switches!r} must be distinct "
                f"input indices in 0..{len(self.inputs) - 1}")
        if sum(count for _, count in self.surfaces) != len(
                self.surface_labels):
            raise ValueError(
                f"{self.kind}: surfaces write "
                f"{sum(count for _, count in self.surfaces)} switching "
                f"functions but surface_labels names "
                f"{len(self.surface_labels)}")

    @property
    def mode_offset(self) -> int:
        """Index in ``p`` of the first mode slot (see ``switches``)."""
        return mode_offset(self.config, self.params)

    @property
    def param_names(self) -> tuple[str, ...]:
        return tuple(spec.name for spec in self.params)

    def defaults(self) -> dict:
        """The parameter defaults, as given to ``params`` of the system."""
        return {spec.name: np.array(spec.default, dtype=float)
                if np.ndim(spec.default) else float(spec.default)
                for spec in self.params}

    def offsets(self) -> dict[str, slice]:
        """Where each parameter sits in the packed array."""
        out, start = {}, len(self.config)
        for spec in self.params:
            out[spec.name] = slice(start, start + spec.size)
            start += spec.size
        return out

    def pack(self, values: Mapping, owner: str | None = None,
             coerced: dict | None = None) -> np.ndarray:
        """Pack ``config`` and the parameters into one float64 array.

        ``values`` may hold keys of other blocks (python-control passes the
        whole dictionary to every subsystem); they are ignored here.  The
        mode slots of ``switches`` come last, NaN (unlocked).  ``coerced``:
        values coerced before, by parameter and value (a batch passes one
        for all its rows, whose values mostly repeat); the block's rule
        (``check``) is applied to every set of values all the same.
        """
        owner = owner or self.kind
        parts = [np.asarray(self.config, dtype=float)]
        resolved = {}
        for spec in self.params:
            given = values.get(spec.name, spec.default)
            if coerced is None:
                value = spec.coerce(given, owner)
            else:
                # repr tells -0.0 from 0.0, which coerce keeps apart
                key = (id(spec), repr(np.asarray(given).tolist()))
                value = coerced.get(key)
                if value is None:
                    value = coerced[key] = spec.coerce(given, owner)
            resolved[spec.name] = value
            parts.append(value)
        if self.check is not None:
            self.check(resolved, owner)
        parts.append(np.full(len(self.switches) + len(self.surface_labels),
                             np.nan))
        return np.concatenate(parts)


class BlockSystem(ct.NonlinearIOSystem):
    """python-control face of a :class:`BlockDefinition`.

    A :class:`control.NonlinearIOSystem` with the definition's signal names
    and parameter defaults.  The parameter dictionary is packed into the
    kernel's flat array once per simulation (when python-control calls
    ``_update_params``), not on every right-hand-side evaluation.

    Parameters
    ----------
    definition : BlockDefinition
        The block.
    name : str, optional
        System name (default: the definition's kind).
    params : dict, optional
        Overrides of the parameter defaults.
    dt : None, 0 or float, optional
        0 (continuous) unless the definition is a sampled block.
    """

    def __init__(self, definition: BlockDefinition, name: str | None = None,
                 params: Mapping | None = None, dt=0):
        self.definition = definition
        defaults = definition.defaults()
        unknown = set(params or {}) - set(defaults)
        if unknown:
            raise TypeError(
                f"{definition.kind}: unknown parameter(s) {sorted(unknown)}; "
                f"this block has {sorted(defaults)}")
        defaults.update(params or {})
        name = name or definition.kind
        # Validate at construction so a bad value fails before any run.
        self._packed = definition.pack(defaults, owner=name)
        update, output = definition.update, definition.output
        nx, ny = len(definition.states), len(definition.outputs)

        def updfcn(t, x, u, params):
            dx = np.empty(nx)
            update(t, np.asarray(x, float), np.asarray(u, float),
                   definition.pack(params, owner=name), dx)
            return dx

        def outfcn(t, x, u, params):
            y = np.empty(ny)
            output(t, np.asarray(x, float), np.asarray(u, float),
                   definition.pack(params, owner=name), y)
            return y

        super().__init__(
            updfcn if update is not None else None, outfcn,
            params=defaults, name=name, inputs=list(definition.inputs),
            outputs=list(definition.outputs),
            states=list(definition.states) if definition.states else None,
            dt=dt)

    # python-control calls _update_params once per simulation with the
    # merged dictionary; packing here keeps _rhs/_out free of dict work.
    def _update_params(self, params):
        super()._update_params(params)
        self._packed = self.definition.pack(self._current_params,
                                            owner=self.name)

    def _rhs(self, t, x, u):
        dx = np.empty(self.nstates)
        self.definition.update(t, x, u, self._packed, dx)
        return dx

    def _out(self, t, x, u):
        y = np.empty(self.noutputs)
        self.definition.output(t, x, u, self._packed, y)
        return y

    @property
    def packed_params(self) -> np.ndarray:
        """The packed parameter array of the current (or default) params."""
        return self._packed.copy()

    def __repr__(self):
        return (f"<BlockSystem {self.name} ({self.definition.kind}): "
                f"{list(self.input_labels)} -> {list(self.output_labels)}>")


def rename_params(block: BlockSystem, names: Mapping[str, str]) -> BlockSystem:
    """The same block with some parameters under other names.

    Parameter names are global in an interconnect, so two plants that
    should differ (each pursuer's own mass) need their own names:
    ``rename_params(plant, {'mass': 'mass_0'})``.  The kernels read
    parameters by position, so only the names change; the block's
    cross-parameter ``check`` still sees the original names.

    Parameters
    ----------
    block : BlockSystem
        The block (its current defaults are kept).
    names : dict
        Old name -> new name.

    Returns
    -------
    BlockSystem
        A new block of the same system name.
    """
    definition = block.definition
    unknown = set(names) - set(definition.param_names)
    if unknown:
        raise ValueError(f"parameter 'names': {block.name!r} has no "
                         f"parameter(s) {sorted(unknown)}; it has "
                         f"{list(definition.param_names)}")
    new = {old: names.get(old, old) for old in definition.param_names}
    if len(set(new.values())) != len(new):
        raise ValueError(f"parameter 'names' = {dict(names)!r} gives two "
                         f"parameters of {block.name!r} the same name")
    inner = definition.check

    def check(values, owner):
        inner({old: values[name] for old, name in new.items()}, owner)

    current = block.params
    renamed = replace(
        definition, check=None if inner is None else check,
        params=tuple(replace(spec, name=new[spec.name],
                             default=current.get(spec.name, spec.default))
                     for spec in definition.params))
    return BlockSystem(renamed, name=block.name, dt=block.dt)


def holds_instance(system) -> bool:
    """Whether ``system`` keeps state outside any kernel that each run must
    prepare (an FMU block's instance: it has ``prepare_run``); no two
    threads may share it, and its parameters are that instance's own."""
    return callable(getattr(system, "prepare_run", None))
