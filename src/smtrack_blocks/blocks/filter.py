"""Low-pass filter of the switching term: ``mu z' = -z + beta switch(grad)``.

With ``switch=None`` the block is the plain first-order lag
``mu z' = -z + w`` whose input ``w`` can come from
:func:`~smtrack_blocks.blocks.switching_block`.
"""

from __future__ import annotations

from ..framework.contract import (BlockDefinition, BlockSystem, ParamSpec,
                                  mode_offset, vector_labels)
from ..framework.discontinuities import declare_switches
from ..framework.switch_functions import (SATURATION, SIGN, kind_code,
                                          locked_sign, switch_value)
from ..framework.checks import check_dimension

LINEAR = -1


def filter_kernels(n, kind, modes):
    """``(update, output)``; ``p = [kind, mu, beta, eta, phi]`` then, for
    sign, one mode slot per axis from ``p[modes]``; kind -1 means a linear
    input.  (n, kind, modes) are fixed in the closures."""
    def filter_update(t, x, u, p, dx):
        for i in range(n):
            if kind == LINEAR:
                drive = u[i]
            elif kind == SIGN:
                drive = p[2] * locked_sign(u[i], p[modes + i])
            elif kind == SATURATION:
                drive = p[2] * min(max(u[i] / p[4], -1.0), 1.0)
            else:
                drive = p[2] * switch_value(u[i], kind, p[3], p[4])
            # times 1/mu rather than over it: a shared mu's reciprocal is
            # computed once, not a division per lane (see the plant)
            dx[i] = (drive - x[i]) * (1.0 / p[1])

    def filter_output(t, x, u, p, y):
        for i in range(n):
            y[i] = x[i]
    return filter_update, filter_output


def lowpass_filter(n: int = 2, mu: float = 0.5, beta: float = 2.0,
                   switch="sign", filter_eta: float = 10.0,
                   filter_phi: float = 0.1, name: str = "filter"):
    """First-order filter extracting the equivalent of beta*sign(grad J).

    Parameters
    ----------
    n : int
        Dimension.
    mu : float
        Time constant (param ``mu``, > 0).
    beta : float
        Gain of the switched input (param ``beta``); unused when
        ``switch=None``.
    switch : {'sign', 'tanh', 'saturation'} or None
        Switching applied to the input ``grad``; None takes an already
        switched input ``w``.
    filter_eta, filter_phi : float
        Slope / boundary layer when ``switch`` is 'tanh' / 'saturation'.
    name : str
        System name.

    Notes
    -----
    States and outputs ``z[i]``; no feed-through.
    """
    n = check_dimension(n)
    kind = LINEAR if switch is None else kind_code(switch)
    params = (ParamSpec("mu", (), mu, rule="positive",
                        doc="filter time constant"),
              ParamSpec("beta", (), beta, rule="positive",
                        doc="switching gain"),
              ParamSpec("filter_eta", (), filter_eta, rule="positive",
                        doc="tanh slope of the filter input"),
              ParamSpec("filter_phi", (), filter_phi, rule="positive",
                        doc="boundary layer of the filter input"))
    config = (float(kind),)
    update, output = filter_kernels(n, kind, mode_offset(config, params))
    definition = BlockDefinition(
        kind="lowpass_filter", update=update, output=output,
        inputs=vector_labels("w" if kind == LINEAR else "grad", n),
        outputs=vector_labels("z", n), states=vector_labels("z", n),
        params=params, config=config, feedthrough=False,
        switches=tuple(range(n)) if kind == SIGN else ())
    if kind == SATURATION:          # its corners at grad = +-phi
        definition = declare_switches(definition)
    return BlockSystem(definition, name=name)
