"""Flatten an interconnection into leaves and order their evaluation.

A diagram is reduced to *leaves* (this project's blocks and python-control
LTI systems) and two linear maps over the stacked leaf outputs ``Y`` and the
external inputs ``u``:

* every leaf input: ``U = G @ Y + H @ u``;
* the diagram outputs: ``y = P @ Y + Q @ u``.

Nested interconnects are flattened by substituting their own maps, so gains
written in connections (``'-sys.y'``) and pass-through outputs are kept.
The evaluation order is derived once from ``G`` and the leaves' feed-through
flags: leaves without feed-through first (their outputs need only ``t, x``),
then feed-through leaves in dependency order.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control as ct
import numpy as np

from ...framework.contract import holds_instance
from ...framework.diagram import AlgebraicLoopError, dependency_order
from ...errors import UnsupportedBlockError

__all__ = ["Leaf", "Graph", "analyse", "UnsupportedBlockError",
           "AlgebraicLoopError"]


@dataclass
class Leaf:
    """One fused subsystem.

    Attributes
    ----------
    path : str
        Dotted name inside the diagram (``'outer.inner.plant'``).
    system : control.InputOutputSystem
        The subsystem itself.
    kind : {'block', 'lti'}
        A block of the contract (a
        :class:`~smtrack_blocks.framework.contract.BlockSystem`, or a user's
        ``ct.nlsys`` rewritten by :mod:`smtrack_blocks.framework.translate.nlsys`) or a state-space
        system.
    ancestors : list
        Enclosing interconnects, innermost first (their ``params`` are
        merged into this leaf's, as python-control does).
    feedthrough : bool
        Whether the output depends on the input at the same instant.
    """

    path: str
    system: object
    kind: str
    nstates: int
    ninputs: int
    noutputs: int
    feedthrough: bool
    ancestors: list = field(default_factory=list)
    A: np.ndarray | None = None
    B: np.ndarray | None = None
    C: np.ndarray | None = None
    D: np.ndarray | None = None
    state_offset: int = 0
    input_offset: int = 0
    output_offset: int = 0
    block_definition: object = None

    @property
    def holds_instance(self) -> bool:
        """Whether the block has state outside the kernel (an FMU instance)
        that each run must prepare and that no two threads may share."""
        return holds_instance(self.system)

    @property
    def definition(self):
        """The block's :class:`~smtrack_blocks.framework.contract.BlockDefinition`."""
        if self.block_definition is not None:
            return self.block_definition
        return self.system.definition

    def merged_params(self, overrides) -> dict:
        """The parameter dict python-control would hand this leaf."""
        merged = dict(getattr(self.system, "params", {}) or {})
        for parent in self.ancestors:
            merged.update(parent.params or {})
        merged.update(overrides or {})
        return merged


@dataclass
class Graph:
    """Result of :func:`analyse`."""

    system: object
    leaves: list[Leaf]
    G: np.ndarray
    H: np.ndarray
    P: np.ndarray
    Q: np.ndarray
    order: list[int]          # feed-through leaves, dependency order
    nstates: int
    ninputs: int
    noutputs: int
    # 0: continuous; a period (or True, unspecified) for a discrete-time
    # diagram, whose leaves' "derivatives" are their next states
    dt: float | bool = 0

    def sources(self, leaf: Leaf) -> list[int]:
        """Indices of the leaves whose outputs feed ``leaf``'s inputs."""
        rows = self.G[leaf.input_offset:leaf.input_offset + leaf.ninputs]
        cols = np.flatnonzero(np.any(rows != 0, axis=0))
        owners = {self._owner(c) for c in cols}
        return sorted(owners)

    def _owner(self, column: int) -> int:
        for k, leaf in enumerate(self.leaves):
            if leaf.output_offset <= column < leaf.output_offset + leaf.noutputs:
                return k
        raise IndexError(column)


def _unsupported(sys, path: str, why: str) -> UnsupportedBlockError:
    return UnsupportedBlockError(
        f"block {path!r} ({type(sys).__name__}) {why}; the compiled engine "
        f"fuses this project's blocks, StateSpace/TransferFunction systems, "
        f"ct.nlsys blocks numba compiles, static gains, summing junctions "
        f"and interconnects of them. Run "
        f"this diagram with engine='python-control' instead",
        block=path, reason=f"({type(sys).__name__}) {why}")


def _leaf(sys, path: str, ancestors: list) -> Leaf:
    from ...framework.contract import BlockSystem

    if isinstance(sys, BlockSystem):
        definition = sys.definition
        if not definition.compilable:
            raise _unsupported(sys, path, "calls back into Python "
                               "(compilable=False)")
        return Leaf(path, sys, "block", sys.nstates, sys.ninputs,
                    sys.noutputs, bool(definition.feedthrough),
                    list(ancestors))
    from ...framework.translate.nlsys import (definition_from_nlsys,
                                              is_user_nlsys)

    if callable(getattr(sys, "kernel_definition", None)):
        # a block that brings its own kernel functions (an FMU block)
        definition = sys.kernel_definition()
    elif is_user_nlsys(sys):
        definition = definition_from_nlsys(sys, path)
    else:
        definition = None
    if definition is not None:
        # python-control takes an unsized input (inputs=None) as none
        return Leaf(path, sys, "block", sys.nstates, sys.ninputs or 0,
                    sys.noutputs, bool(definition.feedthrough),
                    list(ancestors), block_definition=definition)
    if isinstance(sys, ct.TransferFunction):
        sys = ct.ss(sys)
    if isinstance(sys, ct.StateSpace):
        A, B, C, D = (np.asarray(m, dtype=float) for m in
                      (sys.A, sys.B, sys.C, sys.D))
        A = A.reshape(sys.nstates, sys.nstates)
        B = B.reshape(sys.nstates, sys.ninputs)
        C = C.reshape(sys.noutputs, sys.nstates)
        D = D.reshape(sys.noutputs, sys.ninputs)
        return Leaf(path, sys, "lti", sys.nstates, sys.ninputs, sys.noutputs,
                    bool(np.any(D != 0)), list(ancestors), A, B, C, D)
    raise _unsupported(sys, path, "is not a type it can compile")


def _flatten(sys, path: str, ancestors: list):
    """Leaves and the maps (G, H, P, Q) of ``sys`` (see module doc)."""
    if not isinstance(sys, ct.InterconnectedSystem):
        leaf = _leaf(sys, path, ancestors)
        return ([leaf], np.zeros((leaf.ninputs, leaf.noutputs)),
                np.eye(leaf.ninputs), np.eye(leaf.noutputs),
                np.zeros((leaf.noutputs, leaf.ninputs)))
    parts = [_flatten(sub, f"{path}.{sub.name}" if path else sub.name,
                      [sys] + ancestors) for sub in sys.syslist]
    leaves = [leaf for part in parts for leaf in part[0]]
    Gd, Hd, Pd, Qd = (_block_diag([part[k] for part in parts])
                      for k in range(1, 5))
    CM = np.asarray(sys.connect_map, dtype=float)
    IM = np.asarray(sys.input_map, dtype=float)
    OM = np.asarray(sys.output_map, dtype=float)
    nsub_out = CM.shape[1]
    # ulist = CM (Pd Y + Qd ulist) + IM u; Qd != 0 only through nested
    # pass-through outputs, so usually no solve is needed (keeps gains exact).
    CQ = CM @ Qd
    if np.any(CQ != 0):
        lhs = np.eye(CQ.shape[0]) - CQ
        if abs(np.linalg.det(lhs)) < 1e-12:
            raise AlgebraicLoopError(
                f"algebraic loop through pass-through signals of {path or sys.name!r}")
        Ly = np.linalg.solve(lhs, CM @ Pd)
        Lu = np.linalg.solve(lhs, IM)
    else:
        Ly, Lu = CM @ Pd, IM
    G = Gd + Hd @ Ly
    H = Hd @ Lu
    OMy, OMu = OM[:, :nsub_out], OM[:, nsub_out:]
    T = OMy @ Qd + OMu
    P = OMy @ Pd + T @ Ly
    Q = T @ Lu
    return leaves, G, H, P, Q


def _block_diag(mats):
    rows = sum(m.shape[0] for m in mats)
    cols = sum(m.shape[1] for m in mats)
    out = np.zeros((rows, cols))
    r = c = 0
    for m in mats:
        out[r:r + m.shape[0], c:c + m.shape[1]] = m
        r += m.shape[0]
        c += m.shape[1]
    return out


def analyse(sys) -> Graph:
    """Flatten ``sys`` and order its leaves.

    Parameters
    ----------
    sys : control.InputOutputSystem
        A ``ct.interconnect`` of supported blocks, or one supported block.

    Returns
    -------
    Graph

    Raises
    ------
    UnsupportedBlockError
        For a subsystem the engine cannot fuse (named, with the engine that
        can run it).
    AlgebraicLoopError
        If feed-through leaves depend on each other in a cycle (named).
    """
    if not isinstance(sys, ct.InputOutputSystem):
        raise TypeError(f"parameter 'system' = {sys!r} must be a "
                        f"python-control system")
    if isinstance(sys, ct.InterconnectedSystem):
        leaves, G, H, P, Q = _flatten(sys, "", [])
    else:
        leaves, G, H, P, Q = _flatten(sys, sys.name, [])
    xo = io = oo = 0
    for leaf in leaves:
        leaf.state_offset, leaf.input_offset, leaf.output_offset = xo, io, oo
        xo += leaf.nstates
        io += leaf.ninputs
        oo += leaf.noutputs
    dt = _timebase(sys, leaves)
    graph = Graph(sys, leaves, G, H, P, Q, [], xo, sys.ninputs or 0,
                  sys.noutputs, dt)
    if xo != sys.nstates:
        raise AssertionError(f"flattened {xo} states, system has {sys.nstates}")
    graph.order = _order(graph)
    return graph


def _period(sys):
    """0 for continuous time (python-control's dt 0 or None), else dt."""
    dt = getattr(sys, "dt", 0)
    return 0 if dt in (0, None) else dt


def _timebase(sys, leaves: list[Leaf]):
    """The diagram's dt: 0 (continuous) or its sampling period.

    python-control keeps one timebase per interconnect; a diagram of
    discrete blocks runs in the kernel as a map x[k+1] = f(t_k, x_k, u_k)
    at its sampling times.  Several periods, or discrete blocks inside a
    continuous diagram, python-control cannot interconnect.
    """
    dt = _period(sys)
    for leaf in leaves:
        own = _period(leaf.system)
        if leaf.nstates and own != dt and not (own is True or dt is True):
            raise _unsupported(leaf.system, leaf.path,
                               f"has dt = {own} in a diagram of dt = {dt}")
    return dt


def _order(graph: Graph) -> list[int]:
    through = [k for k, leaf in enumerate(graph.leaves) if leaf.feedthrough]
    needs = {k: set(graph.sources(graph.leaves[k])) & set(through)
             for k in through}
    return dependency_order(through, needs,
                            {k: leaf.path for k, leaf in
                             enumerate(graph.leaves)}, graph.system.name)
