"""The statements of a block function, in order: assignments, ``if``s on
signals blended, loops over constants unrolled, the rest left alone and
listed (:class:`Locator`), and :func:`locate`, the translator's entry."""

from __future__ import annotations

import ast
import copy

from .sites import Sites
from .syntax import (NUM, STORE_MARK, Items, Located, call, display,
                     is_store, literal_int, name_of, strip_stores)

__all__ = ["Locator", "locate"]


class Locator(Sites):
    """One pass over a function body (see :func:`locate`)."""

    def flush(self, out: list) -> None:
        """Append the statements hoisted for the current one."""
        out.extend(self.pending)
        self.pending = []

    def assign_env(self, target, value_info, indicator: bool) -> None:
        """Record what an assignment's target now is."""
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
            base = name_of(target.value)
            if base is not None and base in self.env:
                tainted, kind = self.env[base]
                self.env[base] = (tainted or value_info[0], kind)

    def statements(self, statements) -> list:
        """A block of statements, located (an ``if`` on a signal blended,
        possibly with the rest of the block as its else branch)."""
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
        """One statement, located, after the ones hoisted for it."""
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
                info = Items(info, [self.info(e) for e in value.elts])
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
                copies = [Substitute(name, value).visit(
                    copy.deepcopy(s)) for s in stmt.body]
                out.extend(self.statements(copies))
            if len(values):             # the loop variable after the loop
                last = ast.Assign([ast.Name(name, ast.Store())],
                                  ast.Constant(values[-1]))
                self.assign_env(last.targets[0], (False, NUM), False)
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
        value = literal_int(node)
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

    def probe(self) -> "Locator":
        """A pass over the same names as this one, what it finds kept
        apart (to look inside a statement before deciding about it)."""
        probe = Locator((self.t, self.x, self.u, self.p), {}, self.scope,
                        self.where, depth=self.depth + 1)
        probe.env, probe.stored = dict(self.env), self.stored
        probe.indicators = set(self.indicators)
        return probe

    def _switches_inside(self, stmt) -> bool:
        """Whether a loop's body switches on a signal (it is unrolled only
        then: other loops stay as written)."""
        probe = self.probe()
        probe.env[stmt.target.id] = (False, NUM)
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
        probe = self.probe()
        body = copy.deepcopy(getattr(stmt, "body", []) + getattr(
            stmt, "orelse", []))
        if isinstance(stmt, ast.For) and (probe.info(stmt.iter)[0]):
            self.undeclared.append(f"for {ast.unparse(stmt.target)} in "
                                   f"{ast.unparse(stmt.iter)}: loops over a "
                                   f"signal")
        if isinstance(stmt, ast.For):
            probe.env[name_of(stmt.target) or "_"] = (False, NUM)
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
        self.env[hname] = (True, NUM)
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
            out.append(ast.Assign([ast.Name(name, ast.Store())], call(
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
            marked = is_store(stmt)
            stmt = loads(stmt)
            target = stmt.targets[0] if isinstance(stmt, ast.Assign) else None
            if isinstance(target, ast.Name) and not target.id.startswith(
                    "_smt_"):
                fresh = self.fresh("b")
                mapping[target.id] = fresh
                self.env[fresh] = self.env.get(target.id, (True, None))
                stmt.targets = [ast.Name(fresh, ast.Store())]
            if marked:
                setattr(stmt, STORE_MARK, True)
            out.append(stmt)
        return out, mapping, value

    def _blend_values(self, h, a, b):
        shown_a, shown_b = display(a), display(b)
        if shown_a is not None and shown_b is not None and \
                len(shown_a[0]) == len(shown_b[0]):
            return shown_a[1]([call("_smt_blend", copy.deepcopy(h), x, y)
                               for x, y in zip(shown_a[0], shown_b[0])])
        return call("_smt_blend", h, a, b)


class Substitute(ast.NodeTransformer):
    """Reads of a loop variable -> its value."""

    def __init__(self, name: str, value: int):
        self.name, self.value = name, value

    def visit_Name(self, node):
        if node.id == self.name and isinstance(node.ctx, ast.Load):
            return ast.copy_location(ast.Constant(self.value), node)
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
    locator = Locator(argnames, lengths, scope, where)
    for stmt in body:
        for n in ast.walk(stmt):
            if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store):
                locator.stored.add(n.id)
    done = locator.statements(copy.deepcopy(body))
    for stmt in done:
        ast.fix_missing_locations(stmt)
    undeclared = list(dict.fromkeys(locator.undeclared))
    return Located(strip_stores(done), done, locator.labels, locator.inputs,
                   undeclared)
