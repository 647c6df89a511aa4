"""The metric accumulators, in the numba code the generated kernels run.

A template (see ``smtrack_blocks.compiled.templates``):
``smtrack_blocks.compiled.integrators.metric_accumulators`` appends its
text, below the cut line, to every generated kernel module, whose ``njit``
and ``np`` these functions use; the imports below only make the file stand
alone for readers and linters.  The layout of ``mi``, ``mf`` and ``acc`` is
in ``metric_accumulators``'s docstring.
"""

import numpy as np
from numba import njit


# _metric_add is inlined: a call increfs and decrefs its six arrays
# (atomics; mi and mf are shared by every thread of a batch), once per
# output time
# ---- templates.text(): the generated module's text from here on ----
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
