"""Sampled-data (discrete-time) versions of blocks and loops.

python-control cannot interconnect continuous and discrete systems, so a
loop that contains a Co-Simulation FMU (discrete, dt = communication step)
needs every other block discrete with the same dt.  :func:`sampled_block`
turns a :class:`~smtrack_blocks.framework.contract.BlockSystem` into one: the input is
held over the step (zero-order hold) and the state is advanced by fixed RK4
sub-steps, or by an exact step function where one is known
(:func:`point_mass_exact_step` for the plant).
:func:`~smtrack_blocks.blocks.rates.sampled_loop` rebuilds an
interconnection with every subsystem sampled.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from typing import Callable

import control as ct
import numpy as np
from scipy.linalg import expm

from ..framework.checks import check_integer
from ..framework.contract import BlockSystem

__all__ = ["sampled_block", "point_mass_exact_step", "end_stop_step",
           "rebuild_interconnect"]


def _rk4_step(f, nx: int):
    """``step(s, y, u, p, h, out, work)``: one RK4 step of ``f`` (the input
    held) into ``out`` (which may be ``y``), ``work`` a (5, nx) scratch."""
    def step(s, y, u, p, h, out, work):
        k1, k2, k3, k4, ys = work[0], work[1], work[2], work[3], work[4]
        f(s, y, u, p, k1)
        for j in range(nx):
            ys[j] = y[j] + h / 2 * k1[j]
        f(s + h / 2, ys, u, p, k2)
        for j in range(nx):
            ys[j] = y[j] + h / 2 * k2[j]
        f(s + h / 2, ys, u, p, k3)
        for j in range(nx):
            ys[j] = y[j] + h * k3[j]
        f(s + h, ys, u, p, k4)
        for j in range(nx):
            out[j] = y[j] + h / 6 * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j])
    return step


def _rk4_update(f, nx: int, h: float, substeps: int):
    """``update(t, x, u, p, x_next)``: RK4 sub-steps of the block's
    ``f(t, x, u, p, dx)`` over one period, the input held.  Written
    element by element in the numpy subset numba compiles, so that the
    sampled block runs in the fused kernel too (both faces, one
    definition)."""
    k = h / substeps
    step = _rk4_step(f, nx)

    def update(t, x, u, p, x_next):
        y = np.empty(nx)
        work = np.empty((5, nx))
        for j in range(nx):
            y[j] = x[j]
        for i in range(substeps):
            step(t + i * k, y, u, p, k, y, work)
        for j in range(nx):
            x_next[j] = y[j]
    return update


# Switching instants a sampled block steps onto per sub-step; past that
# (a switch that slides inside the period) the sub-step ends unlocked.
_MAX_EVENTS = 16


def _surfaces_chain(surfaces, first: int):
    """``write(s, y, u, p, g)``: every ``(kernel, count)`` of ``surfaces``
    into its rows of ``g`` from ``first`` on, one kernel after the other
    (closures calling closures, which numba compiles as they come)."""
    (kernel, count), rest = surfaces[0], surfaces[1:]
    stop = first + count
    if not rest:
        def write(s, y, u, p, g):
            kernel(s, y, u, p, g[first:stop])
        return write
    after = _surfaces_chain(rest, stop)

    def write(s, y, u, p, g):
        kernel(s, y, u, p, g[first:stop])
        after(s, y, u, p, g)
    return write


def _located_rk4_update(f, surfaces, nx: int, ns: int, first: int,
                        h: float, substeps: int):
    """Held-input RK4 sub-steps that step onto the switching instants of
    the block's surfaces (:mod:`smtrack_blocks.framework.discontinuities`): each
    switch is locked at the side its surface is on; where a sub-step
    crosses one, the crossing is found by bisection (to 1e-13 of the time)
    and the sub-step goes on from there with the switch on its new side.
    ``surfaces`` is the block's ``(kernel, count)`` list, ``first`` the
    index of the first surface's mode slot in ``p``."""
    k = h / substeps
    step = _rk4_step(f, nx)
    all_surfaces = _surfaces_chain(surfaces, 0)

    def crossed(g, pm) -> bool:
        for j in range(ns):
            m = pm[first + j]
            if m == m and g[j] * m < 0.0:
                return True
        return False

    def update(t, x, u, p, x_next):
        pm = np.empty(len(p))
        for j in range(len(p)):
            pm[j] = p[j]
        y = np.empty(nx)
        yn = np.empty(nx)
        work = np.empty((5, nx))
        g = np.empty(ns)
        for j in range(nx):
            y[j] = x[j]
        for i in range(substeps):
            s = t + i * k
            left = k
            events = 0
            while left > 0.0:
                for j in range(ns):
                    pm[first + j] = np.nan
                if events < _MAX_EVENTS:
                    all_surfaces(s, y, u, pm, g)
                    for j in range(ns):
                        pm[first + j] = 1.0 if g[j] > 0.0 else (
                            -1.0 if g[j] < 0.0 else np.nan)
                step(s, y, u, pm, left, yn, work)
                all_surfaces(s + left, yn, u, pm, g)
                if events >= _MAX_EVENTS or not crossed(g, pm):
                    for j in range(nx):
                        y[j] = yn[j]
                    break
                lo, hi = 0.0, 1.0
                while (hi - lo) * left > 1e-13 * max(1.0, abs(s)):
                    mid = 0.5 * (lo + hi)
                    step(s, y, u, pm, mid * left, yn, work)
                    all_surfaces(s + mid * left, yn, u, pm, g)
                    if crossed(g, pm):
                        hi = mid
                    else:
                        lo = mid
                step(s, y, u, pm, hi * left, yn, work)   # just past the instant
                for j in range(nx):
                    y[j] = yn[j]
                s += hi * left
                left -= hi * left
                events += 1
        for j in range(nx):
            x_next[j] = y[j]
    return update


def sampled_block(sys: BlockSystem, dt: float, *, substeps: int = 1,
                  step: Callable | None = None) -> BlockSystem:
    """Discrete-time version of ``sys`` with sampling period ``dt``.

    Parameters
    ----------
    sys : BlockSystem
        A continuous block (static blocks are only given the period).
    dt : float
        Sampling period (> 0).
    substeps : int
        RK4 sub-steps per period (input held), when ``step`` is None.
    step : callable, optional
        ``step(t, x, u, p, dt) -> x(t + dt)`` for the held input, replacing
        RK4 (``p`` is the block's packed parameter array).

    Returns
    -------
    BlockSystem
        Same name, signals and params; ``dt`` set.
    """
    if not isinstance(sys, BlockSystem):
        raise TypeError(f"sampled_block: sys = {sys!r} must be a BlockSystem "
                        f"(wrap other systems yourself, e.g. ct.sample_system)")
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise ValueError(f"sampled_block: dt = {dt!r} must be finite and > 0")
    substeps = check_integer("substeps", substeps, 1, owner="sampled_block")
    definition = sys.definition
    f = definition.update
    compilable = definition.compilable
    if f is None:
        update = None
    elif step is not None:
        def update(t, x, u, p, x_next):
            x_next[:] = step(t, x, u, p, dt)
        compilable = False        # a Python step function (scipy's expm)
    elif definition.surfaces:
        # switches on the block's own state can switch inside the period
        # (one on its input cannot: the input is held)
        update = _located_rk4_update(
            f, definition.surfaces, len(definition.states),
            len(definition.surface_labels),
            definition.mode_offset + len(definition.switches), float(dt),
            substeps)
    else:
        update = _rk4_update(f, len(definition.states), float(dt), substeps)
    sampled = dataclasses.replace(definition, update=update,
                                  compilable=compilable)
    params = {k: v for k, v in sys.params.items()}
    return BlockSystem(sampled, name=sys.name, params=params, dt=dt)


_PHI_CACHE: dict = {}


def point_mass_exact_step(t, x, u, p, h):
    """Exact held-input step of :func:`~smtrack_blocks.point_mass_plant`.

    Per axis the plant with the disturbance's generator appended,
    ``z = (x, v, sin(w t + phi), cos(w t + phi), u/M)``, is linear and
    time-invariant, ``z' = A z``; the step is ``z(t + h) = expm(A h) z(t)``.
    (Independent of the closed form in the FMU's ``plant.c``.)

    Parameters
    ----------
    t, x, u : state at the start of the step, input held over it
    p : packed parameters ``[n, mass(n), damping(n), a(n), w(n), phi(n)]``
    h : step
    """
    n = int(p[0])
    mass, damp = p[1:1 + n], p[1 + n:1 + 2 * n]
    amp, freq, phase = (p[1 + 2 * n:1 + 3 * n], p[1 + 3 * n:1 + 4 * n],
                        p[1 + 4 * n:1 + 5 * n])
    x = np.asarray(x, float)
    out = np.empty(2 * n)
    for i in range(n):
        key = (mass[i], damp[i], amp[i], freq[i], h)
        phi = _PHI_CACHE.get(key)
        if phi is None:
            k, g, w = damp[i] / mass[i], amp[i] / mass[i], freq[i]
            a = np.zeros((5, 5))
            a[0, 1] = 1.0
            a[1, 1], a[1, 2], a[1, 4] = -k, -g, 1.0
            a[2, 3], a[3, 2] = w, -w
            phi = _PHI_CACHE.setdefault(key, expm(a * h)[:2])
            if len(_PHI_CACHE) > 256:
                _PHI_CACHE.clear()
        theta = freq[i] * t + phase[i]
        z = np.array([x[i], x[n + i], math.sin(theta), math.cos(theta),
                      u[i] / mass[i]])
        out[i], out[n + i] = phi @ z
    return out


def end_stop_step(wall: float, restitution: float = 0.5,
                  rest_speed: float = 0.01, *, rtol: float = 1e-10,
                  atol: float = 1e-12) -> Callable:
    """Held-input ``step`` of :func:`~smtrack_blocks.point_mass_plant` with
    an end stop on axis 0 at ``x[0] = wall``: the Python twin of
    ``export_plant(..., wall=...)`` (``fmu/plant.c``), written again with
    scipy's ``solve_ivp`` and its terminal events.

    The mass meets the wall moving towards it, leaves with ``restitution``
    times its impact speed, and stays on it (``x[0]``, ``v[0]`` frozen) if
    that speed is below ``rest_speed`` while the net force
    ``u[0] - a sin(w t + phi)`` pushes it there, until that force turns.

    Returns
    -------
    callable
        ``step(t, x, u, p, h)`` for :func:`sampled_block` / ``sampled_loop(...,
        steps=...)`` (``p``: the plant's packed parameters).
    """
    from scipy.integrate import solve_ivp

    def step(t, x, u, p, h):
        n = int(p[0])
        mass, damp = p[1:1 + n], p[1 + n:1 + 2 * n]
        amp, freq, phase = (p[1 + 2 * n:1 + 3 * n], p[1 + 3 * n:1 + 4 * n],
                            p[1 + 4 * n:1 + 5 * n])

        def push(s):
            return u[0] - amp[0] * math.sin(freq[0] * s + phase[0])

        def rhs(s, y, pinned):
            force = amp * np.sin(freq * s + phase)
            dy = np.concatenate([y[n:], (u[:n] - damp * y[n:] - force) / mass])
            if pinned:
                dy[0] = dy[n] = 0.0
            return dy

        def leaves_pin(s, y, pinned):
            return push(s)

        def meets_wall(s, y, pinned):
            return wall - y[0]

        for event in (leaves_pin, meets_wall):
            event.terminal, event.direction = True, -1
        y = np.array(x, dtype=float)
        s, end = float(t), float(t) + h
        pinned = y[0] >= wall and y[n] == 0.0 and push(s) > 0.0
        while s < end:
            sol = solve_ivp(rhs, (s, end), y, method="DOP853", rtol=rtol,
                            atol=atol, args=(pinned,),
                            events=leaves_pin if pinned else meets_wall)
            y, s = sol.y[:, -1].copy(), float(sol.t[-1])
            if sol.status != 1:          # reached the end of the step
                break
            if pinned:
                pinned = False
                continue
            y[0], y[n] = wall, -restitution * y[n]
            if -y[n] < rest_speed and push(s) > 0.0:
                y[n], pinned = 0.0, True
        return y
    return step


def rebuild_interconnect(sys: ct.InterconnectedSystem, syslist: list, dt,
                         name: str | None = None) -> ct.InterconnectedSystem:
    """``sys`` with its subsystems replaced by ``syslist`` and timebase
    ``dt``: the same connection, input and output maps (gains included), the
    same external signal names.

    Each new subsystem must have the signal counts of the one it replaces;
    the maps are by position.
    """
    for old, sub in zip(sys.syslist, syslist, strict=True):
        if (old.ninputs, old.noutputs) != (sub.ninputs, sub.noutputs):
            raise ValueError(
                f"subsystem {sub.name!r} has {sub.ninputs} inputs / "
                f"{sub.noutputs} outputs; the one it replaces in "
                f"{sys.name!r} has {old.ninputs} / {old.noutputs}")
    with warnings.catch_warnings():
        # no connections are given here: the maps are copied below
        warnings.filterwarnings("ignore", message="Unused")
        new = ct.InterconnectedSystem(
            syslist, inputs=list(sys.input_labels),
            outputs=list(sys.output_labels), name=name or sys.name, dt=dt,
            params=dict(sys.params or {}))
    new.connect_map = np.array(sys.connect_map, dtype=float)
    new.input_map = np.array(sys.input_map, dtype=float)
    new.output_map = np.array(sys.output_map, dtype=float)
    return new
