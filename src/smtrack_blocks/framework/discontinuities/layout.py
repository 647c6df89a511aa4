"""Where a block's located switches sit in its packed parameters: the
mode slots their placeholders read (:func:`switch_layout`,
:class:`ModeReads`)."""

from __future__ import annotations

import ast

from .syntax import INPUT_MODE, MODE

__all__ = ["switch_layout", "ModeReads"]


def switch_layout(located: dict, first_mode: int, switched=()):
    """The switches of a block whose functions (role -> :class:`Located`)
    were located.

    Parameters
    ----------
    located : dict
        ``role -> Located``, in the order of the block's functions.
    first_mode : int
        Index in ``p`` of the block's first mode slot.
    switched : sequence of int
        Inputs the block already switches on (they keep their slots).

    Returns
    -------
    switched : tuple of int
        Every input switched on, shared by the functions.
    labels : tuple of str
        The surfaces, ``'<expression> (<role>)'``, numbered after the
        input switches.
    modes : dict
        ``role -> {(placeholder, index): slot in p}``.
    """
    switched = list(switched)
    for found in located.values():
        switched += [i for i in found.inputs if i not in switched]
    labels, modes = [], {}
    base = first_mode + len(switched)
    for role, found in located.items():
        table = {(INPUT_MODE, i): first_mode + switched.index(i)
                 for i in found.inputs}
        table.update({(MODE, k): base + len(labels) + k
                      for k in range(len(found.labels))})
        modes[role] = table
        labels += [f"{label} ({role})" for label in found.labels]
    return tuple(switched), tuple(labels), modes


class ModeReads(ast.NodeTransformer):
    """The mode placeholders -> reads of the packed parameters ``p``
    (``modes`` from :func:`switch_layout`)."""

    def __init__(self, p: str, modes: dict):
        self.p, self.modes = p, modes

    def visit_Call(self, node):
        self.generic_visit(node)
        if isinstance(node.func, ast.Name) and node.func.id in (MODE,
                                                                INPUT_MODE):
            return ast.Subscript(ast.Name(self.p, ast.Load()), ast.Constant(
                self.modes[node.func.id, node.args[0].value]), ast.Load())
        return node
