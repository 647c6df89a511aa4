"""The switches of a diagram: which signals its ``sign`` blocks switch on.

Every block input listed in a block's ``switches`` (see
:mod:`smtrack_blocks.framework.contract`) is the argument of a ``sign``.  Blocks that
take the sign of the *same signal* must switch at the same instant and hold
the same value while it slides on zero (the kinematic loop's pursuer and
its reported law both take ``sign(grad J)``), so switches are identified by
their signal: the row of the connection maps that computes the input.  One
switch then owns the mode slots of all those inputs.

The adaptive integrators of :mod:`.c_library` lock every switch between
located zero crossings of its signal; this module tells them where the
signal sits in ``U`` and which slots of the packed parameters to write
(the engine hands them ``rows``, ``slot_ptr`` and ``slot_idx``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .analysis import Graph

__all__ = ["Switches", "find_switches", "surface_layout",
           "feeds_derivatives"]


@dataclass
class Switches:
    """Switches of one diagram.

    Attributes
    ----------
    rows : ndarray of int
        Index in ``U`` of each switch's signal (one representative input).
    slot_ptr, slot_idx : ndarray of int
        Mode slots of switch ``k``: ``slot_idx[slot_ptr[k]:slot_ptr[k+1]]``,
        indices into the packed parameter array.
    labels : list of str
        The signal, named by the first block input it feeds
        (``'filter.grad[0]'``).
    output_rows : list of list of int
        For each switch, the diagram outputs that are the same signal
        (the kinematic loop's ``s[i]`` is ``grad[i]``): their samples lie on
        the switching surface while the switch slides.
    surface_rows : dict
        Leaf index -> the row of ``U`` where its surfaces' switching
        functions start (after every leaf input): the blocks whose
        surfaces are switches (see :func:`surface_layout`).
    undeclared : list of str
        What the diagram's blocks switch on without declaring it, by block.
    """

    rows: np.ndarray
    slot_ptr: np.ndarray
    slot_idx: np.ndarray
    labels: list = field(default_factory=list)
    output_rows: list = field(default_factory=list)
    surface_rows: dict = field(default_factory=dict)
    undeclared: list = field(default_factory=list)

    def __len__(self) -> int:
        return int(self.rows.shape[0])


def feeds_derivatives(graph: Graph, rows, leaves=()) -> set[int]:
    """Leaves a state derivative, a switch's signal (rows of ``U``) or one
    of ``leaves`` depends on, transitively."""
    needed = {k for k, leaf in enumerate(graph.leaves) if leaf.nstates
              or any(leaf.input_offset <= row < leaf.input_offset
                     + leaf.ninputs for row in rows)} | set(leaves)
    frontier = list(needed)
    while frontier:
        for j in graph.sources(graph.leaves[frontier.pop()]):
            if j not in needed:
                needed.add(j)
                frontier.append(j)
    return needed


def surface_layout(graph: Graph) -> dict[int, int]:
    """Leaf index -> first row in ``U`` of its surfaces, for the blocks
    with surfaces that the state derivatives depend on (a surface of a
    block whose outputs are only recorded changes no trajectory: it is
    not a switch, and its output is computed as written)."""
    rows = [leaf.input_offset + i for leaf in graph.leaves
            if leaf.kind == "block" for i in leaf.definition.switches]
    needed = feeds_derivatives(graph, rows)
    row = sum(leaf.ninputs for leaf in graph.leaves)
    layout = {}
    for k, leaf in enumerate(graph.leaves):
        if k in needed and leaf.kind == "block" and \
                leaf.definition.surface_labels:
            layout[k] = row
            row += len(leaf.definition.surface_labels)
    return layout


def find_switches(graph: Graph, slices: list) -> Switches:
    """Deduplicated switches of ``graph``.

    Parameters
    ----------
    graph : Graph
        From :func:`.graph.analyse`.
    slices : list
        Per leaf, its ``(start, stop)`` in the packed parameters (None for
        LTI leaves), as :func:`.fused_source.generate` lays them out.
    """
    keys: dict[bytes, int] = {}
    rows: list[int] = []
    slots: list[list[int]] = []
    labels: list[str] = []
    for k, leaf in enumerate(graph.leaves):
        if leaf.kind != "block" or not leaf.definition.switches:
            continue
        base = slices[k][0] + leaf.definition.mode_offset
        for j, i in enumerate(leaf.definition.switches):
            row = leaf.input_offset + i
            key = graph.G[row].tobytes() + graph.H[row].tobytes()
            if key not in keys:
                keys[key] = len(rows)
                rows.append(row)
                slots.append([])
                labels.append(f"{leaf.path}.{leaf.system.input_labels[i]}")
            slots[keys[key]].append(base + j)
    layout = surface_layout(graph)
    for k, first in layout.items():
        leaf = graph.leaves[k]
        d = leaf.definition
        base = slices[k][0] + d.mode_offset + len(d.switches)
        for j, label in enumerate(d.surface_labels):
            rows.append(first + j)
            slots.append([base + j])
            labels.append(f"{leaf.path}: {label}")
    undeclared = [f"block {leaf.path!r}, {why}" for leaf in graph.leaves
                  if leaf.kind == "block"
                  for why in leaf.definition.undeclared]
    ptr = np.zeros(len(rows) + 1, dtype=np.int64)
    ptr[1:] = np.cumsum([len(s) for s in slots])
    idx = np.array([i for s in slots for i in s], dtype=np.int64)
    outputs = []
    nU = graph.G.shape[0]
    for row in rows:
        same = [i for i in range(graph.P.shape[0])
                if row < nU and np.array_equal(graph.P[i], graph.G[row])
                and np.array_equal(graph.Q[i], graph.H[row])]
        outputs.append(same)
    return Switches(np.array(rows, dtype=np.int64), ptr, idx, labels, outputs,
                    layout, undeclared)
