"""The vocabulary of the translator: placeholders, the families of
functions it recognises, what it returns, and small syntax-tree helpers."""

from __future__ import annotations

import ast
import copy
from dataclasses import dataclass, field

from .. import locked

__all__ = ["MODE", "INPUT_MODE", "PARAM", "SURFACES", "HELPERS", "NUM",
           "SIGN_CALLS", "ABS_CALLS", "MIN_CALLS", "MAX_CALLS",
           "OPAQUE_CALLS", "COMPARISONS", "STORE_MARK", "LOCKED_SIGN",
           "Located", "is_store", "dropping", "strip_stores",
           "surfaces_statements", "name_of", "literal_int", "is_zero",
           "call", "display", "Items", "continuous"]

# Placeholders in the located statements, replaced by reads of the block's
# packed parameters once the block's layout is known.
MODE = "_smtrack_mode"                 # MODE(k): surface k's mode slot
INPUT_MODE = "_smtrack_input_mode"     # INPUT_MODE(i): input i's mode slot
PARAM = "_smtrack_param"               # a parameter read (not a signal)
SURFACES = "_smtrack_surfaces"         # the surfaces kernel's output array

HELPERS = {f"_smt_{name}": getattr(locked, name) for name in locked.__all__}

from ..switch_functions import locked_sign as LOCKED_SIGN  # noqa: E402

NUM = ("num",)

SIGN_CALLS = {("np", "sign")}
ABS_CALLS = {("builtin", "abs"), ("np", "abs"), ("np", "absolute"),
        ("np", "fabs"), ("math", "fabs")}
MIN_CALLS = {("builtin", "min"), ("np", "minimum"), ("np", "fmin")}
MAX_CALLS = {("builtin", "max"), ("np", "maximum"), ("np", "fmax")}
OPAQUE_CALLS = {("builtin", "round"), ("builtin", "int"), ("math", "floor"),
           ("math", "ceil"), ("math", "trunc"), ("np", "floor"),
           ("np", "ceil"), ("np", "trunc"), ("np", "rint"), ("np", "round"),
           ("np", "around"), ("np", "fix"), ("np", "mod"), ("np", "fmod"),
           ("np", "remainder"), ("np", "interp"), ("np", "searchsorted"),
           ("np", "digitize"), ("math", "fmod"), ("np", "argmax"),
           ("np", "argmin"), ("builtin", "sorted"), ("np", "sort")}
COMPARISONS = {ast.Gt: "greater", ast.GtE: "greater_equal", ast.Lt: "less",
            ast.LtE: "less_equal"}
STORE_MARK = "_smtrack_surface_store"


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


def is_store(stmt) -> bool:
    return getattr(stmt, STORE_MARK, False)


def dropping(statements, drop) -> list:
    """The statements without those ``drop`` is true of, at every depth."""
    out = []
    for stmt in statements:
        if drop(stmt):
            continue
        if isinstance(stmt, (ast.If, ast.For, ast.While)):
            stmt = copy.copy(stmt)
            stmt.body = dropping(stmt.body, drop) or [ast.Pass()]
            stmt.orelse = dropping(stmt.orelse, drop)
        out.append(stmt)
    return out


def strip_stores(statements) -> list:
    """The statements without the surface stores (the block's kernel)."""
    return dropping(statements, is_store)


def surfaces_statements(located: Located) -> list:
    """The surfaces kernel's body: every surface set to 1.0 first (a
    branch not taken leaves a constant that never crosses zero), the
    function's statements with the stores, and no ``return``."""
    def drop_returns(statements):
        return dropping(statements, lambda s: isinstance(s, ast.Return))

    first = [ast.parse(f"{SURFACES}[{k}] = 1.0").body[0]
             for k in range(len(located.labels))]
    return first + drop_returns(located.surfaces)


def name_of(node) -> str | None:
    return node.id if isinstance(node, ast.Name) else None


def literal_int(node) -> int | None:
    if isinstance(node, ast.Constant) and type(node.value) is int:
        return node.value
    return None


def is_zero(node) -> bool:
    return isinstance(node, ast.Constant) and type(node.value) in (
        int, float) and node.value == 0


def call(name: str, *args) -> ast.Call:
    return ast.Call(ast.Name(name, ast.Load()), list(args), [])


def display(node):
    """``(elements, wrap)`` of a list/tuple display, bare or in
    ``np.array``/``np.asarray``; None otherwise."""
    if isinstance(node, (ast.List, ast.Tuple)) and not any(
            isinstance(e, ast.Starred) for e in node.elts):
        return node.elts, lambda elts: ast.List(elts, ast.Load())
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) \
            and node.func.attr in ("array", "asarray") and len(node.args) == 1 \
            and not node.keywords:
        inner = display(node.args[0])
        if inner is not None:
            func = node.func
            return inner[0], lambda elts: ast.Call(
                func, [ast.List(elts, ast.Load())], [])
    return None


class Items(tuple):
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
