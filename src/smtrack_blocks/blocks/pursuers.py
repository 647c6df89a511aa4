"""Kinematic pursuers: laws (7) and (8).

(7): ``x_p' = -alpha grad J - beta sign(grad J)`` (target position known);
(8): ``x_p' = -beta sign(grad J)`` (only the sign of grad J known).

``kinematic_pursuer`` integrates the law (state and output ``xp[i]``, input
``grad[i]``, no feed-through); ``kinematic_law`` is the same law as a static
block (output ``u[i]``, the commanded velocity), so a loop can report it.
"""

from __future__ import annotations

from ..framework.contract import (BlockDefinition, BlockSystem, ParamSpec,
                                  mode_offset, vector_labels)
from ..framework.switch_functions import locked_sign
from ..framework.checks import check_dimension

LAWS = (7, 8)


def pursuer_kernels(n, law, modes):
    """``(velocity, output)``: the law as ``f(t, x, u, p, v)`` (``u`` is
    grad J, ``p = [law, alpha, beta]`` then one mode slot per axis from
    ``p[modes]``) and the position output.  (n, law, modes) are fixed in the
    closures."""
    def kinematic_velocity(t, x, u, p, v):
        for i in range(n):
            v[i] = -p[2] * locked_sign(u[i], p[modes + i])
            if law == 7:
                v[i] -= p[1] * u[i]

    def pursuer_output(t, x, u, p, y):
        for i in range(n):
            y[i] = x[i]
    return kinematic_velocity, pursuer_output


def _check_law(law):
    if law not in LAWS:
        raise ValueError(f"parameter 'law' = {law!r} must be 7 or 8 "
                         f"(the paper's kinematic laws)")
    return int(law)


def _params(alpha, beta):
    return (ParamSpec("alpha", (), alpha, rule="positive", doc="potential gain"),
            ParamSpec("beta", (), beta, rule="positive", doc="switching gain"))


def kinematic_pursuer(n: int = 2, law: int = 7, alpha: float = 0.01,
                      beta: float = 2.0, name: str = "pursuer"):
    """Pursuer moving by law (7) or (8).

    Parameters
    ----------
    n : int
        Dimension.
    law : {7, 8}
        The paper's law.  For (8) the theory asks beta > gamma_t, e.g.
        ``beta = alpha + gamma_t``.
    alpha, beta : float
        Params ``alpha`` and ``beta`` (both > 0; (8) ignores alpha).
    name : str
        System name.
    """
    n = check_dimension(n)
    params, config = _params(alpha, beta), (float(_check_law(law)),)
    velocity, output = pursuer_kernels(n, _check_law(law),
                                       mode_offset(config, params))
    definition = BlockDefinition(
        kind="kinematic_pursuer", update=velocity,
        output=output, inputs=vector_labels("grad", n),
        outputs=vector_labels("xp", n), states=vector_labels("xp", n),
        params=params, config=config, feedthrough=False,
        switches=tuple(range(n)))
    return BlockSystem(definition, name=name)


def kinematic_law(n: int = 2, law: int = 7, alpha: float = 0.01,
                  beta: float = 2.0, name: str = "law"):
    """Static block ``u = law(grad)``: the commanded velocity of (7) or (8)."""
    n = check_dimension(n)
    params, config = _params(alpha, beta), (float(_check_law(law)),)
    velocity, _ = pursuer_kernels(n, _check_law(law),
                                  mode_offset(config, params))
    definition = BlockDefinition(
        kind="kinematic_law", update=None, output=velocity,
        inputs=vector_labels("grad", n), outputs=vector_labels("u", n),
        params=params, config=config, feedthrough=True,
        switches=tuple(range(n)))
    return BlockSystem(definition, name=name)
