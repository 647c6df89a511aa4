"""What a diagram's switches did during a run.

The compiled engine's adaptive methods lock every ``sign`` between located
zero crossings of its signal and let it slide where the field pushes the
signal back from both sides (see :mod:`smtrack_blocks.compiled.integrators.c_library`).
A response of those methods carries a :class:`SwitchLog` as
``response.switching``: the switch values and sliding flags at every time
point, the events, and the mean-square ripple an ideal relay adds to each
output while it slides.  :func:`smtrack_blocks.metrics.summary` reads it:
a chattering relay's energy includes the ripple, and the switching rate of
a signal that slides has no finite converged value.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["SwitchLog"]


@dataclass
class SwitchLog:
    """Switch values, sliding flags, events and relay ripple of one run.

    Attributes
    ----------
    labels : list of str
        Each switch's signal, named by the first block input it feeds
        (``'filter.grad[0]'``), or for a block's surface by the block and
        the expression as written (``'sat: np.clip(e, -1, 1) at the high
        bound (update)'``).
    values : ndarray, shape (nswitches, ntimes)
        Switch value: +1 or -1 while locked, the equivalent value in
        [-1, 1] while sliding.
    sliding : ndarray of bool, shape (nswitches, ntimes)
    events : list of (float, str, str)
        ``(time, switch label, kind)``, kind ``'crossing'``, ``'sliding
        starts'`` or ``'sliding ends'``; an FMU block's events are
        ``(time, cause, kind)``, cause ``'FMU state event'``, ``'FMU time
        event'``, ``'FMU step event'`` or ``'FMU discrete inputs at the
        start'``, kind ``'FMU event'`` or ``'FMU event, states
        re-initialised'``.  The first ``MAX_EVENTS`` of the engine are
        kept (``nevents`` counts all).
    nevents : int
    output_ripple : ndarray, shape (noutputs, ntimes)
        Mean-square ripple an ideal relay adds to each output while
        switches slide (zero elsewhere).
    output_sliding : ndarray of bool, shape (noutputs, ntimes)
        Output ``i`` is a sliding switch's own signal at that time (it lies
        on the switching surface).
    steps, rejected : int
        Accepted and rejected steps of the integrator.
    """

    labels: list
    values: np.ndarray
    sliding: np.ndarray
    events: list = field(default_factory=list)
    nevents: int = 0
    output_ripple: np.ndarray | None = None
    output_sliding: np.ndarray | None = None
    steps: int = 0
    rejected: int = 0

    def sliding_time(self, time: np.ndarray) -> dict[str, float]:
        """Seconds each switch spent sliding (on the sample grid)."""
        time = np.asarray(time)
        dt = np.diff(time)
        out = {}
        for label, row in zip(self.labels, self.sliding):
            both = row[1:] & row[:-1]
            out[label] = float(np.sum(dt[both]))
        return out

    def __repr__(self):
        slid = [lab for lab, row in zip(self.labels, self.sliding) if row.any()]
        return (f"<SwitchLog: {len(self.labels)} switches, {self.nevents} "
                f"events, {self.steps} steps; sliding: {slid or 'none'}>")
