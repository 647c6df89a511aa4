"""Block kernels over lanes: one call computes a block for many runs.

A batch of runs that share a fixed step shares its time points, so the
runs can be the lanes of the innermost loop: states, inputs, outputs and
parameters shaped ``(rows, lanes)``, C order, and every block evaluated for
all lanes in one loop that LLVM vectorises (AVX2: four runs per
instruction).  The block contract stays the only source: a block's
``output(t, x, u, p, y)`` / ``update(t, x, u, p, dx)`` is rewritten here
(its syntax tree) into

``name_lanes(t, X, xo, U, uo, P, PU, po, Y, yo, L)``

which runs the kernel's body once per lane ``l < L`` with every ``x[i]``
read as ``X[xo + i, l]`` (and ``u``, ``y`` alike), and ``p[i]`` as
``P[po + i, l]``, or, for a parameter that every run of the batch shares,
as ``PU[po + i]``: a value the same in every lane, so that what depends
on it and on ``t`` alone (a target's sines) is computed once per call, not
once per lane.  Its closure
values (dimension, switching kind, ...) are the block's own, so numba
unrolls the block's loops as before and the lane loop is the innermost one
left.

What keeps a block vectorisable (the contract's rule for lanes): its
kernels index their four arrays by scalars only (no slices, no ``len``,
no passing an array on), have no ``return`` (a lane cannot leave the loop
alone), and call only arithmetic, ``abs``/``min``/``max``, ``np.clip`` on
numbers (:func:`.jitting.scalar_overloads`), ``math.sqrt``/``copysign``
and the transcendental functions of
:mod:`.vmath`, which replace ``tanh``/``exp``/``sin``/``cos`` of ``math``
and of ``numpy`` in the kernel and in every helper it calls
(:mod:`.kernel_math`, as in every kernel the engine compiles).  A kernel that
breaks the first two rules raises :class:`LaneUnsupported`; the batch then
runs its scalar kernel instead.  A libm call that is left (``math.atan2``)
is correct but keeps the loop scalar.
"""

from __future__ import annotations

import ast
import inspect
import textwrap

from ..mathlib.kernel_math import kernel_globals
from ...errors import LaneUnsupported

__all__ = ["LANES", "LaneUnsupported", "lane_kernel"]

# Runs per group: 8 AVX-512 (16 AVX2) vectors of doubles per row, enough
# to spread the work of a step that the lanes share (the sines of t, the
# step's bookkeeping) over many runs.  benchmarks/lane_width.py: 64 lanes
# made 1.2-2.2x the runs/s of 32 at RK4 and 1.0-1.2x adaptive; 128 at
# most 1.1x more at RK4, less adaptive, and a 128-run sweep chunk would
# then be one group, on one core.
LANES = 64


class _LaneIndexing(ast.NodeTransformer):
    """``a[i]`` -> ``A[ao + (i), _l]`` for the kernel's four arrays."""

    def __init__(self, arrays: dict[str, tuple[str, str]], where: str,
                 params: str):
        self.arrays = arrays
        self.where = where
        self.params = params

    def visit_Subscript(self, node):
        if isinstance(node.value, ast.Name) and node.value.id in self.arrays:
            big, offset = self.arrays[node.value.id]
            index = self.visit(node.slice)
            if isinstance(index, (ast.Slice, ast.Tuple)):
                raise LaneUnsupported(
                    f"{self.where}: {node.value.id}[{ast.unparse(index)}] "
                    f"indexes with a slice or a tuple; lane kernels index "
                    f"their arrays by scalars")
            shifted = ast.BinOp(ast.Name(offset, ast.Load()), ast.Add(),
                                index)
            lane = ast.copy_location(ast.Subscript(
                value=ast.Name(big, ast.Load()),
                slice=ast.Tuple([shifted, ast.Name("_l", ast.Load())],
                                ast.Load()),
                ctx=node.ctx), node)
            if node.value.id != self.params or not isinstance(node.ctx,
                                                              ast.Load):
                return lane
            # a parameter equal in every run of the batch is read from the
            # tuple _PU: a value, the same in every lane, so LLVM hoists
            # what depends on it alone (the target's sines) out of the lane
            # loop.  _UNIFORM is a constant: the choice folds away.
            def at(name):
                return ast.Subscript(ast.Name(name, ast.Load()),
                                     ast.BinOp(ast.Name(offset, ast.Load()),
                                               ast.Add(), index), ast.Load())
            return ast.copy_location(
                ast.IfExp(test=at("_UNIFORM"), body=at("_PU"), orelse=lane),
                node)
        return self.generic_visit(node)

    def visit_Name(self, node):
        if node.id in self.arrays:
            raise LaneUnsupported(
                f"{self.where}: uses the array {node.id!r} as a whole (not "
                f"indexed); lane kernels only index their arrays")
        return node

    def visit_Return(self, node):
        raise LaneUnsupported(f"{self.where}: has a return statement; a "
                              f"lane kernel runs to its end for every lane")

    def visit_Lambda(self, node):
        raise LaneUnsupported(f"{self.where}: defines a lambda")

    def visit_FunctionDef(self, node):
        raise LaneUnsupported(f"{self.where}: defines a nested function")


def _function_def(func) -> ast.FunctionDef:
    """The ``def`` of a kernel: from its file, or, for a kernel generated
    at run time (a user's function body, :mod:`smtrack_blocks.framework.translate.direct_kernels`), from the
    source it keeps as ``kernel_source``."""
    source = getattr(func, "kernel_source", None)
    if source is None:
        try:
            source = textwrap.dedent(inspect.getsource(func))
        except (OSError, TypeError) as exc:
            raise LaneUnsupported(f"{func.__qualname__}: no source to "
                                  f"rewrite ({exc})") from None
    tree = ast.parse(source)
    node = tree.body[0]
    if not isinstance(node, ast.FunctionDef):
        raise LaneUnsupported(f"{func.__qualname__}: not a plain def")
    return node


def lane_kernel(func, uniform: tuple = ()):
    """The lane version of a block kernel ``func(t, x, u, p, out)``.

    Parameters
    ----------
    func : function
        A block's ``output`` or ``update`` (plain Python, the contract's
        signature); its ``lane_form`` where it has one (a user's kernel,
        :func:`smtrack_blocks.framework.translate.direct_kernels.body_kernel`).
    uniform : tuple of bool
        Per entry of the batch's packed parameters: whether every run has
        the same value (then it is read from the tuple ``PU``, not from
        ``P``).  Must cover every entry the kernel reads.

    Returns
    -------
    function
        ``func_lanes(t, X, xo, U, uo, P, PU, po, Y, yo, L)``: plain Python,
        with the same closure values and globals as ``func`` except that
        ``math`` (and a user's ``numpy``) is
        :func:`.kernel_math.kernel_globals`' stand-in and ``_UNIFORM`` is
        ``uniform``.

    Raises
    ------
    LaneUnsupported
        When the kernel breaks the rules of the module docstring.
    """
    func = getattr(func, "lane_form", func)
    where = func.__qualname__
    node = _function_def(func)
    names = [a.arg for a in node.args.args]
    if len(names) != 5 or node.args.vararg or node.args.kwonlyargs:
        raise LaneUnsupported(f"{where}: takes {names}; the contract's "
                              f"kernels take (t, x, u, p, out)")
    t, x, u, p, y = names
    arrays = {x: ("_X", "_xo"), u: ("_U", "_uo"), p: ("_P", "_po"),
              y: ("_Y", "_yo")}
    body = node.body
    if body and isinstance(body[0], ast.Expr) and isinstance(
            getattr(body[0], "value", None), ast.Constant):
        body = body[1:]                      # the docstring
    rewritten = [_LaneIndexing(arrays, where, p).visit(statement)
                 for statement in body]
    loop = ast.For(target=ast.Name("_l", ast.Store()),
                   iter=ast.Call(ast.Name("range", ast.Load()),
                                 [ast.Name("_L", ast.Load())], []),
                   body=rewritten or [ast.Pass()], orelse=[])
    args = [t, "_X", "_xo", "_U", "_uo", "_P", "_PU", "_po", "_Y", "_yo",
            "_L"]
    lanes = ast.FunctionDef(
        name=f"{node.name}_lanes",
        args=ast.arguments(posonlyargs=[], args=[ast.arg(a) for a in args],
                           kwonlyargs=[], kw_defaults=[], defaults=[]),
        body=[loop], decorator_list=[], returns=None, type_params=[])
    free = list(func.__code__.co_freevars)
    # a factory taking the closure's names returns the rewritten function,
    # so that it closes over the same values under the same names
    factory = ast.FunctionDef(
        name="_factory",
        args=ast.arguments(posonlyargs=[], args=[ast.arg(a) for a in free],
                           kwonlyargs=[], kw_defaults=[], defaults=[]),
        body=[lanes, ast.Return(ast.Name(lanes.name, ast.Load()))],
        decorator_list=[], returns=None, type_params=[])
    module = ast.fix_missing_locations(ast.Module([factory], []))
    namespace = kernel_globals(func.__globals__, lanes=True)
    # a constant to numba: each read's choice of P or PU is made at compile
    namespace["_UNIFORM"] = tuple(bool(flag) for flag in uniform) or (False,)
    exec(compile(module, f"<lanes of {where}>", "exec"), namespace)
    values = [cell.cell_contents for cell in func.__closure__ or ()]
    result = namespace["_factory"](*values)
    result.__qualname__ = f"{where}_lanes"
    result.__module__ = func.__module__
    # marks a lane kernel (jitting.jitted compiles its helpers as lane code);
    # the text is there to read, the function has no source file
    result.__lane_source__ = (f"{ast.unparse(lanes)}\n# uniform "
                              f"{namespace['_UNIFORM']}")
    return result
