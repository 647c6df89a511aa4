"""Discontinuities in a user's block functions, declared as switches.

:func:`locate` reads the statements of a block function written the way
python-control users write them (a ``ct.nlsys`` function, an
:func:`~smtrack_blocks.equation_block`) and finds where it switches on a
signal: ``np.sign``, ``abs``/``np.abs``/``np.fabs``, ``min``/``max``,
``np.minimum``/``np.maximum``, ``np.clip``, ``math.copysign``,
``np.heaviside``, the comparisons ``<``, ``<=``, ``>``, ``>=`` (alone, in
``and``/``or``/``not``, in ``np.where``, in ``a if c else b`` and in an
``if`` statement whose branches assign names or return).  Each becomes a
call of :mod:`smtrack_blocks.locked` with the mode slot of its switch, and
its switching function is declared: an input element ``u[i]`` is a switch
on that input; any other expression is a *surface* of the block, computed
by a second kernel that writes it into an array.  An ``if`` on a signal is
computed as both branches blended by the indicator of its condition, so
that a sliding mode takes Filippov's combination of the two.

A signal is ``t``, ``x``, ``u`` and whatever is computed from them;
parameters and constants are not.  What switches on a signal but cannot be
locked (``np.floor``, ``round``, ``int``, ``%``, ``//``, ``==``, an index
computed from a signal, ``np.interp``, a discontinuity inside a loop, a
helper function that switches on its arguments, an ``if`` that does more
than assign or return) is listed in :attr:`Located.undeclared`: the engine
then integrates across it as a plain adaptive solver does, and says so.
"""

from __future__ import annotations

import ast
import builtins
import copy
import inspect
import math
import textwrap
import types
from dataclasses import dataclass, field

import numpy as np

from . import locked

__all__ = ["Located", "locate", "HELPERS", "MODE", "INPUT_MODE",
           "SURFACES", "PARAM", "surfaces_statements", "declare_switches",
           "continuous"]

# Placeholders in the located statements, replaced by reads of the block's
# packed parameters once the block's layout is known.
MODE = "_smtrack_mode"                 # MODE(k): surface k's mode slot
INPUT_MODE = "_smtrack_input_mode"     # INPUT_MODE(i): input i's mode slot
PARAM = "_smtrack_param"               # a parameter read (not a signal)
SURFACES = "_smtrack_surfaces"         # the surfaces kernel's output array

HELPERS = {f"_smt_{name}": getattr(locked, name) for name in locked.__all__}

from .switching import locked_sign as _LOCKED_SIGN  # noqa: E402

_NUM = ("num",)

_SIGN = {("np", "sign")}
_ABS = {("builtin", "abs"), ("np", "abs"), ("np", "absolute"),
        ("np", "fabs"), ("math", "fabs")}
_MIN = {("builtin", "min"), ("np", "minimum"), ("np", "fmin")}
_MAX = {("builtin", "max"), ("np", "maximum"), ("np", "fmax")}
_OPAQUE = {("builtin", "round"), ("builtin", "int"), ("math", "floor"),
           ("math", "ceil"), ("math", "trunc"), ("np", "floor"),
           ("np", "ceil"), ("np", "trunc"), ("np", "rint"), ("np", "round"),
           ("np", "around"), ("np", "fix"), ("np", "mod"), ("np", "fmod"),
           ("np", "remainder"), ("np", "interp"), ("np", "searchsorted"),
           ("np", "digitize"), ("math", "fmod"), ("np", "argmax"),
           ("np", "argmin"), ("builtin", "sorted"), ("np", "sort")}
_COMPARE = {ast.Gt: "greater", ast.GtE: "greater_equal", ast.Lt: "less",
            ast.LtE: "less_equal"}
_MARK = "_smtrack_surface_store"


@dataclass
class Located:
    """A function's statements with its switches locked.

    Attributes
    ----------
    body : list of ast.stmt
        The statements, each discontinuity a call of :mod:`.locked` whose
        mode reads ``MODE(k)`` (surface ``k``) or ``INPUT_MODE(i)`` (input
        ``i``); the helpers are named as in :data:`HELPERS`.
    surfaces : list of ast.stmt
        The same statements, with every surface written into
        ``SURFACES[k]`` where it is computed (the surfaces kernel's body,
        see :func:`surfaces_statements`).
    labels : list of str
        Surface ``k``'s expression, as written (``'u[0] - x[1] > 0.5'``).
    inputs : list of int
        Inputs switched on directly (``np.sign(u[i])``).
    undeclared : list of str
        Discontinuities on signals that are not located, with why.
    """

    body: list
    surfaces: list
    labels: list = field(default_factory=list)
    inputs: list = field(default_factory=list)
    undeclared: list = field(default_factory=list)


def _is_marked(stmt) -> bool:
    return getattr(stmt, _MARK, False)


def _dropping(statements, drop) -> list:
    """The statements without those ``drop`` is true of, at every depth."""
    out = []
    for stmt in statements:
        if drop(stmt):
            continue
        if isinstance(stmt, (ast.If, ast.For, ast.While)):
            stmt = copy.copy(stmt)
            stmt.body = _dropping(stmt.body, drop) or [ast.Pass()]
            stmt.orelse = _dropping(stmt.orelse, drop)
        out.append(stmt)
    return out


def _strip(statements) -> list:
    """The statements without the surface stores (the block's kernel)."""
    return _dropping(statements, _is_marked)


def surfaces_statements(located: Located) -> list:
    """The surfaces kernel's body: every surface set to 1.0 first (a
    branch not taken leaves a constant that never crosses zero), the
    function's statements with the stores, and no ``return``."""
    def drop_returns(statements):
        return _dropping(statements, lambda s: isinstance(s, ast.Return))

    first = [ast.parse(f"{SURFACES}[{k}] = 1.0").body[0]
             for k in range(len(located.labels))]
    return first + drop_returns(located.surfaces)


def _name(node) -> str | None:
    return node.id if isinstance(node, ast.Name) else None


def _literal_int(node) -> int | None:
    if isinstance(node, ast.Constant) and type(node.value) is int:
        return node.value
    return None


def _is_zero(node) -> bool:
    return isinstance(node, ast.Constant) and type(node.value) in (
        int, float) and node.value == 0


def _call(name: str, *args) -> ast.Call:
    return ast.Call(ast.Name(name, ast.Load()), list(args), [])


def _display(node):
    """``(elements, wrap)`` of a list/tuple display, bare or in
    ``np.array``/``np.asarray``; None otherwise."""
    if isinstance(node, (ast.List, ast.Tuple)) and not any(
            isinstance(e, ast.Starred) for e in node.elts):
        return node.elts, lambda elts: ast.List(elts, ast.Load())
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) \
            and node.func.attr in ("array", "asarray") and len(node.args) == 1 \
            and not node.keywords:
        inner = _display(node.args[0])
        if inner is not None:
            func = node.func
            return inner[0], lambda elts: ast.Call(
                func, [ast.List(elts, ast.Load())], [])
    return None


class _Items(tuple):
    """The info of a tuple display, with each element's (for unpacking)."""

    def __new__(cls, info, items):
        made = super().__new__(cls, info)
        made.items = items
        return made


def continuous(func):
    """Mark a helper function as continuous in its arguments.

    The translator of users' blocks lists a helper that compares or
    branches on a signal as a discontinuity it cannot locate; one that
    only guards a division (``a / b if b > 0 else 0.0``) is continuous
    where it is used and can say so::

        @continuous
        def ratio(a, b):
            return a / b if b > 0.0 else 0.0
    """
    func.__smtrack_continuous__ = True
    return func


class _Locator:
    """One pass over a function body (see :func:`locate`)."""

    def __init__(self, argnames, lengths: dict, scope: dict, where: str,
                 tainted: set | None = None, depth: int = 0):
        self.t, self.x, self.u, self.p = argnames
        self.scope, self.where, self.depth = scope, where, depth
        # name -> (tainted, kind); kind _NUM, ("arr", n) or None (unknown)
        self.env: dict = {}
        for name in (self.x, self.u):
            if name in lengths:
                self.env[name] = (True, ("arr", lengths[name]))
        if self.t:
            self.env[self.t] = (True, _NUM)
        if self.p:
            self.env[self.p] = (False, None)
        for name in tainted or ():
            self.env[name] = (True, None)
        self.indicators: set[str] = set()
        self.pending: list = []
        self.labels: list[str] = []
        self.inputs: list[int] = []
        self.undeclared: list[str] = []
        self.count = 0
        self.defined: set[str] = set(self.env)
        self.stored: set[str] = set()
        self.made: set[int] = set()        # ids of indicator expressions
        # assignments so far, per name: a surface is one switch only while
        # the names it reads are not assigned again
        self.version: dict[str, int] = {}
        self.surface_slots: dict = {}

    # -- names and kinds ------------------------------------------------

    def resolve(self, func):
        """What a call's function is: ``('np', attr)``, ``('math', attr)``,
        ``('builtin', name)``, ``('locked', name)``, ``('param', None)``,
        ``('function', f)`` (a plain Python function), or None."""
        if isinstance(func, ast.Attribute) and isinstance(func.value,
                                                          ast.Name):
            if func.value.id in self.env:
                return None
            module = self.scope.get(func.value.id)
            if module is np:
                return ("np", func.attr)
            if module is math:
                return ("math", func.attr)
            value = getattr(module, func.attr, None) if isinstance(
                module, types.ModuleType) else None
            if isinstance(value, types.FunctionType):
                return ("function", value)
            return None
        if isinstance(func, ast.Name):
            if func.id in (PARAM, MODE, INPUT_MODE):
                return ("param", None)
            if func.id in HELPERS:
                return ("locked", func.id)
            if self.scope.get(func.id) is _LOCKED_SIGN:
                return ("locked", func.id)  # a contract kernel's own switch
            if func.id in self.env:
                return None
            value = self.scope.get(func.id, getattr(builtins, func.id, None))
            if value is getattr(builtins, func.id, None) and value is not None:
                return ("builtin", func.id)
            if value is not None and getattr(np, func.id, None) is value:
                return ("np", func.id)      # from numpy import sign
            if value is not None and getattr(math, func.id, None) is value:
                return ("math", func.id)
            if isinstance(value, types.FunctionType):
                return ("function", value)
        return None

    def info(self, node) -> tuple[bool, tuple | None]:
        """Whether ``node`` depends on a signal, and its kind."""
        if isinstance(node, ast.Constant):
            number = type(node.value) in (int, float, bool)
            return False, _NUM if number else None
        if isinstance(node, ast.Name):
            if node.id in self.env:
                return self.env[node.id]
            value = self.scope.get(node.id)
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                return False, _NUM
            if isinstance(value, np.ndarray) and value.ndim == 1:
                return False, ("arr", int(value.shape[0]))
            return False, None
        if isinstance(node, ast.Subscript):
            if self.p and _name(node.value) == self.p and \
                    _literal_int(node.slice) is not None:
                return False, _NUM          # a packed parameter
            tainted, kind = self.info(node.value)
            index_tainted = self.info(node.slice)[0] if not isinstance(
                node.slice, ast.Slice) else any(
                self.info(b)[0] for b in (node.slice.lower, node.slice.upper,
                                          node.slice.step) if b is not None)
            if isinstance(node.slice, ast.Slice) and kind and kind[0] == "arr":
                lo = 0 if node.slice.lower is None else _literal_int(
                    node.slice.lower)
                hi = kind[1] if node.slice.upper is None else _literal_int(
                    node.slice.upper)
                if node.slice.step is None and lo is not None and \
                        hi is not None and 0 <= lo:
                    return tainted, ("arr", max(min(hi, kind[1]) - lo, 0))
                return tainted or index_tainted, None
            if kind and kind[0] == "arr" and (
                    _literal_int(node.slice) is not None
                    or self.info(node.slice) == (False, _NUM)):
                return tainted, _NUM
            return tainted or index_tainted, None
        if isinstance(node, ast.BinOp):
            (ta, ka), (tb, kb) = self.info(node.left), self.info(node.right)
            if isinstance(node.op, ast.MatMult):
                return ta or tb, None
            return ta or tb, self._broadcast(ka, kb)
        if isinstance(node, ast.UnaryOp):
            tainted, kind = self.info(node.operand)
            return tainted, _NUM if isinstance(node.op, ast.Not) else kind
        if isinstance(node, (ast.Compare, ast.BoolOp)):
            parts = [node.left, *node.comparators] if isinstance(
                node, ast.Compare) else node.values
            infos = [self.info(n) for n in parts]
            kind = _NUM if all(k == _NUM for _, k in infos) else None
            return any(t for t, _ in infos), kind
        if isinstance(node, ast.IfExp):
            infos = [self.info(n) for n in (node.test, node.body, node.orelse)]
            kind = infos[1][1] if infos[1][1] == infos[2][1] else None
            return any(t for t, _ in infos), kind
        if isinstance(node, (ast.List, ast.Tuple)):
            tainted = any(self.info(e)[0] for e in node.elts)
            ok = all(self.info(e)[1] == _NUM for e in node.elts)
            return tainted, ("arr", len(node.elts)) if ok else None
        if isinstance(node, ast.Call):
            args = [self.info(a) for a in node.args] + [
                self.info(k.value) for k in node.keywords]
            tainted = any(t for t, _ in args)
            what = self.resolve(node.func)
            if what is None:
                return tainted or self.info(node.func)[0], None
            family, name = what
            if family == "param":
                return False, _NUM if node.func.id != PARAM else None
            if family == "locked":
                kinds = [k for _, k in args]
                return tainted, _NUM if all(k == _NUM for k in kinds) else \
                    None
            if family == "math":
                return tainted, _NUM if all(k == _NUM for _, k in args) \
                    else None
            if family == "np":
                if name in ("array", "asarray") and node.args:
                    return tainted, self.info(node.args[0])[1]
                if name in ("zeros", "ones", "empty") and node.args:
                    n = _literal_int(node.args[0])
                    return False, ("arr", n) if n is not None else None
                kind = args[0][1] if args else None
                for _, k in args[1:]:
                    kind = self._broadcast(kind, k)
                return tainted, kind
            if family == "builtin" and name in ("abs", "min", "max",
                                                "float") and args:
                kind = _NUM if all(k == _NUM for _, k in args) else None
                return tainted, kind
            return tainted, None
        if isinstance(node, ast.Attribute):
            return self.info(node.value)[0], None
        tainted = any(self.info(n)[0] for n in ast.iter_child_nodes(node)
                      if isinstance(n, ast.expr))
        return tainted, None

    @staticmethod
    def _broadcast(ka, kb):
        if ka == _NUM:
            return kb
        if kb == _NUM:
            return ka
        if ka is not None and ka == kb:
            return ka
        return None

    # -- declaring switches ----------------------------------------------

    def fresh(self, stem: str) -> str:
        self.count += 1
        return f"_smt_{stem}{self.count}"

    def hoist(self, node):
        """``node`` itself if it is a name, a literal or an indexed name;
        else a fresh local assigned it before the current statement."""
        if isinstance(node, (ast.Name, ast.Constant)) or (
                isinstance(node, ast.Subscript)
                and isinstance(node.value, ast.Name)
                and _literal_int(node.slice) is not None) or (
                isinstance(node, ast.UnaryOp) and isinstance(
                    node.op, ast.USub) and isinstance(node.operand,
                                                      ast.Constant)):
            return node
        name = self.fresh("v")
        self.pending.append(ast.Assign([ast.Name(name, ast.Store())], node))
        self.env[name] = self.info(node)
        self.defined.add(name)
        return ast.Name(name, ast.Load())

    def input_index(self, node) -> tuple[int, float] | None:
        """``(i, +1)`` for ``u[i]``, ``(i, -1)`` for ``-u[i]``, when ``u``
        is the input argument and the body never assigns it."""
        sign = 1.0
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            node, sign = node.operand, -1.0
        if isinstance(node, ast.Subscript) and _name(node.value) == self.u \
                and self.u not in self.stored:
            i = _literal_int(node.slice)
            if i is not None:
                return i, sign
        return None

    def mode(self, surface, label: str):
        """The mode read of a switch on ``surface`` (an expression already
        hoisted): an input's switch for ``u[i]`` (negated for ``-u[i]``),
        else a new surface of the block, stored where it is computed."""
        found = self.input_index(surface)
        if found is not None:
            i, sign = found
            if i not in self.inputs:
                self.inputs.append(i)
            read = _call(INPUT_MODE, ast.Constant(i))
            return read if sign > 0 else ast.UnaryOp(ast.USub(), read)
        key = (ast.dump(surface), tuple(sorted(
            (n.id, self.version.get(n.id, 0)) for n in ast.walk(surface)
            if isinstance(n, ast.Name))))
        k = self.surface_slots.get(key)
        if k is None:
            k = self.surface_slots[key] = len(self.labels)
            self.labels.append(label)
        store = ast.Assign([ast.Subscript(ast.Name(SURFACES, ast.Load()),
                                          ast.Constant(k), ast.Store())],
                           copy.deepcopy(surface))
        setattr(store, _MARK, True)
        self.pending.append(store)
        return _call(MODE, ast.Constant(k))

    def difference(self, a, b):
        if _is_zero(b):
            return a
        if _is_zero(a):
            return ast.UnaryOp(ast.USub(), b)
        return self.hoist(ast.BinOp(copy.deepcopy(a), ast.Sub(),
                                    copy.deepcopy(b)))

    def refuse(self, node, why: str):
        self.undeclared.append(f"{ast.unparse(node)}: {why}")
        return node

    def elements(self, node, kind):
        """Expressions of the elements of a number (one) or of an array of
        known length (each ``a[i]`` of the hoisted array)."""
        if kind == _NUM:
            return [self.hoist(node)]
        shown = _display(node)
        if shown is not None:
            return [self.hoist(e) for e in shown[0]]
        if isinstance(node, ast.Subscript) and isinstance(node.value,
                                                          ast.Name) \
                and isinstance(node.slice, ast.Slice) \
                and node.slice.step is None:
            lo = 0 if node.slice.lower is None else _literal_int(
                node.slice.lower)
            if lo is not None:          # a[lo:hi] -> a[lo], a[lo + 1], ...
                return [ast.Subscript(ast.Name(node.value.id, ast.Load()),
                                      ast.Constant(lo + i), ast.Load())
                        for i in range(kind[1])]
        base = self.hoist(node)
        return [ast.Subscript(copy.deepcopy(base), ast.Constant(i), ast.Load())
                for i in range(kind[1])]

    def elementwise(self, original, operands, build):
        """``build(elements)`` per element of the operands (numbers, or
        arrays of one known length broadcast with numbers); None if a kind
        is not known."""
        kinds = [self.info(o)[1] for o in operands]
        if any(k is None for k in kinds):
            return None
        sizes = {k[1] for k in kinds if k[0] == "arr"}
        if len(sizes) > 1:
            return None
        if not sizes:
            elements = [self.elements(o, _NUM) for o in operands]
            return build([e[0] for e in elements], "")
        n = sizes.pop()
        per = [self.elements(o, k) * (n if k == _NUM else 1)
               for o, k in zip(operands, kinds)]
        items = [build([p[i] for p in per], f"[{i}]") for i in range(n)]
        return ast.Call(ast.Attribute(ast.Name("np", ast.Load()), "array",
                                      ast.Load()),
                        [ast.List(items, ast.Load())], [])

    def site(self, node, family_name: str, args):
        """A located call of ``locked.<family_name>`` on ``args``, or the
        node unchanged (and listed) where its kinds are not known."""
        text = ast.unparse(node)

        def build(elements, suffix):
            label = text + suffix
            if family_name in ("sign", "absolute"):
                (v,) = elements
                return _call(f"_smt_{family_name}", v, self.mode(v, label))
            if family_name in ("minimum", "maximum"):
                a, b = elements
                return _call(f"_smt_{family_name}", a, b, self.mode(
                    self.difference(a, b), label))
            if family_name == "clip":
                v, lo, hi = elements
                m_lo = self.mode(self.difference(v, lo), label + " at the low "
                                                         "bound")
                m_hi = self.mode(self.difference(v, hi), label + " at the "
                                                         "high bound")
                return _call("_smt_clip", v, lo, hi, m_lo, m_hi)
            if family_name == "copysign":
                a, v = elements
                return _call("_smt_copysign", a, v, self.mode(v, label))
            if family_name == "heaviside":
                v, h0 = elements
                return _call("_smt_heaviside", v, h0, self.mode(v, label))
            raise AssertionError(family_name)

        made = self.elementwise(node, args, build)
        if made is None:
            return self.refuse(node, "its arguments are not known to be "
                                     "numbers or arrays of one known length")
        return made

    def indicator(self, test):
        """1.0/0.0 of a condition, its comparisons on signals located
        (already transformed operands); None (and listed) if it cannot
        be."""
        made = self._indicator(test)
        if made is not None:
            self.made.add(id(made))
        return made

    def _indicator(self, test):
        if id(test) in self.made:
            return test
        tainted, _ = self.info(test)
        if not tainted:
            return _call("_smt_truth", test)
        if isinstance(test, ast.Name) and test.id in self.indicators:
            return test
        if isinstance(test, ast.UnaryOp) and isinstance(test.op, ast.Not):
            inner = self.indicator(test.operand)
            return None if inner is None else ast.BinOp(
                ast.Constant(1.0), ast.Sub(), inner)
        if isinstance(test, ast.BoolOp):
            parts = [self.indicator(v) for v in test.values]
            if any(p is None for p in parts):
                return None
            if isinstance(test.op, ast.And):
                out = parts[0]
                for p in parts[1:]:
                    out = ast.BinOp(out, ast.Mult(), p)
                return out
            out = ast.BinOp(ast.Constant(1.0), ast.Sub(), parts[0])
            for p in parts[1:]:
                out = ast.BinOp(out, ast.Mult(), ast.BinOp(
                    ast.Constant(1.0), ast.Sub(), p))
            return ast.BinOp(ast.Constant(1.0), ast.Sub(), out)
        if isinstance(test, ast.Compare):
            operands = [test.left, *test.comparators]
            if any(type(op) not in _COMPARE for op in test.ops):
                self.refuse(test, "compares signals for (in)equality, an "
                                  "event of no duration the engine cannot "
                                  "lock")
                return None
            if any(self.info(o)[1] != _NUM for o in operands):
                self.refuse(test, "compares values not known to be numbers")
                return None
            texts = [ast.unparse(o) for o in operands]
            operands = [self.hoist(o) for o in operands]
            out = None
            for j, op in enumerate(test.ops):
                a, b = operands[j], operands[j + 1]
                label = ast.unparse(ast.Compare(
                    ast.Name(texts[j], ast.Load()), [op],
                    [ast.Name(texts[j + 1], ast.Load())]))
                h = _call(f"_smt_{_COMPARE[type(op)]}", a, b,
                          self.mode(self.difference(a, b), label))
                out = h if out is None else ast.BinOp(out, ast.Mult(), h)
            return out
        self.refuse(test, "tests a signal's truth, which the engine cannot "
                          "lock (compare it with <, <=, > or >=)")
        return None

    # -- expressions -----------------------------------------------------

    def expr(self, node):
        """``node`` with its discontinuities located (bottom up)."""
        return _Sites(self).visit(node)

    def helper_switches(self, func, node) -> bool:
        """Whether a plain Python function called with signals switches on
        them inside (its source read and located in the same way)."""
        if self.depth >= 3 or getattr(func, "__smtrack_continuous__", False):
            return False
        try:
            tree = ast.parse(textwrap.dedent(inspect.getsource(func)))
        except (OSError, TypeError, SyntaxError):
            return False
        fdef = next((n for n in ast.walk(tree) if isinstance(
            n, (ast.FunctionDef, ast.Lambda))), None)
        if fdef is None:
            return False
        params = [a.arg for a in fdef.args.args]
        tainted = {name for name, arg in zip(params, node.args)
                   if self.info(arg)[0]}
        tainted |= {k.arg for k in node.keywords if k.arg and
                    self.info(k.value)[0]}
        if not tainted:
            return False
        from .compiled.direct_kernels import closure_values

        scope = dict(func.__globals__)
        scope.update(closure_values(func))
        inner = _Locator((None, None, None, None), {}, scope,
                         func.__qualname__, tainted, self.depth + 1)
        body = fdef.body if isinstance(fdef, ast.FunctionDef) else \
            [ast.Return(fdef.body)]
        inner.statements(copy.deepcopy(body))
        return bool(inner.labels or inner.inputs or inner.undeclared)

    # -- statements ------------------------------------------------------

    def flush(self, out: list) -> None:
        out.extend(self.pending)
        self.pending = []

    def assign_env(self, target, value_info, indicator: bool) -> None:
        if isinstance(target, ast.Name):
            self.version[target.id] = self.version.get(target.id, 0) + 1
            self.env[target.id] = value_info
            self.defined.add(target.id)
            (self.indicators.add if indicator else
             self.indicators.discard)(target.id)
        elif isinstance(target, (ast.Tuple, ast.List)):
            items = getattr(value_info, "items", None)
            for j, elt in enumerate(target.elts):
                info = items[j] if items is not None and j < len(items) \
                    else (value_info[0], None)
                self.assign_env(elt, info, False)
        elif isinstance(target, ast.Subscript):
            base = _name(target.value)
            if base is not None and base in self.env:
                tainted, kind = self.env[base]
                self.env[base] = (tainted or value_info[0], kind)

    def statements(self, statements) -> list:
        out: list = []
        statements = list(statements)
        while statements:
            stmt = statements.pop(0)
            if isinstance(stmt, ast.If) and self.info(stmt.test)[0]:
                rest = statements
                made, consumed = self.blend_if(stmt, rest)
                out.extend(made)
                if consumed:
                    statements = []
                continue
            out.extend(self.statement(stmt))
        return out

    def statement(self, stmt) -> list:
        out: list = []
        if isinstance(stmt, ast.Assign):
            is_indicator = isinstance(stmt.value, (ast.Compare, ast.BoolOp)) \
                or (isinstance(stmt.value, ast.UnaryOp)
                    and isinstance(stmt.value.op, ast.Not))
            is_indicator = is_indicator and self.info(stmt.value)[0]
            value = self.expr(stmt.value)
            self.flush(out)
            stmt.value = value
            info = self.info(value)
            if isinstance(value, (ast.Tuple, ast.List)):
                info = _Items(info, [self.info(e) for e in value.elts])
            for target in stmt.targets:
                self.assign_env(target, info, is_indicator)
            out.append(stmt)
        elif isinstance(stmt, (ast.AugAssign, ast.AnnAssign)):
            if stmt.value is not None:
                stmt.value = self.expr(stmt.value)
            self.flush(out)
            if stmt.value is not None:
                tainted, kind = self.info(stmt.value)
                if isinstance(stmt, ast.AugAssign):
                    before = self.info(stmt.target)
                    tainted = tainted or before[0]
                    kind = self._broadcast(before[1], kind)
                self.assign_env(stmt.target, (tainted, kind), False)
            out.append(stmt)
        elif isinstance(stmt, (ast.Return, ast.Expr)):
            if stmt.value is not None:
                stmt.value = self.expr(stmt.value)
            self.flush(out)
            out.append(stmt)
        elif isinstance(stmt, ast.If) and self._constant(stmt.test) is not None:
            # a test on structure (a closure constant): the branch taken
            taken = stmt.body if self._constant(stmt.test) else stmt.orelse
            out.extend(self.statements(taken))
        elif isinstance(stmt, ast.If):       # a test on no signal
            stmt.test = self.expr(stmt.test)
            self.flush(out)
            before = dict(self.env)
            stmt.body = self.statements(stmt.body) or [ast.Pass()]
            after_body = self.env
            self.env = dict(before)
            stmt.orelse = self.statements(stmt.orelse)
            self.env = self._merge(before, after_body, self.env)
            out.append(stmt)
        elif isinstance(stmt, ast.For) and self._unrollable(stmt) and \
                self._switches_inside(stmt):
            # for i in range(<literals>): one copy of the body per value, so
            # that each switch inside has a slot of its own
            values = range(*[self._int(a) for a in stmt.iter.args])
            name = stmt.target.id
            for value in values:
                copies = [_Substitute(name, value).visit(
                    copy.deepcopy(s)) for s in stmt.body]
                out.extend(self.statements(copies))
            if len(values):             # the loop variable after the loop
                last = ast.Assign([ast.Name(name, ast.Store())],
                                  ast.Constant(values[-1]))
                self.assign_env(last.targets[0], (False, _NUM), False)
                out.append(last)
        elif isinstance(stmt, (ast.For, ast.While)):
            self.opaque_block(stmt, "inside a loop")
            out.append(stmt)
        else:
            self.opaque_block(stmt, f"inside a {type(stmt).__name__} "
                                    f"statement")
            out.append(stmt)
        return out

    def _constant(self, test):
        """The truth of a test that reads only numbers of the scope (a
        closure's structure constants), or None."""
        names = {n.id for n in ast.walk(test) if isinstance(n, ast.Name)}
        if not names or names & set(self.env) or any(
                isinstance(n, (ast.Call, ast.Attribute, ast.Subscript))
                for n in ast.walk(test)):
            return None
        values = {}
        for name in names:
            value = self.scope.get(name)
            if not isinstance(value, (int, float)):
                return None
            values[name] = value
        try:
            return bool(eval(compile(ast.Expression(test), "<test>", "eval"),
                             {"__builtins__": {}}, values))
        except Exception:        # noqa: BLE001 - not a constant after all
            return None

    def _int(self, node) -> int | None:
        value = _literal_int(node)
        if value is None and isinstance(node, ast.Name) and \
                node.id not in self.env:
            found = self.scope.get(node.id)
            if type(found) is int:
                value = found
        return value

    def _unrollable(self, stmt: ast.For) -> bool:
        it = stmt.iter
        if stmt.orelse or not isinstance(stmt.target, ast.Name) or not (
                isinstance(it, ast.Call) and isinstance(it.func, ast.Name)
                and it.func.id == "range" and self.resolve(it.func) == (
                    "builtin", "range") and 1 <= len(it.args) <= 3
                and not it.keywords):
            return False
        if any(self._int(a) is None for a in it.args):
            return False
        if len(range(*[self._int(a) for a in it.args])) > 64:
            return False
        return not any(isinstance(n, (ast.Break, ast.Continue, ast.Return,
                                      ast.FunctionDef, ast.Lambda))
                       or (isinstance(n, ast.Name) and n.id == stmt.target.id
                           and not isinstance(n.ctx, ast.Load))
                       for s in stmt.body for n in ast.walk(s))

    def _switches_inside(self, stmt) -> bool:
        """Whether a loop's body switches on a signal (it is unrolled only
        then: other loops stay as written)."""
        probe = _Locator((self.t, self.x, self.u, self.p), {}, self.scope,
                         self.where, depth=self.depth + 1)
        probe.env, probe.stored = dict(self.env), self.stored
        probe.indicators = set(self.indicators)
        probe.env[stmt.target.id] = (False, _NUM)
        probe.statements(copy.deepcopy(stmt.body))
        return bool(probe.labels or probe.inputs or probe.undeclared)

    @staticmethod
    def _merge(before, a, b):
        merged = dict(before)
        for name in set(a) | set(b):
            ia, ib = a.get(name, before.get(name)), b.get(name, before.get(
                name))
            ia = ia or ib
            ib = ib or ia
            merged[name] = (ia[0] or ib[0], ia[1] if ia[1] == ib[1] else None)
        return merged

    def opaque_block(self, stmt, where: str) -> None:
        """List what a statement the locator leaves alone switches on; its
        assignments then depend on signals if anything in it does."""
        probe = _Locator((self.t, self.x, self.u, self.p), {}, self.scope,
                         self.where, depth=self.depth + 1)
        probe.env = dict(self.env)
        probe.indicators = set(self.indicators)
        probe.stored = self.stored
        body = copy.deepcopy(getattr(stmt, "body", []) + getattr(
            stmt, "orelse", []))
        if isinstance(stmt, ast.For) and (probe.info(stmt.iter)[0]):
            self.undeclared.append(f"for {ast.unparse(stmt.target)} in "
                                   f"{ast.unparse(stmt.iter)}: loops over a "
                                   f"signal")
        if isinstance(stmt, ast.For):
            probe.env[_name(stmt.target) or "_"] = (False, _NUM)
        probe.statements(body)
        found = len(probe.labels) + len(probe.inputs)
        if found:
            self.undeclared.append(
                f"{found} discontinuit{'ies' if found > 1 else 'y'} "
                f"({', '.join(probe.labels + [f'u[{i}]' for i in probe.inputs])}) "
                f"{where}: not located")
        self.undeclared.extend(probe.undeclared)
        tainted = any(probe.info(n)[0] for n in ast.walk(stmt)
                      if isinstance(n, ast.Name)) or isinstance(
            stmt, ast.While)
        for n in ast.walk(stmt):
            if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store):
                self.version[n.id] = self.version.get(n.id, 0) + 1
                was = self.env.get(n.id, (False, None))
                self.env[n.id] = (was[0] or tainted, was[1])
                self.defined.add(n.id)

    def blend_if(self, stmt: ast.If, rest: list) -> tuple[list, bool]:
        """An ``if`` on a signal as both branches blended; ``(statements,
        consumed)`` with ``consumed`` True when the statements after it
        became its else branch (``if c: return a`` then ``return b``)."""
        original = copy.deepcopy(stmt)
        out: list = []
        body, orelse = stmt.body, stmt.orelse
        consumed = False
        if body and isinstance(body[-1], ast.Return) and not orelse \
                and rest and isinstance(rest[-1], ast.Return):
            orelse, consumed = rest, True
        shape_ok = self._blendable(body) and self._blendable(orelse) and \
            self._returns(body) == self._returns(orelse)
        before = (len(self.labels), list(self.inputs), list(self.pending))
        h = self.indicator(self.expr(stmt.test)) if shape_ok else None
        if h is None:
            # nothing of the test is declared: its slots would be unused
            del self.labels[before[0]:]
            self.surface_slots = {key: k for key, k in
                                  self.surface_slots.items() if k < before[0]}
            self.inputs[:], self.pending = before[1], before[2]
            if not shape_ok:
                self.undeclared.append(
                    f"if {ast.unparse(original.test)}: its branches do more "
                    f"than assign names or return, so they are not blended")
            self.opaque_block(original, "in an if that is not blended")
            return [original], False
        hname = self.fresh("h")
        self.pending.append(ast.Assign([ast.Name(hname, ast.Store())], h))
        self.env[hname] = (True, _NUM)
        self.flush(out)
        before_env, before_defined = dict(self.env), set(self.defined)
        results = []
        for branch in (body, orelse):
            self.env, self.defined = dict(before_env), set(before_defined)
            made = self.statements(copy.deepcopy(branch))
            renamed, mapping, value = self._rename(made)
            out.extend(renamed)
            results.append((mapping, value, self.env))
        (then_map, then_value, then_env), (else_map, else_value, else_env) = \
            results
        self.env = self._merge(before_env, then_env, else_env)
        self.defined = before_defined
        hload = ast.Name(hname, ast.Load())
        for name in sorted(set(then_map) | set(else_map)):
            if name not in before_defined and (name not in then_map
                                               or name not in else_map):
                a = b = then_map.get(name) or else_map[name]
            else:
                a, b = then_map.get(name, name), else_map.get(name, name)
            out.append(ast.Assign([ast.Name(name, ast.Store())], _call(
                "_smt_blend", hload, ast.Name(a, ast.Load()),
                ast.Name(b, ast.Load()))))
            self.defined.add(name)
            self.version[name] = self.version.get(name, 0) + 1
        if then_value is not None:
            out.append(ast.Return(self._blend_values(hload, then_value,
                                                     else_value)))
        return out, consumed

    @staticmethod
    def _returns(branch) -> bool:
        return bool(branch) and isinstance(branch[-1], ast.Return)

    def _blendable(self, branch) -> bool:
        for i, stmt in enumerate(branch):
            if isinstance(stmt, ast.Pass):
                continue
            if isinstance(stmt, ast.Return) and i == len(branch) - 1 and \
                    stmt.value is not None:
                continue
            if isinstance(stmt, ast.Assign) and len(stmt.targets) == 1 and \
                    isinstance(stmt.targets[0], ast.Name):
                continue
            if isinstance(stmt, ast.AugAssign) and isinstance(stmt.target,
                                                              ast.Name):
                continue
            if isinstance(stmt, ast.If) and self._blendable(stmt.body) and \
                    self._blendable(stmt.orelse) and not self._returns(
                    stmt.body) and not self._returns(stmt.orelse):
                continue
            return False
        return True

    def _rename(self, statements):
        """A branch's statements with every name it assigns renamed (so
        that both branches can run), the names' last versions, and the
        expression it returns (or None)."""
        mapping: dict[str, str] = {}
        out, value = [], None

        def loads(node):
            class _R(ast.NodeTransformer):
                def visit_Name(self, n):
                    if isinstance(n.ctx, ast.Load) and n.id in mapping:
                        return ast.copy_location(
                            ast.Name(mapping[n.id], ast.Load()), n)
                    return n
            return _R().visit(node)

        for stmt in statements:
            if isinstance(stmt, ast.Return):
                value = loads(stmt.value)
                continue
            if isinstance(stmt, ast.AugAssign):
                stmt = ast.Assign([ast.Name(stmt.target.id, ast.Store())],
                                  ast.BinOp(ast.Name(stmt.target.id,
                                                     ast.Load()),
                                            stmt.op, stmt.value))
            marked = _is_marked(stmt)
            stmt = loads(stmt)
            target = stmt.targets[0] if isinstance(stmt, ast.Assign) else None
            if isinstance(target, ast.Name) and not target.id.startswith(
                    "_smt_"):
                fresh = self.fresh("b")
                mapping[target.id] = fresh
                self.env[fresh] = self.env.get(target.id, (True, None))
                stmt.targets = [ast.Name(fresh, ast.Store())]
            if marked:
                setattr(stmt, _MARK, True)
            out.append(stmt)
        return out, mapping, value

    def _blend_values(self, h, a, b):
        shown_a, shown_b = _display(a), _display(b)
        if shown_a is not None and shown_b is not None and \
                len(shown_a[0]) == len(shown_b[0]):
            return shown_a[1]([_call("_smt_blend", copy.deepcopy(h), x, y)
                               for x, y in zip(shown_a[0], shown_b[0])])
        return _call("_smt_blend", h, a, b)


class _Substitute(ast.NodeTransformer):
    """Reads of a loop variable -> its value."""

    def __init__(self, name: str, value: int):
        self.name, self.value = name, value

    def visit_Name(self, node):
        if node.id == self.name and isinstance(node.ctx, ast.Load):
            return ast.copy_location(ast.Constant(self.value), node)
        return node


class _Sites(ast.NodeTransformer):
    """The expression pass of :class:`_Locator`: children first."""

    def __init__(self, locator: _Locator):
        self.loc = locator

    def visit_Call(self, node):
        original = copy.deepcopy(node)
        self.generic_visit(node)
        loc = self.loc
        tainted = any(loc.info(a)[0] for a in node.args) or any(
            loc.info(k.value)[0] for k in node.keywords)
        what = loc.resolve(node.func)
        if not tainted or what is None or node.keywords and what[0] != \
                "function":
            return node
        args = node.args
        if what in _SIGN and len(args) == 1:
            return loc.site(original, "sign", args)
        if what in _ABS and len(args) == 1:
            return loc.site(original, "absolute", args)
        if (what in _MIN or what in _MAX) and len(args) >= 2:
            family = "minimum" if what in _MIN else "maximum"
            if what[0] == "np" and len(args) != 2:
                return node
            out = args[0]
            for b in args[1:]:
                out = loc.site(original, family, [out, b])
            return out
        if (what in _MIN or what in _MAX) and len(args) == 1:
            return loc.refuse(original, "takes the min or max of a sequence "
                                        "(write min(a, b))")
        if what == ("np", "clip") and len(args) == 3:
            return loc.site(original, "clip", args)
        if what == ("math", "copysign") and len(args) == 2 and \
                loc.info(args[1])[0]:
            return loc.site(original, "copysign", args)
        if what == ("np", "heaviside") and len(args) == 2:
            return loc.site(original, "heaviside", args)
        if what == ("np", "where") and len(args) == 3:
            h = loc.indicator(args[0])
            if h is None or loc.info(args[0])[1] != _NUM:
                return node if h is None else loc.refuse(
                    original, "np.where on arrays is not located")
            return _call("_smt_blend", h, args[1], args[2])
        if what in _OPAQUE:
            return loc.refuse(original, "a discontinuity the engine cannot "
                                        "lock")
        if what[0] == "function" and loc.helper_switches(what[1], node):
            return loc.refuse(original, f"calls {what[1].__qualname__}(), "
                                        f"which switches on its arguments "
                                        f"inside")
        return node

    def visit_Compare(self, node):
        self.generic_visit(node)
        if not self.loc.info(node)[0]:
            return node
        return self.loc.indicator(node) or node

    def visit_BoolOp(self, node):
        self.generic_visit(node)
        if not self.loc.info(node)[0]:
            return node
        return self.loc.indicator(node) or node

    def visit_UnaryOp(self, node):
        self.generic_visit(node)
        if isinstance(node.op, ast.Not) and self.loc.info(node)[0]:
            return self.loc.indicator(node) or node
        return node

    def visit_IfExp(self, node):
        self.generic_visit(node)
        if not self.loc.info(node.test)[0]:
            return node
        h = self.loc.indicator(node.test)
        if h is None:
            return node
        return _call("_smt_blend", h, node.body, node.orelse)

    def visit_BinOp(self, node):
        self.generic_visit(node)
        if isinstance(node.op, (ast.Mod, ast.FloorDiv)) and \
                self.loc.info(node)[0]:
            return self.loc.refuse(node, "a discontinuity the engine cannot "
                                         "lock")
        return node

    def visit_Subscript(self, node):
        self.generic_visit(node)
        index = node.slice
        if not isinstance(index, ast.Slice) and self.loc.info(index)[0]:
            return self.loc.refuse(node, "indexes by a signal, which jumps "
                                         "where the index changes")
        return node

    def visit_Lambda(self, node):
        return node


def locate(body, argnames, lengths: dict, scope: dict, where: str
           ) -> Located:
    """Find and lock the discontinuities of a block function's body.

    Parameters
    ----------
    body : list of ast.stmt
        The function's statements (parameters read through ``PARAM(...)``
        calls or from the ``p`` argument; not modified).
    argnames : tuple of str
        The body's names of ``(t, x, u, p)``.
    lengths : dict
        Length of the argument arrays by name (``x``, ``u``).
    scope : dict
        The function's globals and closure values.
    where : str
        The block and function, for messages.

    Returns
    -------
    Located
    """
    locator = _Locator(argnames, lengths, scope, where)
    for stmt in body:
        for n in ast.walk(stmt):
            if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store):
                locator.stored.add(n.id)
    done = locator.statements(copy.deepcopy(body))
    for stmt in done:
        ast.fix_missing_locations(stmt)
    undeclared = list(dict.fromkeys(locator.undeclared))
    return Located(_strip(done), done, locator.labels, locator.inputs,
                   undeclared)


def declare_switches(definition):
    """A block definition with the switches of its own kernels located.

    For blocks written to the contract (``update(t, x, u, p, dx)``,
    ``output(t, x, u, p, y)``) whose kernels clip, take a min or max, or
    branch on a signal (the actuator saturation, the speed limit): the
    same translation as for a user's function.  Switches the kernels
    already declare (``locked_sign`` on an input in ``switches``) keep
    their slots; the new ones come after them.

    Parameters
    ----------
    definition : BlockDefinition

    Returns
    -------
    BlockDefinition
    """
    import dataclasses

    from .compiled.direct_kernels import closure_values, statements_kernel

    roles = {role: getattr(definition, role) for role in ("update", "output")
             if getattr(definition, role) is not None}
    found, names = {}, {}
    for role, func in roles.items():
        node = ast.parse(textwrap.dedent(inspect.getsource(func))).body[0]
        args = [a.arg for a in node.args.args]
        scope = dict(func.__globals__)
        scope.update(closure_values(func))
        body = node.body[1:] if isinstance(node.body[0], ast.Expr) and \
            isinstance(node.body[0].value, ast.Constant) else node.body
        found[role] = locate(body, tuple(args[:4]),
                             {args[1]: len(definition.states),
                              args[2]: len(definition.inputs)}, scope,
                             f"{definition.kind}.{role}")
        names[role] = args
    switched = list(definition.switches)
    for role in roles:
        switched += [i for i in found[role].inputs if i not in switched]
    first = definition.mode_offset
    base = first + len(switched) + len(definition.surface_labels)
    kernels, surfaces = {}, list(definition.surfaces)
    labels = list(definition.surface_labels)
    for role, func in roles.items():
        located, args = found[role], names[role]
        modes = {(INPUT_MODE, i): first + switched.index(i)
                 for i in located.inputs}
        modes.update({(MODE, k): base + len(labels) - len(
            definition.surface_labels) + k for k in range(len(
                located.labels))})
        reads = _ModeReads(args[3], modes)
        constants = closure_values(func)
        lengths = {args[1]: len(definition.states),
                   args[2]: len(definition.inputs)}
        body = [reads.visit(s) for s in copy.deepcopy(located.body)]
        kernels[role] = statements_kernel(
            func, tuple(args[:4]), body, role, args[4], lengths, constants,
            HELPERS)
        if located.labels:
            statements = _without_stores(surfaces_statements(located),
                                         args[4])
            kernel = statements_kernel(
                func, tuple(args[:4]), [reads.visit(s) for s in copy.deepcopy(
                    statements)], f"{role}_surfaces", SURFACES, lengths,
                constants, HELPERS)
            surfaces.append((kernel, len(located.labels)))
            labels += [f"{label} ({role})" for label in located.labels]
    undeclared = list(definition.undeclared) + [
        f"{role}: {why}" for role in roles for why in found[role].undeclared]
    return dataclasses.replace(
        definition, **kernels, switches=tuple(switched),
        surfaces=tuple(surfaces), surface_labels=tuple(labels),
        undeclared=tuple(undeclared))


def _without_stores(statements, out: str) -> list:
    """A contract kernel's statements without its writes into ``out`` (the
    surfaces kernel has no output array; a kernel that reads ``out`` back
    gets a scratch one)."""
    bases = {id(tg.value) for s in statements for n in ast.walk(s)
             if isinstance(n, (ast.Assign, ast.AugAssign))
             for tg in (n.targets if isinstance(n, ast.Assign) else
                        [n.target]) if isinstance(tg, ast.Subscript)}
    reads = any(isinstance(n, ast.Name) and n.id == out and
                id(n) not in bases for s in statements for n in ast.walk(s))
    if reads:
        return [ast.parse(f"{out} = np.empty(64)").body[0]] + list(statements)

    def writes_out(stmt) -> bool:
        if not isinstance(stmt, (ast.Assign, ast.AugAssign)):
            return False
        targets = stmt.targets if isinstance(stmt, ast.Assign) else \
            [stmt.target]
        return all(isinstance(tg, ast.Subscript) and _name(tg.value) == out
                   for tg in targets)
    return _dropping(statements, writes_out)


class _ModeReads(ast.NodeTransformer):
    """Mode placeholders -> reads of the packed parameters."""

    def __init__(self, p: str, modes: dict):
        self.p, self.modes = p, modes

    def visit_Call(self, node):
        self.generic_visit(node)
        if isinstance(node.func, ast.Name) and node.func.id in (MODE,
                                                                INPUT_MODE):
            return ast.Subscript(ast.Name(self.p, ast.Load()), ast.Constant(
                self.modes[node.func.id, node.args[0].value]), ast.Load())
        return node
