"""What each control of an explorer moves: the ``params`` of ``explore``
read into one :class:`Control` per name, checked before any widget
exists."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

__all__ = ["Control", "read_controls"]


@dataclass(frozen=True)
class Control:
    """One parameter an explorer lets the user move.

    Attributes
    ----------
    name : str
        The parameter's name.
    low, high : float
        A slider's range (None for a dropdown).
    log : bool
        Whether the slider moves on a logarithmic scale.
    choices : tuple
        A dropdown's choices (empty for a slider).
    rebuilds : bool
        Whether a new value needs a new diagram (a builder's option), not
        only new parameters of the same kernel.
    """

    name: str
    low: float | None = None
    high: float | None = None
    log: bool = False
    choices: tuple = ()
    rebuilds: bool = False

    @property
    def is_slider(self) -> bool:
        return not self.choices

    def check(self, value):
        """``value`` if this control can take it, else a ValueError naming
        the parameter, the value and the range or the choices."""
        if self.choices:
            if value not in self.choices:
                raise ValueError(f"parameter {self.name!r} = {value!r} must "
                                 f"be one of {list(self.choices)}")
            return value
        number = _number(self.name, value)
        if not self.low <= number <= self.high:
            raise ValueError(f"parameter {self.name!r} = {value!r} must be "
                             f"in the slider's range [{self.low:g}, "
                             f"{self.high:g}]")
        return number


def _number(name: str, value) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(
            value, (int, float, np.integer, np.floating)):
        raise TypeError(f"parameter {name!r} = {value!r} must be a real "
                        f"number")
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"parameter {name!r} = {value!r} must be finite")
    return number


def read_controls(spec: Mapping, run_params: Mapping,
                  options: Mapping | None = None) -> list[Control]:
    """The controls of ``explore(..., params=spec)``.

    Parameters
    ----------
    spec : mapping
        ``{name: (low, high)}``, ``(low, high, "log")`` or a list of
        choices.
    run_params : mapping
        The parameters a run takes (a slider must name one: moving it
        rebinds the compiled kernel's parameters).
    options : mapping, optional
        Options that build the diagram (a scenario's or a builder's): a
        dropdown may name one of these, and a change rebuilds the diagram.

    Raises
    ------
    TypeError, ValueError
        Naming the entry and the rule it broke.
    """
    if not isinstance(spec, Mapping) or not spec:
        raise TypeError(f"parameter 'params' = {spec!r} must be a non-empty "
                        f"dict of name: (low, high), (low, high, 'log') or "
                        f"[choices]")
    options = options or {}
    controls = []
    for name, entry in spec.items():
        known = name in run_params or name in options
        if not isinstance(name, str) or not known:
            raise ValueError(
                f"parameter 'params' key {name!r} is not a parameter of the "
                f"system (its parameters: {sorted(run_params)}"
                + (f"; its build options: {sorted(options)}" if options
                   else "") + ")")
        if isinstance(entry, list):
            if not entry:
                raise ValueError(f"parameter 'params' [{name!r}] = [] needs "
                                 f"at least one choice")
            controls.append(Control(name, choices=tuple(entry),
                                    rebuilds=name not in run_params))
            continue
        if name not in run_params:
            raise ValueError(
                f"parameter 'params' [{name!r}] = {entry!r}: {name!r} builds "
                f"the diagram, so a slider would rebuild it at every move; "
                f"give it as a dropdown, a list of choices")
        if np.ndim(run_params[name]) != 0:
            raise ValueError(f"parameter 'params' [{name!r}]: {name!r} is a "
                             f"vector of shape {np.shape(run_params[name])}; "
                             f"a slider moves a scalar parameter")
        controls.append(_slider(name, entry))
    return controls


def _slider(name: str, entry) -> Control:
    rule = ("must be (low, high) or (low, high, 'log') with low < high, "
            "or a list of choices")
    if not isinstance(entry, Sequence) or isinstance(entry, str) or \
            len(entry) not in (2, 3):
        raise ValueError(f"parameter 'params' [{name!r}] = {entry!r} {rule}")
    if len(entry) == 3 and entry[2] != "log":
        raise ValueError(f"parameter 'params' [{name!r}] = {entry!r}: the "
                         f"third entry must be 'log', not {entry[2]!r}")
    low = _number(f"params[{name!r}] low", entry[0])
    high = _number(f"params[{name!r}] high", entry[1])
    if not low < high:
        raise ValueError(f"parameter 'params' [{name!r}] = {entry!r} {rule}")
    log = len(entry) == 3
    if log and low <= 0.0:
        raise ValueError(f"parameter 'params' [{name!r}] = {entry!r}: a log "
                         f"slider's low end must be > 0")
    return Control(name, low, high, log)
