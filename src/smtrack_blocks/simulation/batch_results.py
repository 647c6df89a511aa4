"""What a batch returns besides its table (both batch paths: the fused
kernel's, :mod:`.batch`, and one run at a time, :mod:`.serial_batches`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import control as ct
import numpy as np

from ..framework.checks import check_memory

if TYPE_CHECKING:
    from ..compiled.engine import CompiledSystem

__all__ = ["BatchTrajectories", "check_trajectory_memory"]


@dataclass
class BatchTrajectories:
    """Trajectories of a batch (``return_trajectories=True``).

    Attributes
    ----------
    time : ndarray, shape (nT,)
    states : ndarray, shape (R, nstates, nT)
    outputs : ndarray, shape (R, noutputs, nT)
    compiled : CompiledSystem or None
        None for a batch run one at a time (see ``runs``).
    params : list of dict
    runs : list of TimeResponseData, optional
        The runs' own responses, for a batch run one at a time (None for a
        run that raised).
    """

    time: np.ndarray
    states: np.ndarray
    outputs: np.ndarray
    compiled: CompiledSystem | None
    params: list
    runs: list | None = None

    def response(self, run: int) -> ct.TimeResponseData:
        """Run ``run`` as a :class:`control.TimeResponseData`."""
        if self.runs is not None:
            return self.runs[run]
        c = self.compiled
        return c._response(self.time, self.states[run].T,
                           self.outputs[run].T,
                           np.zeros((c.ninputs, self.time.shape[0])),
                           self.params[run],
                           bool(np.all(np.isfinite(self.states[run]))), None)


def check_trajectory_memory(nruns: int, ntimes: int, nsignals: int,
                            max_memory: float) -> None:
    """Refuse trajectories larger than ``max_memory`` bytes, or than the
    machine can hold, before a run starts (both batch paths)."""
    need = 8 * nruns * ntimes * nsignals
    what = (f"return_trajectories ({nruns} runs x {ntimes} times x "
            f"{nsignals} signals)")
    if need > max_memory:
        raise ValueError(
            f"{what} needs ~{need / 1e6:.1f} MB; parameter 'max_memory' "
            f"= {max_memory!r} bytes is smaller. Raise it, or use fewer "
            f"runs or a coarser 'timepts'")
    # max_memory=inf must not mean "until the machine swaps"
    check_memory(need, what, "use fewer runs per call, a coarser "
                 "'timepts', or no trajectories")
