"""Kernels that are a user's function body itself.

A user's block function *returns* its vector (``ct.nlsys``,
:mod:`.nlsys`; :func:`smtrack_blocks.equation_block`), while the
contract's kernels write into a buffer.  Copying the returned array costs an
allocation per call and leaves the lane rewrite (:mod:`smtrack_blocks.compiled.lanes.block_lanes`) nothing it
can take.  Where the form of what the function returns says its elements,
:func:`direct_kernel` makes the kernel the function's body with the return
written out element by element (``out[0] = ...``):

* a list or tuple display, bare or in ``np.array(...)``/``np.asarray(...)``;
* an argument array (``return x``) or a slice of one with literal bounds
  (``x[0:2]``);
* for a single output, an expression that is a number for certain
  (:class:`_Numbers`: ``kp * (u[0] - u[1])``).

Any other single expression may be a one-element array, which numba would
refuse to store as a number: the kernel keeps copying, and the direct form
is its ``lane_form``, for the lanes only (:func:`body_kernel`).  The
kernel's source is kept as ``kernel_source``, since it has no file.
"""

from __future__ import annotations

import ast
import builtins
import copy
import math
import textwrap

import numpy as np

__all__ = ["direct_kernel", "body_kernel", "statements_kernel",
           "closure_values"]


def closure_values(func) -> dict:
    """Name -> value of the cells of ``func``'s closure."""
    return {name: cell.cell_contents for name, cell in
            zip(func.__code__.co_freevars, func.__closure__ or ())}


class _UnpackArrays(ast.NodeTransformer):
    """``a, b = x`` -> ``a = x[0]`` and ``b = x[1]`` when ``x`` is an
    argument array of exactly that length (else the statement stays, and
    numba checks the length at run time)."""

    def __init__(self, lengths: dict[str, int]):
        self.lengths = lengths

    def visit_Assign(self, node):
        value = node.value
        if len(node.targets) == 1 and isinstance(node.targets[0], ast.Tuple) \
                and isinstance(value, ast.Name) and value.id in self.lengths \
                and len(node.targets[0].elts) == self.lengths[value.id] \
                and all(isinstance(e, ast.Name) for e in node.targets[0].elts):
            return [ast.copy_location(ast.Assign(
                [ast.Name(e.id, ast.Store())],
                ast.Subscript(ast.Name(value.id, ast.Load()), ast.Constant(i),
                              ast.Load())), node)
                for i, e in enumerate(node.targets[0].elts)]
        return node


def _returned_items(value, lengths: dict[str, int], scope: dict):
    """The elements of a returned vector, as expressions, when its form
    says what they are: a list or tuple display (in ``np.array(...)`` or
    ``np.asarray(...)`` or bare), an argument array (``x``) or a slice of
    one with literal bounds (``x[0:2]``).  Else None."""
    if isinstance(value, ast.Call) and isinstance(value.func, ast.Attribute) \
            and isinstance(value.func.value, ast.Name) \
            and scope.get(value.func.value.id) is np \
            and value.func.attr in ("array", "asarray") \
            and len(value.args) == 1 and not value.keywords:
        value = value.args[0]
    if isinstance(value, (ast.List, ast.Tuple)):
        # an element that is an array (a starred one, an argument array or
        # a slice of one) would make the return longer than its display
        if any(isinstance(e, ast.Starred) or (isinstance(e, ast.Name) and
                                              e.id in lengths)
               or (isinstance(e, ast.Subscript) and
                   isinstance(e.slice, ast.Slice)) for e in value.elts):
            return None
        return list(value.elts)
    name, lower, upper = None, 0, None
    if isinstance(value, ast.Name):
        name = value.id
    elif isinstance(value, ast.Subscript) and isinstance(value.value, ast.Name) \
            and isinstance(value.slice, ast.Slice) \
            and value.slice.step is None:
        name = value.value.id
        bounds = [value.slice.lower, value.slice.upper]
        if not all(b is None or (isinstance(b, ast.Constant) and
                                 type(b.value) is int and b.value >= 0)
                   for b in bounds):
            return None
        lower = bounds[0].value if bounds[0] is not None else 0
        upper = bounds[1].value if bounds[1] is not None else None
    if name not in lengths:
        return None
    stop = lengths[name] if upper is None else min(upper, lengths[name])
    return [ast.Subscript(ast.Name(name, ast.Load()), ast.Constant(i),
                          ast.Load()) for i in range(lower, stop)]


# numpy functions that give a number for numbers
_NUMPY_SCALAR = frozenset((
    "sin", "cos", "tan", "arcsin", "arccos", "arctan", "arctan2", "sinh",
    "cosh", "tanh", "exp", "log", "log10", "sqrt", "hypot", "abs", "fabs",
    "sign", "clip", "floor", "ceil", "minimum", "maximum", "float64"))


class _Numbers:
    """Which expressions of a body are numbers for certain: literals,
    elements of the argument arrays by a literal index, names only ever
    assigned numbers at the top level, and arithmetic, ``abs``/``min``/
    ``max``/``float``, ``math`` functions and numpy's scalar functions
    of those.  Anything else is not known to be one."""

    def __init__(self, head, arrays: set[str], numbers: set[str],
                 scope: dict):
        self.arrays, self.scope = arrays, scope
        simple = {id(stmt) for stmt in head if isinstance(stmt, ast.Assign)
                  and len(stmt.targets) == 1
                  and isinstance(stmt.targets[0], ast.Name)}
        # names assigned any other way (in a loop, a branch, augmented,
        # unpacked) are not followed
        self.unknown = {n.id for stmt in head if id(stmt) not in simple
                        for n in ast.walk(stmt) if isinstance(n, ast.Name)
                        and not isinstance(n.ctx, ast.Load)}
        # a name the body assigns is a local: never its global's value
        self.local = self.unknown | {stmt.targets[0].id for stmt in head
                                     if id(stmt) in simple}
        self.known = set(numbers) - self.unknown
        for stmt in head:
            if id(stmt) in simple:
                name = stmt.targets[0].id
                if name not in self.unknown and self(stmt.value):
                    self.known.add(name)
                else:
                    self.known.discard(name)

    def __call__(self, node) -> bool:
        if isinstance(node, ast.Constant):
            return isinstance(node.value, (int, float)) and \
                not isinstance(node.value, complex)
        if isinstance(node, ast.Name):
            if node.id in self.known:
                return True
            value = self.scope.get(node.id)
            return node.id not in self.local and node.id not in \
                self.arrays and isinstance(value, (int, float)) and \
                not isinstance(value, bool)
        if isinstance(node, ast.Subscript):
            return (isinstance(node.value, ast.Name)
                    and node.value.id in self.arrays
                    and isinstance(node.slice, ast.Constant)
                    and type(node.slice.value) is int)
        if isinstance(node, ast.BinOp):
            return self(node.left) and self(node.right)
        if isinstance(node, ast.UnaryOp):
            return self(node.operand)
        if isinstance(node, ast.IfExp):
            return self(node.body) and self(node.orelse)
        if isinstance(node, ast.Call) and not node.keywords and node.args \
                and all(self(a) for a in node.args):
            f = node.func
            if isinstance(f, ast.Name):
                value = self.scope.get(f.id)
                if getattr(value, "__module__", None) == \
                        "smtrack_blocks.framework.locked":
                    return True     # the located discontinuities
                return f.id in ("abs", "min", "max", "float") and \
                    self.scope.get(f.id, getattr(builtins, f.id, None)) is \
                    getattr(builtins, f.id)
            if isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name):
                module = self.scope.get(f.value.id)
                return (module is math and callable(getattr(math, f.attr,
                                                            None))) or (
                    module is np and f.attr in _NUMPY_SCALAR)
        return False


def _direct_body(body, size: int, lengths: dict[str, int], scope: dict,
                 out: str, scalar_return: bool = False, t: str = "",
                 p: str = ""):
    """The body with its return written into the output array element by
    element (``out[0] = ...``), or None where the form of what it returns
    does not say its elements.

    A single output may be returned as an expression that is a number
    for certain (:class:`_Numbers`), or, with ``scalar_return``, as any
    expression (taken to be a number; if it is an array, numba refuses the
    kernel).  ``t`` names the time, a number, and ``p`` the parameters,
    whose elements are numbers.
    """
    *head, last = body
    if not isinstance(last, ast.Return) or last.value is None or any(
            isinstance(n, (ast.Return, ast.FunctionDef, ast.Lambda, ast.Yield,
                           ast.YieldFrom, ast.Global, ast.Nonlocal))
            for stmt in head for n in ast.walk(stmt)):
        return None
    # an argument the body assigns to is no longer the argument array
    stored = {n.id for stmt in head for n in ast.walk(stmt)
              if isinstance(n, ast.Name) and not isinstance(n.ctx, ast.Load)}
    lengths = {name: n for name, n in lengths.items() if name not in stored}
    items = _returned_items(last.value, lengths, scope)
    if items is None and size == 1 and (scalar_return or _Numbers(
            head, set(lengths) | {p}, {t}, scope)(last.value)):
        items = [last.value]
    if items is None or len(items) != size:
        return None
    unpack = _UnpackArrays(lengths)
    head = [unpack.visit(stmt) for stmt in head]
    flat = [s for stmt in head for s in (stmt if isinstance(stmt, list)
                                          else [stmt])]
    writes = [ast.copy_location(ast.Assign(
        [ast.Subscript(ast.Name(out, ast.Load()), ast.Constant(i),
                       ast.Store())], item), last)
        for i, item in enumerate(items)]
    return flat + writes


def direct_kernel(func, argnames, body, size: int, which: str,
                  lengths: dict[str, int], constants: dict,
                  scalar_return: bool = False, extra_globals=None):
    """A contract kernel ``which(t, x, u, p, out)`` that is the user's body
    itself, writing what it returns into ``out`` element by element; None
    where the form of the return does not say its elements
    (:func:`_direct_body`).

    It allocates nothing per call, and it is what the lane rewrite
    (:mod:`smtrack_blocks.compiled.lanes.block_lanes`) can take: scalars in, scalars out.  Its source is kept
    as ``kernel_source`` (it has no file).

    Parameters
    ----------
    func : function
        The user's function: its globals are the kernel's, and its closure
        is read for the elements' forms.
    argnames : tuple of str
        The kernel's names of ``(t, x, u, p)``, as ``body`` reads them.
    body : list of ast.stmt
        The function's statements, parameters read from ``p`` already,
        ending in its one ``return``.
    size : int
        Number of values returned.
    which : {'update', 'output'}
    lengths : dict
        Length of the argument arrays by the body's name (``x``, ``u``):
        ``return x`` and ``a, b = x`` are read by element.
    constants : dict
        Name -> value of the numbers and arrays the body reads from the
        function's globals or closure: the kernel's closure cells.
    scalar_return : bool
        A single value may be returned as any expression.
    extra_globals : dict, optional
        Functions the body calls besides the user's globals (the located
        discontinuities of :mod:`smtrack_blocks.framework.locked`).
    """
    t, x, u, p = argnames
    body = copy.deepcopy(body)          # unpacking is rewritten in place
    namespace = dict(func.__globals__)
    namespace.setdefault("np", np)
    namespace.update(extra_globals or {})
    scope = dict(namespace)
    scope.update(closure_values(func))
    out = "_smtrack_out"
    direct = _direct_body(body, size, lengths, scope, out, scalar_return,
                          t, p)
    if direct is None:
        return None
    return _made_kernel(func, argnames, direct, which, out, constants,
                        namespace)


def _made_kernel(func, argnames, body, which: str, out: str,
                 constants: dict, namespace: dict):
    """``which(t, x, u, p, <out>)`` with ``body``, made in ``namespace``
    (the user's globals), ``constants`` its closure cells."""
    t, x, u, p = argnames
    # A template, parsed (not AST nodes built by hand: their fields differ
    # between Python versions); the user's body is put into it.
    module = ast.parse(textwrap.dedent(f"""
        def _make({", ".join(constants)}):
            def {which}({t}, {x}, {u}, {p}, {out}):
                pass
            return {which}
    """))
    module.body[0].body[0].body = body or [ast.Pass()]
    module = ast.fix_missing_locations(module)
    exec(compile(module, f"<{which} of {func.__qualname__}>", "exec"),
         namespace)
    made = namespace.pop("_make")(**constants)
    made.kernel_source = ast.unparse(module.body[0].body[0])
    made.__qualname__ = f"{func.__qualname__}_{which}"
    made.__module__ = getattr(func, "__module__", None)
    made.user_function = func       # named in numba's refusals
    return made


def body_kernel(copying, func, argnames, body, size: int, which: str,
                lengths: dict[str, int], constants: dict,
                extra_globals=None):
    """The kernel of a user's function that returns its vector: the direct
    kernel where the return's form says its elements, else ``copying()``,
    with the direct form of a single returned expression as its
    ``lane_form`` where there is one.

    A single value returned as an expression that is not a number for
    certain (``return kp * np.sum(u)``; :class:`_Numbers`) may be a
    one-element array, which the direct kernel cannot tell before numba
    types it, so the scalar kernel keeps copying.  The lane rewrite
    (:mod:`smtrack_blocks.compiled.lanes.block_lanes`) takes the direct form; if the value is an array after
    all, numba refuses the lane module and the batch runs one run per
    thread.

    Parameters
    ----------
    copying : callable
        ``copying()`` builds the kernel that calls the user's function and
        copies the array it returns.
    func, argnames, body, size, which, lengths, constants, extra_globals
        As :func:`direct_kernel`'s.
    """
    made = direct_kernel(func, argnames, body, size, which, lengths,
                         constants, extra_globals=extra_globals)
    if made is not None:
        return made
    kernel = copying()
    if size == 1:
        form = direct_kernel(func, argnames, body, size, which, lengths,
                             constants, scalar_return=True,
                             extra_globals=extra_globals)
        if form is not None:
            kernel.lane_form = form
    return kernel


def statements_kernel(func, argnames, body, which: str, out: str,
                      lengths: dict[str, int], constants: dict,
                      extra_globals=None):
    """A kernel ``which(t, x, u, p, <out>)`` whose body is ``body`` as
    given (it writes into ``out`` itself): the surfaces kernel of a user's
    function (:mod:`smtrack_blocks.framework.discontinuities`).  Arguments as
    :func:`direct_kernel`'s; ``a, b = x`` is read by element as there."""
    unpack = _UnpackArrays(lengths)
    flat = []
    for stmt in copy.deepcopy(body):
        done = unpack.visit(stmt)
        flat += done if isinstance(done, list) else [done]
    namespace = dict(func.__globals__)
    namespace.setdefault("np", np)
    namespace.update(extra_globals or {})
    return _made_kernel(func, argnames, flat, which, out, constants,
                        namespace)
