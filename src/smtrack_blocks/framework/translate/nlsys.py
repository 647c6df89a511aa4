"""Blocks written python-control's way, made fusable.

A python-control user writes a block as ``ct.nlsys(updfcn, outfcn, ...)``
with functions ``f(t, x, u, params)`` that *return* an array and read
``params['m']`` or ``params.get('m', 1.0)`` from a dictionary.  numba cannot
take a Python dictionary into nopython code (a typed dictionary would cost a
hash lookup per read, per stage), so :func:`definition_from_nlsys` rewrites
each function once:

* every ``params[<name>]`` and ``params.get(<name>, <default>)`` becomes a
  read of the packed parameter tuple ``p[j]`` (a vector parameter
  ``np.array((p[j], ..., p[j+k-1]))``: by index, as the contract reads
  ``p``), each name a :class:`~smtrack_blocks.framework.contract.ParamSpec` whose
  default is the system's ``params`` value, or the ``.get`` default;
* numbers and arrays the function reads from its globals or closure become
  closure constants of the rewritten copy (numba folds them, and the kernel
  cache key sees their values);
* the returned value goes into the contract's output buffer
  (``update(t, x, u, p, dx)``, ``output(t, x, u, p, y)``): element by
  element where the return's form says its elements (a list or tuple,
  in ``np.array``/``np.asarray`` or bare, ``x``, ``x[0:2]``, or for one
  output an expression that is a number for certain), so that the
  kernel is the user's body itself, allocates nothing and can run in
  lanes (:mod:`.direct_kernels`); else the kernel copies the array
  returned.

The result is a :class:`~smtrack_blocks.framework.contract.BlockDefinition` like the
project's own blocks, fused into the same kernel.  A function that uses
``params`` any other way (passes it on, iterates it, a computed key) or
whose source cannot be read is refused with the reason, and
``engine='auto'`` falls back to python-control saying so.  The output is
taken to feed its input through when the output function reads ``u`` at all.
"""

from __future__ import annotations

import ast
import copy
import inspect
import linecache
import numbers
import re
import textwrap
import traceback
import types

import control as ct
import numpy as np

from .. import discontinuities
from ...errors import UnsupportedBlockError
from .direct_kernels import body_kernel, closure_values, statements_kernel

__all__ = ["definition_from_nlsys", "function_node", "closure_constants",
           "is_user_nlsys", "params_read", "raising_function",
           "switch_layout"]


def is_user_nlsys(sys) -> bool:
    """A plain ``ct.nlsys``: evaluated by its ``updfcn``/``outfcn`` (not a
    subclass that evaluates otherwise, such as ``StateSpace``, this
    project's blocks or an FMU block)."""
    from ..contract import BlockSystem

    base = ct.NonlinearIOSystem
    return (isinstance(sys, base)
            and not isinstance(sys, (BlockSystem, ct.InterconnectedSystem,
                                     ct.StateSpace))
            and type(sys)._rhs is base._rhs and type(sys)._out is base._out)


def params_read(sys) -> set[str]:
    """Keys a user's ``ct.nlsys`` reads from ``params`` (``params['k']``,
    ``params.get('k', d)``), so that ``params={'k': ...}`` is known although
    ``sys.params`` has no default for it; empty where the source cannot be
    read."""
    keys: set[str] = set()
    for func in (getattr(sys, "updfcn", None), getattr(sys, "outfcn", None)):
        if not isinstance(func, types.FunctionType):
            continue
        try:
            node = function_node(func, sys.name, "")
        except UnsupportedBlockError:
            continue
        args = [a.arg for a in node.args.args]
        if len(args) != 4:
            continue
        reads = _ParamReads(args[3], lambda key, default, at:
                            keys.add(key) or at)
        reads.visit(node)
    return keys


def _refuse(path: str, what: str, func, why: str) -> UnsupportedBlockError:
    name = getattr(func, "__qualname__", repr(func))
    return UnsupportedBlockError(
        f"block {path!r}: its {what} function {name!r} {why}; the compiled "
        f"engine reads params['name'] and params.get('name', default) only. "
        f"Run the diagram with engine='python-control'", block=path,
        reason=f"{what} function {name!r} {why}")


# Function nodes by code object: check_params asks params_read on every
# simulate() call (and per parameter row of a batch), and parsing the whole
# file each time would put that on the hot path.  Copies are handed out,
# because the rewriting transforms the tree in place.
_NODES: dict[types.CodeType, ast.AST] = {}


def function_node(func, path: str, what: str):
    """The ``def`` or ``lambda`` node of ``func`` in its source (a copy).

    The whole file is parsed (a lambda is often one argument of a call
    that spans lines); a notebook cell's source is in ``linecache`` too.
    """
    code = func.__code__
    if code not in _NODES:
        _NODES[code] = _find_node(func, path, what)
    return copy.deepcopy(_NODES[code])


def _find_node(func, path: str, what: str):
    code = func.__code__
    lines = linecache.getlines(code.co_filename)
    tree = None
    if lines:
        try:
            tree = ast.parse("".join(lines))
        except SyntaxError:
            tree = None
    if tree is None:
        try:
            tree = ast.parse(textwrap.dedent(inspect.getsource(func)))
            offset = code.co_firstlineno - 1
        except (OSError, TypeError, SyntaxError):
            raise _refuse(path, what, func, "has no source to read") from None
    else:
        offset = 0
    first = code.co_firstlineno - offset
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef) and node.name == func.__name__ \
                and min([node.lineno] + [d.lineno for d in
                                         node.decorator_list]) == first:
            return node
        if isinstance(node, ast.Lambda) and node.lineno == first \
                and _same_lambda(node, code):
            return node
    raise _refuse(path, what, func, "could not be found in its source")


def _same_lambda(node: ast.Lambda, code: types.CodeType) -> bool:
    """Whether ``node`` is the lambda of ``code`` (several lambdas may sit
    on one line): same arguments, and an instruction of ``code`` at the
    start of the lambda's body."""
    args = tuple(a.arg for a in node.args.args)
    if args != code.co_varnames[:code.co_argcount]:
        return False
    positions = getattr(code, "co_positions", None)     # Python >= 3.11
    if positions is None:
        return True
    starts = {(line, col) for line, _, col, _ in positions()
              if line is not None and col is not None}
    return (node.body.lineno, node.body.col_offset) in starts


class _ParamReads(ast.NodeTransformer):
    """``params['k']`` / ``params.get('k', d)`` -> a read of ``p``."""

    def __init__(self, name: str, slots):
        self.name, self.slots = name, slots
        self.bad: str | None = None

    def _key(self, node) -> str | None:
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            return node.value
        return None

    def visit_Subscript(self, node):
        if isinstance(node.value, ast.Name) and node.value.id == self.name:
            key = self._key(node.slice)
            if key is None:
                self.bad = "reads params with a key that is not a string " \
                           "literal"
                return node
            return self.slots(key, None, node)
        return self.generic_visit(node)

    def visit_Call(self, node):
        f = node.func
        if isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name) \
                and f.value.id == self.name and f.attr == "get":
            key = self._key(node.args[0]) if node.args else None
            if key is None or len(node.args) != 2 or node.keywords:
                self.bad = "calls params.get without a string key and a " \
                           "default"
                return node
            return self.slots(key, node.args[1], node)
        return self.generic_visit(node)

    def visit_Name(self, node):
        if node.id == self.name:
            self.bad = "uses params other than params['name'] or " \
                       "params.get('name', default)"
        return node


def _rewrite(func, path: str, what: str, specs: dict, defaults: dict):
    """The function with params reads replaced, and whether it reads u."""
    node = function_node(func, path, what)
    args = [a.arg for a in node.args.args]
    if len(args) != 4 or node.args.vararg or node.args.kwonlyargs:
        raise _refuse(path, what, func, "does not take (t, x, u, params)")
    t_name, x_name, u_name, p_name = args
    reads = []

    def slot(key, default, at):
        reads.append((key, default))
        return ast.copy_location(ast.Call(
            func=ast.Name("_smtrack_param", ast.Load()),
            args=[ast.Constant(key)], keywords=[]), at)

    transformer = _ParamReads(p_name, slot)
    body = node.body if isinstance(node, ast.FunctionDef) else \
        [ast.Return(node.body)]
    body = [transformer.visit(stmt) for stmt in body]
    if transformer.bad:
        raise _refuse(path, what, func, transformer.bad)
    for key, default in reads:
        if key not in specs:
            specs[key] = default
    reads_u = any(isinstance(n, ast.Name) and n.id == u_name
                  for stmt in body for n in ast.walk(stmt))
    return (t_name, x_name, u_name, p_name), body, reads_u


def _default_value(func, key: str, node, sys_params: dict, path: str):
    if key in sys_params:
        return sys_params[key]
    if node is None:
        return np.nan      # from an enclosing interconnect's params, or fails
    try:
        return eval(compile(ast.Expression(node), "<default>", "eval"),
                    dict(func.__globals__), closure_values(func))
    except Exception as err:  # noqa: BLE001 - any failure refuses the block
        raise UnsupportedBlockError(
            f"block {path!r}: the default of params.get({key!r}, ...) cannot "
            f"be evaluated ({err}); run it with engine='python-control'",
            block=path, reason=f"params.get({key!r}) default not a "
                               f"constant") from None


def _is_constant(value) -> bool:
    return isinstance(value, (numbers.Number, np.ndarray, tuple)) and \
        not isinstance(value, bool)


def closure_constants(func, body, path: str, what: str) -> dict:
    """Numbers and arrays the function reads from globals or its closure.

    Anything else from its closure (an object, a function) cannot reach
    the rewritten copy, whose only cells are these constants: refused.
    """
    names = {n.id for stmt in body for n in ast.walk(stmt)
             if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Load)}
    closure = closure_values(func)
    for name in sorted(names & set(closure)):
        if not _is_constant(closure[name]):
            raise _refuse(path, what, func, f"reads {name!r} "
                          f"({type(closure[name]).__name__}) from its "
                          f"closure")
    scope = dict(func.__globals__)
    scope.update(closure)
    return {name: scope[name] for name in names
            if name in scope and _is_constant(scope[name])}


class _Reads(discontinuities.ModeReads):
    """The placeholders of parameter and mode reads -> reads of ``p``."""

    def __init__(self, p: str, offsets: dict, modes: dict):
        super().__init__(p, modes)
        self.offsets = offsets

    def visit_Call(self, node):
        from ..contract import indexed_read

        if isinstance(node.func, ast.Name) and \
                node.func.id == "_smtrack_param":
            read = indexed_read(self.p, *self.offsets[node.args[0].value])
            return ast.parse(read, mode="eval").body
        return super().visit_Call(node)


def _build(func, argnames, body, reads: _Reads, size: int, which: str,
           path: str, nstates: int, ninputs: int):
    """The contract kernel around the rewritten body: the body itself
    where the return's elements can be read off its form, else a kernel
    that calls the rewritten user function and copies the array it
    returns (:func:`.direct_kernels.body_kernel`)."""
    t, x, u, p = argnames
    reads.p = p
    body = [reads.visit(stmt) for stmt in copy.deepcopy(body)]
    constants = closure_constants(func, body, path, which)
    return body_kernel(
        lambda: _copying(func, argnames, body, size, which, constants),
        func, argnames, body, size, which, {x: nstates, u: ninputs},
        constants, discontinuities.HELPERS)


def _surfaces_kernel(func, argnames, located, reads: _Reads, which: str,
                     path: str, nstates: int, ninputs: int):
    """``surfaces(t, x, u, p, g)`` of one rewritten function: its
    statements writing the switching functions of its surfaces into
    ``g``."""
    t, x, u, p = argnames
    reads.p = p
    body = [reads.visit(stmt) for stmt in
            copy.deepcopy(discontinuities.surfaces_statements(located))]
    constants = closure_constants(func, body, path, which)
    return statements_kernel(func, argnames, body, f"{which}_surfaces",
                             discontinuities.SURFACES,
                             {x: nstates, u: ninputs}, constants,
                             discontinuities.HELPERS)


def _copying(func, argnames, body, size: int, which: str, constants: dict):
    """The kernel that calls the rewritten user function (the body, its
    constants as closure cells) and copies the array it returns."""
    t, x, u, p = argnames
    # A template, parsed (not AST nodes built by hand: their fields differ
    # between Python versions); the user's body is put into it.
    module = ast.parse(textwrap.dedent(f"""
        def _make({", ".join(constants)}):
            def _user_{which}({t}, {x}, {u}, {p}):
                pass
            return _user_{which}

        def {which}(t, x, u, p, out):
            r = np.asarray(_user_{which}(t, x, u, p), dtype=np.float64)
            r = r.reshape(-1)
            for i in range({size}):
                out[i] = r[i]
    """))
    module.body[0].body[0].body = body
    module = ast.fix_missing_locations(module)
    namespace = dict(func.__globals__)
    namespace.setdefault("np", np)
    namespace.update(discontinuities.HELPERS)
    exec(compile(module, f"<nlsys {which} of {func.__qualname__}>", "exec"),
         namespace)
    # the rewritten function is a global of the kernel (not a closure
    # cell), so the cache key hashes its code and constants, not its id
    user = namespace.pop("_make")(**constants)
    user.__module__ = made_module = getattr(func, "__module__", None)
    namespace[f"_user_{which}"] = user
    made = namespace[which]
    made.__qualname__ = f"{func.__qualname__}_{which}"
    made.user_function = func       # named in numba's refusals
    made.__module__ = made_module
    return made


def definition_from_nlsys(sys, path: str):
    """A :class:`~smtrack_blocks.framework.contract.BlockDefinition` of a user's
    ``ct.nlsys``.

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        With ``updfcn(t, x, u, params)`` (the derivative, or the next state
        of a discrete-time system) and ``outfcn(t, x, u, params)`` returning
        arrays (or None for outputs equal to the states).
    path : str
        Its name in the diagram (for messages).

    Raises
    ------
    UnsupportedBlockError
        Naming the block, the function and the reason.
    """
    from ..contract import BlockDefinition, ParamSpec, state_output

    sys_params = dict(sys.params or {})
    specs: dict = {}
    parts = {}
    functions = [("update", sys.updfcn)] if sys.nstates else []
    if sys.outfcn is not None:
        functions.append(("output", sys.outfcn))
    for what, func in functions:
        if not isinstance(func, types.FunctionType):
            raise _refuse(path, what, func, "is not a Python function")
        parts[what] = (func, *_rewrite(func, path, what, specs, sys_params))
    params, offsets, start = [], {}, 0
    for key, default_node in specs.items():
        owner = next(f for f, *_ in parts.values())
        value = _default_value(owner, key, default_node, sys_params, path)
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise UnsupportedBlockError(
                f"block {path!r}: parameter {key!r} = {value!r} is not a "
                f"number; the compiled engine packs numbers and arrays "
                f"only. Run it with engine='python-control'", block=path,
                reason=f"parameter {key!r} is not a number") from None
        params.append(ParamSpec(key, arr.shape, arr if arr.ndim else
                                float(arr)))
        offsets[key] = (start, arr.shape)
        start += max(arr.size, 1)
    located = _locate(parts, offsets, path, sys.nstates, sys.ninputs)
    switched, surface_labels, undeclared, modes = switch_layout(
        parts, located, start)
    kernels, surfaces = {}, []
    feedthrough = False
    for what, (func, argnames, body, reads_u) in parts.items():
        size = sys.nstates if what == "update" else sys.noutputs
        reads = _Reads(argnames[3], offsets, modes[what])
        try:
            kernels[what] = _build(func, argnames, located[what].body, reads,
                                   size, what, path, sys.nstates, sys.ninputs)
            if located[what].labels:
                surfaces.append((_surfaces_kernel(
                    func, argnames, located[what], reads, what, path,
                    sys.nstates, sys.ninputs), len(located[what].labels)))
        except SyntaxError as err:
            raise _refuse(path, what, func, f"could not be rewritten "
                          f"({err})") from None
        feedthrough |= what == "output" and reads_u
    if "output" not in kernels:       # outputs are the states
        kernels["output"] = state_output(sys.noutputs)
    return BlockDefinition(
        kind=sys.name, update=kernels.get("update"), output=kernels["output"],
        inputs=tuple(sys.input_labels), outputs=tuple(sys.output_labels),
        states=tuple(sys.state_labels), params=tuple(params),
        feedthrough=feedthrough, switches=switched, surfaces=tuple(surfaces),
        surface_labels=surface_labels, undeclared=undeclared)


def _locate(parts: dict, offsets: dict, path: str, nstates: int,
            ninputs: int) -> dict:
    """Each rewritten function's discontinuities, located
    (:func:`smtrack_blocks.framework.discontinuities.locate`), its parameters read
    from ``p`` first (so that their kinds are known)."""
    located = {}
    for what, (func, argnames, body, _) in parts.items():
        scope = dict(func.__globals__)
        scope.update(closure_values(func))
        reads = _Reads(argnames[3], offsets, {})
        body = [reads.visit(stmt) for stmt in copy.deepcopy(body)]
        located[what] = discontinuities.locate(
            body, argnames, {argnames[1]: nstates, argnames[2]: ninputs},
            scope, f"{path}.{what}")
    return located


def switch_layout(parts: dict, located: dict, first_mode: int):
    """The block's switches (:func:`smtrack_blocks.framework.discontinuities.
    switch_layout`), and what its functions switch on without it being
    located, by function."""
    switched, labels, modes = discontinuities.switch_layout(located,
                                                            first_mode)
    undeclared = tuple(f"{what} function {func.__qualname__!r}: {why}"
                       for what, (func, *_rest) in parts.items()
                       for why in located[what].undeclared)
    return switched, labels, undeclared, modes


# the file names the rewritten copies are compiled under: here, in
# direct_kernels and in the lanes (compiled.lanes.block_lanes)
_KERNEL_FILES = (re.compile(r"<(?:nlsys )?(update|output)\w* of (.+)>"),
                 re.compile(r"<lanes of (.+?)_(update|output)(?:_\w+)?>"))


def raising_function(err: BaseException) -> tuple[str, str] | None:
    """Which user function an exception from a compiled kernel came from.

    Returns
    -------
    tuple of str or None
        ``(kind, qualname)``, kind ``'update'`` or ``'output'``, of the
        innermost rewritten function in the traceback; None when no frame
        is one of theirs.
    """
    for frame in reversed(traceback.extract_tb(err.__traceback__)):
        direct, lanes = (pattern.fullmatch(frame.filename)
                         for pattern in _KERNEL_FILES)
        if direct:
            return direct.group(1), direct.group(2)
        if lanes:
            return lanes.group(2), lanes.group(1)
    return None

