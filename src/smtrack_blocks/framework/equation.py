"""A new block from one function that reads like its equation.

The block contract (:mod:`smtrack_blocks.framework.contract`) asks for kernels that
write into a buffer and read parameters by index: right for speed, not for
reading.  :func:`equation_block` takes the function a user would write on
paper instead::

    @sb.equation_block(states=["v"], inputs=["f"], params={"m": 1.0, "c": 0.1})
    def cart(t, x, u, m, c):
        "m v' = f - c v"
        return (u[0] - c * x[0]) / m

and returns a factory (``cart(m=2.0, name="cart2")``) of
:class:`~smtrack_blocks.framework.contract.BlockSystem` blocks: a python-control
``nlsys`` with ``params`` defaults, and the compiled engine's fused kernel
from the same function.  Parameters are the function's arguments after
``(t, x, u)``, by name; the function returns the state derivative (or, for
a block without states, its outputs) as a number or an array.
"""

from __future__ import annotations

import ast
import copy
import dis
import inspect
from typing import Callable, Mapping

import numpy as np

from . import discontinuities
from .contract import (BlockDefinition, BlockSystem, ParamSpec, indexed_read,
                       state_output)

__all__ = ["equation_block"]


def _labels(value, default: str, what: str) -> tuple[str, ...]:
    if value is None:
        return ()
    if isinstance(value, int) and not isinstance(value, bool):
        return tuple(f"{default}[{i}]" for i in range(value))
    if isinstance(value, str) or not all(isinstance(v, str) for v in value):
        raise TypeError(f"parameter {what!r} = {value!r} must be a number of "
                        f"signals or a list of names")
    return tuple(value)


def _param_names(func: Callable, params: Mapping, role: str) -> list[str]:
    """The function's parameter arguments, checked against ``params``."""
    args = list(inspect.signature(func).parameters)
    if len(args) < 3:
        raise TypeError(f"equation_block: {role} function {func.__name__!r} "
                        f"must take (t, x, u, <params...>), not {args}")
    names = args[3:]
    unknown = [n for n in names if n not in params]
    if unknown:
        raise TypeError(f"equation_block: {role} function {func.__name__!r} "
                        f"takes {unknown}, which params= does not give "
                        f"(it gives {sorted(params)})")
    return names


def _reads_input(func: Callable) -> bool:
    """Whether ``func`` reads its third argument (u) at all."""
    name = func.__code__.co_varnames[2]
    return any(ins.opname.startswith("LOAD_FAST") and ins.argval == name
               for ins in dis.get_instructions(func))


def _equation_body(func: Callable, offsets: dict, role: str):
    """``(t, x, u, p)`` names and the statements of ``func`` as a contract
    kernel's body: each parameter argument assigned its read from ``p``
    first.  None where its source cannot be read."""
    from ..errors import UnsupportedBlockError
    from .translate.nlsys import function_node

    try:
        node = function_node(func, func.__qualname__, role)
    except UnsupportedBlockError:
        return None
    args = [a.arg for a in node.args.args]
    if node.args.vararg or node.args.kwonlyargs or node.args.posonlyargs:
        return None
    p = "_smtrack_p"
    prelude = [ast.parse(f"{name} = {indexed_read(p, *offsets[name])}").body[0]
               for name in args[3:]]
    body = node.body if isinstance(node, ast.FunctionDef) else \
        [ast.Return(node.body)]
    return (*args[:3], p), prelude + body


def _kernel(func: Callable, names: list[str], offsets: dict, size: int,
            role: str, nstates: int, ninputs: int, found=None,
            modes: dict | None = None) -> Callable:
    """``role(t, x, u, p, out)`` computing ``func`` with its parameters read
    from ``p`` by index (a vector as an array of its entries).

    Where the returned vector's elements can be read off its form (for
    one output: where it is a number for certain), the kernel is the
    function's body itself, writing them into ``out``; else it calls
    ``func`` and copies the array it returns, with that body as its
    ``lane_form`` for a single returned value
    (:func:`.translate.direct_kernels.body_kernel`).  With ``found``, the
    ``(argnames, located)`` of :func:`_located`, the body's switches are
    locked, their modes read from ``p`` where ``modes`` says.
    """
    from .translate.direct_kernels import body_kernel
    from ..errors import UnsupportedBlockError
    from .translate.nlsys import closure_constants

    def copying():
        return _copying(func, names, offsets, size, role)

    if found is not None:                  # read and located already
        argnames, located = found
        body = _read_modes(located.body, argnames[3], modes)
    else:
        found = _equation_body(func, offsets, role)
        if found is None:
            return copying()
        argnames, body = found
    try:
        constants = closure_constants(func, body, func.__qualname__, role)
    except UnsupportedBlockError:             # a closure it cannot carry
        return copying()
    return body_kernel(copying, func, argnames, body, size, role,
                       {argnames[1]: nstates, argnames[2]: ninputs},
                       constants, discontinuities.HELPERS)


def _read_modes(body, p: str, modes: dict) -> list:
    """The located statements with their mode placeholders read from
    ``p``."""
    reads = discontinuities.ModeReads(p, modes)
    return [reads.visit(stmt) for stmt in copy.deepcopy(body)]


def _located(func: Callable, offsets: dict, role: str, nstates: int,
             ninputs: int):
    """The function's discontinuities, located; None where its source
    cannot be read (its kernel then calls it, and nothing is located)."""
    from .translate.direct_kernels import closure_values

    found = _equation_body(func, offsets, role)
    if found is None:
        return None
    argnames, body = found
    scope = dict(func.__globals__)
    scope.update(closure_values(func))
    return argnames, discontinuities.locate(
        body, argnames, {argnames[1]: nstates, argnames[2]: ninputs}, scope,
        f"{func.__qualname__}.{role}")


def _surfaces_kernel(func: Callable, argnames, located, modes: dict,
                     role: str, nstates: int, ninputs: int):
    from .translate.direct_kernels import statements_kernel
    from .translate.nlsys import closure_constants

    body = _read_modes(discontinuities.surfaces_statements(located),
                       argnames[3], modes)
    constants = closure_constants(func, body, func.__qualname__, role)
    return statements_kernel(func, argnames, body, f"{role}_surfaces",
                             discontinuities.SURFACES,
                             {argnames[1]: nstates, argnames[2]: ninputs},
                             constants, discontinuities.HELPERS)


def _copying(func: Callable, names: list[str], offsets: dict, size: int,
             role: str) -> Callable:
    """The kernel that calls ``func`` and copies the array it returns."""
    args = [indexed_read("p", *offsets[name]) for name in names]
    source = (f"def {role}(t, x, u, p, out):\n"
              f"    r = np.asarray(_equation(t, x, u, {', '.join(args)}),\n"
              f"                   dtype=np.float64).reshape(-1)\n"
              f"    for i in range({size}):\n"
              f"        out[i] = r[i]\n")
    namespace = {"np": np, "_equation": func}
    exec(compile(source, f"<equation_block {role} of {func.__qualname__}>",
                 "exec"), namespace)
    kernel = namespace[role]
    kernel.__qualname__ = f"{func.__qualname__}_{role}"
    kernel.__module__ = func.__module__
    kernel.user_function = func          # named in numba's refusals
    return kernel


def equation_block(*, inputs, states=None, outputs=None,
                   params: Mapping | None = None,
                   output: Callable | None = None,
                   feedthrough: bool | None = None,
                   rules: Mapping | None = None):
    """Decorator: a block factory from the function of its equation.

    Parameters
    ----------
    inputs : int or list of str
        Input signals (a count gives ``u[0]``, ``u[1]``, ...).
    states : int or list of str, optional
        States; the decorated function returns their derivative.  Without
        states the decorated function returns the outputs.
    outputs : int or list of str, optional
        Output signals (default: the states, with ``output`` None).
    params : dict, optional
        Parameter names and defaults (numbers or arrays), the function's
        arguments after ``(t, x, u)``.
    output : callable, optional
        ``output(t, x, u, <params...>)`` for a block with states whose
        outputs are not its states.
    feedthrough : bool, optional
        Whether the outputs depend on ``u`` at the same instant (default:
        whether the output function reads ``u``).
    rules : dict, optional
        Parameter name -> ``'finite'`` (default), ``'positive'`` or
        ``'nonnegative'``, checked before a run.

    Returns
    -------
    callable
        ``factory(name=<function name>, **param_overrides)`` returning a
        :class:`~smtrack_blocks.framework.contract.BlockSystem`.

    Examples
    --------
    >>> import smtrack_blocks as sb
    >>> @sb.equation_block(states=["x"], inputs=["u"], params={"tau": 0.5},
    ...                    rules={"tau": "positive"})
    ... def lag(t, x, u, tau):
    ...     return (u[0] - x[0]) / tau
    >>> lag(tau=0.2).params
    {'tau': 0.2}
    """
    params = dict(params or {})
    rules = dict(rules or {})
    input_labels = _labels(inputs, "u", "inputs")
    state_labels = _labels(states, "x", "states")

    def decorate(func: Callable):
        update = func if state_labels else None
        out = output if state_labels else func
        if state_labels and out is None:
            out_labels = _labels(outputs, "y", "outputs") or state_labels
            if len(out_labels) != len(state_labels):
                raise ValueError(
                    f"equation_block {func.__name__!r}: {len(out_labels)} "
                    f"outputs need an output= function (the states are "
                    f"{len(state_labels)})")
        else:
            out_labels = _labels(outputs, "y", "outputs")
            if not out_labels:
                raise ValueError(f"equation_block {func.__name__!r}: give "
                                 f"outputs= (names or a count)")
        specs, offsets, start = [], {}, 0
        for name, default in params.items():
            value = np.asarray(default, dtype=float)
            specs.append(ParamSpec(name, value.shape, default,
                                   rules.get(name, "finite")))
            offsets[name] = (start, value.shape)
            start += max(value.size, 1)
        unknown = set(rules) - set(params)
        if unknown:
            raise ValueError(f"equation_block {func.__name__!r}: rules for "
                             f"unknown parameter(s) {sorted(unknown)}")
        roles = {}
        if update is not None:
            roles["update"] = (update, _param_names(update, params, "update"),
                               len(state_labels))
        if out is not None:
            roles["output"] = (out, _param_names(out, params, "output"),
                               len(out_labels))
        nx, nu = len(state_labels), len(input_labels)
        found = {role: _located(f, offsets, role, nx, nu)
                 for role, (f, _, _) in roles.items()}
        switched, labels, undeclared, modes = _layout(found, roles, start)
        kernels, surfaces = {}, []
        for role, (f, names, size) in roles.items():
            located = found[role][1] if found[role] else None
            kernels[role] = _kernel(f, names, offsets, size, role, nx, nu,
                                    found[role], modes.get(role))
            if located is not None and located.labels:
                surfaces.append((_surfaces_kernel(
                    f, found[role][0], located, modes[role], role, nx, nu),
                    len(located.labels)))
        update_kernel = kernels.get("update")
        if out is None:
            output_kernel = state_output(len(out_labels))
            through = False
        else:
            output_kernel = kernels["output"]
            through = _reads_input(out)
        definition = BlockDefinition(
            kind=func.__name__, update=update_kernel, output=output_kernel,
            inputs=input_labels, outputs=out_labels, states=state_labels,
            params=tuple(specs),
            feedthrough=through if feedthrough is None else bool(feedthrough),
            switches=switched, surfaces=tuple(surfaces),
            surface_labels=labels, undeclared=undeclared)

        def factory(name: str | None = None, **overrides) -> BlockSystem:
            return BlockSystem(definition, name=name or func.__name__,
                               params=overrides)

        factory.__name__ = func.__name__
        factory.__qualname__ = func.__qualname__
        factory.__doc__ = (f"Block {func.__name__!r} (see "
                           f"smtrack_blocks.equation_block).\n\n"
                           + (func.__doc__ or ""))
        factory.definition = definition
        return factory

    return decorate


def _layout(found: dict, roles: dict, first_mode: int):
    """Switched inputs, surface labels, undeclared discontinuities and the
    mode placeholders' slots per role (as for a ``ct.nlsys`` block)."""
    from .translate.nlsys import switch_layout

    parts = {role: (roles[role][0],) for role in roles if found[role]}
    located = {role: found[role][1] for role in parts}
    return switch_layout(parts, located, first_mode)
