"""The external inputs between time points, in the numba code the fused
kernel runs.

A template (see ``smtrack_blocks.compiled.templates``):
``smtrack_blocks.compiled.graph.fused_source`` puts its text into the
kernel module of a diagram with external inputs.  The placeholder and
imports below only make the file stand alone for readers and linters.
"""

import numpy as np
from numba import njit

# Defined by the generated kernel module: the diagram's external inputs.
NIN = 1


# The inputs as python-control's input_output_response gives them to its
# solver: linear interpolation of U over its time points, extrapolated,
# with the same arithmetic (so the engines agree to rounding).  ``tab`` is
# [m, T (m), U row by row (nu x m)]; the inputs go to Y from ``off``.
# ---- templates.text(): the generated module's text from here on ----
@njit(cache=True, error_model="numpy", forceinline=True)
def _inputs_at(t, tab, Y, off):
    m = int(tab[0])
    k = np.searchsorted(tab[1:1 + m], t)
    k = min(max(k, 1), m - 1)
    w = (t - tab[k]) / (tab[1 + k] - tab[k])
    for j in range(NIN):
        row = 1 + m + j * m
        Y[off + j] = tab[row + k - 1] * (1.0 - w) + tab[row + k] * w
