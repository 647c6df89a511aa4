"""In-kernel versions of :func:`smtrack_blocks.metrics.summary`.

The batch kernel does not keep trajectories, so the figures are
accumulated sample by sample as the integrator produces them
(``_metric_add``) and finished at the end (``_metric_finish``), with the
same definitions as :mod:`smtrack_blocks.metrics`: the same tail window
(``t >= t[-1] - window - 1e-12``), the same sign-change count, the same
trapezoid rule.  Only summation order differs (numpy sums pairwise), so
the figures agree to rounding.

While switches slide (see :mod:`.adaptive`) the squared figures add the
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

from ..metrics import FIGURE_NAMES

__all__ = ["SOURCE", "ACC_FIXED", "METRIC_NAMES", "SCALE_NAMES"]

ACC_FIXED = 14

# the figures, in the order the kernels write them: metrics.summary's
METRIC_NAMES = FIGURE_NAMES
# written after the figures: the run's largest distance and ||s||, the
# scales of the figures' resolutions (see metrics._resolutions)
SCALE_NAMES = ("max_distance", "max_s")

# _metric_add is inlined: a call increfs and decrefs its six arrays
# (atomics; mi and mf are shared by every thread of a batch), once per
# output time
SOURCE = '''
@njit(cache=True, error_model="numpy", inline="always")
def _metric_add(acc, i, t, yo, ro, slide, mi, mf):
    # acc: 0 d, 1 tail max, 2 tail sum, 3 tail count, 4 last i with d > delta,
    # 5 first i with |s| <= tol, 6 sign changes, 7 tail sum |s|^2,
    # 8 energy, 9 previous |u|^2, 10 previous t, 11 s slid in the tail,
    # 12 max d, 13 max |s|, 14.. previous signs
    itail = mi[0]
    d = yo[mi[1]]
    ns = mi[2]
    nu = mi[3]
    acc[0] = d
    s2 = 0.0
    r2 = 0.0
    for j in range(ns):
        v = yo[mi[4 + j]]
        s2 += v * v
        r2 += ro[mi[4 + j]]
    if i >= itail:
        if i == itail or d > acc[1] or d != d:
            acc[1] = d
        acc[2] += d
        acc[3] += 1.0
        acc[7] += s2 + r2
        for j in range(ns):
            sg = np.sign(yo[mi[4 + j]])
            if i > itail and sg != acc[14 + j]:
                acc[6] += 1.0
            acc[14 + j] = sg
            k = mi[4 + ns + nu + j]
            if k >= 0 and slide[k]:
                acc[11] = 1.0
    if d > acc[12]:
        acc[12] = d
    if s2 > acc[13]:
        acc[13] = s2
    if d > mf[0]:
        acc[4] = i
    if acc[5] < 0.0 and np.sqrt(s2) <= mf[1]:
        acc[5] = i
    power = 0.0
    for j in range(nu):
        v = yo[mi[4 + ns + j]]
        power += v * v + ro[mi[4 + ns + j]]
    if i > 0:
        acc[8] += 0.5 * (power + acc[9]) * (t - acc[10])
    acc[9] = power
    acc[10] = t


@njit(cache=True, error_model="numpy")
def _metric_start(acc):
    acc[:] = 0.0
    acc[4] = -1.0
    acc[5] = -1.0


@njit(cache=True, error_model="numpy")
def _metric_finish(acc, T, mi, out, ok):
    nT = T.shape[0]
    if not ok:
        out[:] = np.nan
        return
    itail = mi[0]
    out[0] = acc[0]
    out[1] = acc[1]
    out[2] = acc[2] / acc[3]
    last = int(acc[4])
    if last < 0:
        out[3] = T[0]
    elif last == nT - 1:
        out[3] = np.nan
    else:
        out[3] = T[last + 1]
    out[4] = T[int(acc[5])] if acc[5] >= 0.0 else np.nan
    span = T[nT - 1] - T[itail]
    if acc[11] > 0.0:
        out[5] = np.inf
    else:
        out[5] = acc[6] / span if span > 0 else 0.0
    out[6] = np.sqrt(acc[7] / acc[3])
    out[7] = acc[8]
    out[8] = acc[12]
    out[9] = np.sqrt(acc[13])
    if mi[2] == 0:          # no s among the outputs
        out[4] = np.nan
        out[5] = np.nan
        out[6] = np.nan
        out[9] = np.nan
    if mi[3] == 0:          # no u
        out[7] = np.nan
'''
