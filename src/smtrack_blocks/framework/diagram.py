"""Evaluation order of an interconnection, from the blocks' feed-through flags.

python-control evaluates the static part of an ``InterconnectedSystem`` by
sweeping over all subsystems until the internal signals stop changing: up to
``len(syslist) + 1`` sweeps per right-hand-side call, each calling every
output function.  For the dynamic loop that is 5 sweeps of 8 blocks per call.
Sorting the subsystems so that a block is evaluated after every block whose
output it needs (only feed-through blocks need anything) gives the same
signals in one sweep.

:func:`ordered` returns a copy of an interconnection that evaluates that way;
it is still an ``InterconnectedSystem`` and runs on
``control.input_output_response``.
"""

from __future__ import annotations

import copy

import control as ct
import numpy as np

from ..errors import AlgebraicLoopError

__all__ = ["feeds_through", "evaluation_order", "dependency_order", "ordered",
           "OrderedInterconnect", "AlgebraicLoopError"]


def feeds_through(sys) -> bool:
    """Whether ``sys``'s output depends on its input at the same instant.

    This project's blocks declare it; an LTI system feeds through iff its D
    matrix is nonzero; any other system is assumed to (the safe answer).
    """
    definition = getattr(sys, "definition", None)
    if definition is not None:
        return bool(definition.feedthrough)
    if isinstance(sys, ct.InterconnectedSystem):
        return True
    if isinstance(sys, ct.TransferFunction):
        sys = ct.tf2ss(sys)
    if isinstance(sys, ct.StateSpace):
        return bool(np.any(sys.D != 0))
    return True


def _subsystem_slices(sys):
    slices, start = [], 0
    for sub in sys.syslist:
        slices.append(slice(start, start + sub.ninputs))
        start += sub.ninputs
    out_slices, start = [], 0
    for sub in sys.syslist:
        out_slices.append(slice(start, start + sub.noutputs))
        start += sub.noutputs
    return slices, out_slices


def evaluation_order(sys: ct.InterconnectedSystem) -> list[int]:
    """Indices of ``sys.syslist`` in an order with no forward dependence.

    Raises
    ------
    AlgebraicLoopError
        If feed-through blocks depend on each other in a cycle.
    """
    in_slices, out_slices = _subsystem_slices(sys)
    owner = np.empty(sum(s.noutputs for s in sys.syslist), dtype=int)
    for k, sl in enumerate(out_slices):
        owner[sl] = k
    count = len(sys.syslist)
    needs = []
    for k, sub in enumerate(sys.syslist):
        if not feeds_through(sub):
            needs.append(set())
            continue
        cols = np.flatnonzero(np.any(sys.connect_map[in_slices[k]] != 0,
                                     axis=0))
        needs.append(set(owner[cols].tolist()))
    return dependency_order(list(range(count)), dict(enumerate(needs)),
                            [sub.name for sub in sys.syslist], sys.name)


def dependency_order(nodes: list[int], needs: dict, names, system: str
                     ) -> list[int]:
    """``nodes`` ordered so that each comes after every node it ``needs``.

    Parameters
    ----------
    nodes : list of int
        The nodes to order.
    needs : dict
        Node -> set of nodes whose outputs it needs at the same instant.
    names : sequence or mapping of str
        Display name of each node (``names[node]``).
    system : str
        Name of the diagram, for the error message.

    Raises
    ------
    AlgebraicLoopError
        Naming only the nodes on a cycle, not those waiting behind it.
    """
    order, done = [], set()
    while len(order) < len(nodes):
        ready = [k for k in nodes if k not in done and needs[k] <= done]
        if not ready:
            stuck = [k for k in nodes if k not in done]
            cyclic = [names[k] for k in _on_cycle(stuck, needs)]
            raise AlgebraicLoopError(
                f"algebraic loop among feed-through blocks {cyclic} of "
                f"{system!r}: each needs another's output at the same "
                f"instant, so no evaluation order exists")
        order += ready
        done |= set(ready)
    return order


def _on_cycle(nodes: list[int], needs: dict) -> list[int]:
    """The nodes among ``nodes`` that reach themselves through ``needs``."""
    def reaches(start, goal):
        seen, stack = set(), list(needs[start] & set(nodes))
        while stack:
            k = stack.pop()
            if k == goal:
                return True
            if k not in seen:
                seen.add(k)
                stack += list(needs[k] & set(nodes))
        return False
    return [k for k in nodes if reaches(k, k)] or nodes


class OrderedInterconnect(ct.InterconnectedSystem):
    """``InterconnectedSystem`` whose static signals are computed in one sweep.

    Create it with :func:`ordered`.
    """

    def _compute_static_io(self, t, x, u):
        ulist = self.input_map @ u          # external inputs, then internal
        noutputs = self.connect_map.shape[1]
        ylist = np.zeros(noutputs + ulist.shape[0])
        for k in self._order:
            isl, osl, xsl = self._slices[k]
            u_k = ulist[isl] + self.connect_map[isl] @ ylist[:noutputs]
            ylist[osl] = _named_call(self.syslist[k], "output", t, x[xsl],
                                     u_k)
        # Blocks without feed-through were evaluated before their inputs
        # existed; their inputs (needed by _rhs) are complete only now.
        ulist = ulist + self.connect_map @ ylist[:noutputs]
        ylist[noutputs:] = ulist
        return ulist, ylist

    def _rhs(self, t, x, u):
        # python-control's, with each block's call named in its errors
        x = np.array(x, ndmin=1)
        ulist, _ = self._compute_static_io(t, x, np.array(u, ndmin=1))
        xdot = np.zeros((self.nstates,))
        for sub, (isl, _, xsl) in zip(self.syslist, self._slices):
            if sub.nstates:
                xdot[xsl] = _named_call(sub, "update", t, x[xsl], ulist[isl])
        return xdot


def _named_call(block, kind: str, t, x, u):
    """``block._out`` or ``block._rhs``; an error raised inside says which
    block, function, time and state (a note on the exception, whose type
    and traceback stay the user's)."""
    try:
        return block._out(t, x, u) if kind == "output" else \
            block._rhs(t, x, u)
    except Exception as err:
        if hasattr(err, "add_note") and not getattr(err, "_smtrack_named",
                                                    False):
            err.add_note(f"in block {block.name!r}, its {kind} function, at "
                         f"t = {t:g} with x = {np.asarray(x).tolist()}")
            err._smtrack_named = True
        raise


def ordered(sys: ct.InterconnectedSystem) -> OrderedInterconnect:
    """Copy of ``sys`` evaluating its blocks in feed-through order.

    Parameters
    ----------
    sys : control.InterconnectedSystem
        Any interconnection (for example from ``ct.interconnect``).

    Returns
    -------
    OrderedInterconnect
        Same signals, states, parameters and responses as ``sys``.

    Raises
    ------
    AlgebraicLoopError
        If the feed-through flags admit no order.
    """
    if not isinstance(sys, ct.InterconnectedSystem):
        raise TypeError(f"parameter 'sys' = {sys!r} must be an "
                        f"InterconnectedSystem (from ct.interconnect)")
    new = copy.copy(sys)
    new.__class__ = OrderedInterconnect
    new._order = evaluation_order(sys)
    in_slices, out_slices = _subsystem_slices(sys)
    x_slices, start = [], 0
    for sub in sys.syslist:
        x_slices.append(slice(start, start + sub.nstates))
        start += sub.nstates
    new._slices = list(zip(in_slices, out_slices, x_slices))
    return new
