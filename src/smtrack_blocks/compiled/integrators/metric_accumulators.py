"""In-kernel versions of :func:`smtrack_blocks.metrics.summary`.

The batch kernel does not keep trajectories, so the figures are
accumulated sample by sample as the integrator produces them
(``_metric_add``) and finished at the end (``_metric_finish``), with the
same definitions as :mod:`smtrack_blocks.metrics`: the same tail window
(``t >= t[-1] - window - 1e-12``), the same sign-change count, the same
trapezoid rule.  Only summation order differs (numpy sums pairwise), so
the figures agree to rounding.

While switches slide (see :mod:`.c_library`) the squared figures add the
ripple an ideal relay puts on the outputs (``ro``), and a component of s
that is a sliding switch's own signal makes the switch rate infinite: it
has no converged value there.

A loop without ``s`` outputs gets NaN for the figures of s, one without
``u`` outputs NaN for the control energy.

Layout of the integer description ``mi``:
``[itail, index of distance, ns, nu, s indices..., u indices..., switch of
each s component (-1 for none)...]``; of ``mf``: ``[delta, s_tol]``.  The
accumulator ``acc`` holds ``ACC_FIXED`` slots then the last sign of every
component of s.
"""

from __future__ import annotations

from ...metrics import FIGURE_NAMES
from .. import templates

__all__ = ["SOURCE", "ACC_FIXED", "METRIC_NAMES", "SCALE_NAMES"]

ACC_FIXED = 14

# the figures, in the order the kernels write them: metrics.summary's
METRIC_NAMES = FIGURE_NAMES
# written after the figures: the run's largest distance and ||s||, the
# scales of the figures' resolutions (see metrics._resolutions)
SCALE_NAMES = ("max_distance", "max_s")

SOURCE = templates.text("metric_steps")

