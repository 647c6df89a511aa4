"""The switches of a diagram: which signals its ``sign`` blocks switch on.

Every block input listed in a block's ``switches`` (see
:mod:`smtrack_blocks.contract`) is the argument of a ``sign``.  Blocks that
take the sign of the *same signal* must switch at the same instant and hold
the same value while it slides on zero (the kinematic loop's pursuer and
its reported law both take ``sign(grad J)``), so switches are identified by
their signal: the row of the connection maps that computes the input.  One
switch then owns the mode slots of all those inputs.

The adaptive integrators of :mod:`.adaptive` lock every switch between
located zero crossings of its signal; this module tells them where the
signal sits in ``U`` and which slots of the packed parameters to write
(the engine hands them ``rows``, ``slot_ptr`` and ``slot_idx``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .graph import Graph

__all__ = ["Switches", "find_switches"]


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
    """

    rows: np.ndarray
    slot_ptr: np.ndarray
    slot_idx: np.ndarray
    labels: list = field(default_factory=list)
    output_rows: list = field(default_factory=list)

    def __len__(self) -> int:
        return int(self.rows.shape[0])


def find_switches(graph: Graph, slices: list) -> Switches:
    """Deduplicated switches of ``graph``.

    Parameters
    ----------
    graph : Graph
        From :func:`.graph.analyse`.
    slices : list
        Per leaf, its ``(start, stop)`` in the packed parameters (None for
        LTI leaves), as :func:`.codegen.generate` lays them out.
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
    ptr = np.zeros(len(rows) + 1, dtype=np.int64)
    ptr[1:] = np.cumsum([len(s) for s in slots])
    idx = np.array([i for s in slots for i in s], dtype=np.int64)
    outputs = []
    for row in rows:
        same = [i for i in range(graph.P.shape[0])
                if np.array_equal(graph.P[i], graph.G[row])
                and np.array_equal(graph.Q[i], graph.H[row])]
        outputs.append(same)
    return Switches(np.array(rows, dtype=np.int64), ptr, idx, labels, outputs)
