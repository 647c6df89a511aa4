"""A whole evaluation of a diagram as one loop over the lanes.

:mod:`.lanes` gives every block its own loop over the lanes, which reads
its inputs from and writes its outputs to ``(rows, lanes)`` arrays.  The
loops stay separate (LLVM does not fuse them), every signal goes through
memory between two blocks, and each loop needs its own runtime checks
that the arrays do not overlap.  Measured on the Fig. 3 loop that costs
over half of a step.

Here the blocks' kernels are instead *specialised* into straight-line
statements of one loop body: the closure's values (dimension, switching
kind, ...) and the module's numeric constants become literals, loops over
``range`` of literals are unrolled, ``if`` on literals keeps its branch, so
that every index is a literal and every signal can be a local scalar
(``_y12``) that LLVM keeps in a register.  An ``if`` on a lane's value is
turned into selects (both branches computed, each assigned name chosen by
the test), so the body has no branches and LLVM vectorises the one loop.

What a kernel may contain to be specialised (else
:class:`.lanes.LaneUnsupported`, and the diagram keeps the per-block lane
loops of :mod:`.lanes`): ``for`` over ``range`` with bounds that are
literals once the closure is known, ``if``/``else`` whose branches only
assign (to names or the output array), assignments, augmented
assignments and expressions; its arrays indexed by what folds to an
integer literal; no ``return``, ``while``, ``break``, nested function or
array passed on.  Helper calls stay calls, which LLVM inlines (the lane
helpers are compiled ``forceinline``, :data:`.jitting.LANE_JIT_OPTIONS`).
"""

from __future__ import annotations

import ast
import copy
import itertools
import numbers
import re

from ..graph.fused_source import _lti_row, _signal_terms, leaf_evaluation
from ..mathlib.kernel_math import kernel_globals
from .block_lanes import LANES, LaneUnsupported, _function_def

__all__ = ["specialise_kernel", "BlockRefs", "if_convert", "hoist",
           "fused_evaluations"]

_FOLDABLE = (ast.BinOp, ast.UnaryOp, ast.Compare, ast.BoolOp, ast.IfExp)


class BlockRefs:
    """How a block's four arrays read and write in the fused body.

    Parameters
    ----------
    tag : str
        Unique per block call (prefix of its locals and globals).
    x, u, p : callable
        Literal index -> source text of the value (``"X[3, _l]"``).
    y : callable
        Literal index -> the local name the output is kept in.
    """

    def __init__(self, tag, x, u, p, y):
        self.tag, self.x, self.u, self.p, self.y = tag, x, u, p, y


def _is_literal(value) -> bool:
    return isinstance(value, (numbers.Number, bool, str)) and not isinstance(
        value, complex)


def _constant(value) -> ast.Constant:
    """A literal node; numpy scalars as Python numbers (their repr is not
    a literal)."""
    if isinstance(value, (bool, str)):
        return ast.Constant(value)
    if isinstance(value, numbers.Integral):
        return ast.Constant(int(value))
    return ast.Constant(float(value))


def _literal(node):
    """The Python value of a folded node, or raise ValueError."""
    if isinstance(node, ast.Constant) and _is_literal(node.value):
        return node.value
    raise ValueError


class _Fold(ast.NodeTransformer):
    """Literals in, folded expressions out; arrays and names rewritten."""

    def __init__(self, spec, env):
        self.spec = spec
        self.env = env            # name -> literal value, read live

    def visit_Name(self, node):
        spec = self.spec
        if node.id in self.env and isinstance(node.ctx, ast.Load):
            return _constant(self.env[node.id])
        if node.id in spec.arrays:
            raise LaneUnsupported(f"{spec.where}: uses the array {node.id!r} "
                                  f"as a whole (passes it on or slices it)")
        if node.id in spec.locals_:
            return ast.Name(f"_{spec.refs.tag}_{node.id}", node.ctx)
        if node.id == spec.t:
            return ast.Name("t", node.ctx)
        value = spec.outer(node.id)
        if _is_literal(value):
            return _constant(value)
        return ast.Name(spec.global_name(node.id, value), node.ctx)

    def visit_Subscript(self, node):
        spec = self.spec
        if isinstance(node.value, ast.Name) and node.value.id in spec.arrays:
            index = self.visit(node.slice)
            try:
                i = _literal(index)
            except ValueError:
                raise LaneUnsupported(
                    f"{spec.where}: {node.value.id}[{ast.unparse(node.slice)}]"
                    f" has an index that is not a literal once the closure is "
                    f"known") from None
            if not isinstance(i, int) or isinstance(i, bool):
                raise LaneUnsupported(f"{spec.where}: index {i!r} of "
                                      f"{node.value.id} is not an integer")
            which = spec.arrays[node.value.id]
            if which == "y":
                return ast.Name(spec.refs.y(i), node.ctx)
            if not isinstance(node.ctx, ast.Load):
                raise LaneUnsupported(f"{spec.where}: writes to its input "
                                      f"array {node.value.id}")
            return ast.parse(getattr(spec.refs, which)(i), mode="eval").body
        return self._fold(self.generic_visit(node))

    def generic_visit(self, node):
        node = super().generic_visit(node)
        return self._fold(node) if isinstance(node, _FOLDABLE) else node

    def visit_Attribute(self, node):
        # math.pi and the like: a literal; math.sqrt: stays an attribute
        base = node.value
        if isinstance(base, ast.Name) and base.id not in self.spec.locals_ \
                and base.id not in self.env and base.id not in \
                self.spec.arrays:
            owner = self.spec.outer(base.id)
            value = getattr(owner, node.attr, None)
            if _is_literal(value) and not isinstance(value, str):
                return _constant(value)
        return super().generic_visit(node)

    def visit_Lambda(self, node):
        raise LaneUnsupported(f"{self.spec.where}: defines a lambda")

    def visit_BoolOp(self, node):
        # short-circuit on a literal operand: `i == 0 or w != ...` at i = 0
        values = [self.visit(v) for v in node.values]
        decisive = isinstance(node.op, ast.Or)
        kept = []
        for value in values:
            try:
                literal = bool(_literal(value))
            except ValueError:
                kept.append(value)
                continue
            if literal == decisive:
                if not kept:
                    return ast.Constant(decisive)
                kept.append(ast.Constant(decisive))
                break
        if not kept:
            return ast.Constant(not decisive)
        return kept[0] if len(kept) == 1 else ast.BoolOp(node.op, kept)

    @staticmethod
    def _fold(node):
        try:
            for child in ast.iter_child_nodes(node):
                if isinstance(child, (ast.expr_context, ast.operator,
                                      ast.unaryop, ast.cmpop, ast.boolop)):
                    continue
                _literal(child)
        except ValueError:
            return node
        try:
            expression = ast.fix_missing_locations(ast.Expression(node))
            value = eval(compile(expression, "<fold>", "eval"),
                         {"__builtins__": {}})
        except Exception:       # noqa: BLE001 - 1 / 0 and the like: at run
            return node
        return _constant(value) if _is_literal(value) else node


class _Specialiser:
    def __init__(self, func, refs: BlockRefs, namespace: dict, count):
        func = getattr(func, "lane_form", func)      # direct_kernels
        self.count = count
        self.refs = refs
        self.where = func.__qualname__
        self.namespace = namespace
        node = _function_def(func)
        names = [a.arg for a in node.args.args]
        if len(names) != 5 or node.args.vararg or node.args.kwonlyargs:
            raise LaneUnsupported(f"{self.where}: takes {names}; the "
                                  f"contract's kernels take (t, x, u, p, out)")
        self.t = names[0]
        self.arrays = dict(zip(names[1:], ("x", "u", "p", "y")))
        self.node = node
        self.closure = dict(zip(func.__code__.co_freevars,
                                (c.cell_contents for c in
                                 func.__closure__ or ())))
        self.globals_ = kernel_globals(func.__globals__, lanes=True)
        builtins = self.globals_.get("__builtins__", __builtins__)
        self.builtins = (builtins if isinstance(builtins, dict)
                         else vars(builtins))
        self.locals_ = {n.id for n in ast.walk(node) if isinstance(n, ast.Name)
                        and isinstance(n.ctx, ast.Store)} - set(names)

    def outer(self, name):
        if name in self.closure:
            return self.closure[name]
        if name in self.globals_:
            return self.globals_[name]
        if name in self.builtins:
            return self.builtins[name]
        raise LaneUnsupported(f"{self.where}: name {name!r} is not defined")

    def global_name(self, name, value) -> str:
        if name not in self.closure and name not in self.globals_ and \
                self.builtins.get(name) is value:
            return name                     # abs, min, max, range, ...
        key = f"_{self.refs.tag}_g_{name}"
        self.namespace[key] = value
        return key

    def body(self) -> list[ast.stmt]:
        body = self.node.body
        if body and isinstance(body[0], ast.Expr) and isinstance(
                body[0].value, ast.Constant):
            body = body[1:]
        # names with a literal value at this point of the unrolled code (the
        # loops' variables and locals assigned a literal): one dict, since
        # the unrolled statements run in order
        self.env: dict = {}
        self.branches = 0          # depth of ifs on lane values
        return self.statements(body)

    def statements(self, statements) -> list[ast.stmt]:
        out: list[ast.stmt] = []
        for statement in statements:
            # a copy: the folding rewrites in place, and an unrolled loop
            # body is specialised once per value of its variable
            out.extend(self.statement(copy.deepcopy(statement)))
        return out

    def statement(self, node) -> list[ast.stmt]:
        fold = _Fold(self, self.env)
        if isinstance(node, ast.For):
            return self.unroll(node)
        if isinstance(node, ast.If):
            test = fold.visit(node.test)
            try:
                taken = bool(_literal(test))
            except ValueError:
                self.branches += 1
                branches = (self.statements(node.body),
                            self.statements(node.orelse))
                self.branches -= 1
                return [ast.If(test, *branches)]
            return self.statements(node.body if taken else node.orelse)
        if isinstance(node, ast.Assign):
            value = fold.visit(node.value)
            out = []
            for target in node.targets:
                out.extend(self.assign(target, value, fold))
            return out
        if isinstance(node, ast.AugAssign):
            target = fold.visit(node.target)
            if not isinstance(target, ast.Name):
                raise LaneUnsupported(f"{self.where}: augmented assignment "
                                      f"to {ast.unparse(node.target)}")
            load = ast.Name(target.id, ast.Load())
            value = _Fold._fold(ast.BinOp(load, node.op,
                                          fold.visit(node.value)))
            self.forget(node.target)
            return [ast.Assign([target], value)]
        if isinstance(node, ast.Pass):
            return []
        if isinstance(node, ast.Expr):
            if isinstance(node.value, ast.Constant):
                return []
            raise LaneUnsupported(f"{self.where}: a bare expression "
                                  f"({ast.unparse(node)}) may write to an "
                                  f"array")
        raise LaneUnsupported(f"{self.where}: a {type(node).__name__} "
                              f"statement")

    def forget(self, target) -> None:
        if isinstance(target, ast.Name):
            self.env.pop(target.id, None)

    def assign(self, target, value, fold) -> list[ast.stmt]:
        if isinstance(target, ast.Tuple):
            if not (isinstance(value, ast.Tuple)
                    and len(value.elts) == len(target.elts)):
                raise LaneUnsupported(f"{self.where}: unpacks "
                                      f"{ast.unparse(value)}")
            # through temporaries: a, b = b, a
            temps = [f"_{self.refs.tag}_t{next(self.count)}"
                     for _ in value.elts]
            out = [ast.Assign([ast.Name(n, ast.Store())], v)
                   for n, v in zip(temps, value.elts)]
            for t, n, v in zip(target.elts, temps, value.elts):
                # a literal stays one, so that indices using it fold
                out.extend(self.assign(t, v if isinstance(v, ast.Constant)
                                       else ast.Name(n, ast.Load()), fold))
            return out
        self.forget(target)
        local = isinstance(target, ast.Name) and target.id in self.locals_
        if local and isinstance(value, ast.Constant) and not self.branches:
            # a literal: later indices that use it fold (j = 2 + n + i)
            self.env[target.id] = value.value
        target = fold.visit(target)
        if not isinstance(target, ast.Name):
            raise LaneUnsupported(f"{self.where}: assigns to "
                                  f"{ast.unparse(target)}")
        return [ast.Assign([target], value)]

    def unroll(self, node) -> list[ast.stmt]:
        fold = _Fold(self, self.env)
        it = node.iter
        text = ast.unparse(it)           # before folding rewrites it
        if node.orelse or not (isinstance(node.target, ast.Name)
                               and isinstance(it, ast.Call)
                               and isinstance(it.func, ast.Name)
                               and it.func.id == "range"
                               and self.outer_is_range(it.func.id)
                               and not it.keywords):
            raise LaneUnsupported(f"{self.where}: a for loop that is not "
                                  f"over range(...)")
        try:
            bounds = [_literal(fold.visit(a)) for a in it.args]
        except ValueError:
            raise LaneUnsupported(f"{self.where}: range bounds "
                                  f"{text} are not literals once "
                                  f"the closure is known") from None
        for sub in ast.walk(node):
            if isinstance(sub, (ast.Break, ast.Continue, ast.Return)):
                raise LaneUnsupported(f"{self.where}: a loop with "
                                      f"{type(sub).__name__.lower()}")
        out = []
        for value in range(*bounds):
            self.env[node.target.id] = value
            out.extend(self.statements(node.body))
        return out

    def outer_is_range(self, name) -> bool:
        return name not in self.locals_ and self.outer(name) is range


def _reads(node) -> set[str]:
    return {n.id for n in ast.walk(node) if isinstance(n, ast.Name)
            and isinstance(n.ctx, ast.Load)}


def _rename_loads(node, mapping):
    class _R(ast.NodeTransformer):
        def visit_Name(self, n):
            if isinstance(n.ctx, ast.Load) and n.id in mapping:
                return ast.Name(mapping[n.id], ast.Load())
            return n
    return _R().visit(node)


def if_convert(statements, defined: set[str], count) -> list[ast.stmt]:
    """Straight-line statements with selects for every ``if`` left.

    Both branches are computed into fresh names; afterwards each name a
    branch assigns gets ``a if test else b``.  ``defined`` holds the names
    assigned before (updated in place); a name only one branch assigns and
    that was not assigned before takes that branch's value either way
    (it is only read where the branch ran).  ``count`` numbers the fresh
    names (an :func:`itertools.count`).
    """
    out: list[ast.stmt] = []
    for node in statements:
        if not isinstance(node, ast.If):
            out.append(node)
            defined |= {t.id for t in node.targets}
            continue
        test = f"_c{next(count)}"
        out.append(ast.Assign([ast.Name(test, ast.Store())], node.test))
        results = []
        for branch in (node.body, node.orelse):
            inner = if_convert(branch, set(defined), count)
            mapping: dict[str, str] = {}
            for statement in inner:
                statement = _rename_loads(statement, mapping)
                name = statement.targets[0].id
                fresh = f"_v{next(count)}"
                mapping[name] = fresh
                statement.targets = [ast.Name(fresh, ast.Store())]
                out.append(statement)
            results.append(mapping)
        then, other = results
        for name in sorted(set(then) | set(other)):
            if name not in defined and (name not in then or name not in other):
                a = b = ast.Name((then.get(name) or other[name]), ast.Load())
            else:
                a = ast.Name(then.get(name, name), ast.Load())
                b = ast.Name(other.get(name, name), ast.Load())
            out.append(ast.Assign([ast.Name(name, ast.Store())],
                                  ast.IfExp(ast.Name(test, ast.Load()), a, b)))
            defined.add(name)
    return out


def specialise_kernel(func, refs: BlockRefs, namespace: dict, count=None
                      ) -> list[str]:
    """A block kernel as straight-line statements of the fused lane loop.

    Parameters
    ----------
    func : function
        The block's ``output`` or ``update`` (plain Python).
    refs : BlockRefs
        Where its arrays' entries are in the fused body.
    namespace : dict
        The fused function's globals: the helpers and modules the kernel
        uses are added under names prefixed by ``refs.tag``.
    count : itertools.count, optional
        Numbers the fresh names; one per fused function, so that its text
        (and the cache key) is the same in every process.

    Returns
    -------
    list of str
        Source lines (no indentation) assigning the outputs' local names.

    Raises
    ------
    LaneUnsupported
        When the kernel breaks the rules of the module docstring.
    """
    count = itertools.count() if count is None else count
    spec = _Specialiser(func, refs, namespace, count)
    flat = if_convert(spec.body(), set(), count)
    lines = []
    for statement in flat:
        ast.fix_missing_locations(statement)
        lines.append(ast.unparse(statement))
    return lines


def _leaf_outputs(graph) -> int:
    """Rows of leaf outputs (external inputs would follow them; the lanes
    refuse diagrams that have any)."""
    return sum(leaf.noutputs for leaf in graph.leaves)


def _local_output(row: int) -> str:
    """The local a leaf output is kept in, in the fused body."""
    return f"_y{row}"


def _local_input(row: int) -> str:
    """The local a leaf input is kept in, in the fused body."""
    return f"_u{row}"


def _plan_lines(graph, plan, slices, uniform, namespace, count,
                dx_plan=None, lane=", _l", surface_rows=None) -> list[str]:
    """The body statements of one evaluation plan (``eval_dx`` expands to
    ``dx_plan``'s); ``lane`` follows a row index (see
    :func:`fused_evaluations`).  ``surface_rows`` (leaf -> first row, see
    :func:`.switches.surface_layout`): the blocks' surfaces are computed
    into those rows' locals; None leaves them out (fixed steps)."""
    lines: list[str] = []
    for step, k in plan:
        if step == "comment":
            lines.append(f"# {k}")
            continue
        if step == "eval_dx":
            lines.extend(_plan_lines(graph, dx_plan, slices, uniform,
                                     namespace, count, lane=lane,
                                     surface_rows=surface_rows))
            continue
        if step == "surfaces":
            if surface_rows is not None:
                lines.extend(_surface_lines(graph.leaves[k], k,
                                            surface_rows[k], slices, uniform,
                                            namespace, count, lane))
            continue
        if step == "external":
            raise LaneUnsupported("a diagram with external inputs")
        leaf = graph.leaves[k]
        if step == "inputs":
            for i in range(leaf.ninputs):
                row = leaf.input_offset + i
                lines.append(f"_u{row} = " + _signal_terms(
                    graph.G[row], graph.H[row], _leaf_outputs(graph),
                    signal=_local_output))
            continue
        evaluation = leaf_evaluation(leaf, step)
        if evaluation is None:
            continue
        which, offset, lti = evaluation
        target = "_y" if which == "output" else "_dx"
        if lti is not None:
            M, N = lti
            lines.extend(f"{target}{offset + i} = " + _lti_row(
                leaf, M, N, i, "X", lane, inputs=_local_input)
                for i in range(M.shape[0]))
            continue
        xo, uo, po = leaf.state_offset, leaf.input_offset, slices[k][0]
        refs = BlockRefs(
            f"b{k}{which[0]}",
            x=lambda i, xo=xo: f"X[{xo + i}{lane}]",
            u=lambda i, uo=uo: _local_input(uo + i),
            p=lambda i, po=po: (f"PU[{po + i}]" if uniform[po + i]
                                else f"P[{po + i}{lane}]"),
            y=lambda i, t=target, o=offset: f"{t}{o + i}")
        lines.extend(specialise_kernel(getattr(leaf.definition, which), refs,
                                       namespace, count))
    return lines


def _surface_lines(leaf, k: int, first: int, slices, uniform, namespace,
                   count, lane: str) -> list[str]:
    """A block's surfaces kernels in the fused body: the switching
    functions into the locals of their rows of ``U``."""
    xo, uo, po = leaf.state_offset, leaf.input_offset, slices[k][0]
    lines = []
    for j, (kernel, n) in enumerate(leaf.definition.surfaces):
        refs = BlockRefs(
            f"b{k}s{j}",
            x=lambda i: f"X[{xo + i}{lane}]",
            u=lambda i: _local_input(uo + i),
            p=lambda i: (f"PU[{po + i}]" if uniform[po + i]
                         else f"P[{po + i}{lane}]"),
            y=lambda i, o=first: _local_input(o + i))
        lines.extend(specialise_kernel(kernel, refs, namespace, count))
        first += n
    return lines


def _stage_states(lines: list[str], lane: str) -> list[str] | None:
    """``lines`` with every state read ``X[i<lane>]`` made ``(X[i<lane>]
    + a * K[i<lane>])``; None if a line reads ``X`` another way (the
    state reads are literal rows, see :func:`_plan_lines` and
    :func:`.fused_source._lti_row`, so that is not expected)."""
    read = re.compile(r"\bX\[(\d+)" + re.escape(lane) + r"\]")
    out = []
    for line in lines:
        if re.search(r"\bX\b", read.sub("", line)):
            return None
        out.append(read.sub(lambda m: f"(X[{m.group(1)}{lane}] + a * "
                                      f"K[{m.group(1)}{lane}])", line))
    return out


def hoist(lines: list[str], count=None) -> tuple[list[str], list[str]]:
    """Split a lane body into what is the same in every lane and the rest.

    The statements are renamed first so that every name is assigned once
    (a name a block reassigns, ``v = PU[2]`` then ``v = v + X[0, _l]``,
    gets one name per assignment); a statement then belongs before the
    lane loop when it reads neither ``_l`` nor a per-lane name.  That is
    where the target's and the disturbance's sines go: computed once per
    evaluation, not once per lane (LLVM's own hoisting is not relied on).

    Returns
    -------
    shared, lanes : list of str
        Source lines before the loop and inside it, in order.
    """
    count = itertools.count() if count is None else count
    statements = [ast.parse(line).body[0] for line in lines
                  if not line.startswith("#")]
    version: dict[str, str] = {}
    per_lane = {"_l", "X", "P"}
    shared, lanes = [], []
    for statement in statements:
        statement = _rename_loads(statement, version)
        name = statement.targets[0]
        if isinstance(name, ast.Name):
            fresh = f"{name.id}__{next(count)}"
            version[name.id] = fresh
            name.id = fresh
        reads = _reads(statement.value) | (
            set() if isinstance(name, ast.Name) else _reads(name))
        if reads & per_lane or not isinstance(name, ast.Name):
            lanes.append(statement)
            if isinstance(name, ast.Name):
                per_lane.add(name.id)
        else:
            shared.append(statement)
    text = [ast.unparse(ast.fix_missing_locations(s)) for s in shared]
    return text, [ast.unparse(ast.fix_missing_locations(s)) for s in lanes]


def fused_evaluations(graph, dx_plan, full_plan, slices, uniform,
                      signal_rows=None, flat=False, lane_time=True,
                      recorded_rows=None, stage_states=False) -> dict:
    """The two evaluations of a lane group as single lane loops.

    Parameters
    ----------
    graph : Graph
    dx_plan, full_plan : list
        From :func:`.fused_source.evaluation_plans`.
    slices : list
        Per leaf, its ``(start, stop)`` in the packed parameters.
    uniform : tuple of bool
        Per packed parameter: the same in every run (read from ``PU``).
    signal_rows : sequence of int, optional
        For the adaptive lanes (:mod:`.adaptive_groups`), whose lanes each
        keep their own time: the rows of ``U`` that carry the switches'
        signals.  The evaluations then take the lanes' times ``T`` (one
        per lane) instead of ``t``, and write the signals into ``G``
        (row ``k``: switch ``k``).
    lane_time : bool
        With ``signal_rows``: False for one time ``t`` shared by all the
        lanes (one common step per group), so that what
        depends on it alone is computed once, as without ``signal_rows``.
    flat : bool
        Index the lane arrays flat, row ``r`` of lane ``_l`` at ``r *
        LANES + _l`` (the arrays passed are 1-D views).  LLVM then checks
        one range per array for overlap, not one per row; with rows it
        gave up vectorising an evaluation that is not inlined where the
        arrays are allocated ("too many memory checks needed").
    recorded_rows : sequence of int, optional
        Rows of the diagram's outputs that a batch reads at every
        recorded step when it keeps no trajectories (its metrics' rows).
        Adds ``"_F_rec"``: ``_F_all`` writing only those rows of ``YO``, so
        that LLVM leaves out whatever computes only the others.
    stage_states : bool
        Adds ``"_F_dxs"``: ``(t, X, K, a, P, PU, DX)``, ``_F_dx`` at the
        states ``X + a K``, each read as ``X[i, _l] + a * K[i, _l]`` in
        the lane loop (a fixed-step stage: the expression a stage's state
        array is filled with, so the same bits, without the array's
        stores and loads).  Not with ``signal_rows``; left out if a block
        reads ``X`` other than by literal rows.

    Returns
    -------
    dict
        ``"_F_dx"``: ``(t, X, P, PU, DX)``, the state derivatives of the
        ``LANES`` lanes of ``X``; ``"_F_all"``: ``(t, X, P, PU, YO, DX)``,
        the same plus the diagram's outputs into ``YO``.  With
        ``signal_rows``: ``(T, X, P, PU, DX, G)`` and ``(T, X, P, PU, YO,
        DX, G)`` (``t`` for ``T`` when not ``lane_time``); ``"_F_rec"``
        with ``recorded_rows``, the arguments of ``_F_all``.  Plain
        functions, ready for :func:`.jitting.jitted`.

    Raises
    ------
    LaneUnsupported
        When a block's kernel cannot be specialised (the reason names it).
    """
    namespace: dict = {"LANES": LANES}
    count = itertools.count()      # fresh names, the same in every process
    lane = " * LANES + _l" if flat else ", _l"
    surface_rows = None
    if signal_rows is not None:
        from ..graph.switch_signals import surface_layout

        surface_rows = surface_layout(graph)
    dx_lines = _plan_lines(graph, dx_plan, slices, uniform, namespace, count,
                           lane=lane, surface_rows=surface_rows)
    all_lines = _plan_lines(graph, full_plan, slices, uniform, namespace,
                            count, dx_plan, lane=lane,
                            surface_rows=surface_rows)
    stores = [f"DX[{i}{lane}] = _dx{i}" for i in range(graph.nstates)]
    lane_time = signal_rows is not None and lane_time
    if lane_time:
        # the lane's own time first: everything that reads it is per lane
        dx_lines = ["t = T[_l]"] + dx_lines
        all_lines = ["t = T[_l]"] + all_lines
    if signal_rows is not None:
        stores += [f"G[{k}{lane}] = {_local_input(row)}"
                   for k, row in enumerate(signal_rows)]
    # the diagram's outputs, from the leaves' (lanes have no external
    # inputs, so Q is not read)
    outputs = [f"YO[{i}{lane}] = " + _signal_terms(
        graph.P[i], graph.Q[i], _leaf_outputs(graph), signal=_local_output)
        for i in range(graph.P.shape[0])]

    def function(name, args, body):
        shared, lanes = hoist(body, count)
        text = "\n".join([*(f"    {line}" for line in shared),
                          "    for _l in range(LANES):",
                          *(f"        {line}" for line in lanes or ["pass"])])
        return f"def {name}({args}):\n{text}\n"

    time = "T" if lane_time else "t"
    signals = ", G" if signal_rows is not None else ""
    all_args = f"{time}, X, P, PU, YO, DX{signals}"
    source = (function("_F_dx", f"{time}, X, P, PU, DX{signals}",
                       dx_lines + stores) + "\n"
              + function("_F_all", all_args, all_lines + outputs + stores))
    names = ["_F_dx", "_F_all"]
    if stage_states and signal_rows is not None:
        raise ValueError("stage_states is for fixed-step lanes, without "
                         "signal_rows")
    shifted = _stage_states(dx_lines, lane) if stage_states else None
    if shifted is not None:
        source += "\n" + function("_F_dxs", "t, X, K, a, P, PU, DX",
                                   shifted + stores)
        names.append("_F_dxs")
    if recorded_rows is not None:
        # the same statements, in the same order: the rows it writes have
        # the bits _F_all gives them
        rows = sorted({int(row) for row in recorded_rows})
        source += "\n" + function("_F_rec", all_args, all_lines + [
            outputs[row] for row in rows] + stores)
        names.append("_F_rec")
    exec(compile(source, f"<fused lanes of {graph.system.name}>", "exec"),
         namespace)
    out = {}
    for name in names:
        func = namespace[name]
        func.__module__ = __name__
        # marks a lane kernel for jitting (helpers get the lane math); the
        # text is there to read, the function has no source file
        func.__lane_source__ = source
        out[name] = func
    return out
