"""Studies beyond the paper: each writes ``NAME.json``, its PNGs and a short
``NAME.md`` (``smtrack study NAME``).

``constraints`` (:func:`~.constraints.constraints`): capture against the
pursuer's speed limit.  ``enclose`` (:func:`~.enclose.enclose`): N pursuers
surrounding the paper's target.  ``environments``
(:func:`~.environments.environments`): capture and local minima among
10-30 random obstacles and in corridors.
"""

from .constraints import constraints
from .enclose import enclose
from .environments import environments

STUDIES = {"constraints": constraints, "enclose": enclose,
           "environments": environments}

__all__ = ["constraints", "enclose", "environments", "STUDIES"]
