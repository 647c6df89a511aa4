"""Which parameters a sweep may vary, and how a table row becomes overrides.

A sweep column is one of

``name``
    A block parameter of the loop (python-control's global ``params`` key:
    ``mass``, ``mu``, ``disturbance_amplitude`` ...).  A scalar is broadcast
    to the parameter's shape, as the blocks do.
``name[i]``
    Element ``i`` of the flattened parameter (``mass[1]``,
    ``target_phase[0]``); the other elements keep their defaults.
``target_speed``
    The target's speed bound ``gamma = || |a| + sum_k |b_k| ||`` of the
    sum-of-sinusoids target: ``target_offset`` and ``target_amplitude`` are
    scaled by ``target_speed / gamma_default`` so the motion keeps its shape.
    (The controller's *assumed* bound is the separate parameter ``gamma_t``.)
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Iterable, Mapping

import numpy as np

from ..blocks.targets import speed_bound
from ..framework.contract import _RULES, ParamSpec

__all__ = ["ParameterInfo", "TARGET_SPEED", "parse_column"]

TARGET_SPEED = "target_speed"
_INDEXED = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)\[(\d+)\]$")


def parse_column(column: str) -> tuple[str, int | None]:
    """Split ``'mass[1]'`` into ``('mass', 1)``; ``'mu'`` into ``('mu', None)``."""
    match = _INDEXED.match(column)
    if match:
        return match.group(1), int(match.group(2))
    return column, None


def _specs(sys) -> dict[str, list[ParamSpec]]:
    """ParamSpecs by name over all blocks of ``sys`` (names are shared)."""
    out: dict[str, list[ParamSpec]] = {}
    definition = getattr(sys, "definition", None)
    if definition is not None:
        for spec in definition.params:
            out.setdefault(spec.name, []).append(spec)
    for sub in getattr(sys, "syslist", []):
        for name, specs in _specs(sub).items():
            out.setdefault(name, []).extend(specs)
    return out


@dataclass
class ParameterInfo:
    """Parameters of one loop, their shapes, rules and current values.

    Parameters
    ----------
    system : control.InputOutputSystem
        The loop (``Scenario.build()``).
    base : mapping, optional
        Overrides already applied (the scenario's ``params``).
    """

    system: object
    base: Mapping | None = None

    def __post_init__(self):
        self.specs = _specs(self.system)
        values = dict(getattr(self.system, "params", {}) or {})
        values.update(self.base or {})
        self.values = values
        self.has_target = {"target_offset", "target_amplitude"} <= set(
            self.specs)

    @property
    def names(self) -> list[str]:
        """Names a sweep column may use (without ``[i]``)."""
        extra = [TARGET_SPEED] if self.has_target else []
        return sorted(set(self.specs) | set(extra))

    def default(self, name: str) -> np.ndarray:
        """Current value of ``name``, broadcast to its shape."""
        spec = self.specs[name][0]
        return np.array(np.broadcast_to(
            np.asarray(self.values.get(name, spec.default), float),
            spec.shape), dtype=float)

    def default_target_speed(self) -> float:
        return speed_bound(self.default("target_offset"),
                           self.default("target_amplitude"))

    def check_column(self, column: str, where: str) -> None:
        """Raise ``ValueError`` if ``column`` is not a parameter of the loop."""
        name, index = parse_column(column)
        if name == TARGET_SPEED and self.has_target and index is None:
            if not self.default_target_speed() > 0:
                raise ValueError(
                    f"{where}: parameter {column!r} scales the target's "
                    f"motion, but the target's speed bound is 0; set "
                    f"'target_offset'/'target_amplitude' instead")
            return
        if name not in self.specs:
            raise ValueError(
                f"{where}: parameter {column!r} is not a parameter of loop "
                f"{self.system.name!r}; known are {self.names} (and "
                f"'name[i]' for one element of a vector parameter)")
        size = self.specs[name][0].size
        if index is not None and index >= size:
            raise ValueError(
                f"{where}: parameter {column!r} has index {index}, but "
                f"{name!r} has {size} element(s) (shape "
                f"{self.specs[name][0].shape}); the index must be < {size}")
        if index is None and size == 0:
            raise ValueError(f"{where}: parameter {column!r} is empty in this "
                             f"loop (shape {self.specs[name][0].shape})")

    def check_value(self, column: str, value, where: str) -> None:
        """Raise ``ValueError`` if ``value`` breaks the parameter's rule
        (a string is not a number, even one that reads as one)."""
        if isinstance(value, (str, bytes, bool, np.bool_)):
            raise ValueError(f"{where}: parameter {column!r} = {value!r} must "
                             f"be a number, not {type(value).__name__}")
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"{where}: parameter {column!r} = {value!r} must "
                             f"be a number") from None
        if not math.isfinite(number):
            raise ValueError(f"{where}: parameter {column!r} = {value!r} must "
                             f"be finite (no NaN or inf)")
        name, _ = parse_column(column)
        if name == TARGET_SPEED:
            if number < 0:
                raise ValueError(f"{where}: parameter {column!r} = {value!r} "
                                 f"must be >= 0 (a speed)")
            return
        for spec in self.specs[name]:
            check, words = _RULES[spec.rule]
            if not check(np.asarray(number)):
                raise ValueError(f"{where}: parameter {column!r} = {value!r} "
                                 f"must {words} ({spec.doc or spec.name})")

    def overrides(self, row: Mapping[str, float],
                  columns: Iterable[str] | None = None) -> dict:
        """python-control ``params`` overrides of one run.

        Parameters
        ----------
        row : mapping
            Column -> value of one run (the sweep's parameter columns).
        columns : iterable of str, optional
            Which keys of ``row`` are parameters (default: all).

        Returns
        -------
        dict
            The scenario's base overrides updated by the row; vector
            parameters hold arrays of their full shape.
        """
        out = dict(self.base or {})
        columns = list(row if columns is None else columns)
        indexed: dict[str, np.ndarray] = {}
        speed = None
        for column in columns:
            name, index = parse_column(column)
            value = float(row[column])
            if name == TARGET_SPEED:
                speed = value
            elif index is None:
                out[name] = value
            else:
                if name not in indexed:
                    indexed[name] = self.default(name).reshape(-1)
                indexed[name][index] = value
        for name, flat in indexed.items():
            out[name] = flat.reshape(self.specs[name][0].shape)
        if speed is not None:
            offset = np.broadcast_to(np.asarray(out.get(
                "target_offset", self.default("target_offset")), float),
                self.specs["target_offset"][0].shape)
            amplitude = np.broadcast_to(np.asarray(out.get(
                "target_amplitude", self.default("target_amplitude")), float),
                self.specs["target_amplitude"][0].shape)
            # Scale the motion's own bound (after any per-run offset/amplitude).
            current = speed_bound(offset, amplitude)
            if not current > 0:
                raise ValueError(
                    f"parameter {TARGET_SPEED!r} = {speed!r}: the run's "
                    f"target motion has speed bound 0, which cannot be scaled")
            scale = speed / current
            out["target_offset"] = offset * scale
            out["target_amplitude"] = amplitude * scale
        return out
