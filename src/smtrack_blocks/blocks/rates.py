"""Diagrams of several rates, and continuous parts driven by discrete ones.

python-control keeps one timebase per interconnect: it refuses to connect a
continuous system to a discrete one, or two discrete systems of different
periods ("incompatible timebases").  A sampled-data controller of period
``3 h`` driving a continuous plant, with a sensor filter at ``h``, is still
one diagram.  :func:`sampled_interconnect` builds it as python-control's
``interconnect`` at the fastest period ``dt``, with every subsystem turned
into one of period ``dt``:

* a continuous ``StateSpace``/``TransferFunction``: its exact zero-order-hold
  discretisation (``ct.c2d(sys, dt, 'zoh')``);
* a continuous block of this project, an ``equation_block`` or a user's
  ``ct.nlsys``: :func:`~smtrack_blocks.blocks.sampled.sampled_block`, the
  input held over the period and the state advanced by RK4 sub-steps;
* a discrete system of period ``k dt``: :func:`multirate_block`, which
  updates it at the instants ``t`` that are multiples of ``k dt`` and holds
  its output in between.

The result is a plain discrete-time interconnect: python-control simulates
it, and the compiled engine runs it as the same map at the same instants.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable, Mapping

import control as ct
import numpy as np

from ..framework.checks import check_integer
from ..framework.contract import BlockDefinition, BlockSystem
from .sampled import rebuild_interconnect, sampled_block

__all__ = ["multirate_block", "sampled_interconnect", "sampled_loop",
           "resample"]


def _affine(M, N, x, u, out):
    """``out = M x + N u``, element by element (the numba subset)."""
    for i in range(out.shape[0]):
        acc = 0.0
        for j in range(x.shape[0]):
            acc += M[i, j] * x[j]
        for j in range(u.shape[0]):
            acc += N[i, j] * u[j]
        out[i] = acc


def _lti_definition(sys: ct.StateSpace) -> BlockDefinition:
    """The contract's kernels of a (discrete) state-space system.

    The matrices are closure constants, which numba freezes into the code
    (the kernel cache key hashes their bytes)."""
    A, B, C, D = (np.array(m, dtype=float) for m in (sys.A, sys.B, sys.C,
                                                     sys.D))
    nx, nu, ny = sys.nstates, sys.ninputs, sys.noutputs
    A, B = A.reshape(nx, nx), B.reshape(nx, nu)
    C, D = C.reshape(ny, nx), D.reshape(ny, nu)

    def update(t, x, u, p, x_next):
        _affine(A, B, x, u, x_next)

    def output(t, x, u, p, y):
        _affine(C, D, x, u, y)

    return BlockDefinition(
        kind=sys.name, update=update if nx else None, output=output,
        inputs=tuple(sys.input_labels), outputs=tuple(sys.output_labels),
        states=tuple(sys.state_labels), feedthrough=bool(np.any(D != 0)))


def _as_block(sys, owner: str) -> BlockSystem | None:
    """``sys`` (a BlockSystem, LTI system or user ``ct.nlsys``) as a
    BlockSystem with the same name, signals, period and parameters; None
    for a user ``ct.nlsys`` whose functions cannot be made contract
    kernels (they use ``params`` otherwise than by key)."""
    from ..errors import UnsupportedBlockError
    from ..framework.translate.nlsys import (definition_from_nlsys,
                                             is_user_nlsys)

    if isinstance(sys, BlockSystem):
        return sys
    if isinstance(sys, ct.TransferFunction):
        sys = ct.ss(sys, name=sys.name)
    if isinstance(sys, ct.StateSpace):
        return BlockSystem(_lti_definition(sys), name=sys.name,
                           dt=sys.dt)
    if is_user_nlsys(sys):
        try:
            definition = definition_from_nlsys(sys, sys.name)
        except UnsupportedBlockError:
            return None
        return BlockSystem(definition, name=sys.name, dt=sys.dt)
    raise TypeError(
        f"{owner}: subsystem {getattr(sys, 'name', sys)!r} "
        f"({type(sys).__name__}) cannot be resampled; it takes this "
        f"project's blocks, StateSpace/TransferFunction systems, ct.nlsys "
        f"blocks and interconnects of them")


def _user_output(sys, t, x, u, params) -> np.ndarray:
    """A user ``ct.nlsys``'s outputs (its states when it has no outfcn)."""
    if sys.outfcn is None:
        return np.array(x, dtype=float)
    return np.asarray(sys.outfcn(t, x, u, params), dtype=float).reshape(-1)


def _python_sampled(sys, dt: float, substeps: int):
    """A user ``ct.nlsys`` numba refuses, sampled at ``dt`` in Python: the
    same held-input RK4 sub-steps, calling its own functions with the
    params python-control passes (the python-control engine runs it;
    ``engine='auto'`` says the compiled one cannot)."""
    from .sampled import _rk4_update

    nx = sys.nstates

    def updfcn(t, x, u, params):
        def derivative(s, y, v, p, dy):
            dy[:] = np.asarray(sys.updfcn(s, y, v, params),
                               dtype=float).reshape(-1)
        out = np.empty(nx)
        _rk4_update(derivative, nx, dt, substeps)(
            t, np.asarray(x, float), np.asarray(u, float), None, out)
        return out

    return ct.nlsys(updfcn, lambda t, x, u, params: _user_output(
        sys, t, x, u, params), inputs=list(sys.input_labels),
        outputs=list(sys.output_labels), states=list(sys.state_labels),
        params=dict(sys.params or {}), name=sys.name, dt=dt)


def _python_multirate(sys, dt: float, k: int):
    """:func:`multirate_block` of a discrete user ``ct.nlsys`` numba
    refuses, in Python (same rule: update at the multiples of its period,
    output held)."""
    nx = sys.nstates

    def tick(t):
        return math.floor(t / dt + 0.5) % k == 0

    def updfcn(t, x, u, params):
        x = np.asarray(x, float)
        if not tick(t):
            return x.copy()
        inner = x[:nx]
        nxt = np.asarray(sys.updfcn(t, inner, u, params),
                         dtype=float).reshape(-1) if nx else np.zeros(0)
        return np.concatenate([nxt, _user_output(sys, t, inner, u, params)])

    def outfcn(t, x, u, params):
        x = np.asarray(x, float)
        if tick(t):
            return _user_output(sys, t, x[:nx], u, params)
        return x[nx:].copy()

    held = [f"{label} held" for label in sys.output_labels]
    return ct.nlsys(updfcn, outfcn, inputs=list(sys.input_labels),
                    outputs=list(sys.output_labels),
                    states=list(sys.state_labels) + held,
                    params=dict(sys.params or {}), name=sys.name, dt=dt)


def _ratio(period: float, dt: float, name: str, owner: str) -> int:
    k = round(period / dt)
    if k < 1 or not math.isclose(k * dt, period, rel_tol=1e-9, abs_tol=0):
        raise ValueError(
            f"{owner}: subsystem {name!r} has dt = {period!r}, which is not "
            f"a whole multiple of dt = {dt!r} (the diagram's period)")
    return k


def _check_dt(dt, owner: str) -> float:
    if isinstance(dt, bool) or not (isinstance(dt, (int, float))
                                    and math.isfinite(dt) and dt > 0):
        raise ValueError(f"{owner}: dt = {dt!r} must be a finite number > 0 "
                         f"(the diagram's sampling period)")
    return float(dt)


def multirate_block(sys, dt: float) -> BlockSystem:
    """A discrete system of period ``k * dt`` as a system of period ``dt``.

    It updates its state, and samples its output, at the instants ``t``
    that are whole multiples of its own period ``k * dt`` (``t / dt``
    rounded to the nearest integer, divisible by ``k``), and holds the
    output in between (zero-order hold), as a block of that period behaves
    in a diagram run at the faster rate ``dt``.  Until its first update
    instant the output is the held value of the initial state (zero by
    default).

    Parameters
    ----------
    sys : BlockSystem, StateSpace, TransferFunction or control.NonlinearIOSystem
        Discrete time, with ``sys.dt`` a whole multiple ``k >= 1`` of
        ``dt``.
    dt : float
        Period of the diagram it is to run in.

    Returns
    -------
    BlockSystem or control.NonlinearIOSystem
        Period ``dt``; same name, inputs, outputs and parameters.  Its states
        are those of ``sys`` followed by the held outputs (``'<output> held'``).
        A user ``ct.nlsys`` whose functions numba refuses gives a plain
        ``nlsys`` calling them (python-control's engine runs it).

    Examples
    --------
    >>> ctrl = ct.ss([[1.0]], [[0.02]], [[4.0]], [[1.0]], dt=0.02, name="pi")
    >>> fast = sb.multirate_block(ctrl, 0.005)   # updates every 4th step
    """
    owner = "multirate_block"
    dt = _check_dt(dt, owner)
    period = getattr(sys, "dt", None)
    if period in (0, None, True) or isinstance(sys, ct.InterconnectedSystem):
        raise ValueError(
            f"{owner}: sys = {getattr(sys, 'name', sys)!r} has dt = "
            f"{period!r}; it must be one discrete block with a period (use "
            f"sampled_interconnect for continuous parts and interconnects)")
    k = _ratio(float(period), dt, sys.name, owner)
    block = _as_block(sys, owner)
    if block is None:                   # a user function numba refuses
        return _python_multirate(sys, dt, k)
    inner = block.definition
    nx, ny = len(inner.states), len(inner.outputs)
    inner_update, inner_output = inner.update, inner.output

    def output(t, x, u, p, y):
        if math.floor(t / dt + 0.5) % k == 0:
            inner_output(t, x[0:nx], u, p, y)
        else:
            for j in range(ny):
                y[j] = x[nx + j]

    if nx:
        def update(t, x, u, p, x_next):
            if math.floor(t / dt + 0.5) % k == 0:
                inner_update(t, x[0:nx], u, p, x_next[0:nx])
                inner_output(t, x[0:nx], u, p, x_next[nx:nx + ny])
            else:
                for j in range(nx + ny):
                    x_next[j] = x[j]
    else:
        def update(t, x, u, p, x_next):
            if math.floor(t / dt + 0.5) % k == 0:
                inner_output(t, x[0:0], u, p, x_next)
            else:
                for j in range(ny):
                    x_next[j] = x[j]

    held = tuple(f"{label} held" for label in inner.outputs)
    definition = dataclasses.replace(inner, update=update, output=output,
                                     states=inner.states + held)
    return BlockSystem(definition, name=block.name, params=block.params,
                       dt=dt)


def resample(sys, dt: float, substeps: int = 1,
             owner: str = "sampled_interconnect"):
    """``sys`` as a system of period ``dt`` (the rules of the module doc).

    Parameters
    ----------
    sys : control.InputOutputSystem
        Continuous, or discrete with a period that is a whole multiple of
        ``dt``; an interconnect is resampled subsystem by subsystem.
    dt : float
        The new period.
    substeps : int
        RK4 sub-steps per period for continuous nonlinear blocks.
    owner : str
        The caller's name, for messages.
    """
    if isinstance(sys, ct.InterconnectedSystem):
        subs = [resample(sub, dt, substeps, owner) for sub in sys.syslist]
        return rebuild_interconnect(sys, subs, dt)
    period = getattr(sys, "dt", 0)
    if period in (0, None):
        if isinstance(sys, (ct.StateSpace, ct.TransferFunction)):
            return ct.c2d(ct.ss(sys), dt, "zoh", name=sys.name)
        block = _as_block(sys, owner)
        if block is None:               # a user function numba refuses
            return _python_sampled(sys, dt, substeps)
        return sampled_block(block, dt, substeps=substeps)
    if period is True or _ratio(float(period), dt, sys.name, owner) == 1:
        return sys
    return multirate_block(sys, dt)


def sampled_interconnect(syslist, dt: float, *, substeps: int = 1,
                         **kwargs) -> ct.InterconnectedSystem:
    """``ct.interconnect`` of systems of several rates, continuous or not.

    Every system is turned into one of period ``dt`` (see the module doc:
    continuous LTI systems by their exact zero-order-hold discretisation,
    other continuous blocks by RK4 sub-steps with the input held, discrete
    systems of period ``k dt`` by :func:`multirate_block`), then
    interconnected by ``ct.interconnect(..., dt=dt, **kwargs)``.

    Parameters
    ----------
    syslist : list of control.InputOutputSystem
        As for ``ct.interconnect``; nested interconnects are resampled
        subsystem by subsystem.
    dt : float
        The diagram's period: the fastest rate (every discrete period must
        be a whole multiple of it).
    substeps : int
        RK4 sub-steps per period for the continuous nonlinear blocks.
    **kwargs
        ``connections``, ``inplist``, ``outlist``, ``inputs``, ``outputs``,
        ``name`` ... as for ``ct.interconnect``.  Signal and system names
        are unchanged, so the connections are written as for the
        continuous diagram.

    Returns
    -------
    control.InterconnectedSystem
        Discrete time, period ``dt``.  Its states are the subsystems'
        (multirate blocks add their held outputs).

    Examples
    --------
    >>> plant = ct.tf([1.0], [1.0, 1.0], inputs="u", outputs="y", name="plant")
    >>> ctrl = ct.ss([[1.0]], [[0.03]], [[2.0]], [[1.0]], dt=0.03,
    ...              inputs="e", outputs="u", name="ctrl")   # PI at 30 ms
    >>> loop = sb.sampled_interconnect(
    ...     [plant, ctrl], 0.01,
    ...     connections=[["plant.u", "ctrl.u"], ["ctrl.e", "-plant.y"]],
    ...     inplist=["ctrl.e"], inputs="r", outlist=["plant.y"], outputs="y")
    """
    owner = "sampled_interconnect"
    dt = _check_dt(dt, owner)
    substeps = check_integer("substeps", substeps, 1, owner=owner)
    systems = [resample(sys, dt, substeps, owner) for sys in syslist]
    return ct.interconnect(systems, dt=dt, **kwargs)


def sampled_loop(loop: ct.InterconnectedSystem, dt: float, *,
                 replace: Mapping[str, ct.InputOutputSystem] | None = None,
                 steps: Mapping[str, Callable] | None = None,
                 substeps: int = 1, name: str | None = None
                 ) -> ct.InterconnectedSystem:
    """The same interconnection with every subsystem sampled at ``dt``.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        A loop of BlockSystems (e.g. :func:`~smtrack_blocks.dynamic_loop`).
    dt : float
        Sampling period.
    replace : dict, optional
        Subsystem name -> a discrete system (period ``dt``) with the same
        signal counts to use instead (for example a Co-Simulation FMU block);
        the connections are mapped by position.
    steps : dict, optional
        Subsystem name -> exact ``step`` function for :func:`sampled_block`.
    substeps : int
        RK4 sub-steps for the other blocks.
    name : str, optional
        Name of the new loop (default: the loop's name + ``'_sampled'``).

    Returns
    -------
    control.InterconnectedSystem
        Discrete time, same inputs and outputs (names and order) and
        connections (gains included) as ``loop``.
    """
    replace, steps = dict(replace or {}), dict(steps or {})
    names = [s.name for s in loop.syslist]
    unknown = (set(replace) | set(steps)) - set(names)
    if unknown:
        raise ValueError(f"sampled_loop: no subsystem named {sorted(unknown)}; "
                         f"the loop has {names}")
    new = []
    for sub in loop.syslist:
        if sub.name in replace:
            other = replace[sub.name]
            if (other.ninputs, other.noutputs) != (sub.ninputs, sub.noutputs):
                raise ValueError(
                    f"sampled_loop: replacement for {sub.name!r} has "
                    f"{other.ninputs} inputs / {other.noutputs} outputs; it "
                    f"needs {sub.ninputs} / {sub.noutputs}")
            if not (other.dt and math.isclose(other.dt, dt)):
                raise ValueError(f"sampled_loop: replacement for {sub.name!r} "
                                 f"has dt = {other.dt}; it needs dt = {dt}")
            new.append(other)
        elif sub.name in steps:
            new.append(sampled_block(sub, dt, substeps=substeps,
                                     step=steps[sub.name]))
        else:
            new.append(resample(sub, dt, substeps, owner="sampled_loop"))
    return rebuild_interconnect(loop, new, dt,
                                name=name or f"{loop.name}_sampled")
