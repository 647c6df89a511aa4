"""Declaring switches: each discontinuity on a signal becomes a call of
:mod:`smtrack_blocks.framework.locked` with its mode, its switching function an
input switch or a surface of the block (:class:`Sites`), found by
:class:`SiteVisitor` in an expression, children first."""

from __future__ import annotations

import ast
import copy
import inspect
import textwrap

from .kinds import Kinds
from .syntax import (ABS_CALLS, COMPARISONS, INPUT_MODE, MAX_CALLS,
                     MIN_CALLS, MODE, NUM, OPAQUE_CALLS, SIGN_CALLS,
                     STORE_MARK, SURFACES, call, display, is_zero,
                     literal_int, name_of)

__all__ = ["Sites", "SiteVisitor"]


class Sites(Kinds):
    """The switches a pass declares (on top of :class:`.kinds.Kinds`)."""

    def fresh(self, stem: str) -> str:
        self.count += 1
        return f"_smt_{stem}{self.count}"

    def hoist(self, node):
        """``node`` itself if it is a name, a literal or an indexed name;
        else a fresh local assigned it before the current statement."""
        if isinstance(node, (ast.Name, ast.Constant)) or (
                isinstance(node, ast.Subscript)
                and isinstance(node.value, ast.Name)
                and literal_int(node.slice) is not None) or (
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
        if isinstance(node, ast.Subscript) and name_of(node.value) == self.u \
                and self.u not in self.stored:
            i = literal_int(node.slice)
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
            read = call(INPUT_MODE, ast.Constant(i))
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
        setattr(store, STORE_MARK, True)
        self.pending.append(store)
        return call(MODE, ast.Constant(k))

    def difference(self, a, b):
        if is_zero(b):
            return a
        if is_zero(a):
            return ast.UnaryOp(ast.USub(), b)
        return self.hoist(ast.BinOp(copy.deepcopy(a), ast.Sub(),
                                    copy.deepcopy(b)))

    def refuse(self, node, why: str):
        self.undeclared.append(f"{ast.unparse(node)}: {why}")
        return node

    def elements(self, node, kind):
        """Expressions of the elements of a number (one) or of an array of
        known length (each ``a[i]`` of the hoisted array)."""
        if kind == NUM:
            return [self.hoist(node)]
        shown = display(node)
        if shown is not None:
            return [self.hoist(e) for e in shown[0]]
        if isinstance(node, ast.Subscript) and isinstance(node.value,
                                                          ast.Name) \
                and isinstance(node.slice, ast.Slice) \
                and node.slice.step is None:
            lo = 0 if node.slice.lower is None else literal_int(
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
            elements = [self.elements(o, NUM) for o in operands]
            return build([e[0] for e in elements], "")
        n = sizes.pop()
        per = [self.elements(o, k) * (n if k == NUM else 1)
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
                return call(f"_smt_{family_name}", v, self.mode(v, label))
            if family_name in ("minimum", "maximum"):
                a, b = elements
                return call(f"_smt_{family_name}", a, b, self.mode(
                    self.difference(a, b), label))
            if family_name == "clip":
                v, lo, hi = elements
                m_lo = self.mode(self.difference(v, lo), label + " at the low "
                                                         "bound")
                m_hi = self.mode(self.difference(v, hi), label + " at the "
                                                         "high bound")
                return call("_smt_clip", v, lo, hi, m_lo, m_hi)
            if family_name == "copysign":
                a, v = elements
                return call("_smt_copysign", a, v, self.mode(v, label))
            if family_name == "heaviside":
                v, h0 = elements
                return call("_smt_heaviside", v, h0, self.mode(v, label))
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
            return call("_smt_truth", test)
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
            if any(type(op) not in COMPARISONS for op in test.ops):
                self.refuse(test, "compares signals for (in)equality, an "
                                  "event of no duration the engine cannot "
                                  "lock")
                return None
            if any(self.info(o)[1] != NUM for o in operands):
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
                h = call(f"_smt_{COMPARISONS[type(op)]}", a, b,
                          self.mode(self.difference(a, b), label))
                out = h if out is None else ast.BinOp(out, ast.Mult(), h)
            return out
        self.refuse(test, "tests a signal's truth, which the engine cannot "
                          "lock (compare it with <, <=, > or >=)")
        return None

    # -- expressions -----------------------------------------------------

    def expr(self, node):
        """``node`` with its discontinuities located (bottom up)."""
        return SiteVisitor(self).visit(node)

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
        from ..translate.direct_kernels import closure_values

        scope = dict(func.__globals__)
        scope.update(closure_values(func))
        inner = type(self)((None, None, None, None), {}, scope,
                         func.__qualname__, tainted, self.depth + 1)
        body = fdef.body if isinstance(fdef, ast.FunctionDef) else \
            [ast.Return(fdef.body)]
        inner.statements(copy.deepcopy(body))
        return bool(inner.labels or inner.inputs or inner.undeclared)


class SiteVisitor(ast.NodeTransformer):
    """The expression pass of a :class:`Sites` pass: children first."""

    def __init__(self, locator: Sites):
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
        if what in SIGN_CALLS and len(args) == 1:
            return loc.site(original, "sign", args)
        if what in ABS_CALLS and len(args) == 1:
            return loc.site(original, "absolute", args)
        if (what in MIN_CALLS or what in MAX_CALLS) and len(args) >= 2:
            family = "minimum" if what in MIN_CALLS else "maximum"
            if what[0] == "np" and len(args) != 2:
                return node
            out = args[0]
            for b in args[1:]:
                out = loc.site(original, family, [out, b])
            return out
        if (what in MIN_CALLS or what in MAX_CALLS) and len(args) == 1:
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
            if h is None or loc.info(args[0])[1] != NUM:
                return node if h is None else loc.refuse(
                    original, "np.where on arrays is not located")
            return call("_smt_blend", h, args[1], args[2])
        if what in OPAQUE_CALLS:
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
        return call("_smt_blend", h, node.body, node.orelse)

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
