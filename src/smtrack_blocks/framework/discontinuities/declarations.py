"""The switches of the project's own kernels, written to the contract
(:func:`declare_switches`)."""

from __future__ import annotations

import ast
import copy
import inspect
import textwrap

from .layout import ModeReads, switch_layout
from .statements import locate
from .syntax import HELPERS, SURFACES, dropping, name_of, surfaces_statements

__all__ = ["declare_switches"]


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
    if definition.surfaces:
        # their kernels read the slots after the input switches, which
        # new input switches would move
        raise ValueError(f"declare_switches: block {definition.kind!r} "
                         f"already has surfaces; declare all its switches "
                         f"in one call")
    import dataclasses

    from ..translate.direct_kernels import closure_values, statements_kernel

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
    switched, labels, modes = switch_layout(
        found, definition.mode_offset, definition.switches)
    kernels, surfaces = {}, []
    for role, func in roles.items():
        located, args = found[role], names[role]
        reads = ModeReads(args[3], modes[role])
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
    undeclared = list(definition.undeclared) + [
        f"{role}: {why}" for role in roles for why in found[role].undeclared]
    return dataclasses.replace(
        definition, **kernels, switches=tuple(switched),
        surfaces=tuple(surfaces), surface_labels=labels,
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
        return all(isinstance(tg, ast.Subscript) and name_of(tg.value) == out
                   for tg in targets)
    return dropping(statements, writes_out)
