"""Variables of the exported plant FMU: names, value references, starts.

This table is the Python twin of the value-reference enum in
``fmu/plant_variables.h``; both lay out, for dimension n,
``time, mass, damping, disturbance_amplitude[i], disturbance_frequency[i],
disturbance_phase[i], u[i], x[i], v[i], der(x[i]), der(v[i])``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Variable", "plant_variables", "plant_parameters"]


@dataclass(frozen=True)
class Variable:
    """One FMU variable.

    ``kind`` is one of 'time', 'parameter', 'input', 'state', 'derivative',
    'indicator' (a local variable that is an event indicator);
    ``state`` is the value reference a derivative belongs to.
    """

    name: str
    vr: int
    kind: str
    start: float | None
    description: str
    state: int | None = None


def plant_parameters(n: int, mass=1.0, damping=0.0, disturbance_amplitude=1.0,
                     disturbance_frequency=0.2, disturbance_phase=0.0,
                     wall=None, wall_restitution=0.5,
                     wall_rest_speed=0.01) -> dict:
    """Check and broadcast the plant's export-time parameter values.

    Returns
    -------
    dict
        ``mass``, ``damping`` as floats; the disturbance values as arrays of
        shape (n,).

    Raises
    ------
    ValueError
        Naming the parameter, its value and the rule it broke.
    """
    out = {}
    for name, value, rule in (("mass", mass, "positive"),
                              ("damping", damping, "nonnegative")):
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise TypeError(f"export_plant: {name} = {value!r} must be a "
                            f"number") from None
        if not np.isfinite(v) or (rule == "positive" and v <= 0) or v < 0:
            words = "> 0" if rule == "positive" else ">= 0"
            raise ValueError(f"export_plant: {name} = {value!r} must be "
                             f"finite and {words}")
        out[name] = v
    for name, value in (("disturbance_amplitude", disturbance_amplitude),
                        ("disturbance_frequency", disturbance_frequency),
                        ("disturbance_phase", disturbance_phase)):
        arr = np.asarray(value, dtype=float)
        if arr.ndim == 0:
            arr = np.full(n, float(arr))
        if arr.shape != (n,):
            raise ValueError(f"export_plant: {name} has shape {arr.shape}; "
                             f"dimension n = {n} needs a scalar or shape ({n},)")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"export_plant: {name} = {arr.tolist()} must be "
                             f"finite")
        out[name] = arr
    out["wall"] = None
    if wall is not None:
        for name, value, low, high in (
                ("wall", wall, -np.inf, np.inf),
                ("wall_restitution", wall_restitution, 0.0, 1.0),
                ("wall_rest_speed", wall_rest_speed, 0.0, np.inf)):
            try:
                v = float(value)
            except (TypeError, ValueError):
                raise TypeError(f"export_plant: {name} = {value!r} must be a "
                                f"number") from None
            if not (np.isfinite(v) and low <= v <= high):
                raise ValueError(f"export_plant: {name} = {value!r} must be "
                                 f"finite and in [{low}, {high}]")
            out[name] = v
    return out


def plant_variables(n: int, values: dict) -> list[Variable]:
    """All variables in value-reference order (``values`` from
    :func:`plant_parameters`)."""
    out = [Variable("time", 0, "time", None, "simulation time"),
           Variable("mass", 1, "parameter", values["mass"], "mass M"),
           Variable("damping", 2, "parameter", values["damping"],
                    "known linear damping c")]
    vr = 3
    for base, doc in (("disturbance_amplitude", "amplitude a"),
                      ("disturbance_frequency", "angular frequency w"),
                      ("disturbance_phase", "phase phi")):
        for i in range(n):
            out.append(Variable(f"{base}[{i}]", vr, "parameter",
                                float(values[base][i]),
                                f"disturbance a sin(w t + phi): {doc}"))
            vr += 1
    for base, kind, doc in (("u", "input", "force"),
                            ("x", "state", "position"),
                            ("v", "state", "velocity")):
        for i in range(n):
            out.append(Variable(f"{base}[{i}]", vr, kind, 0.0,
                                f"{doc}, axis {i}"))
            vr += 1
    x0, v0 = 3 + 4 * n, 3 + 5 * n
    for base, first in (("x", x0), ("v", v0)):
        for i in range(n):
            out.append(Variable(f"der({base}[{i}])", vr, "derivative", None,
                                f"time derivative of {base}[{i}]",
                                state=first + i))
            vr += 1
    if values.get("wall") is not None:      # the end stop (plant.c)
        out += [Variable("wall", vr, "parameter", values["wall"],
                         "end stop: position on axis 0 (x[0] <= wall)"),
                Variable("wall_restitution", vr + 1, "parameter",
                         values["wall_restitution"],
                         "end stop: rebound speed / impact speed"),
                Variable("wall_rest_speed", vr + 2, "parameter",
                         values["wall_rest_speed"],
                         "end stop: slower rebounds stay on the wall"),
                Variable("wall_gap", vr + 3, "indicator", None,
                         "event indicator: wall - x[0]"),
                Variable("wall_push", vr + 4, "indicator", None,
                         "event indicator: net force on the wall")]
    return out
