"""Switching block: ``w = gain * switch(v)`` elementwise.

``switch`` is sign (sign(0) = 0), tanh(eta v) or the saturation
clip(v / phi, -1, 1); see :mod:`smtrack_blocks.framework.switch_functions`.
"""

from __future__ import annotations

from ..framework.contract import (BlockDefinition, BlockSystem, ParamSpec,
                                  mode_offset, vector_labels)
from ..framework.discontinuities import declare_switches
from ..framework.switch_functions import (SATURATION, SIGN, kind_code,
                                          locked_sign, switch_value)
from ..framework.checks import check_dimension


def switching_kernel(n, kind, modes):
    """``output(t, x, u, p, y)`` with ``p = [kind, gain, eta, phi]`` then,
    for sign, one mode slot per element from ``p[modes]``.

    The structure (n, kind, modes) is fixed in the closure, so numba folds
    it into constants (see :mod:`smtrack_blocks.framework.contract`).
    """
    def switching_output(t, x, u, p, y):
        for i in range(n):
            if kind == SIGN:
                y[i] = p[1] * locked_sign(u[i], p[modes + i])
            elif kind == SATURATION:
                y[i] = p[1] * min(max(u[i] / p[3], -1.0), 1.0)
            else:
                y[i] = p[1] * switch_value(u[i], kind, p[2], p[3])
    return switching_output


def switching_block(n: int = 2, kind="sign", gain: float = 1.0,
                    eta: float = 10.0, phi: float = 0.1, input: str = "v",
                    output: str = "w", param_names=None,
                    name: str = "switch") -> BlockSystem:
    """Elementwise switching with a gain.

    Parameters
    ----------
    n : int
        Dimension.
    kind : {'sign', 'tanh', 'saturation'}
        Switching function.
    gain, eta, phi : float
        Gain, tanh slope and boundary-layer width (params ``gain``, ``eta``,
        ``phi`` unless renamed).
    input, output : str
        Base names of the input and output signals.
    param_names : dict, optional
        Renames parameters, e.g. ``{'gain': 'beta'}`` so that a global
        ``params={'beta': ...}`` reaches this block.
    name : str
        System name.
    """
    n = check_dimension(n)
    names = {"gain": "gain", "eta": "eta", "phi": "phi"}
    unknown = set(param_names or {}) - set(names)
    if unknown:
        raise ValueError(f"param_names: unknown parameter(s) {sorted(unknown)}; "
                         f"renamable are {sorted(names)}")
    names.update(param_names or {})
    code = kind_code(kind)
    params = (ParamSpec(names["gain"], (), gain, doc="switching gain"),
              ParamSpec(names["eta"], (), eta, rule="positive",
                        doc="tanh slope"),
              ParamSpec(names["phi"], (), phi, rule="positive",
                        doc="boundary-layer width"))
    config = (float(code),)
    definition = BlockDefinition(
        kind="switching", update=None,
        output=switching_kernel(n, code, mode_offset(config, params)),
        inputs=vector_labels(input, n), outputs=vector_labels(output, n),
        params=params, config=config, feedthrough=True,
        switches=tuple(range(n)) if code == SIGN else ())
    if code == SATURATION:          # its corners at v = +-phi
        definition = declare_switches(definition)
    return BlockSystem(definition, name=name)
