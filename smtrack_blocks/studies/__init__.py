"""Studies beyond the paper: each writes ``NAME.json``, its PNGs and a short
``NAME.md`` (``smtrack study NAME``).

``constraints`` (:func:`~.constraints.constraints`): capture against the
pursuer's speed limit.  ``enclose`` (:func:`~.enclose.enclose`): N pursuers
surrounding the paper's target.  ``environments``
(:func:`~.environments.environments`): capture and local minima among
10-30 random obstacles and in corridors.  ``reaching-laws``
(:func:`~.reaching_laws.reaching_laws`): the paper's law with sign, tanh
and saturation beside the super-twisting law.
"""

from .constraints import constraints
from .enclose import enclose
from .environments import environments
from .reaching_laws import reaching_laws

STUDIES = {"constraints": constraints, "enclose": enclose,
           "environments": environments, "reaching-laws": reaching_laws}

__all__ = ["constraints", "enclose", "environments", "reaching_laws",
           "STUDIES"]
