"""Studies beyond the paper: each writes ``NAME.json``, its PNGs and a short
``NAME.md`` (``smtrack study NAME``).

``constraints`` (:func:`~.constraints.constraints`): capture against the
pursuer's speed limit.  ``enclose`` (:func:`~.enclose.enclose`): N pursuers
surrounding the paper's target.
"""

from .constraints import constraints
from .enclose import enclose

STUDIES = {"constraints": constraints, "enclose": enclose}

__all__ = ["constraints", "enclose", "STUDIES"]
