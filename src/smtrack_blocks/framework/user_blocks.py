"""Blocks users write, called once before a run so that their mistakes
are named.

A ``ct.nlsys`` whose ``update`` returns nothing, or the wrong number of
values, reads an input or a state it does not have, or a parameter nobody
gave, fails deep inside an integrator (or, compiled, silently answers).
:func:`check_user_blocks` calls each such block's functions at the start
of the run, with its share of the initial state, zero inputs and its
parameters, and raises an error that names the block, the function, the
time and the state.  Errors that depend on the values (a logarithm of a
zero input) are left to the run itself.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

__all__ = ["check_user_blocks", "user_leaves"]


def user_leaves(system, offset: int = 0):
    """``(block, state offset)`` of every block users wrote in ``system``:
    the ``ct.nlsys`` leaves that are not this library's blocks, with where
    their states start in python-control's state vector."""
    from .translate.nlsys import is_user_nlsys

    subsystems = getattr(system, "syslist", None)
    if subsystems:
        for sub in subsystems:
            yield from user_leaves(sub, offset)
            offset += sub.nstates
    elif is_user_nlsys(system):
        yield system, offset


def _call(block, kind: str, function, expected: int, t: float, x, u,
          params: Mapping):
    where = (f"block {block.name!r}: its {kind} function "
             f"{getattr(function, '__name__', '?')!r} at t = {t:g}, "
             f"x = {np.asarray(x).tolist()}")
    try:
        value = function(t, x, u, params)
    except KeyError as err:
        name = err.args[0] if err.args else "?"
        raise ValueError(
            f"{where} reads parameter {name!r}, which is missing: neither "
            f"the block's params nor the run's give it (give "
            f"params={{{name!r}: ...}})") from None
    except IndexError as err:
        raise IndexError(
            f"{where} reads past its signals ({err}); it has "
            f"{block.ninputs} input(s) {list(block.input_labels)} and "
            f"{block.nstates} state(s) {list(block.state_labels)}") from None
    except Exception:       # a value-dependent failure: the run shows it
        return
    if value is None:
        raise ValueError(f"{where} returned None; it must return "
                         f"{expected} value(s) (an array)")
    size = np.size(value)
    if size != expected:
        what = "state derivative(s)" if kind == "update" else "output(s)"
        raise ValueError(f"{where} returned {size} value(s); the block has "
                         f"{expected} {what}")


def check_user_blocks(system, t0: float, x0, params: Mapping) -> None:
    """Call every user block's ``update`` and ``output`` once at ``t0``.

    Parameters
    ----------
    system : control.InputOutputSystem
        The diagram about to run.
    t0 : float
        The first time point.
    x0 : array_like
        The diagram's initial state (python-control's order).
    params : dict
        The run's parameter overrides.

    Raises
    ------
    ValueError
        A function returns None or the wrong number of values, or reads a
        parameter nobody gave (named *missing*).
    IndexError
        A function reads an input or a state the block does not have.
    """
    x0 = np.asarray(x0, dtype=float)
    for block, offset in user_leaves(system):
        x = x0[offset:offset + block.nstates]
        u = np.zeros(block.ninputs)
        merged = {**(block.params or {}), **dict(params or {})}
        if block.updfcn is not None:
            _call(block, "update", block.updfcn, block.nstates, t0, x, u,
                  merged)
        if block.outfcn is not None:
            _call(block, "output", block.outfcn, block.noutputs, t0, x, u,
                  merged)
