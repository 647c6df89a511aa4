"""What a name or an expression of a block function is: whether it
depends on a signal, and whether it is a number, an array of known length
or unknown (:class:`Kinds`, the first layer of the translator)."""

from __future__ import annotations

import ast
import builtins
import math
import types

import numpy as np

from .syntax import (HELPERS, INPUT_MODE, LOCKED_SIGN, MODE, NUM, PARAM,
                     literal_int, name_of)

__all__ = ["Kinds"]


class Kinds:
    """The state of one pass over a function body (see
    :func:`~smtrack_blocks.framework.discontinuities.locate`): the names it has met
    and what they are."""

    def __init__(self, argnames, lengths: dict, scope: dict, where: str,
                 tainted: set | None = None, depth: int = 0):
        self.t, self.x, self.u, self.p = argnames
        self.scope, self.where, self.depth = scope, where, depth
        # name -> (tainted, kind); kind NUM, ("arr", n) or None (unknown)
        self.env: dict = {}
        for name in (self.x, self.u):
            if name in lengths:
                self.env[name] = (True, ("arr", lengths[name]))
        if self.t:
            self.env[self.t] = (True, NUM)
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
            if self.scope.get(func.id) is LOCKED_SIGN:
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
            return False, NUM if number else None
        if isinstance(node, ast.Name):
            if node.id in self.env:
                return self.env[node.id]
            value = self.scope.get(node.id)
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                return False, NUM
            if isinstance(value, np.ndarray) and value.ndim == 1:
                return False, ("arr", int(value.shape[0]))
            return False, None
        if isinstance(node, ast.Subscript):
            if self.p and name_of(node.value) == self.p and \
                    literal_int(node.slice) is not None:
                return False, NUM          # a packed parameter
            tainted, kind = self.info(node.value)
            index_tainted = self.info(node.slice)[0] if not isinstance(
                node.slice, ast.Slice) else any(
                self.info(b)[0] for b in (node.slice.lower, node.slice.upper,
                                          node.slice.step) if b is not None)
            if isinstance(node.slice, ast.Slice) and kind and kind[0] == "arr":
                lo = 0 if node.slice.lower is None else literal_int(
                    node.slice.lower)
                hi = kind[1] if node.slice.upper is None else literal_int(
                    node.slice.upper)
                if node.slice.step is None and lo is not None and \
                        hi is not None and 0 <= lo:
                    return tainted, ("arr", max(min(hi, kind[1]) - lo, 0))
                return tainted or index_tainted, None
            if kind and kind[0] == "arr" and (
                    literal_int(node.slice) is not None
                    or self.info(node.slice) == (False, NUM)):
                return tainted, NUM
            return tainted or index_tainted, None
        if isinstance(node, ast.BinOp):
            (ta, ka), (tb, kb) = self.info(node.left), self.info(node.right)
            if isinstance(node.op, ast.MatMult):
                return ta or tb, None
            return ta or tb, self._broadcast(ka, kb)
        if isinstance(node, ast.UnaryOp):
            tainted, kind = self.info(node.operand)
            return tainted, NUM if isinstance(node.op, ast.Not) else kind
        if isinstance(node, (ast.Compare, ast.BoolOp)):
            parts = [node.left, *node.comparators] if isinstance(
                node, ast.Compare) else node.values
            infos = [self.info(n) for n in parts]
            kind = NUM if all(k == NUM for _, k in infos) else None
            return any(t for t, _ in infos), kind
        if isinstance(node, ast.IfExp):
            infos = [self.info(n) for n in (node.test, node.body, node.orelse)]
            kind = infos[1][1] if infos[1][1] == infos[2][1] else None
            return any(t for t, _ in infos), kind
        if isinstance(node, (ast.List, ast.Tuple)):
            tainted = any(self.info(e)[0] for e in node.elts)
            ok = all(self.info(e)[1] == NUM for e in node.elts)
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
                return False, NUM if node.func.id != PARAM else None
            if family == "locked":
                kinds = [k for _, k in args]
                return tainted, NUM if all(k == NUM for k in kinds) else \
                    None
            if family == "math":
                return tainted, NUM if all(k == NUM for _, k in args) \
                    else None
            if family == "np":
                if name in ("array", "asarray") and node.args:
                    return tainted, self.info(node.args[0])[1]
                if name in ("zeros", "ones", "empty") and node.args:
                    n = literal_int(node.args[0])
                    return False, ("arr", n) if n is not None else None
                kind = args[0][1] if args else None
                for _, k in args[1:]:
                    kind = self._broadcast(kind, k)
                return tainted, kind
            if family == "builtin" and name in ("abs", "min", "max",
                                                "float") and args:
                kind = NUM if all(k == NUM for _, k in args) else None
                return tainted, kind
            return tainted, None
        if isinstance(node, ast.Attribute):
            return self.info(node.value)[0], None
        tainted = any(self.info(n)[0] for n in ast.iter_child_nodes(node)
                      if isinstance(n, ast.expr))
        return tainted, None

    @staticmethod
    def _broadcast(ka, kb):
        if ka == NUM:
            return kb
        if kb == NUM:
            return ka
        if ka is not None and ka == kb:
            return ka
        return None
